"""Ensembles: many initial states and parameter values simulated in lockstep.

Every live trajectory advances by one DOP853 step per round, each with its own time and step
size; the arithmetic is scipy's DOP853 (the single-run simulator's default method) written
over arrays: the same tableau, error norm, step-size control and initial step, so each
trajectory follows the steps its single run would take. Trajectories in the same combination
of modes are evaluated by one vectorized call (``vcode``).

Events follow the rules of an instant written once in ``instants``, as in the single run:
after each step the tracked sign and the rate of every atom are compared with the previous
ones, and the single run's first look (the Hermite interpolant of the step's ends at four inner
points) is computed over arrays. A step in which some atom may turn towards 0 (a window, a
touch, a point of the guard inside the step), or whose first look finds anything, is decided
run by run by ``scan.first_instant`` on the step's dense output (DOP853's 7th-order
interpolant, computed here over arrays): the single run's own code. A step in which atoms only
cross is decided for all its runs at once: the crossings are bracketed and refined by the
single run's regula falsi (Anderson-Bjorck), vectorized over all (trajectory, atom) pairs, and
taken in time order with the same evaluation at the instant and just after it
(``ensemble_jumps``); then resets, the zero-time chain, invariants, and the engine's own Zeno
detection; runs in the same mode vector and the same step of their chain share one vectorized call.
Steps are taken over blocks of at most ``CHUNK`` runs, which keeps the stages in cache.

Only DOP853 is vectorized; other methods run the single-run simulator per trajectory.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace

import numpy as np
from scipy import integrate

from ...ir.nodes import Op
from .. import chain, messages
from ..dense import on_floats
from ..engine import Simulator
from ..instants import INNER_WEIGHTS as _INNER_WEIGHTS
from ..instants import INTERIOR as _INTERIOR
from ..options import SimOptions
from ..result import Event, Status
from ..run_state import RunState
from ..scan import at_end
from .batch import Chain, Part
from .jumps import JumpsMixin
from .vcode import VectorCodeGenerator

_DOP = integrate.DOP853
_NS = _DOP.n_stages  # 12
_A = _DOP.A
_B = _DOP.B
_C = _DOP.C
_E3 = _DOP.E3
_E5 = _DOP.E5
_D = _DOP.D
_A_EXTRA = _DOP.A_EXTRA
_C_EXTRA = _DOP.C_EXTRA
# the inner instants of scan_interior's first look as a column, and the Hermite weights there
# (instants.INNER_WEIGHTS), one column per basis function
_FRACTIONS = np.array(_INTERIOR)[:, None]
_WEIGHTS = tuple(np.array(w)[:, None, None] for w in zip(*_INNER_WEIGHTS))
assert all(np.abs(w).max() <= 1.0 for w in _WEIGHTS)  # the bound that makes the interpolant finite (scan_interior)
_FINITE_BOUND = 1e300  # |values| and |h * slopes| up to this: their interpolant is finite
_ERROR_EXPONENT = -1 / (_DOP.error_estimator_order + 1)
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
# tracked sign of an atom (as codegen's _TRACK): LT g < 0, LE g <= 0, GE g >= 0, else g > 0
_OP_CODE = {Op.LT: 0, Op.LE: 1, Op.GE: 2}
_COMPARES = (np.less, np.less_equal, np.greater_equal, np.greater)  # the tracked sign by code: compare(g, 0)
# runs per vectorized step: the stages of a step over more runs than this leave the processor's
# caches and the step gets slower per run, not faster
CHUNK = 1024
_EPS = float(np.finfo(float).eps)


def _combine(coefficients: np.ndarray, K: np.ndarray) -> np.ndarray:
    """sum_s c[s] K[s] over the stages (the first axis of K, contiguous): one matrix product
    (np.tensordot would copy; this is several times faster on large ensembles)."""
    s = K.shape[0]
    return (coefficients @ K.reshape(s, -1)).reshape(coefficients.shape[:-1] + K.shape[1:])


def _ends(g_old, r_old, g_new, r_new) -> list:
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


def _tracked(g: np.ndarray, codes: np.ndarray) -> np.ndarray:
    """The tracked boolean of atoms with values ``g`` and operator codes ``codes`` (broadcast)."""
    return np.where(codes == 0, g < 0.0, np.where(codes == 1, g <= 0.0, np.where(codes == 2, g >= 0.0, g > 0.0)))


@dataclass(frozen=True)
class EnsembleResult:
    """Final states of an ensemble; row i of every array is trajectory i."""

    variables: tuple[str, ...]
    parameters: tuple[str, ...]
    automata: tuple[str, ...]
    initial: np.ndarray  # (N, variables)
    params: np.ndarray  # (N, parameters)
    time: np.ndarray  # (N,) final time
    final: np.ndarray  # (N, variables) final state
    modes: tuple[tuple[str, ...], ...]  # final mode of each automaton
    status: tuple[Status, ...]
    messages: tuple[str, ...]
    events: tuple[tuple[Event, ...], ...]
    initial_modes: tuple[str, ...]
    # per trajectory, the instants floating point could not decide (Run.uncertain)
    uncertain: tuple[tuple[tuple[float, str], ...], ...] = ()

    def __len__(self) -> int:
        return len(self.status)

    @property
    def ok(self) -> np.ndarray:
        return np.array([s.ok for s in self.status], dtype=bool)

    def mode_sequence(self, i: int, automaton: str) -> tuple[str, ...]:
        """The modes ``automaton`` visited in trajectory ``i``, in order."""
        seq = [self.initial_modes[self.automata.index(automaton)]]
        seq.extend(e.target for e in self.events[i] if e.automaton == automaton)
        return tuple(seq)

    def values(self, name: str) -> np.ndarray:
        return self.final[:, self.variables.index(name)]


class _Lockstep(JumpsMixin):
    """One ensemble run: arrays over trajectories plus one scalar ``_Run`` each for the jumps."""

    def __init__(
        self, sim: Simulator, vcg: VectorCodeGenerator, initial: np.ndarray, params: np.ndarray, options: SimOptions, until: float
    ):
        self.sim = sim
        self.vcg = vcg
        self.options = replace(options, dt=0.0)
        self.until = float(until)
        m, n = initial.shape
        self.m, self.n = m, n
        self.rtol, self.atol = options.rtol, options.atol
        var_names = [v.name for v in sim.system.variables]
        param_names = sim.codegen.param_names
        self.P = np.ascontiguousarray(params.T, dtype=float)  # (p, m)
        shared_codes: dict[tuple, dict] = {}
        self.runs: list[RunState] = []
        for i in range(m):
            run = RunState(
                sim,
                dict(zip(var_names, initial[i].tolist())),
                dict(zip(param_names, params[i].tolist())),
                self.options,
                self.until,
                index=i,
            )
            run.codes = shared_codes.setdefault(run.param_values, {})
            self.runs.append(run)
        self.T = np.zeros(m)
        self.Y = np.array(initial.T, dtype=float, order="C")  # (n, m), a copy: it is integrated in place
        self.F = np.zeros((n, m))
        self.H = np.zeros(m)
        self.rejected = np.zeros(m, dtype=bool)
        self.live = np.zeros(m, dtype=bool)
        self.steps = np.zeros(m, dtype=np.int64)
        self.mode_ids = np.zeros(m, dtype=np.int64)
        self.mode_list: list[tuple[int, ...]] = []
        self.mode_index: dict[tuple[int, ...], int] = {}
        self.mask = np.zeros((1, m), dtype=bool)  # tracked atom signs, the mode's atoms first
        self.G = np.zeros((1, m))  # the atoms' values at each run's current instant, likewise
        self.R = np.zeros((1, m))  # and their rates (instants: where an atom may turn towards 0)
        self.status: list[Status | None] = [None] * m
        self.messages = [""] * m
        self.var_names = var_names
        self.final_t = np.zeros(m)
        self.final_y = self.Y.copy()
        self.chain = Chain(self)  # the ensemble as a batch of arrays, for the rules of chain
        self._scan: dict = {}  # per mode vector: scan_setup
        self._flags: dict = {}  # per mode vector: instants.crossing_flags per pattern of hits (crossing_flags)

    # ------------------------------------------------------------ bookkeeping

    def mode_id(self, modes: tuple[int, ...]) -> int:
        k = self.mode_index.get(modes)
        if k is None:
            k = self.mode_index[modes] = len(self.mode_list)
            self.mode_list.append(modes)
        return k

    def finish(self, i: int, status: Status, message: str, t: float, y: np.ndarray, mode: int) -> None:
        """Run ``i`` ends at (t, y) in mode vector ``mode``."""
        self.live[i] = False
        self.status[i] = status
        self.messages[i] = message
        self.final_t[i] = t
        self.final_y[:, i] = y
        self.mode_ids[i] = mode

    def start_segments(self, idx: np.ndarray, t: np.ndarray, Y: np.ndarray, modes: np.ndarray) -> None:
        """A new integration segment for each run in ``idx``: scipy's initial step, the atoms' signs."""
        self.T[idx] = t
        self.Y[:, idx] = Y
        self.mode_ids[idx] = modes
        self.live[idx] = True
        self.rejected[idx] = False
        ids = self.mode_ids[idx]
        for g in np.unique(ids).tolist():
            sel = idx[ids == g]
            code = self.vcg.code(self.mode_list[g])
            t, y, p = self.T[sel], self.Y[:, sel], self.P[:, sel]
            with np.errstate(all="ignore"):
                f0 = code.rhs(t, y, p)
                self.F[:, sel] = f0
                self.H[sel] = self.initial_step(code, t, y, p, f0)
                self.set_mask(code, sel, code.atoms(t, y, p), code.rates(t, y, p))

    def set_mask(self, code, sel: np.ndarray, g: np.ndarray, r: np.ndarray) -> None:
        k = len(code.atom_ops)
        if k > self.mask.shape[0]:
            grown = np.zeros((k, self.m), dtype=bool)
            grown[: self.mask.shape[0]] = self.mask
            self.mask = grown
            values = np.zeros((k, self.m))
            values[: self.G.shape[0]] = self.G
            self.G = values
            rates = np.zeros((k, self.m))
            rates[: self.R.shape[0]] = self.R
            self.R = rates
        if k:
            codes = np.array([_OP_CODE.get(op, 3) for op in code.atom_ops])[:, None]
            self.mask[:k, sel] = _tracked(g, codes)
            self.G[:k, sel] = g
            self.R[:k, sel] = r

    def initial_step(self, code, t, y0, p, f0) -> np.ndarray:
        """scipy's select_initial_step (common.py), per column."""
        n = self.n
        interval = np.abs(self.until - t)
        scale = self.atol + np.abs(y0) * self.rtol
        d0 = np.sqrt(np.sum((y0 / scale) ** 2, axis=0) / n)
        d1 = np.sqrt(np.sum((f0 / scale) ** 2, axis=0) / n)
        h0 = np.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / np.where(d1 == 0, 1.0, d1))
        h0 = np.minimum(h0, interval)
        f1 = code.rhs(t + h0, y0 + h0 * f0, p)
        d2 = np.sqrt(np.sum(((f1 - f0) / scale) ** 2, axis=0) / n) / np.where(h0 == 0, 1.0, h0)
        small = (d1 <= 1e-15) & (d2 <= 1e-15)
        h1 = np.where(
            small,
            np.maximum(1e-6, h0 * 1e-3),
            (0.01 / np.where(small, 1.0, np.maximum(d1, d2))) ** (1 / (_DOP.error_estimator_order + 1)),
        )
        h = np.minimum(np.minimum(100 * h0, h1), interval)
        return np.where(interval == 0.0, 0.0, h)

    # ------------------------------------------------------------ the run

    def execute(self) -> None:
        rows = np.arange(self.m)
        start = self.mode_id(self.sim.initial_modes)
        no_flags = np.zeros((len(self.vcg.code(self.mode_list[start]).atom_ops), self.m), dtype=bool)
        chain.settle(self.chain, self.chain.standing(rows, np.zeros(self.m), self.Y.copy(), start, (no_flags, no_flags)))
        while True:
            idx = np.flatnonzero(self.live)
            if not len(idx):
                break
            ids = self.mode_ids[idx]
            for g in np.unique(ids).tolist():
                sel = idx[ids == g] if len(ids) > 1 else idx
                for start in range(0, len(sel), CHUNK):
                    self.step_group(g, sel[start : start + CHUNK])

    def step_group(self, g: int, sel: np.ndarray) -> None:
        """One DOP853 step attempt for every trajectory of ``sel`` (all in mode vector ``g``)."""
        code = self.vcg.code(self.mode_list[g])
        n, until = self.n, self.until
        t = self.T[sel]
        y = self.Y[:, sel]
        p = self.P[:, sel]
        h_abs = self.H[sel]
        rejected = self.rejected[sel]
        min_step = 10 * np.abs(np.nextafter(t, np.inf) - t)
        h_abs = np.where(~rejected & (h_abs < min_step), min_step, h_abs)
        too_small = h_abs < min_step
        t_new = t + h_abs
        t_new = np.where(t_new > until, until, t_new)
        h = t_new - t
        h_abs = np.abs(h)
        K = np.empty((_DOP.n_stages + 1, n, len(sel)))
        K[0] = self.F[:, sel]
        with np.errstate(all="ignore"):
            for s in range(1, _NS):
                dy = _combine(_A[s, :s], K[:s]) * h
                K[s] = code.rhs(t + _C[s] * h, y + dy, p)
            y_new = y + h * _combine(_B, K[:_NS])
            f_new = code.rhs(t_new, y_new, p)
            K[_NS] = f_new
            ymag = np.maximum(np.abs(y), np.abs(y_new))
            scale = self.atol + ymag * self.rtol
            e5 = np.sum((_combine(_E5, K) / scale) ** 2, axis=0)
            e3 = np.sum((_combine(_E3, K) / scale) ** 2, axis=0)
            zero = (e5 == 0) & (e3 == 0)
            err = np.where(zero, 0.0, h_abs * e5 / np.sqrt((e5 + 0.01 * e3) * n))
            power = _SAFETY * err**_ERROR_EXPONENT
            accept = err < 1
            factor = np.where(zero, _MAX_FACTOR, np.minimum(_MAX_FACTOR, power))
            factor = np.where(rejected, np.minimum(1.0, factor), factor)
            shrink = np.maximum(_MIN_FACTOR, np.where(np.isnan(power), _MIN_FACTOR, power))
        bad = ~np.isfinite(err) | ~np.isfinite(y_new).all(axis=0)
        accept &= ~too_small & ~bad
        self.H[sel] = np.where(accept, h_abs * factor, h_abs * shrink)
        self.rejected[sel] = ~accept
        for j in np.flatnonzero(too_small | bad).tolist():
            self.integration_failure(int(sel[j]), bool(too_small[j]), float(t[j]), float(t_new[j]))
        if not accept.any():
            return
        acc = np.flatnonzero(accept)
        rows = sel[acc]
        self.steps[rows] += 1
        over = self.steps[rows] > self.options.max_steps
        if over.any():
            for i in rows[over].tolist():
                run = self.runs[i]
                run.modes = self.mode_list[g]
                stop = messages.too_many_steps(self.options.max_steps, self.T[i], run.mode_text())
                self.finish(i, stop.status, stop.message, self.T[i], self.Y[:, i], g)
            keep = ~over
            acc, rows = acc[keep], rows[keep]
            if not len(rows):
                return
        t_acc, y_acc = t_new[acc], y_new[:, acc]
        crossed = np.zeros(len(rows), dtype=bool)
        k = len(code.atom_ops)
        if k:
            with np.errstate(all="ignore"):
                gv = code.atoms(t_acc, y_acc, p[:, acc])
                rv = code.rates(t_acc, y_acc, p[:, acc])
            codes = self.scan_setup(code)[0]
            new_mask = _tracked(gv, codes)
            old_mask = self.mask[:k, rows]
            g_old = self.G[:k, rows]
            r_old = self.R[:k, rows]
            crossed = (new_mask != old_mask).any(axis=0)
            self.mask[:k, rows] = new_mask
            self.G[:k, rows] = gv
            self.R[:k, rows] = rv
        # advance everyone accepted; those that crossed are handled (and maybe moved back) below
        self.T[rows] = t_acc
        self.Y[:, rows] = y_acc
        self.F[:, rows] = f_new[:, acc]
        finished = t_acc >= until
        if crossed.any():
            c = np.flatnonzero(crossed)
            if any(code.rate_ok):
                # as the single run: where an atom may turn towards 0 inside the step, the rules of
                # instants decide it run by run; elsewhere the crossings are handled all at once
                cols = acc[c]
                times = t[cols] + _FRACTIONS * h[cols]
                inner = self.inner_atoms(code, cols, times, y, y_new, K, h, p)
                scan = self.turns(code, g_old[:, c], inner, gv[:, c], r_old[:, c], rv[:, c])
            else:
                scan = np.zeros(len(c), dtype=bool)
            handled = np.zeros(len(c), dtype=bool)
            s_ = np.flatnonzero(scan)
            v_ = np.flatnonzero(~scan)
            if len(v_):
                cv = c[v_]
                handled[v_] = self.handle_crossings(
                    code,
                    rows[cv],
                    t[acc][cv],
                    y[:, acc][:, cv],
                    y_acc[:, cv],
                    K[:, :, acc][:, :, cv],
                    h[acc][cv],
                    p[:, acc][:, cv],
                    old_mask[:, cv],
                    new_mask[:, cv],
                )
            if len(s_):
                cs = c[s_]
                handled[s_] = self.delegate(
                    code,
                    rows[cs],
                    t[acc][cs],
                    t_acc[cs],
                    y[:, acc][:, cs],
                    y_acc[:, cs],
                    K[:, :, acc][:, :, cs],
                    h[acc][cs],
                    p[:, acc][:, cs],
                    old_mask[:, cs],
                    new_mask[:, cs],
                    _ends(g_old[:, cs], r_old[:, cs], gv[:, cs], rv[:, cs]),
                )
            finished[c[handled]] = False
        if k:
            # the ends agree: a guard may still have held in between, or an atom touched 0
            quiet = np.flatnonzero(~crossed & (h[acc] > 0))
            if len(quiet):
                handled = self.scan_interior(
                    code,
                    rows[quiet],
                    acc[quiet],
                    t,
                    t_acc[quiet],
                    y,
                    y_new,
                    K,
                    h,
                    p,
                    ymag,
                    old_mask[:, quiet],
                    g_old[:, quiet],
                    gv[:, quiet],
                    r_old[:, quiet],
                    rv[:, quiet],
                )
                finished[quiet[handled]] = False
        done_at = finished & self.live[rows]
        if k and done_at.any():
            # the single run's look a hair past the end time (scan.at_end)
            done_at[
                np.flatnonzero(done_at)[self.reaches_at_end(code, g, rows[done_at], acc[done_at], t, t_new, y, y_new, K, h, p)]
            ] = False
        done = rows[done_at]
        if len(done):
            self.live[done] = False
            none = np.zeros((0, len(done)), dtype=bool)
            chain.loop_head(self.chain, Part(done, self.T[done], self.Y[:, done], g, g, none), jumped=False)

    def reaches_at_end(self, code, g: int, rows, cols, t, t_new, y, y_new, K, h, p) -> np.ndarray:
        """instants.at_end for runs ``rows`` (columns ``cols`` of the step's arrays) whose step
        ends at the end time: a guard that becomes true exactly there is taken there. Screened
        over arrays first: a run whose atoms, 1000 rounding units past the end, all keep their
        tracked signs and stand clear of 0 by far more than the last bits in which the
        vectorized atoms may differ from the scalar ones, is left; the others are decided by
        scan.at_end itself. Returns which of ``rows`` stopped at an instant."""
        k = len(code.atom_ops)
        with np.errstate(all="ignore"):
            F = self.dense_coefficients(code, t[cols], y[:, cols], y_new[:, cols], K[:, :, cols], h[cols], p[:, cols])
            t_end = t_new[cols]
            t_ext = t_end + 1e3 * _EPS * np.maximum(1.0, np.abs(t_end))
            local = np.arange(len(cols))
            y_ext = self.dense(F, t[cols], h[cols], y[:, cols], local, t_ext)
            g_ext = code.atoms(t_ext, y_ext, p[:, cols])
            clear = np.abs(g_ext) > 1e-12 * np.maximum(1.0, code.scales(t_ext, y_ext, p[:, cols]))
            same = _tracked(g_ext, self.scan_setup(code)[0]) == self.mask[:k, rows]
            doubt = np.flatnonzero(~(clear & same).all(axis=0))
        stopped = np.zeros(len(rows), dtype=bool)
        found = []
        weights = [1 << a for a in range(k)]
        for q in doubt.tolist():
            i = int(rows[q])
            run = self.runs[i]
            run.modes = self.mode_list[g]
            scalar = run.code()
            state_at = on_floats(float(t[cols[q]]), float(h[cols[q]]), y[:, cols[q]].tolist(), F[:, :, q])
            mask = sum(w for w, b in zip(weights, self.mask[:k, i].tolist()) if b)
            with np.errstate(all="ignore"):
                decision = at_end(
                    run, scalar, state_at, float(t[cols[q]]), float(t_end[q]), mask, self.options.rtol, self.options.atol
                )
            if decision is not None:
                found.append((q, decision))
        if found:
            stopped[[q for q, _ in found]] = True
            self.settle_decisions(rows, g, k, found)
        return stopped

    def integration_failure(self, i: int, too_small: bool, t: float, t_new: float) -> None:
        run = self.runs[i]
        g = int(self.mode_ids[i])
        run.modes = self.mode_list[g]
        if too_small:
            stop = messages.integration_failure(messages.STEP_TOO_SMALL, t, run.mode_text())
        else:
            stop = messages.not_finite(t, t_new, run.mode_text(), run.state_text(self.Y[:, i]))
        self.finish(i, stop.status, stop.message, t, self.Y[:, i], g)

    # ------------------------------------------------------------ events

    def scan_interior(self, code, rows, cols, t, t_new, y, y_new, K, h, p, ymag, mask, g_old, g_new, r_old, r_new) -> np.ndarray:
        """The single run's look at a step whose ends show no crossing, for many runs: a first look
        at the atoms at the step's inner instants on the cubic Hermite interpolant of its ends
        (``first_look``, and ``instants.turns`` with the rates at the ends); the runs where it
        finds anything are decided by ``scan.first_instant`` on the step's dense output
        (``delegate``). Returns which of ``rows`` stopped at an instant.

        ``cols``: the columns of these runs in the step's arrays (``t``, ``y``, ``y_new``, ``h``,
        ``p``, the stages ``K``; ``ymag``: max(|y|, |y_new|)); ``t_new``: their step's end;
        ``mask``, ``g_old``, ``g_new``, ``r_old``, ``r_new``: per run, the atoms' tracked signs,
        values and rates at the step's ends."""
        handled = np.zeros(len(rows), dtype=bool)
        t_old, hq = t[cols], h[cols]
        times = t_old + _FRACTIONS * hq  # (instants, runs), as t_old + f * h
        look, inner = self.first_look(code, cols, times, y, y_new, K, h, p, ymag, mask, g_old, g_new)
        if any(code.rate_ok):
            rest = np.flatnonzero(~look)
            if len(rest):
                look[rest] = self.turns(code, g_old[:, rest], inner[:, :, rest], g_new[:, rest], r_old[:, rest], r_new[:, rest])
        s_ = np.flatnonzero(look)
        if not len(s_):
            return handled
        cs = cols[s_]
        handled[s_] = self.delegate(
            code,
            rows[s_],
            t_old[s_],
            t_new[s_],
            y[:, cs],
            y_new[:, cs],
            K[:, :, cs],
            hq[s_],
            p[:, cs],
            mask[:, s_],
            mask[:, s_],
            _ends(g_old[:, s_], r_old[:, s_], g_new[:, s_], r_new[:, s_]),
        )
        return handled

    def inner_atoms(self, code, cols, times, y, y_new, K, h, p) -> np.ndarray:
        """The atoms at the inner instants ``times`` (instants, runs) of the steps ``cols`` on the
        cubic Hermite interpolant of their ends: (atoms, instants, runs), the single run's first look."""
        reads = self.scan_setup(code)[1]
        with np.errstate(all="ignore"):
            yi = self.hermite(reads, cols, y, y_new, K, h[cols])  # (reads, instants, runs)
            flat = yi.transpose(1, 0, 2).reshape(len(reads), len(_INTERIOR) * len(cols))
            Y = [None] * self.n
            for row, j in enumerate(reads):
                Y[j] = flat[row]
            P = np.tile(p[:, cols], len(_INTERIOR)) if p.shape[0] else p
            return code.atoms(times.reshape(-1), Y, P).reshape(len(code.atom_ops), len(_INTERIOR), len(cols))

    @staticmethod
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

    def first_look(self, code, cols, times, y, y_new, K, h, p, ymag, mask, g_old, g_new) -> np.ndarray:
        """scan_interior's first look, on the cubic Hermite interpolant: which runs it looks at
        again on the exact dense output. ``times``: the inner instants (instants, runs).

        Only the variables the atoms read are interpolated, at the four instants in one array
        (the same element-wise operations as one instant at a time, so the same values), and the
        atoms are evaluated once over all of them. A sign change at an inner instant counts only
        where the whole interpolated state is finite there; that holds everywhere when the step's
        values and h times its slopes are at most _FINITE_BOUND in magnitude (the interpolant's
        weights are at most 1), checked over the whole block first; otherwise it is computed."""
        m = len(cols)
        codes, reads, track = self.scan_setup(code)
        with np.errstate(all="ignore"):
            hq = h[cols]
            yi = self.hermite(reads, cols, y, y_new, K, hq)  # (reads, instants, runs)
            rows = yi.transpose(1, 0, 2).reshape(len(reads), len(_INTERIOR) * len(cols))  # per variable, instant after instant
            Y = [None] * self.n
            for row, j in enumerate(reads):
                Y[j] = rows[row]
            P = np.tile(p[:, cols], len(_INTERIOR)) if p.shape[0] else p
            inner = code.atoms(times.reshape(-1), Y, P).reshape(len(codes), len(_INTERIOR), m)  # (atoms, instants, runs)
            if np.isfinite(inner.sum() + g_old.sum() + g_new.sum()):
                look = np.zeros(m, dtype=bool)  # every value is finite
            else:
                look = ~(np.isfinite(inner).all(axis=(0, 1)) & np.isfinite(g_old).all(axis=0) & np.isfinite(g_new).all(axis=0))
            changed = (track(inner) != mask[:, None, :]).any(axis=0)  # (instants, runs)
            slopes = K[0::_NS]  # f_old, f_new
            bound = float(ymag.max()) + float(h.max()) * (abs(float(slopes.max())) + abs(float(slopes.min())))
            if not bound <= _FINITE_BOUND:
                changed &= np.isfinite(self.hermite(range(self.n), cols, y, y_new, K, hq)).all(axis=1)
            look |= changed.any(axis=0)
            closest = np.abs(inner).min(axis=1)
            look |= (closest < np.minimum(np.abs(g_old), np.abs(g_new))).any(axis=0)
        return look, inner

    @staticmethod
    def hermite(reads, cols, y, y_new, K, h) -> np.ndarray:
        """The cubic Hermite interpolant of the ends and slopes of the steps ``cols`` at the inner
        instants, for the variables ``reads``: (instants, reads, runs), each value computed as
        y_old * w0 + h f_old * w1 + y_new * w2 + h f_new * w3 (instants.INNER_WEIGHTS)."""
        m = y.shape[1]
        flat = (np.asarray(reads, dtype=np.intp)[:, None] * m + cols).ravel()
        shape = (len(reads), len(cols))
        slopes = K[0::_NS].reshape(2, -1).take(flat, axis=1).reshape((2, *shape))  # f_old, f_new
        w0, w1, w2, w3 = _WEIGHTS
        return (
            y.reshape(-1).take(flat).reshape(shape) * w0
            + (h * slopes[0]) * w1
            + y_new.reshape(-1).take(flat).reshape(shape) * w2
            + (h * slopes[1]) * w3
        )

    def scan_setup(self, code):
        """Per mode vector: the atoms' operator codes (a column), the variables they read, and
        their tracked signs as a function of values shaped (atoms, instants, runs)."""
        setup = self._scan.get(code.modes)
        if setup is None:
            codes = np.array([_OP_CODE.get(op, 3) for op in code.atom_ops])[:, None]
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

            setup = self._scan[code.modes] = (codes, tuple(code.atom_reads), track)
        return setup

    def dense_coefficients(self, code, t_old, y_old, y_new, K, h, p) -> np.ndarray:
        """DOP853's dense output (scipy's _dense_output_impl) for the columns given."""
        m = len(t_old)
        Kx = np.empty((_A_EXTRA.shape[1], self.n, m))
        Kx[: _NS + 1] = K
        for s, (a, c) in enumerate(zip(_A_EXTRA, _C_EXTRA), start=_NS + 1):
            dy = _combine(a[:s], Kx[:s]) * h
            Kx[s] = code.rhs(t_old + c * h, y_old + dy, p)
        F = np.empty((7, self.n, m))
        f_old = Kx[0]
        f_new = Kx[_NS]
        delta = y_new - y_old
        F[0] = delta
        F[1] = h * f_old - delta
        F[2] = 2 * delta - h * (f_new + f_old)
        F[3:] = h * _combine(_D, Kx)
        return F

    def dense(self, F, t_old, h, y_old, cols, times) -> np.ndarray:
        """The dense output of column ``cols[q]`` at ``times[q]``: (n, len(cols))."""
        x = (times - t_old[cols]) / h[cols]
        y = np.zeros((self.n, len(cols)))
        Fc = F[:, :, cols]
        for i, f in enumerate(Fc[::-1]):
            y += f
            if i % 2 == 0:
                y *= x
            else:
                y *= 1 - x
        return y + y_old[:, cols]

    def locate(self, code, F, t_old, h, y_old, p, cols, atoms, codes, before, t_end=None) -> np.ndarray:
        """The engine's ``locate`` (Anderson-Bjorck regula falsi on the dense output), for all pairs
        at once, in (t_old, t_end] (default: the step's end)."""
        npairs = len(cols)
        lo = t_old[cols].copy()
        hi = t_old[cols] + h[cols] if t_end is None else t_end[cols].copy()
        pcols = p[:, cols]
        arange = np.arange(npairs)

        def g(times, which):
            ys = self.dense(F, t_old, h, y_old, cols[which], times)
            return code.atoms(times, ys, pcols[:, which])[atoms[which], np.arange(len(which))]

        g_lo = g(lo, arange)
        g_hi = g(hi, arange)
        side = np.zeros(npairs, dtype=np.int8)  # -1: lo moved last, 1: hi moved last
        mark = hi - lo
        since = np.zeros(npairs, dtype=np.int64)
        eps = np.finfo(float).eps
        for _ in range(200):
            tol_all = 8 * eps * np.maximum(1.0, np.abs(hi))
            active = np.flatnonzero(hi - lo > tol_all)
            if not len(active):
                break
            la, ha, gl, gh, sa = lo[active], hi[active], g_lo[active], g_hi[active], side[active]
            tol = tol_all[active]
            width = ha - la
            check = since[active] == 3
            stalled = check & (width > 0.5 * mark[active])
            mark[active] = np.where(check, width, mark[active])
            since[active] = np.where(check, 0, since[active]) + 1
            ok = ~stalled & (gh != gl) & np.isfinite(gl) & np.isfinite(gh)
            secant = ha - gh * width / np.where(ok, gh - gl, 1.0)
            ok &= np.isfinite(secant)
            mid = np.where(ok, np.minimum(np.maximum(secant, la + 0.5 * tol), ha - 0.5 * tol), 0.5 * (la + ha))
            gm = g(mid, active)
            same = _tracked(gm, codes[active]) == before[active]
            lo[active] = np.where(same, mid, la)
            hi[active] = np.where(same, ha, mid)
            # Anderson-Bjorck: an end kept twice in a row has its value scaled by 1 - g_mid / g_moved
            m_lo = 1.0 - gm / np.where(gl != 0.0, gl, np.nan)
            m_hi = 1.0 - gm / np.where(gh != 0.0, gh, np.nan)
            m_lo = np.where((m_lo > 0.0) & (m_lo < 1.0), m_lo, 0.5)
            m_hi = np.where((m_hi > 0.0) & (m_hi < 1.0), m_hi, 0.5)
            g_lo[active] = np.where(same, gm, np.where(sa == 1, gl * m_hi, gl))
            g_hi[active] = np.where(same, np.where(sa == -1, gh * m_lo, gh), gm)
            side[active] = np.where(same, -1, 1)
        return hi

    # ------------------------------------------------------------ the result

    def result(self, initial: np.ndarray, params: np.ndarray) -> EnsembleResult:
        sim = self.sim
        final = np.empty((self.m, self.n))
        times = np.empty(self.m)
        modes = []
        final[:] = self.final_y.T
        times[:] = self.final_t
        for i in range(self.m):
            vector = self.mode_list[self.mode_ids[i]]
            modes.append(tuple(sim.mode_names[a][mi] for a, mi in enumerate(vector)))
        return EnsembleResult(
            variables=tuple(v.name for v in sim.system.variables),
            parameters=tuple(sim.codegen.param_names),
            automata=sim.automata,
            initial=initial,
            params=params,
            time=times,
            final=final,
            modes=tuple(modes),
            status=tuple(s if s is not None else Status.COMPLETED for s in self.status),
            messages=tuple(self.messages),
            events=tuple(tuple(run.events) for run in self.runs),
            initial_modes=tuple(sim.mode_names[a][m] for a, m in enumerate(sim.initial_modes)),
            uncertain=tuple(tuple(run.uncertain) for run in self.runs),
        )


