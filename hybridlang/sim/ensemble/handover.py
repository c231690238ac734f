"""What the ensemble hands to the one-run rules, run by run, on the dense output it computed:

- a step in which some atom may turn towards 0 (a window, a touch, a point of a guard inside
  the step), or whose first look finds anything: ``scan.first_instant`` (``delegate``);
- a step that ends at the end time where an atom stands near 0 a hair past it: ``scan.at_end``
  (``at_end``, screened over arrays first);
- a located crossing whose accuracy is in doubt: ``instants.refinement``, and where it asks for
  tighter tolerances the whole run again by the single run (``refined``, ``refine_crossings``).

The runs that stop at an instant are settled together, by the zero-time chain over arrays
(``settle_decisions``).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .. import chain, instants
from ..dense import Values, on_floats
from ..instants import EPS
from ..options import EXPLICIT_METHODS
from ..scan import at_end, first_instant
from . import dop853
from .crossings import tracked


def _bits(column) -> int:
    """The atoms' tracked booleans of one run (a column of booleans) as the one-run rules take them."""
    return sum(1 << a for a, b in enumerate(column.tolist()) if b)


class OneRun:
    """The one-run rules for the runs of a lockstep ensemble (``lockstep._Lockstep``)."""

    def __init__(self, lock):
        self.lock = lock
        self.options = lock.options

    def scalar(self, i: int, g: int):
        """Run ``i``'s record in mode vector ``g``, and its scalar code there."""
        run = self.lock.runs[i]
        run.modes = self.lock.mode_list[g]
        return run, run.code()

    def delegate(self, code, g: int, rows, t_old, t_new, y_old, h, F, old_mask, new_mask, ends) -> np.ndarray:
        """The step of each run of ``rows`` (all in mode vector ``g``) decided by
        ``scan.first_instant`` on its dense output (coefficients ``F``); the runs that stopped at an
        instant are settled together. Returns which of ``rows`` stopped. ``ends``: per run,
        (atoms, rates) at the step's start and end as lists (rates None where not finite)."""
        k = len(code.atom_ops)
        handled = np.zeros(len(rows), dtype=bool)
        found = []
        rtol, atol = self.options.rtol, self.options.atol
        for q in range(len(rows)):
            i = int(rows[q])
            run, scalar = self.scalar(i, g)
            state_at = on_floats(float(t_old[q]), float(h[q]), y_old[:, q].tolist(), F[:, :, q])
            m0, m1 = _bits(old_mask[:, q]), _bits(new_mask[:, q])
            with np.errstate(all="ignore"):
                decision, seen = first_instant(
                    run, scalar, state_at, state_at, float(t_old[q]), float(t_new[q]), m0, m1, rtol, atol, ends=ends[q]
                )
            if decision is None:
                self.lock.mask[:k, i] = [bool(seen >> a & 1) for a in range(k)]
            elif self.refined(i, scalar, decision, state_at):
                handled[q] = True
            else:
                found.append((q, decision))
        if found:
            handled[[q for q, _ in found]] = True
            self.settle_decisions(rows, g, k, found)
        return handled

    def at_end(self, code, g: int, rows, t, t_end, y, y_new, K, h, p) -> np.ndarray:
        """``scan.at_end`` for the runs ``rows`` whose step (columns of ``t``, ``y``, ... ) ends at
        the end time: a guard that becomes true exactly there is taken there. Screened over arrays
        first: a run whose atoms, 1000 rounding units past the end, all keep their tracked signs
        and stand clear of 0 by far more than the last bits in which the vectorized atoms may differ
        from the scalar ones, is left; the others are decided by scan.at_end itself. Returns which
        of ``rows`` stopped at an instant."""
        lock = self.lock
        k = len(code.atom_ops)
        with np.errstate(all="ignore"):
            F = dop853.dense_coefficients(code, t, y, y_new, K, h, p)
            t_ext = t_end + 1e3 * EPS * np.maximum(1.0, np.abs(t_end))
            y_ext = dop853.dense(F, t, h, y, np.arange(len(rows)), t_ext)
            g_ext = code.atoms(t_ext, y_ext, p)
            clear = np.abs(g_ext) > 1e-12 * np.maximum(1.0, code.scales(t_ext, y_ext, p))
            same = tracked(g_ext, lock.look.setup(code)[0]) == lock.mask[:k, rows]
            doubt = np.flatnonzero(~(clear & same).all(axis=0))
        stopped = np.zeros(len(rows), dtype=bool)
        found = []
        for q in doubt.tolist():
            i = int(rows[q])
            run, scalar = self.scalar(i, g)
            state_at = on_floats(float(t[q]), float(h[q]), y[:, q].tolist(), F[:, :, q])
            with np.errstate(all="ignore"):
                decision = at_end(
                    run,
                    scalar,
                    state_at,
                    float(t[q]),
                    float(t_end[q]),
                    _bits(lock.mask[:k, i]),
                    self.options.rtol,
                    self.options.atol,
                )
            if decision is not None:
                found.append((q, decision))
        if found:
            stopped[[q for q, _ in found]] = True
            self.settle_decisions(rows, g, k, found)
        return stopped

    def settle_decisions(self, rows: np.ndarray, g: int, k: int, found: list) -> None:
        """Settle the runs ``rows[q]`` at their instants.Decision ``d`` for (q, d) in ``found``,
        all in mode vector ``g`` with ``k`` atoms: the decisions' flags as arrays, then the chain."""
        qs = np.array([q for q, _ in found])
        n = len(found)
        HF, FV = np.zeros((k, n), dtype=bool), np.zeros((k, n), dtype=bool)
        HFa, FVa = np.zeros((k, n), dtype=bool), np.zeros((k, n), dtype=bool)
        zeros = np.zeros((k, n), dtype=bool)
        for c, (_, d) in enumerate(found):
            for a in range(k):
                if d.after[a] is not None:
                    HF[a, c], FV[a, c] = True, d.after[a]
                if d.at[a] is not None:
                    HFa[a, c], FVa[a, c] = True, d.at[a]
            zeros[list(d.boundary), c] = True
        t = np.array([d.t for _, d in found])
        Y = np.array([np.asarray(d.y, dtype=float) for _, d in found]).T
        lock = self.lock
        chain.settle(lock.chain, lock.chain.standing(rows[qs], t, Y, g, (HF, FV), (HFa, FVa), zeros))

    def refine_crossings(self, code, g: int, rows, decided, batch) -> np.ndarray:
        """The accuracy rule (instants.refinement) for crossings decided over arrays (a
        ``crossings.Decided``), screened over arrays first (instants.may_need_refinement lets
        through every run it may apply to). Returns which of the decided runs were simulated
        again by the single run (``refined``)."""
        refined = np.zeros(len(decided.positions), dtype=bool)
        p = batch.p[:, decided.positions]
        with np.errstate(all="ignore"):
            rates, scales = code.rates(decided.t, decided.y, p), code.scales(decided.t, decided.y, p)
            doubt = instants.may_need_refinement(
                rates, scales, decided.t, decided.hits, code.atom_exact, code.rate_ok, self.options.rtol, self.options.atol
            )
        for c in np.flatnonzero(doubt).tolist():
            q = int(decided.positions[c])
            i = int(rows[q])
            _, scalar = self.scalar(i, g)
            crossed = tuple(np.flatnonzero(decided.hits[:, c]).tolist())
            if all(scalar.atom_exact[a] for a in crossed):
                continue
            state_at = on_floats(float(batch.t_old[q]), float(batch.h[q]), batch.y_old[:, q].tolist(), batch.F[:, :, q])
            decision = instants.Decision(float(decided.t[c]), Values(decided.y[:, c].tolist()), (), (), (), crossed)
            refined[c] = self.refined(i, scalar, decision, state_at)
        return refined

    def refined(self, i: int, scalar, decision, state_at) -> bool:
        """The single run's accuracy rule for a located crossing (instants.refinement): where it
        asks for tighter tolerances, run ``i`` is simulated again from its start by the single
        run (Simulator.run, which applies the rule the same way) and ends with that run's result.
        Returns whether it did."""
        if self.options.method not in EXPLICIT_METHODS:
            return False
        tighter = instants.refinement(scalar, decision, state_at, self.options.rtol, self.options.atol)
        if tighter is None:
            return False
        lock = self.lock
        run = lock.runs[i]
        options = replace(self.options, rtol=tighter[0], atol=tighter[1])
        result = lock.sim.run(run.initial, run.params, options, until=lock.until)
        run.events = list(result.events)
        run.uncertain = list(result.uncertain)
        modes = tuple(lock.sim.mode_names[a].index(result.modes[name]) for a, name in enumerate(lock.sim.automata))
        y = np.array([result.values[v] for v in lock.var_names], dtype=float)
        lock.finish(i, result.status, result.message, result.time, y, lock.mode_id(modes))
        return True
