"""The files a scene's URLs name, and copying them beside a converted scene.

A scene names its media (textures, DIBR images, movies, Inline scenes, Background
panoramas) by URLs relative to its own folder. Written to another folder, a scene keeps
those URLs, which then point at nothing: :func:`relative_media` lists the files such URLs
name, and :func:`copy_media` copies them to the same relative places beside the output.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from pyafx.base.errors import PyafxError
from pyafx.scene.scene import Scene
from pyafx.media.images import resolve_url
from pyafx.media.video import is_sequence_url

#: Nodes whose url fields are hyperlinks, not media the scene loads.
_LINKS = frozenset({"Anchor"})


def _url_values(scene: Scene):
    for node in scene.nodes():
        if node.decl.name in _LINKS:
            continue
        for name, fd in node.decl.fields.items():
            if fd.is_event or not (name == "url" or name.endswith("Url")):
                continue
            value = node.get(name)
            for url in ([value] if isinstance(value, str) else list(value or ())):
                yield str(url)


def relative_media(scene: Scene, *, allow_outside=False) -> list[tuple[str, Path]]:
    """``(url, file)`` for every relative URL of ``scene`` that names an existing file
    inside the scene's folder tree (absolute, network and missing URLs are left out).

    Examples
    --------
    >>> import pyafx
    >>> from pyafx.examples import EXAMPLES_DIR
    >>> s = pyafx.load(EXAMPLES_DIR / "dibr_simple_sphere.bt")
    >>> sorted(u for u, _ in relative_media(s))
    ['sphere_color.png', 'sphere_depth.png', 'sphere_normal.png']
    """
    base = scene.base_dir
    out: dict[str, Path] = {}
    for url in _url_values(scene):
        raw = url.strip()
        if not raw or "://" in raw or raw.startswith(("/", "\\", "file:")) or is_sequence_url(raw):
            continue
        try:
            p = resolve_url(raw, base, allow_outside=allow_outside)
        except PyafxError:
            continue
        if p.is_file():
            out.setdefault(raw, p)
    return sorted(out.items())


def missing_beside(media: list[tuple[str, Path]], out_dir: Path) -> list[tuple[str, Path]]:
    """The entries of ``media`` whose URL does not name the same file from ``out_dir``."""
    out_dir = Path(out_dir).resolve()
    return [(u, p) for u, p in media if (out_dir / u).resolve() != p.resolve()
            and not (out_dir / u).is_file()]


def copy_media(media: list[tuple[str, Path]], out_dir: Path) -> list[Path]:
    """Copy each file to ``out_dir / url`` (folders made as needed); an existing file
    there is left alone. Returns the files written."""
    written = []
    for url, src in media:
        dst = Path(out_dir) / url
        if dst.exists():
            continue
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dst)
        written.append(dst)
    return written
