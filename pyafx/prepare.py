"""The scene at a time → what the renderer draws: the one preparation path.

:func:`prepare` is shared by :func:`pyafx.pipeline.render_scene.render`,
:func:`choose_camera` and :func:`pyafx.pipeline.animation.animate` (the viewer will use it
too). It takes the scene at ``time_s`` (:func:`pyafx.scene.timeline.scene_at`),
walks it once (:func:`collect`), turns Shapes and evaluated MorphShapes into
drawables through :mod:`pyafx.shapes`, decodes every DepthImageV2 group through
:func:`pyafx.dibr.decode.objects_from_refs`, and picks the camera (the caller's,
a Viewpoint, or one framing the drawn bounds). Textures and DIBR images come
through one cache, ``texture_cache``, which an animation shares between frames.

Nothing past this module sees a node: :mod:`pyafx.render` gets a
:class:`Prepared` of plain drawables, lights and a camera.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from pyafx.deprecation import renamed_keyword
from pyafx.drawables import LineSet, PointCloud, Surfels, TriangleMesh
from pyafx.base.errors import RenderError
from pyafx.base.geometry import apply, rotation_from_matrix, rotation_matrix
from pyafx.draw import shading
from pyafx.draw.camera import Camera
from pyafx.media.images import DEFAULT_MAX_PIXELS   # the DIBR image / PointTexture limit, as validate
from pyafx.scene.node import Node
from pyafx.scene.scene import Scene

__all__ = ["Prepared", "prepare", "choose_camera", "Collected", "collect", "parse_camera",
           "framing_camera", "viewpoint_camera", "scene_bounds"]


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
    from pyafx.morph import evaluate
    from pyafx.scene.traverse import walk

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
    from pyafx.draw.background import BackgroundSpec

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
    from pyafx.base.errors import AccessError, FormatError, ResourceError
    from pyafx.media.images import first_existing, load_image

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
    """Bounds ``(lo, hi)`` of what is drawn; ``extra_points`` count only when nothing is
    drawn (DepthImageV2 viewpoints are reference cameras, not geometry).

    Examples
    --------
    >>> import numpy as np
    >>> from pyafx.drawables import Surfels
    >>> s = Surfels(np.array([[0, 0, 0], [2, 4, 6]], np.float32), np.ones((2, 4), np.float32),
    ...             np.zeros((2, 3), np.float32), np.zeros((2, 3), np.float32))
    >>> [b.tolist() for b in scene_bounds([], [s])]
    [[0.0, 0.0, 0.0], [2.0, 4.0, 6.0]]
    """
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
    """A camera that frames a bounding box, looking along ``direction`` (default from +Z).

    Examples
    --------
    >>> import numpy as np
    >>> c = framing_camera((np.zeros(3), np.ones(3) * 2), 32, 32)
    >>> bool(c.position[2] > 2), [float(v) for v in c.position[:2]]
    (True, [1.0, 1.0])
    """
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
    pos = apply(m, vp.get("position")[None])[0]
    R = m[:3, :3] @ rotation_matrix(vp.get("orientation"))
    # remove scale from the parent transform (cameras have none)
    u, _, vt = np.linalg.svd(R)
    R = u @ vt
    return Camera(position=tuple(pos), orientation=tuple(rotation_from_matrix(R)),
                  fov_rad=float(vp.get("fieldOfView")), width_px=width_px, height_px=height_px,
                  near=near, far=far)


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


def _viewer(cam: Camera):
    from pyafx.scene.traverse import Viewer

    up = cam.rotation @ np.array([0.0, 1.0, 0.0])
    return Viewer(position=tuple(float(v) for v in cam.position), up=tuple(float(v) for v in up))


def _collect_with_camera(state: Scene, time: float, camera, viewpoint, W: int, H: int,
                         allow_outside: bool) -> tuple[Collected, Camera | None]:
    """Traverse once for the camera, and again with it when LODs or Billboards need it."""
    from pyafx.pipeline.inline import InlineResolver

    msgs: list[str] = []
    inline = InlineResolver(state.base_dir, allow_outside=allow_outside, warn=msgs.append)
    found = collect(state, time, inline=inline)
    pose = _camera_pose(camera, viewpoint, found, W, H)
    if found.needs_viewer and pose is not None:
        found = collect(state, time, viewer=_viewer(pose), inline=inline)
    found.inline = inline
    found.warnings[:0] = [m for m in dict.fromkeys(msgs)]
    return found, pose


def _with_clip(cam: Camera, bounds, found: Collected) -> Camera:
    """Near/far planes: NavigationInfo's avatar size and visibility limit, else from the bounds."""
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


