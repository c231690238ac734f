"""The rules inside one step of one run: where, on the step's dense output, the first instant
lies at which a guard holds or an invariant fails (``first_instant``), scanning the step's inner
instants and the atoms' extrema (rules 1, 2 and 4 of ``instants``), and the look a hair past the
end time (``at_end``, rule 6). Crossings between two scanned instants are decided by the
crossing rule (``crossing``), with this run as a batch of one (``single.Crossings``).

The single run scans its steps here; the ensemble hands each step in which an atom may turn
towards 0 to ``first_instant``, run by run, on the dense output it computed.
"""

from __future__ import annotations

import math
from typing import Any

from .crossing import first_crossings
from .instants import AT_ZERO, EPS, INTERIOR, Decision, off_boundary_truth, safe_rates, time_tol, value_tol
from .single import Crossings


def _toward(g: float, r_a: float, r_b: float) -> bool:
    """Whether an atom with value g and rate r_a at one instant, r_b at the next, turns in
    between after moving towards 0 (or from it): an extremum that may reach 0. A turn away
    from 0 cannot: the atom then returns towards 0, and a crossing shows at the next instant."""
    if r_a > 0.0:
        return r_b <= 0.0 and not g > 0.0
    if r_a < 0.0:
        return r_b >= 0.0 and not g < 0.0
    return False


def _locate_rate_root(rate, lo: float, hi: float, r_lo: float, r_hi: float) -> float:
    """A root of rate (sign r_lo at lo, the other sign or 0 at hi) by the Illinois method."""
    if r_hi == 0.0:
        return hi
    side = 0
    for _ in range(100):
        if hi - lo <= time_tol(hi):
            break
        mid = hi - r_hi * (hi - lo) / (r_hi - r_lo)
        if not (lo < mid < hi):
            mid = 0.5 * (lo + hi)
        r_mid = rate(mid)
        if r_mid is None:
            mid = 0.5 * (lo + hi)
            r_mid = rate(mid)
            if r_mid is None:
                return 0.5 * (lo + hi)
        if r_mid == 0.0:
            return mid
        if (r_mid > 0.0) == (r_lo > 0.0):
            lo, r_lo = mid, r_mid
            if side == -1:
                r_hi *= 0.5
            side = -1
        else:
            hi, r_hi = mid, r_mid
            if side == 1:
                r_lo *= 0.5
            side = 1
    # the end where the rate is smaller in magnitude
    return lo if abs(r_lo) < abs(r_hi) else hi


def extrema(code, state_at, ts: list[float], g_rows: list, rows: list) -> list[tuple[float, int]]:
    """The extrema of the differentiable atoms that turn towards 0 between the instants ``ts``
    (the step's start, its inner scan points, its end; ``g_rows``: the atoms there, ``rows``:
    their rates, None where unknown): (t, atom)."""
    out = []
    for i in range(1, len(ts)):
        a, b = rows[i - 1], rows[i]
        if a is None or b is None:
            continue
        g = g_rows[i - 1]
        for k, ok in enumerate(code.rate_ok):
            if not ok:
                continue
            ra, rb = a[k], b[k]
            if _toward(g[k], ra, rb):

                def rate(t: float, k=k):
                    r = safe_rates(code, t, state_at(t))
                    return None if r is None else r[k]

                out.append((_locate_rate_root(rate, ts[i - 1], ts[i], ra, rb), k))
    out.sort()
    return out


