"""hybridlang import: SpaceEx SX models and their .cfg into .ha text.

The truth is written by hand: small SX files whose expected .ha text (or its lines) is spelled
out here, refused constructs with the line and column of their error, and the public models of
examples/spaceex/ with what their files say. The new language forms (may-jumps, labels, inputs,
'any in', 'initial COND', several initial modes) land on main separately: until each has landed
(FORMS probes it), parsing an imported text that uses it is an expected failure (strict, so it
flips when the form lands).
"""

from __future__ import annotations

import io
from pathlib import Path

import pytest
from paths import ROOT

import hybridlang
from hybridlang.cli import run
from hybridlang.errors import SpecError
from hybridlang.frontend.spaceex import import_spaceex

EXAMPLES = ROOT / "examples" / "spaceex"
HEAD = '<?xml version="1.0" encoding="UTF-8"?>\n<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">\n'
TAIL = "</sspaceex>\n"


# The new forms, each with a spec that uses it alone and the pattern that finds it in imported text.
_PROBE = (
    "system S\nvar x = 0 in [0, 1]\n{top}automaton A {{\n  initial mode M {{ jump M {jump} }}\n  {mode}mode N {{ }}\n}}\n{more}"
)
FORMS = {
    "may-jumps": (_PROBE.format(top="", jump="may when x >= 1", mode="", more=""), r"\bmay when\b"),
    "labels": (
        _PROBE.format(
            top="",
            jump="on l may when x >= 1",
            mode="",
            more="automaton B {\n  initial mode K { jump K on l may when true }\n}\n",
        ),
        r"\bjump \w+ on \w+ may\b",
    ),
    "inputs": (_PROBE.format(top="input w in [0, 1]\n", jump="may when x >= w", mode="", more=""), r"(?m)^input "),
    "any in": (_PROBE.format(top="", jump="may when x >= 1 do { x := any in [0, 1] }", mode="", more=""), r"\bany in \["),
    "initial conditions": (_PROBE.format(top="initial x <= 0.5\n", jump="may when x >= 1", mode="", more=""), r"(?m)^initial "),
    "several initial modes": (
        _PROBE.format(top="", jump="may when x >= 1", mode="initial ", more=""),
        r"(?s)\n  initial mode [^\n]*(?:(?!\n}).)*?\n  initial mode ",
    ),
}


def _lands(snippet: str) -> bool:
    try:
        hybridlang.loads(snippet)
    except SpecError:
        return False
    return True


LANDED = {form for form, (snippet, _) in FORMS.items() if _lands(snippet)}


def needs(text: str) -> list[str]:
    """The new forms an imported text uses that have not landed on main yet."""
    import re

    return [form for form, (_, pattern) in FORMS.items() if re.search(pattern, text) and form not in LANDED]


def parse_marks(text: str) -> list:
    """xfail (strict: it flips when the forms land) while the text needs forms not yet landed."""
    missing = needs(text)
    return [pytest.mark.xfail(strict=True, reason=f"the language form lands on main: {', '.join(missing)}")] if missing else []


def sx(tmp_path: Path, body: str, cfg: str | None = None, name: str = "m") -> str:
    xml = tmp_path / f"{name}.xml"
    xml.write_text(HEAD + body + TAIL, encoding="utf-8")
    cfg_path = None
    if cfg is not None:
        cfg_path = tmp_path / f"{name}.cfg"
        cfg_path.write_text(cfg, encoding="utf-8")
    return import_spaceex(xml, cfg_path)


def refused(tmp_path: Path, body: str, cfg: str | None = None, *, raw: str | None = None) -> tuple[str, int, int, str]:
    """(file name, line, column, message) of the one error of an import that must fail."""
    with pytest.raises(SpecError) as info:
        if raw is not None:
            (tmp_path / "m.xml").write_text(raw, encoding="utf-8")
            import_spaceex(tmp_path / "m.xml", None)
        else:
            sx(tmp_path, body, cfg)
    d = info.value.diagnostics[0]
    assert d.span is not None
    rendered = info.value.render()
    assert "^" in rendered and "Traceback" not in rendered
    return Path(d.span.source.name).name, d.span.line, d.span.column, d.message


def body_lines(text: str) -> list[str]:
    """The lines of the text, without the first comment and blank lines."""
    return [line for line in text.splitlines()[1:] if line.strip()]


BALL = """  <component id="ball">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="v" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="g" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <param name="c" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <location id="1" name="fall">
      <invariant>x &gt;= 0</invariant>
      <flow>x' == v &amp; v' == -g</flow>
    </location>
    <transition source="1" target="1">
      <guard>x &lt;= 0 &amp; v &lt; 0</guard>
      <assignment>v' == -c*v</assignment>
    </transition>
  </component>
"""


def test_bouncing_ball(tmp_path):
    text = sx(
        tmp_path,
        BALL,
        'system = "ball"\ninitially = "10 <= x <= 10.2 & v == 0 & g == 9.81 & 0.7 <= c <= 0.8"\ntime-horizon = 5\n',
    )
    assert body_lines(text) == [
        "system ball",
        "horizon 5",
        "const g = 9.81",
        "param c = 0.75 in [0.7, 0.8]",
        "var x = 10.1 in [10, 10.2]",
        "var v = 0",
        "automaton ball {",
        "  initial mode fall {",
        "    flow { x' = v; v' = -g }",
        "    invariant x >= 0",
        "    jump fall may when x <= 0 and v < 0 do { v := -c * v }",
        "  }",
        "}",
    ]


THERMOSTAT = """  <component id="thermo">
    <param name="T" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="u" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="off">
      <invariant>T &gt;= 18</invariant>
      <flow>T' == -0.1*T &amp; u' == 0</flow>
    </location>
    <location id="2" name="on">
      <invariant>T &lt;= 22</invariant>
      <flow>T' == 0.1*(30 - T) &amp; u' == 0</flow>
    </location>
    <transition source="1" target="2">
      <guard>T &lt;= 19</guard>
      <assignment>u := 1</assignment>
    </transition>
    <transition source="2" target="1">
      <guard>T &gt;= 21</guard>
      <assignment>u := 0 &amp; T' == T</assignment>
    </transition>
  </component>
"""


