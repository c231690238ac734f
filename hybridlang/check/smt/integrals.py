"""First integrals as candidate conjuncts for induction: the polynomials H of the state that every
reachable combination of modes conserves (their Lie derivative along each flow is identically 0).

A conserved H bounds the runs by its values on the initial set: ``H <= c`` and ``H >= d`` with c, d
bounds of H there. Such a conjunct keeps its sign along every flow (``p' = 0 * p``, a Darboux
polynomial: induction's flow rule), and as the first link of a differential cut it can make a
property inductive that is not on its own (SpaceEx's hamiltonian_system_1: ``x <= 0`` holds on
the level sets of ``y^2 - x^2 - x^3`` below 0 that the initial disk lies on).

How. The monomials of the state of degree 1 to ``MAX_DEGREE`` are the unknown H's basis; the Lie
derivative is linear in H's coefficients, so the integrals are the null space of an exact
rational matrix (one row per monomial of the derivatives, over every combination of modes),
found by Gaussian elimination on fractions. Flows must be polynomials in the state with exact
coefficients (parameters as symbols: H's coefficients do not depend on them); otherwise there is
none.

Soundness is not this module's: c and d come from samples of the initial box (its grid, its
corners), and the candidates are only candidates. Induction checks every conjunct on the initial
states exactly (z3) and drops the ones that fail, and checks the jumps and flows as for any
conjunct (``induction.py``).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from fractions import Fraction

from ...ir.exact import NotRational, exact_value
from ...ir.nodes import Expr, Op, System, apply, num
from ...ir.polynomial import Monomial, NotAPolynomial, Poly, add, exact_constants, from_expr, mul, to_expr

MAX_DEGREE = 3
MAX_VARIABLES = 6  # beyond, the basis grows past what an exact elimination does quickly
MAX_INTEGRALS = 3
GRID = 9  # samples per variable of the initial box (for at most 3 variables; corners beyond)


def first_integrals(system: System, flows: Mapping[int, Mapping[str, Expr]]) -> list[Poly]:
    """The conserved polynomials of the state (module docstring), at most MAX_INTEGRALS; none
    where a flow is not a polynomial with exact coefficients. ``flows``: per mode combination,
    variable -> its derivative (a variable without one does not move)."""
    names = list(system.variable_names)
    if not names or len(names) > MAX_VARIABLES or not flows:
        return []
    exact = exact_constants(system)
    rates: list[dict[str, Poly]] = []
    for field in flows.values():
        try:
            rates.append({v: from_expr(field[v], exact) for v in names if v in field})
        except NotAPolynomial:
            return []
        if any(s[0] not in ("var", "param") for poly in rates[-1].values() for m in poly for s, _ in m):
            return []  # (time, an input or a constant without an exact value)
    moving = {v for r in rates for v, p in r.items() if p}
    basis = [m for m in _monomials(names, MAX_DEGREE) if any(("var", v) in dict(m) for v in moving)]
    columns = [[_lie(m, r) for r in rates] for m in basis]
    found = _null_space(columns)
    return [{basis[j]: c for j, c in enumerate(vec) if c} for vec in found[:MAX_INTEGRALS]]


def integral_conjuncts(system: System, integrals: list[Poly]) -> list[tuple[str, Expr]]:
    """For each integral H: ``H <= c`` and ``H >= d`` with c, d its largest and smallest values on
    samples of the initial box, computed exactly (a bound met at a corner is kept exactly:
    SpaceEx's bouncing ball, whose energy is greatest at the top of its box), and again widened
    (candidates: induction checks them on the initial set and drops the ones that fail)."""
    samples = _initial_samples(system)
    out: list[tuple[str, Expr]] = []
    if not samples:
        return out
    for h in integrals:
        expr = to_expr(h)
        values = [_value(h, point) for point in samples]
        lo, hi = min(values), max(values)
        slack = Fraction(1, 1000) * max(hi - lo, abs(hi), abs(lo), Fraction(1, 10**12))
        text = f"the first integral {poly_text(h)}"
        for c in (hi, _short(hi + slack, up=True)):
            out.append((text, apply(Op.LE, expr, num(c))))
        for d in (lo, _short(lo - slack, up=False)):
            out.append((text, apply(Op.GE, expr, num(d))))
    return out


def poly_text(h: Poly) -> str:
    """``x^2 + x^3 - y^2``: the polynomial as the language writes it (terms by degree)."""
    terms = []
    for m in sorted(h, key=lambda m: (sum(k for _, k in m), m)):
        c = h[m]
        factors = [name if k == 1 else f"{name}^{k}" for (_, name), k in m]
        body = " * ".join(factors)
        size = abs(c)
        coefficient = (
            ""
            if size == 1 and body
            else (str(size.numerator) if size.denominator == 1 else f"{size.numerator}/{size.denominator}")
        )
        term = f"{coefficient} * {body}" if coefficient and body else coefficient or body
        terms.append(("-" if c < 0 else "+", term))
    if not terms:
        return "0"
    first_sign, first = terms[0]
    text = ("-" if first_sign == "-" else "") + first
    return text + "".join(f" {sign} {term}" for sign, term in terms[1:])


# ---------------------------------------------------------------- the algebra


def _monomials(names: list[str], degree: int) -> list[Monomial]:
    out = []
    for d in range(1, degree + 1):
        for combo in itertools.combinations_with_replacement(names, d):
            counts: dict[tuple[str, str], int] = {}
            for v in combo:
                counts[("var", v)] = counts.get(("var", v), 0) + 1
            out.append(tuple(sorted(counts.items())))
    return out


def _lie(m: Monomial, rates: Mapping[str, Poly]) -> Poly:
    """The derivative of the monomial m along the flow ``rates``."""
    out: Poly = {}
    powers = dict(m)
    for (kind, name), k in powers.items():
        rate = rates.get(name)
        if kind != "var" or not rate:
            continue
        rest = dict(powers)
        if k == 1:
            del rest[(kind, name)]
        else:
            rest[(kind, name)] = k - 1
        out = add(out, mul({tuple(sorted(rest.items())): Fraction(k)}, rate))
    return out


def _null_space(columns: list[list[Poly]]) -> list[list[Fraction]]:
    """The vectors c with sum_j c_j columns[j] == 0 in every combination of modes (exactly)."""
    rows: dict[tuple[int, Monomial], int] = {}
    for col in columns:
        for k, poly in enumerate(col):
            for m in poly:
                rows.setdefault((k, m), len(rows))
    n = len(columns)
    matrix = [[Fraction(0)] * n for _ in rows]
    for j, col in enumerate(columns):
        for k, poly in enumerate(col):
            for m, c in poly.items():
                matrix[rows[(k, m)]][j] = c
    pivots: list[int] = []
    r = 0
    for j in range(n):
        pivot = next((i for i in range(r, len(matrix)) if matrix[i][j] != 0), None)
        if pivot is None:
            continue
        matrix[r], matrix[pivot] = matrix[pivot], matrix[r]
        lead = matrix[r][j]
        matrix[r] = [x / lead for x in matrix[r]]
        for i in range(len(matrix)):
            if i != r and matrix[i][j] != 0:
                factor = matrix[i][j]
                matrix[i] = [a - factor * b for a, b in zip(matrix[i], matrix[r], strict=True)]
        pivots.append(j)
        r += 1
    free = [j for j in range(n) if j not in pivots]
    out = []
    for free_col in free:
        vec = [Fraction(0)] * n
        vec[free_col] = Fraction(1)
        for i, p in enumerate(pivots):
            vec[p] = -matrix[i][free_col]
        out.append(vec)
    return out


# ---------------------------------------------------------------- the initial box


def _initial_samples(system: System) -> list[dict[str, Fraction]]:
    """Exact points of the initial box: a grid of it (for at most 3 variables), else its corners;
    none where a bound has no exact rational value."""
    axes = []
    try:
        for v in system.variables:
            if v.initial_set is not None:
                lo, hi = exact_value(v.initial_set.low.expr, system), exact_value(v.initial_set.high.expr, system)
            else:
                lo = hi = exact_value(v.nominal.expr, system)
            axes.append((v.name, lo, hi))
    except NotRational:
        return []
    count = GRID if len(axes) <= 3 else 2
    grids = [[lo + (hi - lo) * i / (count - 1) for i in range(count)] if hi > lo else [lo] for _, lo, hi in axes]
    return [dict(zip((a[0] for a in axes), point, strict=True)) for point in itertools.product(*grids)]


def _value(h: Poly, point: Mapping[str, Fraction]) -> Fraction:
    total = Fraction(0)
    for m, c in h.items():
        term = c
        for (_, name), k in m:
            term *= point[name] ** k
        total += term
    return total


def _short(x: Fraction, *, up: bool) -> Fraction:
    """A short rational at or beyond x (outward, in the direction ``up``)."""
    q = x.limit_denominator(10**6)
    step = Fraction(1, 10**6)
    while (q < x) if up else (q > x):
        q += step if up else -step
    return q
