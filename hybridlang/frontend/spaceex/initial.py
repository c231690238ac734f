"""The .cfg's sets: ``initially`` (each variable's box, the initial locations, and what is not a
bound as ``initial COND``) and ``forbidden`` (a property). Names are the flattened network's: a
variable's SpaceEx path (``osc.osci.y``), its hybridlang name (``osc_osci_y``), or the last part
of its path when that is unambiguous (``y``), as SpaceEx accepts; ``loc(A) == l`` tests the
location of automaton ``A``.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass, field
from fractions import Fraction

from ...errors import Span, SpecError
from . import expressions as ex
from .bounds import Interval, meet, propagate
from .cfg import Config
from .network import Automaton, Constant, Flat, Variable, mode_names
from .records import Box, Spec


def _lookup(items, text: str, span: Span | None, what: str):
    exact = [i for i in items if i.path == text or i.name == text]
    if exact:
        return exact[0]
    short = [i for i in items if i.path.rsplit(".", 1)[-1] == text]
    if len(short) == 1:
        return short[0]
    if len(short) > 1:
        options = ", ".join(i.path for i in short)
        raise SpecError.at(span, f"{text!r} is ambiguous: it could be {options}; write the whole name")
    raise SpecError.at(span, f"no {what} {text!r} in the system")


MAX_TRIED = 2000  # points of the grid over the initial box tried for the nominal start


class _Names:
    def __init__(self, flat: Flat, inputs: dict[str, Variable], what: str):
        self.flat = flat
        self.inputs = inputs
        self.what = what

    def entity(self, n: ex.Name) -> Variable | Constant:
        if n.primed:
            raise SpecError.at(n.span, f"a primed name cannot stand in {self.what}")
        found = _lookup([*self.flat.variables, *self.flat.constants], n.name, n.span, "variable or constant")
        if isinstance(found, Variable) and not found.controlled:
            raise SpecError.at(n.span, f"{found.path!r} is an input: it cannot stand in {self.what}")
        return found

    def automaton(self, e: ex.Expr) -> Automaton:
        if isinstance(e, ex.Call) and e.function == "loc" and not e.args:
            if len(self.flat.automata) != 1:
                raise SpecError.at(e.span, "loc() names the system's automaton when it has one; name it: loc(AUTOMATON)")
            return self.flat.automata[0]
        if not (isinstance(e, ex.Call) and e.function == "loc" and len(e.args) == 1 and isinstance(e.args[0], ex.Name)):
            raise SpecError.at(e.span, "expected loc(AUTOMATON)")
        arg = e.args[0]
        assert isinstance(arg, ex.Name)
        return _lookup(self.flat.automata, arg.name, arg.span, "automaton")

    def mode_test(self, c: ex.Expr) -> ex.ModeTest | None:
        """``loc(A) == l`` (either way round) as a mode test; None for other constraints."""
        if not isinstance(c, ex.Compare):
            return None
        sides = (c.left, c.right)
        calls = [s for s in sides if isinstance(s, ex.Call) and s.function == "loc"]
        if not calls:
            return None
        other = sides[1] if calls[0] is sides[0] else sides[0]
        if c.op != "==" or not isinstance(other, ex.Name):
            raise SpecError.at(c.span, "a location is tested as loc(AUTOMATON) == LOCATION")
        aut = self.automaton(calls[0])
        modes = mode_names(aut.base)
        names = {loc.name: modes[loc.id] for loc in aut.base.locations}
        if other.name not in names:
            raise SpecError.at(
                other.span, f"automaton {aut.path!r} has no location {other.name!r} (locations: {', '.join(names)})"
            )
        return ex.ModeTest(aut.name, names[other.name], c.span)

    def condition(self, e: ex.Expr) -> ex.Expr:
        """``e`` with hybridlang's names and mode tests."""
        test = self.mode_test(e)
        if test is not None:
            return test
        if isinstance(e, ex.And):
            return ex.And(tuple(self.condition(a) for a in e.args), e.span)
        if isinstance(e, ex.Or):
            return ex.Or(tuple(self.condition(a) for a in e.args), e.span)
        ex.check_shape(e, self.what, condition=True, cfg=True)
        return ex.rebuild(e, lambda n: ex.Name(self.entity(n).name, n.span))


