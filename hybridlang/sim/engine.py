"""The hybrid simulator: integrate the current modes' flows, locate the first guard crossing on
the dense solution, take the jump (and any zero-time chain that follows), repeat.

Event location: every comparison in a current guard or invariant is an *atom* g = lhs - rhs.
After each integrator step the signs of all atoms are packed into one integer, and the atoms'
rates (their derivatives along the flow) are evaluated; a cheap first look on the cubic Hermite
interpolant of the step's ends decides whether anything can happen inside the step (a sign
change, an atom coming closer to 0, an atom's rate turning towards 0). Where it can, the rules
of ``instants`` find the first instant on the step's dense output: crossings, extrema, touches,
the whole guard at each. Jump times are therefore exact to the integration tolerance.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import replace

import numpy as np
from scipy import integrate

from ..ir.kleene import TRUTH_BY_SIGN, kleene
from ..ir.nodes import Op, System
from . import instants, zeno
from .instants import AT_ZERO as _AT_ZERO
from .instants import INTERIOR as _INTERIOR
from .instants import Values as _Values
from .instants import safe_rates
from .options import SimOptions
from .pycode import CodeGenerator, ModeCode
from .result import Event, Run, Samples, Status
from .zeno import Stop as _Stop

_SOLVERS = {
    "DOP853": integrate.DOP853,
    "RK45": integrate.RK45,
    "RK23": integrate.RK23,
    "Radau": integrate.Radau,
    "BDF": integrate.BDF,
    "LSODA": integrate.LSODA,
}
_EPS = float(np.finfo(float).eps)  # a Python float: the event arithmetic stays on floats
_TOL = 8 * _EPS
_EXPLICIT = {"DOP853", "RK45", "RK23"}
_STIFF_CHECK = 50_000  # from this many steps on, an explicit method's pace is checked
_MAX_WARNINGS = 5


class _Refine(Exception):
    """A crossing was located less accurately than the rules want (instants.refinement): the
    run is simulated again from its start at ``rtol``, ``atol`` (Simulator.run)."""

    def __init__(self, rtol: float, atol: float, t: float):
        super().__init__()
        self.rtol, self.atol, self.t = rtol, atol, t


def _time_tol(t: float) -> float:
    return _TOL * max(1.0, abs(t))


_hermite_weights = instants.hermite_weights
_GRID_WEIGHTS = instants.GRID_WEIGHTS
_INNER_WEIGHTS = instants.INNER_WEIGHTS
_FEW_READS = 8  # up to this many variables read by the atoms, the first look is computed on floats
_INF = math.inf


class _Hermite:
    """The cubic Hermite interpolant of a step's ends and slopes, evaluated like a dense output.

    ``grid()`` gives it at the scanned instants (the step's ends and the inner fractions
    ``_INTERIOR``) with fixed weights; ``_inner_values`` the same numbers for a few variables, on
    floats (the same operations in the same order, so the same values)."""

    __slots__ = ("t0", "h", "y0", "hf0", "y1", "hf1")

    def __init__(self, t0: float, y0, f0, t1: float, y1, f1):
        self.t0, self.h = t0, t1 - t0
        self.y0, self.hf0, self.y1, self.hf1 = y0, self.h * f0, y1, self.h * f1

    def _combine(self, w0, w1, w2, w3):
        return (
            np.multiply.outer(self.y0, w0)
            + np.multiply.outer(self.hf0, w1)
            + np.multiply.outer(self.y1, w2)
            + np.multiply.outer(self.hf1, w3)
        )

    def __call__(self, t):
        return self._combine(*_hermite_weights((np.asarray(t, dtype=float) - self.t0) / self.h))

    def grid(self) -> np.ndarray:
        return self._combine(*_GRID_WEIGHTS)


def _inner_values(reads: tuple[int, ...], h: float, y0: list, f0: list, y1: list, f1: list) -> list[list]:
    """_Hermite(t0, y0, f0, t0 + h, y1, f1).grid() at the inner instants, for the variables
    ``reads`` (the others as in y1), from the ends as floats: the same operations in the same
    order as the interpolant's numpy evaluation, so the same values."""
    ends = [(j, y0[j], h * f0[j], y1[j], h * f1[j]) for j in reads]
    out = []
    for w0, w1, w2, w3 in _INNER_WEIGHTS:
        values = _Values(y1)
        for j, a, b, c, d in ends:
            values[j] = a * w0 + b * w1 + c * w2 + d * w3
        out.append(values)
    return out


def _dips(g):
    """Per atom (column of g, rows the instants of a step), its closest inner instant, and the
    atoms that come closer to 0 there than at both ends."""
    absolute = np.abs(g)
    inner = np.argmin(absolute[1:-1], axis=0) + 1
    closest = absolute[inner, np.arange(g.shape[1])]
    return inner, np.flatnonzero((closest < absolute[0]) & (closest < absolute[-1]))


def _closest_approach(f, lo: float, hi: float) -> tuple[float, float]:
    """Golden-section search for the minimum of f on [lo, hi] (f unimodal there)."""
    ratio = (math.sqrt(5) - 1) / 2
    a, b = lo, hi
    c, d = b - ratio * (b - a), a + ratio * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(60):
        if b - a <= _time_tol(b):
            break
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - ratio * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + ratio * (b - a)
            fd = f(d)
    return (c, fc) if fc < fd else (d, fd)


