"""Ensembles: many initial states and parameter values simulated in lockstep.

Every live trajectory advances by one DOP853 step per round, each with its own time and step
size; the arithmetic is scipy's DOP853 (the single-run simulator's default method) written
over arrays (``dop853``): the same tableau, error norm, step-size control and initial step, so
each trajectory follows the steps its single run would take. Trajectories in the same
combination of modes are evaluated by one vectorized call (``vcode``).

Events follow the rules of an instant, as in the single run, and mostly by the same code:

- after each step the tracked sign and the rate of every atom are compared with the previous
  ones, and the single run's first look (``firstlook``) is computed over arrays (``look``);
- a step in which some atom may turn towards 0 (a window, a touch, a point of a guard inside the
  step), or whose first look finds anything, is decided run by run by ``scan.first_instant`` on
  the step's dense output, computed here over arrays (``handover``);
- a step in which atoms only cross is decided for all its runs at once by the crossing rule
  (``crossing.first_crossings``) with the ensemble as a batch of arrays (``crossings``);
- the runs that stop at an instant go through the zero-time chain (``chain.settle``) with the
  ensemble as a batch of arrays (``batch``): resets, Zeno, invariants, the loop head; runs in
  the same mode vector and the same step of their chain share one vectorized call.

Steps are taken over blocks of at most ``CHUNK`` runs, which keeps the stages in cache. Only
DOP853 is vectorized; other methods run the single-run simulator per trajectory.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ...parallel import Executor
from .. import chain, messages
from ..crossing import first_crossings
from ..engine import Simulator
from ..options import SimOptions
from ..result import Status
from ..run_state import RunState
from . import dop853
from .batch import Chain, Part
from .crossings import Crossings, tracked
from .handover import OneRun
from .look import FRACTIONS, FirstLook, ends, turns
from .results import EnsembleResult, concatenate, per_run, sample_initial, sample_starts
from .vcode import VectorCodeGenerator

# runs per vectorized step: the stages of a step over more runs than this leave the processor's
# caches and the step gets slower per run, not faster
CHUNK = 1024


class _Lockstep:
    """One ensemble run: arrays over trajectories (columns), and a ``RunState`` per trajectory
    for what is said run by run (events, Zeno, uncertain instants, messages)."""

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
        self.var_names = [v.name for v in sim.system.variables]
        param_names = sim.codegen.param_names
        self.P = np.ascontiguousarray(params.T, dtype=float)  # (p, m)
        shared_codes: dict[tuple, dict] = {}
        self.runs: list[RunState] = []
        for i in range(m):
            run = RunState(
                sim,
                dict(zip(self.var_names, initial[i].tolist())),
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
        self.final_t = np.zeros(m)
        self.final_y = self.Y.copy()
        self.flag_patterns: dict = {}  # per mode vector: instants.crossing_flags per pattern of hits (crossings)
        self.look = FirstLook(n)
        self.chain = Chain(self)  # the ensemble as a batch of arrays, for the rules of chain
        self.one_run = OneRun(self)  # the rules of one run, run by run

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
                self.H[sel] = dop853.initial_step(code, t, y, p, f0, self.until, self.rtol, self.atol)
                self.set_mask(code, sel, code.atoms(t, y, p), code.rates(t, y, p))

    def set_mask(self, code, sel: np.ndarray, g: np.ndarray, r: np.ndarray) -> None:
        k = len(code.atom_ops)
        if k > self.mask.shape[0]:
            self.mask = _grown(self.mask, k)
            self.G = _grown(self.G, k)
            self.R = _grown(self.R, k)
        if k:
            self.mask[:k, sel] = tracked(g, self.look.setup(code)[0])
            self.G[:k, sel] = g
            self.R[:k, sel] = r

    def integration_failure(self, i: int, too_small: bool, t: float, t_new: float) -> None:
        run = self.runs[i]
        g = int(self.mode_ids[i])
        run.modes = self.mode_list[g]
        if too_small:
            stop = messages.integration_failure(messages.STEP_TOO_SMALL, t, run.mode_text())
        else:
            stop = messages.not_finite(t, t_new, run.mode_text(), run.state_text(self.Y[:, i]))
        self.finish(i, stop.status, stop.message, t, self.Y[:, i], g)

    # ------------------------------------------------------------ the run

    def execute(self, progress: Callable[[int], None] | None = None) -> None:
        """Every run to its end; ``progress``, when given, is told the runs done so far."""
        rows = np.arange(self.m)
        start = self.mode_id(self.sim.initial_modes)
        no_flags = np.zeros((len(self.vcg.code(self.mode_list[start]).atom_ops), self.m), dtype=bool)
        chain.settle(self.chain, self.chain.standing(rows, np.zeros(self.m), self.Y.copy(), start, (no_flags, no_flags)))
        while True:
            idx = np.flatnonzero(self.live)
            if progress is not None:
                progress(self.m - len(idx))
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
        t, y, p = self.T[sel], self.Y[:, sel], self.P[:, sel]
        step = dop853.attempt(code, t, y, p, self.H[sel], self.rejected[sel], self.F[:, sel], self.until, self.rtol, self.atol)
        self.H[sel] = step.h_next
        self.rejected[sel] = ~step.accept
        for j in np.flatnonzero(step.too_small | step.bad).tolist():
            self.integration_failure(int(sel[j]), bool(step.too_small[j]), float(t[j]), float(step.t_new[j]))
        acc = self.within_step_limit(g, sel, np.flatnonzero(step.accept))
        if len(acc):
            _Block(self, code, g, sel, y, p, step, acc).advance()

    def within_step_limit(self, g: int, sel: np.ndarray, acc: np.ndarray) -> np.ndarray:
        """The accepted steps ``acc`` (positions in ``sel``) of runs still within ``max_steps``;
        the others end."""
        rows = sel[acc]
        self.steps[rows] += 1
        over = self.steps[rows] > self.options.max_steps
        for i in rows[over].tolist():
            run = self.runs[i]
            run.modes = self.mode_list[g]
            stop = messages.too_many_steps(self.options.max_steps, self.T[i], run.mode_text())
            self.finish(i, stop.status, stop.message, self.T[i], self.Y[:, i], g)
        return acc[~over] if over.any() else acc

    # ------------------------------------------------------------ the result

    def result(self, initial: np.ndarray, params: np.ndarray) -> EnsembleResult:
        sim = self.sim
        modes = [tuple(sim.mode_names[a][mi] for a, mi in enumerate(self.mode_list[self.mode_ids[i]])) for i in range(self.m)]
        return EnsembleResult(
            variables=tuple(self.var_names),
            parameters=tuple(sim.codegen.param_names),
            automata=sim.automata,
            initial=initial,
            params=params,
            time=self.final_t.copy(),
            final=np.ascontiguousarray(self.final_y.T),
            modes=tuple(modes),
            status=tuple(s if s is not None else Status.COMPLETED for s in self.status),
            messages=tuple(self.messages),
            events=tuple(tuple(run.events) for run in self.runs),
            initial_modes=tuple(sim.mode_names[a][m] for a, m in enumerate(sim.initial_modes)),
            uncertain=tuple(tuple(run.uncertain) for run in self.runs),
        )


def _grown(a: np.ndarray, k: int) -> np.ndarray:
    """``a`` (rows: atoms) with ``k`` rows, the new ones zero."""
    out = np.zeros((k, a.shape[1]), dtype=a.dtype)
    out[: a.shape[0]] = a
    return out


class _Block:
    """The accepted steps of one block of runs in mode vector ``g``: what happened inside them.
    ``sel``: the block's runs; ``y``, ``p``: their states at the steps' starts and parameters;
    ``step``: the dop853.Attempt; ``acc``: the positions (columns) of the accepted steps."""

    def __init__(self, lock: _Lockstep, code, g: int, sel, y, p, step, acc):
        self.lock, self.code, self.g = lock, code, g
        self.y, self.p, self.step, self.acc = y, p, step, acc
        self.rows = sel[acc]

    def columns(self, cols: np.ndarray) -> tuple:
        """The steps' arrays at the columns ``cols``: t, t_new, y, y_new, K, h, p."""
        s = self.step
        return s.t[cols], s.t_new[cols], self.y[:, cols], s.y_new[:, cols], s.K[:, :, cols], s.h[cols], self.p[:, cols]

    def advance(self) -> None:
        """The accepted runs move to their steps' ends; those whose steps held an instant settle
        there; those at the end time finish (the look a hair past it first)."""
        lock, code, step, acc, rows = self.lock, self.code, self.step, self.acc, self.rows
        t_acc, y_acc = step.t_new[acc], step.y_new[:, acc]
        k = len(code.atom_ops)
        crossed = np.zeros(len(rows), dtype=bool)
        if k:
            with np.errstate(all="ignore"):
                gv = code.atoms(t_acc, y_acc, self.p[:, acc])
                rv = code.rates(t_acc, y_acc, self.p[:, acc])
            self.old = (lock.mask[:k, rows], lock.G[:k, rows], lock.R[:k, rows])
            self.new = (tracked(gv, lock.look.setup(code)[0]), gv, rv)
            crossed = (self.new[0] != self.old[0]).any(axis=0)
            lock.mask[:k, rows], lock.G[:k, rows], lock.R[:k, rows] = self.new
        # advance everyone accepted; those that stop inside their step are moved back below
        lock.T[rows] = t_acc
        lock.Y[:, rows] = y_acc
        lock.F[:, rows] = step.K[dop853.NS][:, acc]
        finished = t_acc >= lock.until
        if crossed.any():
            c = np.flatnonzero(crossed)
            finished[c[self.crossings(c)]] = False
        if k:
            # the ends agree: a guard may still have held in between, or an atom touched 0
            quiet = np.flatnonzero(~crossed & (step.h[acc] > 0))
            if len(quiet):
                finished[quiet[self.interior(quiet)]] = False
        self.finish(finished & lock.live[rows])

    def crossings(self, c: np.ndarray) -> np.ndarray:
        """The accepted steps ``c`` (positions among the accepted) whose atoms changed: where an
        atom may turn towards 0 inside, run by run by scan.first_instant; elsewhere all at once by
        the crossing rule. Returns which stopped at an instant."""
        code, lock = self.code, self.lock
        (old_mask, g_old, r_old), (new_mask, gv, rv) = self.old, self.new
        cols = self.acc[c]
        if any(code.rate_ok):
            s = self.step
            times = s.t[cols] + FRACTIONS * s.h[cols]
            inner = lock.look.inner_atoms(code, cols, times, self.y, s.y_new, s.K, s.h, self.p)
            scan = turns(code, g_old[:, c], inner, gv[:, c], r_old[:, c], rv[:, c])
        else:
            scan = np.zeros(len(c), dtype=bool)
        handled = np.zeros(len(c), dtype=bool)
        plain, turning = np.flatnonzero(~scan), np.flatnonzero(scan)
        if len(plain):
            handled[plain] = self.plain_crossings(c[plain], old_mask[:, c[plain]], new_mask[:, c[plain]])
        if len(turning):
            cs = c[turning]
            handled[turning] = self.delegate(
                cs, old_mask[:, cs], new_mask[:, cs], ends(g_old[:, cs], r_old[:, cs], gv[:, cs], rv[:, cs])
            )
        return handled

    def plain_crossings(self, c: np.ndarray, old_mask, new_mask) -> np.ndarray:
        """The crossing rule (crossing.first_crossings) for the accepted steps ``c``, over arrays;
        the accuracy rule for what it decides; the zero-time chain for the runs it leaves."""
        code, lock, g = self.code, self.lock, self.g
        t, _, y, y_new, K, h, p = self.columns(self.acc[c])
        rows = self.rows[c]
        with np.errstate(all="ignore"):
            F = dop853.dense_coefficients(code, t, y, y_new, K, h, p)
        batch = Crossings(lock, code, t, h, y, p, F, old_mask, new_mask)
        handled = np.zeros(len(c), dtype=bool)
        for decided in first_crossings(batch):
            handled[decided.positions] = True
            keep = ~lock.one_run.refine_crossings(code, g, rows, decided, batch)
            if keep.any():
                HF, FV, HFa, FVa = (f[:, keep] for f in decided.flags)
                at = (HFa, FVa) if decided.need[keep].any() else None
                standing = lock.chain.standing(
                    rows[decided.positions[keep]], decided.t[keep], decided.y[:, keep], g, (HF, FV), at
                )
                chain.settle(lock.chain, standing)
        return handled

    def delegate(self, c: np.ndarray, old_mask, new_mask, ends_of) -> np.ndarray:
        """scan.first_instant, run by run, for the accepted steps ``c``."""
        t, t_new, y, y_new, K, h, p = self.columns(self.acc[c])
        with np.errstate(all="ignore"):
            F = dop853.dense_coefficients(self.code, t, y, y_new, K, h, p)
        return self.lock.one_run.delegate(self.code, self.g, self.rows[c], t, t_new, y, h, F, old_mask, new_mask, ends_of)

    def interior(self, quiet: np.ndarray) -> np.ndarray:
        """The single run's look at steps whose ends show no crossing (positions ``quiet`` among
        the accepted): the first look on the Hermite interpolant of their ends (look.first_look,
        and look.turns with the rates at the ends); the runs where it finds anything are decided
        by scan.first_instant. Returns which stopped at an instant."""
        code, lock = self.code, self.lock
        (mask, g_old, r_old), (_, g_new, r_new) = self.old, self.new
        mask, g_old, r_old, g_new, r_new = mask[:, quiet], g_old[:, quiet], r_old[:, quiet], g_new[:, quiet], r_new[:, quiet]
        cols, s = self.acc[quiet], self.step
        times = s.t[cols] + FRACTIONS * s.h[cols]  # (instants, runs), as t_old + f * h
        look, inner = lock.look.first_look(code, cols, times, self.y, s.y_new, s.K, s.h, self.p, s.ymag, mask, g_old, g_new)
        if any(code.rate_ok):
            rest = np.flatnonzero(~look)
            if len(rest):
                look[rest] = turns(code, g_old[:, rest], inner[:, :, rest], g_new[:, rest], r_old[:, rest], r_new[:, rest])
        handled = np.zeros(len(quiet), dtype=bool)
        s_ = np.flatnonzero(look)
        if len(s_):
            handled[s_] = self.delegate(
                quiet[s_], mask[:, s_], mask[:, s_], ends(g_old[:, s_], r_old[:, s_], g_new[:, s_], r_new[:, s_])
            )
        return handled

    def finish(self, done_at: np.ndarray) -> None:
        """The runs whose steps reached the end time: the look a hair past it (scan.at_end), then
        the loop head."""
        lock, rows = self.lock, self.rows
        if len(self.code.atom_ops) and done_at.any():
            at = np.flatnonzero(done_at)
            t, t_new, y, y_new, K, h, p = self.columns(self.acc[at])
            done_at[at[lock.one_run.at_end(self.code, self.g, rows[at], t, t_new, y, y_new, K, h, p)]] = False
        done = rows[done_at]
        if len(done):
            lock.live[done] = False
            none = np.zeros((0, len(done)), dtype=bool)
            chain.loop_head(lock.chain, Part(done, lock.T[done], lock.Y[:, done], self.g, self.g, none), jumped=False)


