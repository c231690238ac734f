"""Properties on one simulated run: vectorized evaluation, robustness, and per-kind verdicts.

``Trace`` holds a run's samples (time, state, modes; both states at each jump instant). Over it,
``values`` evaluates any IR expression at every sample at once (reals as floats, conditions as
booleans; no real value -> NaN, and every comparison with NaN is false, as in ``evaluate``), and
``robustness`` gives the quantitative semantics of a condition:

    a <= b, a < b    b - a            a >= b, a > b    a - b
    a == b           -|a - b|         a != b           |a - b|
    p and q          min              p or q           max
    not p            -p               p implies q      max(-p, q)
    mode test        +-BIG            if c then p else q   p where c holds, else q

Ties are broken by the boolean value, node by node: a true node never has a negative margin and
a false one always has a negative margin (``-TINY`` at least), so ``robustness < 0`` exactly
where the condition is false (a strict ``<`` at equality, ``!=`` at equality, NaN operands).

``monitor(run, prop, system, until)`` applies a property's kind to the samples with t <= T
(T = the property's ``within``, else ``until``) and returns ``(holds, time, robustness)``; the
returned ``Outcome`` also carries the sample index, a scale for margins and a one-line
explanation. The failure instant is the first failing *sample*: sample finely (the falsifier
uses T / 2000) to find it precisely.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import InternalError
from ...ir.nodes import COMPARISONS, Expr, Op, Property, PropertyKind, System, Type
from ...ir.printer import to_source
from ...sim.result import Run, Status

BIG = 1e12  # the margin of a mode test or a boolean constant: larger than any physical margin
TINY = float(np.nextafter(0.0, -1.0))  # the margin of a false condition at a tie (a negative subnormal)

_REAL_UNARY = {
    Op.SIN: np.sin,
    Op.COS: np.cos,
    Op.TAN: np.tan,
    Op.ASIN: np.arcsin,
    Op.ACOS: np.arccos,
    Op.ATAN: np.arctan,
    Op.SQRT: np.sqrt,
    Op.EXP: np.exp,
    Op.LOG: np.log,
    Op.ABS: np.abs,
    Op.NEG: np.negative,
}
_REAL_BINARY = {
    Op.ADD: np.add,
    Op.SUB: np.subtract,
    Op.MUL: np.multiply,
    Op.DIV: np.divide,
    Op.POW: np.power,
    Op.ATAN2: np.arctan2,
    Op.MIN: np.minimum,
    Op.MAX: np.maximum,
}
_COMPARE = {
    Op.LT: np.less,
    Op.LE: np.less_equal,
    Op.GT: np.greater,
    Op.GE: np.greater_equal,
    Op.EQ: np.equal,
    Op.NE: np.not_equal,
}
_SYMBOL = {Op.LT: "<", Op.LE: "<=", Op.GT: ">", Op.GE: ">=", Op.EQ: "==", Op.NE: "!="}
_NEGATED = {Op.LT: ">=", Op.LE: ">", Op.GT: "<=", Op.GE: "<", Op.EQ: "!=", Op.NE: "=="}


class Trace:
    """A run's samples as arrays: ``time`` (n,), ``values`` (n, variables), ``modes`` per automaton."""

    def __init__(
        self,
        system: System,
        time: np.ndarray,
        values: np.ndarray,
        modes: dict[str, np.ndarray],
        params: dict[str, float],
    ):
        self.system = system
        self.time = np.asarray(time, dtype=float)
        self.values = np.asarray(values, dtype=float).reshape(len(self.time), len(system.variables))
        self.modes = modes
        self.params = dict(params)
        self.index = {v.name: v.index for v in system.variables}

    def __len__(self) -> int:
        return len(self.time)

    @classmethod
    def from_run(cls, run: Run, system: System) -> Trace:
        s = run.samples
        order = [s.variables.index(v.name) for v in system.variables]
        values = s.values[:, order] if len(s.time) else np.zeros((0, len(order)))
        modes = {a: np.array(s.mode_of(a), dtype=object) for a in s.automata}
        return cls(system, s.time, values, modes, run.params)

    def upto(self, end: float) -> Trace:
        """The samples with time <= end (to rounding)."""
        keep = self.time <= end + 1e-12 * max(1.0, abs(end))
        return self.select(keep)

    def select(self, keep: np.ndarray) -> Trace:
        return Trace(self.system, self.time[keep], self.values[keep], {a: m[keep] for a, m in self.modes.items()}, self.params)

    def extended(self, times: np.ndarray) -> Trace:
        """The trace with the last state (and modes) held at the extra ``times``."""
        if not len(times) or not len(self.time):
            return self
        k = len(times)
        return Trace(
            self.system,
            np.concatenate([self.time, times]),
            np.vstack([self.values, np.repeat(self.values[-1:], k, axis=0)]),
            {a: np.concatenate([m, np.repeat(m[-1:], k)]) for a, m in self.modes.items()},
            self.params,
        )

    def mode_text(self, k: int) -> str:
        return ", ".join(f"{a}.{m[k]}" for a, m in self.modes.items())


