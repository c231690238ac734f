"""Dense outputs evaluated cheaply: the values of a step's interpolant at single instants, on
Python floats where that is cheaper than numpy, with the same operations in the same order as
the interpolant's own evaluation (so the same values, bit for bit).

- ``Hermite``, ``hermite_inner``: the cubic Hermite interpolant of a step's ends and slopes, the
  first look's interpolant (at the inner fractions ``instants.INTERIOR``).
- ``evaluator``: a DOP853 dense output called at one instant without scipy's per-call checks.
  It reads scipy's private coefficients, so ``fast_dense_agrees`` checks once per process that
  it gives exactly scipy's values; where it does not, scipy's public call is used.
- ``on_floats``: DOP853's 7th-order polynomial of one step from its coefficients, on floats: the
  single run's evaluator for a few variables, and the ensemble's for one column of its arrays.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .instants import GRID_WEIGHTS, INNER_WEIGHTS, hermite_weights

FEW_READS = 8  # up to this many variables, an interpolant is evaluated on floats


class Values(list):
    """A state as a list of floats, readable by the generated code (which calls ``tolist``)."""

    def tolist(self) -> list:
        return self


class Hermite:
    """The cubic Hermite interpolant of a step's ends and slopes, evaluated like a dense output.

    ``grid()`` gives it at the scanned instants (the step's ends and the inner fractions
    ``instants.INTERIOR``) with fixed weights; ``hermite_inner`` the same numbers for a few
    variables, on floats (the same operations in the same order, so the same values)."""

    __slots__ = ("t0", "h", "y0", "hf0", "y1", "hf1")

    def __init__(self, t0: float, y0, f0, t1: float, y1, f1):
        self.t0, self.h = t0, t1 - t0
        self.y0, self.hf0, self.y1, self.hf1 = y0, self.h * f0, y1, self.h * f1

    def _combine(self, w0, w1, w2, w3):
        return (
            np.multiply.outer(self.y0, w0)
            + np.multiply.outer(self.hf0, w1)
            + np.multiply.outer(self.y1, w2)
            + np.multiply.outer(self.hf1, w3)
        )

    def __call__(self, t):
        return self._combine(*hermite_weights((np.asarray(t, dtype=float) - self.t0) / self.h))

    def grid(self) -> np.ndarray:
        return self._combine(*GRID_WEIGHTS)


def hermite_inner(reads: tuple[int, ...], h: float, y0: list, f0: list, y1: list, f1: list) -> list[Values]:
    """Hermite(t0, y0, f0, t0 + h, y1, f1).grid() at the inner instants, for the variables
    ``reads`` (the others as in y1), from the ends as floats: the same operations in the same
    order as the interpolant's numpy evaluation, so the same values."""
    return hermite_inner_code(reads)(h, y0, f0, y1, f1)


_HERMITE_CODE: dict[tuple[int, ...], Callable[..., list[Values]]] = {}


def hermite_inner_code(reads: tuple[int, ...]) -> Callable[..., list[Values]]:
    """``hermite_inner`` for the variables ``reads``, as a function of (h, y0, f0, y1, f1) written
    out (no loops, the weights as literals): the first look runs it at most steps of a run.
    Its source holds only the indices ``reads`` and the weights' exact reprs; kept per ``reads``."""
    code = _HERMITE_CODE.get(reads)
    if code is None:
        code = _HERMITE_CODE[reads] = _hermite_function(reads)
    return code


