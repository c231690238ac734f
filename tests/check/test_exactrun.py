"""Counterexamples validated by an exact z3 model of the one run (check/evidence/exactrun.py).

Every case has a truth derived by hand from closed forms (written next to it). A real
counterexample must be validated, with the evidence's failure instant inside the analytic window;
a claimed counterexample that is not a run of the system, or a run that does not fail, must be
refused. The jump sequences are written by hand, not taken from the simulator."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from paths import ROOT

import hybridlang
from hybridlang.check.evidence.exactrun import validate_exact
from hybridlang.check.verdict import Counterexample, EvidenceMethod, Verdict

TASKS = ROOT / "verification" / "tasks"


def _model(source: str | Path):
    return hybridlang.load(str(source)) if isinstance(source, Path) else hybridlang.loads(source)


def _validate(model, name: str, events=(), *, initial=None, params=None, time=1.0, seconds=30.0):
    prop = next(p for p in model.system.properties if p.name == name)
    cex = Counterexample(name, prop.kind, dict(initial or {}), dict(params or {}), 10.0, time, tuple(events), -1.0, "claimed")
    return validate_exact(model.system, prop, cex, seconds=seconds)


def _inside(result, low: float, high: float) -> None:
    assert result.evidence is not None, result.reason
    assert result.evidence.method is EvidenceMethod.EXACT
    t0, t1 = result.evidence.time
    assert low <= t0 <= t1 <= high, (t0, t1, low, high)


def _refused(result) -> None:
    assert result.evidence is None, result.evidence and result.evidence.summary
    assert result.reason


# ---------------------------------------------------------------- the point-guard task

POINT = TASKS / "soundness" / "point_guard.ha"
# Q jumps at t = 0.5 (1*time - time^2 >= 0.25 only there); P at t = 1 (x >= 1 and x <= 1 only there),
# T at t = 1 (h = t - t^2/2 touches 0.5 at its apex); at t = 1 P before T (declaration order).
POINT_RUN = ((0.5, "Q", "A", "B"), (1.0, "P", "A", "B"), (1.0, "T", "A", "B"))


def test_point_guard_p_max_below_is_violated():
    # x = t up to 1, then frozen at 1: x > 0.999 on (0.999, 2]
    result = _validate(_model(POINT), "p_max_below", POINT_RUN, time=1.0)
    _inside(result, 0.999, 2.0)
    x0, x1 = result.evidence.state["x"]
    assert 0.999 < x0 <= x1 <= 1.0


def test_point_guard_q_late_is_witnessed_at_one_half():
    # Q.B is entered at exactly t = 0.5 <= 0.5005
    result = _validate(_model(POINT), "q_late", POINT_RUN, time=0.5)
    _inside(result, 0.5, 0.5005)
    assert "Q.B" in result.evidence.modes


@pytest.mark.parametrize("name", ["p_late", "p_max", "t_late", "t_max", "q_max", "p_early"])
def test_point_guard_true_properties_are_never_validated(name):
    # all TRUE (see the task's comments): no run fails them, the real one included
    _refused(_validate(_model(POINT), name, POINT_RUN, time=1.0))


def test_the_run_that_misses_the_point_guards_is_refused():
    # what a simulator that steps over the point guards reports: no jump at all, x = t > 1.001
    # at t = 1.5. It is not the run (Q must jump at 0.5, P at 1), so x <= 1.001 holds on it.
    _refused(_validate(_model(POINT), "p_max", (), time=1.5))
    # nor the run that misses Q's touch only: P and T jump at 1, but Q never
    _refused(_validate(_model(POINT), "q_max", POINT_RUN[1:], time=1.5))


def test_q_late_tightened_below_the_touch_is_refused():
    text = POINT.read_text().replace("reachable Q.B within 0.5005", "reachable Q.B within 0.4995")
    _refused(_validate(_model(text), "q_late", POINT_RUN, time=0.5))


# x = t in P; the jump to Q (x frozen) when GUARD
GUARDED = """horizon 2
var x = 0
automaton A {
  initial mode P {
    flow { x' = 1 }
    jump Q when GUARD
  }
  mode Q { flow { x' = 0 } }
}
"""
TOUCH = "\nsystem Touch\n" + GUARDED + "property below: always x <= BOUND within 2\n"


@pytest.mark.parametrize(
    ("guard", "jump_at"),
    [
        ("x >= 1 and x <= 1", 1.0),  # a point guard: the atoms cross at t = 1 from opposite sides
        ("2 * time - time^2 >= 1", 1.0),  # a touch at the maximum of 2t - t^2, t = 1 only
        ("1 * time - time^2 >= 0.25", 0.5),  # -(t - 1/2)^2 >= 0: t = 1/2 only
        ("x > 1", 1.0),  # strict: holds on (1, ...), taken at its infimum 1
        ("x == 0.75", 0.75),  # an equality: at t = 3/4 only
    ],
)
def test_a_guard_that_holds_at_one_instant_is_taken_there(guard, jump_at):
    # x = t until the jump, then frozen at jump_at: `always x <= jump_at` holds, any bound below fails
    tight = _model(TOUCH.replace("GUARD", guard).replace("BOUND", repr(jump_at)))
    _refused(_validate(tight, "below", [(jump_at, "A", "P", "Q")], time=jump_at))
    below = _model(TOUCH.replace("GUARD", guard).replace("BOUND", repr(jump_at - 1e-6)))
    result = _validate(below, "below", [(jump_at, "A", "P", "Q")], time=jump_at)
    _inside(result, jump_at - 1e-6, 2.0)
    # the run that misses the guard (x = t up to 1.5) is no run: on the real one x <= jump_at
    _refused(_validate(tight, "below", [], time=1.5))


MOVES = "\nsystem Moves\n" + GUARDED + "property moved: reachable A.Q within 2\nproperty below: always x <= 1.5 within 2\n"


@pytest.mark.parametrize(
    "guard",
    [
        "x > 1 and x < 1",  # holds nowhere
        "2 * time - time^2 >= 1 + 1e-9",  # 2t - t^2 <= 1 everywhere: a touch just missed
        "x >= 1 and x <= 1 and x != 1",  # the point guard with its only point removed
    ],
)
def test_a_guard_that_never_holds_is_never_taken(guard):
    model = _model(MOVES.replace("GUARD", guard))
    _refused(_validate(model, "moved", [(1.0, "A", "P", "Q")], time=1.0))
    # the real run has no jump: x = t > 1.5 on (1.5, 2]. The claimed jump is not needed for that
    # (the evidence is the run's prefix before it: 0 jumps).
    for claimed in ([], [(1.0, "A", "P", "Q")]):
        result = _validate(model, "below", claimed, time=1.75)
        _inside(result, 1.5, 2.0)
        assert "0 jumps" in result.evidence.summary


def test_the_apex_touch_of_h():
    # h = t - t^2/2 from h = 0, v = 1 touches 0.5 at t = 1: `h >= 0.5` is taken there, h frozen at 0.5
    text = """
system Apex
horizon 2
var h = 0
var v = 1
automaton T {
  initial mode A { flow { h' = v; v' = -1 }; jump B when h >= 0.5 }
  mode B { }
}
property reached: reachable T.B within 1
property early: reachable T.B within 0.999
property low: always v >= 0.0001 within 2
"""
    model = _model(text)
    _inside(_validate(model, "reached", [(1.0, "T", "A", "B")], time=1.0), 1.0, 1.0)
    _refused(_validate(model, "early", [(1.0, "T", "A", "B")], time=1.0))
    # v = 1 - t > 0 before the jump, v = 0 frozen after it: v >= 0.0001 fails on (0.9999, 2]
    _inside(_validate(model, "low", [(1.0, "T", "A", "B")], time=1.5), 0.9999, 2.0)
    # without the jump v = 1 - t keeps falling; that run is not the system's
    _refused(_validate(_model(text.replace("v >= 0.0001", "v >= -0.5")), "low", [], time=1.6))


# ---------------------------------------------------------------- several jumps

BALL = TASKS / "ball.ha"
G = 9.81
T1 = math.sqrt(2 * 10 / G)  # first impact from h0 = 10, v0 = 0
BALL_RUN = ((T1, "Ball", "Fly", "Fly"), (T1 * (1 + 2 * 0.8), "Ball", "Fly", "Fly"))  # c = 0.8: dwell 2 c t1
CORNER = {"initial": {"h": 10.0, "v": 0.0}, "params": {"c": 0.8}}


def test_ball_second_arc_tightened_is_violated_near_the_apex():
    # apex of arc 2: c^2 h0 = 6.4 at t1 (1 + c) = 2.5701; h > 6.35 where |t - 2.5701| < sqrt(0.1 / g) = 0.101
    result = _validate(_model(BALL), "second_arc_tightened", BALL_RUN, time=2.57, **CORNER)
    window = math.sqrt(2 * 0.05 / G)
    _inside(result, max(2.0, T1 * 1.8 - window), T1 * 1.8 + window)
    h0, h1 = result.evidence.state["h"]
    assert 6.35 < h0 <= h1 <= 6.4 + 1e-12


def test_ball_bound_at_the_exact_apex():
    # the apex is exactly c^2 h0 = 6.4 (4/5 and 10 exact ends): h <= 6.4 holds, h <= 6.3999 fails
    text = BALL.read_text()
    holds = _model(text.replace("h <= 6.35)", "h <= 6.4)"))
    _refused(_validate(holds, "second_arc_tightened", BALL_RUN, time=2.57, **CORNER))
    fails = _model(text.replace("h <= 6.35)", "h <= 6.3999)"))
    _inside(_validate(fails, "second_arc_tightened", BALL_RUN, time=2.57, **CORNER), 2.4, 2.75)


def test_ball_true_properties_are_refused():
    model = _model(BALL)
    for name in ("never_above_start", "above_floor", "second_arc", "too_high_second_arc", "bounces"):
        _refused(_validate(model, name, BALL_RUN, time=2.57, **CORNER))


def test_ball_eventually_within_the_first_impact():
    # t1 = sqrt(20 / 9.81) = 1.427843 from h0 = 10: v > 0 only after the bounce at t1
    text = BALL.read_text()
    _inside(_validate(_model(BALL), "bounces_early", (), time=1.42, **CORNER), 0.0, 1.42 + 1e-12)
    late = _model(text.replace("within 1.42\n", "within 1.4278\n"))
    _inside(_validate(late, "bounces_early", (), time=1.4278, **CORNER), 0.0, 1.4278 + 1e-12)
    # within 1.4279 the bounce (at t1 < 1.4279) gives v > 0: the claim fails with or without the jump
    early = _model(text.replace("within 1.42\n", "within 1.4279\n"))
    _refused(_validate(early, "bounces_early", (), time=1.4279, **CORNER))
    _refused(_validate(early, "bounces_early", BALL_RUN[:1], time=1.4279, **CORNER))


def test_ball_start_inside_and_outside_the_set():
    model = _model(BALL)
    # h0 = 9.995 is inside [9.5, 10] and above 9.99: start_tightened fails at t = 0
    result = _validate(model, "start_tightened", (), time=0.0, initial={"h": 9.995, "v": 0.0}, params={"c": 0.75})
    _inside(result, 0.0, 0.0)
    assert "end" not in result.evidence.summary
    # h0 = 10.5 is outside the set: no counterexample, whatever the run
    outside = _validate(model, "start_tightened", (), time=0.0, initial={"h": 10.5, "v": 0.0}, params={"c": 0.75})
    _refused(outside)
    assert "outside" in outside.reason
    # c = 0.9 is outside its range
    _refused(_validate(model, "second_arc_tightened", BALL_RUN, time=2.6, initial={"h": 10.0}, params={"c": 0.9}))


def test_a_value_at_an_end_is_that_end():
    # the double nearest 1/3 is below 1/3 and becomes 1/3; the double nearest 0.1 is above 1/10 and
    # becomes 1/10, which satisfies x <= 0.1
    third = _model("""
system Third
horizon 1
var x = 0 in [0, 1/3]
automaton A { initial mode M { flow { x' = 0 } } }
property small: always x <= 0.33
""")
    result = _validate(third, "small", (), initial={"x": 1 / 3}, time=0.0)
    _inside(result, 0.0, 1.0)
    assert "x at the high end" in result.evidence.summary
    tenth = _model("""
system Tenth
horizon 1
var x = 0 in [0, 0.1]
automaton A { initial mode M { flow { x' = 0 } } }
property small: always x <= 0.1
""")
    _refused(_validate(tenth, "small", (), initial={"x": 0.1}, time=0.0))


THERMOSTAT = """
system Clocks
horizon 12
var x = 0
var T = 0
automaton H {
  initial mode On {
    flow { x' = 1; T' = 2 }
    invariant x <= 2
    jump Off when x >= 2 do { x := 0 }
  }
  mode Off {
    flow { x' = 1; T' = -1 }
    jump On when x >= 3 do { x := 0 }
  }
}
property hot: always T <= 4.5 within BOUND
"""
# T: 0 -> 4 on [0, 2], 4 -> 1 on [2, 5], 1 -> 5 on [5, 7], 5 -> 2 on [7, 10]: T = 4.5 at t = 6.75
THERMO_RUN = ((2.0, "H", "On", "Off"), (5.0, "H", "Off", "On"), (7.0, "H", "On", "Off"))


def test_thermostat_clocks_bound_just_short_and_past_the_crossing():
    _refused(_validate(_model(THERMOSTAT.replace("BOUND", "6.75")), "hot", THERMO_RUN, time=6.75))
    _inside(_validate(_model(THERMOSTAT.replace("BOUND", "6.76")), "hot", THERMO_RUN, time=6.76), 6.75, 6.76)
    _inside(_validate(_model(THERMOSTAT.replace("BOUND", "12")), "hot", THERMO_RUN, time=7.0), 6.75, 7.5)
    # the candidate's jump times are hints only: wrong floats do not matter
    skewed = tuple((t + 0.3, *rest) for t, *rest in THERMO_RUN)
    _inside(_validate(_model(THERMOSTAT.replace("BOUND", "12")), "hot", skewed, time=7.0), 6.75, 7.5)
    # a sequence that does not follow the modes is refused
    _refused(_validate(_model(THERMOSTAT.replace("BOUND", "12")), "hot", ((2.0, "H", "Off", "On"),), time=7.0))


def test_an_invariant_stops_the_run():
    # On's invariant x <= 1.5 fails just after t = 1.5, before its guard x >= 2: the run stops at
    # 1.5 with T = 3, so T <= 3.5 holds on it and the claimed jump at 2 is no run
    text = THERMOSTAT.replace("invariant x <= 2", "invariant x <= 1.5").replace("T <= 4.5", "T <= 3.5").replace("BOUND", "12")
    _refused(_validate(_model(text), "hot", THERMO_RUN, time=7.0))
    _refused(_validate(_model(text), "hot", (), time=1.9))


# ---------------------------------------------------------------- jumps at one instant: priority

FISCHER = TASKS / "fischer_broken.ha"
# a1 = 1.1, a2 = 0, by hand: at t = 0 P1 Idle -> Req, then (from the first automaton again) P2
# Idle -> Req (id is still 0), P2 Req -> Wait (x2 >= a2 = 0, id := 2); P2 enters CS at 1 (id == 2),
# P1 writes at 1.1 (id := 1) and enters CS at 2.1 (id == 1) while P2 is in CS until 3.
FISCHER_RUN = (
    (0.0, "P1", "Idle", "Req"),
    (0.0, "P2", "Idle", "Req"),
    (0.0, "P2", "Req", "Wait"),
    (1.0, "P2", "Wait", "CS"),
    (1.1, "P1", "Req", "Wait"),
    (2.1, "P1", "Wait", "CS"),
)


def test_fischer_mutual_exclusion_fails_at_the_corner():
    model = _model(FISCHER)
    for name in ("mutex", "both_in"):
        result = _validate(model, name, FISCHER_RUN, params={"a1": 1.1, "a2": 0.0}, time=2.1)
        _inside(result, 2.1 - 1e-12, 3.0)
        assert "P1.CS" in result.evidence.modes and "P2.CS" in result.evidence.modes
    # progress holds (the last writer is in CS by 2.1 <= 2.15)
    _refused(_validate(model, "progress", FISCHER_RUN, params={"a1": 1.1, "a2": 0.0}, time=2.15))


def test_fischer_the_other_corner_is_safe_in_declaration_order():
    # a1 = 0, a2 = 1.1: at t = 0 P1 Idle -> Req, then P1 Req -> Wait (x1 >= 0; P1 comes first) sets
    # id := 1, so P2 never reads id == 0. The claimed run in which P2 reads first breaks the order.
    claimed = (
        (0.0, "P1", "Idle", "Req"),
        (0.0, "P2", "Idle", "Req"),
        (0.0, "P1", "Req", "Wait"),
        (1.0, "P1", "Wait", "CS"),
        (1.1, "P2", "Req", "Wait"),
        (2.1, "P2", "Wait", "CS"),
    )
    model = _model(FISCHER)
    _refused(_validate(model, "mutex", claimed, params={"a1": 0.0, "a2": 1.1}, time=2.1))
    _refused(_validate(model, "both_in", claimed, params={"a1": 0.0, "a2": 1.1}, time=2.1))


PRIORITY = """
system Priority
horizon 3
automaton A {
  initial mode P { jump Q when time > 1 }
  mode Q { }
}
automaton B {
  initial mode P { jump Q when time >= 1 and A.P }
  mode Q { }
}
property a_moves: reachable A.Q within 2
property b_moves: reachable B.Q within 3
property b_stays: always B.P within 3
"""


def test_priority_counts_a_guard_that_holds_just_after_the_instant():
    # at t = 1 A's guard holds just after (time > 1), B's at the instant: both are enabled, A is
    # first. After A's jump B's guard is false (A.Q), so B never jumps: b_stays holds.
    model = _model(PRIORITY)
    _inside(_validate(model, "a_moves", [(1.0, "A", "P", "Q")], time=1.0), 1.0, 1.0)
    claimed = [(1.0, "B", "P", "Q"), (1.0, "A", "P", "Q")]
    _refused(_validate(model, "b_moves", claimed, time=1.0))
    _refused(_validate(model, "b_stays", claimed, time=1.0))
    _refused(_validate(model, "b_stays", [(1.0, "A", "P", "Q")], time=2.0))


def test_a_zero_time_chain_is_re_evaluated_from_the_first_automaton():
    # at t = 1 B jumps (A's guard needs B.Q); then from A again: A jumps at the same instant
    text = """
system Chain
horizon 3
automaton A {
  initial mode P { jump Q when B.Q }
  mode Q { }
}
automaton B {
  initial mode P { jump Q when time >= 1 }
  mode Q { }
}
property a_moves: reachable A.Q within 1
property a_late: reachable A.Q within 0.999
"""
    model = _model(text)
    run = [(1.0, "B", "P", "Q"), (1.0, "A", "P", "Q")]
    _inside(_validate(model, "a_moves", run, time=1.0), 1.0, 1.0)
    _refused(_validate(model, "a_late", run, time=1.0))


# ---------------------------------------------------------------- what is out of reach


def test_a_flow_without_a_closed_form_is_refused_with_the_reason():
    model = _model("""
system Decay
horizon 2
var x = 1
automaton A { initial mode M { flow { x' = -x } } }
property low: always x >= 0.5 within 2
""")
    result = _validate(model, "low", (), time=1.5)
    _refused(result)
    assert "closed form" in result.reason


def test_a_guard_of_degree_three():
    # x = t^3 (x' = 3 time^2): x >= 1/8 from t = 1/2; the jump freezes x at 1/8. The guard's atom
    # has degree 3 in tau: decided through a z3 quantifier, exactly.
    text = """
system Cubic
horizon 2
var x = 0
automaton A {
  initial mode P { flow { x' = 3 * time^2 }; jump Q when x >= 0.125 }
  mode Q { }
}
property small: always x <= 0.1249 within 2
property tight: always x <= 0.125 within 2
"""
    model = _model(text)
    _inside(_validate(model, "small", [(0.5, "A", "P", "Q")], time=0.5), 0.1249 ** (1 / 3), 2.0)
    _refused(_validate(model, "tight", [(0.5, "A", "P", "Q")], time=0.5))


# ---------------------------------------------------------------- eventually: the whole of [0, T]


@pytest.mark.parametrize(
    "guard",
    [
        "x > 1",  # holds just after t = 1 (not at it): taken at its infimum 1
        "x >= 1 and x <= 1",  # holds at t = 1 only
    ],
)
def test_eventually_counts_a_jump_at_the_bound_itself(guard):
    # the jump is taken at t = 1, so A.Q holds at t = 1 <= 1
    text = """
system AtBound
horizon 2
var x = 0
automaton A {
  initial mode P { flow { x' = 1 }; jump Q when GUARD }
  mode Q { }
}
property on_time: eventually A.Q within 1
property too_soon: eventually A.Q within 0.9999
"""
    model = _model(text.replace("GUARD", guard))
    _refused(_validate(model, "on_time", (), time=1.0))
    _refused(_validate(model, "on_time", [(1.0, "A", "P", "Q")], time=1.0))
    _inside(_validate(model, "too_soon", (), time=0.9999), 0.0, 0.9999 + 1e-12)


def test_eventually_sees_the_modes_passed_on_the_way():
    # A.Q on [0.5, 0.7] (clock guards), and B.Q at the one instant 0.5 inside a zero-time chain
    text = """
system OnTheWay
horizon 2
automaton A {
  initial mode P { jump Q when time >= 0.5 }
  mode Q { jump R when time >= 0.7 }
  mode R { }
}
automaton B {
  initial mode P { jump Q when A.Q }
  mode Q { jump R when true }
  mode R { }
}
property a_passes: eventually A.Q within 1
property b_passes: eventually B.Q within 1
property a_never: eventually A.Q within 0.4
"""
    run = [(0.5, "A", "P", "Q"), (0.5, "B", "P", "Q"), (0.5, "B", "Q", "R"), (0.7, "A", "Q", "R")]
    model = _model(text)
    _refused(_validate(model, "a_passes", run, time=1.0))
    _refused(_validate(model, "b_passes", run, time=1.0))
    _inside(_validate(model, "a_never", run, time=0.4), 0.0, 0.4 + 1e-12)
    # the real run reaches R in both automata by 0.7
    result = _validate(model, "b_passes", run[:1], time=1.0)
    _refused(result)


# ---------------------------------------------------------------- runs the language stops

HALVING = """
system Halving
horizon 3
var x = 0
var w = 1
automaton A {
  initial mode M {
    flow { x' = 1 }
    jump M when x >= w do { x := 0; w := w / 2 }
  }
}
property small: reachable w <= SMALL within 3
"""
# dwell k = 2^-k, so jump k + 1 is at 2 - 2^-k and w = 2^-(k + 1) after it; the dwells shrink
# from the first on, and after 30 of them in a row the run stops as Zeno (language.md 7.8)


def _halvings(k: int):
    return [(2 - 2.0**-j, "A", "M", "M") for j in range(k)]


def test_accumulating_jump_times_stop_the_run():
    # w <= 2^-20 after 20 jumps (19 shrinking dwells): a real witness, at t = 2 - 2^-19
    few = _validate(_model(HALVING.replace("SMALL", "0.5^20")), "small", _halvings(20), time=2.0)
    _inside(few, 2 - 2.0**-19, 2 - 2.0**-19)
    # w <= 2^-40 needs 40 jumps: the language's run stops (Zeno) before, so it is refused
    many = _validate(_model(HALVING.replace("SMALL", "0.5^40")), "small", _halvings(40), time=2.0)
    _refused(many)
    assert "Zeno" in many.reason


def test_out_of_time_is_not_validated():
    result = _validate(_model(POINT), "p_max_below", POINT_RUN, time=1.0, seconds=1e-9)
    _refused(result)
    assert result.timed_out and "out of time" in result.reason


def test_a_transcendental_guard_is_refused_with_the_reason():
    model = _model("""
system Wave
horizon 4
var x = 0
automaton A {
  initial mode P { flow { x' = 1 }; jump Q when sin(x) >= 0.5 }
  mode Q { }
}
property stays: always A.P within 4
""")
    result = _validate(model, "stays", [(math.pi / 6, "A", "P", "Q")], time=0.6)
    _refused(result)
    assert "sin" in result.reason


ENTRY = """
system Entry
horizon 2
var x = 0
automaton A {
  initial mode P { flow { x' = 1 }; jump Q when x >= 1 }
  mode Q { flow { x' = 1 }; jump R when x > 1 }
  mode R { flow { x' = 1 } }
}
property r_on_time: reachable A.R within 1
property q_later: reachable A.Q and x >= 1.5 within 2
"""


def test_a_mode_entered_on_the_boundary_of_a_strict_guard_leaves_at_once():
    # Q is entered at t = 1 with x = 1; x > 1 holds on (1, ...), so Q -> R is taken at t = 1 (its
    # infimum) in the same instant. (The simulator, as of this writing, stays in Q: its run, with
    # the one jump P -> Q, claims Q at x = 1.5, which is no run of the system.)
    model = _model(ENTRY)
    run = [(1.0, "A", "P", "Q"), (1.0, "A", "Q", "R")]
    _inside(_validate(model, "r_on_time", run, time=1.0), 1.0, 1.0)
    _refused(_validate(model, "q_later", run[:1], time=1.5))
    _refused(_validate(model, "q_later", run, time=1.5))


TWIN = """
system Twin
horizon 2
var x = 0
var y = 0
automaton A {
  initial mode P {
    flow { x' = 1 }
    jump Q when x >= FIRST do { y := 1 }
    jump Q when x >= 0.5 do { y := 2 }
  }
  mode Q { }
}
property not_two: always y != 2 within 2
property not_one: always y != 1 within 2
"""


@pytest.mark.parametrize(
    ("first", "y"),
    [
        ("1", 2),  # only the second jump is enabled at t = 0.5: y := 2
        ("0.5", 1),  # both are enabled at t = 0.5: the first written wins, y := 1
    ],
)
def test_two_jumps_to_the_same_mode_by_the_order_written(first, y):
    model = _model(TWIN.replace("FIRST", first))
    event = [(0.5, "A", "P", "Q")]
    hit, miss = ("not_two", "not_one") if y == 2 else ("not_one", "not_two")
    _inside(_validate(model, hit, event, time=0.5), 0.5, 0.5)
    _refused(_validate(model, miss, event, time=0.5))


# ---------------------------------------------------------------- the falsifier's candidates


@pytest.mark.parametrize(
    ("path", "name", "real"),
    [
        (POINT, "p_max_below", True),
        (POINT, "q_late", True),
        (POINT, "p_max", False),
        (POINT, "t_max", False),
        (POINT, "t_late", False),
        (FISCHER, "mutex", True),
        (FISCHER, "progress", False),
        (BALL, "second_arc_tightened", True),
        (BALL, "second_arc", False),
    ],
)
def test_the_simulators_candidates_are_validated_exactly_when_real(path, name, real):
    # the falsifier's runs (floating-point starts and jump times) as candidates: the truths are the
    # tasks' hand-derived ones (see their comments)
    from dataclasses import replace

    from hybridlang.check.falsify.search import falsify_search

    model = _model(path)
    prop = next(p for p in model.system.properties if p.name == name)

    def accept(cex, run):
        result = validate_exact(model.system, prop, cex, seconds=20)
        return replace(cex, evidence=result.evidence) if result.evidence is not None else result.reason

    found = falsify_search(model, prop, budget_runs=60, seed=1, deadline_s=60, accept=accept)
    if real:
        assert found.counterexample is not None and found.counterexample.evidence.method is EvidenceMethod.EXACT, found.rejected
    else:
        assert found.counterexample is None


# ---------------------------------------------------------------- a start that already fails

ROTATION = """system Rotation
horizon 4
var x = 1 in [0.99, 1]
var y = 0
automaton R {
  initial mode P { flow { x' = -y; y' = x }; invariant y >= 0; jump N may when y <= 0 }
  mode N { flow { x' = -y; y' = x }; invariant y <= 0; jump P may when y >= 0 }
}
property tight: always x^2 + y^2 <= 0.999
property exact: always x^2 + y^2 <= 1
property seen: reachable x >= 0.995
"""


def test_a_start_that_fails_is_evidence_without_a_closed_form():
    model = _model(ROTATION)
    # x' = -y, y' = x has no polynomial closed form: only the start can be shown exactly
    _inside(_validate(model, "tight", initial={"x": 1.0, "y": 0.0}, time=0.0), 0.0, 0.0)
    _inside(_validate(model, "seen", initial={"x": 0.996, "y": 0.0}, time=0.0), 0.0, 0.0)
    # x^2 + y^2 = 1 meets the bound exactly; 0.99^2 < 0.999 does not fail at the start
    _refused(_validate(model, "exact", initial={"x": 1.0, "y": 0.0}, time=0.0))
    _refused(_validate(model, "tight", initial={"x": 0.99, "y": 0.0}, time=0.0))
    _refused(_validate(model, "seen", initial={"x": 0.994, "y": 0.0}, time=0.0))


def test_a_start_outside_its_modes_invariant_is_not_taken_as_failing():
    model = _model(ROTATION.replace("var y = 0", "var y = 0 in [-0.1, 0]"))
    # y = -0.05 breaks P's invariant y >= 0: no reading of the semantics needs that state visited
    _refused(_validate(model, "tight", initial={"x": 1.0, "y": -0.05}, time=0.0))
    assert model.check(method="falsify")[0].verdict is Verdict.VIOLATED
