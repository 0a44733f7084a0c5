"""Appearance → glTF material, texture, image and sampler (the glTF writer's look).

A pyafx material keeps two spellings: the glTF one any viewer reads
(``pbrMetallicRoughness``, ``KHR_materials_unlit``, ``KHR_texture_transform``,
``alphaMode``) and the exact VRML values in ``extras.pyafx``, which
:mod:`pyafx.formats.gltf_read` prefers, so pyafx draws a written file as it drew
the source (docs/decisions.md, "glTF export").

Images are decoded through the one texture path
(:func:`pyafx.media.textures.texture_node_pixels`) and embedded as PNG buffer
views, in ``.glb`` and ``.gltf`` alike (a ``.gltf`` keeps them in its ``.bin``),
so a written file names no other file. A MultiTexture is written as its first
image stage, with a warning.
"""

from __future__ import annotations

import io
import math

import numpy as np

from pyafx.base.errors import PyafxError
from pyafx.scene.node import Node
from pyafx.formats.gltf_write_scene import plain_values as plain_fields

_MATERIAL_FIELDS = ("ambientIntensity", "diffuseColor", "emissiveColor", "shininess", "specularColor",
                    "transparency")
_TT_FIELDS = ("center", "rotation", "scale", "translation")
_IMAGE_TEXTURES = ("ImageTexture", "PixelTexture", "MovieTexture")
#: glTF sampler constants (glTF 2.0 §5.26).
_REPEAT, _CLAMP, _LINEAR, _LINEAR_MIPMAP_LINEAR = 10497, 33071, 9729, 9987


def appearance_values(app: Node | None) -> dict:
    """Every morphable appearance value, exactly, for ``extras`` (JSON lists of floats).

    Examples
    --------
    >>> appearance_values(Node("Appearance", material=Node("Material")))["Material"]["shininess"]
    0.20000000298023224
    """
    out: dict = {}
    if app is None:
        return out
    for ntype, fname, fields in (("Material", "material", _MATERIAL_FIELDS),
                                 ("TextureTransform", "textureTransform", _TT_FIELDS)):
        node = app.get(fname)
        if node is not None and node.type_name == ntype:
            out[ntype] = {f: (np.asarray(node.get(f)).tolist()) for f in fields}
    m = app.get("material")
    if m is not None and m.type_name == "Material2D":     # MPEG-4's unlit material, in 3D too
        out["Material2D"] = {f: np.asarray(m.get(f)).tolist() for f in ("emissiveColor", "transparency")}
    return out


def khr_texture_transform(tt: Node) -> tuple[dict, bool]:
    """A VRML TextureTransform as ``KHR_texture_transform`` values, and whether it is exact.

    VRML maps ``tc' = -C·S·R·C·T·tc`` (VRML97 §6.49) on coordinates whose T axis
    points up; glTF's ``v`` points down (``v = 1 - t``) and the extension applies
    ``T(offset)·R(rotation)·S(scale)``. The VRML matrix is conjugated by the flip
    and split into those three; a non-uniform scale under a rotation leaves a
    shear the extension cannot hold (``exact`` is then False).

    Examples
    --------
    >>> d, exact = khr_texture_transform(Node("TextureTransform", scale=[2, 2]))
    >>> d, exact
    ({'offset': [0.0, -1.0], 'rotation': 0.0, 'scale': [2.0, 2.0]}, True)
    """
    from pyafx.drawables.texture import texture_transform_matrix

    M = texture_transform_matrix(center=tt.get("center"), rotation_rad=float(tt.get("rotation")),
                                 scale=tt.get("scale"), translation=tt.get("translation"))
    F = np.array([[1.0, 0, 0], [0, -1, 1], [0, 0, 1]])      # t ↔ v = 1 - t, its own inverse
    A = F @ np.asarray(M, np.float64) @ F
    a00, a01, a10, a11 = A[0, 0], A[0, 1], A[1, 0], A[1, 1]
    sx = math.hypot(a00, a10)
    rot = math.atan2(-a10, a00) if sx > 0 else 0.0
    c, s = math.cos(rot), math.sin(rot)
    sy = a01 * s + a11 * c
    R = np.array([[c, s], [-s, c]])                          # the extension's rotation matrix
    exact = bool(np.allclose(R @ np.diag([sx, sy]), A[:2, :2], atol=1e-6))
    return {"offset": [float(A[0, 2]), float(A[1, 2])], "rotation": float(rot) + 0.0,
            "scale": [float(sx), float(sy)]}, exact


