"""AST -> IR: the entry point, and the parts of the System outside the automata (constants,
parameters, variables and their initial sets, the horizon, properties, scenarios, invariants).

Every error found is collected (``Diagnostics``) so a user sees all problems of a spec at once;
the IR is built only from a spec with none. The stages: ``names`` (declarations), ``expressions``
(typing, lets), ``automata`` (modes, flows, jumps), this module (the rest, in this order).
"""

from __future__ import annotations

import math

from ...ir import nodes as ir
from ...ir.nodes import Op, Type
from .. import ast
from ..ast import has_temporal
from ..loader import Loaded
from ..vectors import scalarize
from .entry import Entry, observe
from .initial import InitialConditions
from .names import Context, Declarations, SymbolKind, span, suggest
from .units import declared_units, unit_warnings


class Compiler(InitialConditions):
    """One spec's compilation: ``compile`` returns the System or raises every error at once."""

    # ------------------------------------------------------------ entry point

    def compile(self) -> ir.System:
        for file in self.loaded.files:
            self.diag.items.extend(file.module.problems)
        decls = self.loaded.declarations
        name = self._system_name()
        self._declare(decls)
        constants = self._constants(decls)
        parameters = self._parameters(decls)
        inputs = self._inputs(decls)
        variables = self._variables(decls)
        self._lets()
        automata, flow_owner = self._automata(variables)
        horizon = self._horizon(decls)
        found = self._properties(decls, horizon, automata)
        if any(isinstance(p, Entry) for p in found):
            automata, variables, found = self._observe_entries(found, automata, variables)
        properties = tuple(p for p in found if isinstance(p, ir.Property))
        assert len(properties) == len(found)
        initial_conditions = self._initial_conditions(decls, variables, parameters, automata)
        inputs.update(self.hidden_inputs)
        scenarios = self._scenarios(decls)
        invariants = self._invariant_decls(decls)
        picture, colours = self._picture(decls, automata)
        self.diag.raise_if_any()
        lets = {n: ir.Let(n, self._let_expr(n), self.symbols[n].span) for n in self.let_order}
        units = declared_units(decls)
        warnings = unit_warnings(
            decls,
            {
                "automata": {a.name: a for a in automata},
                "lets": {n: let.expr for n, let in lets.items()},
                "properties": properties,
            },
            units,
        )
        return ir.System(
            name=name,
            horizon=horizon,
            constants=constants,
            parameters=parameters,
            variables=variables,
            lets=lets,
            automata=automata,
            properties=properties,
            scenarios=scenarios,
            invariants=invariants,
            flow_owner=flow_owner,
            files=tuple(str(f.path) for f in self.loaded.files),
            units=units,
            warnings=tuple(warnings),
            picture=picture,
            colours=colours,
            inputs=inputs,
            initial_conditions=initial_conditions,
        )

    def _let_expr(self, name: str) -> ir.Expr:
        expr = self.let_exprs[name]
        assert expr is not None, f"let {name!r} is in let_order but unresolved"
        return expr

    # ------------------------------------------------------------ constants, parameters, variables

    def _constants(self, decls: Declarations) -> dict[str, ir.Constant]:
        out: dict[str, ir.Constant] = {}
        for decl, _ in decls:
            if not isinstance(decl, ast.Const) or self.symbols.get(decl.name.name, None) is None:
                continue
            if self.symbols[decl.name.name].decl is not decl:
                continue
            value = self._constant_value(decl.value, f"constant {decl.name.name!r}")
            if value is not None:
                out[decl.name.name] = ir.Constant(decl.name.name, value, decl.span)
                self.const_values[decl.name.name] = value.value
            else:
                self.const_values[decl.name.name] = math.nan
            self.const_order.append(decl.name.name)
        return out

    def _nominal(self, decl: ast.Param | ast.Var, what: str) -> tuple[ir.Value | None, ir.Interval | None]:
        rng = self._interval(decl.range, what)
        if decl.value is not None:
            nominal = self._constant_value(decl.value, f"the value of {what}")
            if nominal is not None and rng is not None and not (rng.low.value <= nominal.value <= rng.high.value):
                self.diag.error(
                    span(decl.value),
                    f"the value {nominal.value:g} of {what} is outside its range [{rng.low.value:g}, {rng.high.value:g}]",
                )
            return nominal, rng
        if rng is None:
            return None, None
        mid = ir.apply(Op.DIV, ir.apply(Op.ADD, rng.low.expr, rng.high.expr), ir.num(2))
        return ir.Value(mid, (rng.low.value + rng.high.value) / 2), rng

    def _inputs(self, decls: Declarations) -> dict[str, ir.Input]:
        out: dict[str, ir.Input] = {}
        for decl, _ in decls:
            if isinstance(decl, ast.Input) and self.symbols[decl.name.name].decl is decl:
                rng = self._interval(decl.range, f"input {decl.name.name!r}")
                if rng is not None:
                    out[decl.name.name] = ir.Input(decl.name.name, rng, decl.span)
        return out

    def _parameters(self, decls: Declarations) -> dict[str, ir.Parameter]:
        out: dict[str, ir.Parameter] = {}
        for decl, _ in decls:
            if isinstance(decl, ast.Param) and self.symbols[decl.name.name].decl is decl:
                nominal, rng = self._nominal(decl, f"parameter {decl.name.name!r}")
                if nominal is not None:
                    out[decl.name.name] = ir.Parameter(decl.name.name, nominal, rng, decl.span)
        return out

    def _variables(self, decls: Declarations) -> tuple[ir.Variable, ...]:
        found: list[tuple[ast.Var, str | None]] = []
        for decl, _ in decls:
            if isinstance(decl, ast.Var):
                found.append((decl, None))
            elif isinstance(decl, ast.Automaton):
                found.extend((v, decl.name.name) for v in decl.variables)
        out: list[ir.Variable] = []
        for var, owner in found:
            if self.symbols[var.name.name].decl is not var:
                continue
            if var.value is None and var.range is None:
                self.diag.error(var.span, f"variable {var.name.name!r} needs an initial value ('= VALUE') or set ('in [LO, HI]')")
                continue
            nominal, rng = self._nominal(var, f"variable {var.name.name!r}")
            if nominal is not None:
                out.append(ir.Variable(var.name.name, len(out), owner, nominal, rng, var.span))
        return tuple(out)

    # ------------------------------------------------------------ the rest

    def _picture(self, decls: Declarations, automata) -> tuple[tuple[ir.Drawn, ...], dict[tuple[str, str], str]]:
        """The reference geometry and the mode colours of ``picture`` blocks (constant
        coordinates; colours that matplotlib knows, of modes that exist)."""
        drawn: list[ir.Drawn] = []
        colours: dict[tuple[str, str], str] = {}
        modes = {a.name: a.mode_names for a in automata}
        for decl, _ in decls:
            if not isinstance(decl, ast.Picture):
                continue
            for item in decl.items:
                if isinstance(item.name, ast.ModeRef):  # colour A.M: "..."
                    ref, colour = item.name, item.values[0]
                    automaton, mode = ref.automaton.name, ref.mode.name
                    if automaton not in modes:
                        self.diag.error(ref.automaton.span, f"unknown automaton {automaton!r}")
                    elif mode not in modes[automaton]:
                        self.diag.error(ref.mode.span, f"automaton {automaton!r} has no mode {mode!r}")
                    elif not _is_colour(colour):
                        self.diag.error(
                            item.span, f"{colour!r} is not a colour (a name such as 'tab:orange' or 'navy', or '#rrggbb')"
                        )
                    else:
                        colours[(automaton, mode)] = colour
                    continue
                name = item.name.name
                what = f"{item.kind} {name!r}"
                if item.kind == "box":
                    x, y = item.values
                    pairs = [(x.low, y.low), (x.high, y.high)]
                else:
                    pairs = list(item.values)
                points = []
                for px, py in pairs:
                    vx, vy = (
                        self._constant_value(px, f"a coordinate of {what}"),
                        self._constant_value(py, f"a coordinate of {what}"),
                    )
                    if vx is not None and vy is not None:
                        points.append((vx.value, vy.value))
                if len(points) == len(pairs):
                    if item.kind == "box" and not (points[0][0] <= points[1][0] and points[0][1] <= points[1][1]):
                        self.diag.error(item.span, f"{what}: each range must be [low, high]")
                        continue
                    drawn.append(ir.Drawn(item.kind, name, tuple(points), item.span))
        return tuple(drawn), colours

    def _horizon(self, decls: Declarations) -> ir.Value | None:
        for decl, _ in decls:
            if isinstance(decl, ast.Horizon):
                value = self._constant_value(decl.value, "the horizon")
                if value is not None and value.value <= 0:
                    self.diag.error(span(decl.value), f"the horizon must be positive (it is {value.value:g})")
                    return None
                return value
        return None

    def _observe_entries(
        self, properties: tuple[ir.Property | Entry, ...], automata: tuple[ir.Automaton, ...], variables: tuple[ir.Variable, ...]
    ) -> tuple[tuple[ir.Automaton, ...], tuple[ir.Variable, ...], tuple[ir.Property | Entry, ...]]:
        """The observers of the ``after entering`` properties (compiler/entry.py), each property
        in its place."""
        entries = [p for p in properties if isinstance(p, Entry)]
        taken = set(self.symbols) | {a.name for a in automata} | {v.name for v in variables}
        observed = observe(entries, list(automata), list(variables), taken)
        compiled = iter(observed.properties)
        in_place = tuple(next(compiled) if isinstance(p, Entry) else p for p in properties)
        return tuple(observed.automata), tuple(observed.variables), in_place

    def _entry(
        self, decl: ast.Property, expr: ir.Expr, within: ir.Value | None, automata: tuple[ir.Automaton, ...]
    ) -> Entry | None:
        """``... after entering A.M``: checked here, compiled to observers once the system is whole."""
        assert decl.entry is not None
        ref = decl.entry
        found = [a for a in automata if a.name == ref.automaton.name]
        if not found:
            self.diag.error(
                ref.automaton.span, f"no automaton {ref.automaton.name!r} (automata: {', '.join(a.name for a in automata)})"
            )
            return None
        automaton = found[0]
        if ref.mode.name not in automaton.mode_names:
            self.diag.error(
                ref.mode.span,
                f"automaton {automaton.name!r} has no mode {ref.mode.name!r} (modes: {', '.join(automaton.mode_names)})",
            )
            return None
        starts = set(automaton.initials or (automaton.initial,))
        if ref.mode.name in starts and len(starts) > 1:
            self.diag.error(
                ref.span,
                f"{automaton.name}.{ref.mode.name} is one of several initial modes of {automaton.name}: whether a run "
                "starts by entering it depends on the run (not supported)",
            )
            return None
        if decl.window_start is not None:
            self.diag.error(ref.span, "a window and 'after entering' together: give 'within T', the time after each entry")
            return None
        kind = ir.PropertyKind(decl.kind)
        if kind is ir.PropertyKind.EVENTUALLY and within is None:
            self.diag.error(ref.span, "'eventually ... after entering' needs 'within T': the time P has after each entry")
            return None
        return Entry(decl.name.name, kind, automaton.name, ref.mode.name, expr, within, span(decl.condition), decl.span)

    def _properties(
        self, decls: Declarations, horizon: ir.Value | None, automata: tuple[ir.Automaton, ...] = ()
    ) -> tuple[ir.Property | Entry, ...]:
        out: list[ir.Property | Entry] = []
        for decl, _ in decls:
            if not isinstance(decl, ast.Property):
                continue
            if decl.entry is not None and (decl.kind == "stl" or has_temporal(decl.condition)):
                self.diag.error(
                    decl.entry.span, "a temporal formula cannot be 'after entering' a mode (give the formula's own windows)"
                )
                continue
            if decl.kind == "stl" or has_temporal(decl.condition):
                formula_property = self._formula_property(decl, horizon)
                if formula_property is not None:
                    out.append(formula_property)
                continue
            expr = self.expr(decl.condition, Context(f"property {decl.name.name!r}"), Type.BOOL)
            if expr is not None and self._reads_an_input(expr):
                self.diag.error(
                    span(decl.condition),
                    f"property {decl.name.name!r} reads an input through a let (a property is about the state, not the environment)",
                )
                expr = None
            within = None
            if decl.within is not None:
                within = self._constant_value(decl.within, f"the bound of property {decl.name.name!r}")
                if within is not None and within.value < 0:
                    self.diag.error(span(decl.within), "the time bound of a property cannot be negative")
            window = None
            if decl.window_start is not None:
                start = self._constant_value(decl.window_start, f"the start of the window of property {decl.name.name!r}")
                if start is not None and within is not None and not 0 <= start.value <= within.value:
                    self.diag.error(
                        span(decl.window_start), f"the window [{start.value:g}, {within.value:g}] must have 0 <= start <= end"
                    )
                    start = None
                if start is None or within is None:
                    expr = None
                else:
                    window = (start, within)
            if expr is not None and decl.entry is not None:
                entry = self._entry(decl, expr, within, automata)
                if entry is not None:
                    out.append(entry)
                continue
            if expr is not None:
                kind = ir.PropertyKind(decl.kind)
                if window is not None:
                    expr = _in_window(kind, expr, window[0].expr, window[1].expr)
                out.append(ir.Property(decl.name.name, kind, ir.Condition(expr, span(decl.condition)), within, decl.span, window))
        return tuple(out)

    def _scenarios(self, decls: Declarations) -> dict[str, ir.Scenario]:
        out: dict[str, ir.Scenario] = {}
        for decl, _ in decls:
            if not isinstance(decl, ast.Scenario) or decl.name.name in out:
                continue
            values: dict[str, ir.Value] = {}
            for a in decl.assignments:
                sym = self.symbols.get(a.name.name)
                if sym is None or sym.kind not in (SymbolKind.VAR, SymbolKind.PARAM):
                    kind = f"{sym.kind.value} " if sym else ""
                    settable = [n for n, s in self.symbols.items() if s.kind in (SymbolKind.VAR, SymbolKind.PARAM)]
                    hint = suggest(a.name.name, settable) if sym is None else ""
                    self.diag.error(
                        a.name.span, f"a scenario sets variables and parameters; {kind}{a.name.name!r} is neither{hint}"
                    )
                    continue
                if a.name.name in values:
                    self.diag.error(a.name.span, f"{a.name.name!r} is set twice in scenario {decl.name.name!r}")
                    continue
                value = self._constant_value(a.value, f"{a.name.name!r} in scenario {decl.name.name!r}")
                if value is not None:
                    values[a.name.name] = value
            out[decl.name.name] = ir.Scenario(decl.name.name, values, decl.span)
        return out

    def _invariant_decls(self, decls: Declarations) -> tuple[tuple[str, ir.Condition], ...]:
        out = []
        for decl, _ in decls:
            if isinstance(decl, ast.InvariantDecl):
                expr = self.expr(decl.condition, Context(f"invariant {decl.name.name!r}"), Type.BOOL)
                if expr is not None:
                    out.append((decl.name.name, ir.Condition(expr, span(decl.condition))))
        return tuple(out)


