"""The viewer's local HTTP server: 127.0.0.1 only, one random token, the scene's data only.

Every URL starts with ``/<token>/``; anything else is answered 403 (so other users of
the machine cannot read the scene through it), and so is a request whose ``Host``
header is not this server's loopback address (DNS rebinding). What can be fetched:

* ``/<token>/`` — the viewer page;
* ``/<token>/static/<name>`` — the files of the vendored client (a fixed list);
* ``/<token>/api/frame?t=<s>[&weights=<json>]`` — the scene at ``t`` as one binary
  message (:func:`pyafx.view.payload.frame_payload`); textures and DIBR images are read
  by pyafx's loaders, under the scene's folder rules (``allow_outside``);
* ``/<token>/api/multitexture.glsl`` — the MultiTexture combiner, generated from the
  one table (:mod:`pyafx.view.glsl`);
* ``/<token>/api/info`` — the scene summary (node counts, AFX nodes, warnings) as JSON.

No path from a request ever reaches the file system.
"""

from __future__ import annotations

import hmac
import json
import math
import secrets
import threading
import urllib.parse
from collections import OrderedDict
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

from pyafx.base.errors import PyafxError
from pyafx.scene.scene import Scene

CLIENT_DIR = Path(__file__).resolve().parent / "client"

#: What ``static/`` serves: name → content type. Nothing else is readable.
STATIC_FILES = {
    "viewer.js": "text/javascript",
    "splat.js": "text/javascript",
    "environment.js": "text/javascript",
    "shaders.js": "text/javascript",
    "viewer.css": "text/css",
    "three.module.min.js": "text/javascript",
    "OrbitControls.js": "text/javascript",
    "LICENSE-three.txt": "text/plain",
}

#: Frames kept per server ((time, weights) → bytes): at most this many, and this many
#: bytes in all (the newest frame is always kept).
FRAME_CACHE = 64
FRAME_CACHE_BYTES = 256 * 2**20


class ViewServer:
    """Serve one scene to the browser viewer.

    Parameters
    ----------
    scene : Scene
    port : int
        0 picks a free port.
    allow_outside : bool
        Let the scene read files outside its folder tree (as ``pyafx render``).
    host : str
        Always a loopback address; anything else is refused.

    Examples
    --------
    >>> import pyafx, urllib.request, urllib.error
    >>> srv = ViewServer(pyafx.loads('#VRML V2.0 utf8\\nShape { geometry Box { } }')).start()
    >>> urllib.request.urlopen(srv.url).status
    200
    >>> try:
    ...     urllib.request.urlopen(srv.url.replace(srv.token, "x" * len(srv.token)))
    ... except urllib.error.HTTPError as e:
    ...     print(e.code)
    403
    >>> srv.stop()
    """

    def __init__(self, scene: Scene, port: int = 0, *, allow_outside: bool = False,
                 host: str = "127.0.0.1", time_s: float = 0.0) -> None:
        if host not in ("127.0.0.1", "localhost", "::1"):
            raise PyafxError(f"the viewer binds to loopback only, not {host!r}")
        self.scene = scene
        self.allow_outside = allow_outside
        self.time_s = float(time_s)
        self.token = secrets.token_urlsafe(24)
        self._cache: OrderedDict = OrderedDict()
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        handler = type("Handler", (_Handler,), {"viewer": self})
        try:
            self.httpd = ThreadingHTTPServer(("127.0.0.1", int(port)), handler)
        except OSError as e:
            raise PyafxError(f"cannot listen on 127.0.0.1:{port}: {e.strerror or e}") from None
        self.httpd.daemon_threads = True
        self.port = self.httpd.server_address[1]

    @property
    def url(self) -> str:
        """The viewer page's URL, token included."""
        q = f"?t={self.time_s:g}" if self.time_s else ""
        return f"http://127.0.0.1:{self.port}/{self.token}/{q}"

    def frame(self, time_s: float, weights: dict | None = None) -> bytes:
        """The binary frame at ``time_s`` (cached)."""
        from pyafx.view.payload import frame_payload

        key = (round(float(time_s), 6), json.dumps(weights, sort_keys=True) if weights else "")
        with self._lock:
            if key in self._cache:
                self._cache.move_to_end(key)
                return self._cache[key]
            data = frame_payload(self.scene, time_s, allow_outside=self.allow_outside, weights=weights)
            self._cache[key] = data
            while len(self._cache) > 1 and (len(self._cache) > FRAME_CACHE or
                                            sum(map(len, self._cache.values())) > FRAME_CACHE_BYTES):
                self._cache.popitem(last=False)
            return data

    def start(self) -> "ViewServer":
        """Serve in a background thread (notebooks, tests); returns self."""
        self._thread = threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.05},
                                        daemon=True, name="pyafx-view")
        self._thread.start()
        return self

    def serve_forever(self) -> None:
        """Serve in this thread until Ctrl-C (KeyboardInterrupt propagates after closing)."""
        try:
            self.httpd.serve_forever()
        finally:
            self.httpd.server_close()

    def stop(self) -> None:
        """Stop serving and close the socket."""
        if self._thread is not None:
            self.httpd.shutdown()
            self._thread.join(timeout=5)
            self._thread = None
        self.httpd.server_close()


