"""``pyafx view``: the scene in the browser viewer (a local, token-protected server)."""

from __future__ import annotations

import math
import signal
import threading

import click

from pyafx.cli.commands.options import (allow_outside_option, background_option, background_value, load_scene,
                                        reported_warnings, time_option)


def register(main: click.Group) -> None:
    @main.command()
    @click.argument("scene_file", type=click.Path())
    @click.option("--port", default=0, show_default=True, type=click.IntRange(0, 65535),
                  help="Port on 127.0.0.1 (0: a free one).")
    @click.option("--no-browser", is_flag=True, help="Print the URL only; do not open a browser.")
    @time_option(help="Scene time to start at (s).")
    @background_option
    @allow_outside_option
    def view(scene_file, port, no_browser, time_s, background, allow_outside):
        """Show SCENE_FILE in the browser (WebGL2), served on 127.0.0.1 with a token; Ctrl-C stops."""
        import webbrowser

        from pyafx.base.errors import RenderError
        from pyafx.view.server import ViewServer

        if not math.isfinite(time_s):
            raise RenderError(f"--time must be a finite number of seconds, got {time_s}")
        from pyafx.cli.commands.compile_notice import kernel_modules, notice_text, uncached_kernels

        scene = load_scene(scene_file, allow_outside)
        missing = uncached_kernels(kernel_modules(scene, render=False))
        if missing:
            # the server prepares the frame with them: say why the first one is slow
            click.echo(f"pyafx view: {notice_text(missing)}; the first frame waits for it", err=True)
        srv = ViewServer(scene, port, allow_outside=allow_outside, time_s=time_s,
                         background=background_value(background)).start()
        click.echo(f"pyafx view: {srv.url}  (Ctrl-C stops)")
        if not no_browser:
            webbrowser.open(srv.url)
        # Ctrl-C sets an event instead of raising KeyboardInterrupt wherever the main thread
        # happens to be (inside a library that catches it, the stop would be lost); the first
        # frame is decoded in a helper thread while the browser loads the client (the page's
        # request for it waits for this one: the server's frame cache holds it)
        stop = threading.Event()
        previous = signal.signal(signal.SIGINT, lambda *_: stop.set())

        failed: list[BaseException] = []

        def first_frame() -> None:
            try:
                with reported_warnings(also=lambda: scene.warnings):
                    srv.frame(time_s)
            except Exception as e:       # noqa: BLE001 - handed to the main thread, which reports it
                failed.append(e)
                stop.set()

        threading.Thread(target=first_frame, daemon=True, name="pyafx-view-first-frame").start()
        try:
            while not stop.wait(0.1):
                pass
            if failed:
                raise failed[0]          # the CLI's one-line error, as for a scene that cannot load
            click.echo("pyafx view: stopped")
        finally:
            signal.signal(signal.SIGINT, previous)
            srv.stop()
