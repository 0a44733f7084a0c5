"""The viewer in a real headless Chromium, checked against pyafx's CPU renderer.

Every bundled example is shown at a fixed camera and time (set through the page's
``window.pyafx`` hook) and its screenshot is compared with :func:`pyafx.render` of the
same camera: meshes and MultiTexture PSNR >= 30 dB; DIBR silhouette IoU >= 0.98 and
PSNR >= 25 dB. The weight sliders and the time scrubber are driven as a user would
(``input`` events on the page's controls) and compared with ``morph.evaluate`` and
``render(time_s=t)``.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import pyafx
from pyafx.base.errors import RenderError
from pyafx.pipeline.animation import orbit_camera
from pyafx.pipeline.prepare import choose_camera
from pyafx.view.server import ViewServer

from .conftest import Page, psnr, quantise

EXAMPLES = Path(pyafx.__file__).resolve().parent / "examples"
SCENES = sorted(p.name for p in EXAMPLES.iterdir() if p.suffix in (".bt", ".x3dv", ".glb", ".mp4"))
SIZE = (128, 128)


def _camera_json(cam) -> dict:
    return {"position": list(map(float, cam.position)), "orientation": list(map(float, cam.orientation)),
            "fov": float(cam.fov_rad), "near": float(cam.near), "far": float(cam.far)}


def _cameras(scene):
    """The scene's own camera and one orbited 35° about the view centre (a fixed camera
    that no scene file names)."""
    cam = choose_camera(scene, SIZE)
    fwd = cam.rotation @ np.array([0.0, 0.0, -1.0])
    center = np.asarray(cam.position) + fwd * (cam.near + cam.far) / 2.5
    orbit = orbit_camera(cam, center, np.radians(35))
    return [cam, replace(orbit, near=cam.near * 0.5, far=cam.far * 1.5)]


def _is_dibr(scene) -> bool:
    return any(n.decl.name == "DepthImageV2" for n in scene.nodes())


@pytest.fixture(scope="module")
def pages(browser):
    """Open a scene's viewer page; the previous page's server stops then (one at a time)."""
    servers = []

    def open_(scene, size=SIZE, **kw):
        while servers:
            servers.pop().stop()
        srv = ViewServer(scene).start()
        servers.append(srv)
        return Page(browser, srv, size=size, **kw)

    yield open_
    for s in servers:
        s.stop()


#: ``pyafx.render`` keywords of the viewer's "EWA, pre-issue-14 rules" option
#: (payload.LEGACY_SPLAT): Zwicker's 1 px² convolution, no view weighting, no coverage alpha.
LEGACY_EWA = dict(lowpass_mode="convolve", lowpass_var_px2=1.0,
                  splat_options=dict(view_weight=0.0, edge_alpha=False))


def cpu_render(scene, **kw):
    """The CPU reference: :func:`pyafx.render` at its defaults (the viewer follows them)."""
    return pyafx.render(scene, **kw)


def _shot(page, cam, background):
    page.js(f"window.pyafx.setBackground({list(background)})")
    page.js(f"window.pyafx.setCameraRaw({_camera_json(cam)})")
    return page.pixels()


@pytest.mark.parametrize("name", SCENES)
def test_example_matches_cpu_render(pages, name):
    scene = pyafx.load(EXAMPLES / name)
    page = pages(scene)
    dibr = _is_dibr(scene)
    for k, cam in enumerate(_cameras(scene)):
        gpu = _shot(page, cam, (0, 0, 0, 1))
        cpu = quantise(cpu_render(scene, camera=cam, background=(0, 0, 0, 1)))
        p = psnr(gpu[..., :3], cpu[..., :3])
        assert p >= (25 if dibr else 30), f"{name} camera {k}: PSNR {p:.1f} dB"
        assert gpu[..., :3].max() > 0.1, f"{name} camera {k}: nothing drawn"
        if dibr:
            gpu_a = _shot(page, cam, (0, 0, 0, 0))[..., 3] > 0.5
            cpu_a = cpu_render(scene, camera=cam, background=(0, 0, 0, 0))[..., 3] > 0.5
            iou = (gpu_a & cpu_a).sum() / max((gpu_a | cpu_a).sum(), 1)
            assert iou >= 0.98, f"{name} camera {k}: silhouette IoU {iou:.3f}"
    assert page.console_errors() == []


@pytest.mark.parametrize("name", ["dibr_point_sphere.bt", "dibr_boxtexture_torus.bt"])
def test_basic_mode_matches_cpu_basic(pages, name):
    scene = pyafx.load(EXAMPLES / name)
    page = pages(scene, quality="basic")
    cam = _cameras(scene)[1]
    gpu = _shot(page, cam, (0, 0, 0, 1))
    cpu = quantise(cpu_render(scene, camera=cam, background=(0, 0, 0, 1), quality="basic"))
    assert psnr(gpu[..., :3], cpu[..., :3]) >= 25
    # the toggle: EWA differs from basic (smooth reconstruction vs opaque discs)
    page.js("(() => { const q = document.getElementById('quality'); q.value = 'ewa';"
            " q.dispatchEvent(new Event('change')); })()")
    ewa = _shot(page, cam, (0, 0, 0, 1))
    ewa_cpu = quantise(cpu_render(scene, camera=cam, background=(0, 0, 0, 1)))
    assert psnr(ewa[..., :3], ewa_cpu[..., :3]) >= 25
    assert psnr(ewa[..., :3], gpu[..., :3]) < psnr(ewa[..., :3], ewa_cpu[..., :3])
    # the old EWA rules stay reachable as an option: as the CPU renderer's old settings
    page.js("(() => { const q = document.getElementById('quality'); q.value = 'ewa-legacy';"
            " q.dispatchEvent(new Event('change')); })()")
    old = _shot(page, cam, (0, 0, 0, 1))
    old_cpu = quantise(cpu_render(scene, camera=cam, background=(0, 0, 0, 1), **LEGACY_EWA))
    assert psnr(old[..., :3], old_cpu[..., :3]) >= 40
    assert psnr(old[..., :3], ewa_cpu[..., :3]) < 30          # the rules do differ


def _slide(page, element_js: str, value: float):
    page.js(f"(() => {{ const el = {element_js}; el.value = '{value}';"
            f" el.dispatchEvent(new Event('input')); }})()")
    page.call("window.pyafx.idle()")


@pytest.mark.parametrize("blend", ["client", "server"])
def test_weight_sliders_follow_morph_evaluate(pages, monkeypatch, blend):
    """Client blending (morph-target deltas) and, for MorphShapes the client cannot blend
    (here: forced by a zero target limit), server blending through ``weights=``."""
    import pyafx.view.payload as payload

    if blend == "server":
        monkeypatch.setattr(payload, "MAX_CLIENT_TARGETS", 0)
    path = EXAMPLES / "morph_anim.bt"
    scene = pyafx.load(path)
    page = pages(scene)
    assert page.js("window.pyafx.frame.morphs[0].client") is (blend == "client")
    cam = _cameras(scene)[1]
    shots = []
    for w in ([0.3, 0.6], [1.0, 0.0]):
        for i, wi in enumerate(w):
            _slide(page, f"document.querySelector('input[data-morph=\"FACE\"][data-i=\"{i}\"]')", wi)
        gpu = _shot(page, cam, (0, 0, 0, 1))
        ref = pyafx.load(path)               # the scene with these weights, no timeline
        ref.commands.clear()
        ref.find("FACE").set("weights", np.asarray(w, np.float32))
        cpu = quantise(cpu_render(ref, camera=cam, background=(0, 0, 0, 1)))
        assert psnr(gpu[..., :3], cpu[..., :3]) >= 30, w
        shots.append(cpu)
    assert psnr(shots[0], shots[1]) < 25          # the two weights give different pictures
    assert page.console_errors() == []


def test_scrubber_matches_render_at_time(pages):
    scene = pyafx.load(EXAMPLES / "morph_anim.bt")
    page = pages(scene)
    cam = _cameras(scene)[0]
    images = []
    for t in (0.5, 1.5, 2.5, 3.5):
        _slide(page, "document.getElementById('time')", t)
        assert abs(page.js("window.pyafx.frame.time_s") - t) < 1e-6
        gpu = _shot(page, cam, (0, 0, 0, 1))
        cpu = quantise(cpu_render(scene, camera=cam, time_s=t, background=(0, 0, 0, 1)))
        assert psnr(gpu[..., :3], cpu[..., :3]) >= 30, t
        images.append(cpu)
    assert psnr(images[0], images[-1]) < 25        # the scene does change over time
    assert page.console_errors() == []


def test_viewpoints_listed_and_selectable(pages):
    scene = pyafx.load(EXAMPLES / "mixed_mesh_dibr.bt")
    page = pages(scene)
    names = page.js("[...document.querySelectorAll('#viewpoints option')].map(o => o.textContent)")
    assert len(names) == 1 + sum(n.decl.name == "Viewpoint" for n in scene.nodes())
    page.js("(() => { const s = document.getElementById('viewpoints'); s.value = '0';"
            " s.dispatchEvent(new Event('change')); })()")
    page.js("window.pyafx.setBackground([0, 0, 0, 1])")
    gpu = page.pixels()
    cpu = quantise(cpu_render(scene, size=SIZE, background=(0, 0, 0, 1)))   # first Viewpoint
    assert psnr(gpu[..., :3], cpu[..., :3]) >= 25


@pytest.mark.filterwarnings("ignore:ImageTexture")
def test_info_panel_lists_afx_nodes_and_warnings(pages, tmp_path):
    src = (EXAMPLES / "ifs.bt").read_text().replace(
        "Group {", 'Group { children [ Shape { appearance Appearance { texture ImageTexture '
                   '{ url ["missing.png"] } } geometry Box { } } ] }\nGroup {', 1)
    f = tmp_path / "warn.bt"
    f.write_text(src)
    scene = pyafx.load(f)
    page = pages(scene)
    page.d.implicitly_wait(0)
    text = page.js("document.getElementById('info-body').textContent")
    for _ in range(50):
        if "loading" not in text:
            break
        text = page.js("document.getElementById('info-body').textContent")
    assert "missing.png" in text
    morph_page = pages(pyafx.load(EXAMPLES / "morph_anim.bt"))
    text = morph_page.js("document.getElementById('info-body').textContent")
    for _ in range(50):
        if "AFX nodes" in text:
            break
        text = morph_page.js("document.getElementById('info-body').textContent")
    assert "MorphShape FACE: " in text and "morphID 7" in text and "targets 2" in text
    assert "MorphShape 1" in text                    # the node counts


LIGHTS_SCENE = """#VRML V2.0 utf8
NavigationInfo { headlight FALSE }
PointLight { location 2 2 3 color 1 0.9 0.8 intensity 0.8 ambientIntensity 0.2 attenuation 1 0.1 0 }
SpotLight { location -2 3 4 direction 0.4 -0.6 -0.8 cutOffAngle 0.6 beamWidth 0.3 color 0.6 0.8 1 }
DirectionalLight { direction 0 -1 -0.3 intensity 0.3 }
Transform { translation -1.2 0 0 children Shape {
  appearance Appearance { material Material { diffuseColor 0.8 0.3 0.2 specularColor 0.9 0.9 0.9
    shininess 0.4 emissiveColor 0.05 0 0 } }
  geometry Sphere { radius 0.9 } } }
