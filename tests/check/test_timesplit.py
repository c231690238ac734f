"""Splitting where precision is lost, in the middle of the analysis (check/reach/split.py
``split_back``), and the flowpipe of a check stopped before its end (boxes.Partial).

The system is Van der Pol with mu = 1 from the ARCH box over t in [0, 2], analysed at order 6
with ``max_remainder`` lowered to 2e-4, so that one box loses its precision near t = 0.44 and
a split is needed (cheaply: about a second; 1e-3 sufficed before the deviation was queued,
numeric/remainders.py, which keeps the whole box within it). The truths are scipy's (solve_ivp, rtol 1e-11)
from a grid of initial values: the largest x over [0, 2] is 2.123895 (from the corner
x0 = 1.55, y0 = 2.45, near t = 0.53)."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from paths import ROOT
from scipy.integrate import solve_ivp

import hybridlang
from hybridlang import cli
from hybridlang.check.flowpipe import PartialPipe
from hybridlang.check.reach.analysis import Reach
from hybridlang.check.reach.boxes import Partial, reach_properties
from hybridlang.check.reach.dimensions import constant_enclosures, uncertain_dimensions
from hybridlang.check.reach.options import ReachOptions
from hybridlang.check.reach.properties import PropertyGoal, PropertyState
from hybridlang.check.state import Progress

VDP = """system V
horizon {H}
const mu = 1
var x in [1.25, 1.55]
var y in [2.35, 2.45]
automaton O {{ initial mode Run {{ flow {{ x' = y; y' = mu * (1 - x^2) * y - x }} }} }}
property safe: always x < {B} within {H}
"""
TRUE_MAX_X = 2.123895  # the sampled maximum of x over t in [0, 2] (a lower bound of the truth)
TIGHT = dict(order=6, max_remainder=2e-4, split_back=0.1)  # precision lost near t = 0.44


def _field(t, z):
    return [z[1], (1 - z[0] ** 2) * z[1] - z[0]]


def _runs(until: float, times: np.ndarray) -> list[np.ndarray]:
    """scipy's runs from a grid of the initial box (corners included), sampled at ``times``."""
    out = []
    for x0 in np.linspace(1.25, 1.55, 7):
        for y0 in np.linspace(2.35, 2.45, 5):
            sol = solve_ivp(_field, (0, until), [x0, y0], rtol=1e-11, atol=1e-12, dense_output=True)
            out.append(sol.sol(times).T)
    return out


def test_the_sampled_maximum_is_the_truth_the_bounds_are_set_against():
    times = np.linspace(0, 2, 2001)
    top = max(float(r[:, 0].max()) for r in _runs(2.0, times))
    assert TRUE_MAX_X - 1e-6 <= top < TRUE_MAX_X + 1e-5


def _reach(bound: float, horizon: float = 2.0, **options) -> tuple[Reach, object]:
    system = hybridlang.loads(VDP.format(H=horizon, B=bound)).system
    consts = constant_enclosures(system)
    dims, fixed = uncertain_dimensions(system, consts)
    prop = system.properties[0]
    goal = PropertyGoal(prop.name, prop.kind, system.inline(prop.condition.expr), horizon)
    reach = Reach(system, [PropertyState.of(goal)], dims, fixed, consts, horizon, ReachOptions(**options))
    return reach, reach.run()


def _inside(regions, times: np.ndarray, runs: list[np.ndarray], upto: float) -> int:
    """Every sampled state at a time t <= upto lies in some region whose time range holds t;
    the number of samples checked."""
    lo = np.array([r.t[0] for r in regions])
    hi = np.array([r.t[1] for r in regions])
    boxes = np.array([r.box for r in regions])  # (regions, variables, 2)
    checked = 0
    for run in runs:
        for k, t in enumerate(times.tolist()):
            if t > upto:
                break
            near = (lo <= t) & (t <= hi)
            slack = 1e-9 * (1 + np.abs(run[k]))
            holds = near & np.all((boxes[:, :, 0] - slack <= run[k]) & (run[k] <= boxes[:, :, 1] + slack), axis=1)
            assert holds.any(), (t, run[k].tolist())
            checked += 1
    return checked


@pytest.mark.parametrize("split_back", [0.1, 0.3], ids=["one split", "back to a mark of the parent"])
def test_the_pieces_of_a_split_hold_every_sampled_run(split_back):
    # at 0.3: a piece that loses it again goes back to its parent's mark, restricted to the
    # piece before it is halved (3 pieces at either value since the queued deviation)
    reach, outcome = _reach(2.128, record_regions=True, **{**TIGHT, "split_back": split_back})
    assert reach.tally.pieces >= (1 if split_back < 0.3 else 2) and outcome.aborted is None
    times = np.linspace(0, 2, 401)
    assert _inside(outcome.regions, times, _runs(2.0, times), 2.0) == 35 * 401


