"""The property monitor and falsification by simulation, against closed forms.

Independent truths: switching and crossing times of exponentials in closed form, the reference
evaluator (``hybridlang.ir.evaluate``) at every sample, and corners of boxes computed by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from paths import ROOT
from shared_specs import THERMOSTAT_SETS

import hybridlang
from hybridlang.check.falsify.monitor import Trace, monitor, robustness, values
from hybridlang.check.falsify.search import falsify, falsify_search, sample_interval
from hybridlang.ir.evaluate import EvaluationError, evaluate
from hybridlang.ir.nodes import PropertyKind

SPECS = ROOT / "specs"


def prop(model, name):
    return next(p for p in model.system.properties if p.name == name)


# ---------------------------------------------------------------- monitor: thermostat

K = 0.1
T_ON = math.log(20 / 18) / K  # Off -> On: x = 20 e^{-k t} reaches 18

THERMOSTAT = (
    THERMOSTAT_SETS
    + """property low_ok: always x >= 17.99
property low_tight: always x >= 18.01
property heats: eventually Heater.On within 2
property heats_early: eventually Heater.On within 1
property warm: reachable x >= 21.9 within 6
property hot: reachable x >= 22.5
"""
)


@pytest.fixture(scope="module")
def thermostat():
    model = hybridlang.loads(THERMOSTAT, name="thermostat.ha")
    dt = 12 / 2000
    return model, model.simulate(until=12, dt=dt), dt


def test_always_holds_on_the_nominal_run(thermostat):
    model, run, _ = thermostat
    holds, t, rob = monitor(run, prop(model, "low_ok"), model.system, 12)
    assert holds and t is None
    assert rob == pytest.approx(18 - 17.99, abs=1e-6)  # the minimum x = 18 at the switch


def test_always_fails_just_before_the_first_switch(thermostat):
    model, run, dt = thermostat
    out = monitor(run, prop(model, "low_tight"), model.system, 12)
    assert not out.holds
    crossing = math.log(20 / 18.01) / K  # x = 18.01, a little before the switch at T_ON
    assert crossing <= out.time <= crossing + dt
    assert abs(out.time - T_ON) < 0.01
    assert out.robustness == pytest.approx(18 - 18.01, abs=1e-6)
    assert out.explanation.startswith("x = 18.0")
    assert "< 18.01 at t = 1.05" in out.explanation and "Heater.Off" in out.explanation


def test_eventually_hits_at_the_jump_instant_and_fails_before(thermostat):
    model, run, _ = thermostat
    holds, t, rob = monitor(run, prop(model, "heats"), model.system, 12)
    assert holds and t == pytest.approx(T_ON, abs=1e-7) and rob > 0
    holds, t, rob = monitor(run, prop(model, "heats_early"), model.system, 12)
    assert not holds and t == 1.0 and rob < 0  # the bound of the failed eventually


def test_reachable_hit_time_follows_the_closed_form(thermostat):
    model, run, dt = thermostat
    out = monitor(run, prop(model, "warm"), model.system, 12)
    expected = T_ON + math.log(12 / 8.1) / K  # in On, x = 30 - 12 e^{-k (t - T_ON)}
    assert out.holds and expected <= out.time <= expected + dt
    out = monitor(run, prop(model, "hot"), model.system, 12)
    assert not out.holds and out.time is None
    assert out.robustness == pytest.approx(22 - 22.5, abs=1e-6)  # the maximum x = 22


def test_a_run_that_stops_early_violates_eventually():
    model = hybridlang.loads(
        """system S
