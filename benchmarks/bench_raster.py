"""Benchmark: rasterise + light + texture a 1M-triangle mesh at 1024×1024.

Run with ``python -m benchmarks.bench_raster [--triangles N] [--size PX]``.
Prints triangles/s, fragments/s and time per frame for the numba rasteriser
alone and for the full ``draw_mesh`` (interpolate, light, trilinear texture,
composite), plus the speed-up over the slow twin (``reference/raster.py``) on a
subset of the same mesh measured in the same run, and Mesa llvmpipe (via moderngl,
same thread count; ``pip install moderngl``) when it is installed: a depth-only frame
against our raster-only time, and a frame with the same two lights (Blinn-Phong) and
a trilinear-filtered (mip-mapped) texture against our full ``draw_mesh``. Each pair
alternates for ``--rounds`` (≥ 7) rounds; figures are medians.
The lit frame is also drawn the staged way (the fused fragment shader's slow twin, as
``draw_mesh`` shaded before it) in the same rounds, and each stage of the frame is
timed on its own. Targets (issue 25): raster ≤ 0.8× llvmpipe; lit textured frame ≤ 1.5×
llvmpipe.
"""

from __future__ import annotations

import argparse
import os

import numba
import numpy as np

from pyafx.drawables import Material, TriangleMesh
from pyafx.draw.camera import Camera
from pyafx.draw.framebuffer import Framebuffer
from pyafx.draw import raster as raster_mod
from pyafx.draw.fragment_shader import shade_fused
from pyafx.draw.mesh_draw import (_fused_arguments, apply_alpha_mode, composite, draw_mesh,
                                  shade_fragments_staged)
from pyafx.drawables.multitexture_spec import MultiTextureSpec
from pyafx.draw.raster import rasterize_triangles
from pyafx.reference.raster import rasterize_triangles_ref
from pyafx.draw.shading import PointLight, headlight
from pyafx.drawables.texture import Texture

from .common import alternate, best_of, median_of, print_load, record


def stage_breakdown(mesh: TriangleMesh, cam: Camera, lights, rounds: int) -> dict:
    """Median seconds of each stage of one lit, textured ``draw_mesh`` frame, run
    stage by stage as ``rasterize_triangles`` and ``draw_mesh`` run them."""
    size = cam.width_px
    pos = np.ascontiguousarray(mesh.positions, np.float32)
    view, params = raster_mod.camera_params(cam)
    W = H = size
    n_bands = (H + raster_mod.BAND_ROWS - 1) // raster_mod.BAND_ROWS
    st: dict[str, float] = {}
    st["framebuffer clear (colour + depth)"] = median_of(lambda: Framebuffer.create(size, size), rounds)
    fb = Framebuffer.create(size, size)

    def buffers():
        return (np.array(fb.depth, np.float32, copy=True, order="C"), np.full((H, W), -1, np.int32),
                np.zeros((H, W, 2), np.float32), np.zeros((H, W, 4), np.float32))
    st["raster: G-buffer allocation"] = median_of(buffers, rounds)
    setup = raster_mod._setup_all(pos, view, params, True, W, H)
    st["raster: triangle set-up (parallel)"] = median_of(
        lambda: raster_mod._setup_all(pos, view, params, True, W, H), rounds)
    st["raster: binning into 16-row bands (serial)"] = median_of(
        lambda: raster_mod._bin(setup[4], n_bands, raster_mod.BAND_ROWS), rounds)
    counts, items = raster_mod._bin(setup[4], n_bands, raster_mod.BAND_ROWS)
    order = raster_mod._band_order(n_bands)

    def raster_bands():
        z, prim, bary, dbary = buffers()
        raster_mod._raster_all(order, counts, items, raster_mod.BAND_ROWS, *setup, params[0] > 0.5,
                               params[5], z, prim, bary, dbary, True)
    st["raster: bands (parallel; includes the allocation)"] = median_of(raster_bands, rounds)
    g = rasterize_triangles(pos, cam, fb.depth, cull_back=True, derivatives=True)
    st["shade: visible-pixel list (flatnonzero)"] = median_of(lambda: np.flatnonzero(g.prim.ravel() >= 0), rounds)
    idx = np.flatnonzero(g.prim.ravel() >= 0)
    kw = _fused_arguments(mesh, cam, lights, 0.0, 0.0)
    planes = (g.prim.ravel(), g.bary.reshape(-1, 2), g.dbary.reshape(-1, 4))
    st["shade: fused fragment shader (interpolate + trilinear + 2 lights)"] = median_of(
        lambda: apply_alpha_mode(shade_fused(idx, *planes, **kw), "AUTO"), rounds)
    rgba = shade_fused(idx, *planes, **kw)
    depth = g.depth.ravel()[idx]
    st["composite"] = median_of(lambda: composite(fb, idx, rgba.copy(), depth), rounds)
    return st


