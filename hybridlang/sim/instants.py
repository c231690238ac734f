"""The rules of an instant: where, inside one integrator step, a guard starts to hold or an
invariant stops holding. The single-run simulator (``engine``) and the ensemble (``ensemble``,
``ensemble_jumps``) both decide their instants here.

Every comparison of a current guard or invariant is an *atom* g = lhs - rhs, tracked by one
boolean (``track``). Inside a step, on the step's dense output:

1. **Extrema.** Where an atom's rate (its derivative along the flow, generated from
   ``symbolic.lie_derivative``) changes sign between the step's ends and its inner scan points
   (``INTERIOR``), the root of the rate is located: an extremum of the atom. Between two
   consecutive candidate instants (scan points and extrema) every differentiable atom is
   monotone, so it crosses 0 at most once there.
2. **Crossings.** The candidate instants are visited in time order; where the tracked booleans
   differ from those at the instant before, each changed atom's crossing is located (regula
   falsi, ``locate``) and the crossings are visited in time order.
3. **The whole guard at the instant.** At a crossing the crossing atoms are 0: the guards and
   invariants are evaluated twice, with those atoms at their boundary value (``AT_ZERO``: the
   instant itself) and on their new side (just after it). A jump is enabled when its guard holds
   at the instant or just after it (urgency: the jump is taken at the first instant its guard
   holds, or at the infimum of an interval where it holds); the first enabled in declaration
   order wins. An invariant fails when it fails at the instant or just after it. So a point
   guard (``x >= 1 and x <= 1``), a window narrower than a step, and a crossing are all found.
4. **Touches.** An extremum at which the atom is within its value tolerance of 0 (``value_tol``:
   rounding for atoms that read no variable, else 10 times the integration tolerance) is a
   *touch*: the atom stands on its boundary at that instant and on its side of the neighbouring
   instants on both sides (a computed excursion across 0 thinner than the tolerance is not a
   crossing). The guards are evaluated there with the atom at its boundary. When that decision
   differs from the one with the atom off its boundary, floating point cannot decide it: the
   boundary decision is taken and the run is marked *uncertain* at that instant
   (``Context.note_uncertain``), never silently.
5. **Accuracy.** A located crossing of an integrated atom is uncertain in time by about
   (atol + rtol |scale|) / |slope| (``refinement``); where that is too coarse for
   ``INSTANT_TOL`` (a small slope, as at the start of a narrow window), the run is simulated
   again from its start at tighter tolerances (engine.Simulator.run; the ensemble hands such a
   run to it).
6. **The end time.** A guard that becomes true exactly at the end time is taken there
   (``at_end``: the last step looked at a hair past the end).

The zero-time chain after an instant keeps the quantities that met there on their boundary
(``sides``, ``same_quantities``, ``reads_of_sides``, ``boundary_truths``); Zeno runs and
chattering are decided in ``zeno``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..ir.nodes import Op

EPS = float(np.finfo(float).eps)
TIME_TOL = 8 * EPS  # relative: crossings and extrema are located to 8 eps max(1, |t|)
INTERIOR = (0.2, 0.4, 0.6, 0.8)  # the fractions of a step where its atoms are also looked at
ROUNDING = 16 * EPS  # relative rounding allowance of an atom's value (times max(1, |lhs|, |rhs|))
INTEGRATION = 10.0  # an integrated atom's value is trusted to this many times atol + rtol |side|
MAX_UNCERTAIN = 20  # instants noted per run
HIT_WINDOW = 4  # crossings located within this many time tolerances of each other happen at one instant


def hermite_weights(s):
    """The cubic Hermite basis at the fractions ``s`` of a step (the first look's interpolant)."""
    s = np.asarray(s, dtype=float)
    s2, s3 = s * s, s * s * s
    return 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, 3 * s2 - 2 * s3, s3 - s2


# at the first look's instants (0, the inner ones, 1): numpy rows, and per inner instant the
# four weights as floats (the single run computes them on floats, the ensemble on arrays)
GRID_WEIGHTS = hermite_weights([0.0, *INTERIOR, 1.0])
INNER_WEIGHTS = tuple(zip(*(w[1:-1].tolist() for w in GRID_WEIGHTS)))

# an atom's truth when lhs - rhs is exactly 0
AT_ZERO = {Op.LE: True, Op.GE: True, Op.EQ: True, Op.LT: False, Op.GT: False, Op.NE: False}


def time_tol(t: float) -> float:
    return TIME_TOL * max(1.0, abs(t))


def track(op: Op):
    """The tracked boolean of an atom as a function of g: a change of it is a crossing."""
    if op is Op.LT:
        return lambda g: g < 0.0
    if op is Op.LE:
        return lambda g: g <= 0.0
    if op is Op.GE:
        return lambda g: g >= 0.0
    return lambda g: g > 0.0  # GT, and the sign of EQ / NE atoms


def off_boundary_truth(op: Op, bit: bool) -> bool:
    """An atom's truth off its boundary, given its tracked boolean there."""
    if op is Op.EQ:
        return False
    if op is Op.NE:
        return True
    return bit


def after_value(op: Op, before: bool) -> bool | None:
    """An atom's truth just after its crossing (tracked boolean ``before`` before it); None for
    ``!=`` (left to the state)."""
    if op is Op.EQ:
        return True
    if op is Op.NE:
        return None
    return not before


def value_tol(exact: bool, scale: float, rtol: float, atol: float) -> float:
    """How far from 0 an atom's computed value may be from its true value: rounding, plus for
    an atom that reads a variable the integration error (``INTEGRATION`` times the tolerances)."""
    scale = max(1.0, abs(scale)) if math.isfinite(scale) else math.inf
    tol = ROUNDING * scale
    if not exact:
        tol += INTEGRATION * (atol + rtol * scale)
    return tol


def first_enabled(enabled, t: float, y, after: tuple, at: tuple) -> int:
    """The first guard, in declaration order, that holds at the instant (atoms ``at``) or just
    after it (atoms ``after``); -1 if none."""
    a = enabled(t, y, after)
    if at is after:
        return a
    b = enabled(t, y, at)
    if a < 0:
        return b
    return a if b < 0 or a < b else b


def first_violated(violated, t: float, y, after: tuple, at: tuple) -> int:
    """The first invariant that fails at the instant or just after it; -1 if none."""
    a = violated(t, y, after)
    if at is after:
        return a
    b = violated(t, y, at)
    if a < 0:
        return b
    return a if b < 0 or a < b else b


@dataclass(frozen=True)
class Decision:
    """An instant where a guard holds or an invariant fails: the run moves there and settles.
    ``after``, ``at``: per atom None or its forced truth just after the instant and at it;
    ``boundary``: the atoms that stand on their boundary there (the zero-time chain keeps them
    at 0 until a reset changes what they read)."""

    t: float
    y: object
    after: tuple
    at: tuple
    boundary: tuple  # atom indices
    crossed: tuple = ()  # the atoms located by their crossing there (not touches): their slope decides the accuracy


# ---------------------------------------------------------------- the zero-time chain
#
# After a jump taken at a crossing (or a touch) the flow has changed, but the quantities that
# met there still stand exactly on their boundary: every atom of the next modes comparing the
# same two quantities (either way round) is evaluated with lhs - rhs = 0, until a reset changes
# a variable they read. The single run keeps the set of those pairs of sides; the ensemble
# keeps the same rule as tables over its mode vectors (ensemble_jumps.boundary_table and
# reset_table), built from these predicates.


def sides(atom) -> tuple:
    """An atom's two sides (lhs, rhs): the quantities it compares."""
    return (atom.args[0], atom.args[1])


def same_quantities(a: tuple, b: tuple) -> bool:
    """Whether two pairs of sides compare the same two quantities (either way round)."""
    return a == b or a == b[::-1]


_READS: dict[tuple, frozenset] = {}


def reads_of_sides(pair: tuple) -> frozenset:
    """The variables read by a pair of sides (memoized: called at every jump)."""
    names = _READS.get(pair)
    if names is None:
        from ..ir.nodes import symbols

        names = _READS[pair] = frozenset(symbols(pair[0], Op.VAR) | symbols(pair[1], Op.VAR))
        if len(_READS) > 100_000:
            _READS.clear()
    return names


def boundary_truths(exprs, zeros: set) -> tuple:
    """Per atom of ``exprs``: its truth at its boundary where it compares a pair of ``zeros``
    (the quantities standing on their boundary), else None (evaluated on the state)."""
    out = []
    for e in exprs:
        pair = sides(e)
        out.append(AT_ZERO[e.op] if pair in zeros or pair[::-1] in zeros else None)  # same_quantities, by set lookup
    return tuple(out)


class Context:
    """What the rules need from a run (``engine._Run`` provides it)."""

    def atom_exprs(self, code) -> tuple: ...
    def side_groups(self, code) -> tuple: ...
    def note_uncertain(self, t: float, text: str) -> None: ...


# ---------------------------------------------------------------- accuracy of a located instant

INSTANT_TOL = 1e-9  # relative: a located crossing's instant is wanted to 1e-9 max(1, |t|)
ESTIMATE_MARGIN = 4.0  # u over-estimates the error: on sin t windows (both flow forms) the error measured is at most u / 5
REFINE_SAFETY = 10.0  # the tolerances of a refinement are this many times tighter than the estimate asks
FINEST_RTOL = 1e-13  # the tightest relative tolerance a refinement integrates at (DOP853's useful limit)


def refinement(code, decision: Decision, state_at, rtol: float, atol: float) -> tuple[float, float] | None:
    """Whether a located crossing is accurate enough, and if not the tolerances to simulate the
    run again at (from its start: the error of the state is global): (rtol, atol), or None.

    An integrated atom's value is trusted to about atol + rtol |scale|; at its crossing, with
    slope s (its rate along the flow, else a central difference on the dense output), the
    instant is then uncertain by u = (atol + rtol max(1, |scale|)) / |s|, a pessimistic bound:
    the errors measured at the starts of windows of sin t (x' = cos(time) and x' = v, v' = -x)
    are at most u / 5. Where u exceeds ``ESTIMATE_MARGIN`` ``INSTANT_TOL`` max(1, |t|) (a window of 1e-3 s around a maximum of sin t has slope 5e-4
    at its start: u = 2e-6 at the default tolerances), both tolerances are scaled down by the
    same factor, to bring u to a tenth of the target (``REFINE_SAFETY``: the global error is
    not the tolerance), but not below ``FINEST_RTOL``. Atoms that read no
    variable are exact to rounding; touches (slope 0) are decided by their own rule."""
    t, y = decision.t, decision.y
    need = INSTANT_TOL * max(1.0, abs(t))
    worst = 0.0
    rates = None
    for k in decision.crossed:
        if code.atom_exact[k]:
            continue
        if rates is None:
            rates = safe_rates(code, t, y) if any(code.rate_ok) else ()
        if code.rate_ok[k] and rates:
            slope = rates[k]
        else:
            d = 1e-7 * max(1.0, abs(t))
            try:
                slope = (code.atoms(t + d, state_at(t + d))[k] - code.atoms(t - d, state_at(t - d))[k]) / (2 * d)
            except (ArithmeticError, ValueError):
                continue
        scale = code.scales(t, y)[k]
        if not (math.isfinite(slope) and math.isfinite(scale)):
            continue
        u = (atol + rtol * max(1.0, abs(scale))) / abs(slope) if slope != 0.0 else math.inf
        worst = max(worst, u)
    if worst <= ESTIMATE_MARGIN * need:
        return None
    new_rtol = max(min(rtol * need / (REFINE_SAFETY * worst), 0.1 * rtol), FINEST_RTOL)  # at least 10 times tighter
    if new_rtol >= rtol:
        return None  # already integrated at the finest tolerances
    return new_rtol, atol * (new_rtol / rtol)


def may_need_refinement(rates, scales, t, crossed, exact, rate_ok, rtol: float, atol: float):
    """A screen of ``refinement`` over arrays (the ensemble's crossings: rows atoms, columns
    runs): False only where ``refinement`` surely returns None, with a factor 2 to spare for the
    last bits in which the vectorized rates and scales may differ from the scalar ones; the
    columns it lets through are decided by ``refinement`` itself."""
    with np.errstate(all="ignore"):
        u = (atol + rtol * np.maximum(1.0, np.abs(scales))) / np.abs(rates)
        limit = 0.5 * ESTIMATE_MARGIN * INSTANT_TOL * np.maximum(1.0, np.abs(t))
        doubt = ~(u <= limit) | ~np.asarray(rate_ok, dtype=bool)[:, None]
    return (crossed & ~np.asarray(exact, dtype=bool)[:, None] & doubt).any(axis=0)


# ---------------------------------------------------------------- the step


def safe_rates(code, t: float, y):
    """The atoms' rates at (t, y), or None where they cannot be evaluated (a derivative outside
    its function's domain: the rates are a hint for where to look, never a failure of the run)."""
    try:
        r = code.rates(t, y)
    except (ArithmeticError, ValueError):
        return None
    total = sum(r)
    return r if total - total == 0.0 else None  # every rate finite


def _toward(g: float, r_a: float, r_b: float) -> bool:
    """Whether an atom with value g and rate r_a at one instant, r_b at the next, turns in
    between after moving towards 0 (or from it): an extremum that may reach 0. A turn away
    from 0 cannot: the atom then returns towards 0, and a crossing shows at the next instant."""
    if r_a > 0.0:
        return r_b <= 0.0 and not g > 0.0
    if r_a < 0.0:
        return r_b >= 0.0 and not g < 0.0
    return False


def turns(rate_ok, g_rows, r_first, r_last) -> bool:
    """The cheap first look for extrema: whether some differentiable atom may turn towards 0
    between the instants of ``g_rows`` (the atoms at the step's start, its inner instants on a
    first-look interpolant, its end), given the rates at the step's ends (None: unknown, counted
    as a turn). A single extremum between two instants shows as a sample beyond both its
    neighbours, or as an end rate that disagrees with the first (last) difference; it may reach
    0 when it is a maximum between samples <= 0 or a minimum between samples >= 0."""
    if r_first is None or r_last is None:
        return True
    last = len(g_rows) - 1
    columns = list(zip(*g_rows))
    for k, ok in enumerate(rate_ok):
        if not ok:
            continue
        seq = columns[k]
        a, b = r_first[k], r_last[k]
        # the common case first: strictly monotone samples, the end rates agreeing
        if a > 0.0 and b > 0.0:
            if all(x < y for x, y in zip(seq, seq[1:])):
                continue
        elif a < 0.0 and b < 0.0:
            if all(x > y for x, y in zip(seq, seq[1:])):
                continue
        if _turns_one(seq, a, b, last):
            return True
    return False


def _turns_one(seq, r_first: float, r_last: float, last: int) -> bool:
    for i in range(last + 1):
        g = seq[i]
        if g != g:  # not a number: look
            return True
        if i == 0:
            d = seq[1] - g
            if (r_first < 0.0 and d > 0.0 and g >= 0.0 and seq[1] >= 0.0) or (
                r_first > 0.0 and d < 0.0 and g <= 0.0 and seq[1] <= 0.0
            ):
                return True
        elif i == last:
            d = g - seq[i - 1]
            if (r_last <= 0.0 and d > 0.0 and g <= 0.0 and seq[i - 1] <= 0.0) or (
                r_last >= 0.0 and d < 0.0 and g >= 0.0 and seq[i - 1] >= 0.0
            ):
                return True
        else:
            a, b = seq[i - 1], seq[i + 1]
            if not g == a == b:
                if g >= a and g >= b and a <= 0.0 and b <= 0.0:  # a maximum between samples <= 0
                    return True
                if g <= a and g <= b and a >= 0.0 and b >= 0.0:  # a minimum between samples >= 0
                    return True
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
    points = []  # (t, probed state or None, touch atoms)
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
        touches = ()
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
    at = [None] * n
    off = [None] * n
    for k in touches:
        op = code.atom_ops[k]
        at[k] = AT_ZERO[op]
        off[k] = off_boundary_truth(op, bool(mask >> k & 1))
    at, off = tuple(at), tuple(off)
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
    """Locate the atoms that changed between ``lo`` (booleans ``mask``) and ``hi`` (``new_mask``),
    in time order; the first crossing where a guard holds or an invariant fails: a Decision."""
    changed = mask ^ new_mask
    roots = []
    groups = ctx.side_groups(code)
    found: dict[int, float] = {}  # the atoms of the same two sides (a group) -> the crossing located for them
    values: dict[float, tuple] = {}

    def atoms_at(t: float) -> tuple:
        v = values.get(t)
        if v is None:
            v = values[t] = code.atoms(t, probe_at(t))
        return v

    ops = code.atom_ops
    for k, op in enumerate(ops):
        if changed >> k & 1:
            group = groups[k]
            t_k = locate(atoms_at, k, op, lo, hi, bool(mask >> k & 1), guess=found.get(group))
            found.setdefault(group, t_k)
            roots.append((min(t_k, t_cap), k))
    roots.sort()
    for t_hit, _k in roots:
        y_hit = state_at(t_hit)
        window = HIT_WINDOW * time_tol(t_hit)
        hits = tuple(i for t_i, i in roots if abs(t_i - t_hit) <= window)
        after, at = crossing_flags(ops, mask, hits)
        if (
            first_enabled(code.enabled, t_hit, y_hit, after, at) >= 0
            or first_violated(code.violated, t_hit, y_hit, after, at) >= 0
        ):
            return Decision(float(t_hit), y_hit, after, at, tuple(i for i in hits if ops[i] is not Op.NE), tuple(hits))
    return None


def crossing_flags(ops: tuple, mask: int, hits: tuple) -> tuple[tuple, tuple]:
    """The forced truths of the atoms at a crossing of the atoms ``hits`` (their tracked booleans
    before it in ``mask``): (after, at), per atom None (evaluated on the state) or its truth just
    after the instant (its new side; ``==`` true, ``!=`` left to the state) and at the instant
    (0: ``AT_ZERO``). ``at is after`` when the instant adds nothing: each crossing atom stands at
    0 as it stood before its crossing (it leaves the set where it holds), and just before the
    instant no guard held and every invariant did. The single run's ``crossings`` and the
    ensemble's (tabulated per pattern of hits, ``ensemble_jumps``) both take their flags here."""
    after = [None] * len(ops)
    at = [None] * len(ops)
    for i in hits:
        after[i] = after_value(ops[i], bool(mask >> i & 1))
        at[i] = AT_ZERO[ops[i]]
    after = tuple(after)
    if any(AT_ZERO[ops[i]] != off_boundary_truth(ops[i], bool(mask >> i & 1)) for i in hits):
        return after, tuple(at)
    return after, after


def locate(atoms_at, k: int, op: Op, lo: float, hi: float, before: bool, guess: float | None = None) -> float:
    """The first instant in (lo, hi] at which atom k's tracked sign differs from ``before``;
    ``atoms_at(t)`` gives every atom's value at t on the step's dense output.

    Regula falsi with the Anderson-Bjorck modification on g_k over the dense output,
    keeping a bracket [lo, hi] with the old sign at lo and the new sign at hi; returns hi
    when it is tight (the time tolerance). A trial point is kept at least half the
    tolerance inside the bracket, so once the estimate has converged the next trial lands
    past the root and closes the bracket; three trials that do not halve the bracket are
    followed by a bisection, so it shrinks at least geometrically.
    """
    tracked = track(op)

    def g(t: float) -> float:
        return atoms_at(t)[k]

    if guess is not None:
        # another atom with the same two sides crossed at ``guess``: try the tolerance-wide
        # bracket around it first (two evaluations instead of a search)
        tol = time_tol(guess)
        a, b = max(lo, guess - 0.5 * tol), min(hi, guess + 0.5 * tol)
        if a < b and (a == lo or tracked(g(a)) == before) and tracked(g(b)) != before:
            return b
    g_lo, g_hi = g(lo), g(hi)
    side = 0  # -1: lo moved last, 1: hi moved last
    mark, since = hi - lo, 0  # the bracket must halve every 3 trials, else bisect
    isfinite = math.isfinite
    for _ in range(200):
        tol = TIME_TOL * max(1.0, abs(hi))
        if hi - lo <= tol:
            break
        if since == 3:
            stalled = hi - lo > 0.5 * mark
            mark, since = hi - lo, 0
        else:
            stalled = False
        since += 1
        mid = 0.5 * (lo + hi)
        if not stalled and g_hi != g_lo and isfinite(g_lo) and isfinite(g_hi):
            secant = hi - g_hi * (hi - lo) / (g_hi - g_lo)
            if isfinite(secant):
                mid = min(max(secant, lo + 0.5 * tol), hi - 0.5 * tol)
        g_mid = atoms_at(mid)[k]
        if tracked(g_mid) == before:
            if side == -1:  # Anderson-Bjorck: the end that stays has its value scaled down
                m = 1.0 - g_mid / g_lo if g_lo != 0.0 else 0.5
                g_hi *= m if 0.0 < m < 1.0 else 0.5
            lo, g_lo = mid, g_mid
            side = -1
        else:
            if side == 1:
                m = 1.0 - g_mid / g_hi if g_hi != 0.0 else 0.5
                g_lo *= m if 0.0 < m < 1.0 else 0.5
            hi, g_hi = mid, g_mid
            side = 1
    return hi


def _finite(x: float) -> bool:
    return math.isfinite(x)


class Values(list):
    """A state as a list of floats, readable by the generated code (which calls ``tolist``)."""

    def tolist(self) -> list:
        return self


def _as_values(y) -> Values:
    return Values(y.tolist() if hasattr(y, "tolist") else list(y))