def _hermite_function(reads: tuple[int, ...]) -> Callable[..., list[Values]]:
    if not all(isinstance(j, int) and j >= 0 for j in reads):
        raise ValueError(f"variable indices, not {reads!r}")
    lines = ["def hermite_inner(h, y0, f0, y1, f1):"]
    for j in reads:
        lines.append(f"    a{j} = y0[{j}]; b{j} = h * f0[{j}]; c{j} = y1[{j}]; d{j} = h * f1[{j}]")
    for i, weights in enumerate(INNER_WEIGHTS):
        w0, w1, w2, w3 = (repr(float(w)) for w in weights)  # repr: the float itself, read back exactly
        lines.append(f"    v{i} = Values(y1)")
        for j in reads:
            lines.append(f"    v{i}[{j}] = a{j} * {w0} + b{j} * {w1} + c{j} * {w2} + d{j} * {w3}")
    lines.append(f"    return [{', '.join(f'v{i}' for i in range(len(INNER_WEIGHTS)))}]")
    namespace: dict = {"Values": Values}
    exec(compile("\n".join(lines), f"<{__name__}, hermite {reads}>", "exec"), namespace)  # indices and weights only
    return namespace["hermite_inner"]


# ---------------------------------------------------------------- DOP853's dense output

_FAST_DENSE: list[bool] = []  # whether evaluator agrees with this scipy (decided once per process)


def fast_dense_agrees() -> bool:
    """Whether ``evaluator``'s arithmetic gives exactly the values of this scipy's
    Dop853DenseOutput (it reads the interpolant's private coefficients ``F``; a scipy release
    that changes them must not change a run silently). Decided once per process on a few steps
    of two small systems; where it disagrees, every dense output is called as scipy provides it."""
    if not _FAST_DENSE:
        _FAST_DENSE.append(_self_test())
    return _FAST_DENSE[0]


def _self_test() -> bool:
    from scipy.integrate import DOP853

    def small(t, y):
        return np.array([y[1], -np.sin(y[0]) + 0.1 * np.cos(t), y[0] * y[1] - y[2]])

    def large(t, y):
        return -np.arange(1, 11) * y + np.sin(t + y[::-1])

    try:
        for rhs, y0 in ((small, np.array([1.0, 0.0, 0.5])), (large, np.linspace(-1.0, 2.0, 10))):
            solver = DOP853(rhs, 0.0, y0, 5.0, rtol=1e-9, atol=1e-12)
            for _ in range(3):
                solver.step()
                if not _agrees_on(solver.dense_output()):
                    return False
    except Exception:  # noqa: BLE001 - any surprise in scipy's internals: use its public call
        return False
    return True


def _agrees_on(dense) -> bool:
    if type(dense).__name__ != "Dop853DenseOutput" or getattr(dense, "F", None) is None:
        return False
    ts = [dense.t_old + f * (dense.t - dense.t_old) for f in (0.0, 0.13, 0.5, 0.77, 1.0)]
    full = _fast(dense)
    partial = _fast(dense, (0, 2))
    for t in ts:
        want = np.asarray(dense(t), dtype=float)
        if not np.array_equal(np.asarray(full(t), dtype=float), want):
            return False
        got = np.asarray(partial(t), dtype=float)
        if not (got[0] == want[0] and got[2] == want[2]):
            return False
    return True


def evaluator(dense, reads: tuple[int, ...] | None = None):
    """A cheaper call of a DOP853 dense output at one instant: the same arithmetic as scipy's
    Dop853DenseOutput (the same operations in the same order, so the same values), without
    its per-call checks and allocations. Other interpolants are called as they are.

    ``reads``: when given (and few), only these variables are computed, the others are 0 (for
    the atoms, which read only their own variables)."""
    F = getattr(dense, "F", None)
    if F is None or type(dense).__name__ != "Dop853DenseOutput" or not fast_dense_agrees():
        return dense
    return _fast(dense, reads)


def _fast(dense, reads: tuple[int, ...] | None = None):
    """``evaluator``'s arithmetic on a Dop853DenseOutput (see fast_dense_agrees)."""
    if reads is not None and len(reads) <= FEW_READS:
        return _on_floats_for(float(dense.t_old), float(dense.h), dense.y_old.tolist(), dense.F, reads)
    if len(dense.y_old) <= FEW_READS:  # few variables: Python floats are cheaper than numpy calls
        return on_floats(float(dense.t_old), float(dense.h), dense.y_old.tolist(), dense.F)
    return _on_arrays(dense.t_old, dense.h, dense.y_old, dense.F)


