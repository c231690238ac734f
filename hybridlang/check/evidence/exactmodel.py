"""Exact values read from a z3 model of a run (``exactrun``): rationals, algebraic numbers, and
the doubles that enclose them."""

from __future__ import annotations

import math
from fractions import Fraction

import z3

from ...ir.modes import ModeGraph, Modes
from ...ir.nodes import System
from ..verdict import Counterexample

MAX_JUMPS_PER_INSTANT = 1000  # the simulator's default --max-jumps-per-instant (language.md 7.4)
ZENO_DWELLS = 30  # dwell times in a row, each shorter than the one before: accumulating jump times (7.8)


class Refused(Exception):
    """The candidate cannot be checked exactly; the message says why."""


def start_vector(system: System, graph: ModeGraph, cex: Counterexample) -> Modes:
    """The initial vector the candidate starts in: its recorded ``start_modes``, else per
    automaton the initial mode its first jump leaves (else the first); refused when that is no
    combination a run starts in (ir/initial.py: its initial conditions are false)."""
    automata = system.automata
    modes = {a.name: a.initial for a in automata}
    for a in automata:
        first = next((src for _, automaton, src, _ in cex.events if automaton == a.name), None)
        if first is not None and first in a.initials:
            modes[a.name] = first
    if cex.start_modes:  # (the system validated may have automata after the run's: ir/inputs.with_piecewise's signals)
        if len(cex.start_modes) > len(automata) or any(m not in a.mode_names for a, m in zip(automata, cex.start_modes)):
            raise Refused(f"its start modes {', '.join(cex.start_modes)} are no modes of the system's automata")
        modes.update({a.name: m for a, m in zip(automata, cex.start_modes)})
    vector: Modes = tuple(a.mode_names.index(modes[a.name]) for a in automata)
    if vector not in {v.modes for v in graph.initial_vectors()}:
        raise Refused(f"it starts in {graph.vector(vector).text}, where no run starts")
    return vector


def is_zero(model: z3.ModelRef, term) -> bool:
    v = value_in(model, term)
    return z3.is_rational_value(v) and v.as_fraction() == 0


def value_in(model: z3.ModelRef, term) -> z3.ExprRef:
    return model.eval(term, model_completion=True)


def fraction(model: z3.ModelRef, term) -> Fraction:
    """The exact value when rational, else a rational within 1e-30 of it."""
    v = value_in(model, term)
    if z3.is_rational_value(v):
        return v.as_fraction()
    if z3.is_algebraic_value(v):
        return v.approx(30).as_fraction()
    raise Refused(f"z3's model gives no numeric value for {term}")


def enclose(model: z3.ModelRef, term) -> tuple[float, float]:
    """Doubles low <= value <= high around the exact (rational or algebraic) value of ``term``."""
    v = value_in(model, term)
    if z3.is_rational_value(v):
        q = v.as_fraction()
        low = high = q
    elif z3.is_algebraic_value(v):
        q = v.approx(30).as_fraction()
        eps = Fraction(1, 10**30)
        low, high = q - eps, q + eps
    else:
        raise Refused(f"z3's model gives no numeric value for {term}")
    lo, hi = float(low), float(high)
    if Fraction(lo) > low:
        lo = math.nextafter(lo, -math.inf)
    if Fraction(hi) < high:
        hi = math.nextafter(hi, math.inf)
    return lo, hi


def check_no_stop(model: z3.ModelRef, dwells: list) -> None:
    """Refuse a run that the language stops before its failure (Zeno, 7.4 and 7.8): more than
    MAX_JUMPS_PER_INSTANT jumps at one instant, or ZENO_DWELLS dwell times in a row each
    (possibly, to 1e-30) shorter than the one before, the last ratio below 0.999 (whatever the
    extrapolated limit: refusing more runs than the simulator stops is safe)."""
    same = 0
    for k, d in enumerate(dwells):
        same = same + 1 if k > 0 and is_zero(model, d) else 1
        if same > MAX_JUMPS_PER_INSTANT:
            raise Refused(f"more than {MAX_JUMPS_PER_INSTANT} jumps at one instant: the run stops there (Zeno)")
    values = [fraction(model, d) for d in dwells]
    slack = Fraction(2, 10**30)
    shrinking = 0
    for k in range(1, len(values)):
        if values[k] > 0 and values[k] < values[k - 1] + slack:
            shrinking += 1
            if shrinking >= ZENO_DWELLS and values[k] < Fraction(999, 1000) * values[k - 1] + slack:
                raise Refused(
                    f"{ZENO_DWELLS} dwell times in a row each shorter than the one before: the run may "
                    "stop there as Zeno (language.md 7.8)"
                )
        else:
            shrinking = 0
