"""IR -> z3, exactly: expressions, polynomial closed forms of flows, and conditions over a segment.

Three pure encoders, all walkers over the one IR (``hybridlang.ir``):

``Encoder``
    An expression over given z3 terms for the variables, parameters, time and modes. Numbers stay
    exact rationals (``z3.RatVal``); a constant is encoded from its defining expression. Supported:
    ``+ - *``; ``/`` by a divisor that is fixed during a run (numbers, constants, parameters: the
    obligation ``divisor != 0`` is recorded); ``^`` with a non-negative integer exponent; ``abs``,
    ``min``, ``max``, ``if``, comparisons, logic, mode tests, ``time``; ``sqrt`` of an argument fixed
    during a run, as a fresh r with ``arg >= 0 -> (r >= 0 and r*r == arg)`` (the obligation
    ``arg >= 0`` is recorded). ``pi`` and the transcendental functions raise ``Unsupported``, as do
    division by, and ``sqrt`` of, a quantity that changes during a run.

``closed_form``
    The solution of one combination of modes' flows from a symbolic start state, as polynomials in
    the time tau since the segment began. It exists when every derivative is polynomial in the
    variables, parameters and time and no variable's flow depends (through others) on itself: the
    flow is nilpotent, x(tau) = sum_k tau^k/k! L^k x is finite, and integrating the variables in
    dependency order gives it. Otherwise ``NotPolynomial``.

``exists_in``
    "Some tau in [0, d) (or [0, d]) satisfies C", quantifier free, for a condition C whose atoms
    are polynomials in tau of degree <= 2: the truth of C can change only at a root of an atom, so
    it suffices to test C at 0, at each root in (0, d), and just right of each of them (the right
    limit of an atom's sign is the sign of its first non-zero derivative). Roots are exact: -a/b
    for a linear atom with a numeric slope, otherwise fresh variables pinned by defining equations
    (a quadratic with a numeric leading coefficient: (-b -+ s) / 2c with s >= 0, s^2 = b^2 - 4ac;
    a symbolic one: both roots, ordered, with Vieta's sum). An atom of higher degree falls back to
    a z3 ``Exists`` (decided by z3's quantifier engine, which may answer unknown).

Also the IR rewrites these need: ``lift_choices`` (if / abs / min / max out of comparisons),
``relaxed`` (a closed superset of a guard: where it holds at an instant or just after it, the
relaxation holds at that instant) and ``with_margin`` (a violation by at least a margin).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from fractions import Fraction

import z3

from ...errors import InternalError
from ...ir import exact
from ...ir.nodes import COMPARISONS, Expr, Op, System, Type, apply, boolean, num, walk

_TRANSCENDENTAL = frozenset({Op.SIN, Op.COS, Op.TAN, Op.ASIN, Op.ACOS, Op.ATAN, Op.ATAN2, Op.EXP, Op.LOG})
_CHANGING = frozenset({Op.VAR, Op.TIME, Op.MODE, Op.LET})
MAX_POWER = exact.MAX_POWER


class Unsupported(Exception):
    """An expression that z3's real arithmetic cannot state exactly; the message says why."""


class NotPolynomial(Unsupported):
    """A flow, guard or condition that is not a polynomial in the time since a segment began."""


def rational(value: Fraction | int) -> z3.ArithRef:
    """An exact z3 rational (never through a float)."""
    q = Fraction(value)
    return z3.RatVal(q.numerator, q.denominator)


def is_static(expr: Expr) -> bool:
    """True when ``expr`` is fixed during a run: it reads no variable, time, mode or let."""
    return all(node.op not in _CHANGING for node in walk(expr))


def exact_value(expr: Expr, system: System) -> Fraction:
    """The exact rational value of a constant expression (ir.exact), or ``Unsupported``."""
    try:
        return exact.exact_value(expr, system)
    except exact.NotRational as exc:
        raise Unsupported(str(exc)) from None


# ---------------------------------------------------------------- expressions


