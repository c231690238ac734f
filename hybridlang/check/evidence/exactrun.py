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

1. urgency: no guard of an urgent jump of M_k holds at any tau in [0, d_k) (a may-jump's guard
   does not stop the flow: the run may wait through its window, language.md 7.3);
2. the taken jump J (the event's automaton, source and target; if several jumps of that mode
   share the target, any one of them with its own resets) is *enabled* at d_k: its guard holds at
   d_k or on every instant of some (d_k, d_k + eps). With 1. this makes d_k the infimum of the
   instants at which some guard holds (strict and non-strict comparisons alike, language.md 7.7
   "Strict and non-strict", item 5: "a jump is enabled when its guard holds at the instant or just
   after it");
3. priority: every urgent move before J in priority order (``ModeGraph.leaving``: the jumps of the
   automata declared before J's, then the jumps of J's mode written before J) is *not* enabled at
   d_k, in the same sense (a may-move enabled there may wait, so it does not take precedence)
   (neither at d_k nor on any right neighbourhood). A zero-time chain is a segment with d_k = 0,
   whose order starts again from the first automaton (7.4);
4. invariants of M_k hold at every tau in [0, d_k) (7.6: at d_k the jumps are taken first; a
   segment of length 0 inside a chain checks none);
5. s_{k+1} = the resets of J evaluated together on the state (and modes) before the jump, the
   other variables unchanged; t_{k+1} = t_k + d_k; M_{k+1} = M_k with each automaton of J's parts
   in its target.

These are the language's semantics (7.3-7.6; declaration order is the simulator's legitimate
choice among simultaneous jumps, see ``validate.py``): without may-jumps, from a fixed start
there is at most one solution of 1.-5. for a given mode sequence, and it is the run; a may-jump
J taken at d_k is one choice the semantics allows (J enabled at d_k, no urgent guard before it,
the invariants held), so every solution is a run, and z3 may choose d_k anywhere in the window
(the candidate's float times are not used for it). The failure, with T the
property's bound (``within``, else the horizon; taken from the IR's exact expression):

* ``always P`` / ``reachable Q``: for some prefix of n jumps, a tau >= 0 in segment n with
  no guard on [0, tau) and the invariants on [0, tau) (the run reaches tau), t_n + tau <= T, and
  not P (resp. Q) at tau. The jumps after the n-th are not needed and not checked;
* ``eventually P within T``: with the n jumps of the prefix at t_n <= T, not P on the closed
  [0, d_k] of every segment (the states before and after every jump), and the last segment
  reaches T: with L = T - t_n, no guard holds on [0, L] nor just after L (no jump at or before T
  could bring a state where P holds), the invariants hold on [0, L), and not P on [0, L]. In a
  segment with may-moves (the run may wait through their windows): no *urgent* guard on [0, L]
  nor just after L, and the invariants on the closed [0, L] and just after L (none forces a
  may-move at or before T).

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
enabled and the invariants hold. By 1. no urgent jump is enabled before d_k, and by 4. the
invariants hold before it, so the real run may flow to d_k (waiting through the windows of its
may-jumps); by 2. J is enabled at d_k. If J is urgent, d_k is the first instant at which an urgent
jump is enabled (the infimum of the instants at which some urgent guard holds) and the run jumps
there; by 3. J is the first urgent move enabled there in declaration order, the one the
semantics takes, the may-moves enabled there waiting. If J is a may-jump, taking it at d_k is a
choice the semantics allows (its window, no urgent move of higher priority enabled). By 5.
s_{k+1} is the state after it. Hence the model's values are those of a real run (the only one
for a prefix without may-jumps), the failure condition of the model
holds at a state the real run visits at a time <= T (for ``eventually``: P fails at every state the
real run visits up to T, and no jump at T brings another), and the property really fails (or the
condition is really reached). Every constraint is exact: no comparison made weak, no ``!=``
dropped, no tolerance, no floating point. Redundant lemmas (a positive dwell ended by an urgent
move ends at a root of an atom of a current urgent guard) and the pinned values only restrict the query: a model of the restricted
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

import math
import time as _time
from dataclasses import dataclass
from fractions import Fraction

import z3

from ...ir.initial import each_condition_in
from ...ir.modes import ModeGraph, ModeJump, Modes
from ...ir.nodes import Expr, Op, Property, PropertyKind, System, apply, conjunction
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
from .exactmodel import Refused, enclose, fraction, is_zero, start_vector, value_in

