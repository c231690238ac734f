"""AST -> IR: name resolution, type checks and the structural rules of the language.

Every error found is collected (``Diagnostics``) so a user sees all problems of a spec at once;
the IR is built only from a spec with none.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from fractions import Fraction

from ..errors import Diagnostics, Span
from ..ir import nodes as ir
from ..ir.evaluate import EvaluationError, evaluate
from ..ir.nodes import FUNCTIONS, Expr, Op, Type
from . import ast
from .limits import MAX_NESTING, nesting_message
from .loader import Loaded, LoadedFile

_ARITH = {"+": Op.ADD, "-": Op.SUB, "*": Op.MUL, "/": Op.DIV, "^": Op.POW}
_COMPARE = {"<": Op.LT, "<=": Op.LE, ">": Op.GT, ">=": Op.GE, "==": Op.EQ, "!=": Op.NE}
_LOGIC = {"and": Op.AND, "or": Op.OR, "implies": Op.IMPLIES}

DEFAULT_NAME = "System"


@dataclass
class _Symbol:
    kind: str  # "const", "param", "var", "let", "automaton"
    span: Span
    decl: object
    owner: str | None = None  # automaton that declared it (vars and lets)


class _Context:
    """What an expression may refer to where it stands."""

    def __init__(self, what: str, *, constant: bool = False, allow_time: bool = True):
        self.what = what  # e.g. "constant 'T_on'", for messages
        self.constant = constant
        self.allow_time = allow_time


class Compiler:
    def __init__(self, loaded: Loaded):
        self.loaded = loaded
        self.diag = Diagnostics()
        self.symbols: dict[str, _Symbol] = {}
        self.automata: dict[str, ast.Automaton] = {}
        self.const_values: dict[str, float] = {}
        self.const_order: list[str] = []
        self.let_exprs: dict[str, Expr | None] = {}  # None while being resolved (cycle detection)
        self.let_stack: list[str] = []
        self.let_order: list[str] = []
        self.let_depth: dict[str, int] = {}  # nesting depth of each let with its lets substituted

    # ------------------------------------------------------------ entry point

    def compile(self) -> ir.System:
        for file in self.loaded.files:
            self.diag.items.extend(file.module.problems)
        decls = self.loaded.declarations
        name = self._system_name()
        self._declare(decls)
        constants = self._constants(decls)
        parameters = self._parameters(decls)
        variables = self._variables(decls)
        self._lets(decls)
        automata, flow_owner = self._automata(variables)
        horizon = self._horizon(decls)
        properties = self._properties(decls, horizon)
        scenarios = self._scenarios(decls)
        invariants = self._invariant_decls(decls)
        self.diag.raise_if_any()
        lets = {n: ir.Let(n, self.let_exprs[n], self.symbols[n].span) for n in self.let_order}  # type: ignore[arg-type]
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
        )

    # ------------------------------------------------------------ file structure

    def _system_name(self) -> str:
        name = None
        for file in self.loaded.files:
            decls = file.module.declarations
            for i, decl in enumerate(decls):
                if not isinstance(decl, ast.SystemDecl):
                    continue
                if not file.top_level:
                    self.diag.error(decl.span, "an imported file cannot have a 'system' line")
                elif i != 0:
                    self.diag.error(decl.span, "'system' must be the first statement of the file")
                elif name is None:
                    name = decl.name.name
            if file.top_level and not any(isinstance(d, ast.SystemDecl) for d in decls):
                start = Span(file.module.span.source, 0, 0)
                self.diag.error(start, "a top-level spec must start with 'system NAME'")
        return name or DEFAULT_NAME

    def _declare(self, decls) -> None:
        for decl, _file in decls:
            if isinstance(decl, (ast.Const, ast.Param, ast.Var, ast.Let)):
                self._add_symbol(decl.name, type(decl).__name__.lower(), decl)
            elif isinstance(decl, ast.Automaton):
                self._add_symbol(decl.name, "automaton", decl)
                if decl.name.name not in self.automata:
                    self.automata[decl.name.name] = decl
                for v in decl.variables:
                    self._add_symbol(v.name, "var", v, owner=decl.name.name)
                for lt in decl.lets:
                    self._add_symbol(lt.name, "let", lt, owner=decl.name.name)
                seen: dict[str, ast.Mode] = {}
                for mode in decl.modes:
                    if mode.name.name in seen:
                        self._duplicate(mode.name, seen[mode.name.name].name.span, f"mode in automaton {decl.name.name}")
                    else:
                        seen[mode.name.name] = mode
            elif isinstance(decl, ast.Horizon):
                pass
        self._unique(decls, ast.Scenario, "scenario")
        self._unique(decls, ast.Property, "property")
        self._unique(decls, ast.InvariantDecl, "invariant")
        horizons = [d for d, _ in decls if isinstance(d, ast.Horizon)]
        for extra in horizons[1:]:
            self.diag.error(extra.span, f"duplicate horizon (first given at {horizons[0].span})")

    def _add_symbol(self, name: ast.Name, kind: str, decl, owner: str | None = None) -> None:
        if name.name in self.symbols:
            self._duplicate(name, self.symbols[name.name].span, self.symbols[name.name].kind)
            return
        self.symbols[name.name] = _Symbol(kind, name.span, decl, owner)

    def _duplicate(self, name: ast.Name, first: Span, kind: str) -> None:
        self.diag.error(name.span, f"duplicate name {name.name!r} (already declared as {kind} at {first})")

    def _unique(self, decls, cls, kind: str) -> None:
        seen: dict[str, Span] = {}
        for decl, _ in decls:
            if isinstance(decl, cls):
                if decl.name.name in seen:
                    self._duplicate(decl.name, seen[decl.name.name], kind)
                else:
                    seen[decl.name.name] = decl.name.span

    # ------------------------------------------------------------ constants, parameters, variables

    def _constants(self, decls) -> dict[str, ir.Constant]:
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

    def _constant_value(self, node: ast.Expr, what: str) -> ir.Value | None:
        expr = self.expr(node, _Context(what, constant=True, allow_time=False), Type.REAL)
        if expr is None:
            return None
        try:
            value = float(evaluate(expr, consts=self.const_values))
        except EvaluationError as exc:
            self.diag.error(_span(node), f"{what} has no value: {exc}")
            return None
        if not math.isfinite(value):
            self.diag.error(_span(node), f"{what} is not a finite number")
            return None
        return ir.Value(expr, value)

    def _interval(self, rng: ast.Range | None, what: str) -> ir.Interval | None:
        if rng is None:
            return None
        low = self._constant_value(rng.low, f"the lower bound of {what}")
        high = self._constant_value(rng.high, f"the upper bound of {what}")
        if low is None or high is None:
            return None
        if low.value > high.value:
            self.diag.error(rng.span, f"empty range for {what}: {low.value:g} > {high.value:g}")
            return None
        return ir.Interval(low, high)

    def _nominal(self, decl: ast.Param | ast.Var, what: str) -> tuple[ir.Value | None, ir.Interval | None]:
        rng = self._interval(decl.range, what)
        if decl.value is not None:
            nominal = self._constant_value(decl.value, f"the value of {what}")
            if nominal is not None and rng is not None and not (rng.low.value <= nominal.value <= rng.high.value):
                self.diag.error(
                    _span(decl.value),
                    f"the value {nominal.value:g} of {what} is outside its range [{rng.low.value:g}, {rng.high.value:g}]",
                )
            return nominal, rng
        if rng is None:
            return None, None
        mid = ir.apply(Op.DIV, ir.apply(Op.ADD, rng.low.expr, rng.high.expr), ir.num(2))
        return ir.Value(mid, (rng.low.value + rng.high.value) / 2), rng

    def _parameters(self, decls) -> dict[str, ir.Parameter]:
        out: dict[str, ir.Parameter] = {}
        for decl, _ in decls:
            if isinstance(decl, ast.Param) and self.symbols[decl.name.name].decl is decl:
                nominal, rng = self._nominal(decl, f"parameter {decl.name.name!r}")
                if nominal is not None:
                    out[decl.name.name] = ir.Parameter(decl.name.name, nominal, rng, decl.span)
        return out

    def _variables(self, decls) -> tuple[ir.Variable, ...]:
        found: list[tuple[ast.Var, str | None]] = []
        for decl, _ in decls:
            if isinstance(decl, ast.Var):
                found.append((decl, None))
            elif isinstance(decl, ast.Automaton):
                found.extend((v, decl.name.name) for v in decl.variables)
        out = []
        for decl, owner in found:
            if self.symbols[decl.name.name].decl is not decl:
                continue
            if decl.value is None and decl.range is None:
                self.diag.error(
                    decl.span, f"variable {decl.name.name!r} needs an initial value ('= VALUE') or set ('in [LO, HI]')"
                )
                continue
            nominal, rng = self._nominal(decl, f"variable {decl.name.name!r}")
            if nominal is not None:
                out.append(ir.Variable(decl.name.name, len(out), owner, nominal, rng, decl.span))
        return tuple(out)

    # ------------------------------------------------------------ lets

    def _lets(self, decls) -> None:
        for name, sym in self.symbols.items():
            if sym.kind == "let":
                self._resolve_let(name)

    def _resolve_let(self, name: str) -> Expr | None:
        if name in self.let_exprs:
            expr = self.let_exprs[name]
            if expr is None and name in self.let_stack:
                cycle = self.let_stack[self.let_stack.index(name) :] + [name]
                decl = self.symbols[self.let_stack[-1]].decl
                self.diag.error(decl.name.span, "cyclic definition: " + " -> ".join(cycle))  # type: ignore[attr-defined]
                self.let_exprs[name] = ir.num(0)  # mark as broken, but stop the cycle
            return self.let_exprs[name]
        decl: ast.Let = self.symbols[name].decl  # type: ignore[assignment]
        self.let_exprs[name] = None
        self.let_stack.append(name)
        expr = self.expr(decl.value, _Context(f"let {name!r}"), None)
        self.let_stack.pop()
        if self.let_exprs.get(name) is None:
            self.let_exprs[name] = expr if expr is not None else ir.num(0)
            self.let_order.append(name)
            self.let_depth[name] = self._nesting(self.let_exprs[name])
        return self.let_exprs[name]

    # ------------------------------------------------------------ automata

    def _automata(self, variables: tuple[ir.Variable, ...]) -> tuple[tuple[ir.Automaton, ...], dict[str, str]]:
        known_vars = {v.name: v for v in variables}
        flow_owner: dict[str, str] = {}
        flow_span: dict[str, Span] = {}
        out = []
        for name, decl in self.automata.items():
            initials = [m for m in decl.modes if m.initial]
            if not decl.modes:
                self.diag.error(decl.name.span, f"automaton {name!r} has no modes")
                continue
            if not initials:
                self.diag.error(decl.name.span, f"automaton {name!r} has no initial mode (mark one 'initial mode')")
            for extra in initials[1:]:
                self.diag.error(
                    extra.name.span, f"automaton {name!r} has several initial modes ({initials[0].name.name!r} is one)"
                )
            mode_names = {m.name.name for m in decl.modes}
            modes = []
            for mode in decl.modes:
                flows: dict[str, Expr] = {}
                for flow in mode.flows:
                    target = self._writable(flow.variable, name, "give a flow to", known_vars)
                    if target is None:
                        continue
                    if target in flows:
                        self.diag.error(flow.variable.span, f"two flows for {target!r} in mode {mode.name.name!r}")
                        continue
                    owner = flow_owner.get(target)
                    if owner is not None and owner != name:
                        self.diag.error(
                            flow.variable.span,
                            f"{target!r} already gets its flows from automaton {owner!r} (at {flow_span[target]}); a variable's flows come from one automaton",
                        )
                        continue
                    flow_owner[target] = name
                    flow_span.setdefault(target, flow.variable.span)
                    expr = self.expr(flow.value, _Context(f"the flow of {target!r}"), Type.REAL)
                    if expr is not None:
                        flows[target] = expr
                invariants = []
                for inv in mode.invariants:
                    expr = self.expr(inv.condition, _Context("an invariant"), Type.BOOL)
                    if expr is not None:
                        invariants.append(ir.Condition(expr, _span(inv.condition)))
                jumps = []
                for jump in mode.jumps:
                    if jump.target.name not in mode_names:
                        self.diag.error(
                            jump.target.span,
                            f"jump to unknown mode {jump.target.name!r} of automaton {name!r}{_suggest(jump.target.name, mode_names)}",
                        )
                        continue
                    if jump.guard is None:
                        guard = ir.Condition(ir.TRUE, jump.target.span)
                    else:
                        g = self.expr(jump.guard, _Context("a guard"), Type.BOOL)
                        guard = ir.Condition(g if g is not None else ir.FALSE, _span(jump.guard))
                    resets: dict[str, Expr] = {}
                    for reset in jump.resets:
                        target = self._writable(reset.variable, name, "reset", known_vars)
                        if target is None:
                            continue
                        if target in resets:
                            self.diag.error(reset.variable.span, f"{target!r} is reset twice in one jump")
                            continue
                        expr = self.expr(reset.value, _Context(f"the reset of {target!r}"), Type.REAL)
                        if expr is not None:
                            resets[target] = expr
                    jumps.append(ir.Jump(name, mode.name.name, jump.target.name, guard, tuple(resets.items()), jump.span))
                modes.append(ir.Mode(mode.name.name, flows, tuple(invariants), tuple(jumps), mode.span))
            owned = tuple(v.name.name for v in decl.variables)
            initial = initials[0].name.name if initials else decl.modes[0].name.name
            out.append(ir.Automaton(name, tuple(modes), initial, owned, decl.span))
        return tuple(out), flow_owner

    def _writable(self, name: ast.Name, automaton: str, verb: str, known_vars) -> str | None:
        sym = self.symbols.get(name.name)
        if sym is None:
            self.diag.error(name.span, f"cannot {verb} {name.name!r}: no such variable{_suggest(name.name, known_vars)}")
            return None
        if sym.kind != "var":
            self.diag.error(name.span, f"cannot {verb} {sym.kind} {name.name!r}: only variables change")
            return None
        if sym.owner is not None and sym.owner != automaton:
            self.diag.error(
                name.span, f"cannot {verb} {name.name!r} in automaton {automaton!r}: it belongs to automaton {sym.owner!r}"
            )
            return None
        return name.name if name.name in known_vars else None

    # ------------------------------------------------------------ the rest

    def _horizon(self, decls) -> ir.Value | None:
        for decl, _ in decls:
            if isinstance(decl, ast.Horizon):
                value = self._constant_value(decl.value, "the horizon")
                if value is not None and value.value <= 0:
                    self.diag.error(_span(decl.value), f"the horizon must be positive (it is {value.value:g})")
                    return None
                return value
        return None

    def _properties(self, decls, horizon: ir.Value | None) -> tuple[ir.Property, ...]:
        out = []
        for decl, _ in decls:
            if not isinstance(decl, ast.Property):
                continue
            expr = self.expr(decl.condition, _Context(f"property {decl.name.name!r}"), Type.BOOL)
            within = None
            if decl.within is not None:
                within = self._constant_value(decl.within, f"the bound of property {decl.name.name!r}")
                if within is not None and within.value < 0:
                    self.diag.error(_span(decl.within), "the time bound of a property cannot be negative")
            if expr is not None:
                kind = ir.PropertyKind(decl.kind)
                out.append(ir.Property(decl.name.name, kind, ir.Condition(expr, _span(decl.condition)), within, decl.span))
        return tuple(out)

    def _scenarios(self, decls) -> dict[str, ir.Scenario]:
        out: dict[str, ir.Scenario] = {}
        for decl, _ in decls:
            if not isinstance(decl, ast.Scenario) or decl.name.name in out:
                continue
            values: dict[str, ir.Value] = {}
            for a in decl.assignments:
                sym = self.symbols.get(a.name.name)
                if sym is None or sym.kind not in ("var", "param"):
                    kind = f"{sym.kind} " if sym else ""
                    self.diag.error(a.name.span, f"a scenario sets variables and parameters; {kind}{a.name.name!r} is neither")
                    continue
                if a.name.name in values:
                    self.diag.error(a.name.span, f"{a.name.name!r} is set twice in scenario {decl.name.name!r}")
                    continue
                value = self._constant_value(a.value, f"{a.name.name!r} in scenario {decl.name.name!r}")
                if value is not None:
                    values[a.name.name] = value
            out[decl.name.name] = ir.Scenario(decl.name.name, values, decl.span)
        return out

    def _invariant_decls(self, decls) -> tuple[tuple[str, ir.Condition], ...]:
        out = []
        for decl, _ in decls:
            if isinstance(decl, ast.InvariantDecl):
                expr = self.expr(decl.condition, _Context(f"invariant {decl.name.name!r}"), Type.BOOL)
                if expr is not None:
                    out.append((decl.name.name, ir.Condition(expr, _span(decl.condition))))
        return tuple(out)

    # ------------------------------------------------------------ expressions

    def expr(self, node: ast.Expr, ctx: _Context, want: Type | None) -> Expr | None:
        """Resolve and type-check ``node``; None (with an error recorded) when it is wrong."""
        out = self._expr(node, ctx)
        if out is None:
            return None
        depth = self._nesting(out)
        if depth > MAX_NESTING:
            self.diag.error(_span(node), nesting_message(depth, after_lets=True))
            return None
        if want is not None and out.type is not want:
            self.diag.error(_span(node), f"{ctx.what} must be {_article(want)}, but this is {_article(out.type)}")
            return None
        return out

    def _expr(self, node: ast.Expr, ctx: _Context) -> Expr | None:
        if isinstance(node, ast.Number):
            return ir.num(Fraction(node.text))
        if isinstance(node, ast.Boolean):
            return ir.boolean(node.value)
        if isinstance(node, ast.Name):
            return self._name(node, ctx)
        if isinstance(node, ast.ModeRef):
            return self._mode_ref(node, ctx)
        if isinstance(node, ast.Call):
            return self._call(node, ctx)
        if isinstance(node, ast.Unary):
            arg = self._expr(node.operand, ctx)
            if arg is None:
                return None
            if node.op == "-":
                return ir.apply(Op.NEG, arg) if self._check(node.operand, arg, Type.REAL, "'-'") else None
            return ir.apply(Op.NOT, arg) if self._check(node.operand, arg, Type.BOOL, "'not'") else None
        if isinstance(node, ast.Binary):
            left, right = self._expr(node.left, ctx), self._expr(node.right, ctx)
            if left is None or right is None:
                return None
            if node.op in _LOGIC:
                ok = self._check(node.left, left, Type.BOOL, repr(node.op)) & self._check(
                    node.right, right, Type.BOOL, repr(node.op)
                )
                return ir.apply(_LOGIC[node.op], left, right) if ok else None
            op = _ARITH.get(node.op) or _COMPARE[node.op]
            ok = self._check(node.left, left, Type.REAL, repr(node.op)) & self._check(node.right, right, Type.REAL, repr(node.op))
            return ir.apply(op, left, right) if ok else None
        if isinstance(node, ast.InRange):
            e, lo, hi = (self._expr(n, ctx) for n in (node.operand, node.low, node.high))
            if e is None or lo is None or hi is None:
                return None
            ok = all(self._check(n, x, Type.REAL, "'in'") for n, x in ((node.operand, e), (node.low, lo), (node.high, hi)))
            return ir.apply(Op.AND, ir.apply(Op.GE, e, lo), ir.apply(Op.LE, e, hi)) if ok else None
        if isinstance(node, ast.IfThenElse):
            c, a, b = (self._expr(n, ctx) for n in (node.condition, node.then, node.otherwise))
            if c is None or a is None or b is None:
                return None
            if not self._check(node.condition, c, Type.BOOL, "'if'"):
                return None
            if a.type is not b.type:
                self.diag.error(node.span, f"the branches of 'if' differ: {_article(a.type)} and {_article(b.type)}")
                return None
            return ir.apply(Op.ITE, c, a, b)
        raise TypeError(f"unknown AST node {node!r}")

    def _nesting(self, expr: Expr) -> int:
        """Depth of ``expr`` as the later stages see it: each let counts with its own depth."""
        memo: dict[int, int] = {}
        stack: list[tuple[Expr, bool]] = [(expr, False)]
        while stack:  # iterative post-order: children before parents, shared nodes once
            node, ready = stack.pop()
            if id(node) in memo:
                continue
            if node.op is Op.LET:
                memo[id(node)] = self.let_depth.get(node.payload, 1)
            elif ready or not node.args:
                memo[id(node)] = 1 + max((memo[id(a)] for a in node.args), default=0)
            else:
                stack.append((node, True))
                stack.extend((a, False) for a in node.args if id(a) not in memo)
        return memo[id(expr)]

    def _check(self, node: ast.Expr, expr: Expr, want: Type, where: str) -> bool:
        if expr.type is want:
            return True
        self.diag.error(_span(node), f"{where} needs {_article(want)} here, but this is {_article(expr.type)}")
        return False

    def _name(self, node: ast.Name, ctx: _Context) -> Expr | None:
        name = node.name
        if name == "pi":
            return ir.PI
        if name == "time":
            if not ctx.allow_time:
                self.diag.error(node.span, f"{ctx.what} cannot depend on 'time'")
                return None
            return ir.TIME
        sym = self.symbols.get(name)
        if sym is None:
            candidates = set(self.symbols) | {"pi", "time"}
            self.diag.error(node.span, f"undefined name {name!r}{_suggest(name, candidates)}")
            return None
        if sym.kind == "automaton":
            self.diag.error(node.span, f"{name!r} is an automaton; test its mode with {name}.MODE")
            return None
        if ctx.constant and sym.kind != "const":
            self.diag.error(node.span, f"{ctx.what} must be a constant expression, but uses {sym.kind} {name!r}")
            return None
        if sym.kind == "const":
            if name not in self.const_values:
                self.diag.error(node.span, f"constant {name!r} is used before it is declared (at {sym.span})")
                return None
            return ir.const(name)
        if sym.kind == "param":
            return ir.param(name)
        if sym.kind == "var":
            return ir.var(name)
        expr = self._resolve_let(name)
        if expr is None:
            return ir.let(name, Type.REAL)  # inside a cycle: reported once by _resolve_let
        return ir.let(name, expr.type)

    def _mode_ref(self, node: ast.ModeRef, ctx: _Context) -> Expr | None:
        if ctx.constant:
            self.diag.error(node.span, f"{ctx.what} must be a constant expression, but tests a mode")
            return None
        automaton = self.automata.get(node.automaton.name)
        if automaton is None:
            self.diag.error(
                node.automaton.span, f"unknown automaton {node.automaton.name!r}{_suggest(node.automaton.name, self.automata)}"
            )
            return None
        modes = {m.name.name for m in automaton.modes}
        if node.mode.name not in modes:
            self.diag.error(
                node.mode.span,
                f"automaton {node.automaton.name!r} has no mode {node.mode.name!r}{_suggest(node.mode.name, modes)}",
            )
            return None
        return ir.mode_test(node.automaton.name, node.mode.name)

    def _call(self, node: ast.Call, ctx: _Context) -> Expr | None:
        fn = node.function.name
        if fn not in FUNCTIONS:
            self.diag.error(node.function.span, f"unknown function {fn!r}{_suggest(fn, FUNCTIONS)}")
            return None
        op, arity = FUNCTIONS[fn]
        if len(node.args) != arity:
            plural = "s" if arity != 1 else ""
            self.diag.error(node.span, f"{fn} takes {arity} argument{plural}, not {len(node.args)}")
            return None
        args = [self._expr(a, ctx) for a in node.args]
        if any(a is None for a in args):
            return None
        if not all(self._check(n, a, Type.REAL, fn) for n, a in zip(node.args, args)):  # type: ignore[arg-type]
            return None
        return ir.apply(op, *args)  # type: ignore[arg-type]


def _span(node) -> Span:
    return node.span


def _article(t: Type) -> str:
    return "a number" if t is Type.REAL else "a condition (true or false)"


def _suggest(name: str, candidates) -> str:
    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.75)
    return f"; did you mean {close[0]!r}?" if close else ""


def compile_loaded(loaded: Loaded) -> ir.System:
    return Compiler(loaded).compile()


__all__ = ["compile_loaded", "Compiler", "LoadedFile"]
