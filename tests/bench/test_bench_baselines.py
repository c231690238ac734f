"""The benchmark suite measures what it claims: its hand-written scipy baselines simulate the
same systems as the specs (end states equal to 1e-8), the baselines agree with closed forms,
and the generated front-end specs mean what they say. No timing is asserted here."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest
from paths import ROOT

import hybridlang

sys.path.insert(0, str(ROOT))


from bench import frontend, single  # noqa: E402
from bench.baselines import ball, parking  # noqa: E402
from bench.checker import scaled_parking  # noqa: E402
from hybridlang.sim.ensemble.lockstep import sample_initial  # noqa: E402


@pytest.mark.parametrize("case", single.CASES, ids=lambda c: c.name)
def test_baseline_end_state_equals_product(case):
    model = hybridlang.load(ROOT / case.spec)
    run = model.simulate(dt=0, **case.simulate)
    t_end, state = case.baseline()[:2]
    assert run.ok
    assert abs(run.time - t_end) <= 1e-8
    assert np.max(np.abs(np.array([run.values[v] for v in model.variables]) - state)) <= 1e-8


def test_parking_baseline_parks_at_g():
    # closed form: the planned path ends at rest at G = (14, 14), heading 90 degrees
    t_end, s = parking.simulate()
    assert s[6:9] == pytest.approx([14, 14, math.pi / 2], abs=1e-7)
    # 3 s of steering, legs and arcs at v_d = 3, 3 s of braking
    leg_ac = 20 - parking.D_C
    arc_c = parking.R * (3 * math.pi / 4)
    leg_ce = math.hypot(6, 6) - parking.D_C - parking.D_E
    arc_e = parking.R * (math.pi / 4)
    leg_eg = 8 - parking.D_E - parking.BRAKE
    cruise = (leg_ac - 4.5 + arc_c + leg_ce + arc_e + leg_eg) / 3  # steering covers 4.5 m of the first leg
    assert t_end == pytest.approx(3 + cruise + 3, abs=1e-7)


def test_ball_baseline_bounces_at_closed_form_times():
    t_end, s, bounces = ball.simulate()
    assert bounces == 20 and t_end == 23.8
    v = math.sqrt(2 * 9.81 * 10) * 0.9**20  # speed after the 20th bounce
    t20 = math.sqrt(2 * 10 / 9.81) + sum(2 * math.sqrt(2 * 9.81 * 10) * 0.9**k / 9.81 for k in range(1, 20))
    dt = 23.8 - t20
    assert s == pytest.approx([v * dt - 9.81 * dt * dt / 2, v - 9.81 * dt], abs=1e-8)


def test_ensemble_equals_baseline_on_sampled_states():
    model = hybridlang.load(ROOT / "specs" / "parking.ha")
    initial, params = sample_initial(model.system, 8, 1)
    result = model.simulate_many(initial, params)
    ix, iy, iphi = (model.variables.index(v) for v in ("x", "y", "phi"))
    for i in range(8):
        _, s = parking.simulate(initial[i, ix], initial[i, iy], initial[i, iphi], pd=True)
        assert np.max(np.abs(result.final[i] - s)) <= 1e-8


def test_generated_ring_spec():
    model = hybridlang.loads(frontend.ring(10))
    assert len(model.automata["A"]) == 10
    run = model.simulate(until=2.2, dt=0)
    # mode i has x' = 1 + i % 7 and jumps when x reaches 1: dwell 1 / (1 + i % 7)
    expected, t = [], 0.0
    for i in range(10):
        t += 1 / (1 + i % 7)
        if t > 2.2:
            break
        expected.append(t)
    assert [e.time for e in run.events] == pytest.approx(expected, abs=1e-9)
    assert run.values["c"] == len(expected)


def test_scaled_parking_spec(tmp_path):
    spec = scaled_parking(tmp_path, 2.0, 25.0)
    model = hybridlang.load(spec)
    assert model.horizon == 25.0
    x = next(v for v in model.system.variables if v.name == "x")
    assert (x.initial_set.low.value, x.initial_set.high.value) == pytest.approx((-0.1, 0.1))
