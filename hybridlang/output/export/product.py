"""The product automaton of a network, for the formats that have no networks (Flow*, dReach, and
SpaceEx where a guard reads another automaton's mode).

Its locations are the mode vectors the jump graph reaches from the initial one (``ir.modes``),
each specialised (mode tests decided); its jumps are the moves of ``ir.modes``, so a joint move on
a shared label is one product jump (guards conjoined, resets united). A vector whose first jump in priority order has the guard
``true`` is left at the instant it is entered (hybridlang's jumps are urgent): it is not a
location; a jump into it goes on at once along that jump, the resets composed. Every location's
invariant is strengthened by the closed negation of each outgoing guard where that is one
comparison (``common.urgency``); the others are named in ``warnings``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ...errors import Span
from ...ir.modes import ModeGraph, ModeJump, Modes, SpecialJump, specialise
from ...ir.nodes import Expr, Op, System, num, transform
from .common import Conjunction, Names, Prepared, Unsupported, conjunction_only, dnf, fold_numbers, refusal, urgency

MAX_LOCATIONS = 2000


@dataclass(frozen=True)
class ProductJump:
    source: int
    target: int
    guard: Conjunction  # one disjunct of the guard (a disjunctive guard is several jumps)
    resets: dict[str, Expr]  # target variable name -> new value (the others keep theirs)
    span: Span  # the IR jump (the first of a chain through instantaneous vectors)
    text: str  # "A.M -> A.N" for comments


@dataclass(frozen=True)
class Location:
    name: str
    modes: Modes
    names: dict[str, str]  # automaton -> mode
    flows: dict[str, Expr]  # every state variable (target names) -> its derivative
    invariant: Conjunction  # the spec's invariants and the urgency strengthening
    span: Span


@dataclass(frozen=True)
class Product:
    locations: tuple[Location, ...]
    jumps: tuple[ProductJump, ...]
    initial: int
    initial_resets: dict[str, Expr]  # constants an instantaneous initial vector assigns
    warnings: tuple[tuple[Span, str], ...]
    initials: tuple[int, ...] = (0,)  # every initial location (one per combination of initial modes), ``initial`` first
    # per initial vector, its modes and the initial location it settles in (its initial conditions are its own)
    origins: tuple[tuple[dict[str, str], int], ...] = ()


def location_name(names: dict[str, str]) -> str:
    return "__".join(names.values())


def build_product(system: System, prepared: Prepared, reserved: set[str], format_name: str) -> Product:
    graph = ModeGraph(system)
    loc_names = Names(reserved | set(prepared.names.taken))
    specs: dict[Modes, object] = {}
    warnings: list[tuple[Span, str]] = []

    def spec(modes: Modes):
        if modes not in specs:
            if len(specs) >= MAX_LOCATIONS:
                raise refusal(
                    format_name,
                    system.automata[0].span,
                    "the product",
                    Unsupported(f"more than {MAX_LOCATIONS} mode combinations"),
                )
            specs[modes] = specialise(graph, modes, {}, fold_numbers=False, inline=prepared)
        return specs[modes]

    def first_true(modes: Modes) -> SpecialJump | None:
        """The first jump whose guard is ``true`` here (the vector is left as soon as entered);
        the jumps before it in priority order are taken to be disabled at that instant."""
        for k, j in enumerate(spec(modes).jumps):
            if j.guard.op is Op.BOOL and j.guard.payload and not j.leaving.jump.may:  # (a may-jump need not be taken)
                if k:
                    warnings.append(
                        (
                            j.leaving.jump.guard.span,
                            f"{graph.vector(modes).text} is left at once by this jump: the {k} jump(s) before it are taken to be disabled then",
                        )
                    )
                return j
        return None

    def resets_of(j: SpecialJump) -> dict[str, Expr]:
        return {prepared.names[v]: fold_numbers(e) for v, e in j.resets}

    def settle(modes: Modes, resets: dict[str, Expr], span: Span) -> tuple[Modes, dict[str, Expr]]:
        """Follow the instantaneous vectors from ``modes``, composing the resets."""
        seen = {modes}
        while (j := first_true(modes)) is not None:
            after = {v: substitute(e, resets) for v, e in resets_of(j).items()}
            resets = {**resets, **after}
            modes = graph.successor(modes, j.leaving)
            if modes in seen:
                raise refusal(
                    format_name, span, "jumps whose guards are true", Unsupported("a cycle of jumps taken in one instant")
                )
            seen.add(modes)
        return modes, resets

    starts = []
    settled: list[tuple[dict[str, str], Modes]] = []
    for vector in graph.initial_vectors():
        start, initial_resets = settle(vector.modes, {}, system.automata[0].span)
        settled.append((vector.names, start))
        if any(e.op is not Op.NUM for e in initial_resets.values()):
            raise refusal(format_name, system.automata[0].span, "the initial modes", Unsupported("resets of the state at time 0"))
        if initial_resets and len(graph.initial_vectors()) > 1:
            raise refusal(
                format_name,
                system.automata[0].span,
                "the initial modes",
                Unsupported("several initial modes, one of them left at once by a jump that resets the state"),
            )
        if start not in starts:
            starts.append(start)
    initial_resets = settle(graph.initial().modes, {}, system.automata[0].span)[1]
    index: dict[Modes, int] = {start: k for k, start in enumerate(starts)}
    order = list(starts)
    jumps: list[ProductJump] = []
    urgent: dict[int, list[Expr]] = {}
    todo = list(starts)
    while todo:
        modes = todo.pop(0)
        k = index[modes]
        sp = spec(modes)
        for j in sp.jumps:
            ir_jump = j.leaving.jump
            text = _move_text(j.leaving)
            where = f"the guard of {text}"
            try:
                parts = dnf(j.guard, system)
            except Unsupported as exc:
                raise refusal(format_name, ir_jump.guard.span, where, exc) from None
            target, resets = settle(graph.successor(modes, j.leaving), resets_of(j), ir_jump.span)
            if target not in index:
                index[target] = len(order)
                order.append(target)
                todo.append(target)
            for conj in parts:
                jumps.append(ProductJump(k, index[target], conj, resets, ir_jump.span, text))
                if ir_jump.may:  # a may-jump is the format's own kind of jump: nothing to strengthen
                    continue
                strengthen = urgency(conj)
                if strengthen is not None:
                    urgent.setdefault(k, []).append(strengthen)
                else:
                    warnings.append(
                        (
                            ir_jump.guard.span,
                            f"{text} in {location_name(graph.vector(modes).names)}: the negation of its guard is not one"
                            " comparison, so the exported jump may be taken later than hybridlang takes it",
                        )
                    )
    locations = [
        _location(system, prepared, graph, m, spec(m), urgent.get(i, []), loc_names, format_name) for i, m in enumerate(order)
    ]
    unique = list({(w[0].start, w[1]): w for w in warnings}.values())
    origins = tuple((names, index[start]) for names, start in settled)
    return Product(tuple(locations), tuple(jumps), 0, initial_resets, tuple(unique), tuple(range(len(starts))), origins)


def _move_text(move: ModeJump) -> str:
    """``A.M -> A.N`` for comments; a joint move on a shared label: its parts, and the label."""
    text = " & ".join(f"{p.jump.automaton}.{p.jump.source} -> {p.jump.automaton}.{p.jump.target}" for p in move.parts)
    return f"{text} on {move.label}" if move.joint else text


def _location(
    system: System, prepared: Prepared, graph: ModeGraph, modes: Modes, sp, urgent: list[Expr], loc_names: Names, format_name: str
) -> Location:
    vector = graph.vector(modes)
    flows: dict[str, Expr] = {}
    for v in system.variables:
        flows[prepared.names[v.name]] = fold_numbers(sp.flows.get(v.name, num(0)))
    for p in prepared.ranged:
        flows[prepared.names[p.name]] = num(0)
    if prepared.clock:
        flows[prepared.clock] = num(1)
    conditions = [inv for a, m in zip(system.automata, modes) for inv in a.modes[m].invariants]
    invariant: list[Expr] = []
    for cond, special in zip(conditions, sp.invariants):
        try:
            invariant += conjunction_only(special.expr, system, "an invariant")
        except Unsupported as exc:
            raise refusal(format_name, cond.span, f"the invariant of {vector.text}", exc) from None
    invariant += [u for u in urgent if u not in invariant]
    mode = system.automata[0].modes[modes[0]]
    return Location(loc_names.add(location_name(vector.names)), modes, vector.names, flows, tuple(invariant), mode.span)


def substitute(e: Expr, values: dict[str, Expr]) -> Expr:
    """``e`` with each variable named in ``values`` replaced by its value."""

    def leaf(node: Expr) -> Expr | None:
        if node.op is Op.VAR and node.payload in values:
            return values[str(node.payload)]
        return None

    return transform(e, leaf)


Warn = Callable[[Span, str], None]
