"""Render a scene: one traversal turns every drawable into the renderer's currency.

Shapes and evaluated MorphShapes become :class:`~pyafx.drawables.TriangleMesh`
(and line / point sets) via :mod:`pyafx.shapes`; every DepthImageV2 group becomes
:class:`~pyafx.drawables.Surfels` via :func:`pyafx.dibr.decode_objects`. Both
write one :class:`~.framebuffer.Framebuffer` with a shared depth buffer:
opaque meshes first, then splats, then transparent meshes back to front.
"""

from __future__ import annotations

import warnings as _warnings
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..errors import RenderError
from ..geometry import apply, rotation_matrix
from ..scene.node import Node
from ..scene.scene import Scene
from ..scene.traverse import walk_transformed
from .camera import Camera
from .framebuffer import DEFAULT_MAX_PIXELS, Framebuffer
from ..deprecation import renamed_keyword


class RenderedImage(np.ndarray):
    """An ``(H, W, 4) float32`` RGBA array that shows itself as a picture in notebooks.

    Arithmetic and reductions on it give plain arrays (only the image itself displays).
    """

    def __array_wrap__(self, arr, context=None, return_scalar=False):
        arr = np.asarray(arr)
        return arr[()] if return_scalar else arr

    def save(self, path) -> None:
        """Write the image as a PNG (atomically: a temporary file, then renamed).

        Examples
        --------
        >>> import pyafx, tempfile, os
        >>> img = pyafx.render(pyafx.loads("#VRML V2.0 utf8\\nShape { geometry Box {} }"), size=(8, 8))
        >>> img.save(os.path.join(tempfile.mkdtemp(), "box.png"))
        """
        save_png(path, self)

    def _repr_png_(self) -> bytes:
        import io

        from PIL import Image

        a = np.asarray(self)
        buf = io.BytesIO()
        Image.fromarray((np.clip(a, 0, 1) * 255 + 0.5).astype(np.uint8)).save(buf, format="PNG")
        return buf.getvalue()


@dataclass
class Collected:
    """What one traversal of the scene found (world space)."""

    shapes: list[tuple[Node, np.ndarray]] = field(default_factory=list)
    lights: list = field(default_factory=list)
    viewpoints: list[tuple[Node, np.ndarray]] = field(default_factory=list)
    headlight: bool = True
    avatar_near: float | None = None
    visibility_limit: float = 0.0
    background: tuple | None = None
    background_node: tuple | None = None       # (Background node, parent matrix)
    fog: tuple | None = None                   # (Fog node, parent matrix)
    points: list[np.ndarray] = field(default_factory=list)   # for framing the scene
    shape_scopes: list[tuple] = field(default_factory=list)  # enclosing groups of each shape
    light_scopes: list = field(default_factory=list)         # None: global; else the group id
    needs_viewer: bool = False                 # LOD / Billboard: traverse again with the camera
    warnings: list[str] = field(default_factory=list)
    mesh_scopes: dict = field(default_factory=dict)          # id(mesh) → enclosing groups
    inline: object = None                                    # the InlineResolver used


#: Nodes that hold children the 3D renderer does not draw (named once in a warning).
_NOT_DRAWN_GROUPS = ("Layer2D", "Transform2D", "Form", "Layout", "OrderedGroup2D", "PathLayout",
                     "CompositeTexture2D", "CompositeTexture3D")


