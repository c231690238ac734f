"""Directed rounding of one float: the bounds every interval operation is built from.

``+ - * /`` and ``sqrt`` are correctly rounded in IEEE 754 binary64, so the exact result lies
between the neighbours of the computed float; the functions here find the *sign* of the rounding
error exactly (TwoSum for sums, Dekker's TwoProduct for products, quotients and square roots) and
move a result by one ulp only when the error points the way asked (``down`` for a lower bound).
Outside the range where TwoProduct is exact (magnitudes beyond 2**+-400) they move by one ulp
regardless, which is always sound. The libm functions are not correctly rounded, so their
results are widened by ``LIBM_ULPS`` ulps, except at the points where they are exact by
definition. ``interval.core`` states the whole rounding policy.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Mapping
from fractions import Fraction
from numbers import Rational

LIBM_ULPS = 4  # ulps added on each side of a libm result (see interval.core's docstring)

_INF = math.inf
_MAX = sys.float_info.max
_SPLIT = 134217729.0  # 2**27 + 1, Veltkamp's splitting constant for binary64
_SAFE_LO = 2.0**-400  # TwoProduct is exact (no overflow, no underflow) for factors in this range
_SAFE_HI = 2.0**400
_HALF_PI_LO = math.pi / 2  # math.pi < pi < its successor; halving is exact
_HALF_PI_HI = math.nextafter(math.pi, _INF) / 2

# arguments where a libm function is exact by definition: sin(0) = tan(0) = asin(0) = atan(0) = 0, ...
EXACT_ZERO = {0.0: 0.0}
LOG_EXACT = {1.0: 0.0}
ACOS_EXACT = {1.0: 0.0}


# ---------------------------------------------------------------- the arithmetic


def next_down(x: float) -> float:
    return math.nextafter(x, -_INF)


def next_up(x: float) -> float:
    return math.nextafter(x, _INF)


def _round(r: float, sign: int, down: bool) -> float:
    """A bound on the exact value ``r + e`` where ``sign`` is the sign of the error ``e``."""
    if down:
        return next_down(r) if sign < 0 else r
    return next_up(r) if sign > 0 else r


def _safe(x: float) -> bool:
    return _SAFE_LO <= abs(x) <= _SAFE_HI


def _product_error(a: float, b: float, p: float) -> float:
    """``a * b - p`` exactly, for ``p = fl(a * b)`` and ``a``, ``b`` in the safe range (Dekker)."""
    c = _SPLIT * a
    ah = c - (c - a)
    al = a - ah
    c = _SPLIT * b
    bh = c - (c - b)
    bl = b - bh
    return ((ah * bh - p) + ah * bl + al * bh) + al * bl


def add_bound(a: float, b: float, down: bool) -> float:
    """A lower (``down``) or upper bound of ``a + b``; infinite ends are limits, never inf - inf."""
    s = a + b
    if a in (_INF, -_INF) or b in (_INF, -_INF):
        return s
    if s in (_INF, -_INF):  # overflow of finite operands: the exact sum is beyond +-MAX
        return next_down(s) if down else next_up(s)
    bb = s - a
    err = (a - (s - bb)) + (b - bb)  # TwoSum: a + b == s + err exactly
    if not math.isfinite(err):
        return next_down(s) if down else next_up(s)
    return _round(s, (err > 0) - (err < 0), down)


def mul_bound(a: float, b: float, down: bool) -> float:
    """A bound of ``a * b``, with ``0 * inf = 0`` (an exact zero times an unbounded limit)."""
    if a == 0.0 or b == 0.0:
        return 0.0
    p = a * b
    if a in (_INF, -_INF) or b in (_INF, -_INF):
        return p
    if p in (_INF, -_INF):
        return next_down(p) if down else next_up(p)
    if _safe(a) and _safe(b):
        e = _product_error(a, b, p)
        return _round(p, (e > 0) - (e < 0), down)
    return next_down(p) if down else next_up(p)


def div_bound(a: float, b: float, down: bool) -> float:
    """A bound of ``a / b`` for ``b != 0``, not both infinite; ``finite / inf = 0``."""
    if a == 0.0:
        return 0.0
    if b in (_INF, -_INF):
        return 0.0
    q = a / b
    if a in (_INF, -_INF):
        return q
    if q in (_INF, -_INF):
        return next_down(q) if down else next_up(q)
    if _safe(q) and _safe(b):
        p = q * b
        e = _product_error(q, b, p)
        d = a - p  # exact (Sterbenz): p is within a few ulps of a
        r = (d > e) - (d < e)  # sign of a - q * b, exactly
        return _round(q, r if b > 0 else -r, down)
    return next_down(q) if down else next_up(q)


def sqrt_bound(x: float, down: bool) -> float:
    """A bound of sqrt(x) for x >= 0."""
    s = math.sqrt(x)
    if x == 0.0 or x == _INF:
        return s
    if _safe(s):
        p = s * s
        e = _product_error(s, s, p)
        d = x - p  # exact (Sterbenz)
        return _round(s, (d > e) - (d < e), down)
    return next_down(s) if down else next_up(s)


def pow_bound(a: float, n: int, down: bool) -> float:
    """A bound of ``a ** n`` for ``a >= 0`` and ``n >= 0`` (binary powering, rounding one way)."""
    result = 1.0
    base = a
    while n:
        if n & 1:
            result = max(0.0, mul_bound(result, base, down))
        n >>= 1
        if n:
            base = max(0.0, mul_bound(base, base, down))
    return result


def rational_bounds(q: Rational | float) -> tuple[float, float]:
    """The tightest floats ``lo <= q <= hi`` around an exact rational (a float is one)."""
    q = Fraction(q)
    try:
        f = float(q)
    except OverflowError:
        return (_MAX, _INF) if q > 0 else (-_INF, -_MAX)
    if f == q:
        return f, f
    if f < q:
        hi = next_up(f)
        while hi < q:  # only if float() were not correctly rounded
            hi = next_up(hi)
        return f, hi
    lo = next_down(f)
    while lo > q:
        lo = next_down(lo)
    return lo, f


# ---------------------------------------------------------------- the libm functions


def widen_down(x: float) -> float:
    for _ in range(LIBM_ULPS):
        x = math.nextafter(x, -_INF)
    return x


def widen_up(x: float) -> float:
    for _ in range(LIBM_ULPS):
        x = math.nextafter(x, _INF)
    return x


def libm_down(f: Callable[[float], float], x: float, exact: Mapping[float, float]) -> float:
    r = exact.get(x)
    return r if r is not None else widen_down(f(x))


def libm_up(f: Callable[[float], float], x: float, exact: Mapping[float, float]) -> float:
    r = exact.get(x)
    return r if r is not None else widen_up(f(x))


_EXP_EXACT = {0.0: 1.0, -_INF: 0.0}  # exp's exact values at floats (-0.0 finds 0.0's; NaN none)


def _exp(x: float, overflow: float) -> float:
    """math.exp, or ``overflow`` where the exact value is beyond the largest float."""
    try:
        return math.exp(x)
    except OverflowError:
        return overflow


def exp_down(x: float) -> float:
    r = _EXP_EXACT.get(x)
    return r if r is not None else max(0.0, widen_down(_exp(x, _MAX)))


def exp_up(x: float) -> float:
    r = _EXP_EXACT.get(x)
    return r if r is not None else widen_up(_exp(x, _INF))  # widen_up(inf) is inf


def half_pi_multiples(a: float, b: float) -> tuple[int, int]:
    """Integers ``m_lo..m_hi``: every m with ``m * pi/2`` possibly in ``[a, b]`` (finite a, b)."""
    t_lo = min(div_bound(a, _HALF_PI_LO, True), div_bound(a, _HALF_PI_HI, True))
    t_hi = max(div_bound(b, _HALF_PI_LO, False), div_bound(b, _HALF_PI_HI, False))
    return math.ceil(t_lo), math.floor(t_hi)


def pow_corner(x: float, y: float, down: bool) -> float:
    """A bound of ``x ^ y`` (or its limit) for ``x >= 0``; ``0 ^ -1`` is the limit inf."""
    if y == 0.0 or x == 1.0:
        return 1.0
    if x == 0.0:
        return 0.0 if y > 0.0 else _INF
    if x == _INF:
        return _INF if y > 0.0 else 0.0
    try:
        v = math.pow(x, y)  # libm pow; exact limits for infinite y
    except OverflowError:
        return _MAX if down else _INF
    if y in (_INF, -_INF):
        return v
    return max(0.0, widen_down(v)) if down else widen_up(v)