def _per_run(sim: Simulator, initial: np.ndarray, params: np.ndarray, options: SimOptions, until: float) -> EnsembleResult:
    """The fallback for methods other than DOP853: the single-run simulator on each trajectory."""
    var_names = [v.name for v in sim.system.variables]
    param_names = sim.codegen.param_names
    opts = replace(options, dt=0.0)
    runs = [
        sim.run(dict(zip(var_names, initial[i].tolist())), dict(zip(param_names, params[i].tolist())), opts, until=until)
        for i in range(len(initial))
    ]
    return EnsembleResult(
        variables=tuple(var_names),
        parameters=tuple(param_names),
        automata=sim.automata,
        initial=initial,
        params=params,
        time=np.array([r.time for r in runs]),
        final=np.array([[r.values[v] for v in var_names] for r in runs]).reshape(len(runs), len(var_names)),
        modes=tuple(tuple(r.modes[a] for a in sim.automata) for r in runs),
        status=tuple(r.status for r in runs),
        messages=tuple(r.message for r in runs),
        events=tuple(r.events for r in runs),
        initial_modes=tuple(sim.mode_names[a][m] for a, m in enumerate(sim.initial_modes)),
        uncertain=tuple(r.uncertain for r in runs),
    )


def simulate_ensemble(
    sim: Simulator,
    initial: np.ndarray,
    params: np.ndarray,
    options: SimOptions,
    until: float,
    vcg: VectorCodeGenerator | None = None,
) -> EnsembleResult:
    """Simulate trajectory i from ``initial[i]`` (variables in declaration order) with ``params[i]``."""
    initial = np.asarray(initial, dtype=float).reshape(len(initial), len(sim.system.variables))
    params = np.asarray(params, dtype=float).reshape(len(initial), len(sim.codegen.param_names))
    if options.method != "DOP853" or not len(sim.system.variables) or not len(initial):
        return _per_run(sim, initial, params, options, until)
    if vcg is None:  # the vectorized code of a simulator is generated once, kept with it
        vcg = sim.__dict__.get("_vector_code") or VectorCodeGenerator(sim.codegen)
        sim._vector_code = vcg
    lock = _Lockstep(sim, vcg, initial, params, options, until)
    lock.execute()
    return lock.result(initial, params)


