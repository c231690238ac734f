"""Counterexamples are reported only with independent evidence (check/evidence/validate.py).

Each case has a truth derived by hand (closed forms): a run that really fails must be validated,
with the failure's time interval inside the analytic one; a run that does not fail must never
be; a system the simulator gets wrong must never give a wrong verdict with any method."""

from __future__ import annotations

import json
import math
from fractions import Fraction

import pytest

import hybridlang
from hybridlang.check.evidence.exactrun import validate_exact
from hybridlang.check.evidence.validate import Validator, validate, validate_enclosure
from hybridlang.check.falsify.cexfile import read_counterexample, write_counterexample
from hybridlang.check.falsify.search import falsify_search
from hybridlang.check.options import CheckOptions
from hybridlang.check.orchestrate import check_model
from hybridlang.check.verdict import Counterexample, Verdict
from hybridlang.ir.nodes import PropertyKind

METHODS = ("falsify", "bmc", "induction", "reach", "auto")


def _check(text: str, method: str, **options) -> dict:
    model = hybridlang.loads(text)
    results = check_model(model, options=CheckOptions(method=method, timeout=20, falsify_runs=40, **options))
    return {r.name: r for r in results}


# ---------------------------------------------------------------- a moving system is not at rest

RAMP = """
system Ramp
horizon 10
var x = 0
let r = max(0, time - 2)
automaton A {
  initial mode M {
    flow { x' = r }
  }
}
property low: always x <= 0.1 within 10
property up: reachable x >= 1 within 10
property low_early: always x <= 0.1 within 2.4
"""
# x = (t - 2)^2 / 2 after t = 2: x > 0.1 from 2 + sqrt(0.2) = 2.44721, x >= 1 from 2 + sqrt(2) = 3.41421


@pytest.mark.parametrize("method", METHODS)
def test_a_flow_that_reads_time_is_not_at_rest(method):
    results = _check(RAMP, method)
    # x' = 0 at the start, but the flow depends on time: nothing may be proved
    assert results["low"].verdict in (Verdict.VIOLATED, Verdict.UNKNOWN)
    assert results["up"].verdict in (Verdict.WITNESSED, Verdict.UNKNOWN)
    assert results["low_early"].verdict in (Verdict.PROVED, Verdict.UNKNOWN)


def test_the_ramps_verdicts_carry_evidence_inside_the_analytic_windows():
    results = _check(RAMP, "auto")
    low, up = results["low"], results["up"]
    assert low.verdict is Verdict.VIOLATED and up.verdict is Verdict.WITNESSED
    t0, t1 = low.counterexample.evidence.time
    assert 2 + math.sqrt(0.2) < t0 <= t1 <= 10
    x_lo, _ = low.counterexample.evidence.state["x"]
    assert x_lo > 0.1
    t0, t1 = up.counterexample.evidence.time
    assert 2 + math.sqrt(2) <= t0 <= t1 <= 10
    assert up.counterexample.evidence.state["x"][0] >= 1


# ---------------------------------------------------------------- what validation accepts and refuses

CLOCK = """
system Clock
horizon 2
var x = 0
automaton A {
  initial mode M {
    flow { x' = 1 }
  }
}
property below_one: always x <= 1 within 1
property below_tight: always x <= 0.999 within 1
property reaches: reachable x >= 0.5
property never: reachable x >= 2.5
property late: eventually x >= 1.5 within 1
"""


def _claim(model, name: str, time: float) -> Counterexample:
    prop = next(p for p in model.system.properties if p.name == name)
    return Counterexample(name, prop.kind, {"x": 0.0}, {}, prop.within.value if prop.within else 2.0, time, (), -1.0, "claimed")


@pytest.mark.parametrize("check", [validate, validate_enclosure, validate_exact], ids=["both", "enclosure", "exact"])
@pytest.mark.parametrize(
    ("name", "real"),
    [
        ("below_one", False),  # x = t <= 1 on [0, 1]: no run fails it
        ("below_tight", True),  # x > 0.999 on (0.999, 1]
        ("reaches", True),  # x = 0.5 at t = 0.5
        ("never", False),  # x <= 2 up to the horizon
        ("late", True),  # x < 1.5 on [0, 1]: eventually fails
    ],
)
def test_only_real_failures_are_validated(name, real, check):
    model = hybridlang.loads(CLOCK)
    prop = next(p for p in model.system.properties if p.name == name)
    kwargs = {} if check is validate_exact else {"targets": (1.0,)}
    result = check(model.system, prop, _claim(model, name, 1.0), **kwargs)
    assert (result.evidence is not None) is real, result.reason
    if real and prop.kind.value != "eventually":
        t0, t1 = result.evidence.time
        lo = {"below_tight": 0.999, "reaches": 0.5}[name]
        assert lo <= t0 <= t1 <= 2.0


