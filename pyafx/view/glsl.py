"""GLSL of the MultiTexture stage combiner, generated from one table.

:data:`MODE_GLSL` has one row per mode of :data:`pyafx.scene.nodes.texture.MODE_NAMES`
(the code table shared with ``render/multitexture.py``): the RGB formula and, where
the SPEC table's alpha column differs, the alpha formula, written over ``x1, x2``
(Arg1, Arg2 restricted to the channel), ``a1`` (Arg1 alpha), ``d`` (diffuse alpha),
``f`` (factor alpha), ``pa`` (previous alpha), ``P`` (the previous result's channel)
and ``dt`` (DOTPRODUCT3's value). The same maths as ``render/multitexture.py``'s
``_MODES``; ``tests/view/test_glsl.py`` runs every mode in the browser against
:func:`pyafx.draw.multitexture.combine_stage`.
"""

from __future__ import annotations

from pyafx.scene.nodes.texture import FUNCTION_NAMES, MODE_NAMES, SOURCE_NAMES

#: mode name → (rgb formula, alpha formula or None for "the same formula")
MODE_GLSL: dict[str, tuple[str, str | None]] = {
    "MODULATE": ("x1 * x2", None),
    "REPLACE": ("x1", None),
    "MODULATE2X": ("2.0 * x1 * x2", None),
    "MODULATE4X": ("4.0 * x1 * x2", None),
    "ADD": ("x1 + x2", None),
    "ADDSIGNED": ("x1 + x2 - 0.5", None),
    "ADDSIGNED2X": ("2.0 * (x1 + x2 - 0.5)", None),
    "SUBTRACT": ("x1 - x2", None),
    "ADDSMOOTH": ("x1 + (1.0 - x1) * x2", None),
    "BLENDDIFFUSEALPHA": ("x1 * d + x2 * (1.0 - d)", None),
    "BLENDTEXTUREALPHA": ("x1 * a1 + x2 * (1.0 - a1)", None),
    "BLENDFACTORALPHA": ("x1 * f + x2 * (1.0 - f)", None),
    "BLENDCURRENTALPHA": ("x1 * pa + x2 * (1.0 - pa)", None),
    "MODULATEALPHA_ADDCOLOR": ("x1 + a1 * x2", "x1 * x2"),
    "MODULATEINVALPHA_ADDCOLOR": ("x1 + (1.0 - a1) * x2", "x1 * x2"),
    "MODULATEINVCOLOR_ADDALPHA": ("(1.0 - x1) * x2 + a1", "x1 * x2"),
    "OFF": ("P", None),
    "SELECTARG1": ("x1", None),
    "SELECTARG2": ("x2", None),
    "DOTPRODUCT3": ("T(dt)", None),
}

assert list(MODE_GLSL) == list(MODE_NAMES), "MODE_GLSL must follow MODE_NAMES' order"


def _channel_function(name: str, typ: str, pick: int, swizzle: str) -> str:
    cases = []
    for code, mode in enumerate(MODE_NAMES):
        expr = MODE_GLSL[mode][pick] or MODE_GLSL[mode][0]
        expr = expr.replace("P", f"prev{swizzle}").replace("T(dt)", f"{typ}(dt)")
        cases.append(f"    case {code}: return {expr};")
    return (f"{typ} {name}(int mode, {typ} x1, {typ} x2, float a1, float d, float f, float pa,\n"
            f"    vec4 prev, float dt) {{\n  switch (mode) {{\n" + "\n".join(cases)
            + f"\n  }}\n  return {typ}(0.0);\n}}\n")


def multitexture_glsl() -> str:
    """GLSL ES 3.00 source: ``mt_combine(arg1, arg2, mode, function, prev, d, f)`` and the code
    constants (``MT_SOURCE_*``, ``MT_FUNCTION_*``, ``MT_MODE_*``).

    Examples
    --------
    >>> src = multitexture_glsl()
    >>> "case 19:" in src and "vec4 mt_combine(" in src
    True
    """
    consts = [f"const int MT_MODE_{n} = {i};" for i, n in enumerate(MODE_NAMES)]
    consts += [f"const int MT_SOURCE_{(n or 'PREVIOUS')} = {i};" for i, n in enumerate(SOURCE_NAMES)]
    consts += [f"const int MT_FUNCTION_{(n or 'NONE')} = {i};" for i, n in enumerate(FUNCTION_NAMES)]
    return "\n".join(consts) + "\n" + _channel_function("mt_rgb", "vec3", 0, ".rgb") + \
        _channel_function("mt_alpha", "float", 1, ".a") + """
// One stage (render/multitexture.py combine_stage): a value >= 256 carries a separate alpha mode.
vec4 mt_combine(vec4 A1, vec4 A2, int mode, int func, vec4 prev, float d, float f) {
  int rgb_mode = mode >= 256 ? (mode & 255) : mode;
  int alpha_mode = mode >= 256 ? (mode >> 8) - 1 : mode;
  float dt = dot(2.0 * A1.rgb - 1.0, 2.0 * A2.rgb - 1.0);
  vec4 o;
  o.rgb = mt_rgb(rgb_mode, A1.rgb, A2.rgb, A1.a, d, f, prev.a, prev, dt);
  o.a = mt_alpha(alpha_mode, A1.a, A2.a, A1.a, d, f, prev.a, prev, dt);
  if (func == MT_FUNCTION_COMPLEMENT) o.rgb = 1.0 - o.rgb;
  else if (func == MT_FUNCTION_ALPHAREPLICATE) o.rgb = vec3(o.a);
  return clamp(o, 0.0, 1.0);
}
"""
