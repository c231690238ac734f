"""`hybridlang export --to spaceex|flowstar|drh`: the models other tools read (output/export/).

The exported files are read back independently: SpaceEx's XML with xml.etree (components,
locations, transitions, binds), Flow*'s product counted against the mode vectors and jumps worked
out by hand for each spec, dReach's modes and jumps; the refusals are located errors. Where a
`flowstar` binary is on PATH (or HYBRIDLANG_FLOWSTAR names one), Flow* itself reads an export."""

from __future__ import annotations

import html
import io
import os
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET

import pytest
from paths import ROOT

import hybridlang
from hybridlang import cli
from hybridlang.errors import SpecError
from hybridlang.output.export import export

NS = "{http://www-verimag.imag.fr/xml-namespaces/sspaceex}"
THERMOSTAT = ROOT / "docs" / "examples" / "thermostat.ha"
FISCHER = ROOT / "tests" / "support" / "specs_bmc" / "fischer.ha"
BALL = ROOT / "tests" / "support" / "specs_bmc" / "ball.ha"
PARKING = ROOT / "specs" / "parking_ideal.ha"


def system(path):
    return hybridlang.load(path).system


def flowstar_sections(text: str) -> tuple[list[str], list[tuple[str, str]]]:
    """The mode names and the (source, target) jumps of a Flow* model."""
    modes_part = text[text.index("  modes\n") : text.index("  jumps\n")]
    modes = re.findall(r"^    (\w+)\n    \{", modes_part, re.M)
    jumps_part = text[text.index("  jumps\n") : text.index("  init\n")]
    jumps = re.findall(r"^    (\w+) -> (\w+)$", jumps_part, re.M)
    return modes, jumps


def test_spaceex_thermostat_is_one_component_in_a_network():
    out = export(system(THERMOSTAT), "spaceex")
    root = ET.fromstring(out.model)
    comps = {c.get("id"): c for c in root.findall(f"{NS}component")}
    assert set(comps) == {"Heater", "system"}
    heater = comps["Heater"]
    params = {p.get("name"): p.attrib for p in heater.findall(f"{NS}param")}
    assert params["x"]["dynamics"] == "any" and params["x"]["type"] == "real"
    assert params["k"]["dynamics"] == "any"  # a parameter with a range: a variable with k' == 0
    locations = {loc.get("name"): loc for loc in heater.findall(f"{NS}location")}
    assert set(locations) == {"Off", "On"}
    # the urgency strengthening: Off's guard x <= 18 gives the invariant x >= 18 (already there)
    assert locations["Off"].find(f"{NS}invariant").text == "x >= 18"
    assert "x' == -(k * x)" in locations["Off"].find(f"{NS}flow").text
    transitions = heater.findall(f"{NS}transition")
    assert [(t.get("source"), t.get("target")) for t in transitions] == [("1", "2"), ("2", "1")]
    assert transitions[0].find(f"{NS}guard").text == "x <= 18"
    assert transitions[0].find(f"{NS}assignment").text == "u' == 1"
    labels = {t.find(f"{NS}label").text for t in transitions}
    assert labels <= {n for n, p in params.items() if p["type"] == "label"}
    bind = comps["system"].find(f"{NS}bind")
    assert bind.get("component") == "Heater" and {m.get("key") for m in bind.findall(f"{NS}map")} >= {"x", "u", "k"}
    assert 'initially = "loc(Heater)==Off & x >= 19.5 & x <= 20.5' in out.config
    assert 'forbidden = "x < 17 | x > 23 | loc(Heater)==On & t <= 30"' in out.config
    assert any("'warms' left out" in w.message for w in out.warnings)


