"""A branch of the analysis: the part of the box following one sequence of jumps.

Jumps enabled together fork a branch (each choice is followed); a split in the middle of the
analysis (split.py) forks it into halves of its part of the box. A branch is followed to the
horizon or to rest (analysis.py), from a stack of the branches still to follow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..numeric.lohner import Deviation
from ..numeric.remainders import Queued
from ..numeric.taylor import TM


@dataclass
class Branch:
    modes: tuple[int, ...]
    state: list[TM]
    time: TM
    jumps: int
    path: list[str]  # the modes entered, "automaton.mode" per jump
    # Lohner: ``state`` is ``core + deviation`` while ``carried is state`` (any other code that
    # replaces the state list, a jump or a crossing, thereby ends it)
    deviation: Deviation | Queued | None = None
    carried: list[TM] | None = None
    step_cap: float = math.inf
    params: dict[str, TM] | None = None  # the parameters' models on this branch's part of the box (see split.py)
    # per normalized variable, the part of [-1, 1] of the box this branch's d_k stands for (split.py)
    piece: tuple[tuple[float, float], ...] = ()
    # the eventually properties already shown for every run of the branch (a half of a split
    # branch keeps what was shown on the whole: split.py)
    satisfied: frozenset[str] = frozenset()
    # split back where precision was lost (split.py): the marks of the pieces it came from, and
    # the widest remainder it started with (None: it did not start at such a split)
    ancestry: tuple = ()
    start_worst: float | None = None
    lost_at: float | None = None  # ... and the time the piece it was split from lost its precision

    def fork(self) -> Branch:
        """A copy to follow another jump from here (no Lohner deviation carried over)."""
        return Branch(self.modes, list(self.state), self.time, self.jumps, list(self.path), params=self.params, piece=self.piece)

    def drop_deviation(self) -> None:
        """Back to plain steps: the state's remainders are its whole uncertainty."""
        self.deviation, self.carried, self.step_cap = None, None, math.inf
