"""Benchmark: rasterise + light + texture a 1M-triangle mesh at 1024×1024.

Run with ``python -m benchmarks.bench_raster [--triangles N] [--size PX]``.
Prints triangles/s, fragments/s and time per frame for the numba rasteriser
alone and for the full ``draw_mesh`` (interpolate, light, trilinear texture,
composite), plus the speed-up over the slow twin (``reference/raster.py``) on a
subset of the same mesh measured in the same run, and optionally Mesa llvmpipe
(via moderngl, same thread count) when it is installed.
"""

from __future__ import annotations

import argparse
import os

import numba
import numpy as np

from pyafx.drawables import Material, TriangleMesh
from pyafx.draw.camera import Camera
from pyafx.draw.framebuffer import Framebuffer
from pyafx.draw.mesh_draw import draw_mesh
from pyafx.drawables.multitexture_spec import MultiTextureSpec
from pyafx.draw.raster import rasterize_triangles
from pyafx.reference.raster import rasterize_triangles_ref
from pyafx.draw.shading import PointLight, headlight
from pyafx.drawables.texture import Texture

from .common import best_of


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


def bench_moderngl(pos: np.ndarray, size: int, threads: int):
    """Mesa llvmpipe time per frame (depth-tested flat triangles), or a reason it is unavailable."""
    os.environ.setdefault("LP_NUM_THREADS", str(threads))
    try:
        import moderngl
        ctx = moderngl.create_standalone_context(backend="egl")
    except Exception as exc:  # noqa: BLE001 - any failure means "not available here"
        return None, f"moderngl/llvmpipe unavailable ({type(exc).__name__}: {exc})"
    prog = ctx.program(
        vertex_shader="#version 330\nin vec3 p; uniform mat4 mvp; void main(){gl_Position = mvp*vec4(p,1);}",
        fragment_shader="#version 330\nout vec4 c; void main(){c = vec4(1);}")
    vbo = ctx.buffer(pos.astype("f4").tobytes())
    vao = ctx.vertex_array(prog, [(vbo, "3f", "p")])
    fbo = ctx.framebuffer(color_attachments=[ctx.renderbuffer((size, size))],
                          depth_attachment=ctx.depth_renderbuffer((size, size)))
    fbo.use()
    ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
    f = 1.0 / np.tan(np.pi / 8)
    n, fa = 0.1, 100.0
    proj = np.array([[f, 0, 0, 0], [0, f, 0, 0], [0, 0, (fa + n) / (n - fa), 2 * fa * n / (n - fa)], [0, 0, -1, 0]])
    view = np.eye(4); view[2, 3] = -3.0
    prog["mvp"].write((proj @ view).T.astype("f4").tobytes())
    def frame():
        fbo.clear(0, 0, 0, 1, depth=1.0)
        vao.render()
        fbo.read(components=1)  # forces completion
    frame()
    return best_of(frame, 3, warm_up=False), ctx.info.get("GL_RENDERER", "?")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--triangles", type=int, default=1_000_000)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--subset", type=int, default=3000, help="triangles for the slow-twin comparison")
    args = ap.parse_args(argv)
    nv = max(2, int(round(np.sqrt(args.triangles / 4))))
    nu = max(3, args.triangles // (2 * nv))
    P, N, UV = uv_sphere(nu, nv)
    T = len(P) // 3
    size = args.size
    cam = Camera(position=(0, 0, 3.0), width_px=size, height_px=size)
    rng = np.random.default_rng(0)
    tex = Texture.from_array(rng.integers(0, 256, (512, 512, 3), dtype=np.uint8))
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
    t_r = best_of(lambda: rasterize_triangles(P, cam, cull_back=True, derivatives=True), 5, warm_up=False)
    t_r0 = best_of(lambda: rasterize_triangles(P, cam, cull_back=True), 5, warm_up=False)

    def full():
        draw_mesh(mesh, cam, Framebuffer.create(size, size), lights)
    t_f = best_of(full, 3, warm_up=False)
    print(f"raster only (G-buffer + derivatives): {t_r * 1e3:8.1f} ms/frame  "
          f"{T / t_r / 1e6:6.2f} M triangles/s  {frags / t_r / 1e6:6.2f} M fragments/s ({frags:,} pixels)")
    print(f"raster only (no derivatives)        : {t_r0 * 1e3:8.1f} ms/frame  {T / t_r0 / 1e6:6.2f} M triangles/s")
    print(f"full draw_mesh (lit, trilinear tex) : {t_f * 1e3:8.1f} ms/frame  {T / t_f / 1e6:6.2f} M triangles/s  "
          f"{frags / t_f / 1e6:6.2f} M fragments/s")

    # slow twin on a contiguous subset (a band of the sphere facing the camera)
    k = min(args.subset, T)
    start = (T // 2 - k // 2) // 3 * 3
    sub = P[3 * start:3 * (start + k)]
    t_ref = best_of(lambda: rasterize_triangles_ref(sub, cam, cull_back=True), 1, warm_up=False)
    t_fast = best_of(lambda: rasterize_triangles(sub, cam, cull_back=True), 10, warm_up=False)
    print(f"slow twin on {k:,} triangles: {t_ref * 1e3:.1f} ms, fast: {t_fast * 1e3:.2f} ms "
          f"→ fast/twin speed-up {t_ref / t_fast:,.0f}x "
          f"(twin {k / t_ref:,.0f} triangles/s)")

    t_gl, info = bench_moderngl(P, size, threads)
    if t_gl is None:
        print(f"llvmpipe: skipped — {info}")
    else:
        print(f"llvmpipe ({info}, LP_NUM_THREADS={os.environ['LP_NUM_THREADS']}): {t_gl * 1e3:.1f} ms/frame "
              f"(depth-only flat shading) → our raster-only time / llvmpipe = {t_r / t_gl:.2f}")


if __name__ == "__main__":
    main()
