"""What the checker returns: one frozen result per property, carrying its evidence.

``proved`` / ``unreachable`` hold for every initial state and parameter value in the declared
sets, within the stated bound. ``violated`` / ``witnessed`` carry a concrete run and the
evidence that it is real: an exact z3 model of that run (exactrun.py) or an enclosure of it
(validate.py), computed independently of the simulator that found it. Anything else is ``unknown``, with the reason.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

from ..ir.inputs import Pieces
from ..ir.nodes import PropertyKind
from ..sim.result import html_table


class Verdict(enum.Enum):
    PROVED = "proved"  # always / eventually: holds on every run
    VIOLATED = "violated"  # always / eventually: a confirmed run breaks it
    WITNESSED = "witnessed"  # reachable: a confirmed run reaches it
    UNREACHABLE = "unreachable"  # reachable: no run reaches it
    UNKNOWN = "unknown"  # not decided; see the reason

    @property
    def decided(self) -> bool:
        return self is not Verdict.UNKNOWN


class Method(enum.Enum):
    """A checking method (``auto``: the orchestration's plan of the others, orchestrate.py)."""

    AUTO = "auto"
    FALSIFY = "falsify"
    INDUCTION = "induction"
    BMC = "bmc"
    REACH = "reach"


class EvidenceMethod(enum.Enum):
    """How a counterexample was shown to be a real run."""

    EXACT = "exact"  # a z3 model of the run over the rationals (evidence/exactrun.py)
    ENCLOSURE = "enclosure"  # validated Taylor-model enclosures from its start (evidence/validate.py)


@dataclass(frozen=True)
class Bound:
    """What a verdict covers: runs up to ``time`` and ``jumps`` jumps, or all time."""

    time: float | None  # None: all time
    jumps: int | None = None  # None: any number of jumps

    def __str__(self) -> str:
        if self.time is None and self.jumps is None:
            return "all time"
        parts = []
        if self.time is not None:
            parts.append(f"t <= {self.time:g}")
        if self.jumps is not None:
            parts.append(f"<= {self.jumps} jumps")
        return ", ".join(parts)


@dataclass(frozen=True)
class Evidence:
    """Why a counterexample is a real run, from a computation independent of the one that found
    it (validate.py): the time interval on which the failure (or hit) was shown, and the state's
    enclosure and the modes there."""

    method: EvidenceMethod
    time: tuple[float, float]
    state: dict[str, tuple[float, float]]  # per variable (empty when the evidence covers [0, T] as a whole)
    modes: str
    summary: str


@dataclass(frozen=True)
class Counterexample:
    """A concrete run: initial values, parameter values, its jumps, and where the property fails.

    Written as JSON that ``hybridlang simulate FILE --replay F.json`` reproduces.
    """

    property: str
    kind: PropertyKind
    initial: dict[str, float]
    params: dict[str, float]
    until: float  # simulate this long to reproduce
    time: float  # where the property fails (always), is hit (reachable), or the bound (eventually)
    events: tuple[tuple[float, str, str, str], ...]  # (time, automaton, from, to)
    robustness: float  # how clearly: < 0 breaks an always/eventually property, >= 0 hits a reachable one
    explanation: str = ""
    evidence: Evidence | None = None  # set once validated; a verdict is reported only with it
    # the constant signal of each input the run was simulated with (empty: the midpoints)
    # the signal of each input the run had where not its midpoint: a constant, or pieces ((from, value), ...)
    inputs: dict[str, float | Pieces] = field(default_factory=dict)
    # the may-jump policy the run was simulated with (SimOptions.may, .seed; sim/may.py)
    may: str = "earliest"
    seed: int = 0
    # the initial mode of each automaton the run starts in (empty: the simulator's own start,
    # the first combination whose initial conditions and invariants hold there)
    start_modes: tuple[str, ...] = ()


@dataclass(frozen=True)
class PropertyResult:
    name: str
    kind: PropertyKind
    verdict: Verdict
    bound: Bound
    method: Method  # the method that decided (for unknown: the one asked for)
    seconds: float
    reason: str = ""  # for unknown: why; for decided verdicts: a one-line summary
    counterexample: Counterexample | None = None
    details: dict = field(default_factory=dict)

    def row(self) -> tuple[str, ...]:
        return (
            self.name,
            self.kind.value,
            self.verdict.value,
            str(self.bound),
            self.method.value,
            f"{self.seconds:.2f}",
            self.reason,
        )

    def _repr_html_(self) -> str:
        return html_table(_COLUMNS, [self.row()])


_COLUMNS = ("property", "kind", "verdict", "bound", "method", "seconds", "reason")


class Verdicts(list):
    """The results of one check (``PropertyResult``, in the order of the spec): a list, shown
    as the table of verdicts in Jupyter; ``flowpipe``: the enclosures, when asked for
    (``CheckOptions.flowpipe``: a check.flowpipe.Flowpipe)."""

    flowpipe: Any = None

    def _repr_html_(self) -> str:
        return html_table(_COLUMNS, [r.row() for r in self], caption="verdicts")


@dataclass(frozen=True)
class Validation:
    """The outcome of validating one counterexample (validate.py, exactrun.py)."""

    evidence: Evidence | None  # None: not validated
    reason: str  # why not (empty when validated)
    seconds: float
    timed_out: bool = False  # the reason is the time limit