def test_a_bound_that_needs_a_split_is_proved_with_it_and_not_without():
    reach, outcome = _reach(2.128, max_pieces=0, **TIGHT)
    assert not outcome.decided["safe"] and "precision lost" in outcome.reasons["safe"]
    reach, outcome = _reach(2.128, **TIGHT)
    assert outcome.decided["safe"] and reach.tally.pieces >= 1


@pytest.mark.parametrize("split_back", [1e-2, 0.1, 1.0])
def test_a_bound_just_past_the_truth_is_never_proved(split_back):
    reach, outcome = _reach(TRUE_MAX_X - 4e-4, **{**TIGHT, "split_back": split_back})
    assert not outcome.decided["safe"]


def test_the_split_budget_used_up_is_an_unknown_with_its_reason():
    # at split_back 0.3 the proof takes two splits (test_the_pieces_...): with one, unknown
    summary = reach_properties(
        hybridlang.loads(VDP.format(H=2.0, B=2.128)).system,
        [_goal(2.128)],
        2.0,
        options=ReachOptions(**{**TIGHT, "split_back": 0.3}, max_pieces=1),
        max_boxes=1,
        executor=None,
        deadline=None,
    )
    assert not summary.decided["safe"]
    assert "after 1 split of the box in the middle of its analysis: max_pieces" in summary.reasons["safe"]


def test_a_piece_that_gets_no_further_than_its_whole_stops_the_box_with_its_reason():
    # split back at the loss itself (split_back 1: the last mark): the pieces keep the remainder
    # that was lost, and lose it at once; the box stops (and may be split from the start)
    summary = reach_properties(
        hybridlang.loads(VDP.format(H=2.0, B=2.128)).system,
        [_goal(2.128)],
        2.0,
        options=ReachOptions(order=6, max_remainder=1e-4, split_back=1.0),
        max_boxes=1,
        executor=None,
        deadline=None,
    )
    assert not summary.decided["safe"]
    assert "a piece split in the middle of the analysis got no further than t = " in summary.reasons["safe"]


def _goal(bound: float) -> PropertyGoal:
    system = hybridlang.loads(VDP.format(H=2.0, B=bound)).system
    prop = system.properties[0]
    return PropertyGoal(prop.name, prop.kind, system.inline(prop.condition.expr), 2.0)


class _Stop(Exception):
    pass


def test_a_pass_stopped_during_its_pieces_covers_what_it_says():
    # stopped at t >= 1.8 once a split has been made: the pieces on the stack start back at
    # their mark, and the covered time must not pass it
    system = hybridlang.loads(VDP.format(H=2.0, B=2.128)).system
    partial = Partial()

    def progress(**detail):
        if detail.get("time", 0.0) >= 1.8 and partial.current and partial.current[0][0].tally.pieces:
            raise _Stop

    with pytest.raises(_Stop):
        reach_properties(
            system,
            [_goal(2.128)],
            2.0,
            options=ReachOptions(record_regions=True, **{**TIGHT, "split_back": 0.5}),  # (the split at t = 0.15)
            max_boxes=1,
            executor=None,
            deadline=None,
            progress=progress,
            partial=partial,
        )
    reach = partial.current[0][0]
    pipe = PartialPipe(system, 2.0, running=partial).flowpipe()
    assert pipe is not None and not pipe.complete
    assert pipe.covered == min(b.time.range()[0] for b in reach.stack) < 1.8  # a piece waits at its mark
    times = np.linspace(0, 2, 401)
    assert _inside(partial.all_regions(), times, _runs(2.0, times), pipe.covered) > 1000


def test_a_check_stopped_by_the_total_time_limit_writes_its_flowpipe(tmp_path, monkeypatch):
    jsonschema = pytest.importorskip("jsonschema")
    referencing = pytest.importorskip("referencing")
    spec = tmp_path / "vdp.ha"
    spec.write_text(VDP.format(H=7, B=2.75))

    # the total time limit, raised where the flowpipe has got to t >= 1 (not by the clock)
    def report(self, **detail):
        Progress.report.__wrapped__(self, **detail)
        if detail.get("time", 0.0) >= 1.0:
            raise cli._TotalTimeout()

    report.__wrapped__ = Progress.report  # type: ignore[attr-defined]
    monkeypatch.setattr(Progress, "report", report)
    out = io.StringIO()
    path = tmp_path / "f.json"
    cli.run(
        ["check", str(spec), "--method", "reach", "--flowpipe", str(path), "--max-boxes", "1", "--total-timeout", "10000"],
        out,
        io.StringIO(),
    )
    assert "total time limit" in out.getvalue()
    data = json.loads(path.read_text())
    assert not data["complete"] and 1.0 <= data["covered"] <= 1.0 + 0.25  # the step under way, at most max_step
    assert data["horizon"] == 7.0
    assert f"it covers only t <= {data['covered']:g} of 7" in out.getvalue()
    schemas = ROOT / "docs" / "schemas"
    resources = [
        (json.loads(p.read_text())["$id"], referencing.Resource.from_contents(json.loads(p.read_text())))
        for p in schemas.glob("*.json")
    ]
    schema = json.loads((schemas / "flowpipe.schema.json").read_text())
    jsonschema.Draft202012Validator(schema, registry=referencing.Registry().with_resources(resources)).validate(data)
    # every sampled run lies in every segment of its time, up to the covered time
    times = np.linspace(0, data["covered"], 201)
    segments = data["segments"]
    for run in _runs(data["covered"], times):
        for k, t in enumerate(times.tolist()):
            for seg in segments:
                if seg["t"][0] <= t <= seg["t"][1]:
                    for j, name in enumerate(("x", "y")):
                        a, b = seg["box"][name]
                        assert a - 1e-9 <= run[k, j] <= b + 1e-9, (t, name)