Transform { translation 1.2 0 0 children Shape {
  appearance Appearance { material Material { diffuseColor 0.2 0.5 0.9 transparency 0.4 } }
  geometry Box { size 1.4 1.4 1.4 } } }
Shape { appearance Appearance { material Material { diffuseColor 0.9 0.9 0.9 } }
  geometry IndexedFaceSet { coord Coordinate { point [-4 -1 -3, 4 -1 -3, 4 -1 3, -4 -1 3] }
    coordIndex [0 3 2 1 -1] solid FALSE } }
Shape { appearance Appearance { material Material { emissiveColor 1 1 0 } }
  geometry IndexedLineSet { coord Coordinate { point [-3 1.5 0, 3 1.5 0, 0 -1 1] } coordIndex [0 1 2 -1] } }
Shape { geometry PointSet { coord Coordinate { point [-2 -0.5 1.5, 2 -0.5 1.5, 0 1.8 0.5] }
  color Color { color [1 0 0, 0 1 0, 0 0 1] } } }
Group { children [
  DirectionalLight { direction -1 0 -1 color 1 0 0 intensity 1 }
  Transform { translation 0 -0.4 1.5 children Shape {
    appearance Appearance { material Material { diffuseColor 1 1 1 } } geometry Box { size 0.5 0.5 0.5 } } } ] }
