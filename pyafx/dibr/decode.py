"""DIBR v2 decoding: DepthImageV2 + SimpleTextureV2 / PointTextureV2 → :class:`Surfels`.

The scene is walked once through its grouping nodes
(:data:`pyafx.scene.traverse.GROUPING_NODES`, the renderer's walk); Transforms
compose (VRML ``T·C·R·SR·S·SR⁻¹·C⁻¹``),
every DepthImageV2 becomes a :class:`~pyafx.dibr.samples.View`
(:mod:`~pyafx.dibr.simple`, :mod:`~pyafx.dibr.point`), and the views of one
grouping node become **one object** (docs/standard.md §2.1 decision: all DIBR samples
under one grouping node are one surface, so e.g. the six views of a BoxTexture
blend). Each object's surfels are built in one kernel pass into arrays
allocated once, in world space.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pyafx.drawables import Surfels
from pyafx.base.errors import ValidationError
from pyafx.media.images import DEFAULT_MAX_PIXELS
from pyafx.scene.node import Node
from pyafx.scene.scene import Scene
from pyafx.scene.traverse import GROUPING_NODES, children_of, transform_of
from pyafx.dibr.point import point_texture_view
from pyafx.dibr.samples import View, build_surfels
from pyafx.dibr.simple import TextureLoader, simple_texture_view
from pyafx.deprecation import renamed_keyword

#: Nesting deeper than this is refused (a cycle, or a hostile file).
MAX_DEPTH = 256


@dataclass
class DepthImageRef:
    """One DepthImageV2 instance found by the walk.

    Attributes
    ----------
    node : Node
        The DepthImageV2.
    path : str
        Its node path (``Group.children[0]/DepthImageV2 'DI1'``).
    matrix : (4, 4) float64
        Local → world (the product of its parent Transforms).
    group : str
        Path of the grouping node it belongs to (its own path at top level).
    """

    node: Node
    path: str
    matrix: np.ndarray
    group: str


def find_depth_images(roots: list[Node], labels: list[str] | None = None,
                      viewer=None) -> list[DepthImageRef]:
    """Every DepthImageV2 instance under ``roots`` with its world matrix and group.

    A node used (USE) under two Transforms is two instances. Switch / LOD /
    Billboard children follow :func:`pyafx.scene.traverse.children_of` (``viewer``:
    a :class:`~pyafx.scene.traverse.Viewer` for LOD and Billboard).

    Examples
    --------
    >>> import pyafx
    >>> di = pyafx.Node("DepthImageV2")
    >>> t = pyafx.Node("Transform", translation=(1, 0, 0), children=[di, di])
    >>> [(r.path, r.group, float(r.matrix[0, 3])) for r in find_depth_images([t])]
    [('Transform.children[0]/DepthImageV2', 'Transform', 1.0), ('Transform.children[1]/DepthImageV2', 'Transform', 1.0)]
    """
    if labels is None:
        labels = [r.label() if len(roots) == 1 else f"[{i}]/{r.label()}" for i, r in enumerate(roots)]
    found: list[DepthImageRef] = []

    def visit(node: Node, m: np.ndarray, path: str, group: str | None, depth: int) -> None:
        if depth > MAX_DEPTH:
            raise ValidationError(f"the scene is nested more than {MAX_DEPTH} levels deep", node.location,
                                  path)
        if node.decl.name == "DepthImageV2":
            found.append(DepthImageRef(node, path, m, group if group is not None else path))
            return
        if node.decl.name not in GROUPING_NODES:
            return      # as the renderer: DIBR objects live in grouping nodes' children
        kids = children_of(node, m, viewer)
        m = m @ transform_of(node, m, viewer)
        fname = "children" if "children" in node.decl.fields else "choice" if node.decl.name == "Switch" else "level"
        for idx, child in enumerate(kids):
            if child is not None:
                visit(child, m, f"{path}.{fname}[{idx}]/{child.label()}", path, depth + 1)

    for root, label in zip(roots, labels):
        if root is not None:
            visit(root, np.eye(4), label, None, 0)
    return found


def depth_image_view(ref: DepthImageRef, loader: TextureLoader, node_index: int = 0) -> View | None:
    """The checked, prepared :class:`View` of one DepthImageV2 (None: no diTexture)."""
    tex = ref.node.get("diTexture")
    if tex is None:
        return None
    tpath = f"{ref.path}.diTexture/{tex.label()}"
    if tex.decl.name == "SimpleTextureV2":
        return simple_texture_view(ref.node, tex, tpath, loader, node_index=node_index,
                                   matrix=ref.matrix)
    if tex.decl.name == "PointTextureV2":
        return point_texture_view(ref.node, tex, tpath, max_pixels=loader.max_pixels,
                                  node_index=node_index, matrix=ref.matrix, loader=loader)
    raise ValidationError(f"a {tex.decl.name} cannot be a diTexture (needs SimpleTextureV2 or "
                          f"PointTextureV2)", tex.location, f"{ref.path}.diTexture")


def _refs_and_loader(node_or_scene, time_s: float, allow_outside: bool, max_pixels: int,
                     base_dir, loader: TextureLoader | None, max_memory=None):
    if not np.isfinite(time_s):
        raise ValidationError(f"time {time_s} is not a finite number of seconds")
    if isinstance(node_or_scene, Scene):
        base = node_or_scene.base_dir
        if node_or_scene.commands or node_or_scene.routes:
            # timed BIFS updates / ROUTEs may move a view or swap its images
            from pyafx.scene.timeline import scene_at

            node_or_scene = scene_at(node_or_scene, float(time_s))
        roots = list(node_or_scene.roots)
    elif isinstance(node_or_scene, Node):
        roots, base = [node_or_scene], Path.cwd()
    else:
        raise TypeError(f"decode needs a Scene or a Node, got {type(node_or_scene).__name__}")
    if base_dir is not None:
        base = Path(base_dir)
    if loader is None:
        loader = TextureLoader(base, time_s=time_s, allow_outside=allow_outside, max_pixels=max_pixels,
                               max_memory=max_memory)
    else:
        loader.time_s = float(time_s)
    return find_depth_images(roots), loader


def decode_objects(scene: Scene | Node, time_s: float = 0.0, *, allow_outside: bool = False,
                   max_pixels: int = DEFAULT_MAX_PIXELS, base_dir: Path | str | None = None,
                   loader: TextureLoader | None = None, max_memory=None,
                   **deprecated) -> list[tuple[str, Surfels]]:
    """World-space surfels per object: one per grouping node holding DepthImageV2s.

    Parameters
    ----------
    scene : Scene or Node
    time_s : float
        Scene time (s; ``time=`` is deprecated): MovieTexture frames, and the scene's timed commands and
        ROUTEs (:func:`pyafx.scene.timeline.scene_at`) when it has any.
    allow_outside : bool
        Let the scene read files outside its folder tree.
    max_pixels : int
        Largest image / PointTexture width·height accepted.
    base_dir : Path, optional
        Folder for relative URLs (default: the scene's folder; a bare node: cwd).
    loader : TextureLoader, optional
        Reuse decoded images across calls.
    max_memory : int, str or Budget, optional
        Memory budget (``"4G"``; default: a share of the available memory,
        :mod:`pyafx.base.budget`). A decode that would need more is refused before its
        pixels are read, with a :class:`~pyafx.base.errors.ResourceError` naming the view.

    Returns
    -------
    list of (group path, Surfels)
        In scene order; ``Surfels.source[:, 0]`` numbers the DepthImageV2
        instances across the whole scene.

    Examples
    --------
    >>> import numpy as np, pyafx
    >>> d = np.full((4, 4, 1), 255, np.uint8)
    >>> di = lambda: pyafx.Node("DepthImageV2", diTexture=pyafx.Node("SimpleTextureV2",
    ...                         depth=pyafx.Node("PixelTexture", image=d)))
    >>> g = pyafx.Node("Group", children=[di(), di()])
    >>> [(path, len(s)) for path, s in decode_objects(g)]
    [('Group', 32)]
    """
    time = renamed_keyword(deprecated, "time", "time_s", time_s, 0.0, "decode_objects")
    refs, loader = _refs_and_loader(scene, time, allow_outside, max_pixels, base_dir, loader, max_memory)
    return objects_from_refs(refs, loader)


def objects_from_refs(refs: list[DepthImageRef], loader: TextureLoader,
                      unreadable: list[str] | None = None) -> list[tuple[str, Surfels]]:
    """The one decoding loop: found DepthImageV2s → world-space surfels per object.

    Parameters
    ----------
    refs : list of DepthImageRef
        From :func:`find_depth_images` (the scene already at its time).
    loader : TextureLoader
    unreadable : list of str, optional
        When given, a DepthImageV2 whose images cannot be read (missing file,
        outside the scene tree, undecodable, no video decoder) is left out and a
        message naming it and the url is appended here (and warned), as a mesh
        texture that fails to load is (docs/decisions/rendering-nodes.md); an
        *invalid* one (``ValidationError``) still raises. Without it, every
        error raises.

    Examples
    --------
    >>> import pyafx
    >>> di = pyafx.Node("DepthImageV2", diTexture=pyafx.Node("SimpleTextureV2",
    ...                 depth=pyafx.Node("ImageTexture", url=["missing.png"])))
    >>> problems = []
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")
    ...     objs = objects_from_refs(find_depth_images([di]), TextureLoader("."), problems)
    >>> [(g, len(s)) for g, s in objs], problems[0].endswith("this DepthImageV2 is not drawn")
    ([('DepthImageV2', 0)], True)
    """
    import warnings as _warnings

    from pyafx.base.errors import AccessError, BudgetError, FormatError, ResourceError

    groups: dict[str, list[View]] = {}
    for k, ref in enumerate(refs):
        views = groups.setdefault(ref.group, [])
        try:
            v = depth_image_view(ref, loader, k)
        except BudgetError:
            raise                       # over the memory budget: an error, not a missing image
        except (FormatError, AccessError, ResourceError) as e:
            if unreadable is None:
                raise
            where = f"{e.location}: " if e.location is not None else ""
            msg = f"{where}{e.path or ref.path}: {e.message}; this DepthImageV2 is not drawn"
            unreadable.append(msg)
            _warnings.warn(msg, stacklevel=3)
            continue
        if v is not None:
            views.append(v)
    return [(g, build_surfels(views)) for g, views in groups.items()]


def decode(node_or_scene: Scene | Node, time_s: float = 0.0, *, allow_outside: bool = False,
           max_pixels: int = DEFAULT_MAX_PIXELS, base_dir: Path | str | None = None,
           loader: TextureLoader | None = None, max_memory=None, **deprecated) -> Surfels:
    """All DIBR samples of a scene, a grouping node or one DepthImageV2, in world space.

    A grouping node's own Transform applies; for a bare node, URLs are relative to
    ``base_dir`` (default: the current folder). See :func:`decode_objects` for the
    parameters.

    Examples
    --------
    >>> import numpy as np, pyafx
    >>> d = np.zeros((2, 2, 1), np.uint8); d[0, 1] = 255       # bottom-right pixel, near plane
    >>> di = pyafx.Node("DepthImageV2", diTexture=pyafx.Node("SimpleTextureV2",
    ...                 depth=pyafx.Node("PixelTexture", image=d)))
    >>> s = decode(di)
    >>> [round(float(x), 4) + 0.0 for x in s.positions[0]]  # default camera at z = 10, near plane 10 away
    [0.1963, -0.1963, 0.0]
    """
    time = renamed_keyword(deprecated, "time", "time_s", time_s, 0.0, "decode")
    refs, loader = _refs_and_loader(node_or_scene, time, allow_outside, max_pixels, base_dir, loader,
                                    max_memory)
    views = [v for k, ref in enumerate(refs) if (v := depth_image_view(ref, loader, k)) is not None]
    return build_surfels(views)
