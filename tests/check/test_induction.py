"""Method 3 (inductive invariants, differential induction) against truths derived by hand.

Each system below has a closed form or a classic argument written next to it. Properties that
hold are proved for all time; properties tightened just past their true bound, invariants that
are not inductive and systems where only the ignored detail (a reset, a parameter's sign, the
exact value of pi) breaks the claim are never proved. Every proof is sampled in the simulator
over a long horizon.
"""

from __future__ import annotations

import zlib

import pytest
from paths import ROOT
from sampling import corners_and_random

import hybridlang
from hybridlang.check.falsify.monitor import monitor
from hybridlang.check.smt.induction import atoms, check_induction, split_conjuncts
from hybridlang.check.verdict import Verdict
from hybridlang.ir.nodes import Op

TASKS = ROOT / "verification" / "tasks"
DECIDED = (Verdict.PROVED, Verdict.UNREACHABLE)


def verdict_of(m: hybridlang.Model, name: str, timeout_s: float = 30.0):
    prop = next(p for p in m.system.properties if p.name == name)
    return check_induction(m.system, prop, timeout_s=timeout_s)


# x' = 1 up to the guard x >= 1, then x := 0: x runs through [0, 1] and reaches 1 exactly at
# each jump, so x <= 1 holds and x < 1 does not (urgency bounds the flow; nothing else does).
SAWTOOTH = """
system Saw
horizon 10
var x = 0 in [0, 0.5]
automaton A {
  initial mode M {
    flow { x' = 1 }
    jump M when x >= 1 do { x := 0 }
  }
}
property closed: always x <= 1
property open: always x < 1
property below_start: always x >= 0
property past: reachable x >= 1.0001
"""

# x' = y, y' = 1 from x0, y0 in [0, 1]: x(t) = x0 + y0 t + t^2 / 2 >= 0; the proof needs the cut
# y >= 0 (y(t) = y0 + t). The claim y <= 1 is false (y grows without bound) and is dropped.
CUT = """
system Cut
horizon 10
var x = 0 in [0, 1]
var y = 0 in [0, 1]
automaton A {
  initial mode M { flow { x' = y; y' = 1 } }
}
invariant speed: y >= 0
invariant wrong: y <= 1
property x_nonneg: always x >= 0
property x_above_start: always x >= -0.001
property y_small: always y <= 1
"""

# The unicycle on the unit circle: phi = t, x = sin t, y = -cos t (x' = cos phi, y' = sin phi).
# With s = sin(phi), c = cos(phi) recast as states, (x - s)^2 + (y + c)^2 is constant (zero), so
# x^2 + y^2 stays 1 up to the rounding of the initial enclosure of sin(0), cos(0).
CIRCLE = """
system Circle
horizon 20
var x = 0
var y = -1
var phi = 0
automaton A {
  initial mode M { flow { x' = cos(phi); y' = sin(phi); phi' = 1 } }
}
invariant on_track: (x - sin(phi))^2 + (y + cos(phi))^2 <= 0.0001
property bounded: always x^2 + y^2 <= 1.03
property inside: always x^2 + y^2 <= 0.99
property left_half: always x <= 0.9
"""

# x' = -k x from x0 in [0.5, 1]: decays for k >= 0, grows for k < 0.
DECAY = """
system Decay
horizon 10
param k = 0.05 in [{lo}, 0.1]
var x = 1 in [0.5, 1]
automaton A {{
  initial mode M {{ flow {{ x' = -k * x }} }}
}}
property bounded: always x <= 1 and x >= 0
"""

# A jump that resets past the bound: x' = 1, at x >= 1 the reset x := 2 (then x' = -1 in B
# back down to 0.5, then x := 0 in M): x reaches 2.
OVERSHOOT = """
system Overshoot
horizon 10
var x = 0
automaton A {
  initial mode M {
    flow { x' = 1 }
    jump B when x >= 1 do { x := 2 }
  }
  mode B {
    flow { x' = -1 }
    jump M when x <= 0.5 do { x := 0 }
  }
}
property below_one: always x <= 1
property below_two: always x <= 2
"""