"""


def test_point_spot_lights_specular_transparency_lines_points(pages, tmp_path):
    """VRML97 lighting beyond the examples' directional lights: point light with
    attenuation, spot light with beam and cut-off, specular highlights, emission,
    a transparent mesh over an opaque one, two-sided geometry, lines and points, and a
    red DirectionalLight that lights only its own group's box (VRML97 scoping)."""
    f = tmp_path / "lights.wrl"
    f.write_text(LIGHTS_SCENE)
    scene = pyafx.load(f)
    page = pages(scene)
    for k, cam in enumerate(_cameras(scene)):
        gpu = _shot(page, cam, (0, 0, 0, 1))
        cpu = quantise(cpu_render(scene, camera=cam, background=(0, 0, 0, 1)))
        assert psnr(gpu[..., :3], cpu[..., :3]) >= 30, k
    assert page.console_errors() == []


def _testdata_scenes():
    from ..conftest import TESTDATA

    paths = sorted((TESTDATA / "gpac-bt").glob("*.bt")) + sorted((TESTDATA / "x3d-multitexture").glob("*.x3dv"))
    paths += sorted(TESTDATA.glob("gltf-morph/*/glTF*/*.gltf"))
    # GPAC's re-written copies are the same scenes; dibr_point is invalid (tests/test_render_testdata.py)
    return [p for p in paths if ".gpac-written" not in p.name and not p.name.startswith("dibr_point")]


