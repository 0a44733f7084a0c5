"""The browser viewer: ``pyafx view SCENE`` / :func:`view` / ``Scene._repr_html_``.

A local server (:mod:`.server`, 127.0.0.1 only, a random token in every URL) sends the
scene at time t as binary frames (:mod:`.payload`); the WebGL2 client in ``client/``
(three.js vendored from the npm ``three`` package, MIT, licence beside it) draws them
with the same lighting, MultiTexture and EWA splatting maths as :mod:`pyafx.render`.
"""

from __future__ import annotations

from pyafx.scene.scene import Scene

__all__ = ["view", "repr_html"]

#: Servers started for notebooks, one per scene object: id → (weak reference, server).
_NOTEBOOK_SERVERS: dict[int, tuple] = {}


def view(scene: Scene, *, port: int = 0, open_browser: bool = True, time_s: float = 0.0,
         allow_outside: bool = False, block: bool = False):
    """Show ``scene`` in the browser viewer.

    Parameters
    ----------
    scene : Scene
    port : int
        0 picks a free port.
    open_browser : bool
        Open the default browser (``webbrowser``) on the viewer's URL.
    time_s : float
        Scene time the viewer starts at.
    allow_outside : bool
        Let the scene read files outside its folder tree.
    block : bool
        Serve in this thread until Ctrl-C; otherwise serve in the background.

    Returns
    -------
    ViewServer
        With ``url`` (token included) and ``stop()``.

    Examples
    --------
    >>> import pyafx, urllib.request
    >>> srv = view(pyafx.loads('#VRML V2.0 utf8\\nShape { geometry Box { } }'), open_browser=False)
    >>> urllib.request.urlopen(srv.url).status
    200
    >>> srv.stop()
    """
    import webbrowser

    from pyafx.view.server import ViewServer

    srv = ViewServer(scene, port, allow_outside=allow_outside, time_s=time_s)
    srv.frame(time_s)            # the first frame is ready when the page asks for it
    if block:
        if open_browser:
            webbrowser.open(srv.url)
        try:
            srv.serve_forever()
        except KeyboardInterrupt:
            pass
        return srv
    srv.start()
    if open_browser:
        webbrowser.open(srv.url)
    return srv


def repr_html(scene: Scene, width_px: int = 640, height_px: int = 400) -> str:
    """HTML for a notebook: the live viewer in an iframe, and a static PNG rendered by
    :func:`pyafx.render` shown where the viewer cannot run (a saved or static notebook).

    Examples
    --------
    >>> import pyafx
    >>> html = repr_html(pyafx.loads('#VRML V2.0 utf8\\nShape { geometry Box { } }'), 64, 48)
    >>> '<iframe' in html and 'data:image/png;base64,' in html
    True
    """
    import base64
    import html as _html

    from pyafx.pipeline.render_scene import RenderedImage, render

    try:
        png = render(scene, size=(width_px // 2, height_px // 2)).view(RenderedImage)._repr_png_()
        img = (f'<img alt="pyafx render" src="data:image/png;base64,{base64.b64encode(png).decode()}" '
               f'style="display:block">')
    except Exception as e:   # the fallback picture is optional; say why it is missing
        img = f"<pre>pyafx: no static picture ({_html.escape(str(e))})</pre>"
    import weakref

    ref, srv = _NOTEBOOK_SERVERS.get(id(scene), (None, None))
    if ref is None or ref() is not scene:          # ids are reused once a scene is gone
        if srv is not None:
            srv.stop()
        srv = view(scene, open_browser=False)
        _NOTEBOOK_SERVERS[id(scene)] = (weakref.ref(scene), srv)
    return (f'<div class="pyafx-view"><iframe src="{_html.escape(srv.url)}" width="{width_px}" '
            f'height="{height_px}" style="border:0">{img}</iframe>'
            f'<details><summary>static render</summary>{img}</details></div>')


def _install() -> None:
    """``pyafx.view`` is this package and :func:`view` at once (as ``pyafx.render``)."""
    import sys
    import types

    class _CallableModule(types.ModuleType):
        def __call__(self, *args, **kwargs):
            return view(*args, **kwargs)

    sys.modules[__name__].__class__ = _CallableModule


_install()
