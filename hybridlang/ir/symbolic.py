"""Symbolic derivatives of IR expressions (Lie derivatives along flows, for the checker)."""

from __future__ import annotations

from collections.abc import Mapping

from .nodes import Expr, Op, apply, num

ZERO = num(0)
ONE = num(1)


class NotDifferentiable(Exception):
    """The expression has no derivative expressible here (abs, min, max, if-then-else, ...)."""


def _add(a: Expr, b: Expr) -> Expr:
    if a is ZERO or (a.op is Op.NUM and a.payload == 0):
        return b
    if b is ZERO or (b.op is Op.NUM and b.payload == 0):
        return a
    return apply(Op.ADD, a, b)


def _mul(a: Expr, b: Expr) -> Expr:
    for x, y in ((a, b), (b, a)):
        if x.op is Op.NUM:
            if x.payload == 0:
                return ZERO
            if x.payload == 1:
                return y
    return apply(Op.MUL, a, b)


def _neg(a: Expr) -> Expr:
    if a.op is Op.NUM:
        return num(-a.payload)  # type: ignore[operator]
    return apply(Op.NEG, a)


def derivative(expr: Expr, wrt: Op, name: str | None = None) -> Expr:
    """d expr / d (the variable ``name`` if wrt is Op.VAR, or time if wrt is Op.TIME)."""
    memo: dict[int, Expr] = {}

    def d(e: Expr) -> Expr:
        key = id(e)
        if key in memo:
            return memo[key]
        out = _d(e)
        memo[key] = out
        return out

    def _d(e: Expr) -> Expr:
        op = e.op
        if op is Op.VAR:
            return ONE if wrt is Op.VAR and e.payload == name else ZERO
        if op is Op.TIME:
            return ONE if wrt is Op.TIME else ZERO
        if op in (Op.NUM, Op.PI, Op.CONST, Op.PARAM, Op.BOOL, Op.MODE):
            return ZERO
        if op is Op.LET:
            raise NotDifferentiable("inline lets before differentiating")
        a = e.args
        if op is Op.ADD:
            return _add(d(a[0]), d(a[1]))
        if op is Op.SUB:
            return _add(d(a[0]), _neg(d(a[1])))
        if op is Op.NEG:
            return _neg(d(a[0]))
        if op is Op.MUL:
            return _add(_mul(d(a[0]), a[1]), _mul(a[0], d(a[1])))
        if op is Op.DIV:
            # (u/v)' = u'/v - u v'/v^2
            u, v = a
            du, dv = d(u), d(v)
            first = apply(Op.DIV, du, v) if not _is_zero(du) else ZERO
            second = apply(Op.DIV, _mul(u, dv), apply(Op.MUL, v, v)) if not _is_zero(dv) else ZERO
            return _add(first, _neg(second) if not _is_zero(second) else ZERO)
        if op is Op.POW:
            base, exponent = a
            if exponent.op is Op.NUM:
                k = exponent.payload
                if k == 0:
                    return ZERO
                return _mul(_mul(num(k), apply(Op.POW, base, num(k - 1))), d(base))  # type: ignore[operator]
            if _is_zero(d(exponent)):
                return _mul(_mul(exponent, apply(Op.POW, base, apply(Op.SUB, exponent, ONE))), d(base))
            raise NotDifferentiable("a power whose exponent changes")
        if op is Op.SIN:
            return _mul(apply(Op.COS, a[0]), d(a[0]))
        if op is Op.COS:
            return _mul(_neg(apply(Op.SIN, a[0])), d(a[0]))
        if op is Op.EXP:
            return _mul(e, d(a[0]))
        if op is Op.LOG:
            return _mul(apply(Op.DIV, ONE, a[0]), d(a[0]))
        if op is Op.SQRT:
            return _mul(apply(Op.DIV, num(1), apply(Op.MUL, num(2), e)), d(a[0]))
        if op is Op.TAN:
            return _mul(_add(ONE, apply(Op.MUL, e, e)), d(a[0]))
        if op is Op.ATAN:
            return _mul(apply(Op.DIV, ONE, _add(ONE, apply(Op.MUL, a[0], a[0]))), d(a[0]))
        if all(_is_zero(d(x)) for x in a):
            return ZERO
        raise NotDifferentiable(f"{op.value} is not differentiable here")

    return d(expr)


def _is_zero(e: Expr) -> bool:
    return e.op is Op.NUM and e.payload == 0


def lie_derivative(expr: Expr, flows: Mapping[str, Expr], variables) -> Expr:
    """d/dt of expr along the flow: sum_x d expr/dx * x' + d expr/d time."""
    out = derivative(expr, Op.TIME)
    for v in variables:
        if v in flows:
            dv = derivative(expr, Op.VAR, v)
            if not _is_zero(dv):
                out = _add(out, _mul(dv, flows[v]))
    return out