# ---------------------------------------------------------------- prepare
@dataclass
class Prepared:
    """A scene at one time, as the renderer wants it: drawables, lights, camera.

    Attributes
    ----------
    meshes : list of TriangleMesh
    lines : list of LineSet
    points : list of PointCloud
    surfels : list of Surfels
        One per DIBR object (grouping node), empty ones left out.
    bounds : ((3,), (3,)) float64 or None
        Of everything drawn (the DepthImageV2 positions when nothing is).
    camera : Camera
        The one :func:`pyafx.pipeline.render_scene.render` uses, at ``size`` pixels.
    lights : list
        :mod:`pyafx.draw.shading` lights of the scene (the headlight not included).
    mesh_groups : list of (lights, meshes)
        The meshes grouped by the lights that reach them (a DirectionalLight lights
        only its parent group, VRML97 §6.15), in draw order; headlight not included.
    headlight : bool
        NavigationInfo.headlight (default TRUE).
    background : RGBA tuple or None
        The first Background's sky colour.
    background_spec : BackgroundSpec or None
        Its gradients / panorama (:mod:`pyafx.draw.background`) when it has more than one colour.
    fog : (rgb, visibility_range, fog_type) or None
        The first Fog with a positive visibility range.
    warnings : list of str
        Textures, Inlines and DepthImageV2s that could not be read (each was left out),
        nodes the 3D renderer does not draw.
    unreadable_dibr : list of str
        The DepthImageV2s among them.
    """

    meshes: list = field(default_factory=list)
    lines: list = field(default_factory=list)
    points: list = field(default_factory=list)
    surfels: list = field(default_factory=list)
    bounds: tuple | None = None
    camera: Camera | None = None
    lights: list = field(default_factory=list)
    mesh_groups: list = field(default_factory=list)
    headlight: bool = True
    background: tuple | None = None
    background_spec: object = None
    fog: tuple | None = None
    warnings: list = field(default_factory=list)
    unreadable_dibr: list = field(default_factory=list)


def _shape_drawables(found: Collected, ctx_args: dict, camera: Camera | None):
    """Every Shape → meshes, line sets and point sets (world space), and the warnings met."""
    meshes: list[TriangleMesh] = []
    lines: list[LineSet] = []
    points: list[PointCloud] = []
    if not found.shapes:
        return meshes, lines, points, []
    from pyafx.shapes.drawables_from_nodes import ShapeContext, shape_drawables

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


def _light_groups(found: Collected, meshes: list) -> list[tuple[list, list]]:
    """Meshes grouped by the lights that reach them (scoped DirectionalLights), in draw order."""
    if not any(s is not None for s in found.light_scopes):
        return [(list(found.lights), meshes)]
    groups: dict[tuple, tuple[list, list]] = {}
    for mesh in meshes:
        lights = lights_for(found, found.mesh_scopes.get(id(mesh), ()))
        key = tuple(id(li) for li in lights)
        groups.setdefault(key, (lights, []))[1].append(mesh)
    return list(groups.values())


def _dibr_objects(state: Scene, time_s: float, allow_outside: bool, texture_cache: dict,
                  max_pixels: int, unreadable: list[str], budget=None, held_bytes: int = 0) -> list[Surfels]:
    """World-space surfels per DIBR object, through the one decoding loop
    (:func:`pyafx.dibr.decode.objects_from_refs`) and the one texture cache."""
    from pyafx.dibr.decode import find_depth_images, objects_from_refs
    from pyafx.dibr.simple import TextureLoader

    refs = find_depth_images(state.roots)
    if not refs:
        return []
    loader = TextureLoader(state.base_dir, time_s=time_s, allow_outside=allow_outside,
                           max_pixels=max_pixels, cache=texture_cache, max_memory=budget)
    loader.reserved_bytes = int(held_bytes)      # the framebuffer is held meanwhile
    return [s for _, s in objects_from_refs(refs, loader, unreadable) if len(s)]


