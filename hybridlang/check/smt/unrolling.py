"""bmc's unrolling: the constraints of runs with n jumps, as z3 formulas (pure: it only builds them).

Per segment i: a mode vector, a dwell d_i >= 0, the closed-form state along [0, d_i]
(``z3enc.closed_form``), urgency and the invariants on [0, d_i) (``z3enc.exists_in``), and the
jump that ends it with its resets (see ``bmc``'s module doc for what the encoding means).
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import z3

from ...ir.initial import conditions_in
from ...ir.modes import ModeJump, Step
from ...ir.nodes import Expr, Jump, Op, System, apply, conjunction, walk
from .z3enc import (
    Cond,
    Encoder,
    Node,
    Poly,
    PolyEncoder,
    Symbols,
    atoms_of,
    closed_form,
    condition,
    exists_in,
    holds_at,
    holds_right_of,
    poly_key,
    relaxed,
)


class ModeVectors(Protocol):
    """The combinations of modes of a run, numbered (``bmc.ModeSpace``)."""

    automata: tuple[str, ...]
    jumps: tuple[ModeJump, ...]  # the moves (ir.modes): a local jump or a joint one
    initial_count: int  # the initial vectors are numbered 0 .. initial_count - 1

    def modes(self, k: int) -> dict[str, str]: ...

    def successors(self, k: int) -> list[Step]: ...

    def at_depth(self, n: int) -> set[int]: ...


class LemmaKind(enum.Enum):
    """Redundant lemmas (true of every run of the system): z3's nonlinear solver is much faster
    with some of them on some queries and slower on others, so the attempts of a query vary them."""

    ROOT = "dwell at a root"  # a jump after a positive dwell happens at a root of its guard's atoms
    CLOSURE = "invariant at the end"  # what holds on [0, d) holds at d in its relaxation


class Lemma(NamedTuple):
    kind: LemmaKind
    formula: z3.BoolRef


@dataclass
class Segment:
    """The z3 symbols of one segment of a run: it starts after jump i - 1 and ends with jump i."""

    state: dict[str, z3.ArithRef]  # at its start
    start: z3.ArithRef  # global time at its start
    dwell: z3.ArithRef
    mode: z3.ArithRef  # index into ModeSpace.vectors
    jump: z3.ArithRef  # the jump that ends it: an id into ModeSpace.jumps
    end: dict[str, z3.ArithRef]  # the state at its end, before the jump


class FlowJump(NamedTuple):
    """A jump leaving a segment's modes."""

    id: int  # into ModeSpace.jumps
    jump: Jump
    target: int  # the mode vector after it
    guard: Cond  # its guard along the segment


@dataclass
class Flow:
    """One segment under one mode vector: the closed form and the conditions along it."""

    polys: dict[str, Poly]
    along: PolyEncoder  # expressions as polynomials in tau along the segment
    jumps: list[FlowJump]
    guards: Cond  # some urgent jump's guard holds (a may-jump's does not stop the flow)
    any_guard: Cond  # some jump's guard holds, may-jumps' too
    invariant: Cond  # all invariants hold
    constraints: list[z3.BoolRef]  # the end state, urgency, invariants on [0, d)
    changes: Callable[[Expr], bool]  # does an expression change along the segment?


