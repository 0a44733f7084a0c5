"""The fuzz harnesses' smoke run (issue 26): each harness (tools/fuzz_harnesses.py) on
its seeds and a fixed set of deterministic mutations of them. Every input must load,
or be refused with a PyafxError that names its place; any other exception fails.
The coverage-guided campaign is ``tools/fuzz.py`` (docs/reliability.md)."""

from __future__ import annotations

import random
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
from fuzz_harnesses import HARNESSES, NoPlace, has_place, mutate  # noqa: E402

#: Inputs per harness: its first seeds, then mutations of them (a fixed seed: CI draws
#: the same inputs every run). About 60 s for all harnesses on two cores.
SEEDS_PER_HARNESS = 6
MUTATIONS_PER_HARNESS = 40


def _inputs(h):
    seeds = h.seed_inputs(SEEDS_PER_HARNESS)
    rng = random.Random(f"pyafx-fuzz-{h.name}")
    out = list(seeds)
    for i in range(MUTATIONS_PER_HARNESS if seeds else 0):
        data = rng.choice(seeds)
        for _ in range(rng.randrange(1, 4)):
            # every other input through the format's own edits (boxes, descriptors, JSON) where it has them
            edited = h.mutator(data, rng.randrange(2**32)) if h.mutator is not None and i % 2 else None
            data = edited if edited is not None else mutate(data, rng, h.tokens)
        out.append(data)
    return out


@pytest.mark.parametrize("name", sorted(HARNESSES))
def test_harness_smoke(name):
    h = HARNESSES[name]
    inputs = _inputs(h)
    if not inputs:
        pytest.skip(f"no seed files for {name} in tests/data or pyafx/examples")
    outcomes = []
    for i, data in enumerate(inputs):
        t0 = time.perf_counter()
        try:
            outcomes.append(h.run(data, render=False))
        except NoPlace as e:
            pytest.fail(f"input {i}: {e}")
        except Exception as e:       # noqa: BLE001 - any other exception is the bug this test looks for
            raise AssertionError(f"{name} input {i} ({len(data)} bytes): internal error "
                                 f"{type(e).__name__}: {e}") from e
        assert time.perf_counter() - t0 < 30, f"{name} input {i} took over 30 s"
    assert "loaded" in outcomes[:SEEDS_PER_HARNESS]          # the seeds are real files


def test_the_place_check_tells_located_from_unlocated_errors():
    from pyafx.base.errors import FormatError, Location, ParseError

    assert has_place(ParseError("unexpected '}'", Location("fuzz.bt", 3, 7)))
    assert has_place(FormatError("/tmp/x/fuzz.mp4: moov/trak[1]/mdia: box runs past its parent"))
    assert not has_place(FormatError("bad data"))


def test_mutations_are_deterministic():
    h = HARNESSES["bt"]
    assert _inputs(h) == _inputs(h)


def test_the_campaign_minimises_a_crash_to_what_triggers_it(monkeypatch):
    import fuzz
    from fuzz_harnesses import Harness

    def load(path):
        if b"BOOM" in path.read_bytes():
            raise KeyError("boom")           # an internal error, as a crash looks
        return "not a scene"

    monkeypatch.setitem(HARNESSES, "boom", Harness("boom", "x.txt", (), load=load))
    data = b"#VRML V2.0 utf8\nShape { } BOOM Group { children [ ] }"
    with pytest.raises(KeyError) as e:
        HARNESSES["boom"].run(data)
    sig = fuzz.signature(e.value)
    assert sig.startswith("KeyError at ")
    assert fuzz.minimise("boom", data, sig, budget_s=30) == b"BOOM"
    assert fuzz.minimise("boom", b"harmless", sig) == b"harmless"


def test_a_refusal_without_a_place_has_the_raising_line_as_its_signature():
    import fuzz
    from pyafx.base.errors import FormatError

    try:
        try:
            raise FormatError("no place")
        except FormatError as inner:
            raise NoPlace("x") from inner
    except NoPlace as e:
        assert fuzz.signature(e).startswith("NoPlace(FormatError) at ")