class _Walker:
    """Evaluates expressions over one trace; results are memoized per node and per let."""

    def __init__(self, trace: Trace):
        self.trace = trace
        self.system = trace.system
        self.n = len(trace)
        self._values: dict[int, np.ndarray] = {}
        self._robust: dict[int, np.ndarray] = {}
        self._let_values: dict[str, np.ndarray] = {}
        self._let_robust: dict[str, np.ndarray] = {}
        self._keep: list[Expr] = []  # keep memoized nodes alive so their ids stay unique
        self.scale = 1.0  # the largest finite comparison operand seen

    def full(self, x, dtype=float) -> np.ndarray:
        return np.full(self.n, x, dtype=dtype)

    # ------------------------------------------------------------ values

    def value(self, e: Expr) -> np.ndarray:
        key = id(e)
        out = self._values.get(key)
        if out is None:
            with np.errstate(all="ignore"):
                out = self._value(e)
            self._values[key] = out
            self._keep.append(e)
        return out

    def _value(self, e: Expr) -> np.ndarray:
        op = e.op
        t = self.trace
        if op is Op.NUM:
            return self.full(float(e.payload))
        if op is Op.BOOL:
            return self.full(bool(e.payload), bool)
        if op is Op.PI:
            return self.full(math.pi)
        if op is Op.TIME:
            return t.time
        if op is Op.VAR:
            return t.values[:, t.index[e.payload]]
        if op is Op.PARAM:
            return self.full(float(t.params[e.payload]))
        if op is Op.CONST:
            return self.full(self.system.constants[e.payload].value.value)
        if op is Op.LET:
            name = e.payload
            if name not in self._let_values:
                self._let_values[name] = self.value(self.system.lets[name].expr)
            return self._let_values[name]
        if op is Op.MODE:
            automaton, mode = e.payload
            return np.asarray(t.modes[automaton] == mode, dtype=bool)
        if op in _REAL_UNARY:
            return _REAL_UNARY[op](self.value(e.args[0]))
        if op in _REAL_BINARY:
            a, b = self.value(e.args[0]), self.value(e.args[1])
            if op is Op.POW:
                return _power(a, b)
            return _REAL_BINARY[op](a, b)
        if op in _COMPARE:
            return _COMPARE[op](self.value(e.args[0]), self.value(e.args[1]))
        if op is Op.NOT:
            return ~self.value(e.args[0])
        if op is Op.AND:
            return self.value(e.args[0]) & self.value(e.args[1])
        if op is Op.OR:
            return self.value(e.args[0]) | self.value(e.args[1])
        if op is Op.IMPLIES:
            return ~self.value(e.args[0]) | self.value(e.args[1])
        if op is Op.ITE:
            return np.where(self.value(e.args[0]), self.value(e.args[1]), self.value(e.args[2]))
        raise InternalError(f"monitor: unhandled operator {op}")

    # ------------------------------------------------------------ robustness

    def robust(self, e: Expr) -> np.ndarray:
        key = id(e)
        out = self._robust.get(key)
        if out is None:
            with np.errstate(all="ignore"):
                raw = self._robust_raw(e)
                raw = np.nan_to_num(np.asarray(raw, dtype=float), nan=-BIG, posinf=BIG, neginf=-BIG)
                truth = self.value(e)
                out = np.clip(np.where(truth, np.maximum(raw, 0.0), np.minimum(raw, TINY)), -BIG, BIG)
            self._robust[key] = out
            self._keep.append(e)
        return out

    def _robust_raw(self, e: Expr) -> np.ndarray:
        op = e.op
        if e.type is not Type.BOOL:
            raise InternalError(f"robustness of a real expression {to_source(e)}")
        if op in (Op.BOOL, Op.MODE):
            return np.where(self.value(e), BIG, -BIG)
        if op is Op.LET:
            name = e.payload
            if name not in self._let_robust:
                self._let_robust[name] = self.robust(self.system.lets[name].expr)
            return self._let_robust[name]
        if op in COMPARISONS:
            a, b = self.value(e.args[0]), self.value(e.args[1])
            finite = np.concatenate([np.abs(a[np.isfinite(a)]), np.abs(b[np.isfinite(b)])])
            if len(finite):
                self.scale = max(self.scale, float(finite.max()))
            if op in (Op.LT, Op.LE):
                return b - a
            if op in (Op.GT, Op.GE):
                return a - b
            if op is Op.EQ:
                return -np.abs(a - b)
            return np.abs(a - b)
        if op is Op.NOT:
            return -self.robust(e.args[0])
        if op is Op.AND:
            return np.minimum(self.robust(e.args[0]), self.robust(e.args[1]))
        if op is Op.OR:
            return np.maximum(self.robust(e.args[0]), self.robust(e.args[1]))
        if op is Op.IMPLIES:
            return np.maximum(-self.robust(e.args[0]), self.robust(e.args[1]))
        if op is Op.ITE:
            return np.where(self.value(e.args[0]), self.robust(e.args[1]), self.robust(e.args[2]))
        raise InternalError(f"monitor: no robustness for operator {op}")

    # ------------------------------------------------------------ explanations

    def why(self, e: Expr, k: int) -> str:
        """Why condition ``e`` has its value at sample ``k``: the decisive comparison or mode test."""
        op = e.op
        if op is Op.LET:
            return self.why(self.system.lets[e.payload].expr, k)
        if op is Op.NOT:
            return self.why(e.args[0], k)
        if op is Op.AND:
            r0, r1 = self.robust(e.args[0])[k], self.robust(e.args[1])[k]
            return self.why(e.args[0] if r0 <= r1 else e.args[1], k)
        if op is Op.OR:
            r0, r1 = self.robust(e.args[0])[k], self.robust(e.args[1])[k]
            return self.why(e.args[0] if r0 >= r1 else e.args[1], k)
        if op is Op.IMPLIES:
            a, b = e.args
            if self.value(e)[k]:
                return self.why(b, k) if self.value(b)[k] else self.why(a, k)
            return f"{self.why(a, k)} and {self.why(b, k)}"
        if op is Op.ITE:
            return self.why(e.args[1] if self.value(e.args[0])[k] else e.args[2], k)
        if op is Op.MODE:
            automaton, mode = e.payload
            actual = self.trace.modes[automaton][k]
            return f"{automaton}.{mode}" if actual == mode else f"not {automaton}.{mode} ({automaton} is in {actual})"
        if op is Op.BOOL:
            return "true" if e.payload else "false"
        if op in COMPARISONS:
            a, b = e.args
            va, vb = self.value(a)[k], self.value(b)[k]
            sym = _SYMBOL[op] if self.value(e)[k] else _NEGATED[op]
            left = f"{to_source(a)} = {va:.6g}" if _varies(a) else f"{va:.6g}"
            right = f"{to_source(b)} = {vb:.6g}" if _varies(b) else f"{vb:.6g}"
            return f"{left} {sym} {right}"
        return to_source(e)