@pytest.mark.usefixtures("testdata")
@pytest.mark.filterwarnings("ignore::UserWarning")
def test_testdata_scenes_match_cpu_render(pages):
    """`pyafx view` on every scene of the shared test data (GPAC BT, X3D MultiTexture,
    glTF morph samples), at each scene's own camera."""
    scenes = _testdata_scenes()
    assert len(scenes) >= 10
    size = (192, 192)   # the X3D samples' fine patterns alias at smaller sizes (GPU and CPU differently)
    for path in scenes:
        scene = pyafx.load(path)
        page = pages(scene, size=size)
        cam = choose_camera(scene, size)
        if path.name == "dibr_simple.bt":
            # its images are missing: render refuses an empty picture; the viewer shows
            # nothing and lists the warning
            with pytest.raises(RenderError, match="tex.png"):
                cpu_render(scene, camera=cam)
            assert not (_shot(page, cam, (0, 0, 0, 0))[..., 3] > 0).any()
            assert any("tex.png" in w for w in page.js("window.pyafx.frame.warnings"))
            continue
        text = [n for n in scene.nodes() if n.decl.name == "Shape" and n.get("geometry") is not None
                and n.get("geometry").decl.name == "Text"]
        if text:
            # glyph meshes are sub-pixel triangles here, which GL's and pyafx's raster rules
            # cover differently (modes_blend.x3dv: 22.9 dB with, 58 dB without its labels):
            # the labels must appear in the same places; the rest is compared without them
            full_gpu = _shot(page, cam, (0, 0, 0, 1))
            full_cpu = quantise(cpu_render(scene, camera=cam, background=(0, 0, 0, 1)))
            for n in text:
                n.set("geometry", None)
            page = pages(scene, size=size)
            plain_gpu = _shot(page, cam, (0, 0, 0, 1))
            plain_cpu = quantise(cpu_render(scene, camera=cam, background=(0, 0, 0, 1)))
            g = np.abs(full_gpu - plain_gpu)[..., :3].max(axis=2) > 0.1
            c = np.abs(full_cpu - plain_cpu)[..., :3].max(axis=2) > 0.1
            near = lambda m: m | np.roll(m, 1, 0) | np.roll(m, -1, 0) | np.roll(m, 1, 1) | np.roll(m, -1, 1)
            assert c.sum() > 20 and (g & near(c)).sum() >= 0.8 * g.sum() and (c & near(g)).sum() >= 0.8 * c.sum(), \
                f"{path.name}: labels drawn elsewhere"
        gpu = _shot(page, cam, (0, 0, 0, 1))
        cpu = quantise(cpu_render(scene, camera=cam, background=(0, 0, 0, 1)))
        p = psnr(gpu[..., :3], cpu[..., :3])
        assert p >= (25 if _is_dibr(scene) else 30), f"{path.name}: PSNR {p:.1f} dB"
        # coverage: what is drawn where (also for black-on-black scenes such as multitex.bt)
        gpu_a = _shot(page, cam, (0, 0, 0, 0))[..., 3] > 0.5
        cpu_a = cpu_render(scene, camera=cam, background=(0, 0, 0, 0))[..., 3] > 0.5
        iou = (gpu_a & cpu_a).sum() / max((gpu_a | cpu_a).sum(), 1)
        assert cpu_a.any() and iou >= 0.98, f"{path.name}: coverage IoU {iou:.3f}"
        errs = [e for e in page.console_errors() if "favicon" not in e["message"]]
        assert errs == [], path.name


