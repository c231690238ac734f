"""A guard crossed over many steps, integrated in the guard's own coordinate (method ``reach``).

When the runs of a box reach a guard g >= 0 at instants spread over more than one validated
time step (a stiff loop caps the step, or the box is wide along the flow), the crossing is not
located in time at all. Along the flow g changes at the rate L = L_f g (its Lie derivative),
and while L > 0 the value of g can stand in for time as the independent variable. Scaled so
that every run starts at tau = 0 and meets the surface at tau = 1:

    dx/dtau = c f(x, t) / L(x, t),   dt/dtau = c / L(x, t),   c = -g(x(0), t(0)) > 0,

so that dg/dtau = c and g = -c (1 - tau): every run of the box is on the surface g = 0 at the
same tau, with its own crossing instant t(1). Integrated with the ordinary validated Taylor
model steps (flowpipe.py) over the augmented state (x, t), the result keeps its functional
dependence on the initial values (no box is formed), and the tube over tau in [0, 1] holds,
for every run, exactly its states from the window's start until its crossing.

Soundness: the Picard validation encloses the solution of the augmented system for every
value of c in its enclosure (c is fixed per run); L > 0 on the whole tube is part of the
validation (a step whose L may reach 0 is refused), so along each run g increases strictly
and g < 0 before tau = 1: the crossing found is the run's first. The tau steps are dyadic
fractions, so they add up to 1 exactly.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from ..numeric.lohner import JacobianEnclosure
from ..numeric.taylor import TM
from ..numeric.tmeval import Unsupported
from ..numeric.tmfunctions import tm_reciprocal
from .carry import carry
from .flowpipe import Step
from .flowpipe import step as flow_step

Field = Callable[[Sequence[TM], TM], list[TM]]  # (state, time) -> derivatives


class NotTransversal(Exception):
    """The rate of the guard may be <= 0 somewhere on a step's tube. Not an ArithmeticError (which
    the flowpipe step takes for "try a shorter step"): ``to_surface`` shortens the step only while
    the rate is positive at the step's start; runs that turn back before the guard (a guard only
    touched) never reach it, whatever the step."""


def rescaled_field(field: Field, rate: Callable[[Sequence[TM], TM], TM], distance: TM) -> Field:
    """The augmented field over (x..., t) with the guard value as independent variable."""

    def f(aug: Sequence[TM], _tau: TM) -> list[TM]:
        state, time = list(aug[:-1]), aug[-1]
        try:
            r = rate(state, time)
            if not r.range()[0] > 0.0:
                raise NotTransversal("the guard's rate may be <= 0")
            k = distance * tm_reciprocal(r)
            return [d * k for d in field(state, time)] + [k]
        except Unsupported as exc:
            raise ArithmeticError(str(exc)) from None

    return f


def to_surface(
    field: Field,
    rate: Callable[[Sequence[TM], TM], TM],
    state: Sequence[TM],
    time: TM,
    distance: TM,
    time_at: Callable[[float], TM],
    on_step: Callable[[Step], None],
    *,
    jacobian: Callable[[list[TM]], JacobianEnclosure | None] | None = None,
    fixed: Sequence[int] = (),
    lohner_above: float = 1e-10,
    lohner_rate: float = 5.0,
    lohner_rho: float = 3.0,
    min_step: float = 2.0**-12,
    max_steps: int = 10000,
    max_grazes: int = 2,
) -> tuple[list[TM], TM, int]:
    """Integrate from tau = 0 to 1; ``on_step`` sees every validated step (its segment over
    (d, s): the states followed by the time). With ``jacobian`` (an interval matrix enclosing
    the augmented field's Jacobian over a tube), a state whose remainder wraps is carried with
    a Lohner deviation (carry.py). Returns the state and time at the surface and the number of
    step attempts; raises ArithmeticError when a step cannot be validated."""
    f = rescaled_field(field, rate, distance)
    aug = list(state) + [time]
    deviation = None
    done, dtau, cap, attempts, grazes = 0.0, 1.0, 1.0, 0, 0
    while done < 1.0:
        dtau = min(dtau, cap, 1.0 - done)  # dyadic fractions >= min_step: their sums are exact
        attempts += 1
        if attempts > max_steps:
            raise ArithmeticError(f"more than {max_steps} steps to reach the guard")
        try:
            st = flow_step(f, aug, dtau, time_at)
        except ArithmeticError:
            st = None
        except NotTransversal:
            # a rate that may reach 0 on the step's tube: where it is positive at the step's start,
            # a shorter step (a narrower tube) may keep it positive; where it may be 0 already,
            # no step can (runs that only touch the guard, or turn back before it)
            grazes += 1
            if grazes > max_grazes or not _rate_positive(rate, aug):
                raise ArithmeticError("the guard's rate may reach 0 (some runs may turn back before it)") from None
            st = None
        if st is None:
            dtau *= 0.5
            if dtau < min_step:
                raise ArithmeticError("a step towards the guard cannot be validated")
            continue
        on_step(st)
        out = None
        if jacobian is not None:
            try:
                out = carry(aug, deviation, st, f, time_at, jacobian, above=lohner_above, rate=lohner_rate, fixed=fixed)
            except (ArithmeticError, NotTransversal):
                out = None
        if out is None or out.deviation is None:
            aug, deviation, cap = (list(st.end) if out is None else out.state), None, 1.0
        else:
            aug, deviation = out.state, out.deviation
            cap = _dyadic_below(lohner_rho / out.norm, min_step) if out.norm > 0 else 1.0
        done += dtau
        dtau = min(1.0, 2.0 * dtau)
    return aug[:-1], aug[-1], attempts


def _rate_positive(rate: Callable[[Sequence[TM], TM], TM], aug: Sequence[TM]) -> bool:
    try:
        return rate(list(aug[:-1]), aug[-1]).range()[0] > 0.0
    except (ArithmeticError, Unsupported):
        return False


def _dyadic_below(x: float, least: float) -> float:
    """The largest power of 2 <= x, within [least, 1]."""
    if not x < 1.0:
        return 1.0
    if not x > least:
        return least
    return 2.0 ** math.floor(math.log2(x))
