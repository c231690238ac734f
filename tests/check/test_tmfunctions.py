"""The elementary functions of Taylor models (check/numeric/tmfunctions.py) against an exact
truth: the argument's polynomial evaluated in rational arithmetic, the function in 60-digit
arithmetic (mpmath), and the result's polynomial again in rational arithmetic. Its remainder
must contain the difference at every point, the rounding of the coefficients included, for
models in time alone (a point's flowpipe, where remainders are near the rounding) and in
several variables; and the remainders must stay near the size of the series' own error."""

from __future__ import annotations

from fractions import Fraction

import mpmath
import numpy as np
import pytest

from hybridlang.check.numeric.taylor import TM, basis
from hybridlang.check.numeric.tmfunctions import tm_cos, tm_exp, tm_log, tm_reciprocal, tm_sin, tm_sqrt

mpmath.mp.dps = 60

FUNCTIONS = {
    "sin": (tm_sin, mpmath.sin),
    "cos": (tm_cos, mpmath.cos),
    "exp": (tm_exp, mpmath.exp),
    "reciprocal": (tm_reciprocal, lambda v: 1 / v),
    "sqrt": (tm_sqrt, mpmath.sqrt),
    "log": (tm_log, mpmath.log),
}


def _model(rng, nvars: int, order: int, centre: float, spread: float) -> TM:
    """A polynomial (no remainder) about ``centre`` whose other coefficients sum to at most
    ``spread`` in absolute value: its values lie in [centre - spread, centre + spread]."""
    b = basis(nvars, order)
    c = rng.standard_normal(b.size) * 10.0 ** rng.integers(-8, 0, b.size)
    c[rng.random(b.size) < 0.3] = 0.0
    c[0] = 0.0
    total = float(np.abs(c).sum())
    if total:
        c *= spread / total
    c[0] = centre
    return TM(b, c)


def _points(b, rng, n: int = 12):
    """Rational points of the domain: d in [-1, 1], time (last) in [0, 1], corners included."""
    out = [[Fraction(-1) if i < b.nvars - 1 else Fraction(0) for i in range(b.nvars)], [Fraction(1)] * b.nvars]
    for _ in range(n):
        z = [Fraction(int(rng.integers(-64, 65)), 64) for _ in range(b.nvars - 1)]
        out.append(z + [Fraction(int(rng.integers(0, 65)), 64)])
    return out


def _exact(tm: TM, z) -> Fraction:
    total = Fraction(0)
    for coef, exps in zip(tm.coeffs, tm.basis.exponents):
        if coef:
            term = Fraction(float(coef))
            for zi, e in zip(z, exps):
                term *= zi ** int(e)
            total += term
    return total


def _mp(q: Fraction):
    return mpmath.mpf(q.numerator) / q.denominator


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
@pytest.mark.parametrize(("nvars", "order"), [(1, 2), (1, 6), (1, 12), (3, 5)])
def test_the_result_contains_the_exact_function_at_every_point(name, nvars, order):
    tm_f, f = FUNCTIONS[name]
    rng = np.random.default_rng(hash((name, nvars, order)) % 2**32)
    for trial in range(25):
        centre = float(rng.uniform(0.5, 3.0))
        spread = [1e-12, 1e-6, 0.1, 0.4][trial % 4]
        x = _model(rng, nvars, order, centre, spread)
        y = tm_f(x)
        for z in _points(x.basis, rng):
            truth = f(_mp(_exact(x, z)))
            poly = _mp(_exact(y, z))
            assert poly + y.rem[0] <= truth <= poly + y.rem[1], (name, trial, z, y)


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
def test_a_point_in_time_keeps_a_remainder_near_the_rounding(name):
    # a point's flowpipe: x(s) = c + 1e-3 s, order 12; the series' truncation is about
    # (1e-3)^13, far below the rounding of the coefficients (about 1e-16 of the value)
    tm_f, f = FUNCTIONS[name]
    x = TM(basis(1, 12), np.array([1.25, 1e-3] + [0.0] * 11))
    y = tm_f(x)
    width = y.rem[1] - y.rem[0]
    assert width < 1e-14 * max(1.0, float(abs(f(mpmath.mpf(1.25))))), (name, y.rem)
