"""The flowpipe a check exports (check --flowpipe, check/flowpipe.py) against simulated runs:
every sample of every run, at a time t up to the covered time, must lie in the box of every
segment whose interval contains t, in one of its modes. The runs are the simulator's (an
independent computation: floating point, not Taylor models), from corners and random points of
the initial set; samples within a microsecond of a jump are left out (the simulator places a
jump to about 1e-9 s, the enclosure's jump window holds the exact instant)."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from paths import ROOT

import hybridlang
from hybridlang import cli
from hybridlang.check.verdict import Verdict

BALL = """system Ball
horizon 2.5
var h = 1 in [0.9, 1.1]
var v = 0
automaton B {
  initial mode Fall {
    flow { h' = v; v' = -9.81 }
    jump Fall when h <= 0 and v < 0 do { v := -0.8 * v }
  }
}
property above: always h >= -0.05
"""

TANK = """system Tank
horizon 6
var x = 1 in [0.5, 1.5]
param k = 1 in [0.8, 1.2]
automaton P {
  initial mode Fill { flow { x' = k }; jump Drain when x >= 3 }
  mode Drain { flow { x' = -2 * x }; jump Fill when x <= 1 }
}
property band: always x <= 3.2
"""


def _runs(model, n: int, seed: int):
    dims = [(v.name, v.initial_set) for v in model.system.variables if v.initial_set is not None]
    pars = [(p.name, p.range) for p in model.system.parameters.values() if p.range is not None]
    rng = np.random.default_rng(seed)
    points = []
    for i in range(n):
        pick = (lambda lo, hi, odd=i % 2: lo if odd else hi) if i < 4 else (lambda lo, hi: float(rng.uniform(lo, hi)))
        start = {name: pick(s.low.value, s.high.value) for name, s in dims}
        params = {name: pick(r.low.value, r.high.value) for name, r in pars}
        points.append(model.simulate(set=start, params=params, dt=0.01))
    return points


def _check_against_runs(model, pipe, runs):
    names = [v.name for v in model.system.variables]
    lo = np.array([s.t[0] for s in pipe.segments])
    hi = np.array([s.t[1] for s in pipe.segments])
    checked = 0
    for run in runs:
        events = np.array([e.time for e in run.events])
        s = run.samples
        for k, t in enumerate(s.time.tolist()):
            if t > pipe.covered or (len(events) and np.min(np.abs(events - t)) < 1e-6):
                continue
            modes = dict(zip(s.automata, s.modes[k]))
            for i in np.flatnonzero((lo <= t) & (t <= hi)).tolist():
                seg = pipe.segments[i]
                for j, name in enumerate(names):
                    a, b = seg.box[name]
                    value = float(s.values[k, j])
                    slack = 1e-6 * (1 + abs(value))
                    assert a - slack <= value <= b + slack, (name, t, value, seg.t, (a, b))
                for automaton, mode in modes.items():
                    assert mode in seg.modes[automaton], (automaton, mode, t, seg)
                checked += 1
    return checked


@pytest.mark.parametrize("text", [BALL, TANK], ids=["ball", "tank"])
def test_every_sampled_run_lies_in_every_segment_of_its_time(text):
    model = hybridlang.loads(text)
    results = model.check(method="reach", flowpipe=True)
    pipe = results.flowpipe
    assert pipe is not None and pipe.segments
    assert pipe.covered > 0.5 * pipe.horizon
    checked = _check_against_runs(model, pipe, _runs(model, 24, seed=1))
    assert checked > 1000


def test_the_paper_robot_flowpipe_holds_its_runs():
    model = hybridlang.load(ROOT / "specs" / "parking_ideal.ha")
    results = model.check(flowpipe=True)
    assert all(r.verdict is Verdict.PROVED for r in results)
    pipe = results.flowpipe
    assert pipe.complete and len(pipe.segments) > 100
    assert _check_against_runs(model, pipe, _runs(model, 8, seed=2)) > 1000


def test_a_check_decided_without_reach_still_exports_a_flowpipe(tmp_path):
    # induction decides `level`; the flowpipe gets a reach pass of its own
    text = "system S\nhorizon 2\nvar x = 0 in [0, 1]\nautomaton A { initial mode M { flow { x' = 0 } } }\nproperty level: always x <= 1\n"
    spec = tmp_path / "s.ha"
    spec.write_text(text)
    out = io.StringIO()
    assert cli.run(["check", str(spec), "--flowpipe", str(tmp_path / "f.json")], out, io.StringIO()) == 0
    data = json.loads((tmp_path / "f.json").read_text())
    assert data["complete"] and data["covered"] == 2.0 and data["segments"]
    for seg in data["segments"]:
        assert seg["box"]["x"][0] <= 0.0 and seg["box"]["x"][1] >= 1.0  # every x0 in [0, 1] stays
        assert seg["modes"] == {"A": ["M"]}
    assert "wrote " + str(tmp_path / "f.json") in out.getvalue()


def test_the_flowpipe_file_validates_against_its_schema(tmp_path):
    jsonschema = pytest.importorskip("jsonschema")
    referencing = pytest.importorskip("referencing")
    spec = tmp_path / "ball.ha"
    spec.write_text(BALL)
    assert (
        cli.run(["check", str(spec), "--method", "reach", "--flowpipe", str(tmp_path / "f.json")], io.StringIO(), io.StringIO())
        == 0
    )
    schemas = ROOT / "docs" / "schemas"
    resources = [
        (json.loads(p.read_text())["$id"], referencing.Resource.from_contents(json.loads(p.read_text())))
        for p in schemas.glob("*.json")
    ]
    schema = json.loads((schemas / "flowpipe.schema.json").read_text())
    jsonschema.Draft202012Validator(schema, registry=referencing.Registry().with_resources(resources)).validate(
        json.loads((tmp_path / "f.json").read_text())
    )


def test_check_plot_draws_the_reach_sets_with_runs(tmp_path):
    from matplotlib.collections import PolyCollection

    from hybridlang.output.reachplot import flowpipe_figure

    model = hybridlang.loads(TANK)
    pipe = model.check(method="reach", flowpipe=True).flowpipe
    runs = _runs(model, 3, seed=0)
    fig = flowpipe_figure(pipe.segments, runs, variables=model.variables, title="tank")
    (ax,) = fig.axes  # one variable against time
    [boxes] = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert len(boxes.get_paths()) == len(pipe.segments)
    assert len(ax.lines) == len(runs)
    spec = tmp_path / "tank.ha"
    spec.write_text(TANK)
    out = io.StringIO()
    assert cli.run(["check", str(spec), "--method", "reach", "--plot", str(tmp_path / "r.png")], out, io.StringIO()) == 0
    assert (tmp_path / "r.png").read_bytes().startswith(b"\x89PNG") and f"wrote {tmp_path / 'r.png'}" in out.getvalue()