def test_spaceex_network_of_two_automata_and_a_disjunctive_guard():
    out = export(system(FISCHER), "spaceex")
    root = ET.fromstring(out.model)
    comps = {c.get("id"): c for c in root.findall(f"{NS}component")}
    assert set(comps) == {"P1", "P2", "system"}
    assert [b.get("component") for b in comps["system"].findall(f"{NS}bind")] == ["P1", "P2"]
    p1 = comps["P1"]
    assert [loc.get("name") for loc in p1.findall(f"{NS}location")] == ["Idle", "Req", "Wait", "Cs"]
    # Idle->Req, Req->Wait, Wait->Cs, Wait->Idle twice (k != 1 is k < 1 or k > 1), Cs->Idle
    pairs = [(t.get("source"), t.get("target")) for t in p1.findall(f"{NS}transition")]
    assert pairs == [("1", "2"), ("2", "3"), ("3", "4"), ("3", "1"), ("3", "1"), ("4", "1")]
    assert 'forbidden = "loc(P1)==Cs & loc(P2)==Cs"' in out.config


def test_flowstar_product_of_fischer_has_every_mode_vector_and_jump():
    out = export(system(FISCHER), "flowstar")
    modes, jumps = flowstar_sections(out.model)
    assert len(modes) == 16  # 4 x 4 mode vectors
    # per automaton mode, its jumps (Wait's k != 1 guard is two): Idle 1, Req 1, Wait 3, Cs 1;
    # each vector has the jumps of both its modes: sum over 16 vectors = 2 * 4 * 6
    assert len(jumps) == 48
    assert ("Idle__Idle", "Req__Idle") in jumps and ("Cs__Cs", "Idle__Cs") in jumps
    assert "state var k, x1, x2, r1, r2" in out.model
    assert "r1' = 0" in out.model  # ranged parameters: state variables that do not move
    assert "Cs__Cs { x1^2 <= -1 }" not in out.model and re.search(r"Cs__Cs \{  \}", out.model)


def test_flowstar_parking_product_leaves_instantaneous_vectors_out():
    out = export(system(PARKING), "flowstar")
    modes, jumps = flowstar_sections(out.model)
    # the Planner follows the Controller at once: 7 locations, one per Controller phase
    assert modes == [
        "Steering__LegAC__Drive",
        "Moving__LegAC__Drive",
        "Turning__ArcC__Drive",
        "Moving__LegCE__Drive",
        "Turning__ArcE__Drive",
        "Moving__LegEG__Drive",
        "Stationary__LegEG__Drive",
    ]
    assert ("Moving__LegAC__Drive", "Turning__ArcC__Drive") in jumps
    assert "nonpoly ode" in out.model and "cos(phi)" in out.model


def test_flowstar_thermostat_invariants_and_unsafe():
    out = export(system(THERMOSTAT), "flowstar")
    modes, jumps = flowstar_sections(out.model)
    assert modes == ["Off_", "On_"] and jumps == [("Off_", "On_"), ("On_", "Off_")]  # off/on are Flow* words
    assert "On_ { t <= 30 }" in out.model and "Off_ { x^2 <= -1 }" in out.model


def test_dreach_ball_declares_resets_every_variable_and_a_goal():
    out = export(system(BALL), "drh", None)
    text = out.model
    assert "#define g 9.81" in text
    assert "[0, 1.5] time;" in text and "[-1000, 1000] h;" in text
    assert text.count("mode 1;") == 1
    assert "d/dt[v] = -g;" in text
    jump = next(line for line in text.splitlines() if "==>" in line)
    assert jump.strip().startswith("(and (h <= 0) (v < 0)) ==> @1 (and")
    assert "(h' = 0)" in jump and "(v' = -c * v)" in jump and "(c' = c)" in jump and "(t' = t)" in jump
    assert "init:\n@1 (and (h = 1) (v = 0) (c >= 0.7) (c <= 0.8) (t = 0));" in text
    assert "goal:\n@1 (or " in text


SPEC = """
system S
horizon 2
var x = 0
automaton A {
  initial mode M {
    flow { x' = FLOW }
    invariant INV
    jump M when GUARD do { x := 0 }
  }
}
"""


def spec(flow="1", inv="x <= 1", guard="x >= 1"):
    return hybridlang.loads(SPEC.replace("FLOW", flow).replace("INV", inv).replace("GUARD", guard), name="s.ha").system


