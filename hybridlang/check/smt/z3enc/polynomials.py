"""Exact polynomials in the time tau since a segment began, with z3 terms as coefficients, and their roots."""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

import z3


def rational(value: Fraction | int) -> z3.ArithRef:
    """An exact z3 rational (never through a float)."""
    q = Fraction(value)
    return _ratval(q.numerator, q.denominator)


@functools.lru_cache(maxsize=4096)
def _ratval(numerator: int, denominator: int) -> z3.ArithRef:
    """The z3 term of numerator / denominator, made once: the encodings ask for 0, 1 and each
    derivative's factors again and again, and a term through z3's Python API costs tens of
    microseconds (z3 terms are immutable values of the one context, safe to share)."""
    return z3.RatVal(numerator, denominator)


def _is_zero(term: z3.ArithRef) -> bool:
    return z3.is_rational_value(term) and term.as_fraction() == 0


@dataclass(frozen=True)
class Poly:
    """c0 + c1 tau + c2 tau^2 + ...: a polynomial in the time tau since a segment began."""

    coeffs: tuple[z3.ArithRef, ...]

    @staticmethod
    def constant(term) -> Poly:
        return Poly((term,))

    def trimmed(self) -> Poly:
        cs = [z3.simplify(c) for c in self.coeffs]
        while len(cs) > 1 and _is_zero(cs[-1]):
            cs.pop()
        return Poly(tuple(cs))

    @property
    def degree(self) -> int:
        return len(self.coeffs) - 1

    def __add__(self, other: Poly) -> Poly:
        n = max(len(self.coeffs), len(other.coeffs))
        return Poly(tuple(coefficient(self, k) + coefficient(other, k) for k in range(n)))

    def __neg__(self) -> Poly:
        return Poly(tuple(-c for c in self.coeffs))

    def __sub__(self, other: Poly) -> Poly:
        return self + (-other)

    def __mul__(self, other: Poly) -> Poly:
        out: list = [None] * (len(self.coeffs) + len(other.coeffs) - 1)
        for i, a in enumerate(self.coeffs):
            for j, b in enumerate(other.coeffs):
                term = a * b
                out[i + j] = term if out[i + j] is None else out[i + j] + term
        return Poly(tuple(out))

    def integral(self) -> Poly:
        """The antiderivative that is 0 at tau = 0."""
        return Poly((rational(0), *(c / rational(k + 1) for k, c in enumerate(self.coeffs))))

    def derivative(self) -> Poly:
        if len(self.coeffs) == 1:
            return Poly((rational(0),))
        return Poly(tuple(c * rational(k) for k, c in enumerate(self.coeffs) if k > 0))

    def at(self, point) -> z3.ArithRef:
        """The value at tau = ``point`` (Horner)."""
        out = self.coeffs[-1]
        for c in reversed(self.coeffs[:-1]):
            out = out * point + c
        return out


def coefficient(p: Poly, k: int):
    """The coefficient of tau^k (0 beyond the degree)."""
    return p.coeffs[k] if k < len(p.coeffs) else rational(0)


@dataclass(frozen=True)
class Root:
    exists: z3.BoolRef
    value: z3.ArithRef


def roots(poly: Poly, fresh: Callable[[str], z3.ArithRef], side: list[z3.BoolRef]) -> list[Root] | None:
    """The real roots of a non-constant polynomial of degree <= 2 (None for a higher degree).

    Fresh variables (``fresh(prefix)``) get defining constraints in ``side``; each is determined uniquely
    whenever its root's ``exists`` holds, so the roots may be used under any polarity. With a
    numeric leading coefficient c, the roots of a + b tau + c tau^2 are (-b -+ s) / 2c for the one
    fresh s >= 0 with s^2 = b^2 - 4ac; with a symbolic c, two fresh roots r1 <= r2 pinned by
    p(r1) = p(r2) = 0 and Vieta's c (r1 + r2) = -b (and the linear root when c = 0).
    """
    if poly.degree == 0:
        return []
    if poly.degree > 2:
        return None
    a, b = poly.coeffs[0], poly.coeffs[1]
    out = []
    linear = z3.BoolVal(True)
    if poly.degree == 2:
        c = poly.coeffs[2]
        disc = b * b - 4 * a * c
        if z3.is_rational_value(c):
            s = fresh("sqrt_disc")
            side.append(z3.Implies(disc >= 0, z3.And(s >= 0, s * s == disc)))
            exists = disc >= 0
            return [Root(exists, (-b - s) / (2 * c)), Root(exists, (-b + s) / (2 * c))]
        r1, r2 = fresh("root"), fresh("root")
        quadratic = z3.And(c != 0, disc >= 0)
        side.append(z3.Implies(quadratic, z3.And(poly.at(r1) == 0, poly.at(r2) == 0, r1 <= r2, c * (r1 + r2) + b == 0)))
        out += [Root(quadratic, r1), Root(quadratic, r2)]
        linear = c == 0
    if z3.is_rational_value(b):
        if b.as_fraction() != 0:
            out.append(Root(linear, -a / b))
        return out
    r = fresh("root")
    side.append(z3.Implies(z3.And(linear, b != 0), b * r + a == 0))
    out.append(Root(z3.And(linear, b != 0), r))
    return out


def poly_key(poly: Poly) -> tuple:
    """The polynomial up to a non-zero constant factor (p and -p, 2p have the same roots)."""
    coeffs, lead = poly.coeffs, poly.coeffs[-1]
    if z3.is_rational_value(lead) and lead.as_fraction() != 0:
        coeffs = tuple(z3.simplify(c / lead) for c in coeffs)
    return tuple(c.sexpr() for c in coeffs)