class Symbols:
    """What the encoders of one query share: parameter terms, constants, fresh names, side conditions.

    ``side`` holds the defining constraints of fresh terms (assert them all); ``obligations`` holds
    (condition, text) pairs that must hold for every parameter value (a divisor is not zero, a sqrt
    argument is not negative): the caller checks them before trusting an unsat answer.
    """

    def __init__(self, system: System, params: Mapping[str, z3.ArithRef]):
        self.system = system
        self.params = dict(params)
        self.side: list[z3.BoolRef] = []
        self.obligations: list[tuple[z3.BoolRef, str]] = []
        self._constants: dict[str, z3.ArithRef] = {}
        self._roots: dict[Expr, z3.ArithRef] = {}
        self._poly_roots: dict[tuple, list | None] = {}
        self._count = itertools.count()

    def fresh(self, prefix: str) -> z3.ArithRef:
        return z3.Real(f"{prefix}!{next(self._count)}")

    def constant(self, name: str) -> z3.ArithRef:
        if name not in self._constants:
            self._constants[name] = Encoder(self).real(self.system.constants[name].value.expr)
        return self._constants[name]

    def roots(self, poly: Poly, key: tuple) -> list[Root] | None:
        """The roots of ``poly`` (see ``roots``), shared by every condition on the same polynomial."""
        if key not in self._poly_roots:
            self._poly_roots[key] = roots(poly, self)
        return self._poly_roots[key]

    def require(self, condition: z3.BoolRef, text: str) -> None:
        """Record an obligation on the parameters (dropped when it simplifies to true)."""
        condition = z3.simplify(condition)
        if not z3.is_true(condition) and all(not c.eq(condition) for c, _ in self.obligations):
            self.obligations.append((condition, text))

    def sqrt(self, arg_expr: Expr, arg: z3.ArithRef) -> z3.ArithRef:
        if arg_expr not in self._roots:
            r = self.fresh("sqrt")
            self.side.append(z3.Implies(arg >= 0, z3.And(r >= 0, r * r == arg)))
            self.require(arg >= 0, "the argument of sqrt is not negative")
            self._roots[arg_expr] = r
        return self._roots[arg_expr]


ModeValue = str | z3.ArithRef  # a mode name, or a z3 integer: the index of the mode in its automaton


