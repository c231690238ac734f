"""Counterexamples validated by an exact z3 model of the one run, for flows with closed forms.

The second kind of evidence of issue 11 (the first is ``validate.py``'s Taylor-model enclosure).
It decides exactly what an enclosure cannot: guards true at one instant only (``x >= 1 and x <= 1``
while ``x' = 1``), touches at an extremum (``time - time^2 >= 0.25``; ``h >= 0.5`` at the apex of
``h = t - t^2/2``), several jumps at one instant.

What is checked. The candidate gives a start (``cex.initial``, ``cex.params``) and a sequence of
jumps (``cex.events``: time, automaton, from, to), read as the system's moves (``ir.modes``: a
joint move on a shared label is one event per part at one instant; "jump" below is a move, its
guard the parts' guards conjoined, its resets theirs). Its floating-point times are not used
(except to choose which prefix to try first and to group a joint move's events). The start is fixed
to exact rationals (``_start``): a value strictly inside its declared set is the exact rational of
its double, a value within 8 units in the last place of an end (the double nearest an end such as
1/3, on either side of it: the falsifier's corners) is that end, exactly, so the run starts inside
the set; any other value outside the set refuses the candidate; a value without
a declared set is its nominal value, exactly. Segment k of the run (before jump k) starts at state
s_k, global time t_k, modes M_k, and lasts d_k >= 0, all z3 unknowns but the start. With
``z3enc.closed_form`` x(tau) is the polynomial solution from s_k under M_k (the flows are nilpotent
polynomial vector fields: locally Lipschitz, so it is *the* solution) and the query states, with
``z3enc.exists_in`` / ``holds_at`` / ``holds_right_of`` (all exact: roots of atoms of degree <= 2
as algebraic numbers, a z3 quantifier beyond; never a relaxation):

1. urgency: no guard of a jump of M_k holds at any tau in [0, d_k);
2. the taken jump J (the event's automaton, source and target; if several jumps of that mode
   share the target, any one of them with its own resets) is *enabled* at d_k: its guard holds at
   d_k or on every instant of some (d_k, d_k + eps). With 1. this makes d_k the infimum of the
   instants at which some guard holds (strict and non-strict comparisons alike, language.md 7.7
   "Strict and non-strict", item 5: "a jump is enabled when its guard holds at the instant or just
   after it");
3. priority: every move before J in priority order (``ModeGraph.leaving``: the jumps of the
   automata declared before J's, then the jumps of J's mode written before J) is *not* enabled at d_k, in the same sense
   (neither at d_k nor on any right neighbourhood). A zero-time chain is a segment with d_k = 0,
   whose order starts again from the first automaton (7.4);
4. invariants of M_k hold at every tau in [0, d_k) (7.6: at d_k the jumps are taken first; a
   segment of length 0 inside a chain checks none);
5. s_{k+1} = the resets of J evaluated together on the state (and modes) before the jump, the
   other variables unchanged; t_{k+1} = t_k + d_k; M_{k+1} = M_k with each automaton of J's parts
   in its target.

These are the language's deterministic semantics (7.3-7.6; declaration order is the simulator's
legitimate choice among simultaneous jumps, see ``validate.py``): from a fixed start there is at
most one solution of 1.-5. for a given mode sequence, and it is the run. The failure, with T the
property's bound (``within``, else the horizon; taken from the IR's exact expression):

* ``always P`` / ``reachable Q``: for some prefix of n jumps, a tau >= 0 in segment n with
  no guard on [0, tau) and the invariants on [0, tau) (the run reaches tau), t_n + tau <= T, and
  not P (resp. Q) at tau. The jumps after the n-th are not needed and not checked;
* ``eventually P within T``: with the n jumps of the prefix at t_n <= T, not P on the closed
  [0, d_k] of every segment (the states before and after every jump), and the last segment
  reaches T: with L = T - t_n, no guard holds on [0, L] nor just after L (no jump at or before T
  could bring a state where P holds), the invariants hold on [0, L), and not P on [0, L].

How it is solved. The jumps are solved one at a time: jump k alone (1.-5.) from the exact values
found for jump k - 1 (rationals or algebraic numbers, asserted as equalities), so each query is
small; a jump that is unsat there is not the run's next jump, and longer prefixes are not tried.
Then the failure in segment n from the pinned values, and finally the *whole* query of the prefix
(all of 1.-5. for every jump, and the failure) with every unknown pinned to the values found: only
its ``sat`` is evidence. Which n is tried first comes from the floats (the candidate's jumps up to
its failure time, up to T for ``eventually``; then the prefixes nearest it; none whose last jump
lies well past T). These choices decide which exact queries are asked and make some of them
smaller (pinning only restricts a query): they can make a real counterexample go unvalidated,
never validate a false one. Each query is retried with new random seeds on doubling time slices,
with and without the redundant lemmas, as in bmc.

A ``sat`` answer is a model over exact reals (rationals and algebraic numbers) of these
constraints; the state at the failure is read from it and enclosed by doubles.

Soundness. The start is a point of the declared sets, and the side conditions of the encoding (a
divisor not zero, a sqrt argument not negative) are asserted. Take a model and show by induction
on k that its s_k, t_k are the real run's state and time when it enters segment k in modes M_k.
For k = 0 this is the start (every automaton in its initial mode at t = 0). Given it for k, the
real run follows the unique solution of the flows, which is the closed form, while no jump is
enabled and the invariants hold. By 1. and 2. d_k is the first instant at which a jump is enabled
(the infimum of the instants at which some guard holds), and by 4. the invariants hold before it,
so the real run reaches d_k and jumps there; the jumps enabled at d_k are those whose guard holds
at d_k or just after it, and by 3. J is the first of them in declaration order, the one the
semantics takes; by 5. s_{k+1} is the state after it. Hence the model's values are the real run's
(which also shows there is at most one model of a prefix), the failure condition of the model
holds at a state the real run visits at a time <= T (for ``eventually``: P fails at every state the
real run visits up to T, and no jump at T brings another), and the property really fails (or the
condition is really reached). Every constraint is exact: no comparison made weak, no ``!=``
dropped, no tolerance, no floating point. Redundant lemmas (a positive dwell ends at a root of an
atom of a current guard) and the pinned values only restrict the query: a model of the restricted
query is a model of the exact one. ``unsat``, ``unknown``, a time-out, a flow
without a polynomial closed form, an expression z3 cannot state exactly (``pi``, ``sin``, ...), a
start outside its set or a jump sequence that does not follow the modes: not validated, with the
reason. A run the language stops before the failure is refused too: more than 1000 jumps at one
instant (7.4), or 30 dwell times in a row each shorter than the one before (the accumulating jump
times of 7.8, refused whatever their limit).

A difference with the simulator, on purpose: inside a zero-time chain after a crossing, the
simulator evaluates the crossed atoms at their boundary only (7.7, "Strict and non-strict": ``x > 1``
does not hold in the chain) and takes a guard that holds just after the instant once the chain has
ended, while here every guard that holds at the instant or just after it is enabled within the
chain, in declaration order (the infimum rule, applied at every instant alike). Where the two orders
differ, a simulated run can be refused here (its jump sequence breaks 3.), or a run validated here
have jumps in another order than the simulator's replay.

Nothing here runs the simulator; the code shared with ``bmc`` is the exact encoder
(``z3enc``), not bmc's unrolling (which relaxes the jump rules for its proofs).
"""

