"""Plain crossings: inside a stretch of a step in which some atoms changed their tracked sign,
the first crossing at which a jump is enabled or an invariant fails.

1. **Where each crossing lies.** Each changed atom's crossing is located on the step's dense
   output by regula falsi with the Anderson-Bjorck modification (``regula_falsi``): the first
   instant with the atom's new tracked sign, to ``instants.TIME_TOL`` relative. An atom with
   the same two sides as one already located in the same stretch is tried first in the
   tolerance-wide bracket around that instant (``guess_bracket``: two evaluations instead of a
   search), so both are seen at one instant.
2. **In time order.** The located instants are visited in time order; the atoms located within
   ``instants.hit_window`` of one cross there together (its hits).
3. **The whole guard there.** The guards and invariants are evaluated there with the hits'
   forced truths (``instants.crossing_flags``): just after the instant and, where it adds
   something, at it. The first instant at which a jump is enabled or an invariant fails, at it
   or just after it, is the decision (``instants.Decision``: boundary = the hits but ``!=``).

Written once, over a batch of steps (``Batch``): the single run is a batch of one (``single``,
on floats) and the ensemble a batch of arrays (``ensemble.batch``, the crossings of many runs in
a few vectorized calls). The regula falsi's iteration is written once, with numpy's
elementwise operations (``xp.where``, ...), and driven on many brackets at once, each until its
own is tight (``regula_falsi_many``); the one-bracket driver (``regula_falsi``) runs the same
source specialized to floats (``on_floats``: each ``xp.where(c, a, b)`` is ``a if c else b``),
so that a single run pays no numpy call per trial.
"""

from __future__ import annotations

import ast
import inspect
import math
import textwrap
from collections.abc import Iterator
from typing import Protocol

import numpy as np

from .instants import TIME_TOL

MAX_TRIALS = 200


class Batch(Protocol):
    """What the crossing rule needs of a batch of steps: per run, the stretch (lo, hi] of a step
    in which some atoms changed, its dense output, the atoms' tracked booleans before. Per-run
    values are the backend's (numbers for the single run, arrays for the ensemble)."""

    def locate(self):
        """Rule 1: the located instants of every run's changed atoms (``regula_falsi``)."""

    def ranks(self, located) -> int:
        """How many located instants the run with the most has."""

    def at_rank(self, located, rank: int, pending):
        """The ``pending`` runs that have a ``rank``-th located instant (in time order), at it;
        None if none has."""

    def hits(self, located, at):
        """Per run, the atoms located within ``instants.hit_window`` of its instant."""

    def crossing_flags(self, at, hits):
        """Per run, ``instants.crossing_flags`` of its hits."""

    def enabled_or_violated(self, at, flags):
        """Per run, whether a jump is enabled or an invariant fails at the instant or just
        after it (the state there from the dense output)."""

    def decide(self, at, found, flags, hits, pending):
        """(the runs decided at this rank, with their instants and flags, or None; the runs
        still pending, or None)."""

    def everyone(self):
        """All runs of the batch, pending."""


def first_crossings(batch: Batch) -> Iterator:
    """The decisions of the batch's runs, rank after rank of located instants (rules 2 and 3):
    the backend's decided runs at each rank where some run was decided."""
    located = batch.locate()
    pending = batch.everyone()
    for rank in range(batch.ranks(located)):
        at = batch.at_rank(located, rank, pending)
        if at is None:
            return
        hits = batch.hits(located, at)
        flags = batch.crossing_flags(at, hits)
        found = batch.enabled_or_violated(at, flags)
        decided, pending = batch.decide(at, found, flags, hits, pending)
        if decided is not None:
            yield decided
        if pending is None:
            return


# ---------------------------------------------------------------- where a crossing lies


def guess_bracket(guess, lo, hi, xp):
    """The tolerance-wide bracket around ``guess`` (another atom of the same two sides crossed
    there), inside (lo, hi]: (a, b). The crossing is at b when a < b, the old sign holds at a
    (or a is lo) and the new one at b."""
    tol = TIME_TOL * xp.maximum(1.0, abs(guess))
    return xp.maximum(lo, guess - 0.5 * tol), xp.minimum(hi, guess + 0.5 * tol)


def _trial(lo, hi, g_lo, g_hi, mark, since, tol, xp):
    """The regula falsi's next trial point in the bracket [lo, hi] (values g_lo, g_hi): the
    secant's root, kept at least half the time tolerance inside the bracket (once the estimate
    has converged the next trial lands past the root and closes the bracket); a bisection where
    the secant is not finite, or where three trials have not halved the bracket (``mark``: its
    width three trials ago; ``since``: trials since), so it shrinks at least geometrically.
    ``tol``: the time tolerance at hi. Returns (trial, mark, since)."""
    width = hi - lo
    check = since == 3
    stalled = check & (width > 0.5 * mark)
    mark = xp.where(check, width, mark)
    since = xp.where(check, 0, since) + 1
    ok = xp.logical_not(stalled) & (g_hi != g_lo) & xp.isfinite(g_lo) & xp.isfinite(g_hi)
    secant = hi - g_hi * width / xp.where(ok, g_hi - g_lo, 1.0)
    ok = ok & xp.isfinite(secant)
    trial = xp.where(ok, xp.minimum(xp.maximum(secant, lo + 0.5 * tol), hi - 0.5 * tol), 0.5 * (lo + hi))
    return trial, mark, since


def _scaled(g_mid, g_moved, xp):
    """Anderson-Bjorck's factor for the end that stays: 1 - g_mid / g_moved, or 1/2 where that
    is not in (0, 1)."""
    m = 1.0 - g_mid / xp.where(g_moved != 0.0, g_moved, math.nan)
    return xp.where((m > 0.0) & (m < 1.0), m, 0.5)