class Encoder:
    """Encodes IR expressions over given z3 terms; one instance per (state, time, modes)."""

    def __init__(
        self,
        symbols: Symbols,
        *,
        variables: Mapping[str, z3.ArithRef] | None = None,
        time: z3.ArithRef | None = None,
        modes: Mapping[str, ModeValue] | None = None,
    ):
        self.symbols = symbols
        self.system = symbols.system
        self.variables = variables or {}
        self.time = time
        self.modes = modes or {}
        self._lets: dict[str, z3.ExprRef] = {}

    def real(self, expr: Expr) -> z3.ArithRef:
        if expr.type is not Type.REAL:
            raise InternalError(f"expected a real expression, got {expr!r}")
        return self.encode(expr)  # type: ignore[return-value]

    def boolean(self, expr: Expr) -> z3.BoolRef:
        if expr.type is not Type.BOOL:
            raise InternalError(f"expected a boolean expression, got {expr!r}")
        return self.encode(expr)  # type: ignore[return-value]

    def encode(self, expr: Expr) -> z3.ExprRef:
        memo: dict[int, z3.ExprRef] = {}

        def go(e: Expr) -> z3.ExprRef:
            key = id(e)
            if key not in memo:
                memo[key] = self._leaf(e) if not e.args else self.apply(e, [go(a) for a in e.args])
            return memo[key]

        return go(expr)

    def _leaf(self, e: Expr) -> z3.ExprRef:
        op = e.op
        if op is Op.NUM:
            return rational(e.payload)  # type: ignore[arg-type]
        if op is Op.BOOL:
            return z3.BoolVal(bool(e.payload))
        if op is Op.PI:
            raise Unsupported("pi is transcendental: z3's real arithmetic cannot state it exactly")
        if op is Op.TIME:
            if self.time is None:
                raise InternalError("time is not available in this encoding")
            return self.time
        if op is Op.VAR:
            return self._lookup(self.variables, e.payload, "variable")
        if op is Op.PARAM:
            return self._lookup(self.symbols.params, e.payload, "parameter")
        if op is Op.CONST:
            return self.symbols.constant(e.payload)  # type: ignore[arg-type]
        if op is Op.LET:
            name = e.payload
            if name not in self._lets:
                self._lets[name] = self.encode(self.system.lets[name].expr)  # type: ignore[index]
            return self._lets[name]  # type: ignore[index]
        if op is Op.MODE:
            automaton, mode = e.payload  # type: ignore[misc]
            current = self._lookup(self.modes, automaton, "automaton")
            if isinstance(current, str):
                return z3.BoolVal(current == mode)
            return current == self.system.automaton(automaton).mode_names.index(mode)
        raise InternalError(f"z3enc: unhandled leaf {op}")

    @staticmethod
    def _lookup(table: Mapping, name, what: str):
        try:
            return table[name]
        except KeyError:
            raise InternalError(f"z3enc: no term for {what} {name!r}") from None

    def apply(self, e: Expr, a: list) -> z3.ExprRef:
        """The z3 term of node ``e`` applied to the encoded arguments ``a``."""
        op = e.op
        if op is Op.ADD:
            return a[0] + a[1]
        if op is Op.SUB:
            return a[0] - a[1]
        if op is Op.MUL:
            return a[0] * a[1]
        if op is Op.NEG:
            return -a[0]
        if op is Op.DIV:
            if not is_static(e.args[1]):
                raise Unsupported("division by a quantity that changes during a run")
            self.symbols.require(a[1] != 0, "a divisor is not zero")
            return a[0] / a[1]
        if op is Op.POW:
            return power(a[0], self._exponent(e.args[1]))
        if op is Op.SQRT:
            if not is_static(e.args[0]):
                raise Unsupported("sqrt of a quantity that changes during a run")
            return self.symbols.sqrt(e.args[0], a[0])
        if op is Op.ABS:
            return z3.If(a[0] >= 0, a[0], -a[0])
        if op is Op.MIN:
            return z3.If(a[0] <= a[1], a[0], a[1])
        if op is Op.MAX:
            return z3.If(a[0] >= a[1], a[0], a[1])
        if op in _TRANSCENDENTAL:
            raise Unsupported(f"{op.value} is transcendental: z3's real arithmetic cannot state it exactly")
        if op in COMPARISONS:
            return compare(op, a[0], a[1])
        if op is Op.NOT:
            return z3.Not(a[0])
        if op is Op.AND:
            return z3.And(a[0], a[1])
        if op is Op.OR:
            return z3.Or(a[0], a[1])
        if op is Op.IMPLIES:
            return z3.Implies(a[0], a[1])
        if op is Op.ITE:
            return z3.If(a[0], a[1], a[2])
        raise InternalError(f"z3enc: unhandled operator {op}")

    def _exponent(self, expr: Expr) -> int:
        if not is_static(expr):
            raise Unsupported("an exponent that changes during a run")
        k = exact_value(expr, self.system)
        if k.denominator != 1 or k < 0 or k > MAX_POWER:
            raise Unsupported(f"^ {k}: only integer exponents 0..{MAX_POWER} are supported")
        return int(k)


def compare(op: Op, x, y) -> z3.BoolRef:
    if op is Op.LT:
        return x < y
    if op is Op.LE:
        return x <= y
    if op is Op.GT:
        return x > y
    if op is Op.GE:
        return x >= y
    if op is Op.EQ:
        return x == y
    if op is Op.NE:
        return x != y
    raise InternalError(f"not a comparison: {op}")


def power(base, k: int):
    out = None
    for _ in range(k):
        out = base if out is None else out * base
    return rational(1) if out is None else out


