"""Counterexample files and ``hybridlang simulate FILE --replay F.json``.

The parking spec with ``parks`` tightened is falsified, its counterexample written, replayed by
the CLI (reproduced, exit 0), tampered with (NOT reproduced, exit 1) and broken (exit 2).
"""

from __future__ import annotations

import io
import json
import math
import shutil
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from paths import ROOT

import hybridlang
from hybridlang import cli
from hybridlang.atomic import OutputError
from hybridlang.check.falsify.cexfile import CounterexampleFileError, read_counterexample, write_counterexample
from hybridlang.check.falsify.search import falsify, falsify_search
from hybridlang.check.verdict import Counterexample
from hybridlang.ir.nodes import PropertyKind

SPECS = ROOT / "specs"
PARKS = "abs(x - 14) <= 0.25"


def parking_variant(folder: Path, x_tolerance: str) -> Path:
    """specs/parking.ha with its lib copied and ``parks`` tightened in x."""
    shutil.copytree(SPECS / "lib", folder / "lib")
    task = folder / "lib" / "parking_task.ha"
    text = task.read_text()
    assert text.count(PARKS) == 1
    task.write_text(text.replace(PARKS, f"abs(x - 14) <= {x_tolerance}"))
    spec = folder / "parking.ha"
    shutil.copy(SPECS / "parking.ha", spec)
    return spec