@dataclass
class Initial:
    modes: dict[str, set[str]] = field(default_factory=dict)  # automaton -> its initial locations
    boxes: dict[str, Box] = field(default_factory=dict)
    conditions: list[ex.Expr] = field(default_factory=list)
    span: Span | None = None
    alternatives: list[dict[str, Interval]] = field(default_factory=list)  # each alternative's own bounds

    def choose_nominals(self, spec: Spec) -> None:
        """Each box's nominal value: its middle, or, when the 'initial' conditions exclude the
        middle, the first point of a grid over the box that they admit."""
        boxes = dict(self.boxes)
        names = sorted({n.name for c in self.conditions for n in ex.names(c) if n.name in boxes})
        if not names:
            return
        combos = [dict(zip(self.modes, c)) for c in itertools.product(*(sorted(m) for m in self.modes.values()))]
        for point in self._candidates(names):
            values = {n: float(b.nominal) for n, b in boxes.items()} | {n: float(v) for n, v in point.items()}
            if any(all(_holds(c, values, modes) for c in self.conditions) for modes in combos):
                for n, v in point.items():
                    boxes[n].nominal = v
                return
        raise SpecError.at(
            self.span,
            f"no point of a grid over the initial box satisfies the conditions of initially ({MAX_TRIED} tried): "
            "hybridlang's nominal start must; the set may be empty or thin",
        )

    def _candidates(self, names: list[str]):
        """Points to try for the nominal start: the middle of each alternative's own box (in
        its bounded names), then a grid over the hull box."""
        boxes = self.boxes
        for bounds in self.alternatives:
            point = {}
            for n in names:
                i = bounds.get(n)
                low, high = (i.low, i.high) if i is not None else (None, None)
                point[n] = (low + high) / 2 if low is not None and high is not None and low <= high else boxes[n].nominal
            yield point
        steps = [Fraction(k, 4) for k in (2, 1, 3, 0, 4)]
        for choice in itertools.islice(itertools.product(steps, repeat=len(names)), MAX_TRIED):
            yield {n: boxes[n].low + (boxes[n].high - boxes[n].low) * s for n, s in zip(names, choice)}


def _value(e: ex.Expr, values: dict[str, float]) -> float:
    if isinstance(e, ex.Num):
        return float(e.value)
    if isinstance(e, ex.Name):
        return values.get(e.name, math.nan)
    if isinstance(e, ex.Neg):
        return -_value(e.arg, values)
    if isinstance(e, ex.Binary):
        a, b = _value(e.left, values), _value(e.right, values)
        try:
            if e.op == "+":
                return a + b
            if e.op == "-":
                return a - b
            if e.op == "*":
                return a * b
            if e.op == "/":
                return a / b
            result = a**b
        except (ZeroDivisionError, OverflowError, ValueError):
            return math.nan
        return result if isinstance(result, float) else math.nan  # a negative base to a fractional power
    if isinstance(e, ex.Call):
        f = {"sin": math.sin, "cos": math.cos, "tan": math.tan, "exp": math.exp, "log": math.log, "sqrt": math.sqrt}[e.function]
        try:
            return f(_value(e.args[0], values))
        except (ValueError, OverflowError):
            return math.nan
    return math.nan


def _holds(e: ex.Expr, values: dict[str, float], modes: dict[str, str]) -> bool:
    if isinstance(e, ex.And):
        return all(_holds(a, values, modes) for a in e.args)
    if isinstance(e, ex.Or):
        return any(_holds(a, values, modes) for a in e.args)
    if isinstance(e, ex.Bool):
        return e.value
    if isinstance(e, ex.ModeTest):
        return modes.get(e.automaton) == e.mode
    if isinstance(e, ex.Compare):
        a, b = _value(e.left, values), _value(e.right, values)
        return {"==": a == b, "<=": a <= b, ">=": a >= b, "<": a < b, ">": a > b}.get(e.op, False)
    return False


