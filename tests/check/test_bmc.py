"""Method 2 (bounded model checking with z3) against truths derived by hand.

Every verdict here has an independent reason written next to it: a closed form, a classic
protocol argument, an exact boundary. Properties tightened just past their true bound must never
be proved; every counterexample must replay in the simulator; every proof is sampled.
"""

from __future__ import annotations

import dataclasses
import functools
import zlib
from fractions import Fraction

import pytest
import z3
from paths import ROOT, SUPPORT
from sampling import corners_and_random

import hybridlang
from hybridlang.check.falsify.monitor import monitor
from hybridlang.check.smt.bmc import NO_CLOSED_FORM, check_bmc, closed_form_obstacle
from hybridlang.check.smt.z3enc import (
    Encoder,
    NotPolynomial,
    Poly,
    PolyEncoder,
    Symbols,
    Unsupported,
    closed_form,
    condition,
    exists_in,
    rational,
)
from hybridlang.check.verdict import Method, Verdict
from hybridlang.ir import nodes as ir

SPECS = SUPPORT / "specs_bmc"
DECIDED_FOR_ALL = (Verdict.PROVED, Verdict.UNREACHABLE)


@functools.cache
def model(name: str) -> hybridlang.Model:
    return hybridlang.load(SPECS / f"{name}.ha")


def prop_of(m: hybridlang.Model, name: str) -> ir.Property:
    return next(p for p in m.system.properties if p.name == name)


@functools.cache
def result(spec: str, prop: str, max_jumps: int = 16):
    m = model(spec)
    return check_bmc(m, prop_of(m, prop), max_jumps=max_jumps, timeout_s=120)


def spec_model(text: str) -> hybridlang.Model:
    return hybridlang.loads(text, name="test.ha")


def check_text(text: str, prop: str, *, max_jumps: int = 8, timeout_s: float = 60):
    m = spec_model(text)
    return check_bmc(m, prop_of(m, prop), max_jumps=max_jumps, timeout_s=timeout_s)


# ---------------------------------------------------------------- the encoder


def _valid(formula: z3.BoolRef, *assumptions: z3.BoolRef) -> bool:
    s = z3.Solver()
    s.add(*assumptions)
    s.add(z3.Not(formula))
    return s.check() == z3.unsat


def _system(text: str = "") -> ir.System:
    return spec_model("system S\n" + text).system


def test_numbers_stay_exact_rationals():
    assert rational(Fraction("0.1")).as_fraction() == Fraction(1, 10)
    system = _system("const a = 0.1\nconst b = 3 * a\n")
    symbols = Symbols(system, {})
    b = z3.simplify(symbols.constant("b"))
    assert b.as_fraction() == Fraction(3, 10)  # in floats 3 * 0.1 != 0.3
    assert 3 * 0.1 != 0.3
    e = Encoder(symbols).real(ir.num("0.1"))
    assert z3.simplify(e).as_fraction() == Fraction(1, 10)


def test_sqrt_of_a_constant_is_exact_and_constrained():
    system = _system("const s = sqrt(2)\n")
    symbols = Symbols(system, {})
    s = symbols.constant("s")
    assert _valid(z3.And(s * s == 2, s > 0), *symbols.side)
    assert symbols.obligations == []  # 2 >= 0 folds away


def test_unsupported_functions_say_why():
    system = _system("var x = 1\n")
    enc = Encoder(Symbols(system, {}), variables={"x": z3.Real("x")})
    for text in ("sin(x)", "pi", "exp(1)", "x ^ 0.5", "x ^ -1", "1 / x", "sqrt(x)"):
        m = spec_model(f"system S\nvar x = 1\nproperty p: always {text} <= 1\n")
        with pytest.raises(Unsupported):
            enc.boolean(m.system.properties[0].condition.expr)
    m = spec_model("system S\nvar x = 1\nproperty p: always abs(x) + min(x, 2) ^ 3 <= max(x, 0) * 4\n")
    assert _valid(enc.boolean(m.system.properties[0].condition.expr), z3.Real("x") == 1)


