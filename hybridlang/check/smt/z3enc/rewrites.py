"""IR rewrites for conditions: choices lifted out of comparisons, negation normal form, a closed
relaxation of a guard, and a condition strengthened by a margin."""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction

from ....errors import InternalError
from ....ir.nodes import COMPARISONS, Expr, Op, Type, apply, boolean, num, transform, walk
from .expressions import is_static


def _negated(op: Op) -> Op:
    return {Op.LT: Op.GE, Op.LE: Op.GT, Op.GT: Op.LE, Op.GE: Op.LT, Op.EQ: Op.NE, Op.NE: Op.EQ}[op]


def _choice(e: Expr) -> tuple[Expr, Expr, Expr] | None:
    """(condition, then, else) of a real-valued choice: if-then-else, abs, min, max."""
    a = e.args
    if e.op is Op.ITE and e.type is Type.REAL:
        return a[0], a[1], a[2]
    if e.op is Op.ABS:
        return apply(Op.GE, a[0], num(0)), a[0], apply(Op.NEG, a[0])
    if e.op is Op.MIN:
        return apply(Op.LE, a[0], a[1]), a[0], a[1]
    if e.op is Op.MAX:
        return apply(Op.GE, a[0], a[1]), a[0], a[1]
    return None


def lift_choices(expr: Expr) -> Expr:
    """Move real-valued choices that read the state or time out of comparisons.

    ``f(if c then a else b) < g`` becomes ``(c and f(a) < g) or (not c and f(b) < g)``, so every
    comparison is between polynomials (abs, min and max are choices too).
    """

    def changing_choice(e: Expr) -> Expr | None:
        for node in walk(e):
            if _choice(node) is not None and not is_static(node):
                return node
        return None

    def go(e: Expr) -> Expr:
        if e.op in COMPARISONS:
            node = changing_choice(e)
            if node is None:
                return e
            c, x, y = _choice(node)  # type: ignore[misc]

            def swap(replacement: Expr) -> Expr:
                return transform(e, lambda n: replacement if n is node else None)

            return apply(
                Op.OR,
                apply(Op.AND, go(c), go(swap(x))),
                apply(Op.AND, apply(Op.NOT, go(c)), go(swap(y))),
            )
        if e.type is Type.BOOL and e.args:
            return apply(e.op, *(go(a) if a.type is Type.BOOL else a for a in e.args))
        return e

    return go(expr)


def normal_form(expr: Expr, atom: Callable[[Op, Expr, Expr], Expr], positive: bool = True) -> Expr:
    """Negation normal form of a boolean expression, each comparison rewritten by ``atom``."""
    op, a = expr.op, expr.args
    if op is Op.NOT:
        return normal_form(a[0], atom, not positive)
    if op in (Op.AND, Op.OR):
        joined = op if positive else (Op.OR if op is Op.AND else Op.AND)
        return apply(joined, normal_form(a[0], atom, positive), normal_form(a[1], atom, positive))
    if op is Op.IMPLIES:
        return normal_form(apply(Op.OR, apply(Op.NOT, a[0]), a[1]), atom, positive)
    if op is Op.ITE:
        rewritten = apply(Op.OR, apply(Op.AND, a[0], a[1]), apply(Op.AND, apply(Op.NOT, a[0]), a[2]))
        return normal_form(rewritten, atom, positive)
    if op is Op.BOOL:
        return boolean(bool(expr.payload) == positive)
    if op in COMPARISONS:
        return atom(op if positive else _negated(op), a[0], a[1])
    if op is Op.LET:
        raise InternalError("normal_form: inline lets first (a let may hide a strict comparison)")
    return expr if positive else apply(Op.NOT, expr)


def relaxed(expr: Expr, changes: Callable[[Expr], bool] = lambda e: True) -> Expr:
    """A closed superset of ``expr``: comparisons that ``changes`` (along a segment) made weak, and
    such ``!=`` dropped. Where the guard holds at an instant or just after it, this holds then."""

    def atom(op: Op, x: Expr, y: Expr) -> Expr:
        if not changes(apply(op, x, y)):
            return apply(op, x, y)
        if op is Op.NE:
            return boolean(True)
        return apply({Op.LT: Op.LE, Op.GT: Op.GE}.get(op, op), x, y)

    return normal_form(lift_choices(expr), atom)


def with_margin(expr: Expr, margin: Fraction) -> Expr:
    """A subset of ``expr`` where each inequality holds by at least ``margin`` (for robust witnesses)."""
    eps = num(margin)

    def atom(op: Op, x: Expr, y: Expr) -> Expr:
        if op in (Op.LT, Op.LE):
            return apply(Op.LE, apply(Op.ADD, x, eps), y)
        if op in (Op.GT, Op.GE):
            return apply(Op.GE, x, apply(Op.ADD, y, eps))
        if op is Op.NE:
            return apply(Op.OR, apply(Op.GE, x, apply(Op.ADD, y, eps)), apply(Op.LE, apply(Op.ADD, x, eps), y))
        return apply(op, x, y)

    return normal_form(lift_choices(expr), atom)
