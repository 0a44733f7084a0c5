"""``pyafx dibr points`` (DIBR objects → PLY points) and ``pyafx dibr make`` (meshes,
scenes or point clouds → DepthImageV2 objects)."""

from __future__ import annotations

import click

from pyafx.cli.commands.options import (allow_outside_option, check_output, load_scene, max_memory_option, parents_option,
                      reported_warnings, time_option)


def register(main: click.Group) -> None:
    """Add the ``dibr`` command group to ``main``."""
    @main.group()
    def dibr() -> None:
        """Depth image-based representation (DepthImageV2) tools."""

    @dibr.command()
    @click.argument("scene", type=click.Path(dir_okay=False))
    @click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
                  help="The PLY file to write.")
    @time_option(0.0, "Scene time in seconds (MovieTexture frames, timed commands).")
    @click.option("--format", "layout", type=click.Choice(["plain", "3dgs"]), default="plain",
                  show_default=True,
                  help="plain: x y z, normal, RGBA, splat axes, radius; 3dgs: the 3D Gaussian "
                       "Splatting layout that splat viewers open.")
    @click.option("--max-pixels", default=None, type=click.IntRange(1),
                  help="Largest image / PointTexture width*height accepted.")
    @max_memory_option
    @allow_outside_option
    @parents_option
    def points(scene: str, output: str, time_s: float, layout: str, max_pixels: int | None,
               allow_outside, parents: bool, max_memory) -> None:
        """Decode every DepthImageV2 of SCENE to world-space surfels and write them as PLY."""
        from pathlib import Path

        from pyafx.dibr import decode
        from pyafx.base.errors import FormatError
        from pyafx.formats import ply
        from pyafx.media.images import DEFAULT_MAX_PIXELS

        if Path(output).suffix.lower() != ".ply":
            raise FormatError(f"{output}: pyafx dibr points writes PLY files (use .ply)")
        from pyafx.cli.commands.compile_notice import compile_notice, kernel_modules

        check_output(output, parents)
        sc = load_scene(scene, allow_outside)
        with reported_warnings(also=lambda: sc.warnings), compile_notice(kernel_modules(sc, render=False)):
            s = decode(sc, time_s, allow_outside=allow_outside,
                       max_pixels=max_pixels or DEFAULT_MAX_PIXELS, max_memory=max_memory)
        if not len(s):
            raise FormatError(f"{scene}: the scene has no DIBR samples to write as points")
        ply.dump_surfels(s, output, layout)
        click.echo(f"wrote {output}: {len(s)} surfels ({layout})")

    @dibr.command()
    @click.argument("source", type=click.Path(dir_okay=False))
    @click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
                  help="The BT file to write; the images go beside it.")
    @click.option("--layout", default=None,
                  help="[box for scenes, point for point clouds] box (six orthographic views), "
                       "orbit:N (N perspective views), point "
                       "(layered depth along x, y, z), point:1 (one, along the axis that needs "
                       "the fewest layers) or point:x|y|z.")
    @click.option("--resolution", default=None, type=click.IntRange(4, 8192),
                  help="Pixels along a view's longest side [meshes: 256; point clouds: the "
                       "lattice they lie on, else the median point spacing].")
    @click.option("--depth-bits", default=16, show_default=True, type=click.IntRange(2, 32),
                  help="Depth bits: 8 or 16 for depth images, up to 32 for PointTextureV2.")
    @click.option("--maps", default="color,depth,normal", show_default=True,
                  help="SimpleTextureV2 maps: any of color, depth, normal, splat.")
    @click.option("--layers", default=None, type=click.IntRange(1, 1024),
                  help="Most surfaces kept per ray (point layouts) [all].")
    @click.option("--lighting", type=click.Choice(["lit", "unlit"]), default=None,
                  help="Store albedo to be lit, or final colour drawn unlit [as the source].")
    @time_option(0.0, "Scene time in seconds (animated sources).")
    @allow_outside_option
    @parents_option
    def make(source: str, output: str, layout: str, resolution: int | None, depth_bits: int,
             maps: str, layers: int | None, lighting: str | None, time_s: float,
             allow_outside: bool, parents: bool) -> None:
        """Encode SOURCE (a scene pyafx reads, or a point-cloud PLY) as DepthImageV2 objects."""
        import shutil
        import tempfile
        from pathlib import Path

        from pyafx.pipeline.authoring import make as make_dibr
        from pyafx.base.errors import FormatError
        from pyafx.formats import dump

        out = Path(output)
        if out.suffix.lower() != ".bt":
            raise FormatError(f"{output}: pyafx dibr make writes a BT scene (use .bt)")
        wanted = tuple(m.strip() for m in maps.split(",") if m.strip())
        from pyafx.cli.commands.compile_notice import compile_notice, kernel_modules

        check_output(output, parents)
        src = source if Path(source).suffix.lower() == ".ply" else load_scene(source, allow_outside)
        # a point cloud runs the normals kernels; a scene is rasterised into the views
        kernels = ["pyafx.dibr.normals"] if isinstance(src, str) else \
            ["pyafx.draw.capture", "pyafx.draw.raster", "pyafx.drawables.texture"] + kernel_modules(src, render=False)
        folder = out.parent if str(out.parent) else Path(".")
        # everything is made in a temporary folder beside the output, then moved in:
        # a failure leaves nothing half-written
        tmp = Path(tempfile.mkdtemp(prefix=".pyafx-make-", dir=folder))
        try:
            with reported_warnings(), compile_notice(kernels):
                scene = make_dibr(src, tmp, layout=layout, resolution=resolution,
                                  depth_bits=depth_bits, maps=wanted, layers=layers,
                                  time_s=time_s, lighting=lighting, prefix=out.stem)
            dump(scene, tmp / out.name)
            files = sorted(p.name for p in tmp.iterdir())
            for name in files:
                (tmp / name).replace(folder / name)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        n_views = sum(1 for n in scene.nodes() if n.decl.name == "DepthImageV2")
        layout = layout or ("point" if isinstance(src, str) else "box")
        click.echo(f"wrote {output}: {n_views} DepthImageV2 ({layout}), {len(files) - 1} image(s)")
