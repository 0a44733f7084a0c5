"""``--root DIR``: the folder tree a scene may read, for a Castle-like project whose
scenes load textures from a sibling ``../textures`` folder."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from pyafx.cli.main import main

SCENE = """#VRML V2.0 utf8
Viewpoint { position 0 0 3 }
Shape {
  appearance Appearance { texture ImageTexture { url "%s" } }
  geometry IndexedFaceSet { coord Coordinate { point [-1 -1 0, 1 -1 0, 1 1 0, -1 1 0] }
                            coordIndex [0 1 2 3 -1] }
}
"""


@pytest.fixture
def project(tmp_path):
    """project/scenes/quad.wrl using project/textures/red.png, and a secret beside project/."""
    (tmp_path / "project" / "scenes").mkdir(parents=True)
    (tmp_path / "project" / "textures").mkdir()
    Image.fromarray(np.full((4, 4, 3), (255, 0, 0), np.uint8)).save(tmp_path / "project" / "textures" / "red.png")
    Image.fromarray(np.full((4, 4, 3), (0, 0, 255), np.uint8)).save(tmp_path / "secret.png")
    scene = tmp_path / "project" / "scenes" / "quad.wrl"
    scene.write_text(SCENE % "../textures/red.png")
    (tmp_path / "project" / "scenes" / "escape.wrl").write_text(SCENE % "../../secret.png")
    return tmp_path / "project"


def run(*args):
    r = CliRunner().invoke(main, [str(a) for a in args])
    return r.exit_code, r.stdout, r.stderr


def centre(path) -> tuple:
    img = np.asarray(Image.open(path).convert("RGB"))
    return tuple(int(v) for v in img[img.shape[0] // 2, img.shape[1] // 2])


def test_without_root_the_texture_is_refused_and_the_warning_names_root(project, tmp_path):
    out = tmp_path / "a.png"
    code, _, err = run("render", project / "scenes" / "quad.wrl", "-o", out, "--size", "32x32")
    assert code == 0
    assert f"--root {project}" in err and "--allow-outside" in err
    assert centre(out) != (255, 0, 0)


def test_root_lets_the_project_tree_be_read(project, tmp_path):
    out = tmp_path / "b.png"
    code, _, err = run("render", "--root", project, project / "scenes" / "quad.wrl", "-o", out,
                       "--size", "32x32")
    assert code == 0 and "warning" not in err, err
    assert centre(out) == (255, 0, 0)


def test_root_still_guards_its_own_boundary(project, tmp_path):
    out = tmp_path / "c.png"
    code, _, err = run("render", "--root", project, project / "scenes" / "escape.wrl", "-o", out,
                       "--size", "32x32")
    assert code == 0 and "secret.png" in err and f"the allowed tree {project}" in err
    assert centre(out) != (0, 0, 255)


def test_a_root_that_is_too_small_does_not_help(project, tmp_path):
    code, _, err = run("render", "--root", project / "scenes", project / "scenes" / "quad.wrl",
                       "-o", tmp_path / "d.png", "--size", "32x32")
    assert code == 0 and f"--root {project}" in err


def test_the_scene_must_be_inside_root(project, tmp_path):
    code, _, err = run("validate", "--root", project / "textures", project / "scenes" / "quad.wrl")
    assert code == 1 and "not inside --root" in err


def test_validate_with_root_checks_the_image(project):
    code, out, err = run("validate", project / "scenes" / "quad.wrl")
    code_r, out_r, err_r = run("validate", "--root", project, project / "scenes" / "quad.wrl")
    assert code_r == 0 and out_r.strip() == "ok" and "outside" not in err_r, err_r


def _scene_commands():
    for name, cmd in main.commands.items():
        if hasattr(cmd, "commands"):
            yield from ((f"{name} {sub}", c) for sub, c in cmd.commands.items())
        else:
            yield name, cmd


@pytest.mark.parametrize("name", ["info", "validate", "convert", "render", "animate", "morph", "dibr points"])
def test_every_command_that_reads_a_scene_has_root_beside_allow_outside(name):
    cmd = dict(_scene_commands())[name]
    params = [p.name for p in cmd.params]
    assert "root" in params and "allow_outside" in params


def test_inline_honours_root(project, tmp_path):
    """An Inline of ../textures/../shared.wrl-like files obeys --root like textures do."""
    (project / "shared").mkdir()
    (project / "shared" / "box.wrl").write_text("#VRML V2.0 utf8\nShape { geometry Box { } }\n")
    (tmp_path / "outside.wrl").write_text("#VRML V2.0 utf8\nShape { geometry Box { } }\n")
    scene = project / "scenes" / "inl.wrl"
    scene.write_text('#VRML V2.0 utf8\nInline { url "../shared/box.wrl" }\nInline { url "../../outside.wrl" }\n')
    import pyafx
    from pyafx.pipeline.inline import InlineResolver

    r = InlineResolver(scene.parent, allow_outside=project)
    inline_in, inline_out = pyafx.load(scene).roots
    assert [n.type_name for n in r(inline_in)] == ["Shape"]
    with pytest.raises(Exception) as e:
        r._resolve("../../outside.wrl", scene.parent)
    assert f"the allowed tree {project}" in str(e.value)
