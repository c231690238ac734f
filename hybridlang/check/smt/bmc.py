"""Method 2: exact bounded model checking with z3, for flows with polynomial closed forms.

A run with n jumps is unrolled into one SMT query over exact rationals: the parameters in their
ranges, the start state in its initial set, and per segment i a mode vector, a dwell d_i >= 0,
the closed-form state at every tau in [0, d_i] (``z3enc.closed_form``), the jump that ends it and
its resets. The conditions that hold "for every tau of a segment" are made quantifier free by
``z3enc.exists_in`` (exact for atoms of degree <= 2 in tau; a z3 quantifier beyond):

* urgency: no guard of the current modes holds at any tau in [0, d_i) -- the segment cannot run
  past the first instant a guard holds. The jump at d_i needs the guard's *relaxation* (strict
  comparisons weak, ``!=`` dropped): a guard that holds at d_i or just after it (the simulator's
  "just past the crossing") makes its relaxation hold at d_i. Every enabled jump of every
  automaton is a choice, so the unrolling contains every run of the system (and possibly a few
  more, e.g. a jump at a point where a strict guard only touches): sound for proofs;
  counterexamples are replayed in the simulator before they are reported.
* invariants hold on [0, d_i) (at d_i a jump may leave them; a run that leaves them with no jump
  blocks there, and the states it reached still count).
* jump closure: ``proved`` / ``unreachable`` need, besides unsat violation queries up to n jumps,
  an unsat query for a run with n + 1 jumps within the time bound (all along which the property
  still holds, which suffices): then every run has at most n jumps within T and the verdict holds
  for t <= T with no jump limit. Without it the answer is ``unknown`` ("bound reached").

Queries per property (the jump segments of the prefix keep ``keep`` on their closed intervals):
``always P``: keep P, then a state with not P at global time <= T; ``reachable P``: keep not P,
then a state with P; ``eventually P within T``: keep not P on every segment, the last one ending
at T with no guard holding there, or earlier where the run blocks (no guard holds at or just
after the instant, and the invariant fails there or just after). Without a time bound (no
``within``, no horizon) ``always`` / ``reachable`` are decided for all time when the number of
jumps is bounded; ``eventually`` needs a bound.

Solving: each query goes to a fresh z3 solver (its non-incremental tactics, nlsat for nonlinear
arithmetic, beat the incremental core by orders of magnitude here), retried with new random seeds
and sets of redundant lemmas on doubling time slices, because nlsat's time varies wildly with
both. unknown / timeout -> ``unknown`` with z3's reason. A model becomes a counterexample only
after the simulator replays it (``_confirm``). If it does not, the query is re-solved for a
violation by a margin of 1e-3, then 1e-6, then excluding the jump sequences tried (z3 may order
simultaneous jumps unlike the simulator), then deeper; no replay by ``max_jumps``: ``unknown``,
"counterexample not confirmed by simulation" (never a proof: a violation was found).
"""

from __future__ import annotations

import itertools
import time as clock
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import z3

from ...ir.nodes import Expr, Jump, Op, Property, PropertyKind, System, apply, conjunction, walk
from ...sim.result import Status
from ..falsify.monitor import Trace, monitor, monitor_trace
from ..subject import Subject
from ..verdict import Bound, Counterexample, Method, PropertyResult, Verdict
from .z3enc import (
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
    relaxed,
    with_margin,
)

METHOD = Method.BMC
NO_CLOSED_FORM = "flows have no polynomial closed form"
MAX_MODE_VECTORS = 4096
MARGINS = (Fraction(1, 1000), Fraction(1, 10**6))  # re-asked violations: by these margins
SEQUENCE_RETRIES = 3  # then this many times with the jump sequences tried so far excluded
# Redundant lemmas (true of every run of the system): z3's nonlinear solver is much faster
# with some of them on some queries and slower on others, so the attempts of a query vary them.
ROOT_LEMMA = "dwell at a root"  # a jump after a positive dwell happens at a root of its guard's atoms
CLOSURE_LEMMA = "invariant at the end"  # what holds on [0, d) holds at d in its relaxation
LEMMA_SETS = ((ROOT_LEMMA,), (ROOT_LEMMA, CLOSURE_LEMMA), (), (CLOSURE_LEMMA,))
CONFIRM_MARGIN = 1e-6  # a replayed violation or hit must clear CONFIRM_MARGIN * scale (see _confirm)
FIRST_SLICE = 0.5  # seconds: the first time slice of a query (see _Budget.solve)