# ---------------------------------------------------------------- processes


def _worker(args) -> EnsembleResult:
    system, initial, params, options, until = args
    return simulate_ensemble(Simulator(system), initial, params, options, until)


def simulate_parallel(
    sim: Simulator, initial: np.ndarray, params: np.ndarray, options: SimOptions, until: float, jobs: int
) -> EnsembleResult:
    """Split the ensemble into ``jobs`` contiguous chunks, each simulated in lockstep by its own process."""
    m = len(initial)
    jobs = max(1, min(jobs, m, os.cpu_count() or 1))
    if jobs == 1:
        return simulate_ensemble(sim, initial, params, options, until)
    bounds = np.linspace(0, m, jobs + 1).astype(int)
    chunks = [(sim.system, initial[a:b], params[a:b], options, until) for a, b in zip(bounds[:-1], bounds[1:])]
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        parts = list(pool.map(_worker, chunks))
    return concatenate(parts)


def concatenate(parts: list[EnsembleResult]) -> EnsembleResult:
    first = parts[0]
    return EnsembleResult(
        variables=first.variables,
        parameters=first.parameters,
        automata=first.automata,
        initial=np.concatenate([r.initial for r in parts]),
        params=np.concatenate([r.params for r in parts]),
        time=np.concatenate([r.time for r in parts]),
        final=np.concatenate([r.final for r in parts]),
        modes=sum((r.modes for r in parts), ()),
        status=sum((r.status for r in parts), ()),
        messages=sum((r.messages for r in parts), ()),
        events=sum((r.events for r in parts), ()),
        initial_modes=first.initial_modes,
        uncertain=sum((r.uncertain for r in parts), ()),
    )


def sample_initial(system, n: int, seed: int | None) -> tuple[np.ndarray, np.ndarray]:
    """N initial states and parameter values drawn uniformly from the declared ranges (``in [a, b]``);
    a variable or parameter without a range keeps its nominal value. Variables are drawn first,
    in declaration order, then parameters."""
    rng = np.random.default_rng(seed)
    variables = system.variables
    initial = np.empty((n, len(variables)))
    for v in variables:
        if v.initial_set is None:
            initial[:, v.index] = v.nominal.value
        else:
            initial[:, v.index] = rng.uniform(v.initial_set.low.value, v.initial_set.high.value, n)
    params = np.empty((n, len(system.parameters)))
    for j, p in enumerate(system.parameters.values()):
        if p.range is None:
            params[:, j] = p.nominal.value
        else:
            params[:, j] = rng.uniform(p.range.low.value, p.range.high.value, n)
    return initial, params


__all__ = ["EnsembleResult", "concatenate", "sample_initial", "simulate_ensemble", "simulate_parallel"]