def test_orbit_drag_then_matches_cpu_at_the_new_camera(pages):
    """Dragging on the canvas orbits the view (OrbitControls); the picture is still the
    CPU renderer's at the camera the page reports."""
    from selenium.webdriver.common.action_chains import ActionChains

    from pyafx.draw.camera import Camera

    scene = pyafx.load(EXAMPLES / "mixed_mesh_dibr.bt")
    page = pages(scene)
    before = page.js("window.pyafx.getCamera()")
    canvas = page.d.find_element("id", "view")
    ActionChains(page.d).move_to_element(canvas).click_and_hold().move_by_offset(40, 15).release().perform()
    after = page.js("window.pyafx.getCamera()")
    assert np.linalg.norm(np.subtract(after["position"], before["position"])) > 0.1
    cam = Camera(position=tuple(after["position"]), orientation=tuple(after["orientation"]),
                 fov_rad=after["fov"], near=after["near"], far=after["far"],
                 width_px=SIZE[0], height_px=SIZE[1])
    page.js("window.pyafx.setBackground([0, 0, 0, 1])")
    gpu = page.pixels()
    cpu = quantise(cpu_render(scene, camera=cam, background=(0, 0, 0, 1)))
    assert psnr(gpu[..., :3], cpu[..., :3]) >= 25


def test_play_advances_time(pages):
    scene = pyafx.load(EXAMPLES / "morph_anim.bt")
    page = pages(scene)
    t0 = page.js("window.pyafx.frame.time_s")
    page.d.find_element("id", "play").click()
    import time

    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and page.js("window.pyafx.frame.time_s") == t0:
        time.sleep(0.2)
    page.d.find_element("id", "play").click()         # pause
    page.call("window.pyafx.idle()")
    t1 = page.js("window.pyafx.frame.time_s")
    assert 0 < t1 - t0 < 30
    assert abs(float(page.js("document.getElementById('time').value")) - t1) < 1e-9
    assert page.console_errors() == []


def test_screenshot_png_is_the_rendered_frame(pages):
    import base64
    import io

    from PIL import Image

    scene = pyafx.load(EXAMPLES / "multitexture_modes.bt")
    page = pages(scene)
    page.js("window.pyafx.setBackground([0, 0, 0, 1])")
    url = page.js("window.pyafx.screenshotDataURL()")
    assert url.startswith("data:image/png;base64,")
    png = np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))).convert("RGBA"))
    assert png.shape == (SIZE[1], SIZE[0], 4)
    cpu = quantise(cpu_render(scene, size=SIZE, background=(0, 0, 0, 1)))
    assert psnr(png[..., :3] / 255.0, cpu[..., :3]) >= 30


GRADIENT_SCENE = """#VRML V2.0 utf8
Viewpoint { position 0 0.5 6 orientation 1 0 0 0.25 fieldOfView 1.2 }
Transform { rotation 0 0 1 0.3 children Background {
  skyColor [0 0 0.6, 0.2 0.5 1, 0.9 0.9 1] skyAngle [0.9 1.6]
  groundColor [0.1 0.05 0, 0.3 0.25 0.1, 0.6 0.5 0.3] groundAngle [0.8 1.45] } }
Shape { appearance Appearance { material Material { diffuseColor 0.8 0.3 0.2 } } geometry Sphere { } }
"""