def prepare(scene: Scene, time_s: float = 0.0, *, size: tuple[int, int] = (512, 512),
            camera: Camera | str | None = None, viewpoint: str | None = None,
            allow_outside: bool = False, texture_cache: dict | None = None,
            max_pixels: int = DEFAULT_MAX_PIXELS, max_memory=None, held_bytes: int = 0) -> Prepared:
    """The drawables, bounds and camera of ``scene`` at ``time_s`` seconds.

    Parameters
    ----------
    scene : Scene
    time_s : float
        Scene time (s): timed commands, weight tracks, interpolators, movies.
    size : (width, height)
        Pixels of the image the camera is for (supersampling included).
    camera : Camera or str, optional
        A camera (used as given, near/far included), or ``"x y z | ax ay az angle | fov"``.
        Default: the Viewpoint named ``viewpoint``, else the first Viewpoint, else a
        view framing the drawn bounds from +Z.
    allow_outside : bool
        Let the scene read files outside its folder tree.
    texture_cache : dict, optional
        The one cache of decoded images, mesh textures and DIBR images alike;
        pass the same dict for every frame of an animation.
    max_pixels : int
        Largest DIBR image / PointTexture accepted.
    max_memory : int, str or Budget, optional
        Memory budget for the DIBR decodes (:mod:`pyafx.base.budget`), on top of
        ``held_bytes`` the caller already holds (its framebuffer).

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads('#VRML V2.0 utf8\\nShape { geometry Box { size 2 4 6 } }')
    >>> p = prepare(s, 0.0, size=(32, 24))
    >>> len(p.meshes), [b.tolist() for b in p.bounds], (p.camera.width_px, p.camera.height_px)
    (1, [[-1.0, -2.0, -3.0], [1.0, 2.0, 3.0]], (32, 24))
    """
    from pyafx.scene.timeline import scene_at
    from pyafx.shapes.scene2d import is_2d_scene

    time_s = float(time_s)
    W, H = (int(v) for v in size)
    cache = texture_cache if texture_cache is not None else {}
    state = scene_at(scene, time_s)
    if camera is None and viewpoint is None and is_2d_scene(scene):
        return _prepare_2d(scene, state, time_s, W, H, allow_outside, cache)   # MPEG-4 2D: shapes/scene2d.py
    found, pose = _collect_with_camera(state, time_s, camera, viewpoint, W, H, allow_outside)
    ctx_args = dict(base_dir=scene.base_dir, time_s=time_s, allow_outside=allow_outside,
                    x3d=scene.format == "x3d", texture_cache=cache)
    meshes, lines, points, warnings_ = _shape_drawables(found, ctx_args, pose)
    unreadable: list[str] = []
    surfels = _dibr_objects(state, time_s, allow_outside, cache, max_pixels, unreadable, max_memory, held_bytes)
    bounds = scene_bounds(meshes, surfels, found.points)
    if pose is None:
        cam = framing_camera(bounds, W, H)
        if found.needs_viewer:
            # LOD levels and Billboards depend on the camera, which framed the first guess
            found = collect(state, time_s, viewer=_viewer(cam), inline=found.inline)
            meshes, lines, points, warnings_ = _shape_drawables(found, ctx_args, cam)
        elif any(n.decl.name == "TextureCoordinateGenerator" for n in state.nodes()):
            # camera-space texture coordinates need the camera: tessellate again with it
            meshes, lines, points, warnings_ = _shape_drawables(found, ctx_args, cam)
    elif isinstance(camera, Camera):
        cam = pose            # the caller's camera, near/far included
    else:
        cam = _with_clip(pose, bounds, found)
    fog = None
    if found.fog is not None:
        node, _ = found.fog
        fog = (node.get("color"), float(node.get("visibilityRange")), str(node.get("fogType")))
    return Prepared(meshes=meshes, lines=lines, points=points, surfels=surfels, bounds=bounds, camera=cam,
                    lights=list(found.lights), mesh_groups=_light_groups(found, meshes),
                    headlight=found.headlight, background=found.background,
                    background_spec=_background_spec(found, ctx_args), fog=fog,
                    warnings=list(found.warnings) + list(warnings_) + unreadable, unreadable_dibr=unreadable)


def _prepare_2d(scene: Scene, state: Scene, time_s: float, W: int, H: int, allow_outside: bool,
                cache: dict) -> Prepared:
    """A 2D scene flat on z = 0 before an orthographic camera, unlit (docs/decisions.md)."""
    from pyafx.shapes.appearance import ShapeContext
    from pyafx.shapes.scene2d import layout_2d, view_2d

    ortho_size, units_per_px = view_2d(scene, W, H)
    ctx = ShapeContext(base_dir=scene.base_dir, time_s=time_s, allow_outside=allow_outside, texture_cache=cache)
    plane = layout_2d(state, ctx, units_per_px=units_per_px)
    # each later shape lies 0.001 nearer; the camera at z = 10 sees them all
    cam = Camera(position=(0.0, 0.0, 10.0), width_px=W, height_px=H, near=0.5, far=20.0, orthographic=True,
                 ortho_size=ortho_size)
    if plane.n_layers * 1e-3 > 9:
        raise RenderError(f"a 2D scene with {plane.n_layers} shapes has more than this renderer layers")
    return Prepared(meshes=plane.meshes, points=plane.points, bounds=scene_bounds(plane.meshes, []),
                    mesh_groups=[([], plane.meshes)],
                    camera=cam, headlight=False, background=plane.background,
                    warnings=list(dict.fromkeys(plane.warnings)))


def choose_camera(scene: Scene, size=(512, 512), *, camera=None, viewpoint=None, time_s: float = 0.0,
                  allow_outside: bool = False, texture_cache: dict | None = None, **deprecated) -> Camera:
    """The camera :func:`pyafx.pipeline.render_scene.render` would use (for orbits and tools).

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads('#VRML V2.0 utf8\\nViewpoint { position 0 1 7 } Shape { geometry Box { } }')
    >>> [float(v) for v in choose_camera(s, (16, 16)).position]
    [0.0, 1.0, 7.0]
    """
    time_s = float(renamed_keyword(deprecated, "time", "time_s", time_s, 0.0, "choose_camera"))
    if isinstance(camera, Camera):
        return camera.with_size(*size)
    return prepare(scene, time_s, size=size, camera=camera, viewpoint=viewpoint, allow_outside=allow_outside,
                   texture_cache=texture_cache).camera
