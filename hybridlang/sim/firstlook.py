"""The single run's cheap looks at a step before the rules of an instant are asked about it.

After every step the run decides whether anything can happen inside it. Most steps are quiet:
the atoms keep their signs at both ends and stay clear of 0 on the cubic Hermite interpolant of
the step's ends (``first_look_quiet``), and no atom's rate turns towards 0 (``instants.turns``).
A step whose atoms changed is located on the dense output unless the change cannot matter
(``inert``) and each changed atom already shows its new sign at the step's end
(``ends_show_new_signs``). Each look computes the values the full look would, on floats (the
same operations in the same order), so a step it lets pass is one the full look would let pass.

Atoms without a rate (abs, min, max, if-then-else) may touch 0 between the scanned instants
unseen: ``note_near_misses`` warns of such a tangential touch.
"""

from __future__ import annotations

import math

import numpy as np

from . import instants
from .dense import FEW_READS, Hermite, Values, hermite_inner_code
from .instants import INTERIOR
from .pycode import ModeCode

MAX_WARNINGS = 5  # near-miss warnings per run
_INF = math.inf


def inner_instants(code: ModeCode, t_old: float, t_new: float, ends_old, ends_new):
    """The Hermite first look's inner instants and the state there (the atoms' variables; the
    others as at the step's end). ``ends_old``, ``ends_new``: the state and its derivative at the
    step's ends, as lists of floats."""
    reads = code.atom_reads
    if len(reads) <= FEW_READS:
        inner = hermite_inner_code(reads)(t_new - t_old, *ends_old, *ends_new)
    else:
        y0, f0 = (np.array(x, dtype=float) for x in ends_old)
        y1, f1 = (np.array(x, dtype=float) for x in ends_new)
        inner = [Values(v) for v in Hermite(t_old, y0, f0, t_new, y1, f1).grid()[:, 1:-1].T.tolist()]
    return [t_old + f * (t_new - t_old) for f in INTERIOR], inner


def inner_turns(code: ModeCode, t_old: float, t_new: float, g_old, g_new, ends_old, ends_new, r_old, r_new) -> bool:
    """Whether an atom turns towards 0 inside the step (its rate at the ends and the inner
    instants of the Hermite first look)."""
    ts, inner = inner_instants(code, t_old, t_new, ends_old, ends_new)
    g_rows = [g_old, *(code.atoms(t, v) for t, v in zip(ts, inner)), g_new]
    return instants.turns(code.rate_ok, g_rows, r_old, r_new)


def first_look_quiet(
    code: ModeCode, t_old: float, t_new: float, g_old, g_new, ends_old, ends_new, r_old=None, r_new=None
) -> bool:
    """The first look (the Hermite interpolant of the step's ends), cheaply: True when
    at every inner instant every atom is finite, on the side of 0 it has at both ends, and no
    closer to 0 than at both ends (an atom 0 at both ends: 0 inside), and no atom may turn
    towards 0 (instants.turns, with the rates ``r_old``, ``r_new`` at the ends); then the look would find
    nothing (the same values: the interpolant of the atoms' variables on floats, the atoms' own
    code). Anything else is looked at (engine._Run.look). ``g_old``, ``g_new``: the atoms at the ends;
    ``ends_old``, ``ends_new``: the state and its derivative at the ends, as lists of floats."""
    bounds = []
    for a, b in zip(g_old, g_new):
        if a == 0.0 and b == 0.0:
            bounds.append((0.0, 0.0))  # 0 at both ends (a command held at 0): 0 inside
        elif 0.0 < abs(a) < _INF and 0.0 < abs(b) < _INF and a * b > 0.0:
            bounds.append((min(abs(a), abs(b)), b))
        else:
            return False
    has_rates = any(code.rate_ok)
    ts, inner = inner_instants(code, t_old, t_new, ends_old, ends_new)
    g_rows = [g_old]
    for t, values in zip(ts, inner):
        g = code.atoms(t, values)
        for x, (lim, b) in zip(g, bounds):
            if b == 0.0:
                if x != 0.0:
                    return False
            elif not (lim <= abs(x) < _INF and x * b > 0.0):
                return False
        g_rows.append(g)
    if has_rates:
        # an atom whose rate turns towards 0 inside the step may reach 0 between the instants
        g_rows.append(g_new)
        return not instants.turns(code.rate_ok, g_rows, r_old, r_new)
    return True


