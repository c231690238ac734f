"""Interval arithmetic with outward rounding: the numeric ground of the sound checker.

An ``Interval`` ``[lo, hi]`` stands for the set of *real* numbers ``lo <= x <= hi``; either end
may be infinite (the set is then unbounded; infinities themselves are not members). An empty
interval is never a value: construction refuses it and ``intersect`` returns ``None``.

Every operation returns an interval that contains the exact real result for every choice of
real arguments in the argument intervals. The rounding policy that makes this true:

* ``+ - * /`` and ``sqrt`` are correctly rounded in IEEE 754 binary64 (round to nearest), so the
  exact result lies between the neighbours of the computed float. We go further and find the
  *sign* of the rounding error exactly (TwoSum for sums, Dekker's TwoProduct for products,
  quotients and square roots), and move an end by one ulp only when the error points outward.
  Results that are exact stay exact: ``[1, 2] + [3, 4] == [4, 6]``, ``[-2, 3] ** 2 == [0, 9]``,
  ``sqrt([4, 9]) == [2, 3]``, ``0 * x == 0``. Outside the range where TwoProduct is exact
  (magnitudes beyond 2**+-400) we widen by one ulp on both sides, which is always sound.
* The libm functions behind ``math.exp, log, sin, cos, tan, asin, acos, atan, atan2, pow`` are not
  guaranteed to be correctly rounded (glibc documents errors of up to 1-2 ulp, other platforms
  differ), so their results are widened by ``LIBM_ULPS`` (4) ulps on each side. Points where the
  libm result is exact by definition stay exact: ``exp(0) = 1, log(1) = 0, sin(0) = tan(0) =
  asin(0) = atan(0) = 0, cos(0) = 1, acos(1) = 0, atan2(0, x > 0) = 0``. Results are clamped to
  the function's range (``[-1, 1]`` for sin and cos, ``exp >= 0``, enclosures of ``+-pi/2``...).
  ``tests/test_interval.py`` checks the libm budget against mpmath on this platform.
* ``sin``/``cos``/``tan`` find the extrema (and poles) inside the argument by locating the
  multiples of ``pi/2`` with an enclosure of pi; a multiple that might lie inside counts as
  inside. Arguments spanning a full period (or so huge that the enclosure of ``x / (pi/2)``
  straddles more than three integers) give ``[-1, 1]``.
* ``from_fraction`` encloses an exact rational by comparing ``Fraction(float(q))`` with ``q``:
  ``Fraction(1, 10)`` gives ``[prev(0.1), 0.1]`` because the float 0.1 is above 1/10.
  ``PI`` is ``[math.pi, next(math.pi)]`` (``math.pi`` is below pi).

This assumes CPython floats are IEEE binary64 with round-to-nearest and no double rounding (true
on every SSE2 / ARM64 platform); the tests would fail otherwise.

Domains. An operation whose argument lies entirely outside its domain (``sqrt([-2, -1])``,
``log([-1, 0])``, ``[1, 2] / [0, 0]``, ``asin([2, 3])``) raises ``DomainError``: the expression
has no real value anywhere on the box. An argument *partly* outside the domain (``sqrt([-1,
4])``, a divisor interval containing 0, ``tan`` over a possible pole, ``0 ^ y`` with ``y``
possibly negative, a negative base with a non-integer exponent) is a *possible run-time failure*.
Each such operation takes ``on_partial``: if it is ``None`` (the default, and the behaviour of
the operators ``/`` and ``**``) a ``PartialDomainError`` is raised; otherwise ``on_partial`` is
called with a message and the result is computed over the part of the argument inside the domain
(``sqrt([-1, 4]) = [0, 2]``; ``[1, 2] / [0, 4] = [0.25, inf]``; ``[1, 2] / [-1, 1]`` is the
whole line). ``PartialDomainError`` is a subclass of ``DomainError`` (``.certain`` is False),
so ``except DomainError`` sees both. The checker must turn either into ``unknown``.

Boolean results are three-valued: ``True`` (holds at every point of the box), ``False`` (fails at
every point), ``None`` (unknown).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Collection, Mapping
from fractions import Fraction
from numbers import Rational

from ...errors import InternalError
from ...ir.kleene import and3, not3, or3
from ...ir.nodes import Expr, Op, Type

__all__ = [
    "DomainError",
    "EmptyIntervalError",
    "ENTIRE",
    "HALF_PI",
    "Interval",
    "LIBM_ULPS",
    "PI",
    "PartialDomainError",
    "and3",
    "atan2",
    "certainly",
    "certainly_ge",
    "certainly_gt",
    "certainly_le",
    "certainly_lt",
    "constant_enclosures",
    "eq",
    "evaluate_interval",
    "from_fraction",
    "ge",
    "gt",
    "hull",
    "le",
    "lt",
    "ne",
    "not3",
    "or3",
    "possibly",
    "possibly_ge",
    "possibly_gt",
    "possibly_le",
    "possibly_lt",
    "range_enclosure",
    "value_enclosure",
]

LIBM_ULPS = 4  # ulps added on each side of a libm result (see the module docstring)

_INF = math.inf
_MAX = sys.float_info.max
_SPLIT = 134217729.0  # 2**27 + 1, Veltkamp's splitting constant for binary64
_SAFE_LO = 2.0**-400  # TwoProduct is exact (no overflow, no underflow) for factors in this range
_SAFE_HI = 2.0**400


class EmptyIntervalError(ValueError):
    """An interval was requested with lo > hi, a NaN end, or an end that admits no real number."""


class DomainError(ArithmeticError):
    """The operation has no real value anywhere on the argument box (``certain`` is True)."""

    certain = True


class PartialDomainError(DomainError):
    """The operation has no real value on part of the argument box: a possible run-time failure."""

    certain = False


OnPartial = Callable[[str], None] | None


def _partial(on_partial: OnPartial, message: str) -> None:
    if on_partial is None:
        raise PartialDomainError(message)
    on_partial(message)


def _ignore(message: str) -> None:
    pass


# ---------------------------------------------------------------- directed rounding of one float


def _dn(x: float) -> float:
    return math.nextafter(x, -_INF)


def _up(x: float) -> float:
    return math.nextafter(x, _INF)


def _widen_dn(x: float) -> float:
    for _ in range(LIBM_ULPS):
        x = math.nextafter(x, -_INF)
    return x


def _widen_up(x: float) -> float:
    for _ in range(LIBM_ULPS):
        x = math.nextafter(x, _INF)
    return x


def _round(r: float, sign: int, down: bool) -> float:
    """A bound on the exact value ``r + e`` where ``sign`` is the sign of the error ``e``."""
    if down:
        return _dn(r) if sign < 0 else r
    return _up(r) if sign > 0 else r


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


def _add(a: float, b: float, down: bool) -> float:
    """A lower (``down``) or upper bound of ``a + b``; infinite ends are limits, never inf - inf."""
    s = a + b
    if a in (_INF, -_INF) or b in (_INF, -_INF):
        return s
    if s in (_INF, -_INF):  # overflow of finite operands: the exact sum is beyond +-MAX
        return _dn(s) if down else _up(s)
    bb = s - a
    err = (a - (s - bb)) + (b - bb)  # TwoSum: a + b == s + err exactly
    if not math.isfinite(err):
        return _dn(s) if down else _up(s)
    return _round(s, (err > 0) - (err < 0), down)


def _mul(a: float, b: float, down: bool) -> float:
    """A bound of ``a * b``, with ``0 * inf = 0`` (an exact zero times an unbounded limit)."""
    if a == 0.0 or b == 0.0:
        return 0.0
    p = a * b
    if a in (_INF, -_INF) or b in (_INF, -_INF):
        return p
    if p in (_INF, -_INF):
        return _dn(p) if down else _up(p)
    if _safe(a) and _safe(b):
        e = _product_error(a, b, p)
        return _round(p, (e > 0) - (e < 0), down)
    return _dn(p) if down else _up(p)


def _div(a: float, b: float, down: bool) -> float:
    """A bound of ``a / b`` for ``b != 0``, not both infinite; ``finite / inf = 0``."""
    if a == 0.0:
        return 0.0
    if b in (_INF, -_INF):
        return 0.0
    q = a / b
    if a in (_INF, -_INF):
        return q
    if q in (_INF, -_INF):
        return _dn(q) if down else _up(q)
    if _safe(q) and _safe(b):
        p = q * b
        e = _product_error(q, b, p)
        d = a - p  # exact (Sterbenz): p is within a few ulps of a
        r = (d > e) - (d < e)  # sign of a - q * b, exactly
        return _round(q, r if b > 0 else -r, down)
    return _dn(q) if down else _up(q)


def _sqrt(x: float, down: bool) -> float:
    """A bound of sqrt(x) for x >= 0."""
    s = math.sqrt(x)
    if x == 0.0 or x == _INF:
        return s
    if _safe(s):
        p = s * s
        e = _product_error(s, s, p)
        d = x - p  # exact (Sterbenz)
        return _round(s, (d > e) - (d < e), down)
    return _dn(s) if down else _up(s)


def _pow_nonneg(a: float, n: int, down: bool) -> float:
    """A bound of ``a ** n`` for ``a >= 0`` and ``n >= 0`` (binary powering, rounding one way)."""
    result = 1.0
    base = a
    while n:
        if n & 1:
            result = max(0.0, _mul(result, base, down))
        n >>= 1
        if n:
            base = max(0.0, _mul(base, base, down))
    return result


def _rational_bounds(q: Rational) -> tuple[float, float]:
    """The tightest floats ``lo <= q <= hi`` around an exact rational."""
    q = Fraction(q)
    try:
        f = float(q)
    except OverflowError:
        return (_MAX, _INF) if q > 0 else (-_INF, -_MAX)
    if f == q:
        return f, f
    if f < q:
        hi = _up(f)
        while hi < q:  # only if float() were not correctly rounded
            hi = _up(hi)
        return f, hi
    lo = _dn(f)
    while lo > q:
        lo = _dn(lo)
    return lo, f


def _libm_dn(f: Callable[[float], float], x: float, exact: Mapping[float, float]) -> float:
    r = exact.get(x)
    return r if r is not None else _widen_dn(f(x))


def _libm_up(f: Callable[[float], float], x: float, exact: Mapping[float, float]) -> float:
    r = exact.get(x)
    return r if r is not None else _widen_up(f(x))


_NO_EXACT: dict[float, float] = {}
_EXACT_ZERO = {0.0: 0.0}


# ---------------------------------------------------------------- the interval


def _make(lo: float, hi: float) -> Interval:
    """Internal constructor: ``lo``, ``hi`` are already sound float bounds."""
    if not lo <= hi or lo == _INF or hi == -_INF:
        raise InternalError(f"interval arithmetic produced an invalid interval [{lo!r}, {hi!r}]")
    out = object.__new__(Interval)
    object.__setattr__(out, "lo", lo + 0.0)  # + 0.0 turns -0.0 into 0.0
    object.__setattr__(out, "hi", hi + 0.0)
    return out


def _end(x: object, down: bool) -> float:
    if isinstance(x, bool):
        raise TypeError("an interval end must be a number, not a bool")
    if isinstance(x, float):
        return x
    if isinstance(x, Rational):
        lo, hi = _rational_bounds(x)
        return lo if down else hi
    raise TypeError(f"an interval end must be a float, int or Fraction, not {type(x).__name__}")


class Interval:
    """The closed set of reals ``[lo, hi]`` (ends may be infinite). Immutable.

    ``Interval(x)`` is the point ``x``; ``Interval(lo, hi)`` the range. Floats are taken as the
    exact numbers they are; ints and Fractions are rounded outward (``Interval(Fraction(1, 10))``
    is the 1-ulp enclosure of 1/10).
    """

    __slots__ = ("lo", "hi")
    lo: float
    hi: float

    def __init__(self, lo: float | Rational, hi: float | Rational | None = None):
        flo = _end(lo, True)
        fhi = _end(lo if hi is None else hi, False)
        if flo != flo or fhi != fhi:
            raise EmptyIntervalError("an interval end is NaN")
        if flo > fhi:
            raise EmptyIntervalError(f"empty interval: {lo!r} > {hi!r}")
        if flo == _INF or fhi == -_INF:
            raise EmptyIntervalError(f"[{flo!r}, {fhi!r}] contains no real number")
        object.__setattr__(self, "lo", flo + 0.0)
        object.__setattr__(self, "hi", fhi + 0.0)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("Interval is immutable")

    def __reduce__(self):
        return (Interval, (self.lo, self.hi))

    # ------------------------------------------------------------ basics

    @classmethod
    def from_fraction(cls, q: Rational) -> Interval:
        """The tightest interval of floats around the exact rational ``q``."""
        return _make(*_rational_bounds(q))

    def __repr__(self) -> str:
        return f"Interval({self.lo!r}, {self.hi!r})"

    def __str__(self) -> str:
        return f"[{self.lo!r}, {self.hi!r}]"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Interval):
            return NotImplemented
        return self.lo == other.lo and self.hi == other.hi

    def __hash__(self) -> int:
        return hash((Interval, self.lo, self.hi))

    def __bool__(self) -> bool:
        raise TypeError("an Interval has no truth value; use the three-valued comparisons (le, lt, ...)")

    def __iter__(self):
        yield self.lo
        yield self.hi

    @property
    def is_point(self) -> bool:
        return self.lo == self.hi

    @property
    def is_bounded(self) -> bool:
        return math.isfinite(self.lo) and math.isfinite(self.hi)

    def width(self) -> float:
        """An upper bound of ``hi - lo`` (inf for an unbounded interval)."""
        return _add(self.hi, -self.lo, False)

    def mid(self) -> float:
        """A finite float inside the interval, near its middle (0 for the whole line)."""
        lo, hi = self.lo, self.hi
        if lo == -_INF and hi == _INF:
            return 0.0
        lo = max(lo, -_MAX)
        hi = min(hi, _MAX)
        return min(max(0.5 * lo + 0.5 * hi, lo), hi)

    def mag(self) -> float:
        """The largest magnitude ``max |x|``."""
        return max(-self.lo, self.hi)

    def mig(self) -> float:
        """The smallest magnitude ``min |x|``."""
        if self.lo > 0:
            return self.lo
        if self.hi < 0:
            return -self.hi
        return 0.0

    def contains(self, x: float | Rational | Interval) -> bool:
        """Whether the real ``x`` (exactly; a Fraction is compared exactly) or interval ``x`` lies inside."""
        if isinstance(x, Interval):
            return self.lo <= x.lo and x.hi <= self.hi
        if isinstance(x, float) and not math.isfinite(x):
            return False
        return self.lo <= x <= self.hi

    def __contains__(self, x: object) -> bool:
        return self.contains(x)  # type: ignore[arg-type]

    def hull(self, *others: Interval | float | Rational) -> Interval:
        return hull(self, *others)

    def intersect(self, other: Interval | float | Rational) -> Interval | None:
        """The common part, or ``None`` if there is none (an empty interval is not a value)."""
        o = _coerce(other)
        lo = max(self.lo, o.lo)
        hi = min(self.hi, o.hi)
        return _make(lo, hi) if lo <= hi else None

    def overlaps(self, other: Interval | float | Rational) -> bool:
        o = _coerce(other)
        return max(self.lo, o.lo) <= min(self.hi, o.hi)

    # ------------------------------------------------------------ arithmetic

    def __neg__(self) -> Interval:
        return _make(-self.hi, -self.lo)

    def __pos__(self) -> Interval:
        return self

    def __add__(self, other: Interval | float | Rational) -> Interval:
        o = _coerce(other)
        return _make(_add(self.lo, o.lo, True), _add(self.hi, o.hi, False))

    __radd__ = __add__

    def __sub__(self, other: Interval | float | Rational) -> Interval:
        o = _coerce(other)
        return _make(_add(self.lo, -o.hi, True), _add(self.hi, -o.lo, False))

    def __rsub__(self, other: float | Rational) -> Interval:
        return _coerce(other) - self

    def __mul__(self, other: Interval | float | Rational) -> Interval:
        o = _coerce(other)
        a, b, c, d = self.lo, self.hi, o.lo, o.hi
        if a >= 0.0 and c >= 0.0:
            return _make(_mul(a, c, True), _mul(b, d, False))
        lo = min(_mul(a, c, True), _mul(a, d, True), _mul(b, c, True), _mul(b, d, True))
        hi = max(_mul(a, c, False), _mul(a, d, False), _mul(b, c, False), _mul(b, d, False))
        return _make(lo, hi)

    __rmul__ = __mul__

    def sqr(self) -> Interval:
        """``x * x`` for the same x (tight: never negative)."""
        return self._pow_int(2, None)

    def _reciprocal_nonzero(self) -> Interval:
        """1 / self for an interval not containing 0."""
        return _make(_div(1.0, self.hi, True), _div(1.0, self.lo, False))

    def div(self, other: Interval | float | Rational, *, on_partial: OnPartial = None) -> Interval:
        """``self / other``. A divisor of exactly 0 raises ``DomainError``; a divisor interval that
        contains 0 is a possible failure (see the module docstring); the result then encloses the
        quotients for the non-zero divisors (often the whole line)."""
        o = _coerce(other)
        if o.lo > 0.0 or o.hi < 0.0:
            a, b, c, d = self.lo, self.hi, o.lo, o.hi
            if math.isfinite(a) and math.isfinite(b) and math.isfinite(c) and math.isfinite(d):
                lo = min(_div(a, c, True), _div(a, d, True), _div(b, c, True), _div(b, d, True))
                hi = max(_div(a, c, False), _div(a, d, False), _div(b, c, False), _div(b, d, False))
                return _make(lo, hi)
            return self * o._reciprocal_nonzero()
        if o.lo == 0.0 and o.hi == 0.0:
            raise DomainError(f"division by zero: {self} / 0")
        _partial(on_partial, f"possible division by zero: {self} / {o}")
        if self.lo == 0.0 and self.hi == 0.0:
            return self
        parts = []
        if o.hi > 0.0:
            parts.append(self * _make(_div(1.0, o.hi, True), _INF))
        if o.lo < 0.0:
            parts.append(self * _make(-_INF, _div(1.0, o.lo, False)))
        return hull(*parts)

    def __truediv__(self, other: Interval | float | Rational) -> Interval:
        return self.div(other)

    def __rtruediv__(self, other: float | Rational) -> Interval:
        return _coerce(other).div(self)

    def _pow_int(self, n: int, on_partial: OnPartial) -> Interval:
        if n == 0:
            return _ONE
        if n < 0:
            if self.lo == 0.0 and self.hi == 0.0:
                raise DomainError(f"0 raised to the negative power {n}")
            if self.lo <= 0.0 <= self.hi:
                _partial(on_partial, f"possibly 0 raised to a negative power: {self} ^ {n}")
            # (a zero in the denominator of a non-zero base is underflow, not a division by zero)
            return _ONE.div(self._pow_int(-n, None), on_partial=_ignore)
        if n % 2 == 0:
            return _make(_pow_nonneg(self.mig(), n, True), _pow_nonneg(self.mag(), n, False))
        lo = _pow_nonneg(self.lo, n, True) if self.lo >= 0.0 else -_pow_nonneg(-self.lo, n, False)
        hi = _pow_nonneg(self.hi, n, False) if self.hi >= 0.0 else -_pow_nonneg(-self.hi, n, True)
        return _make(lo, hi)

    def pow(self, exponent: Interval | float | Rational, *, on_partial: OnPartial = None) -> Interval:
        """``self ^ exponent`` with the reference evaluator's domain: an exponent that is a single
        integer allows any base (tight, e.g. ``[-2, 3] ^ 2 = [0, 9]``); otherwise the base must be
        positive (0 only with a positive exponent; a negative base only at integer exponents)."""
        y = _coerce(exponent)
        if y.lo == y.hi and y.lo.is_integer():
            return self._pow_int(int(y.lo), on_partial)
        return _pow_real(self, y, on_partial)

    def __pow__(self, exponent: Interval | float | Rational) -> Interval:
        return self.pow(exponent)

    def __rpow__(self, base: float | Rational) -> Interval:
        return _coerce(base).pow(self)

    def __abs__(self) -> Interval:
        if self.lo >= 0.0:
            return self
        if self.hi <= 0.0:
            return -self
        return _make(0.0, max(-self.lo, self.hi))

    def abs(self) -> Interval:
        return abs(self)

    def minimum(self, other: Interval | float | Rational) -> Interval:
        o = _coerce(other)
        return _make(min(self.lo, o.lo), min(self.hi, o.hi))

    def maximum(self, other: Interval | float | Rational) -> Interval:
        o = _coerce(other)
        return _make(max(self.lo, o.lo), max(self.hi, o.hi))

    # ------------------------------------------------------------ functions

    def sqrt(self, *, on_partial: OnPartial = None) -> Interval:
        if self.hi < 0.0:
            raise DomainError(f"sqrt of a negative number: sqrt({self})")
        lo = self.lo
        if lo < 0.0:
            _partial(on_partial, f"sqrt of a possibly negative number: sqrt({self})")
            lo = 0.0
        return _make(max(0.0, _sqrt(lo, True)), _sqrt(self.hi, False))

    def exp(self) -> Interval:
        return _make(_exp_dn(self.lo), _exp_up(self.hi))

    def log(self, *, on_partial: OnPartial = None) -> Interval:
        if self.hi <= 0.0:
            raise DomainError(f"log of a non-positive number: log({self})")
        if self.lo <= 0.0:
            _partial(on_partial, f"log of a possibly non-positive number: log({self})")
            lo = -_INF
        else:
            lo = _libm_dn(math.log, self.lo, _LOG_EXACT)
        return _make(lo, _libm_up(math.log, self.hi, _LOG_EXACT))

    def sin(self) -> Interval:
        return _sin_cos(self, cosine=False)

    def cos(self) -> Interval:
        return _sin_cos(self, cosine=True)

    def tan(self, *, on_partial: OnPartial = None) -> Interval:
        a, b = self.lo, self.hi
        if math.isfinite(a) and math.isfinite(b):
            m_lo, m_hi = _half_pi_multiples(a, b)
            pole = m_hi > m_lo or (m_hi == m_lo and m_lo % 2 == 1)
        else:
            pole = True
        if pole:
            _partial(on_partial, f"tan over a possible pole: tan({self})")
            return ENTIRE
        return _make(_libm_dn(math.tan, a, _EXACT_ZERO), _libm_up(math.tan, b, _EXACT_ZERO))

    def asin(self, *, on_partial: OnPartial = None) -> Interval:
        a, b = self._clip_unit("asin", on_partial)
        top = HALF_PI.hi
        return _make(max(-top, _libm_dn(math.asin, a, _EXACT_ZERO)), min(top, _libm_up(math.asin, b, _EXACT_ZERO)))

    def acos(self, *, on_partial: OnPartial = None) -> Interval:
        a, b = self._clip_unit("acos", on_partial)
        return _make(max(0.0, _libm_dn(math.acos, b, _ACOS_EXACT)), min(PI.hi, _libm_up(math.acos, a, _ACOS_EXACT)))

    def _clip_unit(self, name: str, on_partial: OnPartial) -> tuple[float, float]:
        if self.hi < -1.0 or self.lo > 1.0:
            raise DomainError(f"{name} outside [-1, 1]: {name}({self})")
        if self.lo < -1.0 or self.hi > 1.0:
            _partial(on_partial, f"{name} possibly outside [-1, 1]: {name}({self})")
        return max(self.lo, -1.0), min(self.hi, 1.0)

    def atan(self) -> Interval:
        top = HALF_PI.hi
        return _make(
            max(-top, _libm_dn(math.atan, self.lo, _EXACT_ZERO)),
            min(top, _libm_up(math.atan, self.hi, _EXACT_ZERO)),
        )


_LOG_EXACT = {1.0: 0.0}
_ACOS_EXACT = {1.0: 0.0}
_ONE = _make(1.0, 1.0)
_ZERO = _make(0.0, 0.0)
_UNIT = _make(-1.0, 1.0)
ENTIRE = _make(-_INF, _INF)
PI = _make(math.pi, math.nextafter(math.pi, _INF))  # math.pi < pi < its successor
HALF_PI = _make(PI.lo / 2, PI.hi / 2)  # halving is exact


def _coerce(x: Interval | float | Rational) -> Interval:
    if isinstance(x, Interval):
        return x
    return Interval(x)  # type: ignore[arg-type]


def from_fraction(q: Rational) -> Interval:
    """The tightest interval of floats around the exact rational ``q``."""
    return _make(*_rational_bounds(q))


def hull(*items: Interval | float | Rational) -> Interval:
    """The smallest interval containing all ``items`` (at least one)."""
    if not items:
        raise EmptyIntervalError("the hull of nothing is empty")
    ivs = [_coerce(x) for x in items]
    return _make(min(i.lo for i in ivs), max(i.hi for i in ivs))


def _exp_dn(x: float) -> float:
    if x == 0.0:
        return 1.0
    if x == -_INF:
        return 0.0
    try:
        y = math.exp(x)
    except OverflowError:  # the exact value is beyond the largest float
        y = _MAX
    return max(0.0, _widen_dn(y))


def _exp_up(x: float) -> float:
    if x == 0.0:
        return 1.0
    if x == -_INF:
        return 0.0
    try:
        y = math.exp(x)
    except OverflowError:
        return _INF
    return _widen_up(y)


def _half_pi_multiples(a: float, b: float) -> tuple[int, int]:
    """Integers ``m_lo..m_hi``: every m with ``m * pi/2`` possibly in ``[a, b]`` (finite a, b)."""
    t_lo = min(_div(a, HALF_PI.lo, True), _div(a, HALF_PI.hi, True))
    t_hi = max(_div(b, HALF_PI.lo, False), _div(b, HALF_PI.hi, False))
    return math.ceil(t_lo), math.floor(t_hi)


def _sin_cos(x: Interval, *, cosine: bool) -> Interval:
    a, b = x.lo, x.hi
    if not (math.isfinite(a) and math.isfinite(b)):
        return _UNIT
    m_lo, m_hi = _half_pi_multiples(a, b)
    if m_hi - m_lo >= 3:  # four consecutive multiples of pi/2: both extrema are inside
        return _UNIT
    # sin has its maxima at m = 1 (mod 4) and minima at m = 3; cos at m = 0 and m = 2.
    top, bottom = (0, 2) if cosine else (1, 3)
    residues = {m % 4 for m in range(m_lo, m_hi + 1)}
    f = math.cos if cosine else math.sin
    exact = {0.0: 1.0} if cosine else _EXACT_ZERO
    lo = -1.0 if bottom in residues else max(-1.0, min(_libm_dn(f, a, exact), _libm_dn(f, b, exact)))
    hi = 1.0 if top in residues else min(1.0, max(_libm_up(f, a, exact), _libm_up(f, b, exact)))
    return _make(lo, hi)


def atan2(y: Interval | float | Rational, x: Interval | float | Rational) -> Interval:
    """An enclosure of ``atan2(y, x)`` over the box, in ``[-pi, pi]``.

    Where the box touches the origin or the negative x axis (the branch cut) the result is the
    whole ``[-pi, pi]``: ``math.atan2`` gives -pi or pi there depending on the sign of a zero,
    and 0 at the origin. Elsewhere atan2 is continuous on the box and its extremes are at corners.
    """
    y, x = _coerce(y), _coerce(x)
    if x.lo <= 0.0 and y.lo <= 0.0 <= y.hi:
        return _make(-PI.hi, PI.hi)
    lows, highs = [], []
    for yc in (y.lo, y.hi):
        for xc in (x.lo, x.hi):
            if yc == 0.0 and xc > 0.0:
                lows.append(0.0)
                highs.append(0.0)
            else:
                v = math.atan2(yc, xc)
                lows.append(_widen_dn(v))
                highs.append(_widen_up(v))
    return _make(max(-PI.hi, min(lows)), min(PI.hi, max(highs)))


def _pow_corner(x: float, y: float, down: bool) -> float:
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
    return max(0.0, _widen_dn(v)) if down else _widen_up(v)


def _pow_real(x: Interval, y: Interval, on_partial: OnPartial) -> Interval:
    """``x ^ y`` for an exponent that is not a single integer: ``exp(y * log(x))`` for x > 0."""
    parts: list[Interval] = []
    undefined: list[str] = []
    if x.hi > 0.0:  # positive bases: x^y = exp(y log x) is monotone in each argument,
        # so its extremes over the box are at the corners (a corner at x = 0 is the limit x -> 0+)
        corners = [(xc, yc) for xc in (max(x.lo, 0.0), x.hi) for yc in (y.lo, y.hi)]
        parts.append(
            _make(min(_pow_corner(xc, yc, True) for xc, yc in corners), max(_pow_corner(xc, yc, False) for xc, yc in corners))
        )
    if x.lo <= 0.0 <= x.hi:  # the base 0: 0^y = 0 for y > 0, 0^0 = 1, undefined for y < 0
        if y.hi > 0.0:
            parts.append(_ZERO)
        if y.lo <= 0.0 <= y.hi:
            parts.append(_ONE)
        if y.lo < 0.0:
            undefined.append("0 raised to a negative power")
    if x.lo < 0.0:  # negative bases: defined only at integer exponents, as +-|x|^y
        has_integer = not y.is_bounded or math.floor(y.hi) >= math.ceil(y.lo)
        if has_integer:
            magnitude = _make(max(0.0, -x.hi), -x.lo)
            p = _pow_real(magnitude, y, _ignore)
            parts.append(hull(-p, p))
        undefined.append("a negative number raised to a non-integer power")
    if not parts:
        raise DomainError(f"{x} ^ {y} has no real value: {', '.join(undefined)}")
    if undefined:
        _partial(on_partial, f"{x} ^ {y} possibly has no real value: {', '.join(undefined)}")
    return hull(*parts)


# ---------------------------------------------------------------- three-valued comparisons

Truth = bool | None  # True: everywhere on the box, False: nowhere, None: unknown


def lt(a: Interval, b: Interval) -> Truth:
    """``a < b``: True if it holds for every pair of points, False if for none, else None."""
    if a.hi < b.lo:
        return True
    if a.lo >= b.hi:
        return False
    return None


def le(a: Interval, b: Interval) -> Truth:
    if a.hi <= b.lo:
        return True
    if a.lo > b.hi:
        return False
    return None


def gt(a: Interval, b: Interval) -> Truth:
    return lt(b, a)


def ge(a: Interval, b: Interval) -> Truth:
    return le(b, a)


def eq(a: Interval, b: Interval) -> Truth:
    if a.lo == a.hi == b.lo == b.hi:
        return True
    if a.hi < b.lo or b.hi < a.lo:
        return False
    return None


def ne(a: Interval, b: Interval) -> Truth:
    return not3(eq(a, b))


def certainly(v: Truth) -> bool:
    return v is True


def possibly(v: Truth) -> bool:
    return v is not False


def certainly_lt(a: Interval, b: Interval) -> bool:
    return lt(a, b) is True


def certainly_le(a: Interval, b: Interval) -> bool:
    return le(a, b) is True


def certainly_gt(a: Interval, b: Interval) -> bool:
    return lt(b, a) is True


def certainly_ge(a: Interval, b: Interval) -> bool:
    return le(b, a) is True


def possibly_lt(a: Interval, b: Interval) -> bool:
    return lt(a, b) is not False


def possibly_le(a: Interval, b: Interval) -> bool:
    return le(a, b) is not False


def possibly_gt(a: Interval, b: Interval) -> bool:
    return lt(b, a) is not False


def possibly_ge(a: Interval, b: Interval) -> bool:
    return le(b, a) is not False


_COMPARE: dict[Op, Callable[[Interval, Interval], Truth]] = {Op.LT: lt, Op.LE: le, Op.GT: gt, Op.GE: ge, Op.EQ: eq, Op.NE: ne}


# ---------------------------------------------------------------- the IR walker


def _as_interval(x: object, what: str) -> Interval:
    if isinstance(x, Interval):
        return x
    if isinstance(x, (float, Rational)) and not isinstance(x, bool):
        return Interval(x)
    raise InternalError(f"evaluate_interval: {what} is {x!r}, not an Interval")


def evaluate_interval(
    expr: Expr,
    *,
    variables: Mapping[str, Interval] | None = None,
    params: Mapping[str, Interval] | None = None,
    consts: Mapping[str, Interval] | None = None,
    lets: Mapping[str, Expr] | None = None,
    modes: Mapping[str, str | Collection[str]] | None = None,
    time: Interval | None = None,
    possible_failures: list[str] | None = None,
) -> Interval | Truth:
    """Enclose ``expr`` over a box: an Interval for a real expression, True / False / None for a
    boolean one (holds everywhere / nowhere / unknown). Mirrors ``evaluate.evaluate``.

    ``consts`` are enclosures of the constants (see ``constant_enclosures``). A mode in ``modes``
    may be one name or a collection of possible names. Values given as floats, ints or Fractions
    are taken as exact points (ints and Fractions enclosed outward).

    Failures: ``DomainError`` if the expression certainly has no value on the box. A possible
    failure (partial domain, see the module docstring) raises ``PartialDomainError`` if
    ``possible_failures`` is None; otherwise its message is appended there and evaluation
    continues over the part inside the domain, so a non-empty list means "unknown". As in the
    reference evaluator, ``and``/``or``/``implies``/``if`` evaluate their second operand only
    where it matters; a certain failure there under an unknown condition is a possible failure.
    The second operand is still evaluated on the whole box (not narrowed by the condition), so
    ``x > 0 and sqrt(x) > 1`` on ``x in [-1, 4]`` reports a possible failure of ``sqrt``.
    """
    memo: dict[int, Interval | Truth] = {}
    let_values: dict[str, Interval | Truth] = {}

    def partial(message: str) -> None:
        if possible_failures is None:
            raise PartialDomainError(message)
        possible_failures.append(message)

    def ev(e: Expr):
        key = id(e)
        if key in memo:
            return memo[key]
        out = _node(e)
        memo[key] = out
        return out

    def conditional(e: Expr, condition: str):
        """Value of ``e`` evaluated only where ``condition`` holds (unknown on the box)."""
        try:
            return ev(e)
        except DomainError as exc:
            if not exc.certain:
                raise
            partial(f"{exc} (where {condition})")
            return _FAILED

    def _node(e: Expr):
        op = e.op
        try:
            if op is Op.NUM:
                return from_fraction(e.payload)  # type: ignore[arg-type]
            if op is Op.BOOL:
                return bool(e.payload)
            if op is Op.PI:
                return PI
            if op is Op.TIME:
                if time is None:
                    raise TypeError
                return _as_interval(time, "the time")
            if op is Op.VAR:
                return _as_interval(variables[e.payload], f"variable {e.payload!r}")  # type: ignore[index]
            if op is Op.PARAM:
                return _as_interval(params[e.payload], f"parameter {e.payload!r}")  # type: ignore[index]
            if op is Op.CONST:
                return _as_interval(consts[e.payload], f"constant {e.payload!r}")  # type: ignore[index]
            if op is Op.LET:
                name = e.payload
                if name not in let_values:
                    let_values[name] = ev(lets[name])  # type: ignore[index]
                return let_values[name]
            if op is Op.MODE:
                automaton, mode = e.payload  # type: ignore[misc]
                current = modes[automaton]  # type: ignore[index]
                if isinstance(current, str):
                    return current == mode
                if mode not in current:
                    return False
                return True if len(set(current)) == 1 else None
        except (KeyError, TypeError):
            raise InternalError(f"no value for {op.value} {e.payload!r}") from None
        if op is Op.AND:
            a = ev(e.args[0])
            if a is False:
                return False
            if a is True:
                return ev(e.args[1])
            b = conditional(e.args[1], "the left side of 'and' holds")
            return False if b is _FAILED else and3(a, b)
        if op is Op.OR:
            a = ev(e.args[0])
            if a is True:
                return True
            if a is False:
                return ev(e.args[1])
            b = conditional(e.args[1], "the left side of 'or' fails")
            return True if b is _FAILED else or3(a, b)
        if op is Op.IMPLIES:
            a = ev(e.args[0])
            if a is False:
                return True
            if a is True:
                return ev(e.args[1])
            b = conditional(e.args[1], "the premise of 'implies' holds")
            return True if b is _FAILED else or3(None, b)
        if op is Op.NOT:
            return not3(ev(e.args[0]))
        if op is Op.ITE:
            c = ev(e.args[0])
            if c is True:
                return ev(e.args[1])
            if c is False:
                return ev(e.args[2])
            failures: list[DomainError] = []
            branches = []
            for branch in e.args[1:]:
                try:
                    branches.append(ev(branch))
                except DomainError as exc:
                    if not exc.certain:
                        raise
                    failures.append(exc)
            if len(failures) == 2:
                raise DomainError(f"both branches of 'if' fail: {failures[0]}; {failures[1]}")
            if failures:
                partial(f"{failures[0]} (in a branch of 'if' that may be taken)")
                return branches[0]
            t, f = branches
            if e.type is Type.BOOL:
                return t if t == f else None
            return hull(t, f)
        a = [ev(x) for x in e.args]
        if op is Op.ADD:
            return a[0] + a[1]
        if op is Op.SUB:
            return a[0] - a[1]
        if op is Op.MUL:
            if e.args[0] is e.args[1] or e.args[0] == e.args[1]:
                return a[0].sqr()  # the same real twice: x * x >= 0
            return a[0] * a[1]
        if op is Op.DIV:
            return a[0].div(a[1], on_partial=partial)
        if op is Op.POW:
            return a[0].pow(a[1], on_partial=partial)
        if op is Op.NEG:
            return -a[0]
        if op in _COMPARE:
            return _COMPARE[op](a[0], a[1])
        if op is Op.SIN:
            return a[0].sin()
        if op is Op.COS:
            return a[0].cos()
        if op is Op.TAN:
            return a[0].tan(on_partial=partial)
        if op is Op.ASIN:
            return a[0].asin(on_partial=partial)
        if op is Op.ACOS:
            return a[0].acos(on_partial=partial)
        if op is Op.ATAN:
            return a[0].atan()
        if op is Op.ATAN2:
            return atan2(a[0], a[1])
        if op is Op.SQRT:
            return a[0].sqrt(on_partial=partial)
        if op is Op.EXP:
            return a[0].exp()
        if op is Op.LOG:
            return a[0].log(on_partial=partial)
        if op is Op.ABS:
            return abs(a[0])
        if op is Op.MIN:
            return a[0].minimum(a[1])
        if op is Op.MAX:
            return a[0].maximum(a[1])
        raise InternalError(f"evaluate_interval: unhandled operator {op}")

    return ev(expr)


_FAILED = object()  # a branch that certainly fails wherever it is taken


# ---------------------------------------------------------------- constants and constant expressions

_EXACT_LIMIT_BITS = 4096  # give up exact rational evaluation beyond this size
_EXACT_MAX_EXPONENT = 256


def _exact(expr: Expr, exact: Mapping[str, Fraction]) -> Fraction | bool | None:
    """The exact rational value of a constant expression built from rationals, or None."""
    memo: dict[int, Fraction | bool | None] = {}

    def go(e: Expr) -> Fraction | bool | None:
        key = id(e)
        if key not in memo:
            memo[key] = node(e)
        return memo[key]

    def node(e: Expr) -> Fraction | bool | None:
        op = e.op
        if op is Op.NUM:
            return Fraction(e.payload)  # type: ignore[arg-type]
        if op is Op.BOOL:
            return bool(e.payload)
        if op is Op.CONST:
            return exact.get(e.payload)  # type: ignore[arg-type]
        if op is Op.ITE:
            c = go(e.args[0])
            if c is None:
                return None
            return go(e.args[1]) if c else go(e.args[2])
        if op not in _EXACT_OPS:
            return None
        a = [go(x) for x in e.args]
        if any(x is None for x in a):
            return None
        try:
            out = _EXACT_OPS[op](*a)
        except (ZeroDivisionError, OverflowError):
            return None
        if isinstance(out, Fraction) and max(out.numerator.bit_length(), out.denominator.bit_length()) > _EXACT_LIMIT_BITS:
            return None
        return out

    return go(expr)


def _exact_pow(base: Fraction, exponent: Fraction) -> Fraction | None:
    if exponent.denominator != 1 or abs(exponent) > _EXACT_MAX_EXPONENT:
        return None
    if base == 0 and exponent < 0:
        return None
    return base ** int(exponent)


_EXACT_OPS: dict[Op, Callable[..., Fraction | bool | None]] = {
    Op.ADD: lambda a, b: a + b,
    Op.SUB: lambda a, b: a - b,
    Op.MUL: lambda a, b: a * b,
    Op.DIV: lambda a, b: a / b,
    Op.NEG: lambda a: -a,
    Op.POW: _exact_pow,
    Op.ABS: abs,
    Op.MIN: min,
    Op.MAX: max,
    Op.LT: lambda a, b: a < b,
    Op.LE: lambda a, b: a <= b,
    Op.GT: lambda a, b: a > b,
    Op.GE: lambda a, b: a >= b,
    Op.EQ: lambda a, b: a == b,
    Op.NE: lambda a, b: a != b,
    Op.NOT: lambda a: not a,
    Op.AND: lambda a, b: a and b,
    Op.OR: lambda a, b: a or b,
    Op.IMPLIES: lambda a, b: (not a) or b,
}


def _enclose_constant_expr(
    expr: Expr,
    consts: Mapping[str, Interval],
    exact: Mapping[str, Fraction],
    possible_failures: list[str] | None,
) -> tuple[Interval, Fraction | None]:
    q = _exact(expr, exact)
    if isinstance(q, Fraction):
        return from_fraction(q), q
    out = evaluate_interval(expr, consts=consts, possible_failures=possible_failures)
    if not isinstance(out, Interval):
        raise InternalError(f"constant expression {expr!r} is not real")
    return out, None


def constant_enclosures(system, *, possible_failures: list[str] | None = None) -> dict[str, Interval]:
    """An enclosure of every constant of ``system``, from its defining expression (not its float
    value), in declaration order. Rational expressions (``3 * 0.1 - 0.3``) are evaluated exactly
    first, so they are enclosed as tightly as possible (here: exactly 0); the rest by intervals.
    Domain failures behave as in ``evaluate_interval`` (a constant is a real number only if its
    expression has a real value: ``log(0.1 + 0.2 - 0.3)`` fails although its float is finite)."""
    out: dict[str, Interval] = {}
    exact: dict[str, Fraction] = {}
    for name, constant in system.constants.items():
        iv, q = _enclose_constant_expr(constant.value.expr, out, exact, possible_failures)
        out[name] = iv
        if q is not None:
            exact[name] = q
    return out


def _point_fractions(consts: Mapping[str, Interval]) -> dict[str, Fraction]:
    return {name: Fraction(iv.lo) for name, iv in consts.items() if iv.lo == iv.hi and math.isfinite(iv.lo)}


def value_enclosure(value, consts: Mapping[str, Interval], *, possible_failures: list[str] | None = None) -> Interval:
    """An enclosure of an ``ir.Value`` (a constant expression: a bound, nominal or scenario value),
    from its expression, given the constant enclosures."""
    return _enclose_constant_expr(value.expr, consts, _point_fractions(consts), possible_failures)[0]


def range_enclosure(rng, consts: Mapping[str, Interval], *, possible_failures: list[str] | None = None) -> Interval:
    """An interval containing every real in an ``ir.Interval`` range ``[low, high]`` (a parameter
    range or an initial set): from the lower end of the low enclosure to the upper end of the high."""
    low = value_enclosure(rng.low, consts, possible_failures=possible_failures)
    high = value_enclosure(rng.high, consts, possible_failures=possible_failures)
    if low.lo > high.hi:
        raise EmptyIntervalError(f"empty range [{low}, {high}]")
    return _make(low.lo, high.hi)
