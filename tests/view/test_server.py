"""The viewer's server without a browser: the token, the loopback binding, what it
serves, the binary frame, and the ``pyafx view`` command's start and Ctrl-C."""

from __future__ import annotations

import http.client
import json
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest

import pyafx
from pyafx.base.errors import PyafxError
from pyafx.view.payload import decode_payload, frame_payload
from pyafx.view.server import STATIC_FILES, ViewServer

EXAMPLES = Path(pyafx.__file__).resolve().parent / "examples"
BOX = '#VRML V2.0 utf8\nShape { appearance Appearance { material Material { } } geometry Box { size 2 4 6 } }'


@pytest.fixture
def server():
    srv = ViewServer(pyafx.loads(BOX)).start()
    yield srv
    srv.stop()


def _get(url, headers=None, timeout_s: float = 60):
    req = urllib.request.Request(url, headers=headers or {})
    try:
        with urllib.request.urlopen(req, timeout=timeout_s) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def test_token_required(server):
    base = f"http://127.0.0.1:{server.port}"
    assert _get(server.url)[0] == 200
    for path in ["/", "/index.html", "/static/viewer.js", "/api/frame?t=0",
                 f"/{server.token[:-1]}/", f"/{server.token}x/api/frame", f"/x/{server.token}/",
                 f"/?token={server.token}"]:
        assert _get(base + path)[0] == 403, path
    assert len(server.token) >= 32            # 24 random bytes, URL-safe


def test_other_host_header_refused(server):
    # DNS rebinding: a page on another name that resolves to 127.0.0.1 must not read the scene
    assert _get(server.url, {"Host": f"evil.example:{server.port}"})[0] == 403
    assert _get(server.url, {"Host": f"localhost:{server.port}"})[0] == 200


def test_bound_to_loopback_only(server):
    assert server.httpd.server_address[0] == "127.0.0.1"
    # every non-loopback address of this machine refuses the connection
    addrs = set()
    try:
        for info in socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET):
            addrs.add(info[4][0])
    except OSError:
        pass
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.connect(("192.0.2.1", 9))       # no packet is sent: only picks the outgoing address
            addrs.add(s.getsockname()[0])
        except OSError:
            pass
    for a in sorted(a for a in addrs if not a.startswith("127.")):
        with socket.socket() as c:
            c.settimeout(2)
            assert c.connect_ex((a, server.port)) != 0, a
    with pytest.raises(PyafxError, match="loopback"):
        ViewServer(pyafx.loads(BOX), host="0.0.0.0")


def test_serves_only_the_client_files(server):
    root = server.url.split("?")[0]
    for name in STATIC_FILES:
        assert _get(root + "static/" + name)[0] == 200, name
    for path in ["static/../payload.py", "static/%2e%2e/server.py", "static/index.html",
                 "../pyafx/view/server.py", "static/", "api/nothing", "examples/ifs.bt"]:
        assert _get(root + path)[0] in (403, 404), path
    status, body = _get(root + "static/vendor/LICENSE-three.txt")
    assert b"MIT" in body and b"three.js authors" in body


def test_frame_is_binary_and_holds_the_box(server):
    status, data = _get(server.url.split("?")[0] + "api/frame?t=0")
    assert status == 200
    head, arrays = decode_payload(data)
    (mesh,) = head["meshes"]
    assert mesh["positions"]["dtype"] == "f32"
    pos = arrays[0]
    assert pos.shape == (36, 3)                           # 12 triangles, per corner
    np.testing.assert_allclose(pos.min(axis=0), [-1, -2, -3])
    np.testing.assert_allclose(pos.max(axis=0), [1, 2, 3])
    # numbers travel in the binary part: the JSON header holds descriptors, not coordinates
    n = int.from_bytes(data[8:12], "little")
    assert n < 2000 and len(data) - 12 - n >= 36 * 3 * 4 * 2
    assert _get(server.url.split("?")[0] + "api/frame?t=nan")[0] == 400
    assert _get(server.url.split("?")[0] + "api/frame?t=zz")[0] == 400


def test_frame_textures_are_pyafx_mip_levels():
    from PIL import Image

    from pyafx.drawables.texture import build_mip_pyramid

    scene = pyafx.load(EXAMPLES / "mixed_mesh_dibr.bt")
    head, _ = decode_payload(frame_payload(scene))
    (tex,) = head["textures"]
    shapes = [tuple(lv["shape"]) for lv in tex["levels"]]
    img = np.asarray(Image.open(EXAMPLES / "mt_checker.png"))
    want = [lv.shape[:2] + (4,) for lv in build_mip_pyramid(np.zeros(img.shape[:2] + (4,), np.float32))]
    assert shapes == want


def test_frame_at_time_follows_timed_commands():
    scene = pyafx.load(EXAMPLES / "morph_anim.bt")
    for t, w in [(0.5, [0, 0]), (1.5, [1, 0]), (2.5, [0.5, 0.5]), (3.5, [0, 1])]:
        head, _ = decode_payload(frame_payload(scene, t))
        assert head["morphs"][0]["weights"] == w, t
        assert head["animated"] is True


