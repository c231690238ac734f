"""The simulator against closed forms: event times, switching sequences, failures."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hybridlang
from hybridlang import Status


def sim(text: str, **kw) -> hybridlang.Run:
    return hybridlang.loads(text, name="test.ha").simulate(**kw)


def jump_times(run, automaton=None):
    return [e.time for e in run.events if automaton is None or e.automaton == automaton]


def test_event_of_exponential_growth_lands_at_one():
    # y' = y from 1 reaches e at t = 1 exactly (diffrax's classic event test).
    run = sim(
        """system G
var y = 1
automaton A { initial mode Grow { flow { y' = y }; jump Stop when y >= exp(1) }
              mode Stop { } }""",
        until=5,
    )
    assert jump_times(run) == pytest.approx([1.0], abs=1e-9)
    assert run.status is Status.AT_REST
    assert run.time == pytest.approx(1.0, abs=1e-9)
    assert run.values["y"] == pytest.approx(math.e, rel=1e-9)


THERMOSTAT = """system Thermostat
param k = 0.1
var x = 20
automaton Heater {
  initial mode Off { flow { x' = -k * x }; jump On when x <= 18 }
  mode On { flow { x' = k * (30 - x) }; jump Off when x >= 22 }
}"""


@pytest.mark.parametrize("rtol, tol", [(1e-9, 5e-7), (1e-12, 1e-9)])
def test_thermostat_switching_times_follow_the_closed_form(rtol, tol):
    # event times are exact to the integration tolerance: tighter rtol, tighter times
    run = sim(THERMOSTAT, until=40, rtol=rtol, atol=1e-14)
    k = 0.1
    t, expected = 0.0, []
    t += math.log(20 / 18) / k
    expected.append(t)
    while True:
        t += math.log((30 - 18) / (30 - 22)) / k  # heating 18 -> 22
        if t > 40:
            break
        expected.append(t)
        t += math.log(22 / 18) / k  # cooling 22 -> 18
        if t > 40:
            break
        expected.append(t)
    assert jump_times(run) == pytest.approx(expected, abs=tol)
    assert [e.target for e in run.events] == ["On", "Off"] * (len(expected) // 2) + ["On"] * (len(expected) % 2)


def test_parameter_override_changes_the_rate():
    run = sim(THERMOSTAT, until=5, params={"k": 0.2})
    assert jump_times(run)[0] == pytest.approx(math.log(20 / 18) / 0.2, abs=1e-8)


BALL = """system Ball
param c = 0.8
var h = 10
var v = 0
automaton Ball {
  initial mode Fly {
    flow { h' = v; v' = -9.81 }
    jump Fly when h <= 0 and v < 0 do { v := -c * v }
  }
}"""


def ball_bounces(n: int, c: float = 0.8, g: float = 9.81, h0: float = 10.0) -> list[float]:
    t = math.sqrt(2 * h0 / g)
    speed = g * t
    out = [t]
    for _ in range(n - 1):
        speed *= c
        t += 2 * speed / g
        out.append(t)
    return out


def test_bouncing_ball_bounce_times():
    expected = ball_bounces(20)
    run = sim(BALL, until=expected[-1] + 1e-3)
    assert run.ok, run.message
    assert jump_times(run) == pytest.approx(expected, abs=1e-7)


def test_bouncing_ball_accumulation_is_reported_as_zeno():
    limit = math.sqrt(2 * 10 / 9.81) * (1 + 2 * 0.8 / (1 - 0.8))
    run = sim(BALL, until=30)
    assert run.status is Status.ZENO
    assert "accumulate" in run.message
    predicted = float(run.message.split("near t = ")[1].split()[0])
    assert predicted == pytest.approx(limit, rel=1e-3)
    assert run.time < limit


def test_zero_time_loop_is_zeno_after_the_limit():
    run = sim(
        """system Loop
var x = 0
automaton A { initial mode P { jump Q when x >= 0 }
              mode Q { jump P when x >= 0 } }""",
        until=1,
        max_jumps_per_instant=7,
    )
    assert run.status is Status.ZENO
    assert len(run.events) == 8
    assert "more than 7 jumps at one instant" in run.message


def test_guard_true_on_entry_fires_at_time_zero_and_chains():
    run = sim(
        """system Chain
var x = 5
automaton A { initial mode P { jump Q when x >= 1 }
              mode Q { jump R when x >= 2 }
              mode R { flow { x' = 1 } } }""",
        until=1,
    )
    assert [(e.time, e.target) for e in run.events] == [(0.0, "Q"), (0.0, "R")]
    assert run.values["x"] == pytest.approx(6.0, abs=1e-9)


def test_resets_read_the_pre_jump_state():
    run = sim(
        """system Swap
var a = 1
var b = 2
automaton A { initial mode P { jump Q when time >= 1 do { a := b; b := a } }
              mode Q { } }""",
        until=2,
    )
    assert run.values == {"a": 2.0, "b": 1.0}
    assert jump_times(run) == pytest.approx([1.0], abs=1e-12)


def p_to_q(system: str, variables: str, flow: str, jump: str) -> str:
    """A spec whose automaton A flows in P and jumps to the empty Q ``when JUMP``."""
    return f"""system {system}
{variables}
automaton A {{ initial mode P {{ flow {{ {flow} }}; jump Q when {jump} }}
              mode Q {{ }} }}"""


@pytest.mark.parametrize(
    ("text", "jump_at"),
    [
        (p_to_q("Eq", "var x = 0", "x' = 1.5", "x == 5 do { x := 0 }"), 5 / 1.5),  # fires when crossed
        (p_to_q("And", "var x = 0\nvar y = 0", "x' = 1; y' = 0.5", "x >= 1 and y >= 2"), 4.0),  # at its last atom
        (p_to_q("Or", "var x = 0\nvar y = 0.5", "x' = 1; y' = 1", "x >= 3 or y >= 2"), 1.5),  # at its first atom
    ],
    ids=[
        "equality-fires-when-crossed",
        "conjunction-fires-when-its-last-atom-becomes-true",
        "disjunction-fires-at-its-first-atom",
    ],
)
def test_a_guard_fires_at_its_closed_form_instant(text, jump_at):
    run = sim(text, until=10)
    assert jump_times(run) == pytest.approx([jump_at], abs=1e-9)


@pytest.mark.parametrize(
    "jumps",
    [
        "jump Q when x == 1.5 and y > 2; jump Q when x == 1.5",
        "jump Q when (x == 1.5 and y > 2) or x == 1.5",
        "jump Q when y > 2 and x == 1.5; jump R when x == 1.5 and y < 2",
    ],
)
def test_an_atom_written_twice_is_one_atom_at_its_crossing(jumps):
    """Every copy of a comparison reads the atom's value at the event instant: a copy compiled
    inline would compare the state just past the crossing (x = 1.5000000000000049) with 1.5."""
    text = f"""system Twice
var x = 0
var y = 1
automaton A {{ initial mode P {{ flow {{ x' = 1 }}; {jumps} }}
              mode Q {{ }}
              mode R {{ }} }}"""
    run = sim(text, until=3)
    assert jump_times(run) == pytest.approx([1.5], abs=1e-9)
    ensemble = hybridlang.loads(text, name="test.ha").simulate_many(np.array([[0.0, 1.0], [0.0, 1.0]]), until=3)
    for events in ensemble.events:
        assert [e.time for e in events] == pytest.approx([1.5], abs=1e-9)


def test_a_tangential_touch_note_prints_a_folded_constant():
    """The code generator folds -1 into a float; the note about its atom prints it as a number.
    x = sin(t) touches -1 at t = 3 pi / 2 (x is not negated: y starts at 0.5 and falls for ever):
    undecidable in floating point, so the run is marked uncertain there, and the jump taken."""
    run = sim("""system Touch
horizon 10
var x = 0
var y = 0.5
automaton A {
  initial mode M0 {
    flow { x' = cos(time); y' = -9.81 }
    jump M0 when y >= 0 do { y := -y; x := -x }
    jump M1 when x <= -1 do { y := 1; x := -x }
  }
  mode M1 { }
}""")
    assert run.ok
    ((t, text),) = run.uncertain
    assert "the condition x <= (-1) (off by" in text and text in run.warnings
    assert t == pytest.approx(1.5 * math.pi, abs=1e-8)
    assert [e.time for e in run.events] == pytest.approx([0.0, 1.5 * math.pi], abs=1e-8)  # y >= 0 at t = 0


def test_a_touch_that_cannot_matter_is_not_noted():
    """(x <= -1) and (x > 2) never holds: x touching -1 decides nothing, and nothing is noted."""
    run = sim("""system Touch
horizon 10
var x = 0
automaton A {
  initial mode M0 {
    flow { x' = cos(time) }
    jump M1 when (x <= -1) and (x > 2)
  }
  mode M1 { }
}""")
    assert run.status is Status.COMPLETED and not run.events and run.uncertain == () and run.warnings == ()


def test_time_guards_are_exact():
    run = sim(
        """system Clock
var c = 0
automaton A { initial mode P { flow { c' = 1 }; jump P when c >= 2 do { c := 0 } } }""",
        until=7,
    )
    assert jump_times(run) == pytest.approx([2.0, 4.0, 6.0], abs=1e-9)


TANK = """system Tank
var x = 0
var n = 0
let inflow = if Valve.Open then 2 else -1
automaton Valve {
  initial mode Open { jump Closed when x >= 4 }
  mode Closed { jump Open when x <= 1 }
}
automaton Level { initial mode Any { flow { x' = inflow } } }
automaton Counter {
  var seen = 0
  initial mode Idle { jump Seen when Valve.Closed do { n := n + 1 } }
  mode Seen { jump Idle when Valve.Open }
}"""


def test_network_of_automata_sharing_variables():
    run = sim(TANK, until=10)
    # fill 0 -> 4 at rate 2, drain 4 -> 1 at rate 1, fill 1 -> 4 ...
    assert jump_times(run, "Valve") == pytest.approx([2.0, 5.0, 6.5, 9.5], abs=1e-9)
    # the counter follows each closing at the same instant (a zero-time chain)
    assert jump_times(run, "Counter") == pytest.approx([2.0, 5.0, 6.5, 9.5], abs=1e-9)
    assert run.values["n"] == 2.0
    assert run.values["x"] == pytest.approx(1.0 + 2 * 0.5, abs=1e-9)
    order = [(e.automaton, e.target) for e in run.events[:2]]
    assert order == [("Valve", "Closed"), ("Counter", "Seen")]


def test_leaving_an_invariant_is_a_modelling_error():
    run = sim(
        """system Inv
var x = 0
automaton A { initial mode Up { flow { x' = 1 }; invariant x <= 3 } }""",
        until=10,
    )
    assert run.status is Status.INVARIANT
    assert run.time == pytest.approx(3.0, abs=1e-9)
    assert "A.Up" in run.message and "x <= 3" in run.message and "x = 3" in run.message


def test_invariant_boundary_with_a_jump_is_fine():
    run = sim(
        """system Inv
var x = 0
automaton A { initial mode Up { flow { x' = 1 }; invariant x <= 3; jump Down when x >= 3 }
              mode Down { flow { x' = -1 } } }""",
        until=5,
    )
    assert run.ok
    assert run.values["x"] == pytest.approx(1.0, abs=1e-9)


def test_entering_a_mode_with_a_false_invariant_is_an_error():
    run = sim(
        """system Inv
var x = 5
automaton A { initial mode P { invariant x <= 3 } }""",
        until=1,
    )
    assert run.status is Status.INVARIANT
    assert run.time == 0.0


def test_finite_escape_time_is_reported_near_one():
    run = sim(
        """system Blow
var x = 1
automaton A { initial mode P { flow { x' = x ^ 2 } } }""",
        until=2,
    )
    assert run.status in (Status.INTEGRATION, Status.NON_FINITE)
    assert 0.99 < run.time <= 1.0 + 1e-6
    assert "t = " in run.message


def test_square_root_of_a_negative_number_is_reported():
    run = sim(
        """system Root
var x = 1
var y = 0
automaton A { initial mode P { flow { x' = -1; y' = sqrt(x) } } }""",
        until=3,
    )
    assert run.status is Status.NON_FINITE
    assert 0.99 < run.time <= 1.0 + 1e-6
    assert "sqrt" in run.message


def test_samples_hold_the_grid_and_each_jump_twice():
    run = sim(
        """system S
var x = 1
automaton A { initial mode P { flow { x' = -x }; jump Q when x <= 0.5 do { x := 2 } }
              mode Q { flow { x' = -x } } }""",
        until=2,
        dt=0.25,
    )
    t_jump = math.log(2)
    times = run.samples.time
    assert list(times[:3]) == [0.0, 0.25, 0.5]
    at_jump = np.flatnonzero(np.abs(times - t_jump) < 1e-9)
    assert len(at_jump) == 2
    assert run.samples["x"][at_jump[0]] == pytest.approx(0.5, abs=1e-9)
    assert run.samples["x"][at_jump[1]] == 2.0
    # between samples the dense output is used: exact to the tolerance
    grid = times < t_jump - 1e-6
    assert np.allclose(run.samples["x"][grid], np.exp(-times[grid]), atol=1e-9)
    assert times[-1] == 2.0
    after = times > t_jump + 1e-6
    assert np.allclose(run.samples["x"][after], 2 * np.exp(-(times[after] - t_jump)), atol=1e-8)


def test_rest_ends_the_run_early_unless_time_is_watched():
    rest = sim(
        """system R
var x = 0
automaton A { initial mode P { flow { x' = 1 }; jump Q when x >= 2 }; mode Q { } }""",
        until=50,
    )
    assert rest.status is Status.AT_REST and rest.time == pytest.approx(2.0, abs=1e-9)
    watched = sim(
        """system R
var x = 0
automaton A { initial mode P { flow { x' = 1 }; jump Q when x >= 2 }
              mode Q { jump P when time >= 10 do { x := 0 } } }""",
        until=11,
    )
    assert watched.status is Status.COMPLETED
    assert [round(e.time, 9) for e in watched.events] == [2.0, 10.0]


@pytest.mark.parametrize("method", ["RK45", "DOP853", "Radau", "BDF", "LSODA"])
def test_methods_agree_on_the_thermostat(method):
    run = sim(THERMOSTAT, until=12, method=method, rtol=1e-10, atol=1e-12)
    assert jump_times(run)[:3] == pytest.approx(
        [
            math.log(20 / 18) / 0.1,
            math.log(20 / 18) / 0.1 + math.log(1.5) / 0.1,
            math.log(20 / 18) / 0.1 + math.log(1.5) / 0.1 + math.log(22 / 18) / 0.1,
        ],
        abs=1e-6,
    )


def test_scenarios_and_set_override_initial_values():
    model = hybridlang.loads(THERMOSTAT + "\nscenario warm { x = 21 }\nscenario fast { k = 0.2 }", name="t.ha")
    assert model.scenarios == ["warm", "fast"]
    warm = model.simulate(scenario="warm", until=5)
    assert jump_times(warm)[0] == pytest.approx(math.log(21 / 18) / 0.1, abs=1e-8)
    fast = model.simulate(scenario="fast", until=5)
    assert jump_times(fast)[0] == pytest.approx(math.log(20 / 18) / 0.2, abs=1e-8)
    moved = model.simulate(set={"x": 19}, until=5)
    assert jump_times(moved)[0] == pytest.approx(math.log(19 / 18) / 0.1, abs=1e-8)


def test_unknown_overrides_are_refused():
    model = hybridlang.loads(THERMOSTAT, name="t.ha")
    with pytest.raises(ValueError, match="unknown parameter 'q'"):
        model.simulate(params={"q": 1})
    with pytest.raises(ValueError, match="unknown variable 'z'"):
        model.simulate(set={"z": 1})
    with pytest.raises(ValueError, match="unknown scenario"):
        model.simulate(scenario="nope")


def test_the_fast_dense_output_is_scipys_own(monkeypatch):
    """The simulator's cheap call of DOP853's dense output reads scipy's private coefficients; it
    must give scipy's values exactly (checked once per process), and a run through scipy's public
    call (what is used where they disagree) takes the same instants."""
    from hybridlang.sim import dense

    assert dense.fast_dense_agrees()
    text = """system Dense
horizon 6
var x = 0
automaton A {
  initial mode Up { flow { x' = 1 + 0.5 * cos(3 * time) }; invariant x <= 0.9; jump Down when x >= 0.9 do { x := x - 0.5 } }
  mode Down { flow { x' = -1 }; jump Up when x <= 0.1 }
}
"""
    model = hybridlang.loads(text, name="dense.ha")
    fast = model.simulate(until=6.0, dt=0)
    monkeypatch.setattr(dense, "_FAST_DENSE", [False])
    public = hybridlang.loads(text, name="dense.ha").simulate(until=6.0, dt=0)
    assert [(e.source, e.target) for e in fast.events] == [(e.source, e.target) for e in public.events]
    assert len(fast.events) >= 3
    for a, b in zip(fast.events, public.events):
        assert abs(a.time - b.time) <= 1e-12


def test_a_missing_name_is_a_key_error_that_lists_the_valid_ones():
    model = hybridlang.loads(
        "system S\nvar x = 0 in [0, 1]\nvar speed = 1\nautomaton A { initial mode M { flow { x' = speed } } }\n"
    )
    run = model.simulate(until=1)
    assert run.samples["x"][-1] == pytest.approx(1.0)
    with pytest.raises(KeyError, match=r"no variable 'sped'; did you mean 'speed'\? \(variable names: x, speed\)"):
        run.samples["sped"]
    with pytest.raises(KeyError, match=r"no automaton 'B' \(automaton names: A\)"):
        run.samples.mode_of("B")
    with pytest.raises(KeyError, match=r"no automaton 'a'; did you mean 'A'\?"):
        run.mode_sequence("a")
    many = model.simulate_many(np.array([[0.0, 1.0], [0.5, 1.0]]), np.zeros((2, 0)), until=1)
    assert many.values("x").tolist() == pytest.approx([1.0, 1.5])
    with pytest.raises(KeyError, match=r"no variable 'y' \(variable names: x, speed\)"):
        many.values("y")
    with pytest.raises(KeyError, match="automaton names: A"):
        many.mode_sequence(0, "Z")


def test_lets_are_sampled_like_variables():
    model = hybridlang.loads(
        """system S
horizon 2
param k = 3
var x = 0
let scaled = k * x + time
let root = sqrt(x - 0.5)
let rate = if A.Up then 1 else -1
let high = x > 1
automaton A {
  initial mode Up { flow { x' = 1 }; jump Down when x >= 1 }
  mode Down { flow { x' = -1 } }
}
"""
    )
    run = model.simulate(dt=0.25)
    s = run.samples
    assert s.let_names == ("scaled", "root", "rate")  # a condition is not a number to sample
    t, x = s.time, s["x"]
    # x = t up to t = 1, then 2 - t; the lets from it, sample by sample
    assert np.allclose(x, np.where(t <= 1, t, 2 - t), atol=1e-9)
    assert np.array_equal(s["scaled"], 3 * x + t)
    modes = s.mode_of("A")
    assert s["rate"].tolist() == [1.0 if m == "Up" else -1.0 for m in modes]
    root = s["root"]
    assert np.all(np.isnan(root[x < 0.5])) and np.allclose(root[x >= 0.5], np.sqrt(x[x >= 0.5] - 0.5))
    assert model.simulate(dt=0.25, params={"k": 5}).samples["scaled"][-1] == pytest.approx(5 * x[-1] + t[-1])
    with pytest.raises(KeyError, match="variable or let names: x, scaled, root, rate"):
        s["high"]