def test_closed_form_of_an_integrator_chain():
    # x' = y, y' = z, z' = 1: x(t) = x0 + y0 t + z0 t^2 / 2 + t^3 / 6
    m = spec_model("""system Chain
var x = 0
var y = 0
var z = 0
automaton A { initial mode M { flow { x' = y; y' = z; z' = 1 } } }""")
    symbols = Symbols(m.system, {})
    start = {v: z3.Real(v) for v in ("x", "y", "z")}
    polys = closed_form(symbols, {"A": "M"}, start, z3.Real("t0"))
    x0, y0, z0 = start["x"], start["y"], start["z"]
    expected = (x0, y0, z0 / 2, z3.RealVal(Fraction(1, 6)))
    assert polys["x"].degree == 3
    for got, want in zip(polys["x"].coeffs, expected, strict=True):
        assert _valid(got == want)


@pytest.mark.parametrize("flows", ["x' = -x", "x' = y; y' = -x", "x' = x * x"])
def test_cyclic_flows_have_no_polynomial_closed_form(flows):
    m = spec_model(f"system C\nvar x = 1\nvar y = 0\nautomaton A {{ initial mode M {{ flow {{ {flows} }} }} }}")
    symbols = Symbols(m.system, {})
    start = {v: z3.Real(v) for v in ("x", "y")}
    with pytest.raises(NotPolynomial):
        closed_form(symbols, {"A": "M"}, start, z3.RealVal(0))
    assert closed_form_obstacle(m.system).startswith(NO_CLOSED_FORM)


def _segment_condition(text: str, flows: str = "x' = 1"):
    """A condition on tau for x(0) = x0 (symbolic), x' as given, along one segment from t0 = 0."""
    m = spec_model(
        f"system T\nvar x = 0\nparam a = 0 in [-10, 10]\nautomaton A {{ initial mode M {{ flow {{ {flows} }} }} }}\n"
        f"property p: always {text}\n"
    )
    symbols = Symbols(m.system, {"a": z3.Real("a")})
    start = {"x": z3.Real("x0")}
    polys = closed_form(symbols, {"A": "M"}, start, z3.RealVal(0))
    enc = Encoder(symbols, variables=start, time=z3.RealVal(0), modes={"A": "M"})
    cond = condition(m.system.properties[0].condition.expr, PolyEncoder(enc, polys, Poly((z3.RealVal(0), z3.RealVal(1)))))
    return cond, symbols


@pytest.mark.parametrize(
    "text, flows, closed, expected",
    [
        # x = x0 + tau: some tau in [0, d) with x >= 1 iff d > 0 and (x0 >= 1 or x0 + d > 1)
        ("x >= 1", "x' = 1", False, lambda x0, d, a: z3.And(d > 0, z3.Or(x0 >= 1, x0 + d > 1))),
        ("x >= 1", "x' = 1", True, lambda x0, d, a: x0 + d >= 1),
        ("x > 1", "x' = 1", True, lambda x0, d, a: x0 + d > 1),
        # x = x0 + a tau with a symbolic slope
        ("x <= 0", "x' = a", False, lambda x0, d, a: z3.And(d > 0, z3.Or(x0 <= 0, x0 + a * d < 0))),
        # an isolated instant: x == 2 at tau = 2 - x0
        ("x == 2", "x' = 1", False, lambda x0, d, a: z3.And(x0 <= 2, x0 + d > 2)),
        ("x == 2", "x' = 1", True, lambda x0, d, a: z3.And(x0 <= 2, x0 + d >= 2)),
        # x = x0 + 3 tau - tau^2 (concave) peaks at tau = 3/2 with x0 + 9/4
        (
            "x >= 2",
            "x' = 3 - 2 * time",
            True,
            lambda x0, d, a: z3.If(d >= Fraction(3, 2), x0 >= Fraction(-1, 4), x0 + 3 * d - d * d >= 2),
        ),
        ("x < 2", "x' = 3 - 2 * time", False, lambda x0, d, a: z3.And(d > 0, z3.Or(x0 < 2, x0 + 3 * d - d * d < 2))),
    ],
)
def test_exists_in_a_segment_is_exact(text, flows, closed, expected):
    cond, symbols = _segment_condition(text, flows)
    d, x0, a = z3.Real("d"), z3.Real("x0"), z3.Real("a")
    got = exists_in(cond, d, symbols, closed=closed)
    assert _valid(got == expected(x0, d, a), d >= 0, *symbols.side)


