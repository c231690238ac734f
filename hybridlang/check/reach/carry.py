"""The state at the end of a validated step, carried with a Lohner deviation once it wraps.

A plain Taylor-model step (flowpipe.py) encloses its end state with an interval remainder,
and on a stiff or rotating flow that remainder wraps: it grows every step although the
solutions do not. ``carry`` switches such a state to core + deviation (lohner.py): the core,
the polynomial part without remainder, is integrated by its own validated step, and the
deviation is mapped by an enclosure of the flow's Jacobian over the step's tube. It serves
both integrations of ``reach``: in time, and in a guard's coordinate (rescale.py).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ..numeric.lohner import Deviation, IMat, JacobianEnclosure, flow_jacobian
from ..numeric.remainders import Queued
from ..numeric.taylor import TM
from .flowpipe import Step
from .flowpipe import step as flow_step


@dataclass
class Carried:
    state: list[TM]
    deviation: Deviation | Queued | None  # None: back to plain steps
    norm: float  # an upper bound of ||df/dx|| over the step (inf when not carrying)
    steps: int  # validated steps this took (the core's)
    local: list[float] | None = None  # the widths of the core step's own remainders (its local error)


def carry(
    start: Sequence[TM],
    deviation: Deviation | Queued | None,
    st: Step,
    field,
    time_at: Callable[[float], TM],
    jacobian: Callable[[list[TM]], JacobianEnclosure | None],
    *,
    above: float,
    rate: float,
    fixed: Sequence[int] = (),
    or_keep: bool = False,
) -> Carried | None:
    """The end state of ``st`` (a step from ``start``), or None to keep the step's own end (its
    remainders are tiny, or grow no faster than exp(rate t)). ``deviation``: the one ``start``
    carries, if any. ``jacobian(segment)``: an interval matrix enclosing df/dx over a tube.
    ``fixed``: components the flow leaves alone, kept exactly as they start. ``or_keep``: the
    deviation may keep its orientation where that is narrower (``Deviation.advance``; for flows
    that read an input, whose share of each step is a wide box).

    Soundness: the state of each run is core(d) + delta with delta in the deviation; the mean
    value theorem maps delta by the flow's Jacobian at points core(d) + theta delta, which are
    in the start set as long as its remainders contain 0 (checked, and kept so), so the
    trajectories from them stay in the step's tube, over which ``jacobian`` encloses df/dx."""
    if not all(x.rem[0] <= 0.0 <= x.rem[1] for x in start):
        # the mean-value argument needs the core itself in the start set (so that the tube of
        # ``st`` holds the runs from every point between the core and a state)
        return None if deviation is None else Carried(list(st.end), None, math.inf, 0)
    if deviation is None:
        growth = 1.0 + rate * st.h
        if not any(b.rem[1] - b.rem[0] > max(above, (a.rem[1] - a.rem[0]) * growth) for a, b in zip(start, st.end)):
            return None
        deviation = Queued.from_box([x.rem[0] for x in start], [x.rem[1] for x in start])
    core = [TM(x.basis, x.coeffs, (0.0, 0.0)) for x in start]
    # (the core has the start's polynomials: the full step's Picard polynomials serve it too)
    core_step = flow_step(field, core, st.h, time_at, poly=st.poly)
    if core_step is None:  # the full step's remainders enclose the core's tube too
        core_step = flow_step(field, core, st.h, time_at, guess=[x.rem for x in st.segment], tighten=8, poly=st.poly)
    A = jacobian(st.segment) if core_step is not None else None
    phi = flow_jacobian(A, st.h) if A is not None else None
    moved = None
    if phi is not None:
        assert core_step is not None  # phi needs A, A the core's step
        local = IMat.from_bounds([x.rem[0] for x in core_step.end], [x.rem[1] for x in core_step.end])
        moved = deviation.advance(phi, local, or_keep=or_keep)
    if moved is None:
        return Carried(list(st.end), None, math.inf, 1)
    assert core_step is not None and A is not None  # moved needs phi
    box = moved.hull()
    lo, hi = box.lo, box.hi
    keep = set(fixed)
    # (the remainders keep 0, so that the next step's mean-value argument holds as well)
    state = [
        x if i in keep else TM(x.basis, y.coeffs, (min(float(lo[i]), 0.0), max(float(hi[i]), 0.0)))
        for i, (x, y) in enumerate(zip(start, core_step.end))
    ]
    return Carried(state, moved, A.norm_inf(), 1, [x.rem[1] - x.rem[0] for x in core_step.end])