def test_thermostat_with_initial_location_and_forbidden(tmp_path):
    cfg = """# analysis options are ignored
system = thermo
initially = "T == 20 & u == 0 & loc(thermo) == off"
forbidden = "loc(thermo) == on & T > 25 | T < 15"
scenario = supp
time-horizon = 60
"""
    assert body_lines(sx(tmp_path, THERMOSTAT, cfg)) == [
        "system thermo",
        "horizon 60",
        "var T = 20",
        "var u = 0",
        "automaton thermo {",
        "  initial mode off {",
        "    flow { T' = -0.1 * T; u' = 0 }",
        "    invariant T >= 18",
        "    jump on_ may when T <= 19 do { u := 1 }",  # 'on' is a keyword (jump N on LABEL)
        "  }",
        "  mode on_ {",
        "    flow { T' = 0.1 * (30 - T); u' = 0 }",
        "    invariant T <= 22",
        "    jump off may when T >= 21 do { u := 0 }",
        "  }",
        "}",
        "property forbidden: always not (thermo.on_ and T > 25 or T < 15)",
    ]


TIMER = """  <component id="timer">
    <param name="t" type="real" local="true" d1="1" d2="1" dynamics="any" />
    <param name="clock" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="period" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <param name="tick" type="label" local="false" />
    <location id="1" name="wait">
      <invariant>t &lt;= period</invariant>
      <flow>t' == 1 &amp; clock' == 0</flow>
    </location>
    <transition source="1" target="1">
      <label>tick</label>
      <guard>t &gt;= period</guard>
      <assignment>t := 0</assignment>
    </transition>
  </component>
  <component id="counter">
    <param name="n" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="tick" type="label" local="false" />
    <location id="1" name="count">
      <flow>n' == 0</flow>
    </location>
    <transition source="1" target="1">
      <label>tick</label>
      <assignment>n := n + 1</assignment>
    </transition>
  </component>
  <component id="sys">
    <param name="n" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="k" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="go" type="label" local="false" />
    <bind component="timer" as="fast">
      <map key="clock">k</map>
      <map key="period">1</map>
      <map key="tick">go</map>
    </bind>
    <bind component="timer" as="slow">
      <map key="clock">n</map>
      <map key="period">2.5</map>
    </bind>
    <bind component="counter" as="c">
      <map key="n">n</map>
      <map key="tick">go</map>
    </bind>
  </component>
"""


def test_two_instances_of_one_template_and_a_synchronising_label(tmp_path):
    """Two binds of the timer: two automata, each with its own local t and its own constant; fast
    and c share the label go (a synchronisation); slow's tick is mapped to a label of its own,
    which synchronises nothing and is dropped."""
    body = TIMER.replace(
        '<map key="period">2.5</map>\n    </bind>', '<map key="period">2.5</map>\n      <map key="tick">go2</map>\n    </bind>'
    )
    body = body.replace(
        '<param name="go" type="label" local="false" />',
        '<param name="go" type="label" local="false" />\n    <param name="go2" type="label" local="true" />',
    )
    body = body.replace("<flow>n' == 0</flow>", "<flow></flow>")
    text = sx(tmp_path, body, 'system = sys\ninitially = "n == 0 & k == 0 & fast.t == 0 & 0 <= slow.t <= 1"\n')
    assert body_lines(text) == [
        "system sys",
        "const fast_period = 1  # fast.period",
        "const slow_period = 2.5  # slow.period",
        "var n = 0",
        "var k = 0",
        "automaton fast {",
        "  var fast_t = 0",
        "  initial mode wait {",
        "    flow { fast_t' = 1; k' = 0 }",
        "    invariant fast_t <= fast_period",
        "    jump wait on go may when fast_t >= fast_period do { fast_t := 0 }",
        "  }",
        "}",
        "automaton slow {",
        "  var slow_t = 0.5 in [0, 1]",
        "  initial mode wait {",
        "    flow { slow_t' = 1; n' = 0 }",
        "    invariant slow_t <= slow_period",
        "    jump wait may when slow_t >= slow_period do { slow_t := 0 }",
        "  }",
        "}",
        "automaton c {",
        "  initial mode count {",
        "    jump count on go may when true do { n := n + 1 }",
        "  }",
        "}",
    ]


def test_a_variable_with_flows_from_two_automata_is_refused(tmp_path):
    body = TIMER.replace(
        '<map key="period">2.5</map>\n    </bind>', '<map key="period">2.5</map>\n      <map key="tick">go</map>\n    </bind>'
    )
    file, line, column, message = refused(
        tmp_path, body, 'system = sys\ninitially = "n == 0 & k == 0 & fast.t == 0 & slow.t == 0"\n'
    )
    # slow's flow clock' == 0 gives n its flows (slow maps clock to n); c's n' == 0 is the second
    assert (file, line, column) == ("m.xml", 22, 13)
    assert "already gets its flows from automaton" in message


NETWORK = """  <component id="tank">
    <param name="h" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="q" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <param name="full" type="label" local="false" />
    <location id="1" name="fill">
      <invariant>h &lt;= 10</invariant>
      <flow>h' == q</flow>
    </location>
    <location id="2" name="drain">
      <invariant>h &gt;= 0</invariant>
      <flow>h' == -q</flow>
    </location>
    <transition source="1" target="2">
      <label>full</label>
      <guard>h &gt;= 9</guard>
    </transition>
    <transition source="2" target="1">
      <guard>h &lt;= 1</guard>
    </transition>
  </component>
  <component id="alarm">
    <param name="a" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="full" type="label" local="false" />
    <location id="1" name="quiet"><flow>a' == 0</flow></location>
    <location id="2" name="ring"><flow>a' == 1</flow></location>
    <transition source="1" target="2"><label>full</label><assignment>a := 0</assignment></transition>
  </component>
  <component id="plant">
    <param name="h1" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="h2" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="a" type="real" local="true" d1="1" d2="1" dynamics="any" />
    <param name="full" type="label" local="true" />
    <bind component="tank" as="left">
      <map key="h">h1</map>
      <map key="q">1</map>
      <map key="full">full</map>
    </bind>
    <bind component="tank" as="right">
      <map key="h">h2</map>
      <map key="q">2</map>
      <map key="full">full</map>
    </bind>
    <bind component="alarm" as="bell">
      <map key="a">a</map>
      <map key="full">full</map>
    </bind>
  </component>
  <component id="top">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="y" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <bind component="plant" as="p">
      <map key="h1">x</map>
      <map key="h2">y</map>
    </bind>
  </component>
"""