# ---------------------------------------------------------------- polynomials in tau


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
        return Poly(tuple(_coeff(self, k) + _coeff(other, k) for k in range(n)))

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


def _coeff(p: Poly, k: int):
    return p.coeffs[k] if k < len(p.coeffs) else rational(0)


class PolyEncoder:
    """IR expression -> ``Poly``, given each variable's polynomial and the time's (t0 + tau).

    Subexpressions that read no variable and no time are encoded by ``encoder`` as constant
    coefficients; so is any operator whose arguments are all constant in tau.
    """

    def __init__(self, encoder: Encoder, variables: Mapping[str, Poly], time: Poly):
        self.encoder = encoder
        self.variables = variables
        self.time = time

    def poly(self, expr: Expr) -> Poly:
        memo: dict[int, Poly] = {}

        def go(e: Expr) -> Poly:
            key = id(e)
            if key not in memo:
                memo[key] = self._node(e, go)
            return memo[key]

        return go(self.encoder.system.inline(expr))

    def _node(self, e: Expr, go: Callable[[Expr], Poly]) -> Poly:
        op = e.op
        if op is Op.VAR:
            return self.variables[e.payload]  # type: ignore[index]
        if op is Op.TIME:
            return self.time
        if all(n.op not in (Op.VAR, Op.TIME) for n in walk(e)):
            return Poly.constant(self.encoder.encode(e))
        if op is Op.ITE:  # a condition constant along the segment chooses coefficient-wise
            c = go(e.args[0]).trimmed()
            if c.degree != 0:
                raise NotPolynomial("if-then-else on a condition that changes with time")
            x, y = go(e.args[1]), go(e.args[2])
            n = max(len(x.coeffs), len(y.coeffs))
            return Poly(tuple(z3.If(c.coeffs[0], _coeff(x, k), _coeff(y, k)) for k in range(n)))
        args = [go(a) for a in e.args]
        if op is Op.ADD:
            return args[0] + args[1]
        if op is Op.SUB:
            return args[0] - args[1]
        if op is Op.MUL:
            return args[0] * args[1]
        if op is Op.NEG:
            return -args[0]
        if op is Op.DIV and is_static(e.args[1]):
            return self._divide(e, args)
        if op is Op.POW:
            k = self.encoder._exponent(e.args[1])
            out = Poly.constant(rational(1))
            for _ in range(k):
                out = out * args[0]
            return out
        trimmed = [a.trimmed() for a in args]
        if all(a.degree == 0 for a in trimmed):
            return Poly.constant(self.encoder.apply(e, [a.coeffs[0] for a in trimmed]))
        raise NotPolynomial(f"{op.value} of a quantity that changes with time is not a polynomial in time")

    def _divide(self, e: Expr, args: list[Poly]) -> Poly:
        divisor = args[1].coeffs[0]
        self.encoder.symbols.require(divisor != 0, "a divisor is not zero")
        return Poly(tuple(c / divisor for c in args[0].coeffs))


def mode_flows(system: System, modes: Mapping[str, str]) -> dict[str, Expr]:
    """Each variable's derivative under these modes (variables missing here have derivative 0)."""
    flows: dict[str, Expr] = {}
    for automaton in system.automata:
        for name, flow in automaton.mode(modes[automaton.name]).flows.items():
            flows[name] = system.inline(flow)
    return flows


