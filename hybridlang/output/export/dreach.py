"""A ``System`` as a dReach model (``.drh``): bounded reachability of a goal.

dReach has no networks: the model is the product automaton (``product.py``), its locations
numbered from 1. Constants are ``#define``d; every variable is declared with the bounds
``[-bound, bound]`` (dReach looks for runs inside them only), the mode's local ``time`` with
``[0, horizon]``; global ``time`` is a clock variable. Jumps write every variable (dReach leaves
an unwritten one free). The goal is the bad states of the ``always`` properties and the goals of
the ``reachable`` ones, per location; dReach's ``unsat`` says no run reaches it within the jump
bound given on its command line (``dReach -k N``).
"""

from __future__ import annotations

from ...errors import Diagnostic, Span
from ...ir.nodes import Expr, Op, System
from ...ir.simplify import specialize
from .common import (
    Conjunction,
    Exported,
    ExportOptions,
    InputName,
    Prepared,
    Unsupported,
    dnf,
    fold_numbers,
    number,
    refusal,
    targets,
)
from .printing import ATOM, Infix, Printed
from .product import build_product

FORMAT = "dReach"
RESERVED = {"time", "mode", "invt", "flow", "jump", "init", "goal", "and", "or", "not", "true", "false"}
RESERVED |= {"sin", "cos", "tan", "asin", "acos", "atan", "exp", "log", "sqrt", "abs", "define"}

_SYMBOL = {Op.LT: "<", Op.LE: "<=", Op.GT: ">", Op.GE: ">=", Op.EQ: "="}


class DrhText(Infix):
    FUNCTIONS = frozenset({Op.SIN, Op.COS, Op.TAN, Op.ASIN, Op.ACOS, Op.ATAN, Op.EXP, Op.LOG, Op.SQRT})

    def op_input(self, e: Expr) -> Printed:
        inp = e.payload
        assert isinstance(inp, InputName)
        if inp.hidden:  # an 'any in [a, b]' of a reset: a variable no jump writes (free in its range)
            return inp.name, ATOM
        if inp.low != inp.high:
            raise Unsupported(f"the time-varying input {inp.name}")
        return (f"({inp.low})" if inp.low.startswith("-") else inp.low), ATOM  # an input of one value: that value


def atom(a: Expr) -> str:
    if a.op is Op.BOOL:
        return "true" if a.payload else "false"
    if a.op not in _SYMBOL:
        raise Unsupported(f"{a.op.value} in a condition")
    p = DrhText()
    return f"({p.text(a.args[0])} {_SYMBOL[a.op]} {p.text(a.args[1])})"


def conj(c: Conjunction) -> str:
    items = [atom(a) for a in c if not (a.op is Op.BOOL and a.payload)]
    if not items:
        return "(true)"
    return items[0] if len(items) == 1 else f"(and {' '.join(items)})"


def disj(parts: list[Conjunction]) -> str:
    if not parts:
        return "(false)"
    return conj(parts[0]) if len(parts) == 1 else f"(or {' '.join(conj(c) for c in parts)})"


def _start_mode(number: int, initials: list[tuple[str, int]], state: list[str], anys: list[InputName]) -> list[str]:
    """The mode dReach starts in when the system has several initial modes: nothing changes
    there, and a jump to each initial mode keeps every variable, guarded by the initial
    conditions of its combination of modes (``true`` without)."""
    lines = ["{", f"  mode {number};", "  flow:"]
    lines += [f"    d/dt[{v}] = 0;" for v in [*state, *(i.name for i in anys)]]
    lines.append("  jump:")
    keep = " ".join(f"({v}' = {v})" for v in state)
    lines += [f"    {guard} ==> @{k} (and {keep});" for guard, k in initials]
    return lines + ["}"]


def _initial_formulas(system: System, prepared: Prepared, product) -> list[tuple[str, int]]:
    """Per combination of initial modes that starts somewhere: the formula of its initial
    conditions (their mode tests decided in it, ir/initial.py; ``(true)`` without) and the
    product location it starts in."""
    out = []
    for names, k in product.origins:
        parts: list[Conjunction] = [()]
        for cond in system.initial_conditions:
            try:
                found = dnf(fold_numbers(specialize(prepared(cond.expr), names, {}, fold_numbers=False)), system)
                parts = [a + b for a in parts for b in found]
                disj(parts)  # refuses here what dReach cannot hold
            except Unsupported as exc:
                raise refusal(FORMAT, cond.span, "the initial set", exc) from None
        if parts:
            out.append((disj(parts) if parts != [()] else "(true)", k + 1))
    return out