def test_network_of_two_instances_with_maps_and_a_shared_label(tmp_path):
    text = sx(
        tmp_path,
        NETWORK,
        'system = top\ninitially = "x == 0 & 1 <= y <= 2 & a == 0 & loc(p.left) == fill & loc(right) == drain & loc(bell) == quiet"\n',
    )
    assert body_lines(text) == [
        "system top",
        "const p_left_q = 1  # p.left.q",
        "const p_right_q = 2  # p.right.q",
        "var x = 0",
        "var y = 1.5 in [1, 2]",
        "var p_a = 0  # p.a",
        "automaton p_left {  # p.left",
        "  initial mode fill {",
        "    flow { x' = p_left_q }",
        "    invariant x <= 10",
        "    jump drain on p_full may when x >= 9",
        "  }",
        "  mode drain {",
        "    flow { x' = -p_left_q }",
        "    invariant x >= 0",
        "    jump fill may when x <= 1",
        "  }",
        "}",
        "automaton p_right {  # p.right",
        "  mode fill {",
        "    flow { y' = p_right_q }",
        "    invariant y <= 10",
        "    jump drain on p_full may when y >= 9",
        "  }",
        "  initial mode drain {",
        "    flow { y' = -p_right_q }",
        "    invariant y >= 0",
        "    jump fill may when y <= 1",
        "  }",
        "}",
        "automaton p_bell {  # p.bell",
        "  initial mode quiet {",
        "    flow { p_a' = 0 }",
        "    jump ring on p_full may when true do { p_a := 0 }",
        "  }",
        "  mode ring {",
        "    flow { p_a' = 1 }",
        "  }",
        "}",
    ]


DISTURBED = """  <component id="ball">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="v" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="w" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="false" />
    <param name="r" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="false" />
    <location id="1" name="air">
      <invariant>x &gt;= 0 &amp; -0.1 &lt;= w &lt;= 0.1 &amp; r &gt;= 0.5 &amp; r &lt;= 0.8</invariant>
      <flow>x' == v &amp; v' == -9.81 + w</flow>
    </location>
    <transition source="1" target="1">
      <guard>x &lt;= 0</guard>
      <assignment>v := -r*v</assignment>
    </transition>
  </component>
"""


def test_disturbance_input_and_an_input_in_a_reset(tmp_path):
    # a bound on an input in initially (its value at time 0) is left out: an input is a function of time
    text = sx(tmp_path, DISTURBED, 'system = ball\ninitially = "x == 1 & v == 0 & 0 <= w <= 0.1"\n')
    lines = body_lines(text)
    # r is read only by the assignment, where it is an 'any': no input of the spec
    assert "input w in [-0.1, 0.1]" in lines and not any(line.startswith("input r") for line in lines)
    assert "    flow { x' = v; v' = -9.81 + w }" in lines
    assert "    invariant x >= 0" in lines and not any("invariant" in line and "w" in line for line in lines)
    assert "    jump air may when x <= 0 do { v := -(any in [0.5, 0.8]) * v }" in lines


def test_nondeterministic_reset_from_bounds(tmp_path):
    body = BALL.replace(
        "<assignment>v' == -c*v</assignment>",
        "<assignment>v' &gt;= -c*v - 0.1 &amp; v' &lt;= -c*v &amp; x' == x &amp; x := 0</assignment>",
    )
    text = sx(tmp_path, body, 'system = ball\ninitially = "x == 1 & v == 0 & g == 1 & c == 0.5"\n')
    # the bounds read the state: the range is lo + (any in [0, 1]) * (hi - lo), enabled where lo <= hi
    assert (
        "    jump fall may when x <= 0 and v < 0 and -c * v - 0.1 <= -c * v "
        "do { v := -c * v - 0.1 + (any in [0, 1]) * (-c * v - (-c * v - 0.1)); x := 0 }"
    ) in body_lines(text)
    body = BALL.replace("<assignment>v' == -c*v</assignment>", "<assignment>v' &gt;= -c - 0.1 &amp; v' &lt;= 2*c</assignment>")
    text = sx(tmp_path, body, 'system = ball\ninitially = "x == 1 & v == 0 & g == 1 & c == 0.5"\n')
    assert "    jump fall may when x <= 0 and v < 0 do { v := any in [-c - 0.1, 2 * c] }" in body_lines(text)


def test_non_box_initially_becomes_initial_conditions(tmp_path):
    body = """  <component id="s">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="y" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="a"><flow>x' == -y &amp; y' == x</flow></location>
  </component>
"""
    text = sx(tmp_path, body, 'system = s\ninitially = "0 <= x <= 1 & 0 <= y & y <= 1 & x + y <= 0.5 & x^2 >= y"\n')
    lines = body_lines(text)
    assert "initial x + y <= 0.5" in lines and "initial x^2 >= y" in lines
    # the nominal point lies in the box and satisfies the conditions (the middle, 0.5, does not)
    x = next(line for line in lines if line.startswith("var x"))
    y = next(line for line in lines if line.startswith("var y"))
    # the boxes, tightened by x + y <= 0.5 (with x, y >= 0) and y <= x^2 <= 0.25, still hold the set
    assert x.endswith("in [0, 0.5]") and y.endswith("in [0, 0.25]")
    nx, ny = float(x.split()[3]), float(y.split()[3])
    assert nx + ny <= 0.5 and nx**2 >= ny


def test_an_urgent_location_has_invariant_false_and_needs_no_flows(tmp_path):
    body = THERMOSTAT.replace("<flow>T' == 0.1*(30 - T) &amp; u' == 0</flow>", "<flow>false</flow>").replace(
        "<invariant>T &lt;= 22</invariant>", ""
    )
    lines = body_lines(sx(tmp_path, body, 'system = thermo\ninitially = "T == 20 & u == 0 & loc(thermo) == off"\n'))
    at = lines.index("  mode on_ {")
    assert lines[at : at + 4] == ["  mode on_ {", "    invariant false", "    jump off may when T >= 21 do { u := 0 }", "  }"]


def test_initially_whose_conditions_no_grid_point_meets_is_refused(tmp_path):
    body = """  <component id="s">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="a"><flow>x' == 1</flow></location>
  </component>
"""
    file, line, column, message = refused(tmp_path, body, 'system = s\ninitially = "0 <= x <= 1 & x^2 == 0.3"\n')
    assert (file, line, column) == ("m.cfg", 2, 14) and "nominal start" in message


