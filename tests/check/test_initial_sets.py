"""Initial sets beyond boxes: ``initial COND`` and several initial modes. Truth by hand: x and y
start in the triangle x + y <= 1 of the unit box and grow at 1 each in M, so x + y <= 5 up to
t = 2, and it reaches exactly 5 (from x0 + y0 = 1); from the corner (1, 1) of the box, outside
the set, it would reach 6. A run may start in N as well as in M; N is entered by no jump."""

from __future__ import annotations

import pytest

import hybridlang
from hybridlang.check.evidence.validate import validate
from hybridlang.check.verdict import Verdict
from hybridlang.errors import SpecError

BOX = """system Triangle
horizon 2
var x = 0.2 in [0, 1]
var y = 0.2 in [0, 1]
automaton A {
  initial mode M { flow { x' = 1; y' = 1 } }
  initial mode N { flow { x' = -1 } }
}
property sum: always x + y <= 5
# FALSE: from x0 + y0 = 1 it reaches 5
property sum_tight: always x + y <= 4.999
# FALSE: a run starts in N
property in_m: always A.M
# TRUE: a run starts in N
property n_reached: reachable A.N
"""
TRIANGLE = BOX.replace("automaton A", "initial x + y <= 1\nautomaton A")


def _allowed(name: str, kind: str, verdict: Verdict) -> bool:
    true = name in {"sum", "n_reached"}
    if kind == "reachable":
        return verdict in ({Verdict.WITNESSED, Verdict.UNKNOWN} if true else {Verdict.UNREACHABLE, Verdict.UNKNOWN})
    return verdict in ({Verdict.PROVED, Verdict.UNKNOWN} if true else {Verdict.VIOLATED, Verdict.UNKNOWN})


@pytest.mark.parametrize("method", ["auto", "induction", "bmc", "reach", "falsify"])
def test_every_method_keeps_to_the_initial_set(method):
    for r in hybridlang.loads(TRIANGLE).check(method=method):
        assert _allowed(r.name, r.kind.value, r.verdict), (method, r.name, r.verdict, r.reason)


def test_the_checker_proves_what_the_initial_set_makes_true():
    results = {r.name: r for r in hybridlang.loads(TRIANGLE).check()}
    assert results["sum"].verdict is Verdict.PROVED  # bmc, with the condition on the start
    assert results["sum_tight"].verdict is Verdict.VIOLATED
    # without the condition, the corner (1, 1) breaks it: the box alone is another system
    assert {r.name: r.verdict for r in hybridlang.loads(BOX).check(properties=["sum"])}["sum"] is Verdict.VIOLATED


def test_evidence_refuses_a_start_outside_the_initial_set():
    [found] = hybridlang.loads(BOX).check(method="falsify", properties=["sum"])
    cex = found.counterexample
    assert cex is not None and cex.initial["x"] + cex.initial["y"] > 1
    triangle = hybridlang.loads(TRIANGLE).system
    prop = next(p for p in triangle.properties if p.name == "sum")
    check = validate(triangle, prop, cex)
    assert check.evidence is None and "initial condition" in check.reason


def test_the_simulator_starts_in_the_first_initial_mode_and_samples_the_set():
    model = hybridlang.loads(TRIANGLE)
    assert model.system.automata[0].initials == ("M", "N")
    assert model.simulate().modes == {"A": "M"}
    runs = model.sample(300, seed=4)
    sums = runs.initial.sum(axis=1)
    assert sums.max() <= 1 and sums.min() >= 0 and len(runs) == 300
    assert abs(runs.initial[:, 0].mean() - 1 / 3) < 0.05  # uniform on the triangle: mean x = 1/3


def test_the_nominal_start_must_be_in_the_initial_set():
    with pytest.raises(SpecError) as err:
        hybridlang.loads(TRIANGLE.replace("var x = 0.2", "var x = 0.9").replace("var y = 0.2", "var y = 0.9"))
    assert "the nominal start (x = 0.9, y = 0.9) does not satisfy this initial condition" in str(err.value)
    with pytest.raises(SpecError) as err:
        hybridlang.loads(TRIANGLE.replace("initial x + y <= 1", "let s = x + y\ninitial s <= 1"))
    assert "an initial condition is over the variables, parameters and initial modes (no lets)" in str(err.value)


def test_a_run_starts_in_the_first_initial_modes_whose_invariants_hold():
    # as SpaceEx intersects the initial set with the invariants: x = 0.5 is outside P's x <= 0
    text = """system Starts
horizon 1
var x = 0.5 in [-1, 1]
automaton A {
  initial mode P { flow { x' = -1 }; invariant x <= 0 }
  initial mode Q { flow { x' = 1 }; invariant x >= 0 }
}
"""
    model = hybridlang.loads(text)
    run = model.simulate(dt=0)
    assert run.ok and run.samples.modes[0] == ("Q",) and run.values["x"] == pytest.approx(1.5, abs=1e-9)
    assert model.simulate(set={"x": -0.5}, dt=0).modes == {"A": "P"}
    runs = model.sample(20, seed=3)
    for x0, x, modes in zip(runs.initial[:, 0], runs.final[:, 0], runs.modes):
        assert modes == (("P",) if x0 <= 0 else ("Q",)) and x == pytest.approx(x0 - 1 if x0 <= 0 else x0 + 1, abs=1e-9)