def closed_form(
    symbols: Symbols,
    modes: Mapping[str, str],
    start: Mapping[str, z3.ArithRef],
    t0: z3.ArithRef,
) -> dict[str, Poly]:
    """Every variable as a polynomial in tau from the state ``start`` at global time ``t0``.

    Raises ``NotPolynomial`` when a derivative is not polynomial or the flows are cyclic.
    """
    system = symbols.system
    flows = mode_flows(system, modes)
    encoder = Encoder(symbols, variables=start, time=t0, modes=modes)
    time = Poly((t0, rational(1)))
    out: dict[str, Poly] = {name: Poly.constant(start[name]) for name in system.variable_names if name not in flows}
    visiting: list[str] = []

    def solve(name: str) -> Poly:
        if name in out:
            return out[name]
        if name in visiting:
            cycle = visiting[visiting.index(name) :] + [name]
            where = ", ".join(f"{a}.{m}" for a, m in modes.items())
            raise NotPolynomial(f"in {where} the flows of {' -> '.join(cycle)} depend on each other")
        visiting.append(name)
        for dep in sorted(n.payload for n in walk(flows[name]) if n.op is Op.VAR):
            solve(dep)  # type: ignore[arg-type]
        derivative = PolyEncoder(encoder, out, time).poly(flows[name])
        visiting.pop()
        out[name] = (Poly.constant(start[name]) + derivative.integral()).trimmed()
        return out[name]

    for name in flows:
        solve(name)
    return out


# ---------------------------------------------------------------- IR rewrites for conditions


def _negated(op: Op) -> Op:
    return {Op.LT: Op.GE, Op.LE: Op.GT, Op.GT: Op.LE, Op.GE: Op.LT, Op.EQ: Op.NE, Op.NE: Op.EQ}[op]


def _choice(e: Expr) -> tuple[Expr, Expr, Expr] | None:
    """(condition, then, else) of a real-valued choice: if-then-else, abs, min, max."""
    a = e.args
    if e.op is Op.ITE and e.type is Type.REAL:
        return a[0], a[1], a[2]
    if e.op is Op.ABS:
        return apply(Op.GE, a[0], num(0)), a[0], apply(Op.NEG, a[0])
    if e.op is Op.MIN:
        return apply(Op.LE, a[0], a[1]), a[0], a[1]
    if e.op is Op.MAX:
        return apply(Op.GE, a[0], a[1]), a[0], a[1]
    return None


def lift_choices(expr: Expr) -> Expr:
    """Move real-valued choices that read the state or time out of comparisons.

    ``f(if c then a else b) < g`` becomes ``(c and f(a) < g) or (not c and f(b) < g)``, so every
    comparison is between polynomials (abs, min and max are choices too).
    """

    def changing_choice(e: Expr) -> Expr | None:
        for node in walk(e):
            if _choice(node) is not None and not is_static(node):
                return node
        return None

    def go(e: Expr) -> Expr:
        if e.op in COMPARISONS:
            node = changing_choice(e)
            if node is None:
                return e
            c, x, y = _choice(node)  # type: ignore[misc]

            def swap(replacement: Expr) -> Expr:
                from ...ir.nodes import transform

                return transform(e, lambda n: replacement if n is node else None)

            return apply(
                Op.OR,
                apply(Op.AND, go(c), go(swap(x))),
                apply(Op.AND, apply(Op.NOT, go(c)), go(swap(y))),
            )
        if e.type is Type.BOOL and e.args:
            return apply(e.op, *(go(a) if a.type is Type.BOOL else a for a in e.args))
        return e

    return go(expr)


def normal_form(expr: Expr, atom: Callable[[Op, Expr, Expr], Expr], positive: bool = True) -> Expr:
    """Negation normal form of a boolean expression, each comparison rewritten by ``atom``."""
    op, a = expr.op, expr.args
    if op is Op.NOT:
        return normal_form(a[0], atom, not positive)
    if op in (Op.AND, Op.OR):
        joined = op if positive else (Op.OR if op is Op.AND else Op.AND)
        return apply(joined, normal_form(a[0], atom, positive), normal_form(a[1], atom, positive))
    if op is Op.IMPLIES:
        return normal_form(apply(Op.OR, apply(Op.NOT, a[0]), a[1]), atom, positive)
    if op is Op.ITE:
        rewritten = apply(Op.OR, apply(Op.AND, a[0], a[1]), apply(Op.AND, apply(Op.NOT, a[0]), a[2]))
        return normal_form(rewritten, atom, positive)
    if op is Op.BOOL:
        return boolean(bool(expr.payload) == positive)
    if op in COMPARISONS:
        return atom(op if positive else _negated(op), a[0], a[1])
    if op is Op.LET:
        raise InternalError("normal_form: inline lets first (a let may hide a strict comparison)")
    return expr if positive else apply(Op.NOT, expr)


