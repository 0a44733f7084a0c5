"""``pyafx convert``: rewrite a scene in another format."""

from __future__ import annotations

import click

from pyafx.cli.commands.options import (allow_outside_option, check_output, load_scene, max_memory_option, parents_option,
                      reported_warnings)


def register(main: click.Group) -> None:
    @main.command()
    @click.argument("input", type=click.Path())
    @click.argument("output", type=click.Path(dir_okay=False))
    @max_memory_option
    @allow_outside_option
    @parents_option
    @click.option("--copy-media", is_flag=True,
                  help="Copy the files the scene's relative URLs name (textures, DIBR images, "
                       "movies, Inline scenes) to the same places beside OUTPUT.")
    @click.option("--lossy", is_flag=True,
                  help="MPEG-4 outputs (.bt .xmt): drop, with a warning each, what has no MPEG-4 "
                       "form instead of refusing the scene.")
    @click.option("--quantize", type=click.Choice(["none", "auto"]), default="none", show_default=True,
                  help=".mp4 output: 'auto' chooses QuantizationParameter bits per value category so "
                       "that every decoded value is within --max-error (checked by decoding); 'none' "
                       "keeps the scene's own QuantizationParameter nodes.")
    @click.option("--max-error", type=float, default=1e-4, show_default=True,
                  help="--quantize auto: the largest error, relative to the scene's bounding box "
                       "(positions, sizes), to the field's range (colours, normals, rotations) or to the "
                       "values' range (texture coordinates, angles, scales, keys).")
    @click.option("--embed-media", is_flag=True,
                  help=".mp4 output: ImageTexture and MovieTexture files named by plain URLs become "
                       "tracks of the file (JPEG/PNG as they are, video and audio remuxed).")
    def convert(input: str, output: str, allow_outside, parents: bool, copy_media: bool, lossy: bool,
                max_memory, quantize: str, max_error: float, embed_media: bool) -> None:
        """Convert INPUT to OUTPUT; formats from the extensions: .bt .xmt (MPEG-4 BT, XMT-A),
        .mp4 (MPEG-4 BIFS; also input), .wrl (VRML97), .x3dv .x3d (X3D classic, XML), .gltf .glb,
        and .ply (output only)."""
        from pyafx import dump
        from pyafx.formats import format_from_path

        format_from_path(output)  # refuse unknown extensions before any work
        check_output(output, parents)
        scene = load_scene(input, allow_outside)
        from pathlib import Path

        from pyafx.pipeline import copy_media as media

        with reported_warnings(also=lambda: scene.warnings):
            if format_from_path(output) in ("gltf", "glb"):
                _dump_gltf(scene, output, allow_outside)
            elif format_from_path(output) == "mp4":
                report: list = []
                dump(scene, output, allow_outside=allow_outside, lossy=lossy, quantize=quantize,
                     max_error=max_error, report=report, embed_media=embed_media)
                if report:
                    plan = report[0]
                    click.echo(f"quantised for max error {max_error:g}: {plan.summary()}" if plan.chosen else
                               "not quantised: a QuantizationParameter would cost more than it saves")
            else:
                dump(scene, output, allow_outside=allow_outside, lossy=lossy)
        click.echo(f"wrote {output}")
        if format_from_path(output) in ("ply", "gltf", "glb", "mp4"):
            return                      # no URLs left: points, glTF with its images embedded, or MP4
            # (whose muxInfo media are tracks; plain URLs stay relative to the output)
        out_dir = Path(output).parent
        lost = media.missing_beside(media.relative_media(scene, allow_outside=allow_outside), out_dir)
        if lost and copy_media:
            n = len(media.copy_media(lost, out_dir))
            click.echo(f"copied {n} media file(s) beside {output}")
        elif lost:
            first = ", ".join(repr(u) for u, _ in lost[:3]) + (" ..." if len(lost) > 3 else "")
            click.echo(f"warning: {output}: {len(lost)} relative URL(s) ({first}) name files beside "
                       f"{input} that are not beside the output; --copy-media copies them", err=True)


def _dump_gltf(scene, output: str, allow_outside: bool) -> None:
    """glTF holds what pyafx draws: Inlines in place, LOD levels and Billboards as seen
    from the camera ``pyafx render`` picks (docs/decisions.md, glTF export)."""
    from pyafx.formats import gltf_write
    from pyafx.pipeline.inline import InlineResolver
    from pyafx.pipeline.prepare import choose_camera
    from pyafx.scene.traverse import Viewer

    cam = choose_camera(scene, (512, 512), allow_outside=allow_outside)
    up = cam.rotation @ (0.0, 1.0, 0.0)
    viewer = Viewer(position=tuple(float(v) for v in cam.position), up=tuple(float(v) for v in up))
    gltf_write.dump(scene, output, allow_outside=allow_outside, viewer=viewer,
                    inline=InlineResolver(scene.base_dir, allow_outside=allow_outside))