@dataclass
class _Alternative:
    """One disjunct of initially: its locations, bounds and other constraints (hybridlang names)."""

    locations: dict[str, str]
    bounds: dict[str, Interval]
    others: list[ex.Expr]
    constraints: list[ex.Expr]  # all but the location tests, bounds included
    span: Span | None


def read_initially(flat: Flat, cfg: Config | None, inputs: dict[str, Variable]) -> Initial:
    """The initial set: in disjunctive form, its alternatives must share their constraints (and
    differ only in their locations, in every combination), or share their locations (the set is
    then the hull box cut by the disjunction of the alternatives, exactly)."""
    init = Initial()
    expr = cfg.expression("initially") if cfg is not None else None
    if expr is None or cfg is None:
        return init
    init.span = span = cfg.values["initially"].span
    names = _Names(flat, inputs, "the initial set")
    disjuncts = _dnf(expr)
    if disjuncts is None:
        raise SpecError.at(init.span, f"initially has more than {MAX_ALTERNATIVES} alternatives in disjunctive form")
    alternatives = [a for a in (_alternative(flat, names, d, init.span) for d in disjuncts) if a is not None]
    if not alternatives:
        raise SpecError.at(
            init.span, "the initial set is empty: every alternative of initially tests two locations of one automaton"
        )
    shared = [sorted(map(_key, a.constraints), key=repr) for a in alternatives]
    if len(alternatives) == 1 or (all(s == shared[0] for s in shared) and _is_product(alternatives)):
        init.modes = _location_product(alternatives, init.span)
        first = alternatives[0]
        init.boxes = _boxes([propagate(first.others, first.bounds)], init.span)
        init.conditions = first.others
        return init
    init.boxes = _boxes([propagate(a.others, a.bounds) for a in alternatives], init.span)
    init.alternatives = [propagate(a.others, a.bounds) for a in alternatives]
    if all(a.locations == alternatives[0].locations for a in alternatives):  # one set, cut by the disjunction
        init.modes = {a: {m} for a, m in alternatives[0].locations.items()}
        init.conditions = [ex.Or(tuple(_conjunction(a.constraints, a.span or span) for a in alternatives), span)]
        return init
    # alternatives that differ both in locations and in sets: each its locations' mode tests and
    # its constraints (hybridlang's initial conditions test initial modes); an automaton an
    # alternative does not name may start there in any location, as in SpaceEx
    named = sorted({aut for a in alternatives for aut in a.locations})
    every = {aut.name: set(mode_names(aut.base).values()) for aut in flat.automata}
    init.modes = {
        aut: every[aut] if any(aut not in a.locations for a in alternatives) else {a.locations[aut] for a in alternatives}
        for aut in named
    }
    init.conditions = [
        ex.Or(
            tuple(
                _conjunction(
                    [ex.ModeTest(aut, m, a.span or span) for aut, m in sorted(a.locations.items())] + a.constraints,
                    a.span or span,
                )
                for a in alternatives
            ),
            span,
        )
    ]
    return init


def _conjunction(parts: list[ex.Expr], span: Span) -> ex.Expr:
    return ex.And(tuple(parts), span) if parts else ex.Bool(True, span)


def _alternative(flat: Flat, names: _Names, constraints: list[ex.Expr], span: Span | None) -> _Alternative | None:
    """A disjunct of initially, read; None when it is empty (two locations of one automaton)."""
    alt = _Alternative({}, {}, [], [], constraints[0].span if constraints else span)
    for c in constraints:
        test = names.mode_test(c)
        if test is not None:
            if alt.locations.setdefault(test.automaton, test.mode) != test.mode:
                return None
            continue
        bound = ex.bound(c)
        if bound is not None and _is_input(flat, bound[0]):
            continue  # a bound on an input's value at time 0 says nothing about a function of time
        renamed = names.condition(c)
        alt.constraints.append(renamed)
        bound = ex.bound(renamed)
        if bound is None:
            alt.others.append(renamed)
            continue
        name, low, high = bound
        meet(alt.bounds, name, Interval(low, high))
    return alt


