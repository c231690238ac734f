"""What one run carries besides its numbers: its modes and their generated code, its events,
its jump instants (watched for Zeno behaviour), the instants floating point could not decide,
and how its modes and state read as text.

The single run (``engine``) is a ``RunState`` with its own time and state; the ensemble keeps
one per trajectory, whose time and state are columns of its arrays (it sets ``t`` and ``y``
where a rule needs them: ``chain.Batch.each``). The rules of an instant (``instants``) read a
run through this class (``instants.Context``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from . import zeno
from .instants import MAX_UNCERTAIN
from .options import SimOptions
from .pycode import ModeCode


class Conditions(NamedTuple):
    """The compiled conditions of a mode vector, as IR: its atoms (in the order of the generated
    code's atom functions), its guards (in priority order) and its invariants. The compiled
    conditions read their atoms as these very nodes."""

    atoms: tuple
    guards: tuple
    invariants: tuple


def compiled_conditions(codegen, modes: tuple[int, ...]) -> Conditions:
    """The one place that reads the code generator's description of a mode vector's code."""
    info = codegen.factory(modes)
    return Conditions(info.atom_exprs, info.guards, info.invariants)


class RunState:
    """One run's record (see the module docstring). ``sim``: the engine.Simulator it belongs to;
    ``index``: its row in an ensemble (0 for a single run)."""

    def __init__(
        self,
        sim,
        initial: Mapping[str, float],
        params: Mapping[str, float],
        options: SimOptions,
        until: float,
        scenario: str | None = None,
        index: int = 0,
    ):
        self.sim = sim
        self.options = options
        self.until = until
        self.scenario = scenario
        self.index = index
        self.initial = dict(initial)
        self.params = dict(params)
        self.param_values = tuple(float(params[p]) for p in sim.codegen.param_names)
        self.codes: dict[tuple[int, ...], ModeCode] = {}  # the generated code per visited mode vector
        self.modes: tuple[int, ...] = sim.start_modes(initial, params, options.start_modes)
        self.t = 0.0
        self.y: np.ndarray | None = None  # the state (an ensemble sets it where a rule reads it)
        self.events: list = []  # result.Event
        self.taken: list = []  # the IR jump of each event (the may-jump policies read it: sim/may.py)
        self.before_first = None  # result.Start: where the run stood just before its first jump
        self.jump_times = zeno.JumpTimes()  # chattering and accumulating jump times
        self.uncertain: list[tuple[float, str]] = []  # instants floating point could not decide

    def code(self) -> ModeCode:
        """The generated code of the current modes, with this run's parameter values."""
        code = self.codes.get(self.modes)
        if code is None:
            code = self.codes[self.modes] = self.sim.codegen.mode_code(self.modes, self.param_values)
        return code

    def mode_text(self, modes: tuple[int, ...] | None = None) -> str:
        modes = self.modes if modes is None else modes
        return ", ".join(f"{a}.{names[m]}" for a, names, m in zip(self.sim.automata, self.sim.mode_names, modes))

    def state_text(self, y) -> str:
        return ", ".join(f"{v.name} = {y[v.index]:.6g}" for v in self.sim.system.variables)

    # ------------------------------------------------------------ instants.Context

    def atom_exprs(self, code: ModeCode) -> tuple:
        return self.sim.conditions(code.modes).atoms

    def side_groups(self, code: ModeCode) -> tuple:
        return self.sim.side_groups(code.modes)

    def note_uncertain(self, t: float, text: str) -> None:
        """Floating point cannot decide what happens at instant t (instants.touch): the run
        goes on with the decision taken, and says so."""
        if len(self.uncertain) < MAX_UNCERTAIN:
            self.uncertain.append((float(t), f"{text} in {self.mode_text()}"))

    def note_jump_instant(self) -> None:
        """A zero-time chain with jumps ended at ``t``: chattering and accumulating jump times
        end the run (``zeno.JumpTimes`` raises zeno.Stop)."""
        self.jump_times.note(self.t, self.until, self.options.zeno_window, self.mode_text, self.events)