def test_exists_in_falls_back_to_a_quantifier_beyond_degree_two():
    cond, symbols = _segment_condition("x >= 1", "x' = time * time")  # x = x0 + tau^3 / 3
    d, x0 = z3.Real("d"), z3.Real("x0")
    got = exists_in(cond, d, symbols, closed=True)
    assert z3.is_quantifier(got)
    assert _valid(got == (x0 + d * d * d / 3 >= 1), d >= 0, *symbols.side)


# ---------------------------------------------------------------- verdicts with known truths

CASES = [
    # Fischer: A = 1 < B = 1.5 gives mutual exclusion; A = 2 > B lets P2 write after P1 checked
    ("fischer", "mutex", Verdict.PROVED),
    ("fischer_broken", "mutex", Verdict.VIOLATED),
    # water tank: min exactly 1, max exactly 13 (only from the corner x0 = 11)
    ("tank", "bounds", Verdict.PROVED),
    ("tank", "high_tight", Verdict.VIOLATED),
    ("tank", "low_tight", Verdict.VIOLATED),
    ("tank", "overflow", Verdict.UNREACHABLE),
    ("tank", "near_top", Verdict.WITNESSED),
    ("tank", "off_in_time", Verdict.PROVED),
    ("tank", "off_too_soon", Verdict.VIOLATED),
    # bouncing ball: the first apex after landing is c^2 h0 <= 0.64
    ("ball", "below_start", Verdict.PROVED),
    ("ball", "above_ground", Verdict.PROVED),
    ("ball", "apex", Verdict.PROVED),
    ("ball", "apex_tight", Verdict.VIOLATED),
    ("ball", "rebound", Verdict.WITNESSED),
    ("ball", "too_high", Verdict.UNREACHABLE),
]


@pytest.mark.parametrize("spec, prop, verdict", CASES)
def test_verdicts_match_the_hand_derived_truth(spec, prop, verdict):
    r = result(spec, prop)
    assert r.verdict is verdict, r.reason
    assert r.method is Method.BMC
    if verdict in DECIDED_FOR_ALL:
        # the jump closure: every run has finitely many jumps by T, so no jump limit on the bound
        assert (
            r.bound.jumps is None and r.bound.time == model(spec).horizon if prop_of(model(spec), prop).within is None else True
        )
        assert r.counterexample is None
    else:
        assert r.counterexample is not None


def test_proofs_hold_up_to_the_time_bound_without_a_jump_limit():
    r = result("fischer", "mutex")
    assert r.bound.time == 5 and r.bound.jumps is None
    assert str(r.bound) == "t <= 5"


def test_counterexamples_sit_where_the_hand_analysis_says():
    # tank: only x0 > 10.9 overshoots 12.9 (the pump switches off at once, x peaks at x0 + 2 at t = 2)
    cex = result("tank", "high_tight").counterexample
    assert cex.initial["x"] > 10.9
    assert cex.time == pytest.approx(2.0, abs=1e-6)
    assert cex.events[0] == (0.0, "Pump", "On", "SwitchingOff")
    assert [e[3] for e in cex.events] in (["SwitchingOff"], ["SwitchingOff", "Off"])  # Off comes at t = 2
    # ball: c^2 > 0.6399 needs c > 0.79994; after the bounce at t0 = sqrt(2/g) the height
    # h = v s - g s^2 / 2 (v = c sqrt(2 g), s = t - t0) exceeds 0.6399 on a window around the
    # apex t0 (1 + c): the counterexample's instant lies in that window (where depends on c)
    cex = result("ball", "apex_tight").counterexample
    c = cex.params["c"]
    assert c > 0.79993
    g, t0 = 9.81, (2 / 9.81) ** 0.5
    v = c * (2 * g) ** 0.5
    half = max(v * v - 2 * g * 0.6399, 0.0) ** 0.5
    assert t0 + (v - half) / g - 1e-6 <= cex.time <= t0 + (v + half) / g + 1e-6
    # Fischer with A > B: one process is in its critical section when the other enters; the
    # late one wrote the lock more than B = 1.5 after the early one (and checked it after that)
    cex = result("fischer_broken", "mutex").counterexample
    assert any(e[2:] == ("Wait", "Cs") and abs(e[0] - cex.time) < 1e-6 for e in cex.events)
    assert abs(cex.params["r2"] - cex.params["r1"]) >= 1.5


