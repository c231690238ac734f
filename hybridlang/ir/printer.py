"""IR expression -> .ha source text (for messages, docs and round-trip tests)."""

from __future__ import annotations

from fractions import Fraction

from .nodes import FUNCTIONS, Expr, Op

_BINARY = {
    Op.ADD: ("+", 6),
    Op.SUB: ("-", 6),
    Op.MUL: ("*", 7),
    Op.DIV: ("/", 7),
    Op.POW: ("^", 9),
    Op.LT: ("<", 5),
    Op.LE: ("<=", 5),
    Op.GT: (">", 5),
    Op.GE: (">=", 5),
    Op.EQ: ("==", 5),
    Op.NE: ("!=", 5),
    Op.AND: ("and", 3),
    Op.OR: ("or", 2),
    Op.IMPLIES: ("implies", 1),
}
_FUNCTION_NAMES = {op: name for name, (op, _) in FUNCTIONS.items()}


def number_text(value: Fraction | float) -> str:
    """An exact decimal if there is a short one, else a quotient. A float (a constant the
    simulator's code generator folded) is written as the shortest decimal that reads back as it."""
    if isinstance(value, float):
        if value.is_integer() and abs(value) < 1e15:
            return str(int(value))
        return repr(float(value))
    if value.denominator == 1:
        return str(value.numerator)
    den = value.denominator
    twos = fives = 0
    while den % 2 == 0:
        den //= 2
        twos += 1
    while den % 5 == 0:
        den //= 5
        fives += 1
    if den == 1 and max(twos, fives) <= 30:
        digits = max(twos, fives)
        scaled = value * 10**digits
        sign = "-" if scaled < 0 else ""
        text = str(abs(scaled.numerator)).rjust(digits + 1, "0")
        return f"{sign}{text[:-digits]}.{text[-digits:]}"
    return f"({value.numerator} / {value.denominator})"


def to_source(expr: Expr) -> str:
    return _print(expr, 0)


def _print(e: Expr, context: int) -> str:
    op = e.op
    if op is Op.NUM:
        text = number_text(e.payload)  # type: ignore[arg-type]
        return f"({text})" if text.startswith("-") and context > 0 else text
    if op is Op.BOOL:
        return "true" if e.payload else "false"
    if op is Op.PI:
        return "pi"
    if op is Op.TIME:
        return "time"
    if op in (Op.VAR, Op.PARAM, Op.CONST, Op.LET):
        return str(e.payload)
    if op is Op.MODE:
        automaton, mode = e.payload  # type: ignore[misc]
        return f"{automaton}.{mode}"
    if op in _FUNCTION_NAMES:
        return f"{_FUNCTION_NAMES[op]}({', '.join(_print(a, 0) for a in e.args)})"
    if op is Op.NEG:
        return _wrap(f"-{_print(e.args[0], 8)}", 8, context)
    if op is Op.NOT:
        return _wrap(f"not {_print(e.args[0], 4)}", 4, context)
    if op is Op.ITE:
        c, a, b = e.args
        return _wrap(f"if {_print(c, 0)} then {_print(a, 0)} else {_print(b, 0)}", 0, context)
    if op in _BINARY:
        symbol, prec = _BINARY[op]
        left_ctx, right_ctx = prec, prec + 1
        if op is Op.POW:
            left_ctx, right_ctx = prec + 1, 8  # right associative; the exponent may be negated
        elif op is Op.IMPLIES:
            left_ctx, right_ctx = prec + 1, prec
        elif op in (Op.LT, Op.LE, Op.GT, Op.GE, Op.EQ, Op.NE):
            left_ctx = right_ctx = prec + 1
        return _wrap(f"{_print(e.args[0], left_ctx)} {symbol} {_print(e.args[1], right_ctx)}", prec, context)
    raise ValueError(f"cannot print {op}")


def _wrap(text: str, prec: int, context: int) -> str:
    return f"({text})" if prec < context else text
