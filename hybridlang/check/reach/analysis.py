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

``Reach`` follows the branches of one box; its parts, each in its own module:

* ``modes.py``: each mode vector's flows, jumps, invariants and conditions, specialised once;
* ``evaluation.py``, ``decide.py``: Taylor-model values and three-valued decisions on a region;
* ``properties.py``: what has been shown of each property;
* ``stepping.py``: validated steps in time and the Lohner carry (``carry.py``, ``jacobian.py``);
* ``crossing.py``: a guard about to be crossed, and the strategies that cross it:
  ``crossing_single.py`` (within one step, ``roots.py``), ``crossing_rescaled.py`` (in the
  guard's coordinate, ``rescale.py``), ``split.py`` (halving the box there; also where
  precision is lost along a flow, back at a mark of the stay: ``_split_back``), and
  ``crossing_gathered.py`` (into a box);
* ``choices.py``: the jumps taken at any instant their guard may hold (may-jumps, guards that
  read an input), each window of them gathered into one branch.

Inputs (``input w in [a, b]``) are Taylor models with a zero polynomial and the remainder [a, b]
in every evaluation: a remainder stands for any function of the region's point with values in
it, so in each step's Picard operator the input is any function of time in its range, fresh at
every step (as Flow*'s time-varying uncertainties), never a constant of the run.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from ...ir.initial import conditions_in
from ...ir.modes import successor
from ...ir.nodes import System
from ...ir.printer import to_source
from ..numeric.interval import Interval, evaluate_interval
from ..numeric.interval import constant_enclosures as interval_constants
from ..numeric.taylor import TM, basis
from ..numeric.tmeval import Unsupported
from .branch import Branch
from .choices import Choices, Gathered, stay_bounds
from .crossing import CrossingChecks, CrossingParts
from .crossing_gathered import GatheredCrossing
from .crossing_rescaled import RescaledCrossing
from .crossing_single import SingleWindow
from .decide import Decider
from .dimensions import Dimension, input_enclosures, normalization, start_value
from .evaluation import Evaluation
from .flowpipe import Step, VectorField
from .jacobian import Jacobians
from .modes import ModeVector, ModeVectors, Transition
from .options import ReachOptions
from .outcome import Abort, BoxOutcome, Coordinate, PrecisionLost, Tally
from .properties import Properties, PropertyState, StepStart
from .split import Marks, Splitter
from .stepping import Stepper

# how a branch's follow ends
HORIZON, REST, LEFT = "horizon", "rest", "left"  # LEFT: every run of it jumped (or stopped) before


class Reach:
    """Analyse one box of initial values and parameters (given as Dimension ranges)."""

    def __init__(
        self,
        system: System,
        props: list[PropertyState],
        dims: list[Dimension],
        fixed: dict[str, tuple[float, float]],
        consts: dict[str, tuple[float, float]],
        horizon: float,
        options: ReachOptions,
    ):
        self.system = system
        self.horizon = horizon
        self.opt = options
        self.var_names = [v.name for v in system.variables]
        self.basis = b = basis(len(dims) + 1, *options.orders_for(len(dims)))
        self.initial = [start_value(b, dims, v.name, fixed) for v in system.variables]
        params = {p: start_value(b, dims, p, fixed) for p in system.parameters}
        # an input: any value of its range at each instant (in a flow, guard or invariant: any
        # function of time; in a reset, ``any in [a, b]`` included: any value at the jump)
        params.update({n: TM.interval(b, lo, hi) for n, (lo, hi) in input_enclosures(system, consts).items()})
        self.evaluation = evaluation = Evaluation(b, consts, self.var_names, params)
        self.tally = tally = Tally()
        midpoints = {n: 0.5 * (lo + hi) for n, (lo, hi) in consts.items()}
        self.vectors = ModeVectors(system, [p.condition for p in props], midpoints, may_choices=options.may_choices)
        self.decider = Decider(system, evaluation, options)
        self.dims = dims
        coordinates = tuple(Coordinate(d.kind.value, d.name, *normalization(d), (-1.0, 1.0)) for d in dims)
        self.properties = properties = Properties(props, self.decider, options, coordinates)
        interval_consts = interval_constants(system) if options.lohner else {}
        jacobians = Jacobians(evaluation, interval_consts, average=options.average_jacobian)
        self.stepper = stepper = Stepper(evaluation, self.vectors, jacobians, options, tally)
        self.checks = CrossingChecks(evaluation, self.decider, stepper)
        parts = CrossingParts(evaluation, properties, stepper, self.checks, options, tally)
        self.single = SingleWindow(parts)
        self.rescaled = RescaledCrossing(parts, jacobians)
        self.gathered = GatheredCrossing(parts, interval_consts)
        self.splitter = Splitter(evaluation, len(dims), options, tally)
        self.marks = Marks()  # the states the branch being followed passed, to split at (split.py)
        self.choices = Choices(evaluation, self.decider)
        self.on_time: Callable[[float], None] | None = None  # told the time reached after each step (progress)
        self.t_reached = 0.0  # the start of the step being taken (where an Abort leaves the enclosure)
        self.stack: list[Branch] = []  # the branches still to follow (covered_so_far)
        self.finished: float | None = None  # the outcome's covered, once run has ended

    def run(self) -> BoxOutcome:
        """Follow every branch of the box to the horizon (or to rest), or to the first Abort."""
        # a branch per initial vector whose ``initial COND`` may hold on the box (each covered
        # whole: a superset of its initial set)
        stack = [
            Branch(
                modes,
                list(self.initial),
                TM.constant(self.basis, 0.0),
                0,
                [],
                params=dict(self.evaluation.params),
                piece=((-1.0, 1.0),) * len(self.dims),
            )
            for modes in reversed(self.start_vectors())
        ]
        self.stack = stack
        all_rest = True
        paths: list[str] = []
        aborted = None
        covered = math.inf
        try:
            while stack:
                self.t_reached = stack[-1].time.range()[0]  # (before the pop: covered_so_far)
                branch = stack.pop()
                if branch.params is not None:
                    self.evaluation.params = branch.params
                self.properties.begin_branch(branch)
                end = self.follow(branch, stack)
                all_rest = all_rest and end != HORIZON  # (a branch left is followed on by its jumps)
                paths.append(" -> ".join(branch.path))
                self.properties.end_branch(paths[-1], left=end == LEFT)
        except Abort as exc:
            aborted = exc
            # enclosed up to where this branch stopped, and where the branches not followed fork
            covered = min([self.t_reached] + [b.time.range()[0] for b in stack])
            if self.tally.gathered and exc.split_may_help and not self.tally.rescale_failures:
                # smaller boxes would gather again, at the cost of a whole analysis each (unless
                # the crossing failed in the guard's coordinate, where a smaller spread helps)
                aborted = Abort(f"{exc.reason} (after a crossing gathered into a box)", split_may_help=False)
        self.finished = covered
        decided, reasons = self.properties.verdicts(aborted)
        tally = self.tally
        regions = self.properties.regions or []
        return BoxOutcome(
            decided,
            reasons,
            aborted,
            tally.steps,
            tally.max_jumps,
            all_rest and aborted is None,
            paths,
            regions,
            covered,
            self.properties.blocking,
        )

    def start_vectors(self) -> list[tuple[int, ...]]:
        """The initial vectors the box may start in: a vector whose initial conditions, with its
        mode tests decided (ir/initial.py), are decided false on an outward enclosure of the
        whole box holds no start of it and is left out; every other is followed from the whole
        box (sound: a superset of its part of the initial set)."""
        vectors = self.vectors.initial_vectors()
        if not self.system.initial_conditions:
            return vectors
        box = {n: Interval(*tm.range()) for n, tm in zip(self.var_names, self.initial)}
        params = {n: Interval(*tm.range()) for n, tm in self.evaluation.params.items() if n in self.system.parameters}
        consts = interval_constants(self.system)
        kept = []
        for modes in vectors:
            names = self.vectors.graph.vector(modes).names
            truths = []
            for e in conditions_in(self.system, names):
                try:
                    truths.append(evaluate_interval(e, variables=box, params=params, consts=consts, time=Interval(0)))
                except ArithmeticError:  # (a condition with no value on part of the box: it may hold)
                    truths.append(None)
            if not any(t is False for t in truths):
                kept.append(modes)
        return kept

    def covered_so_far(self) -> float:
        """The time up to which the regions recorded so far hold every run of the box, read
        while the analysis runs (a check stopped in the middle: boxes.Partial)."""
        if self.finished is not None:
            return self.finished
        return min([self.t_reached] + [b.time.range()[0] for b in list(self.stack)])

    # ------------------------------------------------------------ instants and jumps

    def settle(self, branch: Branch, stack: list[Branch]) -> bool:
        """Take the zero-time jumps enabled now (each further choice forks a branch onto the
        stack), until none is enabled; the invariants must then hold. A choice that may be taken
        now while an urgent jump is forks a branch too (with none enabled, the first step's
        segment, from this instant, holds it: choices.py). False: the branch holds no run (in
        modes with choices, an invariant surely false on entry)."""
        for _ in range(self.opt.max_chain):
            vector = self.vectors[branch.modes]
            self.properties.check_region(vector, branch.state, branch.time, instant=True)
            enabled = self._enabled(branch, vector)
            if not enabled:
                if not all(self.decider.decide(inv, branch.state, branch.time) is True for inv in vector.invariants):
                    # a zero-time chain may pass through modes whose invariants fail: their
                    # choices at this instant are not in a first step's segment of the stay
                    self._choose_now(branch, stack)
                return self._entered(branch, vector)
            possible = [
                c
                for c in vector.choices
                if c not in enabled and self.decider.decide(c.guard, branch.state, branch.time) is not False
            ]
            for transition in (enabled[1:] if not self.opt.first_enabled else []) + possible:
                stack.append(self.jump(self._forked(branch), transition))
            self.jump(branch, enabled[0], in_place=True)
        raise Abort(f"more than {self.opt.max_chain} jumps at one instant (Zeno)", split_may_help=False)

    def _entered(self, branch: Branch, vector: ModeVector) -> bool:
        """The invariants on entering the modes: where they may fail the runs may stop there
        (``may_block``; their states at this instant were checked), and a branch on which one
        surely fails holds no run past this instant."""
        for inv in vector.invariants:
            truth = self.decider.decide(inv, branch.state, branch.time)
            if truth is True:
                continue
            self.properties.may_block(vector.text, branch.time)
            if truth is False:
                return False
        return True

    def _forked(self, branch: Branch) -> Branch:
        """A copy of the branch to follow another jump from (the branches counted)."""
        self._count_branch()
        return branch.fork()

    def _count_branch(self) -> None:
        self.tally.branches += 1
        if self.tally.branches > self.opt.max_branches:
            raise Abort(f"more than {self.opt.max_branches} branches (choices of jumps) in one box", split_may_help=False)

    def _enabled(self, branch: Branch, vector: ModeVector) -> list[Transition]:
        """The urgent jumps whose guards surely hold now (each must be decided one way or the
        other), then those whose guard reads an input and holds now for every value of it."""
        enabled = []
        for transition in vector.jumps:
            v = self.decider.decide(transition.guard, branch.state, branch.time)
            if v is None:
                t_lo, t_hi = branch.time.range()
                raise Abort(
                    f"the guard {to_source(transition.guard)} of {vector.text} is neither surely true nor surely false "
                    f"on entering it (t in [{t_lo:.4g}, {t_hi:.4g}])"
                )
            if v:
                enabled.append(transition)
        for transition in vector.choices:
            if not transition.jump.may and self.decider.decide(transition.guard, branch.state, branch.time) is True:
                enabled.append(transition)
        return enabled

    def jump(self, branch: Branch, transition: Transition, in_place: bool = False) -> Branch:
        """The branch after the jump (``in_place``: the branch itself, else a new one): the resets
        applied to the state it leaves, the target mode entered."""
        new_state = list(branch.state)
        for var, e in transition.resets:
            try:
                new_state[self.var_names.index(var)] = self.evaluation.real(e, branch.state, branch.time)
            except Unsupported as exc:
                raise Abort(f"reset of {var}: {exc.args[0]}", split_may_help=False) from None
        modes = successor(branch.modes, transition.move)
        out = (
            branch
            if in_place
            else Branch(branch.modes, new_state, branch.time, branch.jumps, branch.path, params=branch.params, piece=branch.piece)
        )
        out.modes, out.state = tuple(modes), new_state
        out.jumps = branch.jumps + 1
        out.path = branch.path + [transition.path_text]
        self.tally.max_jumps = max(self.tally.max_jumps, out.jumps)
        if out.jumps > self.opt.max_jumps:
            raise Abort(f"more than {self.opt.max_jumps} jumps on one path", split_may_help=False)
        return out

    def at_rest(self, branch: Branch) -> bool:
        """Every flow of the mode vector is exactly zero on the branch's state (ir/rest.py)."""
        vector = self.vectors[branch.modes]
        if not vector.rest_possible:
            return False
        f = self.evaluation.field(vector.flows)(branch.state, branch.time)
        return all(d.is_exact_zero for d in f)

    # ------------------------------------------------------------ flowing

    def follow(self, branch: Branch, stack: list[Branch]) -> str:
        """Integrate one branch to the horizon (HORIZON), to rest (REST), or until every run of
        it has left its modes by a choice (LEFT: the stay ends at an invariant)."""
        h = self.opt.step
        self.t_reached = branch.time.range()[0]
        self.marks.clear()
        pending: dict[Transition, Gathered] = {}  # the choices' windows open on the current modes
        stepped = False  # a step was taken since the modes were entered (its segment holds its instants)
        if not self.settle(branch, stack):
            return LEFT
        while True:
            t_reached = self.t_reached = branch.time.range()[0]
            if self.on_time is not None:
                self.on_time(t_reached)
            if t_reached >= self.horizon:
                self._take(list(pending.values()), branch, stack)
                if not stepped and t_reached <= self.horizon:  # entered at the horizon: its choices then
                    self._choose_now(branch, stack)
                return HORIZON
            if self.at_rest(branch):
                self.properties.at_rest(self.vectors[branch.modes], branch.state, branch.time)
                return REST
            if self.opt.stop_when_satisfied and self.properties.all_satisfied():
                self._take(list(pending.values()), branch, stack)
                return HORIZON
            if self.opt.recentre and branch.deviation is None:
                branch.state = [x.recentred() for x in branch.state]
            if not self.vectors[branch.modes].choices:
                self.marks.note(branch, h, stepped, self.properties.satisfied_names())
            vector = self.vectors[branch.modes]
            field_fn = self.evaluation.field(vector.flows)
            try:
                st = self.stepper.first_step(field_fn, branch, self.stepper.toward_target(branch, h, self.horizon))
            except PrecisionLost as exc:
                h, stepped = self._split_back(branch, vector, stack, exc)
                continue
            h = st.h
            t_seg = self.evaluation.window(branch.time, st.h)
            hits = [t for t in vector.jumps if self.decider.decide(t.guard, st.segment, t_seg) is not False]
            if not hits:
                if vector.choices and st.h * 0.25 >= self.opt.choice_step and self._edge(vector, branch, st, t_seg, pending):
                    h = st.h * 0.25  # a window opens, or the stay ends, on this step: find where more closely
                    continue
                if vector.choices:
                    self._take(self.choices.gather(vector, branch.state, st.segment, t_seg, pending), branch, stack)
                advanced = self._advance(branch, vector, field_fn, st, t_seg)
                if advanced is None:  # no run stays past this step
                    self._take(list(pending.values()), branch, stack)
                    return LEFT
                h, stepped = advanced, True
                continue
            if len(hits) > 1:
                # two guards may hold in this step: a shorter one may separate their instants
                if st.h * 0.25 >= self.opt.min_step:
                    h = st.h * 0.25
                    continue
                raise Abort(f"two guards of {vector.text} may become true in the same step")
            # (the crossing's window is one on which no choice may be taken: crossing.quiet)
            self._take(list(pending.values()), branch, stack)
            pending.clear()
            self.cross(branch, hits[0], field_fn, vector, stack, h)
            if not self.settle(branch, stack):
                return LEFT
            h, stepped = self.opt.step, False

    def _split_back(self, branch: Branch, vector: ModeVector, stack: list[Branch], exc: PrecisionLost) -> tuple[float, bool]:
        """Precision was lost along the flow: the branch split back at its last mark whose
        remainders were small (split.py), going on from there with one half (the step to take
        and whether a step was taken in these modes); else the loss stops the box."""
        late = self.opt.raise_after is not None and branch.time.range()[0] >= self.opt.raise_after
        if late and self.tally.pieces == 0:  # the whole box, lost late: the caller raises the order first
            raise PrecisionLost(exc.reason, order_may_help=True) from None
        t_loss = branch.time.range()[0]
        if branch.lost_at is not None and t_loss <= branch.lost_at + 0.01 * self.horizon:
            # the piece got no further than the whole it was split from: the remainder kept from
            # before the mark is what is lost (VDP mu = 1: pieces split at t = 1.7 lose it at
            # 6.7-6.9 as the whole box does; its halves from t = 0 prove it): stop for the caller
            # to split the initial box from the start
            raise PrecisionLost(
                f"{exc.reason} (a piece split in the middle of the analysis got no further than t = {branch.lost_at:.4g})"
            ) from None
        mark = None
        if not vector.choices:  # (a stay with choices forks branches on its way: not gone back over)
            mark = self.splitter.split_back(branch, stack, self.marks, self.properties.satisfied_names())
        if mark is not None:
            stack[-1].lost_at = branch.lost_at = t_loss
            return mark.h, mark.stepped
        if self.tally.pieces >= self.opt.max_pieces and self.opt.max_pieces > 0:
            raise PrecisionLost(
                f"{exc.reason} (after {self.tally.pieces} split{'s' if self.tally.pieces != 1 else ''} of the box "
                "in the middle of its analysis: max_pieces)"
            ) from None
        raise exc

    def _edge(self, vector: ModeVector, branch: Branch, st: Step, t_seg: TM, pending: dict[Transition, Gathered]) -> bool:
        """On this step a choice's window opens (its guard may hold, and did not on the step
        before) or the stay ends (a condition of it surely fails at the step's end)."""
        decide = self.decider.decide
        if any(c not in pending and decide(c.guard, st.segment, t_seg) is not False for c in vector.choices):
            return True
        end_time = branch.time.add_scalar(st.h)
        return any(decide(c, st.end, end_time) is False for c in vector.stay)

    def _choose_now(self, branch: Branch, stack: list[Branch]) -> None:
        """Fork a branch for each choice that may be taken at the branch's current instant."""
        vector = self.vectors[branch.modes]
        for choice in vector.choices:
            if self.decider.decide(choice.guard, branch.state, branch.time) is not False:
                stack.append(self.jump(self._forked(branch), choice))

    def _take(self, windows: list[Gathered], branch: Branch, stack: list[Branch]) -> None:
        """Fork a branch that takes the jump of each choice's window, from its gathered box."""
        vector = self.vectors[branch.modes]
        for gathered in windows:
            start = self.choices.start(gathered, vector, branch)
            if start is not None:
                self._count_branch()
                stack.append(self.jump(start, gathered.transition, in_place=True))

    def _advance(self, branch: Branch, vector: ModeVector, field_fn: VectorField, st: Step, t_seg: TM) -> float | None:
        """Move the branch to the end of a step on which no urgent guard may hold (the properties
        are checked on it); the next step's length. The invariants bound the stay: where they may
        fail runs may have to jump (with choices) or stop (``may_block``: an eventually property
        is then not shown; the states the runs reached count, and the flowpipe followed past
        them is a superset of them), and None when a condition of the stay surely fails at the
        step's end (no run stays past it)."""
        decide = self.decider.decide
        shown = True  # every invariant holds on the whole step (then none can fail at its end)
        for inv in vector.invariants:
            if decide(inv, st.segment, t_seg) is True:
                continue
            by_rate = self.decider.by_rate(inv, vector.flows, branch.state, branch.time, st.segment, t_seg)
            if decide(by_rate, st.segment, t_seg) is True:
                continue
            shown = False
            # runs may stop here, at the invariant, with no jump (none may be taken on this step
            # without choices): the states they reached count, the flowpipe past them is a superset
            if not any(decide(c.guard, st.segment, t_seg) is True for c in vector.choices):
                self.properties.may_block(vector.text, t_seg)
        start = StepStart(branch.state, branch.time, vector.flows)
        # (with choices, a state outside the invariants is no run's: the properties are decided
        # on the states where they hold, K <= 0)
        known = self._stay_known(vector, st.segment, t_seg)
        self.properties.check_region(vector, st.segment, t_seg, instant=False, start=start, known=known)
        branch.state = self.stepper.carry(branch, st, field_fn, vector.flows, t_seg)
        branch.time = branch.time.add_scalar(st.h)
        if (vector.choices or not shown) and any(decide(c, branch.state, branch.time) is False for c in vector.stay):
            return None  # (no run is at the end state: nothing to check there)
        known = self._stay_known(vector, branch.state, branch.time)
        self.properties.check_region(vector, branch.state, branch.time, instant=True, known=known)
        return min(self.opt.max_step, st.h * self.stepper.step_factor(st, branch.state), branch.step_cap)

    def _stay_known(self, vector: ModeVector, state: list[TM], time: TM) -> list[TM]:
        """With choices, models K <= 0 at the states of the runs that stay (the invariants'
        comparisons: choices.stay_bounds), for ``Decider.decide``; none with urgent jumps only
        (there the invariants are shown to hold on the whole region)."""
        if not vector.choices:
            return []
        known = []
        for k in stay_bounds(vector):
            try:
                known.append(self.evaluation.real(k, state, time))
            except Unsupported:
                continue
        return known

    # ------------------------------------------------------------ guard crossing

    def cross(
        self, branch: Branch, transition: Transition, field_fn: VectorField, vector: ModeVector, stack: list[Branch], h: float
    ) -> None:
        """Cross the guard of ``transition`` that may hold in the coming step, and jump: within a
        single window if the whole box crosses in one step; else in the guard's coordinate,
        halving the box where it stands if that fails; else gathering the crossing into a box."""
        crossing = self.checks.find(branch, transition, vector, h)
        window = self.single.window(branch, crossing, field_fn, h)
        if window is not None:
            try:
                self.single.cross(branch, crossing, window)
            except Abort:
                # flows that read an input cross at instants each signal chooses: the input's
                # share of the remainder (its range, over the whole window) may defeat the
                # root's bracketing, where the strategies below follow the spread crossing
                if not self.stepper.flows_read_input(vector.flows):
                    raise
            else:
                self.jump(branch, transition, in_place=True)
                return
        # the box crosses over several steps (the step length is bounded, e.g. by a stiff
        # loop): follow it step by step and gather the states where the crossing can be
        if self.opt.rescale_crossings:
            try:
                self.rescaled.cross(branch, crossing, field_fn)
                # (the jump is inside the try, as it has always been: an Abort of the jump, a
                # reset not supported or too many jumps, falls to the gathering below)
                self.jump(branch, transition, in_place=True)
                return
            except Abort as exc:
                if exc.split_may_help and self.splitter.split(branch, stack, crossing.g):
                    return  # both halves come back to this crossing, with half the spread
                if not self.opt.gather_crossings:
                    raise
                self.tally.rescale_failures.append(exc.reason)
        if not self.opt.gather_crossings:
            raise Abort(f"the guard of {transition.name} is not crossed by the whole box within a window")
        self.gathered.cross(branch, crossing, field_fn, h)
        self.jump(branch, transition, in_place=True)
