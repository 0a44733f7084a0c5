"""``pyafx morph``: write the evaluated (static) shape of a MorphShape."""

from __future__ import annotations

import click

from .options import allow_outside_option, load_scene, time_option


def _parse_weights(text: str) -> list[float]:
    try:
        return [float(v) for v in text.replace(" ", ",").split(",") if v]
    except ValueError:
        raise click.BadParameter(f"{text!r} is not a comma-separated list of numbers",
                                 param_hint="--weights") from None


def register(main: click.Group) -> None:
    """Add the ``morph`` subcommand to the ``pyafx`` group."""
    @main.command()
    @click.argument("file", type=click.Path(dir_okay=False))
    @click.option("--def", "def_name", required=True, help="DEF name of the MorphShape.")
    @click.option("--weights", help="Comma-separated weights, one per target (default: the file's).")
    @time_option(None, "Evaluate the animation (BIFS commands, weight tracks) at this time in seconds.")
    @click.option("--animation", help="Which glTF animation plays with --time (default: the first).")
    @click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
                  help="Output file (.wrl .bt .x3dv .gltf .glb).")
    @allow_outside_option
    def morph(file: str, def_name: str, weights: str | None, time_s: float | None,
              animation: str | None, output: str, allow_outside: bool) -> None:
        """Evaluate MorphShape DEF of FILE (M = B + Σ (Tᵢ − B)·wᵢ) and write the static Shape."""
        from .. import dump
        from ..errors import PyafxError
        from ..formats import format_from_path
        from ..morph import evaluate
        from ..scene.scene import Scene
        from ..scene.timeline import scene_at

        if weights is not None and time_s is not None:
            raise click.UsageError("give --weights or --time, not both")
        fmt = format_from_path(output)
        scene = load_scene(file, allow_outside)
        if time_s is not None or animation is not None:
            scene = scene_at(scene, time_s or 0.0, animation=animation)
        try:
            node = scene.find(def_name)
        except KeyError as e:
            raise PyafxError(f"{file}: {e.args[0]}") from None
        if node.decl.name != "MorphShape":
            raise PyafxError(f"{file}: {def_name} is a {node.decl.name}, not a MorphShape")
        shape = evaluate(node, None if weights is None else _parse_weights(weights))
        shape.def_name = def_name
        out = Scene(roots=[shape], format=fmt if fmt in ("bt", "vrml", "x3d") else "vrml")
        dump(out, output)
        click.echo(f"wrote {output}")
