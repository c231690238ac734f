"""The checking methods as objects: each ``decide(state)`` tries the properties still open.

A method reads the check's shared ``CheckState`` (state.py): the subject, the options
with their budgets, and what is decided so far. It records a verdict with ``state.decide`` only
with its evidence (a validated run for violated / witnessed, a sound proof for proved /
unreachable), and otherwise says why it could not decide with ``state.note``; the time it
spends on a property is charged to that property (``state.timed``).
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, replace
from typing import Protocol

from ..errors import InternalError
from ..ir import temporal as tl
from ..ir.inputs import Pieces, with_piecewise
from ..ir.nodes import Property, PropertyKind
from .evidence.validate import Enclosures, Validator, validate
from .falsify.search import falsify_search, sample_interval
from .falsify.stl import property_outcome
from .formulas import FormulaProof, prove_formulas
from .reach.boxes import Partial, ReachSummary, reach_or_unsupported
from .reach.dimensions import constant_enclosures, uncertain_dimensions
from .reach.options import ReachOptions, auto_orders
from .reach.properties import PropertyGoal
from .smt.bmc import check_bmc
from .smt.induction import check_induction
from .state import CheckState, property_bound
from .subject import Subject, WithInputs, input_corners, switching_signals
from .verdict import Bound, Counterexample, EvidenceMethod, Method, Verdict

FAIL = {
    PropertyKind.ALWAYS: Verdict.VIOLATED,
    PropertyKind.EVENTUALLY: Verdict.VIOLATED,
    PropertyKind.REACHABLE: Verdict.WITNESSED,
    PropertyKind.STL: Verdict.VIOLATED,
}
HOLD = {
    PropertyKind.ALWAYS: Verdict.PROVED,
    PropertyKind.EVENTUALLY: Verdict.PROVED,
    PropertyKind.REACHABLE: Verdict.UNREACHABLE,
    PropertyKind.STL: Verdict.PROVED,
}
# why the proving methods leave a temporal formula (always [a, b], eventually [a, b], until) open
FORMULA_REFUSED = (
    "does not decide temporal formulas (reach proves them on its flowpipes, falsify refutes them with a validated run)"
)


class CheckMethod(Protocol):
    @property
    def method(self) -> Method: ...

    def decide(self, state: CheckState) -> None: ...


# ---------------------------------------------------------------- falsification


@dataclass(frozen=True)
class Falsification:
    """A search for a run that breaks the property (or hits it), reported only once
    ``evidence/validate.py`` has shown the run real, independently of the simulator.
    ``runs``: the search's budget of simulations; ``final``: say so when none was found."""

    runs: int
    final: bool
    method: Method = Method.FALSIFY

    def decide(self, state: CheckState) -> None:
        for prop in state.open():
            if prop.name in state.unvalidated:
                continue
            with state.timed(prop, "falsify"):
                search = falsify_search(
                    state.subject,
                    prop,
                    budget_runs=max(1, self.runs),
                    seed=state.options.seed,
                    deadline_s=state.options.falsify_budget,
                    accept=state.validators[prop.name],
                )
            cex = search.counterexample
            if cex is None and not search.rejected:
                cex = self._at_input_corners(state, prop)
            if cex is not None:
                # a formula is read at t = 0 on the run up to its horizon: the bound is that horizon
                at = property_bound(state.subject, prop) if prop.kind is PropertyKind.STL else cex.time
                state.decide(prop, FAIL[prop.kind], Bound(at), self.method, validated_text(cex), cex)
            elif search.rejected:
                if search.stopped_by == "unvalidated":
                    state.unvalidated.add(prop.name)
                count = len(search.rejected)
                state.note(
                    prop,
                    f"falsify: {count} counterexample{'s' if count != 1 else ''} found by simulation but not validated "
                    f"({search.rejected[0]})",
                )
            elif self.final:
                state.note(prop, f"falsify: no counterexample in {search.runs} run{'s' if search.runs != 1 else ''}")

    def _at_input_corners(self, state: CheckState, prop: Property) -> Counterexample | None:
        """The search again with the inputs at the ends of their ranges (constant signals: runs of
        the system), then under switching signals (each input jumping between the ends of its
        range at random instants: what a violation that no constant input reaches needs), each
        choice with its own validator (its runs are another system's: for switching signals the
        system with an automaton that switches them, ``ir.inputs.with_piecewise``)."""
        system = state.subject.system
        choices: list[dict[str, float | Pieces]] = [dict(c) for c in input_corners(system)]
        if choices:
            choices += switching_signals(system, property_bound(state.subject, prop), seed=state.options.seed)
        for values in choices:
            subject = WithInputs(state.subject, values)
            switched = any(not isinstance(v, (int, float)) for v in values.values())
            checked = with_piecewise(system, values) if switched else subject.system
            validator = Validator(
                checked, prop, seconds=state.options.validation_budget, shared=Enclosures(), runs_of=subject.system
            )
            with state.timed(prop, "falsify"):
                search = falsify_search(
                    subject,
                    prop,
                    budget_runs=max(1, self.runs // 4),
                    seed=state.options.seed,
                    deadline_s=state.options.falsify_budget / (1 + len(choices)),
                    accept=validator,
                )
            if search.counterexample is not None:
                return replace(search.counterexample, inputs=values)
        return None


# ---------------------------------------------------------------- induction


@dataclass(frozen=True)
class Induction:
    """An inductive invariant: a proof of an ``always`` or ``reachable`` property for all time."""

    explicit: bool  # the method asked for: say why an eventually property is not tried
    method: Method = Method.INDUCTION

    def decide(self, state: CheckState) -> None:
        for prop in state.open():
            if prop.kind is PropertyKind.STL:
                state.note(prop, f"induction: {FORMULA_REFUSED}")
                continue
            if prop.kind is PropertyKind.EVENTUALLY:
                if self.explicit:
                    state.note(prop, "induction: proves only always and reachable properties")
                continue
            with state.timed(prop, "induction"):
                result = check_induction(state.subject.system, prop, timeout_s=state.options.induction_budget)
            if result.verdict.decided:
                state.record(replace(result, seconds=state.spent[prop.name]))
            else:
                state.note(prop, result.reason)


# ---------------------------------------------------------------- bounded model checking


@dataclass(frozen=True)
class BoundedModelChecking:
    """Exact bounded model checking where every flow has a polynomial closed form; a
    counterexample z3 finds is validated like a simulated one before it is reported."""

    method: Method = Method.BMC

    def decide(self, state: CheckState) -> None:
        options = state.options
        for prop in state.open():
            if prop.kind is PropertyKind.STL:
                state.note(prop, f"bmc: {FORMULA_REFUSED}")
                continue
            with state.timed(prop, "bmc"):
                result = check_bmc(state.subject, prop, max_jumps=options.bmc_jumps, timeout_s=options.bmc_budget)
            if result.verdict.decided and result.counterexample is not None:
                # (the run z3 found gives each input one value: a constant signal, the others at their midpoints)
                subject = WithInputs(state.subject, result.counterexample.inputs)
                cex = as_replayed(subject, prop, result.counterexample)
                system = subject.system
                check = validate(system, prop, cex, targets=(cex.time,), seconds=options.validation_budget)
                state.spent[prop.name] += check.seconds
                if check.evidence is None:
                    state.note(prop, f"bmc: a counterexample found by z3 but not validated ({check.reason})")
                    continue
                cex = replace(cex, evidence=check.evidence)
                result = replace(result, counterexample=cex, reason=validated_text(cex))
            if result.verdict.decided:
                state.record(replace(result, seconds=state.spent[prop.name]))
            else:
                state.note(prop, f"bmc: {result.reason}")


# ---------------------------------------------------------------- reachability


@dataclass(frozen=True)
class Reachability:
    """Taylor-model flowpipes over the initial set, one pass for every open property (and one for
    the temporal formulas: formulas.py); what it leaves open, once more at the next orders over
    at most ``refine_boxes`` boxes (unless an order was asked for)."""

    method: Method = Method.REACH

    def decide(self, state: CheckState) -> None:
        subject, options = state.subject, state.options
        todo = [p for p in state.open() if p.kind is not PropertyKind.STL]
        formulas = [p for p in state.open() if p.kind is PropertyKind.STL]
        if not todo and not formulas:
            return
        deadline = _time.perf_counter() + options.reach_budget(len(todo) + len(formulas))
        asked = (options.order, options.space_order, options.time_order)
        passes: list[Pass] = [(asked, options.max_boxes)]
        if asked == (None, None, None):
            space, time = auto_orders(len(uncertain_dimensions(subject.system, constant_enclosures(subject.system))[0]))
            passes.append(((None, space + 1, time + 1), min(options.max_boxes, options.refine_boxes)))
        if todo:
            self._properties(state, passes, deadline)
        if formulas:
            self._formulas(state, formulas, passes, deadline)

    def _properties(self, state: CheckState, passes: list[Pass], deadline: float) -> None:
        subject, options = state.subject, state.options
        for k, ((order, space_order, time_order), max_boxes) in enumerate(passes):
            todo = [p for p in state.open() if p.kind is not PropertyKind.STL]
            if not todo or (k > 0 and _time.perf_counter() > deadline):
                break
            goals = reach_goals(subject, todo)
            label = _label(k, space_order, time_order)
            partial = Partial()
            if state.progress.pipe is not None:
                state.progress.pipe.running = partial
            with state.working_on(todo, label):
                summary = reach_or_unsupported(
                    subject.system,
                    goals,
                    max(property_bound(subject, p) for p in todo),
                    options=ReachOptions(
                        order=order,
                        space_order=space_order,
                        time_order=time_order,
                        step=options.step,
                        record_regions=options.flowpipe,
                        record_models=options.flowpipe_models,
                    ),
                    max_boxes=max_boxes,
                    executor=state.executor,
                    deadline=deadline,
                    progress=state.progress.report,
                    partial=partial,
                    raise_order=k == 0 and (order, space_order, time_order) == (None, None, None),
                )
            self._record(state, todo, summary, label)
            if options.flowpipe:
                state.keep_regions(summary.regions, summary.covered)

    def _formulas(self, state: CheckState, formulas: list[Property], passes: list[Pass], deadline: float) -> None:
        """Temporal formulas, on the regions of a pass of their own (formulas.py)."""
        subject, options = state.subject, state.options
        todo = formulas
        for k, ((order, space_order, time_order), max_boxes) in enumerate(passes):
            todo = [p for p in todo if p.name not in state.results]
            if not todo or (k > 0 and _time.perf_counter() > deadline):
                break
            label = _label(k, space_order, time_order)
            with state.working_on(todo, label):
                proof = prove_formulas(
                    subject.system,
                    todo,
                    options=ReachOptions(order=order, space_order=space_order, time_order=time_order, step=options.step),
                    max_boxes=max_boxes,
                    executor=state.executor,
                    deadline=deadline,
                    progress=state.progress.report,
                )
            self._record(state, todo, proof, label)

    def _record(self, state: CheckState, todo: list[Property], summary: ReachSummary | FormulaProof, label: str) -> None:
        share = summary.seconds / len(todo)
        for prop in todo:
            state.spent[prop.name] += share
            if not summary.decided[prop.name]:
                state.note(prop, f"{label}: {summary.reasons[prop.name]}")
                continue
            forever = summary.all_rest and prop.within is None and prop.kind is not PropertyKind.EVENTUALLY
            bound = Bound(None) if forever else Bound(property_bound(state.subject, prop))
            what = "Taylor-model flowpipes over the initial set"
            if prop.kind is PropertyKind.STL:  # (read at t = 0 on every run up to the formula's horizon)
                bound = Bound(tl.horizon(prop.formula))
                what = "the formula is true in three-valued logic on Taylor-model flowpipes of every run"
            boxes = f"{summary.boxes} box{'es' if summary.boxes != 1 else ''}"
            at = "" if label == "reach" else f", {label.removeprefix('reach at ')}"
            if summary.raised is not None:
                at = f", the whole box at orders {summary.raised[0]} (values) and {summary.raised[1]} (time)"
            state.decide(
                prop,
                HOLD[prop.kind],
                bound,
                self.method,
                f"{what} ({boxes}{at}, {share:.2f} s each property's share)",
            )


# a pass of reach: the orders asked (order, space_order, time_order; None: the defaults) and its boxes
Pass = tuple[tuple[int | None, int | None, int | None], int]


def _label(k: int, space_order: int | None, time_order: int | None) -> str:
    return "reach" if k == 0 else f"reach at orders {space_order} (values) and {time_order} (time)"


def reach_goals(subject, props: list[Property]) -> list[PropertyGoal]:
    """The properties as reach decides them: each condition with its lets inlined, and its bound."""
    if any(p.kind is PropertyKind.STL for p in props):
        raise InternalError("reach was given a temporal formula (it refuses them: methods.FORMULA_REFUSED)")
    return [PropertyGoal(p.name, p.kind, subject.system.inline(p.condition.expr), property_bound(subject, p)) for p in props]


# ---------------------------------------------------------------- counterexamples


def as_replayed(subject: Subject, prop: Property, cex: Counterexample) -> Counterexample:
    """The counterexample as ``simulate --replay`` will see it: the run's own first failing (or
    hitting) instant, jumps and explanation, instead of the instant a solver happened to pick."""
    run = subject.simulate(
        set=cex.initial, params=cex.params, until=cex.until, dt=sample_interval(cex.until), may=cex.may, seed=cex.seed
    )
    outcome = property_outcome(run, prop, subject.system, cex.until)
    confirmed = outcome.holds if prop.kind is PropertyKind.REACHABLE else not outcome.holds
    if not confirmed or outcome.time is None:
        return cex
    return replace(
        cex,
        time=float(outcome.time),
        robustness=float(outcome.robustness),
        explanation=outcome.explanation,
        events=tuple((float(e.time), e.automaton, e.source, e.target) for e in run.events),
    )


def validated_text(cex: Counterexample) -> str:
    assert cex.evidence is not None  # a counterexample is reported only with its evidence
    t0, t1 = cex.evidence.time
    if cex.evidence.method is EvidenceMethod.EXACT:
        return f"{cex.explanation} (validated by an exact z3 model of the run: t = {t0:.6g})"
    return f"{cex.explanation} (validated by an enclosure of the run: t in [{t0:.6g}, {t1:.6g}])"
