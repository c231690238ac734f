"""Exact rational values of constant IR expressions (numbers, constants, + - * /, integer powers)."""

from __future__ import annotations

from fractions import Fraction

from .nodes import Expr, Op, System

MAX_POWER = 64  # the largest integer exponent taken exactly


class NotRational(ValueError):
    """A constant expression without an exact rational value here; the message says why."""


def exact_value(expr: Expr, system: System) -> Fraction:
    """The exact rational value of a constant expression, or ``NotRational``."""
    op, a = expr.op, expr.args
    if op is Op.NUM:
        return Fraction(expr.payload)  # type: ignore[arg-type]
    if op is Op.CONST:
        return exact_value(system.constants[expr.payload].value.expr, system)  # type: ignore[index]
    if op is Op.NEG:
        return -exact_value(a[0], system)
    if op in (Op.ADD, Op.SUB, Op.MUL, Op.DIV):
        x, y = exact_value(a[0], system), exact_value(a[1], system)
        if op is Op.DIV and y == 0:
            raise NotRational("division by zero in a constant expression")
        return {Op.ADD: x + y, Op.SUB: x - y, Op.MUL: x * y, Op.DIV: x / y if y else x}[op]
    if op is Op.POW:
        base, exponent = exact_value(a[0], system), exact_value(a[1], system)
        if exponent.denominator != 1 or abs(exponent) > MAX_POWER or (base == 0 and exponent < 0):
            raise NotRational(f"{base} ^ {exponent} is not an exact rational")
        return base ** int(exponent)
    raise NotRational(f"{op.value} has no exact rational value")