def collect(scene: Scene, time_s: float = 0.0, viewer=None, inline=None) -> Collected:
    """Walk the scene graph once: shapes with their world matrices, lights, viewpoints.

    MorphShapes are evaluated at their current weights (the caller passes the
    scene at the frame's time). ``viewer`` (:class:`~pyafx.scene.traverse.Viewer`)
    picks LOD levels and turns Billboards; ``inline`` reads Inline files.
    A DirectionalLight lights only its parent group's descendants (VRML97 §6.15);
    point and spot lights light everything.
    """
    from ..morph import evaluate
    from ..scene.traverse import walk

    out = Collected()
    nav_seen = bg_seen = fog_seen = False
    not_drawn: set[str] = set()
    for v in walk(scene.roots, viewer=viewer, inline=inline):
        node, m = v.node, v.matrix
        t = node.decl.name
        if t in ("LOD", "Billboard"):
            out.needs_viewer = True
        if t == "Shape":
            out.shapes.append((node, m))
            out.shape_scopes.append(v.scope)
        elif t == "MorphShape":
            if node.get("baseShape") is not None:
                out.shapes.append((evaluate(node), m))   # nested MorphShapes evaluate to Shapes
                out.shape_scopes.append(v.scope)
        elif t == "DepthImageV2":
            out.points.append(apply(m, node.get("position")[None]))
        elif t == "Viewpoint":
            out.viewpoints.append((node, m))
        elif t == "NavigationInfo" and not nav_seen:
            nav_seen = True
            out.headlight = bool(node.get("headlight"))
            avatar = node.get("avatarSize")
            if len(avatar):
                out.avatar_near = float(avatar[0]) / 2
            out.visibility_limit = float(node.get("visibilityLimit"))
        elif t == "Background" and not bg_seen:
            bg_seen = True
            sky = node.get("skyColor")
            if len(sky):
                out.background = (*sky[0].tolist(), 1.0)
            out.background_node = (node, m)
        elif t == "Fog" and not fog_seen:
            fog_seen = True
            if float(node.get("visibilityRange")) > 0:
                out.fog = (node, m)
        elif t in ("DirectionalLight", "PointLight", "SpotLight") and node.get("on"):
            out.lights.append(_light(node, m))
            scoped = t == "DirectionalLight" and len(v.scope) > 0
            out.light_scopes.append(v.scope[-1] if scoped else None)
        elif t in _NOT_DRAWN_GROUPS:
            not_drawn.add(t)
    for t in sorted(not_drawn):
        out.warnings.append(f"{t} nodes (and what they hold) are not drawn by the 3D renderer")
    return out


def lights_for(found: Collected, scope: tuple) -> list:
    """The lights that reach a shape whose enclosing groups are ``scope``."""
    inside = set(scope)
    return [light for light, s in zip(found.lights, found.light_scopes) if s is None or s in inside]


def _light(node: Node, m: np.ndarray):
    """A light node → the shading module's light, in world space."""
    from . import shading

    t = node.decl.name
    common = dict(color=tuple(node.get("color").tolist()), intensity=float(node.get("intensity")),
                  ambient_intensity=float(node.get("ambientIntensity")))
    lin = m[:3, :3]
    if t == "DirectionalLight":
        d = lin @ node.get("direction").astype(np.float64)
        return shading.DirectionalLight(direction=tuple(d / max(np.linalg.norm(d), 1e-30)), **common)
    loc = tuple(apply(m, node.get("location")[None])[0])
    scale = float(np.cbrt(abs(np.linalg.det(lin)))) or 1.0
    att = tuple(node.get("attenuation").tolist())
    if t == "PointLight":
        return shading.PointLight(location=loc, attenuation=att, radius=float(node.get("radius")) * scale,
                                  **common)
    d = lin @ node.get("direction").astype(np.float64)
    return shading.SpotLight(location=loc, direction=tuple(d / max(np.linalg.norm(d), 1e-30)),
                             attenuation=att, radius=float(node.get("radius")) * scale,
                             beam_width=float(node.get("beamWidth")),
                             cut_off_angle=float(node.get("cutOffAngle")), **common)


