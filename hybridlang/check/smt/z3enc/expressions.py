"""IR expressions -> z3 terms, exactly: ``Encoder`` (a walker) and the ``Symbols`` the encoders of a query share."""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from fractions import Fraction

import z3

from ....errors import InternalError
from ....ir import exact
from ....ir.nodes import COMPARISONS, Expr, Op, System, Type, walk
from .polynomials import Poly, Root, rational, roots

_TRANSCENDENTAL = frozenset({Op.SIN, Op.COS, Op.TAN, Op.ASIN, Op.ACOS, Op.ATAN, Op.ATAN2, Op.EXP, Op.LOG})
_CHANGING = frozenset({Op.VAR, Op.TIME, Op.MODE, Op.LET})
MAX_POWER = exact.MAX_POWER


class Unsupported(Exception):
    """An expression that z3's real arithmetic cannot state exactly; the message says why."""


class NotPolynomial(Unsupported):
    """A flow, guard or condition that is not a polynomial in the time since a segment began."""


def is_static(expr: Expr) -> bool:
    """True when ``expr`` is fixed during a run: it reads no variable, time, mode or let."""
    return all(node.op not in _CHANGING for node in walk(expr))


def exact_value(expr: Expr, system: System) -> Fraction:
    """The exact rational value of a constant expression (ir.exact), or ``Unsupported``."""
    try:
        return exact.exact_value(expr, system)
    except exact.NotRational as exc:
        raise Unsupported(str(exc)) from None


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
            self._poly_roots[key] = roots(poly, self.fresh, self.side)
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
