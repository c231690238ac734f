"""The simulator's cheap paths give what the full ones give: the first look at a step's interior
on floats, the dense output evaluated for a few variables, the dense output at a step's end
without it, and crossings dismissed without locating them only where locating could not matter."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import DOP853

import hybridlang
from hybridlang import Status
from hybridlang.ir.kleene import kleene
from hybridlang.ir.nodes import Op, Type, apply, boolean, num, var
from hybridlang.sim import dense as dense_output
from hybridlang.sim.inert import by_node


def sim(text: str, **kw) -> hybridlang.Run:
    return hybridlang.loads(text, name="test.ha").simulate(**kw)


def _steps(n_steps: int = 6):
    """(dense output, y before, y after) of each of the first steps of a small nonlinear system."""

    def rhs(t, y):
        return [y[1], -math.sin(y[0]) - 0.3 * y[1] + math.cos(2 * t), y[0] * y[1] - y[2]]

    solver = DOP853(rhs, 0.0, np.array([0.3, -1.2, 2.0]), 50.0, rtol=1e-9, atol=1e-12)
    out = []
    for _ in range(n_steps):
        y_old = solver.y.copy()
        solver.step()
        out.append((solver.dense_output(), y_old, solver.y.copy()))
    return out


def test_the_first_look_on_floats_is_the_interpolant_bit_for_bit():
    rng = np.random.default_rng(1)
    for _ in range(50):
        y0, f0, y1, f1 = (rng.normal(size=5) * 10.0 ** rng.integers(-5, 5) for _ in range(4))
        t0 = float(rng.uniform(-3, 3))
        t1 = t0 + float(rng.uniform(1e-6, 2))
        grid = dense_output.Hermite(t0, y0, f0, t1, y1, f1).grid()
        inner = dense_output.hermite_inner((0, 2, 3), t1 - t0, y0.tolist(), f0.tolist(), y1.tolist(), f1.tolist())
        for i, values in enumerate(inner, start=1):
            assert [values[j] for j in (0, 2, 3)] == [grid[j, i] for j in (0, 2, 3)]
            assert [values[j] for j in (1, 4)] == [y1[1], y1[4]]  # the others as at the end


@pytest.mark.parametrize("reads", [None, (0, 2), (1,), ()])
def test_the_cheaper_dense_evaluators_give_scipys_values(reads):
    for dense, _, _ in _steps():
        at = dense_output.evaluator(dense, reads)
        for t in np.linspace(dense.t_old, dense.t, 7).tolist():
            got, want = at(t), dense(t)
            for j in range(3) if reads is None else reads:
                assert got[j] == want[j]


@pytest.mark.parametrize("n", [1, 3, 16, 17])
def test_the_written_out_dense_output_is_scipys_on_any_coefficients(n):
    """dense.on_floats (written out up to WRITTEN_OUT variables, a loop above) and the evaluator
    for a few variables against scipy's Dop853DenseOutput on random coefficients, with zeros of
    both signs among them (0.0 + -0.0 is 0.0: the first sum is kept, not folded away)."""
    from scipy.integrate._ivp.rk import Dop853DenseOutput

    rng = np.random.default_rng(n)
    for _ in range(20):
        F = rng.normal(size=(7, n)) * 10.0 ** rng.integers(-8, 8, size=(7, n))
        F[rng.random(size=F.shape) < 0.2] = 0.0
        F[rng.random(size=F.shape) < 0.2] = -0.0
        y_old = rng.normal(size=n) * rng.choice([0.0, 1.0, 1e6], size=n)
        t_old = float(rng.uniform(-5, 5))
        t_new = t_old + float(rng.uniform(1e-9, 3))
        want_at = Dop853DenseOutput(t_old, t_new, y_old, F)
        h = float(want_at.h)
        at = dense_output.on_floats(t_old, h, y_old.tolist(), F)
        reads = tuple(range(0, n, 2))
        at_reads = dense_output._on_floats_for(t_old, h, y_old.tolist(), F, reads)
        for t in [t_old, t_new, *rng.uniform(t_old, t_new, size=5).tolist()]:
            want = want_at(t).tolist()
            got = list(at(t))
            assert [math.copysign(1, v) for v in got] == [math.copysign(1, v) for v in want]
            assert got == want
            got_reads = at_reads(t)
            assert [got_reads[j] for j in reads] == [want[j] for j in reads]
            assert all(got_reads[j] == 0.0 for j in range(n) if j not in reads)


def test_the_dense_output_at_a_steps_end_is_the_start_plus_the_difference():
    """What firstlook.ends_show_new_signs relies on."""
    for dense, y_old, y_new in _steps(20):
        at = dense_output.evaluator(dense, (0, 1, 2))
        assert list(at(float(dense.t))) == [a + (b - a) for a, b in zip(y_old.tolist(), y_new.tolist())]
        assert dense(dense.t).tolist() == [a + (b - a) for a, b in zip(y_old.tolist(), y_new.tolist())]


def test_three_valued_conditions():
    x, zero = var("x"), num(0)
    a, b = apply(Op.LE, x, zero), apply(Op.GT, x, zero)
    both, either, implies = apply(Op.AND, a, b), apply(Op.OR, a, b), apply(Op.IMPLIES, a, b)
    assert kleene(both, by_node({id(a): False})) is False
    assert kleene(both, by_node({id(a): True})) is None
    assert kleene(both, by_node({id(a): True, id(b): True})) is True
    assert kleene(either, by_node({id(b): True})) is True
    assert kleene(either, by_node({id(a): False})) is None
    assert kleene(implies, by_node({id(a): False})) is True
    assert kleene(implies, by_node({id(a): True, id(b): False})) is False
    assert kleene(apply(Op.NOT, a), by_node({id(a): True})) is False
    assert kleene(boolean(True), by_node({})) is True
    # an equal comparison that is another node is not the compiled atom: unknown
    assert kleene(apply(Op.LE, x, zero), by_node({id(a): True})) is None
    assert apply(Op.ITE, a, boolean(True), boolean(True)).type is Type.BOOL
    assert kleene(apply(Op.ITE, a, boolean(True), boolean(True)), by_node({})) is True


BALL = """system Ball
var h = 1
var v = 0
automaton B {{
  initial mode Fall {{
    flow {{ h' = v; v' = -9.81 }}
    invariant h >= 0
    jump {target} when h <= 0 and v < 0 do {{ h := 0; v := -0.9 * v }}
  }}
  mode Up {{
    flow {{ h' = v; v' = -9.81 }}
    invariant h >= 0
    jump Fall when {leave}
  }}
}}"""


def _bounces(n: int) -> list[float]:
    """The bounce times of a ball dropped from 1 m (restitution 0.9)."""
    g, t, v = 9.81, math.sqrt(2 / 9.81), math.sqrt(2 * 9.81)
    out = [t]
    for _ in range(n - 1):
        v *= 0.9
        t += 2 * v / g
        out.append(t)
    return out


def test_leaving_the_ground_after_a_bounce_is_not_located_and_changes_nothing():
    """After each bounce h = 0 exactly, so h <= 0 turns false in the next step: nothing can
    come of it (the guard needs h <= 0, the invariant h >= 0 holds just after), and the bounces
    are where they are."""
    run = sim(BALL.format(target="Fall", leave="h < 0"), until=3, dt=0)
    assert run.status is Status.COMPLETED
    times = [e.time for e in run.events]
    assert times == pytest.approx(_bounces(len(times)), abs=1e-9)
    assert len(times) == len([t for t in _bounces(20) if t <= 3])


def test_a_guard_that_holds_just_off_the_ground_is_taken_there():
    """Up is left as soon as h > 0 (with v > 0), an instant after the bounce: that crossing
    matters and is located."""
    run = sim(BALL.format(target="Up", leave="h > 0 and v > 0"), until=2, dt=0)
    events = [(e.source, e.target) for e in run.events]
    assert events[:4] == [("Fall", "Up"), ("Up", "Fall")] * 2
    times = [e.time for e in run.events]
    assert times[1] - times[0] == pytest.approx(0, abs=1e-12)
    assert times[0::2] == pytest.approx(_bounces(len(times[0::2])), abs=1e-9)


def test_a_guard_on_the_other_atoms_just_off_the_ground_is_taken_there():
    """The same, with the guard reading h only through not (h <= 0): still located, as the
    other atom (v > 3) is not known there without it."""
    text = BALL.format(target="Up", leave="not (h <= 0) and v > 3")
    run = sim(text, until=1, dt=0)
    assert [(e.source, e.target) for e in run.events][:2] == [("Fall", "Up"), ("Up", "Fall")]
    assert run.events[1].time - run.events[0].time == pytest.approx(0, abs=1e-12)


def test_the_crossing_rule_on_floats_is_its_numpy_form_value_for_value():
    """sim/crossing.py writes the regula falsi's iteration once, with numpy's elementwise calls,
    and specializes it to Python floats for the single run (``on_floats``): on random brackets,
    stalls, zero and non-finite values the float forms give what the numpy forms give."""
    from hybridlang.sim import crossing

    rng = np.random.default_rng(3)
    specials = [0.0, -0.0, math.inf, -math.inf, math.nan, 1e-300, -1e308]
    for _ in range(400):
        lo = float(rng.uniform(-5, 5))
        hi = lo + float(rng.choice([0.0, 1e-12, rng.uniform(0, 2)]))
        g_lo, g_hi, g_mid = (float(rng.choice(specials)) if rng.random() < 0.2 else float(rng.normal()) for _ in range(3))
        mark, since, side = float(rng.uniform(0, 3)), int(rng.integers(0, 4)), int(rng.choice([-1, 0, 1]))
        tol, mid, unchanged = 1e-9 * max(1.0, abs(hi)), float(rng.uniform(lo, hi)) if hi > lo else lo, bool(rng.random() < 0.5)
        with np.errstate(all="ignore"):
            want = crossing._trial(*map(np.float64, (lo, hi, g_lo, g_hi, mark)), np.int64(since), np.float64(tol), np)
            want_adv = crossing._advance(
                *map(np.float64, (lo, hi, g_lo, g_hi)),
                np.int64(side),
                np.float64(mid),
                np.float64(g_mid),
                np.bool_(unchanged),
                np,
            )
            want_guess = crossing.guess_bracket(np.float64(mid), np.float64(lo), np.float64(hi), np)
        got = crossing._trial_on_floats(lo, hi, g_lo, g_hi, mark, since, tol, None)
        got_adv = crossing._advance_on_floats(lo, hi, g_lo, g_hi, side, mid, g_mid, unchanged, None)
        got_guess = crossing.guess_bracket_on_floats(mid, lo, hi, None)
        for a, b in zip((*got, *got_adv, *got_guess), (*want, *want_adv, *want_guess)):
            assert (math.isnan(a) and math.isnan(float(b))) or a == float(b), (a, b)
