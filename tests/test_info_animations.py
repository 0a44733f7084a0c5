"""``pyafx info`` says what is in the file: every node type, every ROUTE, the animations (issue 27)."""

from __future__ import annotations

import json
import re
from collections import Counter

from click.testing import CliRunner

import pyafx
from pyafx.cli.main import main
from pyafx.examples import EXAMPLES_DIR


def info_json(path):
    r = CliRunner().invoke(main, ["info", str(path), "--json"])
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout)


def test_a_bt_converted_from_gltf_counts_its_routes_sensor_interpolator_and_valuator(tmp_path):
    bt = tmp_path / "blob.bt"
    pyafx.dump(pyafx.load(EXAMPLES_DIR / "morph_blob.glb"), bt)
    text = bt.read_text(encoding="utf-8")
    # what the file holds, read from its text alone: node types are "Name {" after DEF x / a field
    body = text[text.index("DEF PYAFX_ROOTS") if "PYAFX_ROOTS" in text else 0:]
    in_text = Counter(re.findall(r"\b([A-Z][A-Za-z0-9]*)\s*\{", body))
    routes = len(re.findall(r"^\s*ROUTE\b", text, re.M))
    assert routes == 3 and in_text["TimeSensor"] == 1
    d = info_json(bt)
    assert d["routes"] == routes
    for t in ("TimeSensor", "CoordinateInterpolator", "Valuator", "MorphShape", "IndexedFaceSet"):
        assert d["nodes"].get(t) == in_text[t], t
    cycle = float(re.search(r"cycleInterval\s+([0-9.eE+-]+)", text).group(1))
    last_key = float(re.search(r"key \[([^\]]*)\]", text).group(1).split()[-1])
    (track,) = [a for a in d["animations"] if a["kind"] == "weight track"]
    assert track["target"] == "BLOB" and track["cycle_s"] == cycle
    assert abs(track["duration_s"] - last_key * cycle) < 1e-6
    assert [s.split()[0] for s in track["stored_as"]] == ["TimeSensor", "CoordinateInterpolator", "Valuator"]
    out = CliRunner().invoke(main, ["info", str(bt)]).stdout
    assert "3 routes" in out and "weight track" in out and f"{cycle:g} s" in out


def test_time_sensors_list_the_chains_they_drive_and_their_cycle(tmp_path):
    f = tmp_path / "a.wrl"
    f.write_text("#VRML V2.0 utf8\n"
                 "DEF CLOCK TimeSensor { cycleInterval 4 loop TRUE }\n"
                 "DEF MOVE PositionInterpolator { key [0 1] keyValue [0 0 0, 1 0 0] }\n"
                 "DEF SPIN OrientationInterpolator { key [0 1] keyValue [0 1 0 0, 0 1 0 3] }\n"
                 "DEF IDLE TimeSensor { }\n"
                 "DEF X Transform { children Shape { geometry Box {} } }\n"
                 "ROUTE CLOCK.fraction_changed TO MOVE.set_fraction\n"
                 "ROUTE CLOCK.fraction_changed TO SPIN.set_fraction\n"
                 "ROUTE MOVE.value_changed TO X.set_translation\n"
                 "ROUTE SPIN.value_changed TO X.set_rotation\n")
    d = info_json(f)
    assert d["routes"] == 4 and d["nodes"]["TimeSensor"] == 2 and d["total_nodes"] == 7
    clock, idle = [a for a in d["animations"] if a["kind"] == "TimeSensor"]
    assert (clock["def"], clock["cycle_s"], clock["loop"]) == ("CLOCK", 4.0, True)
    assert sorted(clock["chains"]) == ["CLOCK.fraction_changed → MOVE.set_fraction → X.translation",
                                       "CLOCK.fraction_changed → SPIN.set_fraction → X.rotation"]
    assert (idle["def"], idle["cycle_s"], idle["chains"]) == ("IDLE", 1.0, [])
