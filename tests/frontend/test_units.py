"""Units (`unit` on var, param, const, let; ir/units.py, frontend/compiler/units.py): declared,
shown on plot axes, checked where they can be. Every warning here is derived by hand."""

from __future__ import annotations

import io

import pytest
from paths import ROOT

import hybridlang
from hybridlang import cli
from hybridlang.ir.units import Unit

SPEC = """system S
horizon 2
var x = 0 in [0, 1] unit m
var v = 1 unit m/s
param g = 9.81 unit m/s^2
let speed = 2 * v unit m/s
let wrong = x * v unit m
automaton A {
  initial mode M {
    flow { x' = v; v' = -g * x }
    jump M when x >= time do { v := x }
  }
}
property p: always x <= v
"""


def _warnings(text: str) -> list[tuple[int, int, str]]:
    model = hybridlang.loads(text, name="u.ha")
    return [(w.span.line, w.span.column, w.message) for w in model.system.warnings]


def test_units_are_declared_and_kept():
    units = hybridlang.loads(SPEC).system.units
    assert str(units["x"]) == "m" and str(units["v"]) == "m/s" and str(units["g"]) == "m/s^2"
    assert units["g"] == Unit.of([("m", 1), ("s", -2)])
    assert str(Unit.of([("kg", 1), ("m", 1), ("s", -2)])) == "kg*m/s^2" and str(Unit.of([("s", -1)])) == "1/s"


def test_what_cannot_agree_is_a_warning_at_its_place():
    assert _warnings(SPEC) == [
        (7, 1, "let 'wrong' has unit m^2/s, not m"),  # m * m/s
        (10, 20, "the flow of 'v' (v') has unit m^2/s^2, not m/s^2"),  # -g * x: m/s^2 * m
        (11, 17, "units do not agree: m compared with s"),  # x >= time
        (11, 32, "the reset of 'v' has unit m, not m/s"),
        (14, 20, "units do not agree: m compared with m/s"),
    ]


def test_agreeing_units_and_specs_without_units_are_quiet():
    fixed = (
        SPEC.replace("let wrong = x * v unit m", "let area = x * x unit m^2")
        .replace("v' = -g * x", "v' = -g")
        .replace("x >= time", "x >= v * time")
        .replace("v := x", "v := -0.8 * v")
        .replace("always x <= v", "always x <= 2 * speed * time")
    )
    assert _warnings(fixed) == []
    # without units nothing is known, so nothing is wrong
    assert _warnings(SPEC.replace(" unit m/s^2", "").replace(" unit m/s", "").replace(" unit m", "")) == []
    # an angle is a ratio: rad/s and 1/s agree (phi' = omega with omega in 1/s)
    angle = "system T\nconst b = 0.5 unit m\nvar w = 1 unit m/s\nvar phi = 0 unit rad\nlet omega = w / b\nautomaton A { initial mode M { flow { phi' = omega } } }\n"
    assert _warnings(angle) == []
    assert _warnings(angle.replace("unit rad", "unit m")) == [(6, 39, "the flow of 'phi' (phi') has unit 1/s, not m/s")]


def test_the_paper_robots_declare_units_that_agree():
    for name in ("parking.ha", "parking_ideal.ha", "following.ha", "following_ideal.ha"):
        model = hybridlang.load(ROOT / "specs" / name)
        assert model.system.warnings == ()
        assert str(model.system.units["x"]) == "m" and str(model.system.units["phi"]) == "rad"


def test_a_wrong_gain_unit_is_reported(tmp_path):
    text = """system W
const kp = 100 unit 1/s^2
const kd = 20 unit 1/s^2
var u = 1 unit m/s
var e = 0 unit m
var v = 0 unit m/s
automaton Wheels { initial mode Track { flow { e' = v - u; v' = -kd * (v - u) - kp * e } } }
"""
    found = _warnings(text)
    assert found == [(7, 60, "units do not agree: m/s^3 and m/s^2 subtracted")]


def test_bad_units_are_located_errors():
    with pytest.raises(hybridlang.SpecError) as info:
        hybridlang.loads("system S\nvar x = 0 unit 2\n", name="b.ha")
    d = info.value.diagnostics[0]
    assert (d.span.line, d.span.column) == (2, 16) and "a unit is made of names of units and 1, not '2'" in d.message
    with pytest.raises(hybridlang.SpecError):
        hybridlang.loads("system S\nvar x = 0 unit m^x\n")


def test_the_command_line_prints_the_warnings_and_runs(tmp_path):
    spec = tmp_path / "u.ha"
    spec.write_text(SPEC.replace("x >= time", "x >= 5"))  # (as written the jump is taken again and again at t = 0)
    out, err = io.StringIO(), io.StringIO()
    assert cli.run(["simulate", str(spec), "--until", "0.5"], out, err) == 0
    assert f"{spec}:10:20: warning: the flow of 'v' (v') has unit m^2/s^2, not m/s^2" in err.getvalue()
    assert "== nominal run" in out.getvalue()


def test_plot_axes_carry_the_declared_units():
    from hybridlang.output.plot import figure_of

    model = hybridlang.load(ROOT / "specs" / "parking_ideal.ha")
    run = model.simulate()
    fig = figure_of([run], automata=model.automata)
    plane = fig.axes[0]
    assert plane.get_xlabel() == "x [m]" and plane.get_ylabel() == "y [m]"
    plain = hybridlang.loads(
        "system L\nvar x = 1\nvar y = 1\nautomaton A { initial mode M { flow { x' = x - x * y; y' = x * y - y } } }\n"
    )
    run = plain.simulate(until=1)
    ax = figure_of([run], automata=plain.automata).axes[0]
    assert ax.get_xlabel() == "x" and ax.get_ylabel() == "y"  # no unit declared: none shown