def first_instant(
    ctx,
    code,
    state_at,
    probe_at,
    t0: float,
    t1: float,
    mask0: int,
    mask1: int,
    rtol: float,
    atol: float,
    t_cap: float = math.inf,
    scan: bool = True,
    ends: tuple | None = None,
):
    """The first instant in (t0, t1] of a step where a guard holds or an invariant fails: a
    Decision, or None. ``state_at(t)``: the step's dense output at t (the whole state);
    ``probe_at(t)``: the same values for at least the variables the atoms and their rates read
    (cheaper). ``mask0``, ``mask1``: the atoms' tracked booleans at the step's ends; ``ends``:
    (atoms, rates) at t0 and at t1 when known. Returns (decision, the tracked booleans at t1 as
    the rules see them).

    ``scan``: look at the inner instants and the atoms' extrema (False: only the ends, as for a
    step in which no atom turns, or the look a hair past the end time)."""
    points: list[tuple[float, Any, tuple[int, ...]]] = []  # (t, probed state or None, touch atoms)
    if scan and t1 > t0:
        h = t1 - t0
        ts = [t0 + f * h for f in INTERIOR]
        inner = [probe_at(t) for t in ts]
        points = [(t, y, ()) for t, y in zip(ts, inner)]
        if any(code.rate_ok):
            if ends is None:
                y0, y1 = probe_at(t0), probe_at(t1)
                ends = (code.atoms(t0, y0), safe_rates(code, t0, y0), code.atoms(t1, y1), safe_rates(code, t1, y1))
            g0, r0, g1, r1 = ends
            rows = [r0, *(safe_rates(code, t, y) for t, y in zip(ts, inner)), r1]
            g_rows = [g0, *(code.atoms(t, y) for t, y in zip(ts, inner)), g1]
            for t_e, k in extrema(code, probe_at, [t0, *ts, t1], g_rows, rows):
                points.append((t_e, None, (k,)))
            points.sort(key=lambda p: p[0])
    prev_t, prev_mask = t0, mask0
    for t, y, ext in [*points, (t1, None, ())]:
        if t <= prev_t and t != t1:
            continue
        at_end = t == t1 and not ext
        if at_end:
            m = mask1
        else:
            if y is None:
                y = probe_at(t)
            m = code.monitor(t, y)
            if m < 0:
                continue  # not finite there: left to the step's ends
        touches: tuple[int, ...] = ()
        if ext:
            k = ext[0]
            g = code.atoms(t, y)[k]
            scale = code.scales(t, y)[k] if _finite(g) else math.inf
            if abs(g) <= value_tol(code.atom_exact[k], scale, rtol, atol):
                touches = (k,)
                bit = bool(prev_mask >> k & 1)
                m = (m & ~(1 << k)) | (bit << k)  # on its side of the instants around it
        if m != prev_mask:
            decision = crossings(ctx, code, state_at, probe_at, prev_t, min(t, t1), prev_mask, m, t_cap)
            if decision is not None:
                return _with_touches(ctx, code, decision, points, rtol, atol), None
        if touches:
            # another atom crossing within the time tolerance after the touch crosses at its
            # instant (as _with_touches for a touch at the instant of a crossing): both are seen
            # there, whichever rounding puts first
            t_near = min(t + 8 * time_tol(t), t1)
            if t_near > t:
                m_near = code.monitor(t_near, probe_at(t_near))
                bits = sum(1 << k for k in touches)
                if m_near >= 0 and (m_near ^ m) & ~bits:
                    m_near = (m_near & ~bits) | (m & bits)
                    decision = crossings(ctx, code, state_at, probe_at, t, t_near, m, m_near, t_cap)
                    if decision is not None:
                        return _with_touches(ctx, code, decision, points, rtol, atol), None
            decision = touch(ctx, code, t, y, m, touches)
            if decision is not None:
                return Decision(decision.t, state_at(t), decision.after, decision.at, decision.boundary, decision.crossed), None
        prev_t, prev_mask = t, m
        if t >= t1:
            break
    return None, prev_mask


def at_end(ctx, code, state_at, t_old: float, t_end: float, mask: int, rtol: float, atol: float):
    """The look a hair past the end time: a guard that becomes true exactly at the end time is
    taken there, whatever the method: rounding in the integrated state (x = 2.1999999999999997
    for a clock meant to reach 2.2) must not decide it. The last step's polynomial (``state_at``)
    is looked at 1000 rounding units of the time past the end, and a crossing there counts as
    one at the end time. Returns the Decision, or None. The single run and the ensemble both
    end their runs by it."""
    t_ext = t_end + 1e3 * EPS * max(1.0, abs(t_end))
    ext = code.monitor(t_ext, state_at(t_ext))
    if ext < 0 or ext == mask:
        return None
    decision, _ = first_instant(ctx, code, state_at, state_at, t_old, t_ext, mask, ext, rtol, atol, t_cap=t_end, scan=False)
    return decision


