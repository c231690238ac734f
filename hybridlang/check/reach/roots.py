"""The crossing time of a guard as a Taylor model in the initial values.

On a crossing window of length H the guard function is a model G(d, s), s in [0, 1] the
window's local time, increasing in s with a slope bounded below. Its root sigma(d) is found as a
polynomial by Newton's method on the polynomial part, then bracketed rigorously: a remainder
rho is accepted only when G(d, sigma(d) - rho) < 0 and G(d, sigma(d) + rho) > 0 for every d,
so by monotonicity the one root of each run lies in sigma(d) +- rho.
"""

from __future__ import annotations

import math

from ..numeric.taylor import TM, compose_time
from .outcome import Abort


def crossing_time(G: TM, slope_lo: float) -> TM:
    """sigma(d) with G(d, sigma(d)) = 0, G increasing in sigma with slope >= slope_lo."""
    b = G.basis
    poly = TM(b, G.coeffs, (0.0, 0.0))
    s0, deriv = _root_at_centre(G, slope_lo)
    sigma = TM.constant(b, s0)
    for _ in range(b.order + 2):
        clamped = TM(b, sigma.coeffs, (0.0, 0.0))
        try:
            val = compose_time(poly, clamped)
        except ValueError:
            raise Abort("the crossing time leaves its window") from None
        sigma = TM(b, (sigma - val.scale(1.0 / deriv)).coeffs, (0.0, 0.0))
    return _bracketed(G, sigma, slope_lo)


def _root_at_centre(G: TM, slope_lo: float) -> tuple[float, float]:
    """The root at d = 0 by bisection on the polynomial part, and the slope there (at least
    ``slope_lo`` where the polynomial's own is 0), for Newton's method."""
    b = G.basis
    tv = b.time_var
    at0 = [float(c) for c, e in zip(G.coeffs, b.exponents) if not any(e[:tv])]
    pows = [int(e[tv]) for e in b.exponents if not any(e[:tv])]

    def g0(s: float) -> float:
        return sum(c * s**p for c, p in zip(at0, pows))

    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if g0(mid) < 0:
            lo = mid
        else:
            hi = mid
    s0 = 0.5 * (lo + hi)
    deriv = sum(c * p * s0 ** (p - 1) for c, p in zip(at0, pows) if p > 0) or slope_lo
    return s0, deriv


def _bracketed(G: TM, sigma: TM, slope_lo: float) -> TM:
    """``sigma`` with a remainder that rigorously brackets every run's root: G < 0 at
    sigma - rho and G > 0 at sigma + rho for every d."""
    b = G.basis
    try:
        residual = compose_time(G, TM(b, sigma.coeffs, (0.0, 0.0))).range()
    except ValueError:
        raise Abort("the crossing time leaves its window") from None
    rho = math.nextafter(max(abs(residual[0]), abs(residual[1])) / slope_lo, math.inf) * 1.01 + 1e-15
    lo_end = sigma.add_scalar(-rho).range()[0]
    hi_end = sigma.add_scalar(rho).range()[1]
    if lo_end < 0.0 or hi_end > 1.0:
        raise Abort("the crossing time cannot be placed inside its window")
    for sign in (-1.0, 1.0):
        probe = TM(b, sigma.add_scalar(sign * rho).coeffs, (0.0, 0.0))
        try:
            r = compose_time(G, probe).range()
        except ValueError:
            raise Abort("the crossing time leaves its window") from None
        if not (r[1] < 0 if sign < 0 else r[0] > 0):
            raise Abort("the crossing time cannot be bracketed (precision)")
    return TM(b, sigma.coeffs, (-rho, rho))
