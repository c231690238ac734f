"""IR expressions evaluated on Taylor models (the reachability backend's walker)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from fractions import Fraction

from ...ir.nodes import Expr, Op
from .taylor import TM, tm_cos, tm_exp, tm_log, tm_reciprocal, tm_sin, tm_sqrt


class Unsupported(Exception):
    """The expression cannot be enclosed by Taylor models here (the method then says unknown)."""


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
_MONOTONE = {Op.ATAN: math.atan, Op.ATAN2: None, Op.TAN: math.tan, Op.ASIN: math.asin, Op.ACOS: math.acos}


class TMEvaluator:
    """Evaluates real IR expressions (lets inlined, mode tests folded) to Taylor models."""

    def __init__(self, basis, consts: Mapping[str, tuple[float, float]]):
        self.basis = basis
        self.consts = consts

    def constant(self, lo: float, hi: float) -> TM:
        return TM.interval(self.basis, lo, hi) if lo != hi else TM.constant(self.basis, lo)

    def evaluate(self, expr: Expr, env: Mapping[str, TM], time: TM) -> TM:
        memo: dict[int, TM] = {}

        def go(e: Expr) -> TM:
            key = id(e)
            if key not in memo:
                memo[key] = self._node(e, go, env, time)
            return memo[key]

        return go(expr)

    def _node(self, e: Expr, go, env, time) -> TM:
        op = e.op
        if op is Op.NUM:
            return self.constant(*fraction_enclosure(Fraction(e.payload)))  # type: ignore[arg-type]
        if op is Op.PI:
            return self.constant(*PI_ENCLOSURE)
        if op is Op.CONST:
            return self.constant(*self.consts[e.payload])  # type: ignore[index]
        if op in (Op.VAR, Op.PARAM):
            return env[e.payload]  # type: ignore[index]
        if op is Op.TIME:
            return time
        a = e.args
        if op is Op.ADD:
            return go(a[0]) + go(a[1])
        if op is Op.SUB:
            return go(a[0]) - go(a[1])
        if op is Op.MUL:
            return go(a[0]) * go(a[1])
        if op is Op.NEG:
            return -go(a[0])
        if op is Op.DIV:
            den = go(a[1])
            return go(a[0]) * self._reciprocal(den)
        if op is Op.POW:
            return self._power(go(a[0]), a[1], go)
        if op is Op.SIN:
            return tm_sin(go(a[0]))
        if op is Op.COS:
            return tm_cos(go(a[0]))
        if op is Op.EXP:
            return tm_exp(go(a[0]))
        if op is Op.LOG:
            return self._checked(tm_log, go(a[0]), "log")
        if op is Op.SQRT:
            return self._checked(tm_sqrt, go(a[0]), "sqrt")
        if op is Op.ABS:
            x = go(a[0])
            lo, hi = x.range()
            if lo >= 0:
                return x
            if hi <= 0:
                return -x
            return TM.interval(self.basis, 0.0, max(-lo, hi))  # sound, loses the dependency on d
        if op in (Op.MIN, Op.MAX):
            x, y = go(a[0]), go(a[1])
            dlo, dhi = (x - y).range()
            first = dhi <= 0 if op is Op.MIN else dlo >= 0
            second = dlo >= 0 if op is Op.MIN else dhi <= 0
            if first:
                return x
            if second:
                return y
            (xlo, xhi), (ylo, yhi) = x.range(), y.range()
            pick = min if op is Op.MIN else max
            return TM.interval(self.basis, pick(xlo, ylo), pick(xhi, yhi))
        if op in _MONOTONE and all(go(x).is_constant for x in a):
            return self._interval_function(op, [go(x).range() for x in a])
        if op is Op.ITE:
            raise Unsupported("if-then-else in a flow or reset whose condition is not decided")
        raise Unsupported(f"{op.value} is not supported by Taylor-model reachability yet")

    def _interval_function(self, op: Op, args: list[tuple[float, float]]) -> TM:
        """atan, atan2, tan, asin, acos of constant enclosures, from the endpoints.

        Each is monotone on the pieces used here (atan2 is checked not to meet its branch cut:
        on a box away from the origin and the cut, its extremes are at the corners).
        """
        if op is Op.ATAN2:
            (ylo, yhi), (xlo, xhi) = args
            if xlo <= 0 and ylo <= 0 <= yhi:
                raise Unsupported("atan2 on its branch cut")
            values = [math.atan2(y, x) for y in (ylo, yhi) for x in (xlo, xhi)]
        else:
            lo, hi = args[0]
            if op is Op.TAN:
                k_lo, k_hi = math.floor(lo / math.pi + 0.5), math.floor(hi / math.pi + 0.5)
                if k_lo != k_hi or abs(math.cos(lo)) < 1e-12 or abs(math.cos(hi)) < 1e-12:
                    raise Unsupported("tan near a pole")
            if op in (Op.ASIN, Op.ACOS) and (lo < -1 or hi > 1):
                raise Unsupported(f"{op.value} outside [-1, 1]")
            fn = _MONOTONE[op]
            values = [fn(lo), fn(hi)]
        lo, hi = min(values), max(values)
        for _ in range(4):
            lo, hi = math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf)
        return TM.interval(self.basis, lo, hi)

    def _reciprocal(self, den: TM) -> TM:
        if den.is_constant and den.rem[0] == 0.0 and den.rem[1] == 0.0:
            c = float(den.coeffs[0])
            if c == 0.0:
                raise Unsupported("division by zero")
            return self.constant(*fraction_enclosure(1 / Fraction(c)))
        return self._checked(tm_reciprocal, den, "division")

    def _power(self, base: TM, exponent: Expr, go) -> TM:
        if exponent.op is Op.NUM and Fraction(exponent.payload).denominator == 1:  # type: ignore[arg-type]
            n = int(Fraction(exponent.payload))  # type: ignore[arg-type]
            if n >= 0:
                return base.power(n)
            return self._reciprocal(base.power(-n))
        lo, _ = base.range()
        if lo <= 0:
            raise Unsupported("a real power of a quantity that may be <= 0")
        return tm_exp(go(exponent) * tm_log(base))

    @staticmethod
    def _checked(fn, x: TM, what: str) -> TM:
        try:
            return fn(x)
        except ArithmeticError as exc:
            raise Unsupported(f"{what}: {exc}") from None
