"""A mode vector (one mode per automaton) and what holds in it, specialised once.

Reach follows the system one mode combination at a time: the flows, the jumps that may leave
it, the invariants and the properties' conditions, each with its mode tests decided and the
constants at their midpoints (``ir.simplify.specialize``: a constant's exact value is kept by
the evaluator, the midpoint only settles tests on it).
"""

from __future__ import annotations

from dataclasses import dataclass

from ...ir.nodes import Expr, Jump, Op, System
from ...ir.rest import may_rest
from ...ir.simplify import specialize


@dataclass(frozen=True, eq=False)
class Transition:
    """A jump out of a mode vector: ``automaton`` (its index) goes to mode ``target`` (its
    index) when ``guard`` holds, the ``resets`` applied to the state it leaves."""

    automaton: int
    jump: Jump  # the IR's jump, for its names
    target: int
    guard: Expr  # specialised to the mode vector
    resets: tuple[tuple[str, Expr], ...]  # variable, new value (specialised)

    @property
    def name(self) -> str:
        return f"{self.jump.automaton}.{self.jump.source} -> {self.jump.target}"


@dataclass(frozen=True, eq=False)
class ModeVector:
    """What holds in one mode combination, specialised to it."""

    modes: tuple[int, ...]  # per automaton, the index of its mode
    names: dict[str, str]  # automaton -> mode name
    text: str  # "automaton.mode, ..." for messages
    flows: dict[str, Expr]  # variable -> its derivative (a variable with none stands still)
    jumps: tuple[Transition, ...]  # in declaration order; guards that are false here left out
    invariants: tuple[Expr, ...]
    conditions: tuple[Expr, ...]  # the properties' conditions, in the order of the properties
    rest_possible: bool  # the combination can be at rest (ir/rest.py)


class ModeVectors:
    """The mode vectors of a system met so far, each specialised once."""

    def __init__(self, system: System, conditions: list[Expr], consts: dict[str, float]):
        self.system = system
        self.conditions = conditions  # the properties' conditions (inlined)
        self.consts = consts  # each constant's midpoint
        self._cache: dict[tuple[int, ...], ModeVector] = {}

    def initial(self) -> tuple[int, ...]:
        return tuple(a.mode_names.index(a.initial) for a in self.system.automata)

    def __getitem__(self, modes: tuple[int, ...]) -> ModeVector:
        vector = self._cache.get(modes)
        if vector is None:
            vector = self._cache[modes] = self._specialise(modes)
        return vector

    def text(self, modes: tuple[int, ...]) -> str:
        return ", ".join(f"{a.name}.{a.modes[m].name}" for a, m in zip(self.system.automata, modes))

    def _specialise(self, modes: tuple[int, ...]) -> ModeVector:
        system = self.system
        names = {a.name: a.modes[m].name for a, m in zip(system.automata, modes)}

        def spec(e: Expr) -> Expr:
            return specialize(system.inline(e), names, self.consts, fold_numbers=False)

        flows: dict[str, Expr] = {}
        jumps: list[Transition] = []
        invariants: list[Expr] = []
        for ai, (a, m) in enumerate(zip(system.automata, modes)):
            mode = a.modes[m]
            for var, e in mode.flows.items():
                flows[var] = spec(e)
            for inv in mode.invariants:
                invariants.append(spec(inv.expr))
            for j in mode.jumps:
                g = spec(j.guard.expr)
                if g.op is Op.BOOL and not g.payload:
                    continue
                resets = tuple((v, spec(e)) for v, e in j.resets)
                jumps.append(Transition(ai, j, a.mode_names.index(j.target), g, resets))
        conditions = tuple(spec(c) for c in self.conditions)
        # may_rest: the combination can be at rest only if nothing reads time and the flows are
        # Lipschitz (rest.py); at_rest then needs every flow exactly zero on the region
        rest_possible = may_rest(flows.values(), [t.guard for t in jumps] + invariants)
        return ModeVector(modes, names, self.text(modes), flows, tuple(jumps), tuple(invariants), conditions, rest_possible)
