"""The ensemble's vectorized screens (sim/ensemble/look.py) against the one-run rules they
mirror (sim/instants.py): for many runs at once they must give, run by run, the answer the
single run's test gives on the same values, or the ensemble and the single run would take
different jumps. Values are drawn from a small set so that ties, exact zeros, sign changes and
non-finite values are common."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from hybridlang.sim import instants
from hybridlang.sim.ensemble.look import ends, turns

VALUES = np.array([-2.0, -1.0, -0.5, 0.0, 0.0, 0.5, 1.0, 2.0, 1e-300, -1e-300])
RATES = np.array([-1.0, -0.25, 0.0, 0.25, 1.0, 3.0])


def _draw(rng, atoms: int, inner: int, runs: int, odd: float):
    g_old = rng.choice(VALUES, (atoms, runs))
    g_in = rng.choice(VALUES, (atoms, inner, runs))
    g_new = rng.choice(VALUES, (atoms, runs))
    r_old = rng.choice(RATES, (atoms, runs))
    r_new = rng.choice(RATES, (atoms, runs))
    # monotone runs (the common case the screens clear first), and some non-finite values
    mono = rng.random(runs) < 0.4
    ramp = np.linspace(-1.0, 1.0, inner + 2)
    for q in np.flatnonzero(mono):
        sign = rng.choice([-1.0, 1.0])
        shift = rng.choice([-0.5, 0.0, 0.5])
        seq = sign * ramp + shift
        g_old[:, q], g_in[:, :, q], g_new[:, q] = seq[0], seq[1:-1], seq[-1]
        r_old[:, q] = r_new[:, q] = sign * rng.choice([0.0, 1.0], atoms, p=[0.1, 0.9])
    for arr in (g_in, r_old, r_new):
        hit = rng.random(arr.shape) < odd
        arr[hit] = rng.choice([math.nan, math.inf, -math.inf], int(hit.sum()))
    return g_old, g_in, g_new, r_old, r_new


@pytest.mark.parametrize("atoms", [1, 2, 4])
@pytest.mark.parametrize("odd", [0.0, 0.02])
def test_the_vectorized_turn_test_agrees_with_the_one_run_test(atoms, odd):
    rng = np.random.default_rng(atoms * 10 + int(odd * 100))
    inner, runs = 3, 4000
    g_old, g_in, g_new, r_old, r_new = _draw(rng, atoms, inner, runs, odd)
    rate_ok = tuple(bool(b) for b in rng.random(atoms) < 0.8) if atoms > 1 else (True,)
    code = SimpleNamespace(rate_ok=rate_ok)
    # an atom without a rate has the rate 0.0 in the generated code (pycode's ``rates``)
    off = ~np.array(rate_ok)
    r_old[off], r_new[off] = 0.0, 0.0
    got = turns(code, g_old, g_in, g_new, r_old, r_new)
    per_run = ends(g_old, r_old, g_new, r_new)
    assert len(per_run) == runs
    disagree = []
    for q in range(runs):
        rows = [tuple(g_old[:, q].tolist())]
        rows += [tuple(g_in[:, i, q].tolist()) for i in range(inner)]
        rows.append(tuple(g_new[:, q].tolist()))
        _, r_first, _, r_last = per_run[q]
        want = instants.turns(rate_ok, rows, r_first, r_last)
        if bool(got[q]) != want:
            disagree.append(q)
    assert not disagree, [(q, g_old[:, q], g_in[:, :, q], g_new[:, q], r_old[:, q], r_new[:, q]) for q in disagree[:3]]
    # the draw reaches both answers, and the monotone shortcut
    assert 0 < int(got.sum()) < runs


def test_ends_hands_over_the_rates_as_the_one_run_rules_take_them():
    g_old = np.array([[1.0, 2.0], [0.0, -1.0]])
    r_old = np.array([[0.5, math.inf], [1.0, 2.0]])
    g_new = np.array([[0.5, 1.0], [0.25, -0.5]])
    r_new = np.array([[0.5, 1.0], [math.nan, 2.0]])
    first, second = ends(g_old, r_old, g_new, r_new)
    assert first == ((1.0, 0.0), (0.5, 1.0), (0.5, 0.25), None)  # a rate not finite: None
    assert second == ((2.0, -1.0), None, (1.0, -0.5), (1.0, 2.0))


def test_the_vectorized_interpolant_gives_the_one_run_values_bit_for_bit():
    # look.hermite (all runs, the variables the atoms read) against dense.hermite_inner (one run,
    # on floats): the same operations in the same order, so the same doubles; the atoms then see
    # the same values in both
    from hybridlang.sim.dense import hermite_inner
    from hybridlang.sim.ensemble.look import NS, hermite

    rng = np.random.default_rng(7)
    n, runs = 5, 300
    y = rng.standard_normal((n, runs)) * 10.0 ** rng.integers(-3, 4, (n, runs))
    y_new = y + rng.standard_normal((n, runs)) * 0.1
    K = rng.standard_normal((NS + 1, n, runs)) * 10.0 ** rng.integers(-2, 3, (NS + 1, n, runs))
    h = 10.0 ** rng.uniform(-4, 0, runs)
    reads = (0, 2, 3)
    cols = np.arange(runs)[::-1][:200]  # a subset, out of order
    got = hermite(reads, cols, y, y_new, K, h[cols])  # (instants, reads, runs)
    for c, q in enumerate(cols.tolist()):
        inner = hermite_inner(
            reads, float(h[q]), y[:, q].tolist(), K[0, :, q].tolist(), y_new[:, q].tolist(), K[NS, :, q].tolist()
        )
        for i, values in enumerate(inner):
            for r, j in enumerate(reads):
                assert got[i, r, c] == values[j], (q, i, j)