from __future__ import annotations

import copy
import math
import time as _time
from dataclasses import dataclass, field

import z3

from ...ir.modes import ModeGraph, ModeJump, Modes
from ...ir.nodes import Op, Property, PropertyKind, System, apply, conjunction
from ..smt.solving import quantifier_free, solve_on_slices
from ..smt.z3enc import (
    Cond,
    Encoder,
    Node,
    NotPolynomial,
    Poly,
    PolyEncoder,
    Symbols,
    Unsupported,
    atoms_of,
    closed_form,
    condition,
    exists_in,
    holds_at,
    holds_right_of,
    poly_key,
    rational,
)
from ..verdict import Counterexample, Evidence, EvidenceMethod, Validation
from .exactmodel import Refused, check_no_stop, enclose, value_in
from .exactstart import ExactStart

DEFAULT_SECONDS = 60.0


class _OutOfTime(Exception):
    pass


@dataclass
class _Segment:
    modes: dict[str, str]
    state: dict[str, z3.ArithRef]  # at its start
    start: z3.ArithRef  # global time at its start
    dwell: z3.ArithRef
    polys: dict[str, Poly]
    along: PolyEncoder
    jumps: list[tuple[ModeJump, Cond]]  # the moves out of its modes in priority order, guards along the segment
    guards: Cond  # some current guard holds
    invariant: Cond | None  # all invariants of the current modes hold (None: there are none)