def relaxed(expr: Expr, changes: Callable[[Expr], bool] = lambda e: True) -> Expr:
    """A closed superset of ``expr``: comparisons that ``changes`` (along a segment) made weak, and
    such ``!=`` dropped. Where the guard holds at an instant or just after it, this holds then."""

    def atom(op: Op, x: Expr, y: Expr) -> Expr:
        if not changes(apply(op, x, y)):
            return apply(op, x, y)
        if op is Op.NE:
            return boolean(True)
        return apply({Op.LT: Op.LE, Op.GT: Op.GE}.get(op, op), x, y)

    return normal_form(lift_choices(expr), atom)


def with_margin(expr: Expr, margin: Fraction) -> Expr:
    """A subset of ``expr`` where each inequality holds by at least ``margin`` (for robust witnesses)."""
    eps = num(margin)

    def atom(op: Op, x: Expr, y: Expr) -> Expr:
        if op in (Op.LT, Op.LE):
            return apply(Op.LE, apply(Op.ADD, x, eps), y)
        if op in (Op.GT, Op.GE):
            return apply(Op.GE, x, apply(Op.ADD, y, eps))
        if op is Op.NE:
            return apply(Op.OR, apply(Op.GE, x, apply(Op.ADD, y, eps)), apply(Op.LE, apply(Op.ADD, x, eps), y))
        return apply(op, x, y)

    return normal_form(lift_choices(expr), atom)


# ---------------------------------------------------------------- conditions over a segment


@dataclass(frozen=True)
class Atom:
    op: Op
    poly: Poly


@dataclass(frozen=True)
class Node:
    op: Op  # NOT, AND, OR
    args: tuple


Cond = z3.BoolRef | Atom | Node  # a z3 bool: constant along the segment


def condition(expr: Expr, polys: PolyEncoder) -> Cond:
    """A boolean expression as a condition on tau (choices lifted out of its comparisons)."""

    def go(e: Expr) -> Cond:
        if all(n.op not in (Op.VAR, Op.TIME) for n in walk(e)):
            return polys.encoder.boolean(e)
        op, a = e.op, e.args
        if op in COMPARISONS:
            return Atom(op, (polys.poly(a[0]) - polys.poly(a[1])).trimmed())
        if op is Op.NOT:
            return Node(Op.NOT, (go(a[0]),))
        if op in (Op.AND, Op.OR):
            return Node(op, (go(a[0]), go(a[1])))
        if op is Op.IMPLIES:
            return Node(Op.OR, (Node(Op.NOT, (go(a[0]),)), go(a[1])))
        if op is Op.ITE:
            c = go(a[0])
            return Node(Op.OR, (Node(Op.AND, (c, go(a[1]))), Node(Op.AND, (Node(Op.NOT, (c,)), go(a[2])))))
        raise NotPolynomial(f"{op.value} in a condition")

    return go(lift_choices(polys.encoder.system.inline(expr)))


def holds_at(cond: Cond, point) -> z3.BoolRef:
    return _evaluate(cond, lambda atom: compare(atom.op, atom.poly.at(point), 0))


def holds_right_of(cond: Cond, point) -> z3.BoolRef:
    """The truth of ``cond`` on (point, point + eps) for all small eps > 0."""
    return _evaluate(cond, lambda atom: compare(atom.op, right_sign(atom.poly, point), 0))


def right_sign(poly: Poly, point) -> z3.ArithRef:
    """A value with the sign of ``poly`` just right of ``point``: its first non-zero derivative there."""
    values = []
    p = poly
    for _ in range(poly.degree + 1):
        values.append(p.at(point))
        p = p.derivative()
    out = values[-1]
    for v in reversed(values[:-1]):
        out = z3.If(v != 0, v, out)
    return out


