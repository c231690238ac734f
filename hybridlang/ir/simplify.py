"""Rewrites of IR expressions before a backend reads them: mode tests folded under known modes,
boolean identities, and (for the simulator only) constant numeric subterms folded to floats.

The simulator's code generators and the checker's methods all specialize a condition or flow to
one combination of modes here; the checker passes ``fold_numbers=False`` (float folding is not
rigorous), so what it reads stays exact.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from .evaluate import EvaluationError, evaluate
from .nodes import COMPARISONS, Expr, Op, Type, apply, boolean, transform, walk


def specialize(expr: Expr, modes: Mapping[str, str], consts: Mapping[str, float], *, fold_numbers: bool = True) -> Expr:
    """Fold mode tests (under the given modes), boolean identities and (unless told not to, as the
    checker does, since float folding is not rigorous) constant numeric subterms."""

    def leaf(node: Expr) -> Expr | None:
        if node.op is Op.MODE:
            automaton, mode = node.payload  # type: ignore[misc]
            return boolean(modes[automaton] == mode)
        return None

    folded = transform(expr, leaf)
    return _simplify(folded, consts, fold_numbers)


def _is_static(node: Expr) -> bool:
    return all(n.op not in (Op.VAR, Op.PARAM, Op.TIME, Op.LET, Op.MODE) for n in walk(node))


def _simplify(expr: Expr, consts: Mapping[str, float], fold_numbers: bool = True) -> Expr:
    memo: dict[int, Expr] = {}

    def go(e: Expr) -> Expr:
        if id(e) in memo:
            return memo[id(e)]
        out = _simplify_node(e, [go(a) for a in e.args], consts, fold_numbers)
        memo[id(e)] = out
        return out

    return go(expr)


def _simplify_node(e: Expr, args: list[Expr], consts: Mapping[str, float], fold_numbers: bool = True) -> Expr:
    op = e.op
    if not args:
        return e
    if op is Op.AND:
        a, b = args
        if a.op is Op.BOOL:
            return b if a.payload else a
        if b.op is Op.BOOL:
            return a if b.payload else b
    elif op is Op.OR:
        a, b = args
        if a.op is Op.BOOL:
            return a if a.payload else b
        if b.op is Op.BOOL:
            return b if b.payload else a
    elif op is Op.IMPLIES:
        a, b = args
        if a.op is Op.BOOL:
            return b if a.payload else boolean(True)
        if b.op is Op.BOOL and b.payload:
            return b
    elif op is Op.NOT:
        if args[0].op is Op.BOOL:
            return boolean(not args[0].payload)
    elif op is Op.ITE:
        if args[0].op is Op.BOOL:
            return args[1] if args[0].payload else args[2]
    rebuilt = e if all(x is y for x, y in zip(args, e.args)) else apply(op, *args)
    if not fold_numbers:
        return rebuilt
    if rebuilt.type is Type.REAL and op not in (Op.NUM, Op.CONST, Op.PI) and all(_is_static(a) for a in args):
        try:
            value = float(evaluate(rebuilt, consts=consts))
        except EvaluationError:
            return rebuilt  # leave it: the error shows at run time, where it is reported
        if math.isfinite(value):
            return _float_node(value)
    if rebuilt.type is Type.BOOL and op in COMPARISONS and all(_is_static(a) for a in args):
        try:
            return boolean(bool(evaluate(rebuilt, consts=consts)))
        except EvaluationError:
            return rebuilt
    return rebuilt


def _float_node(value: float) -> Expr:
    return Expr(Op.NUM, payload=_ExactFloat(value))


class _ExactFloat(float):
    """A folded float constant (printed with repr, never re-parsed)."""