def _tolerant(prop: ir.Property, model_: hybridlang.Model, until: float):
    """The property with its time bound widened by a rounding margin (for float replays)."""
    if prop.within is None:
        return prop, until
    slack = 1e-6 * (1 + prop.within.value)
    return dataclasses.replace(prop, within=ir.Value(prop.within.expr, prop.within.value + slack)), until + slack


@pytest.mark.parametrize("spec, prop, verdict", [c for c in CASES if c[2] not in DECIDED_FOR_ALL])
def test_every_counterexample_replays_in_the_simulator(spec, prop, verdict):
    m = model(spec)
    p = prop_of(m, prop)
    cex = result(spec, prop).counterexample
    run = m.simulate(set=cex.initial, params=cex.params, until=cex.until)
    outcome = monitor(run, p, m.system, cex.until)
    if verdict is Verdict.WITNESSED:
        assert outcome.holds and outcome.time <= cex.time + 1e-6
    else:
        assert not outcome.holds
        assert outcome.time <= cex.time + 1e-6
    assert cex.robustness < 0 or verdict is Verdict.WITNESSED


@pytest.mark.parametrize("spec, prop, verdict", [c for c in CASES if c[2] in DECIDED_FOR_ALL])
def test_every_proof_survives_sampled_simulations(spec, prop, verdict):
    m = model(spec)
    p = prop_of(m, prop)
    assert result(spec, prop).verdict is verdict
    end = p.within.value if p.within is not None else m.horizon
    p, until = _tolerant(p, m, end)
    for initial, params in corners_and_random(m, 60, seed=zlib.crc32(f"{spec}.{prop}".encode())):
        run = m.simulate(set=initial, params=params, until=until)
        outcome = monitor(run, p, m.system, until)
        if verdict is Verdict.UNREACHABLE:
            assert not outcome.holds or outcome.robustness < 1e-6, (initial, params, outcome.explanation)
        else:
            assert outcome.holds or outcome.robustness > -1e-6, (initial, params, outcome.explanation)


TANK = (SPECS / "tank.ha").read_text()
BALL = (SPECS / "ball.ha").read_text()


@pytest.mark.parametrize(
    "text, verdicts",
    [
        # the tank's true maximum is 13 exactly: at 13 proved, any tighter bound violated
        ("always x <= 13", {Verdict.PROVED}),
        ("always x <= 12.99", {Verdict.VIOLATED}),
        ("always x <= 12.9999", {Verdict.VIOLATED, Verdict.UNKNOWN}),
        ("always x >= 1", {Verdict.PROVED}),
        ("always x >= 1.0001", {Verdict.VIOLATED, Verdict.UNKNOWN}),
    ],
)
def test_tank_bounds_tightened_past_the_truth_are_never_proved(text, verdicts):
    r = check_text(TANK + f"\nproperty q: {text}\n", "q", max_jumps=12)
    assert r.verdict in verdicts, r.reason


@pytest.mark.parametrize(
    "text, verdicts",
    [
        ("always time <= 0.5 or h <= 0.64", {Verdict.PROVED}),
        ("always time <= 0.5 or h <= 0.6399", {Verdict.VIOLATED}),
        ("always time <= 0.5 or h <= 0.63999", {Verdict.VIOLATED, Verdict.UNKNOWN}),
        ("always h < 1", {Verdict.VIOLATED}),  # h = 1 exactly at t = 0 (and only then)
    ],
)
def test_ball_apex_tightened_past_the_truth_is_never_proved(text, verdicts):
    r = check_text(BALL + f"\nproperty q: {text}\n", "q", max_jumps=4)
    assert r.verdict in verdicts, r.reason