def validate_exact(
    system: System, prop: Property, cex: Counterexample, *, seconds: float = DEFAULT_SECONDS, shared: dict | None = None
) -> Validation:
    """Show with z3 over exact reals that the run from ``cex``'s start, with ``cex``'s jump
    sequence, fails ``prop`` (hits it, for ``reachable``). See the module docstring. ``shared``:
    the runs already followed in this check (``_run_for``), whose segments and exact values found
    jump by jump a property with the same start, jumps and bound reuses."""
    started = _time.perf_counter()
    deadline = started + seconds

    def refuse(reason: str, timed_out: bool = False) -> Validation:
        return Validation(None, reason, _time.perf_counter() - started, timed_out)

    try:
        run, solved = _run_for(system, prop, cex, shared)
        attempts = run.attempts()
    except NotPolynomial as exc:
        return refuse(f"flows, guards or the property have no polynomial closed form along the run: {exc}")
    except Unsupported as exc:
        return refuse(f"not expressible exactly in z3: {exc}")
    except Refused as exc:
        return refuse(str(exc))
    reasons: list[str] = []
    timed_out = False
    pins = solved.pins  # the exact values of the prefix's unknowns, jump by jump
    longest = solved.longest  # the longest prefix that may follow the rules
    for n in attempts:
        try:
            while solved.pinned < min(n, longest):  # stage by stage: each jump from the exact state before it
                if _time.perf_counter() >= deadline:
                    raise _OutOfTime
                answer, model, why = _solve(run.stage(solved.pinned, pins), run.lemmas[solved.pinned], deadline)
                if answer == z3.sat:
                    pins += run.pins(model, solved.pinned)
                    solved.pinned += 1
                    continue
                longest = solved.pinned
                if answer == z3.unsat:  # (not after an unknown: another property may have more time)
                    solved.longest = longest
                if answer == z3.unknown:
                    reasons.append(f"z3 answered unknown ({why}) on jump {solved.pinned + 1} of the candidate")
                    if why in ("timeout", "canceled", "out of time"):
                        raise _OutOfTime
            if n > longest:
                continue
            prefix = pins[: run.pin_count(n)]
            answer, model, why = _solve(run.failure(n) + prefix, [], deadline)
            if answer == z3.sat:  # the whole exact query of the run, its unknowns pinned to the model's values
                final = run.query(n) + prefix + run.failure_pins(model, n)
                answer, model, why = _solve(final, [], deadline)
                if answer == z3.unsat:  # the stages' values do not satisfy the whole: refused, never trusted
                    reasons.append(f"the exact values found jump by jump do not satisfy the whole run with {_jumps(n)}")
                    continue
            if answer == z3.sat:
                try:
                    evidence = run.evidence(model, n)
                except Refused as exc:
                    reasons.append(str(exc))
                    continue
                return Validation(evidence, "", _time.perf_counter() - started)
            if answer == z3.unknown:
                reasons.append(f"z3 answered unknown ({why}) with {_jumps(n)}")
                if why in ("timeout", "canceled", "out of time"):
                    raise _OutOfTime
        except _OutOfTime:
            timed_out = True
            break
        except NotPolynomial as exc:
            return refuse(f"no polynomial closed form along the run: {exc}")
        except Unsupported as exc:
            return refuse(f"not expressible exactly in z3: {exc}")
        except Refused as exc:
            reasons.append(str(exc))
        except z3.Z3Exception as exc:
            reasons.append(f"z3 failed with {_jumps(n)}: {exc}")
    if timed_out:
        reasons.append(f"out of time after {seconds:g} s")
    what, does = {
        "always": ("fail the property", "fails the property"),
        "reachable": ("reach the condition", "reaches the condition"),
        "eventually": ("miss the condition up to its bound", "misses the condition up to its bound"),
    }[prop.kind.value]
    if not reasons:  # every query unsat: the run from this start, along these jumps, does not fail
        stops = f"; its jump {longest + 1} is not the run's next jump" if longest < len(run.moves) else ""
        return refuse(
            f"the exact run from {run.start_text} does not {what} along the candidate's jumps "
            f"(z3: unsat for every prefix of its {_jumps(len(run.moves))}{stops})"
        )
    return refuse(f"not shown exactly that the run from {run.start_text} {does}: " + "; ".join(dict.fromkeys(reasons)), timed_out)


