"""Properties of one check validated on the same run share its exact segments and the values of
its jumps (exactrun._run_for), and each still needs its own whole query's sat. Truth by hand:
x rises at rate 1 from 0 to 1, falls to 0, rises again (a jump at every integer t, n counting
them); so n = 3 from t = 3 (``counts`` holds, ``few`` fails there), and n <= 5 up to t = 5."""

from __future__ import annotations

import hybridlang
from hybridlang.check.evidence import exactrun
from hybridlang.check.evidence.exactrun import validate_exact
from hybridlang.check.verdict import Counterexample

SPEC = """system Tick
horizon 5
var x = 0
var n = 0
automaton A {
  initial mode Up {
    flow { x' = 1 }
    jump Down when x >= 1 do { n := n + 1 }
  }
  mode Down {
    flow { x' = -1 }
    jump Up when x <= 0 do { n := n + 1 }
  }
}
property low: always x <= 0.5 within 5
property counts: reachable n >= 3 within 5
property never: reachable n >= 9 within 5
property few: always n <= 2 within 5
"""
EVENTS = tuple((float(t), "A", "Up" if t % 2 else "Down", "Down" if t % 2 else "Up") for t in (1, 2, 3, 4))


def _cex(model, name: str, time: float) -> tuple:
    prop = next(p for p in model.system.properties if p.name == name)
    return prop, Counterexample(name, prop.kind, {"x": 0.0, "n": 0.0}, {}, 5.0, time, EVENTS, -1.0, "claimed")


def _counting(monkeypatch) -> list:
    asked: list = []
    real = exactrun._solve

    def counted(*args):
        asked.append(args)
        return real(*args)

    monkeypatch.setattr(exactrun, "_solve", counted)
    return asked


def test_a_second_property_on_the_same_run_reuses_its_jumps(monkeypatch):
    model = hybridlang.loads(SPEC)
    asked = _counting(monkeypatch)
    alone = validate_exact(model.system, *_cex(model, "few", 3.0))
    assert alone.evidence is not None, alone.reason
    queries_alone = len(asked)
    shared: dict = {}
    first = validate_exact(model.system, *_cex(model, "counts", 3.0), shared=shared)
    assert first.evidence is not None, first.reason
    assert 3.0 <= first.evidence.time[0] <= first.evidence.time[1] <= 4.0
    del asked[:]
    second = validate_exact(model.system, *_cex(model, "few", 3.0), shared=shared)
    assert second.evidence is not None, second.reason
    t0, t1 = second.evidence.time
    assert 3.0 <= t0 <= t1 <= 4.0 and second.evidence.state["n"][0] > 2
    # its three jumps were solved for 'counts' already: only its failure and its whole query
    assert queries_alone == 5 and len(asked) == 2


def test_a_property_the_shared_run_does_not_fail_is_still_refused():
    model = hybridlang.loads(SPEC)
    shared: dict = {}
    assert validate_exact(model.system, *_cex(model, "counts", 3.0), shared=shared).evidence is not None
    never = validate_exact(model.system, *_cex(model, "never", 4.5), shared=shared)
    assert never.evidence is None
