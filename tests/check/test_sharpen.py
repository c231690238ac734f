"""Sharpened range bounds (check/numeric/sharpen.py) and the averaged Jacobian of a step (lohner.Averaged).

The truths are closed forms: the maxima of polynomials found by calculus, sampled values on
dense grids, and the flow Jacobian of x' = x^2, d x(h) / d x0 = 1 / (1 - x0 h)^2.
"""

from __future__ import annotations

import itertools
import math

import mpmath
import numpy as np
import pytest

from hybridlang.check.numeric import sharpen
from hybridlang.check.numeric.lohner import Averaged, IMat, flow_jacobian
from hybridlang.check.numeric.taylor import TM, basis


def _poly(b, terms, rem=(0.0, 0.0)) -> TM:
    """sum c * prod z^e from {exponents: c}."""
    c = np.zeros(b.size)
    for e, v in terms.items():
        c[b.index[e]] = v
    return TM(b, c, rem)


B2 = basis(3, 6)  # d0, d1 in [-1, 1], s in [0, 1]


def test_the_bound_of_a_cubic_falls_to_its_true_maximum_and_never_below():
    # d0 - d0^3 on [-1, 1]: maximum 2 / (3 sqrt 3) = 0.384900 at d0 = 1/sqrt 3; the plain bound is 2
    tm = _poly(B2, {(1, 0, 0): 1.0, (3, 0, 0): -1.0})
    true_max = 2 / (3 * math.sqrt(3))
    assert tm.range()[1] >= 1.99
    bound = sharpen.upper(tm, true_max + 0.01, budget=64)
    assert true_max <= bound < true_max + 0.01
    # a goal below the true maximum is never reached: the bound stays above every value
    tight = sharpen.upper(tm, true_max - 1e-6, budget=200)
    assert tight >= true_max


def test_the_remainder_is_kept_in_the_sharpened_bound():
    tm = _poly(B2, {(1, 0, 0): 1.0, (3, 0, 0): -1.0}, rem=(-0.01, 0.02))
    true_max = 2 / (3 * math.sqrt(3)) + 0.02
    bound = sharpen.upper(tm, true_max + 0.01, budget=64)
    assert true_max <= bound < true_max + 0.01


def test_the_step_time_is_bisected_too():
    # s - s^2 on s in [0, 1]: maximum 1/4; the plain bound takes s and -s^2 apart (hi = 1)
    tm = _poly(B2, {(0, 0, 1): 1.0, (0, 0, 2): -1.0})
    assert tm.range()[1] >= 0.99
    bound = sharpen.upper(tm, 0.26, budget=64)
    assert 0.25 <= bound < 0.26


def test_the_lower_bound_of_a_saddle_in_two_variables():
    # d0 d1 + 0.5 d0^2 - 0.2 d1^3 on [-1, 1]^2: its minimum, from a dense grid and the corners
    tm = _poly(B2, {(1, 1, 0): 1.0, (2, 0, 0): 0.5, (0, 3, 0): -0.2})
    g = np.linspace(-1, 1, 2001)
    X, Y = np.meshgrid(g, g)
    true_min = float(np.min(X * Y + 0.5 * X**2 - 0.2 * Y**3))
    bound = sharpen.lower(tm, true_min - 0.02, budget=200)
    assert true_min - 0.02 < bound <= true_min + 1e-12


@pytest.mark.parametrize("seed", range(12))
def test_random_polynomials_are_never_bounded_below_a_sampled_value(seed):
    rng = np.random.default_rng(seed)
    b = basis(3, 5)
    tm = TM(b, rng.normal(size=b.size) * rng.random(b.size) ** 2, (-1e-3, 1e-3))
    points = np.column_stack([rng.uniform(-1, 1, 4000), rng.uniform(-1, 1, 4000), rng.uniform(0, 1, 4000)])
    corners = np.array(list(itertools.product((-1, 1), (-1, 1), (0, 1))), dtype=float)
    values = [tm.value_at(p) for p in np.vstack([points, corners])]
    top, bottom = max(values) + 1e-3, min(values) - 1e-3
    hi = sharpen.upper(tm, top - 1e-3, budget=64)  # (a goal the model reaches: the search must stop above it)
    lo = sharpen.lower(tm, bottom + 1e-3, budget=64)
    assert hi >= top - 1e-12 and lo <= bottom + 1e-12
    assert hi <= tm.range()[1] and lo >= tm.range()[0]


def test_a_linear_model_is_left_alone():
    tm = _poly(B2, {(0, 0, 0): 1.0, (1, 0, 0): 0.5, (0, 1, 0): -0.25})
    assert sharpen.upper(tm, 0.0) == tm.range()[1]


@pytest.mark.parametrize("x0", [(0.5, 0.6), (-1.0, 0.2), (1.0, 1.5)])
def test_the_averaged_jacobian_contains_the_closed_form(x0):
    # x' = x^2: A = 2 x(t), x(t) = x0 / (1 - x0 t), Phi(h) = 1 / (1 - x0 h)^2; the first term is
    # the integral of 2 x over the step, -2 log(1 - x0 h), over the range of x0
    h = 0.05
    lo0, hi0 = x0
    xs = [lo0 / (1 - lo0 * t) for t in (0.0, h)] + [hi0 / (1 - hi0 * t) for t in (0.0, h)]
    A = IMat.from_bounds([[2 * min(xs) - 1e-12]], [[2 * max(xs) + 1e-12]])
    ints = [-2 * math.log(1 - v * h) for v in (lo0, hi0)]
    first = IMat.from_bounds([[min(ints) - 1e-12]], [[max(ints) + 1e-12]])
    phi = flow_jacobian(Averaged(A, first), h)
    plain = flow_jacobian(A, h)
    mpmath.mp.dps = 50
    for v in np.linspace(lo0, hi0, 21):
        exact = 1 / (1 - mpmath.mpf(float(v)) * h) ** 2
        assert mpmath.mpf(float(phi.lo[0, 0])) <= exact <= mpmath.mpf(float(phi.hi[0, 0]))
    # the first term taken from the integral is no wider than h [A]
    assert phi.rad[0, 0] <= plain.rad[0, 0] * (1 + 1e-9)
