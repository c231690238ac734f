"""A ``System`` as a Flow* 2.1.0 model file (``hybrid reachability { ... } unsafe { ... }``).

Flow* has no networks: the model is the product automaton (``product.py``). Parameters with a
range are state variables with derivative 0; ``time`` is a clock variable. Flows are
``poly ode 1`` where every flow of the mode is a polynomial, else ``nonpoly ode`` (with ``/``,
``sin cos exp log sqrt``). Guards, invariants, resets and the unsafe set are polynomials (Flow*'s
constraint syntax: ``p <= c``, ``p >= c``, ``p = c``); a strict comparison is written as its
closure. There is no ``if``, ``min``, ``max``, ``abs`` (but at the top of a comparison),
``tan``, the inverse trigonometric functions, nor ``!=`` in a guard.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from ...errors import Diagnostic, Span
from ...ir.nodes import Expr, Op, System
from .common import Conjunction, Exported, ExportOptions, InputName, Prepared, Unsupported, dnf, number, refusal, targets
from .initboxes import start_boxes
from .printing import ATOM, Infix, Printed
from .product import build_product

FORMAT = "Flow*"
# words of Flow*'s lexer (a state variable or mode cannot be one)
RESERVED = set(
    """mode init in poly ode visualize end setting continuous reachability hybrid fixed steps adaptive orders
    order min max remainder estimation interval octagon grid plot tm QR precondition identity time modes jumps
    inv guard reset start output no print on off unsafe state var parallelotope aggregation taylor flowpipes
    picard polynomial nonpolynomial center exp sin cos log sqrt nonpoly cutoff precision gnuplot matlab
    computation paths par uncertain lti ltv univariate time-inv time-var step true false""".split()
)


class OdeText(Infix):
    """A flow's right-hand side (``nonpoly ode`` syntax; a polynomial where it is one)."""

    FUNCTIONS = frozenset({Op.SIN, Op.COS, Op.EXP, Op.LOG, Op.SQRT})
    polynomial = True  # set false by the first construct beyond polynomials

    def op_div(self, e: Expr) -> Printed:
        d = e.args[1]
        if d.op is Op.NUM and d.number != 0:
            inverse = Fraction(1) / Fraction(d.number) if isinstance(d.number, Fraction) else 1.0 / d.number
            return f"{self.child(e.args[0], 7)} * {self.child(Expr(Op.NUM, payload=inverse), 8)}", 7
        return self.nonpolynomial("a division by an expression of the state", lambda: super(OdeText, self).op_div(e))

    def call(self, e: Expr) -> Printed:
        return self.nonpolynomial("a function", lambda: super(OdeText, self).call(e))

    op_sin = op_cos = op_tan = op_asin = op_acos = op_atan = op_atan2 = call
    op_sqrt = op_exp = op_log = op_abs = op_min = op_max = call

    def nonpolynomial(self, what: str, go) -> Printed:
        self.polynomial = False
        return go()

    def op_input(self, e: Expr) -> Printed:
        # Flow*'s time-varying uncertainty: each occurrence is any value of the range at each instant
        inp = e.payload
        assert isinstance(inp, InputName)
        return f"[{inp.low}, {inp.high}]", ATOM

    def op_pow(self, e: Expr) -> Printed:
        k = e.args[1]
        if k.op is Op.NUM and Fraction(k.number).denominator == 1 and k.number >= 0:
            return f"{self.child(e.args[0], ATOM)}^{int(k.number)}", 9
        raise Unsupported("a power whose exponent is not a whole number >= 0")


class PolyText(OdeText):
    """A polynomial (guards, invariants, resets, the unsafe set)."""

    def nonpolynomial(self, what: str, go) -> Printed:
        raise Unsupported(f"{what} in a condition or reset (Flow* takes polynomials there)")