DEFAULT_SECONDS = 60.0
END_ULPS = 8  # a start value within this many units in the last place of an end of its set is that end
MAX_JUMPS_PER_INSTANT = 1000  # the simulator's default --max-jumps-per-instant (language.md 7.4)
ZENO_DWELLS = 30  # dwell times in a row, each shorter than the one before: accumulating jump times (7.8)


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
    urgent: Cond  # some current guard of an urgent move holds (a may-move's does not stop the flow)
    invariant: Cond | None  # all invariants of the current modes hold (None: there are none)


def validate_exact(system: System, prop: Property, cex: Counterexample, *, seconds: float = DEFAULT_SECONDS) -> Validation:
    """Show with z3 over exact reals that the run from ``cex``'s start, with ``cex``'s jump
    sequence, fails ``prop`` (hits it, for ``reachable``). See the module docstring."""
    started = _time.perf_counter()
    deadline = started + seconds

    def refuse(reason: str, timed_out: bool = False) -> Validation:
        return Validation(None, reason, _time.perf_counter() - started, timed_out)

    try:
        run = _ExactRun(system, prop, cex)
        attempts = run.attempts()
    except NotPolynomial as exc:
        return refuse(f"flows, guards or the property have no polynomial closed form along the run: {exc}")
    except Unsupported as exc:
        return refuse(f"not expressible exactly in z3: {exc}")
    except Refused as exc:
        return refuse(str(exc))
    at_start = _fails_at_start(run, deadline)
    if at_start is not None:
        return Validation(at_start, "", _time.perf_counter() - started)
    try:
        evidence, reasons, timed_out, longest = _prefixes(run, attempts, deadline)
        if evidence is None and not timed_out and any(move.jump.may for _, move in run.moves):
            # the candidate's instants in the windows gave no failure: let z3 choose them
            evidence, more, timed_out = _whole(run, attempts, deadline)
            reasons += more
    except NotPolynomial as exc:
        return refuse(f"no polynomial closed form along the run: {exc}")
    except Unsupported as exc:
        return refuse(f"not expressible exactly in z3: {exc}")
    if evidence is not None:
        return Validation(evidence, "", _time.perf_counter() - started)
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


def _fails_at_start(run: _ExactRun, deadline: float) -> Evidence | None:
    """The evidence of a start that already fails an ``always`` property (hits a ``reachable``
    one) at t = 0, in its initial modes, before any jump: the state of every run at t = 0. Shown
    by z3 on the exact start alone, so the flows need no closed form (a rotation, a Van der Pol
    oscillator). None where it does not (or z3 cannot tell in time)."""
    if run.prop.kind not in (PropertyKind.ALWAYS, PropertyKind.REACHABLE):
        return None
    if run.bound is not None and run.bound_float is not None and run.bound_float < 0:
        return None
    target = run.condition if run.prop.kind is PropertyKind.REACHABLE else apply(Op.NOT, run.condition)
    state = {v: rational(run.initial[v]) for v in run.system.variable_names}
    # (the start in its modes' invariants too: a state every reading of the semantics visits)
    invariants = [c.expr for a in run.system.automata for c in a.mode(run.modes[0][a.name]).invariants]
    try:
        encoder = Encoder(run.symbols, variables=state, time=rational(0), modes=run.modes[0])
        holds = [encoder.boolean(target), *(encoder.boolean(run.system.inline(i)) for i in invariants)]
    except (NotPolynomial, Unsupported):
        return None
    answer, _model, _why = _solve([*run.fixed, *holds, *run.symbols.side, *(c for c, _ in run.symbols.obligations)], [], deadline)
    if answer != z3.sat:
        return None
    modes = ", ".join(f"{a}.{m}" for a, m in run.modes[0].items())
    what = "fails" if run.prop.kind is PropertyKind.ALWAYS else "holds"
    return Evidence(
        method=EvidenceMethod.EXACT,
        time=(0.0, 0.0),
        state={v: (float(run.initial[v]), float(run.initial[v])) for v in run.system.variable_names},
        modes=modes,
        summary=(
            f"validated: the start {run.start_text} itself {what} the condition at t = 0 in {modes}, "
            "shown by z3 on its exact values (no flow needed)"
        ),
    )


