"""Interval arithmetic: sound (outward rounded) and tight, against independent truths.

The truths are exact rationals (``Fraction``) for + - * / and integer powers, and mpmath at 300
bits for everything else. Points are drawn from random intervals of every kind (tiny, huge,
negative, straddling zero, exactly representable or not); f(point) must lie in f(interval).
"""

from __future__ import annotations

import math
import random
import sys
from fractions import Fraction

import mpmath
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hybridlang
from hybridlang.check.numeric import interval as iv
from hybridlang.check.numeric.interval import (
    ENTIRE,
    HALF_PI,
    LIBM_ULPS,
    PI,
    DomainError,
    EmptyIntervalError,
    Interval,
    PartialDomainError,
    atan2,
    constant_enclosures,
    evaluate_interval,
    from_fraction,
    hull,
)
from hybridlang.errors import InternalError
from hybridlang.ir import nodes as ir
from hybridlang.ir.evaluate import EvaluationError, evaluate
from hybridlang.ir.nodes import Op

mpmath.mp.prec = 300
MAX = sys.float_info.max
INF = math.inf


# ---------------------------------------------------------------- independent helpers


def floor_float(q: Fraction) -> float:
    """The largest float <= q (searching, so it does not trust float(q) to be correctly rounded)."""
    if q > Fraction(MAX):
        return MAX
    if q < -Fraction(MAX):
        return -INF
    f = float(q)
    while Fraction(f) > q:
        f = math.nextafter(f, -INF)
    while math.nextafter(f, INF) != INF and Fraction(math.nextafter(f, INF)) <= q:
        f = math.nextafter(f, INF)
    return f


def ceil_float(q: Fraction) -> float:
    return -floor_float(-q)


def encloses(box: Interval, value) -> bool:
    """``value`` (a Fraction, float or mpf) lies in ``box``; mpf values get a 2**-150 relative slack
    for mpmath's own 300-bit rounding (far below one float ulp, so an unsound end still fails)."""
    if isinstance(value, mpmath.mpf):
        slack = abs(value) * mpmath.mpf(2) ** -150
        return box.lo - slack <= value <= box.hi + slack
    return box.lo <= value <= box.hi


def ulps_between(a: float, b: float) -> int:
    """How many floats step from a to b (a <= b, both finite)."""
    n = 0
    while a < b:
        a = math.nextafter(a, INF)
        n += 1
        if n > 10**4:
            break
    return n


def mp(x: float | Fraction):
    if isinstance(x, Fraction):
        return mpmath.mpf(x.numerator) / x.denominator
    return mpmath.mpf(x)


# ---------------------------------------------------------------- random intervals and points

KINDS = ("unit", "tiny", "huge", "negative", "straddle", "dyadic", "point", "decimal", "wide", "subnormal")


def random_interval(rng: random.Random, kind: str | None = None) -> Interval:
    kind = kind or rng.choice(KINDS)
    if kind == "unit":
        a, b = rng.uniform(-3, 3), rng.uniform(-3, 3)
    elif kind == "tiny":
        a, b = rng.uniform(-1, 1) * 10.0 ** rng.randint(-300, -200), rng.uniform(-1, 1) * 10.0 ** rng.randint(-300, -200)
    elif kind == "subnormal":
        a, b = rng.randint(-40, 40) * 5e-324, rng.randint(-40, 40) * 5e-324
    elif kind == "huge":
        sign = rng.choice((-1, 1))
        a, b = sign * rng.uniform(1, 1.7) * 1e308, sign * rng.uniform(1, 1.7) * 10.0 ** rng.randint(250, 308)
    elif kind == "negative":
        a, b = -rng.uniform(0.001, 100), -rng.uniform(0.001, 100)
    elif kind == "straddle":
        a, b = -rng.uniform(0, 10), rng.uniform(0, 10)
    elif kind == "dyadic":
        a, b = rng.randint(-64, 64) / 8, rng.randint(-64, 64) / 8
    elif kind == "point":
        a = b = rng.uniform(-5, 5) * 10.0 ** rng.randint(-5, 5)
    elif kind == "decimal":
        q = Fraction(f"{rng.randint(-99999, 99999)}e{rng.randint(-8, 4)}")
        return from_fraction(q)
    else:  # wide: log-uniform magnitudes
        a = rng.choice((-1, 1)) * 10.0 ** rng.uniform(-30, 30)
        b = rng.choice((-1, 1)) * 10.0 ** rng.uniform(-30, 30)
    return Interval(min(a, b), max(a, b))


def random_points(rng: random.Random, box: Interval, n: int = 4) -> list[float]:
    pts = [box.lo, box.hi]
    for _ in range(n):
        u = rng.random()
        x = box.lo + u * (box.hi - box.lo) if math.isfinite(box.hi - box.lo) else box.lo * (1 - u) + box.hi * u
        pts.append(min(max(x, box.lo), box.hi))
    return [p for p in pts if math.isfinite(p)]


RNG_SEEDS = range(4)


# ---------------------------------------------------------------- construction and basics


def test_construction_and_errors():
    assert Interval(1.5) == Interval(1.5, 1.5)
    assert Interval(-0.0).lo == 0.0 and math.copysign(1, Interval(-0.0).lo) == 1
    with pytest.raises(EmptyIntervalError):
        Interval(2.0, 1.0)
    with pytest.raises(EmptyIntervalError):
        Interval(math.nan, 1.0)
    with pytest.raises(EmptyIntervalError):
        Interval(INF, INF)
    with pytest.raises(EmptyIntervalError):
        Interval(-INF, -INF)
    with pytest.raises(TypeError):
        Interval(True)
    with pytest.raises(AttributeError):
        Interval(1.0).lo = 2.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        bool(Interval(1.0))
    assert Interval(Fraction(1, 10)) == from_fraction(Fraction(1, 10))
    assert Interval(1, 2) == Interval(1.0, 2.0)
    assert Interval(10**30).contains(10**30) and not Interval(10**30).is_point  # 10**30 is not a float
    assert ENTIRE.contains(1e308) and not ENTIRE.contains(INF)


