"""Counterexamples that wait in a may-jump's window (docs/language.md 7.3): the falsifier tries
the may policies (earliest, latest, seeded random) at each point, the exact evidence
(check/evidence/exactrun.py) accepts a may-jump anywhere in its window, and the counterexample
file records the policy so that ``simulate --replay`` follows the same run.

The truth is by hand. UP: from x = 0 with x' = 1 the may-jump to Down (x' = -1) is enabled from
x = 2 on, and the invariant x <= 10 forces it by t = 10; a run jumping at d in [2, 10] has its
maximum x = d and, at t = 20, x = 2 d - 20, in [-16, 0]. WAIT (test_may_checks.py's): the
may-jump to N is enabled from x = 1, forced by x <= 3 at t = 3.
"""

from __future__ import annotations

import json

import pytest
from cli_run import cli
from paths import ROOT

import hybridlang
from hybridlang.check.evidence.exactrun import validate_exact
from hybridlang.check.falsify.cexfile import CounterexampleFileError, read_counterexample, write_counterexample
from hybridlang.check.verdict import Counterexample, EvidenceMethod, Verdict

UP = """system Up
horizon 20
var x = 0
automaton A {
  initial mode Up {
    flow { x' = 1 }
    invariant x <= 10
    jump Down may when x >= 2
  }
  mode Down { flow { x' = -1 } }
}
# FALSE: a run waits to x = 10 (a checker that takes may-jumps at their first instant proves it)
property low: always x <= 8 within 20
# TRUE: the invariant caps x at 10
property high: always x <= 10 within 20
# TRUE, by a run that waits past x = 9
property reach9: reachable x >= 9 within 20
# FALSE at the exact extremum: the run jumping at d = 2 ends at x = -16 at t = 20
property above_min: always x > -16 within 20
# TRUE: no run goes below -16
property at_min: always x >= -16 within 20
# FALSE: every run jumping at d < 5.25 ends below -9.5
property above_m95: always x >= -9.5 within 20
"""

WAIT = """system Wait
horizon 6
var x = 0
automaton A {
  initial mode M { flow { x' = 1 }; invariant x <= 3; jump N may when x >= 1 }
  mode N { flow { x' = 0 } }
}
# TRUE: the invariant forces the jump at t = 3 at the latest, and N holds from then on
property leaves_at_3: eventually A.N within 3
# FALSE: a run stays in M up to t = 3
property leaves_tight: eventually A.N within 2.999
"""


def _results(source: str, method: str = "auto") -> dict:
    return {r.name: r for r in hybridlang.loads(source).check(method=method)}


def _exact(source: str, name: str, events, *, time: float, kind=None):
    model = hybridlang.loads(source)
    prop = next(p for p in model.system.properties if p.name == name)
    cex = Counterexample(name, prop.kind, {}, {}, 20.0, time, tuple(events), -1.0, "claimed", may="latest")
    return validate_exact(model.system, prop, cex, seconds=30.0)


def test_the_falsifier_finds_the_run_that_waits_and_the_evidence_is_exact():
    results = _results(UP)
    low = results["low"]
    assert low.verdict is Verdict.VIOLATED, low.reason
    assert low.counterexample is not None and low.counterexample.evidence is not None
    assert low.counterexample.evidence.method is EvidenceMethod.EXACT
    assert low.counterexample.may != "earliest"  # the earliest run (jump at x = 2) does not fail it
    lo, hi = low.counterexample.evidence.state["x"]
    assert lo > 8 and hi <= 10
    assert results["reach9"].verdict is Verdict.WITNESSED
    assert results["high"].verdict is Verdict.PROVED


@pytest.mark.parametrize("method", ["auto", "falsify", "bmc", "induction", "reach"])
def test_true_properties_are_never_refuted(method):
    for name in ("high", "at_min"):
        assert _results(UP, method)[name].verdict in (Verdict.PROVED, Verdict.UNKNOWN), (method, name)
    assert _results(WAIT, method)["leaves_at_3"].verdict in (Verdict.PROVED, Verdict.UNKNOWN), method


