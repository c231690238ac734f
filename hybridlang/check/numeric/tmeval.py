"""IR expressions evaluated on Taylor models (the reachability backend's walker)."""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from fractions import Fraction

from ...ir.nodes import Expr, Op
from ...ir.walk import Memo, refuse
from .taylor import TM
from .tmfunctions import tm_cos, tm_exp, tm_log, tm_reciprocal, tm_sin, tm_sqrt


class Unsupported(Exception):
    """The expression cannot be enclosed by Taylor models here (the method then says unknown)."""


class OffDomain(Unsupported, ArithmeticError):
    """A function may leave its domain on these models (tan near a pole, sqrt or log of a range
    reaching 0, division by a range holding 0): the same expression may be enclosed on narrower
    ones. An ``ArithmeticError`` too, so that a validated step whose trial remainders are too
    wide is refused at this length and tried shorter (flowpipe.py), as an overflow is, instead
    of ending the analysis: QUAD's ``tan(x8)``, x8 identically 0, met a trial remainder of
    +-2.26 on a step too long for the validation to contract."""


def fraction_enclosure(q: Fraction) -> tuple[float, float]:
    """The tightest float interval containing the rational q."""
    f = float(q)
    exact = Fraction(f)
    if exact == q:
        return f, f
    if exact < q:
        return f, math.nextafter(f, math.inf)
    return math.nextafter(f, -math.inf), f


PI_ENCLOSURE = (math.pi, math.nextafter(math.pi, math.inf))
_NOT_YET = "{op} is not supported by Taylor-model reachability yet"


