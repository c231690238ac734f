"""The IR and its backends agree: printer round trips, generated code against the evaluator."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

import hybridlang
from hybridlang.ir.evaluate import evaluate
from hybridlang.ir.nodes import Op, Type, symbols
from hybridlang.ir.printer import number_text, to_source
from hybridlang.sim.pycode import CodeGenerator

SPEC = """system S
const c1 = 2.5
param k = 0.3 in [0.1, 0.5]
var x = 0.7
var y = -1.2
var z = 0.4
let s = sin(x) * cos(y) + k
let w = if x > 0 then sqrt(x) else -x
automaton A {
  initial mode M {
    flow {
      x' = s - z ^ 2 / c1
      y' = atan2(y, x) + min(x, y) - max(z, 0.1) * abs(y)
      z' = exp(-x ^ 2) + log(1 + z ^ 2) - w + tan(0.1 * y) + asin(z / 2) + acos(0.3) - 2 ^ -1 + pi * time
    }
    jump M when x >= 10 and (y < -5 or not z > 3) implies z == 9
  }
}
"""


def test_generated_rhs_matches_the_reference_evaluator():
    model = hybridlang.loads(SPEC, name="s.ha")
    system = model.system
    gen = CodeGenerator(system)
    code = gen.mode_code((0,), (0.3,))
    consts = {"c1": 2.5}
    lets = {name: let.expr for name, let in system.lets.items()}
    rng = random.Random(1)
    mode = system.automata[0].modes[0]
    for _ in range(50):
        state = {"x": rng.uniform(-2, 2), "y": rng.uniform(-2, 2), "z": rng.uniform(-1.5, 1.5)}
        t = rng.uniform(0, 3)
        y = np.array([state["x"], state["y"], state["z"]])
        got = code.rhs(t, y)
        for v in system.variables:
            want = evaluate(mode.flows[v.name], variables=state, params={"k": 0.3}, consts=consts, lets=lets, time=t)
            assert got[v.index] == pytest.approx(want, rel=1e-12, abs=1e-12)


def test_printed_expressions_parse_back_to_the_same_values():
    model = hybridlang.loads(SPEC, name="s.ha")
    system = model.system
    mode = system.automata[0].modes[0]
    exprs = [system.inline(e) for e in mode.flows.values()] + [mode.jumps[0].guard.expr]
    lines = "\n".join(f"let e{i} = {to_source(e)}" for i, e in enumerate(exprs))
    again = hybridlang.loads(SPEC + lines, name="s2.ha").system
    state = {"x": 0.3, "y": -0.8, "z": 0.25}
    for i, e in enumerate(exprs):
        kw = dict(variables=state, params={"k": 0.3}, consts={"c1": 2.5}, time=1.25, modes={"A": "M"})
        a = evaluate(e, lets={n: lt.expr for n, lt in system.lets.items()}, **kw)
        b = evaluate(again.lets[f"e{i}"].expr, lets={n: lt.expr for n, lt in again.lets.items()}, **kw)
        assert a == b


def test_numbers_are_exact_rationals():
    system = hybridlang.loads("system S\nconst a = 0.1\nvar x = 0.1 in [0.05, 0.15]\n", name="n.ha").system
    assert system.constants["a"].value.expr.payload.denominator == 10
    assert number_text(system.constants["a"].value.expr.payload) == "0.1"
    assert system.variable("x").initial_set.low.expr.payload * 20 == 1


def test_types_and_symbols():
    system = hybridlang.loads(SPEC, name="s.ha").system
    guard = system.automata[0].modes[0].jumps[0].guard.expr
    assert guard.type is Type.BOOL and guard.op is Op.IMPLIES
    assert symbols(system.inline(system.automata[0].modes[0].flows["x"]), Op.VAR) == {"x", "y", "z"}
    assert system.lets["w"].type is Type.REAL


def test_interval_initial_set_gives_the_midpoint():
    system = hybridlang.loads("system S\nvar z in [0, 1]\nparam p in [2, 3]\n", name="m.ha").system
    assert system.variable("z").nominal.value == 0.5
    assert system.parameters["p"].nominal.value == 2.5


def test_specialization_folds_mode_tests_and_constants():
    from hybridlang.ir.simplify import specialize

    system = hybridlang.loads(
        "system S\nconst q = 2\nvar x = 1\nlet r = if A.P then q * 3 else x\n"
        "automaton A { initial mode P { flow { x' = r } }; mode Q { flow { x' = r } } }",
        name="f.ha",
    ).system
    flow = system.inline(system.automata[0].modes[0].flows["x"])
    in_p = specialize(flow, {"A": "P"}, {"q": 2.0})
    in_q = specialize(flow, {"A": "Q"}, {"q": 2.0})
    assert in_p.op is Op.NUM and float(in_p.payload) == 6.0
    assert in_q.op is Op.VAR


def test_generated_code_contains_no_spec_text():
    spec = "system S\nvar evil_name_here = 1\nautomaton Sneaky { initial mode Mode_x { flow { evil_name_here' = 2 } } }"
    model = hybridlang.loads(spec, name="e.ha")
    gen = CodeGenerator(model.system)
    source = gen.mode_code((0,), ()).source
    assert "evil" not in source and "Sneaky" not in source and "Mode_x" not in source
    assert math.isclose(model.simulate(until=1).values["evil_name_here"], 3.0)
