"""A ``System`` as a SpaceEx model: the SX XML (``<sspaceex>``) and its ``.cfg`` text.

Each automaton is a base component (its variables, constants and labels as ``<param>``s, its
modes as ``<location>``s, its jumps as ``<transition>``s, each with a label of its own: the
automata do not synchronise); a network component ``system`` binds them. Constants are written
as their values. Where a guard, flow or invariant reads another automaton's mode (SpaceEx cannot),
the product automaton (``product.py``) is the one base component. Guards and invariants are
conjunctions: a disjunctive guard is several transitions, a disjunctive invariant refused.
The ``.cfg`` gives the initial locations and box, the parameters' ranges and, as ``forbidden``,
the bad states of the ``always`` properties and the goals of the ``reachable`` ones.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

from ...errors import Diagnostic, Span
from ...ir.modes import ModeGraph, shared_labels
from ...ir.nodes import Expr, Op, System, num
from ...ir.simplify import specialize
from .common import (
    MAX_DISJUNCTS,
    Conjunction,
    Exported,
    ExportOptions,
    InputName,
    Prepared,
    Unsupported,
    _nodes,
    conjunction_only,
    dnf,
    fold_numbers,
    number,
    refusal,
    targets,
    urgency,
)
from .printing import ATOM, Infix, Printed
from .product import build_product

FORMAT = "SpaceEx"
RESERVED = {"loc", "sin", "cos", "tan", "exp", "log", "sqrt", "true", "false", "system"}
NAMESPACE = "http://www-verimag.imag.fr/xml-namespaces/sspaceex"


class SxText(Infix):
    FUNCTIONS = frozenset({Op.SIN, Op.COS, Op.TAN, Op.EXP, Op.LOG, Op.SQRT})

    def op_input(self, e: Expr) -> Printed:
        inp = e.payload
        assert isinstance(inp, InputName)
        return inp.name, ATOM  # an uncontrolled variable, bounded by every location's invariant


_SYMBOL = {Op.LT: "<", Op.LE: "<=", Op.GT: ">", Op.GE: ">=", Op.EQ: "=="}


def atom_text(atom: Expr, bind: dict[str, str] | None = None) -> str:
    if atom.op is Op.MODE:
        automaton, mode = atom.mode_ref
        return f"loc({automaton})=={mode}"
    if atom.op is Op.BOOL:
        return "true" if atom.payload else "false"
    if atom.op not in _SYMBOL:
        raise Unsupported(f"{atom.op.value} in a condition")
    p = SxText()
    return f"{p.text(atom.args[0])} {_SYMBOL[atom.op]} {p.text(atom.args[1])}"


def conj_text(conj: Conjunction) -> str:
    return " & ".join(atom_text(a) for a in conj if not (a.op is Op.BOOL and a.payload))


@dataclass
class Component:
    id: str
    locations: list[tuple[str, str, str]] = field(default_factory=list)  # name, invariant, flow
    transitions: list[tuple[int, int, str, str, str, str]] = field(
        default_factory=list
    )  # src, dst, label, guard, assignment, comment


def _reads_other_modes(system: System) -> bool:
    for a in system.automata:
        for m in a.modes:
            exprs = [*m.flows.values(), *(i.expr for i in m.invariants), *(j.guard.expr for j in m.jumps)]
            exprs += [e for j in m.jumps for _, e in j.resets]
            for e in exprs:
                stack = [system.inline(e)]
                while stack:
                    n = stack.pop()
                    if n.op is Op.MODE and n.mode_ref[0] != a.name:
                        return True
                    stack.extend(n.args)
    return False


def export_spaceex(system: System, options: ExportOptions, cfg_name: str = "model") -> Exported:
    warnings: list[Diagnostic] = []

    def warn(span: Span | None, message: str) -> None:
        warnings.append(Diagnostic(span, message, severity="warning"))

    prepared = Prepared(system, RESERVED)
    state = prepared.state
    components: list[Component] = []
    if _reads_other_modes(system):
        product = build_product(system, prepared, RESERVED, FORMAT)
        for span, message in product.warnings:
            warn(span, message)
        comp = Component(prepared.names.add("product", key="\0product"))
        for loc in product.locations:
            flow = " & ".join(f"{v}' == {SxText().text(e)}" for v, e in loc.flows.items())
            comp.locations.append((loc.name, _bounded(conj_text(loc.invariant), prepared), flow))
        for j in product.jumps:
            assign = " & ".join(f"{v}' == {SxText().text(e)}" for v, e in j.resets.items())
            comp.transitions.append((j.source, j.target, "", conj_text(j.guard), assign, j.text))
        components.append(comp)
        starts = [(names, [f"loc({comp.id})=={product.locations[k].name}"]) for names, k in product.origins]
        mode_atom = (product, comp.id)
    else:
        for ai in range(len(system.automata)):
            components.append(_component(system, prepared, ai, warn))
        ids = [c.id for c in components]
        starts = [
            (v.names, [f"loc({ids[ai]})=={m}" for ai, m in enumerate(v.names.values())])
            for v in ModeGraph(system).initial_vectors()
        ]
        mode_atom = None
    _label_transitions(components, prepared)
    box = [f"{n} == {lo}" if lo == hi else f"{n} >= {lo} & {n} <= {hi}" for n, lo, hi in prepared.initial_box()]
    forbidden = _forbidden(system, prepared, options, warn, mode_atom)
    xml = _xml(system, prepared, components, state)
    # several initial combinations of modes, or initial conditions with alternatives: one
    # disjunct each, the same box in each, with the conditions of its combination (ir/initial.py)
    initially = (
        " | ".join(
            " & ".join(start + box + part) for names, start in starts for part in _initial_conditions(system, prepared, names)
        )
        or "false"
    )
    cfg = _cfg(system, prepared, options, components, initially, forbidden, state)
    return Exported(xml, cfg, tuple(warnings))


def _component(system: System, prepared: Prepared, ai: int, warn) -> Component:
    a = system.automata[ai]
    shared = shared_labels(system)
    comp = Component(prepared.names.add(a.name, key="\0component " + a.name))
    owned = [v.name for v in system.variables if system.flow_owner.get(v.name) == a.name]
    if ai == 0:
        owned += [v.name for v in system.variables if v.name not in system.flow_owner]
    for mi, mode in enumerate(a.modes):
        names = {a.name: mode.name}

        def spec(e: Expr, names: dict[str, str] = names) -> Expr:
            return fold_numbers(specialize(prepared(e), names, {}, fold_numbers=False))

        flows = []
        for v in owned:
            e = mode.flows.get(v, num(0))
            try:
                flows.append(f"{prepared.names[v]}' == {SxText().text(spec(e))}")
            except Unsupported as exc:
                raise refusal(FORMAT, mode.span, f"the flow of {v} in {a.name}.{mode.name}", exc) from None
        if ai == 0:
            flows += [f"{prepared.names[p.name]}' == 0" for p in prepared.ranged]
            if prepared.clock:
                flows.append(f"{prepared.clock}' == 1")
        invariant: list[Expr] = []
        for inv in mode.invariants:
            try:
                invariant += conjunction_only(spec(inv.expr), system, "an invariant")
            except Unsupported as exc:
                raise refusal(FORMAT, inv.span, f"the invariant of {a.name}.{mode.name}", exc) from None
        for j in mode.jumps:
            text = f"{a.name}.{j.source} -> {a.name}.{j.target}"
            # a jump on a shared label keeps it: SpaceEx synchronises the components on it, as hybridlang does
            label = prepared.names.add(j.label, key="\0sync " + j.label) if j.label in shared else ""
            if label and not j.may:
                warn(
                    j.guard.span,
                    f"{text} on the shared label {j.label!r}: its urgency (the guards of every part together) is in no one "
                    "component's invariant, so the exported transition may be taken later than hybridlang takes it",
                )
            try:
                parts = dnf(spec(j.guard.expr), system)
                assign = " & ".join(f"{prepared.names[v]}' == {SxText().text(spec(e))}" for v, e in j.resets)
                for conj in parts:
                    comp.transitions.append((mi, a.mode_names.index(j.target), label, conj_text(conj), assign, text))
                    if j.may or label:  # a may-jump is what a SpaceEx transition is: nothing to strengthen
                        continue
                    strengthen = urgency(conj)
                    if strengthen is not None:
                        if strengthen not in invariant:
                            invariant.append(strengthen)
                    else:
                        warn(
                            j.guard.span,
                            f"{text}: the negation of its guard is not one comparison, so the exported transition may be taken later than hybridlang takes it",
                        )
            except Unsupported as exc:
                raise refusal(FORMAT, j.span, f"the jump {text}", exc) from None
        try:
            comp.locations.append((mode.name, _bounded(conj_text(tuple(invariant)), prepared), " & ".join(flows)))
        except Unsupported as exc:
            raise refusal(FORMAT, mode.span, f"the invariant of {a.name}.{mode.name}", exc) from None
    return comp


def _bounded(invariant: str, prepared: Prepared) -> str:
    """A location's invariant with the range of every input: SpaceEx bounds an uncontrolled
    variable by the invariants (an ``any in [a, b]`` is one too: its value at the jump)."""
    bounds = [f"{i.name} >= {i.low} & {i.name} <= {i.high}" for i in prepared.inputs.values()]
    return " & ".join(([invariant] if invariant else []) + bounds)


def _initial_conditions(system: System, prepared: Prepared, modes: dict[str, str]) -> list[list[str]]:
    """The ``initial`` conditions of a combination of initial modes together (their mode tests
    decided in it), in disjunctive form: each alternative a list of comparisons (``[[]]``: no
    condition; ``[]``: the combination starts nowhere)."""
    alternatives: list[list[str]] = [[]]
    for c in system.initial_conditions:
        try:
            parts = dnf(fold_numbers(specialize(prepared(c.expr), modes, {}, fold_numbers=False)), system)
            alternatives = [a + [atom_text(x) for x in p] for a in alternatives for p in parts]
            if len(alternatives) > MAX_DISJUNCTS:
                raise Unsupported(f"more than {MAX_DISJUNCTS} alternatives (in disjunctive form)")
        except Unsupported as exc:
            raise refusal(FORMAT, c.span, "the initial set", exc) from None
    return alternatives


def _label_transitions(components: list[Component], prepared: Prepared) -> None:
    for comp in components:
        comp.transitions = [
            (s, d, label or prepared.names.add(f"{comp.id}_e{k}", key=f"\0label {comp.id} {k}"), g, asg, c)
            for k, (s, d, label, g, asg, c) in enumerate(comp.transitions)
        ]


def _forbidden(system: System, prepared: Prepared, options: ExportOptions, warn, product) -> list[tuple[str, str]]:
    """(property, its set as SpaceEx text: disjuncts joined by |)."""
    out = []
    if product is not None:
        product, comp_id = product
    for target in targets(system, prepared, options.properties, warn):
        try:
            mode_free = not any(n.op is Op.MODE for n in _nodes(system.inline(target.condition)))
            if product is None or mode_free:
                parts = [conj_text(c) or "true" for c in dnf(prepared(target.condition), system)]
            else:
                parts = []
                for loc in product.locations:
                    cond = specialize(prepared(target.condition), loc.names, {}, fold_numbers=False)
                    for c in dnf(cond, system):
                        parts.append(" & ".join([f"loc({comp_id})=={loc.name}"] + ([conj_text(c)] if conj_text(c) else [])))
        except Unsupported as exc:
            warn(target.span, f"property {target.name!r} left out: {exc}")
            continue
        if parts:
            out.append((target.name, " | ".join(parts)))
        else:
            warn(target.span, f"property {target.name!r}: its set is empty (nothing to look for)")
    return out


def _xml(system: System, prepared: Prepared, components: list[Component], state: list[str]) -> str:
    root = ET.Element("sspaceex", {"xmlns": NAMESPACE, "version": "0.2", "math": "SpaceEx"})
    constants = [prepared.names[c] for c in system.constants] if prepared.keep_constants else []
    inputs = [i.name for i in prepared.inputs.values()]
    for comp in components:
        el = ET.SubElement(root, "component", {"id": comp.id})
        _params(el, state, constants, [t[2] for t in comp.transitions], inputs)
        for k, (name, inv, flow) in enumerate(comp.locations):
            loc = ET.SubElement(el, "location", {"id": str(k + 1), "name": name})
            if inv:
                ET.SubElement(loc, "invariant").text = inv
            ET.SubElement(loc, "flow").text = flow or "true"
        for s, d, label, guard, assign, _comment in comp.transitions:
            tr = ET.SubElement(el, "transition", {"source": str(s + 1), "target": str(d + 1)})
            ET.SubElement(tr, "label").text = label
            if guard:
                ET.SubElement(tr, "guard").text = guard
            if assign:
                ET.SubElement(tr, "assignment").text = assign
    net = ET.SubElement(root, "component", {"id": "system"})
    _params(net, state, [], [t[2] for c in components for t in c.transitions], inputs)
    for comp in components:
        bind = ET.SubElement(net, "bind", {"component": comp.id, "as": comp.id})
        for n in dict.fromkeys(state + inputs + [t[2] for t in comp.transitions]):
            ET.SubElement(bind, "map", {"key": n}).text = n
    ET.indent(root)
    body = ET.tostring(root, encoding="unicode")
    comment = f"<!-- {system.name}: exported by hybridlang; SpaceEx transitions are may-transitions: see the .cfg -->"
    return f'<?xml version="1.0" encoding="UTF-8"?>\n{comment}\n{body}\n'


def _params(el: ET.Element, state: list[str], constants: list[str], labels: list[str], inputs: list[str]) -> None:
    for n in state:
        ET.SubElement(el, "param", {"name": n, "type": "real", "local": "false", "d1": "1", "d2": "1", "dynamics": "any"})
    for n in inputs:
        attrs = {"name": n, "type": "real", "local": "false", "d1": "1", "d2": "1", "dynamics": "any", "controlled": "false"}
        ET.SubElement(el, "param", attrs)
    for n in constants:
        ET.SubElement(el, "param", {"name": n, "type": "real", "local": "false", "d1": "1", "d2": "1", "dynamics": "const"})
    for n in dict.fromkeys(labels):  # a shared label once
        ET.SubElement(el, "param", {"name": n, "type": "label", "local": "false"})


def _cfg(system, prepared: Prepared, options: ExportOptions, components, initially: str, forbidden, state) -> str:
    lines = [f"# {system.name}: exported by hybridlang"]
    lines.append("# hybridlang's jumps are urgent, SpaceEx's transitions are not: each location's invariant holds")
    lines.append("# the closed negation of its outgoing guards where that is one comparison (see the warnings).")
    lines.append('system = "system"')
    lines.append(f'initially = "{initially}"')
    if forbidden:
        for name, _text in forbidden:
            lines.append(f"# forbidden includes {name}")
        lines.append(f'forbidden = "{" | ".join(t for _, t in forbidden)}"')
    lines.append("scenario = stc")
    lines.append('directions = "oct"')
    lines.append(f"sampling-time = {number(options.step)}")
    lines.append(f"time-horizon = {number(prepared.horizon)}")
    lines.append(f"iter-max = {options.max_jumps}")
    lines.append(f'output-variables = "{", ".join(state[:2])}"')
    lines.append('output-format = "GEN"')
    lines.append("rel-err = 1.0e-12")
    lines.append("abs-err = 1.0e-15")
    return "\n".join(lines) + "\n"