def _background_spec(found: Collected, ctx_args: dict):
    """The first Background as a :class:`~.background.BackgroundSpec` (None: none, or plain)."""
    if found.background_node is None:
        return None
    from .background import BackgroundSpec

    node, m = found.background_node
    sky = np.asarray(node.get("skyColor"), np.float64).reshape(-1, 3)
    ground = np.asarray(node.get("groundColor"), np.float64).reshape(-1, 3)
    faces = {}
    for name in ("front", "back", "left", "right", "top", "bottom"):
        urls = [str(u) for u in node.get(f"{name}Url")]
        if urls:
            img = _background_image(urls, ctx_args, found)
            if img is not None:
                faces[name] = img
    if not len(sky) and not faces:
        return None
    if len(sky) <= 1 and not len(ground) and not faces:
        return None        # one colour: the plain background fill does it
    u, _, vt = np.linalg.svd(m[:3, :3])
    return BackgroundSpec(sky if len(sky) else np.zeros((1, 3)), np.asarray(node.get("skyAngle"), np.float64),
                          ground, np.asarray(node.get("groundAngle"), np.float64), faces, u @ vt)


def _background_image(urls, ctx_args: dict, found: Collected):
    from ..errors import AccessError, FormatError, ResourceError
    from ..formats.images import first_existing, load_image

    try:
        path = first_existing(urls, ctx_args["base_dir"] or ".", allow_outside=ctx_args["allow_outside"])
        img = load_image(path)
    except (AccessError, FormatError, ResourceError) as e:
        found.warnings.append(f"Background image {urls[0]!r} is not drawn: {e.message}")
        return None
    a = np.asarray(img, np.float32) / (65535.0 if img.dtype == np.uint16 else 255.0)
    if a.ndim == 2:
        a = a[..., None]
    if a.shape[2] < 3:
        a = np.concatenate([np.repeat(a[..., :1], 3, axis=2), a[..., 1:]], axis=2)
    if a.shape[2] == 3:
        a = np.concatenate([a, np.ones(a.shape[:2] + (1,), np.float32)], axis=2)
    return np.ascontiguousarray(a[::-1])      # load_image rows run bottom-up (VRML order)


# ------------------------------------------------------------------ cameras
def parse_camera(text: str, width_px: int, height_px: int) -> Camera:
    """``"x y z | ax ay az angle | fov"`` (the last two parts optional) → Camera.

    Examples
    --------
    >>> c = parse_camera("0 0 5 | 0 1 0 0.5 | 0.6", 64, 32)
    >>> c.position, c.orientation, c.fov_rad
    ((0.0, 0.0, 5.0), (0.0, 1.0, 0.0, 0.5), 0.6)
    """
    parts = [p.strip() for p in text.split("|")]
    expected = f"bad camera {text!r}: expected 'x y z | ax ay az angle | fov'"
    try:
        pos = tuple(float(v) for v in parts[0].split())
        rot = tuple(float(v) for v in parts[1].split()) if len(parts) > 1 and parts[1] else (0.0, 0.0, 1.0, 0.0)
        fov = float(parts[2]) if len(parts) > 2 and parts[2] else np.pi / 4
    except ValueError:
        raise RenderError(expected) from None
    if len(parts) > 3 or len(pos) != 3 or len(rot) != 4 or not np.isfinite(pos + rot).all():
        raise RenderError(expected + " (finite numbers)")
    if not 0 < fov < np.pi:
        raise RenderError(expected + " with 0 < fov < pi")
    if rot[3] != 0 and not np.linalg.norm(rot[:3]) > 0:
        raise RenderError(expected + ": the rotation axis must not be zero")
    return Camera(position=pos, orientation=rot, fov_rad=fov, width_px=width_px, height_px=height_px)


def scene_bounds(meshes, surfels, extra_points=()) -> tuple[np.ndarray, np.ndarray] | None:
    """Bounds of what is drawn; ``extra_points`` count only when nothing is drawn
    (DepthImageV2 viewpoints are reference cameras, not geometry)."""
    pts = [m.positions for m in meshes if len(m.positions)]
    pts += [s.positions for s in surfels if len(s)]
    if not pts:
        pts = [p for p in extra_points if len(p)]
    if not pts:
        return None
    allp = np.concatenate([np.asarray(p, np.float64).reshape(-1, 3) for p in pts])
    allp = allp[np.isfinite(allp).all(axis=1)]
    if not len(allp):
        return None
    return allp.min(axis=0), allp.max(axis=0)


