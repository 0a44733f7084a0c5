"""The viewer without WebGL2 (issue 27): the page says so and shows frames the server
renders with the CPU renderer, with orbit and time working. Headless Chromium with
WebGL turned off."""

from __future__ import annotations

import base64
import io
import tempfile
import time

import numpy as np
import pytest
from PIL import Image

import pyafx
from pyafx.examples import EXAMPLES_DIR
from pyafx.pipeline.prepare import choose_camera
from pyafx.view.server import ViewServer

from .conftest import CHROMIUM_FLAGS, _find

SIZE = (160, 120)


@pytest.fixture(scope="module")
def no_webgl_browser():
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        pytest.skip("selenium is not installed: browser tests skipped")
    chromium, driver = _find(["chromium", "chromium-browser", "google-chrome"]), _find(["chromedriver"])
    if not chromium or not driver:
        pytest.skip("no chromium / chromedriver on PATH: browser tests skipped")
    opts = webdriver.ChromeOptions()
    opts.binary_location = chromium
    flags = [f for f in CHROMIUM_FLAGS if "swiftshader" not in f] + ["--disable-webgl", "--disable-3d-apis"]
    for a in flags + [f"--user-data-dir={tempfile.mkdtemp(prefix='pyafx-chromium-')}"]:
        opts.add_argument(a)
    try:
        d = webdriver.Chrome(service=Service(driver), options=opts)
    except Exception as e:
        pytest.skip(f"chromium did not start ({type(e).__name__}): browser tests skipped")
    d.get("about:blank")
    assert not d.execute_script("return !!document.createElement('canvas').getContext('webgl2')")
    yield d
    d.quit()


def _frames(d) -> int:
    return int(d.execute_script("const i = document.getElementById('server-frame');"
                                "return i ? parseInt(i.dataset.frames || '0', 10) : 0;"))


def _wait_frames(d, n: int, timeout: float = 120.0) -> None:
    t0 = time.time()
    while _frames(d) < n:
        assert time.time() - t0 < timeout, d.find_element("id", "status").text
        time.sleep(0.2)


def _picture(d) -> np.ndarray:
    """The shown frame's pixels, read back through a 2D canvas (no WebGL needed)."""
    url = d.execute_async_script(
        "const done = arguments[0]; const i = document.getElementById('server-frame');"
        "i.decode().then(() => { const c = document.createElement('canvas');"
        "c.width = i.naturalWidth; c.height = i.naturalHeight; c.getContext('2d').drawImage(i, 0, 0);"
        "done(c.toDataURL('image/png')); });")
    return np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))).convert("RGBA"), np.int16)


def _same(shown, want):
    """Equal up to 8-bit rounding; RGB compared where opaque (a 2D canvas premultiplies,
    which rounds the colour of nearly transparent pixels away)."""
    assert np.abs(shown[..., 3] - want[..., 3]).max() <= 1
    opaque = want[..., 3] == 255
    assert opaque.mean() > 0.2 and np.abs(shown[opaque] - want[opaque]).max() <= 1


def test_without_webgl2_the_page_shows_server_frames_with_orbit_and_time(no_webgl_browser):
    d = no_webgl_browser
    scene = pyafx.load(EXAMPLES_DIR / "morph_anim.bt")
    srv = ViewServer(scene, 0).start()
    try:
        d.get(srv.url.split("?")[0] + f"?size={SIZE[0]}x{SIZE[1]}")
        _wait_frames(d, 1)
        status = d.find_element("id", "status").text
        assert "No WebGL2" in status and "rendered by the server" in status
        first = _picture(d)
        assert first.shape == (SIZE[1], SIZE[0], 4)
        # the frame is pyafx.render's picture from the default camera
        cpu = pyafx.render(scene, camera=choose_camera(scene, SIZE))
        want = (np.clip(np.asarray(cpu), 0, 1) * 255 + 0.5).astype(np.int16)
        _same(first, want)
        assert "nodes" in d.find_element("id", "info-body").text          # not stuck on "loading…"
        # time: the slider at 2.5 s shows the morph's later weights
        d.execute_script("const t = document.getElementById('time'); t.value = '2.5';"
                         "t.dispatchEvent(new Event('input'));")
        _wait_frames(d, 2)
        later = _picture(d)
        want_later = (np.clip(np.asarray(pyafx.render(scene, camera=choose_camera(scene, SIZE), time_s=2.5)),
                              0, 1) * 255 + 0.5).astype(np.int16)
        _same(later, want_later)
        assert np.abs(later - first).max() > 50
        # orbit: a drag moves the camera
        from selenium.webdriver.common.action_chains import ActionChains

        img = d.find_element("id", "server-frame")
        n = _frames(d)
        ActionChains(d).move_to_element(img).click_and_hold().move_by_offset(40, 10).release().perform()
        _wait_frames(d, n + 1)
        time.sleep(0.5)
        _wait_frames(d, _frames(d))
        orbited = _picture(d)
        assert np.abs(orbited - later).mean() > 2
    finally:
        srv.stop()


def test_the_picture_api_needs_the_token_and_checks_its_size():
    import urllib.error
    import urllib.request

    srv = ViewServer(pyafx.load(EXAMPLES_DIR / "ifs.bt"), 0).start()
    try:
        base = srv.url.split("?")[0]
        with urllib.request.urlopen(base + "api/picture.png?w=32&h=24") as r:
            img = Image.open(io.BytesIO(r.read()))
            assert img.format == "PNG" and img.size == (32, 24)
        bad = base.replace(srv.token, "x" * len(srv.token))
        with pytest.raises(urllib.error.HTTPError) as e:
            urllib.request.urlopen(bad + "api/picture.png?w=32&h=24")
        assert e.value.code == 403
        with pytest.raises(urllib.error.HTTPError) as e:
            urllib.request.urlopen(base + "api/picture.png?w=99999&h=24")
        assert e.value.code == 400
    finally:
        srv.stop()