def test_set_operations():
    a, b = Interval(0, 2), Interval(1, 3)
    assert a.intersect(b) == Interval(1, 2)
    assert a.intersect(Interval(5, 6)) is None
    assert hull(a, b, 7.0) == Interval(0, 7)
    assert a.contains(Interval(0.5, 1)) and not a.contains(b)
    assert a.contains(Fraction(1, 3)) and Fraction(1, 3) in a and not a.contains(Fraction(2) + Fraction(1, 10**30))
    assert Interval(1, 4).width() == 3 and Interval(1, INF).width() == INF
    assert Interval(-1, 1).mag() == 1 and Interval(-3, -1).mig() == 1 and Interval(-1, 2).mig() == 0
    for box in (Interval(-INF, INF), Interval(-INF, -1e300), Interval(1e308, INF), Interval(-MAX, MAX), Interval(3, 3)):
        assert box.contains(box.mid())
    assert Interval(1, 3).mid() == 2


def test_from_fraction_is_tightest_and_exact_when_representable():
    rng = random.Random(1)
    assert from_fraction(Fraction(1, 10)) == Interval(math.nextafter(0.1, 0), 0.1)  # float 0.1 > 1/10
    assert from_fraction(Fraction(1, 3)).hi == math.nextafter(1 / 3, 1)  # float 1/3 < 1/3
    assert from_fraction(Fraction(3, 4)) == Interval(0.75)
    assert from_fraction(Fraction(10) ** 400) == Interval(MAX, INF)
    assert from_fraction(-(Fraction(10) ** 400)) == Interval(-INF, -MAX)
    assert from_fraction(Fraction(1, 10**400)) == Interval(0.0, 5e-324)
    for _ in range(3000):
        q = Fraction(rng.randint(-(10**20), 10**20), rng.randint(1, 10**20)) * Fraction(10) ** rng.randint(-330, 300)
        box = from_fraction(q)
        assert box.lo <= q <= box.hi
        assert box.lo == floor_float(q) and box.hi == ceil_float(q)
        assert box.is_point == (Fraction(float(q)) == q if abs(q) < Fraction(MAX) else False)


def test_pi_enclosure():
    assert PI.lo == math.pi and PI.hi == math.nextafter(math.pi, INF)
    assert PI.lo < mpmath.pi < PI.hi
    assert HALF_PI.lo < mpmath.pi / 2 < HALF_PI.hi


# ---------------------------------------------------------------- outward rounding of + - * /


def test_decimal_literals_are_enclosed_rigorously():
    s = from_fraction(Fraction("0.1")) + from_fraction(Fraction("0.2"))
    assert s.contains(Fraction("0.3"))
    assert not Interval(0.1).contains(Fraction("0.1"))  # the float is not the decimal
    float_sum = Interval(0.1) + Interval(0.2)
    assert float_sum.contains(Fraction(0.1) + Fraction(0.2))  # the exact sum of the two floats
    assert not float_sum.is_point and float_sum.hi == 0.1 + 0.2  # 0.1 + 0.2 rounds up in floats
    assert (from_fraction(Fraction(1, 3)) * 3).contains(1)
    assert (Interval(1) / Interval(3)).contains(Fraction(1, 3))
    assert (Interval(1) / Interval(10)) == from_fraction(Fraction(1, 10))


def test_exact_results_stay_exact():
    assert Interval(1, 2) + Interval(3, 4) == Interval(4, 6)
    assert Interval(1, 2) - Interval(3, 4) == Interval(-3, -1)
    assert Interval(-2, 3) * Interval(4, 5) == Interval(-10, 15)
    assert Interval(0) * Interval(-1e308, 1e308) == Interval(0)
    assert Interval(0) * Interval(1, INF) == Interval(0)
    assert Interval(6) / Interval(3) == Interval(2)
    assert Interval(4, 9).sqrt() == Interval(2, 3)
    assert Interval(0).exp() == Interval(1) and Interval(1).log() == Interval(0)
    assert Interval(0).sin() == Interval(0) and Interval(0).cos() == Interval(1) and Interval(0).atan() == Interval(0)
    assert Interval(1).acos() == Interval(0) and Interval(0).asin() == Interval(0) and Interval(0).tan() == Interval(0)
    assert atan2(Interval(0), Interval(1, 2)) == Interval(0)


def _exact_corners(a: Interval, b: Interval, f) -> tuple[Fraction, Fraction]:
    values = [f(Fraction(x), Fraction(y)) for x in (a.lo, a.hi) for y in (b.lo, b.hi)]
    return min(values), max(values)


def _check_optimal(result: Interval, lo: Fraction, hi: Fraction, safe: bool) -> None:
    assert result.lo <= lo and hi <= result.hi, (result, lo, hi)
    if safe:  # inside the TwoProduct range the ends are the tightest floats
        assert result.lo == floor_float(lo) and result.hi == ceil_float(hi), (result, lo, hi)
    else:  # otherwise at most one extra ulp
        assert math.nextafter(result.lo, INF) >= floor_float(lo) and math.nextafter(result.hi, -INF) <= ceil_float(hi)


@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_arithmetic_is_sound_and_tight_on_random_intervals(seed):
    rng = random.Random(seed)
    ops = {
        "+": (lambda a, b: a + b, lambda x, y: x + y),
        "-": (lambda a, b: a - b, lambda x, y: x - y),
        "*": (lambda a, b: a * b, lambda x, y: x * y),
        "/": (lambda a, b: a / b, lambda x, y: x / y),
    }
    for _ in range(1500):
        a, b = random_interval(rng), random_interval(rng)
        for name, (op, exact) in ops.items():
            if name == "/" and b.lo <= 0 <= b.hi:
                continue
            result = op(a, b)
            for x in random_points(rng, a, 2):
                for y in random_points(rng, b, 2):
                    assert encloses(result, exact(Fraction(x), Fraction(y))), (name, a, b, x, y, result)
            lo, hi = _exact_corners(a, b, exact)
            safe = all(x == 0 or 2.0**-400 <= abs(x) <= 2.0**400 for x in (a.lo, a.hi, b.lo, b.hi))
            _check_optimal(result, lo, hi, safe and name in "+-*" and all(abs(v) < 2**400 for v in (lo, hi)))