def _advance(lo, hi, g_lo, g_hi, side, mid, g_mid, unchanged, xp):
    """The bracket after a trial at ``mid`` (value ``g_mid``; ``unchanged``: the old sign holds
    there, so lo moves, else hi): the end that stays twice in a row has its value scaled
    (``_scaled``). ``side``: which end moved last (-1: lo, 1: hi). Returns (lo, hi, g_lo, g_hi, side)."""
    new_g_lo = xp.where(unchanged, g_mid, xp.where(side == 1, g_lo * _scaled(g_mid, g_hi, xp), g_lo))
    new_g_hi = xp.where(unchanged, xp.where(side == -1, g_hi * _scaled(g_mid, g_lo, xp), g_hi), g_mid)
    return xp.where(unchanged, mid, lo), xp.where(unchanged, hi, mid), new_g_lo, new_g_hi, xp.where(unchanged, -1, 1)


def regula_falsi(atoms_at, k: int, tracked, before: bool, lo: float, hi: float, g_lo: float, g_hi: float) -> float:
    """The first instant in (lo, hi] at which atom k's tracked sign (``tracked(g)``) differs from
    ``before``, its sign at lo: ``atoms_at(t)``, every atom's value at t on the step's dense
    output. Returns hi when the bracket is tight (the time tolerance)."""
    side, mark, since = 0, hi - lo, 0
    for _ in range(MAX_TRIALS):
        tol = TIME_TOL * max(1.0, abs(hi))
        if hi - lo <= tol:
            break
        mid, mark, since = _trial_on_floats(lo, hi, g_lo, g_hi, mark, since, tol, None)
        g_mid = atoms_at(mid)[k]
        lo, hi, g_lo, g_hi, side = _advance_on_floats(lo, hi, g_lo, g_hi, side, mid, g_mid, tracked(g_mid) == before, None)
    return hi


def regula_falsi_many(g, unchanged, lo: np.ndarray, hi: np.ndarray, g_lo: np.ndarray, g_hi: np.ndarray) -> np.ndarray:
    """``regula_falsi`` on many brackets at once, each until its own is tight: ``g(times,
    which)`` gives the values of the brackets ``which`` at ``times``, ``unchanged(values,
    which)`` whether they have their old tracked signs. The arrays are updated in place."""
    side = np.zeros(len(lo), dtype=np.int64)
    mark = hi - lo
    since = np.zeros(len(lo), dtype=np.int64)
    for _ in range(MAX_TRIALS):
        tol = TIME_TOL * np.maximum(1.0, np.abs(hi))
        active = np.flatnonzero(hi - lo > tol)
        if not len(active):
            break
        la, ha, gl, gh = lo[active], hi[active], g_lo[active], g_hi[active]
        mid, mark[active], since[active] = _trial(la, ha, gl, gh, mark[active], since[active], tol[active], np)
        g_mid = g(mid, active)
        lo[active], hi[active], g_lo[active], g_hi[active], side[active] = _advance(
            la, ha, gl, gh, side[active], mid, g_mid, unchanged(g_mid, active), np
        )
    return hi


# ---------------------------------------------------------------- the same rules on floats


class _ToFloats(ast.NodeTransformer):
    """Rewrites numpy's elementwise calls on ``xp`` as their float forms."""

    NAMES = {"maximum": "max", "minimum": "min", "isfinite": "_isfinite"}

    def visit_Call(self, node: ast.Call):
        self.generic_visit(node)
        f = node.func
        if not (isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and f.value.id == "xp"):
            return node
        if f.attr == "where":
            return ast.IfExp(test=node.args[0], body=node.args[1], orelse=node.args[2])
        if f.attr == "logical_not":
            return ast.UnaryOp(op=ast.Not(), operand=node.args[0])
        return ast.Call(func=ast.Name(id=self.NAMES[f.attr], ctx=ast.Load()), args=node.args, keywords=[])

    def visit_Name(self, node: ast.Name):
        if node.id in _SPECIALIZED:  # a rule function calls the float form of another
            return ast.copy_location(ast.Name(id=node.id + "_on_floats", ctx=node.ctx), node)
        return node

    def visit_FunctionDef(self, node: ast.FunctionDef):
        self.generic_visit(node)
        node.name += "_on_floats"
        return node


def on_floats(*functions):
    """The rule functions ``functions`` (written with numpy's elementwise calls on ``xp``)
    specialized to Python floats: the same source, with ``xp.where(c, a, b)`` as ``a if c else b``
    (only the branch taken is computed), ``xp.maximum`` / ``xp.minimum`` as max / min,
    ``xp.isfinite`` as math.isfinite and ``xp.logical_not(x)`` as ``not x``. The same operations
    on the same values, without a numpy call per element; ``xp`` is ignored."""
    source = "\n\n".join(textwrap.dedent(inspect.getsource(f)) for f in functions)
    tree = ast.fix_missing_locations(_ToFloats().visit(ast.parse(source)))
    namespace = dict(globals(), _isfinite=math.isfinite)
    exec(compile(tree, f"<{__name__}, on floats>", "exec"), namespace)  # our own source, rewritten
    return tuple(namespace[f.__name__ + "_on_floats"] for f in functions)


_SPECIALIZED = {"_trial", "_scaled", "_advance", "guess_bracket"}
_trial_on_floats, _scaled_on_floats, _advance_on_floats, guess_bracket_on_floats = on_floats(
    _trial, _scaled, _advance, guess_bracket
)