def _png(pixels: np.ndarray) -> bytes:
    """VRML-order pixels (row 0 = bottom) → PNG bytes (8 bits; 16-bit images are reduced)."""
    from PIL import Image

    img = np.asarray(pixels)
    if img.dtype == np.uint16:
        img = (img >> 8).astype(np.uint8)
    img = np.ascontiguousarray(img[::-1].astype(np.uint8))
    mode = {1: "L", 2: "LA", 3: "RGB", 4: "RGBA"}[img.shape[2]]
    buf = io.BytesIO()
    Image.fromarray(img[:, :, 0] if mode == "L" else img, mode).save(buf, "PNG")
    return buf.getvalue()


class LookWriter:
    """Materials, textures, images and samplers of one glTF document (shared by id)."""

    def __init__(self, w, base_dir, allow_outside: bool, x3d: bool):
        self.w, self.base_dir, self.allow_outside, self.x3d = w, base_dir, allow_outside, x3d
        self.materials: dict[tuple, int] = {}
        self.textures: dict[int, int | None] = {}
        self.samplers: dict[tuple, int] = {}
        self.see_through: dict[int, bool] = {}      # texture index → some alpha below 1

    def material(self, app: Node | None, *, solid: bool, lines: bool = False) -> int | None:
        """The glTF material index of an Appearance (None: no material needed).

        Lines and points without an Appearance need none (unlit white both ways);
        triangles without one are unlit in VRML, so they get ``KHR_materials_unlit``.
        """
        if app is None and lines:
            return None
        key = (id(app), solid, lines)
        if key in self.materials:
            return self.materials[key]
        doc = self.w.doc
        m = app.get("material") if app is not None else None
        lit = m is not None and m.type_name == "Material"
        pbr: dict = {"metallicFactor": 0.0}
        mat: dict = {"pbrMetallicRoughness": pbr}
        px = appearance_values(app)
        if lit:
            # glTF factors lie in [0, 1] (out-of-range VRML values stay exact in extras)
            unit = lambda v: [float(x) for x in np.clip(v, 0.0, 1.0)]  # noqa: E731
            dc, tr = m.get("diffuseColor"), float(np.clip(m.get("transparency"), 0.0, 1.0))
            pbr["baseColorFactor"] = unit(dc) + [1.0 - tr]
            pbr["roughnessFactor"] = unit([1 - m.get("shininess")])[0]
            if np.any(m.get("emissiveColor") != 0):
                mat["emissiveFactor"] = unit(m.get("emissiveColor"))
            if tr > 0:
                mat["alphaMode"] = "BLEND"
        else:
            pbr["roughnessFactor"] = 1.0
            if m is not None and m.type_name == "Material2D":   # unlit, drawn in its emissiveColor
                tr = float(m.get("transparency"))
                pbr["baseColorFactor"] = [float(v) for v in np.clip(m.get("emissiveColor"), 0, 1)] + \
                    [float(np.clip(1.0 - tr, 0, 1))]
                if tr > 0:
                    mat["alphaMode"] = "BLEND"
            mat.setdefault("extensions", {})["KHR_materials_unlit"] = {}
            self.w.uses("KHR_materials_unlit")
            px["unlit"] = True
        if app is not None and "alphaMode" in app.decl.fields and app.get("alphaMode") != "AUTO":
            mode = str(app.get("alphaMode")).upper()
            mat["alphaMode"] = mode
            px["alphaMode"] = mode
            if mode == "MASK":
                mat["alphaCutoff"] = float(app.get("alphaCutoff"))
                px["alphaCutoff"] = mat["alphaCutoff"]
        if not solid:
            mat["doubleSided"] = True
        if app is not None and app.get("texture") is not None:
            info = self.texture_info(app)
            if info is not None:
                if info[0] is not None:
                    pbr["baseColorTexture"] = info[0]
                px["texture"] = info[1]
        mat["extras"] = {"pyafx": px}
        doc["materials"].append(mat)
        self.materials[key] = len(doc["materials"]) - 1
        return self.materials[key]

    def texture_info(self, app: Node) -> tuple[dict, dict] | None:
        """``baseColorTexture`` (with ``KHR_texture_transform``) and the pyafx texture extras."""
        tex = app.get("texture")
        stage = tex
        if tex.type_name == "MultiTexture":
            return self.multi_texture_info(app, tex)
        if stage is None or stage.type_name not in _IMAGE_TEXTURES:
            if stage is not None:
                self.w.warn(f"{app.label()}.texture: {stage.type_name} is not exported to glTF")
            return None
        ti = self.texture(stage)
        if ti is None:
            return None
        info: dict = {"index": ti}
        # what a VRML texture does to the lit colour: an RGB(A) image replaces the
        # diffuse colour (VRML97 Table 4.5), X3D and glTF multiply it (X3D 4 §17.2.2.4)
        extra = {"mode": "modulate" if self.x3d else "replace",
                 "repeatS": bool(stage.get("repeatS")), "repeatT": bool(stage.get("repeatT"))}
        tt = app.get("textureTransform")
        if tt is not None and tt.type_name == "MultiTextureTransform":
            entries = list(tt.get("textureTransform"))
            tt = entries[0] if entries else None
        if tt is not None and tt.type_name == "TextureTransform":
            khr, exact = khr_texture_transform(tt)
            info["extensions"] = {"KHR_texture_transform": khr}
            self.w.uses("KHR_texture_transform")
            if not exact:
                self.w.warn(f"{app.label()}.textureTransform: a non-uniform scale under a rotation "
                            f"shears, which KHR_texture_transform cannot hold (pyafx keeps it in extras)")
        return info, extra

    def multi_texture_info(self, app: Node, mt: Node) -> tuple[dict, dict] | None:
        """A MultiTexture: glTF viewers get its first image stage as the base colour
        texture (with a warning); pyafx gets every stage, mode, source, function and
        transform in ``extras.pyafx.texture.multi`` (docs/decisions.md)."""
        nodes = list(mt.get("texture"))
        ids = [self.texture(t) if t is not None and t.type_name in _IMAGE_TEXTURES else None for t in nodes]
        first = next((i for i in ids if i is not None), None)
        self.w.warn(f"{app.label()}.texture: glTF viewers see a MultiTexture as its first image stage "
                    f"(glTF has one base colour texture); pyafx reads all {len(nodes)} stages back from extras")
        multi = {k: v for k, v in plain_fields(mt).items() if k in ("mode", "source", "function", "color", "alpha",
                                                                    "cameraVector")}
        multi["textures"] = ids
        multi["transparent"] = self.blends(app, mt, ids)
        tt = app.get("textureTransform")
        if tt is not None and tt.type_name == "MultiTextureTransform":
            per = [t if t is not None and t.type_name == "TextureTransform" else None
                   for t in tt.get("textureTransform")]
        elif tt is not None and tt.type_name == "TextureTransform" and not self.x3d:
            per = [tt] * len(nodes)                     # MPEG-4: one transform for every stage
        else:
            per = []                                    # X3D: identity for all
        multi["transforms"] = [appearance_values(Node("Appearance", textureTransform=t)).get("TextureTransform")
                               if t is not None else None for t in per]
        extra = {"mode": "multi", "multi": multi}
        # no readable stage: no base colour texture, but the stages still combine in pyafx
        return ({"index": first} if first is not None else None), extra

    def blends(self, app: Node, mt: Node, ids: list) -> bool:
        """Does the MultiTexture's combined alpha blend? (the rule of shapes/appearance.py:
        MPEG-4's ``transparent`` field; in X3D the Appearance's alphaMode, AUTO looking at
        the material and the stage images)."""
        if not self.x3d or mt.is_set("transparent"):
            return bool(mt.get("transparent"))
        mode = str(app.get("alphaMode")).upper() if "alphaMode" in app.decl.fields else "AUTO"
        if mode in ("BLEND", "OPAQUE", "MASK"):
            return mode == "BLEND"
        m = app.get("material")
        if m is not None and m.type_name == "Material" and float(m.get("transparency")) > 0:
            return True
        return any(i is not None and self.see_through.get(i, False) for i in ids)

    def texture(self, node: Node) -> int | None:
        """glTF texture index of an image texture node (image + sampler), None when unreadable."""
        if id(node) in self.textures:
            return self.textures[id(node)]
        from pyafx.media.textures import texture_node_pixels

        try:
            pixels = texture_node_pixels(node, self.base_dir, allow_outside=self.allow_outside)
        except PyafxError as e:
            self.w.warn(f"{node.label()}: {e.message}; exported without this texture")
            self.textures[id(node)] = None
            return None
        if node.type_name == "MovieTexture":
            self.w.warn(f"{node.label()}: a MovieTexture is written as its first frame")
        doc = self.w.doc
        doc.setdefault("images", []).append({"bufferView": self.w.view(_png(pixels)), "mimeType": "image/png"})
        wrap = (_REPEAT if node.get("repeatS") else _CLAMP, _REPEAT if node.get("repeatT") else _CLAMP)
        if wrap not in self.samplers:
            doc.setdefault("samplers", []).append({"magFilter": _LINEAR, "minFilter": _LINEAR_MIPMAP_LINEAR,
                                                   "wrapS": wrap[0], "wrapT": wrap[1]})
            self.samplers[wrap] = len(doc["samplers"]) - 1
        doc.setdefault("textures", []).append({"source": len(doc["images"]) - 1, "sampler": self.samplers[wrap]})
        self.textures[id(node)] = len(doc["textures"]) - 1
        top = 65535 if pixels.dtype == np.uint16 else 255
        self.see_through[self.textures[id(node)]] = bool(pixels.shape[2] in (2, 4) and pixels[..., -1].min() < top)
        return self.textures[id(node)]


__all__ = ["LookWriter", "appearance_values", "khr_texture_transform"]
