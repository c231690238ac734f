"""Properties as reach is asked them (``PropertyGoal``) and what has been shown of each so far
(``PropertyState``, with a ``Witness`` for an eventually property)."""

from __future__ import annotations

from dataclasses import dataclass

from ...ir.nodes import Expr, PropertyKind


@dataclass(frozen=True)
class PropertyGoal:
    """A property as reach is asked it: its condition (inlined) up to the bound."""

    name: str
    kind: PropertyKind
    condition: Expr
    bound: float


@dataclass
class PropertyState:
    name: str
    kind: PropertyKind
    condition: Expr  # inlined
    bound: float  # check times up to this
    ok: bool = True  # always: no possible violation seen; reachable: no possible hit seen
    satisfied: bool = False  # eventually: satisfied on the current branch
    reason: str = ""
    witness: Witness | None = None  # eventually: where it was first shown to hold (the last branch's)

    @classmethod
    def of(cls, goal: PropertyGoal) -> PropertyState:
        return cls(goal.name, goal.kind, goal.condition, goal.bound)


@dataclass(frozen=True)
class Witness:
    """A region of the flowpipe on which a condition was decided true: a time range, the state's
    ranges there and the modes."""

    time: tuple[float, float]
    state: tuple[tuple[float, float], ...]  # per variable, in declaration order
    modes: str