class TMEvaluator(Memo[TM]):
    """Evaluates real IR expressions (lets inlined, mode tests folded) to Taylor models.

    One evaluator serves a basis and the constants' enclosures; ``evaluate`` walks one expression
    over the models of the variables and parameters (``env``) and of the time. What it cannot
    enclose (a condition, an undecided ``if``, a function off its domain) raises ``Unsupported``:
    the method then says unknown.
    """

    def __init__(self, basis, consts: Mapping[str, tuple[float, float]]):
        self.basis = basis
        self.consts = consts
        self.env: Mapping[str, TM] = {}
        self.time: TM | None = None

    def constant(self, lo: float, hi: float) -> TM:
        return TM.interval(self.basis, lo, hi) if lo != hi else TM.constant(self.basis, lo)

    def evaluate(self, expr: Expr, env: Mapping[str, TM], time: TM) -> TM:
        self.env = env
        self.time = time
        return self.walk(expr)

    def evaluate_all(self, exprs: list[Expr], env: Mapping[str, TM], time: TM) -> list[TM]:
        """``evaluate`` of each expression over the same models, shared subexpressions once."""
        self.env = env
        self.time = time
        return self.walk_all(exprs)

    # ------------------------------------------------------------ leaves

    def op_num(self, e: Expr) -> TM:
        return self.constant(*fraction_enclosure(Fraction(e.number)))

    def op_pi(self, e: Expr) -> TM:
        return self.constant(*PI_ENCLOSURE)

    def op_const(self, e: Expr) -> TM:
        return self.constant(*self.consts[e.name])

    def op_var(self, e: Expr) -> TM:
        return self.env[e.name]

    op_param = op_var

    def op_input(self, e: Expr) -> TM:
        """Its range, where the caller gives it (reach: the value at a jump, in a reset)."""
        model = self.env.get(e.name)
        if model is None:
            raise Unsupported(f"the input {e.name} here")
        return model

    def op_time(self, e: Expr) -> TM:
        return self.time  # type: ignore[return-value]

    # ------------------------------------------------------------ arithmetic

    def op_add(self, e: Expr) -> TM:
        a, b = e.args
        return self(a) + self(b)

    def op_sub(self, e: Expr) -> TM:
        a, b = e.args
        return self(a) - self(b)

    def op_mul(self, e: Expr) -> TM:
        a, b = e.args
        return self(a) * self(b)

    def op_neg(self, e: Expr) -> TM:
        return -self(e.args[0])

    def op_div(self, e: Expr) -> TM:
        a, b = e.args
        den = self(b)
        return self(a) * self._reciprocal(den)

    def op_pow(self, e: Expr) -> TM:
        return self._power(self(e.args[0]), e.args[1])

    # ------------------------------------------------------------ functions

    def op_sin(self, e: Expr) -> TM:
        return tm_sin(self(e.args[0]))

    def op_cos(self, e: Expr) -> TM:
        return tm_cos(self(e.args[0]))

    def op_exp(self, e: Expr) -> TM:
        return tm_exp(self(e.args[0]))

    def op_log(self, e: Expr) -> TM:
        return self._checked(tm_log, self(e.args[0]), "log")

    def op_sqrt(self, e: Expr) -> TM:
        return self._checked(tm_sqrt, self(e.args[0]), "sqrt")

    def op_abs(self, e: Expr) -> TM:
        x = self(e.args[0])
        lo, hi = x.range()
        if lo >= 0:
            return x
        if hi <= 0:
            return -x
        return TM.interval(self.basis, 0.0, max(-lo, hi))  # sound, loses the dependency on d

    def op_min(self, e: Expr) -> TM:
        x, y = self(e.args[0]), self(e.args[1])
        dlo, dhi = (x - y).range()
        return self._pick(x, y, dhi <= 0, dlo >= 0, min)

    def op_max(self, e: Expr) -> TM:
        x, y = self(e.args[0]), self(e.args[1])
        dlo, dhi = (x - y).range()
        return self._pick(x, y, dlo >= 0, dhi <= 0, max)

    def _pick(self, x: TM, y: TM, first: bool, second: bool, pick) -> TM:
        """x where it is certainly chosen, y where it is, else the interval of ``pick`` of both."""
        if first:
            return x
        if second:
            return y
        (xlo, xhi), (ylo, yhi) = x.range(), y.range()
        return TM.interval(self.basis, pick(xlo, ylo), pick(xhi, yhi))

    # atan, atan2, tan, asin, acos only of constant enclosures, from the endpoints: each is
    # monotone on the pieces used here (atan2 is checked not to meet its branch cut: on a box away
    # from the origin and the cut, its extremes are at the corners)

    def op_atan(self, e: Expr) -> TM:
        ((lo, hi),) = self._constant_ranges(e)
        return self._widened([math.atan(lo), math.atan(hi)])

    def op_tan(self, e: Expr) -> TM:
        ((lo, hi),) = self._constant_ranges(e)
        k_lo, k_hi = math.floor(lo / math.pi + 0.5), math.floor(hi / math.pi + 0.5)
        if k_lo != k_hi or abs(math.cos(lo)) < 1e-12 or abs(math.cos(hi)) < 1e-12:
            raise OffDomain("tan near a pole")
        return self._widened([math.tan(lo), math.tan(hi)])

    def op_asin(self, e: Expr) -> TM:
        return self._widened(self._unit_ends(e, math.asin))

    def op_acos(self, e: Expr) -> TM:
        return self._widened(self._unit_ends(e, math.acos))

    def op_atan2(self, e: Expr) -> TM:
        (ylo, yhi), (xlo, xhi) = self._constant_ranges(e)
        if xlo <= 0 and ylo <= 0 <= yhi:
            raise OffDomain("atan2 on its branch cut")
        return self._widened([math.atan2(y, x) for y in (ylo, yhi) for x in (xlo, xhi)])

    def _constant_ranges(self, e: Expr) -> list[tuple[float, float]]:
        if all(self(x).is_constant for x in e.args):
            return [self(x).range() for x in e.args]
        raise Unsupported(_NOT_YET.format(op=e.op.value))

    def _unit_ends(self, e: Expr, fn) -> list[float]:
        ((lo, hi),) = self._constant_ranges(e)
        if lo < -1 or hi > 1:
            raise OffDomain(f"{e.op.value} outside [-1, 1]")
        return [fn(lo), fn(hi)]

    def _widened(self, values: list[float]) -> TM:
        """An interval model around the extreme values, widened by 4 ulps for libm."""
        lo, hi = min(values), max(values)
        for _ in range(4):
            lo, hi = math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf)
        return TM.interval(self.basis, lo, hi)

    # ------------------------------------------------------------ what Taylor models do not enclose

    op_ite = refuse(Unsupported, "if-then-else in a flow or reset whose condition is not decided")
    op_bool = op_let = op_mode = refuse(Unsupported, _NOT_YET)
    op_lt = op_le = op_gt = op_ge = op_eq = op_ne = refuse(Unsupported, _NOT_YET)
    op_not = op_and = op_or = op_implies = refuse(Unsupported, _NOT_YET)

    # ------------------------------------------------------------ helpers

    def _reciprocal(self, den: TM) -> TM:
        if den.is_constant and den.rem[0] == 0.0 and den.rem[1] == 0.0:
            c = float(den.coeffs[0])
            if c == 0.0:
                raise OffDomain("division by zero")
            return self.constant(*_reciprocal_enclosure(c))
        if den.is_constant:
            # a constant with a remainder (a product of constants, 2 * b, carries its rounding):
            # 1 / x is monotone on the range, so [1/hi, 1/lo] rounded outward holds it, at the
            # cost of two divisions instead of a series of the model's order
            lo, hi = den.range()
            if lo <= 0.0 <= hi:
                raise OffDomain("division by a quantity whose range contains 0")
            return TM.interval(self.basis, math.nextafter(1.0 / hi, -math.inf), math.nextafter(1.0 / lo, math.inf))
        return self._checked(tm_reciprocal, den, "division")

    def _power(self, base: TM, exponent: Expr) -> TM:
        if exponent.op is Op.NUM and Fraction(exponent.number).denominator == 1:
            n = int(Fraction(exponent.number))
            if n >= 0:
                return base.power(n)
            return self._reciprocal(base.power(-n))
        lo, _ = base.range()
        if lo <= 0:
            raise OffDomain("a real power of a quantity that may be <= 0")
        return tm_exp(self(exponent) * tm_log(base))

    @staticmethod
    def _checked(fn, x: TM, what: str) -> TM:
        try:
            return fn(x)
        except ArithmeticError as exc:
            raise OffDomain(f"{what}: {exc}") from None


@functools.lru_cache(maxsize=1024)
def _reciprocal_enclosure(c: float) -> tuple[float, float]:
    """An enclosure of 1 / c (exact rational arithmetic, rounded outward), once per constant: a
    flow's ``x / 2`` divides by the same constant at every step."""
    return fraction_enclosure(1 / Fraction(c))
