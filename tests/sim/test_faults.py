"""Run-time faults of the simulator, against closed forms: each failure names the time, the
mode and the cause and exits with status 1; the hard cases (stiffness, simultaneous events,
events at t = 0 and at the horizon, tangential guards, sliding surfaces) are handled or reported."""

from __future__ import annotations

import json
import math

import pytest
from cli_run import hl

import hybridlang
from hybridlang.sim.result import Status


def load(text: str):
    return hybridlang.loads(text, name="f.ha")


def one(flows: str, horizon: float = 3, extra: str = "", variables: str = "var x = 1") -> str:
    return f"system F\nhorizon {horizon}\n{variables}\n{extra}\nautomaton A {{\n  initial mode M {{ flow {{ {flows} }} }}\n}}\n"


# ---------------------------------------------------------------- finite escape time, no real value


@pytest.mark.parametrize("x0", [1.0, 2.0, 0.25])
def test_finite_escape_time_is_reported_at_the_blow_up(x0):
    """x' = x^2 from x0 is 1 / (1/x0 - t): it blows up at t = 1/x0."""
    run = load(one("x' = x^2", horizon=10, variables=f"var x = {x0}")).simulate()
    assert run.status is Status.INTEGRATION
    assert run.time == pytest.approx(1 / x0, rel=1e-6)
    assert "in A.M" in run.message and "blow up" in run.message
    assert run.values["x"] > 1e6


def test_blow_up_on_the_command_line_exits_1(tmp_path):
    (tmp_path / "blow.ha").write_text(one("x' = x^2", horizon=2))
    proc = hl("simulate", "blow.ha", cwd=tmp_path, rc=1)
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith("hybridlang: run failed: the integrator stopped at t = 1 in A.M:")


@pytest.mark.parametrize("function", ["sqrt(x)", "log(x)", "asin(x - 1)"])
def test_a_function_leaving_its_domain_stops_the_run(function):
    """x = 1 - t: sqrt(x), log(x) and asin(x - 1) = asin(-t) have no real value after t = 1."""
    end = 1.0
    run = load(one(f"x' = -1; y' = {function}", variables="var x = 1\nvar y = 0")).simulate()
    assert run.status in (Status.NON_FINITE, Status.INTEGRATION), run.message
    assert end - 1e-3 <= run.time <= end + 1e-9
    assert "in A.M" in run.message


def test_division_by_zero_at_the_start():
    run = load(one("x' = 1 / y", variables="var x = 1\nvar y = 0")).simulate()
    assert run.status is Status.NON_FINITE
    assert run.time == 0 and "division by zero" in run.message and "A.M" in run.message


def test_division_blow_up():
    """y' = 1 / x with x = 1 - t: y = -ln(1 - t) goes to infinity at t = 1."""
    run = load(one("x' = -1; y' = 1 / x", variables="var x = 1\nvar y = 0")).simulate()
    assert not run.ok and run.time == pytest.approx(1, abs=1e-6)
    assert run.values["y"] > 20


def test_a_reset_to_infinity_names_the_jump_and_the_time():
    text = """system F
horizon 3
var x = 0
automaton A {
  initial mode M { flow { x' = 1 }; jump N when x >= 1.5 do { x := 1e300 * 1e300 * x } }
  mode N { }
}
"""
    run = load(text).simulate()
    assert run.status is Status.NON_FINITE
    assert run.time == pytest.approx(1.5, abs=1e-12)
    assert run.message == "the jump A.M -> N at t = 1.5 gives a non-finite value: x = inf"


def test_scipy_warnings_do_not_leak(tmp_path):
    """A NaN inside the integrator used to print numpy's RuntimeWarning on stderr."""
    (tmp_path / "nan.ha").write_text(one("x' = x^2", horizon=2, variables="var x = 1"))
    proc = hl("simulate", "nan.ha", "--method", "RK45", cwd=tmp_path, rc=1)
    assert "RuntimeWarning" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


# ---------------------------------------------------------------- Zeno: zero-time loops and sliding surfaces


SWITCH = """system Slide
horizon 3
var x = 1
automaton A {{
  initial mode Down {{ flow {{ x' = -1 }}; jump Up when x {down} 0 }}
  mode Up {{ flow {{ x' = 1 }}; jump Down when x {up} 0 }}
}}
"""


def test_non_strict_switching_guards_loop_in_zero_time_at_the_surface():
    """x = 1 - t reaches the surface x = 0 at t = 1; both guards hold there."""
    run = load(SWITCH.format(down="<=", up=">=")).simulate()
    assert run.status is Status.ZENO
    assert run.time == pytest.approx(1, abs=1e-9)
    assert "jumps at one instant" in run.message
    assert "the jumps A.Up -> Down, A.Down -> Up keep enabling each other" in run.message