def ends_show_new_signs(code: ModeCode, t_new: float, y_old, y_new, mask: int, new_mask: int) -> bool:
    """Whether every atom that changed in the step has its new sign on the step's DOP853 dense
    output at the end, y_old + (y_new - y_old) (what that polynomial gives there, computed
    without it): then so has it at the instant the crossing rule locates for it. Values of the
    atoms' variables that are 0 or not finite are left to the crossing rule."""
    old, new = y_old.tolist(), y_new.tolist()
    end = Values(new)
    for j in code.atom_reads:
        x = old[j] + (new[j] - old[j])
        if not (0.0 < abs(x) < _INF):
            return False
        end[j] = x
    changed = mask ^ new_mask
    for k, g in enumerate(code.atoms(t_new, end)):
        if changed >> k & 1 and instants.track(code.atom_ops[k])(g) == bool(mask >> k & 1):
            return False
    return True


# ---------------------------------------------------------------- tangential touches


def note_near_misses(run, code: ModeCode, dense, t_old: float, t_new: float) -> None:
    """For atoms without a rate (abs, min, max, if-then-else): one that comes much closer to 0
    inside the step than at its ends, and within a small multiple of the tolerances, is a
    tangential touch that the rules cannot locate: the run goes on, with a warning (in
    ``run.warnings``, once per atom: ``run.near_misses``)."""
    if len(run.warnings) >= MAX_WARNINGS:
        return
    everywhere = [t_old, *(t_old + f * (t_new - t_old) for f in INTERIOR), t_new]
    ys = dense(np.array(everywhere))
    g = np.array([code.atoms(t, ys[:, i]) for i, t in enumerate(everywhere)], dtype=float)  # rows: instants
    if not np.all(np.isfinite(g)):
        return
    inner, dips = _dips(g)
    exprs = run.atom_exprs(code)
    for k in dips.tolist():
        if code.rate_ok[k] or exprs[k] in run.near_misses:
            continue
        i = int(inner[k])
        t_min, g_min = _closest_approach(lambda t, k=k: abs(code.atoms(t, dense(t))[k]), everywhere[i - 1], everywhere[i + 1])
        scale = max(1.0, float(np.max(np.abs(dense(t_min)))))
        a = np.abs(g[:, k])
        if g_min <= 1e3 * (run.options.atol + run.options.rtol * scale) and g_min < 1e-3 * min(a[0], a[-1]):
            from ..ir.printer import to_source

            run.near_misses.add(exprs[k])
            run.warnings.append(
                f"at t = {t_min:.9g} in {run.mode_text()} the condition {to_source(exprs[k])} came within {g_min:.2g} of "
                f"switching without crossing (a tangential touch): a guard reached only tangentially may be missed; "
                f"if it matters, let the guard cross (e.g. a slightly lower threshold)"
            )
            if len(run.warnings) >= MAX_WARNINGS:
                return


def _dips(g):
    """Per atom (column of g, rows the instants of a step), its closest inner instant, and the
    atoms that come closer to 0 there than at both ends."""
    absolute = np.abs(g)
    inner = np.argmin(absolute[1:-1], axis=0) + 1
    closest = absolute[inner, np.arange(g.shape[1])]
    return inner, np.flatnonzero((closest < absolute[0]) & (closest < absolute[-1]))


def _closest_approach(f, lo: float, hi: float) -> tuple[float, float]:
    """Golden-section search for the minimum of f on [lo, hi] (f unimodal there)."""
    ratio = (math.sqrt(5) - 1) / 2
    a, b = lo, hi
    c, d = b - ratio * (b - a), a + ratio * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(60):
        if b - a <= instants.time_tol(b):
            break
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - ratio * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + ratio * (b - a)
            fd = f(d)
    return (c, fc) if fc < fd else (d, fd)