def framing_camera(bounds, width_px: int, height_px: int, fov_rad: float = np.pi / 4,
                   direction=(0.0, 0.0, -1.0), orientation=(0.0, 0.0, 1.0, 0.0)) -> Camera:
    """A camera that frames a bounding box, looking along ``direction`` (default from +Z)."""
    if bounds is None:
        lo, hi = np.array([-1.0, -1, -1]), np.array([1.0, 1, 1])
    else:
        lo, hi = bounds
    center = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)
    dist = radius / np.sin(fov_rad / 2) * 1.05
    d = np.asarray(direction, np.float64)
    eye = center - d / np.linalg.norm(d) * dist
    return Camera(position=tuple(eye), orientation=tuple(orientation), fov_rad=fov_rad,
                  width_px=width_px, height_px=height_px, near=max(dist - radius * 1.5, dist * 1e-3),
                  far=dist + radius * 1.5)


def viewpoint_camera(vp: Node, m: np.ndarray, width_px: int, height_px: int, near: float, far: float) -> Camera:
    """A Viewpoint (with its parent transform) → Camera."""
    from ..geometry import rotation_from_matrix

    pos = apply(m, vp.get("position")[None])[0]
    R = m[:3, :3] @ rotation_matrix(vp.get("orientation"))
    # remove scale from the parent transform (cameras have none)
    u, _, vt = np.linalg.svd(R)
    R = u @ vt
    return Camera(position=tuple(pos), orientation=tuple(rotation_from_matrix(R)),
                  fov_rad=float(vp.get("fieldOfView")), width_px=width_px, height_px=height_px,
                  near=near, far=far)