def test_expressions_keep_their_meaning(tmp_path):
    body = BALL.replace("v' == -g", "v' == -x^2 + (x - 1)^-2 / (2*v) - (-v)^3 + sin(x)*exp(-v) - sqrt(x) + log(2) - cos(tan(v))")
    text = sx(tmp_path, body, 'system = ball\ninitially = "x == 1 & v == 1 & g == 1 & c == 1"\n')
    assert "v' = -x^2 + (x - 1)^-2 / (2 * v) - (-v)^3 + sin(x) * exp(-v) - sqrt(x) + log(2) - cos(tan(v))" in text


def test_names_that_are_hybridlang_keywords_are_renamed(tmp_path):
    body = BALL.replace('name="v"', 'name="mode"').replace("v' == -g", "mode' == -g").replace("x' == v", "x' == mode")
    body = body.replace("v &lt; 0", "mode &lt; 0").replace("-c*v", "-c*mode").replace("v' ==", "mode' ==")
    text = sx(tmp_path, body, 'system = ball\ninitially = "x == 1 & mode == 0 & g == 1 & c == 1"\n')
    assert "var mode_ = 0" in text and "flow { x' = mode_; mode_' = -g }" in text


# ---- the public models

PUBLIC = {
    "bball": [
        "jump always_ may when x <= ball_eps and v < 0 do { v := -ball_c * v }",
        "var x = 10.1 in [10, 10.2]",
        "horizon 40",
    ],
    "bball_nondet_revised": [
        "input w1 in [-0.05, 0.05]",
        "v := -ball_c * v + (any in [-0.1, 0.1])",
        "flow { x' = v; v' = -ball_g + w1 }",
    ],
    "bball_timed": ["automaton timer {", "flow { t' = 1 }", "const ball_eps = 0.1  # ball.eps"],
    "circle": ["  initial mode p {", "  initial mode n {", "jump n may when y <= 0"],
    "filtered_oscillator": [
        "automaton osc_osci {  # osc.osci",
        "  var osc_osci_y = 0 in [-0.1, 0.1]",
        "flow { z' = f4_c * z - f4_c * f4_x3 }",
        "const f4_c = -5  # f4.c",
    ],
    "motor": ["input u1 in [0.16, 0.3]", "input u2 in [0.2, 0.4]", "var x1 = 0.00225 in [0.002, 0.0025]", "var t = 0"],
    "van_der_pol_fourth_quadrant": [
        "property forbidden: always not (x^2 + y^2 > 10)",
        "flow { x' = y; y' = -x + (1 - x^2) * y }",
    ],
    "lotka_volterra_fourth_quadrant": ["property forbidden: always not (y < 0)"],
}


def public(name: str) -> str:
    folder = EXAMPLES / name
    xml = next(p for p in folder.glob("*.xml"))
    return import_spaceex(xml, xml.with_suffix(".cfg"))


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_public_models_import(name):
    text = public(name)
    for line in PUBLIC[name]:
        assert line in text, (line, text)


# the models without jumps or inputs use only today's language; the others need the new forms
TODAY = ["lotka_volterra_fourth_quadrant", "van_der_pol_fourth_quadrant"]


@pytest.mark.parametrize("name", TODAY)
def test_public_models_without_jumps_parse_and_simulate(name):
    model = hybridlang.loads(public(name))
    run = model.simulate(options=hybridlang.SimOptions(until=1))
    assert set(run.values) == {"x", "y"}
    if name == "van_der_pol_fourth_quadrant":  # x' = y = 1 at x = 0: the run leaves x <= 0 at once
        assert run.status.value == "invariant" and run.time < 1e-9
    else:
        assert run.ok


@pytest.mark.parametrize("name", [pytest.param(n, marks=parse_marks(public(n))) for n in sorted(set(PUBLIC) - set(TODAY))])
def test_public_models_parse_in_hybridlang(name):
    hybridlang.loads(public(name))


def test_the_probes_need_what_they_probe():
    for form, (snippet, _) in FORMS.items():
        assert form in needs(snippet) or form in LANDED, form


@pytest.mark.parametrize("until, bounces", [(3, 0), (5, 1)])
def test_imported_ball_simulates_and_bounces(until, bounces):
    """The guard x <= 0 and the invariant x >= 0 leave the may-jump one instant, x = 0: the ball
    bounces where the closed form says, t = sqrt(2 * 10.1)."""
    import math

    model = hybridlang.loads(public("bball"))
    run = model.simulate(options=hybridlang.SimOptions(until=until, may="earliest"))
    assert run.ok and run.values["x"] >= -1e-9
    assert [e.time for e in run.events] == pytest.approx([math.sqrt(2 * 10.1)] * bounces, rel=1e-6)


def test_the_public_models_once_refused_import():
    """hamiltonian_system_1's initially is a disk and bounds no variable: the box around it holds
    the disk (x in -2/3 +- sqrt(1/24), y in +- sqrt(1/24)), cut by the disk itself; bball_nondet's
    disturbances (controlled, no flow, bounded by the invariant) are an input and an 'any in'."""
    import math

    lines = body_lines(public("hamiltonian_system_1"))
    assert "initial (2 / 3 + x)^2 + y^2 <= 1 / 24" in lines
    r = math.sqrt(1 / 24)
    for name, centre in (("x", -2 / 3), ("y", 0.0)):
        line = next(line for line in lines if line.startswith(f"var {name} "))
        low, high = (float(v) for v in line.split(" in [")[1].rstrip("]").split(", "))
        assert centre - r - 1e-3 < low <= centre - r and centre + r <= high < centre + r + 1e-3
    assert "input w1 in [-0.05, 0.05]" in body_lines(public("bball_nondet_original"))


# ---- refusals, located


def test_doctype_and_entities_are_refused(tmp_path):
    raw = '<?xml version="1.0"?>\n<!DOCTYPE lol [<!ENTITY a "aaaa">]>\n<sspaceex>&a;</sspaceex>\n'
    assert refused(tmp_path, "", raw=raw)[:3] == ("m.xml", 2, 1)
    raw = '<?xml version="1.0"?>\n<!DOCTYPE x SYSTEM "http://example.invalid/x.dtd">\n<sspaceex/>\n'
    _, line, _, message = refused(tmp_path, "", raw=raw)
    assert line == 2 and "DOCTYPE" in message


def test_malformed_xml_is_located(tmp_path):
    raw = HEAD + '  <component id="a">\n    <param name="x" type="real">\n  </component>\n' + TAIL
    file, line, column, message = refused(tmp_path, "", raw=raw)
    assert (file, line, column) == ("m.xml", 5, 5) and "not well-formed" in message