# ---------------------------------------------------------------- the discrete structure


class ModeSpace:
    """The combinations of modes the jump graph can reach (guards ignored), numbered on discovery."""

    def __init__(self, system: System):
        self.system = system
        self.automata = tuple(a.name for a in system.automata)
        self.jumps: tuple[tuple[int, Jump], ...] = tuple(
            (ai, j) for ai, a in enumerate(system.automata) for m in a.modes for j in m.jumps
        )
        initial = tuple(a.initial for a in system.automata)
        self.vectors: list[tuple[str, ...]] = [initial]
        self.index = {initial: 0}
        self.by_depth: list[set[int]] = [{0}]

    def modes(self, k: int) -> dict[str, str]:
        return dict(zip(self.automata, self.vectors[k], strict=True))

    def successors(self, k: int) -> list[tuple[int, Jump, int]]:
        """(jump id, jump, index of the target vector) for every jump of vector k's modes."""
        out = []
        vector = self.vectors[k]
        for jid, (ai, jump) in enumerate(self.jumps):
            if vector[ai] != jump.source:
                continue
            target = vector[:ai] + (jump.target,) + vector[ai + 1 :]
            if target not in self.index:
                if len(self.vectors) >= MAX_MODE_VECTORS:
                    raise Unsupported(f"more than {MAX_MODE_VECTORS} combinations of modes")
                self.index[target] = len(self.vectors)
                self.vectors.append(target)
            out.append((jid, jump, self.index[target]))
        return out

    def at_depth(self, n: int) -> set[int]:
        while len(self.by_depth) <= n:
            self.by_depth.append({t for k in self.by_depth[-1] for _, _, t in self.successors(k)})
        return self.by_depth[n]

    def all_reachable(self) -> list[int]:
        seen, todo = {0}, [0]
        while todo:
            for _, _, t in self.successors(todo.pop()):
                if t not in seen:
                    seen.add(t)
                    todo.append(t)
        return sorted(seen)


def closed_form_obstacle(system: System) -> str | None:
    """Why some reachable combination of modes has no polynomial closed form (None: all have one)."""
    space = ModeSpace(system)
    symbols = Symbols(system, {p: z3.Real(p) for p in system.parameters})
    start = {v: z3.Real(v) for v in system.variable_names}
    try:
        for k in space.all_reachable():
            closed_form(symbols, space.modes(k), start, z3.Real("t0"))
    except NotPolynomial as exc:
        return f"{NO_CLOSED_FORM}: {exc}"
    except Unsupported as exc:
        return f"flows not expressible in z3: {exc}"
    return None


# ---------------------------------------------------------------- the unrolling (pure: builds formulas)


@dataclass
class Segment:
    """The z3 symbols of one segment of a run: it starts after jump i - 1 and ends with jump i."""

    state: dict[str, z3.ArithRef]  # at its start
    start: z3.ArithRef  # global time at its start
    dwell: z3.ArithRef
    mode: z3.ArithRef  # index into ModeSpace.vectors
    jump: z3.ArithRef  # the jump that ends it: an id into ModeSpace.jumps
    end: dict[str, z3.ArithRef]  # the state at its end, before the jump


@dataclass
class _Flow:
    """One segment under one mode vector: the closed form and the conditions along it."""

    polys: dict[str, Poly]
    along: PolyEncoder  # expressions as polynomials in tau along the segment
    jumps: list[tuple[int, Jump, int, Cond]]  # (jump id, jump, target vector, its guard along the segment)
    guards: Cond  # some jump's guard holds
    invariant: Cond  # all invariants hold
    constraints: list[z3.BoolRef]  # the end state, urgency, invariants on [0, d)
    changes: Callable[[Expr], bool]  # does an expression change along the segment?