class Simulator:
    """Runs one system; the generated code of each visited combination of modes is cached."""

    def __init__(self, system: System):
        self.system = system
        self.codegen = CodeGenerator(system)
        self.automata = tuple(a.name for a in system.automata)
        self.mode_names = tuple(a.mode_names for a in system.automata)
        self.initial_modes = tuple(a.mode_names.index(a.initial) for a in system.automata)
        self._side_groups: dict[tuple[int, ...], tuple[int, ...]] = {}
        self._inert: dict[tuple, bool] = {}

    def side_groups(self, modes: tuple[int, ...], exprs: tuple) -> tuple[int, ...]:
        """Per atom of a mode vector, the index of the first atom with the same two sides."""
        groups = self._side_groups.get(modes)
        if groups is None:
            first: dict[tuple, int] = {}
            groups = self._side_groups[modes] = tuple(first.setdefault(_sides(e), k) for k, e in enumerate(exprs))
        return groups

    def crossings_inert(self, modes: tuple[int, ...], mask: int, new_mask: int) -> bool:
        """Whether the atoms that changed from ``mask`` to ``new_mask`` can take no jump and break no
        invariant wherever their crossings lie: at the crossing of each, the guards are false and
        the invariants true (three-valued) given only what instants.crossings' evaluation there
        is sure to see: that atom's own value at its crossing, and the atoms of the same two sides
        (their lhs - rhs is that atom's, of the sign it has at the located instant) where that
        decides them; every other atom unknown. Then instants.crossings would find nothing.

        Holds for the located instants only if each changed atom already shows its new sign on
        the dense output at the step's end (``ends_show_new_signs``), where the location starts, and
        no atom turns towards 0 inside the step (checked by the caller)."""
        key = (modes, mask, new_mask)
        verdict = self._inert.get(key)
        if verdict is None:
            if len(self._inert) > 10_000:
                self._inert.clear()
            verdict = self._inert[key] = self._decide_inert(modes, mask, new_mask)
        return verdict

    def _decide_inert(self, modes: tuple[int, ...], mask: int, new_mask: int) -> bool:
        info = self.codegen.factory(modes)
        exprs = info.atom_exprs
        groups = self.side_groups(modes, exprs)
        changed = mask ^ new_mask
        for k, atom in enumerate(exprs):
            if not changed >> k & 1:
                continue
            sign = _NEW_SIGN[(atom.op, bool(mask >> k & 1))]  # of g_k at its located crossing
            values: dict[int, bool | None] = {}  # by node: the atoms compiled into the conditions are these nodes
            for j, other in enumerate(exprs):
                if groups[j] != groups[k]:
                    continue
                seen = TRUTH_BY_SIGN[other.op][sign]  # evaluated on the state there: g_j is g_k
                if changed >> j & 1 and other.op is not Op.NE:  # a crossing value when its crossing coincides
                    forced = True if other.op is Op.EQ else not (mask >> j & 1)
                    values[id(other)] = forced if j == k or seen == forced else None
                else:
                    values[id(other)] = seen
            # and at the crossing instant itself, where the crossing atoms are 0 (instants.crossings);
            # where each changed atom of the group stands at 0 as it stood before its crossing (it
            # leaves the set where it holds), that is the state the guards were false in before
            if all(
                _AT_ZERO[other.op] == instants.off_boundary_truth(other.op, bool(mask >> j & 1))
                for j, other in enumerate(exprs)
                if groups[j] == groups[k] and changed >> j & 1
            ):
                if any(kleene(g, _by_node(values)) is not False for g in info.guards):
                    return False
                if any(kleene(c, _by_node(values)) is not True for c in info.invariants):
                    return False
                continue
            at_values: dict[int, bool | None] = {}
            for j, other in enumerate(exprs):
                if groups[j] != groups[k]:
                    continue
                seen = TRUTH_BY_SIGN[other.op][sign]
                if changed >> j & 1:
                    at_values[id(other)] = _AT_ZERO[other.op] if j == k or seen == _AT_ZERO[other.op] else None
                else:
                    at_values[id(other)] = seen
            for vals in (values, at_values):
                if any(kleene(g, _by_node(vals)) is not False for g in info.guards):
                    return False
                if any(kleene(c, _by_node(vals)) is not True for c in info.invariants):
                    return False
        return True

    def run(
        self,
        initial: Mapping[str, float],
        params: Mapping[str, float],
        options: SimOptions,
        *,
        until: float,
        scenario: str | None = None,
    ) -> Run:
        """One run. A crossing located less accurately than ``instants.INSTANT_TOL`` (an
        integrated atom crossing with a small slope, as at the start of a narrow window:
        ``instants.refinement``) is not taken: the run is simulated again from its start at the
        tighter tolerances that rule gives (the error that matters is the state's global error,
        carried from every earlier segment, not only the step's), and what that run finds is
        the result. Only runs with such crossings pay; the rule ends at ``instants.FINEST_RTOL``."""
        while True:
            try:
                return _Run(self, initial, params, options, until, scenario).execute()
            except _Refine as again:
                options = replace(options, rtol=again.rtol, atol=again.atol)