def test_a_corner_at_an_exact_end_starts_from_that_end():
    # x0 in [0, 1/3]; the falsifier's corner is the double nearest 1/3 (not 1/3 itself)
    text = """
system Third
horizon 1
var x = 0 in [0, 1/3]
automaton A { initial mode M { flow { x' = 0 } } }
property small: always x <= 0.33
"""
    model = hybridlang.loads(text)
    prop = model.system.properties[0]
    cex = Counterexample("small", PropertyKind.ALWAYS, {"x": 1 / 3}, {}, 1.0, 0.0, (), -1e-3, "claimed")
    result = validate_enclosure(model.system, prop, cex)
    assert result.evidence is not None, result.reason
    assert "x at the high end" in result.evidence.summary


def test_a_double_just_outside_the_set_is_no_counterexample():
    # x0 in [0, 0.1] satisfies x <= 0.1 for every real start; the double nearest 0.1 is above 0.1
    text = """
system Tenth
horizon 1
var x = 0 in [0, 0.1]
automaton A { initial mode M { flow { x' = 0 } } }
property small: always x <= 0.1
"""
    model = hybridlang.loads(text)
    prop = model.system.properties[0]
    assert Fraction(0.1) > Fraction(1, 10)  # the double
    cex = Counterexample("small", PropertyKind.ALWAYS, {"x": 0.1}, {}, 1.0, 0.0, (), -1e-18, "claimed")
    assert validate(model.system, prop, cex).evidence is None
    assert validate_enclosure(model.system, prop, cex).evidence is None


# ---------------------------------------------------------------- guards the simulator may miss


def _in_b_by(guard: str, flow: str, by: float, within: float) -> str:
    return f"""
system Brief
horizon {within}
var x = 0
automaton A {{
  initial mode P {{
    flow {{ x' = {flow} }}
    jump Q when {guard}
  }}
  mode Q {{ }}
}}
property switched: always (time >= {by} implies A.Q) within {within}
property stays: always A.P within {within}
"""


BRIEF = [
    # a point guard: both atoms cross at t = 1 from opposite sides
    pytest.param("x >= 1 and x <= 1", "1", 1.5, 2.0, id="point-guard"),
    # a window of 0.028 s around pi/2 (x = sin t >= 0.9999)
    pytest.param("x >= 0.9999", "cos(time)", 2.0, 3.0, id="narrow-window"),
    # a touch at an extremum: 2t - t^2 >= 1 only at t = 1
    pytest.param("2 * time - time^2 >= 1", "0", 1.5, 2.0, id="touch"),
]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(("guard", "flow", "by", "within"), BRIEF)
def test_a_guard_that_holds_briefly_never_gives_a_wrong_verdict(guard, flow, by, within, method):
    # truth: the jump is taken (urgent) at the first instant the guard holds, before `by`:
    # `switched` holds and `stays` fails
    results = _check(_in_b_by(guard, flow, by, within), method)
    assert results["switched"].verdict in (Verdict.PROVED, Verdict.UNKNOWN), results["switched"].reason
    assert results["stays"].verdict in (Verdict.VIOLATED, Verdict.UNKNOWN), results["stays"].reason


def test_a_run_that_misses_the_guard_is_not_validated():
    # the run that never jumps (what a simulator that misses the point guard reports) is not a
    # run of the system: the enclosure must not confirm "switched" fails on it
    model = hybridlang.loads(_in_b_by("x >= 1 and x <= 1", "1", 1.5, 2.0))
    prop = next(p for p in model.system.properties if p.name == "switched")
    cex = Counterexample("switched", PropertyKind.ALWAYS, {"x": 0.0}, {}, 2.0, 1.5, (), -1.0, "claimed")
    assert validate(model.system, prop, cex, targets=(1.5, 1.75)).evidence is None
    assert validate_enclosure(model.system, prop, cex, targets=(1.5, 1.75)).evidence is None


# ---------------------------------------------------------------- the evidence is written and read back


def test_the_counterexample_file_carries_the_evidence(tmp_path):
    model = hybridlang.loads(CLOCK)
    prop = next(p for p in model.system.properties if p.name == "below_tight")
    search = falsify_search(model, prop, budget_runs=5, seed=0, deadline_s=30, accept=Validator(model.system, prop))
    cex = search.counterexample
    assert cex is not None and cex.evidence is not None
    path = tmp_path / "below_tight.json"
    write_counterexample(path, cex, "clock.ha")
    data = json.loads(path.read_text())
    assert data["evidence"]["method"] in ("exact", "enclosure")  # a clock has a closed form: exact first
    lo, hi = data["evidence"]["time"]
    assert 0.999 <= lo <= hi <= 1.0
    assert data["evidence"]["state"]["x"][0] > 0.999
    back = read_counterexample(path).counterexample
    assert back.evidence == cex.evidence