class Unrolling:
    """The constraints of runs with n jumps. ``keep`` holds on every jump segment's closed interval."""

    def __init__(self, system: System, keep: Expr, bound: Expr | None):
        self.system = system
        self.space = ModeSpace(system)
        self.symbols = Symbols(system, {p: z3.Real(f"param.{p}") for p in system.parameters})
        self.consts = Encoder(self.symbols)
        self.keep = keep
        self.bound = self.consts.real(bound) if bound is not None else None
        self.segments: list[Segment] = []
        self._flows: dict[tuple[int, int], _Flow] = {}
        self._keeps: dict[tuple[int, int, int], tuple[Expr, z3.BoolRef]] = {}  # the Expr keeps its id alive
        self._side_taken = 0
        self.lemmas: list[tuple[str, z3.BoolRef]] = []  # (kind, lemma): see LEMMA_SETS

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
        out += [seg.mode == 0]
        return out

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

    def flow(self, i: int, k: int) -> _Flow:
        """Segment i under mode vector k (cached: the violation query and the jump step share it)."""
        key = (i, k)
        if key not in self._flows:
            self._flows[key] = self._build_flow(i, k)
        return self._flows[key]

    def _build_flow(self, i: int, k: int) -> _Flow:
        seg = self.segment(i)
        modes = self.space.modes(k)
        polys = closed_form(self.symbols, modes, seg.state, seg.start)
        start = Encoder(self.symbols, variables=seg.state, time=seg.start, modes=modes)
        along = PolyEncoder(start, polys, Poly((seg.start, z3.RealVal(1))))
        jumps = [(jid, jump, target, condition(jump.guard.expr, along)) for jid, jump, target in self.space.successors(k)]
        invariants = [c.expr for a in self.system.automata for c in a.mode(modes[a.name]).invariants]
        guards = Node(Op.OR, tuple(g for *_, g in jumps)) if jumps else z3.BoolVal(False)
        invariant = condition(conjunction(invariants), along)
        d = seg.dwell
        end = self.at_end(i, k)
        moving = {v for v, p in polys.items() if p.degree > 0}

        def changes(e: Expr) -> bool:
            return any(n.op is Op.TIME or (n.op is Op.VAR and n.payload in moving) for n in walk(self.system.inline(e)))

        constraints = [d >= 0, *(seg.end[v] == p.at(d) for v, p in polys.items())]
        if jumps:
            constraints.append(z3.Not(exists_in(guards, d, self.symbols, closed=False)))
        if invariants:
            constraints.append(z3.Not(exists_in(Node(Op.NOT, (invariant,)), d, self.symbols, closed=False)))
            at_end = end.boolean(relaxed(self.system.inline(conjunction(invariants)), changes))
            self.lemmas.append((CLOSURE_LEMMA, z3.Implies(z3.And(seg.mode == k, d > 0), at_end)))
        return _Flow(polys, along, jumps, guards, invariant, constraints, changes)

    def keeps(self, i: int, k: int, expr: Expr) -> z3.BoolRef:
        """``expr`` holds at every tau in [0, d_i] of segment i under vector k."""
        key = (i, k, id(expr))
        if key not in self._keeps:
            bad = condition(apply(Op.NOT, expr), self.flow(i, k).along)
            self._keeps[key] = (expr, z3.Not(exists_in(bad, self.segment(i).dwell, self.symbols, closed=True)))
        return self._keeps[key][1]

    def at_end(self, i: int, k: int) -> Encoder:
        seg = self.segment(i)
        return Encoder(self.symbols, variables=seg.end, time=seg.start + seg.dwell, modes=self.space.modes(k))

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
                at_root = self._at_a_root(d, guard)
                if at_root is not None:
                    self.lemmas.append((ROOT_LEMMA, z3.Implies(z3.And(seg.mode == k, seg.jump == jid, d > 0), at_root)))
            body = flow.constraints + [self.keeps(i, k, self.keep), _any(choices)]
            cases.append(z3.And(seg.mode == k, *body))
        out.append(_any(cases))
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
        return _any(at)

    def final_point(self, n: int, target: Expr) -> list[z3.BoolRef]:
        """Segment n flows for d_n and ``target`` holds at its end, at global time <= the bound."""
        seg = self.segment(n)
        cases = []
        for k in sorted(self.space.at_depth(n)):
            cases.append(z3.And(seg.mode == k, *self.flow(n, k).constraints, self.at_end(n, k).boolean(target)))
        out = [_any(cases)]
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
            no_jump_at = z3.Not(holds_at(f.guards, d))
            at_bound = z3.And(end_time == self.bound, no_jump_at)
            blocks = z3.And(
                end_time < self.bound,
                no_jump_at,
                z3.Not(holds_right_of(f.guards, d)),
                z3.Or(z3.Not(holds_at(f.invariant, d)), z3.Not(holds_right_of(f.invariant, d))),
            )
            cases.append(z3.And(seg.mode == k, *f.constraints, self.keeps(n, k, never), z3.Or(at_bound, blocks)))
        return [_any(cases)]