class _Run:
    """The state of one simulation while it runs."""

    def __init__(self, sim: Simulator, initial, params, options: SimOptions, until: float, scenario):
        self.sim = sim
        self.system = sim.system
        self.options = options
        self.until = until
        self.scenario = scenario
        self.initial = dict(initial)
        self.params = dict(params)
        self.param_values = tuple(float(params[p]) for p in sim.codegen.param_names)
        self.codes: dict[tuple[int, ...], ModeCode] = {}
        self.events: list[Event] = []
        self.t = 0.0
        self.y = np.array([float(initial[v.name]) for v in self.system.variables], dtype=float)
        self.modes = sim.initial_modes
        dt = options.dt if options.dt is not None else until / 1000.0
        self.grid = np.arange(0.0, until, dt) if dt > 0 and until > 0 else np.zeros(0)
        self.grid_next = 0  # index of the next grid instant to sample
        self.sample_t: list[float] = []
        self.sample_y: list[np.ndarray] = []
        self.sample_modes: list[tuple[int, ...]] = []
        self.jump_times = zeno.JumpTimes()  # chattering and accumulating jump times
        self.steps = 0
        self.warnings: list[str] = []
        self.near_misses: set = set()  # atoms already warned about
        self.uncertain: list[tuple[float, str]] = []  # instants floating point could not decide
        self.boundary: set = set()  # the sides the last zero-time chain left on their boundary (start_mask)
        # a crossing located less accurately than instants.INSTANT_TOL ends the run with _Refine (explicit methods)
        self.refine = options.method in _EXPLICIT

    # ------------------------------------------------------------ helpers

    def code(self) -> ModeCode:
        code = self.codes.get(self.modes)
        if code is None:
            code = self.sim.codegen.mode_code(self.modes, self.param_values)
            self.codes[self.modes] = code
        return code

    def mode_text(self, modes: tuple[int, ...] | None = None) -> str:
        modes = self.modes if modes is None else modes
        return ", ".join(f"{a}.{names[m]}" for a, names, m in zip(self.sim.automata, self.sim.mode_names, modes))

    def state_text(self, y: np.ndarray) -> str:
        return ", ".join(f"{v.name} = {y[v.index]:.6g}" for v in self.system.variables)

    def record(self, t: float, y: np.ndarray) -> None:
        self.sample_t.append(t)
        self.sample_y.append(np.array(y, dtype=float))
        self.sample_modes.append(self.modes)

    def record_grid(self, t_end: float, dense) -> None:
        """Samples of the grid instants in (last sampled, t_end] from the dense output."""
        grid = self.grid
        i = self.grid_next
        j = i
        while j < len(grid) and grid[j] <= t_end:
            j += 1
        if j > i:
            ts = grid[i:j]
            ts = ts[ts > (self.sample_t[-1] if self.sample_t else -1.0)]
            if len(ts):
                ys = dense(ts)
                for k, tk in enumerate(ts):
                    self.record(float(tk), ys[:, k])
            self.grid_next = j

    # ------------------------------------------------------------ the run

    def execute(self) -> Run:
        status, message = Status.COMPLETED, ""
        self.grid_next = 1 if len(self.grid) and self.grid[0] == 0.0 else 0
        self.record(0.0, self.y)
        try:
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # a NaN is found and reported by the run itself
                self.run_loop()
        except _Stop as stop:
            status, message = stop.status, stop.message
        except (ArithmeticError, ValueError) as exc:
            status = Status.NON_FINITE
            message = f"no real value while integrating from t = {self.t:.6g} in {self.mode_text()}: {_describe(exc)}"
        if self.sample_t[-1] != self.t:
            self.record(self.t, self.y)
        return self.result(status, message)

    def run_loop(self) -> None:
        """Settle time 0, then integrate segment after segment; ends by returning or by _Stop."""
        self.settle()
        while True:
            if self.at_rest():
                raise _Stop(Status.AT_REST, f"at rest from t = {self.t:.6g}: every derivative is 0")
            if self.t >= self.until:
                return
            self.integrate_segment()

    def at_rest(self) -> bool:
        code = self.code()
        if code.time_dependent:
            return False
        d = code.rhs(self.t, self.y)
        return all(x == 0.0 for x in d)

    def settle(self, decision: instants.Decision | None = None) -> None:
        """Take every jump enabled at the current instant (a zero-time chain), then check invariants.

        At an event instant (``decision``) the guards are evaluated by the rules of ``instants``:
        with the atoms that cross there at their boundary value and just past it (a guard is
        taken at the first instant it holds, or at the infimum of the times it holds, so strict
        and non-strict comparisons behave alike). Once a jump has changed the flow, those
        quantities stand exactly on their boundary: every atom comparing them is evaluated with
        lhs - rhs = 0 (until a reset changes a variable they read).
        """
        if decision is not None:
            exprs = self.atom_exprs(self.code())
            zeros = {_sides(exprs[i]) for i in decision.boundary}
        else:
            zeros = set()
        count = 0
        while True:
            code = self.code()
            if count == 0:
                if decision is not None:
                    k = instants.first_enabled(code.enabled, self.t, self.y, decision.after, decision.at)
                else:
                    k = code.enabled(self.t, self.y, _no_force(len(code.atom_ops)))
            else:
                k = code.enabled(self.t, self.y, self.boundary_flags(code, zeros))
            if k < 0:
                break
            ref = code.jumps[k]
            new_y = np.array(code.resets[k](self.t, self.y), dtype=float)
            if not np.all(np.isfinite(new_y)):
                raise _Stop(
                    Status.NON_FINITE,
                    f"the jump {ref.jump.automaton}.{ref.jump.source} -> {ref.jump.target} at t = {self.t:.6g} gives a non-finite value: {self.state_text(new_y)}",
                )
            self.record(self.t, self.y)
            source_modes = self.modes
            modes = list(self.modes)
            modes[ref.automaton] = ref.target
            self.modes = tuple(modes)
            self.y = new_y
            automaton = self.sim.automata[ref.automaton]
            self.events.append(
                Event(
                    self.t,
                    automaton,
                    self.sim.mode_names[ref.automaton][source_modes[ref.automaton]],
                    self.sim.mode_names[ref.automaton][ref.target],
                )
            )
            self.record(self.t, self.y)
            if ref.reset_vars:
                changed = {self.system.variables[i].name for i in ref.reset_vars}
                zeros = {z for z in zeros if not (_reads_pair(z) & changed)}
            count += 1
            if count > self.options.max_jumps_per_instant:
                raise zeno.too_many_at_one_instant(self.t, self.options.max_jumps_per_instant, self.mode_text(), self.events)
        if count:
            self.note_jump_instant()
        # the quantities left on their boundary by the chain: the next segment starts with their
        # atoms as the chain saw them, so that one that holds just after the instant (x > 1 from
        # x = 1, rising) is a crossing at the instant (a guard is taken at the infimum of the
        # times it holds), not a value it had all along
        self.boundary = zeros if count else set()
        code = self.code()
        if count == 0:
            if decision is not None:
                bad = instants.first_violated(code.violated, self.t, self.y, decision.after, decision.at)
            else:
                bad = code.violated(self.t, self.y, _no_force(len(code.atom_ops)))
        else:
            bad = code.violated(self.t, self.y, self.boundary_flags(code, zeros))
        if bad >= 0:
            raise _Stop(
                Status.INVARIANT,
                f"invariant {code.invariant_texts[bad]} violated at t = {self.t:.6g} with no jump enabled (modes {self.mode_text()}; state: {self.state_text(self.y)})",
            )

    def atom_exprs(self, code: ModeCode) -> tuple:
        return self.sim.codegen.factory(code.modes).atom_exprs

    def side_groups(self, code: ModeCode) -> tuple:
        return self.sim.side_groups(code.modes, self.atom_exprs(code))

    def note_uncertain(self, t: float, text: str) -> None:
        """Floating point cannot decide what happens at instant t (instants.touch): the run
        goes on with the decision taken, and says so."""
        if len(self.uncertain) < instants.MAX_UNCERTAIN:
            self.uncertain.append((float(t), f"{text} in {self.mode_text()}"))

    def start_mask(self, code: ModeCode) -> int:
        """The atoms' tracked booleans at the start of a segment: from the state, except the atoms
        of quantities the last zero-time chain left on their boundary, which keep their truth
        there (``boundary``)."""
        mask = code.monitor(self.t, self.y)
        if mask < 0 or not self.boundary:
            return mask
        for k, at in enumerate(self.boundary_flags(code, self.boundary)):
            if at is not None:
                bit = instants.track(code.atom_ops[k])(0.0)
                mask = (mask & ~(1 << k)) | (int(bit) << k)
        return mask

    def boundary_flags(self, code: ModeCode, zeros: set) -> tuple:
        if not zeros:
            return _no_force(len(code.atom_ops))
        return instants.boundary_truths(self.atom_exprs(code), zeros)

    def note_jump_instant(self) -> None:
        """Chattering and accumulating jump times end the run (``zeno.JumpTimes``)."""
        self.jump_times.note(self.t, self.until, self.options.zeno_window, self.mode_text, self.events)

    def integrate_segment(self) -> None:
        """Integrate the current modes until a jump is taken or the end time is reached."""
        code = self.code()
        opts = self.options
        solver_cls = _SOLVERS[opts.method]
        solver = solver_cls(code.rhs, self.t, self.y, self.until, rtol=opts.rtol, atol=opts.atol)
        mask = self.start_mask(code)
        has_rates = any(code.rate_ok)
        r_old = safe_rates(code, self.t, self.y) if has_rates else None
        g_old = ends_old = None  # the atoms, state and slope at the step's start, when the step before had them
        while True:
            g_new = ends_new = None
            self.steps += 1
            if self.steps > opts.max_steps:
                raise _Stop(
                    Status.INTEGRATION,
                    f"more than {opts.max_steps} integrator steps by t = {solver.t:.6g} in {self.mode_text()}; "
                    f"the solution may blow up, or the system is stiff (try --method Radau or BDF)",
                )
            f_old = getattr(solver, "f", None) if opts.method in _EXPLICIT else None
            message = solver.step()
            if solver.status == "failed":
                raise _Stop(Status.INTEGRATION, _integration_failure(message, solver.t, self.mode_text()))
            t_old, t_new = float(solver.t_old), float(solver.t)  # floats: cheaper arithmetic, the same values
            y_new = solver.y
            new_mask = code.monitor(t_new, y_new)
            if new_mask < 0:
                self.locate_non_finite(solver, code)
            r_new = safe_rates(code, t_new, y_new) if has_rates else None
            dense = None
            look = False
            scan = True
            if new_mask != mask:
                # atoms changed: look at the step, unless nothing found there could matter (an
                # atom leaving the boundary a reset put it on, say, and no atom turning towards 0)
                look = not (
                    opts.method == "DOP853"
                    and t_new > t_old
                    and self.sim.crossings_inert(code.modes, mask, new_mask)
                    and self.ends_show_new_signs(code, t_new, self.y, y_new, mask, new_mask)
                )
                if has_rates and (not look or opts.method in _EXPLICIT):
                    ends_new, g_new = (y_new.tolist(), solver.f.tolist()), code.atoms(t_new, y_new)
                    if g_old is None:
                        g_old, ends_old = code.atoms(t_old, self.y), (self.y.tolist(), f_old.tolist())
                    scan = self.inner_turns(code, t_old, t_new, g_old, g_new, ends_old, ends_new, r_old, r_new)
                    look = look or scan
                else:
                    scan = has_rates  # an implicit method: no first look, the dense output is scanned
            elif code.atom_ops and t_new > t_old:
                # the ends agree, but a guard may have held in between (in and out within one step),
                # or been touched: a first look on the cubic Hermite interpolant of the step's ends
                # (free for an explicit method), the full dense output where it finds anything
                if f_old is not None:
                    ends_new = (y_new.tolist(), solver.f.tolist())
                    g_new = code.atoms(t_new, y_new)
                    if g_old is None:
                        g_old, ends_old = code.atoms(t_old, self.y), (self.y.tolist(), f_old.tolist())
                    look = not self.first_look_quiet(code, t_old, t_new, g_old, g_new, ends_old, ends_new, r_old, r_new)
                else:
                    look = True
            if look:
                dense = solver.dense_output()
                ends = (g_old, r_old, g_new, r_new) if g_old is not None and g_new is not None else None
                jumped, seen = self.look(code, dense, t_old, t_new, mask, new_mask, scan, ends)
                if jumped:
                    return
                new_mask = seen
            if opts.method in _EXPLICIT and self.steps % 1000 == 0 and self.steps >= _STIFF_CHECK:
                self.check_pace(float(t_new))
            if self.grid_next < len(self.grid) and self.grid[self.grid_next] <= t_new:
                self.record_grid(t_new, dense if dense is not None else solver.dense_output())
            if solver.status == "finished" and self.reaches_at_end(code, dense or solver.dense_output(), t_old, t_new, new_mask):
                return
            mask, g_old, ends_old, r_old = new_mask, g_new, ends_new, r_new
            self.t, self.y = float(t_new), y_new
            if solver.status == "finished":
                return

    def look(
        self,
        code: ModeCode,
        dense,
        t_old: float,
        t_new: float,
        mask: int,
        new_mask: int,
        scan: bool = True,
        ends: tuple | None = None,
    ) -> tuple[bool, int]:
        """The step's first instant by the rules of ``instants`` (inner instants, extrema, crossings,
        touches); a jump or an invariant failure there is taken. Returns (whether the run moved
        to an instant, the atoms' tracked booleans at the step's end as the rules see them).
        ``scan``: whether to look inside the step (else only at the crossings of the atoms that
        changed: no atom turns towards 0 in it); ``ends``: the atoms and rates at its ends."""
        state_at = _dense_evaluator(dense)
        probe_at = _dense_evaluator(dense, tuple(sorted(set(code.atom_reads) | set(code.rate_reads))))
        decision, seen = instants.first_instant(
            self,
            code,
            state_at,
            probe_at,
            t_old,
            t_new,
            mask,
            new_mask,
            self.options.rtol,
            self.options.atol,
            scan=scan,
            ends=ends,
        )
        if decision is not None:
            if self.refine:
                tighter = instants.refinement(code, decision, state_at, self.options.rtol, self.options.atol)
                if tighter is not None:
                    raise _Refine(*tighter, decision.t)
            self.move_to(decision, dense)
            return True, mask
        if not all(code.rate_ok):
            self.note_near_misses_of(code, dense, t_old, t_new)
        return False, seen

    def move_to(self, decision: instants.Decision, dense) -> None:
        if self.grid_next < len(self.grid) and self.grid[self.grid_next] <= decision.t:
            self.record_grid(decision.t, dense)
        self.t, self.y = float(decision.t), np.array(decision.y, dtype=float)
        self.settle(decision)

    def inner_turns(self, code: ModeCode, t_old: float, t_new: float, g_old, g_new, ends_old, ends_new, r_old, r_new) -> bool:
        """Whether an atom turns towards 0 inside the step (its rate at the ends and the inner
        instants of the Hermite first look)."""
        ts, inner = self.hermite_inner(code, t_old, t_new, ends_old, ends_new)
        g_rows = [g_old, *(code.atoms(t, v) for t, v in zip(ts, inner)), g_new]
        return instants.turns(code.rate_ok, g_rows, r_old, r_new)

    def hermite_inner(self, code: ModeCode, t_old: float, t_new: float, ends_old, ends_new, extra: tuple = ()):
        """The Hermite first look's inner instants and the state there (the atoms' variables and
        ``extra``; the others as at the step's end)."""
        reads = code.atom_reads if not extra else tuple(sorted(set(code.atom_reads) | set(extra)))
        if len(reads) <= _FEW_READS:
            inner = _inner_values(reads, t_new - t_old, *ends_old, *ends_new)
        else:
            y0, f0 = (np.array(x, dtype=float) for x in ends_old)
            y1, f1 = (np.array(x, dtype=float) for x in ends_new)
            inner = [_Values(v) for v in _Hermite(t_old, y0, f0, t_new, y1, f1).grid()[:, 1:-1].T.tolist()]
        return [t_old + f * (t_new - t_old) for f in _INTERIOR], inner

    def note_near_misses_of(self, code: ModeCode, dense, t_old: float, t_new: float) -> None:
        """For atoms without a rate (abs, min, max, if-then-else): one that comes much closer to 0
        inside the step than at its ends, and within a small multiple of the tolerances, is a
        tangential touch that the rules cannot locate: the run goes on, with a warning."""
        if len(self.warnings) >= _MAX_WARNINGS:
            return
        everywhere = [t_old, *(t_old + f * (t_new - t_old) for f in _INTERIOR), t_new]
        ys = dense(np.array(everywhere))
        g = np.array([code.atoms(t, ys[:, i]) for i, t in enumerate(everywhere)], dtype=float)  # rows: instants
        if not np.all(np.isfinite(g)):
            return
        inner, dips = _dips(g)
        exprs = self.atom_exprs(code)
        dips = np.array([k for k in dips.tolist() if not code.rate_ok[k] and exprs[k] not in self.near_misses], dtype=int)
        self.note_near_misses(code, dense, everywhere, g, inner, dips)

    def ends_show_new_signs(self, code: ModeCode, t_new: float, y_old, y_new, mask: int, new_mask: int) -> bool:
        """Whether every atom that changed in the step has its new sign on the step's DOP853 dense
        output at the end, y_old + (y_new - y_old) (what that polynomial gives there, computed
        without it): then so has it at the instant instants.crossings locates for it. Values of the
        atoms' variables that are 0 or not finite are left to instants.crossings."""
        old, new = y_old.tolist(), y_new.tolist()
        end = _Values(new)
        for j in code.atom_reads:
            x = old[j] + (new[j] - old[j])
            if not (0.0 < abs(x) < _INF):
                return False
            end[j] = x
        changed = mask ^ new_mask
        for k, g in enumerate(code.atoms(t_new, end)):
            if changed >> k & 1 and _tracker(code.atom_ops[k])(g) == bool(mask >> k & 1):
                return False
        return True

    def first_look_quiet(
        self, code: ModeCode, t_old: float, t_new: float, g_old, g_new, ends_old, ends_new, r_old=None, r_new=None
    ) -> bool:
        """The first look (the Hermite interpolant of the step's ends), cheaply: True when
        at every inner instant every atom is finite, on the side of 0 it has at both ends, and no
        closer to 0 than at both ends (an atom 0 at both ends: 0 inside), and no atom may turn
        towards 0 (instants.turns, with the rates ``r_old``, ``r_new`` at the ends); then the look would find
        nothing (the same values: the interpolant of the atoms' variables on floats, the atoms' own
        code). Anything else is looked at (``look``). ``g_old``, ``g_new``: the atoms at the ends;
        ``ends_old``, ``ends_new``: the state and its derivative at the ends, as lists of floats."""
        bounds = []
        for a, b in zip(g_old, g_new):
            if a == 0.0 and b == 0.0:
                bounds.append((0.0, 0.0))  # 0 at both ends (a command held at 0): 0 inside
            elif 0.0 < abs(a) < _INF and 0.0 < abs(b) < _INF and a * b > 0.0:
                bounds.append((min(abs(a), abs(b)), b))
            else:
                return False
        has_rates = any(code.rate_ok)
        ts, inner = self.hermite_inner(code, t_old, t_new, ends_old, ends_new)
        g_rows = [g_old]
        for t, values in zip(ts, inner):
            g = code.atoms(t, values)
            for x, (lim, b) in zip(g, bounds):
                if b == 0.0:
                    if x != 0.0:
                        return False
                elif not (lim <= abs(x) < _INF and x * b > 0.0):
                    return False
            g_rows.append(g)
        if has_rates:
            # an atom whose rate turns towards 0 inside the step may reach 0 between the instants
            g_rows.append(g_new)
            return not instants.turns(code.rate_ok, g_rows, r_old, r_new)
        return True

    def note_near_misses(self, code: ModeCode, dense, ts: list[float], g, inner, dips) -> None:
        exprs = self.atom_exprs(code)
        absolute = np.abs(g)
        for k in dips.tolist():
            if exprs[k] in self.near_misses:
                continue
            a = absolute[:, k]
            i = int(inner[k])
            t_min, g_min = _closest_approach(lambda t, k=k: abs(code.atoms(t, dense(t))[k]), ts[i - 1], ts[i + 1])
            scale = max(1.0, float(np.max(np.abs(dense(t_min)))))
            if g_min <= 1e3 * (self.options.atol + self.options.rtol * scale) and g_min < 1e-3 * min(a[0], a[-1]):
                from ..ir.printer import to_source

                self.near_misses.add(exprs[k])
                self.warnings.append(
                    f"at t = {t_min:.9g} in {self.mode_text()} the condition {to_source(exprs[k])} came within {g_min:.2g} of "
                    f"switching without crossing (a tangential touch): a guard reached only tangentially may be missed; "
                    f"if it matters, let the guard cross (e.g. a slightly lower threshold)"
                )
                if len(self.warnings) >= _MAX_WARNINGS:
                    return

    def check_pace(self, t: float) -> None:
        """An explicit method that needs far more steps than the run can afford is fighting a stiff
        system: say so (and what to use) instead of crawling towards the step limit."""
        if t <= 0 or t >= self.until:
            return
        projected = self.steps * (self.until / t)
        if projected > self.options.max_steps:
            raise _Stop(
                Status.INTEGRATION,
                f"the system may be stiff: {self.options.method} took {self.steps} steps to reach t = {t:.6g} of {self.until:.6g} "
                f"(about {projected:.2g} steps at this pace, over the limit of {self.options.max_steps}) in {self.mode_text()}; "
                f"use an implicit method (--method Radau, BDF or LSODA), or a shorter end time if it is long for the system's time scale",
            )

    def locate_non_finite(self, solver, code: ModeCode) -> None:
        raise _Stop(
            Status.NON_FINITE,
            f"a value became infinite or NaN between t = {solver.t_old:.6g} and t = {solver.t:.6g} in {self.mode_text()} "
            f"(last finite state: {self.state_text(self.y)}); the solution may blow up",
        )

    def reaches_at_end(self, code: ModeCode, dense, t_old: float, t_end: float, mask: int) -> bool:
        """A guard that becomes true exactly at the end time is taken there (``instants.at_end``)."""
        if not code.atom_ops:
            return False
        decision = instants.at_end(self, code, _dense_evaluator(dense), t_old, t_end, mask, self.options.rtol, self.options.atol)
        if decision is None:
            return False
        self.move_to(decision, dense)
        return True

    def result(self, status: Status, message: str) -> Run:
        system = self.system
        names = tuple(v.name for v in system.variables)
        values = np.array(self.sample_y, dtype=float).reshape(len(self.sample_y), len(names))
        modes = tuple(tuple(self.sim.mode_names[a][m] for a, m in enumerate(row)) for row in self.sample_modes)
        samples = Samples(np.array(self.sample_t, dtype=float), names, values, self.sim.automata, modes)
        return Run(
            scenario=self.scenario,
            status=status,
            message=message,
            events=tuple(self.events),
            time=self.t,
            modes={a: self.sim.mode_names[i][m] for i, (a, m) in enumerate(zip(self.sim.automata, self.modes))},
            values={v.name: float(self.y[v.index]) for v in system.variables},
            samples=samples,
            initial=self.initial,
            params=self.params,
            warnings=tuple(self.warnings) + tuple(text for _, text in self.uncertain),
            uncertain=tuple(self.uncertain),
        )


