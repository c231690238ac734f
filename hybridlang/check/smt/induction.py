"""Unbounded proofs by induction: ``always P`` (and ``reachable P`` as ``always not P``) for all time.

A candidate invariant I is a conjunction of *conjuncts*: the top-level conjuncts of P and of every
``invariant NAME: COND`` the spec states (and, where these give no proof, bounds on the initial set
of the polynomials every flow conserves: ``integrals.py``). I is an inductive invariant when,
checked by z3 on exact rationals,

1. **init**: every initial state (every value in the initial sets and parameter ranges, time 0,
   the initial modes) satisfies I;
2. **jumps**: for every combination of modes the jump graph can reach and every jump leaving it,
   a state satisfying I and the (closed) guard is mapped by the resets to a state satisfying I
   under the new modes;
3. **flows**: in every combination of modes, a flow that starts in I stays in I (below);

and then P follows from I in every combination of modes. Conjuncts that fail a check are dropped
and the checks are repeated until none fails (Houdini); the dropped ones are named in the reason.
By induction over the jumps of a run, every state of every run satisfies I, hence P. Nothing is
assumed of the run's length: the verdict holds for all time and any number of jumps.

Flows (differential induction). Along a flow the state stays in the closed *domain* R: the closure
of the modes' invariants and, since jumps are urgent, the closure of "no guard holds". Conjuncts
are established one after another (a differential cut): R grows by each established conjunct.
A conjunct C, in negation normal form over polynomial atoms ``p >= 0`` / ``p > 0``, is established
when each of its atoms, with ``p'`` its Lie derivative along the flow,

* keeps its sign along every flow: ``p' = q p`` exactly for a polynomial q (a Darboux
  polynomial, found by exact division; then p(t) = p(0) exp(integral of q)), or
* holds everywhere in R (``R -> p >= 0``), or
* never decreases in R (``R -> p' >= 0``), or
* strictly increases wherever it touches zero: ``R and C and p = 0 -> p' > 0`` for a closed atom,
  ``R and closure(C) and p = 0 -> p' > 0`` for a strict one.

Soundness: let t* be the first time the flow leaves C. Just before t* the atoms' truth values are
constant (the flow is analytic, so each p(x(t)) has isolated zeros or vanishes), so x(t*) satisfies
the closure of that assignment, and a strict atom of it that reached zero would have been negative
just before t* (p' > 0 there): x(t*) is in C. At x(t*) every true atom stays true for a while (by
continuity where p > 0, by p' > 0, monotonicity or the Darboux identity where p = 0, or
because R implies it), and C is
monotone in its atoms, so the flow is in C just after t*: a contradiction. Where a flow is only
piecewise polynomial (``abs``, ``min``, ``max``, ``if`` of the state), analyticity fails and only
conjuncts without strict atoms are established there.

Transcendental terms: ``sin(e)`` and ``cos(e)`` of a state expression e whose derivative is
polynomial are recast as two new states s, c with ``s' = c e'``, ``c' = -s e'`` and the identity
``s^2 + c^2 = 1``; initially they lie in outward-rounded enclosures of sin and cos over the
initial box, after a jump that changes e anywhere on the unit circle (tightly enclosed if e becomes
a constant). ``pi`` and transcendental functions of constants are fresh reals inside outward-rounded
enclosures. Every z3 answer other than unsat counts as a failed check, so a timeout can cost a
proof but never make one.
"""

from __future__ import annotations

import time as clock

from ...ir.nodes import Expr, Op, Property, PropertyKind, System, apply, mode_test
from ...ir.symbolic import NotDifferentiable
from ..numeric.interval import DomainError
from ..verdict import Bound, Method, PropertyResult, Verdict
from .conjuncts import Atom, Conjunct, Recast, atoms, split_conjuncts
from .integrals import first_integrals, integral_conjuncts
from .prover import QUERY_SLICE, Failure, Out, Prover, Stats
from .z3enc import Unsupported

METHOD = Method.INDUCTION
# Modules: ``conjuncts`` (the candidate's conjuncts and atoms, the sin / cos recast), ``prover``
# (the z3 checks: init, jumps, flows); this one assembles the proof and its verdict.
__all__ = ["METHOD", "QUERY_SLICE", "Atom", "Conjunct", "Prover", "Recast", "atoms", "check_induction", "split_conjuncts"]


# ---------------------------------------------------------------- entry point


