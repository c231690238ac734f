"""The start of a candidate run fixed to exact rationals, for ``exactrun`` (see its docstring):
a value strictly inside its declared set is the exact rational of its double, a value within
END_ULPS units in the last place of an end is that end, exactly, any other value outside the set
refuses the candidate; a value without a declared set is its nominal value, exactly."""

from __future__ import annotations

import math
from fractions import Fraction

import z3

from ...ir.initial import each_condition_in
from ...ir.nodes import Expr, System
from ..smt.z3enc import Encoder, Symbols, rational
from ..verdict import Counterexample
from .exactmodel import Refused

END_ULPS = 8  # a start value within this many units in the last place of an end of its set is that end


class ExactStart:
    """``fixed``: the constraints that pin the parameters and satisfy ``initial COND``;
    ``initial`` and ``param_values``: the exact start; ``text``: its description."""

    def __init__(self, system: System, symbols: Symbols, consts: Encoder, cex: Counterexample, modes: dict[str, str], where: str):
        """``modes``: the run's first modes, where the initial conditions' mode tests are decided
        (``where``: their text, for a refusal)."""
        self.system, self.symbols, self.consts, self.cex = system, symbols, consts, cex
        self.modes, self.where = modes, where
        self.fixed: list[z3.BoolRef] = []
        self.text = ""
        self._start()

    def _exact(self, expr: Expr, what: str) -> Fraction:
        term = self.consts.real(expr)
        pairs = [(self.symbols.params[p], rational(q)) for p, q in self.param_values.items()]
        value = z3.simplify(z3.substitute(term, *pairs) if pairs else term)
        if not z3.is_rational_value(value):
            raise Refused(f"{what} is not an exact rational ({expr!r}): its start cannot be fixed exactly")
        return value.as_fraction()

    def _place(self, name: str, value: float | None, declared, nominal: Expr, notes: list[str]) -> Fraction:
        if declared is None:
            return self._exact(nominal, f"the nominal value of {name}")
        if value is None:  # not given: its nominal value, which must lie in the set too
            q = self._exact(nominal, f"the nominal value of {name}")
        elif not math.isfinite(value):
            raise Refused(f"the counterexample's value of {name} is not finite")
        else:
            q = Fraction(value)
        low = self._exact(declared.low.expr, f"the low end of {name}'s set")
        high = self._exact(declared.high.expr, f"the high end of {name}'s set")
        for end, word in ((low, "low"), (high, "high")):
            if q == end:
                return end
            if abs(q - end) <= END_ULPS * Fraction(math.ulp(abs(float(end)))):
                notes.append(f"{name} at the {word} end")
                return end
        if low < q < high:
            return q
        raise Refused(f"its start is outside the declared set: {name} = {float(q)!r} not in [{float(low):g}, {float(high):g}]")

    def _start(self) -> None:
        notes: list[str] = []
        self.param_values: dict[str, Fraction] = {}
        for p in self.system.parameters.values():  # ranges and nominal values read constants only
            q = self._place(p.name, self.cex.params.get(p.name), p.range, p.nominal.expr, notes)
            self.param_values[p.name] = q
        self.initial: dict[str, Fraction] = {}
        for v in self.system.variables:
            self.initial[v.name] = self._place(v.name, self.cex.initial.get(v.name), v.initial_set, v.nominal.expr, notes)
        fixed = [self.symbols.params[p] == rational(q) for p, q in self.param_values.items()]
        # ``initial COND``: the exact start must satisfy each (part of every query: unsat refuses it)
        start = Encoder(self.symbols, variables={n: rational(q) for n, q in self.initial.items()}, time=z3.RealVal(0))
        # (in the run's first modes: an initial condition's mode tests decided there)
        for c, expr in zip(self.system.initial_conditions, each_condition_in(self.system, self.modes)):
            holds = start.boolean(expr)
            solver = z3.Solver()
            solver.add(*fixed, z3.Not(holds))
            if solver.check() != z3.unsat:  # (the start is exact: z3 decides it)
                raise Refused(f"its start does not satisfy the initial condition '{c.text}' in {self.where}")
            fixed.append(holds)
        self.fixed = fixed
        self.text = "its start" + (f" ({', '.join(notes)} of its set)" if notes else "")