_NO_FORCE: dict[int, tuple] = {}


def _no_force(n: int) -> tuple:
    flags = _NO_FORCE.get(n)
    if flags is None:
        flags = _NO_FORCE[n] = (None,) * n
    return flags


_sides = instants.sides
_reads_pair = instants.reads_of_sides


_FAST_DENSE: list[bool] = []  # whether _dense_evaluator agrees with this scipy (decided once per process)


def fast_dense_agrees() -> bool:
    """Whether ``_dense_evaluator``'s arithmetic gives exactly the values of this scipy's
    Dop853DenseOutput (it reads the interpolant's private coefficients ``F``; a scipy release
    that changes them must not change a run silently). Decided once per process on a few steps
    of two small systems; where it disagrees, every dense output is called as scipy provides it."""
    if not _FAST_DENSE:
        _FAST_DENSE.append(_dense_self_test())
    return _FAST_DENSE[0]


def _dense_self_test() -> bool:
    from scipy.integrate import DOP853

    def small(t, y):
        return np.array([y[1], -np.sin(y[0]) + 0.1 * np.cos(t), y[0] * y[1] - y[2]])

    def large(t, y):
        return -np.arange(1, 11) * y + np.sin(t + y[::-1])

    try:
        for rhs, y0 in ((small, np.array([1.0, 0.0, 0.5])), (large, np.linspace(-1.0, 2.0, 10))):
            solver = DOP853(rhs, 0.0, y0, 5.0, rtol=1e-9, atol=1e-12)
            for _ in range(3):
                solver.step()
                dense = solver.dense_output()
                if type(dense).__name__ != "Dop853DenseOutput" or getattr(dense, "F", None) is None:
                    return False
                ts = [dense.t_old + f * (dense.t - dense.t_old) for f in (0.0, 0.13, 0.5, 0.77, 1.0)]
                full = _fast_dense(dense)
                partial = _fast_dense(dense, (0, 2))
                for t in ts:
                    want = np.asarray(dense(t), dtype=float)
                    if not np.array_equal(np.asarray(full(t), dtype=float), want):
                        return False
                    got = np.asarray(partial(t), dtype=float)
                    if not (got[0] == want[0] and got[2] == want[2]):
                        return False
    except Exception:  # noqa: BLE001 - any surprise in scipy's internals: use its public call
        return False
    return True


