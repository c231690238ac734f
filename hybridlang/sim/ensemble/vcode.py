"""IR -> numpy functions over many trajectories at once, one set per combination of modes.

The ensemble engine integrates every live trajectory of one combination of modes with one call:
``rhs(t, Y, P)`` takes the times (shape (m,)), the states (shape (n, m), one column per
trajectory) and the parameter values (one array of shape (m,) per parameter) and returns the
derivatives (n, m); ``atoms(t, Y, P)`` returns g = lhs - rhs of every atom of the mode vector,
shape (k, m), in the order of the scalar code (``pycode.ModeCode.atom_ops``), so atom k means
the same comparison in both; ``guards``, ``violated`` and the resets are vectorized too.

The expressions are written by the scalar code's one emitter walker (``pycode.PythonEmitter``);
``NumpyEmitter`` changes only its tables: numpy's function names, element-wise logic, ``where``
for ``if``. As in ``pycode``, the generated source is built only from names these modules
choose, float literals and operators; no text of a spec reaches it.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...ir.nodes import Expr, Op, symbols
from ..pycode import CodeGenerator, ModeParts, ModeSource, PythonEmitter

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
    Op.MIN: "_np.minimum",
    Op.MAX: "_np.maximum",
}


class NumpyEmitter(PythonEmitter):
    """The scalar emitter over arrays (one element per trajectory): numpy's functions, element-wise
    logic and ``where`` for ``if``; numbers, variables, arithmetic and comparisons as in the
    scalar code."""

    FUNCTIONS = _NP_FUNCTIONS
    POWER = "_np.power"
    CONNECTIVES = {
        Op.AND: "_np.logical_and({0}, {1})",
        Op.OR: "_np.logical_or({0}, {1})",
        Op.IMPLIES: "_np.logical_or(_np.logical_not({0}), {1})",
        Op.NOT: "_np.logical_not({0})",
        Op.ITE: "_np.where({0}, {1}, {2})",
    }
    # atom k's truth: the engine's crossing and boundary flags HF[k] force the value FV[k]
    ATOM_TRUTH = "_np.where(HF[{k}], FV[{k}], {test})"


VectorFunction = Callable[..., np.ndarray]  # generated: (t, Y, P, ...) -> an array with a column per run


@dataclass(frozen=True)
class VectorCode:
    """The vectorized flow and atoms of one combination of modes."""

    modes: tuple[int, ...]
    rhs: VectorFunction  # rhs(t, Y, P) -> (n, m)
    atoms: VectorFunction  # atoms(t, Y, P) -> (k, m)
    atom_ops: tuple[Op, ...]
    source: str
    # guards(t, Y, P, HF, FV) -> (m,) the first enabled jump or -1; violated(...) -> the first
    # invariant that fails or -1. Atom k takes FV[k] where HF[k] (the engine's crossing and
    # boundary flags), else (lhs - rhs) op 0.
    guards: VectorFunction
    violated: VectorFunction
    rates: VectorFunction  # rates(t, Y, P) -> (k, m): each atom's derivative along the flow (0 where it has none)
    scales: VectorFunction  # scales(t, Y, P) -> (k, m): each atom's max(|lhs|, |rhs|) (codegen's scales)
    resets: tuple[VectorFunction, ...] = ()  # reset_j(t, Y, P) -> (n, m) the state after jump j
    atom_sides: tuple = ()  # (lhs, rhs) of each atom
    reset_vars: tuple = ()  # the variables each jump resets
    jumps: tuple = ()  # codegen.JumpRef of each jump
    invariant_texts: tuple = ()
    time_dependent: bool = False
    atom_reads: tuple = ()  # the variables (indices) the atoms read; atoms(t, Y, P) reads only these rows of Y
    rate_ok: tuple = ()  # which atoms have a rate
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
        source = _VectorSource(cg, parts).text()
        namespace: dict[str, Any] = {"_np": np, "__builtins__": {}}  # the generated functions land here
        exec(compile(source, "<hybridlang vectorized>", "exec"), namespace)  # our source alone
        atoms = parts.atoms
        return VectorCode(
            modes,
            namespace["rhs"],
            namespace["atoms"],
            tuple(a.op for a in atoms),
            source,
            guards=namespace["guards"],
            violated=namespace["violated"],
            resets=tuple(namespace[f"reset{j}"] for j in range(len(parts.reset_exprs))),
            atom_sides=tuple((a.args[0], a.args[1]) for a in atoms),
            reset_vars=tuple(tuple(i for i, _ in rs) for rs in parts.reset_exprs),
            jumps=parts.jumps,
            invariant_texts=parts.invariant_texts,
            time_dependent=parts.time_dependent,
            atom_reads=cg.reads(atoms),
            rates=namespace["rates"],
            rate_ok=tuple(r is not None for r in parts.rates),
            scales=namespace["scales"],
            atom_exact=tuple(not symbols(a, Op.VAR) for a in atoms),
        )


def _rows(alloc: str, count: int, rows: Sequence[tuple[int, str]]) -> list[str]:
    """A (count, m) array made by ``alloc`` with the given rows set, returned."""
    return [f"out = _np.{alloc}(({count}, t.shape[0]))", *(f"out[{i}] = {text}" for i, text in rows), "return out"]


class _VectorSource(ModeSource):
    """The source of one mode vector's functions over many trajectories (see the module docstring)."""

    EMITTER = NumpyEmitter

    def __init__(self, generator: CodeGenerator, parts: ModeParts):
        n, n_params = len(parts.derivs), len(generator.param_names)
        unpack = f"{', '.join(f'v{i}' for i in range(n))}, = Y" if n else ""
        params = f"{', '.join(f'p{i}' for i in range(n_params))}, = P" if n_params else ""
        super().__init__(generator, parts, [unpack, params])

    def text(self) -> str:
        return "\n".join(line for function in self.functions() for line in function) + "\n"

    def functions(self) -> list[list[str]]:
        p = self.parts
        out = [
            self.define("rhs(t, Y, P)", p.derivs, self.rhs),
            self.define("atoms(t, Y, P)", self.atom_roots, self.atoms),
            self.define("rates(t, Y, P)", [r for r in p.rates if r is not None], self.rates),
            self.define("scales(t, Y, P)", self.atom_roots, self.scales),
            self.define("guards(t, Y, P, HF, FV)", self.atom_roots, lambda em: self.first(em, p.guards, "{}")),
            self.define(
                "violated(t, Y, P, HF, FV)", self.atom_roots, lambda em: self.first(em, p.invariants, "_np.logical_not({})")
            ),
        ]
        for j, rs in enumerate(p.reset_exprs):
            out.append(self.define(f"reset{j}(t, Y, P)", [e for _, e in rs], functools.partial(self.reset, rs=rs)))
        return out

    def rhs(self, em: PythonEmitter) -> list[str]:
        derivs = self.parts.derivs
        return _rows("empty", len(derivs), [(i, em(d)) for i, d in enumerate(derivs)])

    def atoms(self, em: PythonEmitter) -> list[str]:
        atoms = self.parts.atoms
        return _rows("empty", len(atoms), [(k, em.difference(a)) for k, a in enumerate(atoms)])

    def rates(self, em: PythonEmitter) -> list[str]:
        """Each atom's derivative along the flow; 0 where it has none (see rate_ok)."""
        rates = self.parts.rates
        return _rows("zeros", len(rates), [(k, em(r)) for k, r in enumerate(rates) if r is not None])

    def scales(self, em: PythonEmitter) -> list[str]:
        atoms = self.parts.atoms
        return _rows("empty", len(atoms), [(k, em.magnitude(a)) for k, a in enumerate(atoms)])

    def first(self, em: PythonEmitter, conditions: Sequence[Expr], test: str) -> list[str]:
        """Per trajectory, the index of the first condition whose ``test`` holds, else -1."""
        out = em.name_atoms(self.parts.atoms)
        out.append("res = _np.full(t.shape[0], -1)")
        for i in reversed(range(len(conditions))):
            out.append(f"res = _np.where({test.format(em(conditions[i]))}, {i}, res)")
        return [*out, "return res"]

    def reset(self, em: PythonEmitter, rs: Sequence[tuple[int, Expr]]) -> list[str]:
        return ["out = Y.copy()", *(f"out[{i}] = {em(e)}" for i, e in rs), "return out"]