# ---------------------------------------------------------------- what the method declines


def test_nonlinear_flow_is_unknown_never_a_verdict():
    for prop in ("positive", "small"):
        r = result("decay", prop)
        assert r.verdict is Verdict.UNKNOWN
        assert NO_CLOSED_FORM in r.reason
        assert r.counterexample is None


def test_transcendental_property_is_unknown():
    r = check_text(TANK + "\nproperty s: always sin(x) <= 1\n", "s")
    assert r.verdict is Verdict.UNKNOWN and "sin" in r.reason


def test_unbounded_jumps_give_bound_reached_not_proved():
    # past the Zeno time t0 (1 + c) / (1 - c) = 2.56 (c = 0.7) the ball bounces without end
    r = check_text(BALL.replace("horizon 1.5", "horizon 3"), "below_start", max_jumps=2)
    assert r.verdict is Verdict.UNKNOWN
    assert r.reason.startswith("bound reached")


def test_out_of_time_is_unknown_with_the_reason():
    r = check_text(TANK, "bounds", timeout_s=1e-9)
    assert r.verdict is Verdict.UNKNOWN and "out of time" in r.reason


def test_a_possible_division_by_zero_blocks_the_proof():
    text = """system D
horizon 1
param p = 0.5 in [-1, 1]
var x = 0
automaton A { initial mode M { flow { x' = 1 / p } } }
property p_ok: always time >= 0
"""
    r = check_text(text, "p_ok")
    assert r.verdict is Verdict.UNKNOWN and "divisor" in r.reason
    r = check_text(text.replace("[-1, 1]", "[0.5, 1]"), "p_ok")
    assert r.verdict is Verdict.PROVED


# ---------------------------------------------------------------- semantics at the edges


def test_exact_rationals_decide_what_floats_get_wrong():
    text = "system E\nvar x = 0.1\nconst s = sqrt(2)\nvar y = s\nproperty three: always 3 * x == 0.3\nproperty root: always y * y == 2\nproperty differ: always 3 * x != 0.3\n"
    assert check_text(text, "three").verdict is Verdict.PROVED
    assert check_text(text, "root").verdict is Verdict.PROVED
    # z3 finds the exact violation, but floats say 3 * 0.1 != 0.3: not confirmed, so not reported
    r = check_text(text, "differ")
    assert r.verdict is Verdict.UNKNOWN and r.reason == "counterexample not confirmed by simulation"
    r3 = check_text(text, "three")
    assert r3.bound.time is None  # no horizon, no jumps: proved for all time


def test_strict_guard_jumps_at_the_first_instant_it_would_hold():
    # the jump x > 1 happens at x = 1 exactly (the infimum), so x never exceeds 1
    text = """system Saw
horizon 5
var x = 0
automaton A { initial mode M { flow { x' = 1 }; jump M when x > 1 do { x := 0 } } }
property le1: always x <= 1
property le_less: always x <= 0.999
property again: reachable time >= 1.5 and x <= 0.6
"""
    assert check_text(text, "le1").verdict is Verdict.PROVED
    assert check_text(text, "le_less").verdict is Verdict.VIOLATED
    assert check_text(text, "again").verdict is Verdict.WITNESSED  # the jump at x = 1 is taken


def test_a_run_that_blocks_before_the_goal_violates_eventually():
    text = """system Block
horizon 5
var x = 0
automaton A { initial mode M { flow { x' = 1 }; invariant x <= 2 } }
property far: eventually x >= 3 within 5
property near: eventually x >= 1.5 within 5
"""
    r = check_text(text, "far")
    assert r.verdict is Verdict.VIOLATED
    assert r.counterexample.time == pytest.approx(2.0, abs=1e-6)  # where the run blocks
    assert check_text(text, "near").verdict is Verdict.PROVED


def test_eventually_needs_a_bound():
    text = "system N\nvar x = 0\nautomaton A { initial mode M { flow { x' = 1 } } }\nproperty e: eventually x >= 1\n"
    r = check_text(text, "e")
    assert r.verdict is Verdict.UNKNOWN and "bound" in r.reason


