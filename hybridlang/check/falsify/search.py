"""Method 4 of the checker: falsification by simulation.

The search space is the box of the declared initial sets (variables ``in [lo, hi]``) and
parameter ranges; everything else is at its nominal value. Runs, in this order, until a
counterexample is confirmed, the run budget is spent or the deadline passes:

1. the nominal point;
2. the corners of the box (all 2^n when n <= 10 and they fit the budget, else a seeded sample);
3. uniformly random points (a ``numpy`` Generator seeded with ``seed``);
4. a robustness-guided compass search (poll +-step along each axis, clipped to the box, halve
   the step when no poll improves) from the best points found so far.

A system with may-jumps has more runs than its starts: at every point the search simulates the
run of each may policy of ``MAY_POLICIES`` (the first instant of each window, the last, and
``RANDOM_POLICIES`` seeded draws; sim/may.py) and keeps the worst. Each counts against the
budget; a counterexample records its policy, so that ``--replay`` follows the same run.

A run is a counterexample only when it confirms one: an ``always`` / ``eventually`` property
fails with margin (robustness < -1e-6 * scale, scale = the largest comparison operand on the
run, at least 1), or an ``eventually`` run stops with a failure (Zeno, invariant, non-finite)
before the property held; a ``reachable`` property is hit. Each run is simulated until T (the
property's ``within``, else the horizon) with samples every T / 2000 (``sample_interval``) and
the simulator's default tolerances, so ``hybridlang simulate --replay`` reproduces it exactly.

The same seed and budget give the same result, unless the deadline cuts the search short.
"""

from __future__ import annotations

import itertools
import time as _time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...ir.evaluate import EvaluationError, evaluate
from ...ir.initial import conditions_in, start_box
from ...ir.modes import ModeGraph
from ...ir.nodes import Property, PropertyKind, ValueKind
from ...sim.result import Run
from ..subject import Subject
from ..verdict import Counterexample
from .monitor import Outcome, bound_of
from .stl import property_outcome

SAMPLES_PER_RUN = 2000
MARGIN = 1e-6  # relative margin a violation or a hit needs (times the run's scale)
TIE = 1e-9  # relative time within which an event at the bound is a tie
MAX_CORNER_DIMENSION = 10
MAX_CANDIDATES = 4  # runs breaking the property that ``accept`` may reject before the search gives up
RANDOM_POLICIES = 2  # seeded random may policies tried at each point of a system with may-jumps


def sample_interval(until: float) -> float:
    """The sample interval the falsifier (and the replay of its counterexamples) uses."""
    return until / SAMPLES_PER_RUN if until > 0 else 0.0


def property_until(model: Subject, prop: Property) -> float:
    """How long to simulate for ``prop``: its ``within``, else the horizon (else 100)."""
    return bound_of(prop, model.default_until())


@dataclass(frozen=True)
class Dimension:
    kind: ValueKind
    name: str
    low: float
    high: float


@dataclass(frozen=True)
class FalsifyResult:
    counterexample: Counterexample | None
    runs: int  # simulations made
    seconds: float
    best_robustness: float  # the most violating robustness seen (for reachable: the closest to a hit)
    best_point: dict[str, float]  # where it was seen (variables and parameters of the box)
    stopped_by: str  # "found", "budget", "deadline", "exhausted" (the search converged) or "unvalidated"
    rejected: tuple[str, ...] = ()  # why the runs that broke it on the simulator were not accepted


class _Found(Exception):
    def __init__(self, run: Run, outcome: Outcome, policy: tuple[str, int]):
        self.run = run
        self.outcome = outcome
        self.policy = policy


def may_policies(model: Subject) -> tuple[tuple[str, int], ...]:
    """The (policy, seed) pairs of the runs the search makes at each point (module docstring)."""
    if not model.system.may_jumps:
        return (("earliest", 0),)
    return (("earliest", 0), ("latest", 0), *(("random", k) for k in range(1, RANDOM_POLICIES + 1)))


class _Spent(Exception):
    def __init__(self, why: str):
        self.why = why


def search_box(model: Subject) -> list[Dimension]:
    """The box of the search: variables with an initial set and parameters with a range."""
    dims = []
    for v in model.system.variables:
        if v.initial_set is not None and v.initial_set.high.value > v.initial_set.low.value:
            dims.append(Dimension(ValueKind.VAR, v.name, v.initial_set.low.value, v.initial_set.high.value))
    for p in model.system.parameters.values():
        if p.range is not None and p.range.high.value > p.range.low.value:
            dims.append(Dimension(ValueKind.PARAM, p.name, p.range.low.value, p.range.high.value))
    return dims