# phi stays at its start phi0; pi = 3.14159265358979...
PI_SPEC = """
system Pi
horizon 1
var phi = {phi0}
automaton A {{ initial mode M {{ }} }}
property below_pi: always phi <= pi
"""


@pytest.mark.parametrize(
    "text, prop, expected",
    [
        (SAWTOOTH, "closed", Verdict.PROVED),
        (SAWTOOTH, "below_start", Verdict.PROVED),
        (SAWTOOTH, "past", Verdict.UNREACHABLE),
        (CUT, "x_nonneg", Verdict.PROVED),
        (CUT, "x_above_start", Verdict.PROVED),
        (CIRCLE, "bounded", Verdict.PROVED),
        (DECAY.format(lo=0), "bounded", Verdict.PROVED),
        (OVERSHOOT, "below_two", Verdict.PROVED),
        (PI_SPEC.format(phi0="3.14159265358"), "below_pi", Verdict.PROVED),
    ],
)
def test_true_properties_are_proved_for_all_time(text, prop, expected):
    r = verdict_of(hybridlang.loads(text), prop)
    assert r.verdict is expected, r.reason
    assert str(r.bound) == "all time"


@pytest.mark.parametrize(
    "text, prop",
    [
        (SAWTOOTH, "open"),  # x = 1 exactly at every jump
        (CUT, "y_small"),  # y = y0 + t
        (CIRCLE, "inside"),  # x^2 + y^2 = 1
        (CIRCLE, "left_half"),  # x = 1 at t = pi/2
        (DECAY.format(lo=-0.01), "bounded"),  # k < 0: x0 = 1 grows
        (OVERSHOOT, "below_one"),  # x := 2
        (PI_SPEC.format(phi0="3.1415926536"), "below_pi"),  # 3.1415926536 > pi
    ],
)
def test_false_properties_are_never_proved(text, prop):
    r = verdict_of(hybridlang.loads(text), prop)
    assert r.verdict is Verdict.UNKNOWN, r.reason


def test_a_false_invariant_is_dropped_and_named():
    r = verdict_of(hybridlang.loads(CUT), "x_nonneg")
    assert r.verdict is Verdict.PROVED
    assert "invariant speed" in r.details["invariant"][-1] or any("speed" in c for c in r.details["invariant"])
    assert not any("wrong" in c for c in r.details["invariant"])
    unknown = verdict_of(hybridlang.loads(CUT.replace("invariant speed: y >= 0\n", "")), "x_nonneg")
    assert unknown.verdict is Verdict.UNKNOWN
    assert "by the flow in A.M" in unknown.reason


def test_eventually_is_left_to_other_methods():
    m = hybridlang.loads(SAWTOOTH + "property back: eventually x <= 0.1 within 2\n")
    r = verdict_of(m, "back")
    assert r.verdict is Verdict.UNKNOWN and "only always" in r.reason


def test_transcendental_flows_without_a_polynomial_argument_are_unknown():
    m = hybridlang.loads("""
system T
horizon 1
var x = 0 in [0, 1]
automaton A { initial mode M { flow { x' = exp(x) } } }
property up: always x >= 0
""")
    r = verdict_of(m, "up")
    assert r.verdict is Verdict.UNKNOWN and "induction" in r.reason


def test_conjuncts_and_atoms_of_a_condition():
    m = hybridlang.loads(SAWTOOTH + "property box: always not (x > 2 or x < -1) and (x <= 1 or x == 3)\n")
    prop = next(p for p in m.system.properties if p.name == "box")
    parts = split_conjuncts(prop.condition.expr)
    assert len(parts) == 3  # x <= 2, x >= -1, (x <= 1 or x == 3)
    kinds = sorted((a.strict, a.poly.op) for part in parts for a in atoms(part))
    assert len(kinds) == 5 and all(not strict for strict, _ in kinds) and {op for _, op in kinds} == {Op.SUB}