def test_conjunctions_written_twice_and_loc_without_argument(tmp_path):
    """&& and || are read as & and | (HyST's SpaceEx files write them); loc() is the one automaton."""
    body = BALL.replace("x &lt;= 0 &amp; v &lt; 0", "x &lt;= 0 &amp;&amp; v &lt; 0")
    text = sx(
        tmp_path,
        body,
        'system = ball\ninitially = "x == 1 && v == 0 & g == 1 & c == 1 & loc() == fall"\nforbidden = "x > 5 || v > 20"\n',
    )
    assert "may when x <= 0 and v < 0" in text and "always not (x > 5 or v > 20)" in text


def test_the_text_of_child_elements_and_comments_is_not_the_elements(tmp_path):
    body = BALL.replace("<flow>x' == v", "<flow><!-- the ball -->x' == v<note>not text</note><![CDATA[ & x >= -1]]>")
    with pytest.raises(SpecError) as info:  # x >= -1 is not a flow: the CDATA was read, the note was not
        sx(tmp_path, body, 'system = ball\ninitially = "x == 1 & v == 0 & g == 1 & c == 1"\n')
    assert info.value.diagnostics[0].span.text == "x >= -1"


def test_standard_entities_and_character_references_are_read(tmp_path):
    body = BALL.replace("x &gt;= 0", "x &#62;= 0 &#x26; x &lt;= 100").replace("<guard>", "<guard><![CDATA[x <= 0 & ]]>")
    text = sx(tmp_path, body, 'system = ball\ninitially = "x == 1 & v == 0 & g == 1 & c == 1"\n')
    assert "invariant x >= 0\n    invariant x <= 100" in text
    assert "may when x <= 0 and x <= 0 and v < 0" in text


@pytest.mark.parametrize(
    "old, new, line, column, phrase",
    [
        # a differential inclusion is not a flow: the caret is under the constraint
        ("<flow>x' == v &amp; v' == -g</flow>", "<flow>x' == v &amp; v' &gt;= -g</flow>", 10, 27, "flow constraint"),
        # '|' in a guard
        ("x &lt;= 0 &amp; v &lt; 0", "x &lt;= 0 | v &lt; 0", 13, 14, "disjunction"),
        # an unknown function
        ("v' == -g", "v' == -abs(g)", 10, 34, "unknown function"),
        # an unknown name
        ("v' == -g", "v' == -gg", 10, 34, "'gg' is not a parameter"),
        # a reset bounded on one side only
        ("<assignment>v' == -c*v</assignment>", "<assignment>v' &gt;= 0</assignment>", 14, 19, "one side only"),
        # a reset to an empty range
        ("<assignment>v' == -c*v</assignment>", "<assignment>v' &gt;= 1 &amp; v' &lt;= 0</assignment>", 14, 19, "empty range"),
        # an expression that does not parse: where it stops
        ("<guard>x &lt;= 0 &amp; v &lt; 0</guard>", "<guard>x &lt;= 0 &amp; v != 0</guard>", 13, 32, "no '!='"),
        # a transition to no location
        ('<transition source="1" target="1">', '<transition source="1" target="7">', 12, 36, "no location has id '7'"),
        # a parameter kind hybridlang has no place for
        (
            'name="c" type="real" local="false" d1="1" d2="1" dynamics="const"',
            'name="c" type="real" local="false" d1="1" d2="1" dynamics="explicit"',
            7,
            71,
            "dynamics='explicit'",
        ),
    ],
)
def test_refused_constructs_are_located(tmp_path, old, new, line, column, phrase):
    assert old in BALL
    cfg = 'system = ball\ninitially = "x == 1 & v == 0 & g == 1 & c == 1"\n'
    file, got_line, got_column, message = refused(tmp_path, BALL.replace(old, new), cfg)
    assert (file, got_line, got_column) == ("m.xml", line, column), message
    assert phrase in message


def test_a_location_without_the_flow_of_a_variable_is_refused(tmp_path):
    file, line, column, message = refused(
        tmp_path,
        THERMOSTAT.replace("<flow>T' == 0.1*(30 - T) &amp; u' == 0</flow>", "<flow>T' == 0.1*(30 - T)</flow>"),
        'system = thermo\ninitially = "T == 20 & u == 0"\n',
    )
    assert (file, line, column) == ("m.xml", 12, 7) and "gives no flow for 'u'" in message


def test_an_input_twice_in_one_assignment_is_refused(tmp_path):
    body = DISTURBED.replace("<assignment>v := -r*v</assignment>", "<assignment>v := -r*v &amp; x := r</assignment>")
    file, line, column, message = refused(tmp_path, body, 'system = ball\ninitially = "x == 1 & v == 0"\n')
    assert (file, line, column) == ("m.xml", 14, 40) and "stands twice" in message


def test_an_input_in_a_guard_or_in_the_cfg_is_refused(tmp_path):
    body = DISTURBED.replace("<guard>x &lt;= 0</guard>", "<guard>x &lt;= w</guard>")
    assert refused(tmp_path, body, 'system = ball\ninitially = "x == 1 & v == 0"\n')[1:3] == (13, 22)
    file, line, column, message = refused(
        tmp_path, DISTURBED, 'system = ball\ninitially = "x == 1 & v == 0"\nforbidden = "w > 0"\n'
    )
    assert (file, line, column) == ("m.cfg", 3, 14) and "input" in message
    file, line, column, message = refused(tmp_path, DISTURBED, 'system = ball\ninitially = "x == 1 & v == 0 & x + w <= 2"\n')
    assert (file, line, column) == ("m.cfg", 2, 36) and "input" in message


def test_cfg_errors_are_located(tmp_path):
    assert refused(tmp_path, BALL, 'system = "nope"\n')[:3] == ("m.cfg", 1, 11)
    file, line, column, message = refused(
        tmp_path, BALL, 'system = ball\ninitially = "x == 1 &\n  v == 0 & g == 1 & c == 1 & loc(ball) == up"\n'
    )
    assert (file, line, column) == ("m.cfg", 3, 43) and "no location 'up'" in message
    assert refused(tmp_path, BALL, 'system = ball\ninitially = "x == 1 & v == 0 & g == 1"\n')[3].startswith(
        "constant 'c' has no value"
    )
    assert refused(tmp_path, BALL, "system ball\n")[:3] == ("m.cfg", 1, 1)


