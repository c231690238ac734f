"""bmc's counterexamples: z3's model as a candidate run, and its replay in the simulator."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import z3

from ...ir.nodes import Op, Property, PropertyKind, walk
from ...sim.result import Status
from ..falsify.monitor import Outcome, Trace, monitor, monitor_trace
from ..falsify.search import may_policies
from ..subject import Subject, WithInputs
from ..verdict import Counterexample
from .unrolling import Unrolling

CONFIRM_MARGIN = 1e-6  # a replayed violation or hit must clear CONFIRM_MARGIN * scale (see confirm)


class Event(NamedTuple):
    """A jump of a candidate run."""

    time: float
    automaton: str
    source: str
    target: str


@dataclass(frozen=True)
class Candidate:
    """A run z3 found: its start, parameters, jumps and the time of interest."""

    initial: dict[str, float]
    params: dict[str, float]
    events: tuple[Event, ...]
    time: float  # where the property fails (always), is hit (reachable); the run's end (eventually)
    jumps: tuple[int, ...]
    inputs: dict[str, float] | None = None  # the inputs the jumps' resets read, one value each (None: they differ between jumps)
    start_modes: tuple[str, ...] = ()  # the initial mode of each automaton (several initial vectors; else empty)


def _float(model: z3.ModelRef, term) -> float:
    value = model.eval(term, model_completion=True)
    if z3.is_rational_value(value):
        return float(value.as_fraction())
    if z3.is_algebraic_value(value):
        return float(value.approx(20).as_fraction())
    raise ValueError(f"no numeric value for {term}: {value}")


def candidate(model: z3.ModelRef, unroll: Unrolling, n: int) -> Candidate:
    system, space = unroll.system, unroll.space
    seg0 = unroll.segment(0)
    initial = {v: _float(model, seg0.state[v]) for v in system.variable_names}
    params = {p: _float(model, t) for p, t in unroll.symbols.params.items()}
    events: list[Event] = []
    jumps: list[int] = []
    inputs: dict[str, float] | None = {}
    for i in range(n):
        seg = unroll.segment(i)
        jid = model.eval(seg.jump, model_completion=True).as_long()
        move = space.jumps[jid]
        at = _float(model, seg.start + seg.dwell)
        events.extend(Event(at, p.jump.automaton, p.jump.source, p.jump.target) for p in move.parts)  # a joint move: each part
        jumps.append(jid)
        read = {str(e.payload) for _, r in move.jump.resets for e in walk(system.inline(r)) if e.op is Op.INPUT}
        for name in sorted(read):
            value = _float(model, unroll.inputs_at(i)[name])
            if inputs is not None and inputs.setdefault(name, value) != value:
                inputs = None  # a different value at another jump: no constant signal replays it
    last = unroll.segment(n)
    start = tuple(space.modes(model.eval(seg0.mode, model_completion=True).as_long()).values()) if space.initial_count > 1 else ()
    return Candidate(initial, params, tuple(events), _float(model, last.start + last.dwell), tuple(jumps), inputs, start)


def confirm(subject: Subject, prop: Property, found: Candidate, horizon: float | None) -> Counterexample | None:
    """Replay ``found`` in the simulator; the counterexample if the property fails there too.

    The simulator must see the failure (the hit, for reachable) in floats, and either take z3's
    jumps at z3's times -- then the replay is z3's run, on which the failure is exact -- or show
    it by a margin that rounding and the integration tolerance cannot explain (as the falsifier:
    ``CONFIRM_MARGIN`` times the largest comparison operand). For eventually, where the replay is
    only sampled, the jumps must always match.
    """
    if found.inputs is None:
        return None  # the inputs take different values at different jumps: not a run of constant signals
    model: Subject = WithInputs(subject, found.inputs) if found.inputs else subject
    for policy in may_policies(subject):  # z3 may take a may-jump anywhere in its window
        confirmed = _confirm_with(model, prop, found, horizon, policy)
        if confirmed is not None:
            return confirmed
    return None


def _confirm_with(
    model: Subject, prop: Property, found: Candidate, horizon: float | None, policy: tuple[str, int]
) -> Counterexample | None:
    """``confirm`` with the runs of one may policy (``policy``: SimOptions.may and .seed)."""
    system = model.system
    may, seed = policy
    if prop.kind is PropertyKind.EVENTUALLY:
        assert horizon is not None  # eventually has a time bound (check_bmc)
        until = float(horizon)
        run = model.simulate(
            set=found.initial,
            params=found.params,
            start_modes=found.start_modes,
            until=until,
            dt=until / 4000,
            may=may,
            seed=seed,
        )
        if run.status not in (Status.COMPLETED, Status.AT_REST, Status.INVARIANT):
            return None  # Zeno, blow-up: not the run z3 found
        outcome = monitor(run, prop, system, until)
        if outcome.holds or not _same_jumps(found, run, prefix=False):
            return None
        return _record(prop, found, run, until, _time(outcome), outcome.robustness, policy)
    t = found.time
    delta = 1e-6 * max(1.0, abs(t))
    for until in (t, t + delta):
        run = model.simulate(
            set=found.initial, params=found.params, start_modes=found.start_modes, until=until, dt=0, may=may, seed=seed
        )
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
            return _record(prop, found, run, until, _time(outcome), outcome.robustness, policy)
    return None


def jumps_text(n: int) -> str:
    """ "1 jump", "2 jumps"."""
    return f"{n} jump" if n == 1 else f"{n} jumps"


def _time(outcome: Outcome) -> float:
    """Where a replay fails (or hits): set whenever it does."""
    assert outcome.time is not None
    return float(outcome.time)


def _same_jumps(found: Candidate, run, *, prefix: bool) -> bool:
    """The replay takes z3's jumps, in order, each within 1e-6 (relative) of z3's time."""
    replayed = [(e.time, e.automaton, e.source, e.target) for e in run.events]
    if prefix:
        replayed = replayed[: len(found.events)]
    if len(replayed) != len(found.events):
        return False
    return all(a[1:] == b[1:] and abs(a[0] - b[0]) <= 1e-6 * (1 + abs(a[0])) for a, b in zip(found.events, replayed, strict=True))


def _record(prop, found: Candidate, run, until: float, at: float, rob: float, policy: tuple[str, int]) -> Counterexample:
    events = tuple((e.time, e.automaton, e.source, e.target) for e in run.events if e.time <= at + 1e-9 * (1 + abs(at)))
    return Counterexample(
        property=prop.name,
        kind=prop.kind,
        initial=dict(found.initial),
        params=dict(found.params),
        until=until,
        time=at,
        events=events,
        robustness=rob,
        inputs=dict(found.inputs or {}),
        start_modes=found.start_modes,
        explanation=f"bmc: z3 found a run with {jumps_text(len(found.jumps))}; the simulator reproduces it ({run.status.value})",
        may=policy[0],
        seed=policy[1],
    )