def _with_touches(ctx, code, decision: Decision, points: list, rtol: float, atol: float) -> Decision:
    """A crossing at the instant another atom touches its boundary (an extremum there, within
    the value tolerance): that atom stands on its boundary too, so that a guard it decides is
    seen at the same instant (a touch in one automaton and a crossing in another at t = 1)."""
    tol = 8 * time_tol(decision.t)
    near = [k for t_e, _y, ext in points for k in ext if abs(t_e - decision.t) <= tol]
    if not near:
        return decision
    g = code.atoms(decision.t, decision.y)
    scales = code.scales(decision.t, decision.y)
    touching = [
        k
        for k in dict.fromkeys(near)
        if decision.at[k] is None and _finite(g[k]) and abs(g[k]) <= value_tol(code.atom_exact[k], scales[k], rtol, atol)
    ]
    if not touching:
        return decision
    after, at = list(decision.after), list(decision.at)
    for k in touching:
        after[k] = at[k] = AT_ZERO[code.atom_ops[k]]
    if not all(code.atom_exact[k] for k in touching):
        from ..ir.printer import to_source

        exprs = ctx.atom_exprs(code)
        names = ", ".join(f"{to_source(exprs[k])} (off by {abs(g[k]):.2g})" for k in touching)
        ctx.note_uncertain(
            decision.t,
            f"at t = {decision.t:.12g} the condition {names} touches its boundary within the tolerances "
            f"at the instant of another crossing (uncertain: floating point cannot decide whether it is "
            f"reached; taken as reached)",
        )
    return Decision(decision.t, decision.y, tuple(after), tuple(at), decision.boundary + tuple(touching), decision.crossed)


def touch(ctx, code, t: float, y, mask: int, touches: tuple):
    """An instant where the atoms ``touches`` reach their boundary without crossing: the guards
    and invariants with those atoms on their boundary; uncertain when that differs from the
    decision with them off it."""
    n = len(code.atom_ops)
    at_list: list[bool | None] = [None] * n
    off_list: list[bool | None] = [None] * n
    for k in touches:
        op = code.atom_ops[k]
        at_list[k] = AT_ZERO[op]
        off_list[k] = off_boundary_truth(op, bool(mask >> k & 1))
    at, off = tuple(at_list), tuple(off_list)
    try:
        j_at, v_at = code.enabled(t, y, at), code.violated(t, y, at)
        j_off, v_off = code.enabled(t, y, off), code.violated(t, y, off)
    except (ArithmeticError, ValueError):
        return None
    if (j_at, v_at) != (j_off, v_off) and not all(code.atom_exact[k] for k in touches):
        # (an atom that reads only time and parameters is exact to rounding: its touch is decided)
        from ..ir.printer import to_source

        exprs = ctx.atom_exprs(code)
        g = code.atoms(t, y)
        names = ", ".join(f"{to_source(exprs[k])} (off by {abs(g[k]):.2g})" for k in touches)
        ctx.note_uncertain(
            t,
            f"at t = {t:.12g} the condition {names} touches its boundary within the tolerances "
            f"(uncertain: floating point cannot decide whether it is reached; taken as reached)",
        )
    if j_at >= 0 or v_at >= 0:
        return Decision(float(t), y, at, at, tuple(touches))
    return None


def crossings(ctx, code, state_at, probe_at, lo: float, hi: float, mask: int, new_mask: int, t_cap: float = math.inf):
    """The first crossing in (lo, hi] (booleans ``mask`` at lo, ``new_mask`` at hi) where a guard
    holds or an invariant fails: a Decision, or None (the crossing rule, ``crossing``, on this
    run as a batch of one; ``t_cap``: no crossing is placed later than it)."""
    for decision in first_crossings(Crossings(ctx, code, state_at, probe_at, lo, hi, mask, new_mask, t_cap)):
        return decision
    return None


def _finite(x: float) -> bool:
    return math.isfinite(x)