def on_floats(t_old: float, h: float, y_old: list, F: np.ndarray):
    """DOP853's dense output of one step at one instant, on floats: its coefficients ``F`` (7,
    n) as scipy's Dop853DenseOutput (and the ensemble's arrays) hold them, evaluated with
    scipy's operations in scipy's order, so the same values."""
    n = len(y_old)
    if n <= WRITTEN_OUT:
        return _written_out(tuple(range(n)), n, len(F))(t_old, h, y_old, [r.tolist() for r in F[::-1]])
    rows = [r.tolist() for r in F[::-1]]
    x_factors = [i % 2 == 0 for i in range(len(rows))]
    zero = [0.0] * n

    def at(t: float) -> Values:
        x = (t - t_old) / h
        one_minus = 1 - x
        y = zero
        for f, even in zip(rows, x_factors):
            m = x if even else one_minus
            y = [(a + b) * m for a, b in zip(y, f)]
        return Values([a + b for a, b in zip(y, y_old)])

    return at


def _on_floats_for(t_old: float, h: float, y_old: list, F: np.ndarray, reads: tuple[int, ...]):
    """``on_floats`` for the variables ``reads`` only (the others are 0)."""
    return _written_out(reads, len(y_old), len(F))(t_old, h, y_old, [r.tolist() for r in F[::-1]])


WRITTEN_OUT = 16  # up to this many variables, on_floats runs a function written out for them
_DENSE_CODE: dict[tuple, Callable] = {}


def _written_out(reads: tuple[int, ...], n: int, order: int) -> Callable:
    """``on_floats``' evaluation written out for the variables ``reads`` of ``n`` (the others 0)
    and ``order`` coefficient rows: a factory of (t_old, h, y_old, rows reversed) -> at(t). Per
    variable the same operations in the same order as the loop, ``y = (y + f) * m`` from
    ``y = 0.0``, then ``y + y0``; the factors ``x``, ``1 - x`` alternate from ``x``. Its source
    holds only indices; kept per (reads, n, order)."""
    key = (reads, n, order)
    code = _DENSE_CODE.get(key)
    if code is None:
        code = _DENSE_CODE[key] = _dense_function(reads, n, order)
    return code


def _dense_function(reads: tuple[int, ...], n: int, order: int) -> Callable:
    if not all(isinstance(j, int) and 0 <= j < n for j in reads) or not (isinstance(order, int) and order > 0):
        raise ValueError(f"variable indices below {n} and a positive order, not {reads!r}, {order!r}")
    lines = ["def factory(t_old, h, y_old, rows):"]
    for i in range(order):
        lines.append(f"    r{i} = rows[{i}]")
    for j in reads:
        lines.append(f"    y0_{j} = y_old[{j}]; " + "; ".join(f"f{i}_{j} = r{i}[{j}]" for i in range(order)))
    lines += ["    def at(t):", "        x = (t - t_old) / h", "        one_minus = 1 - x"]
    entries = []
    for j in range(n):
        if j not in reads:
            entries.append("0.0")
            continue
        y = "0.0"
        for i in range(order):
            y = f"({y} + f{i}_{j}) * {'x' if i % 2 == 0 else 'one_minus'}"
        entries.append(f"{y} + y0_{j}")
    lines += [f"        return Values([{', '.join(entries)}])", "    return at"]
    namespace: dict = {"Values": Values}
    exec(compile("\n".join(lines), f"<{__name__}, dense {reads} of {n}>", "exec"), namespace)  # indices only
    return namespace["factory"]


def _on_arrays(t_old, h, y_old, F):
    """``on_floats`` with numpy vectors, for many variables."""
    rows = F[::-1].copy()
    x_factors = [i % 2 == 0 for i in range(len(rows))]

    def at(t: float) -> np.ndarray:
        x = (t - t_old) / h
        y = np.zeros_like(y_old)
        one_minus = 1 - x
        for f, even in zip(rows, x_factors):
            y += f
            y *= x if even else one_minus
        y += y_old
        return y

    return at