# ------------------------------------------------------------------- render
def render(scene: Scene, *, size: tuple[int, int] | None = None, camera: Camera | str | None = None,
           viewpoint: str | None = None, time_s: float = 0.0, quality: str = "ewa",
           background=None, supersample: int = 1, dibr_lighting: bool = False,
           two_sided: bool = False, lowpass_var_px2: float = 1.0, allow_outside: bool = False,
           max_pixels: int = DEFAULT_MAX_PIXELS, texture_cache: dict | None = None,
           **deprecated) -> RenderedImage:
    """Render ``scene`` at ``time_s`` seconds to an ``(H, W, 4) float32`` RGBA image.

    Parameters
    ----------
    size : (width, height), optional
        Default: the given Camera's size, else 512×512.
    camera : Camera or str, optional
        A camera, or ``"x y z | ax ay az angle | fov"``: the
        position in scene units, the orientation as a VRML rotation (axis, angle in
        radians) of the default view down −Z with +Y up, and the field of view in
        radians across the image's shorter side, e.g. ``"0 1 5 | 1 0 0 -0.2 | 0.8"``.
        Default: the Viewpoint named by ``viewpoint``, else the scene's first
        Viewpoint, else a view framing the scene's bounding box from +Z.
    time_s : float
        Scene time (s; the old keyword ``time=`` is deprecated): timed commands, weight tracks, interpolators, movies.
    quality : {'ewa', 'basic'}
        DIBR rendering: EWA surface splatting, or the standard's basic rendering.
    background : RGBA tuple, optional
        Default: the first Background's sky colour, else transparent black.
    supersample : int
        Render N× larger and box-filter down (anti-aliased edges).
    dibr_lighting : bool
        Light DIBR samples with the scene's lights (they are shown as captured by default).
    texture_cache : dict, optional
        Decoded textures, to share between the frames of an animation.

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads('#VRML V2.0 utf8\\nShape { geometry Box { } }')
    >>> img = pyafx.render(s, size=(32, 24))
    >>> img.shape, float(img[12, 16, 3])
    ((24, 32, 4), 1.0)
    """
    from ..scene.timeline import scene_at
    from . import shading
    from .mesh_draw import draw_lines, draw_meshes, draw_points, mesh_is_transparent
    from .raster import downsample_box
    from .splat import splat

    if quality not in ("ewa", "basic"):
        raise RenderError(f"quality must be 'ewa' or 'basic', got {quality!r}")
    if size is None:
        size = (camera.width_px, camera.height_px) if isinstance(camera, Camera) else (512, 512)
    w, h = (int(v) for v in size)
    ss = int(supersample)
    if ss < 1 or ss > 8:
        raise RenderError(f"supersample must be 1..8, got {ss}")
    if w < 1 or h < 1 or w * h * ss * ss > max_pixels:
        raise RenderError(f"image size {w}x{h} (x{ss} supersampling) is outside 1x1 .. {max_pixels} pixels "
                          f"(raise max_pixels to allow it)")
    time = float(renamed_keyword(deprecated, "time", "time_s", time_s, 0.0, "render"))
    state = scene_at(scene, time)
    W, H = w * ss, h * ss
    found, pose = _collect_with_camera(state, time, camera, viewpoint, W, H, allow_outside)
    ctx_args = dict(base_dir=scene.base_dir, time_s=float(time), allow_outside=allow_outside,
                    x3d=scene.format == "x3d",
                    texture_cache=texture_cache if texture_cache is not None else {})
    meshes, lines, points, warnings_ = _drawables(found, ctx_args, pose)
    dibr_warnings: list[str] = []
    surfels = [s for s in _dibr_objects(state, time, allow_outside, scene.base_dir, dibr_warnings) if len(s)]
    if dibr_warnings and not (meshes or lines or points or surfels):
        # every DIBR object was left out and nothing else is drawn: an empty picture
        # is not a result (docs/decisions.md, "glTF import and export ... CLI")
        raise RenderError(dibr_warnings[0].replace("; this DepthImageV2 is not drawn", "")
                          + " (nothing else in the scene to draw)")
    bounds = scene_bounds(meshes, surfels, found.points)
    if pose is None:
        cam = framing_camera(bounds, W, H)
        if any(n.decl.name == "TextureCoordinateGenerator" for n in state.nodes()):
            # camera-space texture coordinates need the camera: tessellate again with it
            meshes, lines, points, warnings_ = _drawables(found, ctx_args, cam)
    elif isinstance(camera, Camera):
        cam = pose            # the caller's camera, near/far included
    else:
        cam = _with_clip(pose, bounds, found)
    if found.needs_viewer and pose is None:
        # LOD levels and Billboards depend on the camera, which framed the first guess
        found = collect(state, time, viewer=_viewer(cam), inline=found.inline)
        meshes, lines, points, warnings_ = _drawables(found, ctx_args, cam)
    bg = background if background is not None else (found.background or (0.0, 0.0, 0.0, 0.0))
    fb = Framebuffer.create(W, H, background=bg, max_pixels=max_pixels)
    spec = _background_spec(found, ctx_args) if background is None else None
    if spec is not None:
        from .background import paint_background

        fb.color[...] = paint_background(spec, cam)
    head = [shading.headlight(cam)] if found.headlight else []
    lights = list(found.lights) + head
    groups = _light_groups(found, meshes, head)
    for group_lights, group in groups:
        draw_meshes([m for m in group if not mesh_is_transparent(m)], cam, fb, group_lights, time_s=time)
    for ls in lines:
        draw_lines(ls.positions, cam, fb, ls.colors)
    for ps in points:
        draw_points(ps.positions, cam, fb, ps.colors)
    shade = shading.make_point_shader(lights, cam.position) if dibr_lighting else None
    for s in surfels:
        splat(s, cam, fb, quality=quality, lowpass_var_px2=lowpass_var_px2, two_sided=two_sided, shade=shade)
    for group_lights, group in groups:
        transparent = [m for m in group if mesh_is_transparent(m)]
        if transparent:
            draw_meshes(transparent, cam, fb, group_lights, time_s=time)
    if found.fog is not None:
        from .fog import apply_fog

        fog, _ = found.fog
        apply_fog(fb.color, fb.depth, cam, fog.get("color"), float(fog.get("visibilityRange")),
                  str(fog.get("fogType")))
    img = fb.color if ss == 1 else downsample_box(fb.color, ss)
    for wmsg in found.warnings + warnings_ + dibr_warnings:
        if wmsg not in scene.warnings:
            scene.warnings.append(wmsg)
    return np.ascontiguousarray(img, dtype=np.float32).view(RenderedImage)


