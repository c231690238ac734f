"""The ensemble's jumps: the rules of an instant (``instants``) and the single-run simulator's
zero-time chain (engine._Run.settle) over arrays of runs. Zeno and chattering are decided and
worded by ``zeno`` (the single run's own code), the boundary after a jump by the predicates
of ``instants`` (same_quantities, reads_of_sides), a crossing's accuracy by
``instants.refinement`` (a run it asks to refine is simulated again by the single run).

A step in which some atom may turn towards 0 (``instants.turns``, the same first look as the
single run's) is decided run by run by ``scan.first_instant`` itself, the single run's own
code, on the step's dense output (``delegate``). A step in which atoms only cross is decided here
for all runs at once with the same rules (``handle_crossings``): the crossings of a step are
taken in time order; at a crossing the atoms that cross together are evaluated at their boundary
and just after it (``instants.first_enabled``); the first enabled guard in priority order is
taken, its resets read the pre-jump state; once a
jump has changed the flow, atoms comparing the crossed quantities are evaluated at their
boundary (until a reset changes a variable they read); the zero-time chain repeats up to the
Zeno limit; then the jump instants are checked for accumulation (the engine's own code) and the
invariants with the same flags. Only the bookkeeping is shared between runs: runs in the same
mode vector and the same step of the chain are evaluated by one vectorized call.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...ir.nodes import Op
from .. import chain, instants
from ..dense import Values, on_floats
from ..options import EXPLICIT_METHODS
from ..scan import first_instant
from .batch import either

_EPS = np.finfo(float).eps


class JumpsMixin:
    """Methods of ``ensemble._Lockstep`` for crossings and jumps (it provides the arrays)."""

    # ------------------------------------------------------------ crossings

    def crossing_flags(self, code, hits: np.ndarray, befores: np.ndarray):
        """instants.crossing_flags for many runs: per run, the crossing atoms (bits of ``hits``)
        and their tracked booleans before the crossing (bits of ``befores``); each distinct
        pattern is asked of instants.crossing_flags once (memoized per mode vector). Returns
        HF, FV (just after the instant: whether an atom's truth is forced, and to what), HFa,
        FVa (at the instant; the same where it adds nothing) and ``need`` (where it adds)."""
        ops = code.atom_ops
        k, m = len(ops), len(hits)
        table = self._flags.setdefault(code.modes, {})
        HF, FV = np.zeros((k, m), dtype=bool), np.zeros((k, m), dtype=bool)
        HFa, FVa = np.zeros((k, m), dtype=bool), np.zeros((k, m), dtype=bool)
        need = np.zeros(m, dtype=bool)
        groups: dict[tuple[int, int], list[int]] = {}
        if k <= 62:
            keys = np.stack([np.asarray(hits, dtype=np.int64), np.asarray(befores, dtype=np.int64)])
            patterns, inverse = np.unique(keys, axis=1, return_inverse=True)
            inverse = inverse.reshape(-1)
            for j, key in enumerate(patterns.T.tolist()):
                groups[tuple(key)] = np.flatnonzero(inverse == j)
        else:  # more atoms than an int64 has bits: Python integers
            for c, key in enumerate(zip(np.asarray(hits).tolist(), np.asarray(befores).tolist())):
                groups.setdefault((int(key[0]), int(key[1])), []).append(c)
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

    def handle_crossings(self, code, rows, t_old, y_old, y_new, K, h, p, old_mask, new_mask, t_end=None, F=None) -> np.ndarray:
        """Locate the changed atoms of each crossed run; take its first crossing with an enabled
        jump or a failing invariant, as ``instants.crossings`` (for steps in which no atom turns towards 0).

        This is ``instants.crossings`` over arrays, kept for speed (the plain crossings of all
        runs of a step in a few vectorized calls); step by step it is the same rule: the changed atoms are
        located by the same Anderson-Bjorck iteration (``_Lockstep.locate``) on the same dense
        output; the located instants are visited in time order; the atoms located within
        4 * 8 eps max(1, |t|) of the instant cross there (``near``: instants.crossings' ``hits``);
        just after it each is on its new side, ``==`` true, ``!=`` left to the state
        (``HF``/``FV``: instants.after_value); at the instant each stands at 0 (instants.AT_ZERO),
        evaluated only where that differs from its side before the crossing (``need``: the
        condition on ``at`` in instants.crossings); a jump is enabled, or an invariant fails,
        if so at either (``_either``: instants.first_enabled / first_violated); the guards are
        the same generated conditions, vectorized (vcode). The tests in tests/test_instants.py
        run the same cases through both. Then the accuracy rule (instants.refinement) run by run.
        Returns which of
        ``rows`` stopped at a crossing (their step's end no longer applies). ``t_end``: where
        ``new_mask`` holds, per run, when not at the step's end (an inner instant of the step);
        ``F``: the step's dense output coefficients, when already computed."""
        mc = len(rows)
        k = len(code.atom_ops)
        g = self.mode_ids[rows[0]]
        ops = np.array([_op_code(op) for op in code.atom_ops])
        weights = np.array([1 << a for a in range(k)], dtype=object if k > 62 else np.int64)
        with np.errstate(all="ignore"):
            if F is None:
                F = self.dense_coefficients(code, t_old, y_old, y_new, K, h, p)
            changed = old_mask != new_mask
            pair_col, pair_atom = np.nonzero(changed.T)
            before_pairs = old_mask[pair_atom, pair_col]
            roots = self.locate(code, F, t_old, h, y_old, p, pair_col, pair_atom, ops[pair_atom], before_pairs, t_end)
        R = np.full((k, mc), np.inf)
        R[pair_atom, pair_col] = roots
        order = np.sort(R, axis=0)
        handled = np.zeros(mc, dtype=bool)
        for r in range(k):
            t_hit = order[r]
            act = np.flatnonzero(~handled & np.isfinite(t_hit))
            if not len(act):
                break
            th = t_hit[act]
            window = instants.HIT_WINDOW * instants.TIME_TOL * np.maximum(1.0, np.abs(th))  # instants.time_tol
            near = changed[:, act] & (np.abs(R[:, act] - th) <= window)
            HF, FV, HFa, FVa, need = self.crossing_flags(code, weights @ near, weights @ (near & old_mask[:, act]))
            with np.errstate(all="ignore"):
                yh = self.dense(F, t_old, h, y_old, act, th)
                pa = p[:, act]
                k_after, v_after = code.guards(th, yh, pa, HF, FV), code.violated(th, yh, pa, HF, FV)
                if need.any():
                    k_after = either(k_after, code.guards(th, yh, pa, HFa, FVa))
                    v_after = either(v_after, code.violated(th, yh, pa, HFa, FVa))
                hit = (k_after >= 0) | (v_after >= 0)
            if hit.any():
                # the single run's accuracy rule (instants.refinement), run by run: a run whose
                # crossing is located too coarsely is simulated again by the single run (screened
                # over arrays first: instants.may_need_refinement lets through every run it may apply to)
                hit = hit.copy()
                with np.errstate(all="ignore"):
                    doubt = hit & instants.may_need_refinement(
                        code.rates(th, yh, pa),
                        code.scales(th, yh, pa),
                        th,
                        near,
                        code.atom_exact,
                        code.rate_ok,
                        self.options.rtol,
                        self.options.atol,
                    )
                for c in np.flatnonzero(doubt).tolist():
                    q = int(act[c])
                    i = int(rows[q])
                    run = self.runs[i]
                    run.modes = self.mode_list[g]
                    scalar = run.code()
                    t_q = float(th[c])
                    crossed = tuple(np.flatnonzero(near[:, c]).tolist())
                    if all(scalar.atom_exact[a] for a in crossed):
                        continue
                    state_at = on_floats(float(t_old[q]), float(h[q]), y_old[:, q].tolist(), F[:, :, q])
                    decision = instants.Decision(t_q, Values(yh[:, c].tolist()), (), (), (), crossed)
                    if self.refined(i, scalar, decision, state_at):
                        hit[c] = False
                        handled[q] = True
            if hit.any():
                handled[act[hit]] = True
                at = (HFa[:, hit], FVa[:, hit]) if need.any() else None
                chain.settle(
                    self.chain, self.chain.standing(rows[act[hit]], th[hit], yh[:, hit], g, (HF[:, hit], FV[:, hit]), at)
                )
        return handled

    def delegate(self, code, rows, t_old, t_new, y_old, y_new, K, h, p, old_mask, new_mask, ends, F=None) -> np.ndarray:
        """The step of each run of ``rows`` decided by ``scan.first_instant`` (the single run's
        code, on the step's dense output as the ensemble computes it); the runs that stopped at
        an instant are settled together. Returns which of ``rows`` stopped. ``ends``: per run,
        (atoms, rates) at the step's start and end as lists (rates None where not finite)."""
        mc = len(rows)
        g = self.mode_ids[rows[0]]
        modes = self.mode_list[g]
        k = len(code.atom_ops)
        with np.errstate(all="ignore"):
            if F is None:
                F = self.dense_coefficients(code, t_old, y_old, y_new, K, h, p)
        handled = np.zeros(mc, dtype=bool)
        found = []
        rtol, atol = self.options.rtol, self.options.atol
        weights = [1 << a for a in range(k)]
        for q in range(mc):
            i = int(rows[q])
            run = self.runs[i]
            run.modes = modes
            scalar = run.code()
            state_at = on_floats(float(t_old[q]), float(h[q]), y_old[:, q].tolist(), F[:, :, q])
            m0 = sum(w for w, b in zip(weights, old_mask[:, q].tolist()) if b)
            m1 = sum(w for w, b in zip(weights, new_mask[:, q].tolist()) if b)
            with np.errstate(all="ignore"):
                decision, seen = first_instant(
                    run, scalar, state_at, state_at, float(t_old[q]), float(t_new[q]), m0, m1, rtol, atol, ends=ends[q]
                )
            if decision is None:
                self.mask[:k, i] = [bool(seen >> a & 1) for a in range(k)]
                continue
            if self.refined(i, scalar, decision, state_at):
                handled[q] = True
            else:
                found.append((q, decision))
        if found:
            handled[[q for q, _ in found]] = True
            self.settle_decisions(rows, g, k, found)
        return handled

    def settle_decisions(self, rows: np.ndarray, g: int, k: int, found: list) -> None:
        """Settle the runs ``rows[q]`` at their instants.Decision ``d`` for (q, d) in ``found``,
        all in mode vector ``g`` with ``k`` atoms."""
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
        chain.settle(self.chain, self.chain.standing(rows[qs], t, Y, g, (HF, FV), (HFa, FVa), zeros))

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
        run = self.runs[i]
        options = replace(self.options, rtol=tighter[0], atol=tighter[1])
        result = self.sim.run(run.initial, run.params, options, until=self.until)
        run.events = list(result.events)
        run.uncertain = list(result.uncertain)
        modes = tuple(self.sim.mode_names[a].index(result.modes[name]) for a, name in enumerate(self.sim.automata))
        y = np.array([result.values[v] for v in self.var_names], dtype=float)
        self.finish(i, result.status, result.message, result.time, y, self.mode_id(modes))
        return True


def _op_code(op: Op) -> int:
    return {Op.LT: 0, Op.LE: 1, Op.GE: 2}.get(op, 3)