finite = st.floats(allow_nan=False, allow_infinity=False, allow_subnormal=True)


@settings(max_examples=400, deadline=None)
@given(finite, finite, finite, finite)
def test_arithmetic_ends_are_directed_roundings_of_the_exact_result(a, b, c, d):
    x, y = Interval(min(a, b), max(a, b)), Interval(min(c, d), max(c, d))
    cases = [(x + y, lambda p, q: p + q), (x - y, lambda p, q: p - q), (x * y, lambda p, q: p * q)]
    if not y.contains(0):
        cases.append((x / y, lambda p, q: p / q))
    for result, f in cases:
        lo, hi = _exact_corners(x, y, f)
        assert result.lo <= lo and hi <= result.hi
        # never more than one ulp beyond the tightest float
        assert math.nextafter(result.lo, INF) >= floor_float(lo) and math.nextafter(result.hi, -INF) <= ceil_float(hi)


@settings(max_examples=300, deadline=None)
@given(st.floats(min_value=0, allow_nan=False, allow_infinity=False, allow_subnormal=True))
def test_sqrt_ends_are_directed_roundings(x):
    box = Interval(x).sqrt()
    assert Fraction(box.lo) ** 2 <= Fraction(x) <= Fraction(box.hi) ** 2
    if 2.0**-790 < x < 2.0**790:
        # tightest: the next float above lo squares above x, unless lo is exact
        assert box.is_point or (
            Fraction(box.hi) ** 2 > Fraction(x) > Fraction(box.lo) ** 2 and box.hi == math.nextafter(box.lo, INF)
        )


def test_division_by_an_interval_containing_zero():
    with pytest.raises(PartialDomainError) as info:
        Interval(1, 2) / Interval(-1, 1)
    assert not info.value.certain and isinstance(info.value, DomainError)
    with pytest.raises(DomainError) as info:
        Interval(1, 2) / Interval(0)
    assert info.value.certain
    seen: list[str] = []
    assert Interval(1, 2).div(Interval(-1, 1), on_partial=seen.append) == ENTIRE
    assert Interval(1, 2).div(Interval(0, 4), on_partial=seen.append) == Interval(0.25, INF)
    assert Interval(1, 2).div(Interval(-4, 0), on_partial=seen.append) == Interval(-INF, -0.25)
    assert Interval(-2, -1).div(Interval(0, 4), on_partial=seen.append) == Interval(-INF, -0.25)
    assert Interval(0).div(Interval(-1, 1), on_partial=seen.append) == Interval(0)
    assert len(seen) == 5 and all("division by zero" in m for m in seen)
    rng = random.Random(7)
    for _ in range(2000):
        a = random_interval(rng)
        b = Interval(-rng.choice((0, rng.random())), rng.choice((0, rng.random(), 1e-300))).hull(0.0)
        if b == Interval(0):
            continue
        result = a.div(b, on_partial=lambda m: None)
        for x in random_points(rng, a, 2):
            for y in random_points(rng, b, 3):
                if y != 0:
                    assert encloses(result, Fraction(x) / Fraction(y))


def test_unbounded_arithmetic():
    assert Interval(1, INF) + Interval(-INF, 0) == ENTIRE
    assert Interval(1, INF) * Interval(-2, -1) == Interval(-INF, -1)
    assert Interval(1, INF) / Interval(1, INF) == Interval(0, INF)
    assert Interval(1, 2) / Interval(1, INF) == Interval(0, 2)
    assert Interval(MAX) + Interval(MAX) == Interval(MAX, INF)  # overflow: the exact sum is beyond MAX
    assert Interval(MAX) * Interval(-2) == Interval(-INF, -MAX)


# ---------------------------------------------------------------- powers


def test_even_and_odd_integer_powers():
    assert Interval(-2, 3) ** 2 == Interval(0, 9)
    assert Interval(-3, -2) ** 2 == Interval(4, 9)
    assert Interval(-2, 3) ** 3 == Interval(-8, 27)
    assert Interval(-2, 3) ** 4 == Interval(0, 81)
    assert Interval(-2, 3) ** 0 == Interval(1)
    assert Interval(0) ** 0 == Interval(1)  # as the reference evaluator: 0.0 ** 0 == 1
    assert Interval(-2, 3).sqr() == Interval(0, 9)
    seen: list[str] = []
    assert Interval(-1, 2).pow(-2, on_partial=seen.append) == Interval(0.25, INF) and seen
    with pytest.raises(DomainError):
        Interval(0) ** -1
    with pytest.raises(PartialDomainError):
        Interval(-1, 1) ** -1


@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_integer_powers_against_exact_rationals(seed):
    rng = random.Random(100 + seed)
    for _ in range(800):
        a = random_interval(rng, rng.choice(("unit", "negative", "straddle", "dyadic", "point", "decimal", "wide")))
        n = rng.randint(-7, 12)
        if n < 0 and a.contains(0):
            continue
        result = a**n
        for x in random_points(rng, a, 4):
            if n < 0 and x == 0:
                continue
            assert encloses(result, Fraction(x) ** n), (a, n, x, result)
        if n >= 0 and a.is_bounded and a.mig() > 0 and abs(math.log10(a.mag())) * n < 300 and abs(math.log10(a.mig())) * n < 300:
            values = [Fraction(x) ** n for x in (a.lo, a.hi)] + ([Fraction(0)] if a.contains(0) else [])
            lo, hi = min(values), max(values)
            assert result.lo >= floor_float(lo) - abs(floor_float(lo)) * 2.0**-49  # a few ulps of n roundings
            assert result.hi <= ceil_float(hi) + abs(ceil_float(hi)) * 2.0**-49