@pytest.mark.parametrize(
    "fmt, kwargs, words",
    [
        ("flowstar", {"flow": "if x > 0 then 1 else 2"}, "if-then-else"),
        ("flowstar", {"flow": "min(x, 1)"}, "min()"),
        ("flowstar", {"guard": "sin(x) >= 0.5"}, "Flow* takes polynomials"),
        ("spaceex", {"inv": "x <= 1 or x >= 3"}, "disjunction"),
        ("drh", {"flow": "max(x, 1)"}, "max()"),
        ("spaceex", {"flow": "atan2(x, 1)"}, "atan2()"),
    ],
)
def test_refusals_are_located(fmt, kwargs, words):
    with pytest.raises(SpecError) as info:
        export(spec(**kwargs), fmt)
    text = info.value.render()
    assert text.startswith("s.ha:") and "^" in text and words in text


def test_urgency_lost_is_a_warning():
    out = export(spec(guard="x >= 1 and x <= 5", inv="x <= 9"), "spaceex")
    assert any("may be taken later" in w.message for w in out.warnings)
    out = export(spec(guard="x >= 1", inv="x >= -9"), "spaceex")
    assert not out.warnings and "<invariant>x &gt;= -9 &amp; x &lt;= 1</invariant>" in out.model


def test_cli_export_writes_model_and_cfg(tmp_path):
    out, err = io.StringIO(), io.StringIO()
    target = tmp_path / "thermo.xml"
    assert cli.run(["export", str(THERMOSTAT), "--to", "spaceex", "-o", str(target)], out, err) == 0
    assert target.exists() and (tmp_path / "thermo.cfg").exists()
    ET.parse(target)
    assert "wrote" in out.getvalue() and "warning" in err.getvalue()


def test_cli_export_refusal_and_bad_suffix(tmp_path):
    bad = tmp_path / "bad.ha"
    bad.write_text(SPEC.replace("FLOW", "if x > 0 then 1 else 2").replace("INV", "x <= 1").replace("GUARD", "x >= 1"))
    out, err = io.StringIO(), io.StringIO()
    code = cli.run(["export", str(bad), "--to", "flowstar", "-o", str(tmp_path / "m.model")], out, err)
    assert code == 2 and "Traceback" not in err.getvalue()
    assert "bad.ha:6:" in err.getvalue()  # a flow is located at its mode (flows carry no span)
    assert "if-then-else" in err.getvalue() and "^" in err.getvalue()
    assert not (tmp_path / "m.model").exists()
    err = io.StringIO()
    assert cli.run(["export", str(THERMOSTAT), "--to", "drh", "-o", str(tmp_path / "m.txt")], out, err) == 2
    assert ".drh" in err.getvalue()


def flowstar_binary() -> str | None:
    return os.environ.get("HYBRIDLANG_FLOWSTAR") or shutil.which("flowstar")


@pytest.mark.skipif(flowstar_binary() is None, reason="no flowstar binary (set HYBRIDLANG_FLOWSTAR or put it on PATH)")
@pytest.mark.parametrize("path, verdict", [(BALL, "UNKNOWN"), (THERMOSTAT, "UNSAFE")])
def test_flowstar_reads_the_export(tmp_path, path, verdict):
    """Flow* parses and analyses the export; the ball's below_start holds at its start on the
    boundary (closed: unknown), the thermostat reaches On within 30 (the goal is met)."""
    model = export(system(path), "flowstar").model
    proc = subprocess.run(
        [flowstar_binary()], input=model, capture_output=True, text=True, cwd=tmp_path, timeout=600, errors="replace"
    )
    text = re.sub(r"\x1b\[[0-9;]*m", "", proc.stdout + proc.stderr)
    assert proc.returncode == 0, text[-2000:]
    assert "Computation completed" in text
    assert f"safety verification on the computed flowpipes: {verdict}" in text


