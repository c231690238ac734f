"""First integrals as induction's candidates (check/smt/integrals.py). The truths are exact: the
harmonic oscillator x' = y, y' = -x conserves x^2 + y^2, SpaceEx's hamiltonian_system_1 conserves
y^2 - x^2 - x^3, Van der Pol and Lotka-Volterra conserve no polynomial of degree <= 3. From
x in [0.9, 1], y = 0, the oscillator's runs stay on circles of radius 0.9 to 1: |x| <= 1 exactly."""

from __future__ import annotations

import pytest

import hybridlang
from hybridlang.check.smt.integrals import first_integrals, poly_text
from hybridlang.check.smt.prover import Prover
from hybridlang.check.verdict import Verdict

OSCILLATOR = """system Oscillator
horizon 10
var x in [0.9, 1]
var y = 0
automaton A { initial mode M { flow { x' = y; y' = -x } } }
property bounded: always x <= 1.01
property bounded_below: always x >= -1.01
property ring: always x^2 + y^2 >= 0.8
property tight: always x <= 0.999
"""

# the same flow, and a jump that throws the state out to x = 2: no bound of x^2 + y^2 survives it
KICKED = """system Kicked
horizon 10
var x in [0.9, 1]
var y = 0
automaton A {
  initial mode M { flow { x' = y; y' = -x }; jump N when x <= -0.5 do { x := 2 } }
  mode N { flow { x' = y; y' = -x } }
}
property bounded: always x <= 1.01
"""


def _integrals(source: str) -> list[str]:
    system = hybridlang.loads(source).system
    return [poly_text(h) for h in first_integrals(system, Prover(system, float("inf")).flows)]


@pytest.mark.parametrize(
    "flow, found",
    [
        ("x' = y; y' = -x", ["x^2 + y^2"]),
        ("x' = -2 * y; y' = -2 * x - 3 * x^2", ["x^2 - y^2 + x^3"]),
        ("x' = y; y' = (1 - x^2) * y - x", []),
        ("x' = x - x * y; y' = x * y - y", []),
        # y - x and its powers
        ("x' = 1; y' = 1", ["-x + y", "-2 * x * y + x^2 + y^2", "-3 * x * y^2 + 3 * x^2 * y - x^3 + y^3"]),
    ],
)
def test_the_conserved_polynomials_are_found_exactly(flow, found):
    source = f"system S\nvar x = 0\nvar y = 1\nautomaton A {{ initial mode M {{ flow {{ {flow} }} }} }}\n"
    assert _integrals(source) == found


def test_induction_proves_with_the_integral_what_it_cannot_without():
    results = {r.name: r for r in hybridlang.loads(OSCILLATOR).check(method="induction")}
    for name in ("bounded", "bounded_below"):
        assert results[name].verdict is Verdict.PROVED, (name, results[name].reason)
        assert "the first integral x^2 + y^2" in results[name].reason
    assert results["ring"].verdict is Verdict.PROVED  # (inductive on its own: a Darboux polynomial)
    assert results["tight"].verdict is Verdict.UNKNOWN  # the start x = 1 breaks it


def test_a_jump_that_breaks_the_integral_leaves_no_proof():
    result = hybridlang.loads(KICKED).check(method="induction")[0]
    assert result.verdict is Verdict.UNKNOWN, result.reason
    assert hybridlang.loads(KICKED).check(method="falsify")[0].verdict is Verdict.VIOLATED
