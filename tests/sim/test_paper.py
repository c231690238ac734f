"""The paper's two applications (Lim et al., sections 4.1 and 4.2) against closed forms.

The ideal-wheel variants must reproduce ``paper_geometry`` (jump times, mode sequences, final
states) to 1e-6; the PD-wheel variants must take the same mode sequence and end near the ideal
answer.  The first group of tests checks the closed forms themselves and needs no simulator.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import paper_geometry as geo  # tests/support (tests/conftest.py puts it on sys.path)
import pytest
from paths import ROOT

SPECS = ROOT / "specs"
SCENARIOS = tuple(geo.FOLLOWING_SCENARIOS)  # Pa, Pb, Pc
TOL = 1e-6  # ideal variants against the closed forms

# Deviation of the PD variants' final pose from the ideal closed form, (x, y, phi).  No closed
# form: measured by two independent integrations that agree to 1e-5, a scratch scipy model of
# the same equations (solve_ivp, rtol 1e-10, not in the repo) and the hybridlang simulator.
PARKING_PD_DEVIATION = (0.0573, -0.0005, -0.0146)
FOLLOWING_PD_DEVIATION = {
    "Pa": (0.0240, -0.3448, -0.0137),
    "Pb": (0.0240, -0.3178, -0.0137),
    "Pc": (0.0240, -0.2909, -0.0137),
}
PD_DEVIATION_TOL = 1e-3
PD_LAG_MIN = 1e-3  # the PD lag must be visible in the final pose


# --- simulator access (imported lazily so this module imports without the package) ------------
@cache
def _system(name: str):
    import hybridlang

    return hybridlang.load(str(SPECS / name))


@cache
def _run(name: str, scenario: str | None = None, dt: float | None = None):
    run = _system(name).simulate(scenario=scenario, rtol=1e-9, atol=1e-12, dt=dt)
    assert run.ok, f"{name} {scenario}: {run.status} {run.message}"
    return run


def _transitions(events, automaton: str) -> list[tuple[str, str]]:
    return [(e.source, e.target) for e in events if e.automaton == automaton]


def _times(events, automaton: str) -> list[float]:
    return [e.time for e in events if e.automaton == automaton]


def _dedup(modes) -> list[str]:
    """A mode sequence without the repeats a self-loop adds."""
    out: list[str] = []
    for m in modes:
        if not out or out[-1] != m:
            out.append(m)
    return out


def _assert_events_match(run, truth: geo.Truth) -> None:
    for automaton in ("Controller", "Planner"):
        expected = truth.of(automaton)
        assert _transitions(run.events, automaton) == [(e.source, e.target) for e in expected]
        got = _times(run.events, automaton)
        for g, e in zip(got, expected, strict=True):
            assert g == pytest.approx(e.time, abs=TOL), (automaton, e)


# --- the closed forms on their own ------------------------------------------------------------
def test_parking_truth_sanity():
    truth = geo.parking()
    assert truth.mode_sequence("Controller") == geo.CONTROLLER_MODES
    assert (truth.final.x, truth.final.y) == pytest.approx((14.0, 14.0), abs=1e-12)
    assert truth.final.phi == pytest.approx(math.pi / 2, abs=1e-12)
    assert truth.final.time == pytest.approx(13.9, abs=0.01)
    times = [e.time for e in truth.events]
    assert times == sorted(times)


def test_parking_arcs_are_tangent():
    """Each arc's chord (turn point to exit point) is 2 R sin(|delta|/2)."""
    for c in geo.parking_corners():
        chord = math.dist(c.turn_point, c.exit_point)
        assert chord == pytest.approx(2 * geo.R * math.sin(abs(c.delta) / 2), abs=1e-12)
    c_corner, e_corner = geo.parking_corners()
    assert c_corner.delta == pytest.approx(3 * math.pi / 4)  # left at C
    assert e_corner.delta == pytest.approx(-math.pi / 4)  # right at E


def test_following_truth_sanity():
    assert geo.landing_time(5.0) == pytest.approx(3.48, abs=0.005)
    gap = 4 / math.sqrt(2) / geo.FOLLOWING_VD  # 2 m further in x0: 4/sqrt(2) m more approach
    assert geo.landing_time(9.0) == pytest.approx(geo.landing_time(5.0) + gap, abs=1e-12)
    for x0 in geo.FOLLOWING_SCENARIOS.values():
        pts = geo.following_points(x0)
        assert pts.min_y == pytest.approx(-3.0, abs=1e-12)
        assert geo.signed_distance(*pts.landing) == pytest.approx(0.0, abs=1e-12)
        truth = geo.following(x0)
        assert truth.mode_sequence("Controller") == geo.CONTROLLER_MODES
        assert truth.final.phi == pytest.approx(math.pi / 4)
        assert truth.final.y == pytest.approx(truth.final.x, abs=1e-12)


# --- the specs --------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["parking.ha", "parking_ideal.ha", "following.ha", "following_ideal.ha"])
def test_specs_load(name):
    system = _system(name)
    if name.startswith("following"):
        assert set(system.scenarios) == set(SCENARIOS)


# --- ideal parking ----------------------------------------------------------------------------
def test_ideal_parking_events():
    run = _run("parking_ideal.ha")
    truth = geo.parking()
    assert _dedup(run.mode_sequence("Controller")) == list(geo.CONTROLLER_MODES)
    _assert_events_match(run, truth)


