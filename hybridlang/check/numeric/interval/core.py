"""The interval type: outward-rounded arithmetic and elementary functions, and why they are sound.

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
  ``tests/check/test_interval.py`` checks the libm budget against mpmath on this platform.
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
from collections.abc import Callable
from numbers import Rational

from ....errors import InternalError
from .rounding import (
    ACOS_EXACT,
    EXACT_ZERO,
    LOG_EXACT,
    add_bound,
    div_bound,
    exp_down,
    exp_up,
    half_pi_multiples,
    libm_down,
    libm_up,
    mul_bound,
    pow_bound,
    pow_corner,
    rational_bounds,
    sqrt_bound,
    widen_down,
    widen_up,
)

_INF = math.inf
_MAX = sys.float_info.max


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
        lo, hi = rational_bounds(x)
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
    def from_fraction(cls, q: Rational | float) -> Interval:
        """The tightest interval of floats around the exact rational ``q`` (a float is one)."""
        return _make(*rational_bounds(q))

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
        return add_bound(self.hi, -self.lo, False)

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
        return self.lo <= x <= self.hi  # type: ignore[operator]  # typeshed: numbers.Real has no __ge__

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
        return _make(add_bound(self.lo, o.lo, True), add_bound(self.hi, o.hi, False))

    __radd__ = __add__

    def __sub__(self, other: Interval | float | Rational) -> Interval:
        o = _coerce(other)
        return _make(add_bound(self.lo, -o.hi, True), add_bound(self.hi, -o.lo, False))

    def __rsub__(self, other: float | Rational) -> Interval:
        return _coerce(other) - self

    def __mul__(self, other: Interval | float | Rational) -> Interval:
        o = _coerce(other)
        a, b, c, d = self.lo, self.hi, o.lo, o.hi
        if a >= 0.0 and c >= 0.0:
            return _make(mul_bound(a, c, True), mul_bound(b, d, False))
        lo = min(mul_bound(a, c, True), mul_bound(a, d, True), mul_bound(b, c, True), mul_bound(b, d, True))
        hi = max(mul_bound(a, c, False), mul_bound(a, d, False), mul_bound(b, c, False), mul_bound(b, d, False))
        return _make(lo, hi)

    __rmul__ = __mul__

    def sqr(self) -> Interval:
        """``x * x`` for the same x (tight: never negative)."""
        return self._pow_int(2, None)

    def _reciprocal_nonzero(self) -> Interval:
        """1 / self for an interval not containing 0."""
        return _make(div_bound(1.0, self.hi, True), div_bound(1.0, self.lo, False))

    def div(self, other: Interval | float | Rational, *, on_partial: OnPartial = None) -> Interval:
        """``self / other``. A divisor of exactly 0 raises ``DomainError``; a divisor interval that
        contains 0 is a possible failure (see the module docstring); the result then encloses the
        quotients for the non-zero divisors (often the whole line)."""
        o = _coerce(other)
        if o.lo > 0.0 or o.hi < 0.0:
            a, b, c, d = self.lo, self.hi, o.lo, o.hi
            if math.isfinite(a) and math.isfinite(b) and math.isfinite(c) and math.isfinite(d):
                lo = min(div_bound(a, c, True), div_bound(a, d, True), div_bound(b, c, True), div_bound(b, d, True))
                hi = max(div_bound(a, c, False), div_bound(a, d, False), div_bound(b, c, False), div_bound(b, d, False))
                return _make(lo, hi)
            return self * o._reciprocal_nonzero()
        if o.lo == 0.0 and o.hi == 0.0:
            raise DomainError(f"division by zero: {self} / 0")
        _partial(on_partial, f"possible division by zero: {self} / {o}")
        if self.lo == 0.0 and self.hi == 0.0:
            return self
        parts = []
        if o.hi > 0.0:
            parts.append(self * _make(div_bound(1.0, o.hi, True), _INF))
        if o.lo < 0.0:
            parts.append(self * _make(-_INF, div_bound(1.0, o.lo, False)))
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
            return _make(pow_bound(self.mig(), n, True), pow_bound(self.mag(), n, False))
        lo = pow_bound(self.lo, n, True) if self.lo >= 0.0 else -pow_bound(-self.lo, n, False)
        hi = pow_bound(self.hi, n, False) if self.hi >= 0.0 else -pow_bound(-self.hi, n, True)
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
        return _make(max(0.0, sqrt_bound(lo, True)), sqrt_bound(self.hi, False))

    def exp(self) -> Interval:
        return _make(exp_down(self.lo), exp_up(self.hi))

    def log(self, *, on_partial: OnPartial = None) -> Interval:
        if self.hi <= 0.0:
            raise DomainError(f"log of a non-positive number: log({self})")
        if self.lo <= 0.0:
            _partial(on_partial, f"log of a possibly non-positive number: log({self})")
            lo = -_INF
        else:
            lo = libm_down(math.log, self.lo, LOG_EXACT)
        return _make(lo, libm_up(math.log, self.hi, LOG_EXACT))

    def sin(self) -> Interval:
        return _sin_cos(self, cosine=False)

    def cos(self) -> Interval:
        return _sin_cos(self, cosine=True)

    def tan(self, *, on_partial: OnPartial = None) -> Interval:
        a, b = self.lo, self.hi
        if math.isfinite(a) and math.isfinite(b):
            m_lo, m_hi = half_pi_multiples(a, b)
            pole = m_hi > m_lo or (m_hi == m_lo and m_lo % 2 == 1)
        else:
            pole = True
        if pole:
            _partial(on_partial, f"tan over a possible pole: tan({self})")
            return ENTIRE
        return _make(libm_down(math.tan, a, EXACT_ZERO), libm_up(math.tan, b, EXACT_ZERO))

    def asin(self, *, on_partial: OnPartial = None) -> Interval:
        a, b = self._clip_unit("asin", on_partial)
        top = HALF_PI.hi
        return _make(max(-top, libm_down(math.asin, a, EXACT_ZERO)), min(top, libm_up(math.asin, b, EXACT_ZERO)))

    def acos(self, *, on_partial: OnPartial = None) -> Interval:
        a, b = self._clip_unit("acos", on_partial)
        return _make(max(0.0, libm_down(math.acos, b, ACOS_EXACT)), min(PI.hi, libm_up(math.acos, a, ACOS_EXACT)))

    def _clip_unit(self, name: str, on_partial: OnPartial) -> tuple[float, float]:
        if self.hi < -1.0 or self.lo > 1.0:
            raise DomainError(f"{name} outside [-1, 1]: {name}({self})")
        if self.lo < -1.0 or self.hi > 1.0:
            _partial(on_partial, f"{name} possibly outside [-1, 1]: {name}({self})")
        return max(self.lo, -1.0), min(self.hi, 1.0)

    def atan(self) -> Interval:
        top = HALF_PI.hi
        return _make(
            max(-top, libm_down(math.atan, self.lo, EXACT_ZERO)),
            min(top, libm_up(math.atan, self.hi, EXACT_ZERO)),
        )


_ONE = _make(1.0, 1.0)
_ZERO = _make(0.0, 0.0)
_UNIT = _make(-1.0, 1.0)
ENTIRE = _make(-_INF, _INF)
PI = _make(math.pi, math.nextafter(math.pi, _INF))  # math.pi < pi < its successor
HALF_PI = _make(PI.lo / 2, PI.hi / 2)  # halving is exact


def _coerce(x: Interval | float | Rational) -> Interval:
    if isinstance(x, Interval):
        return x
    return Interval(x)


def from_fraction(q: Rational | float) -> Interval:
    """The tightest interval of floats around the exact rational ``q`` (a float is one)."""
    return _make(*rational_bounds(q))


def hull(*items: Interval | float | Rational) -> Interval:
    """The smallest interval containing all ``items`` (at least one)."""
    if not items:
        raise EmptyIntervalError("the hull of nothing is empty")
    ivs = [_coerce(x) for x in items]
    return _make(min(i.lo for i in ivs), max(i.hi for i in ivs))


# ---------------------------------------------------------------- elementary functions (beside the methods)


def _sin_cos(x: Interval, *, cosine: bool) -> Interval:
    a, b = x.lo, x.hi
    if not (math.isfinite(a) and math.isfinite(b)):
        return _UNIT
    m_lo, m_hi = half_pi_multiples(a, b)
    if m_hi - m_lo >= 3:  # four consecutive multiples of pi/2: both extrema are inside
        return _UNIT
    # sin has its maxima at m = 1 (mod 4) and minima at m = 3; cos at m = 0 and m = 2.
    top, bottom = (0, 2) if cosine else (1, 3)
    residues = {m % 4 for m in range(m_lo, m_hi + 1)}
    f = math.cos if cosine else math.sin
    exact = {0.0: 1.0} if cosine else EXACT_ZERO
    lo = -1.0 if bottom in residues else max(-1.0, min(libm_down(f, a, exact), libm_down(f, b, exact)))
    hi = 1.0 if top in residues else min(1.0, max(libm_up(f, a, exact), libm_up(f, b, exact)))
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
                lows.append(widen_down(v))
                highs.append(widen_up(v))
    return _make(max(-PI.hi, min(lows)), min(PI.hi, max(highs)))


def _pow_real(x: Interval, y: Interval, on_partial: OnPartial) -> Interval:
    """``x ^ y`` for an exponent that is not a single integer: ``exp(y * log(x))`` for x > 0."""
    parts: list[Interval] = []
    undefined: list[str] = []
    if x.hi > 0.0:  # positive bases: x^y = exp(y log x) is monotone in each argument,
        # so its extremes over the box are at the corners (a corner at x = 0 is the limit x -> 0+)
        corners = [(xc, yc) for xc in (max(x.lo, 0.0), x.hi) for yc in (y.lo, y.hi)]
        parts.append(
            _make(min(pow_corner(xc, yc, True) for xc, yc in corners), max(pow_corner(xc, yc, False) for xc, yc in corners))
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
