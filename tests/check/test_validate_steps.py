"""A point run's enclosure takes the long steps a point allows (validate.POINT_STEPS): a run of
the harmonic oscillator to t = 20 and through a jump is validated in a few dozen steps, where the
checker's steps (0.05 first, at most 0.2) take a hundred or more. Truth by hand: from x = 1, y = 0
the flow x' = y, y' = -x is x = cos t; the jump at x <= -0.5 (first at t = 2 pi / 3) resets
y := 0 and switches to x' = 0.1 there, so x = -0.5 + 0.1 (t - 2 pi / 3) afterwards, and
x >= 0.9 first at t = 2 pi / 3 + 14."""

from __future__ import annotations

import math

import hybridlang
from hybridlang.check.evidence import validate as validate_module
from hybridlang.check.evidence.validate import validate
from hybridlang.check.reach import stepping
from hybridlang.check.reach.options import ReachOptions
from hybridlang.check.verdict import Counterexample

SPEC = """system Swing
horizon 20
var x = 1
var y = 0
automaton A {
  initial mode Swing {
    flow { x' = y; y' = -x }
    jump Creep when x <= -0.5 do { y := 0 }
  }
  mode Creep { flow { x' = 0.1; y' = 0 } }
}
property never_back: always not (A.Creep and x >= 0.9) within 20
"""
T_BACK = 2 * math.pi / 3 + 14  # x reaches 0.9 again


def _validate_counting(monkeypatch):
    model = hybridlang.loads(SPEC)
    prop = model.system.properties[0]
    cex = Counterexample(prop.name, prop.kind, {"x": 1.0, "y": 0.0}, {}, 20.0, 17.0, (), -1.0, "claimed")
    steps = []
    real = stepping.flow_step

    def counted(*args, **kwargs):
        steps.append(args[2])
        return real(*args, **kwargs)

    monkeypatch.setattr(stepping, "flow_step", counted)
    return validate(model.system, prop, cex, targets=(17.0,)), steps


def test_a_point_run_through_a_jump_is_validated_in_long_steps(monkeypatch):
    result, steps = _validate_counting(monkeypatch)
    assert result.evidence is not None, result.reason
    t0, t1 = result.evidence.time
    assert T_BACK <= t0 <= t1 <= 20
    assert result.evidence.state["x"][0] > 0.9
    # 20 s at the checker's steps (at most 0.2, from 0.05 after the jump) is over 100 steps
    assert len(steps) < 60, len(steps)
    assert max(steps) > 0.5


def test_the_checkers_own_steps_would_take_many_more(monkeypatch):
    """The same validation with the checker's steps (the test above must fail without them)."""
    monkeypatch.setattr(validate_module, "POINT_STEPS", ReachOptions())
    result, steps = _validate_counting(monkeypatch)
    assert result.evidence is not None, result.reason
    assert len(steps) >= 60
