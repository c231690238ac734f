"""The initial set of a combination of initial modes: the ``initial COND`` conditions with the
combination's mode tests decided.

An ``initial`` condition may test initial modes (``initial A.Cruise and x <= 1 or A.Climb and
x >= 2``): a run starts in a combination of the automata's initial modes at a state of the boxes
where every condition holds with its mode tests read in that combination. Every backend reads a
combination's conditions here (exact: no float folding, lets inlined), so that the simulator, the
sampler, the checker's methods, the evidence and the exports agree on what each combination starts
from. A combination whose conditions fold to ``false`` starts nowhere (``starts_nowhere``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from .evaluate import EvaluationError, evaluate
from .nodes import Expr, Op, System, walk
from .simplify import specialize


def each_condition_in(system: System, modes: Mapping[str, str]) -> tuple[Expr, ...]:
    """Each initial condition in the combination ``modes`` (automaton -> mode name), in order:
    lets inlined, mode tests decided."""
    return tuple(specialize(system.inline(c.expr), modes, {}, fold_numbers=False) for c in system.initial_conditions)


def conditions_in(system: System, modes: Mapping[str, str]) -> tuple[Expr, ...]:
    """``each_condition_in``, the ones that fold to ``true`` left out."""
    return tuple(e for e in each_condition_in(system, modes) if not (e.op is Op.BOOL and e.payload is True))


def starts_nowhere(conditions: tuple[Expr, ...]) -> bool:
    """Whether a combination's conditions (``conditions_in``) are false whatever the state."""
    return any(e.op is Op.BOOL and e.payload is False for e in conditions)


def reads_modes(system: System) -> bool:
    """Whether some initial condition tests a mode (the initial set differs by combination)."""
    return any(n.op is Op.MODE for c in system.initial_conditions for n in walk(c.expr))


Bounds = dict[str, tuple[float, float]]


def start_box(conditions: tuple[Expr, ...], consts: Mapping[str, float]) -> Bounds | None:
    """An outer box of the states where every condition holds (``conditions_in`` of one
    combination): per variable or parameter, the bounds its comparisons with constants give
    (``and`` meets them, ``or`` joins them; a name some alternative leaves free is absent); None
    when they leave no state. In floats and closed: for drawing starts from (the sampler rejects
    the draws outside the conditions themselves), never for a verdict."""
    out: Bounds | None = {}
    for c in conditions:
        out = _meet(out, _bounds(c, consts))
    return out


def _bounds(e: Expr, consts: Mapping[str, float]) -> Bounds | None:
    if e.op is Op.BOOL:
        return {} if e.payload else None
    if e.op is Op.AND:
        return _meet(_bounds(e.args[0], consts), _bounds(e.args[1], consts))
    if e.op is Op.OR:
        a, b = _bounds(e.args[0], consts), _bounds(e.args[1], consts)
        if a is None or b is None:
            return b if a is None else a
        return {n: (min(a[n][0], b[n][0]), max(a[n][1], b[n][1])) for n in a.keys() & b.keys()}
    if e.op not in _FLIPPED or len(e.args) != 2:
        return {}
    left, right = e.args
    op: Op = e.op
    if not _is_name(left):
        left, right, op = right, left, _FLIPPED[op]
    if not _is_name(left) or any(n.op in _STATE for n in walk(right)):
        return {}
    try:
        value = float(evaluate(right, consts=consts))
    except (EvaluationError, TypeError, ValueError):
        return {}
    low = value if op in (Op.GE, Op.GT, Op.EQ) else -math.inf
    high = value if op in (Op.LE, Op.LT, Op.EQ) else math.inf
    return {str(left.payload): (low, high)}


def _meet(a: Bounds | None, b: Bounds | None) -> Bounds | None:
    if a is None or b is None:
        return None
    out = dict(a)
    for n, (lo, hi) in b.items():
        old = out.get(n, (-math.inf, math.inf))
        out[n] = (max(old[0], lo), min(old[1], hi))
        if out[n][0] > out[n][1]:
            return None
    return out


def _is_name(e: Expr) -> bool:
    return e.op in (Op.VAR, Op.PARAM)


_STATE = (Op.VAR, Op.PARAM, Op.INPUT, Op.TIME, Op.LET, Op.MODE)
_FLIPPED = {Op.LE: Op.GE, Op.LT: Op.GT, Op.GE: Op.LE, Op.GT: Op.LT, Op.EQ: Op.EQ}
