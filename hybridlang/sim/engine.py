"""The hybrid simulator: integrate the current modes' flows, locate the first guard crossing on
the dense solution, take the jump (and any zero-time chain that follows), repeat.

Event location: every comparison in a current guard or invariant is an *atom* g = lhs - rhs.
After each integrator step the signs of all atoms are packed into one integer, and the atoms'
rates (their derivatives along the flow) are evaluated; a cheap first look on the cubic Hermite
interpolant of the step's ends (``firstlook``) decides whether anything can happen inside the
step (a sign change, an atom coming closer to 0, an atom's rate turning towards 0). Where it can,
the rules of ``instants`` find the first instant on the step's dense output (``dense``):
crossings, extrema, touches, the whole guard at each. Jump times are therefore exact to the
integration tolerance.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from ..errors import OptionError
from ..ir.inputs import fix_inputs
from ..ir.modes import ModeGraph
from ..ir.nodes import Expr, System
from . import chain, instants, messages, single, solvers
from . import dense as dense_output
from .dense import Values
from .firstlook import ends_show_new_signs, first_look_quiet, inner_turns, note_near_misses
from .inert import crossings_inert
from .instants import safe_rates
from .messages import Stop
from .options import EXPLICIT_METHODS, SimOptions
from .pycode import CodeGenerator, ModeCode
from .result import Run, Samples, Segment, Start, Status
from .run_state import Conditions, RunState, compiled_conditions
from .scan import at_end, first_instant

_STIFF_CHECK = 50_000  # from this many steps on, an explicit method's pace is checked
_CODES_KEPT = 64  # parameter values whose generated code a simulator keeps (Simulator.codes_for)


class _Refine(Exception):
    """A crossing was located less accurately than the rules want (instants.refinement): the
    run is simulated again from its start at ``rtol``, ``atol`` (Simulator.run)."""

    def __init__(self, rtol: float, atol: float, t: float):
        super().__init__()
        self.rtol, self.atol, self.t = rtol, atol, t


class Simulator:
    """Runs one system; the generated code of each visited combination of modes is cached."""

    _vector_code: object  # the ensemble's vectorized code of it, once generated (set by ensemble.lockstep)

    def __init__(self, system: System):
        self.source = system  # with its inputs; ``system`` has them fixed (ir/inputs.py: midpoints by default)
        self.system = system = fix_inputs(system)
        self.codegen = CodeGenerator(system)
        self.automata = tuple(a.name for a in system.automata)
        self.mode_names = tuple(a.mode_names for a in system.automata)
        self._graph = ModeGraph(system)
        self._initial_vectors = [v.modes for v in self._graph.initial_vectors()]
        self.initial_modes = self._initial_vectors[0]
        self._conditions: dict[tuple[int, ...], Conditions] = {}
        self._side_groups: dict[tuple[int, ...], tuple[int, ...]] = {}
        self._inert: dict[tuple, bool] = {}
        self._codes: dict[tuple[float, ...], dict] = {}  # per parameter values, the generated code per mode vector

    def codes_for(self, param_values: tuple[float, ...]) -> dict:
        """The generated code of the mode vectors visited with these parameter values, shared by
        the runs of this simulator (as the ensemble's runs share it): a run does not build again
        the functions of the modes an earlier run with the same parameters visited. Kept for a
        bounded number of parameter values."""
        found = self._codes.get(param_values)
        if found is None:
            if len(self._codes) >= _CODES_KEPT:
                self._codes.clear()
            found = self._codes[param_values] = {}
        return found

    def start_modes(
        self, initial: Mapping[str, float], params: Mapping[str, float], chosen: tuple[str, ...] = ()
    ) -> tuple[int, ...]:
        """Where a run from ``initial`` starts: ``chosen`` (SimOptions.start_modes) when given,
        a combination of initial modes; else the first combination of initial modes (in
        declaration order) whose initial conditions (``ir/initial.py``, their mode tests decided
        in it) and invariants hold there, as SpaceEx intersects the initial set with the
        invariants; else the first whose conditions hold, else the first (the run then stops at
        once on the invariant)."""
        if chosen:
            return self._chosen_modes(chosen)
        if len(self._initial_vectors) == 1:
            return self._initial_vectors[0]
        consts = {n: c.value.value for n, c in self.system.constants.items()}
        return self._graph.start_vectors(initial, params, consts)[0].modes

    def _chosen_modes(self, chosen: tuple[str, ...]) -> tuple[int, ...]:
        automata = self.system.automata
        if len(chosen) != len(automata):
            raise OptionError(f"start modes name one mode per automaton ({len(automata)}), not {len(chosen)}")
        try:
            modes = tuple(a.mode_names.index(m) for a, m in zip(automata, chosen))
        except ValueError:
            modes = ()
        if modes not in self._initial_vectors:
            combos = "; ".join(self._graph.vector(v).text for v in self._initial_vectors)
            raise OptionError(
                f"{', '.join(f'{a.name}.{m}' for a, m in zip(automata, chosen))} is not a combination of initial modes "
                f"a run may start in ({combos})"
            )
        return modes

    def conditions(self, modes: tuple[int, ...]) -> Conditions:
        """The compiled conditions of a mode vector, as IR (run_state.compiled_conditions)."""
        found = self._conditions.get(modes)
        if found is None:
            found = self._conditions[modes] = compiled_conditions(self.codegen, modes)
        return found

    def side_groups(self, modes: tuple[int, ...]) -> tuple[int, ...]:
        """Per atom of a mode vector, the index of the first atom with the same two sides."""
        groups = self._side_groups.get(modes)
        if groups is None:
            first: dict[tuple, int] = {}
            groups = self._side_groups[modes] = tuple(
                first.setdefault(instants.sides(e), k) for k, e in enumerate(self.conditions(modes).atoms)
            )
        return groups

    def crossings_inert(self, modes: tuple[int, ...], mask: int, new_mask: int) -> bool:
        """Whether the atoms that changed from ``mask`` to ``new_mask`` in a step can matter
        nowhere (``inert.crossings_inert``), memoized."""
        key = (modes, mask, new_mask)
        verdict = self._inert.get(key)
        if verdict is None:
            if len(self._inert) > 10_000:
                self._inert.clear()
            verdict = self._inert[key] = crossings_inert(self.conditions(modes), self.side_groups(modes), mask, new_mask)
        return verdict

    def run(
        self,
        initial: Mapping[str, float],
        params: Mapping[str, float],
        options: SimOptions,
        *,
        until: float,
        scenario: str | None = None,
        start: Start | None = None,
        pause: bool = False,
    ) -> Run:
        """One run (from ``start`` instead of time 0 and the initial modes, when given; with
        ``pause``, it stops after the first instant at which it jumps, the run so far completed
        there: the may-jump policies, sim/may.py, go on from such a point). A crossing located less accurately than ``instants.INSTANT_TOL`` (an
        integrated atom crossing with a small slope, as at the start of a narrow window:
        ``instants.refinement``) is not taken: the run is simulated again from its start at the
        tighter tolerances that rule gives (the error that matters is the state's global error,
        carried from every earlier segment, not only the step's), and what that run finds is
        the result. Only runs with such crossings pay; the rule ends at ``instants.FINEST_RTOL``."""
        if options.random_inputs and start is None:  # random piecewise-constant signals: a run of pieces
            from .piecewise import run_piecewise

            if options.may != "earliest" and self.system.may_jumps:
                raise OptionError("random input signals work with the earliest may policy only (not done for the others)")
            return run_piecewise(self, initial, params, options, until=until, scenario=scenario)
        if options.inputs:  # the inputs fixed to other signals than the midpoints: a simulator of its own
            return self.for_inputs(options.inputs).run(
                initial, params, replace(options, inputs=()), until=until, scenario=scenario, start=start, pause=pause
            )
        if start is None and not pause and options.may != "earliest" and self.system.may_jumps:
            from .may import run_with_policy  # (the policies run this engine on derived systems)

            return run_with_policy(self, initial, params, options, until=until, scenario=scenario)
        return self.segment(initial, params, options, until=until, scenario=scenario, start=start, pause=pause).run

    def segment(
        self,
        initial: Mapping[str, float],
        params: Mapping[str, float],
        options: SimOptions,
        *,
        until: float,
        scenario: str | None = None,
        start: Start | None = None,
        pause: bool = False,
    ) -> Segment:
        """``run``, with the jumps it took and where it stood before the first (sim/may.py)."""
        while True:
            try:
                state = _Run(self, initial, params, options, until, scenario, start, pause)
                return Segment(
                    state.execute(), tuple(state.taken), state.before_first, frozenset(state.boundary), state.jump_times
                )
            except _Refine as again:
                options = replace(options, rtol=again.rtol, atol=again.atol)

    def for_inputs(self, signals: tuple[tuple[str, Expr], ...]) -> Simulator:
        """The simulator of the system with its inputs fixed to ``signals`` (the others at their
        midpoints), kept while this one lives."""
        unknown = [n for n, _ in signals if n not in self.source.inputs]
        if unknown:
            known = ", ".join(n for n, i in self.source.inputs.items() if not i.hidden) or "none"
            raise OptionError(f"unknown input {unknown[0]!r} (inputs: {known})")
        cache = self.__dict__.setdefault("_for_inputs", {})
        found = cache.get(signals)
        if found is None:
            found = cache[signals] = Simulator(fix_inputs(self.source, dict(signals)))
        return found

    def derived(self, system: System) -> Simulator:
        """The simulator of a system derived from this one (the may-jump policies' windows),
        kept while this one lives."""
        cache = self.__dict__.setdefault("_derived", {})
        found = cache.get(id(system))
        if found is None or found.system is not system:
            found = cache[id(system)] = Simulator(system)
        return found


class _Run(RunState):
    """One simulation while it runs: its state, its samples, its integration segments."""

    y: np.ndarray  # the state, from the start

    def __init__(self, sim: Simulator, initial, params, options: SimOptions, until: float, scenario, start=None, pause=False):
        super().__init__(sim, initial, params, options, until, scenario)
        self.codes = sim.codes_for(self.param_values)
        self.system = sim.system
        self.y = np.array([float(initial[v.name]) for v in self.system.variables], dtype=float)
        if start is not None:
            self.t, self.y, self.modes = float(start.t), np.array(start.y, dtype=float), tuple(start.modes)
        self.boundary: set = set(start.boundary) if start is not None else set()  # (start_mask; see Start)
        if start is not None and start.jump_times is not None:
            self.jump_times = start.jump_times
        self.pause = pause  # stop after the first instant with jumps (single.Chain.start_segments)
        dt = options.dt if options.dt is not None else until / 1000.0
        self.grid = np.arange(0.0, until, dt) if dt > 0 and until > 0 else np.zeros(0)
        self.grid_next = 0  # index of the next grid instant to sample
        self.sample_t: list[float] = []
        self.sample_y: list[np.ndarray] = []
        self.sample_modes: list[tuple[int, ...]] = []
        self.steps = 0
        self.warnings: list[str] = []
        self.near_misses: set = set()  # atoms already warned about
        # (self.boundary, set above: the sides the last zero-time chain left on their boundary, start_mask)
        # a crossing located less accurately than instants.INSTANT_TOL ends the run with _Refine (explicit methods)
        self.refine = options.method in EXPLICIT_METHODS
        self.chain = single.Chain(self)  # this run as a batch of one, for the rules of chain

    # ------------------------------------------------------------ samples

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
        self.grid_next = int(np.searchsorted(self.grid, self.t, side="right"))  # the grid instants after the start
        self.record(self.t, self.y)
        try:
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # a NaN is found and reported by the run itself
                self.run_loop()
        except Stop as stop:
            status, message = stop.status, stop.message
        except (ArithmeticError, ValueError) as exc:
            status = Status.NON_FINITE
            message = messages.no_real_value(exc, self.t, self.mode_text())
        if self.sample_t[-1] != self.t:
            self.record(self.t, self.y)
        return self.result(status, message)

    def run_loop(self) -> None:
        """Settle time 0 (the zero-time chain), then integrate segment after segment; ends by
        Stop (a completed run too: chain.loop_head)."""
        chain.settle(self.chain, self.chain.resumed(self.boundary))
        while True:
            self.integrate_segment()

    def start_mask(self, code: ModeCode) -> int:
        """The atoms' tracked booleans at the start of a segment: from the state, except the atoms
        of quantities the last zero-time chain left on their boundary, which keep their truth
        there (``boundary``)."""
        mask = code.monitor(self.t, self.y)
        if mask < 0 or not self.boundary:
            return mask
        for k, at in enumerate(self.chain.boundary_flags(code, self.boundary)):
            if at is not None:
                bit = instants.track(code.atom_ops[k])(0.0)
                mask = (mask & ~(1 << k)) | (int(bit) << k)
        return mask

    def integrate_segment(self) -> None:
        """Integrate the current modes until a jump is taken or the end time is reached."""
        code = self.code()
        opts = self.options
        solver_cls = solvers.solver_class(opts.method)
        solver = solver_cls(code.rhs, self.t, self.y, self.until, rtol=opts.rtol, atol=opts.atol)
        if opts.method in EXPLICIT_METHODS:
            solvers.direct_rhs(solver, code.rhs)
        mask = self.start_mask(code)
        has_rates = any(code.rate_ok)
        r_old = safe_rates(code, self.t, self.y) if has_rates else None
        g_old = ends_old = None  # the atoms, state and slope at the step's start, when the step before had them
        explicit = opts.method in EXPLICIT_METHODS
        while True:
            g_new = ends_new = None
            self.steps += 1
            if self.steps > opts.max_steps:
                raise messages.too_many_steps(opts.max_steps, solver.t, self.mode_text())
            f_old = getattr(solver, "f", None) if explicit else None
            message = solver.step()
            if solver.status == "failed":
                raise messages.integration_failure(message, solver.t, self.mode_text())
            t_old, t_new = float(solver.t_old), float(solver.t)  # floats: cheaper arithmetic, the same values
            y_new = solver.y
            y_list = Values(y_new.tolist())  # the state as floats once, for every function of the step's end
            new_mask = code.monitor(t_new, y_list)
            if new_mask < 0:
                self.locate_non_finite(solver, code)
            r_new = safe_rates(code, t_new, y_list) if has_rates else None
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
                    and ends_show_new_signs(code, t_new, self.y, y_new, mask, new_mask)
                )
                if has_rates and (not look or explicit):
                    ends_new, g_new = (y_list, solver.f.tolist()), code.atoms(t_new, y_list)
                    if g_old is None:
                        assert f_old is not None  # an explicit method: not looking is for DOP853 only
                        g_old, ends_old = code.atoms(t_old, self.y), (self.y.tolist(), f_old.tolist())
                    scan = inner_turns(code, t_old, t_new, g_old, g_new, ends_old, ends_new, r_old, r_new)
                    look = look or scan
                else:
                    scan = has_rates  # an implicit method: no first look, the dense output is scanned
            elif code.atom_ops and t_new > t_old:
                # the ends agree, but a guard may have held in between (in and out within one step),
                # or been touched: a first look on the cubic Hermite interpolant of the step's ends
                # (free for an explicit method), the full dense output where it finds anything
                if f_old is not None:
                    ends_new = (y_list, solver.f.tolist())
                    g_new = code.atoms(t_new, y_list)
                    if g_old is None:
                        g_old, ends_old = code.atoms(t_old, self.y), (self.y.tolist(), f_old.tolist())
                    look = not first_look_quiet(code, t_old, t_new, g_old, g_new, ends_old, ends_new, r_old, r_new)
                else:
                    look = True
            if look:
                dense = solver.dense_output()
                ends = (g_old, r_old, g_new, r_new) if g_old is not None and g_new is not None else None
                jumped, seen = self.look(code, dense, t_old, t_new, mask, new_mask, scan, ends)
                if jumped:
                    return
                new_mask = seen
            if explicit and self.steps % 1000 == 0 and self.steps >= _STIFF_CHECK:
                self.check_pace(float(t_new))
            if self.grid_next < len(self.grid) and self.grid[self.grid_next] <= t_new:
                self.record_grid(t_new, dense if dense is not None else solver.dense_output())
            if solver.status == "finished" and self.reaches_at_end(code, dense or solver.dense_output(), t_old, t_new, new_mask):
                return
            mask, g_old, ends_old, r_old = new_mask, g_new, ends_new, r_new
            self.t, self.y = float(t_new), y_new
            if solver.status == "finished":
                chain.loop_head(self.chain, self.chain.standing(None), jumped=False)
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
        state_at = dense_output.evaluator(dense)
        probe_at = dense_output.evaluator(dense, code.probe_reads)
        decision, seen = first_instant(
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
            note_near_misses(self, code, dense, t_old, t_new)
        return False, seen

    def move_to(self, decision: instants.Decision, dense) -> None:
        if self.grid_next < len(self.grid) and self.grid[self.grid_next] <= decision.t:
            self.record_grid(decision.t, dense)
        self.t, self.y = float(decision.t), np.array(decision.y, dtype=float)
        chain.settle(self.chain, self.chain.standing(decision))

    def check_pace(self, t: float) -> None:
        """An explicit method that needs far more steps than the run can afford is fighting a stiff
        system: say so (and what to use) instead of crawling towards the step limit."""
        if t <= 0 or t >= self.until:
            return
        projected = self.steps * (self.until / t)
        if projected > self.options.max_steps:
            raise messages.stiff(
                self.options.method, self.steps, t, self.until, projected, self.options.max_steps, self.mode_text()
            )

    def locate_non_finite(self, solver, code: ModeCode) -> None:
        raise messages.not_finite(solver.t_old, solver.t, self.mode_text(), self.state_text(self.y))

    def reaches_at_end(self, code: ModeCode, dense, t_old: float, t_end: float, mask: int) -> bool:
        """A guard that becomes true exactly at the end time is taken there (``scan.at_end``)."""
        if not code.atom_ops:
            return False
        decision = at_end(self, code, dense_output.evaluator(dense), t_old, t_end, mask, self.options.rtol, self.options.atol)
        if decision is None:
            return False
        self.move_to(decision, dense)
        return True

    def result(self, status: Status, message: str) -> Run:
        system = self.system
        names = tuple(v.name for v in system.variables)
        values = np.array(self.sample_y, dtype=float).reshape(len(self.sample_y), len(names))
        modes = tuple(tuple(self.sim.mode_names[a][m] for a, m in enumerate(row)) for row in self.sample_modes)
        samples = Samples(
            np.array(self.sample_t, dtype=float), names, values, self.sim.automata, modes, system, dict(self.params)
        )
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
