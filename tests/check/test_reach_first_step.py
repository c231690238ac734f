"""The first step of an analysis, taken again shorter while its local error is large
(check/reach/stepping.py ``Stepper.first_step``).

The system is ARCH's Van der Pol with mu = 2 from its box (x in [1.55, 1.85], y in [2.35,
2.45]). Its first step at the default length 0.05 ends with a remainder of about 1.6e-3, where
the steps after it add 3e-5 each; every later split of the box keeps that remainder. The truths
are scipy's (solve_ivp, rtol 1e-12) from a grid of initial values: the largest x over [0, 0.5]
is 2.1432569 (from the corner x0 = 1.85, y0 = 2.45, near t = 0.336)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import hybridlang
from hybridlang.check.numeric.taylor import TM
from hybridlang.check.reach import stepping
from hybridlang.check.reach.analysis import Reach
from hybridlang.check.reach.branch import Branch
from hybridlang.check.reach.dimensions import constant_enclosures, normalization, uncertain_dimensions
from hybridlang.check.reach.options import ReachOptions
from hybridlang.check.reach.properties import PropertyGoal, PropertyState

VDP = """system V
horizon {H}
const mu = 2
var x in [1.55, 1.85]
var y in [2.35, 2.45]
automaton O {{ initial mode Run {{ flow {{ x' = y; y' = mu * (1 - x^2) * y - x }} }} }}
property safe: always x < {B} within {H}
"""
TRUE_MAX_X = 2.1432569  # the sampled maximum of x over t in [0, 0.5] (a lower bound of the truth)


def _field(t, z):
    return [z[1], 2.0 * (1 - z[0] ** 2) * z[1] - z[0]]


def _reach(bound: float, horizon: float = 0.5, **options) -> Reach:
    system = hybridlang.loads(VDP.format(H=horizon, B=bound)).system
    consts = constant_enclosures(system)
    dims, fixed = uncertain_dimensions(system, consts)
    prop = system.properties[0]
    goal = PropertyGoal(prop.name, prop.kind, system.inline(prop.condition.expr), horizon)
    return Reach(system, [PropertyState.of(goal)], dims, fixed, consts, horizon, ReachOptions(max_pieces=0, **options))


def _first(reach: Reach, h: float = 0.05):
    modes = reach.vectors.initial_vectors()[0]
    branch = Branch(modes, list(reach.initial), TM.constant(reach.basis, 0.0), 0, [], params=dict(reach.evaluation.params))
    field_fn = reach.evaluation.field(reach.vectors[modes].flows)
    return reach.stepper.first_step(field_fn, branch, h)


def test_the_sampled_maximum_is_the_truth_the_bounds_are_set_against():
    top = 0.0
    times = np.linspace(0, 0.5, 5001)
    for x0 in np.linspace(1.55, 1.85, 7):
        for y0 in np.linspace(2.35, 2.45, 3):
            sol = solve_ivp(_field, (0, 0.5), [x0, y0], rtol=1e-12, atol=1e-13, dense_output=True)
            top = max(top, float(sol.sol(times)[0].max()))
    assert TRUE_MAX_X - 1e-6 <= top < TRUE_MAX_X + 1e-6


def test_the_first_step_is_taken_shorter_with_a_remainder_a_hundred_times_smaller():
    st = _first(_reach(3.0))
    assert st.h < 0.05
    assert max(x.rem[1] - x.rem[0] for x in st.end) < 1.6e-5  # 1.6e-3 at h = 0.05


def test_the_first_step_encloses_every_sampled_run_on_its_taylor_models():
    reach = _reach(3.0)
    st = _first(reach)
    (mx, rx), (my, ry) = (normalization(d) for d in reach.dims)
    checked = 0
    for x0 in np.linspace(1.55, 1.85, 7):
        for y0 in np.linspace(2.35, 2.45, 5):
            sol = solve_ivp(_field, (0, st.h), [x0, y0], rtol=1e-13, atol=1e-14, dense_output=True)
            d = [(x0 - mx) / rx, (y0 - my) / ry]
            for s in np.linspace(0, 1, 11):
                z = sol.sol(s * st.h)
                for model, value in zip(st.segment, z):
                    assert model.contains_at([*d, s], float(value), slack=1e-12)
                    checked += 1
    assert checked == 35 * 11 * 2


@pytest.mark.parametrize(
    ("bound", "proved"),
    [(TRUE_MAX_X - 5e-5, False), (2.1445, True)],
    ids=["just below the sampled maximum", "7e-4 above it"],
)
def test_a_bound_just_past_the_truth_is_proved_and_one_below_it_is_not(bound, proved):
    outcome = _reach(bound).run()
    assert outcome.decided["safe"] is proved


def test_without_the_shorter_first_step_a_bound_1e_4_above_the_truth_is_not_proved(monkeypatch):
    # (the first step's remainder of 1.6e-3 is carried to the maximum near t = 0.34; with the
    # queued remainders, reach/carry.py, 2.1445 is proved either way, 2.1434 only with it)
    assert _reach(2.1434).run().decided["safe"] is True
    monkeypatch.setattr(stepping, "REJECT", float("inf"))
    assert _reach(2.1434).run().decided["safe"] is False