def _in_window(kind: ir.PropertyKind, p: ir.Expr, start: ir.Expr, end: ir.Expr) -> ir.Expr:
    """A property over [start, end] as one up to ``end``: ``always P`` must hold at every instant
    of the window, ``eventually P`` at some instant of it, ``reachable P`` be reached inside it."""
    after = ir.apply(Op.GE, ir.TIME, start)
    if kind is ir.PropertyKind.ALWAYS:
        return ir.apply(Op.IMPLIES, ir.apply(Op.AND, after, ir.apply(Op.LE, ir.TIME, end)), p)
    if kind is ir.PropertyKind.EVENTUALLY:
        return ir.apply(Op.AND, after, p)
    return ir.apply(Op.AND, ir.apply(Op.AND, after, ir.apply(Op.LE, ir.TIME, end)), p)


def compile_loaded(loaded: Loaded) -> ir.System:
    """The System of a loaded spec: its vectors written as their entries (frontend/vectors),
    then compiled."""
    return Compiler(scalarize(loaded)).compile()


__all__ = ["Compiler", "compile_loaded"]


def _is_colour(text: str) -> bool:
    """Whether the plots can draw in this colour (matplotlib is imported only for a spec that
    names colours)."""
    from matplotlib.colors import is_color_like

    return bool(is_color_like(text))