def _solve(constraints: list[z3.BoolRef], lemmas: list[z3.BoolRef], deadline: float):
    """(answer, model, z3's reason for unknown) of one query (``solve_on_slices``): with and
    without the redundant lemmas in turn, nlsat's time varies wildly with both (as in bmc). The
    lemmas are true of the run, and only restrict the query anyway."""
    answer = solve_on_slices(
        constraints,
        lambda seed: lemmas if seed % 2 == 0 else (),
        deadline,
        now=_time.perf_counter,
        logic="QF_NRA" if quantifier_free(constraints) else None,
    )
    return answer.verdict, answer.model, answer.reason


@dataclass
class _Prefix:
    """A run followed by ``validate_exact`` and the exact values of its first ``pinned`` jumps
    (``pins``), solved stage by stage; ``longest``: the prefix after which a stage was unsat."""

    run: _ExactRun
    system: System  # kept alive while its id is in the key
    longest: int
    pins: list[z3.BoolRef] = field(default_factory=list)
    pinned: int = 0


def _run_for(system: System, prop: Property, cex: Counterexample, shared: dict | None) -> tuple[_ExactRun, _Prefix]:
    """The exact run of ``cex`` for ``prop``: with ``shared``, the one another property of the
    check followed from the same start along the same events with the same bound, if any (its
    segments, jumps and stage values hold whatever the property: only ``failure`` reads it).
    Sound as it stands: each property's whole query, with every unknown pinned, is solved anew,
    and only its ``sat`` is evidence. The obligations and root definitions the other property's
    failure added to the shared ``Symbols`` only restrict the query (or define unused terms)."""
    if shared is None:
        run = _ExactRun(system, prop, cex)
        return run, _Prefix(run, system, len(run.moves))
    bound = prop.within if prop.within is not None else system.horizon
    start = (tuple(sorted(cex.initial.items())), tuple(sorted(cex.params.items())))
    key = (id(system), start, tuple(cex.events), None if bound is None else bound.expr)
    found = shared.get(key)
    if found is None:
        run = _ExactRun(system, prop, cex)
        found = shared[key] = _Prefix(run, system, len(run.moves))
        return run, found
    return found.run.for_property(prop, cex), found


def _signature(move: ModeJump) -> tuple[tuple[int, int, int], ...]:
    """What the events of a move show: each part's automaton, source and target (moves with the
    same signature are the same jump in the candidate, any one of them with its own resets)."""
    return tuple((p.automaton, p.source, p.target) for p in move.parts)


def _jumps(n: int) -> str:
    return f"{n} jump" if n == 1 else f"{n} jumps"


