"""bmc's queries: what a property asks of the unrolling, and the solving of one query on fresh solvers."""

from __future__ import annotations

import functools
import itertools
import time as clock
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import NamedTuple

import z3

from ...ir.nodes import Expr, Op, Property, PropertyKind, System, apply
from .unrolling import Lemma, LemmaKind, Unrolling
from .z3enc import with_margin

LEMMA_SETS = ((LemmaKind.ROOT,), (LemmaKind.ROOT, LemmaKind.CLOSURE), (), (LemmaKind.CLOSURE,))
FIRST_SLICE = 0.5  # seconds: the first time slice of a query (see solve_on_slices)


@dataclass
class Query:
    """What one property asks of the unrolling."""

    kind: PropertyKind
    keep: Expr  # holds along every jump segment of a run that still counts
    target: Expr | None  # always / reachable: the state to reach at the end
    never: Expr | None  # eventually: what the last segment keeps

    def final(self, unroll: Unrolling, n: int) -> list[z3.BoolRef]:
        """The end of a run with n jumps that answers the query (see ``Unrolling.final_point`` / ``final_never``)."""
        if self.never is not None:
            return unroll.final_never(n, self.never)
        assert self.target is not None  # always / reachable
        return unroll.final_point(n, self.target)


def query_of(system: System, prop: Property, margin: Fraction | None = None) -> Query:
    p = system.inline(prop.condition.expr)
    if prop.kind is PropertyKind.ALWAYS:
        bad = apply(Op.NOT, p)
        return Query(prop.kind, p, with_margin(bad, margin) if margin else bad, None)
    if prop.kind is PropertyKind.REACHABLE:
        return Query(prop.kind, apply(Op.NOT, p), with_margin(p, margin) if margin else p, None)
    never = apply(Op.NOT, p)
    never = with_margin(never, margin) if margin else never
    return Query(prop.kind, never, None, never)


@dataclass
class Answer:
    verdict: z3.CheckSatResult
    model: z3.ModelRef | None
    reason: str  # z3's reason for unknown


class Logged(NamedTuple):
    """One query asked: at how many jumps, what for, z3's answer, its seconds."""

    jumps: int
    what: str
    answer: str
    seconds: float


def solve_on_slices(
    constraints: Sequence[z3.BoolRef],
    lemmas_for: Callable[[int], Sequence[z3.BoolRef]],
    deadline: float,
    *,
    now: Callable[[], float] = clock.monotonic,
    logic: str | None = None,
) -> Answer:
    """One query on fresh solvers (``z3.SolverFor(logic)``, else ``z3.Solver()``), seed 0, 1,
    2, ... each with the redundant lemmas ``lemmas_for(seed)``, on doubling time slices
    (FIRST_SLICE, twice that, ...) until an answer or the ``deadline`` (on the clock ``now``).
    An unknown other than a time-out ends it at once: another seed will not help."""
    answer = Answer(z3.unknown, None, "out of time")
    for seed in itertools.count():
        left = deadline - now()
        if left <= 0:
            break
        solver = z3.SolverFor(logic) if logic is not None else z3.Solver()
        solver.set("random_seed", seed)
        solver.set("timeout", max(1, int(min(left, FIRST_SLICE * 2**seed) * 1000)))
        solver.add(*constraints)
        solver.add(*lemmas_for(seed))
        verdict = solver.check()
        if verdict != z3.unknown:
            return Answer(verdict, solver.model() if verdict == z3.sat else None, "")
        answer = Answer(verdict, None, solver.reason_unknown())
        if answer.reason not in ("timeout", "canceled"):
            break  # incomplete for this query: another seed will not help
    return answer


@functools.cache
def _has_quantifiers() -> z3.Probe:
    return z3.Probe("has-quantifiers")


def quantifier_free(constraints: Sequence[z3.BoolRef]) -> bool:
    """Whether no constraint has a quantifier (then z3 may solve it as QF_NRA): z3's own probe
    on a goal of them, which walks the terms natively (walking them through z3's Python API took
    a fifth of an exact validation's CPU). Only the choice of logic depends on it."""
    goal = z3.Goal()
    goal.add(*constraints)
    return _has_quantifiers()(goal) == 0.0


@dataclass
class Budget:
    """The time left, and a log of every query."""

    deadline: float
    log: list[Logged] = field(default_factory=list)

    def solve(self, constraints: list[z3.BoolRef], what: str, depth: int, lemmas: Sequence[Lemma] = ()) -> Answer:
        """One query, on fresh solvers: z3's non-incremental tactics (nlsat for nonlinear
        arithmetic) are much faster here than its incremental core. nlsat's running time varies
        wildly with its random seed and with redundant lemmas, so the query is retried with new
        seeds and lemma sets on doubling time slices (0.5 s, 1 s, 2 s, ...) until an answer or the
        deadline. ``lemmas``: each true of every run of the system (``LEMMA_SETS`` picks by kind)."""
        started = clock.monotonic()

        def lemmas_for(seed: int) -> list[z3.BoolRef]:
            kinds = LEMMA_SETS[seed % len(LEMMA_SETS)]
            return [lemma for kind, lemma in lemmas if kind in kinds]

        answer = solve_on_slices(constraints, lemmas_for, self.deadline)
        self.log.append(Logged(depth, what, str(answer.verdict), round(clock.monotonic() - started, 4)))
        return answer

    @property
    def z3_seconds(self) -> float:
        return sum(entry.seconds for entry in self.log)
