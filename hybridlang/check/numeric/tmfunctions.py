"""Elementary functions of Taylor models (``taylor.TM``): each a truncated Taylor series about
the model's constant term, its coefficients enclosed, plus a rigorous Lagrange remainder."""

from __future__ import annotations

import math

import numpy as np

from .taylor import _U, TM, ZERO, _down, _gamma, _up, iadd, imul, iscale, sym


def _series(x: TM, derivs: list[tuple[float, float]], bound: tuple[float, float]) -> TM:
    """sum_j f^(j)(c)/j! (x - c)^j for j <= order, plus bound * (x - c)^(order+1)/(order+1)!.

    ``derivs[j]`` encloses f^(j)(c); ``bound`` encloses f^(order+1) on the range of x.

    The polynomial is one linear combination of the powers' coefficients, sum_j a_j P_j with a_j
    the midpoint of derivs[j] / j!; its float evaluation is within gamma_(order+2) times
    sum_j |a_j| |P_j|_1 of the exact one (every monomial is at most 1 on the domain). Each term's
    remainder a_j rem(P_j), the a_j's radius and rounding times P_j's range, and that bound join
    the remainder, outward."""
    b = x.basis
    k = b.order
    drange, powers, ranges, stacked = _powers(x)
    coefs = []
    rem = ZERO
    weight = 0.0  # sum_j |a_j| |P_j|_1, rounded up below
    fact = 1.0
    for j in range(k + 1):
        if j > 0:
            fact *= j
        lo, hi = derivs[j]
        mid = 0.5 * lo + 0.5 * hi
        rad = _up(max(hi - mid, mid - lo))
        coef = mid / fact  # rounded: its error (<= U |coef|) joins the coefficient's radius
        coefs.append(coef)
        extra = imul(sym((rad / fact + 2 * _U * abs(coef)) * (1 + 4 * _U)), ranges[j])
        rem = iadd(rem, iadd(iscale(coef, powers[j].rem), extra))
        weight += abs(coef) * powers[j].l1()
    coeffs = np.asarray(coefs) @ stacked
    # the sums behind ``weight`` (and the l1 norms in it) are themselves rounded: a margin
    err = _up(_gamma(k + 2) * weight * (1 + 2 * _gamma(b.size + 2 * k + 4)))
    # Lagrange remainder
    dk = (max(abs(drange[0]), abs(drange[1]))) ** (k + 1)
    fact *= k + 1
    lag = imul(bound, sym(_up(dk / fact) * (1 + 8 * _U)))
    return TM(b, coeffs, iadd(iadd(rem, sym(err)), lag))


_POWERS: list = []  # the last few (x, its powers): sin and cos of one argument share them


def _powers(x: TM):
    """The range of d = x - c (c: x's constant term), the models d^j for j <= order, their
    ranges and their coefficients stacked (row j: d^j); kept for the last few x (by identity,
    its coefficients and remainder compared too)."""
    for y, coeffs, rem, out in _POWERS:
        if y is x and rem == x.rem and np.array_equal(coeffs, x.coeffs):
            return out
    b = x.basis
    c = float(x.coeffs[0])
    shifted = x.add_scalar(-c)
    coeffs = shifted.coeffs.copy()
    coeffs[0] = 0.0
    d = TM(b, coeffs, shifted.rem)
    powers = [TM.constant(b, 1.0)]
    for _ in range(b.order):
        powers.append(powers[-1] * d)
    out = (d.range(), powers, [p.range() for p in powers], np.array([p.coeffs for p in powers]))
    _POWERS.insert(0, (x, x.coeffs.copy(), x.rem, out))
    del _POWERS[4:]
    return out


def _series_within(x: TM, derivs: list[tuple[float, float]], big: float) -> TM:
    """``_series`` where ``big`` bounds |f^(order+1)| on the range of x: the bound rounded up,
    with a relative margin, on both sides of 0."""
    return _series(x, derivs, (-_up(big) * 1.0000001, _up(big) * 1.0000001))


def _widen(v: float, ulps: int = 4) -> tuple[float, float]:
    lo = hi = v
    for _ in range(ulps):
        lo, hi = _down(lo), _up(hi)
    return lo, hi


def _sin_cos_series(x: TM, shift: int) -> TM:
    """sin (``shift`` 0) or cos (1): the derivatives at c cycle through sin, cos, -sin, -cos,
    cos's starting one step on; every derivative lies in [-1, 1]."""
    c = float(x.coeffs[0])
    s, co = math.sin(c), math.cos(c)
    cyc = [_widen(s), _widen(co), _widen(-s), _widen(-co)]
    derivs = [cyc[(j + shift) % 4] for j in range(x.basis.order + 1)]
    return _series(x, derivs, (-1.0, 1.0))


def tm_sin(x: TM) -> TM:
    return _sin_cos_series(x, 0)


def tm_cos(x: TM) -> TM:
    return _sin_cos_series(x, 1)


def tm_exp(x: TM) -> TM:
    c = float(x.coeffs[0])
    e = _widen(math.exp(c))
    lo, hi = x.range()
    bound = (0.0, _widen(math.exp(hi))[1])
    return _series(x, [e] * (x.basis.order + 1), bound)


def tm_reciprocal(x: TM) -> TM:
    lo, hi = x.range()
    if lo <= 0.0 <= hi:
        raise ArithmeticError("division by a Taylor model whose range contains 0")
    c = float(x.coeffs[0])
    k = x.basis.order
    derivs = []
    for j in range(k + 1):
        v = (-1) ** j * math.factorial(j) / c ** (j + 1)
        derivs.append(_widen(v, 8))
    # the remainder of the series about c is exactly (c - x)^(k+1) / (c^(k+1) x): as a Lagrange
    # term, a (k+1)-th derivative of magnitude (k+1)! / (|c|^(k+1) |x|) <= (k+1)! / (|c|^(k+1) m),
    # m the smallest |x| (tighter than the plain bound (k+1)! / m^(k+2), since |c| >= m)
    m = min(abs(lo), abs(hi))
    big = math.factorial(k + 1) / (abs(c) ** (k + 1) * m)
    return _series_within(x, derivs, big)


def _positive(x: TM, name: str) -> tuple[float, float, int]:
    """The low end of x's range (refused unless positive), x's constant term and the order."""
    lo, hi = x.range()
    if lo <= 0.0:
        raise ArithmeticError(f"{name} of a Taylor model whose range reaches 0 or below")
    return lo, float(x.coeffs[0]), x.basis.order


def tm_sqrt(x: TM) -> TM:
    lo, c, k = _positive(x, "sqrt")
    derivs = []
    coef = 1.0
    for j in range(k + 1):
        # d^j/dx^j x^(1/2) = (1/2)(1/2 - 1)...(1/2 - j + 1) x^(1/2 - j)
        derivs.append(_widen(coef * c ** (0.5 - j), 8))
        coef *= 0.5 - j
    big = abs(coef) * lo ** (0.5 - (k + 1))
    return _series_within(x, derivs, big)


def tm_log(x: TM) -> TM:
    lo, c, k = _positive(x, "log")
    derivs = [_widen(math.log(c), 4)]
    for j in range(1, k + 1):
        derivs.append(_widen((-1) ** (j - 1) * math.factorial(j - 1) / c**j, 8))
    big = math.factorial(k) / lo ** (k + 1)
    return _series_within(x, derivs, big)
