"""Counterexamples validated independently of the floating-point simulator.

A ``violated`` or ``witnessed`` verdict is reported only with evidence that does not come from
the code that found the run. The falsifier finds runs with the simulator (scipy's integrator,
floating-point event location) and bmc finds them with z3 on a relaxation of the jump rules;
neither is trusted to confirm its own answer. Here the run from the counterexample's start is
followed again by Taylor-model reachability (``reach/analysis.py``): validated flowpipe steps with
outward-rounded interval remainders, each guard crossing decided rigorously (the guard provably
false before the crossing window, crossed transversally inside it, no other guard possibly true
there), resets applied to the enclosures.

The argument, per property kind, with x0 the start (a point, or a tiny box that surely contains
a point of the initial set, see ``_start``) and T the property's bound:

* ``always P`` is violated if ``eventually not P within T`` is *proved* from x0: every run from
  x0, in particular the real one, reaches a state where P fails, at an instant <= T;
* ``reachable Q`` is witnessed if ``eventually Q within T`` is proved from x0;
* ``eventually P within T`` is violated if ``always not P within T`` is proved from x0.

Proving these duals is exactly what reach does for any initial set, so its soundness is the
soundness of a ``proved`` verdict; it shares the IR and the interval arithmetic with the
checker's proofs but nothing with the simulator. Where the enclosure cannot decide something
(a guard touched tangentially, a guard true at an isolated instant, two guards that may hold
at once, an unsupported function, lost precision), the run is not validated and the verdict is
``unknown`` with the reason. The simulator's run only suggests where to look: the instant of its
worst violation becomes a step end of the enclosure (``ReachOptions.targets``).

The evidence kept with the counterexample: the time interval on which the failure (or hit) was
shown, the state's enclosure there and the modes.

Properties of one check whose duals are the same claim from the same start (``always not Q``
and ``reachable Q`` both need ``eventually Q within T``) share one enclosure (``Enclosures``):
the claim proved once holds for both, whichever property asked first.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field, replace

import numpy as np

from ...ir import temporal as tl
from ...ir.initial import each_condition_in, reads_modes
from ...ir.modes import ModeGraph
from ...ir.nodes import TRUE, Expr, Op, Property, PropertyKind, System, apply
from ...sim.result import Run
from ..falsify.monitor import Trace, robustness
from ..numeric.interval import Interval, evaluate_interval
from ..numeric.interval import constant_enclosures as interval_constants
from ..numeric.taylor import TM, basis
from ..numeric.tmeval import TMEvaluator, Unsupported
from ..reach.analysis import Reach
from ..reach.dimensions import constant_enclosures
from ..reach.options import ReachOptions
from ..reach.properties import PropertyState, Witness
from ..verdict import Counterexample, Evidence, EvidenceMethod, Validation
from .exactrun import validate_exact
from .threevalued import decide_formula, window_ends

DEFAULT_SECONDS = 60.0  # time for one validation
# the first try of an enclosure: a point's models are polynomials in time only, whose remainders
# stay at rounding size far longer than a box's, so its steps start at 0.2 (not the checker's
# 0.05, again after every jump) and grow to 1.0 (not 0.2): parking_third_car's run of 11 jumps to
# t = 11.08 took 94 validated steps, 46 so (user CPU 1.05 s -> 0.73 s), with the same decisions
# on every enclosure of the fast verification tasks (bench/findings.md, 2026-12-25)
POINT_STEPS = ReachOptions(step=0.2, max_step=1.0)
PRECISE_ORDER = 12  # the second try of an enclosure: Taylor models in time only, of this order
PRECISE_ATOL = 1e-8  # ... with the local error relative to this much of each state's size
# reasons an enclosure fails that no higher order removes (a touch, simultaneous crossings, ...)
_NOT_PRECISION = (
    "transversal",
    "several conditions",
    "two guards",
    "another guard",
    "not supported",
    "Zeno",
    "jumps on one path",
    "at one instant",
)


def validate(
    system: System,
    prop: Property,
    cex: Counterexample,
    *,
    targets: tuple[float, ...] = (),
    seconds: float = DEFAULT_SECONDS,
    shared: Enclosures | None = None,
) -> Validation:
    """Show that the counterexample's run really fails ``prop`` (for ``reachable``: hits it), by
    an exact z3 model of the run where every flow along it has a polynomial closed form
    (exactrun.py), else by validated enclosures (``validate_enclosure``): first at the default
    Taylor model order with a point's longer steps (``POINT_STEPS``), then, if that is too coarse
    and time is left, at order 12 with a finer local error (a point's enclosure, in time only, gets the higher order almost for free)."""
    deadline = _time.perf_counter() + seconds
    reasons = []
    if prop.kind is PropertyKind.STL:
        return validate_formula(system, prop, cex, seconds=seconds)
    exact = validate_exact(system, prop, cex, seconds=seconds, shared=None if shared is None else shared.exact)
    if exact.evidence is not None:
        return exact
    reasons.append(f"exact: {exact.reason}")
    if cex.may != "earliest":
        # the enclosure follows each may-jump at its first instant (``may_choices=False``), another run
        reasons.append(f"enclosure: the run takes may-jumps by the {cex.may} policy, the enclosure at their first instants only")
        return Validation(None, "; ".join(reasons), exact.seconds, exact.timed_out)
    for options in (POINT_STEPS, ReachOptions(order=PRECISE_ORDER, step_atol=PRECISE_ATOL)):
        left = deadline - _time.perf_counter()
        if left <= 0:
            break
        result = validate_enclosure(system, prop, cex, targets=targets, seconds=left, options=options, shared=shared)
        if result.evidence is not None:
            return replace(result, seconds=seconds - (deadline - _time.perf_counter()))
        reasons.append(f"enclosure{'' if options.order is None else f' at order {options.order}'}: {result.reason}")
        if result.timed_out:
            return Validation(None, "; ".join(reasons), seconds, True)
        if any(why in result.reason for why in _NOT_PRECISION):
            break  # a finer enclosure would meet the same obstacle
    return Validation(
        None, "; ".join(reasons), seconds - max(0.0, deadline - _time.perf_counter()), _time.perf_counter() > deadline
    )


def validate_enclosure(
    system: System,
    prop: Property,
    cex: Counterexample,
    *,
    targets: tuple[float, ...] = (),
    seconds: float = DEFAULT_SECONDS,
    options: ReachOptions | None = None,
    shared: Enclosures | None = None,
    alone: bool = False,
) -> Validation:
    """Follow the counterexample's run with validated enclosures and show that it fails ``prop``
    (or hits it, for ``reachable``). With ``shared``, an enclosure of the same claim from the same
    start already decided in this check is taken instead of computed again, and the enclosure
    also proves what it can of the other properties' claims (``_sibling_duals``; not when
    ``alone``: the claim is then tried alone again where the enclosure with them failed)."""
    started = _time.perf_counter()
    try:
        fixed, start_text = _start(system, cex)
    except Unsupported as exc:
        return Validation(None, f"its start cannot be enclosed: {exc}", _time.perf_counter() - started)
    outside = _outside_initial_conditions(system, fixed)
    if outside is not None:
        return Validation(None, f"its start may not satisfy {outside}", _time.perf_counter() - started)
    bound = float(cex.until)
    condition = system.inline(prop.condition.expr)
    if prop.kind is PropertyKind.ALWAYS:
        dual = PropertyState(prop.name, PropertyKind.EVENTUALLY, apply(Op.NOT, condition), bound)
    elif prop.kind is PropertyKind.REACHABLE:
        dual = PropertyState(prop.name, PropertyKind.EVENTUALLY, condition, bound)
    else:
        dual = PropertyState(prop.name, PropertyKind.ALWAYS, apply(Op.NOT, condition), bound)
    options = replace(
        options or ReachOptions(),
        # an instant at the bound itself would be enclosed partly past it: aim just before
        targets=tuple(sorted({min(t, bound - 1e-9 * max(1.0, bound)) for t in targets if 0.0 < t <= bound})),
        eventually_slices=4,
        stop_when_satisfied=True,
        first_enabled=True,
        may_choices=False,  # the falsifier's runs take each may-jump at its first instant
        recentre=True,
        deadline=_time.perf_counter() + seconds,
    )
    key = _claim_key(dual, fixed, options)
    known = shared.proved.get(key) if shared is not None else None
    if known is not None:
        dual = replace(dual, witness=known.witness)
        return Validation(_evidence(system, prop, dual, bound, start_text), "", _time.perf_counter() - started)
    siblings = [] if alone else _sibling_duals(system, prop, dual, fixed, options, shared)

    def again() -> Validation:  # this property's claim alone, in the time left
        left = seconds - (_time.perf_counter() - started)
        return validate_enclosure(system, prop, cex, targets=targets, seconds=left, options=options, shared=shared, alone=True)

    try:
        outcome = Reach(system, [dual, *siblings], [], fixed, constant_enclosures(system), bound, options).run()
    except Unsupported as exc:
        if siblings:  # perhaps a sibling's condition
            return again()
        return Validation(None, f"not supported by the enclosure: {exc}", _time.perf_counter() - started)
    except (ArithmeticError, ValueError) as exc:  # an enclosure that overflows or leaves a function's domain
        if siblings:
            return again()
        return Validation(None, f"the enclosure failed: {exc}", _time.perf_counter() - started)
    elapsed = _time.perf_counter() - started
    if shared is not None:
        for other in siblings:
            if outcome.decided[other.name]:
                shared.proved[_claim_key(other, fixed, options)] = Proved(other.witness)
    if not outcome.decided[prop.name]:
        timed_out = options.deadline is not None and _time.perf_counter() > options.deadline
        if siblings and not timed_out:
            return again()
        return Validation(None, outcome.reasons[prop.name] or "the enclosure did not decide it", elapsed, timed_out)
    if shared is not None:
        shared.proved[key] = Proved(dual.witness)
    return Validation(_evidence(system, prop, dual, bound, start_text), "", elapsed)


def _sibling_duals(
    system: System,
    prop: Property,
    dual: PropertyState,
    fixed: dict[str, tuple[float, float]],
    options: ReachOptions,
    shared: Enclosures | None,
) -> list[PropertyState]:
    """The claims the same enclosure can prove for the check's other properties (``shared.siblings``)
    at no extra cost, so that a later counterexample of theirs from the same start is validated
    at once (``Enclosures``): only where the claim is an ``always`` (an ``eventually P within T``
    violated), which follows the run to its bound whatever else is tracked, for the other
    ``eventually`` properties with the same bound, not proved yet. Each is proved by the same
    enclosure as if alone: the analysis checks every property on every region."""
    if shared is None or dual.kind is not PropertyKind.ALWAYS or prop.kind is not PropertyKind.EVENTUALLY:
        return []
    out = []
    for other in shared.siblings:
        if other.name == prop.name or other.kind is not PropertyKind.EVENTUALLY or other.within is None:
            continue
        if float(other.within.value) != dual.bound:
            continue
        claim = PropertyState(other.name, PropertyKind.ALWAYS, apply(Op.NOT, system.inline(other.condition.expr)), dual.bound)
        if _claim_key(claim, fixed, options) not in shared.proved:
            out.append(claim)
    return out


def validate_formula(system: System, prop: Property, cex: Counterexample, *, seconds: float = DEFAULT_SECONDS) -> Validation:
    """A temporal formula: the run from the counterexample's start is enclosed up to the
    formula's horizon (at the default order, then at PRECISE_ORDER), and the formula decided on
    the enclosure in three values (threevalued.py). Only a definite "false" is evidence."""
    started = _time.perf_counter()
    deadline = started + seconds
    try:
        fixed, start_text = _start(system, cex)
    except Unsupported as exc:
        return Validation(None, f"its start cannot be enclosed: {exc}", _time.perf_counter() - started)
    outside = _outside_initial_conditions(system, fixed)
    if outside is not None:
        return Validation(None, f"its start may not satisfy {outside}", _time.perf_counter() - started)
    formula: tl.Formula = prop.formula
    need = tl.horizon(formula)
    params = {n: Interval(lo, hi) for n, (lo, hi) in fixed.items() if n in system.parameters}
    consts = interval_constants(system)
    reasons = []
    for options in (POINT_STEPS, ReachOptions(order=PRECISE_ORDER, step_atol=PRECISE_ATOL)):
        if _time.perf_counter() > deadline:
            break
        options = replace(
            options,
            first_enabled=True,
            recentre=True,
            record_regions=True,
            deadline=deadline,
            targets=window_ends(formula, need, ReachOptions().min_step),
        )
        anything = PropertyState(prop.name, PropertyKind.ALWAYS, TRUE, need)  # only the regions are wanted
        try:
            past = need * (1 + 2e-9) + 2e-9
            outcome = Reach(system, [anything], [], fixed, constant_enclosures(system), past, options).run()
        except Unsupported as exc:
            return Validation(None, f"not supported by the enclosure: {exc}", _time.perf_counter() - started)
        except (ArithmeticError, ValueError) as exc:
            reasons.append(f"the enclosure failed: {exc}")
            continue
        decision = decide_formula(system, formula, outcome.regions, params=params, consts=consts)
        if decision.value is False:
            evidence = Evidence(
                method=EvidenceMethod.ENCLOSURE,
                time=(0.0, need),
                state={},
                modes="",
                summary=(
                    f"validated: a Taylor-model enclosure of the run from {start_text} up to t = {need:g} makes the "
                    "formula false at t = 0 in three-valued logic"
                ),
            )
            return Validation(evidence, "", _time.perf_counter() - started)
        if decision.value is True:
            return Validation(
                None,
                "the enclosure of the run makes the formula true: the simulated violation is not real",
                _time.perf_counter() - started,
            )
        why = decision.reason if outcome.aborted is None else f"{decision.reason} ({outcome.aborted.reason})"
        reasons.append(why if options.order is None else f"at order {options.order}: {why}")
    elapsed = _time.perf_counter() - started
    return Validation(None, "; ".join(reasons) or "no time left to enclose the run", elapsed, _time.perf_counter() > deadline)


def _without_double_negation(expr: Expr) -> Expr:
    while expr.op is Op.NOT and expr.args[0].op is Op.NOT:
        expr = expr.args[0].args[0]
    return expr


def _claim_key(dual: PropertyState, fixed: dict[str, tuple[float, float]], options: ReachOptions) -> tuple:
    """What an enclosure proves, as a key: the dual's kind, condition (``not not Q`` is ``Q``) and
    bound, the start, and the options (but the deadline)."""
    return (
        dual.kind,
        _without_double_negation(dual.condition),
        dual.bound,
        tuple(sorted(fixed.items())),
        replace(options, deadline=None),
    )


@dataclass(frozen=True)
class Proved:
    """A claim proved by a validated enclosure, and its witness (``eventually`` claims: where it
    was shown to hold; ``None`` for an ``always`` claim)."""

    witness: Witness | None


@dataclass
class Enclosures:
    """The claims proved by validated enclosures in one check (``_claim_key``), shared by the
    properties' validators so that a claim is proved once. Only decided claims are kept: one that
    could not be decided is tried again by the next property that needs it (its time budget may
    be larger)."""

    proved: dict[tuple, Proved] = field(default_factory=dict)
    # the check's properties: an enclosure made for one proves what it can for the others too
    # (``_sibling_duals``: the same claims a validation of theirs would ask, kept in ``proved``)
    siblings: tuple[Property, ...] = ()
    # the exact runs followed (exactrun._run_for): a property with the same start, jumps and bound
    # reuses a run's segments and the exact values of its jumps, not its verdict
    exact: dict = field(default_factory=dict)


def _evidence(system: System, prop: Property, dual: PropertyState, bound: float, start_text: str) -> Evidence:
    names = tuple(v.name for v in system.variables)
    if dual.kind is PropertyKind.EVENTUALLY:
        w: Witness = dual.witness  # type: ignore[assignment]  # set whenever the dual is decided
        what = "fails" if prop.kind is PropertyKind.ALWAYS else "holds"
        return Evidence(
            method=EvidenceMethod.ENCLOSURE,
            time=w.time,
            state=dict(zip(names, w.state)),
            modes=w.modes,
            summary=(
                f"validated: a Taylor-model enclosure of the run from {start_text} shows the condition {what} "
                f"for t in [{w.time[0]:.9g}, {w.time[1]:.9g}] in {w.modes}"
            ),
        )
    return Evidence(
        method=EvidenceMethod.ENCLOSURE,
        time=(0.0, bound),
        state={},
        modes="",
        summary=f"validated: a Taylor-model enclosure of the run from {start_text} shows the condition never holds for t in [0, {bound:g}]",
    )


def _start(system: System, cex: Counterexample) -> tuple[dict[str, tuple[float, float]], str]:
    """The enclosure to start from, per variable and parameter, and a description of it.

    A value strictly inside its declared set is taken as the point it is (a double is an exact
    real). A value at or beyond an end of the set (the falsifier's corners are the doubles
    nearest the ends, which may lie just outside an end such as 1/3) is replaced by the
    enclosure of that end: every state in it then fails, the exact end among them. A value
    with no set is its nominal value's enclosure, whatever double the run used."""
    consts = constant_enclosures(system)
    ev = TMEvaluator(basis(1, 0), consts)
    fixed: dict[str, tuple[float, float]] = {}
    at_ends: list[str] = []

    def enclose(expr: Expr) -> tuple[float, float]:
        return ev.evaluate(expr, {}, TM.constant(ev.basis, 0.0)).range()

    def place(name: str, value: float | None, declared, nominal) -> None:
        if declared is None or value is None:
            fixed[name] = enclose(nominal.expr)
            return
        low, high = enclose(declared.low.expr), enclose(declared.high.expr)
        if low[1] < value < high[0]:
            fixed[name] = (value, value)
        elif value <= low[1]:
            fixed[name] = low
            at_ends.append(f"{name} at the low end")
        else:
            fixed[name] = high
            at_ends.append(f"{name} at the high end")

    for v in system.variables:
        place(v.name, cex.initial.get(v.name), v.initial_set, v.nominal)
    for p in system.parameters.values():
        place(p.name, cex.params.get(p.name), p.range, p.nominal)
    text = "its start" + (f" ({', '.join(at_ends)} of its set)" if at_ends else "")
    return fixed, text


def _outside_initial_conditions(system: System, fixed: dict[str, tuple[float, float]]) -> str | None:
    """None when, in some initial vector, every ``initial COND`` (its mode tests decided there,
    ir/initial.py) is decided true on the whole start box: the box, which holds a start of the
    declared set, then holds one of the initial set (the enclosure follows every vector the box
    may start in, analysis.Reach.start_vectors); else the first condition not so decided."""
    if not system.initial_conditions:
        return None
    names = {v.name for v in system.variables}
    box = {n: Interval(lo, hi) for n, (lo, hi) in fixed.items() if n in names}
    params = {n: Interval(lo, hi) for n, (lo, hi) in fixed.items() if n in system.parameters}
    consts = interval_constants(system)
    first: str | None = None
    for vector in ModeGraph(system).initial_vectors():
        for c, e in zip(system.initial_conditions, each_condition_in(system, vector.names)):
            try:
                truth = evaluate_interval(e, variables=box, params=params, consts=consts, time=Interval(0))
            except ArithmeticError:
                truth = None
            if truth is not True:
                first = first or f"the initial condition '{c.text}'" + (f" in {vector.text}" if reads_modes(system) else "")
                break
        else:
            return None
    return first


def worst_instants(system: System, prop: Property, run: Run, until: float) -> tuple[float, ...]:
    """Where the simulated run breaks ``prop`` most clearly: for ``always``, the sample where P is
    most violated; for ``reachable``, the sample where Q holds with the most margin; nothing for
    ``eventually`` (its dual must hold everywhere). Only a hint for the enclosure's step ends."""
    if prop.kind in (PropertyKind.EVENTUALLY, PropertyKind.STL):
        return ()
    trace = Trace.from_run(run, system).upto(until)
    if len(trace) == 0:
        return ()
    margins = robustness(system.inline(prop.condition.expr), trace)
    if not np.any(np.isfinite(margins)):
        return ()
    k = int(np.nanargmin(margins) if prop.kind is PropertyKind.ALWAYS else np.nanargmax(margins))
    return (float(trace.time[k]),)


class Validator:
    """The ``accept`` callback of the falsifier: a simulated run becomes a counterexample only with
    evidence from ``validate``; otherwise the reason it was not validated. Results are kept per
    start point, so a second search that meets the same run does not validate it again."""

    def __init__(
        self,
        system: System,
        prop: Property,
        *,
        seconds: float = DEFAULT_SECONDS,
        shared: Enclosures | None = None,
        runs_of: System | None = None,
    ):
        """``runs_of``: the system the simulated runs are of, where it is not ``system`` itself (a
        run under switching signals, validated on the system that switches them by jumps)."""
        self.system, self.prop, self.seconds, self.shared = system, prop, seconds, shared
        self.runs_of = runs_of or system
        self.seen: dict[tuple, Counterexample | str] = {}
        self.out_of_time = ""  # set when a validation ran out of time: the next ones would too

    def __call__(self, cex: Counterexample, run: Run) -> Counterexample | str:
        key = (tuple(sorted(cex.initial.items())), tuple(sorted(cex.params.items())), cex.may, cex.seed)
        if key not in self.seen and self.out_of_time:
            return self.out_of_time
        if key not in self.seen:
            targets = worst_instants(self.runs_of, self.prop, run, cex.until) + (cex.time,)
            result = validate(self.system, self.prop, cex, targets=targets, seconds=self.seconds, shared=self.shared)
            self.seen[key] = result.reason if result.evidence is None else replace(cex, evidence=result.evidence)
            if result.timed_out:
                self.out_of_time = f"{result.reason} (validation stopped after {self.seconds:g} s)"
        return self.seen[key]