def uv_sphere(nu: int, nv: int, radius: float = 1.0):
    """Corner arrays (positions, normals, uv) of a UV sphere with 2·nu·nv triangles."""
    U, V = np.meshgrid(np.linspace(0, 1, nu + 1, dtype=np.float32), np.linspace(0, 1, nv + 1, dtype=np.float32))
    th, ph = U * 2 * np.pi, V * np.pi
    P = np.stack([np.sin(ph) * np.sin(th), -np.cos(ph), np.sin(ph) * np.cos(th)], -1) * radius
    UV = np.stack([U * 8, V * 4], -1)
    a, b = (slice(0, -1), slice(0, -1)), (slice(0, -1), slice(1, None))
    c, d = (slice(1, None), slice(1, None)), (slice(1, None), slice(0, -1))
    def corners(A):
        return np.stack([A[a], A[b], A[c], A[a], A[c], A[d]], 2).reshape(-1, A.shape[-1]).astype(np.float32)
    return corners(P), corners(P / radius), corners(UV)


_LIT_VS = """#version 330
in vec3 p; in vec3 n; in vec2 uv; uniform mat4 mvp;
out vec3 vp; out vec3 vn; out vec2 vuv;
void main(){ vp = p; vn = n; vuv = uv; gl_Position = mvp * vec4(p, 1); }"""

# the same lighting as pyafx.draw.shading for a headlight and a point light at
# (2, 2, 3): ambient + diffuse + Blinn-Phong specular (shininess 0.3 -> 128 * 0.3),
# texture colour modulating the diffuse term
_LIT_FS = """#version 330
in vec3 vp; in vec3 vn; in vec2 vuv; uniform sampler2D tex; uniform vec3 eye;
out vec4 c;
void main(){
  vec3 N = normalize(vn); vec3 V = normalize(eye - vp);
  vec3 base = texture(tex, vuv).rgb * 0.8;
  vec3 col = 0.2 * base;
  vec3 L1 = V;                                   // headlight: from the eye
  vec3 H1 = normalize(L1 + V);
  col += base * max(dot(N, L1), 0.0) + 0.5 * pow(max(dot(N, H1), 0.0), 38.4);
  vec3 L2 = normalize(vec3(2.0, 2.0, 3.0) - vp); vec3 H2 = normalize(L2 + V);
  col += base * max(dot(N, L2), 0.0) + 0.5 * pow(max(dot(N, H2), 0.0), 38.4);
  c = vec4(col, 1.0);
}"""


