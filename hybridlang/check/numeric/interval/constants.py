"""Enclosures of a system's constants and constant expressions, from their defining expressions.

A rational expression (``3 * 0.1 - 0.3``) is evaluated exactly first and enclosed as tightly as
possible; anything else by intervals.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from fractions import Fraction

from ....errors import InternalError
from ....ir.nodes import Expr, Op
from .core import EmptyIntervalError, Interval, from_fraction
from .walker import evaluate_interval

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
    return Interval(low.lo, high.hi)  # both ends are finite floats or infinities of the right sign