def _any(items: list[z3.BoolRef]) -> z3.BoolRef:
    return z3.Or(*items) if items else z3.BoolVal(False)


# ---------------------------------------------------------------- the search


@dataclass
class _Query:
    """What one property asks of the unrolling."""

    kind: PropertyKind
    keep: Expr  # holds along every jump segment of a run that still counts
    target: Expr | None  # always / reachable: the state to reach at the end
    never: Expr | None  # eventually: what the last segment keeps


def _query(system: System, prop: Property, margin: Fraction | None = None) -> _Query:
    p = system.inline(prop.condition.expr)
    if prop.kind is PropertyKind.ALWAYS:
        bad = apply(Op.NOT, p)
        return _Query(prop.kind, p, with_margin(bad, margin) if margin else bad, None)
    if prop.kind is PropertyKind.REACHABLE:
        return _Query(prop.kind, apply(Op.NOT, p), with_margin(p, margin) if margin else p, None)
    never = apply(Op.NOT, p)
    never = with_margin(never, margin) if margin else never
    return _Query(prop.kind, never, None, never)


@dataclass
class _Answer:
    verdict: z3.CheckSatResult
    model: z3.ModelRef | None
    reason: str  # z3's reason for unknown


@dataclass
class _Budget:
    """The time left, and a log of every query: (jumps, what, answer, z3 seconds)."""

    deadline: float
    log: list = field(default_factory=list)

    def solve(self, constraints: list[z3.BoolRef], what: str, depth: int, lemmas=()) -> _Answer:
        """One query, on fresh solvers: z3's non-incremental tactics (nlsat for nonlinear
        arithmetic) are much faster here than its incremental core. nlsat's running time varies
        wildly with its random seed and with redundant lemmas, so the query is retried with new
        seeds and lemma sets on doubling time slices (0.5 s, 1 s, 2 s, ...) until an answer or the
        deadline. ``lemmas``: (kind, lemma) pairs, each true of every run of the system."""
        started = clock.monotonic()
        answer: _Answer = _Answer(z3.unknown, None, "out of time")
        for seed in itertools.count():
            left = self.deadline - clock.monotonic()
            if left <= 0:
                break
            kinds = LEMMA_SETS[seed % len(LEMMA_SETS)]
            solver = z3.Solver()
            solver.set("random_seed", seed)
            solver.set("timeout", max(1, int(min(left, FIRST_SLICE * 2**seed) * 1000)))
            solver.add(constraints)
            solver.add([lemma for kind, lemma in lemmas if kind in kinds])
            verdict = solver.check()
            if verdict != z3.unknown:
                answer = _Answer(verdict, solver.model() if verdict == z3.sat else None, "")
                break
            answer = _Answer(verdict, None, solver.reason_unknown())
            if answer.reason not in ("timeout", "canceled"):
                break  # incomplete for this query: another seed will not help
        self.log.append((depth, what, str(answer.verdict), round(clock.monotonic() - started, 4)))
        return answer

    @property
    def z3_seconds(self) -> float:
        return sum(entry[3] for entry in self.log)