class _ExactRun:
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
        start = ExactStart(system, self.symbols, self.consts, cex)
        self.fixed, self.start_text, self.initial = start.fixed, start.text, start.initial
        self.condition = system.inline(prop.condition.expr)
        self.graph = ModeGraph(system)
        self.moves: list[tuple[float, ModeJump]] = []  # the candidate's jumps as moves (a joint one: several events)
        self.vectors = self._mode_sequence()
        self.modes = [self.graph.vector(v).names for v in self.vectors]
        self.segments: list[_Segment] = []
        self.steps: list[list[z3.BoolRef]] = []  # the constraints of jump k (segment k and its end)
        self.lemmas: list[list[z3.BoolRef]] = []

    def for_property(self, prop: Property, cex: Counterexample) -> _ExactRun:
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
        automata = self.system.automata
        modes = {a.name: a.initial for a in automata}
        for a in automata:  # several initial modes: the one the run left first (else the first)
            first = next((src for _, automaton, src, _ in self.cex.events if automaton == a.name), None)
            if first is not None and first in a.initials:
                modes[a.name] = first
        vector: Modes = tuple(a.mode_names.index(modes[a.name]) for a in automata)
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

    def segment(self, k: int) -> _Segment:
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
        invariants = [c.expr for a in self.system.automata for c in a.mode(modes[a.name]).invariants]
        invariant = condition(conjunction(invariants), along) if invariants else None
        self.segments.append(_Segment(modes, state, start, z3.Real(f"dwell@{k}"), polys, along, jumps, guards, invariant))
        if k < len(self.moves):
            self._jump(k)

    def _end_encoder(self, seg: _Segment, at) -> tuple[Encoder, dict[str, z3.ArithRef]]:
        end = {v: p.at(at) for v, p in seg.polys.items()}
        return Encoder(self.symbols, variables=end, time=seg.start + at, modes=seg.modes), end

    def _flows_to(self, seg: _Segment, length, *, closed_guards: bool = False) -> list[z3.BoolRef]:
        """The run flows in ``seg`` from tau = 0 to ``length``: no guard before it, the invariants
        before it (``closed_guards``: no guard at ``length`` either)."""
        out = [length >= 0]
        if seg.jumps:
            out.append(z3.Not(exists_in(seg.guards, length, self.symbols, closed=closed_guards)))
        if seg.invariant is not None:
            out.append(z3.Not(exists_in(Node(Op.NOT, (seg.invariant,)), length, self.symbols, closed=False)))
        return out

    def _jump(self, k: int) -> None:
        """Segment k flows for d_k and ends with the candidate's jump k, taken by the rules."""
        seg = self.segments[k]
        taken = _signature(self.moves[k][1])
        d = seg.dwell
        out = self._flows_to(seg, d)

        def enabled(guard: Cond) -> z3.BoolRef:
            return z3.Or(holds_at(guard, d), holds_right_of(guard, d))

        end_encoder, end = self._end_encoder(seg, d)
        nxt_state = {v: z3.Real(f"{v}@{k + 1}") for v in self.system.variable_names}
        choices = []
        for index, (move, guard) in enumerate(seg.jumps):
            if _signature(move) != taken:
                continue
            before = [z3.Not(enabled(g)) for _, g in seg.jumps[:index]]
            new = dict(move.jump.resets)
            values = [
                nxt_state[v] == (end_encoder.real(self.system.inline(new[v])) if v in new else end[v])
                for v in self.system.variable_names
            ]
            choices.append(z3.And(enabled(guard), *before, *values))
        out.append(z3.Or(*choices) if choices else z3.BoolVal(False))
        out.append(z3.Real(f"time@{k + 1}") == seg.start + d)
        self.steps.append(out)
        self.lemmas.append(self._root_lemma(seg))

    def _root_lemma(self, seg: _Segment) -> list[z3.BoolRef]:
        """A positive dwell ends at a root of an atom of a current guard (true of the run: between
        roots every atom keeps its truth value, and the guard false on [0, d) holds at d or just
        after it). Redundant; it pins the dwell for nlsat."""
        at = []
        for atom in atoms_of(seg.guards):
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
            out += self._flows_to(last, length, closed_guards=True)
            if last.jumps:
                out.append(z3.Not(holds_right_of(last.guards, length)))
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
                    f"validated: an exact z3 model of the run from {self.start_text} with {_jumps(n)} shows the "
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
                f"validated: an exact z3 model of the run from {self.start_text} with {_jumps(n)}"
                + (f" (at t = {jumps})" if n else "")
                + f" shows the condition {what} at t = {time[0]:.12g} in {modes} (exact rationals, no relaxation)"
            ),
        )
