"""The ensemble's first look at its steps, over arrays: the single run's first look
(``firstlook``: the cubic Hermite interpolant of a step's ends at the inner instants
``instants.INTERIOR``) and its test for an atom turning towards 0 (``instants.turns``), for
many runs at once, on the same values (the same element-wise operations). A run whose step they
cannot clear is handed to the one-run rules (``scan.first_instant``).

These screens are kept vectorized: they run after every step of every run, where a call per run
would cost what the ensemble exists to save; ``tests/sim/test_ensemble.py`` and the soundness
fuzzer (``tests/check/test_soundness.py``) check the ensemble's runs, jump for jump, against
single runs of the same starts.
"""

from __future__ import annotations

import numpy as np

from ..instants import INNER_WEIGHTS, INTERIOR
from .crossings import OP_CODE

NS = 12  # DOP853's stages: K[0] is the slope at a step's start, K[NS] at its end
# the inner instants of the first look as a column, and the Hermite weights there
# (instants.INNER_WEIGHTS), one column per basis function
FRACTIONS = np.array(INTERIOR)[:, None]
_WEIGHTS = tuple(np.array(w)[:, None, None] for w in zip(*INNER_WEIGHTS))
assert all(np.abs(w).max() <= 1.0 for w in _WEIGHTS)  # the bound that makes the interpolant finite (first_look)
_FINITE_BOUND = 1e300  # |values| and |h * slopes| up to this: their interpolant is finite
_COMPARES = (np.less, np.less_equal, np.greater_equal, np.greater)  # the tracked sign by code: compare(g, 0)


class FirstLook:
    """The first look of an ensemble with ``n`` variables (per mode vector, its atoms' setup)."""

    def __init__(self, n: int):
        self.n = n
        self._setup: dict = {}

    def first_look(self, code, cols, times, y, y_new, K, h, p, ymag, mask, g_old, g_new) -> tuple[np.ndarray, np.ndarray]:
        """scan_interior's first look, on the cubic Hermite interpolant: which runs it looks at
        again on the exact dense output, and the atoms at the inner instants. ``times``: the
        inner instants (instants, runs).

        Only the variables the atoms read are interpolated, at the four instants in one array
        (the same element-wise operations as one instant at a time, so the same values), and the
        atoms are evaluated once over all of them. A sign change at an inner instant counts only
        where the whole interpolated state is finite there; that holds everywhere when the step's
        values and h times its slopes are at most _FINITE_BOUND in magnitude (the interpolant's
        weights are at most 1), checked over the whole block first; otherwise it is computed."""
        m = len(cols)
        codes, reads, track = self.setup(code)
        with np.errstate(all="ignore"):
            hq = h[cols]
            yi = hermite(reads, cols, y, y_new, K, hq)  # (reads, instants, runs)
            rows = yi.transpose(1, 0, 2).reshape(len(reads), len(INTERIOR) * len(cols))  # per variable, instant after instant
            Y = [None] * self.n
            for row, j in enumerate(reads):
                Y[j] = rows[row]
            P = np.tile(p[:, cols], len(INTERIOR)) if p.shape[0] else p
            inner = code.atoms(times.reshape(-1), Y, P).reshape(len(codes), len(INTERIOR), m)  # (atoms, instants, runs)
            if np.isfinite(inner.sum() + g_old.sum() + g_new.sum()):
                look = np.zeros(m, dtype=bool)  # every value is finite
            else:
                look = ~(np.isfinite(inner).all(axis=(0, 1)) & np.isfinite(g_old).all(axis=0) & np.isfinite(g_new).all(axis=0))
            changed = (track(inner) != mask[:, None, :]).any(axis=0)  # (instants, runs)
            slopes = K[0::NS]  # f_old, f_new
            bound = float(ymag.max()) + float(h.max()) * (abs(float(slopes.max())) + abs(float(slopes.min())))
            if not bound <= _FINITE_BOUND:
                changed &= np.isfinite(hermite(range(self.n), cols, y, y_new, K, hq)).all(axis=1)
            look |= changed.any(axis=0)
            closest = np.abs(inner).min(axis=1)
            look |= (closest < np.minimum(np.abs(g_old), np.abs(g_new))).any(axis=0)
        return look, inner

    def inner_atoms(self, code, cols, times, y, y_new, K, h, p) -> np.ndarray:
        """The atoms at the inner instants ``times`` (instants, runs) of the steps ``cols`` on the
        cubic Hermite interpolant of their ends: (atoms, instants, runs), the single run's first look."""
        reads = self.setup(code)[1]
        with np.errstate(all="ignore"):
            yi = hermite(reads, cols, y, y_new, K, h[cols])  # (reads, instants, runs)
            flat = yi.transpose(1, 0, 2).reshape(len(reads), len(INTERIOR) * len(cols))
            Y = [None] * self.n
            for row, j in enumerate(reads):
                Y[j] = flat[row]
            P = np.tile(p[:, cols], len(INTERIOR)) if p.shape[0] else p
            return code.atoms(times.reshape(-1), Y, P).reshape(len(code.atom_ops), len(INTERIOR), len(cols))

    def setup(self, code):
        """Per mode vector: the atoms' operator codes (a column), the variables they read, and
        their tracked signs as a function of values shaped (atoms, instants, runs)."""
        setup = self._setup.get(code.modes)
        if setup is None:
            codes = np.array([OP_CODE.get(op, 3) for op in code.atom_ops])[:, None]
            compares = [_COMPARES[c] for c in codes[:, 0].tolist()]  # as _tracked, atom by atom
            if len(set(compares)) == 1:

                def track(g, compare=compares[0]):
                    return compare(g, 0.0)
            else:

                def track(g, compares=compares):
                    out = np.empty(g.shape, dtype=bool)
                    for a, compare in enumerate(compares):
                        compare(g[a], 0.0, out=out[a])
                    return out

            setup = self._setup[code.modes] = (codes, tuple(code.atom_reads), track)
        return setup