def check_bmc(subject: Subject, prop: Property, *, max_jumps: int, timeout_s: float) -> PropertyResult:
    """Decide ``prop`` of ``subject.system`` by bounded model checking with up to ``max_jumps`` jumps
    (see the module doc); candidate runs are replayed with ``subject.simulate``."""
    system = subject.system
    if max_jumps < 0:
        raise ValueError("max_jumps must be >= 0")
    started = clock.monotonic()
    budget = _Budget(started + timeout_s)
    bound_value = prop.within if prop.within is not None else system.horizon
    horizon = bound_value.value if bound_value is not None else None

    def result(verdict: Verdict, reason: str, *, bound: Bound | None = None, cex=None, **details) -> PropertyResult:
        details.setdefault("z3_seconds", round(budget.z3_seconds, 4))
        details.setdefault("queries", budget.log)
        return PropertyResult(
            prop.name,
            prop.kind,
            verdict,
            bound or Bound(horizon, max_jumps),
            METHOD,
            clock.monotonic() - started,
            reason,
            cex,
            details,
        )

    obstacle = closed_form_obstacle(system)
    if obstacle is not None:
        return result(Verdict.UNKNOWN, obstacle)
    if prop.kind is PropertyKind.EVENTUALLY and bound_value is None:
        return result(Verdict.UNKNOWN, "eventually needs a time bound: give 'within T' or a horizon")
    bound_expr = bound_value.expr if bound_value is not None else None
    try:
        return _search(subject, prop, bound_expr, horizon, max_jumps, budget, result)
    except NotPolynomial as exc:
        return result(Verdict.UNKNOWN, f"a guard, invariant or property is not polynomial along a segment: {exc}")
    except Unsupported as exc:
        return result(Verdict.UNKNOWN, f"not expressible in z3: {exc}")


_WHILE = {
    PropertyKind.ALWAYS: "while it holds",
    PropertyKind.REACHABLE: "while it is not reached",
    PropertyKind.EVENTUALLY: "while it has not held",
}


def _jumps(n: int) -> str:
    return f"{n} jump" if n == 1 else f"{n} jumps"


def _search(subject, prop, bound_expr, horizon, max_jumps, budget, result) -> PropertyResult:
    system = subject.system
    query = _query(system, prop)
    unroll = Unrolling(system, query.keep, bound_expr)
    runs = unroll.initial()  # runs with n jumps so far (each jump segment keeping query.keep)
    unconfirmed: _Candidate | None = None  # z3's first run that the simulator did not reproduce
    what = "witness" if prop.kind is PropertyKind.REACHABLE else "violation"
    for n in range(max_jumps + 1):
        final = unroll.final_point(n, query.target) if query.never is None else unroll.final_never(n, query.never)
        runs += unroll.take_side()
        answer = budget.solve(runs + final, what, n, unroll.lemmas)
        if answer.verdict == z3.unknown:
            return result(Verdict.UNKNOWN, f"z3 gave up at {n} jumps: {answer.reason}", **_note(unconfirmed))
        if answer.verdict == z3.sat:
            found, confirmed = _counterexample(subject, prop, unroll, answer.model, n, bound_expr, horizon, budget)
            if confirmed is not None:
                verdict = Verdict.WITNESSED if prop.kind is PropertyKind.REACHABLE else Verdict.VIOLATED
                words = {"always": "fails", "reachable": "is reached", "eventually": "never holds"}[prop.kind.value]
                reason = f"a run with {_jumps(n)}: the property {words} at t = {confirmed.time:.6g} (replayed in the simulator)"
                return result(verdict, reason, bound=Bound(horizon, n), cex=confirmed, depth=n)
            unconfirmed = unconfirmed or found  # no proof any more: look deeper for a replayable run
        runs += unroll.jump_step(n) + unroll.take_side()
        if unconfirmed is not None:
            continue
        answer = budget.solve(runs, "more jumps", n + 1, unroll.lemmas)  # a run with n + 1 jumps by the bound?
        if answer.verdict == z3.unknown:
            return result(Verdict.UNKNOWN, f"z3 gave up on the jump bound at {n + 1} jumps: {answer.reason}")
        if answer.verdict == z3.unsat:
            failed = _failed_obligation(unroll, budget)
            if failed:
                return result(Verdict.UNKNOWN, f"cannot rule out {failed}")
            verdict = Verdict.UNREACHABLE if prop.kind is PropertyKind.REACHABLE else Verdict.PROVED
            within = f"t <= {horizon:g}" if horizon is not None else "all time"
            what = "reaches" if prop.kind is PropertyKind.REACHABLE else "violates"
            reason = f"no run {what} it ({within}), and no run makes more than {_jumps(n)} {_WHILE[prop.kind]}"
            return result(verdict, reason, bound=Bound(horizon, None), max_jumps_within_bound=n)
    if unconfirmed is not None:
        return result(Verdict.UNKNOWN, "counterexample not confirmed by simulation", **_note(unconfirmed))
    return result(Verdict.UNKNOWN, f"bound reached: no {what} with <= {_jumps(max_jumps)}, and runs with more jumps exist")