def test_a_may_jump_is_validated_anywhere_in_its_window():
    # the jump at t = 5 is inside the window x >= 2: that run ends at x = -10 at t = 20
    inside = _exact(UP, "above_m95", [(5.0, "A", "Up", "Down")], time=20.0)
    assert inside.evidence is not None, inside.reason
    assert inside.evidence.state["x"][1] < -9.5
    # at the exact extremum: only the run jumping at d = 2 reaches -16
    exact_min = _exact(UP, "above_min", [(2.0, "A", "Up", "Down")], time=20.0)
    assert exact_min.evidence is not None, exact_min.reason
    assert exact_min.evidence.state["x"][0] <= -16 <= exact_min.evidence.state["x"][1]
    # the candidate's instant (t = 8, x = -4 at t = 20) fails nothing: z3 chooses another in the window
    chosen = _exact(UP, "above_m95", [(8.0, "A", "Up", "Down")], time=20.0)
    assert chosen.evidence is not None, chosen.reason
    assert chosen.evidence.state["x"][1] < -9.5


def test_no_run_outside_the_window_is_validated():
    # x >= -16 holds on every run: no instant of the window gives a violation
    assert _exact(UP, "at_min", [(1.0, "A", "Up", "Down")], time=20.0).evidence is None
    assert _exact(UP, "at_min", [(2.0, "A", "Up", "Down")], time=20.0).evidence is None
    # x <= 10 holds on every run (the invariant): waiting past x = 10 is no run
    assert _exact(UP, "high", [], time=11.0).evidence is None


def test_eventually_is_refuted_only_where_the_invariant_lets_the_run_stay():
    # staying in M through t = 3 needs x <= 3 just after t = 3 too: refused
    assert _exact(WAIT, "leaves_at_3", [], time=3.0).evidence is None
    tight = _exact(WAIT, "leaves_tight", [], time=2.999)
    assert tight.evidence is not None, tight.reason
    assert _results(WAIT)["leaves_tight"].verdict is Verdict.VIOLATED


def test_the_file_records_the_policy_and_the_replay_follows_it(tmp_path):
    spec = tmp_path / "up.ha"
    spec.write_text(UP)
    low = _results(UP)["low"].counterexample
    path = tmp_path / "low.json"
    write_counterexample(path, low, spec)
    data = json.loads(path.read_text())
    assert data["may"] == {"policy": low.may, "seed": low.seed}
    jsonschema = pytest.importorskip("jsonschema")
    referencing = pytest.importorskip("referencing")
    schemas = [json.loads(f.read_text()) for f in (ROOT / "docs" / "schemas").glob("*.schema.json")]
    registry = referencing.Registry().with_resources((d["$id"], referencing.Resource.from_contents(d)) for d in schemas)
    [schema] = [d for d in schemas if d["$id"].endswith("counterexample.schema.json")]
    jsonschema.validators.validator_for(schema)(schema, registry=registry).validate(data)
    back = read_counterexample(path).counterexample
    assert (back.may, back.seed) == (low.may, low.seed)
    code, out, _ = cli("simulate", str(spec), "--replay", str(path))
    assert code == 0 and "replay: reproduced" in out
    code, _, err = cli("simulate", str(spec), "--replay", str(path), "--may", "earliest", "--seed", "3")
    assert code == 2 and "may-jump policy" in err


@pytest.mark.parametrize(
    "may, message",
    [
        ({"policy": "soon", "seed": 0}, "'may.policy' must be one of"),
        ({"policy": "latest", "seed": -1}, "'may.seed' must be a non-negative integer"),
        ({"policy": "latest"}, "'may' must be an object with 'policy' and 'seed'"),
    ],
)
def test_a_bad_policy_in_the_file_is_a_clear_error(tmp_path, may, message):
    spec = tmp_path / "up.ha"
    spec.write_text(UP)
    path = tmp_path / "low.json"
    write_counterexample(path, _results(UP, "falsify")["low"].counterexample, spec)
    data = json.loads(path.read_text())
    data["may"] = may
    path.write_text(json.dumps(data))
    with pytest.raises(CounterexampleFileError, match=message):
        read_counterexample(path)