def _prefixes(run: _ExactRun, attempts: list[int], deadline: float):
    """The staged search over the prefixes ``attempts`` (module docstring, "How it is solved"):
    (evidence or None, the reasons, whether it ran out of time, the longest prefix that follows
    the rules). A may-move is tried first at the candidate's instant."""
    reasons: list[str] = []
    timed_out = False
    pins: list[z3.BoolRef] = []  # the exact values of the prefix's unknowns, jump by jump
    pinned = 0  # the number of jumps whose values are pinned
    longest = len(run.moves)  # the longest prefix that may follow the rules
    for n in attempts:
        try:
            while pinned < min(n, longest):  # stage by stage: each jump from the exact state before it
                if _time.perf_counter() >= deadline:
                    raise _OutOfTime
                answer, model, why = z3.unknown, None, ""
                near = run.near(pinned)
                if near:  # a may-move: first at the candidate's instant (the run it found), then anywhere
                    answer, model, why = _solve(run.stage(pinned, pins) + near, [], deadline)
                if answer != z3.sat:
                    answer, model, why = _solve(run.stage(pinned, pins), run.lemmas[pinned], deadline)
                if answer == z3.sat:
                    pins += run.pins(model, pinned)
                    pinned += 1
                    continue
                longest = pinned
                if answer == z3.unknown:
                    reasons.append(f"z3 answered unknown ({why}) on jump {pinned + 1} of the candidate")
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
                return evidence, reasons, False, longest
            if answer == z3.unknown:
                reasons.append(f"z3 answered unknown ({why}) with {_jumps(n)}")
                if why in ("timeout", "canceled", "out of time"):
                    raise _OutOfTime
        except _OutOfTime:
            timed_out = True
            break
        except Refused as exc:
            reasons.append(str(exc))
        except z3.Z3Exception as exc:
            reasons.append(f"z3 failed with {_jumps(n)}: {exc}")
    return None, reasons, timed_out, longest