def _varies(e: Expr) -> bool:
    """Whether ``e`` is more than a constant (its text says more than its value)."""
    return any(node.op in (Op.VAR, Op.TIME, Op.LET, Op.PARAM) for node in _nodes(e))


def _nodes(e: Expr):
    stack = [e]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(node.args)


def _power(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.power(a, b)
    zero_neg = (a == 0) & (b < 0)
    if np.any(zero_neg):
        out = np.where(zero_neg, np.nan, out)
    return out


# ---------------------------------------------------------------- public API


def values(expr: Expr, trace: Trace) -> np.ndarray:
    """``expr`` at every sample of ``trace``: floats (NaN where no real value) or booleans."""
    return _Walker(trace).value(expr)


def robustness(expr: Expr, trace: Trace) -> np.ndarray:
    """The robustness of condition ``expr`` at every sample: < 0 exactly where it is false."""
    return _Walker(trace).robust(expr)


@dataclass(frozen=True)
class Outcome:
    """A property on one run. Unpacks as ``holds, time, robustness``.

    ``holds``: always — no sample fails; eventually — a sample with t <= T satisfies it and the
    run did not stop before; reachable — a sample with t <= T satisfies it.
    ``time``: always — the first failing sample (None when it holds); eventually — the first
    hit, else T, or the instant the run stopped (a failure) before T; reachable — the first hit
    (None when not hit). ``robustness``: always — the minimum over samples; eventually and
    reachable — the maximum. ``index``: the sample the explanation is about (None if none).
    ``stopped``: the run failed (Zeno, invariant, non-finite, integrator) before T.
    """

    kind: PropertyKind
    holds: bool
    time: float | None
    robustness: float
    bound: float
    index: int | None
    scale: float
    stopped: bool
    explanation: str

    def __iter__(self):
        return iter((self.holds, self.time, self.robustness))


def bound_of(prop: Property, until: float) -> float:
    """T: the property's ``within`` if it has one, else ``until``."""
    return float(prop.within.value) if prop.within is not None else float(until)


def monitor(run: Run, prop: Property, system: System, until: float, *, extend: float = 0.0) -> Outcome:
    """``prop`` on ``run`` over the instants t <= T (T = ``within`` or ``until``, plus ``extend``)."""
    end = bound_of(prop, until) + extend
    trace = Trace.from_run(run, system).upto(end)
    stopped = not run.ok and run.time < end - 1e-12 * max(1.0, end)
    if run.status is Status.AT_REST and run.time < end and len(trace):
        # nothing changes any more: the last state holds up to T (on a grid if P reads time)
        if Op.TIME in {n.op for n in _nodes(system.inline(prop.condition.expr))}:
            step = end / 2000 if end > 0 else 0.0
            extra = np.arange(run.time + step, end, step) if step > 0 else np.zeros(0)
            extra = np.append(extra, end)
        else:
            extra = np.array([end])
        trace = trace.extended(extra)
    return monitor_trace(trace, prop, end, stopped=stopped, stop_time=run.time, stop_text=_stop_text(run))


def monitor_trace(
    trace: Trace, prop: Property, end: float, *, stopped: bool = False, stop_time: float | None = None, stop_text: str = ""
) -> Outcome:
    """``prop`` on the samples of ``trace`` (already cut at T = ``end``)."""
    walker = _Walker(trace)
    expr = prop.condition.expr
    if not len(trace):
        raise InternalError("monitor: a run without samples")
    r = walker.robust(expr)
    truth = walker.value(expr)
    kind = prop.kind
    if kind is PropertyKind.ALWAYS:
        rob = float(r.min())
        bad = np.flatnonzero(~truth)
        if len(bad):
            k = int(bad[0])
            t = float(trace.time[k])
            text = f"{walker.why(expr, k)} at t = {t:.6g} in {trace.mode_text(k)}"
            return Outcome(kind, False, t, rob, end, k, walker.scale, stopped, text)
        text = f"holds at every sample with t <= {trace.time[-1]:.6g} (margin {rob:.6g})"
        if stopped:
            text += f"; the run stopped there: {stop_text}"
        return Outcome(kind, True, None, rob, end, None, walker.scale, stopped, text)
    rob = float(r.max())
    hits = np.flatnonzero(truth)
    if len(hits):
        k = int(hits[0])
        t = float(trace.time[k])
        text = f"holds at t = {t:.6g}: {walker.why(expr, k)} in {trace.mode_text(k)}"
        return Outcome(kind, True, t, rob, end, k, walker.scale, stopped, text)
    k = int(np.argmax(r))
    closest = f"closest at t = {trace.time[k]:.6g}: {walker.why(expr, k)} in {trace.mode_text(k)}"
    if kind is PropertyKind.EVENTUALLY and stopped:
        t = float(stop_time)
        text = f"the run stopped at t = {t:.6g} before the property held ({stop_text}); {closest}"
        return Outcome(kind, False, t, rob, end, k, walker.scale, stopped, text)
    if kind is PropertyKind.EVENTUALLY:
        return Outcome(kind, False, end, rob, end, k, walker.scale, stopped, f"not within t <= {end:g}: {closest}")
    text = f"not reached with t <= {trace.time[-1]:.6g}: {closest}"
    if stopped:
        text += f"; the run stopped there: {stop_text}"
    return Outcome(kind, False, None, rob, end, k, walker.scale, stopped, text)


def _stop_text(run: Run) -> str:
    return f"{run.status.value}: {run.message}" if not run.ok else ""
