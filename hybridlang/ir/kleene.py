"""Three-valued (Kleene) logic on the IR: the one walker every backend decides conditions with.

A condition's truth on a region of states (an interval box, a Taylor-model flowpipe, the states
a simulator's event location is sure of) is ``True`` (holds at every point), ``False`` (fails at
every point) or ``None`` (not decided there). The backends differ only in how they decide a
comparison; the connectives are the same everywhere, so the simulator and the checker cannot
disagree about what ``and``, ``or``, ``implies``, ``not`` and a boolean ``if`` mean:

    not None = None
    a and b  = False if either is False, True if both are True, else None
    a or b   = True if either is True, False if both are False, else None
    a implies b = (not a) or b
    if c then p else q = p if c, q if not c; where c is open, p if p == q, else None
"""

from __future__ import annotations

from collections.abc import Callable

from ..errors import InternalError
from .nodes import COMPARISONS, Expr, Op, Type

Truth = bool | None


def not3(a: Truth) -> Truth:
    return None if a is None else not a


def and3(a: Truth, b: Truth) -> Truth:
    if a is False or b is False:
        return False
    if a is True and b is True:
        return True
    return None


def or3(a: Truth, b: Truth) -> Truth:
    if a is True or b is True:
        return True
    if a is False and b is False:
        return False
    return None


def implies3(a: Truth, b: Truth) -> Truth:
    return or3(not3(a), b)


# the truth of ``a op b`` given the sign of a - b ("lt": < 0, "le": <= 0, "gt": > 0, "ge": >= 0);
# None where that sign does not decide it
TRUTH_BY_SIGN: dict[Op, dict[str, Truth]] = {
    Op.LT: {"lt": True, "le": None, "gt": False, "ge": False},
    Op.LE: {"lt": True, "le": True, "gt": False, "ge": None},
    Op.GT: {"lt": False, "le": False, "gt": True, "ge": None},
    Op.GE: {"lt": False, "le": None, "gt": True, "ge": True},
    Op.EQ: {"lt": False, "le": None, "gt": False, "ge": None},
    Op.NE: {"lt": True, "le": None, "gt": True, "ge": None},
}


def kleene(expr: Expr, atom: Callable[[Expr], Truth], *, mode: Callable[[Expr], Truth] | None = None) -> Truth:
    """The truth of the condition ``expr``, each comparison decided by ``atom`` (each node once)
    and each mode test by ``mode`` (by default: not decided). Every operator of a condition is
    handled here; anything else is a bug of the caller, reported loudly."""
    memo: dict[int, Truth] = {}

    def go(e: Expr) -> Truth:
        key = id(e)
        if key not in memo:
            memo[key] = node(e)
        return memo[key]

    def node(e: Expr) -> Truth:
        op = e.op
        if op is Op.BOOL:
            return bool(e.payload)
        if op in COMPARISONS:
            return atom(e)
        if op is Op.NOT:
            return not3(go(e.args[0]))
        if op is Op.AND:
            a = go(e.args[0])
            return False if a is False else and3(a, go(e.args[1]))
        if op is Op.OR:
            a = go(e.args[0])
            return True if a is True else or3(a, go(e.args[1]))
        if op is Op.IMPLIES:
            a = go(e.args[0])
            return True if a is False else implies3(a, go(e.args[1]))
        if op is Op.ITE and e.type is Type.BOOL:
            c = go(e.args[0])
            if c is not None:
                return go(e.args[1] if c else e.args[2])
            p, q = go(e.args[1]), go(e.args[2])
            return p if p is not None and p == q else None
        if op is Op.MODE:
            return mode(e) if mode is not None else None
        raise InternalError(f"three-valued logic: {op.value} is not a condition")

    return go(expr)
