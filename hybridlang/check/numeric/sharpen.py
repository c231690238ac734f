"""Sharper bounds of a Taylor model's range: branch and bound over its domain.

``TM.range`` bounds every monomial by 1 in absolute value. That is exact for the linear part
(its extreme lies at a corner) but loose once the higher-order terms matter: near the peak of
a Van der Pol orbit the bound of ``y`` over one step exceeds the true maximum by several times
the remainder. ``upper`` bisects the domain where the bound is worst, each half re-parametrized
to the full domain (``taylor.restrict`` for an initial value, ``time_slice`` for the step's
time), and takes the largest bound of the pieces: every point of the domain lies in a piece,
so it bounds the model's values everywhere (each piece's bound is a sound bound of the piece;
a piece also keeps its parent's bound, which holds on it as well).

The search stops as soon as the bound is below the goal, when the budget of pieces is spent,
or when the goal cannot be met: the polynomial at the centre of a piece plus the remainder's
lower end is above it (a float evaluation; it only decides when to give up, never a bound).
"""

from __future__ import annotations

import heapq

import numpy as np

from .taylor import TM, restrict


def upper(tm: TM, goal: float, budget: int = 48) -> float:
    """A sound upper bound of tm over its domain, sharpened until it is below ``goal`` (or no
    better one is found within ``budget`` bisections)."""
    hi = tm.range()[1]
    if hi < goal or tm.is_constant:
        return hi
    b = tm.basis
    exps = b.exponents
    nonlinear = b.degree >= 2
    if not np.any(tm.coeffs[nonlinear]):
        return hi  # linear: the bound is exact up to rounding
    centre = np.zeros(b.nvars)
    centre[b.time_var] = 0.5
    heap = [(-hi, 0, tm)]
    count = 1
    for _ in range(budget):
        neg, _, piece = heap[0]
        if -neg < goal:
            break
        if piece.value_at(centre) + piece.rem[0] >= goal:
            break  # the piece's values reach the goal: no bound below it exists
        var = _worst_variable(piece, exps, nonlinear)
        if var is None:
            break
        heapq.heappop(heap)
        for half in _halves(piece, var):
            h = min(half.range()[1], -neg)
            heapq.heappush(heap, (-h, count, half))
            count += 1
    return -heap[0][0]


def lower(tm: TM, goal: float, budget: int = 48) -> float:
    """A sound lower bound of tm, sharpened until it is above ``goal`` (see ``upper``)."""
    return -upper(-tm, -goal, budget)


def _worst_variable(tm: TM, exps: np.ndarray, nonlinear: np.ndarray) -> int | None:
    """The variable whose nonlinear monomials weigh most (halving it shrinks them most)."""
    weight = np.abs(tm.coeffs) * nonlinear
    per_var = (weight[:, None] * (exps > 0)).sum(axis=0)
    k = int(np.argmax(per_var))
    return k if per_var[k] > 0 else None


def _halves(tm: TM, k: int) -> tuple[TM, TM]:
    if k == tm.basis.time_var:
        return tm.time_slice(0.0, 0.5), tm.time_slice(0.5, 1.0)
    return restrict(tm, k, -1.0, 0.0), restrict(tm, k, 0.0, 1.0)
