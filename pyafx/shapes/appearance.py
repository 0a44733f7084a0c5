"""Appearance nodes → ``(Material or None, [MultiTextureSpec])`` for a TriangleMesh.

Textures are loaded once per (node, scene time) into :attr:`ShapeContext.texture_cache`.

Rules and decisions (details in ``docs/decisions/rendering-nodes.md``):

* No Material node ⇒ ``None`` (unlit, VRML97 §4.14.3).
* ImageTexture: the first url that exists inside the scene tree
  (:func:`~pyafx.media.images.first_existing`), decoded at full depth (16-bit
  images become float through :meth:`Texture.from_array`). PixelTexture: its
  SFImage. MovieTexture: the frame at the scene time (VRML97 startTime / stopTime /
  speed / loop) via :func:`pyafx.media.video.movie_frame` (PyAV for video files).
* **A texture that cannot be loaded** (missing file, outside the scene tree, not
  an image, no video decoder) gives a warning naming the url and the reason, and
  the shape is drawn as if that texture were absent: a single texture ⇒
  untextured; a MultiTexture stage ⇒ an empty stage (samples opaque white).
* MultiTexture (every field): mode / source / function codes (scene tables,
  docs/standard.md §3), color / alpha (FACTOR), cameraVector, transparent. X3D has no
  ``transparent`` field and uses the combined alpha, so in X3D scenes an unset
  ``transparent`` counts as TRUE; ``Appearance.alphaMode "BLEND"`` also sets it,
  ``"OPAQUE"`` clears it.
* Texture transforms: with a single texture, a TextureTransform applies. With a
  MultiTexture, X3D 19775-1 §18.4.3: a MultiTextureTransform gives stage k its
  k-th transform (identity for stages beyond its list); *without* one, identity
  for all stages, a plain TextureTransform being ignored (Castle's
  transform_and_coordinates scenes say so). MPEG-4 has no MultiTextureTransform,
  so in MPEG-4 (non-X3D) scenes a plain TextureTransform applies to every stage.
* Texture coordinates: stage k reads set k of the mesh (one per
  MultiTextureCoordinate entry); with fewer sets the last one serves the remaining
  stages — which also makes MPEG-4's single TextureCoordinate serve every stage.
"""

from __future__ import annotations

import warnings as _warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pyafx.drawables import Material
from pyafx.base.errors import FormatError, PyafxError
from pyafx.drawables.multitexture_spec import MultiTextureSpec
from pyafx.shapes.tessellate import TessellationLevels
from pyafx.drawables.texture import Texture, texture_transform_matrix

__all__ = ["ShapeContext", "ResolvedAppearance", "resolve_appearance", "material_from_node",
           "load_texture", "transform_from_node"]

_SINGLE_TEXTURES = ("ImageTexture", "PixelTexture", "MovieTexture")


@dataclass
class ShapeContext:
    """What turning a Shape into drawables needs besides the node.

    Attributes
    ----------
    base_dir : Path
        Directory urls are resolved against (``scene.base_dir``).
    time_s : float
        Scene time (MovieTexture frames).
    allow_outside : bool
        Let urls leave the scene tree (off by default: security rule).
    x3d : bool
        The scene is X3D (MultiTexture alpha / transform rules differ from MPEG-4).
    levels : TessellationLevels
    view_matrix : (4, 4) float or None
        World → camera, for TextureCoordinateGenerator's camera-space modes.
    texture_cache : dict
        The one texture cache, shared between frames and with the DIBR decoder:
        ``(id(node), time) → (node, Texture or None)`` here, and the decoded files
        and movie frames of :func:`pyafx.media.textures.texture_node_pixels`.
    warnings : list of str
        Problems met (each once), e.g. textures that failed to load.
    """

    base_dir: Path | str = "."
    time_s: float = 0.0
    allow_outside: bool = False
    x3d: bool = False
    levels: TessellationLevels = field(default_factory=TessellationLevels)
    view_matrix: np.ndarray | None = None
    texture_cache: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)

    def warn(self, message: str) -> None:
        """Record a warning once (and pass it to :mod:`warnings`)."""
        if message not in self.warnings:
            self.warnings.append(message)
            _warnings.warn(message, stacklevel=3)


@dataclass
class ResolvedAppearance:
    """An Appearance as the renderer wants it.

    Attributes
    ----------
    material : Material or None
        None ⇒ unlit.
    textures : list
        ``[MultiTextureSpec]`` or ``[]`` (``TriangleMesh.textures``).
    line_rgba : (4,) float
        Colour of lines / points without a Color node: the Material's
        emissiveColor (VRML97 §6.24), white without a Material.
    alpha_mode : str
        X3D ``Appearance.alphaMode`` as given (``AUTO`` / ``OPAQUE`` / ``MASK`` / ``BLEND``).
    alpha_cutoff : float
        X3D ``Appearance.alphaCutoff`` (used by ``MASK``).
    """

    material: Material | None = None
    textures: list = field(default_factory=list)
    line_rgba: tuple = (1.0, 1.0, 1.0, 1.0)
    alpha_mode: str = "AUTO"
    alpha_cutoff: float = 0.5


