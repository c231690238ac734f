"""When a combination of modes is *at rest*: the one rule, shared by the checker's claims.

A state is at rest when no run from it moves again: every variable keeps its value for all
future time and the current modes keep theirs. The checker uses this to extend a verdict from
the instant of rest to all time, so the rule must be sound:

1. ``time`` is a state whose derivative is 1. A flow, guard or invariant that reads ``time``
   (directly, or through a ``let``, ``max``, ``min``, ``if``... once the lets are inlined) can
   change while the variables stand still, so such a combination is never at rest.
2. Every flow is exactly zero on the whole current region (the checker evaluates this on its
   enclosures; a float that rounds to 0 is not enough).
3. The flows are locally Lipschitz, so that the constant solution is the *only* solution from
   that state: ``x' = sqrt(x)`` is zero at ``x = 0`` and yet ``x = t^2 / 4`` also solves it.
   Square roots, fractional powers, ``asin`` / ``acos`` (not Lipschitz at +-1), ``log``,
   ``if`` (a discontinuous right side) and comparisons in flows rule a combination out.

This module decides 1 and 3 on the IR; 2 is the caller's, on its own arithmetic.
"""

from __future__ import annotations

from collections.abc import Iterable

from .nodes import Expr, Op, walk

# operators whose flows are locally Lipschitz wherever they are defined and finite
_NOT_LIPSCHITZ = frozenset({Op.SQRT, Op.ASIN, Op.ACOS, Op.LOG, Op.ITE, Op.LT, Op.LE, Op.GT, Op.GE, Op.EQ, Op.NE})


def reads_time(exprs: Iterable[Expr]) -> bool:
    """Whether any of the (inlined) expressions reads ``time``."""
    return any(node.op is Op.TIME for e in exprs for node in walk(e))


def lipschitz(flow: Expr) -> bool:
    """Whether a flow's right side is built only from locally Lipschitz operators (integer
    powers only)."""
    for node in walk(flow):
        if node.op in _NOT_LIPSCHITZ:
            return False
        if node.op is Op.POW:
            exponent = node.args[1]
            if exponent.op is not Op.NUM or exponent.payload.denominator != 1:
                return False
    return True


def may_rest(flows: Iterable[Expr], conditions: Iterable[Expr]) -> bool:
    """Whether a combination of modes with these (inlined, specialised) flows and guards and
    invariants can be at rest at all: nothing reads ``time`` and every flow is Lipschitz. The
    caller still has to show every flow is exactly zero on its region."""
    flows = list(flows)
    return not reads_time(flows) and not reads_time(conditions) and all(lipschitz(f) for f in flows)