FOG_SCENE = """#VRML V2.0 utf8
Background { skyColor [0.7 0.7 0.8] }
Fog { color 0.7 0.7 0.8 visibilityRange 14 fogType "%s" }
Viewpoint { position 0 1 4 orientation 1 0 0 -0.2 }
%s
"""


def _scene_background_shot(page, cam):
    page.js("window.pyafx.setBackground(null)")          # the scene's own Background
    page.js(f"window.pyafx.setCameraRaw({_camera_json(cam)})")
    return page.pixels()


def test_background_gradients_match_cpu(pages, tmp_path):
    """Sky and ground gradients (render/background.py) in a rotated frame, behind a mesh."""
    f = tmp_path / "gradient.wrl"
    f.write_text(GRADIENT_SCENE)
    scene = pyafx.load(f)
    page = pages(scene)
    for k, cam in enumerate(_cameras(scene)):
        gpu = _scene_background_shot(page, cam)
        cpu = quantise(cpu_render(scene, camera=cam))
        p = psnr(gpu[..., :3], cpu[..., :3])
        assert p >= 30, f"camera {k}: PSNR {p:.1f} dB"
        # a gradient, not one colour: the sky's top and the ground differ
        assert np.abs(gpu[2, 64, :3] - gpu[-3, 64, :3]).max() > 0.2
    assert page.console_errors() == []


def test_background_panorama_matches_cpu(pages, tmp_path):
    """The six panorama images (nearest texel, VRML97 face orientation) over the sky."""
    from PIL import Image

    rng = np.random.default_rng(5)
    urls = []
    for name in ("front", "back", "left", "right", "top", "bottom"):
        img = (rng.random((6, 8, 3)) * 255).astype(np.uint8)
        img[0, :] = 255                                  # the top row marks "up" on every face
        Image.fromarray(img).save(tmp_path / f"{name}.png")
        urls.append(f'{name}Url "{name}.png"')
    f = tmp_path / "panorama.wrl"
    f.write_text("#VRML V2.0 utf8\nViewpoint { position 0 0 0 orientation 0.3 1 0.1 0.7 fieldOfView 1.5 }\n"
                 "Background { skyColor [0 0 0] " + " ".join(urls) + " }\n"
                 "Shape { geometry Box { size 0.1 0.1 0.1 } }\n")
    scene = pyafx.load(f)
    page = pages(scene)
    cam = choose_camera(scene, SIZE)
    for k, c in enumerate([cam, replace(cam, orientation=(1.0, 0.2, 0.0, 1.2)),
                           replace(cam, orientation=(1.0, 0.0, 0.0, -1.3))]):
        gpu = _scene_background_shot(page, c)
        cpu = quantise(cpu_render(scene, camera=c))
        p = psnr(gpu[..., :3], cpu[..., :3])
        assert p >= 30, f"view {k}: PSNR {p:.1f} dB"
    assert page.console_errors() == []


@pytest.mark.parametrize("fog_type", ["LINEAR", "EXPONENTIAL"])
def test_fog_matches_cpu(pages, tmp_path, fog_type):
    """VRML Fog by eye distance over meshes and a DIBR object (render/fog.py); the
    background is not fogged."""
    import shutil

    boxes = "\n".join(f"Transform {{ translation {x} 0 {-z} children Shape {{ appearance Appearance "
                      f"{{ material Material {{ diffuseColor 0.9 0.2 0.1 }} }} geometry Box {{ }} }} }}"
                      for x, z in ((-2, 0), (0, 4), (2, 9)))
    dibr = (EXAMPLES / "dibr_point_sphere.bt").read_text()
    for png in EXAMPLES.glob("sphere_*.png"):
        shutil.copy(png, tmp_path / png.name)
    text = FOG_SCENE % (fog_type, boxes) + "Transform { translation 0 1.6 -2 children [\n" \
        + dibr[dibr.index("Group {"):] + "\n] }\n"
    (tmp_path / "fog.bt").write_text(text)
    (tmp_path / "nofog.bt").write_text(text.replace("Fog {", "WorldInfo { info [] } #"))
    scene = pyafx.load(tmp_path / "fog.bt")
    assert _is_dibr(scene)
    page = pages(scene)
    cam = choose_camera(scene, SIZE)
    gpu = _scene_background_shot(page, cam)
    cpu = quantise(cpu_render(scene, camera=cam))
    p = psnr(gpu[..., :3], cpu[..., :3])
    assert p >= 30, f"PSNR {p:.1f} dB"
    clear = quantise(cpu_render(pyafx.load(tmp_path / "nofog.bt"), camera=cam))
    assert psnr(clear[..., :3], cpu[..., :3]) < 25          # the fog does show
    assert page.console_errors() == []