def test_a_check_stopped_before_reach_writes_no_flowpipe(tmp_path, monkeypatch):
    spec = tmp_path / "vdp.ha"
    spec.write_text(VDP.format(H=7, B=2.75))

    def stop(*args, **kwargs):
        raise cli._TotalTimeout()

    monkeypatch.setattr("hybridlang.check.methods.reach_or_unsupported", stop)
    err = io.StringIO()
    path = tmp_path / "f.json"
    cli.run(["check", str(spec), "--method", "reach", "--flowpipe", str(path), "--total-timeout", "10000"], io.StringIO(), err)
    assert not path.exists() and "no flowpipe written" in err.getvalue()


# ---------------------------------------------------------------- the order raised before a split

QUADRATIC = """system Q
horizon 1
var x in [0.2, 0.6]
automaton A {{ initial mode M {{ flow {{ x' = x^2 }} }} }}
property safe: always x < {B} within 1
"""  # x(t) = x0 / (1 - x0 t): the largest x over t in [0, 1] is 1.5 (x0 = 0.6, t = 1)


def _quadratic(bound: float, *, raise_order: bool):
    system = hybridlang.loads(QUADRATIC.format(B=bound)).system
    prop = system.properties[0]
    goal = PropertyGoal(prop.name, prop.kind, system.inline(prop.condition.expr), 1.0)
    return reach_properties(
        system, [goal], 1.0, options=ReachOptions(), max_boxes=1, executor=None, deadline=None, raise_order=raise_order
    )


def test_a_whole_box_whose_bound_is_not_shown_is_tried_at_the_next_order_before_a_split(monkeypatch):
    # the default order lowered to 2, where x < 1.51 is not shown on the whole box and order 3
    # shows it (order 2 shows 1.52 since the first step is taken shorter: stepping.first_step)
    monkeypatch.setattr("hybridlang.check.reach.options.auto_orders", lambda uncertain: (2, 2))
    summary = _quadratic(1.51, raise_order=False)
    assert not summary.decided["safe"] and "cannot show it holds" in summary.reasons["safe"]
    summary = _quadratic(1.51, raise_order=True)
    assert summary.decided["safe"] and summary.raised == (3, 3) and summary.boxes == 2
    summary = _quadratic(1.4999, raise_order=True)  # past the truth: never proved
    assert not summary.decided["safe"] and summary.raised is None


def test_a_completed_pass_keeps_only_the_regions_of_its_final_boxes(monkeypatch):
    # the whole box at orders (2, 2) is analysed, then again at (3, 3): only the second's regions
    # are the pass's (the first's are sound but looser, and would widen an exported flowpipe)
    monkeypatch.setattr("hybridlang.check.reach.options.auto_orders", lambda uncertain: (2, 2))
    system = hybridlang.loads(QUADRATIC.format(B=1.51)).system
    prop = system.properties[0]
    goal = PropertyGoal(prop.name, prop.kind, system.inline(prop.condition.expr), 1.0)

    def regions(options, raise_order):
        return reach_properties(
            system, [goal], 1.0, options=options, max_boxes=1, executor=None, deadline=None, raise_order=raise_order
        )

    raised = regions(ReachOptions(record_regions=True), True)
    assert raised.raised == (3, 3)
    direct = regions(ReachOptions(record_regions=True, space_order=3, time_order=3), False)
    assert len(raised.regions) == len(direct.regions)
    assert max(r.box[0][1] for r in raised.regions) == max(r.box[0][1] for r in direct.regions)


def test_a_box_decided_at_the_pass_orders_is_not_reported_raised():
    # x < 1.6 is shown at the default orders on the whole box: no raise to report
    summary = _quadratic(1.6, raise_order=True)
    assert summary.decided["safe"] and summary.raised is None