def _dibr_objects(state: Scene, time: float, allow_outside: bool, base_dir, warnings_: list) -> list:
    """World-space surfels per DIBR object (grouping node), as :func:`pyafx.dibr.decode_objects`.

    Decision (docs/decisions/rendering-nodes.md): a DepthImageV2 whose images
    cannot be read (missing file, outside the scene tree, undecodable, no video
    decoder) is left out with a warning naming it and the url, like a mesh texture
    that fails to load; an *invalid* one (``ValidationError``) still stops the render.
    """
    from ..dibr.decode import depth_image_view, find_depth_images
    from ..dibr.samples import build_surfels
    from ..dibr.simple import TextureLoader
    from ..errors import AccessError, FormatError, ResourceError

    refs = find_depth_images(state.roots)
    if not refs:
        return []
    loader = TextureLoader(base_dir, time_s=float(time), allow_outside=allow_outside)
    groups: dict[str, list] = {}
    for k, ref in enumerate(refs):
        views = groups.setdefault(ref.group, [])
        try:
            v = depth_image_view(ref, loader, k)
        except (FormatError, AccessError, ResourceError) as e:
            msg = f"{e.path or ref.path}: {e.message}; this DepthImageV2 is not drawn"
            warnings_.append(msg)
            _warnings.warn(msg, stacklevel=3)
            continue
        if v is not None:
            views.append(v)
    return [build_surfels(views) for views in groups.values()]


def _drawables(found: Collected, ctx_args: dict, camera: Camera | None):
    """Every Shape → meshes, line sets and point sets (world space)."""
    meshes, lines, points = [], [], []
    if not found.shapes:
        return meshes, lines, points, []
    from ..drawables import LineSet, PointCloud
    from ..shapes.drawables_from_nodes import ShapeContext, shape_drawables

    ctx = ShapeContext(view_matrix=camera.view_matrix() if camera is not None else None, **ctx_args)
    scopes = found.shape_scopes or [()] * len(found.shapes)
    for (shape, m), scope in zip(found.shapes, scopes):
        for d in shape_drawables(shape, m, ctx):
            if isinstance(d, (LineSet, PointCloud)):
                (lines if isinstance(d, LineSet) else points).append(d)
            else:
                meshes.append(d)
                found.mesh_scopes[id(d)] = scope
    return meshes, lines, points, ctx.warnings


def _light_groups(found: Collected, meshes: list, head: list) -> list[tuple[list, list]]:
    """Meshes grouped by the lights that reach them (scoped DirectionalLights), in draw order."""
    if not any(s is not None for s in found.light_scopes):
        return [(list(found.lights) + head, meshes)]
    groups: dict[tuple, tuple[list, list]] = {}
    for mesh in meshes:
        lights = lights_for(found, found.mesh_scopes.get(id(mesh), ()))
        key = tuple(id(li) for li in lights)
        groups.setdefault(key, (lights + head, []))[1].append(mesh)
    return list(groups.values())