@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_real_powers_against_mpmath(seed):
    rng = random.Random(200 + seed)
    for _ in range(800):
        base = random_interval(rng, rng.choice(("unit", "straddle", "dyadic", "point", "decimal", "wide", "tiny")))
        exponent = random_interval(rng, rng.choice(("unit", "point", "decimal", "dyadic")))
        seen: list[str] = []
        try:
            result = base.pow(exponent, on_partial=seen.append)
        except DomainError as exc:
            assert exc.certain
            # nowhere defined: every sampled pair is a negative base with a non-integer exponent, or 0 ^ negative
            for x in random_points(rng, base, 3):
                for y in random_points(rng, exponent, 3):
                    assert (x < 0 and not float(y).is_integer()) or (x == 0 and y < 0)
            continue
        for x in random_points(rng, base, 3):
            for y in random_points(rng, exponent, 3):
                if x < 0 and not float(y).is_integer() or x == 0 and y < 0:
                    assert seen, (base, exponent, x, y)
                    continue
                value = mpmath.power(mp(x), mp(y)) if x != 0 else (mpmath.mpf(1) if y == 0 else mpmath.mpf(0))
                if x < 0:
                    value = mpmath.re(value)
                assert encloses(result, value), (base, exponent, x, y, result)
    assert (Interval(2) ** 0.5).width() < 4 * math.ulp(math.sqrt(2)) * (LIBM_ULPS + 1)
    assert Interval(0, 4) ** 0.5 == Interval(0, (Interval(4) ** 0.5).hi)


# ---------------------------------------------------------------- elementary functions


def _mp_function(name):
    return {
        "exp": mpmath.exp,
        "log": mpmath.log,
        "sqrt": mpmath.sqrt,
        "sin": mpmath.sin,
        "cos": mpmath.cos,
        "tan": mpmath.tan,
        "asin": mpmath.asin,
        "acos": mpmath.acos,
        "atan": mpmath.atan,
        "abs": abs,
    }[name]


DOMAINS = {
    "log": lambda x: x > 0,
    "sqrt": lambda x: x >= 0,
    "asin": lambda x: -1 <= x <= 1,
    "acos": lambda x: -1 <= x <= 1,
}
PARTIAL = {"log", "sqrt", "asin", "acos", "tan"}


def apply_unary(name: str, box: Interval, on_partial):
    method = getattr(box, name)
    return method(on_partial=on_partial) if name in PARTIAL else method()


@pytest.mark.parametrize("name", ["exp", "log", "sqrt", "sin", "cos", "tan", "asin", "acos", "atan", "abs"])
@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_unary_functions_enclose_mpmath(name, seed):
    rng = random.Random(hash((name, seed)) & 0xFFFF)
    f = _mp_function(name)
    inside = DOMAINS.get(name, lambda x: True)
    kinds = list(KINDS) + ["near_half_pi"] * 3
    for _ in range(700):
        kind = rng.choice(kinds)
        if kind == "near_half_pi":  # the extrema and poles of the trigonometric functions
            k = rng.randint(-40, 40)
            centre = float(k * mpmath.pi / 2)
            a = centre + rng.randint(-3, 3) * math.ulp(centre or 1.0) * rng.choice((1, 1e3, 1e9))
            b = a + rng.choice((0.0, math.ulp(a or 1.0), 1e-9, 0.1, 1.0, 3.0))
            box = Interval(a, b)
        else:
            box = random_interval(rng, kind)
        if name in ("asin", "acos") and kind not in ("near_half_pi",):
            box = Interval(max(box.lo, -1.5), max(min(box.hi, 1.5), max(box.lo, -1.5)))
        seen: list[str] = []
        try:
            result = apply_unary(name, box, seen.append)
        except DomainError as exc:
            assert exc.certain
            assert not any(inside(x) for x in random_points(rng, box, 4))
            continue
        for x in random_points(rng, box, 5):
            if not inside(x):
                assert seen
                continue
            value = f(mp(x))
            assert encloses(result, value), (name, box, x, result, value)


def test_naive_enclosures_are_caught_by_these_tests():
    """The harness can fail: intervals without outward rounding are caught on random points."""
    rng = random.Random(3)
    caught = 0
    for _ in range(200):
        x = rng.uniform(-3, 3)
        naive = Interval(math.sin(x))
        caught += not encloses(naive, mpmath.sin(mp(x)))
        a, b = Interval(rng.uniform(0, 1)), Interval(rng.uniform(0, 1))
        naive_sum = Interval(a.lo + b.lo)
        caught += not encloses(naive_sum, Fraction(a.lo) + Fraction(b.lo))
    assert caught > 100


def test_domain_errors_are_certain_or_possible():
    for call in (
        lambda: Interval(-2, -1).sqrt(),
        lambda: Interval(-1, 0).log(),
        lambda: Interval(2, 3).asin(),
        lambda: Interval(-3, -2).acos(),
    ):
        with pytest.raises(DomainError) as info:
            call()
        assert info.value.certain and not isinstance(info.value, PartialDomainError)
    for call in (
        lambda: Interval(-1, 4).sqrt(),
        lambda: Interval(0, 1).log(),
        lambda: Interval(0, 2).asin(),
        lambda: Interval(1.5, 1.6).tan(),
    ):
        with pytest.raises(PartialDomainError):
            call()
    seen: list[str] = []
    assert Interval(-1, 4).sqrt(on_partial=seen.append) == Interval(0, 2)
    assert Interval(0, 1).log(on_partial=seen.append).lo == -INF
    assert Interval(0.5, 2).asin(on_partial=seen.append).hi >= mpmath.pi / 2
    assert Interval(1.5, 1.6).tan(on_partial=seen.append) == ENTIRE
    assert len(seen) == 4


def test_sin_and_cos_shapes():
    assert Interval(0, 7).sin() == Interval(-1, 1)
    assert Interval(0, 7).cos() == Interval(-1, 1)
    assert Interval(-INF, 0).sin() == Interval(-1, 1)
    assert Interval(1e300, 1.0000001e300).sin() == Interval(-1, 1)
    small = Interval(0.1, 0.2).sin()
    assert small.width() == pytest.approx(math.sin(0.2) - math.sin(0.1), abs=1e-15)
    assert small.contains(mpmath.sin(0.1)) and small.contains(mpmath.sin(0.2))
    # cos near pi: the minimum -1 is inside [3, 3.3] but not inside [3, 3.1]
    assert Interval(3, 3.3).cos().lo == -1
    near = Interval(3, 3.1).cos()
    assert near.lo > -1 and near.lo == pytest.approx(math.cos(3.1), abs=1e-15)
    at_pi = PI.cos()
    assert at_pi.lo == -1 and at_pi.hi < -1 + 1e-15 and at_pi.contains(mpmath.cos(mpmath.mpf(math.pi)))
    assert Interval(1.5, 1.6).sin().hi == 1 and Interval(4.7, 4.8).sin().lo == -1
    assert Interval(-0.1, 0.1).cos() == Interval(Interval(0.1).cos().lo, 1)
    assert Interval(0.5, 1.0).tan().contains(mpmath.tan(0.75))


