"""The checker's orchestration: which method decides which property, in what order.

``auto`` tries, per property: falsification (a false property fails fast with a concrete run,
reported only once validate.py has shown the run real by an independent enclosure),
then an inductive invariant (``always`` and ``reachable``: a proof for all time), then exact
bounded model checking when every flow has a polynomial closed form, then
Taylor-model reachability over the initial box (one pass for all remaining properties). A
verdict other than ``unknown`` is reported with the method that decided it; ``unknown`` says
why each method that was tried could not decide.
"""

from __future__ import annotations

import time as _time
from dataclasses import replace

from ..ir.nodes import Property, PropertyKind
from .evidence.validate import Validator, validate
from .falsify.search import falsify_search
from .options import CheckOptions
from .reach.boxes import ReachSummary, reach_properties
from .reach.dimensions import constant_enclosures, uncertain_dimensions
from .reach.options import ReachOptions, auto_order
from .reach.properties import PropertyGoal
from .smt.induction import check_induction
from .subject import Subject
from .verdict import Bound, PropertyResult, Verdict

REFINE_BOXES = 4  # boxes of the second reach pass, at the next Taylor model order

INDUCTION_TIMEOUT = 30.0  # seconds: an inductive proof is quick or not found
VALIDATION_TIMEOUT = 180.0  # seconds to validate one counterexample (validate.py; the PD robot over 16 s takes about a minute)
_FAIL = {
    PropertyKind.ALWAYS: Verdict.VIOLATED,
    PropertyKind.EVENTUALLY: Verdict.VIOLATED,
    PropertyKind.REACHABLE: Verdict.WITNESSED,
}
_HOLD = {
    PropertyKind.ALWAYS: Verdict.PROVED,
    PropertyKind.EVENTUALLY: Verdict.PROVED,
    PropertyKind.REACHABLE: Verdict.UNREACHABLE,
}


def property_bound(model: Subject, prop: Property) -> float:
    return prop.within.value if prop.within is not None else model.default_until()


def select(model: Subject, names: list[str] | None) -> list[Property]:
    props = list(model.system.properties)
    if not names:
        return props
    known = {p.name: p for p in props}
    missing = [n for n in names if n not in known]
    if missing:
        raise KeyError(f"no property {missing[0]!r} (properties: {', '.join(known) or 'none'})")
    return [known[n] for n in dict.fromkeys(names)]