def _whole(run: _ExactRun, attempts: list[int], deadline: float):
    """The whole query of each prefix, nothing pinned: z3 chooses the instants of the may-moves
    in their windows together with the failure (a candidate whose own instants fail nothing may
    still be a run that fails, at other instants). (evidence or None, the reasons, out of time)."""
    reasons: list[str] = []
    for n in attempts:
        if n > len(run.moves):
            continue
        try:
            answer, model, why = _solve(run.query(n), [], deadline)
            if answer == z3.sat:
                return run.evidence(model, n), reasons, False
            if answer == z3.unknown:
                reasons.append(f"z3 answered unknown ({why}) on the whole run with {_jumps(n)}")
                if why in ("timeout", "canceled", "out of time"):
                    return None, reasons, True
        except Refused as exc:
            reasons.append(str(exc))
        except z3.Z3Exception as exc:
            reasons.append(f"z3 failed with {_jumps(n)}: {exc}")
    return None, reasons, False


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
        self.condition = system.inline(prop.condition.expr)
        self.graph = ModeGraph(system)
        self.moves: list[tuple[float, ModeJump]] = []  # the candidate's jumps as moves (a joint one: several events)
        self.vectors = self._mode_sequence()
        self.modes = [self.graph.vector(v).names for v in self.vectors]
        self.fixed, self.start_text = self._start()
        self.segments: list[_Segment] = []
        self.steps: list[list[z3.BoolRef]] = []  # the constraints of jump k (segment k and its end)
        self.lemmas: list[list[z3.BoolRef]] = []

    # -------------------------------------------------------- the start, exactly

    def _exact(self, expr: Expr, what: str) -> Fraction:
        term = self.consts.real(expr)
        pairs = [(self.symbols.params[p], rational(q)) for p, q in self.param_values.items()]
        value = z3.simplify(z3.substitute(term, *pairs) if pairs else term)
        if not z3.is_rational_value(value):
            raise Refused(f"{what} is not an exact rational ({expr!r}): its start cannot be fixed exactly")
        return value.as_fraction()

    def _place(self, name: str, value: float | None, declared, nominal: Expr, notes: list[str]) -> Fraction:
        if declared is None:
            return self._exact(nominal, f"the nominal value of {name}")
        if value is None:  # not given: its nominal value, which must lie in the set too
            q = self._exact(nominal, f"the nominal value of {name}")
        elif not math.isfinite(value):
            raise Refused(f"the counterexample's value of {name} is not finite")
        else:
            q = Fraction(value)
        low = self._exact(declared.low.expr, f"the low end of {name}'s set")
        high = self._exact(declared.high.expr, f"the high end of {name}'s set")
        for end, word in ((low, "low"), (high, "high")):
            if q == end:
                return end
            if abs(q - end) <= END_ULPS * Fraction(math.ulp(abs(float(end)))):
                notes.append(f"{name} at the {word} end")
                return end
        if low < q < high:
            return q
        raise Refused(f"its start is outside the declared set: {name} = {float(q)!r} not in [{float(low):g}, {float(high):g}]")

    def _start(self) -> tuple[list[z3.BoolRef], str]:
        notes: list[str] = []
        self.param_values: dict[str, Fraction] = {}
        for p in self.system.parameters.values():  # ranges and nominal values read constants only
            q = self._place(p.name, self.cex.params.get(p.name), p.range, p.nominal.expr, notes)
            self.param_values[p.name] = q
        self.initial: dict[str, Fraction] = {}
        for v in self.system.variables:
            self.initial[v.name] = self._place(v.name, self.cex.initial.get(v.name), v.initial_set, v.nominal.expr, notes)
        fixed = [self.symbols.params[p] == rational(q) for p, q in self.param_values.items()]
        # ``initial COND``: the exact start must satisfy each (part of every query: unsat refuses it)
        start = Encoder(self.symbols, variables={n: rational(q) for n, q in self.initial.items()}, time=z3.RealVal(0))
        # (in the run's first modes: an initial condition's mode tests decided there)
        for c, expr in zip(self.system.initial_conditions, each_condition_in(self.system, self.modes[0])):
            holds = start.boolean(expr)
            solver = z3.Solver()
            solver.add(*fixed, z3.Not(holds))
            if solver.check() != z3.unsat:  # (the start is exact: z3 decides it)
                raise Refused(
                    f"its start does not satisfy the initial condition '{c.text}' in {self.graph.vector(self.vectors[0]).text}"
                )
            fixed.append(holds)
        text = "its start" + (f" ({', '.join(notes)} of its set)" if notes else "")
        return fixed, text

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
        forcing = tuple(g for m, g in jumps if not m.jump.may)
        urgent = Node(Op.OR, forcing) if forcing else z3.BoolVal(False)
        invariants = [c.expr for a in self.system.automata for c in a.mode(modes[a.name]).invariants]
        invariant = condition(conjunction(invariants), along) if invariants else None
        self.segments.append(_Segment(modes, state, start, z3.Real(f"dwell@{k}"), polys, along, jumps, guards, urgent, invariant))
        if k < len(self.moves):
            self._jump(k)

    def _end_encoder(self, seg: _Segment, at) -> tuple[Encoder, dict[str, z3.ArithRef]]:
        end = {v: p.at(at) for v, p in seg.polys.items()}
        return Encoder(self.symbols, variables=end, time=seg.start + at, modes=seg.modes), end

    def _flows_to(self, seg: _Segment, length, *, closed_guards: bool = False) -> list[z3.BoolRef]:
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

    def _stays_to(self, seg: _Segment, length) -> list[z3.BoolRef]:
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
        may = any(_signature(move) == taken and move.jump.may for move, _ in seg.jumps)
        self.lemmas.append([] if may else self._root_lemma(seg))

    def _root_lemma(self, seg: _Segment) -> list[z3.BoolRef]:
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

    def _check_no_stop(self, model: z3.ModelRef, n: int) -> None:
        """Refuse a run that the language stops before its failure (Zeno, 7.4 and 7.8): more than
        MAX_JUMPS_PER_INSTANT jumps at one instant, or ZENO_DWELLS dwell times in a row each
        (possibly, to 1e-30) shorter than the one before, the last ratio below 0.999 (whatever the
        extrapolated limit: refusing more runs than the simulator stops is safe)."""
        dwells = [self.segments[k].dwell for k in range(n)]
        same = 0
        for k, d in enumerate(dwells):
            same = same + 1 if k > 0 and is_zero(model, d) else 1
            if same > MAX_JUMPS_PER_INSTANT:
                raise Refused(f"more than {MAX_JUMPS_PER_INSTANT} jumps at one instant: the run stops there (Zeno)")
        values = [fraction(model, d) for d in dwells]
        slack = Fraction(2, 10**30)
        shrinking = 0
        for k in range(1, len(values)):
            if values[k] > 0 and values[k] < values[k - 1] + slack:
                shrinking += 1
                if shrinking >= ZENO_DWELLS and values[k] < Fraction(999, 1000) * values[k - 1] + slack:
                    raise Refused(
                        f"{ZENO_DWELLS} dwell times in a row each shorter than the one before: the run may "
                        "stop there as Zeno (language.md 7.8)"
                    )
            else:
                shrinking = 0

    def evidence(self, model: z3.ModelRef, n: int) -> Evidence:
        self._check_no_stop(model, n)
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