def test_morph_deltas_reproduce_morph_evaluate():
    """Client blending D(0) + Σ wᵢ Δᵢ (what viewer.js does) equals tessellating
    morph.evaluate at those weights, for the example's positions and colours."""
    scene = pyafx.load(EXAMPLES / "morph_anim.bt")
    head, _ = decode_payload(frame_payload(scene))
    data = frame_payload(scene)
    n = int.from_bytes(data[8:12], "little")
    bin_ = data[12 + n:]
    arr = lambda d: np.frombuffer(bin_[d["view"][0]:d["view"][0] + d["view"][1]], np.float32).reshape(d["shape"])
    (m,) = head["meshes"]
    w = np.array([0.3, 0.6], np.float32)
    pos = arr(m["positions"]) + sum(wi * arr(d["positions"]) for wi, d in zip(w, m["deltas"]))
    col = arr(m["colors"]) + sum(wi * arr(d["colors"]) for wi, d in zip(w, m["deltas"]))
    face = scene.find("FACE")
    ev = pyafx.morph.evaluate(face, w)
    pts = ev.get("baseShape") if ev.decl.name == "MorphShape" else ev
    coords = pts.get("geometry").get("coord").get("point")
    colors = pts.get("geometry").get("color").get("color")
    # the quad's corners as the tessellator orders them: the same set of points
    got = {tuple(np.round(p, 5)) for p in pos}
    assert got == {tuple(np.round(p, 5)) for p in coords}
    assert {tuple(np.round(c[:3], 5)) for c in col} == {tuple(np.round(c, 5)) for c in colors}


def test_view_command_serves_and_stops_on_ctrl_c():
    proc = subprocess.Popen([sys.executable, "-X", "faulthandler", "-m", "pyafx.cli.main", "view",
                             str(EXAMPLES / "ifs.bt"), "--no-browser"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=Path(__file__).resolve().parents[2])
    try:
        line = proc.stdout.readline()
        assert line.startswith("pyafx view: http://127.0.0.1:"), line
        url = line.split()[2]
        assert _get(url)[0] == 200
        status, data = _get(url + "api/frame?t=0")
        assert status == 200 and data[:7] == b"PYAFXV1"
        proc.send_signal(signal.SIGINT)
        try:
            out, err = proc.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGABRT)         # faulthandler: every thread's stack to stderr
            out, err = proc.communicate(timeout=30)
            raise AssertionError(f"pyafx view did not stop on SIGINT; its threads:\n{err[-6000:]}") from None
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "stopped" in out and "Traceback" not in err
    with pytest.raises(OSError):
        urllib.request.urlopen(url, timeout=2)


def test_view_command_bad_input_is_one_line(tmp_path):
    bad = tmp_path / "bad.wrl"
    bad.write_text("#VRML V2.0 utf8\nShape { geometry Box { size 1 } }")
    r = subprocess.run([sys.executable, "-m", "pyafx.cli.main", "view", str(bad), "--no-browser"],
                       capture_output=True, text=True, timeout=60, cwd=Path(__file__).resolve().parents[2])
    assert r.returncode == 1
    assert len(r.stderr.strip().splitlines()) == 1 and "bad.wrl" in r.stderr
    r = subprocess.run([sys.executable, "-m", "pyafx.cli.main", "view", str(EXAMPLES / "ifs.bt"), "--no-browser",
                        "--time", "nan"], capture_output=True, text=True, timeout=60,
                       cwd=Path(__file__).resolve().parents[2])
    assert r.returncode == 1 and "--time" in r.stderr


def test_repr_html_has_viewer_and_png_fallback():
    scene = pyafx.loads(BOX)
    html = scene._repr_html_()
    assert "<iframe" in html and "127.0.0.1" in html and "data:image/png;base64," in html


def test_frame_cache_is_bounded_in_bytes(monkeypatch):
    import pyafx.view.server as server

    monkeypatch.setattr(server, "FRAME_CACHE_BYTES", 1)
    srv = ViewServer(pyafx.loads(BOX))
    try:
        a = srv.frame(0.0)
        srv.frame(1.0)
        assert len(srv._cache) == 1 and srv.frame(0.0) == a     # rebuilt, same bytes
    finally:
        srv.stop()


def test_background_gradient_limit_is_the_shaders_and_warns():
    """payload.MAX_GRADIENT is the size of environment.js's uniform arrays; a longer
    gradient is cut to it with a warning (the frame is still sent)."""
    import re

    from pyafx.view import payload
    from pyafx.view.server import CLIENT_DIR

    js = (CLIENT_DIR / "environment.js").read_text()
    assert int(re.search(r"export const MAX_GRADIENT = (\d+);", js).group(1)) == payload.MAX_GRADIENT
    n = payload.MAX_GRADIENT + 8
    sky = " ".join(f"0 0 {i / n:.3f}," for i in range(n))
    angles = " ".join(f"{1.5 * (i + 1) / n:.4f}" for i in range(n - 1))
    scene = pyafx.loads(f"#VRML V2.0 utf8\nBackground {{ skyColor [{sky}] skyAngle [{angles}] }}\n"
                        "Shape { geometry Box { } }")
    head, _ = payload.decode_payload(payload.frame_payload(scene))
    spec = head["background_spec"]
    assert len(spec["sky_colors"]) == len(spec["sky_knots"]) == payload.MAX_GRADIENT
    assert spec["sky_colors"][5] == [0.0, 0.0, round(5 / n, 3)]
    assert any("skyColor has 40 colours" in w for w in head["warnings"])