def test_shared_variable_with_mode_dependent_flow():
    # docs/examples/tank.ha: level rises at 1 while the valve is open, falls at 1 while closed,
    # switching at 3 and 1: it stays in [1, 3] exactly
    text = (ROOT / "docs" / "examples" / "tank.ha").read_text()
    assert (
        check_text(text + "\nproperty exact: always level >= 1 and level <= 3\n", "exact", max_jumps=12).verdict is Verdict.PROVED
    )
    r = check_text(text + "\nproperty tight: always level <= 2.99\n", "tight", max_jumps=12)
    assert r.verdict is Verdict.VIOLATED


def test_time_guards_and_parameter_rates():
    text = """system R
horizon 10
param r = 1.5 in [1, 2]
param q = 1 in [0.5, 1]
var x = 0
automaton A {
  initial mode Up { flow { x' = r }; jump Down when x >= 4 }
  mode Down { flow { x' = -q }; jump Stop when time >= 9; jump Up when x <= 1 }
  mode Stop { }
}
property range: always x >= 0 and x <= 4
property first_top: eventually A.Down within 4
property first_top_tight: eventually A.Down within 3.99
"""
    # fastest climb 4 / 2 = 2 s, slowest 4 / 1 = 4 s
    assert check_text(text, "range", max_jumps=12).verdict is Verdict.PROVED
    assert check_text(text, "first_top").verdict is Verdict.PROVED
    r = check_text(text, "first_top_tight")
    assert r.verdict is Verdict.VIOLATED and r.counterexample.params["r"] == pytest.approx(1.0)


def test_flow_chosen_by_a_discrete_variable():
    # x' = +-1 by the sign of s, flipped at +-1: a triangle wave between -1 and 1 (period 4)
    text = """system W
horizon 4
var x = 0
var s = 1
automaton A {
  initial mode M {
    flow { x' = if s > 0 then 1 else -1 }
    jump M when x >= 1 and s > 0 do { s := -s }
    jump M when x <= -1 and s < 0 do { s := -s }
  }
}
property wave: always x <= 1 and x >= -1
property tight: always x <= 0.99
"""
    assert check_text(text, "wave").verdict is Verdict.PROVED
    r = check_text(text, "tight")
    assert r.verdict is Verdict.VIOLATED and r.counterexample.time == pytest.approx(1.0, abs=0.02)


def test_a_let_hiding_a_strict_guard_still_jumps():
    # the guard's relaxation must see through the let: the jump happens at x = 1 (t = 1), after
    # which x = 0.5 at t = 1.5 is reached; a strict `above` left as it is would allow no jump
    text = """system L
horizon 3
var x = 0
let above = x > 1
automaton A { initial mode M { flow { x' = 1 }; jump M when above do { x := 0 } } }
property after_reset: reachable x <= 0.6 and time >= 1.5
property below: always x <= 1
"""
    r = check_text(text, "after_reset")
    assert r.verdict is Verdict.WITNESSED and r.counterexample.events[0][0] == pytest.approx(1.0, abs=1e-6)
    assert check_text(text, "below").verdict is Verdict.PROVED


def test_a_race_the_simulator_always_resolves_one_way_is_never_proved():
    # both jumps are enabled at t = 0; the simulator takes A's first (declaration order), so B
    # never wins there, but the semantics lets either go first: "B never wins" must not be
    # proved, and B winning cannot be replayed, so it is not reported either
    text = """system Race
horizon 3
var k = 0
automaton A { initial mode Idle { jump Won when k == 0 do { k := 1 } }; mode Won { } }
automaton B { initial mode Idle { jump Won when k == 0 do { k := 2 } }; mode Won { } }
property b_never: always not B.Won
property b_wins: reachable B.Won
property a_wins: reachable A.Won
"""
    for prop in ("b_never", "b_wins"):
        r = check_text(text, prop)
        assert r.verdict is Verdict.UNKNOWN and r.reason == "counterexample not confirmed by simulation", r.reason
        assert r.details["unconfirmed"]["events"][-1][1:] == ("B", "Idle", "Won")
    assert check_text(text, "a_wins").verdict is Verdict.WITNESSED
