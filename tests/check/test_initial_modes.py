"""Initial conditions tied to initial modes (``initial A.P and x <= 1 or A.Q and x >= 2``).

Truth by hand: x starts in [0, 1] in P (x' = 1) or in [2, 3] in Q (x' = -1), horizon 2. So in P
x - time = x0 <= 1, in Q x + time = x0 >= 2, x stays in [0, 3] (3 from P at x0 = 1, t = 2, or Q at
x0 = 3, t = 0; 0 from P at x0 = 0, t = 0, or Q at x0 = 2, t = 2). Were the sets not tied to the
modes (x in [0, 1] or [2, 3] in either mode), Q from x0 = 0 would reach -2 and P from 3 reach 5.
"""

from __future__ import annotations

import re

import pytest

import hybridlang
from hybridlang.check.evidence.exactrun import validate_exact
from hybridlang.check.evidence.validate import validate_enclosure
from hybridlang.check.verdict import Verdict
from hybridlang.errors import OptionError, SpecError

TWO = """system Two
horizon 2
var x = 0 in [0, 3]
automaton A {
  initial mode P { flow { x' = 1 } }
  initial mode Q { flow { x' = -1 } }
}
initial A.P and x <= 1 or A.Q and x >= 2
# TRUE: in Q, x + time = x0 >= 2
property q_clock: always A.Q implies x + time >= 2
# FALSE: x0 = 2 in Q
property q_clock_tight: always A.Q implies x + time >= 2.001
# TRUE: in P, x - time = x0 <= 1
property p_clock: always A.P implies x - time <= 1
# FALSE: x0 = 1 in P
property p_clock_tight: always A.P implies x - time <= 0.999
# TRUE: the largest x is 3
property top: always x <= 3
# FALSE: P from 1 reaches 3 at t = 2 (Q starts at 3)
property top_tight: always x <= 2.999
# TRUE: the smallest x is 0
property bottom: always x >= 0
# FALSE: Q from 2 reaches 0 at t = 2, P starts at 0
property bottom_tight: always x >= 0.001
"""
UNTIED = TWO.replace("initial A.P and x <= 1 or A.Q and x >= 2", "initial x <= 1 or x >= 2")
TRUE = {"q_clock", "p_clock", "top", "bottom"}


@pytest.mark.parametrize("method", ["bmc", "falsify", "auto"])
def test_bmc_and_falsify_decide_each_alternative(method):
    for r in hybridlang.loads(TWO).check(method=method):
        allowed = {Verdict.PROVED} if r.name in TRUE else {Verdict.VIOLATED}
        if method == "falsify":
            allowed = {Verdict.UNKNOWN} if r.name in TRUE else {Verdict.VIOLATED}
        assert r.verdict in allowed, (method, r.name, r.verdict, r.reason)
        if r.verdict is Verdict.VIOLATED:
            assert r.counterexample is not None and r.counterexample.evidence is not None


def test_induction_proves_the_clocks_from_each_modes_own_set():
    results = {r.name: r for r in hybridlang.loads(TWO).check(method="induction")}
    assert results["q_clock"].verdict is Verdict.PROVED and results["p_clock"].verdict is Verdict.PROVED
    assert results["q_clock_tight"].verdict is Verdict.UNKNOWN and "initial states" in results["q_clock_tight"].reason
    # untied, Q may start at x = 0: the initial states break it
    untied = {r.name: r for r in hybridlang.loads(UNTIED).check(method="induction", properties=["q_clock"])}
    assert untied["q_clock"].verdict is Verdict.UNKNOWN


def test_reach_follows_each_combination_on_its_part_of_the_boxes():
    spec = TWO + "property low: always x >= -0.1\nproperty high: always x <= 3.1\n"
    results = {r.name: r for r in hybridlang.loads(spec).check(method="reach", properties=["low", "high"])}
    assert results["low"].verdict is Verdict.PROVED and results["high"].verdict is Verdict.PROVED
    # untied, Q from x0 = 0 reaches -2: the same claim is false
    untied = {r.name: r for r in hybridlang.loads(UNTIED + "property low: always x >= -0.1\n").check(properties=["low"])}
    assert untied["low"].verdict is Verdict.VIOLATED


