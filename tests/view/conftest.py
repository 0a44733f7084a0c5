"""A real headless Chromium for the viewer tests (Debian's chromium + chromium-driver,
driven by Selenium), one browser for the session; skipped with a message where none
can be had (.ci/run installs the packages when apt is available)."""

from __future__ import annotations

import base64
import shutil
import tempfile

import numpy as np
import pytest

#: Chromium flags: headless, software WebGL2 (SwiftShader), and quiet on a closed network.
CHROMIUM_FLAGS = [
    "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--disable-default-apps", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--window-size=900,700",
]


def _find(names):
    for n in names:
        p = shutil.which(n)
        if p:
            return p
    return None


def start_browser():
    """A Selenium Chrome driver on Debian's chromium, or ``pytest.skip`` saying why not."""
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        pytest.skip("selenium is not installed (pip install selenium): browser tests skipped")
    chromium = _find(["chromium", "chromium-browser", "google-chrome"])
    driver = _find(["chromedriver"])
    if not chromium or not driver:
        pytest.skip("no chromium / chromedriver on PATH (apt-get install chromium chromium-driver): "
                    "browser tests skipped")
    opts = webdriver.ChromeOptions()
    opts.binary_location = chromium
    for a in CHROMIUM_FLAGS + [f"--user-data-dir={tempfile.mkdtemp(prefix='pyafx-chromium-')}"]:
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    try:
        d = webdriver.Chrome(service=Service(driver), options=opts)
    except Exception as e:   # a browser that cannot start is an unavailable tool here
        pytest.skip(f"chromium did not start ({type(e).__name__}: {str(e).splitlines()[0]}): "
                    "browser tests skipped")
    d.set_script_timeout(120)
    d.get("about:blank")
    ok = d.execute_script("const g = document.createElement('canvas').getContext('webgl2');"
                          "return !!g && !!g.getExtension('EXT_color_buffer_float');")
    if not ok:
        d.quit()
        pytest.skip("this chromium has no WebGL2 with float render targets: browser tests skipped")
    return d


@pytest.fixture(scope="session")
def browser():
    """One browser for all the viewer tests (a start costs about a second)."""
    d = start_browser()
    yield d
    d.quit()


class Page:
    """The viewer page of one server in the browser, driven through ``window.pyafx``."""

    def __init__(self, driver, server, size=(128, 128), quality="ewa", refused=False):
        self.d = driver
        self.server = server
        driver.get_log("browser")          # drop what earlier pages logged
        driver.get(server.url + f"?size={size[0]}x{size[1]}&quality={quality}")
        # refused: the first frame is expected to fail (the page shows the error)
        r = self.call("window.pyafx.ready" + (".then(() => { throw 'drawn'; }, () => null)" if refused else ""))
        assert r is None or r == "ok", r

    def call(self, expr: str):
        """Await a JS promise expression; raise on rejection."""
        r = self.d.execute_async_script(
            "const cb = arguments[arguments.length - 1];"
            f"Promise.resolve({expr}).then(() => cb('ok'), e => cb('ERR ' + e));")
        if isinstance(r, str) and r.startswith("ERR"):
            raise AssertionError(r)
        return r

    def js(self, expr: str):
        return self.d.execute_script(f"return {expr};")

    def pixels(self) -> np.ndarray:
        """(H, W, 4) float32 straight RGBA in [0, 1], row 0 at the top."""
        p = self.js("window.pyafx.pixels(false)")
        img = np.frombuffer(base64.b64decode(p["b64"]), np.uint8).reshape(p["height"], p["width"], 4)
        return img.astype(np.float32) / 255.0

    def console_errors(self) -> list:
        logs = [e for e in self.d.get_log("browser") if e["level"] == "SEVERE"]
        return logs + [{"message": m} for m in self.js("window.pyafx.errors")]


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    """PSNR (dB) of two images in [0, 1], over every channel given."""
    mse = float(np.mean((np.asarray(a, np.float64) - np.asarray(b, np.float64)) ** 2))
    return float("inf") if mse == 0 else 10 * np.log10(1.0 / mse)


def quantise(img: np.ndarray) -> np.ndarray:
    """As an 8-bit PNG stores it (the browser's readback is RGBA8)."""
    return np.round(np.clip(img, 0, 1) * 255) / 255