def _note(found: _Candidate | None) -> dict:
    if found is None:
        return {}
    return {"unconfirmed": {"initial": found.initial, "params": found.params, "events": found.events, "time": found.time}}


def _failed_obligation(unroll: Unrolling, budget: _Budget) -> str | None:
    """A side condition (non-zero divisor, non-negative sqrt argument) that some parameter value breaks."""
    for cond, text in unroll.symbols.obligations:
        answer = budget.solve(unroll.parameter_ranges() + unroll.symbols.side + [z3.Not(cond)], "obligation", -1)
        if answer.verdict != z3.unsat:
            broken = text.replace(" is not ", " is ")
            return f"that {broken}" if answer.verdict == z3.sat else f"that {broken} (z3: {answer.reason})"
    return None


# ---------------------------------------------------------------- counterexamples


@dataclass(frozen=True)
class _Candidate:
    initial: dict[str, float]
    params: dict[str, float]
    events: tuple[tuple[float, str, str, str], ...]
    time: float  # where the property fails (always), is hit (reachable); the run's end (eventually)
    jumps: tuple[int, ...]


def _float(model: z3.ModelRef, term) -> float:
    value = model.eval(term, model_completion=True)
    if z3.is_rational_value(value):
        return float(value.as_fraction())
    if z3.is_algebraic_value(value):
        return float(value.approx(20).as_fraction())
    raise ValueError(f"no numeric value for {term}: {value}")


def _candidate(model: z3.ModelRef, unroll: Unrolling, n: int) -> _Candidate:
    system, space = unroll.system, unroll.space
    seg0 = unroll.segment(0)
    initial = {v: _float(model, seg0.state[v]) for v in system.variable_names}
    params = {p: _float(model, t) for p, t in unroll.symbols.params.items()}
    events, jumps = [], []
    for i in range(n):
        seg = unroll.segment(i)
        jid = model.eval(seg.jump, model_completion=True).as_long()
        ai, jump = space.jumps[jid]
        events.append((_float(model, seg.start + seg.dwell), space.automata[ai], jump.source, jump.target))
        jumps.append(jid)
    last = unroll.segment(n)
    return _Candidate(initial, params, tuple(events), _float(model, last.start + last.dwell), tuple(jumps))


def _counterexample(subject, prop, unroll, model, n, bound_expr, horizon, budget) -> tuple[_Candidate, Counterexample | None]:
    """z3's run and its replay (None: not confirmed). If the simulator does not confirm it, ask
    again with a margin on the property (rounding), then also excluding the jump sequences tried
    so far (z3 may order simultaneous jumps differently from the simulator)."""
    tried = [_candidate(model, unroll, n)]
    system = subject.system
    confirmed = _confirm(subject, prop, tried[0], horizon)
    retries = [(m, False) for m in MARGINS] + [(MARGINS[-1], True)] * SEQUENCE_RETRIES
    for margin, exclude in retries:
        if confirmed is not None:
            break
        excluded = [c.jumps for c in tried] if exclude else []
        again = _solve_depth(system, prop, n, bound_expr, budget, margin=margin, excluded=excluded)
        if again is None:
            continue
        tried.append(again)
        confirmed = _confirm(subject, prop, again, horizon)
    return tried[0], confirmed