def hermite(reads, cols, y, y_new, K, h) -> np.ndarray:
    """The cubic Hermite interpolant of the ends and slopes of the steps ``cols`` at the inner
    instants, for the variables ``reads``: (instants, reads, runs), each value computed as
    y_old * w0 + h f_old * w1 + y_new * w2 + h f_new * w3 (instants.INNER_WEIGHTS)."""
    m = y.shape[1]
    flat = (np.asarray(reads, dtype=np.intp)[:, None] * m + cols).ravel()
    shape = (len(reads), len(cols))
    slopes = K[0::NS].reshape(2, -1).take(flat, axis=1).reshape((2, *shape))  # f_old, f_new
    w0, w1, w2, w3 = _WEIGHTS
    return (
        y.reshape(-1).take(flat).reshape(shape) * w0
        + (h * slopes[0]) * w1
        + y_new.reshape(-1).take(flat).reshape(shape) * w2
        + (h * slopes[1]) * w3
    )


def turns(code, g_old, inner, g_new, r_old, r_new) -> np.ndarray:
    """instants.turns for many runs: per run, whether some differentiable atom may turn towards
    0 between the instants (the same tests, on the same values)."""
    seq = np.concatenate([g_old[:, None, :], inner, g_new[:, None, :]], axis=1)  # (atoms, instants, runs)
    ok = np.array(code.rate_ok, dtype=bool)
    if not ok.all():
        seq, r_old, r_new = seq[ok], r_old[ok], r_new[ok]
    with np.errstate(all="ignore"):
        out = ~(np.isfinite(r_old).all(axis=0) & np.isfinite(r_new).all(axis=0))
        # the common case first, as instants.turns: strictly monotone samples, the end rates agreeing
        D = np.diff(seq, axis=1)
        up = (r_old > 0.0) & (r_new > 0.0) & (D > 0.0).all(axis=1)
        down = (r_old < 0.0) & (r_new < 0.0) & (D < 0.0).all(axis=1)
        rest = np.flatnonzero(~(up | down).all(axis=0) & ~out)
        if not len(rest):
            return out
        seq, rf, rl = seq[:, :, rest], r_old[:, rest], r_new[:, rest]
        more = np.isnan(seq).any(axis=(0, 1))
        s0, s1 = seq[:, 0], seq[:, 1]
        d = s1 - s0
        first = ((rf < 0.0) & (d > 0.0) & (s0 >= 0.0) & (s1 >= 0.0)) | ((rf > 0.0) & (d < 0.0) & (s0 <= 0.0) & (s1 <= 0.0))
        sl, sp = seq[:, -1], seq[:, -2]
        d = sl - sp
        last = ((rl <= 0.0) & (d > 0.0) & (sl <= 0.0) & (sp <= 0.0)) | ((rl >= 0.0) & (d < 0.0) & (sl >= 0.0) & (sp >= 0.0))
        a, g, b = seq[:, :-2], seq[:, 1:-1], seq[:, 2:]
        flat = (g == a) & (g == b)
        mid = ~flat & (((g >= a) & (g >= b) & (a <= 0.0) & (b <= 0.0)) | ((g <= a) & (g <= b) & (a >= 0.0) & (b >= 0.0)))
        out[rest] = more | first.any(axis=0) | last.any(axis=0) | mid.any(axis=(0, 1))
    return out


def ends(g_old, r_old, g_new, r_new) -> list:
    """Per run (column), the atoms and rates at a step's ends as scan.first_instant takes
    them (rates None where one is not finite, as instants.safe_rates)."""
    ok_old = np.isfinite(r_old).all(axis=0).tolist()
    ok_new = np.isfinite(r_new).all(axis=0).tolist()
    return [
        (
            tuple(g_old[:, q].tolist()),
            tuple(r_old[:, q].tolist()) if ok_old[q] else None,
            tuple(g_new[:, q].tolist()),
            tuple(r_new[:, q].tolist()) if ok_new[q] else None,
        )
        for q in range(g_old.shape[1])
    ]
