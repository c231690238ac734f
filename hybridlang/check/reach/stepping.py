"""Validated flowpipe steps of a branch in time: their length, their budget, the Lohner carry.

A step (flowpipe.py) is tried at the length asked and halved until it validates; the state at
its end is the step's own end while remainders are tiny, then a core plus a Lohner deviation
(carry.py). The next step's length grows, or follows a local error target while a deviation is
carried (``step_factor``), and ends at the instants a validation aims at (``toward_target``).
"""

from __future__ import annotations

import math
import time as _time

from ...ir.nodes import Expr, Op, walk
from ..numeric.taylor import TM
from .branch import Branch
from .carry import carry
from .evaluation import Evaluation
from .flowpipe import Step, VectorField
from .flowpipe import step as flow_step
from .jacobian import Jacobians
from .modes import ModeVectors
from .options import ReachOptions
from .outcome import Abort, PrecisionLost, Tally

# the first step from an exact state is taken again shorter while its local error is over REJECT
# times step_rtol (Stepper.first_step), at most REJECTIONS times
REJECT = 4.0
REJECTIONS = 4


def _shorter(rtol: float, worst: float) -> float:
    """The factor of a step whose relative local error is ``worst``: the error of a step of
    order k falls as h^k, so a factor of (rtol / worst)^(1/2) aims below ``rtol`` (as
    ``Stepper._factor``), by at least a half and at most a quarter."""
    return min(0.5, max(0.25, math.sqrt(rtol / worst)))