def test_a_may_jump_is_exported_as_the_tools_own_jump_with_no_strengthening():
    # the urgent jump x >= 1 strengthens the invariant with x <= 1; the may-jump leaves it alone
    urgent = export(spec(guard="x >= 1", inv="x >= -9"), "spaceex")
    assert "<invariant>x &gt;= -9 &amp; x &lt;= 1</invariant>" in urgent.model
    may = hybridlang.loads(WAIT).system
    for fmt in ("spaceex", "flowstar", "drh"):
        out = export(may, fmt)
        assert not any("later" in w.message for w in out.warnings), fmt
        text = html.unescape(out.model).replace(" ", "")
        assert "x<=1" not in text and "x-1<=0" not in text, fmt
    # a may-jump with no guard does not make its mode instantaneous in the product
    anytime = hybridlang.loads(WAIT.replace("jump N may when x >= 1", "jump N may")).system
    modes, jumps = flowstar_sections(export(anytime, "flowstar").model)
    assert modes == ["M", "N"] and jumps == [("M", "N")]


WAIT = """system Wait
horizon 6
var x = 0
automaton A {
  initial mode M { flow { x' = 1 }; invariant x <= 3; jump N may when x >= 1 }
  mode N { flow { x' = 0 } }
}
"""


def test_the_python_api_exports_as_the_command_line_does(tmp_path):
    model = hybridlang.load(THERMOSTAT)
    out = model.export("flowstar", step=0.02, properties=["comfortable"])
    spec = tmp_path / "t.ha"
    spec.write_text(THERMOSTAT.read_text())
    assert (
        cli.run(
            [
                "export",
                str(THERMOSTAT),
                "--to",
                "flowstar",
                "--step",
                "0.02",
                "--property",
                "comfortable",
                "-o",
                str(tmp_path / "t.model"),
            ],
            io.StringIO(),
            io.StringIO(),
        )
        == 0
    )
    assert out.model == (tmp_path / "t.model").read_text()
    assert "fixed steps 0.02" in out.model


DISTURBED = """system Dist
horizon 2
input w in [-1, 1]
var x = 0.05 in [0, 0.1]
var y = 0.2 in [0, 0.5]
initial x + y <= 0.5
automaton A {
  initial mode M {
    flow { x' = -x + w; y' = 1 }
    invariant y <= 1
    jump N when y >= 1 do { x := 0.5 * x + any in [-0.1, 0.1] }
  }
  initial mode N {
    flow { x' = -x + w; y' = 0 }
  }
}
# TRUE: |x| <= 1 is kept by the flow (x' = -x + w, |w| <= 1) and by the jump (0.5 + 0.1)
property bounded: always x <= 1.2
# FALSE: with w = 1, x = 0.05 e^-t + 1 - e^-t passes 0.5 at t = 0.63
property low: always x <= 0.5
"""


def test_inputs_initial_conditions_and_initial_modes_round_trip_through_spaceex():
    """The input is an uncontrolled variable bounded by every invariant, the any of the reset
    another one read by the assignment, the initial condition a constraint of initially and
    the two initial modes its two alternatives; imported back, the spec has the same inputs,
    initial set and modes, runs the same under each constant signal and gets the same verdicts."""
    from hybridlang.frontend.spaceex import import_text
    from hybridlang.frontend.spaceex.cfg import read_cfg

    original = hybridlang.loads(DISTURBED, name="dist.ha")
    exported = export(original.system, "spaceex")
    assert 'controlled="false"' in exported.model and "any1 &gt;= -0.1 &amp; any1 &lt;= 0.1" in exported.model
    assert "x + y <= 0.5" in exported.config and " | loc(A)==N & " in exported.config
    back = hybridlang.loads(import_text(exported.model, "m.xml", read_cfg(exported.config or "", "m.cfg")))
    s = back.system
    assert [(n, i.range.low.value, i.range.high.value, i.hidden) for n, i in s.inputs.items()][0] == ("w", -1, 1, False)
    assert [i.hidden for i in s.inputs.values()] == [False, True]  # the any is back in the reset
    assert s.automata[0].initials == ("M", "N") and len(s.initial_conditions) == 1
    start = {"x": 0.1, "y": 0.3}
    for signal in ("mid", "high", "low"):
        a = original.simulate(set=start, until=2, inputs={"w": signal})
        b = back.simulate(set=start, until=2, inputs={"w": signal}, may="earliest")
        assert [e.time for e in b.events] == pytest.approx([e.time for e in a.events], rel=1e-7)
        assert b.values["x"] == pytest.approx(a.values["x"], rel=1e-7, abs=1e-9)
    verdicts = {r.name: r.verdict.value for r in original.check(method="induction", properties=["bounded"])}
    verdicts |= {r.name: r.verdict.value for r in original.check(method="falsify", properties=["low"])}
    renamed = {r.verdict.value for r in back.check(method="falsify")}
    assert verdicts == {"bounded": "proved", "low": "violated"}
    assert "violated" in renamed  # the imported properties are the forbidden set, as one
    assert back.check(method="induction")[0].verdict.value == "unknown"  # x <= 3 and x <= 0.5 joined: not all true


