"""Property bookkeeping along the flowpipe: what has been shown of each property so far.

Every region the analysis passes (a step's segment, the state at an instant) is checked
against every property up to its bound:

* ``always P``: P must be decided true on every region (else it is not shown);
* ``reachable Q``: Q must be decided false on every region (else it may be reached);
* ``eventually P within T``: P must be decided true on some region of each branch, at an
  instant every run passes (the state at an instant, or a time slice of a segment), by T.

A region undecided as a whole is cut in time slices first (``slice_depth``), then its bound is
sharpened (``sharpen_pieces``), before the property is given up.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from ...ir.nodes import Expr, PropertyKind
from ..numeric.taylor import TM
from .branch import Branch
from .decide import Decider
from .modes import ModeVector
from .options import ReachOptions
from .outcome import Abort, Coordinate, Region, RegionModels

# halvings in time of a kept region on which a recorded condition is undecided (``_record``)
RECORD_DEPTH = 4
# what a step that cannot decide an always / reachable property's condition says of it
_UNSHOWN = {PropertyKind.ALWAYS: "cannot show it holds", PropertyKind.REACHABLE: "possibly reached"}


@dataclass(frozen=True)
class PropertyGoal:
    """A property as reach is asked it: its condition (inlined) up to the bound."""

    name: str
    kind: PropertyKind
    condition: Expr
    bound: float
    # only recorded: the condition's truth on every region (Region.truths), never decided (an atom
    # of a temporal formula, decided on the regions: reach/temporal.py)
    recorded: bool = False
    # kind STL: the temporal formula (ir.temporal), decided on the box's regions once its analysis
    # ends (reach/temporal.py); ``atoms``: for each atom of it (ir.temporal.atoms' order), the
    # index of its recorded goal among the recorded goals
    formula: Any = None
    atoms: tuple[int, ...] = ()


@dataclass
class PropertyState:
    name: str
    kind: PropertyKind
    condition: Expr  # inlined
    bound: float  # check times up to this
    ok: bool = True  # always: no possible violation seen; reachable: no possible hit seen
    satisfied: bool = False  # eventually: satisfied on the current branch
    reason: str = ""
    witness: Witness | None = None  # eventually: where it was first shown to hold (the last branch's)
    recorded: bool = False  # PropertyGoal.recorded

    @classmethod
    def of(cls, goal: PropertyGoal) -> PropertyState:
        return cls(goal.name, goal.kind, goal.condition, goal.bound, recorded=goal.recorded)


@dataclass(frozen=True)
class Witness:
    """A region of the flowpipe on which a condition was decided true: a time range, the state's
    ranges there and the modes."""

    time: tuple[float, float]
    state: tuple[tuple[float, float], ...]  # per variable, in declaration order
    modes: str


@dataclass(frozen=True)
class StepStart:
    """The start of the step whose segment is being checked, for conditions decided by their rate
    (``Decider.by_rate``)."""

    state: list[TM]
    time: TM
    flows: dict[str, Expr]


class Properties:
    """The properties' states during one box's analysis (``props``, in the order of the
    conditions each mode vector specialises)."""

    def __init__(
        self, props: list[PropertyState], decider: Decider, options: ReachOptions, coordinates: tuple[Coordinate, ...] = ()
    ):
        self.props = props
        self.decider = decider
        self.opt = options
        self.regions: list[Region] | None = [] if options.record_regions else None
        self.coordinates = coordinates  # what the models' normalized variables stand for (record_models)
        self.branch: Branch | None = None  # the branch being followed
        self.blocking = ""  # where runs may stop at an invariant (may_block): a formula is then not shown

    def check_region(
        self,
        vector: ModeVector,
        state: list[TM],
        time: TM,
        *,
        instant: bool,
        known: Sequence[TM] = (),
        start: StepStart | None = None,
    ) -> None:
        """Check every property on a region of the mode vector ``vector``: the state at an instant
        (``instant``) or a step's segment. ``known``: models K <= 0 on the region's true points
        (``Decider.decide``); ``start``: the step's start, for a segment."""
        t_lo, t_hi = time.range()
        depth = 0 if instant else self.opt.slice_depth
        if self.regions is not None:  # the region itself is an enclosure of the runs (check --flowpipe)
            recorded = [cond for ps, cond in zip(self.props, vector.conditions, strict=True) if ps.recorded]
            self._record(vector, recorded, state, time, known, 0 if instant else RECORD_DEPTH)
        modes = vector.text
        for ps, cond in zip(self.props, vector.conditions):
            if t_lo > ps.bound or ps.recorded or ps.kind is PropertyKind.STL:
                continue  # (a formula is decided on the regions when the box ends)
            if ps.kind in _UNSHOWN:  # always: the condition must be decided true; reachable: false
                want = ps.kind is PropertyKind.ALWAYS
                if (
                    ps.ok
                    and not self._holds(cond, state, time, known, want, depth, ps.bound)
                    and not self._by_rate_is(want, cond, state, time, start)
                ):
                    ps.ok = False
                    ps.reason = f"{_UNSHOWN[ps.kind]} near t in [{t_lo:.4g}, {t_hi:.4g}]"
            elif not ps.satisfied and t_hi <= ps.bound:
                if instant and self.decider.decide(cond, state, time, known) is True:
                    self._satisfied(ps, state, time, modes)
                elif not instant and self.opt.eventually_slices > 0:
                    self._satisfied_on_slice(ps, cond, state, time, known, self.opt.eventually_slices, modes)

    def _by_rate_is(self, want: bool, cond: Expr, segment: list[TM], t_seg: TM, start: StepStart | None) -> bool:
        """On a step's segment (``start``: the step's start), the condition is decided ``want``
        with the comparisons that its rate decides replaced by their value (Decider.by_rate)."""
        if not start:
            return False
        by_rate = self.decider.by_rate(cond, start.flows, start.state, start.time, segment, t_seg)
        return self.decider.decide(by_rate, segment, t_seg) is want

    def _satisfied(self, ps: PropertyState, state: list[TM], time: TM, modes: str) -> None:
        ps.satisfied = True
        ps.witness = Witness(_floats(time.range()), tuple(_floats(x.range()) for x in state), modes)

    def _satisfied_on_slice(self, ps: PropertyState, cond, state, time, known, depth: int, modes: str) -> bool:
        """An eventually property decided true on the whole of some time slice of a segment (the
        run passes through that slice, so the condition holds at those instants)."""
        verdict = self.decider.decide(cond, state, time, known)
        if verdict is True:
            self._satisfied(ps, state, time, modes)
            return True
        if verdict is False or depth <= 0:  # false on the whole region: on every slice too
            return False
        for s0, s1 in ((0.0, 0.5), (0.5, 1.0)):
            part = [x.time_slice(s0, s1) for x in state]
            if self._satisfied_on_slice(
                ps, cond, part, time.time_slice(s0, s1), [k.time_slice(s0, s1) for k in known], depth - 1, modes
            ):
                return True
        return False

    def _record(self, vector: ModeVector, recorded: list[Expr], state, time: TM, known, depth: int) -> None:
        """The region kept (check --flowpipe, temporal formulas), with the truth of each recorded
        condition on it; where one is undecided, its halves in time instead, down to ``depth``
        halvings (each half holds the same runs at the same times as its part of the region, so
        the halves together enclose what the region does, with finer truths)."""
        truths = tuple(self._truth(cond, state, time, known) for cond in recorded)
        if 0 in truths and depth > 0:
            for s0, s1 in ((0.0, 0.5), (0.5, 1.0)):
                part = [x.time_slice(s0, s1) for x in state]
                self._record(vector, recorded, part, time.time_slice(s0, s1), [k.time_slice(s0, s1) for k in known], depth - 1)
            return
        assert self.regions is not None
        models = self._models(state, time) if self.opt.record_models else None
        self.regions.append(Region(time.range(), tuple(vector.names.items()), tuple(x.range() for x in state), models, truths))

    def _truth(self, cond, state, time, known) -> int:
        """The condition on the whole region: 1 true, -1 false, 0 undecided (the plain bounds:
        ``_record`` halves the region in time where they leave it open, which sharpens them at a
        fraction of the cost of sharpen.py's bisections on every piece)."""
        value = self.decider.decide(cond, state, time, known)
        return 1 if value is True else -1 if value is False else 0

    def _holds(self, cond, state, time, known, want: bool, depth: int, bound: float) -> bool:
        """The condition is decided ``want`` on the region's instants up to ``bound``, halving its
        time range up to depth times (parts entirely past the bound need nothing)."""
        decide = self.decider.decide
        if time.range()[0] > bound or decide(cond, state, time, known) is want:
            return True
        if depth <= 0:
            return self.opt.sharpen_pieces > 0 and decide(cond, state, time, known, sharpen=True) is want
        for s0, s1 in ((0.0, 0.5), (0.5, 1.0)):
            part = [x.time_slice(s0, s1) for x in state]
            if not self._holds(
                cond, part, time.time_slice(s0, s1), [k.time_slice(s0, s1) for k in known], want, depth - 1, bound
            ):
                return False
        return True

    # ------------------------------------------------------------ per branch

    def _models(self, state: list[TM], time: TM) -> RegionModels:
        """The region's Taylor models, with what their variables stand for on this branch."""
        branch = self.branch
        assert branch is not None
        coordinates = tuple(replace(c, piece=p) for c, p in zip(self.coordinates, branch.piece))
        return RegionModels(
            coordinates,
            tuple(branch.path),
            time.basis.exponents,
            (time.coeffs, time.rem),
            tuple((x.coeffs, x.rem) for x in state),
        )

    def begin_branch(self, branch: Branch) -> None:
        """An eventually property must be satisfied on each branch anew (unless it was shown on
        regions that hold the branch's runs: ``Branch.satisfied``)."""
        self.branch = branch
        for ps in self.props:
            ps.satisfied = ps.name in branch.satisfied

    def satisfied_names(self) -> frozenset[str]:
        """The eventually properties shown so far on the branch being followed."""
        return frozenset(ps.name for ps in self.props if ps.satisfied)

    def all_satisfied(self) -> bool:
        return all(ps.satisfied for ps in self.props)

    def at_rest(self, vector: ModeVector, state: list[TM], time: TM) -> None:
        """A branch at rest from ``time`` on: its state stays for ever. Every property is checked
        on the state over all later time; an eventually property may hold now or at a later
        instant up to its bound (a condition on time), at the targets or at the bound itself."""
        forever = TM(time.basis, time.coeffs, (time.rem[0], math.inf))
        self.check_region(vector, state, forever, instant=False)
        now_hi = time.range()[1]
        modes, targets = vector.text, self.opt.targets
        for ps, cond in zip(self.props, vector.conditions):
            if ps.kind is PropertyKind.EVENTUALLY and not ps.satisfied and now_hi <= ps.bound:
                later = [t for t in targets if now_hi < t < ps.bound] + [ps.bound]
                for when in [time] + [TM.constant(time.basis, t) for t in later if math.isfinite(t)]:
                    if self.decider.decide(cond, state, when) is True:
                        self._satisfied(ps, state, when, modes)
                        break

    def may_block(self, text: str, time: TM) -> None:
        """Runs may stop on this region (``time``: its time), at an invariant of the modes
        ``text`` where no jump need be enabled: an eventually property not yet satisfied on the
        branch is not shown (such a run ends without it)."""
        t_lo, t_hi = time.range()
        where = f"a run may stop at an invariant of {text} near t in [{t_lo:.4g}, {t_hi:.4g}] with no jump surely enabled"
        self.blocking = self.blocking or where
        for ps in self.props:
            if ps.kind is PropertyKind.EVENTUALLY and not ps.satisfied and ps.ok and t_lo <= ps.bound:
                ps.ok = False
                ps.reason = (
                    f"a run may stop at an invariant of {text} near t in [{t_lo:.4g}, {t_hi:.4g}] with no jump surely enabled"
                )

    def end_branch(self, path: str, *, left: bool = False) -> None:
        """An eventually property not satisfied on the branch just followed is not shown (unless
        the branch was ``left``: every run of it took a jump, each followed on its own branch,
        or stopped, which ``may_block`` saw)."""
        if left:
            return
        for ps in self.props:
            if ps.kind is PropertyKind.EVENTUALLY and not ps.satisfied and ps.ok:
                ps.ok = False
                ps.reason = f"not shown to hold by t = {ps.bound:g} on the path {path or 'with no jumps'}"

    def verdicts(self, aborted: Abort | None) -> tuple[dict[str, bool], dict[str, str]]:
        """Per property: decided, and if not, why (the abort's reason for one not yet failed)."""
        decided = {}
        reasons = {}
        for ps in self.props:
            decided[ps.name] = (ps.ok or ps.recorded) and aborted is None
            reasons[ps.name] = aborted.reason if aborted is not None and ps.ok else ps.reason
        return decided, reasons


def _floats(pair) -> tuple[float, float]:
    return float(pair[0]), float(pair[1])