class Stepper:
    def __init__(self, evaluation: Evaluation, vectors: ModeVectors, jacobians: Jacobians, options: ReachOptions, tally: Tally):
        self.evaluation = evaluation
        self.vectors = vectors
        self.jacobians = jacobians
        self.opt = options
        self.tally = tally
        self._last_local: list[float] | None = None  # the local error of the last carried step (see step_factor)
        self._input_norm: float | None = None  # ||df/dx|| over the last carried step, if its flows read an input
        self._reads_input: dict[int, bool] = {}  # per flows (by id): whether they read an input
        # the first carried step of those in a row that asked to shrink and got shorter (its
        # length and local error per unit time), and the length held because shrinking below it
        # did not lower that error (``_shrink``)
        self._shrunk: tuple[float, float, float] | None = None  # (... and the last length)
        self._hold: float | None = None

    def check_budget(self, t: float) -> None:
        """Stop a box that has used its steps or its time (reached ``t``): reported, never a hang."""
        if self.tally.steps > self.opt.max_steps:
            raise Abort(f"more than {self.opt.max_steps} flowpipe steps (reached t = {t:.4g})", split_may_help=False)
        if self.opt.deadline is not None and _time.perf_counter() > self.opt.deadline:
            raise Abort(f"time limit reached at t = {t:.4g}", split_may_help=False)

    def validated_step(self, field_fn: VectorField, branch: Branch, h: float) -> Step:
        """A validated step of length h or a shorter one (halved down to ``min_step``)."""
        self.check_budget(branch.time.range()[0])
        worst = max((max(-x.rem[0], x.rem[1]) for x in branch.state), default=0.0)
        # (where the flows read an input, the remainder holds what the input's range reaches,
        # not lost precision: the budgets of steps and time bound the work there)
        if worst > self.opt.max_remainder and not self.flows_read_input(self.vectors[branch.modes].flows):
            # interval remainders grow on stiff, damped flows (e.g. the PD wheel loop): the box
            # wraps each step although the solutions contract; report it instead of crawling on
            # (a smaller box has smaller nonlinear terms, and a smaller spread of speeds in a
            # crossing in the guard's coordinate: splitting may help, now that the stiff loops
            # this once stopped at are carried by Lohner deviations)
            raise PrecisionLost(
                f"precision lost in {self.vectors.text(branch.modes)} at t = {branch.time.range()[0]:.4g}: "
                f"the remainder grew to {worst:.3g}"
            )
        while h >= self.opt.min_step:
            st = flow_step(field_fn, branch.state, h, self.evaluation.time_at(branch.time))
            self.tally.steps += 1
            if st is not None:
                return st
            h *= 0.5
        raise Abort(
            f"a flowpipe step of {self.vectors.text(branch.modes)} cannot be validated at t = {branch.time.range()[0]:.4g}"
        )

    def first_step(self, field_fn: VectorField, branch: Branch, h: float) -> Step:
        """``validated_step``, and from a state whose remainders are all still tiny (the start of
        the analysis: the end's remainder is then the step's own local error) the step taken
        again shorter while that error per unit time, relative to each state's spread, is over
        ``REJECT`` times ``step_rtol`` (the length ``_shorter`` of it, not below
        ``step_floor``). The step control of ``_factor`` only begins once a deviation is
        carried, and every later split keeps this first remainder: VDP mu = 2's box took its
        first step of 0.05 with a remainder of 1.6e-3, where steps of 0.025 then added 3e-5
        each (verification/arch/FINDINGS.md)."""
        st = self.validated_step(field_fn, branch, h)
        rtol, floor = self.opt.step_rtol, self.opt.step_floor
        if rtol <= 0 or self.flows_read_input(self.vectors[branch.modes].flows):
            return st
        for _ in range(REJECTIONS):
            if st.h <= floor or any(x.rem[1] - x.rem[0] > self.opt.lohner_above for x in branch.state):
                return st
            worst = self._relative_error([x.rem[1] - x.rem[0] for x in st.end], st.end, st.h)
            if not worst > REJECT * rtol:
                return st
            st = self.validated_step(field_fn, branch, max(floor, st.h * _shorter(rtol, worst)))
        return st

    def carry(self, branch: Branch, st: Step, field_fn: VectorField, flows: dict[str, Expr], t_seg: TM) -> list[TM]:
        """The state at the end of step ``st``: the step's own end while remainders are tiny, then
        core plus Lohner deviation (carry.py). Keeps ``branch.deviation`` in step with the state."""
        self._last_local = self._input_norm = None
        if not self.opt.lohner:
            return st.end
        start = branch.state
        deviation = branch.deviation if branch.carried is start else None
        names = self.evaluation.var_names
        out = carry(
            start,
            deviation,
            st,
            field_fn,
            self.evaluation.time_at(branch.time),
            lambda segment: self.jacobians.enclosure(branch.modes, flows, segment, t_seg, st.h),
            above=self.opt.lohner_above,
            rate=self.opt.lohner_rate,
            fixed=[i for i, name in enumerate(names) if name not in flows],
            or_keep=self.flows_read_input(flows),
        )
        if out is None:
            return st.end
        self._last_local = out.local
        if self.flows_read_input(flows):
            self._input_norm = out.norm
        self.tally.steps += out.steps
        if out.deviation is None:
            branch.drop_deviation()
            return out.state
        branch.deviation, branch.carried = out.deviation, out.state
        branch.step_cap = self.opt.lohner_rho / out.norm if out.norm > 0 else math.inf
        return out.state

    def flows_read_input(self, flows: dict[str, Expr]) -> bool:
        """Whether these flows read an input (remembered per flows)."""
        key = id(flows)
        if key not in self._reads_input:
            self._reads_input[key] = any(n.op is Op.INPUT for e in flows.values() for n in walk(e))
        return self._reads_input[key]

    def step_factor(self, st: Step, end: list[TM]) -> float:
        """The next step's length over this one's (``_factor``); where the flows read an input,
        at most ``step_rtol / ||df/dx||``: the input enters each step's remainder whole (its
        range times the step), which no shorter step makes smaller, so the local error does not
        measure precision there; the remainder of the state that the input's term takes into
        the next steps' integrals adds about h ||df/dx|| of the input's part per unit time."""
        factor = self._factor(st, end)
        norm, rtol = self._input_norm, self.opt.step_rtol
        if norm is None or not norm > 0 or rtol <= 0:
            return factor
        return min(factor, max(self.opt.step_floor, rtol / norm) / st.h)

    def _factor(self, st: Step, end: list[TM]) -> float:
        """The next step's length over this one's: local error control while a Lohner deviation
        is carried. The error a step adds (the core step's own remainder) per unit time, relative
        to each state's spread, is kept near ``step_rtol``: above it the step shrinks (not below
        ``step_floor``), well below it the step grows by 1.25; plain steps always grow by 1.25
        (their remainder's growth is mostly the flow's, which no shorter step removes).
        The truncation of a Taylor model in the initial values makes this error fall with the
        step: the Van der Pol orbit lost its precision by t = 3 at the steps pure growth chose."""
        rtol = self.opt.step_rtol
        local = self._last_local
        if rtol <= 0 or local is None or self._input_norm is not None:
            return 1.25
        worst = self._relative_error(local, end, st.h)
        if worst > rtol:
            return self._shrink(st.h, worst)
        self._shrunk = None
        if worst < 0.25 * rtol:
            self._hold = None
            return 1.25
        return 1.0

    def _relative_error(self, local: list[float], end: list[TM], h: float) -> float:
        """The largest local error per unit time relative to its state's spread (at least
        ``step_atol`` of the state's size)."""
        worst = 0.0
        for err, x in zip(local, end):
            lo, hi = x.poly_range()
            scale = max(hi - lo, self.opt.step_atol * max(1.0, abs(lo), abs(hi)))
            worst = max(worst, err / (h * scale))
        return worst

    def _shrink(self, h: float, worst: float) -> float:
        """The factor of a step whose local error per unit time, ``worst``, is above
        ``step_rtol``: the step shrinks, unless shrinking it to a quarter lowered that error by
        less than 20% (the time's truncation, of order h^k in a step, k >= 5, would have fallen
        a hundredfold): then the error is the truncation in the initial values, whose share of a
        step is proportional to the step (LALO W = 0.1: the same 1.2e-2 at h = 0.044 and at
        h = 0.001), and the step goes back to the one the shrinking started from and is held
        there. (x' = x^2 at order 3 halves its error for a fifth of the step: it shrinks on, and
        needs the shorter steps to show x < 1.52 at t = 1.)"""
        rtol = self.opt.step_rtol
        before = self._shrunk  # (the first step of those in a row that asked to shrink and got shorter)
        if before is None or h >= before[2]:  # (a shrinking begins, or the step no longer shrinks)
            self._shrunk = (h, worst, h)
        elif h <= 0.25 * before[0] and worst >= 0.8 * before[1]:
            self._hold, self._shrunk = before[0], None
        else:
            self._shrunk = (before[0], before[1], h)
        factor = max(0.5, math.sqrt(rtol / worst), self.opt.step_floor / h)
        return factor if self._hold is None else max(factor, self._hold / h)

    def toward_target(self, branch: Branch, h: float, end: float = math.inf) -> float:
        """The step shortened to end at the next target instant (options.targets) it would pass,
        or just past ``end`` (the horizon, so that the branch's earliest time passes it: a
        segment beyond it encloses states no property asks about, and an input's share of a
        segment's remainder, its range times the step, does not shrink on a slice of the
        segment's time)."""
        t_lo, t_hi = branch.time.range()
        if math.isfinite(end):
            stop = end + 1e-12 * max(1.0, abs(end))
            if stop - t_lo < h:
                h = max(stop - t_lo, self.opt.min_step)
        if not self.opt.targets:
            return h
        t_mid = 0.5 * (t_lo + t_hi)
        for target in self.opt.targets:
            if target - t_hi > self.opt.min_step and target - t_mid < h:
                return target - t_mid
        return h