class ConstraintText(PolyText):
    """A polynomial of a guard, an invariant or the unsafe set: no inputs there."""

    def op_input(self, e: Expr) -> Printed:
        raise Unsupported("an input in a guard, invariant or property (Flow* takes its range only in flows and resets)")


def constraint(atom: Expr) -> str:
    """One comparison as Flow*'s ``p <= c`` / ``p >= c`` / ``p = c``."""
    op = atom.op
    if op is Op.MODE:
        raise Unsupported("a mode test that the product could not decide")
    if op is Op.NE:
        raise Unsupported("!= in a condition")
    symbol = {Op.LT: "<=", Op.LE: "<=", Op.GT: ">=", Op.GE: ">=", Op.EQ: "="}[op]
    a, b = atom.args
    if a.op is Op.NUM and b.op is not Op.NUM:
        a, b = b, a
        symbol = {"<=": ">=", ">=": "<=", "=": "="}[symbol]
    printer = ConstraintText()
    if b.op is Op.NUM:
        return f"{printer.text(a)} {symbol} {number(b.number)}"
    return f"{printer.child(a, 6)} - {printer.child(b, 7)} {symbol} 0"


def constraints(conj: Conjunction) -> list[str]:
    return [constraint(c) for c in conj if not (c.op is Op.BOOL and c.payload)]


def export_flowstar(system: System, options: ExportOptions) -> Exported:
    warnings: list[Diagnostic] = []

    def warn(span: Span | None, message: str) -> None:
        warnings.append(Diagnostic(span, message, severity="warning"))

    prepared = Prepared(
        system, RESERVED, clock=len(system.variables) + sum(p.range is not None for p in system.parameters.values()) < 2
    )
    product = build_product(system, prepared, RESERVED, FORMAT)
    for span, message in product.warnings:
        warn(span, message)
    state = prepared.state
    start = _start(system, prepared, product)
    lines = [f"# {system.name}: exported by hybridlang (the product of its automata, {len(product.locations)} locations)"]
    lines += _notes(system, product)
    lines.append("hybrid reachability")
    lines.append("{")
    lines.append(f"  state var {', '.join(state)}")
    lines.append("  setting")
    lines.append("  {")
    lines.append(f"    fixed steps {number(options.step)}")
    lines.append(f"    time {number(prepared.horizon)}")
    lines.append(f"    remainder estimation {_remainder_estimate(prepared, options)}")
    lines.append("    identity precondition")
    lines.append(f"    gnuplot octagon {state[0]}, {state[1]}")
    lines.append(f"    fixed orders {options.order}")
    lines.append("    cutoff 1e-12")
    lines.append("    precision 53")
    lines.append(f"    output {prepared.names.add(system.name, key=chr(0) + 'output')}")
    lines.append(f"    max jumps {options.max_jumps + start.extra_jumps}")
    lines.append("    print on")
    lines.append("  }")
    lines.append("  modes")
    lines.append("  {")
    for loc in product.locations:
        odes = []
        ode_printer = OdeText()
        for v, e in loc.flows.items():
            try:
                odes.append(f"{v}' = {ode_printer.text(e)}")
            except Unsupported as exc:
                mode = system.automata[0].modes[loc.modes[0]]
                raise refusal(
                    FORMAT, _flow_span(system, loc.modes, v, prepared) or mode.span, f"the flow of {v} in {loc.name}", exc
                ) from None
        kind = "poly ode 1" if ode_printer.polynomial else "nonpoly ode"
        _warn_decorrelated(loc, warn)
        try:
            inv = constraints(loc.invariant)
        except Unsupported as exc:
            raise refusal(FORMAT, loc.span, f"the invariant of {loc.name}", exc) from None
        lines.append(f"    {loc.name}")
        lines.append("    {")
        lines.append(f"      {kind}")
        lines.append("      {")
        lines += [f"        {o}" for o in odes]
        lines.append("      }")
        lines.append("      inv")
        lines.append("      {")
        lines += [f"        {c}" for c in inv]
        lines.append("      }")
        lines.append("    }")
    lines += start.mode
    lines.append("  }")
    lines.append("  jumps")
    lines.append("  {")
    lines += start.jumps
    for j in product.jumps:
        if any(c.op is Op.BOOL and not c.payload for c in j.guard):
            continue
        try:
            guard = constraints(j.guard)
            resets = [f"{v}' := {PolyText().text(e)}" for v, e in j.resets.items()]
        except Unsupported as exc:
            raise refusal(FORMAT, j.span, f"the jump {j.text}", exc) from None
        if any(c.op in (Op.LT, Op.GT) for c in j.guard):
            warn(j.span, f"{j.text}: a strict comparison of its guard is written as its closure (Flow* has <=, >=, =)")
        lines.append(f"    # {j.text}")
        lines.append(f"    {product.locations[j.source].name} -> {product.locations[j.target].name}")
        lines.append(f"    guard {{ {' '.join(guard)} }}")
        lines.append(f"    reset {{ {' '.join(resets)} }}")
        lines.append("    parallelotope aggregation { }")
    lines.append("  }")
    lines += start.init
    lines.append("}")
    lines += _unsafe(system, prepared, product, options, warn, start.name)
    return Exported("\n".join(lines) + "\n", None, tuple(warnings))


