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

from collections.abc import Mapping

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