def _dense_evaluator(dense, reads: tuple[int, ...] | None = None):
    """A cheaper call of a DOP853 dense output at one instant: the same arithmetic as scipy's
    Dop853DenseOutput (the same operations in the same order, so the same values), without
    its per-call checks and allocations. Other interpolants are called as they are.

    ``reads``: when given (and few), only these variables are computed, the others are 0 (for
    the atoms, which read only their own variables)."""
    F = getattr(dense, "F", None)
    if F is None or type(dense).__name__ != "Dop853DenseOutput" or not fast_dense_agrees():
        return dense
    return _fast_dense(dense, reads)


def _fast_dense(dense, reads: tuple[int, ...] | None = None):
    """``_dense_evaluator``'s arithmetic on a Dop853DenseOutput (see fast_dense_agrees)."""
    F = dense.F
    t_old, h, y_old = dense.t_old, dense.h, dense.y_old
    rows = F[::-1].copy()
    x_factors = [i % 2 == 0 for i in range(len(rows))]
    if reads is not None and len(reads) <= _FEW_READS:
        t_old_f, h_f = float(t_old), float(h)
        row_lists = [r.tolist() for r in rows]
        y_old_list = y_old.tolist()
        columns = [(j, [r[j] for r in row_lists], y_old_list[j]) for j in reads]
        n = len(y_old_list)

        def at_reads(t: float) -> _Values:
            x = (t - t_old_f) / h_f
            one_minus = 1 - x
            factors = [x if even else one_minus for even in x_factors]
            values = _Values([0.0] * n)
            for j, column, y0 in columns:
                y = 0.0
                for f, m in zip(column, factors):
                    y = (y + f) * m
                values[j] = y + y0
            return values

        return at_reads
    if len(y_old) <= 8:  # few variables: Python floats are cheaper than numpy calls
        t_old_f, h_f = float(t_old), float(h)
        row_lists = [r.tolist() for r in rows]
        y_old_list = y_old.tolist()
        zero = [0.0] * len(y_old_list)

        def at_small(t: float) -> _Values:
            x = (t - t_old_f) / h_f
            one_minus = 1 - x
            y = zero
            for f, even in zip(row_lists, x_factors):
                m = x if even else one_minus
                y = [(a + b) * m for a, b in zip(y, f)]
            return _Values([a + b for a, b in zip(y, y_old_list)])

        return at_small

    def at(t: float) -> np.ndarray:
        x = (t - t_old) / h
        y = np.zeros_like(y_old)
        one_minus = 1 - x
        for f, even in zip(rows, x_factors):
            y += f
            y *= x if even else one_minus
        y += y_old
        return y

    return at