class Unrolling:
    """The constraints of runs with n jumps. ``keep`` holds on every jump segment's closed interval."""

    def __init__(self, system: System, space: ModeVectors, keep: Expr, bound: Expr | None, *, same_inputs: bool = False):
        self.system = system
        # the inputs' values at each jump (their only place in a run with closed forms: resets):
        # fresh at every jump, or with ``same_inputs`` one value for the whole run (a constant
        # signal, which the simulator can replay)
        self.same_inputs = same_inputs
        self._inputs: dict[int, dict[str, z3.ArithRef]] = {}
        self.space = space
        self.symbols = Symbols(system, {p: z3.Real(f"param.{p}") for p in system.parameters})
        self.consts = Encoder(self.symbols)
        self.keep = keep
        self.bound = self.consts.real(bound) if bound is not None else None
        self.segments: list[Segment] = []
        self._flows: dict[tuple[int, int], Flow] = {}
        self._keeps: dict[tuple[int, int, int], tuple[Expr, z3.BoolRef]] = {}  # the Expr keeps its id alive
        self._side_taken = 0
        self.lemmas: list[Lemma] = []

    # -------------------------------------------------------- symbols

    def segment(self, i: int) -> Segment:
        while len(self.segments) <= i:
            n = len(self.segments)
            names = self.system.variable_names
            self.segments.append(
                Segment(
                    state={v: z3.Real(f"{v}@{n}") for v in names},
                    start=z3.RealVal(0) if n == 0 else z3.Real(f"time@{n}"),
                    dwell=z3.Real(f"dwell@{n}"),
                    mode=z3.Int(f"modes@{n}"),
                    jump=z3.Int(f"jump@{n}"),
                    end={v: z3.Real(f"{v}@{n}.end") for v in names},
                )
            )
        return self.segments[i]

    def inputs_at(self, i: int) -> dict[str, z3.ArithRef]:
        """The value of each input at jump i: any value of its range (exact bounds), fresh at
        every jump unless ``same_inputs``; the ranges go to the side constraints."""
        key = 0 if self.same_inputs else i
        if key not in self._inputs:
            terms = self._inputs[key] = {}
            for name, inp in self.system.inputs.items():
                term = terms[name] = z3.Real(f"input.{name}" if self.same_inputs else f"input.{name}@{i}")
                low, high = self.consts.real(inp.range.low.expr), self.consts.real(inp.range.high.expr)
                self.symbols.side += [term >= low, term <= high]
        return self._inputs[key]

    def take_side(self) -> list[z3.BoolRef]:
        """The defining constraints of fresh terms created so far (assert them permanently)."""
        out = self.symbols.side[self._side_taken :]
        self._side_taken = len(self.symbols.side)
        return out

    # -------------------------------------------------------- the start

    def initial(self) -> list[z3.BoolRef]:
        out = self.parameter_ranges()
        seg = self.segment(0)
        for v in self.system.variables:
            out += self._within(seg.state[v.name], v.initial_set, v.nominal.expr)
        out.append(self.initial_conditions(seg))
        return out

    def initial_conditions(self, seg) -> z3.BoolRef:
        """The start's vector is an initial one, and ``initial COND`` holds on the start state
        and the parameters with its mode tests decided in that vector (ir/initial.py): a
        disjunction over the initial vectors, exact."""
        enc = Encoder(self.symbols, variables=seg.state, time=z3.RealVal(0))
        return z3.Or(
            *(
                z3.And(seg.mode == k, *(enc.boolean(e) for e in conditions_in(self.system, self.space.modes(k))))
                for k in range(self.space.initial_count)
            )
        )

    def _within(self, term, interval, nominal: Expr) -> list[z3.BoolRef]:
        if interval is None:
            return [term == self.consts.real(nominal)]
        return [term >= self.consts.real(interval.low.expr), term <= self.consts.real(interval.high.expr)]

    def parameter_ranges(self) -> list[z3.BoolRef]:
        out = []
        for p in self.system.parameters.values():
            out += self._within(self.symbols.params[p.name], p.range, p.nominal.expr)
        return out

    # -------------------------------------------------------- one segment under one mode vector

    def flow(self, i: int, k: int) -> Flow:
        """Segment i under mode vector k (cached: the violation query and the jump step share it)."""
        key = (i, k)
        if key not in self._flows:
            self._flows[key] = self._build_flow(i, k)
        return self._flows[key]

    def _build_flow(self, i: int, k: int) -> Flow:
        seg = self.segment(i)
        modes = self.space.modes(k)
        polys = closed_form(self.symbols, modes, seg.state, seg.start)
        start = Encoder(self.symbols, variables=seg.state, time=seg.start, modes=modes)
        along = PolyEncoder(start, polys, Poly((seg.start, z3.RealVal(1))))
        jumps = [FlowJump(jid, jump, target, condition(jump.guard.expr, along)) for jid, jump, target in self.space.successors(k)]
        invariants = [c.expr for a in self.system.automata for c in a.mode(modes[a.name]).invariants]
        urgent = [j for j in jumps if not j.jump.may]
        guards = Node(Op.OR, tuple(j.guard for j in urgent)) if urgent else z3.BoolVal(False)
        any_guard = Node(Op.OR, tuple(j.guard for j in jumps)) if jumps else z3.BoolVal(False)
        invariant = condition(conjunction(invariants), along)
        d = seg.dwell
        end = self.at_end(i, k)
        moving = {v for v, p in polys.items() if p.degree > 0}

        def changes(e: Expr) -> bool:
            return any(n.op is Op.TIME or (n.op is Op.VAR and n.payload in moving) for n in walk(self.system.inline(e)))

        constraints = [d >= 0, *(seg.end[v] == p.at(d) for v, p in polys.items())]
        if urgent:
            constraints.append(z3.Not(exists_in(guards, d, self.symbols, closed=False)))
        if invariants:
            constraints.append(z3.Not(exists_in(Node(Op.NOT, (invariant,)), d, self.symbols, closed=False)))
            at_end = end.boolean(relaxed(self.system.inline(conjunction(invariants)), changes))
            self.lemmas.append(Lemma(LemmaKind.CLOSURE, z3.Implies(z3.And(seg.mode == k, d > 0), at_end)))
        return Flow(polys, along, jumps, guards, any_guard, invariant, constraints, changes)

    def keeps(self, i: int, k: int, expr: Expr) -> z3.BoolRef:
        """``expr`` holds at every tau in [0, d_i] of segment i under vector k."""
        key = (i, k, id(expr))
        if key not in self._keeps:
            bad = condition(apply(Op.NOT, expr), self.flow(i, k).along)
            self._keeps[key] = (expr, z3.Not(exists_in(bad, self.segment(i).dwell, self.symbols, closed=True)))
        return self._keeps[key][1]

    def at_end(self, i: int, k: int) -> Encoder:
        seg = self.segment(i)
        return Encoder(
            self.symbols, variables=seg.end, time=seg.start + seg.dwell, modes=self.space.modes(k), inputs=self.inputs_at(i)
        )

    # -------------------------------------------------------- whole steps

    def jump_step(self, i: int) -> list[z3.BoolRef]:
        """Segment i flows, keeps ``keep``, and ends with one of its modes' jumps into segment i + 1.

        A jump may be taken at d when its guard's relaxation holds there (atoms that change along
        the segment made weak, their ``!=`` dropped): a closed superset of "the guard holds at d or
        just after d", the instants the simulator takes it.
        """
        seg, nxt = self.segment(i), self.segment(i + 1)
        d = seg.dwell
        out = [nxt.start == seg.start + d]
        if self.bound is not None:
            out.append(nxt.start <= self.bound)
        cases = []
        for k in sorted(self.space.at_depth(i)):
            flow, end = self.flow(i, k), self.at_end(i, k)
            choices = []
            for jid, jump, target, guard in flow.jumps:
                new = dict(jump.resets)
                values = [nxt.state[v] == (end.real(new[v]) if v in new else seg.end[v]) for v in self.system.variable_names]
                enabled = end.boolean(relaxed(self.system.inline(jump.guard.expr), flow.changes))
                choices.append(z3.And(seg.jump == jid, enabled, nxt.mode == target, *values))
                # (a may-jump is taken anywhere in its guard's window, not only where an atom vanishes)
                at_root = None if jump.may else self._at_a_root(d, guard)
                if at_root is not None:
                    self.lemmas.append(Lemma(LemmaKind.ROOT, z3.Implies(z3.And(seg.mode == k, seg.jump == jid, d > 0), at_root)))
            body = flow.constraints + [self.keeps(i, k, self.keep), any_of(choices)]
            cases.append(z3.And(seg.mode == k, *body))
        out.append(any_of(cases))
        return out

    def _at_a_root(self, d: z3.ArithRef, guard: Cond) -> z3.BoolRef | None:
        """d is a root of one of the guard's atoms (None: an atom of degree > 2).

        True of every jump after a positive dwell: between roots every atom keeps its sign, so a
        guard false on [0, d) that holds at d or just after it has an atom vanishing at d. It pins
        the dwell for z3.
        """
        at = []
        for atom in atoms_of(guard):
            found = self.symbols.roots(atom.poly, poly_key(atom.poly))
            if found is None:
                return None
            at += [z3.And(r.exists, d == r.value) for r in found]
        return any_of(at)

    def final_point(self, n: int, target: Expr) -> list[z3.BoolRef]:
        """Segment n flows for d_n and ``target`` holds at its end, at global time <= the bound."""
        seg = self.segment(n)
        cases = []
        for k in sorted(self.space.at_depth(n)):
            cases.append(z3.And(seg.mode == k, *self.flow(n, k).constraints, self.at_end(n, k).boolean(target)))
        out = [any_of(cases)]
        if self.bound is not None:
            out.append(seg.start + seg.dwell <= self.bound)
        return out

    def final_never(self, n: int, never: Expr) -> list[z3.BoolRef]:
        """Segment n keeps ``never`` on [0, d_n] and the run ends: at the bound, or by blocking."""
        seg = self.segment(n)
        end_time = seg.start + seg.dwell
        cases = []
        for k in sorted(self.space.at_depth(n)):
            f = self.flow(n, k)
            d = seg.dwell
            # at the bound, no urgent jump is due; a run blocks where no jump at all can leave
            at_bound = z3.And(end_time == self.bound, z3.Not(holds_at(f.guards, d)))
            blocks = z3.And(
                end_time < self.bound,
                z3.Not(holds_at(f.any_guard, d)),
                z3.Not(holds_right_of(f.any_guard, d)),
                z3.Or(z3.Not(holds_at(f.invariant, d)), z3.Not(holds_right_of(f.invariant, d))),
            )
            cases.append(z3.And(seg.mode == k, *f.constraints, self.keeps(n, k, never), z3.Or(at_bound, blocks)))
        return [any_of(cases)]


def any_of(items: list[z3.BoolRef]) -> z3.BoolRef:
    return z3.Or(*items) if items else z3.BoolVal(False)
