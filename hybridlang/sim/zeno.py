"""Zeno runs and chattering: the rules that end a run whose jumps do not let time advance, and
their messages. The zero-time chain (``chain``), which the single run and the ensemble both run, decides
and words them here, from the same jump instants and events, so they cannot disagree.

- **At one instant**: more than ``max_jumps_per_instant`` jumps in one zero-time chain (a guard
  that stays true after its jump).
- **Chattering**: ``CHATTER_JUMPS`` jump instants within ``chatter_span(t)`` (1e-9 max(1, |t|)):
  the flows on both sides of a switching surface push the state into it (a sliding mode).
- **Accumulating**: ``zeno_window`` dwell times in a row, each shorter than the one before,
  whose geometric limit lies before the end time.
"""

from __future__ import annotations

import math

from .messages import Stop
from .result import Status

CHATTER_JUMPS = 100  # this many jump instants within chatter_span(t): chattering on a switching surface
_TOL = 8 * 2.0**-52  # jump instants closer than this (relative) are one instant


def chatter_span(t: float) -> float:
    return 1e-9 * max(1.0, abs(t))


def cycle_text(events) -> str:
    """The distinct jumps among the recent ``events`` (result.Event), for Zeno messages: which
    jumps keep firing."""
    recent = events[-2 * CHATTER_JUMPS :]
    jumps = list(dict.fromkeys(f"{e.automaton}.{e.source} -> {e.target}" for e in recent))
    if not jumps:
        return ""
    shown = ", ".join(jumps[:6]) + (", ..." if len(jumps) > 6 else "")
    return f" (the jumps {shown} keep enabling each other)" if len(jumps) > 1 else f" (the jump {shown} keeps firing)"


def too_many_at_one_instant(t: float, limit: int, modes: str, events) -> Stop:
    return Stop(
        Status.ZENO,
        f"Zeno behaviour at t = {t:.6g}: more than {limit} jumps at one instant (now in {modes}); a guard stays true "
        f"after its jump: strengthen the guard or change the reset{cycle_text(events)}",
    )


class JumpTimes:
    """The jump instants of one run, watched for chattering and accumulation."""

    __slots__ = ("instants", "shrinking", "burst_start", "burst_count")

    def __init__(self):
        self.instants: list[float] = []
        self.shrinking = 0  # consecutive jumps whose dwell time shrank
        self.burst_start = -math.inf  # chattering: the first of the recent jump instants that lie close together
        self.burst_count = 0

    def note(self, t: float, until: float, zeno_window: int, modes, events) -> None:
        """A zero-time chain with jumps ended at ``t``; raises Stop for a Zeno run. ``modes()``:
        the run's modes as text; ``events``: its events so far."""
        if t - self.burst_start > chatter_span(t):
            self.burst_start, self.burst_count = t, 0
        self.burst_count += 1
        if self.burst_count >= CHATTER_JUMPS:
            raise Stop(
                Status.ZENO,
                f"Zeno behaviour (chattering) at t = {t:.9g}: {self.burst_count} jump instants within "
                f"{t - self.burst_start:.2g} s in {modes()}{cycle_text(events)}; the flows on both sides of the switching "
                f"surface push the state into it (a sliding mode, which the simulator does not follow): add hysteresis "
                f"(switch at x <= -eps and x >= eps, not both at 0) or a minimum dwell time",
            )
        inst = self.instants
        if inst and t - inst[-1] <= _TOL * max(1.0, abs(t)):
            return
        inst.append(t)
        if len(inst) < 3:
            return
        d_prev, d_last = inst[-2] - inst[-3], inst[-1] - inst[-2]
        if 0 < d_last < d_prev:
            self.shrinking += 1
        else:
            self.shrinking = 0
        if self.shrinking >= zeno_window:
            ratio = d_last / d_prev
            if ratio < 0.999:
                limit = t + d_last * ratio / (1 - ratio)
                if limit < until:
                    raise Stop(
                        Status.ZENO,
                        f"Zeno behaviour: jump times accumulate near t = {limit:.6g} ({len(inst)} jump instants, the last "
                        f"{self.shrinking} each closer than the one before; last dwell {d_last:.3g} s) in {modes()}; "
                        f"add a minimum dwell time or a stop condition",
                    )
        if len(inst) > 64:
            del inst[:-8]
