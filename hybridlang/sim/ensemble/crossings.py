"""The ensemble's plain crossings as a batch of arrays, for the crossing rule (``crossing``): the
steps of many runs in one mode vector in which atoms only cross (no atom turns towards 0), each
decided on its DOP853 dense output with the rule's own regula falsi (``regula_falsi_many``), its
hits window, its flags (``instants.crossing_flags``, once per pattern of hits) and the
vectorized guards and invariants. Per-run values are arrays with one entry per run (positions
in the batch) or per (run, atom) pair.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ...ir.nodes import Op
from .. import instants
from ..crossing import guess_bracket, regula_falsi_many
from . import dop853
from .batch import either

OP_CODE = {Op.LT: 0, Op.LE: 1, Op.GE: 2}  # the tracked sign by operator (else g > 0)


def tracked(g: np.ndarray, codes: np.ndarray) -> np.ndarray:
    """The tracked boolean of atoms with values ``g`` and operator codes ``codes`` (broadcast;
    instants.track over arrays)."""
    return np.where(codes == 0, g < 0.0, np.where(codes == 1, g <= 0.0, np.where(codes == 2, g >= 0.0, g > 0.0)))


class At:
    """The pending runs (``positions`` in the batch) at their ``rank``-th located instant ``t``;
    the state there once evaluated (``y``)."""

    __slots__ = ("positions", "t", "y")
    y: np.ndarray | None

    def __init__(self, positions: np.ndarray, t: np.ndarray):
        self.positions, self.t, self.y = positions, t, None


class Decided:
    """The runs decided at one rank: their ``positions`` in the batch, instants ``t``, states
    ``y`` (columns), flags (HF, FV, HFa, FVa over the atoms; ``need``: where the instant adds to
    just after it) and the atoms crossing there (``hits``, atoms by runs)."""

    __slots__ = ("positions", "t", "y", "flags", "need", "hits")

    def __init__(self, positions, t, y, flags, need, hits):
        self.positions, self.t, self.y, self.flags, self.need, self.hits = positions, t, y, flags, need, hits


class Crossings:
    """``crossing.Batch`` for the steps (t_old, t_old + h] of runs ``rows`` (positions 0..m-1),
    all in the mode vector of ``code`` (vcode), with the dense output coefficients ``F`` and the
    atoms' tracked booleans ``old_mask`` at the steps' starts and ``new_mask`` at their ends.
    ``lock``: the ensemble (its dense output evaluation, its per-pattern flags)."""

    def __init__(self, lock, code, t_old, h, y_old, p, F, old_mask, new_mask):
        self.lock, self.code = lock, code
        self.t_old, self.h, self.y_old, self.p, self.F = t_old, h, y_old, p, F
        self.old_mask = old_mask
        self.changed = old_mask != new_mask
        self.codes = np.array([OP_CODE.get(op, 3) for op in code.atom_ops])
        k = len(code.atom_ops)
        self.weights = np.array([1 << a for a in range(k)], dtype=object if k > 62 else np.int64)

    def everyone(self) -> np.ndarray:
        return np.ones(self.changed.shape[1], dtype=bool)

    # ------------------------------------------------------------ rule 1

    def locate(self) -> tuple[np.ndarray, np.ndarray]:
        """(R, its columns sorted): R[a, c] the located crossing of atom a in run c (inf where
        it did not change). An atom with the same two sides as an earlier changed atom of its
        run (its group's first) is tried first at that one's instant."""
        k, m = self.changed.shape
        cols, atoms = np.nonzero(self.changed.T)  # by run, then by atom: the single run's order
        groups = np.array(self.lock.sim.side_groups(self.code.modes), dtype=np.int64)
        key = cols * k + groups[atoms]
        _, first = np.unique(key, return_index=True)
        leader = np.zeros(len(cols), dtype=bool)
        leader[first] = True
        roots = np.empty(len(cols))
        lead = np.flatnonzero(leader)
        roots[lead] = self._solve(cols[lead], atoms[lead])
        follow = np.flatnonzero(~leader)
        if len(follow):
            guess = roots[first[np.searchsorted(key[first], key[follow])]]
            roots[follow] = self._guessed(cols[follow], atoms[follow], guess)
        R = np.full((k, m), np.inf)
        R[atoms, cols] = roots
        return R, np.sort(R, axis=0)

    def _pairs(self, cols: np.ndarray, atoms: np.ndarray):
        """g(times, which) and unchanged(values, which) of the (run, atom) pairs (cols, atoms)."""
        F, t_old, h, y_old = self.F, self.t_old, self.h, self.y_old
        pcols = self.p[:, cols]
        before = self.old_mask[atoms, cols]
        codes = self.codes[atoms]

        def g(times: np.ndarray, which: np.ndarray) -> np.ndarray:
            ys = dop853.dense(F, t_old, h, y_old, cols[which], times)
            return self.code.atoms(times, ys, pcols[:, which])[atoms[which], np.arange(len(which))]

        def unchanged(values: np.ndarray, which: np.ndarray) -> np.ndarray:
            return tracked(values, codes[which]) == before[which]

        return g, unchanged

    def _solve(self, cols: np.ndarray, atoms: np.ndarray) -> np.ndarray:
        g, unchanged = self._pairs(cols, atoms)
        everyone = np.arange(len(cols))
        lo = self.t_old[cols].copy()
        hi = self.t_old[cols] + self.h[cols]
        with np.errstate(all="ignore"):
            return regula_falsi_many(g, unchanged, lo, hi, g(lo, everyone), g(hi, everyone))

    def _guessed(self, cols: np.ndarray, atoms: np.ndarray, guess: np.ndarray) -> np.ndarray:
        """The followers' crossings: at the guess where its bracket holds, else located."""
        g, unchanged = self._pairs(cols, atoms)
        everyone = np.arange(len(cols))
        lo = self.t_old[cols]
        a, b = guess_bracket(guess, lo, self.t_old[cols] + self.h[cols], np)
        with np.errstate(all="ignore"):
            ok = (a < b) & ((a == lo) | unchanged(g(a, everyone), everyone)) & ~unchanged(g(b, everyone), everyone)
        out = b.copy()
        rest = np.flatnonzero(~ok)
        if len(rest):
            out[rest] = self._solve(cols[rest], atoms[rest])
        return out

    # ------------------------------------------------------------ rules 2 and 3

    def ranks(self, located) -> int:
        return self.changed.shape[0]

    def at_rank(self, located, rank: int, pending: np.ndarray) -> At | None:
        t_hit = located[1][rank]
        positions = np.flatnonzero(pending & np.isfinite(t_hit))
        return At(positions, t_hit[positions]) if len(positions) else None

    def hits(self, located, at: At) -> np.ndarray:
        R = located[0]
        window = instants.hit_window(at.t, np)
        return self.changed[:, at.positions] & (np.abs(R[:, at.positions] - at.t) <= window)

    def crossing_flags(self, at: At, hits: np.ndarray):
        before = hits & self.old_mask[:, at.positions]
        return flags_by_pattern(self.lock.flag_patterns, self.code, self.weights @ hits, self.weights @ before)

    def enabled_or_violated(self, at: At, flags) -> np.ndarray:
        HF, FV, HFa, FVa, need = flags
        code = self.code
        with np.errstate(all="ignore"):
            y = at.y = dop853.dense(self.F, self.t_old, self.h, self.y_old, at.positions, at.t)
            p = self.p[:, at.positions]
            k, v = code.guards(at.t, y, p, HF, FV), code.violated(at.t, y, p, HF, FV)
            if need.any():
                k = either(k, code.guards(at.t, y, p, HFa, FVa))
                v = either(v, code.violated(at.t, y, p, HFa, FVa))
        return (k >= 0) | (v >= 0)

    def decide(self, at: At, found: np.ndarray, flags, hits: np.ndarray, pending: np.ndarray):
        if not found.any():
            return None, pending
        HF, FV, HFa, FVa, need = flags
        assert at.y is not None  # evaluated by enabled_or_violated
        decided = Decided(
            at.positions[found],
            at.t[found],
            at.y[:, found],
            (HF[:, found], FV[:, found], HFa[:, found], FVa[:, found]),
            need[found],
            hits[:, found],
        )
        pending = pending.copy()
        pending[decided.positions] = False
        return decided, (pending if pending.any() else None)


def _patterns(hits: np.ndarray, befores: np.ndarray) -> dict[tuple[int, int], np.ndarray]:
    """The columns of each distinct (hits, befores) pair, in ascending order, the pairs sorted
    (as np.unique(axis=1) would give them; a stable sort by both keys instead of its sort of
    structured rows, which costs more than the rest of the crossing's bookkeeping)."""
    if not len(hits):
        return {}
    order = np.lexsort((befores, hits))  # by hits, then befores; stable: columns ascending within a pair
    h, b = hits[order], befores[order]
    starts = np.flatnonzero(np.concatenate(([True], (h[1:] != h[:-1]) | (b[1:] != b[:-1]))))
    keys = zip(h[starts].tolist(), b[starts].tolist())
    return dict(zip(keys, np.split(order, starts[1:])))


def flags_by_pattern(memo: dict, code, hits: np.ndarray, befores: np.ndarray):
    """instants.crossing_flags for many runs: per run, the crossing atoms (bits of ``hits``)
    and their tracked booleans before the crossing (bits of ``befores``); each distinct
    pattern is asked of instants.crossing_flags once (memoized per mode vector in ``memo``). Returns
    HF, FV (just after the instant: whether an atom's truth is forced, and to what), HFa,
    FVa (at the instant; the same where it adds nothing) and ``need`` (where it adds)."""
    ops = code.atom_ops
    k, m = len(ops), len(hits)
    table = memo.setdefault(code.modes, {})
    HF, FV = np.zeros((k, m), dtype=bool), np.zeros((k, m), dtype=bool)
    HFa, FVa = np.zeros((k, m), dtype=bool), np.zeros((k, m), dtype=bool)
    need = np.zeros(m, dtype=bool)
    groups: Mapping[tuple[int, int], np.ndarray | list[int]]  # the runs (columns) of each pattern
    if k <= 62:
        groups = _patterns(np.asarray(hits, dtype=np.int64), np.asarray(befores, dtype=np.int64))
    else:  # more atoms than an int64 has bits: Python integers
        by_list: dict[tuple[int, int], list[int]] = {}
        for c, key in enumerate(zip(np.asarray(hits).tolist(), np.asarray(befores).tolist())):
            by_list.setdefault((int(key[0]), int(key[1])), []).append(c)
        groups = by_list
    for (hit_bits, before_bits), cols in groups.items():
        flags = table.get((hit_bits, before_bits))
        if flags is None:
            hit_atoms = tuple(a for a in range(k) if hit_bits >> a & 1)
            after, at = instants.crossing_flags(ops, before_bits, hit_atoms)
            flags = table[(hit_bits, before_bits)] = (
                np.array([x is not None for x in after]),
                np.array([bool(x) for x in after]),
                np.array([x is not None for x in at]),
                np.array([bool(x) for x in at]),
                at is not after,
            )
        hf, fv, hfa, fva, adds = flags
        HF[:, cols], FV[:, cols] = hf[:, None], fv[:, None]
        HFa[:, cols], FVa[:, cols] = hfa[:, None], fva[:, None]
        need[cols] = adds
    return HF, FV, HFa, FVa, need