def simulate_ensemble(
    sim: Simulator,
    initial: np.ndarray,
    params: np.ndarray,
    options: SimOptions,
    until: float,
    vcg: VectorCodeGenerator | None = None,
    progress: Callable[[int], None] | None = None,
    starts: tuple[tuple[str, ...], ...] = (),
) -> EnsembleResult:
    """Simulate trajectory i from ``initial[i]`` (variables in declaration order) with ``params[i]``
    (in the combination of initial modes ``starts[i]``, when given: SimOptions.start_modes);
    ``progress``, when given, is told the runs done so far."""
    initial = np.asarray(initial, dtype=float).reshape(len(initial), len(sim.system.variables))
    params = np.asarray(params, dtype=float).reshape(len(initial), len(sim.codegen.param_names))
    if options.inputs and not options.random_inputs:  # the inputs fixed to other signals: that system's simulator
        sim, options = sim.for_inputs(options.inputs), replace(options, inputs=())
    lockstep = (
        options.method == "DOP853"
        and (options.may == "earliest" or not sim.system.may_jumps)
        and not options.random_inputs
        and len(sim._initial_vectors) == 1  # (several initial modes: each run's start modes, Simulator.start_modes)
        and not starts
    )
    if not lockstep or not len(sim.system.variables) or not len(initial):
        # (another method; or may-jumps under a policy that is not earliest: a run of derived
        # systems each, sim/may.py)
        return per_run(sim, initial, params, options, until, progress, starts)
    if vcg is None:  # the vectorized code of a simulator is generated once, kept with it
        vcg = sim.__dict__.get("_vector_code") or VectorCodeGenerator(sim.codegen)
        sim._vector_code = vcg
    lock = _Lockstep(sim, vcg, initial, params, options, until)
    lock.execute(progress)
    return lock.result(initial, params)