def test_a_sliding_surface_is_reported_as_chattering_not_a_hang(tmp_path):
    """Strict guards: each jump leaves the surface by a rounding error and the other flow pushes
    back: jump after jump a few 1e-16 s apart. This used to run for ever (over 300 s)."""
    (tmp_path / "slide.ha").write_text(SWITCH.format(down="<", up=">"))
    proc = hl("simulate", "slide.ha", cwd=tmp_path, rc=1, timeout=60)
    assert "Zeno behaviour (chattering) at t = 1:" in proc.stderr
    assert "sliding mode" in proc.stderr and "hysteresis" in proc.stderr
    run = load(SWITCH.format(down="<", up=">")).simulate()
    assert run.status is Status.ZENO and run.time == pytest.approx(1, abs=1e-9)


def test_a_sliding_surface_reached_at_a_curved_instant():
    """x' = -1 - y, y' = 1 from x = 1, y = 0: x = 1 - t - t^2/2 reaches 0 at t = sqrt(3) - 1."""
    text = """system Slide2
horizon 3
var x = 1
var y = 0
automaton A {
  initial mode Down { flow { x' = -1 - y; y' = 1 }; jump Up when x < 0 }
  mode Up { flow { x' = 1 + y; y' = 1 }; jump Down when x > 0 }
}
"""
    run = load(text).simulate()
    assert run.status is Status.ZENO and "chattering" in run.message
    assert run.time == pytest.approx(math.sqrt(3) - 1, abs=1e-8)


def test_hysteresis_is_not_chattering():
    run = load(SWITCH.format(down="<=", up=">=").replace("x <= 0", "x <= -0.1").replace("x >= 0", "x >= 0.1")).simulate()
    assert run.ok
    assert [e.time for e in run.events] == pytest.approx([1.1, 1.3, 1.5, 1.7, 1.9, 2.1, 2.3, 2.5, 2.7, 2.9], abs=1e-9)


# ---------------------------------------------------------------- stiffness

ROBERTSON = """system Robertson
horizon {horizon}
var a = 1
var b = 0
var c = 0
automaton R {{ initial mode M {{ flow {{ a' = -0.04*a + 1e4*b*c; b' = 0.04*a - 1e4*b*c - 3e7*b^2; c' = 3e7*b^2 }} }} }}
"""


def test_robertson_to_forty_matches_the_reference():
    """The reference values at t = 40 (Hairer and Wanner, Solving ODEs II)."""
    for method in ("DOP853", "Radau", "BDF"):
        run = load(ROBERTSON.format(horizon=40)).simulate(method=method, rtol=1e-10, atol=1e-14)
        assert run.ok
        v = run.values
        assert v["a"] == pytest.approx(0.7158270687, rel=1e-7)
        assert v["b"] == pytest.approx(9.185534764e-6, rel=1e-5)
        assert v["c"] == pytest.approx(0.2841637457, rel=1e-7)


def test_robertson_over_a_long_horizon_advises_an_implicit_method(tmp_path):
    """An explicit method would need ~5e7 steps to t = 1e5: it says so quickly instead of crawling."""
    (tmp_path / "rob.ha").write_text(ROBERTSON.format(horizon="1e5"))
    proc = hl("simulate", "rob.ha", cwd=tmp_path, rc=1, timeout=120)
    assert "the system may be stiff: DOP853" in proc.stderr and "(--method Radau, BDF or LSODA)" in proc.stderr
    proc = hl("simulate", "rob.ha", "--method", "Radau", cwd=tmp_path, rc=0, timeout=120)
    run = load(ROBERTSON.format(horizon="1e5")).simulate(method="Radau")
    assert sum(run.values.values()) == pytest.approx(1, abs=1e-9)  # a + b + c is conserved
    assert run.values["a"] == pytest.approx(0.01786592, rel=1e-4)


# ---------------------------------------------------------------- event instants

CLOCK = "var x = 0\nautomaton Clock {{ initial mode Run {{ flow {{ x' = 1 }} }} }}\n{automata}"


def events(text: str, **kw) -> list[tuple[float, str, str, str]]:
    run = load(text).simulate(**kw)
    assert run.ok, run.message
    return [(e.time, e.automaton, e.source, e.target) for e in run.events]


def test_simultaneous_events_in_two_automata():
    text = "system Two\nhorizon 3\n" + CLOCK.format(
        automata="""
automaton A { initial mode P { jump Q when x >= 1 }  mode Q { } }
automaton B { initial mode P { jump Q when x >= 1 }  mode Q { jump R when A.Q and x >= 2 } mode R { } }
"""
    )
    got = events(text)
    assert [g[1:] for g in got] == [("A", "P", "Q"), ("B", "P", "Q"), ("B", "Q", "R")]
    assert [g[0] for g in got] == pytest.approx([1, 1, 2], abs=1e-12)
    assert got[0][0] == got[1][0]  # one instant, not two nearby ones


