"""Lohner remainders (check/numeric/lohner.py): every enclosure contains the exact result.

The truths are exact: rational arithmetic (fractions) for products and inverses, closed forms
for flow Jacobians (nilpotent and scalar systems, mpmath at 50 digits), and a critically damped
loop, x = x0 (1 + 10 t) e^(-10 t), followed by reachability far past the time where interval
remainders used to wrap away (e^(120 t) growth: "precision lost" near t = 0.3).
"""

from __future__ import annotations

import itertools
import random
from fractions import Fraction

import mpmath
import numpy as np
import pytest

import hybridlang
from hybridlang.check.numeric.lohner import Deviation, IMat, flow_jacobian, verified_inverse
from hybridlang.check.verdict import Verdict


def _contains(box: IMat, exact) -> bool:
    lo, hi = box.lo, box.hi
    return all(Fraction(float(lo.flat[i])) <= x <= Fraction(float(hi.flat[i])) for i, x in enumerate(exact))


def _exact_product(a, b):
    n, m, k = len(a), len(b[0]), len(b)
    return [sum((a[i][t] * b[t][j] for t in range(k)), Fraction(0)) for i in range(n) for j in range(m)]


def _corner(box: IMat, choice) -> list:
    mid, rad = box.mid, box.rad
    out = []
    for i, row in enumerate(mid):
        out.append([Fraction(float(x)) + (1 if choice[(i, j)] else -1) * Fraction(float(rad[i, j])) for j, x in enumerate(row)])
    return out


@pytest.mark.parametrize("seed", range(20))
def test_interval_matrix_products_enclose_every_member_product(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 6))
    a = IMat(rng.normal(size=(n, n)) * 10 ** rng.uniform(-3, 3), np.abs(rng.normal(size=(n, n))) * 1e-3)
    b = IMat(rng.normal(size=(n, n)), np.abs(rng.normal(size=(n, n))) * 1e-6)
    c = a @ b
    pick = random.Random(seed)
    for _ in range(8):
        ca = _corner(a, {(i, j): pick.random() < 0.5 for i in range(n) for j in range(n)})
        cb = _corner(b, {(i, j): pick.random() < 0.5 for i in range(n) for j in range(n)})
        assert _contains(c, _exact_product(ca, cb))


def test_sums_and_scales_enclose_the_exact_results():
    a = IMat(np.array([[0.1, 1e16], [1e-300, -3.3]]), np.zeros((2, 2)))
    b = IMat(np.array([[0.2, 1.0], [1e-300, 1e-17]]), np.zeros((2, 2)))
    s = a + b
    exact = [Fraction(0.1) + Fraction(0.2), Fraction(1e16) + 1, Fraction(1e-300) * 2, Fraction(-3.3) + Fraction(1e-17)]
    assert _contains(s, exact)
    t = a.scale(1 / 3)
    third = Fraction(float(1 / 3))
    assert _contains(t, [Fraction(float(x)) * third for x in a.mid.flat])


def _exact_inverse(m: list[list[Fraction]]) -> list[list[Fraction]]:
    n = len(m)
    aug = [row[:] + [Fraction(int(i == j)) for j in range(n)] for i, row in enumerate(m)]
    for col in range(n):
        pivot = next(r for r in range(col, n) if aug[r][col] != 0)
        aug[col], aug[pivot] = aug[pivot], aug[col]
        p = aug[col][col]
        aug[col] = [x / p for x in aug[col]]
        for r in range(n):
            if r != col and aug[r][col] != 0:
                f = aug[r][col]
                aug[r] = [x - f * y for x, y in zip(aug[r], aug[col])]
    return [row[n:] for row in aug]


@pytest.mark.parametrize("seed", range(10))
def test_verified_inverse_contains_the_exact_inverse(seed):
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(2, 6))
    q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    t = q @ np.diag(rng.uniform(0.5, 2, size=n))
    inv = verified_inverse(t)
    exact = _exact_inverse([[Fraction(float(x)) for x in row] for row in t])
    assert inv is not None and _contains(inv, [x for row in exact for x in row])
    assert inv.rad.max() < 1e-12  # and it is tight


def test_singular_matrices_have_no_verified_inverse():
    assert verified_inverse(np.array([[1.0, 2.0], [2.0, 4.0]])) is None


def test_flow_jacobian_of_a_nilpotent_system_is_exact_polynomial():
    # x' = v, v' = 0: Phi(h) = [[1, h], [0, 1]] exactly
    h = 0.3
    phi = flow_jacobian(IMat.point(np.array([[0.0, 1.0], [0.0, 0.0]])), h)
    assert _contains(phi, [Fraction(1), Fraction(h), Fraction(0), Fraction(1)])


@pytest.mark.parametrize("lam", [-120.0, -10.0, -0.5, 0.0, 3.0])
def test_flow_jacobian_of_a_scalar_system_contains_the_exponential(lam):
    h = 0.02
    phi = flow_jacobian(IMat.point(np.array([[lam]])), h)
    mpmath.mp.dps = 50
    exact = mpmath.exp(mpmath.mpf(lam) * mpmath.mpf(h))
    assert mpmath.mpf(float(phi.lo[0, 0])) <= exact <= mpmath.mpf(float(phi.hi[0, 0]))
    assert phi.rad[0, 0] < 1e-12


