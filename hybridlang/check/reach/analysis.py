"""Set-based reachability with Taylor models, for nonlinear flows (method ``reach``).

Every uncertain initial value and parameter becomes a normalized variable d_i in [-1, 1]; the
state is a vector of Taylor models in d. Each run of the initial set is followed *as a function
of d*: when a guard is crossed, the crossing time is itself computed as a Taylor model in d
(the guard is monotone along the flow on the crossing window, so the crossing is unique and is
bracketed rigorously), the state at the crossing is the flowpipe composed with that time, and
the reset is applied to it. No wrapping happens at jumps.

What is not covered makes the analysis stop with a reason: a guard that some runs of the box
cross and others do not within the same window, two guards crossing in one window, a guard
whose atoms change together, a flowpipe step that cannot be validated, an unsupported function.
The caller (``boxes.py``) then splits the initial box or reports ``unknown``.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass

import numpy as np

from ...ir.nodes import Expr, Op, System
from ...ir.printer import to_source
from ...ir.symbolic import NotDifferentiable, derivative, lie_derivative
from ..numeric.interval import DomainError, Interval, evaluate_interval
from ..numeric.interval import constant_enclosures as interval_constants
from ..numeric.lohner import Averaged, Deviation, IMat, Scaled
from ..numeric.taylor import TM, basis, compose_time, restrict
from ..numeric.tmeval import Unsupported
from .carry import carry
from .conditions import DOWNWARD, TRUE_ON_BOUNDARY, UPWARD, is_static, moving_comparisons, sub, substitute, while_below
from .decide import Decider
from .dimensions import Dimension, start_value
from .evaluation import Evaluation
from .flowpipe import step as flow_step
from .modes import ModeVectors, Transition
from .options import ReachOptions
from .outcome import Abort, BoxOutcome
from .properties import Properties, PropertyState, StepStart
from .rescale import to_surface


@dataclass
class _Branch:
    modes: tuple[int, ...]
    state: list[TM]
    time: TM
    jumps: int
    path: list[str]
    # Lohner: ``state`` is ``core + deviation`` while ``carried is state`` (any other code that
    # replaces the state list, a jump or a crossing, thereby ends it)
    deviation: Deviation | None = None
    carried: list[TM] | None = None
    step_cap: float = math.inf
    params: dict | None = None  # the parameters' models on this branch's part of the box (see _split_branch)


class Reach:
    """Analyse one box of initial values and parameters (given as Dimension ranges)."""

    def __init__(
        self,
        system: System,
        props: list[PropertyState],
        dims: list[Dimension],
        fixed: dict,
        consts: dict,
        horizon: float,
        options: ReachOptions,
    ):
        self.system = system
        self.dims = dims
        self.horizon = horizon
        self.opt = options
        self.basis = basis(len(dims) + 1, options.order_for(len(dims)))
        self.consts = {n: 0.5 * (lo + hi) for n, (lo, hi) in consts.items()}
        self.vectors = ModeVectors(system, [p.condition for p in props], self.consts)
        self.var_names = [v.name for v in system.variables]
        self.initial = [start_value(self.basis, dims, v.name, fixed) for v in system.variables]
        params = {p: start_value(self.basis, dims, p, fixed) for p in system.parameters}
        self.evaluation = Evaluation(self.basis, consts, self.var_names, params)
        self.decider = Decider(system, self.evaluation, options)
        self.properties = Properties(props, self.decider, options)
        self.steps = 0
        self.max_jumps_seen = 0
        self._jacobians: dict = {}
        self._last_local: list[float] | None = None  # the local error of the last carried step (see _step_factor)
        self.gathered = False  # a crossing was gathered into a box (see _cross_gathered)
        self.pieces = 0  # splits made in the middle of the analysis
        self.rescaled = False  # a crossing was integrated in the guard's coordinate (see _cross_rescaled)
        self.rescale_failures: list[str] = []  # why crossings in the guard's coordinate failed (diagnostics)
        self.interval_consts = interval_constants(system) if options.lohner else {}

    # ------------------------------------------------------------ per mode vector

    def mode_text(self, modes) -> str:
        return self.vectors.text(modes)

    # ------------------------------------------------------------ the analysis

    def run(self) -> BoxOutcome:
        start = _Branch(
            tuple(a.mode_names.index(a.initial) for a in self.system.automata),
            list(self.initial),
            TM.constant(self.basis, 0.0),
            0,
            [],
            params=dict(self.evaluation.params),
        )
        stack = [start]
        all_rest = True
        paths = []
        aborted = None
        try:
            while stack:
                branch = stack.pop()
                if branch.params is not None:
                    self.evaluation.params = branch.params
                self.properties.begin_branch()
                rest = self.follow(branch, stack)
                all_rest = all_rest and rest
                paths.append(" -> ".join(branch.path))
                self.properties.end_branch(paths[-1])
        except Abort as exc:
            aborted = exc
            if self.gathered and exc.split_may_help and not self.rescale_failures:
                # smaller boxes would gather again, at the cost of a whole analysis each (unless
                # the crossing failed in the guard's coordinate, where a smaller spread helps)
                aborted = Abort(f"{exc.reason} (after a crossing gathered into a box)", split_may_help=False)
        decided, reasons = self.properties.verdicts(aborted)
        return BoxOutcome(decided, reasons, aborted, self.steps, self.max_jumps_seen, all_rest and aborted is None, paths)

    def settle(self, branch: _Branch, stack: list) -> bool:
        """Take the zero-time jumps enabled now; False when the branch was forked instead."""
        for _ in range(self.opt.max_chain):
            vector = self.vectors[branch.modes]
            self.properties.check_region(vector, branch.state, branch.time, instant=True)
            enabled = []
            for ref in vector.jumps:
                v = self.decider.decide(ref.guard, branch.state, branch.time)
                if v is None:
                    raise Abort(
                        f"the guard {to_source(ref.guard)} of {self.mode_text(branch.modes)} is neither surely true nor surely false "
                        f"on entering it (t in [{branch.time.range()[0]:.4g}, {branch.time.range()[1]:.4g}])"
                    )
                if v:
                    enabled.append(ref)
            if not enabled:
                for inv in vector.invariants:
                    if self.decider.decide(inv, branch.state, branch.time) is not True:
                        raise Abort(f"an invariant of {self.mode_text(branch.modes)} may fail on entry", split_may_help=False)
                return True
            for ref in enabled[1:] if not self.opt.first_enabled else ():
                fork = _Branch(
                    branch.modes, list(branch.state), branch.time, branch.jumps, list(branch.path), params=branch.params
                )
                stack.append(self.jump(fork, ref))
            self.jump(branch, enabled[0], in_place=True)
        raise Abort(f"more than {self.opt.max_chain} jumps at one instant (Zeno)", split_may_help=False)

    def jump(self, branch: _Branch, ref: Transition, in_place: bool = False) -> _Branch:
        new_state = list(branch.state)
        for var, e in ref.resets:
            try:
                new_state[self.var_names.index(var)] = self.evaluation.real(e, branch.state, branch.time)
            except Unsupported as exc:
                raise Abort(f"reset of {var}: {exc.args[0]}", split_may_help=False) from None
        modes = list(branch.modes)
        modes[ref.automaton] = ref.target
        out = (
            branch if in_place else _Branch(branch.modes, new_state, branch.time, branch.jumps, branch.path, params=branch.params)
        )
        out.modes, out.state = tuple(modes), new_state
        out.jumps = branch.jumps + 1
        out.path = branch.path + [f"{ref.jump.automaton}.{ref.jump.target}"]
        self.max_jumps_seen = max(self.max_jumps_seen, out.jumps)
        if out.jumps > self.opt.max_jumps:
            raise Abort(f"more than {self.opt.max_jumps} jumps on one path", split_may_help=False)
        return out

    def at_rest(self, branch: _Branch) -> bool:
        vector = self.vectors[branch.modes]
        if not vector.rest_possible:
            return False
        f = self.evaluation.field(vector.flows)(branch.state, branch.time)
        return all(d.is_exact_zero for d in f)

    def follow(self, branch: _Branch, stack: list) -> bool:
        """Integrate one branch to the horizon (or to rest); True if it came to rest."""
        h = self.opt.step
        self.settle(branch, stack)
        while True:
            if branch.time.range()[0] >= self.horizon:
                return False
            if self.at_rest(branch):
                self.properties.at_rest(self.vectors[branch.modes], branch.state, branch.time)
                return True
            if self.opt.stop_when_satisfied and self.properties.all_satisfied():
                return False
            if self.opt.recentre and branch.deviation is None:
                branch.state = [x.recentred() for x in branch.state]
            vector = self.vectors[branch.modes]
            flows, jumps, invariants, props = vector.flows, vector.jumps, vector.invariants, vector.conditions
            field_fn = self.evaluation.field(flows)
            st = self._validated_step(field_fn, branch, self._toward_target(branch, h))
            h = st.h
            t_seg = branch.time + TM.variable(self.basis, self.basis.time_var, 0.0, st.h)
            hits = [ref for ref in jumps if self.decider.decide(ref.guard, st.segment, t_seg) is not False]
            if not hits:
                for inv in invariants:
                    if (
                        self.decider.decide(inv, st.segment, t_seg) is not True
                        and self.decider.decide(
                            self.decider.by_rate(inv, flows, branch.state, branch.time, st.segment, t_seg), st.segment, t_seg
                        )
                        is not True
                    ):
                        raise Abort(f"cannot show an invariant of {self.mode_text(branch.modes)} holds", split_may_help=True)
                self.properties.check_region(
                    vector, st.segment, t_seg, instant=False, start=StepStart(branch.state, branch.time, flows)
                )
                start = branch.state
                branch.state = self._carry(branch, st, field_fn, flows, t_seg)
                branch.time = branch.time.add_scalar(st.h)
                self.properties.check_region(vector, branch.state, branch.time, instant=True)
                h = min(self.opt.max_step, h * self._step_factor(start, st, branch.state), branch.step_cap)
                continue
            if len(hits) > 1:
                # two guards may hold in this step: a shorter one may separate their instants
                if st.h * 0.25 >= self.opt.min_step:
                    h = st.h * 0.25
                    continue
                raise Abort(f"two guards of {self.mode_text(branch.modes)} may become true in the same step")
            self.cross(branch, hits[0], field_fn, jumps, invariants, props, stack, h)
            self.settle(branch, stack)
            h = self.opt.step

    def _toward_target(self, branch: _Branch, h: float) -> float:
        """The step shortened to end at the next target instant (options.targets) it would pass."""
        if not self.opt.targets:
            return h
        t_lo, t_hi = branch.time.range()
        t_mid = 0.5 * (t_lo + t_hi)
        for target in self.opt.targets:
            if target - t_hi > self.opt.min_step and target - t_mid < h:
                return target - t_mid
        return h

    def _step_factor(self, start: list[TM], st, end: list[TM]) -> float:
        """The next step's length over this one's: local error control while a Lohner deviation
        is carried. The error a step adds (the core step's own remainder) per unit time, relative
        to each state's spread, is kept near ``step_rtol``: above it the step shrinks (not below
        ``step_floor``), well below it the step grows by 1.25; plain steps always grow by 1.25
        (their remainder's growth is mostly the flow's, which no shorter step removes).
        The truncation of a Taylor model in the initial values makes this error fall with the
        step: the Van der Pol orbit lost its precision by t = 3 at the steps pure growth chose."""
        rtol = self.opt.step_rtol
        local = self._last_local
        if rtol <= 0 or local is None:
            return 1.25
        worst = 0.0
        for err, x in zip(local, end):
            lo, hi = x.poly_range()
            scale = max(hi - lo, self.opt.step_atol * max(1.0, abs(lo), abs(hi)))
            worst = max(worst, err / (st.h * scale))
        if worst > rtol:
            return max(0.5, math.sqrt(rtol / worst), self.opt.step_floor / st.h)
        return 1.25 if worst < 0.25 * rtol else 1.0

    # ------------------------------------------------------------ Lohner remainders

    def _carry(self, branch: _Branch, st, field_fn, flows, t_seg) -> list[TM]:
        """The state at the end of step ``st``: the step's own end while remainders are tiny, then
        core plus Lohner deviation (carry.py). Keeps ``branch.deviation`` in step with the state."""
        self._last_local = None
        if not self.opt.lohner:
            return st.end
        start = branch.state
        deviation = branch.deviation if branch.carried is start else None
        t0 = branch.time
        time_at = lambda hh, t0=t0: t0 + TM.variable(self.basis, self.basis.time_var, 0.0, hh)  # noqa: E731
        out = carry(
            start,
            deviation,
            st,
            field_fn,
            time_at,
            lambda segment: self._jacobian_enclosure(branch.modes, flows, segment, t_seg, st.h),
            above=self.opt.lohner_above,
            rate=self.opt.lohner_rate,
            fixed=[i for i, name in enumerate(self.var_names) if name not in flows],
        )
        if out is None:
            return st.end
        self._last_local = out.local
        self.steps += out.steps
        if out.deviation is None:
            branch.deviation, branch.carried, branch.step_cap = None, None, math.inf
            return out.state
        branch.deviation, branch.carried = out.deviation, out.state
        branch.step_cap = self.opt.lohner_rho / out.norm if out.norm > 0 else math.inf
        return out.state

    def _jacobian_entries(self, modes, flows):
        """The nonzero entries (i, j, d f_i / d x_j) of the flow's Jacobian, or None."""
        if modes not in self._jacobians:
            entries = []
            for i, name in enumerate(self.var_names):
                e = flows.get(name)
                if e is None:
                    continue
                for j, wrt in enumerate(self.var_names):
                    try:
                        d = derivative(e, Op.VAR, wrt)
                    except NotDifferentiable:
                        entries = None
                        break
                    if not (d.op is Op.NUM and d.payload == 0):
                        entries.append((i, j, d))
                if entries is None:
                    break
            self._jacobians[modes] = entries
        return self._jacobians[modes]

    def _jacobian_enclosure(self, modes, flows, segment: list[TM], t_seg: TM, h: float | None = None) -> IMat | Averaged | None:
        """An interval matrix enclosing df/dx over the step's tube (None if it has no bounded one);
        given the step's length h, also an enclosure of its integral over the step along every
        run (``lohner.Averaged``): each entry that depends on the state is a Taylor model in the
        initial values and the step's time, integrated over the step, so the set's motion during
        the step averages out instead of widening the entry."""
        entries = self._jacobian_entries(modes, flows)
        if entries is None:
            return None
        box = {name: _interval(x) for name, x in zip(self.var_names, segment)}
        params = {name: _interval(x) for name, x in self.evaluation.params.items()}
        n = len(self.var_names)
        lo, hi = [[0.0] * n for _ in range(n)], [[0.0] * n for _ in range(n)]
        for i, j, d in entries:
            try:
                iv = evaluate_interval(d, variables=box, params=params, consts=self.interval_consts, time=_interval(t_seg))
            except (DomainError, ArithmeticError):
                return None
            if not isinstance(iv, Interval) or not iv.is_bounded:
                return None
            lo[i][j], hi[i][j] = iv.lo, iv.hi
        A = IMat.from_bounds(lo, hi)
        if h is None or not self.opt.average_jacobian:
            return A
        first = A.scale(h)
        flo, fhi = first.lo.copy(), first.hi.copy()
        env = self.evaluation.env(segment)
        for i, j, d in entries:
            if is_static(d):
                continue
            try:
                a = self.evaluation.ev.evaluate(d, env, t_seg)
            except (Unsupported, ArithmeticError):
                continue
            # the runs from the start set are in the tube at each instant, so A along each of
            # them is in a's set at (d, s): its integral over the step is in h int_0^1 a ds
            r = a.integrate_time(h).at_time(1.0).range()
            flo[i, j], fhi[i, j] = max(flo[i, j], r[0]), min(fhi[i, j], r[1])
        if np.any(flo > fhi):
            return A
        return Averaged(A, IMat.from_bounds(flo, fhi))

    def _validated_step(self, field_fn, branch: _Branch, h: float):
        if self.steps > self.opt.max_steps:
            raise Abort(
                f"more than {self.opt.max_steps} flowpipe steps (reached t = {branch.time.range()[0]:.4g})", split_may_help=False
            )
        if self.opt.deadline is not None and _time.perf_counter() > self.opt.deadline:
            raise Abort(f"time limit reached at t = {branch.time.range()[0]:.4g}", split_may_help=False)
        worst = max(max(-x.rem[0], x.rem[1]) for x in branch.state)
        if worst > self.opt.max_remainder:
            # interval remainders grow on stiff, damped flows (e.g. the PD wheel loop): the box
            # wraps each step although the solutions contract; report it instead of crawling on
            # (a smaller box has smaller nonlinear terms, and a smaller spread of speeds in a
            # crossing in the guard's coordinate: splitting may help, now that the stiff loops
            # this once stopped at are carried by Lohner deviations)
            raise Abort(
                f"precision lost in {self.mode_text(branch.modes)} at t = {branch.time.range()[0]:.4g}: "
                f"the remainder grew to {worst:.3g}"
            )
        while h >= self.opt.min_step:
            t0 = branch.time
            st = flow_step(
                field_fn, branch.state, h, lambda hh, t0=t0: t0 + TM.variable(self.basis, self.basis.time_var, 0.0, hh)
            )
            self.steps += 1
            if st is not None:
                return st
            h *= 0.5
        raise Abort(f"a flowpipe step of {self.mode_text(branch.modes)} cannot be validated at t = {branch.time.range()[0]:.4g}")

    # ------------------------------------------------------------ guard crossing

    def cross(self, branch: _Branch, ref: Transition, field_fn, jumps, invariants, props, stack, h) -> None:
        j, guard = ref.jump, ref.guard
        g_expr, atom, flows = self._crossing_atom(branch, guard, h)
        # window: from the current state until the atom holds for the whole box
        H = h
        for _ in range(self.opt.max_window_growth):
            st = self._validated_step(field_fn, branch, H)
            H = st.h
            end_time = branch.time.add_scalar(H)
            g_end = self.evaluation.real(g_expr, st.end, end_time).range()
            if g_end[0] > 0:
                break
            H *= 1.6
        else:
            # the box crosses over several steps (the step length is bounded, e.g. by a stiff
            # loop): follow it step by step and gather the states where the crossing can be
            if self.opt.rescale_crossings:
                try:
                    self._cross_rescaled(branch, ref, g_expr, atom, flows, field_fn, jumps, invariants, props)
                    return
                except Abort as exc:
                    if exc.split_may_help and self._split_branch(branch, stack, g_expr):
                        return  # both halves come back to this crossing, with half the spread
                    if not self.opt.gather_crossings:
                        raise
                    self.rescale_failures.append(exc.reason)
            if not self.opt.gather_crossings:
                raise Abort(
                    f"the guard of {j.automaton}.{j.source} -> {j.target} is not crossed by the whole box within a window"
                )
            self._cross_gathered(branch, ref, g_expr, atom, flows, field_fn, jumps, invariants, props, h)
            return
        t_seg = branch.time + TM.variable(self.basis, self.basis.time_var, 0.0, H)
        # on the whole window the guard is exactly its crossing atom (its other conditions settled)
        for value in (True, False):
            if self.decider.decide(substitute(guard, atom, value), st.segment, t_seg) is not value:
                raise Abort("a guard whose other conditions are not settled while it is crossed")
        # the guard function is increasing along the flow on the whole window
        lie = self._entry_and_rate(branch, ref, g_expr, flows)
        d_lo = self.evaluation.real(lie, st.segment, t_seg).range()[0]
        if not d_lo > 0:
            raise Abort(f"the guard of {j.automaton}.{j.source} -> {j.target} is not crossed transversally")
        self._window_quiet(branch, ref, jumps, [], st.segment, t_seg)  # the invariants up to the crossing, below
        # the crossing time sigma(d) in [0, 1] of the window, as a Taylor model
        G = self.evaluation.real(g_expr, st.segment, t_seg)
        sigma = self._root(G, d_lo * H)
        # properties on the window up to the crossing
        lam = TM.variable(self.basis, self.basis.time_var, 0.0, 1.0)
        upto = sigma.add_scalar(0.0)
        hi_sigma = TM(self.basis, upto.coeffs, (upto.rem[0], upto.rem[1]))
        before = [compose_time(x, hi_sigma * lam) for x in st.segment]
        t_before = branch.time + (hi_sigma * lam).scale(H)
        g_before = self.evaluation.real(g_expr, before, t_before)  # <= 0 before the crossing
        # the invariants must hold until the jump, not past it (where the window goes on); a
        # comparison of the crossing atom's two sides is decided by the atom being false there
        strict = atom.op in TRUE_ON_BOUNDARY  # false before the crossing: g < 0 (else g <= 0)
        before_jump = [while_below(inv, g_expr.args[0], g_expr.args[1], strict) for inv in invariants]
        self._window_quiet(branch, ref, [], before_jump, before, t_before, known=[g_before])
        self.properties.check_region(self.vectors[branch.modes], before, t_before, instant=False, known=[g_before])
        # the state at the crossing, then the reset
        # a variable with no flow keeps its model as it is (composing it would only add rounding:
        # a counter set by a reset stays exactly the value it was set to)
        state = [
            x0 if name not in flows else compose_time(x, sigma) for name, x0, x in zip(self.var_names, branch.state, st.segment)
        ]
        branch.time = branch.time + sigma.scale(H)
        branch.state = state
        self.properties.check_region(self.vectors[branch.modes], branch.state, branch.time, instant=True)
        self.jump(branch, ref, in_place=True)

    def _split_branch(self, branch: _Branch, stack: list, g_expr) -> bool:
        """Split the branch's part of the box in two where it stands (no analysis is repeated):
        the uncertain value on which the guard's value depends most is halved, every model
        (state, time, parameters) restricted to each half (taylor.restrict). The branch goes on
        with the lower half, the upper one is pushed on the stack. False when the pieces are
        used up or the guard does not depend on the uncertain values."""
        if self.pieces >= self.opt.max_pieces or not self.dims:
            return False
        G = self.evaluation.real(g_expr, branch.state, branch.time)
        e = self.basis.exponents
        weights = [float(np.abs(G.coeffs[e[:, k] > 0]).sum()) for k in range(len(self.dims))]
        k = max(range(len(weights)), key=weights.__getitem__)
        if not weights[k] > 0:
            return False
        params = branch.params if branch.params is not None else self.evaluation.params
        halves = []
        for lo, hi in ((-1.0, 0.0), (0.0, 1.0)):
            halves.append(
                (
                    [restrict(x, k, lo, hi) for x in branch.state],
                    restrict(branch.time, k, lo, hi),
                    {n: restrict(x, k, lo, hi) for n, x in params.items()},
                )
            )
        (state_a, time_a, params_a), (state_b, time_b, params_b) = halves
        stack.append(_Branch(branch.modes, state_b, time_b, branch.jumps, list(branch.path), params=params_b))
        branch.state, branch.time, branch.params = state_a, time_a, params_a
        branch.deviation, branch.carried, branch.step_cap = None, None, math.inf
        self.evaluation.params = params_a
        self.pieces += 1
        return True

    def _cross_rescaled(self, branch: _Branch, ref: Transition, g_expr, atom, flows, field_fn, jumps, invariants, props) -> None:
        """A crossing spread over several steps, followed in the guard's own coordinate (rescale.py):
        every run meets the surface at the same value of the new independent variable, with its
        crossing instant a Taylor model in the initial values. The tube from the window's start
        to the surface is checked as a single window is: the guard is its crossing atom there,
        the other guards stay off, the invariants and the properties hold (g <= 0 on it)."""
        guard, name = ref.guard, ref.name
        lie = self._entry_and_rate(branch, ref, g_expr, flows)
        if not self.evaluation.real(lie, branch.state, branch.time).range()[0] > 0:
            # (a guard some runs only touch: no coordinate change can help, nor can halving the box)
            raise Abort(f"the guard of {name} may be met tangentially", split_may_help=False)
        distance = -self.evaluation.real(g_expr, branch.state, branch.time)  # > 0 for the whole box

        def rate(state, time):
            return self.evaluation.real(lie, state, time)

        def on_step(st) -> None:
            seg, t_seg = st.segment[:-1], st.segment[-1]
            worst = max(max(-x.rem[0], x.rem[1]) for x in st.end)
            if worst > self.opt.max_remainder:
                raise Abort(f"precision lost crossing {name} in the guard's coordinate: the remainder grew to {worst:.3g}")
            self.steps += 1
            if self.steps > self.opt.max_steps:
                raise Abort(
                    f"more than {self.opt.max_steps} flowpipe steps (reached t = {t_seg.range()[0]:.4g})", split_may_help=False
                )
            if self.opt.deadline is not None and _time.perf_counter() > self.opt.deadline:
                raise Abort(f"time limit reached at t = {t_seg.range()[0]:.4g}", split_may_help=False)
            for value in (True, False):
                if self.decider.decide(substitute(guard, atom, value), seg, t_seg) is not value:
                    raise Abort("a guard whose other conditions are not settled while it is crossed")
            self._window_quiet(branch, ref, jumps, invariants, seg, t_seg, known=[self.evaluation.real(g_expr, seg, t_seg)])
            tubes.append((seg, t_seg))

        tubes: list = []  # the properties are checked once the surface is reached (a failed try leaves no trace)

        tau_at = lambda hh: TM.variable(self.basis, self.basis.time_var, 0.0, hh)  # noqa: E731
        jacobian = self._tau_jacobian(branch.modes, flows, lie, distance) if self.opt.lohner else None
        try:
            state, time, _ = to_surface(
                field_fn,
                rate,
                branch.state,
                branch.time,
                distance,
                tau_at,
                on_step,
                jacobian=jacobian,
                fixed=[i for i, n in enumerate(self.var_names) if n not in flows],
                lohner_above=self.opt.lohner_above,
                lohner_rate=self.opt.lohner_rate,
                lohner_rho=self.opt.lohner_rho,
                max_steps=self.opt.max_window_steps,
            )
        except ArithmeticError as exc:
            raise Abort(f"the crossing of {name} in the guard's coordinate: {exc}") from None
        before = max(x.rem[1] - x.rem[0] for x in branch.state)
        after = max(x.rem[1] - x.rem[0] for x in state)
        if self.pieces < self.opt.max_pieces and after > max(self.opt.rescale_growth * before, self.opt.lohner_above):
            # (a wide spread of speeds makes the remainders grow: halves would cross tighter)
            raise Abort(f"the remainders grew {after / max(before, 1e-300):.3g}-fold crossing {name} in the guard's coordinate")
        for seg, t_seg in tubes:
            self.properties.check_region(
                self.vectors[branch.modes], seg, t_seg, instant=False, known=[self.evaluation.real(g_expr, seg, t_seg)]
            )
        self.rescaled = True
        branch.state, branch.time = state, time
        self.properties.check_region(self.vectors[branch.modes], branch.state, branch.time, instant=True)
        self.jump(branch, ref, in_place=True)

    def _tau_jacobian(self, modes, flows, lie: Expr, distance: TM):
        """For the augmented field k (f, 1) over (x, t), k = c / L (rescale.py): a function of a
        tube enclosing its Jacobian k (df/d(x,t) - (f, 1) (dL/d(x,t)) / L), with the speed k kept
        as a scalar factor (lohner.Scaled), or None when some derivative is not available."""
        entries = self._jacobian_entries(modes, flows)
        if entries is None:
            return None
        n = len(self.var_names)
        try:
            by_time = [(i, derivative(flows[name], Op.TIME)) for i, name in enumerate(self.var_names) if name in flows]
            grad = [derivative(lie, Op.VAR, name) for name in self.var_names] + [derivative(lie, Op.TIME)]
        except NotDifferentiable:
            return None
        rows = [(i, flows[name]) for i, name in enumerate(self.var_names) if name in flows]
        params = {name: _interval(x) for name, x in self.evaluation.params.items()}
        c = _interval(distance)
        zero = Interval(0.0)

        def jac(segment: list[TM]) -> IMat | None:
            box = {name: _interval(x) for name, x in zip(self.var_names, segment[:-1])}
            time = _interval(segment[-1])

            def ev(e: Expr) -> Interval:
                iv = evaluate_interval(e, variables=box, params=params, consts=self.interval_consts, time=time)
                if not isinstance(iv, Interval) or not iv.is_bounded:
                    raise ArithmeticError("unbounded")
                return iv

            try:
                L = ev(lie)
                if not L.lo > 0:
                    return None
                k = c / L
                g = [ev(e) / L for e in grad]
                f = [zero] * n + [Interval(1.0)]
                for i, e in rows:
                    f[i] = ev(e)
                A = [[zero] * (n + 1) for _ in range(n + 1)]
                for i, j, d in entries:
                    A[i][j] = ev(d)
                for i, d in by_time:
                    A[i][n] = ev(d)
                M = [[A[i][j] - f[i] * g[j] for j in range(n + 1)] for i in range(n + 1)]
            except (DomainError, ArithmeticError):
                return None
            if not k.lo >= 0:
                return None
            return Scaled(
                IMat.from_bounds([[x.lo for x in row] for row in M], [[x.hi for x in row] for row in M]), float(k.lo), float(k.hi)
            )

        return jac

    def _cross_gathered(
        self, branch: _Branch, ref: Transition, g_expr, atom, flows, field_fn, jumps, invariants, props, h
    ) -> None:
        """A crossing spread over several steps: the state at the crossing is gathered as a box.

        Each step of the window is checked as a single window is (the guard is its crossing
        atom g >= 0, g increases, the other guards stay off, the invariants hold), so every run
        of the box crosses exactly once in it, at its first instant with g = 0. The properties
        are checked on the whole of every step (a superset of the states before the crossing).
        The states at the crossing lie in the parts of the steps where g may be 0: the steps'
        time ranges are cut in slices and the slices where g cannot be 0 are dropped; the box
        hull of the rest (and of their times) is the state the jump starts from. The functional
        dependence on the initial values ends there; from then on the Lohner deviation carries it.
        """
        guard, name = ref.guard, ref.name
        lie = self._entry_and_rate(branch, ref, g_expr, flows)
        gathered_lo = [math.inf] * len(self.var_names)
        gathered_hi = [-math.inf] * len(self.var_names)
        t_lo, t_hi = math.inf, -math.inf
        for _ in range(self.opt.max_window_steps):
            st = self._validated_step(field_fn, branch, min(h, branch.step_cap))
            h = st.h
            t_seg = branch.time + TM.variable(self.basis, self.basis.time_var, 0.0, st.h)
            for value in (True, False):
                if self.decider.decide(substitute(guard, atom, value), st.segment, t_seg) is not value:
                    raise Abort("a guard whose other conditions are not settled while it is crossed")
            if not self._positive_on(lie, st.segment, t_seg, self.opt.slice_depth):
                raise Abort(f"the guard of {name} is not crossed transversally")
            self._window_quiet(branch, ref, jumps, invariants, st.segment, t_seg)
            self.properties.check_region(self.vectors[branch.modes], st.segment, t_seg, instant=False)
            for seg, ts in self._slices_where_zero(g_expr, st.segment, t_seg, self.opt.slice_depth + 2):
                for i, x in enumerate(seg):
                    lo, hi = x.range()
                    gathered_lo[i], gathered_hi[i] = min(gathered_lo[i], lo), max(gathered_hi[i], hi)
                a, b = ts.range()
                t_lo, t_hi = min(t_lo, a), max(t_hi, b)
            end_time = branch.time.add_scalar(st.h)
            crossed = self.evaluation.real(g_expr, st.end, end_time).range()[0] > 0
            if crossed:
                break
            # (no instant check here: for runs that crossed already these states do not exist,
            # so they may not count for an 'eventually'; the segments were checked above)
            branch.state = self._carry(branch, st, field_fn, flows, t_seg)
            branch.time = end_time
        else:
            raise Abort(f"the guard of {name} is not crossed by the whole box within {self.opt.max_window_steps} steps")
        if not t_lo <= t_hi:
            raise Abort(f"the crossing of {name} was not located")
        gathered_lo, gathered_hi = self._on_surface(g_expr, gathered_lo, gathered_hi, t_lo, t_hi)
        self.gathered = True
        branch.state = [TM.interval(self.basis, float(lo), float(hi)) for lo, hi in zip(gathered_lo, gathered_hi)]
        branch.time = TM.interval(self.basis, float(t_lo), float(t_hi))
        self.properties.check_region(self.vectors[branch.modes], branch.state, branch.time, instant=True)
        self.jump(branch, ref, in_place=True)

    def _window_quiet(
        self, branch: _Branch, ref: Transition, jumps, invariants, segment: list[TM], t_seg: TM, known: list[TM] = ()
    ) -> None:
        """On a crossing window the other jumps stay disabled and the invariants hold (``known``:
        models K <= 0 on the region's true points, as in ``decide``)."""
        j = ref.jump
        for other in jumps:
            if other is not ref and self.decider.decide(other.guard, segment, t_seg) is not False:
                raise Abort(f"another guard of {self.mode_text(branch.modes)} may hold while {j.automaton}.{j.target} is crossed")
        for inv in invariants:
            if self.decider.decide(inv, segment, t_seg, known) is not True:
                raise Abort(f"cannot show an invariant of {self.mode_text(branch.modes)} holds on a crossing window")

    def _entry_and_rate(self, branch: _Branch, ref: Transition, g_expr, flows) -> Expr:
        """Check that no run of the box has crossed on entering the window; g's Lie derivative."""
        if not self.evaluation.real(g_expr, branch.state, branch.time).range()[1] < 0:
            raise Abort(f"the guard of {ref.name} holds for part of the box on entry")
        try:
            return lie_derivative(g_expr, flows, self.var_names)
        except NotDifferentiable as exc:
            raise Abort(f"guard not differentiable: {exc}", split_may_help=False) from None

    def _on_surface(self, g_expr, lo: list[float], hi: list[float], t_lo: float, t_hi: float):
        """The box narrowed to the guard's surface g = 0 where g is affine in the state: each
        variable x_i with a coefficient c_i away from 0 lies in -(g - c_i x_i) / c_i (interval
        arithmetic, outward rounded). Other guards leave the box as it is."""
        names = self.var_names
        try:
            slopes = {name: derivative(g_expr, Op.VAR, name) for name in names}
        except NotDifferentiable:
            return lo, hi
        if any(not is_static(d) for d in slopes.values()):
            return lo, hi
        params = {name: _interval(x) for name, x in self.evaluation.params.items()}
        time = Interval(float(t_lo), float(t_hi))
        box = [Interval(float(a), float(b)) for a, b in zip(lo, hi)]
        try:
            c = [evaluate_interval(slopes[n], params=params, consts=self.interval_consts, time=time) for n in names]
            for _ in range(2):
                for i, name in enumerate(names):
                    if c[i].contains(0.0):
                        continue
                    others = {n: box[k] for k, n in enumerate(names)}
                    others[name] = Interval(0.0)
                    rest = evaluate_interval(g_expr, variables=others, params=params, consts=self.interval_consts, time=time)
                    narrowed = box[i].intersect(-rest / c[i])
                    if narrowed is None:  # no state of the box is on the surface: keep the box
                        return lo, hi
                    box[i] = narrowed
        except (DomainError, ArithmeticError):
            return lo, hi
        return [b.lo for b in box], [b.hi for b in box]

    def _positive_on(self, expr, segment: list[TM], t_seg: TM, depth: int) -> bool:
        """``expr`` > 0 on the whole step, halving its time range up to ``depth`` times."""
        if self.evaluation.real(expr, segment, t_seg).range()[0] > 0:
            return True
        if depth <= 0:
            return False
        return all(
            self._positive_on(expr, [x.time_slice(s0, s1) for x in segment], t_seg.time_slice(s0, s1), depth - 1)
            for s0, s1 in ((0.0, 0.5), (0.5, 1.0))
        )

    def _slices_where_zero(self, g_expr, segment: list[TM], t_seg: TM, depth: int):
        """The time slices of a step (halved up to ``depth`` times) on which g may be 0."""
        g = self.evaluation.real(g_expr, segment, t_seg).range()
        if not (g[0] <= 0 <= g[1]):
            return []
        if depth <= 0:
            return [(segment, t_seg)]
        out = []
        for s0, s1 in ((0.0, 0.5), (0.5, 1.0)):
            out += self._slices_where_zero(g_expr, [x.time_slice(s0, s1) for x in segment], t_seg.time_slice(s0, s1), depth - 1)
        return out

    def _crossing_atom(self, branch: _Branch, guard: Expr, h: float):
        """The one comparison of the guard that changes in the coming window, as g >= 0."""
        flows = self.vectors[branch.modes].flows
        atoms = moving_comparisons(guard)
        st = self._validated_step(self.evaluation.field(flows), branch, h)
        t_seg = branch.time + TM.variable(self.basis, self.basis.time_var, 0.0, st.h)
        moving = [a for a in atoms if self.decider.decide(a, st.segment, t_seg) is None]
        if len(moving) != 1:
            where = f"{to_source(guard)} of {self.mode_text(branch.modes)} near t = {branch.time.range()[0]:.4g}"
            raise Abort(
                f"a guard whose crossing involves several conditions at once: {where}"
                if moving
                else f"a guard that is not crossed cleanly: {where}"
            )
        atom = moving[0]
        lhs, rhs = atom.args
        if atom.op in UPWARD:
            g = sub(lhs, rhs)
        elif atom.op in DOWNWARD:
            g = sub(rhs, lhs)
        elif atom.op is Op.EQ:
            lo, hi = (
                self.evaluation.real(lhs, branch.state, branch.time) - self.evaluation.real(rhs, branch.state, branch.time)
            ).range()
            g = sub(lhs, rhs) if hi < 0 else sub(rhs, lhs)
        else:
            raise Abort("a guard crossing on '!='", split_may_help=False)
        # the guard must be the atom: true when it is, false when not (other atoms fixed on the window)
        for value in (True, False):
            fixed = substitute(guard, atom, value)
            if self.decider.decide(fixed, st.segment, t_seg) is not value:
                raise Abort("a guard whose other conditions are not settled while it is crossed")
        return g, atom, flows

    def _root(self, G: TM, slope_lo: float) -> TM:
        """sigma(d) with G(d, sigma(d)) = 0, G increasing in sigma with slope >= slope_lo."""
        b = self.basis
        tv = b.time_var
        poly = TM(b, G.coeffs, (0.0, 0.0))
        # scalar root at d = 0 by bisection on the polynomial part
        at0 = [float(c) for c, e in zip(G.coeffs, b.exponents) if not any(e[:tv])]
        pows = [int(e[tv]) for e in b.exponents if not any(e[:tv])]

        def g0(s: float) -> float:
            return sum(c * s**p for c, p in zip(at0, pows))

        lo, hi = 0.0, 1.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if g0(mid) < 0:
                lo = mid
            else:
                hi = mid
        s0 = 0.5 * (lo + hi)
        deriv = sum(c * p * s0 ** (p - 1) for c, p in zip(at0, pows) if p > 0) or slope_lo
        sigma = TM.constant(b, s0)
        for _ in range(b.order + 2):
            clamped = TM(b, sigma.coeffs, (0.0, 0.0))
            try:
                val = compose_time(poly, clamped)
            except ValueError:
                raise Abort("the crossing time leaves its window") from None
            sigma = TM(b, (sigma - val.scale(1.0 / deriv)).coeffs, (0.0, 0.0))
        # rigorous bracket: G < 0 at sigma - rho and G > 0 at sigma + rho for every d
        try:
            residual = compose_time(G, TM(b, sigma.coeffs, (0.0, 0.0))).range()
        except ValueError:
            raise Abort("the crossing time leaves its window") from None
        rho = math.nextafter(max(abs(residual[0]), abs(residual[1])) / slope_lo, math.inf) * 1.01 + 1e-15
        lo_end = sigma.add_scalar(-rho).range()[0]
        hi_end = sigma.add_scalar(rho).range()[1]
        if lo_end < 0.0 or hi_end > 1.0:
            raise Abort("the crossing time cannot be placed inside its window")
        for sign in (-1.0, 1.0):
            probe = TM(b, sigma.add_scalar(sign * rho).coeffs, (0.0, 0.0))
            try:
                r = compose_time(G, probe).range()
            except ValueError:
                raise Abort("the crossing time leaves its window") from None
            if not (r[1] < 0 if sign < 0 else r[0] > 0):
                raise Abort("the crossing time cannot be bracketed (precision)")
        return TM(b, sigma.coeffs, (-rho, rho))


def _interval(x: TM) -> Interval:
    lo, hi = x.range()
    return Interval(float(lo), float(hi))
