"""IR -> Python functions for the simulator, one set per combination of modes.

The generated source is built only from what this module chooses: local names ``v0, v1, ...``
(state), ``p0, ...`` (parameters), ``t`` (time), ``_tK`` (shared subexpressions), float literals
written with ``repr``, operators and the math functions of ``_NAMESPACE``. No text of a spec,
not even a name, reaches the generated code, so compiling it cannot run anything a spec says.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from ..errors import InternalError
from ..ir.evaluate import power
from ..ir.nodes import COMPARISONS, Expr, Op, System, apply, num, symbols, walk
from ..ir.simplify import specialize

_PY_FUNCTIONS = {
    Op.SIN: "_sin",
    Op.COS: "_cos",
    Op.TAN: "_tan",
    Op.ASIN: "_asin",
    Op.ACOS: "_acos",
    Op.ATAN: "_atan",
    Op.ATAN2: "_atan2",
    Op.SQRT: "_sqrt",
    Op.EXP: "_exp",
    Op.LOG: "_log",
    Op.ABS: "abs",
    Op.MIN: "min",
    Op.MAX: "max",
}
_NAMESPACE = {
    "_sin": math.sin,
    "_cos": math.cos,
    "_tan": math.tan,
    "_asin": math.asin,
    "_acos": math.acos,
    "_atan": math.atan,
    "_atan2": math.atan2,
    "_sqrt": math.sqrt,
    "_exp": math.exp,
    "_log": math.log,
    "_pow": power,
    "__builtins__": {"abs": abs, "min": min, "max": max, "float": float},
}
_BINARY = {Op.ADD: "+", Op.SUB: "-", Op.MUL: "*", Op.DIV: "/"}
_COMPARE = {Op.LT: "<", Op.LE: "<=", Op.GT: ">", Op.GE: ">=", Op.EQ: "==", Op.NE: "!="}

# How an atom g = lhs - rhs is tracked between steps: a change of this boolean is a crossing.
_TRACK = {Op.LT: "<", Op.LE: "<=", Op.GT: ">", Op.GE: ">=", Op.EQ: ">", Op.NE: ">"}


def atoms_of(expr: Expr) -> list[Expr]:
    """Comparisons in ``expr`` that depend on the state or time (after specialization)."""
    return [node for node in walk(expr) if node.op in COMPARISONS and any(n.op in (Op.VAR, Op.TIME) for n in walk(node))]


def _atom_rates(atom_list: Sequence[Expr], derivs: Sequence[Expr], system: System) -> list[Expr | None]:
    """Per atom g = lhs - rhs, dg/dt along the flows ``derivs`` (indexed like the variables), or
    None where g has no derivative expressible here (abs, min, max, if-then-else, ...)."""
    from ..ir.symbolic import NotDifferentiable, lie_derivative

    names = [v.name for v in system.variables]
    flows = dict(zip(names, derivs))
    out: list[Expr | None] = []
    for atom in atom_list:
        try:
            out.append(lie_derivative(apply(Op.SUB, atom.args[0], atom.args[1]), flows, names))
        except NotDifferentiable:
            out.append(None)
    return out


# ---------------------------------------------------------------- Python emitter


class _Emitter:
    """Writes Python source for expressions, naming shared subterms once."""

    def __init__(self, var_index: Mapping[str, int], param_index: Mapping[str, int], consts: Mapping[str, float]):
        self.var_index = var_index
        self.param_index = param_index
        self.consts = consts
        self.temps: dict[int, str] = {}
        self.lines: list[str] = []
        # the atoms' names, by structure: a condition may hold several equal copies of an atom
        # (the same comparison written in two guards), and every copy must read the one name
        self.atom_names: dict[Expr, str] = {}

    def prepare(self, roots: Sequence[Expr]) -> None:
        """Find non-trivial nodes used more than once (outside conditional branches): temporaries."""
        count: dict[int, int] = {}
        conditional: set[int] = set()
        nodes: dict[int, Expr] = {}

        def visit(e: Expr, under_branch: bool) -> None:
            key = id(e)
            nodes[key] = e
            if under_branch:
                conditional.add(key)
            count[key] = count.get(key, 0) + 1
            if count[key] > 1:
                return
            for i, a in enumerate(e.args):
                branch = under_branch or (e.op is Op.ITE and i > 0) or (e.op in (Op.AND, Op.OR, Op.IMPLIES) and i > 0)
                visit(a, branch)

        for r in roots:
            visit(r, False)
        order: list[int] = []
        seen: set[int] = set()

        def post(e: Expr) -> None:
            if id(e) in seen:
                return
            seen.add(id(e))
            for a in e.args:
                post(a)
            order.append(id(e))

        for r in roots:
            post(r)
        for key in order:
            e = nodes[key]
            if count[key] > 1 and key not in conditional and e.args:
                text = self.expr(e)
                name = f"_t{len(self.temps)}"
                self.lines.append(f"{name} = {text}")
                self.temps[key] = name

    def expr(self, e: Expr) -> str:
        key = id(e)
        if key in self.temps:
            return self.temps[key]
        if e.op in COMPARISONS and e in self.atom_names:
            return self.atom_names[e]
        op = e.op
        if op is Op.NUM:
            return repr(float(e.payload))  # type: ignore[arg-type]
        if op is Op.BOOL:
            return "True" if e.payload else "False"
        if op is Op.PI:
            return repr(math.pi)
        if op is Op.TIME:
            return "t"
        if op is Op.VAR:
            return f"v{self.var_index[e.payload]}"  # type: ignore[index]
        if op is Op.PARAM:
            return f"p{self.param_index[e.payload]}"  # type: ignore[index]
        if op is Op.CONST:
            return repr(self.consts[e.payload])  # type: ignore[index]
        a = e.args
        if op in _BINARY:
            return f"({self.expr(a[0])} {_BINARY[op]} {self.expr(a[1])})"
        if op is Op.NEG:
            return f"(-{self.expr(a[0])})"
        if op is Op.POW:
            exponent = a[1]
            if exponent.op is Op.NUM and float(exponent.payload).is_integer() and abs(float(exponent.payload)) <= 64:  # type: ignore[arg-type]
                k = int(float(exponent.payload))  # type: ignore[arg-type]
                if k == 2:
                    base = self.expr(a[0])
                    return f"({base} * {base})" if base.isidentifier() else f"({base} ** 2)"
                if k >= 0:
                    return f"({self.expr(a[0])} ** {k})"
                return f"(1.0 / ({self.expr(a[0])} ** {-k}))"
            return f"_pow({self.expr(a[0])}, {self.expr(a[1])})"
        if op in _PY_FUNCTIONS:
            return f"{_PY_FUNCTIONS[op]}({', '.join(self.expr(x) for x in a)})"
        if op in _COMPARE:
            return f"({self.expr(a[0])} {_COMPARE[op]} {self.expr(a[1])})"
        if op is Op.AND:
            return f"({self.expr(a[0])} and {self.expr(a[1])})"
        if op is Op.OR:
            return f"({self.expr(a[0])} or {self.expr(a[1])})"
        if op is Op.IMPLIES:
            return f"((not {self.expr(a[0])}) or {self.expr(a[1])})"
        if op is Op.NOT:
            return f"(not {self.expr(a[0])})"
        if op is Op.ITE:
            return f"({self.expr(a[1])} if {self.expr(a[0])} else {self.expr(a[2])})"
        raise InternalError(f"codegen: unhandled operator {op} (lets and mode tests must be resolved first)")


# ---------------------------------------------------------------- per-mode-vector code


@dataclass(frozen=True)
class JumpRef:
    """A jump enabled by the vector code: which automaton, which IR jump, the target mode index."""

    automaton: int
    jump: object  # ir.Jump
    target: int
    reset_vars: tuple[int, ...]


@dataclass
class ModeCode:
    """Everything the simulator runs while the automata are in one combination of modes."""

    modes: tuple[int, ...]
    rhs: object
    atoms: object
    monitor: object
    enabled: object
    violated: object
    resets: tuple
    jumps: tuple[JumpRef, ...]
    atom_ops: tuple[Op, ...]
    invariant_texts: tuple[str, ...]
    time_dependent: bool  # a flow, guard or invariant mentions time
    source: str
    atom_reads: tuple[int, ...] = ()  # the variables (indices) the atoms read
    rates: object = None  # rates(t, y): each atom's d/dt along the flow (its Lie derivative)
    scales: object = None  # scales(t, y): per atom max(|lhs|, |rhs|)
    rate_ok: tuple[bool, ...] = ()  # which atoms have a rate (the others: abs, min, max, if, ...)
    atom_exact: tuple[bool, ...] = ()  # which atoms read no variable (only time and parameters)
    rate_reads: tuple[int, ...] = ()  # the variables (indices) the rates read


def _unpack(n: int) -> str:
    if n == 0:
        return ""
    names = ", ".join(f"v{i}" for i in range(n))
    return f"{names}, = y.tolist()" if n == 1 else f"{names} = y.tolist()"


class CodeGenerator:
    """Compiles (and caches) the functions of each visited combination of modes."""

    def __init__(self, system: System):
        self.system = system
        self.var_index = {v.name: v.index for v in system.variables}
        self.param_names = tuple(system.parameters)
        self.param_index = {p: i for i, p in enumerate(self.param_names)}
        self.consts = {c.name: c.value.value for c in system.constants.values()}
        self._factories: dict[tuple[int, ...], tuple[object, dict]] = {}
        self._inlined: dict[int, Expr] = {}

    def _inline(self, e: Expr) -> Expr:
        key = id(e)
        if key not in self._inlined:
            self._inlined[key] = self.system.inline(e)
        return self._inlined[key]

    def factory(self, modes: tuple[int, ...]):
        """(factory, info) for a mode vector; ``factory(*param_values)`` gives the functions."""
        if modes not in self._factories:
            self._factories[modes] = self._build(modes)
        return self._factories[modes]

    def parts(self, modes: tuple[int, ...]) -> dict:
        """The specialized IR of a mode vector: flows, guards, invariants, resets and atoms."""
        system = self.system
        names = {a.name: a.modes[m].name for a, m in zip(system.automata, modes)}
        n = len(system.variables)

        def spec(e: Expr) -> Expr:
            return specialize(self._inline(e), names, self.consts)

        # flows: each variable from the current mode of the automaton that owns its flows
        derivs: list[Expr] = [num(0)] * n
        for a, m in zip(system.automata, modes):
            for var_name, flow in a.modes[m].flows.items():
                derivs[self.var_index[var_name]] = spec(flow)
        # jumps in priority order, invariants of all current modes
        jumps: list[JumpRef] = []
        guards: list[Expr] = []
        reset_exprs: list[list[tuple[int, Expr]]] = []
        invariants: list[Expr] = []
        invariant_texts: list[str] = []
        for ai, (a, m) in enumerate(zip(system.automata, modes)):
            mode = a.modes[m]
            for inv in mode.invariants:
                invariants.append(spec(inv.expr))
                invariant_texts.append(f"'{inv.text}' of {a.name}.{mode.name}")
            for j in mode.jumps:
                g = spec(j.guard.expr)
                if g.op is Op.BOOL and not g.payload:
                    continue  # can never fire in this combination of modes
                target = a.mode_names.index(j.target)
                rs = [(self.var_index[v], spec(e)) for v, e in j.resets]
                jumps.append(JumpRef(ai, j, target, tuple(i for i, _ in rs)))
                guards.append(g)
                reset_exprs.append(rs)
        # atoms: the state- or time-dependent comparisons of guards and invariants
        atom_list: list[Expr] = []
        atom_keys: dict[Expr, int] = {}
        for cond in guards + invariants:
            for atom in atoms_of(cond):
                if atom not in atom_keys:
                    atom_keys[atom] = len(atom_list)
                    atom_list.append(atom)
        time_dependent = any(any(x.op is Op.TIME for x in walk(c)) for c in guards + invariants + derivs)
        return {
            "rates": _atom_rates(atom_list, derivs, system),
            "derivs": derivs,
            "jumps": jumps,
            "guards": guards,
            "reset_exprs": reset_exprs,
            "invariants": invariants,
            "invariant_texts": invariant_texts,
            "atom_list": atom_list,
            "atom_keys": atom_keys,
            "time_dependent": time_dependent,
        }

    def _build(self, modes: tuple[int, ...]):
        p = self.parts(modes)
        n = len(self.system.variables)
        derivs, atom_list, guards, invariants = p["derivs"], p["atom_list"], p["guards"], p["invariants"]
        jumps, invariant_texts, time_dependent = p["jumps"], p["invariant_texts"], p["time_dependent"]
        source = self._source(n, derivs, atom_list, p["atom_keys"], guards, invariants, p["reset_exprs"], p["rates"])
        namespace = dict(_NAMESPACE)
        code = compile(source, "<hybridlang generated>", "exec")
        exec(code, namespace)  # the source is ours alone: see the module docstring
        info = {
            "jumps": tuple(jumps),
            "atom_ops": tuple(a.op for a in atom_list),
            "atom_exprs": tuple(atom_list),
            "invariant_texts": tuple(invariant_texts),
            "time_dependent": time_dependent,
            "source": source,
            "atom_reads": tuple(sorted({self.var_index[name] for a in atom_list for name in symbols(a, Op.VAR)})),
            "guards": tuple(guards),  # the conditions as compiled: their atoms are the nodes of atom_exprs
            "invariants": tuple(invariants),
            "rate_ok": tuple(r is not None for r in p["rates"]),
            "atom_exact": tuple(not symbols(a, Op.VAR) for a in atom_list),
            "rate_reads": tuple(
                sorted({self.var_index[name] for r in p["rates"] if r is not None for name in symbols(r, Op.VAR)})
            ),
        }
        return namespace["_factory"], info

    def _source(self, n, derivs, atom_list, atom_keys, guards, invariants, reset_exprs, rates=()) -> str:
        params = ", ".join(f"p{i}" for i in range(len(self.param_names)))
        unpack = _unpack(n)
        lines = [f"def _factory({params}):"]

        def function(header: str, roots: list[Expr], body) -> None:
            em = _Emitter(self.var_index, self.param_index, self.consts)
            em.prepare(roots)
            lines.append(f"    def {header}:")
            if unpack:
                lines.append(f"        {unpack}")
            for line in em.lines:
                lines.append(f"        {line}")
            for line in body(em):
                lines.append(f"        {line}")

        function("rhs(t, y)", derivs, lambda em: [f"return [{', '.join(em.expr(d) for d in derivs)}]" if n else "return []"])

        def g_text(em: _Emitter, atom: Expr) -> str:
            return f"({em.expr(atom.args[0])} - {em.expr(atom.args[1])})"

        atom_roots = [x for a in atom_list for x in a.args]
        function(
            "atoms(t, y)",
            atom_roots,
            lambda em: [f"return ({''.join(g_text(em, a) + ', ' for a in atom_list)})"],
        )

        # the atoms' time derivatives along the flow (0.0 where an atom has none: see rate_ok), and
        # the larger magnitude of each atom's two sides (the scale of its rounding and integration error)
        rate_roots = [r for r in rates if r is not None]
        function(
            "rates(t, y)",
            rate_roots,
            lambda em: [f"return ({''.join((em.expr(r) if r is not None else '0.0') + ', ' for r in rates)})"],
        )
        function(
            "scales(t, y)",
            atom_roots,
            lambda em: [f"return ({''.join(f'max(abs({em.expr(a.args[0])}), abs({em.expr(a.args[1])})), ' for a in atom_list)})"],
        )

        def monitor_body(em: _Emitter) -> list[str]:
            out = []
            if n:
                out.append(f"if ({' + '.join(f'0.0 * v{i}' for i in range(n))}) != 0.0:")
                out.append("    return -1")
            if not atom_list:
                out.append("return 0")
                return out
            for k, a in enumerate(atom_list):
                out.append(f"g{k} = {g_text(em, a)}")
            bits = " | ".join(f"((g{k} {_TRACK[a.op]} 0.0) << {k})" for k, a in enumerate(atom_list))
            out.append(f"return {bits}")
            return out

        function("monitor(t, y)", atom_roots, monitor_body)

        def truth_body(em: _Emitter, conditions: list[Expr], on_true: str) -> list[str]:
            out = []
            for k, a in enumerate(atom_list):
                # f[k] is None, or the value the atom takes at an event instant (see the engine)
                out.append(f"a{k} = ({g_text(em, a)} {_COMPARE[a.op]} 0.0) if f[{k}] is None else f[{k}]")
                em.atom_names[a] = f"a{k}"
            for i, c in enumerate(conditions):
                test = em.expr(c)
                out.append(f"if {test if on_true == 'hold' else f'not {test}'}:")
                out.append(f"    return {i}")
            out.append("return -1")
            return out

        # Atoms are named before conditions are printed, so each condition reads a0, a1, ...
        function("enabled(t, y, f)", atom_roots, lambda em: truth_body(em, guards, "hold"))
        function("violated(t, y, f)", atom_roots, lambda em: truth_body(em, invariants, "fail"))
        reset_names = []
        for j, rs in enumerate(reset_exprs):

            def reset_body(em: _Emitter, rs=rs) -> list[str]:
                new = {i: em.expr(e) for i, e in rs}
                values = ", ".join(new.get(i, f"v{i}") for i in range(n))
                return [f"return [{values}]"]

            function(f"reset{j}(t, y)", [e for _, e in rs], reset_body)
            reset_names.append(f"reset{j}")
        resets = "(" + "".join(f"{r}, " for r in reset_names) + ")"
        lines.append(f"    return rhs, atoms, monitor, enabled, violated, {resets}, rates, scales")
        return "\n".join(lines) + "\n"

    def mode_code(self, modes: tuple[int, ...], param_values: Sequence[float]) -> ModeCode:
        factory, info = self.factory(modes)
        rhs, atoms, monitor, enabled, violated, resets, rates, scales = factory(*param_values)  # type: ignore[operator]
        return ModeCode(
            modes=modes,
            rhs=rhs,
            atoms=atoms,
            monitor=monitor,
            enabled=enabled,
            violated=violated,
            resets=resets,
            jumps=info["jumps"],
            atom_ops=info["atom_ops"],
            invariant_texts=info["invariant_texts"],
            time_dependent=info["time_dependent"],
            source=info["source"],
            atom_reads=info["atom_reads"],
            rates=rates,
            scales=scales,
            rate_ok=info["rate_ok"],
            atom_exact=info["atom_exact"],
            rate_reads=info["rate_reads"],
        )
