"""The viewer's frame: the scene at time t as one binary message for the browser.

Layout (glTF-binary-like, little endian)::

    b"PYAFXV1\\0" | u32 json_length | json (utf-8, padded with spaces to 4 bytes) | binary

The JSON header describes every object; each array in it is ``{"view": [offset,
length], "dtype": "f32"|"u8", "shape": [...]}`` pointing into the binary part
(offsets 4-byte aligned), so geometry and texels travel as typed arrays, never as
JSON numbers.

The drawables come from the renderer's own scene → drawables path (one function,
:func:`_prepare`, so that the switch to ``pyafx.pipeline.prepare`` is one edit), which keeps
the browser's picture and ``pyafx render``'s picture built from the same arrays.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass, field

import numpy as np

from pyafx.drawables import Surfels, TriangleMesh
from pyafx.draw.framebuffer import DEFAULT_MAX_PIXELS
from pyafx.scene.node import Node
from pyafx.scene.scene import Scene

MAGIC = b"PYAFXV1\0"

#: Most colours of one Background gradient the viewer draws (environment.js MAX_GRADIENT).
MAX_GRADIENT = 32

#: MorphShapes with more targets than this are blended by the server, not the client.
MAX_CLIENT_TARGETS = 64


class _Buffer:
    """Collects arrays into one binary blob and returns their JSON descriptors."""

    _CODES = {np.dtype(np.float32): "f32", np.dtype(np.uint8): "u8", np.dtype(np.int32): "i32"}

    def __init__(self) -> None:
        self.parts: list[bytes] = []
        self.size = 0

    def add(self, arr: np.ndarray) -> dict:
        a = np.ascontiguousarray(arr)
        if a.dtype not in self._CODES:
            a = a.astype(np.float32)
        raw = a.tobytes()
        off = self.size
        pad = (-len(raw)) % 4
        self.parts.append(raw + b"\0" * pad)
        self.size += len(raw) + pad
        return {"view": [off, len(raw)], "dtype": self._CODES[a.dtype], "shape": list(a.shape)}


@dataclass
class Prepared:
    """What the viewer draws at one time (world space), from :func:`_prepare`."""

    meshes: list = field(default_factory=list)      # (TriangleMesh, morph_key or None, light indices)
    lines: list = field(default_factory=list)
    points: list = field(default_factory=list)
    surfels: list = field(default_factory=list)     # Surfels per DIBR object
    camera: object = None                           # render.camera.Camera
    lights: list = field(default_factory=list)
    headlight: bool = True
    background: tuple | None = None
    background_spec: object = None                  # render.background.BackgroundSpec
    fog: tuple | None = None                        # (rgb, visibility_range, fog_type)
    viewpoints: list = field(default_factory=list)  # (name, Camera)
    morphs: list = field(default_factory=list)      # dicts, see _morph_entry
    warnings: list = field(default_factory=list)
    bounds: tuple | None = None


def _prepare(scene: Scene, time_s: float, *, allow_outside: bool = False,
             weights: dict | None = None, size=(512, 512)) -> Prepared:
    """The scene at ``time_s`` → drawables, lights, cameras (the one place that reads nodes).

    ``weights`` maps a MorphShape's DEF name (or ``#k``, its order of appearance) to
    weights that replace the scene's at t (the client's sliders, server-blended).
    """
    from pyafx.morph import evaluate
    from pyafx.pipeline import prepare as rs
    from pyafx.scene.timeline import scene_at
    from pyafx.scene.traverse import walk

    state = scene_at(scene, float(time_s))
    W, H = size
    found, pose = rs._collect_with_camera(state, float(time_s), None, None, W, H, allow_outside)
    ctx_args = dict(base_dir=scene.base_dir, time_s=float(time_s), allow_outside=allow_outside,
                    x3d=scene.format == "x3d", texture_cache={})
    bg_spec = _fit_background(rs._background_spec(found, ctx_args), found.warnings)   # (image warnings too)
    fog = None
    if found.fog is not None:
        node, _ = found.fog
        fog = (node.get("color"), float(node.get("visibilityRange")), str(node.get("fogType")))
    out = Prepared(headlight=found.headlight, background=found.background, lights=list(found.lights),
                   warnings=list(found.warnings), background_spec=bg_spec, fog=fog)
    # which of collect's shapes are MorphShapes: the same walk, in the same order
    viewer = rs._viewer(pose) if found.needs_viewer and pose is not None else None
    sources = [v.node for v in walk(state.roots, viewer=viewer, inline=found.inline)
               if v.node.decl.name == "Shape"
               or (v.node.decl.name == "MorphShape" and v.node.get("baseShape") is not None)]
    if len(sources) != len(found.shapes):       # a traversal we do not mirror: no client morphs
        sources = [None] * len(found.shapes)
    scopes = found.shape_scopes or [()] * len(found.shapes)
    morph_no = 0
    for (shape, m), src, scope in zip(found.shapes, sources, scopes):
        lights = [found.lights.index(li) for li in rs.lights_for(found, scope)]
        if src is not None and src.decl.name == "MorphShape":
            key = src.def_name or f"#{morph_no}"
            morph_no += 1
            w = np.asarray(src.get("weights"), np.float32)
            if weights and key in weights:
                w = _fit(weights[key], len(src.get("targetShapes")))
            entry, meshes, lines, points, warns = _morph_entry(src, m, key, w, ctx_args, pose, evaluate)
            out.morphs.append(entry)
            out.meshes += [(mm, key if entry["client"] else None, lights) for mm in meshes]
        else:
            meshes, lines, points, warns = _shape_drawables(shape, m, ctx_args, pose)
            out.meshes += [(mm, None, lights) for mm in meshes]
        out.lines += lines
        out.points += points
        out.warnings += warns
    dibr_warnings: list[str] = []
    out.surfels = rs._dibr_objects(state, float(time_s), allow_outside, ctx_args["texture_cache"],
                                   DEFAULT_MAX_PIXELS, dibr_warnings)
    out.warnings += dibr_warnings
    out.bounds = rs.scene_bounds([mm for mm, _, _ in out.meshes], out.surfels, found.points)
    out.camera = rs.framing_camera(out.bounds, W, H) if pose is None else rs._with_clip(pose, out.bounds, found)
    for vp, m in found.viewpoints:
        cam = rs._with_clip(rs.viewpoint_camera(vp, m, W, H, 0.1, 1000.0), out.bounds, found)
        out.viewpoints.append((vp.get("description") or vp.def_name or f"Viewpoint {len(out.viewpoints) + 1}",
                               cam))
    for wmsg in out.warnings:
        if wmsg not in scene.warnings:
            scene.warnings.append(wmsg)
    return out


def _fit(values, n: int) -> np.ndarray:
    w = np.zeros(n, np.float32)
    v = np.asarray(values, np.float32).ravel()[:n]
    w[:len(v)] = v
    return w


def _shape_drawables(shape: Node, m: np.ndarray, ctx_args: dict, pose):
    from pyafx.pipeline.prepare import Collected, _shape_drawables

    return _shape_drawables(Collected(shapes=[(shape, m)]), ctx_args, pose)


def _morph_entry(node: Node, m, key: str, w: np.ndarray, ctx_args: dict, pose, evaluate):
    """A MorphShape: its drawables at ``w`` plus, when the client can blend it, per-target
    corner deltas ``D(e_i) − D(0)`` (tessellation is linear in the morphed fields for the
    same topology; normals are renormalised per pixel by the client)."""
    n = len(node.get("targetShapes"))
    meshes, lines, points, warns = _shape_drawables(evaluate(node, w), m, ctx_args, pose)
    entry = {"name": key, "weights": w.tolist(), "n_targets": n, "client": False}
    if 0 < n <= MAX_CLIENT_TARGETS and meshes and not lines and not points:
        base, _, _, _ = _shape_drawables(evaluate(node, np.zeros(n, np.float32)), m, ctx_args, pose)
        deltas = []
        ok = len(base) == len(meshes)
        for i in range(n if ok else 0):
            e = np.zeros(n, np.float32)
            e[i] = 1.0
            tm, _, _, _ = _shape_drawables(evaluate(node, e), m, ctx_args, pose)
            if len(tm) != len(base) or any(a.positions.shape != b.positions.shape for a, b in zip(tm, base)):
                ok = False
                break
            deltas.append(tm)
        if ok:
            entry["client"] = True
            entry["_base"] = base
            entry["_deltas"] = deltas
            meshes = base   # the client applies the weights
    return entry, meshes, lines, points, warns


# --------------------------------------------------------------- encoding
def _camera_json(cam) -> dict:
    return {"position": [float(v) for v in cam.position],
            "orientation": [float(v) for v in cam.orientation],
            "fov": float(cam.fov_rad), "near": float(cam.near), "far": float(cam.far)}


def _light_json(light) -> dict:
    from pyafx.draw import shading

    d = {"type": type(light).__name__, "color": list(map(float, light.color)),
         "intensity": float(light.intensity), "ambient": float(light.ambient_intensity)}
    if isinstance(light, shading.DirectionalLight):
        d["direction"] = list(map(float, light.direction))
        return d
    d.update(location=list(map(float, light.location)), attenuation=list(map(float, light.attenuation)),
             radius=float(light.radius))
    if isinstance(light, shading.SpotLight):
        d.update(direction=list(map(float, light.direction)), beam=float(light.beam_width),
                 cutoff=float(light.cut_off_angle))
    return d


def _texture_json(tex, buf: _Buffer, cache: dict, time_s: float):
    """A Texture → its mip pyramid as RGBA8 levels (pyafx's own area-averaged levels)."""
    if tex is None:
        return None
    if hasattr(tex, "frame"):
        tex = tex.frame(time_s)
        if tex is None:
            return None
    k = id(tex)
    if k not in cache:
        levels = [buf.add((np.clip(lv, 0, 1) * 255 + 0.5).astype(np.uint8)) for lv in tex.levels]
        cache[k] = {"levels": levels, "repeat_s": bool(tex.repeat_s), "repeat_t": bool(tex.repeat_t),
                    "n_components": int(tex.n_components), "index": len(cache)}
    return cache[k]["index"]


def _mesh_json(mesh: TriangleMesh, buf: _Buffer, tex_cache: dict, time_s: float) -> dict:
    from pyafx.draw.mesh_draw import face_normals, mesh_is_transparent
    from pyafx.draw.multitexture import as_spec

    normals = mesh.normals if mesh.normals is not None else face_normals(mesh.positions)
    d = {"positions": buf.add(mesh.positions), "normals": buf.add(normals),
         "colors": buf.add(mesh.colors) if mesh.colors is not None else None,
         "texcoords": [buf.add(t) for t in mesh.texcoords],
         "solid": bool(mesh.solid), "alpha_mode": mesh.alpha_mode, "alpha_cutoff": float(mesh.alpha_cutoff),
         "transparent": bool(mesh_is_transparent(mesh)),
         "centroid": [float(v) for v in np.nanmean(mesh.positions.astype(np.float64), axis=0)]}
    mat = mesh.material
    d["material"] = None if mat is None else {
        "diffuse": list(map(float, mat.diffuse)), "ambient": float(mat.ambient_intensity),
        "specular": list(map(float, mat.specular)), "emissive": list(map(float, mat.emissive)),
        "shininess": float(mat.shininess), "transparency": float(mat.transparency)}
    spec = as_spec(mesh.textures)
    if spec is None:
        d["textures"] = None
    else:
        stages = []
        for st in spec.stages:
            tr = np.eye(3) if st.transform is None else np.asarray(st.transform, np.float64)
            stages.append({"texture": _texture_json(st.texture, buf, tex_cache, time_s),
                           "mode": int(st.mode), "source": int(st.source), "function": int(st.function),
                           "texcoord": min(int(st.texcoord_index), max(len(mesh.texcoords) - 1, 0)),
                           "transform": tr.T.ravel().tolist(),   # column-major for GLSL mat3
                           "camera_vector": None if st.camera_vector is None
                           else list(map(float, st.camera_vector))})
        d["textures"] = {"stages": stages, "color": list(map(float, spec.color)), "alpha": float(spec.alpha),
                         "transparent": bool(spec.transparent), "vrml97": bool(spec.vrml97),
                         "uses_specular": bool(spec.uses_specular)}
    return d


def frame_payload(scene: Scene, time_s: float = 0.0, *, allow_outside: bool = False,
                  weights: dict | None = None) -> bytes:
    """The binary message for the browser: the scene at ``time_s``.

    Parameters
    ----------
    scene : Scene
    time_s : float
        Scene time (s); the server evaluates the timeline (docs/decisions.md, "viewer").
    allow_outside : bool
        Let textures and DIBR images come from outside the scene's folder tree.
    weights : dict, optional
        MorphShape name → weights (server-side blending of morphs the client cannot blend).

    Returns
    -------
    bytes

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads('#VRML V2.0 utf8\\nShape { geometry Box { } }')
    >>> head, blobs = decode_payload(frame_payload(s))
    >>> len(head["meshes"]), blobs[0].shape
    (1, (36, 3))
    """
    p = _prepare(scene, time_s, allow_outside=allow_outside, weights=weights)
    return encode_frame(p, time_s, scene)


def encode_frame(p: Prepared, time_s: float = 0.0, scene: Scene | None = None) -> bytes:
    """Encode prepared drawables (:class:`Prepared`) as the binary frame; ``scene`` gives
    the timeline length and warnings (benchmarks pass synthetic drawables without one)."""
    from pyafx.pipeline.animation import animation_length_s

    from pyafx.draw.mesh_draw import face_normals

    buf = _Buffer()
    tex_cache: dict = {}
    meshes = []
    morph_index = {e["name"]: e for e in p.morphs}
    morph_mesh_counter: dict = {}
    for item in p.meshes:
        mesh, key = item[0], item[1]
        d = _mesh_json(mesh, buf, tex_cache, time_s)
        # the lights that reach this mesh (DirectionalLights light their own group only)
        d["lights"] = list(item[2]) if len(item) > 2 else list(range(len(p.lights)))
        if key is not None:
            k = morph_mesh_counter.get(key, 0)
            morph_mesh_counter[key] = k + 1
            e = morph_index[key]
            base = e["_base"][k]
            d["morph"] = key
            d["deltas"] = []
            for tm in e["_deltas"]:
                t = tm[k]
                dd = {"positions": buf.add(t.positions - base.positions)}
                nb = base.normals if base.normals is not None else face_normals(base.positions)
                nt = t.normals if t.normals is not None else face_normals(t.positions)
                dd["normals"] = buf.add(nt - nb)
                if base.colors is not None and t.colors is not None:
                    dd["colors"] = buf.add(t.colors - base.colors)
                dd["texcoords"] = [buf.add(a - b) for a, b in zip(t.texcoords, base.texcoords)]
                d["deltas"].append(dd)
        meshes.append(d)
    textures = [None] * len(tex_cache)
    for v in tex_cache.values():
        textures[v["index"]] = {k: v[k] for k in ("levels", "repeat_s", "repeat_t", "n_components")}
    head = {
        "time_s": float(time_s),
        "duration_s": float(animation_length_s(scene)) if scene is not None else 0.0,
        "animated": _animated(scene) if scene is not None else False,
        "meshes": meshes,
        "textures": textures,
        "lines": [{"positions": buf.add(ls.positions),
                   "colors": buf.add(ls.colors) if ls.colors is not None else None,
                   "color": list(map(float, ls.color))} for ls in p.lines],
        "points": [{"positions": buf.add(ps.positions),
                    "colors": buf.add(ps.colors) if ps.colors is not None else None,
                    "color": list(map(float, ps.color))} for ps in p.points],
        "surfels": [_surfels_json(s, buf) for s in p.surfels],
        "splat_presets": splat_presets(),
        "dibr_lighting": _dibr_lighting_json(scene),
        "camera": _camera_json(p.camera),
        "viewpoints": [{"name": n, **_camera_json(c)} for n, c in p.viewpoints],
        "lights": [_light_json(li) for li in p.lights],
        "headlight": bool(p.headlight),
        "background": list(p.background) if p.background else [0.0, 0.0, 0.0, 0.0],
        "background_spec": _background_json(p.background_spec, buf),
        "fog": None if p.fog is None else {"color": [float(v) for v in np.asarray(p.fog[0]).ravel()[:3]],
                                           "visibility_range": float(p.fog[1]), "fog_type": str(p.fog[2])},
        "bounds": None if p.bounds is None else [list(map(float, p.bounds[0])), list(map(float, p.bounds[1]))],
        "morphs": [{k: v for k, v in e.items() if not k.startswith("_")} for e in p.morphs],
        "warnings": list(dict.fromkeys(scene.warnings if scene is not None else p.warnings)),
    }
    js = json.dumps(head, separators=(",", ":")).encode()
    js += b" " * ((-len(js)) % 4)
    return MAGIC + struct.pack("<I", len(js)) + js + b"".join(buf.parts)


def _animated(scene: Scene) -> bool:
    """Does anything change with time (timed commands, weight tracks, ROUTEs)?"""
    from pyafx.scene.timeline import tracks

    return bool(scene.commands or scene.routes or tracks(scene))


#: The keywords of :func:`pyafx.draw.splat.splat` whose defaults the client's EWA
#: shaders use (``frame.splat_presets.default``).
SPLAT_KEYWORDS = ("lowpass_mode", "lowpass_var_px2", "kernel_sigma_rel", "depth_tolerance",
                  "view_weight", "edge_alpha")

#: The viewer's "EWA, pre-issue-14 rules" option: Zwicker's 1 px² convolution, no
#: view-quality weighting, no coverage alpha.
LEGACY_SPLAT = {"lowpass_mode": "convolve", "lowpass_var_px2": 1.0, "view_weight": 0.0, "edge_alpha": False}


def splat_presets() -> dict:
    """The EWA settings the browser uses, read from :func:`pyafx.draw.splat.splat`'s own
    defaults and constants (so the viewer follows the CPU renderer): ``default`` and the
    old rules as ``legacy``.

    Examples
    --------
    >>> from pyafx.draw import splat
    >>> p = splat_presets()
    >>> p["default"]["lowpass_mode"] == splat.DEFAULT_LOWPASS_MODE, p["legacy"]["edge_alpha"]
    (True, False)
    """
    import inspect

    from pyafx.draw import splat as sp

    params = inspect.signature(sp.splat).parameters
    default = {k: params[k].default for k in SPLAT_KEYWORDS}
    assert default["kernel_sigma_rel"] == sp.KERNEL_SIGMA_REL   # EDGE_W0 is for this σ
    default.update(edge_slope=float(sp.EDGE_SLOPE), edge_w0=float(sp.EDGE_W0),
                   # the solid-core coverage rule where render/splat.py has it (0: the weight rule alone)
                   edge_solid_rho=float(getattr(sp, "EDGE_SOLID_RHO", 0.0)),
                   edge_solid_mag=[float(v) for v in getattr(sp, "EDGE_SOLID_MAG", (1.5, 3.0))])
    return {"default": default, "legacy": {**default, **LEGACY_SPLAT}}


def _fit_background(spec, warnings: list):
    """``spec`` with each gradient cut to :data:`MAX_GRADIENT` entries (the shader's
    arrays), saying so in ``warnings``."""
    from dataclasses import replace

    if spec is None:
        return None
    for name in ("sky", "ground"):
        colors = np.asarray(getattr(spec, f"{name}_colors")).reshape(-1, 3)
        if len(colors) > MAX_GRADIENT:
            warnings.append(f"Background {name}Color has {len(colors)} colours; the viewer draws the first "
                            f"{MAX_GRADIENT} (pyafx render draws them all)")
            angles = np.asarray(getattr(spec, f"{name}_angles_rad")).ravel()
            spec = replace(spec, **{f"{name}_colors": colors[:MAX_GRADIENT],
                                    f"{name}_angles_rad": angles[:MAX_GRADIENT - 1]})
    return spec


def _gradient_json(angles, colors) -> tuple[list, list]:
    """The knots (0 and the angles, radians) and colours that render/background.py
    ``_gradient`` interpolates: both cut to the shorter."""
    knots = [0.0] + [float(a) for a in np.asarray(angles, np.float64).ravel()]
    rows = [[float(v) for v in c] for c in np.asarray(colors, np.float64).reshape(-1, 3)]
    n = min(len(knots), len(rows))
    return knots[:n], rows[:n]


def _background_json(spec, buf: _Buffer) -> dict | None:
    """A :class:`~pyafx.draw.background.BackgroundSpec` for ``environment.js``: gradient
    tables, the Background's frame (row-major) and the panorama faces as RGBA8 images
    (row 0 at the top)."""
    if spec is None:
        return None
    sky_k, sky_c = _gradient_json(spec.sky_angles_rad, spec.sky_colors)
    ground_k, ground_c = _gradient_json(spec.ground_angles_rad, spec.ground_colors)
    ga = np.asarray(spec.ground_angles_rad, np.float64).ravel()
    return {"sky_knots": sky_k, "sky_colors": sky_c, "ground_knots": ground_k, "ground_colors": ground_c,
            "ground_limit": float(ga[-1]) if len(ga) else None,
            "rotation": np.asarray(spec.rotation_world, np.float64).tolist(),
            "faces": {name: buf.add((np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8))
                      for name, img in spec.faces.items()}}


def _dibr_lighting_json(scene: Scene | None) -> dict | None:
    """How the DIBR samples are lit, as ``pyafx render`` does by default: only objects
    that ``dibr make`` marked as storing albedo (``lighting_of`` = LIT), with
    :data:`pyafx.draw.shading.POINT_MATERIAL`; None: shown as captured."""
    from pyafx.dibr.encode import LIT, lighting_of
    from pyafx.draw.shading import POINT_MATERIAL as m

    if scene is None or lighting_of(scene.roots) != LIT:
        return None
    return {"material": {"diffuse": list(map(float, m.diffuse)), "specular": list(map(float, m.specular)),
                         "emissive": list(map(float, m.emissive)), "ambient": float(m.ambient_intensity),
                         "shininess": float(m.shininess)}}


def _surfels_json(s: Surfels, buf: _Buffer) -> dict:
    return {"count": len(s), "positions": buf.add(s.positions), "colors": buf.add(s.colors),
            "axis_u": buf.add(s.axis_u), "axis_v": buf.add(s.axis_v),
            "normals": buf.add(s.normals) if s.normals is not None else None}


def decode_payload(data: bytes) -> tuple[dict, list[np.ndarray]]:
    """Inverse of :func:`frame_payload` for tests and tools: the header and every array
    in the order they were added (also reachable through the header's descriptors).

    Examples
    --------
    >>> import pyafx
    >>> head, _ = decode_payload(frame_payload(pyafx.loads('#VRML V2.0 utf8\\n')))
    >>> head["meshes"], head["headlight"]
    ([], True)
    """
    if data[:8] != MAGIC:
        raise ValueError("not a pyafx viewer frame")
    (n,) = struct.unpack_from("<I", data, 8)
    head = json.loads(data[12:12 + n])
    bin_ = memoryview(data)[12 + n:]
    arrays = []
    codes = {"f32": np.float32, "u8": np.uint8, "i32": np.int32}

    def visit(o):
        if isinstance(o, dict):
            if "view" in o and "dtype" in o:
                off, ln = o["view"]
                arrays.append((off, np.frombuffer(bin_[off:off + ln], codes[o["dtype"]]).reshape(o["shape"])))
                return
            for v in o.values():
                visit(v)
        elif isinstance(o, list):
            for v in o:
                visit(v)

    visit(head)
    arrays.sort(key=lambda t: t[0])
    return head, [a for _, a in arrays]