def test_flow_jacobian_covers_a_time_varying_rate():
    # a(t) anywhere in [-2, 1]: Phi = exp(integral of a) lies between exp(-2h) and exp(h)
    h = 0.1
    phi = flow_jacobian(IMat.from_bounds([[-2.0]], [[1.0]]), h)
    mpmath.mp.dps = 50
    for rate in (-2, 1):
        assert mpmath.mpf(float(phi.lo[0, 0])) <= mpmath.exp(rate * mpmath.mpf(h)) <= mpmath.mpf(float(phi.hi[0, 0]))


def test_flow_jacobian_refuses_steps_too_long_for_its_series():
    assert flow_jacobian(IMat.point(np.array([[-1000.0]])), 1.0) is None


def test_a_deviation_carries_every_point_of_its_parallelepiped():
    theta = 0.7
    rot = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    dev = Deviation(rot, IMat(np.array([0.01, -0.02]), np.array([1e-3, 5e-4])))
    phi = IMat.point(np.array([[0.9, 0.2], [-0.3, 0.7]]))
    local = IMat(np.zeros(2), np.array([1e-9, 2e-9]))
    moved = dev.advance(phi, local)
    for signs in itertools.product((-1, 1), repeat=4):
        b = dev.B.mid + np.array(signs[:2]) * dev.B.rad
        r = np.array(signs[2:]) * local.rad
        point = phi.mid @ (rot @ b) + r
        coords = np.linalg.solve(moved.T, point)
        # the point's coordinates in the new frame lie in the new box (up to float solve error)
        assert np.all(np.abs(coords - moved.B.mid) <= moved.B.rad + 1e-12)
    # a contracting map contracts the set (no wrapping): the new box is not wider
    assert np.sum(moved.hull().rad) <= np.sum(dev.hull().rad) * 1.05


DAMPED = """
system Damped
horizon 3
var x = 1 in [0.9, 1.1]
var v = 0
automaton A {
  initial mode M { flow { x' = v; v' = -100 * x - 20 * v } }
}
# x = x0 (1 + 10 t) e^(-10 t): decreasing from x0 <= 1.1, positive for all t
property below_start: always x <= 1.1001
property positive: always x >= -0.001
property settles: eventually x <= 0.01 within 1.5
# FALSE: x0 = 1.1 at t = 0
property below_start_tightened: always x <= 1.09
# FALSE: x(0.5) = 6 x0 e^(-5) = 0.0404 .. 0.0445 > 0.01
property settles_early: eventually x <= 0.01 within 0.5
"""


def test_a_stiff_damped_loop_is_followed_for_its_whole_horizon():
    m = hybridlang.loads(DAMPED)
    results = {r.name: r for r in m.check(method="reach", max_boxes=2)}
    assert results["below_start"].verdict is Verdict.PROVED, results["below_start"].reason
    assert results["positive"].verdict is Verdict.PROVED, results["positive"].reason
    assert results["settles"].verdict is Verdict.PROVED, results["settles"].reason
    assert results["below_start_tightened"].verdict is Verdict.UNKNOWN
    assert results["settles_early"].verdict is Verdict.UNKNOWN


# The same loop, crossing x = 0.5 downwards into mode B (x' = -2 x there): x0 (1 + 10 t) e^(-10 t)
# = 0.5 at t = 0.07310 (x0 = 0.6) .. 0.21895 (x0 = 1.4), a spread of 0.146 s, several steps of
# the stiff loop: the crossing is gathered into a box, then B starts from x = 0.5.
SPREAD = """
system Spread
horizon 1
var x = 1 in [0.6, 1.4]
var v = 0
automaton A {
  initial mode M {
    flow { x' = v; v' = -100 * x - 20 * v }
    jump B when x <= 0.5 do { v := 0 }
  }
  mode B { flow { x' = -2 * x } }
}
property switches: eventually A.B within 0.23
property below_start: always x <= 1.45
property b_below_half: always (A.B implies x <= 0.51)
# FALSE: x0 = 1.4 switches at 0.21895
property switches_early: eventually A.B within 0.215
# FALSE: B starts at x = 0.5
property b_tightened: always (A.B implies x <= 0.45)
"""


def test_a_crossing_spread_over_many_steps_is_gathered_soundly(monkeypatch):
    from hybridlang.check.reach.crossing_gathered import GatheredCrossing
    from hybridlang.check.reach.split import Splitter

    calls = []
    original = GatheredCrossing.cross

    def counted(self, *args, **kwargs):
        calls.append(1)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(GatheredCrossing, "cross", counted)
    # (the box is not halved where it stands: the gathering is what is tested here)
    monkeypatch.setattr(Splitter, "split", lambda self, *a: False)
    results = {r.name: r for r in hybridlang.loads(SPREAD).check(method="reach", max_boxes=1)}
    assert calls
    for name in ("switches", "below_start", "b_below_half"):
        assert results[name].verdict is Verdict.PROVED, (name, results[name].reason)
    for name in ("switches_early", "b_tightened"):
        assert results[name].verdict is Verdict.UNKNOWN, name


def test_the_spread_crossing_halved_where_it_stands_gives_the_same_verdicts():
    results = {r.name: r for r in hybridlang.loads(SPREAD).check(method="reach", max_boxes=1)}
    for name in ("switches", "below_start", "b_below_half"):
        assert results[name].verdict is Verdict.PROVED, (name, results[name].reason)
    for name in ("switches_early", "b_tightened"):
        assert results[name].verdict is Verdict.UNKNOWN, name