TASK_PROOFS = [
    ("thermostat.ha", "band", Verdict.PROVED),
    ("thermostat.ha", "too_cold", Verdict.UNREACHABLE),
    ("ball.ha", "never_above_start", Verdict.PROVED),
    ("ball.ha", "above_floor", Verdict.PROVED),
    ("water_tank.ha", "level_band", Verdict.PROVED),
    ("water_tank.ha", "overflow", Verdict.UNREACHABLE),
    ("fischer.ha", "mutex", Verdict.PROVED),
    ("fischer.ha", "both_in", Verdict.UNREACHABLE),
]


@pytest.mark.parametrize("spec, prop, expected", TASK_PROOFS)
def test_campaign_systems_with_stated_invariants(spec, prop, expected):
    r = verdict_of(hybridlang.load(TASKS / spec, allow_imports_outside=True), prop)
    assert r.verdict is expected, r.reason


@pytest.mark.parametrize(
    "spec, prop",
    [
        ("thermostat.ha", "band_tightened"),
        ("thermostat.ha", "start_band_tightened"),
        ("ball.ha", "start_tightened"),
        ("water_tank.ha", "level_top_tightened"),
        ("water_tank.ha", "level_bottom_tightened"),
        ("fischer_broken.ha", "mutex"),  # the same invariants, A > B: not inductive
        ("fischer_broken.ha", "both_in"),
    ],
)
def test_campaign_properties_past_their_truth_are_never_proved(spec, prop):
    r = verdict_of(hybridlang.load(TASKS / spec, allow_imports_outside=True), prop)
    assert r.verdict is Verdict.UNKNOWN, r.reason


PROOF_CASES = [
    (SAWTOOTH, "closed"),
    (SAWTOOTH, "past"),
    (CUT, "x_nonneg"),
    (CIRCLE, "bounded"),
    (DECAY.format(lo=0), "bounded"),
    (OVERSHOOT, "below_two"),
]


@pytest.mark.parametrize("text, prop", PROOF_CASES)
def test_every_proof_survives_sampled_simulations_over_a_long_horizon(text, prop):
    m = hybridlang.loads(text)
    r = verdict_of(m, prop)
    assert r.verdict in DECIDED
    p = next(q for q in m.system.properties if q.name == prop)
    until = 40.0
    for initial, params in corners_and_random(m, 40, seed=zlib.crc32(f"{prop}{text}".encode())):
        run = m.simulate(set=initial, params=params, until=until)
        outcome = monitor(run, p, m.system, until)
        if r.verdict is Verdict.UNREACHABLE:
            assert not outcome.holds or outcome.robustness < 1e-6, (initial, params, outcome.explanation)
        else:
            assert outcome.holds or outcome.robustness > -1e-6, (initial, params, outcome.explanation)


def test_exact_polynomial_division():
    from hybridlang.ir import polynomial as P

    m = hybridlang.loads("system S\nparam k = 1 in [0, 2]\nvar x = 0\nvar y = 0\nautomaton A { initial mode M { } }\n")
    exact = P.exact_constants(m.system)
    from hybridlang.ir.nodes import apply, num, param, var

    x, y, k = var("x"), var("y"), param("k")
    b = P.from_expr(apply(Op.SUB, apply(Op.MUL, k, x), y), exact)  # k x - y
    q = P.from_expr(apply(Op.ADD, apply(Op.MUL, x, y), num(3)), exact)  # x y + 3
    r = P.from_expr(apply(Op.MUL, num(2), y), exact)  # a remainder the leading term cannot divide
    a = P.add(P.mul(q, b), r)
    q2, r2 = P.divide(a, b)
    assert P.add(P.mul(q2, b), r2) == a  # the identity always holds exactly
    _, none = P.divide(P.mul(q, b), b)
    assert none == {}  # an exact multiple leaves no remainder
    assert P.from_expr(P.to_expr(a), exact) == a