def _fixed_values(model: Subject) -> tuple[dict[str, float], dict[str, float]]:
    """Values of everything outside the box: nominal, or the single point of a degenerate set."""
    initial, params = model.nominal()
    for v in model.system.variables:
        if v.initial_set is not None and v.initial_set.high.value <= v.initial_set.low.value:
            initial[v.name] = v.initial_set.low.value
    for p in model.system.parameters.values():
        if p.range is not None and p.range.high.value <= p.range.low.value:
            params[p.name] = p.range.low.value
    return initial, params


class _Search:
    def __init__(
        self,
        model: Subject,
        prop: Property,
        budget_runs: int,
        deadline_s: float,
        accept: Callable[[Counterexample, Run], Counterexample | str] | None = None,
    ):
        self.model = model
        self.prop = prop
        self.accept = accept
        self.rejected: list[str] = []  # why candidates were not accepted
        self.accepted: Counterexample | None = None
        self.dims = search_box(model)
        self.until = property_until(model, prop)
        self.dt = sample_interval(self.until)
        # a verdict must not hang on the simulator's rounding: a target an eventually property
        # meets within ``tie`` after its bound (a jump at 11.000000000000009 for a bound of 11)
        # is a tie, never evidence; values need a margin (MARGIN) for the same reason
        self.tie = TIE * max(1.0, self.until)
        self.budget = budget_runs
        self.deadline = _time.monotonic() + deadline_s
        self.start = _time.monotonic()
        self.cache: dict[tuple[float, ...], float] = {}
        self.best: tuple[float, tuple[float, ...]] | None = None
        self.fixed = _fixed_values(model)
        self.nominal_u = self._nominal_u()
        self.graph = ModeGraph(model.system)
        self.several_starts = len(self.graph.initial_vectors()) > 1
        self.start_modes: tuple[str, ...] = ()  # the combination of initial modes of the run being judged
        self.consts = {n: c.value.value for n, c in model.system.constants.items()}
        # per combination of initial modes: its conditions, and the search box cut by their bounds
        self.combinations = [
            (
                v,
                conditions_in(model.system, v.names),
                _cut(self.dims, start_box(conditions_in(model.system, v.names), self.consts)),
            )
            for v in self.graph.initial_vectors()
        ]
        self.policies = may_policies(model)
        self.policy = self.policies[0]  # the policy of the run being judged
        self.runs = 0  # simulations made (the budget)

    def _nominal_u(self) -> tuple[float, ...]:
        initial, params = self.model.nominal()
        out = []
        for d in self.dims:
            value = initial[d.name] if d.kind is ValueKind.VAR else params[d.name]
            out.append(min(1.0, max(0.0, (value - d.low) / (d.high - d.low))))
        return tuple(out)

    def point(self, u: tuple[float, ...]) -> tuple[dict[str, float], dict[str, float]]:
        initial, params = dict(self.fixed[0]), dict(self.fixed[1])
        for d, x in zip(self.dims, u, strict=True):
            value = d.low if x <= 0 else d.high if x >= 1 else min(d.high, max(d.low, d.low + x * (d.high - d.low)))
            (initial if d.kind is ValueKind.VAR else params)[d.name] = value
        return initial, params

    def starts(self, initial: dict[str, float], params: dict[str, float]) -> list[tuple[tuple[str, ...], dict, dict]]:
        """The runs a point of the search stands for: per combination of initial modes, the point
        moved into the box its conditions' bounds cut (so that a set that is a point in one
        variable, SpaceEx's x == 0, is searched too), where its conditions (and, with several
        combinations, its invariants) hold there (in floating point: the evidence decides it
        again, exactly or by enclosure); each as (its start modes, ``()`` with one combination,
        the initial values, the parameters). ``()`` with the point itself when there is nothing
        to cut; none when the point is outside every combination's set."""
        system = self.model.system
        if not self.several_starts and not system.initial_conditions:
            return [((), initial, params)]
        out = []
        for v, conditions, box in self.combinations:
            if box is None:
                continue
            moved = {n: min(max(x, box[n][0]), box[n][1]) if n in box else x for n, x in initial.items()}
            moved_params = {n: min(max(x, box[n][0]), box[n][1]) if n in box else x for n, x in params.items()}
            invariants = [system.inline(c.expr) for m in self.graph.current(v.modes) for c in m.invariants]
            if _within([*conditions, *(invariants if self.several_starts else [])], moved, moved_params, self.consts, v.names):
                out.append((tuple(v.names.values()) if self.several_starts else (), moved, moved_params))
        return out

    def found(self, run: Run, outcome: Outcome) -> None:
        """A run that breaks the property on the simulator: ``_Found`` if it is accepted (validated,
        see validate.py), else the search goes on (at most MAX_CANDIDATES are looked at)."""
        if self.accept is not None:
            answer = self.accept(_counterexample(self.prop, run, outcome, self.until, self.start_modes, self.policy), run)
            if isinstance(answer, str):
                self.rejected.append(answer)
                if len(self.rejected) >= MAX_CANDIDATES:
                    raise _Spent("unvalidated")
                return
            self.accepted = answer
        raise _Found(run, outcome, self.policy)

    def objective(self, run: Run, outcome: Outcome) -> float:
        """Smaller is closer to a counterexample; a confirmed one raises ``_Found``."""
        kind = self.prop.kind
        margin = MARGIN * outcome.scale
        if kind is PropertyKind.STL:
            # minimise the formula's robustness; a run that ends before its horizon has none
            if outcome.robustness != outcome.robustness:
                return float("inf")
            if outcome.robustness < -margin:
                self.found(run, outcome)
            return outcome.robustness
        if kind is PropertyKind.REACHABLE:
            if outcome.holds and outcome.robustness >= margin:
                self.found(run, outcome)
            return -outcome.robustness
        if not outcome.holds:
            if kind is PropertyKind.EVENTUALLY:
                # it must still fail a little past the bound: P holding just after T is a tie
                later = property_outcome(run, self.prop, self.model.system, self.until, extend=self.tie)
                if later.holds:
                    return outcome.robustness
                if outcome.stopped:
                    self.found(run, outcome)
                    return outcome.robustness
            if outcome.robustness < -margin:
                self.found(run, outcome)
        return outcome.robustness

    def evaluate(self, u) -> float:
        u = tuple(float(min(1.0, max(0.0, x))) for x in u)
        if u in self.cache:
            return self.cache[u]
        if self.runs >= self.budget:
            raise _Spent("budget")
        if _time.monotonic() > self.deadline:
            raise _Spent("deadline")
        initial, params = self.point(u)
        self.cache[u] = value = float("inf")  # counts against the budget even if it is the counterexample
        starts = self.starts(initial, params)  # none: a start outside ``initial COND`` is no run
        if not starts:
            self.runs += 1  # (it counts: the search must end)
        for modes, start, values in starts:
            self.start_modes = modes
            for k, (policy, seed) in enumerate(self.policies):
                if k and (self.runs >= self.budget or _time.monotonic() > self.deadline):
                    break
                self.policy = (policy, seed)
                self.runs += 1
                run = self.model.simulate(
                    set=start, params=values, until=self.until + self.tie, dt=self.dt, start_modes=modes, may=policy, seed=seed
                )
                outcome = property_outcome(run, self.prop, self.model.system, self.until)
                value = min(value, self.objective(run, outcome))
        self.cache[u] = value
        if self.best is None or value < self.best[0]:
            self.best = (value, u)
        return value

    # ------------------------------------------------------------ phases

    def corners(self, rng: np.random.Generator) -> list[tuple[float, ...]]:
        n = len(self.dims)
        room = max(0, self.budget - 1)
        if n <= MAX_CORNER_DIMENSION and 2**n <= room:
            return [tuple(float(b) for b in bits) for bits in itertools.product((0, 1), repeat=n)]
        # too many to try them all: a seeded sample of distinct corners, half the budget at most
        count = max(1, room // 2)
        chosen: dict[tuple[float, ...], None] = {}
        for _ in range(50 * count):
            if len(chosen) >= count:
                break
            chosen.setdefault(tuple(float(b) for b in rng.integers(0, 2, size=n)), None)
        return list(chosen)

    def compass(self, u0: tuple[float, ...], rng: np.random.Generator, min_step: float = 1 / 1024) -> None:
        u = np.array(u0, dtype=float)
        f = self.evaluate(tuple(u))
        step = 0.25
        n = len(u)
        while step >= min_step:
            improved = False
            for i in rng.permutation(n):
                for sign in (1.0, -1.0):
                    trial = u.copy()
                    trial[i] = min(1.0, max(0.0, trial[i] + sign * step))
                    if trial[i] == u[i]:
                        continue
                    g = self.evaluate(tuple(trial))
                    if g < f:
                        u, f, improved = trial, g, True
                        break
            if not improved:
                step /= 2

    def run(self, seed: int) -> tuple[Run, Outcome, tuple[str, int]] | str:
        rng = np.random.default_rng(seed)
        n = len(self.dims)
        try:
            self.evaluate(self.nominal_u)
            if n == 0:
                return "exhausted"
            for u in self.corners(rng):
                self.evaluate(u)
            random_count = max(n + 1, self.budget // 4)
            for _ in range(random_count):
                self.evaluate(tuple(rng.random(n)))
            # local search from the best starts, best first; then from fresh random points
            starts = sorted(self.cache.items(), key=lambda item: (item[1], item[0]))[:3]
            for u, _value in starts:
                self.compass(u, rng)
            while True:
                self.compass(tuple(rng.random(n)), rng)
        except _Found as found:
            return found.run, found.outcome, found.policy
        except _Spent as spent:
            return spent.why


def falsify_search(
    model: Subject,
    prop: Property | str,
    *,
    budget_runs: int,
    seed: int,
    deadline_s: float,
    accept: Callable[[Counterexample, Run], Counterexample | str] | None = None,
) -> FalsifyResult:
    """Like ``falsify``, with the search's statistics.

    ``accept``: called with each run that breaks the property on the simulator (as a counterexample
    and as the run); it returns the
    counterexample to report (with its evidence), else why not (the search then goes on, up to
    MAX_CANDIDATES rejected runs; the reasons are in ``FalsifyResult.rejected``)."""
    prop = _property(model, prop)
    if budget_runs < 1:
        raise ValueError("budget_runs must be at least 1")
    search = _Search(model, prop, budget_runs, deadline_s, accept)
    found = search.run(seed)
    seconds = _time.monotonic() - search.start
    cex = None
    if isinstance(found, tuple):
        run, outcome, policy = found
        cex = search.accepted or _counterexample(prop, run, outcome, search.until, search.start_modes, policy)
        stopped_by = "found"
        best_rob = outcome.robustness
        best_u = next(u for u, v in search.cache.items() if v == float("inf"))
    else:
        stopped_by = found
        best_value, best_u = search.best if search.best else (float("nan"), ())
        best_rob = -best_value if prop.kind is PropertyKind.REACHABLE else best_value
    initial, params = search.point(best_u)
    best_point = {d.name: (initial if d.kind is ValueKind.VAR else params)[d.name] for d in search.dims}
    return FalsifyResult(cex, search.runs, seconds, best_rob, best_point, stopped_by, tuple(search.rejected))


def falsify(model: Subject, prop: Property | str, *, budget_runs: int, seed: int, deadline_s: float) -> Counterexample | None:
    """A confirmed counterexample (for ``reachable``: a witness) of ``prop``, or None.

    At most ``budget_runs`` simulations, stopping after ``deadline_s`` seconds; the same seed
    and budget give the same answer (when the deadline does not cut the search short).
    """
    return falsify_search(model, prop, budget_runs=budget_runs, seed=seed, deadline_s=deadline_s).counterexample


def _property(model: Subject, prop: Property | str) -> Property:
    if isinstance(prop, Property):
        return prop
    for p in model.system.properties:
        if p.name == prop:
            return p
    known = ", ".join(p.name for p in model.system.properties) or "none"
    raise KeyError(f"no property {prop!r} (properties: {known})")


def _within(conditions, initial: dict[str, float], params: dict[str, float], consts, modes: dict[str, str]) -> bool:
    try:
        return all(evaluate(c, variables=initial, params=params, consts=consts, modes=modes) for c in conditions)
    except EvaluationError:
        return False


def _cut(dims, box: dict[str, tuple[float, float]] | None) -> dict[str, tuple[float, float]] | None:
    """The search box's ranges of ``dims`` cut by ``box`` (None: empty, or ``box`` is)."""
    if box is None:
        return None
    out = {}
    for d in dims:
        if d.name in box:
            low, high = max(d.low, box[d.name][0]), min(d.high, box[d.name][1])
            if low > high:
                return None
            out[d.name] = (low, high)
    return out


def _counterexample(
    prop: Property,
    run: Run,
    outcome: Outcome,
    until: float,
    start_modes: tuple[str, ...] = (),
    policy: tuple[str, int] = ("earliest", 0),
) -> Counterexample:
    return Counterexample(
        start_modes=start_modes,
        property=prop.name,
        kind=prop.kind,
        initial={k: float(v) for k, v in run.initial.items()},
        params={k: float(v) for k, v in run.params.items()},
        until=float(until),
        time=float(outcome.instant),
        events=tuple((float(e.time), e.automaton, e.source, e.target) for e in run.events),
        robustness=float(outcome.robustness),
        explanation=outcome.explanation,
        may=policy[0],
        seed=policy[1],
    )