#: Every scene file kind of tests/data that pyafx reads.
SCENE_SUFFIXES = (".bt", ".x3d", ".x3dv", ".xmt", ".wrl", ".gltf", ".glb", ".mp4")


def _frame_key(data: bytes) -> tuple[str, dict]:
    """The frame less its warnings (which name the file) as a key (equal keys, equal
    pictures), and its header."""
    import hashlib
    import json
    import struct

    (n,) = struct.unpack_from("<I", data, 8)
    head = json.loads(data[12:12 + n])
    head.pop("warnings")
    return hashlib.sha1(json.dumps(head, sort_keys=True).encode() + data[12 + n:]).hexdigest(), head


#: The least PSNR (dB) of a testdata file's frame against ``pyafx render`` at 48²: the
#: neighbouring tests hold the examples to 30 dB at larger sizes; at 48² the edge
#: pixels, where GL's raster rules and pyafx's differ, weigh more.
PSNR_EVERY_FILE = 22


@pytest.mark.usefixtures("testdata")
@pytest.mark.filterwarnings("ignore::UserWarning")
def test_every_testdata_file_in_the_viewer(pages):
    """`pyafx view` on every scene file of tests/data (BT, XMT, X3D/X3DV, glTF, the BIFS
    MP4s) beyond those compared pixel by pixel above: the frame is drawn (pixels
    covered exactly when it holds something to draw), matches ``pyafx render`` (PSNR
    at least :data:`PSNR_EVERY_FILE`, silhouette IoU 0.9, 0.8 with Text), with no console errors; a scene
    that ``pyafx render`` refuses is refused with render's own error, which the page
    shows. Files whose frames are byte-equal (a BT, its GPAC rewrite and its MP4
    encoding) are shown once."""
    from pyafx.base.errors import PyafxError
    from pyafx.view.payload import frame_payload

    from ..conftest import TESTDATA

    compared = set(_testdata_scenes())
    # (tests/data/vrml1: hand-made VRML 1.0 files with their own pixel tests; at 48² the
    # lower quads' top edge of per_face.wrl lies 0.01 px from row 38's centre, which the GPU
    # and the CPU round to opposite sides: one row of 46 saturated pixels, 21.8 dB)
    files = sorted(p for p in TESTDATA.rglob("*") if p.suffix.lower() in SCENE_SUFFIXES and p not in compared
                   and "vrml1" not in p.parts and "bad" not in p.relative_to(TESTDATA).parts)
    assert sum(p.suffix == ".mp4" for p in files) >= 30 and any(p.suffix == ".x3d" for p in files)
    size = (48, 48)
    shown, refused_pages, unreadable, messages = {}, 0, [], set()
    scores: list = []
    for path in files:
        try:
            scene = pyafx.load(path)
        except PyafxError as e:           # the CLI prints this one line (tests/view/test_server.py)
            unreadable.append(f"{path.name}: {e}")
            continue
        try:
            key, head = _frame_key(frame_payload(scene, 0.0))
        except PyafxError as e:
            rule = str(e).split(": ", 1)[-1]
            if rule in messages:          # (the same rule broken in another file)
                continue
            messages.add(rule)
            with pytest.raises(PyafxError) as r:
                cpu_render(scene, size=size)
            assert str(r.value) == str(e), path.name           # the viewer refuses as render does
            if refused_pages < 2:
                refused_pages += 1
                page = pages(scene, size=size, refused=True)
                assert str(e).splitlines()[0][:60] in page.js("document.getElementById('status').textContent")
            continue
        if key in shown:
            continue
        shown[key] = path
        page = pages(scene, size=size)
        cam = choose_camera(scene, size)
        gpu = _shot(page, cam, (0, 0, 0, 0))[..., 3] > 0
        something = any(head[k] for k in ("meshes", "lines", "points", "surfels"))
        assert gpu.any() == something, f"{path}: {gpu.sum()} px drawn"
        if something:
            # and what is drawn is what `pyafx render` draws (as the test above, on black;
            # Text glyphs are sub-pixel triangles at this size, compared by coverage only)
            shot = _shot(page, cam, (0, 0, 0, 1))
            cpu = quantise(cpu_render(scene, camera=cam, background=(0, 0, 0, 1)))
            cpu_drawn = quantise(cpu_render(scene, camera=cam, background=(0, 0, 0, 0)))[..., 3] > 0
            iou = (gpu & cpu_drawn).sum() / max((gpu | cpu_drawn).sum(), 1)
            has_text = any(n.decl.name == "Text" for n in scene.nodes())
            scores.append((psnr(shot[..., :3], cpu[..., :3]) if not has_text else None, iou,
                           0.8 if has_text else 0.9, path.name))
        errs = [e for e in page.console_errors() if "favicon" not in e["message"]]
        assert errs == [], f"{path}: {errs}"
    # GPAC's rewrite od_url.gpac.bt uses BT's RAP command, which pyafx does not read
    assert len(unreadable) <= 1, unreadable
    assert len(shown) >= 20
    # Text: glyph coverage differs at 48² (modes_blend.x3d: IoU 0.86, every other file ≥ 0.9)
    low = [(p, iou, name) for p, iou, least, name in scores
           if (p is not None and p < PSNR_EVERY_FILE) or iou < least]
    assert not low, low