def moderngl_frames(P: np.ndarray, N: np.ndarray, UV: np.ndarray, tex_rgb: np.ndarray, size: int,
                    threads: int):
    """``(depth_frame, lit_frame, renderer)``: callables drawing one llvmpipe frame each
    (depth-tested flat triangles; lit + trilinear textured), or ``(None, None, reason)``."""
    os.environ.setdefault("LP_NUM_THREADS", str(threads))
    try:
        import moderngl
        ctx = moderngl.create_standalone_context(backend="egl")
    except Exception as exc:  # noqa: BLE001 - any failure means "not available here"
        return None, None, f"moderngl/llvmpipe unavailable ({type(exc).__name__}: {exc})"
    flat = ctx.program(
        vertex_shader="#version 330\nin vec3 p; uniform mat4 mvp; void main(){gl_Position = mvp*vec4(p,1);}",
        fragment_shader="#version 330\nout vec4 c; void main(){c = vec4(1);}")
    lit = ctx.program(vertex_shader=_LIT_VS, fragment_shader=_LIT_FS)
    vbo = ctx.buffer(P.astype("f4").tobytes())
    vbo_n = ctx.buffer(N.astype("f4").tobytes())
    vbo_uv = ctx.buffer(UV.astype("f4").tobytes())
    vao = ctx.vertex_array(flat, [(vbo, "3f", "p")])
    vao_lit = ctx.vertex_array(lit, [(vbo, "3f", "p"), (vbo_n, "3f", "n"), (vbo_uv, "2f", "uv")])
    tex = ctx.texture(tex_rgb.shape[1::-1], 3, np.ascontiguousarray(tex_rgb).tobytes())
    tex.build_mipmaps()
    tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)     # trilinear
    tex.repeat_x = tex.repeat_y = True
    tex.use(0)
    fbo = ctx.framebuffer(color_attachments=[ctx.renderbuffer((size, size))],
                          depth_attachment=ctx.depth_renderbuffer((size, size)))
    fbo.use()
    ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
    f = 1.0 / np.tan(np.pi / 8)
    n, fa = 0.1, 100.0
    proj = np.array([[f, 0, 0, 0], [0, f, 0, 0], [0, 0, (fa + n) / (n - fa), 2 * fa * n / (n - fa)], [0, 0, -1, 0]])
    view = np.eye(4); view[2, 3] = -3.0
    mvp = (proj @ view).T.astype("f4").tobytes()
    flat["mvp"].write(mvp)
    lit["mvp"].write(mvp)
    lit["eye"].value = (0.0, 0.0, 3.0)
    lit["tex"].value = 0

    def depth_frame():
        fbo.clear(0, 0, 0, 1, depth=1.0)
        vao.render()
        fbo.read(components=1)  # forces completion

    def lit_frame():
        fbo.clear(0, 0, 0, 1, depth=1.0)
        vao_lit.render()
        fbo.read(components=3)

    return depth_frame, lit_frame, ctx.info.get("GL_RENDERER", "?")


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--triangles", type=int, default=1_000_000)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--subset", type=int, default=3000, help="triangles for the slow-twin comparison")
    ap.add_argument("--rounds", type=int, default=7)
    args = ap.parse_args(argv)
    nv = max(2, int(round(np.sqrt(args.triangles / 4))))
    nu = max(3, args.triangles // (2 * nv))
    P, N, UV = uv_sphere(nu, nv)
    T = len(P) // 3
    size = args.size
    cam = Camera(position=(0, 0, 3.0), width_px=size, height_px=size)
    rng = np.random.default_rng(0)
    tex_rgb = rng.integers(0, 256, (512, 512, 3), dtype=np.uint8)
    tex = Texture.from_array(tex_rgb)
    mesh = TriangleMesh(P, N, texcoords=[UV], textures=[MultiTextureSpec.single(tex)],
                        material=Material(specular=(0.5, 0.5, 0.5), shininess=0.3))
    lights = [headlight(cam), PointLight(location=(2, 2, 3))]
    threads = numba.get_num_threads()
    print(f"mesh: {T:,} triangles (UV sphere {nu}x{nv}), image {size}x{size}, numba threads: {threads}")

    # warm-up (compiles or loads the cache)
    rasterize_triangles(P[:300], cam, cull_back=True, derivatives=True)
    fb = Framebuffer.create(size, size)
    draw_mesh(TriangleMesh(P[:300], N[:300], texcoords=[UV[:300]], textures=mesh.textures,
                           material=mesh.material), cam, fb, lights)

    g = rasterize_triangles(P, cam, cull_back=True, derivatives=True)
    frags = int(g.mask.sum())
    la0 = print_load("start")
    rounds = max(7, args.rounds)
    gl_depth, gl_lit, gl_info = moderngl_frames(P, N, UV, tex_rgb, size, threads)

    def raster():
        rasterize_triangles(P, cam, cull_back=True, derivatives=True)

    def full():
        draw_mesh(mesh, cam, Framebuffer.create(size, size), lights)

    pair = {"raster": raster}
    if gl_depth is not None:
        pair["llvmpipe depth"] = gl_depth
    med_r = alternate(pair, rounds)
    t_r = med_r["raster"]
    t_r0 = best_of(lambda: rasterize_triangles(P, cam, cull_back=True), rounds, warm_up=False)
    def staged():       # draw_mesh as it was before the fused shader: the slow twin's passes
        fb = Framebuffer.create(size, size)
        g = rasterize_triangles(P, cam, fb.depth, cull_back=True, derivatives=True)
        idx = np.flatnonzero(g.prim.ravel() >= 0)
        rgba = shade_fragments_staged(mesh, g.prim.ravel()[idx], g.bary.reshape(-1, 2)[idx],
                                      g.dbary.reshape(-1, 4)[idx], cam, lights)
        composite(fb, idx, rgba, g.depth.ravel()[idx])

    pair = {"full": full, "staged": staged}
    if gl_lit is not None:
        pair["llvmpipe lit"] = gl_lit
    med_f = alternate(pair, rounds)
    t_f = med_f["full"]
    print(f"medians of {rounds} alternating rounds")
    print(f"raster only (G-buffer + derivatives): {t_r * 1e3:8.1f} ms/frame  "
          f"{T / t_r / 1e6:6.2f} M triangles/s  {frags / t_r / 1e6:6.2f} M fragments/s ({frags:,} pixels)")
    print(f"raster only (no derivatives)        : {t_r0 * 1e3:8.1f} ms/frame  {T / t_r0 / 1e6:6.2f} M triangles/s")
    print(f"full draw_mesh (lit, trilinear tex) : {t_f * 1e3:8.1f} ms/frame  {T / t_f / 1e6:6.2f} M triangles/s  "
          f"{frags / t_f / 1e6:6.2f} M fragments/s")
    print(f"  the same frame shaded in stages (the fused shader's slow twin, draw_mesh before it): "
          f"{med_f['staged'] * 1e3:.1f} ms -> fused / staged = {t_f / med_f['staged']:.2f}")
    res = dict(triangles=T, raster_s=t_r, raster_no_derivatives_s=t_r0, full_frame_s=t_f,
               staged_frame_s=med_f["staged"],
               raster_cpu_s=med_r.cpu["raster"], full_frame_cpu_s=med_f.cpu["full"])

    # slow twin on a contiguous subset (a band of the sphere facing the camera)
    k = min(args.subset, T)
    start = (T // 2 - k // 2) // 3 * 3
    sub = P[3 * start:3 * (start + k)]
    t_ref = best_of(lambda: rasterize_triangles_ref(sub, cam, cull_back=True), 1, warm_up=False)
    t_fast = best_of(lambda: rasterize_triangles(sub, cam, cull_back=True), 10, warm_up=False)
    print(f"slow twin on {k:,} triangles: {t_ref * 1e3:.1f} ms, fast: {t_fast * 1e3:.2f} ms "
          f"→ fast/twin speed-up {t_ref / t_fast:,.0f}x "
          f"(twin {k / t_ref:,.0f} triangles/s)")
    res["twin_ratio"] = t_ref / t_fast

    if gl_depth is None:
        print(f"llvmpipe: skipped — {gl_info}")
    else:
        t_gl, t_gl_lit = med_r["llvmpipe depth"], med_f["llvmpipe lit"]
        print(f"llvmpipe ({gl_info}, LP_NUM_THREADS={os.environ['LP_NUM_THREADS']}): "
              f"depth-only {t_gl * 1e3:.1f} ms/frame → our raster-only / llvmpipe = {t_r / t_gl:.2f} "
              f"[target <= 0.8]; lit + trilinear textured {t_gl_lit * 1e3:.1f} ms/frame → our full "
              f"draw_mesh / llvmpipe = {t_f / t_gl_lit:.2f} [target <= 1.5]")
        # llvmpipe's threads run in this process, so process CPU counts its work as it
        # counts ours: the ratio that holds when the load takes cores away from either
        c_r, c_gl = med_r.cpu["raster"], med_r.cpu["llvmpipe depth"]
        c_f, c_gl_lit = med_f.cpu["full"], med_f.cpu["llvmpipe lit"]
        print(f"  process CPU per frame: raster-only {c_r * 1e3:.1f} vs llvmpipe depth-only "
              f"{c_gl * 1e3:.1f} ms = {c_r / c_gl:.2f}; lit frame {c_f * 1e3:.1f} vs llvmpipe lit "
              f"{c_gl_lit * 1e3:.1f} ms = {c_f / c_gl_lit:.2f}")
        res.update(llvmpipe=gl_info, llvmpipe_depth_s=t_gl, llvmpipe_lit_s=t_gl_lit,
                   raster_vs_llvmpipe=t_r / t_gl, full_vs_llvmpipe_lit=t_f / t_gl_lit,
                   llvmpipe_depth_cpu_s=c_gl, llvmpipe_lit_cpu_s=c_gl_lit,
                   raster_vs_llvmpipe_cpu=c_r / c_gl, full_vs_llvmpipe_lit_cpu=c_f / c_gl_lit)
    st = stage_breakdown(mesh, cam, lights, rounds)
    print(f"stages of the lit, textured frame (medians of {rounds}; run one by one):")
    for name, t in st.items():
        print(f"  {name:<68s} {t * 1e3:7.1f} ms")
    res["stages_ms"] = {k: round(v * 1e3, 2) for k, v in st.items()}
    res.update(load_average_start=la0, load_average_end=print_load("end"))
    return record("bench_raster", **res)


if __name__ == "__main__":
    main()