def material_from_node(node) -> Material | None:
    """A Material node → :class:`~pyafx.drawables.Material` (None ⇒ None).

    Examples
    --------
    >>> from pyafx.scene.node import Node
    >>> material_from_node(Node("Material", diffuseColor=[1, 0, 0])).diffuse
    (1.0, 0.0, 0.0)
    >>> material_from_node(Node("Material2D", emissiveColor=[0, 1, 0])).emissive
    (0.0, 1.0, 0.0)
    """
    if node is None:
        return None
    rgb = lambda name: tuple(float(v) for v in node.get(name))  # noqa: E731
    if node.type_name == "Material2D":
        # MPEG-4's 2D material is unlit: its emissiveColor is the colour drawn
        return Material(diffuse=(0.0, 0.0, 0.0), ambient_intensity=0.0, specular=(0.0, 0.0, 0.0),
                        emissive=rgb("emissiveColor"), shininess=0.0,
                        transparency=float(node.get("transparency")))
    if node.type_name != "Material":   # other SFMaterialNodes (AcousticMaterial, MaterialKey)
        return None
    return Material(diffuse=rgb("diffuseColor"), ambient_intensity=float(node.get("ambientIntensity")),
                    specular=rgb("specularColor"), emissive=rgb("emissiveColor"),
                    shininess=float(node.get("shininess")), transparency=float(node.get("transparency")))


def transform_from_node(node) -> np.ndarray | None:
    """A TextureTransform node → 3×3 matrix (None ⇒ None, i.e. identity).

    Examples
    --------
    >>> from pyafx.scene.node import Node
    >>> (transform_from_node(Node("TextureTransform", scale=[2, 2])) @ [0.5, 0.5, 1]).tolist()
    [1.0, 1.0, 1.0]
    """
    if node is None or node.type_name != "TextureTransform":
        return None
    return texture_transform_matrix(center=node.get("center"), rotation_rad=float(node.get("rotation")),
                                    scale=node.get("scale"), translation=node.get("translation"))


def _load_pixels(node, ctx: ShapeContext) -> np.ndarray | None:
    """Image array (VRML order) of a texture node, None for an empty PixelTexture;
    raises PyafxError on failure."""
    from pyafx.media.textures import texture_node_pixels

    if node.type_name == "PixelTexture" and not node.get("image").size:
        return None
    return texture_node_pixels(node, ctx.base_dir, time_s=ctx.time_s, allow_outside=ctx.allow_outside,
                               cache=ctx.texture_cache)


def _texture_problem(node, ctx: ShapeContext) -> str | None:
    """The check ``validate`` reports too (:func:`pyafx.media.textures.texture_problem`)."""
    from pyafx.media.textures import texture_problem

    return texture_problem(node, ctx.base_dir, allow_outside=ctx.allow_outside)


def load_texture(node, ctx: ShapeContext) -> Texture | None:
    """The :class:`Texture` of an ImageTexture / PixelTexture / MovieTexture, cached.

    Returns None (after a warning in ``ctx``) when it cannot be loaded.

    Examples
    --------
    >>> import numpy as np
    >>> from pyafx.scene.node import Node
    >>> px = Node("PixelTexture", image=np.array([[[255, 0, 0]]], np.uint8))
    >>> load_texture(px, ShapeContext()).sample([[0.5, 0.5]]).tolist()
    [[1.0, 0.0, 0.0, 1.0]]
    """
    movie = node.type_name == "MovieTexture"
    key = (id(node), round(ctx.time_s, 6) if movie else None)
    hit = ctx.texture_cache.get(key)
    if hit is not None and hit[0] is node:
        return hit[1]
    tex = None
    try:
        problem = _texture_problem(node, ctx)
        if problem:
            raise FormatError(problem)
        img = _load_pixels(node, ctx)
        if img is not None:
            tex = Texture.from_array(img, bool(node.get("repeatS")), bool(node.get("repeatT")))
    except (PyafxError, ValueError) as e:
        urls = list(node.get("url")) if "url" in node.decl.fields else []
        what = f"{node.type_name} {urls!r}" if urls else node.type_name
        ctx.warn(f"{what}: {getattr(e, 'message', e)}; drawn without this texture")
    ctx.texture_cache[key] = (node, tex)
    return tex