# the sign of an atom's g = lhs - rhs at a located crossing (an instant where its tracked sign is
# the new one), from the atom's operator and its tracked sign before: g < 0, g <= 0, g > 0, g >= 0
_NEW_SIGN = {
    (Op.LT, True): "ge",
    (Op.LT, False): "lt",
    (Op.LE, True): "gt",
    (Op.LE, False): "le",
    (Op.GE, True): "lt",
    (Op.GE, False): "ge",
    (Op.GT, True): "le",
    (Op.GT, False): "gt",
    (Op.EQ, True): "le",
    (Op.EQ, False): "gt",
    (Op.NE, True): "le",
    (Op.NE, False): "gt",
}


def _by_node(values: dict):
    """logic3.kleene's atom callback: an atom's truth given by node (its id) in ``values``, the
    nodes the compiled conditions read as atoms; every other comparison unknown."""
    return lambda atom: values.get(id(atom))


_tracker = instants.track


def _describe(exc: Exception) -> str:
    if isinstance(exc, ZeroDivisionError):
        return "division by zero"
    if isinstance(exc, OverflowError):
        return "a value overflowed"
    text = str(exc)
    if "math domain error" in text:
        return "a function outside its domain (sqrt of a negative number, log of a number <= 0, asin/acos beyond [-1, 1])"
    return text


def _integration_failure(message: str | None, t: float, modes: str) -> str:
    return (
        f"the integrator stopped at t = {t:.6g} in {modes}: {(message or 'step failed').rstrip('.')}; the solution may blow up "
        f"(finite escape time), or the system is stiff (try --method Radau or BDF)"
    )