def test_atan2_quadrants_and_branch_cut():
    q = {  # box -> where its angles lie
        (Interval(1, 2), Interval(1, 2)): (0, mpmath.pi / 2),
        (Interval(1, 2), Interval(-2, -1)): (mpmath.pi / 2, mpmath.pi),
        (Interval(-2, -1), Interval(-2, -1)): (-mpmath.pi, -mpmath.pi / 2),
        (Interval(-2, -1), Interval(1, 2)): (-mpmath.pi / 2, 0),
    }
    for (y, x), (lo, hi) in q.items():
        box = atan2(y, x)
        assert lo < box.lo and box.hi < hi
        for yc in (y.lo, y.hi):
            for xc in (x.lo, x.hi):
                assert encloses(box, mpmath.atan2(yc, xc))
    assert atan2(Interval(-1, 1), Interval(-2, -1)) == Interval(-PI.hi, PI.hi)  # across the cut
    assert atan2(Interval(-1, 1), Interval(-1, 1)) == Interval(-PI.hi, PI.hi)  # the origin
    touching = atan2(Interval(0, 1), Interval(-2, -1))  # on the cut: -0.0 gives -pi in floats
    assert touching.contains(math.atan2(-0.0, -1.0)) and touching.contains(math.atan2(0.0, -1.0))
    assert atan2(Interval(0), Interval(1, INF)) == Interval(0)
    assert atan2(Interval(-1, 1), Interval(1, 2)).contains(Interval(-math.pi / 4 + 1e-12, math.pi / 4 - 1e-12))
    rng = random.Random(11)
    for _ in range(3000):
        y, x = random_interval(rng), random_interval(rng)
        box = atan2(y, x)
        for yp in random_points(rng, y, 2):
            for xp in random_points(rng, x, 2):
                assert encloses(box, mpmath.atan2(mp(yp), mp(xp))), (y, x, yp, xp, box)
                assert encloses(box, math.atan2(yp, xp)) or box.contains(-math.atan2(yp, xp))


def test_abs_min_max():
    assert abs(Interval(-3, 2)) == Interval(0, 3) and abs(Interval(-3, -2)) == Interval(2, 3)
    assert Interval(1, 5).minimum(Interval(2, 3)) == Interval(1, 3)
    assert Interval(1, 5).maximum(Interval(2, 3)) == Interval(2, 5)


def test_point_results_are_tight():
    """At a float point every function is within a few ulps: exact ops 1 ulp, libm 2 * LIBM_ULPS."""
    rng = random.Random(5)
    for _ in range(500):
        x, y = rng.uniform(0.01, 3), rng.uniform(0.01, 3)
        for box in (Interval(x) + y, Interval(x) * y, Interval(x) / y, Interval(x).sqrt()):
            assert ulps_between(box.lo, box.hi) <= 1
        for box in (
            Interval(x).exp(),
            Interval(x).log(),
            Interval(x).sin(),
            Interval(x).cos(),
            Interval(x).atan(),
            atan2(Interval(y), Interval(x)),
        ):
            assert ulps_between(box.lo, box.hi) <= 2 * LIBM_ULPS + 1


