"""The zero-time chain: what happens at an instant where a run stands (a located crossing or
touch, time 0, or the end of a segment), until time may advance again.

1. **The guards at the instant.** On the chain's first step they are evaluated with the
   instant's flags: the atoms that cross there at their boundary value and just after it
   (``instants.first_enabled``: a guard is taken at the first instant it holds, or at the
   infimum of the times it holds). After a jump the flow has changed, but the quantities that
   met there still stand on their boundary: every atom comparing them is evaluated with
   lhs - rhs = 0 (``instants.boundary_truths``) until a reset changes a variable they read.
2. **The jump.** The first enabled jump in declaration order is taken; its reset reads the
   pre-jump state. A value that is not finite ends the run (NON_FINITE).
3. **Zeno at one instant.** More than ``max_jumps_per_instant`` jumps in one chain end the run
   (``zeno.too_many_at_one_instant``).
4. **The end of the chain.** When no jump is enabled any more, a chain that jumped is one jump
   instant more (``zeno.JumpTimes``: chattering, accumulation); then the invariants are checked
   with the flags the guards saw last (INVARIANT).
5. **The loop head.** A run whose flow is at rest (no flow mentions time and every derivative is
   0) ends AT_REST, one at the end time is COMPLETED, any other starts a new integration segment;
   a chain that jumped leaves the quantities that met on their boundary, and the segment starts
   with their atoms as the chain saw them (a guard that holds just after the instant is due at it).

Written once, over a batch of runs (``Batch``): the single run is a batch of one (``single``:
its generated scalar code, on floats) and the ensemble a batch of arrays (``ensemble.batch``:
the vectorized code, one column per run). A backend evaluates (guards, invariants, resets,
flows) and keeps its runs' records; what is evaluated with which flags, in which order, and what
ends a run, is decided here, so the two cannot disagree.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol, TypeVar

from . import messages, zeno
from .options import SimOptions
from .run_state import RunState

Part = TypeVar("Part")


class Batch(Protocol[Part]):
    """What the zero-time chain needs of a batch of runs. A ``Part`` is some of its runs, each
    standing at an instant (its own), all in one mode vector and at the same step of their
    chains. Per-run values (choices, masks, states) are the backend's: a number, a boolean, a
    state for the single run; arrays with one entry (column) per run for the ensemble."""

    options: SimOptions
    until: float

    def by_modes(self, parts: list[Part]) -> list[Part]:
        """The runs of ``parts`` regrouped by mode vector (the parts of one step of the chain)."""

    def first_enabled(self, part: Part, first: bool):
        """Per run, the first enabled jump in declaration order, or -1: with the instant's flags
        (``first``: the chain has not jumped yet), else with the boundary truths."""

    def first_violated(self, part: Part, first: bool):
        """Per run, the first invariant that fails, or -1, with the flags ``first_enabled`` used."""

    def by_choice(self, part: Part, choice) -> Iterable[tuple[int, Part]]:
        """The runs of ``part`` by their choice: (jump index or -1, the part that chose it)."""

    def reset(self, part: Part, j: int):
        """Per run, the state after jump j's reset (of the pre-jump state)."""

    def not_finite(self, values):
        """Per run, whether a state has a value that is not finite."""

    def take_jump(self, part: Part, j: int, new) -> Part:
        """Jump j for every run of ``part``, to the states ``new``: the event, the target modes,
        and the boundary without the quantities the reset changes. Returns the part after it."""

    def note_jump_instants(self, part: Part) -> Part | None:
        """Each run's chain that jumped is one jump instant more (``RunState.note_jump_instant``);
        a Zeno run ends. Returns the part without those, or None."""

    def invariant_text(self, part: Part, k: int) -> str: ...

    def at_rest(self, part: Part):
        """Per run, whether its flow is at rest: no flow mentions time, every derivative is 0."""

    def times(self, part: Part):
        """Per run, its instant."""

    def each(self, part: Part, where=None) -> Iterable[tuple[RunState, int]]:
        """The runs of ``part`` (where ``where`` holds), each with its modes, time and state set
        (``RunState.t``, ``y``), and its position in the part (for ``pick``)."""

    def pick(self, values, c: int):
        """The value of the run at position ``c`` of a part."""

    def without(self, part: Part, where, *values):
        """The part (and per-run ``values``) without the runs where ``where`` holds: a tuple
        whose first item is None when no run is left."""

    def end(self, run: RunState, stop: messages.Stop) -> None:
        """The run ends (the single run raises ``stop``)."""

    def start_segments(self, part: Part, jumped: bool) -> None:
        """A new integration segment for each run; ``jumped``: whether its chain jumped (its
        boundary then decides the atoms it starts with)."""


def settle(batch: Batch, standing) -> None:
    """The zero-time chain of the runs ``standing`` at their instants (a part with the
    instant's flags), then the loop head for the runs it leaves."""
    chain, jumps = [standing], 0
    settled: dict[bool, list] = {False: [], True: []}  # by whether their chain jumped
    while chain:
        moved = []
        for part in batch.by_modes(chain):
            choice = batch.first_enabled(part, jumps == 0)
            for j, runs in batch.by_choice(part, choice):
                if j < 0:
                    runs = _chain_end(batch, runs, jumps)
                    if runs is not None:
                        settled[jumps > 0].append(runs)
                else:
                    runs = _jump(batch, runs, j, jumps + 1)
                    if runs is not None:
                        moved.append(runs)
        chain, jumps = moved, jumps + 1
    for jumped, parts in settled.items():
        for part in batch.by_modes(parts):
            loop_head(batch, part, jumped)


def _jump(batch: Batch, part, j: int, jumps: int):
    """Jump j for the runs of ``part``, the ``jumps``-th of their chain (rules 2 and 3)."""
    new = batch.reset(part, j)
    bad = batch.not_finite(new)
    for run, c in batch.each(part, bad):
        batch.end(run, messages.jump_not_finite(run.code().jumps[j], run.t, run.state_text(batch.pick(new, c))))
    part, new = batch.without(part, bad, new)
    if part is None:
        return None
    part = batch.take_jump(part, j, new)
    limit = batch.options.max_jumps_per_instant
    if jumps > limit:
        for run, _ in batch.each(part):
            batch.end(run, zeno.too_many_at_one_instant(run.t, limit, run.mode_text(), run.events))
        return None
    return part


def _chain_end(batch: Batch, part, jumps: int):
    """No jump is enabled any more (rule 4): the jump instant, then the invariants."""
    if jumps:
        part = batch.note_jump_instants(part)
        if part is None:
            return None
    bad = batch.first_violated(part, jumps == 0)
    failed = bad >= 0
    for run, c in batch.each(part, failed):
        text = batch.invariant_text(part, batch.pick(bad, c))
        batch.end(run, messages.invariant_violated(text, run.t, run.mode_text(), run.state_text(run.y)))
    return batch.without(part, failed)[0]


def loop_head(batch: Batch, part, jumped: bool) -> None:
    """Runs standing at an instant with no jump enabled (rule 5): at rest, at the end time, or a
    new integration segment."""
    rest = batch.at_rest(part)
    for run, _ in batch.each(part, rest):
        batch.end(run, messages.at_rest(run.t))
    part = batch.without(part, rest)[0]
    if part is None:
        return
    done = batch.times(part) >= batch.until
    for run, _ in batch.each(part, done):
        batch.end(run, messages.completed())
    part = batch.without(part, done)[0]
    if part is not None:
        batch.start_segments(part, jumped)