def test_flowstar_writes_an_input_as_its_range_and_refuses_what_it_cannot_start_in():
    text = DISTURBED.replace("  initial mode N", "  mode N").replace("initial x + y <= 0.5\n", "")
    model = export(hybridlang.loads(text, name="d.ha").system, "flowstar").model
    assert "x' = -x + [-1, 1]" in model and "x' := 0.5 * x + [-0.1, 0.1]" in model
    assert "remainder estimation 0.1" in model  # ten steps of the widest range: Flow* stops at once below
    for fmt, changed, words in [
        ("flowstar", DISTURBED, "a condition that is not a bound of one variable (the initial set must be a box)"),
        ("flowstar", DISTURBED.replace("  initial mode N", "  mode N"), "the initial set must be a box"),
        ("drh", DISTURBED.replace("  initial mode N", "  mode N"), "a time-varying input (dReach's runs have no disturbances"),
        ("flowstar", text.replace("invariant y <= 1", "invariant y <= 1 + w"), "an input in a guard, invariant"),
    ]:
        with pytest.raises(SpecError) as info:
            export(hybridlang.loads(changed, name="d.ha").system, fmt)
        rendered = info.value.render()
        assert rendered.startswith("d.ha:") and "^" in rendered and words in rendered, rendered


def test_dreach_writes_an_initial_condition_into_init():
    text = DISTURBED.replace("  initial mode N", "  mode N").replace("input w in [-1, 1]\n", "").replace(" + w", "")
    text = text.replace(" + any in [-0.1, 0.1]", "")
    model = export(hybridlang.loads(text, name="d.ha").system, "drh").model
    init = model[model.index("init:") :].splitlines()[1]
    assert init.startswith("@1 (and ") and "(x + y <= 0.5)" in init


@pytest.mark.skipif(flowstar_binary() is None, reason="no flowstar binary (set HYBRIDLANG_FLOWSTAR or put it on PATH)")
@pytest.mark.parametrize("prop, verdict", [("bounded", "SAFE"), ("low", "UNKNOWN")])
def test_flowstar_analyses_an_exported_input(tmp_path, prop, verdict):
    """Flow* takes the input's range as a time-varying uncertainty: |x| <= 1 holds (SAFE for
    x <= 1.2); w = 1 takes x past 0.5, so the flowpipes meet the unsafe set (UNKNOWN: Flow*
    says UNSAFE only when a flowpipe lies inside it)."""
    from hybridlang.output.export import ExportOptions

    text = DISTURBED.replace("  initial mode N", "  mode N").replace("initial x + y <= 0.5\n", "")
    model = export(hybridlang.loads(text, name="d.ha").system, "flowstar", ExportOptions(properties=(prop,))).model
    proc = subprocess.run(
        [flowstar_binary()], input=model, capture_output=True, text=True, cwd=tmp_path, timeout=600, errors="replace"
    )
    text = re.sub(r"\x1b\[[0-9;]*m", "", proc.stdout + proc.stderr)
    assert proc.returncode == 0 and "Computation completed" in text, text[-2000:]
    assert f"safety verification on the computed flowpipes: {verdict}" in text