var x = 0
automaton A { initial mode M { flow { x' = 1 }; invariant x <= 5 } }
property far: eventually x >= 10 within 20
property near: eventually x >= 4 within 20
property safe: always x <= 6
""",
        name="s.ha",
    )
    run = model.simulate(until=20, dt=0.01)
    assert run.status is hybridlang.Status.INVARIANT
    out = monitor(run, prop(model, "far"), model.system, 20)
    assert not out.holds and out.stopped and out.time == pytest.approx(5, abs=1e-9)
    assert "stopped at t = 5" in out.explanation and "invariant" in out.explanation
    assert monitor(run, prop(model, "near"), model.system, 20).holds
    safe = monitor(run, prop(model, "safe"), model.system, 20)
    assert safe.holds and safe.stopped  # not a violation, but said
    cex = falsify(model, "far", budget_runs=3, seed=0, deadline_s=10)
    assert cex is not None and cex.time == pytest.approx(5, abs=1e-9) and "stopped" in cex.explanation


def test_a_run_at_rest_holds_its_last_state_until_the_bound():
    model = hybridlang.loads(
        """system R
var y = 1
automaton A { initial mode Grow { flow { y' = y }; jump Stop when y >= exp(1) }
              mode Stop { } }
property early: always time <= 5
property late: eventually (A.Stop and time >= 8) within 10
""",
        name="r.ha",
    )
    run = model.simulate(until=10, dt=0.01)
    assert run.status is hybridlang.Status.AT_REST and run.time < 1.01
    out = monitor(run, prop(model, "early"), model.system, 10)
    assert not out.holds and 5 < out.time <= 5 + 10 / 2000 + 1e-12
    late = monitor(run, prop(model, "late"), model.system, 10)
    assert late.holds and 8 <= late.time <= 8 + 10 / 2000 + 1e-12


# ---------------------------------------------------------------- robustness semantics


def _trace(model, xs, modes):
    s = model.system
    n = len(xs)
    return Trace(s, np.arange(n, dtype=float), np.array(xs, dtype=float).reshape(n, 1), {"A": np.array(modes, dtype=object)}, {})


TIES = """system Ties
var x = 0
automaton A { initial mode P { }; mode Q { } }
property lt: always x < 2
property le: always x <= 2
property not_le: always not (x <= 2)
property ne: always x != 2
property eq: always x == 2
property band: always x >= 1 and x <= 2.5
property imp: always (x >= 2) implies A.Q
property ite: always if A.P then x > 1.5 else x < 1.5
property root: always sqrt(x - 1) >= 0
"""


def test_robustness_values_and_ties():
    model = hybridlang.loads(TIES, name="ties.ha")
    trace = _trace(model, [1.0, 2.0, 3.0], ["P", "Q", "P"])

    def rob(name):
        return robustness(prop(model, name).condition.expr, trace)

    assert list(rob("le")) == [1.0, 0.0, -1.0]
    lt = rob("lt")
    assert lt[0] == 1.0 and lt[1] < 0 and lt[2] == -1.0  # x < 2 is false at x = 2
    not_le = rob("not_le")
    assert not_le[0] == -1.0 and not_le[1] < 0 and not_le[2] == 1.0
    ne, eq = rob("ne"), rob("eq")
    assert ne[0] == 1.0 and ne[1] < 0 and ne[2] == 1.0
    assert list(eq) == [-1.0, 0.0, -1.0]
    assert list(rob("band")) == [0.0, 0.5, -0.5]
    imp = rob("imp")  # max(-(x - 2), +-BIG)
    assert imp[0] == 1.0 and imp[1] > 1e9 and imp[2] == -1.0
    assert list(rob("ite")) == [-0.5, -0.5, 1.5]  # P: x - 1.5; Q: 1.5 - x
    root = rob("root")  # sqrt of a negative number: no value, so false
    assert root[0] == 0.0 and root[1] > 0 and root[2] > 0
    assert list(values(prop(model, "root").condition.expr, trace)) == [True, True, True]
    trace2 = _trace(model, [0.5], ["P"])
    assert robustness(prop(model, "root").condition.expr, trace2)[0] < 0


AGREE = """system Agree
import "lib/parking_task.ha"
import "lib/robot_pd.ha"
horizon 20
property c1: always (x < 10 implies y <= 0.01) or Controller.Turning
property c2: always if Planner.LegAC then phi > 0 else not (dir == -1)
property c3: always turn_start or abs(u1 - u2) != 0
property c4: always (x - 14)^2 + (y - 7)^2 >= 9 and not Controller.Stationary
property c5: always brake_start implies sqrt(abs(x)) <= 3.7
property c6: always time > 5 or max(u1, u2) == v_d
property c7: always log(y) <= 2 and atan2(y, x) <= 1.5
property c8: always (if Controller.Moving then u1 else -u2) >= 0 or exp(-phi) < 0.5
"""


def test_robustness_sign_agrees_with_the_reference_evaluator_at_every_sample():
    model = hybridlang.loads(AGREE, name="agree.ha", folder=SPECS)
    s = model.system
    consts = {name: c.value.value for name, c in s.constants.items()}
    lets = {name: let.expr for name, let in s.lets.items()}
    rng = np.random.default_rng(7)
    checked = both = 0
    for _ in range(3):
        start = {
            v.name: float(rng.uniform(v.initial_set.low.value, v.initial_set.high.value)) for v in s.variables if v.initial_set
        }
        run = model.simulate(set=start, until=20)
        trace = Trace.from_run(run, s)
        smp = run.samples
        for p in s.properties:
            expr = p.condition.expr
            rob = robustness(expr, trace)
            truth = values(expr, trace)
            seen = set()
            for k in range(len(smp.time)):
                env = {name: float(smp.values[k, i]) for i, name in enumerate(smp.variables)}
                try:
                    ref = evaluate(
                        expr,
                        variables=env,
                        params=run.params,
                        consts=consts,
                        lets=lets,
                        modes=dict(zip(smp.automata, smp.modes[k], strict=True)),
                        time=float(smp.time[k]),
                    )
                except EvaluationError:
                    continue
                assert bool(truth[k]) == ref, (p.name, k)
                assert (rob[k] >= 0) == ref, (p.name, k, rob[k])
                seen.add(ref)
                checked += 1
            both += len(seen) == 2
    assert checked > 30000
    assert both >= 12  # most conditions are true at some samples and false at others


# ---------------------------------------------------------------- falsification: closed forms

# x' = k x: x(10) = x0 e^{10 k}, largest only at the corner x0 = 1.5, k = 0.15
GROWTH = """system Growth
horizon 10
param k = 0.1 in [0.05, 0.15]
var x = 1 in [0.5, 1.5]
automaton A { initial mode Grow { flow { x' = k * x } } }
property corner_only: always x <= 1.5 * exp(1.5) - 0.001
property true_bound: always x <= 1.5 * exp(1.5) + 0.001
property reach_corner: reachable x >= 1.5 * exp(1.5) - 0.001
property reach_never: reachable x >= 1.5 * exp(1.5) + 0.001
property band: always not (time >= 9.99 and abs(x - 3) <= 0.002)
"""
XMAX = 1.5 * math.exp(1.5)


@pytest.fixture(scope="module")
def growth():
    return hybridlang.loads(GROWTH, name="growth.ha")


def test_only_the_upper_corner_violates_and_is_found(growth):
    # the violating set x0 e^{10k} > XMAX - 0.001 is a sliver at the corner (1.5, 0.15):
    # random points miss it; nominal + 4 corners (5 runs) must find it
    cex = falsify(growth, "corner_only", budget_runs=5, seed=3, deadline_s=30)
    assert cex is not None
    assert cex.initial["x"] == 1.5 and cex.params["k"] == 0.15
    assert cex.kind is PropertyKind.ALWAYS and cex.until == 10
    assert cex.robustness == pytest.approx(-0.001, abs=1e-7)
    crossing = math.log((XMAX - 0.001) / 1.5) / 0.15
    assert crossing <= cex.time <= crossing + sample_interval(10) + 1e-9
    assert cex.explanation.startswith("x = 6.7225") and "> 6.7215" in cex.explanation and "A.Grow" in cex.explanation


def test_a_true_property_is_not_falsified_and_the_worst_corner_is_seen(growth):
    result = falsify_search(growth, "true_bound", budget_runs=25, seed=3, deadline_s=30)
    assert result.counterexample is None and result.runs == 25 and result.stopped_by == "budget"
    assert result.best_robustness == pytest.approx(0.001, abs=1e-7)
    assert result.best_point == {"x": 1.5, "k": 0.15}


def test_reachable_witness_at_the_corner_and_none_beyond(growth):
    cex = falsify(growth, "reach_corner", budget_runs=10, seed=1, deadline_s=30)
    assert cex is not None and cex.kind is PropertyKind.REACHABLE and cex.robustness >= 0
    assert (cex.initial["x"], cex.params["k"]) == (1.5, 0.15)
    assert falsify(growth, "reach_never", budget_runs=10, seed=1, deadline_s=30) is None


def test_interior_violation_is_found_by_search_and_seed_reproduces_it(growth):
    # fails only where x(10) = x0 e^{10k} is within 0.002 of 3: a thin curve inside the box,
    # off the nominal point (e = 2.718) and every corner (0.82, 2.24, 2.47, 6.72)
    result = falsify_search(growth, "band", budget_runs=80, seed=11, deadline_s=60)
    first = result.counterexample
    assert first is not None
    assert result.runs > 1 + 4 + 80 // 4  # past nominal, corners and random points: the local search found it
    final = first.initial["x"] * math.exp(10 * first.params["k"])
    assert abs(final - 3) <= 0.002
    assert first.initial["x"] not in (0.5, 1.0, 1.5)
    again = falsify(growth, "band", budget_runs=80, seed=11, deadline_s=60)
    assert again == first


def test_box_with_no_ranges_runs_the_nominal_point_only():
    model = hybridlang.loads(
        "system N\nvar x = 1\nautomaton A { initial mode M { flow { x' = 1 } } }\nproperty p: always x <= 200\n", name="n.ha"
    )
    result = falsify_search(model, "p", budget_runs=50, seed=0, deadline_s=10)
    assert result.counterexample is None and result.runs == 1 and result.stopped_by == "exhausted"
    assert result.best_robustness == pytest.approx(200 - 101, abs=1e-6)  # no horizon: until 100


def test_unknown_property_is_a_key_error(growth):
    with pytest.raises(KeyError, match="no property 'nope'"):
        falsify(growth, "nope", budget_runs=1, seed=0, deadline_s=1)