def _viewer(cam: Camera):
    from ..scene.traverse import Viewer

    up = cam.rotation @ np.array([0.0, 1.0, 0.0])
    return Viewer(position=tuple(float(v) for v in cam.position), up=tuple(float(v) for v in up))


def _collect_with_camera(state: Scene, time: float, camera, viewpoint, W: int, H: int,
                         allow_outside: bool) -> tuple[Collected, Camera | None]:
    """Traverse once for the camera, and again with it when LODs or Billboards need it."""
    from ..shapes.inline import InlineResolver

    msgs: list[str] = []
    inline = InlineResolver(state.base_dir, allow_outside=allow_outside, warn=msgs.append)
    found = collect(state, time, inline=inline)
    pose = _camera_pose(camera, viewpoint, found, W, H)
    if found.needs_viewer and pose is not None:
        found = collect(state, time, viewer=_viewer(pose), inline=inline)
    found.inline = inline
    found.warnings[:0] = [m for m in dict.fromkeys(msgs)]
    return found, pose


def _camera_pose(camera, viewpoint, found: Collected, W: int, H: int) -> Camera | None:
    """The camera from the arguments or the scene's Viewpoints; None when the scene must be framed."""
    if isinstance(camera, Camera):
        return camera.with_size(W, H)
    if isinstance(camera, str):
        return parse_camera(camera, W, H)
    if viewpoint is not None:
        for vp, m in found.viewpoints:
            if vp.def_name == viewpoint:
                return viewpoint_camera(vp, m, W, H, 0.1, 1000.0)
        names = [vp.def_name for vp, _ in found.viewpoints if vp.def_name]
        raise RenderError(f"no Viewpoint named {viewpoint!r} (named viewpoints: {', '.join(names) or 'none'})")
    if found.viewpoints:
        vp, m = found.viewpoints[0]
        return viewpoint_camera(vp, m, W, H, 0.1, 1000.0)
    return None


def choose_camera(scene: Scene, size=(512, 512), *, camera=None, viewpoint=None, time_s: float = 0.0,
                  allow_outside: bool = False, **deprecated) -> Camera:
    """The camera :func:`render` would use (for orbits and tools)."""
    from ..scene.timeline import scene_at

    time = float(renamed_keyword(deprecated, "time", "time_s", time_s, 0.0, "choose_camera"))
    state = scene_at(scene, time)
    found, pose = _collect_with_camera(state, time, camera, viewpoint, *size, allow_outside)
    if isinstance(camera, Camera):
        return pose
    args = dict(base_dir=scene.base_dir, time_s=float(time), allow_outside=allow_outside,
                x3d=scene.format == "x3d", texture_cache={})
    meshes, _, _, _ = _drawables(found, args, pose)
    surfels = _dibr_objects(state, time, allow_outside, scene.base_dir, [])
    bounds = scene_bounds(meshes, surfels, found.points)
    return framing_camera(bounds, *size) if pose is None else _with_clip(pose, bounds, found)


def _with_clip(cam: Camera, bounds, found: Collected) -> Camera:
    """Near/far planes: NavigationInfo's avatar size and visibility limit, else from the bounds."""
    from dataclasses import replace

    eye = np.asarray(cam.position, np.float64)
    if bounds is not None:
        lo, hi = bounds
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        far = float(np.linalg.norm(corners - eye, axis=1).max()) * 1.5 + 1e-3
    else:
        far = 1000.0
    if found.visibility_limit > 0:
        far = found.visibility_limit
    near = found.avatar_near if found.avatar_near else min(0.125, far * 1e-3)
    near = max(min(near, far * 0.5), far * 1e-6)
    return replace(cam, near=near, far=far)


def save_png(path, img: np.ndarray) -> None:
    """Write an RGBA float image (row 0 = top) as PNG, atomically."""
    from ..formats.images import save_image

    save_image(path, np.asarray(img), vrml_order=False)
