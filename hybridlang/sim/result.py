"""What a simulation returns: events, final state, samples, and how it ended."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np


class Status(enum.Enum):
    """How a run ended. Every status but ``COMPLETED`` and ``AT_REST`` is a run-time failure."""

    COMPLETED = "completed"  # reached the end time
    AT_REST = "at_rest"  # every derivative is exactly 0 and nothing can change any more
    ZENO = "zeno"  # too many jumps at one instant, or jump times accumulate
    INVARIANT = "invariant"  # an invariant was left with no jump enabled
    NON_FINITE = "non_finite"  # a value became infinite or NaN
    INTEGRATION = "integration"  # the integrator gave up (finite escape time, stiffness)

    @property
    def ok(self) -> bool:
        return self in (Status.COMPLETED, Status.AT_REST)


@dataclass(frozen=True)
class Event:
    """One jump: at ``time`` automaton ``automaton`` went from mode ``source`` to ``target``."""

    time: float
    automaton: str
    source: str
    target: str


@dataclass(frozen=True)
class Samples:
    """The trajectory at the sample instants (a grid plus each jump instant, before and after).

    ``values`` has one row per instant and one column per variable, in ``variables`` order;
    ``modes`` has one row per instant and one column per automaton (mode names).
    """

    time: np.ndarray
    variables: tuple[str, ...]
    values: np.ndarray
    automata: tuple[str, ...]
    modes: tuple[tuple[str, ...], ...]

    def __getitem__(self, name: str) -> np.ndarray:
        """The values of variable ``name`` at the sample instants; a KeyError lists the variables."""
        return self.values[:, name_position(name, self.variables, "variable")]

    def mode_of(self, automaton: str) -> list[str]:
        """The mode of ``automaton`` at the sample instants; a KeyError lists the automata."""
        i = name_position(automaton, self.automata, "automaton")
        return [row[i] for row in self.modes]


def name_position(name: str, names: tuple[str, ...], what: str) -> int:
    """Where ``name`` stands in ``names``; else a KeyError that names the valid ones (and the
    closest, for a typo)."""
    if name in names:
        return names.index(name)
    import difflib

    lowered = {n.lower(): n for n in names}
    close = difflib.get_close_matches(str(name).lower(), list(lowered), n=1)
    hint = f"; did you mean {lowered[close[0]]!r}?" if close else ""
    raise KeyError(f"no {what} {name!r}{hint} ({what} names: {', '.join(names) or 'none'})")


@dataclass(frozen=True)
class Run:
    """A finished simulation of one initial state (a scenario or the nominal values)."""

    scenario: str | None
    status: Status
    message: str  # one line: why the run ended (empty when completed)
    events: tuple[Event, ...]
    time: float  # final time
    modes: dict[str, str]  # final mode of each automaton
    values: dict[str, float]  # final value of each variable
    samples: Samples
    initial: dict[str, float] = field(default_factory=dict)  # initial values used
    params: dict[str, float] = field(default_factory=dict)  # parameter values used
    warnings: tuple[str, ...] = ()  # doubts about a run that still ended normally (e.g. a tangential touch)
    # instants floating point could not decide within the tolerances (a guard atom touching its
    # boundary): (time, description); the run took the boundary decision there (docs 7.7)
    uncertain: tuple[tuple[float, str], ...] = ()

    @property
    def ok(self) -> bool:
        return self.status.ok

    @property
    def is_uncertain(self) -> bool:
        """Whether some instant of the run could not be decided in floating point."""
        return bool(self.uncertain)

    def mode_sequence(self, automaton: str) -> list[str]:
        """The modes ``automaton`` visited, in order (starting with its initial mode); a
        KeyError lists the automata."""
        name_position(automaton, self.samples.automata, "automaton")
        seq = [self.samples.mode_of(automaton)[0]] if len(self.samples.time) else []
        for ev in self.events:
            if ev.automaton == automaton:
                seq.append(ev.target)
        return seq
