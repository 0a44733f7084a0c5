"""The generated MultiTexture GLSL (pyafx/view/glsl.py) against render/multitexture.py:
every mode, separate alpha modes and every function, run on the GPU of a real headless
Chromium over random arguments and compared with :func:`combine_stage`."""

from __future__ import annotations

import numpy as np
import pytest

from pyafx.draw.multitexture import combine_stage, encode_mode
from pyafx.scene.nodes.texture import FUNCTION_NAMES, MODE_NAMES
from pyafx.view.glsl import MODE_GLSL, multitexture_glsl

RUN_JS = r"""
const [lib, N, inputs, cases] = arguments;
const c = document.createElement('canvas');
c.width = N; c.height = 1;
const gl = c.getContext('webgl2');
if (!gl.getExtension('EXT_color_buffer_float')) return 'no float targets';
const sh = (type, src) => { const s = gl.createShader(type); gl.shaderSource(s, src); gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s)); return s; };
const prog = gl.createProgram();
gl.attachShader(prog, sh(gl.VERTEX_SHADER, `#version 300 es
void main() { vec2 p = vec2(float((gl_VertexID & 1) * 4 - 1), float((gl_VertexID & 2) * 2 - 1));
  gl_Position = vec4(p, 0.0, 1.0); }`));
gl.attachShader(prog, sh(gl.FRAGMENT_SHADER, `#version 300 es
precision highp float; precision highp int;
${lib}
uniform sampler2D A1t, A2t, Pt, Xt;
uniform int mode, func;
uniform float f;
out vec4 o;
void main() {
  ivec2 ij = ivec2(gl_FragCoord.xy);
  o = mt_combine(texelFetch(A1t, ij, 0), texelFetch(A2t, ij, 0), mode, func, texelFetch(Pt, ij, 0),
                 texelFetch(Xt, ij, 0).x, f);
}`));
gl.linkProgram(prog);
if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(prog));
gl.useProgram(prog);
['A1t', 'A2t', 'Pt', 'Xt'].forEach((name, k) => {
  const t = gl.createTexture();
  gl.activeTexture(gl.TEXTURE0 + k);
  gl.bindTexture(gl.TEXTURE_2D, t);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, N, 1, 0, gl.RGBA, gl.FLOAT, new Float32Array(inputs[k]));
  gl.uniform1i(gl.getUniformLocation(prog, name), k);
});
const out = gl.createTexture();
gl.activeTexture(gl.TEXTURE4);
gl.bindTexture(gl.TEXTURE_2D, out);
gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, N, 1, 0, gl.RGBA, gl.FLOAT, null);
const fb = gl.createFramebuffer();
gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, out, 0);
gl.viewport(0, 0, N, 1);
const res = [];
for (const [mode, func, f] of cases) {
  gl.uniform1i(gl.getUniformLocation(prog, 'mode'), mode);
  gl.uniform1i(gl.getUniformLocation(prog, 'func'), func);
  gl.uniform1f(gl.getUniformLocation(prog, 'f'), f);
  gl.drawArrays(gl.TRIANGLE_STRIP, 0, 4);
  const px = new Float32Array(N * 4);
  gl.readPixels(0, 0, N, 1, gl.RGBA, gl.FLOAT, px);
  res.push(Array.from(px));
}
return res;
"""


def test_table_follows_the_shared_mode_codes():
    assert list(MODE_GLSL) == list(MODE_NAMES)
    src = multitexture_glsl()
    for code, name in enumerate(MODE_NAMES):
        assert f"const int MT_MODE_{name} = {code};" in src
    assert f"case {len(MODE_NAMES) - 1}:" in src and f"case {len(MODE_NAMES)}:" not in src


def test_every_mode_and_function_matches_combine_stage(browser):
    rng = np.random.default_rng(7)
    n = 64
    a1, a2, prev = (rng.random((n, 4), dtype=np.float32) for _ in range(3))
    x = np.zeros((n, 4), np.float32)
    x[:, 0] = rng.random(n, dtype=np.float32)          # diffuse alpha d per pixel
    modes = list(range(len(MODE_NAMES)))
    modes += [encode_mode(r, a) for r, a in [(4, 0), (7, 1), (13, 16), (19, 9), (0, 19), (16, 2)]]
    cases = [(m, fn, 0.37) for m in modes for fn in range(len(FUNCTION_NAMES))]
    got = browser.execute_script(RUN_JS, multitexture_glsl(), n,
                                 [a.ravel().tolist() for a in (a1, a2, prev, x)], cases)
    assert isinstance(got, list), got
    for (m, fn, f), px in zip(cases, got):
        want = combine_stage(a1, a2, m, fn, previous=prev, diffuse_alpha=x[:, 0], factor_alpha=f)
        np.testing.assert_allclose(np.asarray(px, np.float32).reshape(n, 4), want, atol=2e-5,
                                   err_msg=f"mode {m} function {fn}")
