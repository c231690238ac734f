"""Mode vectors: one mode per automaton, the jumps that leave them and the vectors they reach.

This is the one place that knows the discrete structure of a ``System``:

* a ``ModeVector`` is the index of each automaton's current mode (``modes``), with its names
  (``{automaton: mode}``) and its text for messages (``"A.m, B.n"``);
* ``ModeGraph.leaving(modes)`` gives the moves that leave a vector as ``ModeJump`` records, in
  the language's priority order: automata in declaration order, then each current mode's jumps
  in declaration order (the simulator takes the first enabled one). A move is one local jump, or
  the jumps on a shared label taken together (synchronisation): one ``JumpPart`` per automaton
  whose alphabet (the labels on its jumps) has the label, each leaving that automaton's current
  mode; the move takes the place of its first part, its combinations in lexicographic order;
* ``ModeGraph.successor`` is the vector a move leads to, and ``Numbering`` numbers the vectors
  the jump graph reaches from the initial ones (guards ignored) on discovery, with an optional
  cap (``TooManyVectors``);
* ``specialise`` gives a vector's flows, jumps (guards that are false in it left out) and
  invariants with its mode tests decided (``ir.simplify.specialize``): what the simulator's code
  generator and the flowpipe analysis compile.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

from .evaluate import EvaluationError, evaluate
from .initial import conditions_in, starts_nowhere
from .nodes import Condition, Expr, Jump, Mode, Op, System, conjunction
from .simplify import specialize

Modes = tuple[int, ...]  # per automaton, the index of its current mode


@dataclass(frozen=True)
class ModeVector:
    """One combination of modes: per automaton (in declaration order) the index of its mode."""

    modes: Modes
    names: dict[str, str] = field(compare=False)  # automaton -> mode name
    text: str = field(compare=False)  # "automaton.mode, ..." for messages


@dataclass(frozen=True)
class JumpPart:
    """One automaton's part of a move: automaton ``automaton`` (its index) takes ``jump`` from
    mode ``source`` to mode ``target`` (indices)."""

    automaton: int
    jump: Jump  # the IR's jump of that automaton
    source: int
    target: int


@dataclass(frozen=True)
class ModeJump:
    """A move of the system: one local jump (one part), or the jumps on a shared label that are
    taken together (one part per automaton whose alphabet has the label, automata in order)."""

    parts: tuple[JumpPart, ...]
    # the move as one IR jump: for a local jump the jump itself; for a joint move the first
    # part's names and span, the parts' guards conjoined, their resets united (all read the state
    # before the move), ``may`` only if every part is
    jump: Jump
    reset_vars: tuple[int, ...]  # the variables (indices) its resets assign, as written
    number: int = field(default=0, compare=False)  # its place among all the system's moves

    @property
    def joint(self) -> bool:
        return len(self.parts) > 1

    @property
    def label(self) -> str | None:
        return self.jump.label

    @property
    def name(self) -> str:
        """``A.m -> n`` for a local jump, ``A.m -> n & B.p -> q on hop`` for a joint move."""
        text = " & ".join(f"{p.jump.automaton}.{p.jump.source} -> {p.jump.target}" for p in self.parts)
        return f"{text} on {self.label}" if self.joint else text


def joint_jump(jumps: tuple[Jump, ...]) -> Jump:
    """The IR jump of a move whose parts are ``jumps`` (one: the jump itself)."""
    if len(jumps) == 1:
        return jumps[0]
    first = jumps[0]
    guard = Condition(conjunction([j.guard.expr for j in jumps]), first.guard.span)
    resets = tuple(r for j in jumps for r in j.resets)
    return Jump(first.automaton, first.source, first.target, guard, resets, first.span, all(j.may for j in jumps), first.label)


def shared_labels(system: System) -> dict[str, tuple[int, ...]]:
    """Each label on jumps of two automata or more -> those automata (indices, in order): the
    labels whose jumps synchronise. A label of one automaton is local."""
    users: dict[str, list[int]] = {}
    for ai, a in enumerate(system.automata):
        for label in dict.fromkeys(j.label for m in a.modes for j in m.jumps if j.label is not None):
            users.setdefault(label, []).append(ai)
    return {label: tuple(ais) for label, ais in users.items() if len(ais) > 1}


class TooManyVectors(Exception):
    """The jump graph reaches more mode vectors than the cap allows."""

    def __init__(self, cap: int):
        super().__init__(f"more than {cap} combinations of modes")
        self.cap = cap


class ModeGraph:
    """The mode vectors of a system and the jumps between them (guards ignored)."""

    def __init__(self, system: System):
        self.system = system
        self.var_index = {v.name: v.index for v in system.variables}
        self.shared = shared_labels(system)
        # per automaton and mode, per jump (in order): the moves it is the first part of
        self._leaving_mode: dict[tuple[int, int], tuple[tuple[ModeJump, ...], ...]] = {}
        moves: list[ModeJump] = []
        for ai, a in enumerate(system.automata):
            for mi, mode in enumerate(a.modes):
                per_jump = []
                for j in mode.jumps:
                    start = len(moves)
                    for parts in self._combinations(ai, mi, j):
                        moves.append(self._move(parts, len(moves)))
                    per_jump.append(tuple(moves[start:]))
                self._leaving_mode[ai, mi] = tuple(per_jump)
        self.jumps: tuple[ModeJump, ...] = tuple(moves)  # every move, ``number`` its position
        self._vectors: dict[Modes, ModeVector] = {}
        self._initial_vectors: tuple[ModeVector, ...] | None = None

    def _part(self, ai: int, mi: int, j: Jump) -> JumpPart:
        return JumpPart(ai, j, mi, self.system.automata[ai].mode_names.index(j.target))

    def _combinations(self, ai: int, mi: int, j: Jump) -> list[tuple[JumpPart, ...]]:
        """The parts of the moves jump ``j`` (of automaton ai's mode mi) is the first part of, in
        lexicographic order: none where an earlier automaton has its label (the move is listed
        there), one (itself) for a local jump."""
        users = self.shared.get(j.label) if j.label is not None else None
        if users is None:
            return [(self._part(ai, mi, j),)]
        if users[0] != ai:
            return []
        choices: list[list[JumpPart]] = [[self._part(ai, mi, j)]]
        for bi in users[1:]:
            b = self.system.automata[bi]
            choices.append([self._part(bi, bm, k) for bm, mode in enumerate(b.modes) for k in mode.jumps if k.label == j.label])
        return list(itertools.product(*choices))

    def _move(self, parts: tuple[JumpPart, ...], number: int) -> ModeJump:
        jump = joint_jump(tuple(p.jump for p in parts))
        return ModeJump(parts, jump, tuple(self.var_index[v] for v, _ in jump.resets), number)

    def initial(self) -> ModeVector:
        """The first initial vector (in declaration order, ``initial_vectors``)."""
        return self.initial_vectors()[0]

    def initial_vectors(self) -> tuple[ModeVector, ...]:
        """Every combination of the automata's initial modes (a run may start in any), but those
        whose initial conditions are false once their mode tests are decided (ir/initial.py:
        ``initial A.M and x <= 1`` starts nowhere in A.N), in declaration order."""
        if self._initial_vectors is None:
            choices = [[a.mode_names.index(m) for m in (a.initials or (a.initial,))] for a in self.system.automata]
            vectors = tuple(self.vector(tuple(c)) for c in itertools.product(*choices))
            kept = tuple(v for v in vectors if not starts_nowhere(conditions_in(self.system, v.names)))
            self._initial_vectors = kept or vectors[:1]  # (the compiler ensures one combination holds the nominal start)
        return self._initial_vectors

    def start_vectors(
        self, initial: Mapping[str, float], params: Mapping[str, float], consts: Mapping[str, float]
    ) -> list[ModeVector]:
        """The initial vectors a run from ``initial`` may start in, in declaration order: those
        whose initial conditions and invariants hold there (in floating point), as SpaceEx
        intersects the initial set with the invariants; else the first whose conditions hold,
        else the first (the simulator's run then stops at once on the invariant)."""
        vectors = self.initial_vectors()
        if len(vectors) == 1:
            return list(vectors)
        within: list[ModeVector] = []
        out: list[ModeVector] = []
        for v in vectors:
            if not _holds(conditions_in(self.system, v.names), initial, params, consts, v.names):
                continue
            within.append(v)
            invariants = [self.system.inline(c.expr) for m in self.current(v.modes) for c in m.invariants]
            if _holds(invariants, initial, params, consts, v.names):
                out.append(v)
        return out or within[:1] or list(vectors[:1])

    def vector(self, modes: Modes) -> ModeVector:
        found = self._vectors.get(modes)
        if found is None:
            automata = self.system.automata
            if len(modes) != len(automata):
                raise ValueError(f"a mode vector needs {len(automata)} modes, not {len(modes)}")
            names = {a.name: a.modes[m].name for a, m in zip(automata, modes)}
            text = ", ".join(f"{a}.{m}" for a, m in names.items())
            found = self._vectors[modes] = ModeVector(modes, names, text)
        return found

    def current(self, modes: Modes) -> tuple[Mode, ...]:
        """The IR's current mode of each automaton."""
        return tuple(a.modes[m] for a, m in zip(self.system.automata, modes, strict=True))

    def leaving(self, modes: Modes) -> tuple[ModeJump, ...]:
        """The moves out of the current modes, in priority order: automata, then declaration
        order of jumps; a joint move at its first part's place, only where every part leaves its
        automaton's current mode."""
        return tuple(
            move
            for ai, m in enumerate(modes)
            for moves in self._leaving_mode[ai, m]
            for move in moves
            if all(modes[p.automaton] == p.source for p in move.parts)
        )

    def successor(self, modes: Modes, jump: ModeJump) -> Modes:
        """The vector after ``jump`` (one of ``leaving(modes)``)."""
        return successor(modes, jump)


def successor(modes: Modes, jump: ModeJump) -> Modes:
    """The vector after ``jump`` (one of the moves leaving ``modes``): each part's automaton in
    its target mode."""
    out = list(modes)
    for part in jump.parts:
        out[part.automaton] = part.target
    return tuple(out)


class Step(NamedTuple):
    """A jump out of a numbered vector: its ``number`` among the system's jumps, the IR jump and
    the number of the vector it leads to."""

    number: int
    jump: Jump
    target: int


class Numbering:
    """The vectors the jump graph reaches from the initial ones, numbered on discovery (the
    initial vectors are 0 .. initial_count - 1, every combination of the automata's initial
    modes; a vector gets the next number when a ``steps`` call first meets it)."""

    def __init__(self, graph: ModeGraph, cap: int | None = None):
        self.graph = graph
        self.cap = cap
        starts = graph.initial_vectors()
        self.vectors: list[ModeVector] = list(starts)
        self.index: dict[Modes, int] = {v.modes: k for k, v in enumerate(starts)}
        self.initial_count = len(starts)  # the initial vectors are 0 .. initial_count - 1
        self._by_depth: list[set[int]] = [set(range(len(starts)))]

    def number(self, modes: Modes) -> int:
        k = self.index.get(modes)
        if k is None:
            if self.cap is not None and len(self.vectors) >= self.cap:
                raise TooManyVectors(self.cap)
            k = self.index[modes] = len(self.vectors)
            self.vectors.append(self.graph.vector(modes))
        return k

    def steps(self, k: int) -> list[Step]:
        """Every jump of vector k's modes, in priority order, with the vector it leads to."""
        modes = self.vectors[k].modes
        graph = self.graph
        return [Step(j.number, j.jump, self.number(graph.successor(modes, j))) for j in graph.leaving(modes)]

    def at_depth(self, n: int) -> set[int]:
        """The vectors some sequence of exactly n jumps leads to."""
        while len(self._by_depth) <= n:
            self._by_depth.append({s.target for k in self._by_depth[-1] for s in self.steps(k)})
        return self._by_depth[n]

    def reachable(self) -> list[int]:
        """Every vector some sequence of jumps leads to from an initial one (sorted numbers)."""
        seen, todo = set(range(self.initial_count)), list(range(self.initial_count))
        while todo:
            for s in self.steps(todo.pop()):
                if s.target not in seen:
                    seen.add(s.target)
                    todo.append(s.target)
        return sorted(seen)


# ---------------------------------------------------------------- specialised to a vector


@dataclass(frozen=True)
class SpecialJump:
    """A move that may fire in a vector, its guard and resets specialised to it."""

    leaving: ModeJump
    guard: Expr
    resets: tuple[tuple[str, Expr], ...]  # variable, new value


@dataclass(frozen=True)
class SpecialInvariant:
    expr: Expr  # specialised
    text: str  # "'<its text>' of automaton.mode", for messages


@dataclass(frozen=True)
class Specialised:
    """A vector's flows, jumps and invariants with its mode tests decided."""

    flows: dict[str, Expr]  # variable -> derivative (automata in order; a variable with none: 0)
    jumps: tuple[SpecialJump, ...]  # priority order; the guards that are false here left out
    invariants: tuple[SpecialInvariant, ...]  # of every current mode, automata in order


def specialise(
    graph: ModeGraph,
    modes: Modes,
    consts: Mapping[str, float],
    *,
    fold_numbers: bool = True,
    inline: Callable[[Expr], Expr] | None = None,
) -> Specialised:
    """Vector ``modes`` specialised: each expression inlined (``inline``, by default the
    system's), then ``specialize``d to the vector's mode names with ``consts``."""
    system = graph.system
    names = graph.vector(modes).names
    inlined = inline or system.inline

    def spec(e: Expr) -> Expr:
        return specialize(inlined(e), names, consts, fold_numbers=fold_numbers)

    flows: dict[str, Expr] = {}
    invariants: list[SpecialInvariant] = []
    for a, m in zip(system.automata, modes):
        mode = a.modes[m]
        for var, e in mode.flows.items():
            flows[var] = spec(e)
        for inv in mode.invariants:
            invariants.append(SpecialInvariant(spec(inv.expr), f"'{inv.text}' of {a.name}.{mode.name}"))
    jumps: list[SpecialJump] = []
    for j in graph.leaving(modes):
        g = spec(j.jump.guard.expr)
        if g.op is Op.BOOL and not g.payload:
            continue  # can never fire in this combination of modes
        jumps.append(SpecialJump(j, g, tuple((v, spec(e)) for v, e in j.jump.resets)))
    return Specialised(flows, tuple(jumps), tuple(invariants))


def _holds(conditions, initial: Mapping[str, float], params: Mapping[str, float], consts, modes: Mapping[str, str]) -> bool:
    """Whether every condition holds at a start (one with no value there does not)."""
    try:
        return all(evaluate(e, variables=initial, params=params, consts=consts, modes=modes) for e in conditions)
    except EvaluationError:
        return False