def test_ideal_parking_final_state():
    run = _run("parking_ideal.ha")
    f = geo.parking().final
    assert run.status.name == "AT_REST"
    assert run.time == pytest.approx(f.time, abs=TOL)
    assert run.values["x"] == pytest.approx(f.x, abs=TOL)
    assert run.values["y"] == pytest.approx(f.y, abs=TOL)
    assert run.values["phi"] == pytest.approx(f.phi, abs=TOL)
    assert run.modes["Controller"] == "Stationary"


def _parking_conditions(run) -> None:
    s = run.samples
    x, y, phi, t = s["x"], s["y"], s["phi"], s.time
    in_car = ((x >= 15) & (x <= 17) | (x >= 11) & (x <= 13)) & (y >= 7) & (y <= 14)
    assert not np.any(in_car), "parked_cars violated"
    assert np.all(phi >= -0.05) and np.all(phi <= 2.53), "heading_bounds violated"
    stationary = np.array([m == "Stationary" for m in s.mode_of("Controller")])
    parked = stationary & (np.abs(x - 14) <= 0.25) & (np.abs(y - 14) <= 0.05) & (np.abs(phi - math.pi / 2) <= 0.03) & (t <= 16)
    assert np.any(parked), "parks not witnessed by the samples"


def test_ideal_parking_properties():
    _parking_conditions(_run("parking_ideal.ha"))


# --- ideal following --------------------------------------------------------------------------
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_ideal_following_events(scenario):
    run = _run("following_ideal.ha", scenario)
    truth = geo.following(geo.FOLLOWING_SCENARIOS[scenario])
    assert _dedup(run.mode_sequence("Controller")) == list(geo.CONTROLLER_MODES)
    _assert_events_match(run, truth)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_ideal_following_final_state(scenario):
    run = _run("following_ideal.ha", scenario)
    f = geo.following(geo.FOLLOWING_SCENARIOS[scenario]).final
    assert run.status.name == "AT_REST"
    assert run.time == pytest.approx(f.time, abs=TOL)
    assert run.values["x"] == pytest.approx(f.x, abs=TOL)
    assert run.values["y"] == pytest.approx(f.y, abs=TOL)
    assert run.values["phi"] == pytest.approx(f.phi, abs=TOL)


def _following_conditions(run) -> None:
    s = run.samples
    x, y, phi, t = s["x"], s["y"], s["phi"], s.time
    assert np.all(y >= -3.5), "stays_above violated"
    stationary = np.array([m == "Stationary" for m in s.mode_of("Controller")])
    converged = stationary & (np.abs(y - x) <= 0.5) & (np.abs(phi - math.pi / 4) <= 0.03) & (t <= 8)
    assert np.any(converged), "converges not witnessed by the samples"


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_ideal_following_properties(scenario):
    run = _run("following_ideal.ha", scenario, dt=1e-3)
    _following_conditions(run)
    # The lowest point, at the bottom of the left turn, is y = -3.0 (fine samples: dt 1 ms).
    assert run.samples["y"].min() == pytest.approx(-3.0, abs=1e-4)
    assert run.samples["y"].min() >= -3.0 - TOL
    s = run.samples
    moving = np.array([m == "Moving" for m in s.mode_of("Controller")])
    on_path = moving & (np.abs(s["y"] - s["x"]) <= 0.01)
    landing = geo.landing_time(geo.FOLLOWING_SCENARIOS[scenario])
    assert np.any(on_path & (s.time <= landing + TOL))  # the landing instant is sampled
    assert not np.any(on_path & (s.time < landing - TOL))
    if scenario == "Pa":  # early_landing holds, too_early does not
        assert np.any(on_path & (s.time <= 3.6))
    assert not np.any(on_path & (s.time <= 3.4))


# --- PD wheels --------------------------------------------------------------------------------
def test_pd_parking():
    run = _run("parking.ha")
    f = geo.parking().final
    assert _dedup(run.mode_sequence("Controller")) == list(geo.CONTROLLER_MODES)
    assert _transitions(run.events, "Planner") == _transitions(geo.parking().events, "Planner")
    dev = (run.values["x"] - f.x, run.values["y"] - f.y, run.values["phi"] - f.phi)
    assert dev == pytest.approx(PARKING_PD_DEVIATION, abs=PD_DEVIATION_TOL)
    assert abs(dev[0]) > PD_LAG_MIN, "the PD wheels should leave a visible lag"
    _parking_conditions(run)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_pd_following(scenario):
    run = _run("following.ha", scenario)
    truth = geo.following(geo.FOLLOWING_SCENARIOS[scenario])
    f = truth.final
    assert _dedup(run.mode_sequence("Controller")) == list(geo.CONTROLLER_MODES)
    assert _transitions(run.events, "Planner") == _transitions(truth.events, "Planner")
    dev = (run.values["x"] - f.x, run.values["y"] - f.y, run.values["phi"] - f.phi)
    assert dev == pytest.approx(FOLLOWING_PD_DEVIATION[scenario], abs=PD_DEVIATION_TOL)
    assert abs(run.values["y"] - run.values["x"]) > PD_LAG_MIN, "no visible PD lag"
    _following_conditions(run)