@pytest.mark.parametrize("name", ["exp", "log", "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "pow"])
def test_platform_libm_is_within_the_ulp_budget(name):
    """The widening by LIBM_ULPS assumes libm errors below that; measure them on this platform."""
    rng = random.Random(name)
    worst = 0.0
    for _ in range(3000):
        x = rng.choice((rng.uniform(-1, 1), rng.uniform(-50, 50), 10.0 ** rng.uniform(-20, 20) * rng.choice((-1, 1))))
        y = rng.uniform(-5, 5)
        try:
            if name == "atan2":
                got, true = math.atan2(y, x), mpmath.atan2(y, x)
            elif name == "pow":
                x = abs(x)
                got, true = math.pow(x, y), mpmath.power(mp(x), mp(y))
            elif name in ("log",):
                x = abs(x)
                got, true = math.log(x), mpmath.log(mp(x))
            elif name in ("asin", "acos"):
                x = max(-1.0, min(1.0, x))
                got, true = getattr(math, name)(x), getattr(mpmath, name)(mp(x))
            else:
                got, true = getattr(math, name)(x), getattr(mpmath, name)(mp(x))
        except (OverflowError, ValueError):
            continue
        if got == 0 or not math.isfinite(got):
            continue
        worst = max(worst, float(abs(mp(got) - true) / math.ulp(got)))
    assert worst < LIBM_ULPS - 1, f"libm {name} errs by {worst} ulp here; raise LIBM_ULPS"


# ---------------------------------------------------------------- three-valued comparisons


def test_three_valued_comparisons():
    a, b = Interval(1, 2), Interval(2, 3)
    assert iv.le(a, b) is True and iv.lt(a, b) is None and iv.lt(a, Interval(2.5, 3)) is True
    assert iv.gt(a, b) is False and iv.ge(a, b) is None and iv.ge(b, a) is True
    assert iv.lt(b, a) is False and iv.le(Interval(3, 4), a) is False
    assert iv.eq(Interval(2), Interval(2)) is True and iv.eq(a, Interval(5)) is False and iv.eq(a, b) is None
    assert iv.ne(Interval(2), Interval(2)) is False and iv.ne(a, Interval(5)) is True and iv.ne(a, b) is None
    assert iv.certainly_le(a, b) and not iv.certainly_lt(a, b) and iv.possibly_lt(a, b) and not iv.possibly_gt(a, b)
    assert iv.certainly_ge(b, a) and iv.possibly_ge(a, b) and not iv.certainly_gt(b, a) and iv.possibly_le(b, a) is True
    assert iv.certainly(True) and not iv.certainly(None) and iv.possibly(None) and not iv.possibly(False)
    assert iv.and3(True, None) is None and iv.and3(None, False) is False and iv.or3(None, True) is True
    assert iv.not3(None) is None and iv.not3(True) is False
    # soundness on random boxes: a definite answer holds at every sampled pair of points
    rng = random.Random(9)
    for _ in range(2000):
        x, y = random_interval(rng), random_interval(rng)
        for op, f in (
            (iv.lt, lambda p, q: p < q),
            (iv.le, lambda p, q: p <= q),
            (iv.eq, lambda p, q: p == q),
            (iv.ne, lambda p, q: p != q),
        ):
            verdict = op(x, y)
            if verdict is None:
                continue
            for p in random_points(rng, x, 2):
                for q in random_points(rng, y, 2):
                    assert f(p, q) == verdict


# ---------------------------------------------------------------- the IR walker


class Undefined(Exception):
    pass


class TooBig(Exception):
    """A point the reference cannot evaluate in reasonable time (trigonometry of a huge number)."""


def mp_eval(e: ir.Expr, env: dict, consts: dict | None = None):
    """An independent high-precision reference: the reals, with evaluate.py's domain rules."""
    op = e.op
    if op is Op.NUM:
        return mp(e.payload)
    if op is Op.BOOL:
        return bool(e.payload)
    if op is Op.PI:
        return +mpmath.pi
    if op is Op.VAR:
        return env[e.payload]
    if op is Op.CONST:
        return consts[e.payload]
    if op is Op.AND:
        return bool(mp_eval(e.args[0], env, consts)) and bool(mp_eval(e.args[1], env, consts))
    if op is Op.OR:
        return bool(mp_eval(e.args[0], env, consts)) or bool(mp_eval(e.args[1], env, consts))
    if op is Op.IMPLIES:
        return (not mp_eval(e.args[0], env, consts)) or bool(mp_eval(e.args[1], env, consts))
    if op is Op.NOT:
        return not mp_eval(e.args[0], env, consts)
    if op is Op.ITE:
        return mp_eval(e.args[1], env, consts) if mp_eval(e.args[0], env, consts) else mp_eval(e.args[2], env, consts)
    a = [mp_eval(x, env, consts) for x in e.args]
    if op is Op.DIV and a[1] == 0:
        raise Undefined
    if op is Op.POW:
        base, k = a
        if base < 0 and k != mpmath.floor(k) or base == 0 and k < 0:
            raise Undefined
        if base == 0:
            return mpmath.mpf(1) if k == 0 else mpmath.mpf(0)
        if abs(k) > 10**4:
            raise TooBig
        return base ** int(k) if k == mpmath.floor(k) else mpmath.power(base, k)
    if op in (Op.SIN, Op.COS, Op.TAN) and abs(a[0]) > 1e30:
        raise TooBig
    if op in (Op.SQRT,) and a[0] < 0 or op is Op.LOG and a[0] <= 0 or op in (Op.ASIN, Op.ACOS) and abs(a[0]) > 1:
        raise Undefined
    table = {
        Op.ADD: lambda x, y: x + y,
        Op.SUB: lambda x, y: x - y,
        Op.MUL: lambda x, y: x * y,
        Op.DIV: lambda x, y: x / y,
        Op.NEG: lambda x: -x,
        Op.SIN: mpmath.sin,
        Op.COS: mpmath.cos,
        Op.TAN: mpmath.tan,
        Op.ASIN: mpmath.asin,
        Op.ACOS: mpmath.acos,
        Op.ATAN: mpmath.atan,
        Op.ATAN2: mpmath.atan2,
        Op.SQRT: mpmath.sqrt,
        Op.EXP: mpmath.exp,
        Op.LOG: mpmath.log,
        Op.ABS: abs,
        Op.MIN: min,
        Op.MAX: max,
        Op.LT: lambda x, y: x < y,
        Op.LE: lambda x, y: x <= y,
        Op.GT: lambda x, y: x > y,
        Op.GE: lambda x, y: x >= y,
        Op.EQ: lambda x, y: x == y,
        Op.NE: lambda x, y: x != y,
    }
    return table[op](*a)


def test_the_brief_expression_against_a_dense_sample():
    system = hybridlang.loads("system S\nvar x = 1\nlet e = sin(x) * x^2 - exp(-x)\n").system
    expr = system.inline(system.lets["e"].expr)
    for lo, hi in ((0.5, 2.0), (-3.0, -1.0), (1.0, 1.001), (-0.25, 0.25), (2.0, 2.0)):
        box = Interval(lo, hi)
        result = evaluate_interval(expr, variables={"x": box})
        samples = [lo + (hi - lo) * i / 2000 for i in range(2001)]
        values = [mp_eval(expr, {"x": mp(x)}) for x in samples]
        for x, v in zip(samples, values, strict=True):
            assert encloses(result, v), (box, x, v, result)
            assert result.lo - 1e-12 <= evaluate(expr, variables={"x": x}) <= result.hi + 1e-12
        spread = float(max(values) - min(values))
        assert result.width() <= 1.5 * spread + 1e-12, (box, result, spread)  # natural extension: some dependency loss
    # a narrow box is enclosed nearly exactly (no dependency blow-up on a monotone piece)
    narrow = evaluate_interval(expr, variables={"x": Interval(1.0, 1.001)})
    truth = [mp_eval(expr, {"x": mp(x)}) for x in (1.0, 1.001)]
    assert narrow.width() <= float(truth[1] - truth[0]) * 1.01


def _interval_of(src: str, **boxes):
    system = hybridlang.loads("system S\n" + "".join(f"var {n} = 0\n" for n in boxes) + f"let e = {src}\n").system
    expr = system.inline(system.lets["e"].expr)
    return expr, system


def _ev(src: str, possible_failures=None, **boxes):
    expr, _ = _interval_of(src, **boxes)
    return evaluate_interval(expr, variables=boxes, possible_failures=possible_failures)


def test_boolean_expressions_are_three_valued():
    assert _ev("x > 0 and sqrt(x) > 1", x=Interval(2, 5)) is True
    assert _ev("x > 0 and sqrt(x) > 1", x=Interval(-3, -1)) is False  # short circuit: no sqrt of negatives
    with pytest.raises(PartialDomainError):
        _ev("x > 0 and sqrt(x) > 1", x=Interval(-1, 4))
    seen: list[str] = []
    assert _ev("x > 0 and sqrt(x) > 1", possible_failures=seen, x=Interval(-1, 4)) is None and seen
    assert _ev("x < 1 or x > 3", x=Interval(0, 0.5)) is True
    assert _ev("x < 1 or x > 3", x=Interval(1.5, 2.5)) is False
    assert _ev("x < 1 or x > 3", x=Interval(0, 2)) is None
    assert _ev("x > 5 implies sqrt(x - 5) > 0", x=Interval(0, 4)) is True
    assert _ev("not (x >= 1)", x=Interval(0, 0.5)) is True
    assert _ev("x == 2", x=Interval(2)) is True and _ev("x != 2", x=Interval(3, 4)) is True
    assert _ev("if x > 0 then x > 1 else x < -1", x=Interval(2, 3)) is True
    assert _ev("if x > 0 then x > 1 else x < -1", x=Interval(-1, 3)) is None
    assert _ev("if x > 0 then x >= -5 else x < 9", x=Interval(-1, 3)) is True


@pytest.mark.parametrize(
    ("src", "value", "evaluates_right", "skips_right"),
    [
        ("x < 1 and sqrt(y) > 0", False, "x < 5", "x > 5"),
        ("x < 1 or sqrt(y) > 0", True, "x > 5", "x < 5"),
        ("x < 1 implies sqrt(y) > 0", True, "x < 5", "x > 5"),
    ],
)
def test_a_certain_failure_under_an_unknown_condition_is_only_possible(src, value, evaluates_right, skips_right):
    boxes = {"x": Interval(0, 2), "y": Interval(-2, -1)}  # x < 1 is unknown; sqrt(y) always fails
    with pytest.raises(PartialDomainError) as info:
        _ev(src, **boxes)
    assert not info.value.certain
    seen: list[str] = []
    assert _ev(src, possible_failures=seen, **boxes) is value and "sqrt" in seen[0]
    # where the condition is decided, the failure is certain or absent
    with pytest.raises(DomainError) as info:
        _ev(src.replace("x < 1", evaluates_right), **boxes)
    assert info.value.certain
    assert _ev(src.replace("x < 1", skips_right), **boxes) is value


def test_if_then_else_hulls_unknown_branches_and_reports_failures():
    assert _ev("if x > 0 then sqrt(x) else 0", x=Interval(1, 4)) == Interval(1, 2)
    assert _ev("if x > 0 then sqrt(x) else 0", x=Interval(-4, -1)) == Interval(0)  # the sqrt is never taken
    seen: list[str] = []
    assert _ev("if x > 0 then sqrt(x) else -1", possible_failures=seen, x=Interval(-1, 4)) == Interval(-1, 2)
    assert seen
    seen = []
    assert _ev("if y > 0 then sqrt(x) else 3", possible_failures=seen, x=Interval(-2, -1), y=Interval(-1, 1)) == Interval(3)
    assert seen and "sqrt" in seen[0]
    with pytest.raises(DomainError) as info:
        _ev("if y > 0 then sqrt(x) else log(x)", x=Interval(-2, -1), y=Interval(-1, 1))
    assert info.value.certain
    with pytest.raises(DomainError) as info:
        _ev("sqrt(x) + 1", x=Interval(-2, -1))
    assert info.value.certain


def test_walker_details():
    assert _ev("x * x", x=Interval(-1, 2)) == Interval(0, 4)  # the same subexpression twice is a square
    assert _ev("x * y", x=Interval(-1, 2), y=Interval(-1, 2)) == Interval(-2, 4)
    assert _ev("x ^ 2 + 2 ^ -1", x=Interval(-1, 2)) == Interval(0.5, 4.5)
    assert _ev("pi", x=Interval(0)) == PI
    assert _ev("0.1", x=Interval(0)) == from_fraction(Fraction(1, 10))
    expr, _ = _interval_of("time * 2 + x", x=Interval(0))
    assert evaluate_interval(expr, variables={"x": 1.0}, time=Interval(0, 3)) == Interval(1, 7)
    with pytest.raises(InternalError):
        evaluate_interval(expr, variables={"x": Interval(1)})  # no time given
    spec = "system S\nvar x = 0\nautomaton A { initial mode On { flow { x' = 1 } }; mode Off { } }\nlet e = A.On and x >= 0\n"
    system = hybridlang.loads(spec).system
    e = system.lets["e"].expr
    assert evaluate_interval(e, variables={"x": Interval(0, 1)}, modes={"A": "On"}) is True
    assert evaluate_interval(e, variables={"x": Interval(0, 1)}, modes={"A": "Off"}) is False
    assert evaluate_interval(e, variables={"x": Interval(0, 1)}, modes={"A": {"On", "Off"}}) is None
    assert evaluate_interval(e, variables={"x": Interval(0, 1)}, modes={"A": {"On"}}) is True


def _random_expr(rng: random.Random, depth: int, names: list[str]) -> ir.Expr:
    if depth == 0 or rng.random() < 0.25:
        r = rng.random()
        if r < 0.55:
            return ir.var(rng.choice(names))
        if r < 0.65:
            return ir.PI
        return ir.num(Fraction(rng.randint(-30, 30), rng.choice((1, 2, 3, 10, 7))))
    kind = rng.random()
    sub = lambda: _random_expr(rng, depth - 1, names)  # noqa: E731
    if kind < 0.4:
        op = rng.choice((Op.ADD, Op.SUB, Op.MUL, Op.DIV, Op.MIN, Op.MAX, Op.ATAN2))
        return ir.apply(op, sub(), sub())
    if kind < 0.5:
        exponent = rng.choice((ir.num(rng.randint(-3, 4)), ir.num(Fraction(rng.randint(1, 5), 2)), sub()))
        return ir.apply(Op.POW, sub(), exponent)
    if kind < 0.85:
        op = rng.choice((Op.NEG, Op.SIN, Op.COS, Op.TAN, Op.ASIN, Op.ACOS, Op.ATAN, Op.SQRT, Op.EXP, Op.LOG, Op.ABS))
        return ir.apply(op, sub())
    return ir.apply(Op.ITE, _random_condition(rng, depth - 1, names), sub(), sub())


def _random_condition(rng: random.Random, depth: int, names: list[str]) -> ir.Expr:
    sub = lambda: _random_expr(rng, depth, names)  # noqa: E731
    r = rng.random()
    if depth == 0 or r < 0.5:
        return ir.apply(rng.choice((Op.LT, Op.LE, Op.GT, Op.GE, Op.EQ, Op.NE)), sub(), sub())
    if r < 0.6:
        return ir.apply(Op.NOT, _random_condition(rng, depth - 1, names))
    op = rng.choice((Op.AND, Op.OR, Op.IMPLIES))
    return ir.apply(op, _random_condition(rng, depth - 1, names), _random_condition(rng, depth - 1, names))


@pytest.mark.parametrize("seed", range(6))
def test_random_expressions_are_enclosed_and_failures_are_reported(seed):
    rng = random.Random(1000 + seed)
    names = ["x", "y"]
    checked = 0
    for i in range(200):
        expr = _random_expr(rng, 3, names) if i % 4 else _random_condition(rng, 3, names)
        boxes = {
            n: random_interval(rng, rng.choice(("unit", "dyadic", "point", "decimal", "straddle", "negative"))) for n in names
        }
        points = [{n: rng.choice(random_points(rng, boxes[n], 3)) for n in names} for _ in range(12)]
        points.append({n: boxes[n].lo for n in names})
        points.append({n: boxes[n].hi for n in names})
        seen: list[str] = []
        try:
            result = evaluate_interval(expr, variables=boxes, possible_failures=seen)
        except DomainError as exc:
            assert exc.certain
            for p in points:  # a certain failure fails everywhere on the box
                with pytest.raises((Undefined, TooBig)):
                    mp_eval(expr, {n: mp(v) for n, v in p.items()})
            continue
        for p in points:
            try:
                value = mp_eval(expr, {n: mp(v) for n, v in p.items()})
            except TooBig:
                continue
            except Undefined:
                assert seen, (expr, boxes, p)  # an undefined point must have been reported
                continue
            if isinstance(value, bool):
                assert result is None or result is value, (expr, boxes, p, result, value)
            else:
                assert encloses(result, value), (expr, boxes, p, result, value)
            checked += 1
    assert checked > 500


def test_walker_agrees_with_the_float_evaluator_on_points():
    system = hybridlang.loads(
        "system S\nvar x = 0.7\nvar y = -1.2\nlet s = atan2(y, x) + min(x, y) - max(x, 0.1) * abs(y)\n"
        "let w = if x > 0 then sqrt(x) else -x\nlet z = exp(-x ^ 2) + log(1 + x ^ 2) - w + tan(0.1 * y) + acos(0.3) - 2 ^ -1\n"
    ).system
    rng = random.Random(4)
    for name in ("s", "w", "z"):
        expr = system.inline(system.lets[name].expr)
        for _ in range(200):
            x, y = rng.uniform(-2, 2), rng.uniform(-2, 2)
            try:
                ref = evaluate(expr, variables={"x": x, "y": y})
            except EvaluationError:
                continue
            box = evaluate_interval(expr, variables={"x": Interval(x), "y": Interval(y)})
            assert box.width() < 1e-13
            assert box.lo - 1e-13 <= ref <= box.hi + 1e-13


# ---------------------------------------------------------------- constants


def test_constant_enclosures_come_from_the_defining_expressions():
    spec = (
        "system S\nconst a = 0.1\nconst b = pi / 180\nconst c = 3 * a - 0.3\nconst d = sqrt(c)\n"
        "const e = 2 ^ 0.5\nconst f = a * b + e\nconst g = 1 / 3\nparam k = 0.3 in [0.1, a + 0.4]\nvar x = 0\n"
    )
    system = hybridlang.loads(spec).system
    consts = constant_enclosures(system)
    assert list(consts) == list(system.constants)  # declaration order
    assert consts["a"] == from_fraction(Fraction(1, 10)) and consts["a"] != Interval(0.1)  # not the float
    assert encloses(consts["b"], mpmath.pi / 180) and consts["b"].width() <= 3 * math.ulp(math.pi / 180)
    assert consts["c"] == Interval(0) and consts["d"] == Interval(0)  # exact: 3 * 1/10 - 3/10 = 0
    assert encloses(consts["e"], mpmath.sqrt(2))
    assert encloses(consts["f"], mpmath.mpf(1) / 10 * mpmath.pi / 180 + mpmath.sqrt(2))
    assert consts["g"] == from_fraction(Fraction(1, 3))
    for name, c in system.constants.items():  # the compiler's float values are inside (up to its rounding)
        if name != "d":
            assert consts[name].lo - 1e-15 <= c.value.value <= consts[name].hi + 1e-15
    # ... but not always: in floats sqrt(3 * 0.1 - 0.3) = sqrt(5.6e-17) = 7.5e-9, the real value is 0
    assert system.constants["d"].value.value > 1e-9 and not consts["d"].contains(system.constants["d"].value.value)
    k = system.parameters["k"]
    box = iv.range_enclosure(k.range, consts)
    assert box.contains(Fraction(1, 10)) and box.contains(Fraction(1, 2)) and box.width() < 0.4 + 1e-15
    assert iv.value_enclosure(k.nominal, consts) == from_fraction(Fraction(3, 10))


def test_a_constant_whose_real_value_does_not_exist():
    system = hybridlang.loads("system S\nconst z = log(0.1 + 0.2 - 0.3)\nvar x = 0\n").system
    assert math.isfinite(system.constants["z"].value.value)  # the float value exists
    with pytest.raises(DomainError):
        constant_enclosures(system)  # the real one does not: log(0)
    system = hybridlang.loads("system S\nconst h = sqrt(pi - 3.14159265358979)\nvar x = 0\n").system
    assert encloses(constant_enclosures(system)["h"], mpmath.sqrt(mpmath.pi - mpmath.mpf("3.14159265358979")))
