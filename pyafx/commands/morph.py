"""``pyafx morph``: write the evaluated (static) shape of a MorphShape."""

from __future__ import annotations

import click

from pyafx.cli.commands.options import (allow_outside_option, check_output, load_scene, parents_option, reported_warnings,
                      time_option)


def _parse_weights(text: str) -> list[float]:
    try:
        return [float(v) for v in text.replace(" ", ",").split(",") if v]
    except ValueError:
        raise click.BadParameter(f"{text!r} is not a comma-separated list of numbers",
                                 param_hint="'--weights'") from None


def _world_matrix(scene, node):
    """The world matrix of ``node``'s first appearance under the scene's grouping nodes."""
    import numpy as np

    from pyafx.scene.traverse import walk_transformed

    for n, m, _ in walk_transformed(scene.roots):
        if n is node:
            return m
    return np.eye(4)


def _placed(shape, matrix):
    """``shape`` with ``matrix`` applied: points and normals baked in when its geometry
    has coordinates, else the shape wrapped in an equivalent Transform."""
    import numpy as np

    from pyafx.base.geometry import apply, apply_to_normals, decompose_matrix
    from pyafx.scene.node import Node

    if np.allclose(matrix, np.eye(4)):
        return shape
    geo = shape.get("geometry")
    coord = geo.get("coord") if geo is not None and "coord" in geo.decl.fields else None
    if coord is None or coord.decl.name != "Coordinate":
        t, r, s = decompose_matrix(matrix)
        return Node("Transform", translation=t, rotation=r, scale=s, children=[shape])
    geo = Node(geo.decl.name, **geo.values)         # the evaluated nodes stay untouched
    shape = Node("Shape", shape.def_name, **{**shape.values, "geometry": geo})
    geo.set("coord", Node("Coordinate", point=apply(matrix, coord.get("point"))))
    normal = geo.get("normal") if "normal" in geo.decl.fields else None
    if normal is not None and len(normal.get("vector")):
        geo.set("normal", Node("Normal", vector=apply_to_normals(matrix, normal.get("vector"))))
    if np.linalg.det(matrix[:3, :3]) < 0 and "ccw" in geo.decl.fields:
        geo.set("ccw", not geo.get("ccw"))          # a mirror turns the winding around
    return shape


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
    @click.option("--local", is_flag=True,
                  help="Write the shape in its own coordinates (default: with the transforms of the "
                       "groups above it applied, where it appears in the scene).")
    @allow_outside_option
    @parents_option
    def morph(file: str, def_name: str, weights: str | None, time_s: float | None,
              animation: str | None, output: str, local: bool, allow_outside: bool, parents: bool) -> None:
        """Evaluate MorphShape DEF of FILE (M = B + Σ (Tᵢ − B)·wᵢ) and write the static Shape.

        The shape is written where it appears in the scene (its parents' transforms
        applied to its points and normals); --local writes it in its own coordinates."""
        from pyafx import dump
        from pyafx.base.errors import PyafxError
        from pyafx.formats import format_from_path
        from pyafx.morph import evaluate
        from pyafx.scene.scene import Scene
        from pyafx.scene.timeline import scene_at

        if weights is not None and time_s is not None:
            raise click.UsageError("give --weights or --time, not both")
        fmt = format_from_path(output)
        if fmt in ("ply", "mp4"):
            raise PyafxError(f"{output}: pyafx morph writes the shape as a scene "
                             f"(.wrl .bt .x3dv .x3d .xmt .gltf .glb), not .{fmt}")
        check_output(output, parents)
        scene = loaded = load_scene(file, allow_outside)
        if time_s is not None or animation is not None:
            scene = scene_at(scene, time_s or 0.0, animation=animation)
        try:
            node = scene.find(def_name)
        except KeyError as e:
            raise PyafxError(f"{file}: {e.args[0]}") from None
        if node.decl.name != "MorphShape":
            raise PyafxError(f"{file}: {def_name} is a {node.decl.name}, not a MorphShape")
        given = None if weights is None else _parse_weights(weights)
        n_targets = len(node.get("targetShapes"))
        if given is not None and len(given) != n_targets:
            raise click.BadParameter(f"gives {len(given)} weight(s); MorphShape {def_name!r} has "
                                     f"{n_targets} target shape(s)", param_hint="'--weights'")
        shape = evaluate(node, given)
        shape.def_name = def_name
        if not local:
            shape = _placed(shape, _world_matrix(scene, node))
        out = Scene(roots=[shape], format=fmt if fmt in ("bt", "vrml", "x3d") else "vrml")
        with reported_warnings(also=lambda: loaded.warnings):
            dump(out, output)
        click.echo(f"wrote {output}")
