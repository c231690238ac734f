"""Frozen, self-validating options of a simulation."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..errors import OptionError

METHODS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")
# The explicit Runge-Kutta methods: a step gives its slope at the end for free (the first look
# at a step's interior uses it), and a crossing located less accurately than the rules want is
# simulated again at tighter tolerances (instants.refinement); implicit methods do neither.
EXPLICIT_METHODS = frozenset({"DOP853", "RK45", "RK23"})
# When a may-jump is taken in the window where its guard holds: at its first instant, its last,
# or one drawn uniformly (sim/may.py; docs/language.md 7.3)
MAY_POLICIES = ("earliest", "latest", "random")


@dataclass(frozen=True, kw_only=True)
class SimOptions:
    until: float | None = None  # end time; None: the spec's horizon, else 100
    rtol: float = 1e-9
    atol: float = 1e-12
    method: str = "DOP853"
    dt: float | None = None  # sample interval; None: end time / 1000; 0: only start, jumps and end
    max_jumps_per_instant: int = 1000
    zeno_window: int = 30  # this many shrinking dwell times in a row, accumulating before the end: Zeno
    max_steps: int = 5_000_000  # integrator steps per run: more is reported, never a hang
    may: str = "earliest"  # when a may-jump is taken in its window (MAY_POLICIES; sim/may.py)
    seed: int = 0  # the random may policy's seed
    # signals of inputs (ir/inputs.py), by name: an expression of time and constants; the others
    # keep their midpoints
    inputs: tuple[tuple[str, Any], ...] = ()
    # inputs given random piecewise-constant signals: (name, period), new values every period (sim/piecewise.py)
    random_inputs: tuple[tuple[str, float], ...] = ()
    # the initial mode of each automaton a run starts in, in declaration order (a combination
    # of initial modes); empty: the first combination whose initial conditions and invariants
    # hold at the start (Simulator.start_modes)
    start_modes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.until is not None and not (math.isfinite(self.until) and self.until >= 0):
            raise OptionError(f"the end time must be a finite number >= 0, not {self.until}")
        if not (self.rtol > 0 and math.isfinite(self.rtol)):
            raise OptionError(f"rtol must be positive, not {self.rtol}")
        if not (self.atol > 0 and math.isfinite(self.atol)):
            raise OptionError(f"atol must be positive, not {self.atol}")
        if self.method not in METHODS:
            raise OptionError(f"unknown integration method {self.method!r}; choose one of {', '.join(METHODS)}")
        if self.dt is not None and not (math.isfinite(self.dt) and self.dt >= 0):
            raise OptionError(f"the sample interval dt must be a number >= 0, not {self.dt}")
        if self.max_jumps_per_instant < 1:
            raise OptionError("max_jumps_per_instant must be at least 1")
        if self.max_steps < 1:
            raise OptionError("max_steps must be at least 1")
        for name, period in self.random_inputs:
            if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
                raise OptionError(f"the period of the random signal of {name!r} must be a positive number, not {period!r}")
        if self.may not in MAY_POLICIES:
            raise OptionError(f"unknown may-jump policy {self.may!r}; choose one of {', '.join(MAY_POLICIES)}")
        if self.zeno_window < 3:
            raise OptionError("zeno_window must be at least 3")