def test_ambiguous_short_names_in_the_cfg_are_refused(tmp_path):
    body = TIMER.replace(
        '<map key="period">2.5</map>\n    </bind>', '<map key="period">2.5</map>\n      <map key="tick">go</map>\n    </bind>'
    )
    file, line, column, message = refused(tmp_path, body, 'system = sys\ninitially = "t == 0"\n')
    assert (file, line, column) == ("m.cfg", 2, 14) and "ambiguous" in message and "fast.t" in message


def test_an_unused_label_in_an_alphabet_that_blocks_another_automaton_is_refused(tmp_path):
    body = NETWORK.replace('<transition source="1" target="2"><label>full</label>', '<transition source="1" target="2">')
    file, line, column, message = refused(tmp_path, body, 'system = top\ninitially = "x == 0 & y == 0 & a == 0"\n')
    assert (file, line) == ("m.xml", 25) and "blocks" in message


# ---- the command line


def cli(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = run(list(args), out, err)
    return code, out.getvalue(), err.getvalue()


def test_cli_writes_the_spec_whole(tmp_path):
    xml = EXAMPLES / "bball" / "bball.xml"
    out = tmp_path / "ball.ha"
    code, stdout, stderr = cli("import", str(xml), "--cfg", str(xml.with_suffix(".cfg")), "-o", str(out))
    assert code == 0 and stdout == f"wrote {out}\n" and stderr == ""
    assert out.read_text(encoding="utf-8") == public("bball")
    code, _, stderr = cli("import", str(xml), "--cfg", str(xml.with_suffix(".cfg")), "-o", str(out))
    assert code == 2 and "exists; give --force" in stderr
    assert cli("import", str(xml), "--cfg", str(xml.with_suffix(".cfg")), "-o", str(out), "--force")[0] == 0
    code, _, stderr = cli("import", str(xml), "-o", str(tmp_path / "ball.txt"))
    assert code == 2 and "takes a .ha file" in stderr


def test_cli_reports_a_located_error_and_writes_nothing(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text(HEAD + BALL.replace("v' == -g", "v' == -g +") + TAIL, encoding="utf-8")
    out = tmp_path / "bad.ha"
    code, stdout, stderr = cli("import", str(bad), "-o", str(out))
    assert code == 2 and stdout == "" and not out.exists()
    assert stderr.startswith(f"{bad}:10:") and "^" in stderr and "Traceback" not in stderr


def test_cli_prints_to_standard_output(tmp_path):
    xml = EXAMPLES / "circle" / "circle.xml"
    code, stdout, _ = cli("import", str(xml), "--cfg", str(xml.with_suffix(".cfg")))
    assert code == 0 and stdout == public("circle")


def test_hostile_numbers_and_sizes_give_errors_not_tracebacks(tmp_path):
    cfg = 'system = ball\ninitially = "x == 1 & v == 0 & g == 1 & c == 1"\n'
    file, line, column, message = refused(tmp_path, BALL.replace("v' == -g", "v' == -1e999999999"), cfg)
    assert (file, line, column) == ("m.xml", 10, 34) and "out of range" in message
    long_sum = " + ".join(["x"] * 5000)
    with pytest.raises(SpecError) as info:
        sx(tmp_path, BALL.replace("v' == -g", f"v' == {long_sum}"), cfg)
    assert "too long" in info.value.diagnostics[0].message
    deep = "(" * 500 + "x" + ")" * 500
    assert "nested too deeply" in refused(tmp_path, BALL.replace("v' == -g", f"v' == {deep}"), cfg)[3]


def test_an_input_with_an_empty_range_is_refused(tmp_path):
    body = DISTURBED.replace("r &gt;= 0.5 &amp; r &lt;= 0.8", "r &gt;= 0.9 &amp; r &lt;= 0.8")
    file, line, column, message = refused(tmp_path, body, 'system = ball\ninitially = "x == 1 & v == 0"\n')
    assert (file, line, column) == ("m.xml", 8, 5) and "empty range [0.9, 0.8]" in message


def test_an_input_bounded_in_only_some_locations_is_refused(tmp_path):
    body = THERMOSTAT.replace(
        '<param name="u" type="real" local="false" d1="1" d2="1" dynamics="any" />',
        '<param name="u" type="real" local="false" d1="1" d2="1" dynamics="any" />\n    <param name="w" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="false" />',
    )
    body = body.replace("<invariant>T &gt;= 18</invariant>", "<invariant>T &gt;= 18 &amp; 0 &lt;= w &lt;= 1</invariant>").replace(
        "-0.1*T", "-0.1*T + w"
    )
    file, line, column, message = refused(tmp_path, body, 'system = thermo\ninitially = "T == 20 & u == 0"\n')
    assert (file, line, column) == ("m.xml", 7, 5) and "not in every location" in message


def in_todays_language(text: str) -> str:
    """The imported text with the new forms rewritten into today's language (an input as a
    parameter, a may-jump as an urgent one, a chosen value as its lower bound, one initial mode
    per automaton, no initial conditions), so that everything else in it (names, ownership,
    expressions, modes) is checked by hybridlang's compiler before the forms land."""
    import re

    out = []
    first_initial = True
    for line in text.splitlines():
        if line.startswith("initial "):
            continue
        line = re.sub(r"^input (\w+) in \[([^,]+), ([^\]]+)\]", r"param \1 = \2 in [\2, \3]", line)
        line = re.sub(r" on \w+ may when | may when ", " when ", line)
        line = re.sub(r"\(?any in \[([^,\]]+), [^\]]+\]\)?", r"(\1)", line)
        if line.startswith("automaton "):
            first_initial = True
        if line.startswith("  initial mode "):
            if not first_initial:
                line = line.replace("initial mode", "mode", 1)
            first_initial = False
        out.append(line)
    return "\n".join(out) + "\n"


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_the_rest_of_each_public_import_compiles_today(name):
    hybridlang.loads(in_todays_language(public(name)))


def test_the_rest_of_the_hand_written_imports_compiles_today(tmp_path):
    cases = [
        (BALL, 'system = ball\ninitially = "10 <= x <= 10.2 & v == 0 & g == 9.81 & 0.7 <= c <= 0.8"\n'),
        (
            THERMOSTAT,
            'system = thermo\ninitially = "T == 20 & u == 0 & loc(thermo) == off"\nforbidden = "loc(thermo) == on & T > 25"\n',
        ),
        (NETWORK, 'system = top\ninitially = "x == 0 & 1 <= y <= 2 & a == 0"\n'),
        (DISTURBED, 'system = ball\ninitially = "x == 1 & v == 0"\n'),
    ]
    for n, (body, cfg) in enumerate(cases):
        hybridlang.loads(in_todays_language(sx(tmp_path, body, cfg, name=f"m{n}")))


@pytest.mark.parametrize("encoding", ["iso-8859-1", "UTF-8"])
def test_positions_count_characters_in_either_encoding(tmp_path, encoding):
    text = (
        f'<?xml version="1.0" encoding="{encoding}"?>\n<sspaceex>\n  <component id="a"><param name="x" type="real"/>\n'
        '    <location id="1" name="l"><note>\u00e9t\u00e9</note><flow>x\' == y</flow></location>\n  </component>\n</sspaceex>\n'
    )
    (tmp_path / "m.xml").write_bytes(text.encode("latin-1" if encoding != "UTF-8" else "utf-8"))
    with pytest.raises(SpecError) as info:
        import_spaceex(tmp_path / "m.xml")
    d = info.value.diagnostics[0]
    assert (d.span.line, d.span.column, d.span.text) == (4, 59, "y")


def test_without_a_cfg_the_system_is_the_component_no_other_binds(tmp_path):
    # the ball needs its constants and initial values from a .cfg: the error says which
    message = refused(tmp_path, BALL)[3]
    assert message.startswith("constant 'g' has no value")
    body = NETWORK + BALL
    file, line, column, message = refused(tmp_path, body)
    assert (file, line, column) == ("m.xml", 2, 1) and "top, ball" in message


def test_the_help_names_the_command(capsys):
    code, _, _ = cli("import", "--help")  # argparse prints the help itself
    assert code == 0 and "--cfg" in capsys.readouterr().out


def test_the_imported_ball_bounces_when_the_closed_form_says():
    """SpaceEx's ball must jump when it reaches x = 0 (the invariant x >= 0 forces the may-jump),
    which is where an urgent jump is taken: the imported ball, run with urgent jumps, bounces at
    t = sqrt(2 * 10.1 / g) from x = 10.1 with v := -0.75 v."""
    import math

    model = hybridlang.loads(in_todays_language(public("bball")))
    run = model.simulate(options=hybridlang.SimOptions(until=5))
    first = math.sqrt(2 * 10.1)
    assert [e.time for e in run.events] == pytest.approx([first], rel=1e-9)
    assert run.values["v"] == pytest.approx(0.75 * first - (5 - first), rel=1e-9)


def _mutations(count: int, seed: int):
    """The public models (or their .cfg) with a character or a short piece removed or inserted."""
    import random

    rng = random.Random(seed)
    pieces = list("<>&;'\"=/ -+*^()[]|!x0123456789.e\n") + ["&amp;", "&lt;", "loc(", 'controlled="false"', 'local="true"']
    files = [
        (p.read_text(encoding="latin-1"), p.with_suffix(".cfg").read_text(encoding="utf-8"))
        for p in sorted(EXAMPLES.glob("*/*.xml"))
    ]
    for _ in range(count):
        xml, cfg = rng.choice(files)
        in_xml = rng.random() < 0.7
        text = xml if in_xml else cfg
        for _ in range(rng.randint(1, 3)):
            k = rng.randrange(len(text) + 1)
            text = text[:k] + text[k + rng.randint(1, 3) :] if rng.random() < 0.5 else text[:k] + rng.choice(pieces) + text[k:]
        yield (text, cfg) if in_xml else (xml, text)


def _import_or_locate(xml: str, cfg: str) -> None:
    """A mutated model gives a located error, or text that hybridlang compiles."""
    from hybridlang.frontend.spaceex import import_text
    from hybridlang.frontend.spaceex.cfg import read_cfg

    try:
        text = import_text(xml, "m.xml", read_cfg(cfg, "m.cfg"))
    except SpecError as exc:
        assert exc.diagnostics and all(d.span is not None for d in exc.diagnostics), exc.render()
        exc.render()
        return
    hybridlang.loads(in_todays_language(text))


def test_mutated_public_models_give_located_errors_or_specs_that_compile():
    for xml, cfg in _mutations(300, seed=0):
        _import_or_locate(xml, cfg)


@pytest.mark.fuzz
def test_mutated_public_models_at_length():
    for xml, cfg in _mutations(30000, seed=1):
        _import_or_locate(xml, cfg)


def _text(body: str, cfg: str) -> str:
    from hybridlang.frontend.spaceex import import_text
    from hybridlang.frontend.spaceex.cfg import read_cfg

    return import_text(HEAD + body + TAIL, "m.xml", read_cfg(cfg, "m.cfg"))


HANDWRITTEN = {
    "ball": (BALL, 'system = ball\ninitially = "10 <= x <= 10.2 & v == 0 & g == 9.81 & 0.7 <= c <= 0.8"\n'),
    "thermostat": (
        THERMOSTAT,
        'system = thermo\ninitially = "T == 20 & u == 0 & loc(thermo) == off"\nforbidden = "loc(thermo) == on & T > 25"\n',
    ),
    "network": (
        NETWORK,
        'system = top\ninitially = "x == 0 & 1 <= y <= 2 & a == 0 & loc(p.left) == fill & loc(right) == drain & loc(bell) == quiet"\n',
    ),
    "disturbance": (DISTURBED, 'system = ball\ninitially = "x == 1 & v == 0"\n'),
    "nondeterministic reset": (
        BALL.replace("<assignment>v' == -c*v</assignment>", "<assignment>v' &gt;= -c*v - 0.1 &amp; v' &lt;= -c*v</assignment>"),
        'system = ball\ninitially = "x == 1 & v == 0 & g == 1 & c == 0.5"\n',
    ),
    "non-box initially": (
        BALL,
        'system = ball\ninitially = "0 <= x <= 1 & 0 <= v <= 1 & x + v <= 0.5 & g == 1 & c == 0.5"\n',
    ),
}


@pytest.mark.parametrize("name", [pytest.param(n, marks=parse_marks(_text(*HANDWRITTEN[n]))) for n in HANDWRITTEN])
def test_hand_written_imports_parse_in_hybridlang(name):
    hybridlang.loads(_text(*HANDWRITTEN[name]))


@pytest.mark.parametrize(
    "spec", ["docs/examples/thermostat.ha", "docs/examples/tank.ha", "docs/examples/ball.ha", "specs/parking_ideal.ha"]
)
def test_a_spec_exported_to_spaceex_and_imported_back_runs_the_same(tmp_path, spec):
    """hybridlang export (written on another branch, from hybridlang's semantics) and this import
    (written from SpaceEx's) meet in the middle: the round trip parses and its run, may-jumps taken
    at their first instant, jumps at the original's instants and ends in its final state."""
    from hybridlang.frontend.spaceex import import_text
    from hybridlang.frontend.spaceex.cfg import read_cfg
    from hybridlang.output.export import export

    original = hybridlang.load(ROOT / spec)
    exported = export(original.system, "spaceex")
    back = hybridlang.loads(import_text(exported.model, "m.xml", read_cfg(exported.config or "", "m.cfg")))
    until = 8.0
    a = original.simulate(options=hybridlang.SimOptions(until=until))
    b = back.simulate(options=hybridlang.SimOptions(until=until, may="earliest"))
    # the export may be one product automaton (where a guard reads another automaton's mode): its
    # jump joins the jumps of one instant, so the instants are compared, not the automata
    instants = sorted({round(e.time, 9) for e in a.events})
    assert sorted({round(e.time, 9) for e in b.events}) == pytest.approx(instants, rel=1e-6, abs=1e-8)
    for name, value in a.values.items():
        assert b.values[name] == pytest.approx(value, rel=1e-6, abs=1e-9), name


def test_the_imported_disturbed_ball_simulates_with_its_inputs_at_their_midpoints():
    """bball_nondet_revised: w1 in the flow and w2 in the reset (any in [-0.1, 0.1]) are 0 at
    their midpoints, which simulate takes by default: the run is the plain ball's closed form."""
    import math

    model = hybridlang.loads(public("bball_nondet_revised"))
    run = model.simulate(options=hybridlang.SimOptions(until=5, may="earliest"))
    first = math.sqrt(2 * 10.1)
    assert [e.time for e in run.events] == pytest.approx([first], rel=1e-6)
    assert run.values["v"] == pytest.approx(0.75 * first - (5 - first), rel=1e-6)


def test_initially_with_alternatives_of_locations(tmp_path):
    """`loc(A)==l1 & S | loc(A)==l2 & S` is several initial modes over one set; alternatives that
    differ in their sets too tie each set to its locations (initial conditions that test modes)."""
    both = 'system = thermo\ninitially = "loc(thermo)==off & T == 20 & u == 0 | u == 0 & T == 20 & loc(thermo)==on"\n'
    lines = body_lines(sx(tmp_path, THERMOSTAT, both))
    assert "  initial mode off {" in lines and "  initial mode on_ {" in lines and "var T = 20" in lines
    differ = 'system = thermo\ninitially = "loc(thermo)==off & T == 20 & u == 0 | loc(thermo)==on & T == 21 & u == 0"\n'
    lines = body_lines(sx(tmp_path, THERMOSTAT, differ))
    assert "initial thermo.off and T == 20 and u == 0 or thermo.on_ and T == 21 and u == 0" in lines
    assert "var T = 20 in [20, 21]" in lines and "  initial mode on_ {" in lines


# The idioms of SpaceEx models as others write them (CORA's converter's models, read by this
# importer: 0 of 45 imported before, every one past its parse now, most stopping at the missing
# initial set, which the command line gives as SpaceEx's does): '=' for '==' in flows and for
# ':=' in assignments, x' := e, a label no <param> declares, a component id with '-', input
# bounds by constants that a bind maps to numbers.
LENIENT = """  <component id="plant-1">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="t" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="u" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="false" />
    <param name="lo" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <param name="hi" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <location id="1" name="run">
      <invariant>t &lt;= 1 &amp; lo &lt;= u &lt;= hi</invariant>
      <flow>x' = u &amp; t' = 1</flow>
    </location>
    <transition source="1" target="1">
      <label>tick</label>
      <guard>t &gt;= 1</guard>
      <assignment>t = 0 &amp; x' := x / 2</assignment>
      <middlepoint x="1.0" y="2.0" />
    </transition>
  </component>
  <component id="sys-top">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="t" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="u" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="false" />
    <bind component="plant-1" as="p">
      <map key="x">x</map>
      <map key="t">t</map>
      <map key="u">u</map>
      <map key="lo">-0.5</map>
      <map key="hi">1</map>
    </bind>
  </component>
"""


def test_the_idioms_of_others_models(tmp_path):
    xml = tmp_path / "lenient.xml"
    xml.write_text(HEAD + LENIENT + TAIL, encoding="utf-8")
    code, stdout, stderr = cli(
        "import", str(xml), "--initially", "x == 1 & t == 0", "--forbidden", "x >= 3", "--time-horizon", "2.5"
    )
    assert code == 0, stderr
    lines = body_lines(stdout)
    assert lines[:2] == ["system sys_top", "horizon 2.5"] and "input u in [-0.5, 1]" in lines
    assert "    flow { x' = u; t' = 1 }" in lines
    assert "    jump run may when t >= 1 do { t := 0; x := x / 2 }" in lines  # tick: local, no partner
    assert "property forbidden: always not (x >= 3)" in lines
    # the run: x' = 1/4 (u at its midpoint) with x halved at t = 1 and 2: 1.25 / 2 = 0.625, + 0.25, / 2, + 0.125
    run = hybridlang.loads(stdout).simulate(until=2.5, may="latest")
    assert run.values["x"] == pytest.approx(((1.25 / 2) + 0.25) / 2 + 0.125, rel=1e-9)


def test_the_command_line_gives_the_cfg_keys_located_in_their_options(tmp_path):
    xml = tmp_path / "lenient.xml"
    xml.write_text(HEAD + LENIENT + TAIL, encoding="utf-8")
    code, _, stderr = cli("import", str(xml), "--initially", "x == 1 & q == 0")
    assert code == 2 and stderr.startswith("--initially:1:10:") and "'q'" in stderr and "^" in stderr
    code, _, stderr = cli("import", str(xml), "--initially", "x == 1 & t == 0", "--system", "plant")
    assert code == 2 and "--system:1:1:" in stderr and "no component 'plant'" in stderr
    cfg = tmp_path / "lenient.cfg"
    cfg.write_text('system = "sys-top"\ninitially = "x == 2 & t == 0"\n', encoding="utf-8")
    code, stdout, _ = cli("import", str(xml), "--cfg", str(cfg), "--initially", "x == 1 & t == 0")
    assert code == 0 and "var x = 1" in body_lines(stdout)  # the option in place of the .cfg's key