@dataclass(frozen=True)
class _Start:
    """Where Flow*'s runs start. Flow* 2.1.0 reads one initial mode (its grammar's
    ``hybrid_init``); with several combinations of initial modes, a start location of its own,
    where nothing changes, jumps to each combination's location with that combination's box as
    the guard (a start delayed there is the same run later: the reachable states are the same)."""

    mode: list[str]  # the start location's lines in ``modes`` (none: one combination)
    jumps: list[str]
    init: list[str]
    extra_jumps: int  # one more jump for Flow*'s ``max jumps``
    name: str | None = None  # the start location's (checked nowhere: its states are checked where they jump to)


def _start(system: System, prepared: Prepared, product) -> _Start:
    starts = start_boxes(system, prepared, FORMAT)
    located: dict[int, str] = {}
    for start in starts:
        k = next(k for names, k in product.origins if names == start.modes)
        located[k] = ", ".join(f"{a}.{m}" for a, m in start.modes.items())
    if len(starts) == 1:
        k = next(iter(located))
        box = [
            (n, lo, hi) if n not in product.initial_resets else (n, *(2 * (number(product.initial_resets[n].number),)))
            for n, lo, hi in starts[0].box
        ]
        return _Start([], [], _init_lines(product.locations[k].name, box), 0)
    name = prepared.names.add("start", key="\0flowstar start")
    mode = [f"    {name}", "    {", "      poly ode 1", "      {"]
    mode += [f"        {v}' = 0" for v in prepared.state] + ["      }", "      inv", "      {", "      }", "    }"]
    jumps = []
    for start in starts:
        k = next(k for names, k in product.origins if names == start.modes)
        guard = " ".join(f"{n} = {lo}" if lo == hi else f"{n} >= {lo} {n} <= {hi}" for n, lo, hi in start.box)
        jumps += [f"    # the start in {located[k]}", f"    {name} -> {product.locations[k].name}"]
        jumps += [f"    guard {{ {guard} }}", "    reset { }", "    parallelotope aggregation { }"]
    return _Start(mode, jumps, _init_lines(name, prepared.initial_box()), 1, name)


def _init_lines(location: str, box) -> list[str]:
    lines = ["  init", "  {", f"    {location}", "    {"]
    lines += [f"      {name} in [{lo}, {hi}]" for name, lo, hi in box]
    return lines + ["    }", "  }"]


