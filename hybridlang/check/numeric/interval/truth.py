"""Three-valued comparisons of intervals: does ``a < b`` hold at every pair of points, at none, or is
it unknown? ``True`` / ``False`` / ``None``, combined with ``and3`` / ``or3`` / ``not3`` of
``ir.kleene``; ``certainly`` and ``possibly`` turn a truth into a decision.
"""

from __future__ import annotations

from ....ir.kleene import not3
from .core import Interval

Truth = bool | None  # True: everywhere on the box, False: nowhere, None: unknown


def lt(a: Interval, b: Interval) -> Truth:
    """``a < b``: True if it holds for every pair of points, False if for none, else None."""
    if a.hi < b.lo:
        return True
    if a.lo >= b.hi:
        return False
    return None


def le(a: Interval, b: Interval) -> Truth:
    if a.hi <= b.lo:
        return True
    if a.lo > b.hi:
        return False
    return None


def gt(a: Interval, b: Interval) -> Truth:
    return lt(b, a)


def ge(a: Interval, b: Interval) -> Truth:
    return le(b, a)


def eq(a: Interval, b: Interval) -> Truth:
    if a.lo == a.hi == b.lo == b.hi:
        return True
    if a.hi < b.lo or b.hi < a.lo:
        return False
    return None


def ne(a: Interval, b: Interval) -> Truth:
    return not3(eq(a, b))


def certainly(v: Truth) -> bool:
    return v is True


def possibly(v: Truth) -> bool:
    return v is not False


def certainly_lt(a: Interval, b: Interval) -> bool:
    return lt(a, b) is True


def certainly_le(a: Interval, b: Interval) -> bool:
    return le(a, b) is True


def certainly_gt(a: Interval, b: Interval) -> bool:
    return lt(b, a) is True


def certainly_ge(a: Interval, b: Interval) -> bool:
    return le(b, a) is True


def possibly_lt(a: Interval, b: Interval) -> bool:
    return lt(a, b) is not False


def possibly_le(a: Interval, b: Interval) -> bool:
    return le(a, b) is not False


def possibly_gt(a: Interval, b: Interval) -> bool:
    return lt(b, a) is not False


def possibly_ge(a: Interval, b: Interval) -> bool:
    return le(b, a) is not False