def _blends(transparent: bool, is_set: bool, alpha_mode: str, material: Material | None,
            textures: list, ctx: ShapeContext) -> bool:
    """Does the combined texture alpha drive blending?

    MPEG-4: the MultiTexture ``transparent`` field. X3D has no such field; its
    ``Appearance.alphaMode`` decides: BLEND yes, OPAQUE / MASK no, AUTO (default)
    when the material is transparent or some texture has an alpha channel with
    some alpha below 1 (X3D 4 §12.4.2; what Castle does).
    """
    if not ctx.x3d or is_set:
        return transparent
    if alpha_mode == "BLEND":
        return True
    if alpha_mode in ("OPAQUE", "MASK"):
        return False
    # an alpha channel that is opaque everywhere (squirrel.png) does not count
    return bool((material is not None and material.transparency > 0)
                or any(t is not None and t.has_alpha and float(t.image[..., 3].min()) < 1.0
                       for t in textures))


def _multi_texture(mt, transform_node, ctx: ShapeContext, alpha_mode: str,
                   material: Material | None) -> MultiTextureSpec:
    stages = []
    for tex_node in mt.get("texture"):
        if tex_node is None:
            stages.append(None)
        elif tex_node.type_name in _SINGLE_TEXTURES:
            stages.append(load_texture(tex_node, ctx))
        else:
            ctx.warn(f"MultiTexture: a {tex_node.type_name} cannot be a stage; the stage is empty")
            stages.append(None)
    n = len(stages)
    if transform_node is not None and transform_node.type_name == "MultiTextureTransform":
        transforms = [transform_from_node(t) for t in transform_node.get("textureTransform")]
        transforms += [None] * (n - len(transforms))          # identity beyond the list
    elif transform_node is not None and not ctx.x3d:
        transforms = [transform_from_node(transform_node)] * n   # MPEG-4: one for all
    else:
        transforms = [None] * n                                # X3D: identity for all
    transparent = _blends(bool(mt.get("transparent")), mt.is_set("transparent"), alpha_mode,
                          material, stages, ctx)
    return MultiTextureSpec.from_fields(
        stages, mode=list(mt.get("mode")), source=list(mt.get("source")),
        function=list(mt.get("function")), color=tuple(float(v) for v in mt.get("color")),
        alpha=float(mt.get("alpha")), transparent=transparent,
        camera_vector=[tuple(v) for v in np.asarray(mt.get("cameraVector")).reshape(-1, 3)],
        transforms=transforms)


def resolve_appearance(appearance, ctx: ShapeContext) -> ResolvedAppearance:
    """An Appearance node (or None) → :class:`ResolvedAppearance`.

    Examples
    --------
    >>> from pyafx.scene.node import Node
    >>> app = Node("Appearance", material=Node("Material", emissiveColor=[0, 1, 0]))
    >>> r = resolve_appearance(app, ShapeContext())
    >>> r.material.emissive, r.textures, r.line_rgba
    ((0.0, 1.0, 0.0), [], (0.0, 1.0, 0.0, 1.0))
    """
    if appearance is None:
        return ResolvedAppearance()
    mat = material_from_node(appearance.get("material"))
    alpha_mode = str(appearance.get("alphaMode")).upper()
    line = (1.0, 1.0, 1.0, 1.0) if mat is None else (*mat.emissive, 1.0 - mat.transparency)
    tex_node = appearance.get("texture")
    tt = appearance.get("textureTransform")
    textures: list = []
    if tex_node is None:
        pass
    elif tex_node.type_name in _SINGLE_TEXTURES:
        tex = load_texture(tex_node, ctx)
        if tex is not None:
            if tt is not None and tt.type_name == "MultiTextureTransform":
                entries = list(tt.get("textureTransform"))
                tt = entries[0] if entries else None
            matrix = transform_from_node(tt)
            if ctx.x3d:
                # X3D 4 (§17.2.2.4 / Castle): the texture colour modulates the diffuse
                # colour (VRML97 Table 4.5 replaces it for RGB textures): one MODULATE
                # stage on the lit colour.
                textures = [MultiTextureSpec.from_fields(
                    [tex], transforms=[matrix], transparent=_blends(
                        False, False, alpha_mode, mat, [tex], ctx))]
            else:
                textures = [MultiTextureSpec.single(tex, matrix)]
    elif tex_node.type_name == "MultiTexture":
        textures = [_multi_texture(tex_node, tt, ctx, alpha_mode, mat)]
    else:
        ctx.warn(f"{tex_node.type_name} textures are not drawn")
    return ResolvedAppearance(mat, textures, line, alpha_mode, float(appearance.get("alphaCutoff")))