def _boxes(found: list[dict[str, Interval]], span: Span | None) -> dict[str, Box]:
    """The hull of the alternatives' boxes: the variables bounded on both sides in every one."""
    out: dict[str, Box] = {}
    for name in set.intersection(*(set(f) for f in found)):
        intervals = [f[name] for f in found]
        if any(i.low is None or i.high is None for i in intervals):
            continue
        for i in intervals:
            assert i.low is not None and i.high is not None
            if i.low > i.high:
                raise SpecError.at(span, f"the initial set is empty: {name} >= {i.low} and {name} <= {i.high}")
        low = min(i.low for i in intervals if i.low is not None)
        high = max(i.high for i in intervals if i.high is not None)
        out[name] = Box(low, high, (low + high) / 2)
    return out


MAX_ALTERNATIVES = 64  # disjuncts of initially


def _location_product(alternatives: list[_Alternative], span: Span | None) -> dict[str, set[str]]:
    """The initial locations per automaton, when the alternatives' combinations of locations are
    every combination of each automaton's locations among them (``_is_product``)."""
    combinations = {tuple(sorted(a.locations.items())) for a in alternatives}
    automata = sorted({a for combo in combinations for a, _ in combo})
    return {a: {m for combo in combinations for b, m in combo if b == a} for a in automata}


def _is_product(alternatives: list[_Alternative]) -> bool:
    """Whether the alternatives' combinations of locations are every combination of each
    automaton's locations among them (hybridlang then starts in any combination of the initial
    modes with no mode test; else each alternative's mode tests go into the condition)."""
    combinations = {tuple(sorted(a.locations.items())) for a in alternatives}
    automata = sorted({a for combo in combinations for a, _ in combo})
    modes = {a: {m for combo in combinations for b, m in combo if b == a} for a in automata}
    full = {tuple(zip(automata, choice)) for choice in itertools.product(*(sorted(modes[a]) for a in automata))}
    return all(len(combo) == len(automata) for combo in combinations) and combinations == full


def _dnf(e: ex.Expr) -> list[list[ex.Expr]] | None:
    """``e`` as alternatives of conjunctions (None: more than ``MAX_ALTERNATIVES``)."""
    if isinstance(e, ex.Bool):
        return [[]] if e.value else []
    if isinstance(e, ex.Or):
        out: list[list[ex.Expr]] = []
        for a in e.args:
            part = _dnf(a)
            if part is None:
                return None
            out += part
        return out if len(out) <= MAX_ALTERNATIVES else None
    if isinstance(e, ex.And):
        acc: list[list[ex.Expr]] = [[]]
        for a in e.args:
            part = _dnf(a)
            if part is None:
                return None
            acc = [x + y for x in acc for y in part]
            if len(acc) > MAX_ALTERNATIVES:
                return None
        return acc
    return [[e]]


def _key(e: object) -> object:
    """An expression without its places (two constraints written alike have the same key)."""
    if dataclasses.is_dataclass(e) and not isinstance(e, type):
        return (type(e).__name__, *(_key(getattr(e, f.name)) for f in dataclasses.fields(e) if f.name != "span"))
    if isinstance(e, tuple):
        return tuple(_key(x) for x in e)
    return e


def _is_input(flat: Flat, text: str) -> bool:
    try:
        found = _lookup([*flat.variables, *flat.constants], text, None, "")
    except SpecError:
        return False
    return isinstance(found, Variable) and not found.controlled


def read_forbidden(flat: Flat, cfg: Config, inputs: dict[str, Variable]) -> ex.Expr | None:
    expr = cfg.expression("forbidden")
    if expr is None:
        return None
    return _Names(flat, inputs, "the forbidden set").condition(expr)