def _evaluate(cond: Cond, atom: Callable[[Atom], z3.BoolRef]) -> z3.BoolRef:
    if isinstance(cond, Atom):
        return atom(cond)
    if isinstance(cond, Node):
        parts = [_evaluate(c, atom) for c in cond.args]
        return z3.Not(parts[0]) if cond.op is Op.NOT else (z3.And if cond.op is Op.AND else z3.Or)(*parts)
    return cond


def atoms_of(cond: Cond) -> list[Atom]:
    if isinstance(cond, Atom):
        return [cond]
    if isinstance(cond, Node):
        return [a for c in cond.args for a in atoms_of(c)]
    return []


@dataclass(frozen=True)
class Root:
    exists: z3.BoolRef
    value: z3.ArithRef


def roots(poly: Poly, symbols: Symbols) -> list[Root] | None:
    """The real roots of a non-constant polynomial of degree <= 2 (None for a higher degree).

    Fresh variables get defining constraints in ``symbols.side``; each is determined uniquely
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
            s = symbols.fresh("sqrt_disc")
            symbols.side.append(z3.Implies(disc >= 0, z3.And(s >= 0, s * s == disc)))
            exists = disc >= 0
            return [Root(exists, (-b - s) / (2 * c)), Root(exists, (-b + s) / (2 * c))]
        r1, r2 = symbols.fresh("root"), symbols.fresh("root")
        quadratic = z3.And(c != 0, disc >= 0)
        symbols.side.append(z3.Implies(quadratic, z3.And(poly.at(r1) == 0, poly.at(r2) == 0, r1 <= r2, c * (r1 + r2) + b == 0)))
        out += [Root(quadratic, r1), Root(quadratic, r2)]
        linear = c == 0
    if z3.is_rational_value(b):
        if b.as_fraction() != 0:
            out.append(Root(linear, -a / b))
        return out
    r = symbols.fresh("root")
    symbols.side.append(z3.Implies(z3.And(linear, b != 0), b * r + a == 0))
    out.append(Root(z3.And(linear, b != 0), r))
    return out


def exists_in(cond: Cond, length: z3.ArithRef, symbols: Symbols, *, closed: bool) -> z3.BoolRef:
    """Some tau in [0, length) (``closed``: [0, length]) where ``cond`` holds; quantifier free for
    atoms of degree <= 2 (see the module docstring), a z3 ``Exists`` otherwise."""
    points: list[Root] = []
    seen: set = set()
    for atom in atoms_of(cond):
        key = poly_key(atom.poly)
        if key in seen:
            continue
        seen.add(key)
        found = symbols.roots(atom.poly, key)
        if found is None:
            return _quantified(cond, length, closed)
        points.extend(found)
    inside = [z3.And(length > 0, z3.Or(holds_at(cond, 0), holds_right_of(cond, 0)))]
    for root in points:
        r = root.value
        inside.append(z3.And(root.exists, r > 0, r < length, z3.Or(holds_at(cond, r), holds_right_of(cond, r))))
    if closed:
        inside.append(holds_at(cond, length))
    return z3.Or(*inside)


def poly_key(poly: Poly) -> tuple:
    """The polynomial up to a non-zero constant factor (p and -p, 2p have the same roots)."""
    coeffs, lead = poly.coeffs, poly.coeffs[-1]
    if z3.is_rational_value(lead) and lead.as_fraction() != 0:
        coeffs = tuple(z3.simplify(c / lead) for c in coeffs)
    return tuple(c.sexpr() for c in coeffs)


def _quantified(cond: Cond, length: z3.ArithRef, closed: bool) -> z3.BoolRef:
    tau = z3.Real("tau")
    upper = tau <= length if closed else tau < length
    return z3.Exists([tau], z3.And(tau >= 0, upper, holds_at(cond, tau)))
