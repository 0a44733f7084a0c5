"""Generate the DIBR and MultiTexture examples bundled in pyafx/examples/.

Run from the repository root: ``python tools/make_examples.py``. The output is
deterministic; the files are committed so that ``pyafx demo`` needs nothing else.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import pyafx
from pyafx.media.images import save_image
from pyafx.scene.node import Node
from pyafx.scene.scene import Scene

OUT = Path(__file__).resolve().parent.parent / "pyafx" / "examples"


def sphere_views(n_px: int, radius: float, near: float, far: float):
    """Ray-cast a sphere at the origin from +Z (orthographic, view width 2.4·radius).

    Returns colour (H,W,3) u8, depth (H,W) u16 (0 = empty), normal map (H,W,3) u8,
    all in VRML order (row 0 = bottom).
    """
    fov = 2.4 * radius
    c = (np.arange(n_px) + 0.5) / n_px
    x = (c - 0.5) * fov
    X, Y = np.meshgrid(x, x)                     # row j ↔ y increasing upwards
    r2 = X * X + Y * Y
    inside = r2 < radius * radius
    Z = np.sqrt(np.clip(radius * radius - r2, 0, None))
    cam_z = 10.0
    dist = cam_z - Z                             # distance from the viewpoint plane
    dmax = 65535
    d = 1 + (1 - (dist - near) / (far - near)) * (dmax - 1)
    depth = np.where(inside, np.round(d), 0).astype(np.uint16)
    n = np.stack([X, Y, Z], -1) / radius
    nmap = np.where(inside[..., None], np.round((n * 0.5 + 0.5) * 255), 0).astype(np.uint8)
    lon = np.arctan2(X, Z)
    lat = np.arcsin(np.clip(Y / radius, -1, 1))
    checker = ((np.floor(lon / (np.pi / 6)) + np.floor(lat / (np.pi / 6))) % 2).astype(bool)
    col = np.where(checker[..., None], [230, 120, 40], [40, 90, 200]).astype(np.uint8)
    col = np.where(inside[..., None], col, 0).astype(np.uint8)
    return col, depth, nmap


def dibr_simple() -> None:
    col, depth, nmap = sphere_views(64, 1.0, 8.0, 12.0)
    save_image(OUT / "sphere_color.png", col)
    save_image(OUT / "sphere_depth.png", depth)
    save_image(OUT / "sphere_normal.png", nmap)
    di = Node("DepthImageV2", def_name="SPHERE_FRONT", position=[0, 0, 10], nearPlane=8.0, farPlane=12.0,
              fieldOfView=[2.4, 2.4], orthographic=True,
              diTexture=Node("SimpleTextureV2",
                             texture=Node("ImageTexture", url=["sphere_color.png"]),
                             depth=Node("ImageTexture", url=["sphere_depth.png"]),
                             normal=Node("ImageTexture", url=["sphere_normal.png"])))
    scene = Scene(roots=[Node("Group", children=[Node("WorldInfo", title="DIBR v2: SimpleTextureV2 sphere"),
                                                 Node("Transform", children=[di])])], format="bt")
    pyafx.dump(scene, OUT / "dibr_simple_sphere.bt")


def _captured_colour(nrm) -> list[float]:
    """The colour a sample was captured with: a latitude/longitude checker lit by a key
    light from the upper left front (DIBR colours are shown as captured, unlit)."""
    x, y, z = nrm
    lon, lat = np.arctan2(x, z), np.arcsin(np.clip(y, -1, 1))
    checker = (np.floor(lon / (np.pi / 6)) + np.floor(lat / (np.pi / 6))) % 2
    albedo = np.array([0.95, 0.62, 0.22]) if checker else np.array([0.22, 0.45, 0.9])
    light = np.array([-0.45, 0.6, 0.66]) / np.linalg.norm([-0.45, 0.6, 0.66])
    shade = 0.3 + 0.7 * max(0.0, float(np.dot(nrm, light)))
    return [float(v) for v in np.clip(albedo * shade, 0, 1)]


def dibr_point() -> None:
    """A PointTextureV2 sphere: two layers per covered pixel (front and back), with normals
    and shaded, checkered colours (so it reads as a sphere without scene lights)."""
    n, radius, near, far, bits = 48, 1.0, 8.0, 12.0, 11
    dmax = (1 << (bits + 1)) - 1
    fov = 2.4 * radius
    counts, values, colors, normals = [], [], [], []
    for j in range(n):                 # rows from the bottom
        for i in range(n):
            x = ((i + 0.5) / n - 0.5) * fov
            y = ((j + 0.5) / n - 0.5) * fov
            r2 = x * x + y * y
            if r2 >= radius * radius:
                counts.append(0)
                continue
            z = np.sqrt(radius * radius - r2)
            layer = []
            for zz in (z, -z):
                dist = 10.0 - zz
                d = int(round(1 + (1 - (dist - near) / (far - near)) * (dmax - 1)))
                layer.append(d)
                normals.append([x, y, zz])
                colors.append(_captured_colour(np.array([x, y, zz]) / radius))
            counts.append(len(layer))
            values.append(layer)
    depth = []
    k = 0
    for c in counts:
        depth.append(c)
        if c:
            depth.extend(values[k])
            k += 1
    di = Node("DepthImageV2", def_name="SPHERE_LDI", position=[0, 0, 10], nearPlane=near, farPlane=far,
              fieldOfView=[fov, fov], orthographic=True,
              diTexture=Node("PointTextureV2", width=n, height=n, depthNbBits=bits, depth=depth,
                             color=colors, normal=Node("Normal", vector=normals)))
    scene = Scene(roots=[Node("Group", children=[Node("WorldInfo", title="DIBR v2: PointTextureV2 sphere"), di])],
                  format="bt")
    pyafx.dump(scene, OUT / "dibr_point_sphere.bt")


def multitexture() -> None:
    """Two procedural textures combined by MultiTexture in several modes (one quad per mode)."""
    s = np.arange(32)
    checker = (((s[:, None] // 8) + (s[None, :] // 8)) % 2 * 200 + 30).astype(np.uint8)
    grad = np.stack([np.tile(np.linspace(0, 255, 32), (32, 1)),
                     np.tile(np.linspace(255, 0, 32)[:, None], (1, 32)),
                     np.full((32, 32), 128.0)], -1).astype(np.uint8)
    save_image(OUT / "mt_checker.png", checker)
    save_image(OUT / "mt_gradient.png", grad)
    modes = ["MODULATE", "ADD", "SUBTRACT", "ADDSIGNED", "BLENDFACTORALPHA", "DOTPRODUCT3"]
    from pyafx.scene.nodes.texture import MODE_NAMES

    quad = Node("IndexedFaceSet", def_name="QUAD",
                coord=Node("Coordinate", point=[[-0.5, -0.5, 0], [0.5, -0.5, 0], [0.5, 0.5, 0], [-0.5, 0.5, 0]]),
                coordIndex=[0, 1, 2, 3, -1],
                texCoord=Node("TextureCoordinate", point=[[0, 0], [1, 0], [1, 1], [0, 1]]), solid=False)
    # a 3 × 2 grid (x 0..2.2, y 0..-1.1, quads 1 wide): from z = 4.3 the default
    # 45° field of view (a square image) spans ±1.78 around the grid's centre
    kids = [Node("Viewpoint", position=[1.1, -0.55, 4.3], description="MultiTexture modes")]
    for k, m in enumerate(modes):
        mt = Node("MultiTexture", alpha=0.3, mode=[0, MODE_NAMES.index(m)],
                  texture=[Node("ImageTexture", url=["mt_checker.png"]),
                           Node("ImageTexture", url=["mt_gradient.png"])])
        shape = Node("Shape", appearance=Node("Appearance", material=Node("Material"), texture=mt),
                     geometry=quad)
        kids.append(Node("Transform", translation=[1.1 * (k % 3), -1.1 * (k // 3), 0], children=[shape]))
    scene = Scene(roots=[Node("Group", children=kids)], format="bt")
    pyafx.dump(scene, OUT / "multitexture_modes.bt")
    scene.format = "x3d"
    scene.profile = "Interchange"
    scene.components = [("Texturing", "3")]
    pyafx.dump(scene, OUT / "multitexture_modes_x3d.x3dv")


def boxtexture_torus() -> None:
    """A torus as BoxTexture: six orthographic 128² views (the tests' independent generator)."""
    import sys

    sys.path.insert(0, str(OUT.parent.parent))
    from tests.render.boxtexture import make_boxtexture

    def checker(p):
        k = (np.floor(p[..., 0] * 5) + np.floor(p[..., 1] * 5) + np.floor(p[..., 2] * 5)) % 2
        return np.where(k[..., None] > 0, [0.95, 0.75, 0.2], [0.15, 0.35, 0.8])

    scene = make_boxtexture(OUT, "torus", n_px=128, bits=16, colour=checker)
    for di in scene.roots[0].children:
        di.def_name = None
    group = Node("Transform", def_name="TORUS", rotation=[1, 0, 0, 0.5], children=scene.roots[0].children)
    scene.roots = [Node("Group", children=[Node("WorldInfo", title="DIBR v2: BoxTexture torus (6 views)"),
                                           Node("Viewpoint", position=[0, 0, 4.2]), group])]
    pyafx.dump(scene, OUT / "dibr_boxtexture_torus.bt")


def mixed() -> None:
    """Meshes and a DIBR object in one depth buffer: the PointTexture sphere on a textured floor,
    half hidden behind a box."""
    src = pyafx.load(OUT / "dibr_point_sphere.bt")
    di = [n for n in src.nodes() if n.type_name == "DepthImageV2"][0]
    di.def_name = "SPHERE"
    floor = Node("Shape", appearance=Node("Appearance", material=Node("Material"),
                                          texture=Node("ImageTexture", url=["mt_checker.png"])),
                 geometry=Node("IndexedFaceSet", coord=Node("Coordinate", point=[[-3, -1, -3], [3, -1, -3],
                                                                                  [3, -1, 3], [-3, -1, 3]]),
                               coordIndex=[0, 3, 2, 1, -1], solid=False,
                               texCoord=Node("TextureCoordinate", point=[[0, 0], [0, 3], [3, 3], [3, 0]])))
    box = Node("Transform", translation=[0.9, -0.4, 1.2], rotation=[0, 1, 0, 0.6], children=[
        Node("Shape", appearance=Node("Appearance", material=Node("Material", diffuseColor=[0.3, 0.7, 0.35],
                                                                   specularColor=[0.5, 0.5, 0.5])),
             geometry=Node("Box", size=[0.8, 1.2, 0.8]))])
    scene = Scene(roots=[Node("Group", children=[
        Node("WorldInfo", title="Meshes and DIBR in one depth buffer"),
        Node("Viewpoint", position=[0.6, 0.8, 5.5], orientation=[1, 0, 0, -0.15]),
        Node("DirectionalLight", direction=[-0.4, -1, -0.5], intensity=0.6),
        floor, box, Node("Transform", children=[di])])], format="bt")
    pyafx.dump(scene, OUT / "mixed_mesh_dibr.bt")


if __name__ == "__main__":
    dibr_simple()
    dibr_point()
    multitexture()
    boxtexture_torus()
    mixed()
    print("examples written to", OUT)
