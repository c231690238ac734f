"""The exact query of one candidate run (``exactrun``'s rules 1.-5. and the failure), as z3
constraints over exact reals: its start fixed to rationals (``exactstart``), its mode sequence
read from the candidate's events, its segments' closed forms, and the evidence read from a
model. ``exactrun``'s docstring states the rules and their soundness; this module builds them.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from fractions import Fraction

import z3

from ...ir.modes import ModeGraph, ModeJump, Modes
from ...ir.nodes import Op, Property, PropertyKind, System, apply, conjunction
from ..smt.z3enc import (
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
    rational,
)
from ..verdict import Counterexample, Evidence, EvidenceMethod
from .exactmodel import Refused, check_no_stop, enclose, start_vector, value_in
from .exactstart import ExactStart


@dataclass
class Segment:
    modes: dict[str, str]
    state: dict[str, z3.ArithRef]  # at its start
    start: z3.ArithRef  # global time at its start
    dwell: z3.ArithRef
    polys: dict[str, Poly]
    along: PolyEncoder
    jumps: list[tuple[ModeJump, Cond]]  # the moves out of its modes in priority order, guards along the segment
    guards: Cond  # some current guard holds
    urgent: Cond  # some current guard of an urgent move holds (a may-move's does not stop the flow)
    invariant: Cond | None  # all invariants of the current modes hold (None: there are none)


def signature(move: ModeJump) -> tuple[tuple[int, int, int], ...]:
    """What the events of a move show: each part's automaton, source and target (moves with the
    same signature are the same jump in the candidate, any one of them with its own resets)."""
    return tuple((p.automaton, p.source, p.target) for p in move.parts)


def jumps_text(n: int) -> str:
    return f"{n} jump" if n == 1 else f"{n} jumps"


class ExactRun:
    """The exact constraints of the one run from the candidate's start along its jump sequence."""

    def __init__(self, system: System, prop: Property, cex: Counterexample):
        if prop.kind is not cex.kind:
            raise Refused(f"the counterexample is for a {cex.kind.value} property, not {prop.kind.value}")
        self.system, self.prop, self.cex = system, prop, cex
        self.symbols = Symbols(system, {p: z3.Real(f"param.{p}") for p in system.parameters})
        self.consts = Encoder(self.symbols)
        bound = prop.within if prop.within is not None else system.horizon
        if bound is None and prop.kind is PropertyKind.EVENTUALLY:
            raise Refused("eventually needs a time bound: give 'within T' or a horizon")
        self.bound_float = bound.value if bound is not None else None
        self.bound = self.consts.real(bound.expr) if bound is not None else None
        self.condition = system.inline(prop.condition.expr)
        self.graph = ModeGraph(system)
        self.moves: list[tuple[float, ModeJump]] = []  # the candidate's jumps as moves (a joint one: several events)
        self.vectors = self._mode_sequence()
        self.modes = [self.graph.vector(v).names for v in self.vectors]
        start = ExactStart(system, self.symbols, self.consts, cex, self.modes[0], self.graph.vector(self.vectors[0]).text)
        self.fixed, self.start_text, self.initial = start.fixed, start.text, start.initial
        self.segments: list[Segment] = []
        self.steps: list[list[z3.BoolRef]] = []  # the constraints of jump k (segment k and its end)
        self.lemmas: list[list[z3.BoolRef]] = []

    def for_property(self, prop: Property, cex: Counterexample) -> ExactRun:
        """This run (start, segments, jumps shared) against another property of the same bound."""
        if prop.kind is not cex.kind:
            raise Refused(f"the counterexample is for a {cex.kind.value} property, not {prop.kind.value}")
        other = copy.copy(self)
        other.prop, other.cex, other.condition = prop, cex, self.system.inline(prop.condition.expr)
        return other

    # -------------------------------------------------------- the modes

    def _mode_sequence(self) -> list[Modes]:
        """The vectors the run goes through, and ``moves``: the candidate's events read as the
        system's moves (a joint move on a shared label is one event per part, at one instant,
        automata in order: the longest move the next events match is taken; a grouping that is
        not the run's only makes the queries unsat, it cannot validate a false candidate)."""
        vector = start_vector(self.system, self.graph, self.cex)
        modes = self.graph.vector(vector).names
        out = [vector]
        events = self.cex.events
        i = 0
        while i < len(events):
            time, automaton, source, target = events[i]
            if automaton not in modes:
                raise Refused(f"jump {i + 1} of the counterexample names no automaton of the system: {automaton!r}")
            now = self.graph.vector(vector).names
            if now[automaton] != source:
                raise Refused(
                    f"jump {i + 1} of the counterexample leaves {automaton}.{source}, but {automaton} is in {now[automaton]}"
                )
            matching = [m for m in self.graph.leaving(vector) if self._matches(m, i)]
            if not matching:
                raise Refused(f"jump {i + 1} of the counterexample, {automaton}.{source} -> {target}, is no jump of the system")
            move = max(matching, key=lambda m: len(m.parts))  # (max: the first longest, in priority order)
            self.moves.append((float(time), move))
            vector = self.graph.successor(vector, move)
            out.append(vector)
            i += len(move.parts)
        return out

    def _matches(self, move: ModeJump, i: int) -> bool:
        """The events from i on are ``move``'s parts, in order, at one instant."""
        events = self.cex.events[i : i + len(move.parts)]
        if len(events) < len(move.parts):
            return False
        names = self.system.automata
        return all(
            (a, s, d) == (p.jump.automaton, p.jump.source, names[p.automaton].mode_names[p.target]) and t == events[0][0]
            for (t, a, s, d), p in zip(events, move.parts)
        )

    def attempts(self) -> list[int]:
        """The numbers of jumps of the prefixes to try, best first: the candidate's jumps up to its
        failure time (up to T for ``eventually``), then the prefixes nearest it."""
        events = self.moves
        at = self.bound_float if self.prop.kind is PropertyKind.EVENTUALLY else self.cex.time
        at = at if at is not None and math.isfinite(at) else math.inf
        slack = 1e-9 * max(1.0, abs(at)) if math.isfinite(at) else 0.0
        hint = sum(1 for e in events if e[0] <= at + slack)
        last = len(events)
        if self.bound_float is not None:  # a prefix whose last jump is well past the bound cannot fail before it
            last = sum(1 for e in events if e[0] <= self.bound_float + 1e-6 * max(1.0, abs(self.bound_float)))
        hint = min(hint, last)
        return sorted(range(last + 1), key=lambda n: (abs(n - hint), -n))

    # -------------------------------------------------------- segments

    def segment(self, k: int) -> Segment:
        while len(self.segments) <= k:
            self._add_segment()
        return self.segments[k]

    def _add_segment(self) -> None:
        k = len(self.segments)
        names = self.system.variable_names
        if k == 0:
            state = {v: rational(self.initial[v]) for v in names}
            start: z3.ArithRef = rational(0)
        else:
            state = {v: z3.Real(f"{v}@{k}") for v in names}
            start = z3.Real(f"time@{k}")
        modes = self.modes[k]
        polys = closed_form(self.symbols, modes, state, start)
        encoder = Encoder(self.symbols, variables=state, time=start, modes=modes)
        along = PolyEncoder(encoder, polys, Poly((start, rational(1))))
        jumps = [(m, condition(m.jump.guard.expr, along)) for m in self.graph.leaving(self.vectors[k])]
        guards = Node(Op.OR, tuple(g for _, g in jumps)) if jumps else z3.BoolVal(False)
        forcing = tuple(g for m, g in jumps if not m.jump.may)
        urgent = Node(Op.OR, forcing) if forcing else z3.BoolVal(False)
        invariants = [c.expr for a in self.system.automata for c in a.mode(modes[a.name]).invariants]
        invariant = condition(conjunction(invariants), along) if invariants else None
        self.segments.append(Segment(modes, state, start, z3.Real(f"dwell@{k}"), polys, along, jumps, guards, urgent, invariant))
        if k < len(self.moves):
            self._jump(k)

    def _end_encoder(self, seg: Segment, at) -> tuple[Encoder, dict[str, z3.ArithRef]]:
        end = {v: p.at(at) for v, p in seg.polys.items()}
        return Encoder(self.symbols, variables=end, time=seg.start + at, modes=seg.modes), end

    def _flows_to(self, seg: Segment, length, *, closed_guards: bool = False) -> list[z3.BoolRef]:
        """The run flows in ``seg`` from tau = 0 to ``length``: no urgent guard before it (a
        may-move's window may be waited through), the invariants before it (``closed_guards``: no
        guard at ``length`` either, nor anywhere before it, may-moves' included)."""
        out = [length >= 0]
        if seg.jumps:
            guards = seg.guards if closed_guards else seg.urgent
            out.append(z3.Not(exists_in(guards, length, self.symbols, closed=closed_guards)))
        if seg.invariant is not None:
            out.append(z3.Not(exists_in(Node(Op.NOT, (seg.invariant,)), length, self.symbols, closed=False)))
        return out

    def _stays_to(self, seg: Segment, length) -> list[z3.BoolRef]:
        """The run stays in ``seg`` through tau = ``length`` (T) with no jump at or before it.
        Without may-moves: no guard on [0, length] nor just after it, the invariants before it.
        With them (the run may wait through their windows): no *urgent* guard on [0, length] nor
        just after it, and the invariants on the closed [0, length] and just after it, so that no
        invariant forces a may-move at or before T either (an invariant that fails just after T
        would force one at T: ``x <= 3`` at x = 3)."""
        if not any(m.jump.may for m, _ in seg.jumps):
            out = self._flows_to(seg, length, closed_guards=True)
            return out + ([z3.Not(holds_right_of(seg.guards, length))] if seg.jumps else [])
        out = [length >= 0, z3.Not(exists_in(seg.urgent, length, self.symbols, closed=True))]
        out.append(z3.Not(holds_right_of(seg.urgent, length)))
        if seg.invariant is not None:
            out.append(z3.Not(exists_in(Node(Op.NOT, (seg.invariant,)), length, self.symbols, closed=True)))
            out.append(holds_right_of(seg.invariant, length))
        return out

    def _jump(self, k: int) -> None:
        """Segment k flows for d_k and ends with the candidate's jump k, taken by the rules."""
        seg = self.segments[k]
        taken = signature(self.moves[k][1])
        d = seg.dwell
        out = self._flows_to(seg, d)

        def enabled(guard: Cond) -> z3.BoolRef:
            return z3.Or(holds_at(guard, d), holds_right_of(guard, d))

        end_encoder, end = self._end_encoder(seg, d)
        nxt_state = {v: z3.Real(f"{v}@{k + 1}") for v in self.system.variable_names}
        choices = []
        for index, (move, guard) in enumerate(seg.jumps):
            if signature(move) != taken:
                continue
            # (a may-move before it that is enabled too may wait: only urgent ones take precedence)
            before = [z3.Not(enabled(g)) for m, g in seg.jumps[:index] if not m.jump.may]
            new = dict(move.jump.resets)
            values = [
                nxt_state[v] == (end_encoder.real(self.system.inline(new[v])) if v in new else end[v])
                for v in self.system.variable_names
            ]
            choices.append(z3.And(enabled(guard), *before, *values))
        out.append(z3.Or(*choices) if choices else z3.BoolVal(False))
        out.append(z3.Real(f"time@{k + 1}") == seg.start + d)
        self.steps.append(out)
        may = any(signature(move) == taken and move.jump.may for move, _ in seg.jumps)
        self.lemmas.append([] if may else self._root_lemma(seg))

    def _root_lemma(self, seg: Segment) -> list[z3.BoolRef]:
        """A positive dwell that ends with an urgent move ends at a root of an atom of a current
        urgent guard (true of the run: between roots every atom keeps its truth value, and the
        urgent guards false on [0, d) hold at d or just after it). Redundant; it pins the dwell
        for nlsat. A may-move is taken anywhere in its window: no lemma."""
        at = []
        for atom in atoms_of(seg.urgent):
            found = self.symbols.roots(atom.poly, poly_key(atom.poly))
            if found is None:
                return []
            at += [z3.And(r.exists, seg.dwell == r.value) for r in found]
        return [z3.Implies(seg.dwell > 0, z3.Or(*at) if at else z3.BoolVal(False))]

    # -------------------------------------------------------- the query

    def stage(self, k: int, pins: list[z3.BoolRef]) -> list[z3.BoolRef]:
        """Jump k from the exact values of the jumps before it (``pins``)."""
        self.segment(k)
        seg = self.segments[k]
        out = list(self.fixed) + pins + self.steps[k]
        if self.bound is not None:  # a jump past the bound is not needed (and for eventually not allowed)
            out.append(seg.start + seg.dwell <= self.bound)
        return out + self._sides()

    def near(self, k: int) -> list[z3.BoolRef]:
        """For a jump k that the candidate takes by a may-move: its instant within 1e-9 (relative)
        of the candidate's, which chose it in the window (any instant of the window is a run; this
        one is the run the candidate found to fail). Empty for an urgent move (its instant is the
        first at which it is enabled)."""
        time, move = self.moves[k]
        if not move.jump.may or not math.isfinite(time):
            return []
        seg = self.segment(k)
        slack = Fraction(1e-9) * max(Fraction(1), abs(Fraction(time)))
        at = seg.start + seg.dwell
        return [at >= rational(Fraction(time) - slack), at <= rational(Fraction(time) + slack)]

    def pins(self, model: z3.ModelRef, k: int) -> list[z3.BoolRef]:
        """The exact values of jump k's unknowns in ``model``: its dwell, the time and state after it."""
        nxt = self.segment(k + 1)
        terms = [self.segments[k].dwell, nxt.start, *(nxt.state[v] for v in self.system.variable_names)]
        return [t == value_in(model, t) for t in terms]

    def pin_count(self, n: int) -> int:
        return n * (2 + len(self.system.variable_names))

    def failure_pins(self, model: z3.ModelRef, n: int) -> list[z3.BoolRef]:
        return [self.tau == value_in(model, self.tau)] if self.prop.kind is not PropertyKind.EVENTUALLY else []

    def failure(self, n: int) -> list[z3.BoolRef]:
        """The failure in segment n after the first n jumps (their values pinned by the caller)."""
        last = self.segment(n)  # builds segments 0..n and the jumps 0..n-1
        out = list(self.fixed)
        self.tau = z3.Real(f"tau@{n}")
        tau = self.tau
        if self.prop.kind is PropertyKind.EVENTUALLY:
            for k in range(n):
                seg = self.segments[k]
                out.append(seg.start + seg.dwell <= self.bound)
                out.append(z3.Not(exists_in(condition(self.condition, seg.along), seg.dwell, self.symbols, closed=True)))
            length = self.bound - last.start
            out += [tau == length]
            out += self._stays_to(last, length)
            out.append(z3.Not(exists_in(condition(self.condition, last.along), length, self.symbols, closed=True)))
        else:
            target = self.condition if self.prop.kind is PropertyKind.REACHABLE else apply(Op.NOT, self.condition)
            out += self._flows_to(last, tau)
            out.append(holds_at(condition(target, last.along), tau))
            if self.bound is not None:
                out.append(last.start + tau <= self.bound)
        return out + self._sides()

    def query(self, n: int) -> list[z3.BoolRef]:
        """The whole exact query: the run's first n jumps, then the failure in segment n."""
        failure = self.failure(n)
        steps = [c for k in range(n) for c in self.steps[k]]
        return failure + steps

    def _sides(self) -> list[z3.BoolRef]:
        """The defining constraints of fresh terms, and the obligations (asserted: they must hold)."""
        return list(self.symbols.side) + [c for c, _ in self.symbols.obligations]

    # -------------------------------------------------------- the evidence

    def evidence(self, model: z3.ModelRef, n: int) -> Evidence:
        check_no_stop(model, [self.segments[k].dwell for k in range(n)])
        last = self.segments[n]
        modes = ", ".join(f"{a}.{m}" for a, m in last.modes.items())
        names = self.system.variable_names
        if self.prop.kind is PropertyKind.EVENTUALLY:
            high = enclose(model, self.bound)[1]
            return Evidence(
                method=EvidenceMethod.EXACT,
                time=(0.0, high),
                state={},
                modes=modes,
                summary=(
                    f"validated: an exact z3 model of the run from {self.start_text} with {jumps_text(n)} shows the "
                    f"condition never holds for t in [0, {self.bound_float:g}] (exact rationals, no relaxation)"
                ),
            )
        at = last.start + self.tau
        time = enclose(model, at)
        state = {v: enclose(model, last.polys[v].at(self.tau)) for v in names}
        what = "fails" if self.prop.kind is PropertyKind.ALWAYS else "holds"
        jumps = ", ".join(f"{enclose(model, self.segments[k].start + self.segments[k].dwell)[0]:.12g}" for k in range(n))
        return Evidence(
            method=EvidenceMethod.EXACT,
            time=time,
            state=state,
            modes=modes,
            summary=(
                f"validated: an exact z3 model of the run from {self.start_text} with {jumps_text(n)}"
                + (f" (at t = {jumps})" if n else "")
                + f" shows the condition {what} at t = {time[0]:.12g} in {modes} (exact rationals, no relaxation)"
            ),
        )