def run_cli(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = cli.run(["simulate", *map(str, argv)], out, err)
    return code, out.getvalue(), err.getvalue()


def parks_ever_holds(run) -> bool:
    """The tightened parks at some sample, computed directly from the samples (not the monitor)."""
    s = run.samples
    stationary = np.array([m == "Stationary" for m in s.mode_of("Controller")])
    ok = stationary & (np.abs(s["x"] - 14) <= 0.05) & (np.abs(s["y"] - 14) <= 0.05) & (np.abs(s["phi"] - math.pi / 2) <= 0.03)
    return bool(np.any(ok[s.time <= 16]))


@pytest.fixture(scope="module")
def parking(tmp_path_factory):
    folder = tmp_path_factory.mktemp("parking")
    spec = parking_variant(folder, "0.05")
    model = hybridlang.load(spec)
    start = time.monotonic()
    cex = falsify(model, "parks", budget_runs=20, seed=0, deadline_s=60)
    seconds = time.monotonic() - start
    path = folder / "cex.json"
    write_counterexample(path, cex, spec)
    return model, spec, cex, path, seconds


def test_tightened_parking_is_falsified(parking):
    model, _, cex, _, seconds = parking
    assert cex is not None and cex.property == "parks" and cex.kind is PropertyKind.EVENTUALLY
    assert cex.until == 16 and cex.time == 16 and cex.robustness < -1e-6 * 14
    assert "abs(x - 14)" in cex.explanation and "> 0.05" in cex.explanation
    # independent truth: re-simulate finely and test the condition on the samples directly
    run = model.simulate(set=cex.initial, params=cex.params, until=16, dt=0.002)
    assert run.ok and not parks_ever_holds(run)
    assert [(e.time, e.automaton, e.source, e.target) for e in run.events] == list(cex.events)
    assert seconds < 10


def test_falsification_needs_a_corner_when_the_nominal_run_parks(tmp_path):
    # x within 0.1: the nominal run parks; the corner phi0 = +0.5 deg ends 0.146 off in x
    model = hybridlang.load(parking_variant(tmp_path, "0.1"))
    nominal = model.simulate(until=16, dt=16 / 2000)
    assert abs(nominal.values["x"] - 14) < 0.1
    result = falsify_search(model, "parks", budget_runs=20, seed=0, deadline_s=60)
    cex = result.counterexample
    assert cex is not None and result.runs > 1
    assert cex.initial["phi"] == pytest.approx(0.5 * math.pi / 180)
    assert abs(model.simulate(set=cex.initial, until=16).values["x"] - 14) > 0.1


def test_same_seed_same_counterexample(parking):
    model, _, cex, _, _ = parking
    assert falsify(model, "parks", budget_runs=20, seed=0, deadline_s=60) == cex


def test_file_round_trip(parking):
    _, spec, cex, path, _ = parking
    data = json.loads(path.read_text())
    assert set(data) == {"spec", "property", "kind", "initial", "params", "until", "time", "events", "robustness", "explanation"}
    assert data["events"][0] == {"time": cex.events[0][0], "automaton": "Controller", "from": "Steering", "to": "Moving"}
    back = read_counterexample(path)
    assert back.spec == str(spec) and back.counterexample == cex


def test_replay_reproduces(parking):
    _, spec, _, path, _ = parking
    code, out, err = run_cli(spec, "--replay", path)
    assert code == 0, err
    assert "== nominal run" in out and "Stationary -> Stationary" in out
    assert "replay: reproduced the 11 recorded jumps" in out
    assert "property parks is violated at t = 16 as recorded" in out


def test_replay_with_plot_and_out(parking, tmp_path):
    _, spec, cex, path, _ = parking
    code, out, err = run_cli(spec, "--replay", path, "--out", tmp_path / "run.json", "--dt", "0.1", "-q")
    assert code == 0, err
    assert "reproduced" in out
    run = json.loads((tmp_path / "run.json").read_text())["runs"][0]
    assert run["initial"] == cex.initial and run["final"]["time"] == 16


def test_tampered_counterexample_is_not_reproduced(parking, tmp_path):
    model, spec, cex, _, _ = parking
    # phi0 = -0.008 (inside the initial set) ends 0.03 off in x: the tightened parks holds
    tampered = replace(cex, initial={**cex.initial, "phi": -0.008})
    assert parks_ever_holds(model.simulate(set=tampered.initial, until=16, dt=0.002))
    bad = tmp_path / "tampered.json"
    write_counterexample(bad, tampered, spec)
    code, out, _ = run_cli(spec, "--replay", bad)
    assert code == 1
    assert "replay does NOT reproduce" in out and "property parks is not violated" in out


def test_recorded_time_is_checked(tmp_path):
    spec = tmp_path / "t.ha"
    spec.write_text("""system T
horizon 12
var x = 20 in [19.9, 20.1]
automaton Heater {
  initial mode Off { flow { x' = -0.1 * x }; jump On when x <= 18 }
  mode On { flow { x' = 0.1 * (30 - x) }; jump Off when x >= 22 }
}
property low: always x >= 18.01
""")
    model = hybridlang.load(spec)
    cex = falsify(model, "low", budget_runs=3, seed=0, deadline_s=10)
    assert cex is not None and abs(cex.time - math.log(20 / 18.01) / 0.1) < 12 / 2000 + 1e-9
    good, late = tmp_path / "good.json", tmp_path / "late.json"
    write_counterexample(good, cex, spec)
    write_counterexample(late, replace(cex, time=cex.time + 0.5), spec)
    code, out, _ = run_cli(spec, "--replay", good)
    assert code == 0 and f"property low is violated at t = {cex.time:.6g} as recorded" in out
    code, out, _ = run_cli(spec, "--replay", late)
    assert code == 1 and "recorded t = " in out and "jump" not in out.split("NOT reproduce")[1]


def _broken(tmp_path, parking, edit) -> tuple[int, str]:
    _, spec, _, path, _ = parking
    data = json.loads(path.read_text())
    text = edit(data)
    bad = tmp_path / "bad.json"
    bad.write_text(text if isinstance(text, str) else json.dumps(text))
    code, out, err = run_cli(spec, "--replay", bad)
    assert out == ""
    assert err.count("\n") == 1  # one line
    return code, err


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        (lambda d: "{not json", "is not JSON (line 1, column 2"),
        (lambda d: [1, 2], "expected a JSON object, got a list"),
        (lambda d: {k: v for k, v in d.items() if k != "until"}, "missing key 'until'"),
        (lambda d: {**d, "until": "16"}, "'until' must be a number, got a string"),
        (lambda d: {**d, "initial": {**d["initial"], "x": True}}, "'initial.x' must be a number, got a boolean"),
        (lambda d: {**d, "events": [{"time": 1}]}, "events[0] is missing 'automaton', 'from', 'to'"),
        (lambda d: {**d, "kind": "sometimes"}, "'kind' must be one of always, eventually, reachable"),
        (
            lambda d: {**d, "evidence": {"method": "hunch", "time": [0, 1], "state": {}, "modes": "", "summary": ""}},
            "'evidence.method' must be one of exact, enclosure, got 'hunch'",
        ),
        (
            lambda d: {**d, "property": "flies"},
            "the spec has no property 'flies' (properties: parked_cars, heading_bounds, parks)",
        ),
        (lambda d: {**d, "kind": "always"}, "but the spec's 'parks' is eventually"),
        (lambda d: {**d, "initial": {**d["initial"], "zz": 1.0}}, "unknown variable 'zz'"),
    ],
)
def test_bad_replay_file_is_a_usage_error(tmp_path, parking, edit, fragment):
    code, err = _broken(tmp_path, parking, edit)
    assert code == 2
    assert fragment in err


def test_replay_missing_file_and_clashing_options(tmp_path, parking):
    _, spec, _, path, _ = parking
    code, _, err = run_cli(spec, "--replay", tmp_path / "none.json")
    assert code == 2 and "cannot read counterexample" in err
    code, _, err = run_cli(spec, "--replay", path, "--set", "x=0.01", "--until", "3")
    assert code == 2 and "cannot be combined with --set, --until" in err


def test_read_errors_are_value_errors(tmp_path):
    path = tmp_path / "c.json"
    path.write_text('{"spec": 1}')
    with pytest.raises(ValueError, match="missing keys"):
        read_counterexample(path)
    assert issubclass(CounterexampleFileError, ValueError)


def test_write_is_atomic_and_refuses_non_finite(tmp_path):
    cex = Counterexample("p", PropertyKind.ALWAYS, {"x": 1.0}, {}, 1.0, 0.5, (), -1.0, "x")
    with pytest.raises(OutputError):
        write_counterexample(tmp_path / "missing" / "c.json", cex, "s.ha")
    target = tmp_path / "c.json"
    write_counterexample(target, cex, "s.ha")
    before = target.read_text()
    with pytest.raises(ValueError, match="non-finite"):
        write_counterexample(target, replace(cex, robustness=float("nan")), "s.ha")
    assert target.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["c.json"]