def check_induction(system: System, prop: Property, *, timeout_s: float = 30.0) -> PropertyResult:
    """Decide ``always P`` / ``reachable P`` for all time by an inductive invariant (module doc)."""
    started = clock.monotonic()

    def result(verdict: Verdict, reason: str, stats: Stats | None = None) -> PropertyResult:
        details = (
            {}
            if stats is None
            else {"queries": stats.queries, "z3_unknown": stats.unknown, "z3_seconds": round(stats.z3_seconds, 4)}
        )
        return PropertyResult(
            prop.name, prop.kind, verdict, Bound(None), METHOD, clock.monotonic() - started, reason, None, details
        )

    if prop.kind is PropertyKind.STL:
        return result(Verdict.UNKNOWN, "induction does not decide temporal formulas (always [a, b], eventually [a, b], until)")
    if prop.kind is PropertyKind.EVENTUALLY:
        return result(Verdict.UNKNOWN, "induction proves only always and unreachable")
    condition = system.inline(prop.condition.expr)
    safe = condition if prop.kind is PropertyKind.ALWAYS else apply(Op.NOT, condition)
    try:
        prover = Prover(system, started + timeout_s)
        candidates = _candidates(system, prover, safe)
        goal = prover.recast(safe)
        current, dropped = _houdini(prover, candidates)
        obligation = prover.obligations_hold()
        if obligation is not None:
            return result(Verdict.UNKNOWN, f"induction: {obligation}", prover.stats)
        where = prover.implies_everywhere(current, goal)
        if where is not None:  # again with the first integrals' bounds (a proof without them costs nothing more)
            found = integral_conjuncts(system, first_integrals(system, prover.flows))
            if found:
                more = [Conjunct(label, prover.recast(e)) for label, e in found]
                current, dropped = _houdini(prover, more + candidates)
                where = prover.implies_everywhere(current, goal)
    except Out:
        return result(Verdict.UNKNOWN, "induction: out of time")
    except (Unsupported, NotDifferentiable, DomainError) as exc:
        return result(Verdict.UNKNOWN, f"induction: {exc}")
    stats = prover.stats
    if where is None:
        verdict = Verdict.PROVED if prop.kind is PropertyKind.ALWAYS else Verdict.UNREACHABLE
        n, k = len(current), len(prover.vectors)
        out = result(
            verdict,
            f"inductive invariant of {n} conjunct{'s' if n != 1 else ''} ({_origins(current)}), preserved "
            f"by every jump and flow of {k} mode combination{'s' if k != 1 else ''} "
            f"({stats.queries} z3 queries)",
            stats,
        )
        out.details["invariant"] = [f"{c.text}  [{c.label}]" for c in current]
        return out
    return result(Verdict.UNKNOWN, _not_proved(dropped, where, stats), stats)


def _candidates(system: System, prover: Prover, safe: Expr) -> list[Conjunct]:
    """The candidate conjuncts: of the property, of each stated invariant, of each mode's invariant
    (where they do not prove it, ``check_induction`` adds the bounds of the flows' first
    integrals on the initial set: ``integrals.py``)."""
    candidates = [Conjunct("property", prover.recast(e)) for e in split_conjuncts(safe)]
    for name, cond in system.invariants:
        candidates += [Conjunct(f"invariant {name}", prover.recast(e)) for e in split_conjuncts(system.inline(cond.expr))]
    for automaton in system.automata:  # a mode's invariant holds wherever a flow in it is
        for mode in automaton.modes:
            for inv in mode.invariants:
                claim = apply(Op.IMPLIES, mode_test(automaton.name, mode.name), system.inline(inv.expr))
                candidates += [
                    Conjunct(f"invariant of {automaton.name}.{mode.name}", prover.recast(e)) for e in split_conjuncts(claim)
                ]
    return candidates


def _houdini(prover: Prover, candidates: list[Conjunct]) -> tuple[list[Conjunct], list[Failure]]:
    """Drop the conjuncts that fail a check until none fails: (the inductive rest, the dropped)."""
    dropped: list[Failure] = []
    current = list(candidates)
    while True:
        failures = prover.check_init(current)
        if not failures:
            failures = prover.check_jumps(current)
        if not failures:
            failures = prover.check_flows(current)
        if not failures:
            return current, dropped
        dropped += failures
        gone = {id(f.conjunct) for f in failures}
        current = [c for c in current if id(c) not in gone]


def _not_proved(dropped: list[Failure], where: str | None, stats: Stats) -> str:
    """Why no proof: the conjuncts dropped (and by what), or where the invariant misses the property."""
    unknowns = f"; {stats.unknown} z3 queries unanswered" if stats.unknown else ""
    if dropped:
        lost = "; ".join(f"{f.conjunct.text} ({f.conjunct.label}) by {f.where}" for f in dropped[:3])
        more = f" and {len(dropped) - 3} more" if len(dropped) > 3 else ""
        why = f"not preserved: {lost}{more}"
    else:
        why = f"the invariant does not imply the property in {where}"
    return f"induction: {why}{unknowns} (an inductive strengthening stated as 'invariant NAME: COND' may decide it)"


def _origins(conjuncts: list[Conjunct]) -> str:
    """Where the conjuncts come from, e.g. "the property, invariants a, b, 2 mode invariants"."""
    labels = [c.label for c in conjuncts]
    stated = list(
        dict.fromkeys(
            label[len("invariant ") :]
            for label in labels
            if label.startswith("invariant ") and not label.startswith("invariant of ")
        )
    )
    modes = len({label for label in labels if label.startswith("invariant of ")})
    integrals = list(dict.fromkeys(label for label in labels if label.startswith("the first integral ")))
    parts = ["the property"] if "property" in labels else []
    parts += integrals
    if stated:
        parts.append(f"invariant{'s' if len(stated) != 1 else ''} {', '.join(stated)}")
    if modes:
        parts.append(f"{modes} mode invariant{'s' if modes != 1 else ''}")
    return ", ".join(parts) or "none"