def test_a_point_run_too_coarse_at_the_default_order_is_validated_at_the_precise_one():
    # Van der Pol from (1.55, 2.45): the peak of y exceeds 2.678 by about 1.6e-5 near t = 6.45;
    # at the default order the point's enclosure there is 1e-4 wide, at order 12 a few 1e-9
    text = """
system VdP
horizon 7
var x = 1.55
var y = 2.45
automaton O { initial mode Run { flow { x' = y; y' = (1 - x^2) * y - x } } }
property safe: always y < 2.67866 within 7
"""
    model = hybridlang.loads(text)
    prop = model.system.properties[0]
    cex = Counterexample("safe", PropertyKind.ALWAYS, {"x": 1.55, "y": 2.45}, {}, 7.0, 6.45, (), -1e-5, "claimed")
    coarse = validate_enclosure(model.system, prop, cex, targets=(6.45,))
    assert coarse.evidence is None
    result = validate(model.system, prop, cex, targets=(6.45,))
    assert result.evidence is not None, result.reason
    t0, t1 = result.evidence.time
    assert 6.3 < t0 <= t1 < 6.6
    assert result.evidence.state["y"][0] >= 2.67866


# ---------------------------------------------------------------- one claim, enclosed once per check

SHARED = """
system Shared
horizon 2
var x = 0 in [0, 0.5]
automaton A { initial mode M { flow { x' = 1 } } }
property never_high: always not (x >= 0.9) within 1
property high: reachable x >= 0.9 within 1
property high_later: reachable x >= 0.9 within 2
"""
# x = x0 + t: from x0 = 0, x >= 0.9 exactly from t = 0.9


def test_the_same_claim_from_the_same_start_is_enclosed_once(monkeypatch):
    import hybridlang.check.evidence.validate as module

    runs = []
    real_reach = module.Reach

    def counting_reach(*args, **kwargs):
        runs.append(args[1][0].condition)
        return real_reach(*args, **kwargs)

    monkeypatch.setattr(module, "Reach", counting_reach)
    model = hybridlang.loads(SHARED)
    props = {p.name: p for p in model.system.properties}
    shared = module.Enclosures()

    def claim(name: str, x0: float, until: float) -> Counterexample:
        return Counterexample(name, props[name].kind, {"x": x0}, {}, until, 0.95, (), -0.05, "claimed")

    # `always not Q` and `reachable Q` both need `eventually Q within 1` from x0 = 0
    first = validate_enclosure(model.system, props["never_high"], claim("never_high", 0.0, 1.0), shared=shared)
    second = validate_enclosure(model.system, props["high"], claim("high", 0.0, 1.0), shared=shared)
    assert first.evidence is not None and second.evidence is not None
    assert len(runs) == 1 and len(shared.proved) == 1
    for result in (first, second):
        t0, t1 = result.evidence.time
        assert 0.9 <= t0 <= t1 <= 1.0  # the witness, inside the analytic window
    # another bound or another start is another claim
    validate_enclosure(model.system, props["high_later"], claim("high_later", 0.0, 2.0), shared=shared)
    validate_enclosure(model.system, props["high"], claim("high", 0.25, 1.0), shared=shared)
    assert len(runs) == 3 and len(shared.proved) == 3


def test_a_claim_that_was_not_decided_is_not_shared():
    # from x0 = 0, x >= 0.9 never holds within 0.5: nothing is proved, nothing is kept, and the
    # second property is refused again rather than taken from the first
    text = SHARED.replace("within 1", "within 0.5")
    model = hybridlang.loads(text)
    props = {p.name: p for p in model.system.properties}
    from hybridlang.check.evidence.validate import Enclosures

    shared = Enclosures()
    for name in ("never_high", "high"):
        cex = Counterexample(name, props[name].kind, {"x": 0.0}, {}, 0.5, 0.4, (), -0.05, "claimed")
        assert validate_enclosure(model.system, props[name], cex, shared=shared).evidence is None
    assert shared.proved == {}


def test_a_shared_proof_never_stands_for_a_claim_tightened_past_its_truth():
    # from x0 = 0, x = t reaches 0.9 within 1 (shared, proved once) but never exceeds 1 there:
    # `always not (x >= 1.0000001) within 1` holds on this run, and the claim that it fails must
    # be refused although the enclosure of the same start and bound is already in the store
    from hybridlang.check.evidence.validate import Enclosures

    text = SHARED + "property just_past: always not (x >= 1.0000001) within 1\n"
    model = hybridlang.loads(text)
    props = {p.name: p for p in model.system.properties}
    shared = Enclosures()

    def claim(name: str) -> Counterexample:
        return Counterexample(name, props[name].kind, {"x": 0.0}, {}, 1.0, 1.0, (), -1e-7, "claimed")

    assert validate_enclosure(model.system, props["high"], claim("high"), shared=shared).evidence is not None
    assert len(shared.proved) == 1
    assert validate_enclosure(model.system, props["just_past"], claim("just_past"), shared=shared).evidence is None
    assert validate(model.system, props["just_past"], claim("just_past"), shared=shared).evidence is None
    assert len(shared.proved) == 1  # nothing was proved for it, nothing kept
