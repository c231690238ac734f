"""Division by a constant that carries a remainder (``2 * b``: a product of constants keeps its
rounding) is enclosed by the monotone ends [1/hi, 1/lo] instead of a series. The truths are exact
rationals: 1 / (2 * b) for the decimal constants b, and the quotient of a variable model by them."""

from __future__ import annotations

import math
from fractions import Fraction

import pytest
from paths import ROOT

import hybridlang
from hybridlang.check.numeric.taylor import TM, basis
from hybridlang.check.numeric.tmeval import OffDomain, TMEvaluator
from hybridlang.check.reach.dimensions import constant_enclosures

SPEC = """system Divide
const b = {b}
var x in [1, 2]
automaton A {{
  initial mode M {{ flow {{ x' = x / (2 * b) }} }}
}}
"""


def _evaluator(b: str):
    system = hybridlang.loads(SPEC.format(b=b), name="t.ha", folder=ROOT / "specs").system
    mode = system.automata[0].modes[0]
    flow = system.inline(mode.flows["x"])
    return flow, TMEvaluator(basis(1, 6), constant_enclosures(system))


@pytest.mark.parametrize("b", ["0.5", "0.1", "0.3", "-0.7", "3"])
def test_the_quotient_by_a_product_of_constants_encloses_the_exact_one_tightly(b):
    flow, ev = _evaluator(b)
    bq = Fraction(b)
    x = TM.variable(ev.basis, 0, 1.5, 0.5)  # x in [1, 2] as 1.5 + 0.5 d, d in [-1, 1]
    out = ev.evaluate(flow, {"x": x}, TM.constant(ev.basis, 0.0))
    for d in (Fraction(-1), Fraction(-1, 3), Fraction(0), Fraction(1, 7), Fraction(1)):
        exact = (Fraction(3, 2) + d / 2) / (2 * bq)
        p = Fraction(out.value_at([float(d)]))
        # the polynomial's own float evaluation at d is within a few ulps: allow 1e-15 for it
        assert p + Fraction(out.rem[0]) - Fraction(1, 10**15) <= exact <= p + Fraction(out.rem[1]) + Fraction(1, 10**15)
    assert out.rem[1] - out.rem[0] < 1e-14 * abs(float(1 / bq))


def _exact_set(tm: TM) -> tuple[Fraction, Fraction]:
    """The set a constant model stands for, exactly (not its range, which rounds outward again)."""
    c = Fraction(float(tm.coeffs[0]))
    return c + Fraction(tm.rem[0]), c + Fraction(tm.rem[1])


CENTERS = [1.0, 0.2, 0.6, -1.4, 6.0, 1 / 3, -2 / 7, 1e-3, 12345.678, 3.0, 7.0, 0.9, 11.0, -13.0]


@pytest.mark.parametrize("center", CENTERS)
def test_one_over_a_constant_with_a_remainder_holds_the_reciprocal_of_its_whole_set(center):
    _, ev = _evaluator("0.5")
    # a set whose ends are the neighbouring doubles of the centre: its range is those ends exactly,
    # so nothing but the reciprocal's own outward rounding can cover 1 / end's rounding
    below, above = math.nextafter(center, -math.inf) - center, math.nextafter(center, math.inf) - center
    den = TM.constant(ev.basis, center, (below, above))
    dlo, dhi = _exact_set(den)
    assert (Fraction(den.range()[0]), Fraction(den.range()[1])) == (dlo, dhi)
    lo, hi = _exact_set(ev._reciprocal(den))
    # 1 / x is monotone on [dlo, dhi]: its image is [1/dhi, 1/dlo], which must lie inside
    assert lo <= 1 / dhi and 1 / dlo <= hi
    assert float(hi - lo) < 1e-14 * abs(1 / center)


def test_a_constant_denominator_whose_range_holds_zero_is_off_the_domain():
    _, ev = _evaluator("0.5")
    with pytest.raises(OffDomain):
        ev._reciprocal(TM.interval(ev.basis, -1e-16, 1e-16))
