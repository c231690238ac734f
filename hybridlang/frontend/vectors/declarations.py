"""Declarations with vectors -> declarations of scalars: ``var x[3] = [1, 0, 0] in [...]`` is
``var x[1] = 1 in [...]`` and so on, ``x' = A * x`` one flow per entry, every other expression
expanded to a number or a condition (frontend/vectors/expand.py).

The output is AST the compiler reads as if the user had written every entry (names such as
``x[1]`` cannot be written as names, so they clash with nothing).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

from ...errors import Diagnostics, Span
from .. import ast
from ..limits import MAX_NESTING, nesting_message
from .shapes import MAX_WORK, Shape, Shaped, children, entry_names
from .table import ShapeTable

NUMBER, CONDITION = "a number", "a condition (true or false)"
MAX_EXPANDED = MAX_WORK  # nodes of the scalar expressions the vectors of one spec expand to

_KINDS = {ast.Const: "const", ast.Param: "param", ast.Var: "var", ast.Input: "input", ast.Let: "let"}


@dataclass(frozen=True)
class _Target:
    """What a flow, a reset or a scenario may set: ``what`` names a value (``{}`` its target),
    ``refusal`` the error for a name of another kind (``{kind}``, ``{name}``)."""

    what: str
    kinds: tuple[str, ...]
    refusal: str


_FLOW = _Target("the flow of {!r}", ("var",), "cannot give a flow to {kind} {name!r}: only variables change")
_RESET = _Target("the reset of {!r}", ("var",), "cannot reset {kind} {name!r}: only variables change")


def _scenario_target(scenario: str) -> _Target:
    return _Target(
        "{!r} in scenario " + repr(scenario).replace("{", "{{").replace("}", "}}"),
        ("var", "param"),
        "a scenario sets variables and parameters; {kind} {name!r} is neither",
    )


class Scalarizer:
    """One spec's declarations rewritten over scalars; errors into ``diag``."""

    def __init__(self, diag: Diagnostics):
        self.diag = diag
        self.table = ShapeTable(diag)
        self.ex = self.table.expander
        self.const_values: dict[int, Shaped] = {}  # id of the declaration -> its value
        self.nodes = 0
        self.too_large = False  # reported once
        self.measured: dict[int, tuple[ast.Expr, int, int]] = {}  # id -> (node, size, depth)

    # ------------------------------------------------------------ the pass

    def run(self, decls: list[ast.Declaration]) -> list[list[ast.Declaration]]:
        """Each declaration as the declarations of its entries (one for most)."""
        self._collect(decls)
        for decl in decls:  # constants in text order: each may read those above it only
            if isinstance(decl, ast.Const):
                self.table.pending_consts.discard(decl.name.name)
                value = self.ex.expand(decl.value)
                if value is not None:
                    self.const_values[id(decl)] = value
                    if not value.shape.scalar:
                        self.table.add(decl.name, "const", value, literals=True)
                    else:  # (an index may be a constant expression: Expander._indices)
                        self.table.scalar_consts.setdefault(decl.name.name, value.entries[0])
        for name in self.table.lets:
            self.table.let_value(name)
        out = [self._declaration(decl) for decl in decls]
        self.table.report_duplicates()
        self.table.report_early()
        self.table.report_cycles()
        return out

    def _collect(self, decls: list[ast.Declaration]) -> None:
        for decl in decls:
            items = [decl, *decl.variables, *decl.lets] if isinstance(decl, ast.Automaton) else [decl]
            for item in items:
                kind = _KINDS.get(type(item))
                if kind is None:
                    continue
                assert isinstance(item, (ast.Const, ast.Param, ast.Var, ast.Input, ast.Let))
                self.table.declare(item.name, kind)
                if isinstance(item, ast.Let):
                    self.table.lets.setdefault(item.name.name, item)
                elif isinstance(item, ast.Const):
                    self.table.pending_consts.add(item.name.name)
                elif item.length is not None:
                    shape = Shape((item.length,))
                    names = tuple(ast.Name(n, item.name.span) for n in entry_names(item.name.name, shape))
                    self.table.add(item.name, kind, Shaped(shape, names))

    def _declaration(self, decl: ast.Declaration) -> list[ast.Declaration]:
        rule = _DECLARATIONS.get(type(decl))
        return [decl] if rule is None else rule(self, decl)

    # ------------------------------------------------------------ expressions

    def scalar(self, node: ast.Expr, what: str, want: str = NUMBER) -> ast.Expr:
        """``node`` where ``want`` (a number, a condition) is needed; ``what`` names the place."""
        out = self.ex.expand_scalar(node, what, want)
        return node if out is None else self._measure(out, node.span)

    def _measure(self, expr: ast.Expr, span: Span) -> ast.Expr:
        """Keep the expansion within bounds: its nesting (as the compiler counts it, so that a
        product of products cannot overflow its recursion) and its total size."""
        size, depth = self._size_depth(expr)
        self.nodes += size
        if depth > MAX_NESTING:
            self.diag.error(span, nesting_message(depth) + " (counted with its vectors expanded)")
        elif self.nodes > MAX_EXPANDED and not self.too_large:
            self.diag.error(span, f"the vectors of this spec expand to more than {MAX_EXPANDED:,} scalar operations")
            self.too_large = True
        return expr

    def _size_depth(self, expr: ast.Expr) -> tuple[int, int]:
        stack: list[tuple[ast.Expr, bool]] = [(expr, False)]
        while stack:  # post-order, shared subtrees once (products share their factors)
            node, ready = stack.pop()
            if id(node) in self.measured:
                continue
            kids = children(node)
            if ready or not kids:
                sizes = [self.measured[id(c)] for c in kids]
                size = 1 + sum(s for _, s, _ in sizes)
                depth = max((d for _, _, d in sizes), default=0) + (not isinstance(node, ast.Name | ast.Number))
                self.measured[id(node)] = (node, size, depth)
            else:
                stack.append((node, True))
                stack.extend((c, False) for c in kids if id(c) not in self.measured)
        _, size, depth = self.measured[id(expr)]
        return size, depth

    def value(self, node: ast.Expr, shape: Shape, what: str) -> list[ast.Expr] | None:
        """``node`` as ``shape``'s entries: a value of that shape, or a number for every entry."""
        got = self.ex.expand(node)
        if got is None:
            return None
        if got.shape.scalar:
            return [self._measure(got.entries[0], node.span)] * shape.size
        if got.shape != shape:
            self.diag.error(node.span, f"{what} is {shape}, but this is {got.shape}")
            return None
        return [self._measure(e, node.span) for e in got.entries]

    # ------------------------------------------------------------ declarations

    def _const(self, decl: ast.Const) -> list[ast.Declaration]:
        value = self.const_values.get(id(decl))
        if value is None:
            return [decl]
        if value.shape.scalar:
            return [replace(decl, value=self._measure(value.entries[0], decl.value.span))]
        names = entry_names(decl.name.name, value.shape)
        return [
            replace(decl, name=ast.Name(n, decl.name.span), value=self._measure(e, decl.value.span))
            for n, e in zip(names, value.entries)
        ]

    def _let(self, decl: ast.Let) -> list[ast.Let]:
        if self.table.lets.get(decl.name.name) is not decl:  # a duplicate (the compiler says so)
            return [replace(decl, value=self.scalar(decl.value, f"let {decl.name.name!r}"))]
        value = self.table.let_values.get(decl.name.name)
        if value is None:
            return [decl]
        if value.shape.scalar:
            return [replace(decl, value=self._measure(value.entries[0], decl.value.span))]
        names = entry_names(decl.name.name, value.shape)
        return [
            replace(decl, name=ast.Name(n, decl.name.span), value=self._measure(e, decl.value.span))
            for n, e in zip(names, value.entries)
        ]

    def _ranges(self, decl: ast.Param | ast.Var | ast.Input, what: str, count: int) -> list[ast.Range | None]:
        if decl.entry_ranges is not None:
            ranges = decl.entry_ranges
            if len(ranges) != count:
                where = ranges[0].span.to(ranges[-1].span)
                self.diag.error(where, f"{what} has {count} entries, but {len(ranges)} ranges are given")
                return [None] * count
            return [self._range(r, what) for r in ranges]
        rng = self._range(decl.range, what) if decl.range is not None else None
        return [rng] * count

    def _range(self, rng: ast.Range, what: str) -> ast.Range:
        low = self.scalar(rng.low, f"the lower bound of {what}")
        high = self.scalar(rng.high, f"the upper bound of {what}")
        return ast.Range(low, high, rng.span)

    def _declared(self, decl: ast.Param | ast.Var | ast.Input) -> list[Any]:
        kind = _KINDS[type(decl)]
        word = {"param": "parameter", "var": "variable", "input": "input"}[kind]
        what = f"{word} {decl.name.name!r}"
        if decl.length is None:
            value = getattr(decl, "value", None)
            if value is not None:
                got = self.ex.expand(value)
                if got is not None and not got.shape.scalar:
                    self.diag.error(value.span, f"the value of {what} is {got.shape}: declare a vector as {decl.name.name}[n]")
                elif got is not None:
                    value = self._measure(got.entries[0], value.span)
            rng = self._range(decl.range, what) if decl.range is not None else None
            fields: dict[str, Any] = {"range": rng}
            if value is not None:
                fields["value"] = value
            return [replace(decl, **fields)]
        shape = Shape((decl.length,))
        given = getattr(decl, "value", None)
        values = self.value(given, shape, f"{what}") if given is not None else None
        ranges = self._ranges(decl, what, decl.length)
        out = []
        for k, name in enumerate(entry_names(decl.name.name, shape)):
            fields = {"name": ast.Name(name, decl.name.span), "range": ranges[k]}
            fields["length"], fields["entry_ranges"] = None, None
            if given is not None:
                fields["value"] = values[k] if values is not None else given
            out.append(replace(decl, **fields))
        return out

    def _automaton(self, decl: ast.Automaton) -> list[ast.Declaration]:
        variables = tuple(v for var in decl.variables for v in self._declared(var))
        lets = tuple(lt for let in decl.lets for lt in self._let(let))
        modes = tuple(self._mode(m) for m in decl.modes)
        return [replace(decl, variables=variables, lets=lets, modes=modes)]

    def _mode(self, mode: ast.Mode) -> ast.Mode:
        flows = tuple(
            ast.Flow(name, value, f.span)
            for f in mode.flows
            for name, value in self._targets(f.variable, f.element, f.value, _FLOW)
        )
        invariants = tuple(replace(i, condition=self.scalar(i.condition, "an invariant", CONDITION)) for i in mode.invariants)
        jumps = tuple(self._jump(j) for j in mode.jumps)
        return replace(mode, flows=flows, invariants=invariants, jumps=jumps)

    def _jump(self, jump: ast.Jump) -> ast.Jump:
        guard = self.scalar(jump.guard, "a guard", CONDITION) if jump.guard is not None else None
        resets = tuple(
            ast.Reset(name, value, r.span)
            for r in jump.resets
            for name, value in self._targets(r.variable, r.element, r.value, _RESET)
        )
        return replace(jump, guard=guard, resets=resets)

    def _targets(
        self, name: ast.Name, element: ast.Element | None, value: ast.Expr, target: _Target
    ) -> list[tuple[ast.Name, ast.Expr]]:
        """The scalar targets of ``x' = ...``, ``x := ...``, ``x = ...`` (a scenario), with their
        values: one per entry of a vector ``x``, the one entry of ``x[2]``."""
        what = target.what
        entry = self.table.entries.get(name.name)
        if entry is None:
            if element is not None:
                self.diag.error(element.span, f"{name.name!r} is not a vector: it has no entries to index")
                return []
            return [(name, self.scalar(value, what.format(name.name)))]
        if entry.kind not in target.kinds:
            self.diag.error(name.span, target.refusal.format(kind=entry.kind, name=name.name))
            return []
        if element is not None:
            found = self.ex.expand(element)
            if found is None:
                return []
            written = found.entries[0]
            assert isinstance(written, ast.Name)  # an entry of a var or a param is its name
            return [(ast.Name(written.name, element.span), self.scalar(value, what.format(written.name)))]
        values = self.value(value, entry.shape, what.format(name.name))
        if values is None:
            return []
        return [(ast.Name(n, name.span), v) for n, v in zip(entry.names, values)]

    def _scenario(self, decl: ast.Scenario) -> list[ast.Declaration]:
        assignments = tuple(
            ast.Assignment(name, value, a.span)
            for a in decl.assignments
            for name, value in self._targets(a.name, a.element, a.value, _scenario_target(decl.name.name))
        )
        return [replace(decl, assignments=assignments)]

    def _property(self, decl: ast.Property) -> list[ast.Declaration]:
        what = f"property {decl.name.name!r}"
        within = self.scalar(decl.within, f"the bound of {what}") if decl.within is not None else None
        start = self.scalar(decl.window_start, f"the window of {what}") if decl.window_start is not None else None
        return [replace(decl, condition=self.scalar(decl.condition, what, CONDITION), within=within, window_start=start)]

    def _invariant(self, decl: ast.InvariantDecl) -> list[ast.Declaration]:
        return [replace(decl, condition=self.scalar(decl.condition, f"invariant {decl.name.name!r}", CONDITION))]

    def _initial(self, decl: ast.InitialSet) -> list[ast.Declaration]:
        return [replace(decl, condition=self.scalar(decl.condition, "an initial condition", CONDITION))]

    def _horizon(self, decl: ast.Horizon) -> list[ast.Declaration]:
        return [replace(decl, value=self.scalar(decl.value, "the horizon"))]

    def _picture(self, decl: ast.Picture) -> list[ast.Declaration]:
        items = []
        for item in decl.items:
            what = f"a coordinate of {item.kind} {getattr(item.name, 'name', '')!r}"
            if item.kind == "box":
                values: tuple = tuple(self._range(r, f"{item.kind}") for r in item.values)
            elif item.kind in ("path", "point"):
                values = tuple((self.scalar(x, what), self.scalar(y, what)) for x, y in item.values)
            else:
                values = item.values
            items.append(replace(item, values=values))
        return [replace(decl, items=tuple(items))]


_DECLARATIONS: dict[type, Callable[[Scalarizer, Any], list[ast.Declaration]]] = {
    ast.Const: Scalarizer._const,
    ast.Let: lambda self, decl: list(self._let(decl)),
    ast.Param: Scalarizer._declared,
    ast.Var: Scalarizer._declared,
    ast.Input: Scalarizer._declared,
    ast.Automaton: Scalarizer._automaton,
    ast.Scenario: Scalarizer._scenario,
    ast.Property: Scalarizer._property,
    ast.InvariantDecl: Scalarizer._invariant,
    ast.InitialSet: Scalarizer._initial,
    ast.Horizon: Scalarizer._horizon,
    ast.Picture: Scalarizer._picture,
}