@pytest.mark.parametrize("quality", ["ewa", "basic"])
def test_lit_dibr_matches_cpu(pages, tmp_path, quality):
    """A DepthImageV2 marked as storing albedo (``dibr make``'s LIT rule) is lit through
    its normals by every light and the headlight, as ``pyafx render`` does by default."""
    import shutil

    from pyafx.dibr.encode import LIT, lighting_info

    text = (EXAMPLES / "dibr_point_sphere.bt").read_text()
    assert text.count("WorldInfo {") == 1
    text = text.replace("WorldInfo {", f'PointLight {{ location 3 2 4 color 1 0.8 0.6 }}\n'
                        f'DirectionalLight {{ direction -1 -0.5 -0.2 color 0.3 0.5 1 intensity 0.7 }}\n'
                        f'WorldInfo {{ info ["{lighting_info(LIT)}"]', 1)
    for png in EXAMPLES.glob("sphere_*.png"):
        shutil.copy(png, tmp_path / png.name)
    (tmp_path / "lit.bt").write_text(text)
    scene = pyafx.load(tmp_path / "lit.bt")
    page = pages(scene, quality=quality)
    assert page.js("window.pyafx.frame.dibr_lighting") is not None
    for k, cam in enumerate(_cameras(scene)):
        gpu = _shot(page, cam, (0, 0, 0, 1))
        cpu = quantise(cpu_render(scene, camera=cam, background=(0, 0, 0, 1), quality=quality))
        p = psnr(gpu[..., :3], cpu[..., :3])
        # basic mode's discs tie with the CPU's at a few pixel centres (unlit too: 25.9 dB
        # here), so it is held to the DIBR bound less 3 dB and to agreeing almost everywhere
        assert p >= (25 if quality == "ewa" else 22), f"camera {k}: PSNR {p:.1f} dB"
        err = np.abs(gpu - cpu)[..., :3].max(axis=2)[cpu[..., :3].max(axis=2) > 0]
        assert np.mean(err <= 2 / 255) >= 0.9, f"camera {k}: {np.mean(err <= 2 / 255):.3f} of pixels agree"
        unlit = quantise(cpu_render(scene, camera=cam, background=(0, 0, 0, 1), quality=quality,
                                    dibr_lighting=False))
        assert psnr(unlit[..., :3], cpu[..., :3]) < 25            # the lights do change it
        assert psnr(gpu[..., :3], unlit[..., :3]) < p - 3        # and the viewer lights it so
    assert page.console_errors() == []
