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

import time as _time
from dataclasses import dataclass, field

import z3

from ...ir.nodes import Op, Property, PropertyKind, System, apply
from ..smt.solving import quantifier_free, solve_on_slices
from ..smt.z3enc import (
    Encoder,
    NotPolynomial,
    Unsupported,
    rational,
)
from ..verdict import Counterexample, Evidence, EvidenceMethod, Validation
from .exactmodel import Refused
from .exactquery import ExactRun, jumps_text

DEFAULT_SECONDS = 60.0


class _OutOfTime(Exception):
    pass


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
    # (a candidate failing at t = 0: its start alone, no flow needed, the only query)
    at_start = _fails_at_start(run, deadline) if cex.time <= 0 else None
    if at_start is not None:
        return Validation(at_start, "", _time.perf_counter() - started)
    try:
        evidence, reasons, timed_out, longest = _prefixes(run, solved, attempts, deadline)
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
            f"(z3: unsat for every prefix of its {jumps_text(len(run.moves))}{stops})"
        )
    return refuse(f"not shown exactly that the run from {run.start_text} {does}: " + "; ".join(dict.fromkeys(reasons)), timed_out)


def _fails_at_start(run: ExactRun, deadline: float) -> Evidence | None:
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


def _prefixes(run: ExactRun, solved: _Prefix, attempts: list[int], deadline: float):
    """The staged search over the prefixes ``attempts`` (module docstring, "How it is solved"):
    (evidence or None, the reasons, whether it ran out of time, the longest prefix that follows
    the rules). A may-move is tried first at the candidate's instant."""
    reasons: list[str] = []
    timed_out = False
    pins = solved.pins  # the exact values of the prefix's unknowns, jump by jump
    longest = solved.longest  # the longest prefix that may follow the rules
    for n in attempts:
        try:
            while solved.pinned < min(n, longest):  # stage by stage: each jump from the exact state before it
                if _time.perf_counter() >= deadline:
                    raise _OutOfTime
                answer, model, why = z3.unknown, None, ""
                near = run.near(solved.pinned)
                if near:  # a may-move: first at the candidate's instant (the run it found), then anywhere
                    answer, model, why = _solve(run.stage(solved.pinned, pins) + near, [], deadline)
                if answer != z3.sat:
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
                    reasons.append(f"the exact values found jump by jump do not satisfy the whole run with {jumps_text(n)}")
                    continue
            if answer == z3.sat:
                try:
                    evidence = run.evidence(model, n)
                except Refused as exc:
                    reasons.append(str(exc))
                    continue
                return evidence, reasons, False, longest
            if answer == z3.unknown:
                reasons.append(f"z3 answered unknown ({why}) with {jumps_text(n)}")
                if why in ("timeout", "canceled", "out of time"):
                    raise _OutOfTime
        except _OutOfTime:
            timed_out = True
            break
        except Refused as exc:
            reasons.append(str(exc))
        except z3.Z3Exception as exc:
            reasons.append(f"z3 failed with {jumps_text(n)}: {exc}")
    return None, reasons, timed_out, longest


def _whole(run: ExactRun, attempts: list[int], deadline: float):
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
                reasons.append(f"z3 answered unknown ({why}) on the whole run with {jumps_text(n)}")
                if why in ("timeout", "canceled", "out of time"):
                    return None, reasons, True
        except Refused as exc:
            reasons.append(str(exc))
        except z3.Z3Exception as exc:
            reasons.append(f"z3 failed with {jumps_text(n)}: {exc}")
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


@dataclass
class _Prefix:
    """A run followed by ``validate_exact`` and the exact values of its first ``pinned`` jumps
    (``pins``), solved stage by stage; ``longest``: the prefix after which a stage was unsat."""

    run: ExactRun
    system: System  # kept alive while its id is in the key
    longest: int
    pins: list[z3.BoolRef] = field(default_factory=list)
    pinned: int = 0


def _run_for(system: System, prop: Property, cex: Counterexample, shared: dict | None) -> tuple[ExactRun, _Prefix]:
    """The exact run of ``cex`` for ``prop``: with ``shared``, the one another property of the
    check followed from the same start along the same events with the same bound, if any (its
    segments, jumps and stage values hold whatever the property: only ``failure`` reads it).
    Sound as it stands: each property's whole query, with every unknown pinned, is solved anew,
    and only its ``sat`` is evidence. The obligations and root definitions the other property's
    failure added to the shared ``Symbols`` only restrict the query (or define unused terms)."""
    if shared is None:
        run = ExactRun(system, prop, cex)
        return run, _Prefix(run, system, len(run.moves))
    bound = prop.within if prop.within is not None else system.horizon
    start = (tuple(sorted(cex.initial.items())), tuple(sorted(cex.params.items())), tuple(cex.start_modes))
    key = (id(system), start, tuple(cex.events), None if bound is None else bound.expr)
    found = shared.get(key)
    if found is None:
        run = ExactRun(system, prop, cex)
        found = shared[key] = _Prefix(run, system, len(run.moves))
        return run, found
    return found.run.for_property(prop, cex), found