def export_dreach(system: System, options: ExportOptions) -> Exported:
    warnings: list[Diagnostic] = []

    def warn(span: Span | None, message: str) -> None:
        warnings.append(Diagnostic(span, message, severity="warning"))

    prepared = Prepared(system, RESERVED, keep_constants=True)
    product = build_product(system, prepared, RESERVED, FORMAT)
    for span, message in product.warnings:
        warn(span, message)
    horizon = number(prepared.horizon)
    bound = number(options.bound)
    lines = [f"// {system.name}: exported by hybridlang (the product of its automata, {len(product.locations)} modes)"]
    lines.append("// hybridlang's jumps are urgent, dReach's are not: each mode's invariant holds the closed")
    lines.append("// negation of its outgoing guards where that is one comparison.")
    for k, loc in enumerate(product.locations):
        lines.append(f"//   mode {k + 1}: {', '.join(f'{a}.{m}' for a, m in loc.names.items())}")
    if len(product.initials) > 1:
        lines.append(f"//   mode {len(product.locations) + 1}: the start, left at once for each initial mode (dReach's init")
        lines.append("//   is one mode): its jump is one of dReach's -k jumps, so give -k one more")
    for c in system.constants:
        lines.append(f"#define {prepared.names[c]} {number(prepared.constant_values[c])}")
    for v in prepared.state:
        lines.append(f"[0, {horizon}] {v};" if v == prepared.clock else f"[-{bound}, {bound}] {v};")
    anys = [i for i in prepared.inputs.values() if i.hidden]
    for i in anys:  # an 'any in [a, b]': its range; no jump writes it, so each leaves it free there
        lines.append(f"[{i.low}, {i.high}] {i.name};")
    lines.append(f"[0, {horizon}] time;")
    state = prepared.state
    for k, loc in enumerate(product.locations):
        lines.append("{")
        lines.append(f"  mode {k + 1};")
        lines.append("  invt:")
        try:
            for a in loc.invariant:
                if not (a.op is Op.BOOL and a.payload):
                    lines.append(f"    {atom(a)};")
        except Unsupported as exc:
            raise refusal(FORMAT, loc.span, f"the invariant of {loc.name}", exc) from None
        lines.append("  flow:")
        for v, e in loc.flows.items():
            try:
                lines.append(f"    d/dt[{v}] = {DrhText().text(e)};")
            except Unsupported as exc:
                raise refusal(FORMAT, loc.span, f"the flow of {v} in {loc.name}", exc) from None
        lines += [f"    d/dt[{i.name}] = 0;" for i in anys]
        lines.append("  jump:")
        for j in product.jumps:
            if j.source != k:
                continue
            try:
                resets = " ".join(f"({v}' = {DrhText().text(j.resets[v]) if v in j.resets else v})" for v in state)
                lines.append(f"    // {j.text}")
                lines.append(f"    {conj(j.guard)} ==> @{j.target + 1} (and {resets});")
            except Unsupported as exc:
                raise refusal(FORMAT, j.span, f"the jump {j.text}", exc) from None
        lines.append("}")
    box = []
    for name, lo, hi in prepared.initial_box():
        if name in product.initial_resets:
            lo = hi = number(product.initial_resets[name].number)
        box.append(f"({name} = {lo})" if lo == hi else f"({name} >= {lo}) ({name} <= {hi})")
    # ``initial COND``: a formula of the initial set, per combination of initial modes; with
    # several, a start mode whose jump to each is guarded by its formula (dReach has one init)
    starts = _initial_formulas(system, prepared, product)
    start = starts[0][1]
    if len(starts) > 1:
        start = len(product.locations) + 1
        lines += _start_mode(start, starts, state, anys)
    elif starts[0][0] != "(true)":
        box.append(starts[0][0])
    lines.append("init:")
    lines.append(f"@{start} (and {' '.join(box)});")
    goals: dict[int, list[Conjunction]] = {}
    names: list[str] = []
    for target in targets(system, prepared, options.properties, warn):
        found: dict[int, list[Conjunction]] = {}
        try:
            for k, loc in enumerate(product.locations):
                parts = dnf(specialize(prepared(target.condition), loc.names, {}, fold_numbers=False), system)
                for part in parts:
                    conj(part)  # refuses here what dReach cannot hold
                if parts:
                    found[k] = parts
        except Unsupported as exc:
            warn(target.span, f"property {target.name!r} left out: {exc}")
            continue
        names.append(f"{target.name} ({target.kind.value})")
        for k, parts in found.items():
            goals.setdefault(k, []).extend(parts)
    if goals:
        lines.append(f"// goal: {', '.join(names)}")
        lines.append("goal:")
        for k in sorted(goals):
            lines.append(f"@{k + 1} {disj(goals[k])};")
    return Exported("\n".join(lines) + "\n", None, tuple(warnings))