# ---------------------------------------------------------------- workers

# Fewer runs than this per chunk are simulated in this process. A worker pays its start, the
# generation of its code and the transfer of its results (about 0.2 ms a run, as much as a
# tenth of the run itself) before it saves anything; measured side by side (bench/overheads.py,
# bench/OVERHEADS.md), two processes were slower than one for the ideal parking at every size up
# to 20,000 runs on the shared 2-core machine, and at 5,000 runs on a quieter one (3.25 s
# against 2.3 s, issue 15), whose figures put the break-even near 9,000 runs a chunk.
MIN_RUNS_PER_CHUNK = 10_000


def _worker(args) -> EnsembleResult:
    system, initial, params, options, until, starts = args
    return simulate_ensemble(Simulator(system), initial, params, options, until, starts=starts)


def chunk_count(runs: int, workers: int) -> int:
    """How many contiguous chunks an ensemble of ``runs`` is split into over ``workers``: one per
    worker, but none smaller than ``MIN_RUNS_PER_CHUNK`` (one chunk: this process)."""
    return max(1, min(workers, runs // MIN_RUNS_PER_CHUNK))


def simulate_parallel(
    sim: Simulator,
    initial: np.ndarray,
    params: np.ndarray,
    options: SimOptions,
    until: float,
    executor: Executor | None,
    progress: Callable[[int], None] | None = None,
    starts: tuple[tuple[str, ...], ...] = (),
) -> EnsembleResult:
    """Split the ensemble into contiguous chunks (``chunk_count``), each simulated in lockstep by a
    worker of ``executor`` (local processes or a Dask cluster; ``None``: this process), and join
    them in order. The runs do not depend on the split: each run steps on its own. ``progress``,
    when given, is told the runs done so far (with several workers: as each chunk ends)."""
    m = len(initial)
    count = chunk_count(m, executor.workers) if executor is not None else 1
    if executor is None or count == 1:
        return simulate_ensemble(sim, initial, params, options, until, progress=progress, starts=starts)
    bounds = np.linspace(0, m, count + 1).astype(int)
    chunks = [(sim.source, initial[a:b], params[a:b], options, until, starts[a:b]) for a, b in zip(bounds[:-1], bounds[1:])]
    done = [0]

    def note(_index: int, part: EnsembleResult) -> None:
        done[0] += len(part)
        if progress is not None:
            progress(done[0])

    return concatenate(executor.map(_worker, chunks, note))


__all__ = [
    "EnsembleResult",
    "chunk_count",
    "concatenate",
    "sample_initial",
    "sample_starts",
    "simulate_ensemble",
    "simulate_parallel",
]