def test_events_at_time_zero():
    text = "system Zero\nhorizon 1\n" + CLOCK.format(
        automata="""
automaton A { initial mode P { jump Q when x >= 0 }  mode Q { jump R when x <= 0 } mode R { } }
"""
    )
    assert events(text) == [(0.0, "A", "P", "Q"), (0.0, "A", "Q", "R")]


@pytest.mark.parametrize("method", ["DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA"])
@pytest.mark.parametrize("horizon", [0.1, 0.3, 2.2, 3.3, 10.1, 123.456])
def test_an_event_exactly_at_the_horizon_is_taken_by_every_method(method, horizon):
    """Before, RK45 and LSODA ended at x = 2.1999999999999997 and missed the jump at x >= 2.2."""
    text = f"system End\nhorizon {horizon!r}\n" + CLOCK.format(
        automata=f"""
automaton A {{ initial mode P {{ jump Q when x >= {horizon!r} }} mode Q {{ }} }}
"""
    )
    (got,) = events(text, method=method)
    assert got[1:] == ("A", "P", "Q") and got[0] == pytest.approx(horizon, rel=1e-13)
    assert events(text, method=method, until=horizon * (1 - 1e-9)) == []


SINE = """system Sine
horizon 10
var x = 0
automaton A {{
  initial mode M {{ flow {{ x' = cos(time) }}; jump Hit when x >= {level} }}
  mode Hit {{ }}
}}
"""


@pytest.mark.parametrize("method", ["DOP853", "RK45", "Radau", "LSODA"])
def test_a_guard_that_holds_only_inside_one_step_is_found(method):
    """x = sin(t) is >= 0.999 only on [asin 0.999, pi - asin 0.999], narrower than the steps the
    integrator takes there: the ends of the step both say 'below', and the jump used to be missed."""
    (got,) = events(SINE.format(level=0.999), method=method)
    assert got[0] == pytest.approx(math.asin(0.999), abs=1e-6)


def test_a_tangential_guard_is_taken_and_marked_uncertain(tmp_path):
    """x = sin(t) touches 1 at t = pi/2 without crossing: undecidable in floating point (the
    computed maximum is 1 +- 1e-10). The touch is taken at the extremum, to 1e-9, and the run
    says it is uncertain there: in Run.uncertain, the warnings, the summary and the JSON."""
    run = load(SINE.format(level=1)).simulate()
    assert run.ok
    assert run.events[0].time == pytest.approx(math.pi / 2, abs=1e-9)
    ((t, text),) = run.uncertain
    assert t == pytest.approx(math.pi / 2, abs=1e-9) and "x >= 1" in text and "uncertain" in text
    assert run.warnings == (text,)
    (tmp_path / "sine.ha").write_text(SINE.format(level=1))
    proc = hl("simulate", "sine.ha", "--out", "run.json", cwd=tmp_path, rc=0)
    assert "hybridlang: warning: at t = 1.5707" in proc.stderr
    assert "UNCERTAIN at t = 1.5707" in proc.stdout
    saved = json.loads((tmp_path / "run.json").read_text())
    (entry,) = saved["runs"][0]["uncertain"] if "runs" in saved else saved["uncertain"]
    assert (
        entry["time"] == pytest.approx(math.pi / 2, abs=1e-9)
        and entry["reason"] in (saved["runs"][0] if "runs" in saved else saved)["warnings"]
    )


def test_no_warning_for_a_guard_that_stays_clear():
    run = load(SINE.format(level=1.01)).simulate()
    assert run.ok and not run.events and run.warnings == ()


def test_a_conjunction_true_only_in_the_middle_of_a_step():
    """x = sin t: (x >= 0.9995 and time >= 1.56) holds only for t in [1.56, pi - asin 0.9995]
    (about 0.02 s wide): the jump is at 1.56, where the second atom becomes true."""
    text = SINE.format(level="0.9995 and time >= 1.56")
    (got,) = events(text)
    assert got[0] == pytest.approx(1.56, abs=1e-6)


def test_an_equality_guard_crossed_twice_inside_a_step():
    """x = sin t == 0.999 at asin 0.999 (up) and pi - asin 0.999 (down): the first is taken.
    (At 0.9999 the interval is narrower than the inner samples' spacing and is missed: see
    RELIABILITY.md, "not done".)"""
    (got,) = events(SINE.format(level="0.999").replace(">= 0.999", "== 0.999"))
    assert got[0] == pytest.approx(math.asin(0.999), abs=1e-6)