def test_the_counterexample_records_its_start_modes_and_replays_them():
    [r] = hybridlang.loads(TWO).check(method="falsify", properties=["bottom_tight"])
    cex = r.counterexample
    assert cex is not None and r.verdict is Verdict.VIOLATED
    if cex.start_modes:  # the violation is Q's (from 2, near t = 2) or P's (x0 = 0 at t = 0)
        assert cex.start_modes in {("P",), ("Q",)}
    model = hybridlang.loads(TWO)
    run = model.simulate(set=cex.initial, start_modes=cex.start_modes or ("P",), until=2)
    assert min(run.samples["x"]) < 0.001


def test_evidence_refuses_a_start_outside_its_modes_set():
    from dataclasses import replace

    model = hybridlang.loads(TWO)
    prop = next(p for p in model.system.properties if p.name == "bottom_tight")
    [r] = hybridlang.loads(UNTIED).check(method="falsify", properties=["bottom_tight"])
    cex = r.counterexample
    assert cex is not None
    # a start at x = 0.5 in Q: below Q's set [2, 3], a run of the untied system only
    moved = replace(cex, initial={"x": 0.5}, start_modes=("Q",), events=(), time=0.0)
    exact = validate_exact(model.system, prop, moved)
    assert exact.evidence is None and "initial condition" in exact.reason and "A.Q" in exact.reason
    # x = 1.5 is in neither set (x = 0.5 is in P's: the enclosure then follows P from it)
    enclosed = validate_enclosure(model.system, prop, replace(moved, initial={"x": 1.5}, start_modes=()))
    assert enclosed.evidence is None and "initial condition" in enclosed.reason


def test_simulate_starts_in_the_first_combination_whose_set_holds_the_start():
    model = hybridlang.loads(TWO)
    assert model.simulate(dt=0).modes == {"A": "P"}
    run = model.simulate(set={"x": 2.5}, dt=0)
    assert run.samples.modes[0] == ("Q",) and run.values["x"] == pytest.approx(0.5, abs=1e-9)
    # a chosen combination is honoured (as --set, not checked against the conditions)
    assert model.simulate(set={"x": 2.5}, start_modes=("P",), dt=0).values["x"] == pytest.approx(4.5, abs=1e-9)
    with pytest.raises(OptionError, match="not a combination of initial modes"):
        model.simulate(start_modes=("R",))


def test_the_ensemble_samples_every_alternative():
    overlapping = TWO.replace("initial A.P and x <= 1 or A.Q and x >= 2", "initial A.P and x <= 1 or A.Q and x <= 1")
    for spec in (TWO, overlapping):
        runs = hybridlang.loads(spec).sample(400, seed=5)
        starts = runs.initial[:, 0]
        finals = runs.final[:, 0]
        in_p = [m == ("P",) for m in runs.modes]
        assert 100 < sum(in_p) < 300  # each alternative drawn about half the time
        for i, (x0, x, p) in enumerate(zip(starts, finals, in_p)):
            assert runs.mode_sequence(i, "A") == (("P",) if p else ("Q",))  # each run's own start
            assert x == pytest.approx(x0 + 2 if p else x0 - 2, abs=1e-9)
            assert x0 <= 1 if p else (x0 >= 2 if spec is TWO else x0 <= 1)


@pytest.mark.parametrize(
    ("condition", "message", "column"),
    [
        ("initial A.R and x <= 1", "A.R is not an initial mode", 9),
        ("initial B.P", "unknown automaton 'B'", 9),
        ("initial A.S", "automaton 'A' has no mode 'S'", 11),
        ("initial A.P and time <= 1", "an initial condition cannot depend on 'time'", 17),
        ("initial A.P and w <= 1", "cannot read the input 'w'", 17),
    ],
)
def test_misuse_is_a_located_error(condition, message, column):
    spec = TWO.replace("initial A.P and x <= 1 or A.Q and x >= 2", condition).replace(
        "initial mode Q { flow { x' = -1 } }", "initial mode Q { flow { x' = -1 } }\n  mode R { }"
    )
    spec = spec.replace("var x = 0", "input w in [0, 1]\nvar x = 0")
    with pytest.raises(SpecError) as err:
        hybridlang.loads(spec)
    assert message in str(err.value)
    line = spec.splitlines().index(condition) + 1
    assert any(d.span.line == line and d.span.column == column for d in err.value.diagnostics), str(err.value)


