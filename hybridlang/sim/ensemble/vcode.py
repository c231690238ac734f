"""IR -> numpy functions over many trajectories at once, one set per combination of modes.

The ensemble engine integrates every live trajectory of one combination of modes with one call:
``rhs(t, Y, P)`` takes the times (shape (m,)), the states (shape (n, m), one column per
trajectory) and the parameter values (one array of shape (m,) per parameter) and returns the
derivatives (n, m); ``atoms(t, Y, P)`` returns g = lhs - rhs of every atom of the mode vector,
shape (k, m), in the order of the scalar code (``codegen.ModeCode.atom_ops``), so atom k means
the same comparison in both. Jumps, resets and guards are not vectorized: they run per
trajectory through the scalar code, exactly as in the single-run simulator.

As in ``codegen``, the generated source is built only from names this module chooses, float
literals and operators; no text of a spec reaches it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...ir.nodes import COMPARISONS, Op, symbols
from ..pycode import CodeGenerator, _Emitter

_NP_FUNCTIONS = {
    Op.SIN: "_np.sin",
    Op.COS: "_np.cos",
    Op.TAN: "_np.tan",
    Op.ASIN: "_np.arcsin",
    Op.ACOS: "_np.arccos",
    Op.ATAN: "_np.arctan",
    Op.ATAN2: "_np.arctan2",
    Op.SQRT: "_np.sqrt",
    Op.EXP: "_np.exp",
    Op.LOG: "_np.log",
    Op.ABS: "_np.abs",
}
_COMPARE = {Op.LT: "<", Op.LE: "<=", Op.GT: ">", Op.GE: ">=", Op.EQ: "==", Op.NE: "!="}


class _VectorEmitter(_Emitter):
    """The scalar emitter with numpy functions and element-wise logic."""

    def expr(self, e) -> str:  # noqa: C901 - one case per operator
        key = id(e)
        if key in self.temps:
            return self.temps[key]
        if e.op in COMPARISONS and e in self.atom_names:  # by structure, as in the scalar emitter
            return self.atom_names[e]
        op = e.op
        a = e.args
        if op in _NP_FUNCTIONS:
            return f"{_NP_FUNCTIONS[op]}({', '.join(self.expr(x) for x in a)})"
        if op in (Op.MIN, Op.MAX):
            fn = "_np.minimum" if op is Op.MIN else "_np.maximum"
            out = self.expr(a[0])
            for x in a[1:]:
                out = f"{fn}({out}, {self.expr(x)})"
            return out
        if op is Op.POW:
            exponent = a[1]
            if exponent.op is Op.NUM and float(exponent.payload).is_integer() and abs(float(exponent.payload)) <= 64:
                return super().expr(e)
            return f"_np.power({self.expr(a[0])}, {self.expr(a[1])})"
        if op in _COMPARE:
            return f"({self.expr(a[0])} {_COMPARE[op]} {self.expr(a[1])})"
        if op is Op.AND:
            return f"_np.logical_and({self.expr(a[0])}, {self.expr(a[1])})"
        if op is Op.OR:
            return f"_np.logical_or({self.expr(a[0])}, {self.expr(a[1])})"
        if op is Op.IMPLIES:
            return f"_np.logical_or(_np.logical_not({self.expr(a[0])}), {self.expr(a[1])})"
        if op is Op.NOT:
            return f"_np.logical_not({self.expr(a[0])})"
        if op is Op.ITE:
            return f"_np.where({self.expr(a[0])}, {self.expr(a[1])}, {self.expr(a[2])})"
        if op is Op.TIME:
            return "t"
        if op is Op.PARAM:
            return f"p{self.param_index[e.payload]}"
        return super().expr(e)  # numbers, variables, constants, + - * /, negation: as in the scalar code


@dataclass(frozen=True)
class VectorCode:
    """The vectorized flow and atoms of one combination of modes."""

    modes: tuple[int, ...]
    rhs: object  # rhs(t, Y, P) -> (n, m)
    atoms: object  # atoms(t, Y, P) -> (k, m)
    atom_ops: tuple[Op, ...]
    source: str
    # guards(t, Y, P, HF, FV) -> (m,) the first enabled jump or -1; violated(...) -> the first
    # invariant that fails or -1. Atom k takes FV[k] where HF[k] (the engine's crossing and
    # boundary flags), else (lhs - rhs) op 0.
    guards: object = None
    violated: object = None
    resets: tuple = ()  # reset_j(t, Y, P) -> (n, m) the state after jump j
    atom_sides: tuple = ()  # (lhs, rhs) of each atom
    reset_vars: tuple = ()  # the variables each jump resets
    jumps: tuple = ()  # codegen.JumpRef of each jump
    invariant_texts: tuple = ()
    time_dependent: bool = False
    atom_reads: tuple = ()  # the variables (indices) the atoms read; atoms(t, Y, P) reads only these rows of Y
    rates: object = None  # rates(t, Y, P) -> (k, m): each atom's derivative along the flow (0 where it has none)
    rate_ok: tuple = ()  # which atoms have a rate
    scales: object = None  # scales(t, Y, P) -> (k, m): each atom's max(|lhs|, |rhs|) (codegen's scales)
    atom_exact: tuple = ()  # which atoms read no variable


class VectorCodeGenerator:
    """Compiles (and caches) the vectorized functions of each visited combination of modes."""

    def __init__(self, codegen: CodeGenerator):
        self.codegen = codegen
        self.n = len(codegen.system.variables)
        self._cache: dict[tuple[int, ...], VectorCode] = {}

    def code(self, modes: tuple[int, ...]) -> VectorCode:
        code = self._cache.get(modes)
        if code is None:
            code = self._cache[modes] = self._build(modes)
        return code

    def _build(self, modes: tuple[int, ...]) -> VectorCode:
        cg = self.codegen
        parts = cg.parts(modes)
        derivs, atom_list = parts["derivs"], parts["atom_list"]
        n = self.n
        n_params = len(cg.param_names)
        lines = []
        unpack = f"    {', '.join(f'v{i}' for i in range(n))}, = Y" if n else ""
        params = f"    {', '.join(f'p{i}' for i in range(n_params))}, = P" if n_params else ""

        def function(header: str, roots, body) -> None:
            em = _VectorEmitter(cg.var_index, cg.param_index, cg.consts)
            em.prepare(roots)
            lines.append(f"def {header}:")
            for line in (unpack, params):
                if line:
                    lines.append(line)
            for line in em.lines:
                lines.append(f"    {line}")
            for line in body(em):
                lines.append(f"    {line}")

        def rhs_body(em):
            out = [f"out = _np.empty(({n}, t.shape[0]))"]
            for i, d in enumerate(derivs):
                out.append(f"out[{i}] = {em.expr(d)}")
            out.append("return out")
            return out

        function("rhs(t, Y, P)", derivs, rhs_body)

        def atoms_body(em):
            out = [f"out = _np.empty(({len(atom_list)}, t.shape[0]))"]
            for k, atom in enumerate(atom_list):
                out.append(f"out[{k}] = ({em.expr(atom.args[0])} - {em.expr(atom.args[1])})")
            out.append("return out")
            return out

        atom_roots = [x for atom in atom_list for x in atom.args]
        function("atoms(t, Y, P)", atom_roots, atoms_body)
        rates = parts["rates"]

        def rates_body(em):
            out = [f"out = _np.zeros(({len(atom_list)}, t.shape[0]))"]
            for k, r in enumerate(rates):
                if r is not None:
                    out.append(f"out[{k}] = {em.expr(r)}")
            out.append("return out")
            return out

        function("rates(t, Y, P)", [r for r in rates if r is not None], rates_body)

        def scales_body(em):
            out = [f"out = _np.empty(({len(atom_list)}, t.shape[0]))"]
            for k, atom in enumerate(atom_list):
                out.append(f"out[{k}] = _np.maximum(_np.abs({em.expr(atom.args[0])}), _np.abs({em.expr(atom.args[1])}))")
            out.append("return out")
            return out

        function("scales(t, Y, P)", atom_roots, scales_body)

        def truth_body(em, conditions, hold: bool):
            out = []
            for k, atom in enumerate(atom_list):
                out.append(
                    f"a{k} = _np.where(HF[{k}], FV[{k}], ({em.expr(atom.args[0])} - {em.expr(atom.args[1])}) {_COMPARE[atom.op]} 0.0)"
                )
                em.atom_names[atom] = f"a{k}"
            out.append("res = _np.full(t.shape[0], -1)")
            for i in reversed(range(len(conditions))):
                test = em.expr(conditions[i])
                out.append(f"res = _np.where({test if hold else f'_np.logical_not({test})'}, {i}, res)")
            out.append("return res")
            return out

        function("guards(t, Y, P, HF, FV)", atom_roots, lambda em: truth_body(em, parts["guards"], True))
        function("violated(t, Y, P, HF, FV)", atom_roots, lambda em: truth_body(em, parts["invariants"], False))
        reset_names = []
        for j, rs in enumerate(parts["reset_exprs"]):

            def reset_body(em, rs=rs):
                out = ["out = Y.copy()"]
                for i, e in rs:
                    out.append(f"out[{i}] = {em.expr(e)}")
                return out + ["return out"]

            function(f"reset{j}(t, Y, P)", [e for _, e in rs], reset_body)
            reset_names.append(f"reset{j}")
        source = "\n".join(lines) + "\n"
        namespace = {"_np": np, "__builtins__": {}}
        exec(compile(source, "<hybridlang vectorized>", "exec"), namespace)  # our source alone
        return VectorCode(
            modes,
            namespace["rhs"],
            namespace["atoms"],
            tuple(a.op for a in atom_list),
            source,
            guards=namespace["guards"],
            violated=namespace["violated"],
            resets=tuple(namespace[r] for r in reset_names),
            atom_sides=tuple((a.args[0], a.args[1]) for a in atom_list),
            reset_vars=tuple(tuple(i for i, _ in rs) for rs in parts["reset_exprs"]),
            jumps=tuple(parts["jumps"]),
            invariant_texts=tuple(parts["invariant_texts"]),
            time_dependent=parts["time_dependent"],
            atom_reads=tuple(sorted({cg.var_index[name] for a in atom_list for name in symbols(a, Op.VAR)})),
            rates=namespace["rates"],
            rate_ok=tuple(r is not None for r in rates),
            scales=namespace["scales"],
            atom_exact=tuple(not symbols(a, Op.VAR) for a in atom_list),
        )
