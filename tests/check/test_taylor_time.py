"""Taylor models in time alone (the flowpipe of a point: the validation of a counterexample)
are multiplied and bounded on Python floats (taylor._product_in_time, _range_in_time), not with
the numpy path of models in several variables. Checked here against exact rational arithmetic:
the product's polynomial plus its remainder must contain the exact product at every instant,
the truncated terms included, and the range must contain every exact value; and against the
numpy path, which must give the same polynomial and a remainder of the same size."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from hybridlang.check.numeric import taylor
from hybridlang.check.numeric.taylor import TM, basis


def _random_model(rng, order: int, with_rem: bool) -> TM:
    b = basis(1, order)
    c = rng.standard_normal(order + 1) * 10.0 ** rng.integers(-6, 3, order + 1)
    c[rng.random(order + 1) < 0.2] = 0.0
    rem = tuple(sorted(rng.standard_normal(2) * 1e-7)) if with_rem else (0.0, 0.0)
    return TM(b, c, rem)


def _exact(c, s: Fraction) -> Fraction:
    return sum((Fraction(float(v)) * s**j for j, v in enumerate(c)), Fraction(0))


INSTANTS = [Fraction(0), Fraction(1), Fraction(1, 3), Fraction(1, 2), Fraction(7, 9), Fraction(1, 1024)]


@pytest.mark.parametrize("order", [1, 2, 4, 6, 12])
def test_the_product_in_time_contains_the_exact_product(order):
    rng = np.random.default_rng(order)
    for _ in range(60):
        a, q = _random_model(rng, order, False), _random_model(rng, order, False)
        p = a * q
        lo, hi = p.range()
        for s in INSTANTS:
            truth = _exact(a.coeffs, s) * _exact(q.coeffs, s)  # every degree, the truncated ones too
            poly = _exact(p.coeffs, s)
            assert poly + Fraction(p.rem[0]) <= truth <= poly + Fraction(p.rem[1]), (order, s)
            assert Fraction(lo) <= truth <= Fraction(hi)


@pytest.mark.parametrize("order", [2, 6])
def test_the_product_in_time_carries_the_factors_remainders(order):
    rng = np.random.default_rng(10 + order)
    for _ in range(60):
        a, q = _random_model(rng, order, True), _random_model(rng, order, True)
        p = a * q
        for s in INSTANTS:
            for ra in a.rem:
                for rq in q.rem:  # the extreme members of the two sets of functions
                    truth = (_exact(a.coeffs, s) + Fraction(ra)) * (_exact(q.coeffs, s) + Fraction(rq))
                    poly = _exact(p.coeffs, s)
                    assert poly + Fraction(p.rem[0]) <= truth <= poly + Fraction(p.rem[1])


def test_the_range_in_time_contains_every_exact_value_and_is_tight_for_monotone_terms():
    rng = np.random.default_rng(3)
    for _ in range(200):
        x = _random_model(rng, 6, False)
        lo, hi = x.poly_range()
        values = [_exact(x.coeffs, s) for s in INSTANTS]
        assert all(Fraction(lo) <= v <= Fraction(hi) for v in values)
    # all coefficients >= 0: the polynomial rises from c0 at s = 0 to its sum at s = 1, the range's ends
    x = TM(basis(1, 4), np.array([1.0, 0.5, 0.25, 0.125, 0.0625]))
    lo, hi = x.poly_range()
    assert lo <= 1.0 and hi >= 1.9375
    assert 1.0 - lo < 1e-14 and hi - 1.9375 < 1e-14


@pytest.mark.parametrize("order", [3, 6, 12])
def test_the_float_path_agrees_with_the_numpy_path(order):
    rng = np.random.default_rng(20 + order)
    b = basis(1, order)
    for _ in range(60):
        a, q = _random_model(rng, order, False), _random_model(rng, order, False)
        fast, fast_err = taylor._product_in_time(a.coeffs.tolist(), q.coeffs.tolist(), order)
        slow, slow_err = taylor._product(b, a.coeffs, q.coeffs)
        scale = float(np.abs(a.coeffs).sum() * np.abs(q.coeffs).sum())
        assert np.allclose(fast, slow, rtol=0, atol=1e-14 * scale)
        assert fast_err == pytest.approx(slow_err, rel=1e-9, abs=1e-14 * scale)
