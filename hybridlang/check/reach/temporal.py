"""Temporal formulas decided on one box's regions, when its analysis ends.

A goal of kind ``stl`` (``PropertyGoal.formula``) holds on a box when its formula is true at
t = 0 for every run from the box: ``evidence/threevalued.py`` decides it in three values on the
box's regions (every run from the box is, at each time its analysis covered, in some region whose
time range holds that time). Each atom is read from the truth reach recorded on each region
(``PropertyGoal.recorded``: decided on the region's Taylor models, with time slices and sharpened
bounds), else from the region's box. A box that does not decide the formula is undecided, as for
any property, and ``boxes.py`` splits it: a formula true for every run may be true on no common
tube of a wide box (a sawtooth whose phase depends on the start), yet on each narrow one.
"""

from __future__ import annotations

from ...ir import temporal as tl
from ...ir.nodes import System, ValueKind
from ..evidence.threevalued import decide_formula
from ..numeric.interval import Interval
from ..numeric.interval import constant_enclosures as interval_constants
from .dimensions import Dimension
from .outcome import BoxOutcome
from .properties import PropertyGoal


def decide_box_formulas(
    system: System,
    goals: tuple[PropertyGoal, ...],
    box: list[Dimension],
    fixed: dict[str, tuple[float, float]],
    outcome: BoxOutcome,
) -> None:
    """Each formula goal of ``goals`` decided on ``outcome``'s regions (in place)."""
    formulas = [g for g in goals if g.formula is not None]
    if not formulas or outcome.aborted is not None:
        return  # (an aborted box decides nothing: its goals are undecided with the abort's reason)
    params = {d.name: Interval(d.lo, d.hi) for d in box if d.kind is ValueKind.PARAM}
    params.update({n: Interval(lo, hi) for n, (lo, hi) in fixed.items() if n in system.parameters})
    consts = interval_constants(system)
    for goal in formulas:
        if outcome.blocking:
            # a run that stops has no states past it, while the regions there are a superset:
            # a formula is read on whole runs, so none is shown
            outcome.decided[goal.name] = False
            outcome.reasons[goal.name] = outcome.blocking
            continue
        atoms = tl.atoms(goal.formula)
        recorded = {id(a): k for a, k in zip(atoms, goal.atoms, strict=True)}
        decision = decide_formula(system, goal.formula, outcome.regions, params=params, consts=consts, recorded=recorded)
        outcome.decided[goal.name] = decision.value is True
        if decision.value is False:
            outcome.reasons[goal.name] = "the formula is false for every run of this box (a violation needs a run's evidence)"
        elif decision.value is None:
            outcome.reasons[goal.name] = decision.reason
