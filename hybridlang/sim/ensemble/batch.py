"""The ensemble as a batch of arrays, for the rules written over batches (``chain``): a part is
some of its runs as columns (their rows, times, states), all in one mode vector; per-run values
are arrays with one entry (or column) per run; evaluation is the vectorized code (``vcode``),
one call per part. Only what must be said run by run (events, Zeno, messages) loops over runs.

The quantities standing on their boundary after an instant are kept as a boolean matrix over
the atoms of the instant's mode vector (``Part.zeros``); which atoms of the current modes compare
the same quantities, and which a reset changes, are tables built from ``instants``'s predicates
(``same_quantities``, ``reads_of_sides``), so they mean what the single run's sets of sides mean.
"""

from __future__ import annotations

import numpy as np

from ...ir.modes import successor
from .. import instants, zeno
from ..instants import AT_ZERO
from ..result import Event


def either(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per run the first index of two (-1: none): instants.first_enabled over arrays."""
    return np.where(a < 0, b, np.where(b < 0, a, np.minimum(a, b)))


class Part:
    """Runs of the ensemble standing at their instants, all in mode vector ``mode``: their rows,
    times and states (columns); ``origin``: the mode vector of the instant, whose atoms
    ``zeros`` (atoms, runs) says stand on their boundary; ``after``, ``at``: the instant's flags
    (HF, FV) over those atoms just after it and at it (None: the same as after), for the first
    step of the chain; ``seen``: the flags the guards saw last (for the invariants)."""

    __slots__ = ("rows", "t", "Y", "mode", "origin", "zeros", "after", "at", "seen")

    def __init__(self, rows, t, Y, mode: int, origin: int, zeros, after=None, at=None, seen=None):
        self.rows, self.t, self.Y = rows, t, Y
        self.mode, self.origin, self.zeros = mode, origin, zeros
        self.after, self.at, self.seen = after, at, seen

    def take(self, sel) -> Part:
        """The runs ``sel`` (a boolean mask or positions) of this part."""

        def flags(pair):
            return None if pair is None else tuple(None if f is None else f[:, sel] for f in pair)

        return Part(
            self.rows[sel],
            self.t[sel],
            self.Y[:, sel],
            self.mode,
            self.origin,
            self.zeros[:, sel],
            flags(self.after),
            flags(self.at),
            flags(self.seen),
        )


def _joined(parts: list[Part]) -> Part:
    """One part of several in the same mode vector (after the first step: no instant's flags)."""
    first = parts[0]
    return Part(
        np.concatenate([p.rows for p in parts]),
        np.concatenate([p.t for p in parts]),
        np.concatenate([p.Y for p in parts], axis=1),
        first.mode,
        first.origin,
        np.concatenate([p.zeros for p in parts], axis=1),
    )


class Chain:
    """``chain.Batch`` over the arrays of a lockstep ensemble (``lockstep._Lockstep``)."""

    def __init__(self, lock):
        self.lock = lock
        self.options = lock.options
        self.until = lock.until
        self._boundary: dict = {}
        self._resets: dict = {}
        self._targets: dict = {}

    def standing(self, rows, t, Y, origin: int, after, at=None, zeros=None) -> Part:
        """Runs ``rows`` at times ``t`` in states ``Y``, all in mode vector ``origin``, with the
        instant's flags ``after`` = (HF, FV) and ``at`` (None: the same); ``zeros``: the atoms
        standing on their boundary (default: those forced just after the instant)."""
        zeros = after[0].copy() if zeros is None else zeros.copy()
        return Part(rows, np.asarray(t, dtype=float), np.array(Y, dtype=float), origin, origin, zeros, after, at)

    def code(self, mode: int):
        return self.lock.vcg.code(self.lock.mode_list[mode])

    # ------------------------------------------------------------ tables

    def boundary_table(self, origin: int, current: int) -> tuple[np.ndarray, np.ndarray]:
        """For runs whose instant was in mode vector ``origin`` and now are in ``current``: S[i, k]
        says atom i of ``current`` compares the same two quantities as atom k of ``origin``
        (either way round); and the value atom i takes at that boundary."""
        key = (origin, current)
        table = self._boundary.get(key)
        if table is None:
            a, b = self.code(origin), self.code(current)
            S = np.zeros((len(b.atom_sides), len(a.atom_sides)), dtype=np.int64)
            for i, sb in enumerate(b.atom_sides):
                for k, sa in enumerate(a.atom_sides):
                    if instants.same_quantities(sb, sa):
                        S[i, k] = 1
            at_zero = np.array([AT_ZERO[op] for op in b.atom_ops], dtype=bool)[:, None]
            table = self._boundary[key] = (S, at_zero)
        return table

    def reset_table(self, origin: int, current: int, jump: int) -> np.ndarray:
        """Which atoms of ``origin`` read a variable that jump ``jump`` of ``current`` resets."""
        key = (origin, current, jump)
        table = self._resets.get(key)
        if table is None:
            a, b = self.code(origin), self.code(current)
            changed = {self.lock.var_names[i] for i in b.reset_vars[jump]}
            table = np.array([bool(instants.reads_of_sides(pair) & changed) for pair in a.atom_sides], dtype=bool)
            self._resets[key] = table
        return table

    def target_mode(self, current: int, jump: int) -> int:
        key = (current, jump)
        target = self._targets.get(key)
        if target is None:
            ref = self.code(current).jumps[jump]
            modes = successor(self.lock.mode_list[current], ref)
            target = self._targets[key] = self.lock.mode_id(modes)
        return target

    def boundary_flags(self, part: Part) -> tuple[np.ndarray, np.ndarray]:
        """(HF, FV) over the atoms of the part's modes: those comparing quantities that stand on
        their boundary, at it (instants.boundary_truths over arrays)."""
        S, at_zero = self.boundary_table(part.origin, part.mode)
        if S.size:
            hf = (S @ part.zeros.astype(np.int64)) > 0
        else:
            hf = np.zeros((S.shape[0], part.zeros.shape[1]), dtype=bool)
        return hf, np.broadcast_to(at_zero, hf.shape)

    # ------------------------------------------------------------ evaluation

    def first_enabled(self, part: Part, first: bool) -> np.ndarray:
        code = self.code(part.mode)
        hf, fv = part.after if first else self.boundary_flags(part)
        at = part.at if first else None
        p = self.lock.P[:, part.rows]
        k = code.guards(part.t, part.Y, p, hf, fv)
        if at is not None:
            k = either(k, code.guards(part.t, part.Y, p, *at))
        part.seen = (hf, fv, *(at or (None, None)))
        return k

    def first_violated(self, part: Part, first: bool) -> np.ndarray:
        code = self.code(part.mode)
        hf, fv, hfa, fva = part.seen
        p = self.lock.P[:, part.rows]
        bad = code.violated(part.t, part.Y, p, hf, fv)
        if hfa is not None:
            bad = either(bad, code.violated(part.t, part.Y, p, hfa, fva))
        return bad

    def reset(self, part: Part, j: int) -> np.ndarray:
        return self.code(part.mode).resets[j](part.t, part.Y, self.lock.P[:, part.rows])

    def not_finite(self, values: np.ndarray) -> np.ndarray:
        return ~np.isfinite(values).all(axis=0)

    def at_rest(self, part: Part) -> np.ndarray:
        code = self.code(part.mode)
        if code.time_dependent:
            return np.zeros(len(part.rows), dtype=bool)
        return (code.rhs(part.t, part.Y, self.lock.P[:, part.rows]) == 0.0).all(axis=0)

    def invariant_text(self, part: Part, k: int) -> str:
        return self.code(part.mode).invariant_texts[k]

    def times(self, part: Part) -> np.ndarray:
        return part.t

    # ------------------------------------------------------------ the runs' records

    def take_jump(self, part: Part, j: int, new: np.ndarray) -> Part:
        """The events of jump j (one per run), and the part in the target modes."""
        ref = self.code(part.mode).jumps[j]
        label = ref.label if ref.joint else None
        runs = self.lock.runs
        moves = [(p.jump.automaton, p.jump.source, p.jump.target) for p in ref.parts]
        for i, t in zip(part.rows.tolist(), part.t.tolist()):
            events = runs[i].events
            for automaton, source, target in moves:
                events.append(Event(t, automaton, source, target, label))
        zeros = part.zeros & ~self.reset_table(part.origin, part.mode, j)[:, None]
        return Part(part.rows, part.t, new, self.target_mode(part.mode, j), part.origin, zeros)

    def note_jump_instants(self, part: Part) -> Part | None:
        ended = []
        runs, modes = self.lock.runs, self.lock.mode_list[part.mode]
        for c, (i, t) in enumerate(zip(part.rows.tolist(), part.t.tolist())):
            run = runs[i]
            run.modes, run.t = modes, t  # (as ``each``; the state only for a run that ends here)
            try:
                run.note_jump_instant()
            except zeno.Stop as stop:
                run.y = part.Y[:, c]
                self.end(run, stop)
                ended.append(c)
        if not ended:
            return part
        gone = np.zeros(len(part.rows), dtype=bool)
        gone[ended] = True
        return self.without(part, gone)[0]

    def start_segments(self, part: Part, jumped: bool) -> None:
        """New integration segments; a chain that jumped leaves the atoms comparing quantities on
        their boundary with the tracked sign of 0 (as engine._Run.start_mask)."""
        lock = self.lock
        lock.start_segments(part.rows, part.t, part.Y, np.full(len(part.rows), part.mode))
        if jumped and part.zeros.any():
            hf, _ = self.boundary_flags(part)
            code = self.code(part.mode)
            for a, op in enumerate(code.atom_ops):
                lock.mask[a, part.rows[hf[a]]] = instants.track(op)(0.0)

    def end(self, run, stop) -> None:
        self.lock.finish(run.index, stop.status, stop.message, run.t, run.y, self.lock.mode_id(run.modes))

    # ------------------------------------------------------------ parts

    def by_modes(self, parts: list[Part]) -> list[Part]:
        if len(parts) <= 1:
            return parts
        groups: dict[int, list[Part]] = {}
        for p in parts:
            groups.setdefault(p.mode, []).append(p)
        return [ps[0] if len(ps) == 1 else _joined(ps) for ps in groups.values()]

    def by_choice(self, part: Part, choice: np.ndarray):
        values = np.unique(choice).tolist()
        if len(values) == 1:
            return ((values[0], part),)
        return tuple((j, part.take(choice == j)) for j in values)

    def each(self, part: Part, where=None):
        """The runs (where ``where`` holds) with their modes, time and state set."""
        positions = range(len(part.rows)) if where is None else np.flatnonzero(where).tolist()
        if not len(positions):
            return
        runs, modes = self.lock.runs, self.lock.mode_list[part.mode]
        rows, t = part.rows.tolist(), part.t.tolist()
        for c in positions:
            run = runs[rows[c]]
            run.modes, run.t, run.y = modes, t[c], part.Y[:, c]
            yield run, c

    def pick(self, values: np.ndarray, c: int):
        return values[:, c] if values.ndim == 2 else values[c]

    def without(self, part: Part, where: np.ndarray, *values):
        if not where.any():
            return (part, *values)
        keep = ~where
        if not keep.any():
            return (None, *values)
        return (part.take(keep), *(v[:, keep] if v.ndim == 2 else v[keep] for v in values))
