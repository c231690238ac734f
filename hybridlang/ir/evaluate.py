"""Plain float evaluation of IR expressions (constants, scenario values, reference semantics).

The simulator runs generated code instead (see ``codegen``); this walker is the slow, obvious
definition both are tested against.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

from ..errors import InternalError
from .nodes import Expr, Op

REAL_FUNCTIONS: dict[Op, Callable[..., float]] = {
    Op.SIN: math.sin,
    Op.COS: math.cos,
    Op.TAN: math.tan,
    Op.ASIN: math.asin,
    Op.ACOS: math.acos,
    Op.ATAN: math.atan,
    Op.ATAN2: math.atan2,
    Op.SQRT: math.sqrt,
    Op.EXP: math.exp,
    Op.LOG: math.log,
    Op.ABS: abs,
    Op.MIN: min,
    Op.MAX: max,
}


class EvaluationError(ArithmeticError):
    """An expression has no real value (division by zero, log of a negative number, overflow)."""


def power(base: float, exponent: float) -> float:
    try:
        out = base**exponent
    except ZeroDivisionError:
        raise EvaluationError("0 raised to a negative power") from None
    if isinstance(out, complex):
        raise EvaluationError(f"{base!r} ^ {exponent!r} is not a real number")
    return float(out)


def evaluate(
    expr: Expr,
    *,
    variables: Mapping[str, float] | None = None,
    params: Mapping[str, float] | None = None,
    consts: Mapping[str, float] | None = None,
    lets: Mapping[str, Expr] | None = None,
    modes: Mapping[str, str] | None = None,
    time: float = 0.0,
) -> float | bool:
    """Evaluate ``expr``; raises ``EvaluationError`` where a real value does not exist."""
    memo: dict[int, float | bool] = {}
    let_values: dict[str, float | bool] = {}

    def ev(e: Expr) -> float | bool:
        key = id(e)
        if key in memo:
            return memo[key]
        out = _node(e)
        memo[key] = out
        return out

    def _node(e: Expr) -> float | bool:
        op = e.op
        try:
            if op is Op.NUM:
                return float(e.payload)  # type: ignore[arg-type]
            if op is Op.BOOL:
                return bool(e.payload)
            if op is Op.PI:
                return math.pi
            if op is Op.TIME:
                return time
            if op is Op.VAR:
                return variables[e.payload]  # type: ignore[index]
            if op is Op.PARAM:
                return params[e.payload]  # type: ignore[index]
            if op is Op.CONST:
                return consts[e.payload]  # type: ignore[index]
            if op is Op.LET:
                name = e.payload
                if name not in let_values:
                    let_values[name] = ev(lets[name])  # type: ignore[index]
                return let_values[name]
            if op is Op.MODE:
                automaton, mode = e.payload  # type: ignore[misc]
                return modes[automaton] == mode  # type: ignore[index]
        except (KeyError, TypeError):
            raise InternalError(f"no value for {op.value} {e.payload!r}") from None
        if op is Op.AND:
            return bool(ev(e.args[0])) and bool(ev(e.args[1]))
        if op is Op.OR:
            return bool(ev(e.args[0])) or bool(ev(e.args[1]))
        if op is Op.IMPLIES:
            return (not ev(e.args[0])) or bool(ev(e.args[1]))
        if op is Op.NOT:
            return not ev(e.args[0])
        if op is Op.ITE:
            return ev(e.args[1]) if ev(e.args[0]) else ev(e.args[2])
        a = [ev(x) for x in e.args]
        try:
            if op is Op.ADD:
                return a[0] + a[1]
            if op is Op.SUB:
                return a[0] - a[1]
            if op is Op.MUL:
                return a[0] * a[1]
            if op is Op.DIV:
                return a[0] / a[1]
            if op is Op.POW:
                return power(a[0], a[1])
            if op is Op.NEG:
                return -a[0]
            if op is Op.LT:
                return a[0] < a[1]
            if op is Op.LE:
                return a[0] <= a[1]
            if op is Op.GT:
                return a[0] > a[1]
            if op is Op.GE:
                return a[0] >= a[1]
            if op is Op.EQ:
                return a[0] == a[1]
            if op is Op.NE:
                return a[0] != a[1]
            if op in REAL_FUNCTIONS:
                return float(REAL_FUNCTIONS[op](*a))
        except ZeroDivisionError:
            raise EvaluationError("division by zero") from None
        except OverflowError:
            raise EvaluationError(f"overflow in {op.value}") from None
        except ValueError:
            raise EvaluationError(f"{op.value} of {', '.join(repr(x) for x in a)} is not defined") from None
        raise InternalError(f"evaluate: unhandled operator {op}")

    return ev(expr)
