"""``pyafx view``: the scene in the browser viewer (a local, token-protected server)."""

from __future__ import annotations

import math
import time

import click

from pyafx.cli.commands.options import allow_outside_option, load_scene, reported_warnings, time_option


def register(main: click.Group) -> None:
    @main.command()
    @click.argument("scene_file", type=click.Path(dir_okay=False))
    @click.option("--port", default=0, show_default=True, type=click.IntRange(0, 65535),
                  help="Port on 127.0.0.1 (0: a free one).")
    @click.option("--no-browser", is_flag=True, help="Print the URL only; do not open a browser.")
    @time_option(help="Scene time to start at (s).")
    @allow_outside_option
    def view(scene_file, port, no_browser, time_s, allow_outside):
        """Show SCENE_FILE in the browser (WebGL2), served on 127.0.0.1 with a token; Ctrl-C stops."""
        import webbrowser

        from pyafx.base.errors import RenderError
        from pyafx.view.server import ViewServer

        if not math.isfinite(time_s):
            raise RenderError(f"--time must be a finite number of seconds, got {time_s}")
        from pyafx.cli.commands.compile_notice import MESSAGE, kernel_modules, uncached_kernels

        scene = load_scene(scene_file, allow_outside)
        if uncached_kernels(kernel_modules(scene, render=False)):
            # the server prepares the frame with them: say why the first one is slow
            click.echo(f"pyafx view: {MESSAGE}; the first frame waits for it", err=True)
        srv = ViewServer(scene, port, allow_outside=allow_outside, time_s=time_s).start()
        click.echo(f"pyafx view: {srv.url}  (Ctrl-C stops)")
        if not no_browser:
            webbrowser.open(srv.url)
        try:
            # the first frame is decoded while the browser loads the client; the page's
            # request for it waits for this one (the server's frame cache holds it)
            with reported_warnings(also=lambda: scene.warnings):
                srv.frame(time_s)
            while True:
                # short naps: a Ctrl-C that the kernel hands to a server thread only
                # sets Python's flag, which the main thread sees when it next wakes
                time.sleep(0.1)
        except KeyboardInterrupt:
            click.echo("pyafx view: stopped")
        finally:
            srv.stop()