class _Handler(BaseHTTPRequestHandler):
    viewer: ViewServer
    server_version = "pyafx-view"
    protocol_version = "HTTP/1.1"

    def log_message(self, format, *args):   # quiet: the CLI prints its own line
        pass

    def _send(self, code: int, body: bytes, ctype: str = "text/plain; charset=utf-8") -> None:
        self.send_response(code)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header("Referrer-Policy", "no-referrer")
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _allowed_host(self) -> bool:
        host = (self.headers.get("Host") or "").strip().lower()
        port = self.viewer.port
        return host in (f"127.0.0.1:{port}", f"localhost:{port}", f"[::1]:{port}")

    def do_HEAD(self):
        self.do_GET()

    def do_GET(self):
        v = self.viewer
        url = urllib.parse.urlsplit(self.path)
        parts = url.path.split("/")
        # parts: ['', token, ...rest]
        if (len(parts) < 2 or not hmac.compare_digest(parts[1].encode(), v.token.encode())
                or not self._allowed_host()):
            return self._send(403, b"forbidden\n")
        rest = "/".join(parts[2:])
        query = urllib.parse.parse_qs(url.query)
        try:
            if rest in ("", "index.html"):
                return self._send(200, _index_html(), "text/html; charset=utf-8")
            if rest.startswith("static/") and rest[7:] in STATIC_FILES:
                return self._send(200, (CLIENT_DIR / rest[7:]).read_bytes(), STATIC_FILES[rest[7:]])
            if rest == "api/frame":
                t = float(query.get("t", ["0"])[0])
                if not math.isfinite(t):
                    return self._send(400, b"bad time\n")
                weights = json.loads(query["weights"][0]) if "weights" in query else None
                return self._send(200, v.frame(t, weights), "application/octet-stream")
            if rest == "api/multitexture.glsl":
                from pyafx.view.glsl import multitexture_glsl

                return self._send(200, multitexture_glsl().encode(), "text/plain; charset=utf-8")
            if rest == "api/info":
                return self._send(200, json.dumps(_info(v.scene)).encode(), "application/json")
        except (ValueError, KeyError) as e:
            return self._send(400, f"bad request: {e}\n".encode())
        except PyafxError as e:
            return self._send(500, f"{e}\n".encode())
        except Exception as e:   # a bug of ours: one line to the page, no traceback on the console
            return self._send(500, f"internal error: {type(e).__name__}: {e}\n".encode())
        return self._send(404, b"not found\n")


def _index_html() -> bytes:
    return (CLIENT_DIR / "index.html").read_bytes()


def _info(scene: Scene) -> dict:
    from pyafx.cli.commands.summary import summarize

    try:
        s = summarize(scene)
    except Exception as e:  # the panel is informative only; the viewer still works
        s = {"error": f"{type(e).__name__}: {e}"}
    s["warnings"] = list(dict.fromkeys(scene.warnings))
    return json.loads(json.dumps(s, default=str))
