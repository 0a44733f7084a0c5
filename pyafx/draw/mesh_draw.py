"""Draw TriangleMeshes (and line / point sets) into a Framebuffer.

raster → shade the pixels won: lit meshes with at most one VRML97 texture in one
fused pass per fragment (:mod:`pyafx.draw.fragment_shader`: interpolate, texture,
light), the rest in stages (interpolate per-corner attributes → light (VRML97) →
texture (VRML97 Table 4.5 single texture, or MultiTexture stages)) → composite.

Texturing and lighting rules implemented (ISO/IEC 14772-1 §4.14.3, Table 4.5
lit / Table 4.6 unlit; ``C`` = vertex colour, ``OD`` = the diffuse colour fed to
the lighting equation, ``I``/``A`` = texture intensity/alpha):

=====================  ==========================  ==========================  ==========
texture                lit: OD                     unlit: colour               alpha
=====================  ==========================  ==========================  ==========
none                   C or material diffuse       C or white                  1 − T (× C alpha)
1 comp. (intensity)    I × (C or material diffuse) I × (C or white)            1 − T
2 comp. (int.+alpha)   I × (C or material diffuse) I × (C or white)            A
3 comp. (RGB)          texture RGB                 texture RGB                 1 − T
4 comp. (RGBA)         texture RGB                 texture RGB                 A
=====================  ==========================  ==========================  ==========

(``T`` = material transparency; unlit ⇒ ``T = 0``.) MultiTexture (docs/standard.md §3):
the DIFFUSE source is the lit material (OD = C or material diffuse) with alpha
``1 − T``; the SPECULAR source is the specular term; when no stage uses the
SPECULAR source the specular term is added after the last stage (as fixed-
function pipelines do); ``transparent`` selects whether the combined alpha or
the material alpha is used. X3D 4 ``Appearance.alphaMode`` (carried on the mesh):
MASK alpha-tests the combined alpha against ``alphaCutoff`` (kept fragments are
opaque), OPAQUE forces alpha 1 (:func:`apply_alpha_mode`).

Compositing: a pixel with alpha ≥ 1 − 1/512 is opaque (colour and depth
written); 0 < alpha < that is blended *over* the framebuffer colour without
writing depth; alpha 0 writes nothing. Only the nearest layer of one mesh is
blended (the G-buffer keeps one fragment per pixel); :func:`draw_meshes` draws
opaque meshes first, then transparent ones back to front by centroid depth.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from pyafx.base.numba_cache import njit, prange  # numba itself: on first call

from pyafx.drawables import Material, TriangleMesh
from pyafx.draw.camera import Camera
from pyafx.draw.fragment_shader import shade_fused
from pyafx.draw.framebuffer import Framebuffer
from pyafx.draw.multitexture import MultiTextureSpec, as_spec, run_stages
from pyafx.draw.raster import GBuffer, rasterize_lines, rasterize_points, rasterize_triangles
from pyafx.draw.shading import Light, light_vrml97, view_vectors
from pyafx.drawables.texture import apply_texture_transform, transform_derivatives

#: Alpha at or above this counts as opaque (writes depth).
OPAQUE_ALPHA = 1.0 - 1.0 / 512.0


@njit(cache=True, parallel=True)
def _interp_kernel(attr, tri, bary, out):
    for m in prange(tri.shape[0]):
        i = 3 * np.int64(tri[m])
        b1 = bary[m, 0]
        b2 = bary[m, 1]
        for c in range(attr.shape[1]):
            a0 = attr[i, c]
            out[m, c] = a0 + (attr[i + 1, c] - a0) * b1 + (attr[i + 2, c] - a0) * b2


@njit(cache=True, parallel=True)
def _interp_deriv_kernel(attr, tri, dbary, out):
    C = attr.shape[1]
    for m in prange(tri.shape[0]):
        i = 3 * np.int64(tri[m])
        for c in range(C):
            e1 = attr[i + 1, c] - attr[i, c]
            e2 = attr[i + 2, c] - attr[i, c]
            out[m, c] = e1 * dbary[m, 0] + e2 * dbary[m, 1]
            out[m, C + c] = e1 * dbary[m, 2] + e2 * dbary[m, 3]


def interpolate(attr: np.ndarray, tri: np.ndarray, bary: np.ndarray) -> np.ndarray:
    """Interpolate a per-corner attribute at pixels.

    Parameters
    ----------
    attr : (T*3, C) float
        Per-corner values.
    tri : (M,) int
        Triangle index per pixel.
    bary : (M, 2) float32
        ``(b1, b2)`` per pixel (``b0 = 1 − b1 − b2``).

    Returns
    -------
    (M, C) float32

    Examples
    --------
    >>> import numpy as np
    >>> a = np.array([[0.0], [1.0], [2.0]], np.float32)
    >>> interpolate(a, np.array([0]), np.array([[0.5, 0.25]], np.float32)).tolist()
    [[1.0]]
    """
    a = np.ascontiguousarray(attr, np.float32)
    out = np.empty((len(tri), a.shape[1]), np.float32)
    _interp_kernel(a, np.ascontiguousarray(tri, np.int32), np.ascontiguousarray(bary, np.float32), out)
    return out


def _interp_derivs(attr: np.ndarray, tri: np.ndarray, dbary: np.ndarray) -> np.ndarray:
    """Screen derivatives ``(da/dx, da/dy)`` of a 2-component attribute → (M, 4)."""
    a = np.ascontiguousarray(attr, np.float32)
    out = np.empty((len(tri), 2 * a.shape[1]), np.float32)
    _interp_deriv_kernel(a, np.ascontiguousarray(tri, np.int32),
                         np.ascontiguousarray(dbary, np.float32), out)
    return out


def face_normals(positions: np.ndarray) -> np.ndarray:
    """Per-corner flat normals ``(T*3, 3) float32`` of counter-clockwise triangles.

    Examples
    --------
    >>> import numpy as np
    >>> face_normals(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32))[0].tolist()
    [0.0, 0.0, 1.0]
    """
    p = np.asarray(positions, np.float32).reshape(-1, 3, 3)
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    return np.repeat(n, 3, axis=0).astype(np.float32)


def mesh_is_transparent(mesh: TriangleMesh) -> bool:
    """True when some pixel of the mesh may be blended rather than overwritten.

    ``alphaMode`` MASK and OPAQUE never blend (their fragments are opaque or discarded).
    """
    if mesh.alpha_mode in ("MASK", "OPAQUE"):
        return False
    if mesh.material is not None and mesh.material.transparency > 0:
        return True
    if mesh.colors is not None and np.any(mesh.colors[:, 3] < 1):
        return True
    spec = as_spec(mesh.textures)
    if spec is None:
        return False
    if spec.vrml97:
        tex = spec.stages[0].texture
        return tex is not None and tex.has_alpha
    return spec.transparent


def _stage_texture(stage, time: float):
    tex = stage.texture
    # Time-dependent textures (MovieTexture) expose frame(time) -> Texture.
    if tex is not None and hasattr(tex, "frame"):
        tex = tex.frame(time)
    return tex


def _sample_stages(mesh: TriangleMesh, spec: MultiTextureSpec, tri, bary, dbary, time, lod_bias):
    M = len(tri)
    out = []
    for stage in spec.stages:
        tex = _stage_texture(stage, time)
        if tex is None:
            out.append(np.ones((M, 4), np.float32))
            continue
        if mesh.texcoords:
            tc = mesh.texcoords[min(stage.texcoord_index, len(mesh.texcoords) - 1)]
            uv = apply_texture_transform(interpolate(tc, tri, bary), stage.transform)
            duv = None
            if dbary is not None:
                duv = transform_derivatives(_interp_derivs(tc, tri, dbary), stage.transform)
        else:
            uv, duv = np.zeros((M, 2), np.float32), None
        out.append(tex.sample(uv, duv, lod_bias=lod_bias))
    return out, [_stage_texture(s, time) for s in spec.stages]


def _fused_arguments(mesh: TriangleMesh, camera: Camera, lights: Sequence[Light], time: float,
                     lod_bias: float) -> dict | None:
    """Keyword arguments of :func:`~pyafx.draw.fragment_shader.shade_fused` for ``mesh``, or
    None where the fused shader does not apply (unlit, MultiTexture, an empty texture
    slot, a texture without coordinates): the staged path shades those."""
    mat = mesh.material
    spec = as_spec(mesh.textures)
    if mat is None or (spec is not None and not spec.vrml97):
        return None
    texture = texcoords = transform = None
    if spec is not None:
        stage = spec.stages[0]
        texture = _stage_texture(stage, time)
        if texture is None or not mesh.texcoords:
            return None
        texcoords = mesh.texcoords[min(stage.texcoord_index, len(mesh.texcoords) - 1)]
        transform = stage.transform
    return dict(positions=mesh.positions,
                normals=mesh.normals if mesh.normals is not None else face_normals(mesh.positions),
                colors=mesh.colors, texcoords=texcoords, texture=texture, transform=transform,
                material=mat, lights=lights, eye=camera.position,
                view_dir=(camera.rotation @ np.array([0.0, 0.0, -1.0])) if camera.orthographic else None,
                two_sided=not mesh.solid, lod_bias=lod_bias)


def shade_fragments(mesh: TriangleMesh, tri: np.ndarray, bary: np.ndarray,
                    dbary: np.ndarray | None, camera: Camera, lights: Sequence[Light], *,
                    time_s: float = 0.0, lod_bias: float = 0.0) -> np.ndarray:
    """Colour of M fragments of ``mesh``: lighting + texturing, straight RGBA.

    Lit meshes with no texture or one VRML97 texture go through the fused fragment
    shader (:mod:`pyafx.draw.fragment_shader`, one pass per fragment); the rest
    through :func:`shade_fragments_staged`, which is also the fused shader's slow twin.
    Parameters and result as :func:`shade_fragments_staged`.

    Examples
    --------
    >>> import numpy as np
    >>> from pyafx.drawables import Material, TriangleMesh
    >>> mesh = TriangleMesh(np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], np.float32),
    ...                     material=Material(diffuse=(1, 0, 0)))
    >>> cam = Camera(position=(0, 0, 5), width_px=16, height_px=16)
    >>> from pyafx.draw.shading import headlight
    >>> shade_fragments(mesh, np.array([0]), np.float32([[0.3, 0.3]]), None, cam,
    ...                 [headlight(cam)]).round(3).tolist()
    [[1.0, 0.0, 0.0, 1.0]]
    """
    kw = _fused_arguments(mesh, camera, lights, time_s, lod_bias)
    if kw is None:
        return shade_fragments_staged(mesh, tri, bary, dbary, camera, lights, time_s=time_s,
                                      lod_bias=lod_bias)
    rgba = shade_fused(np.arange(len(tri)), tri, bary, dbary, **kw)
    return apply_alpha_mode(rgba, mesh.alpha_mode, mesh.alpha_cutoff)


def shade_fragments_staged(mesh: TriangleMesh, tri: np.ndarray, bary: np.ndarray,
                           dbary: np.ndarray | None, camera: Camera, lights: Sequence[Light], *,
                           time_s: float = 0.0, lod_bias: float = 0.0) -> np.ndarray:
    """Colour of M fragments of ``mesh``, one pass over all fragments per step.

    Interpolation, texture sampling, the lighting equation
    (:func:`~pyafx.draw.shading.light_vrml97`, numpy) and the MultiTexture stages each
    run over every fragment in turn. The general path (MultiTexture, unlit meshes) and
    the slow twin of the fused fragment shader.

    Parameters
    ----------
    mesh : TriangleMesh
    tri : (M,) int
        Triangle per fragment.
    bary : (M, 2) float32
        Perspective-correct ``(b1, b2)``.
    dbary : (M, 4) float32 or None
        Barycentric screen derivatives (texture LOD); None ⇒ no mip filtering.
    camera : Camera
    lights : sequence of lights (world space; include the headlight if on)

    Returns
    -------
    (M, 4) float32 in [0, 1]
    """
    time = time_s
    M = len(tri)
    mat: Material | None = mesh.material
    spec = as_spec(mesh.textures)
    C = interpolate(mesh.colors, tri, bary) if mesh.colors is not None else None
    texcols, textures = ([], []) if spec is None else _sample_stages(
        mesh, spec, tri, bary, dbary, time, lod_bias)
    base_rgb = (C[:, :3] if C is not None else
                np.broadcast_to(np.asarray(mat.diffuse if mat is not None else (1.0, 1.0, 1.0),
                                           np.float32), (M, 3)))
    base_alpha = np.full(M, 1.0 - (mat.transparency if mat is not None else 0.0), np.float32)
    if C is not None:
        base_alpha = base_alpha * C[:, 3]
    single = spec is not None and spec.vrml97
    if single:
        tex, A1 = textures[0], texcols[0]
        n_comp = 4 if tex is None else tex.n_components
        # Table 4.5/4.6: RGB textures replace the diffuse colour, grey ones modulate it.
        od = A1[:, :3] if n_comp >= 3 else A1[:, :1] * base_rgb
        alpha = A1[:, 3] if n_comp in (2, 4) else base_alpha
    else:
        od, alpha = base_rgb, base_alpha
    out = np.empty((M, 4), np.float32)
    if mat is not None:
        P = interpolate(mesh.positions, tri, bary)
        nrm = mesh.normals if mesh.normals is not None else face_normals(mesh.positions)
        N = interpolate(nrm, tri, bary)
        view_dir = (camera.rotation @ np.array([0.0, 0.0, -1.0])) if camera.orthographic else None
        V = view_vectors(P, camera.position, view_dir)
        diff, specl = light_vrml97(P, N, V, mat, lights, od, two_sided=not mesh.solid)
    else:
        diff, specl = np.asarray(od, np.float32), np.zeros((M, 3), np.float32)
    if spec is None or single:
        out[:, :3] = diff + specl
        out[:, 3] = alpha
    else:
        D = np.empty((M, 4), np.float32)
        D[:, :3] = np.clip(diff, 0.0, 1.0)
        D[:, 3] = alpha
        res = run_stages(spec, texcols, D, np.clip(specl, 0.0, 1.0))
        out[:, :3] = res[:, :3] if spec.uses_specular else res[:, :3] + specl
        # MASK tests the combined alpha even though it does not blend
        out[:, 3] = res[:, 3] if spec.transparent or mesh.alpha_mode == "MASK" else alpha
    np.clip(out, 0.0, 1.0, out=out)
    return apply_alpha_mode(out, mesh.alpha_mode, mesh.alpha_cutoff)


def apply_alpha_mode(rgba: np.ndarray, alpha_mode: str, cutoff: float = 0.5) -> np.ndarray:
    """X3D 4 ``Appearance.alphaMode`` on shaded fragments (in place).

    ``MASK``: alpha ≥ ``cutoff`` ⇒ opaque, else 0 (the fragment is discarded —
    :func:`composite` writes nothing for alpha 0). ``OPAQUE``: alpha forced to 1.
    ``AUTO`` / ``BLEND``: unchanged (blending is decided by :func:`mesh_is_transparent`).

    Examples
    --------
    >>> import numpy as np
    >>> a = np.array([[1, 1, 1, 0.2], [1, 1, 1, 0.5], [1, 1, 1, 0.9]], np.float32)
    >>> apply_alpha_mode(a.copy(), "MASK", 0.5)[:, 3].tolist()
    [0.0, 1.0, 1.0]
    >>> apply_alpha_mode(a.copy(), "OPAQUE")[:, 3].tolist()
    [1.0, 1.0, 1.0]
    """
    if alpha_mode == "MASK":
        rgba[:, 3] = np.where(rgba[:, 3] >= np.float32(cutoff), np.float32(1.0), np.float32(0.0))
    elif alpha_mode == "OPAQUE":
        rgba[:, 3] = 1.0
    return rgba


def _rows(a: np.ndarray) -> np.ndarray:
    """``(n, 4) float32`` C-contiguous → a ``(n,)`` view of 16-byte records."""
    return a.view(np.dtype((np.void, 16))).reshape(-1)


def composite(fb: Framebuffer, idx: np.ndarray, rgba: np.ndarray, depth: np.ndarray) -> None:
    """Write fragments into ``fb``: opaque ones overwrite colour and depth, the rest blend "over".

    Parameters
    ----------
    fb : Framebuffer
    idx : (M,) int
        Flat pixel indices ``y * W + x`` (each pixel at most once).
    rgba : (M, 4) float32
        Straight RGBA.
    depth : (M,) float32
        Fragment depth (written for opaque fragments only).

    Examples
    --------
    >>> import numpy as np
    >>> fb = Framebuffer.create(2, 1, background=(0, 0, 1, 1))
    >>> composite(fb, np.array([0, 1]), np.array([[1, 0, 0, 1], [1, 0, 0, 0.5]], np.float32),
    ...           np.array([1.0, 1.0], np.float32))
    >>> fb.color[0].tolist(), fb.depth[0].tolist()
    ([[1.0, 0.0, 0.0, 1.0], [0.5, 0.0, 0.5, 1.0]], [1.0, inf])
    """
    color = fb.color.reshape(-1, 4)  # views: writes land in fb
    zbuf = fb.depth.reshape(-1)
    a = rgba[:, 3]
    op = a >= OPAQUE_ALPHA
    if np.all(op):
        rgba[:, 3] = 1.0
        # one 16-byte record per pixel: a 1-D scatter is 7x faster than numpy's
        # row-wise 2-D fancy assignment (2 ms against 16 ms for 600k pixels)
        _rows(color)[idx] = _rows(np.ascontiguousarray(rgba, np.float32))
        zbuf[idx] = depth
        return
    if np.any(op):
        o = idx[op]
        color[o, :3] = rgba[op, :3]
        color[o, 3] = 1.0
        zbuf[o] = depth[op]
    bl = (~op) & (a > 0)
    if np.any(bl):
        b = idx[bl]
        s = rgba[bl]
        dst = color[b]
        sa, da = s[:, 3:4], dst[:, 3:4]
        out_a = sa + da * (1.0 - sa)
        color[b, :3] = (s[:, :3] * sa + dst[:, :3] * da * (1.0 - sa)) / np.maximum(out_a, 1e-12)
        color[b, 3] = out_a[:, 0]


def draw_mesh(mesh: TriangleMesh, camera: Camera, fb: Framebuffer, lights: Sequence[Light] = (), *,
              time_s: float = 0.0, lod_bias: float = 0.0) -> int:
    """Rasterise, light, texture and composite one mesh into ``fb``.

    Parameters
    ----------
    mesh : TriangleMesh
        ``mesh.textures`` holds ``[MultiTextureSpec]`` (or ``[Texture]``, or ``[]``).
    camera : Camera
        Same size as ``fb``.
    fb : Framebuffer
        Colour and the shared depth buffer are updated in place.
    lights : sequence of lights
        World space; add :func:`~pyafx.draw.shading.headlight` if it is on.
    time_s : float
        Seconds; forwarded to time-dependent textures (``frame(time)``); ``time=`` is deprecated.
    lod_bias : float
        Texture level-of-detail bias.

    Returns
    -------
    int
        Number of pixels the mesh won the depth test for.

    Examples
    --------
    >>> import numpy as np
    >>> from pyafx.drawables import TriangleMesh
    >>> fb = Framebuffer.create(16, 16)
    >>> tri = TriangleMesh(np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], np.float32))
    >>> draw_mesh(tri, Camera(position=(0, 0, 5), width_px=16, height_px=16), fb)
    32
    >>> fb.color[8, 8].tolist()
    [1.0, 1.0, 1.0, 1.0]
    """
    time = time_s
    if (camera.width_px, camera.height_px) != (fb.width_px, fb.height_px):
        raise ValueError("camera and framebuffer sizes differ")
    if mesh.n_triangles == 0:
        return 0
    spec = as_spec(mesh.textures)
    g = rasterize_triangles(mesh.positions, camera, fb.depth, cull_back=mesh.solid,
                            derivatives=spec is not None)
    # flat indices: one gather per G-buffer plane instead of 2-D fancy indexing
    idx = np.flatnonzero(g.prim.ravel() >= 0)
    if len(idx) == 0:
        return 0
    kw = _fused_arguments(mesh, camera, lights, time, lod_bias)
    if kw is not None:      # the fused shader reads the G-buffer planes at idx itself
        rgba = apply_alpha_mode(shade_fused(idx, g.prim.ravel(), g.bary.reshape(-1, 2),
                                            None if g.dbary is None else g.dbary.reshape(-1, 4), **kw),
                                mesh.alpha_mode, mesh.alpha_cutoff)
    else:
        tri = g.prim.ravel()[idx]
        bary = g.bary.reshape(-1, 2)[idx]
        dbary = g.dbary.reshape(-1, 4)[idx] if g.dbary is not None else None
        rgba = shade_fragments_staged(mesh, tri, bary, dbary, camera, lights, time_s=time,
                                      lod_bias=lod_bias)
    composite(fb, idx, rgba, g.depth.ravel()[idx])
    return len(idx)


def centroid_depth(mesh: TriangleMesh, camera: Camera) -> float:
    """Camera-space depth of the mean corner position (transparency sort key)."""
    p = np.nanmean(mesh.positions.astype(np.float64), axis=0)
    v = camera.view_matrix()
    return float(-(v[2, :3] @ p + v[2, 3]))


def draw_meshes(meshes: Sequence[TriangleMesh], camera: Camera, fb: Framebuffer,
                lights: Sequence[Light] = (), *, time_s: float = 0.0) -> None:
    """Draw opaque meshes (in order), then transparent ones back to front.

    Examples
    --------
    >>> import numpy as np
    >>> from pyafx.drawables import TriangleMesh, Material
    >>> quad = lambda z: np.array([[-1, -1, z], [1, -1, z], [0, 1, z]], np.float32)
    >>> cam = Camera(position=(0, 0, 5), width_px=16, height_px=16)
    >>> glass = TriangleMesh(quad(1), material=Material(emissive=(1, 0, 0), diffuse=(0, 0, 0), transparency=0.5))
    >>> wall = TriangleMesh(quad(0), material=Material(emissive=(0, 0, 1), diffuse=(0, 0, 0)))
    >>> fb = Framebuffer.create(16, 16, background=(0, 0, 0, 1))
    >>> draw_meshes([glass, wall], cam, fb)
    >>> fb.color[9, 8].round(2).tolist()
    [0.5, 0.0, 0.5, 1.0]
    """
    time = time_s
    opaque = [m for m in meshes if not mesh_is_transparent(m)]
    clear = [m for m in meshes if mesh_is_transparent(m)]
    clear.sort(key=lambda m: -centroid_depth(m, camera))
    for m in opaque + clear:
        draw_mesh(m, camera, fb, lights, time_s=time)


def _unlit(g: GBuffer, colors, color, n_per: int) -> tuple:
    idx = np.flatnonzero(g.prim.ravel() >= 0)
    p = g.prim.ravel()[idx].astype(np.int64)
    if colors is not None:
        c = np.asarray(colors, np.float32).reshape(-1, 4)
        if n_per == 2:
            t = g.bary.reshape(-1, 2)[idx, 0:1]
            rgba = c[2 * p] * (1.0 - t) + c[2 * p + 1] * t
        else:
            rgba = c[p]
    else:
        rgba = np.broadcast_to(np.asarray(color, np.float32), (len(idx), 4)).copy()
    return idx, np.clip(rgba, 0.0, 1.0), g.depth.ravel()[idx]


def draw_lines(positions: np.ndarray, camera: Camera, fb: Framebuffer, colors: np.ndarray | None = None,
               color=(1.0, 1.0, 1.0, 1.0)) -> int:
    """Draw unlit 1-px segments (IndexedLineSet: per-vertex colour or one colour).

    Parameters
    ----------
    positions : (L*2, 3) float32
        Segment end points, 2 rows per segment.
    colors : (L*2, 4) float32, optional
        Per end point colour (interpolated along the segment).
    color : (4,) RGBA used when ``colors`` is None (VRML: Material emissiveColor).

    Examples
    --------
    >>> import numpy as np
    >>> fb = Framebuffer.create(16, 16)
    >>> draw_lines(np.array([[-1, 0.1, 0], [1, 0.1, 0]], np.float32),
    ...            Camera(position=(0, 0, 5), width_px=16, height_px=16), fb) > 0
    True
    """
    g = rasterize_lines(positions, camera, fb.depth)
    idx, rgba, d = _unlit(g, colors, color, 2)
    composite(fb, idx, rgba, d)
    return len(idx)


def draw_points(positions: np.ndarray, camera: Camera, fb: Framebuffer, colors: np.ndarray | None = None,
                color=(1.0, 1.0, 1.0, 1.0)) -> int:
    """Draw unlit 1-px points (PointSet).

    Examples
    --------
    >>> fb = Framebuffer.create(16, 16)
    >>> draw_points([[0.0, 0.0, 0.0]], Camera(position=(0, 0, 5), width_px=16, height_px=16), fb)
    1
    """
    g = rasterize_points(positions, camera, fb.depth)
    idx, rgba, d = _unlit(g, colors, color, 1)
    composite(fb, idx, rgba, d)
    return len(idx)