def _warn_decorrelated(loc, warn) -> None:
    """An input read at two places of a location's flows is the same value at each instant in
    hybridlang; Flow* takes each interval on its own (a larger set of runs)."""
    seen: dict[str, int] = {}
    for e in loc.flows.values():
        stack = [e]
        while stack:
            n = stack.pop()
            if n.op is Op.INPUT:
                seen[n.payload.name] = seen.get(n.payload.name, 0) + 1
            stack.extend(n.args)
    for name, count in seen.items():
        if count > 1:
            warn(
                loc.span,
                f"the input {name} is read {count} times in the flows of {loc.name}: Flow* takes each occurrence of its range as an independent uncertainty (more runs than hybridlang's)",
            )


def _remainder_estimate(prepared: Prepared, options: ExportOptions) -> str:
    """Flow*'s first guess of the remainders: 1e-4, or with inputs ten steps of the widest range
    (a smaller guess stops Flow* at its first step: "0 flowpipe(s) computed")."""
    widest = max((max(abs(float(i.low)), abs(float(i.high))) for i in prepared.inputs.values()), default=0.0)
    return number(max(1e-4, 10 * options.step * widest)) if widest else "1e-4"


def _notes(system: System, product) -> list[str]:
    out = ["# Each location is a combination of modes; hybridlang's jumps are urgent, Flow*'s are not: each"]
    out.append("# location's invariant holds the closed negation of its guards where that is one comparison.")
    for loc in product.locations:
        out.append(f"#   {loc.name}: {', '.join(f'{a}.{m}' for a, m in loc.names.items())}")
    return out


def _flow_span(system: System, modes, v: str, prepared: Prepared) -> Span | None:
    for a, m in zip(system.automata, modes):
        mode = a.modes[m]
        if any(prepared.names[name] == v for name in mode.flows):
            return mode.span
    return None


def _unsafe(system: System, prepared: Prepared, product, options: ExportOptions, warn, start: str | None) -> list[str]:
    """The unsafe set: per location one conjunction (Flow* keeps one per mode)."""
    from ...ir.simplify import specialize

    per_location: dict[int, tuple[str, list[str]]] = {}
    lines: list[str] = []
    for target in targets(system, prepared, options.properties, warn):
        found: dict[int, list[str]] = {}
        try:
            for k, loc in enumerate(product.locations):
                cond = specialize(prepared(target.condition), loc.names, {}, fold_numbers=False)
                parts = dnf(cond, system)
                if len(parts) > 1:
                    raise Unsupported(f"a set of {len(parts)} alternatives in {loc.name} (Flow* takes one conjunction per mode)")
                if parts:
                    found[k] = constraints(parts[0])
        except Unsupported as exc:
            warn(target.span, f"property {target.name!r} left out: {exc}")
            continue
        clash = [product.locations[k].name for k in found if k in per_location]
        if clash:
            warn(
                target.span,
                f"property {target.name!r} left out: {per_location[next(k for k in found if k in per_location)][0]!r} already sets the unsafe set of {clash[0]}",
            )
            continue
        for k, cons in found.items():
            per_location[k] = (target.name, cons)
        lines.append(
            f"# {target.name} ({target.kind.value}): {'its bad states' if target.kind.value == 'always' else 'its goal'}"
        )
    if not per_location:
        return lines
    lines.append("unsafe")
    lines.append("{")
    # Flow* counts a mode with an empty unsafe set as wholly unsafe: where a location has no bad
    # states, an unsatisfiable constraint says so
    nothing = f"{prepared.state[0]}^2 <= -1"
    for k, loc in enumerate(product.locations):
        name, cons = per_location.get(k, ("no bad states here", [nothing]))
        lines.append(f"  {loc.name} {{ {' '.join(cons)} }}  # {name}")
    if start is not None:  # (nothing changes there: its states stay in the initial box, below whose low end nothing is)
        name, low, _ = prepared.initial_box()[0]
        below = f"{name} <= {number(Fraction(low) - 1)}"
        lines.append(f"  {start} {{ {below} }}  # the start: its states are checked in the locations it jumps to")
    lines.append("}")
    return lines
