"""The start of each combination of initial modes as one box, for the formats whose initial set
is a box per location (Flow*'s ``init { m1 { x in [a, b] } m2 { ... } }``, dReach's ``init``).

A combination's box is the declared boxes (``prepared.initial_box``) cut by its initial
conditions with their mode tests decided in it (ir/initial.py), where those are bounds of one
state variable each (``x <= c``, ``c <= x``, ``x == c``; a strict bound is written as its
closure, a superset). A combination whose conditions are false starts nowhere and has no box;
any other set (a union, a constraint over two variables) is refused, located.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

from ...ir.modes import ModeGraph
from ...ir.nodes import Expr, Op, System
from ...ir.simplify import specialize
from .common import Prepared, Unsupported, dnf, fold_numbers, number, refusal


@dataclass(frozen=True)
class StartBox:
    """One combination of initial modes and its box: (target name, low, high) per state variable."""

    modes: dict[str, str]
    box: list[tuple[str, str, str]]


def start_boxes(system: System, prepared: Prepared, format_name: str) -> list[StartBox]:
    """Every combination of initial modes that starts somewhere, with its box."""
    out = []
    state = {v.name for v in system.variables} | {p.name for p in prepared.ranged}
    for vector in ModeGraph(system).initial_vectors():
        box: dict[str, tuple[Fraction | float, Fraction | float]] | None = {}
        for c in system.initial_conditions:
            try:
                parts = dnf(fold_numbers(specialize(prepared(c.expr), vector.names, {}, fold_numbers=False)), system)
                if len(parts) > 1:
                    raise Unsupported(f"a union of sets in {vector.text} ({format_name}'s initial set is a box per mode)")
                box = None if not parts or box is None else _cut(box, parts[0], state)
            except Unsupported as exc:
                raise refusal(format_name, c.span, "the initial set", exc) from None
        if box is None:
            continue
        out.append(StartBox(vector.names, _written(prepared, box)))
    return out


def _cut(
    box: dict[str, tuple[Fraction | float, Fraction | float]], conj: tuple[Expr, ...], state: set[str]
) -> dict[str, tuple[Fraction | float, Fraction | float]] | None:
    """``box`` cut by the bounds ``conj`` (None: empty)."""
    out = dict(box)
    for atom in conj:
        if atom.op is Op.BOOL and atom.payload:
            continue
        if atom.op not in (Op.LE, Op.LT, Op.GE, Op.GT, Op.EQ) or len(atom.args) != 2:
            raise Unsupported("a condition that is not a bound of one variable (the initial set must be a box)")
        a, b = atom.args
        op: Op = atom.op
        if a.op is Op.NUM:
            a, b = b, a
            op = {Op.LE: Op.GE, Op.LT: Op.GT, Op.GE: Op.LE, Op.GT: Op.LT, Op.EQ: Op.EQ}[op]
        if a.op not in (Op.VAR, Op.PARAM) or b.op is not Op.NUM or str(a.payload) not in state:
            raise Unsupported("a condition that is not a bound of one variable (the initial set must be a box)")
        name = str(a.payload)
        lo, hi = out.get(name, (-math.inf, math.inf))
        c = b.number
        if op in (Op.LE, Op.LT, Op.EQ):
            hi = min(hi, c)
        if op in (Op.GE, Op.GT, Op.EQ):
            lo = max(lo, c)
        if lo > hi:
            return None
        out[name] = (lo, hi)
    return out


def _written(prepared: Prepared, cuts: dict[str, tuple[Fraction | float, Fraction | float]]) -> list[tuple[str, str, str]]:
    """The declared box with the cuts, in the target's names; a bound from a float rounded outward."""
    by_target = {prepared.names[n]: bounds for n, bounds in cuts.items()}
    out = []
    for name, lo, hi in prepared.initial_box():
        if name in by_target:
            clo, chi = by_target[name]
            lo = _tighter(lo, clo, low=True)
            hi = _tighter(hi, chi, low=False)
        out.append((name, lo, hi))
    return out


def _tighter(declared: str, cut: Fraction | float, *, low: bool) -> str:
    if isinstance(cut, float):
        if math.isinf(cut):
            return declared
        cut = math.nextafter(cut, -math.inf if low else math.inf)
    value = Fraction(cut)
    mine = Fraction(declared)
    return number(cut) if (value > mine if low else value < mine) else declared
