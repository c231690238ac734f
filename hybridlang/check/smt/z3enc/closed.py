"""Closed forms of flows: each variable as a polynomial in the time tau since a segment began."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import z3

from ....ir.nodes import Expr, Op, System, walk
from .expressions import Encoder, NotPolynomial, Symbols, is_static
from .polynomials import Poly, coefficient, rational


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
            return Poly(tuple(z3.If(c.coeffs[0], coefficient(x, k), coefficient(y, k)) for k in range(n)))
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