def _solve_depth(system, prop, n, bound_expr, budget, *, margin, excluded=()) -> _Candidate | None:
    """A fresh query at exactly n jumps whose violation holds with a margin (a robust witness),
    avoiding the ``excluded`` jump sequences."""
    query = _query(system, prop, margin)
    unroll = Unrolling(system, query.keep, bound_expr)
    runs = unroll.initial()
    for i in range(n):
        runs += unroll.jump_step(i)
    final = unroll.final_point(n, query.target) if query.never is None else unroll.final_never(n, query.never)
    for jumps in excluded:
        runs.append(z3.Or(*(unroll.segment(i).jump != j for i, j in enumerate(jumps))) if jumps else z3.BoolVal(False))
    answer = budget.solve(runs + final + unroll.take_side(), f"margin {margin}", n, unroll.lemmas)
    return _candidate(answer.model, unroll, n) if answer.verdict == z3.sat else None


def _confirm(subject: Subject, prop: Property, found: _Candidate, horizon: float | None) -> Counterexample | None:
    """Replay ``found`` in the simulator; the counterexample if the property fails there too.

    The simulator must see the failure (the hit, for reachable) in floats, and either take z3's
    jumps at z3's times -- then the replay is z3's run, on which the failure is exact -- or show
    it by a margin that rounding and the integration tolerance cannot explain (as the falsifier:
    ``CONFIRM_MARGIN`` times the largest comparison operand). For eventually, where the replay is
    only sampled, the jumps must always match.
    """
    model = subject
    system = subject.system
    if prop.kind is PropertyKind.EVENTUALLY:
        until = float(horizon)  # type: ignore[arg-type]
        run = model.simulate(set=found.initial, params=found.params, until=until, dt=until / 4000)
        if run.status not in (Status.COMPLETED, Status.AT_REST, Status.INVARIANT):
            return None  # Zeno, blow-up: not the run z3 found
        outcome = monitor(run, prop, system, until)
        if outcome.holds or not _same_jumps(found, run, prefix=False):
            return None
        return _record(prop, found, run, until, float(outcome.time), outcome.robustness)
    t = found.time
    delta = 1e-6 * max(1.0, abs(t))
    for until in (t, t + delta):
        run = model.simulate(set=found.initial, params=found.params, until=until, dt=0)
        trace = Trace.from_run(run, system)
        if run.status is Status.AT_REST and run.time < t:
            trace = trace.extended(np.array([t]))  # nothing changes any more: the last state holds
        trace = trace.select(np.abs(trace.time - t) <= delta)
        if not len(trace):
            continue
        outcome = monitor_trace(trace, prop, t + delta)
        margin = CONFIRM_MARGIN * outcome.scale
        if prop.kind is PropertyKind.REACHABLE:
            seen, robust = outcome.holds, outcome.robustness >= margin
        else:
            seen, robust = not outcome.holds, outcome.robustness < -margin
        if seen and (robust or _same_jumps(found, run, prefix=True)):
            return _record(prop, found, run, until, float(outcome.time), outcome.robustness)
    return None


def _same_jumps(found: _Candidate, run, *, prefix: bool) -> bool:
    """The replay takes z3's jumps, in order, each within 1e-6 (relative) of z3's time."""
    replayed = [(e.time, e.automaton, e.source, e.target) for e in run.events]
    if prefix:
        replayed = replayed[: len(found.events)]
    if len(replayed) != len(found.events):
        return False
    return all(a[1:] == b[1:] and abs(a[0] - b[0]) <= 1e-6 * (1 + abs(a[0])) for a, b in zip(found.events, replayed, strict=True))


def _record(prop, found: _Candidate, run, until: float, at: float, rob: float) -> Counterexample:
    events = tuple((e.time, e.automaton, e.source, e.target) for e in run.events if e.time <= at + 1e-9 * (1 + abs(at)))
    return Counterexample(
        property=prop.name,
        kind=prop.kind.value,
        initial=dict(found.initial),
        params=dict(found.params),
        until=until,
        time=at,
        events=events,
        robustness=rob,
        explanation=f"bmc: z3 found a run with {_jumps(len(found.events))}; the simulator reproduces it ({run.status.value})",
    )