def test_the_nominal_start_must_lie_in_some_combination():
    with pytest.raises(SpecError) as err:
        hybridlang.loads(TWO.replace("var x = 0 in", "var x = 1.5 in"))
    assert "satisfies the initial conditions in no combination of initial modes (tried A.P; A.Q)" in str(err.value)
    assert hybridlang.loads(TWO.replace("var x = 0 in", "var x = 2.5 in")).simulate().modes == {"A": "Q"}


def test_the_command_line_writes_the_start_modes_and_replays_them(tmp_path):
    import io
    import json

    from hybridlang.cli import run

    spec = tmp_path / "two.ha"
    spec.write_text(TWO)
    out, err = io.StringIO(), io.StringIO()
    argv = ["check", str(spec), "--method", "falsify", "--property", "q_clock_tight", "--cex-dir", str(tmp_path / "cex")]
    assert run(argv, out, err) == 1, err.getvalue()
    written = json.loads((tmp_path / "cex" / "q_clock_tight.json").read_text())
    assert written["start_modes"] == ["Q"]  # only Q's set breaks it
    out = io.StringIO()
    assert run(["simulate", str(spec), "--replay", str(tmp_path / "cex" / "q_clock_tight.json")], out, err) == 0
    assert "as recorded" in out.getvalue() and "A = Q" in out.getvalue()
    out = io.StringIO()
    assert run(["simulate", str(spec), "--sample", "100", "--seed", "2"], out, err) == 0
    counts = dict(re.findall(r"^\s+(\d+)\s+([PQ])$", out.getvalue(), re.M))
    assert set(counts.values()) == {"P", "Q"}


def test_the_exact_evidence_starts_in_the_recorded_modes_of_a_system_with_a_signal_automaton():
    """Under switching inputs the evidence checks a system with one more automaton (its signals,
    ir/inputs.with_piecewise): the recorded start modes name the spec's automata only."""
    from dataclasses import replace

    from hybridlang.check.evidence.exactmodel import Refused, start_vector
    from hybridlang.ir.inputs import with_piecewise
    from hybridlang.ir.modes import ModeGraph

    spec = TWO.replace("var x = 0", "input w in [0, 1]\nvar x = 0").replace("x' = -1 }", "x' = -1 - w }")
    model = hybridlang.loads(spec)
    [r] = model.check(method="falsify", properties=["q_clock_tight"])
    cex = r.counterexample
    assert cex is not None and cex.start_modes == ("Q",)
    derived = with_piecewise(model.system, {"w": ((0.0, 0.0), (1.0, 1.0))})
    graph = ModeGraph(derived)
    assert graph.vector(start_vector(derived, graph, cex)).names == {"A": "Q", derived.automata[1].name: "piece0"}
    with pytest.raises(Refused, match="no modes of the system"):
        start_vector(derived, graph, replace(cex, start_modes=("Q", "piece0", "extra")))


def test_the_ensemble_samples_an_alternative_that_is_a_point_in_one_variable():
    """SpaceEx's alternatives often fix a variable (x == 0): drawn from the boxes alone, such a
    set is never hit; each combination is drawn from the boxes cut by its own bounds."""
    thin = TWO.replace("initial A.P and x <= 1 or A.Q and x >= 2", "initial A.P and x == 0 or A.Q and x >= 2")
    runs = hybridlang.loads(thin).sample(200, seed=3)
    in_p = [m == ("P",) for m in runs.modes]
    assert 50 < sum(in_p) < 150
    assert all(x0 == 0 if p else x0 >= 2 for x0, p in zip(runs.initial[:, 0], in_p))


def test_the_falsifier_searches_an_alternative_that_is_a_point_in_one_variable():
    """P starts at x = 0.5 only (inside the box [0, 3], no corner), Q from [2, 3]: P reaches 2.5
    at t = 2, Q stays below 3 and falls."""
    thin = TWO.replace("initial A.P and x <= 1 or A.Q and x >= 2", "initial A.P and x == 0.5 or A.Q and x >= 2")
    thin = thin.replace("var x = 0 in", "var x = 2.5 in")
    spec = thin + "property p_top: always A.P implies x <= 2.499\nproperty p_top_true: always A.P implies x <= 2.501\n"
    results = {r.name: r for r in hybridlang.loads(spec).check(method="falsify", properties=["p_top", "p_top_true"])}
    found = results["p_top"].counterexample
    assert results["p_top"].verdict is Verdict.VIOLATED and found is not None
    assert found.initial["x"] == 0.5 and found.start_modes == ("P",)
    assert results["p_top_true"].verdict is Verdict.UNKNOWN
