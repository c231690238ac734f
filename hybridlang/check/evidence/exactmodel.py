"""Exact values read from a z3 model of a run (``exactrun``): rationals, algebraic numbers, and
the doubles that enclose them."""

from __future__ import annotations

import math
from fractions import Fraction

import z3


class Refused(Exception):
    """The candidate cannot be checked exactly; the message says why."""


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