def check_model(
    model: Subject,
    *,
    properties: list[str] | None = None,
    options: CheckOptions | None = None,
    decided: dict[str, PropertyResult] | None = None,
) -> list[PropertyResult]:
    """Decide the spec's properties (or the named ones); one result per property, in order.

    ``decided``, when given, receives each verdict as soon as it is reached, so that a caller can
    still report them if the check is interrupted (Ctrl-C, an overall time limit)."""
    options = options or CheckOptions()
    props = select(model, properties)
    results: dict[str, PropertyResult] = {} if decided is None else decided
    notes: dict[str, list[str]] = {p.name: [] for p in props}
    spent: dict[str, float] = {p.name: 0.0 for p in props}
    method = options.method
    validation_s = min(options.timeout or VALIDATION_TIMEOUT, VALIDATION_TIMEOUT)
    validators = {p.name: Validator(model.system, p, seconds=validation_s) for p in props}
    unvalidated: set[str] = set()  # properties whose search gave up on runs it could not validate

    def run_falsify(budget: int) -> None:
        for prop in props:
            if prop.name in results or prop.name in unvalidated:
                continue
            t0 = _time.perf_counter()
            deadline = options.timeout if options.timeout else 120.0
            search = falsify_search(
                model, prop, budget_runs=max(1, budget), seed=options.seed, deadline_s=deadline, accept=validators[prop.name]
            )
            cex = search.counterexample
            spent[prop.name] += _time.perf_counter() - t0
            if cex is not None:
                results[prop.name] = PropertyResult(
                    prop.name,
                    prop.kind.value,
                    _FAIL[prop.kind],
                    Bound(cex.time),
                    "falsify",
                    spent[prop.name],
                    _validated_text(cex),
                    cex,
                )
            elif search.rejected:
                if search.stopped_by == "unvalidated":
                    unvalidated.add(prop.name)
                count = len(search.rejected)
                notes[prop.name].append(
                    f"falsify: {count} counterexample{'s' if count != 1 else ''} found by simulation but not validated "
                    f"({search.rejected[0]})"
                )
            elif budget == options.falsify_runs or method == "falsify":
                notes[prop.name].append(f"falsify: no counterexample in {search.runs} run{'s' if search.runs != 1 else ''}")

    # falsification first: the nominal point, the corners and a few random points (all of them
    # when falsification is the method), so that a false property fails fast
    quick = options.falsify_runs if method == "falsify" else min(options.falsify_runs, 2 ** min(len(_box(model)), 6) + 9)
    if method in ("auto", "falsify"):
        run_falsify(quick)

    if method in ("auto", "induction"):
        for prop in props:
            if prop.name in results:
                continue
            if prop.kind is PropertyKind.EVENTUALLY:
                if method == "induction":
                    notes[prop.name].append("induction: proves only always and reachable properties")
                continue
            t0 = _time.perf_counter()
            result = check_induction(model.system, prop, timeout_s=min(options.timeout or INDUCTION_TIMEOUT, INDUCTION_TIMEOUT))
            spent[prop.name] += _time.perf_counter() - t0
            if result.verdict.decided:
                results[prop.name] = replace(result, seconds=spent[prop.name])
            else:
                notes[prop.name].append(result.reason)

    if method in ("auto", "bmc"):
        bmc = _bmc_module()
        for prop in props:
            if prop.name in results:
                continue
            if bmc is None:
                notes[prop.name].append("bmc: not available")
                continue
            t0 = _time.perf_counter()
            result = bmc.check_bmc(model, prop, max_jumps=options.bmc_jumps, timeout_s=options.timeout or 60.0)
            spent[prop.name] += _time.perf_counter() - t0
            if result.verdict.decided and result.counterexample is not None:
                cex = _as_replayed(model, prop, result.counterexample)
                check = validate(model.system, prop, cex, targets=(cex.time,), seconds=validation_s)
                spent[prop.name] += check.seconds
                if check.evidence is None:
                    notes[prop.name].append(f"bmc: a counterexample found by z3 but not validated ({check.reason})")
                    continue
                cex = replace(cex, evidence=check.evidence)
                result = replace(result, counterexample=cex, reason=_validated_text(cex))
            if result.verdict.decided:
                results[prop.name] = replace(result, seconds=spent[prop.name])
            else:
                notes[prop.name].append(f"bmc: {result.reason}")

    if method in ("auto", "reach"):
        todo = [p for p in props if p.name not in results]
        if todo:
            deadline = _time.perf_counter() + options.timeout * len(todo) if options.timeout else None
            # the order by the number of uncertain values first; what it leaves open, once more at
            # the next order over at most REFINE_BOXES boxes (unless an order was asked for)
            passes = [(options.order, options.max_boxes)]
            if options.order is None:
                first = auto_order(len(uncertain_dimensions(model.system, constant_enclosures(model.system))[0]))
                passes.append((first + 1, min(options.max_boxes, REFINE_BOXES)))
            for k, (order, max_boxes) in enumerate(passes):
                todo = [p for p in todo if p.name not in results]
                if not todo or (k > 0 and deadline is not None and _time.perf_counter() > deadline):
                    break
                goals = [
                    PropertyGoal(p.name, p.kind, model.system.inline(p.condition.expr), property_bound(model, p)) for p in todo
                ]
                summary = _reach_or_unsupported(
                    model.system,
                    goals,
                    max(property_bound(model, p) for p in todo),
                    options=ReachOptions(order=order, step=options.step),
                    max_boxes=max_boxes,
                    jobs=options.jobs,
                    deadline=deadline,
                )
                share = summary.seconds / len(todo)
                label = "reach" if k == 0 else f"reach at order {order}"
                for prop in todo:
                    spent[prop.name] += share
                    if summary.decided[prop.name]:
                        forever = summary.all_rest and prop.within is None and prop.kind is not PropertyKind.EVENTUALLY
                        bound = Bound(None) if forever else Bound(property_bound(model, prop))
                        boxes = f"{summary.boxes} box{'es' if summary.boxes != 1 else ''}"
                        at = "" if k == 0 else f", order {order}"
                        results[prop.name] = PropertyResult(
                            prop.name,
                            prop.kind.value,
                            _HOLD[prop.kind],
                            bound,
                            "reach",
                            spent[prop.name],
                            f"Taylor-model flowpipes over the initial set ({boxes}{at}, {share:.2f} s each property's share)",
                        )
                    else:
                        notes[prop.name].append(f"{label}: {summary.reasons[prop.name]}")

    # what no proof decided gets the whole falsification budget
    if method == "auto" and quick < options.falsify_runs and any(p.name not in results for p in props):
        run_falsify(options.falsify_runs)

    out = []
    for prop in props:
        if prop.name in results:
            out.append(results[prop.name])
        else:
            out.append(
                PropertyResult(
                    prop.name,
                    prop.kind.value,
                    Verdict.UNKNOWN,
                    Bound(property_bound(model, prop)),
                    method,
                    spent[prop.name],
                    "; ".join(notes[prop.name]) or "no method decided it",
                )
            )
    return out


def _reach_or_unsupported(system, goals: list[PropertyGoal], horizon: float, **kwargs) -> ReachSummary:
    """reach_properties, with an operator the Taylor models lack (atan, ...) as an undecided
    outcome for every property instead of an exception that ends the whole check."""
    from .numeric.tmeval import Unsupported

    started = _time.perf_counter()
    try:
        return reach_properties(system, goals, horizon, **kwargs)
    except Unsupported as exc:
        names = [g.name for g in goals]
        return ReachSummary(
            {n: False for n in names}, {n: f"not supported: {exc}" for n in names}, 0, False, _time.perf_counter() - started
        )


def _as_replayed(model: Subject, prop: Property, cex):
    """The counterexample as ``simulate --replay`` will see it: the run's own first failing (or
    hitting) instant, jumps and explanation, instead of the instant a solver happened to pick."""
    from .falsify.monitor import monitor
    from .falsify.search import sample_interval

    run = model.simulate(set=cex.initial, params=cex.params, until=cex.until, dt=sample_interval(cex.until))
    outcome = monitor(run, prop, model.system, cex.until)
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


def _validated_text(cex) -> str:
    t0, t1 = cex.evidence.time
    return f"{cex.explanation} (validated by an enclosure of the run: t in [{t0:.6g}, {t1:.6g}])"


def _box(model: Subject) -> list:
    from .falsify.search import search_box

    return search_box(model)


def _bmc_module():
    try:
        from .smt import bmc
    except ImportError:
        return None
    return bmc if hasattr(bmc, "check_bmc") else None
