"""SpaceEx import: the forms the survey of others' models found missing (verification/spaceex/
SURVEY.md). Each small SX model here is written for this test, in the style of the public ones,
with a closed-form truth; each is also exported back to SpaceEx and imported again, and the
verdicts (and the runs from one start) must stay.

- ``initially`` as a union of boxes (one location): the hull box cut by the disjunction, exactly;
- ``initially`` as alternatives that differ in locations and sets: each set tied to its locations;
- ``initially`` that bounds no variable directly (a disk): a box around it, cut by the disk;
- a controlled variable with no flow and no assignment, bounded by every invariant: it changes
  freely in SpaceEx, a disturbance: imported as an input;
- a variable a network declares uncontrolled but a component below it controls: a variable;
- an input bounded differently by location: scaled per location from an input in [0, 1].
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest

import hybridlang
from hybridlang.errors import SpecError
from hybridlang.frontend.spaceex import import_spaceex, import_text
from hybridlang.frontend.spaceex.cfg import read_cfg
from hybridlang.output.export import export

HEAD = '<?xml version="1.0" encoding="UTF-8"?>\n<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">\n'
TAIL = "</sspaceex>\n"


def param(name: str, extra: str = "") -> str:
    return f'    <param name="{name}" type="real" local="false" d1="1" d2="1" dynamics="any"{extra} />\n'


def imported(tmp_path: Path, body: str, cfg: str) -> str:
    (tmp_path / "m.xml").write_text(HEAD + body + TAIL, encoding="utf-8")
    (tmp_path / "m.cfg").write_text(cfg, encoding="utf-8")
    return import_spaceex(tmp_path / "m.xml", tmp_path / "m.cfg")


def round_trip(text: str) -> str:
    exported = export(hybridlang.loads(text).system, "spaceex")
    return import_text(exported.model, "back.xml", read_cfg(exported.config or "", "back.cfg"))


def verdicts(text: str, properties: dict[str, str], method: str = "auto") -> dict[str, str]:
    model = hybridlang.loads(text + "\n" + "\n".join(f"property {n}: {p}" for n, p in properties.items()) + "\n")
    return {r.name: r.verdict.value for r in model.check(method=method, timeout=60, seed=1)}


def lines(text: str) -> list[str]:
    return [line.split("  #")[0].rstrip() for line in text.splitlines()]


# ---- initially as a union of boxes

UNION = (
    '  <component id="s">\n'
    + param("x")
    + """    <location id="1" name="a"><flow>x' == 1</flow></location>
  </component>
"""
)


def test_initially_a_union_of_boxes_is_the_hull_cut_by_the_disjunction(tmp_path):
    """x' = 1 for 0.1 s from x0 in [0, 1] or [2, 3]: x(t) = x0 + t never lies in (1.1, 2), and
    reaches 1.1 (from x0 = 1); the hull [0, 3] alone would reach 1.5."""
    cfg = 'system = s\ninitially = "(0 <= x & x <= 1 | 2 <= x & x <= 3) & loc(s) == a"\ntime-horizon = 0.1\n'
    text = imported(tmp_path, UNION, cfg)
    assert "var x = 0.5 in [0, 3]" in lines(text)  # the middle of the first alternative's box
    assert "initial 0 <= x and x <= 1 or 2 <= x and x <= 3" in lines(text)
    properties = {"gap": "always not (x >= 1.15 and x <= 1.95)", "gap_tight": "always not (x >= 1.05 and x <= 1.95)"}
    truth = {"gap": "proved", "gap_tight": "violated"}
    assert verdicts(text, properties) == truth
    back = round_trip(text)
    assert verdicts(back, properties) == truth
    start = {"x": 2.5}
    a, b = hybridlang.loads(text).simulate(until=0.1, set=start), hybridlang.loads(back).simulate(until=0.1, set=start)
    assert a.values["x"] == pytest.approx(2.6) and b.values["x"] == pytest.approx(2.6)


TWO_LOCATIONS = UNION.replace(
    "</location>\n", '</location>\n    <location id="2" name="b"><flow>x\' == -1</flow></location>\n', 1
)


def test_alternatives_that_differ_in_locations_and_sets_tie_each_set_to_its_locations(tmp_path):
    """x' = 1 in a from x0 in [0, 1], x' = -1 in b from x0 in [2, 3], for 2 s: x - t = x0 <= 1
    in a, x + t = x0 >= 2 in b, so x stays in [0, 3]; untied (either set in either location),
    b from x0 = 0 would reach -2."""
    cfg = 'system = s\ninitially = "0 <= x & x <= 1 & loc(s) == a | x >= 2 & x <= 3 & loc(s) == b"\ntime-horizon = 2\n'
    text = imported(tmp_path, TWO_LOCATIONS, cfg)
    assert "initial s.a and 0 <= x and x <= 1 or s.b and x >= 2 and x <= 3" in lines(text)
    assert "var x = 0.5 in [0, 3]" in lines(text)  # the middle of the first alternative: 1.5 is in neither
    properties = {
        "a_clock": "always s.a implies x - time <= 1",
        "a_clock_tight": "always s.a implies x - time <= 0.999",
        "low": "always x >= 0",
        "low_tight": "always x >= 0.001",
    }
    truth = {"a_clock": "proved", "a_clock_tight": "violated", "low": "proved", "low_tight": "violated"}
    assert verdicts(text, properties) == truth
    back = round_trip(text)
    assert verdicts(back, properties) == truth
    for x0, mode, x in [(0.5, "a", 2.5), (2.5, "b", 0.5)]:
        for spec in (text, back):
            run = hybridlang.loads(spec).simulate(until=2, set={"x": x0}, dt=0)
            assert run.samples.modes[0] == (mode,) and run.values["x"] == pytest.approx(x)


def test_an_alternative_that_names_no_location_starts_in_every_one(tmp_path):
    cfg = 'system = s\ninitially = "0 <= x & x <= 1 & loc(s) == a | x >= 2 & x <= 3"\ntime-horizon = 2\n'
    text = imported(tmp_path, TWO_LOCATIONS, cfg)
    assert "initial s.a and 0 <= x and x <= 1 or x >= 2 and x <= 3" in lines(text)
    system = hybridlang.loads(text).system
    assert system.automata[0].initials == ("a", "b")
    assert verdicts(text, {"low": "always x >= 0", "b_high": "always s.b implies x >= 1.999 - time"}) == {
        "low": "proved",
        "b_high": "proved",
    }


# ---- initially without bounds: a disk

DISK = (
    '  <component id="s">\n'
    + param("x")
    + param("y")
    + """    <location id="1" name="a"><flow>x' == 1 &amp; y' == 0</flow></location>
  </component>
"""
)


def test_an_initially_that_is_a_disk_gets_a_box_around_it(tmp_path):
    """(x - 2)^2 + y^2 <= 1, x' = 1, y' = 0 for 0.1 s: where y >= 0.8, |x0 - 2| <= 0.6, so x <= 2.7;
    the box [1, 3] x [-1, 1] alone would reach 3.1 there. The box must hold the disk."""
    cfg = 'system = s\ninitially = "(x - 2)^2 + y^2 <= 1"\ntime-horizon = 0.1\n'
    text = imported(tmp_path, DISK, cfg)
    box = {line.split()[1]: line.split(" in ")[1] for line in lines(text) if line.startswith("var ")}
    for name, (low, high) in {"x": (1, 3), "y": (-1, 1)}.items():
        lo, hi = (float(Fraction(v)) for v in box[name][1:-1].split(", "))
        assert lo <= low and hi >= high and lo > low - 1e-3 and hi < high + 1e-3, (name, box[name])
    assert "initial (x - 2)^2 + y^2 <= 1" in lines(text)
    properties = {"corner": "always not (x >= 2.75 and y >= 0.8)", "corner_tight": "always not (x >= 2.65 and y >= 0.8)"}
    truth = {"corner": "proved", "corner_tight": "violated"}
    assert verdicts(text, properties) == truth
    assert verdicts(round_trip(text), properties) == truth


# ---- a freely changing variable, bounded by the invariants: a disturbance

FREE = (
    '  <component id="s">\n'
    + param("x")
    + param("w")
    + """    <location id="1" name="a">
      <invariant>-1 &lt;= w &amp; w &lt;= 1</invariant>
      <flow>x' == w</flow>
    </location>
  </component>
"""
)


def test_a_free_variable_bounded_by_the_invariants_is_an_input(tmp_path):
    """x' = w with w anywhere in [-1, 1] (SpaceEx lets w change freely): from x = 0 over 1 s,
    x reaches exactly [-1, 1]; simulate takes w at its midpoint, 0."""
    text = imported(tmp_path, FREE, 'system = s\ninitially = "x == 0"\ntime-horizon = 1\n')
    assert "input w in [-1, 1]" in lines(text)
    properties = {"below": "always x <= 1.01", "below_tight": "always x <= 0.9", "above_tight": "always x >= -0.9"}
    truth = {"below": "proved", "below_tight": "violated", "above_tight": "violated"}
    assert verdicts(text, properties) == truth
    back = round_trip(text)
    assert verdicts(back, properties) == truth
    assert hybridlang.loads(back).simulate(until=1).values["x"] == pytest.approx(0.0, abs=1e-12)


def test_a_free_variable_the_initial_set_bounds_stays_a_constant_of_the_run(tmp_path):
    text = imported(tmp_path, FREE, 'system = s\ninitially = "x == 0 & w == 0.5"\ntime-horizon = 1\n')
    assert "var w = 0.5" in lines(text)
    assert hybridlang.loads(text).simulate(until=1).values["x"] == pytest.approx(0.5)


def test_the_public_disturbed_ball_imports_unchanged():
    """SpaceEx's bball_nondet (its disturbances w1, w2 declared controlled, with no flow): w1 an
    input of the flow, w2 an 'any in' of the bounce; at the midpoints the run is the plain ball's."""
    import math

    from paths import ROOT

    folder = ROOT / "examples" / "spaceex" / "bball_nondet_original"
    text = import_spaceex(folder / "bball_nondet.xml", folder / "bball_nondet.cfg")
    assert "input w1 in [-0.05, 0.05]" in lines(text)
    assert "any in [-0.1, 0.1]" in text
    run = hybridlang.loads(text).simulate(options=hybridlang.SimOptions(until=5, may="earliest"))
    first = math.sqrt(2 * 10.1)
    assert [e.time for e in run.events] == pytest.approx([first], rel=1e-6)


# ---- controlled below a network that says uncontrolled

NETWORK = (
    '  <component id="tank">\n'
    + param("h")
    + param("q", ' controlled="false"')
    + """    <location id="1" name="on"><flow>h' == q</flow></location>
  </component>
  <component id="feed">
"""
    + param("q")
    + """    <location id="1" name="on"><flow>q' == 2</flow></location>
  </component>
  <component id="net">
"""
    + param("h")
    + param("q", ' controlled="false"')
    + """    <bind component="tank" as="t1"><map key="h">h</map><map key="q">q</map></bind>
    <bind component="feed" as="f1"><map key="q">q</map></bind>
  </component>
"""
)


def test_a_variable_controlled_by_a_component_below_is_no_input(tmp_path):
    """q' = 2, h' = q from h = q = 0: q = 2t, h = t^2 (the network's controlled="false" is the
    tank's view, not the system's)."""
    text = imported(tmp_path, NETWORK, 'system = net\ninitially = "h == 0 & q == 0"\n')
    assert "var q = 0" in lines(text) and not any(line.startswith("input") for line in lines(text))
    run = hybridlang.loads(text).simulate(until=1.5)
    assert run.values["h"] == pytest.approx(2.25) and run.values["q"] == pytest.approx(3.0)


# ---- an input bounded by location

BY_LOCATION = (
    '  <component id="s">\n'
    + param("x")
    + param("t")
    + param("w", ' controlled="false"')
    + """    <location id="1" name="up">
      <invariant>t &lt;= 1 &amp; 1 &lt;= w &amp; w &lt;= 2</invariant>
      <flow>x' == w &amp; t' == 1</flow>
    </location>
    <location id="2" name="down">
      <invariant>-3 &lt;= w &amp; w &lt;= -2</invariant>
      <flow>x' == w &amp; t' == 1</flow>
    </location>
    <transition source="1" target="2"><guard>t &gt;= 1</guard></transition>
  </component>
"""
)


def test_an_input_bounded_by_location_is_scaled_there(tmp_path):
    """x' = w, w in [1, 2] for t <= 1, then w in [-3, -2] until t = 2: x(1) in [1, 2], x(2) in
    [-2, 0]; at the midpoints x(1) = 1.5 and x(2) = -1."""
    text = imported(tmp_path, BY_LOCATION, 'system = s\ninitially = "x == 0 & t == 0 & loc(s) == up"\ntime-horizon = 2\n')
    assert "input w_unit in [0, 1]" in lines(text)
    assert "x' = 1 + 1 * w_unit" in text and "x' = -3 + 1 * w_unit" in text
    run = hybridlang.loads(text).simulate(options=hybridlang.SimOptions(until=2, may="earliest"))
    assert [e.time for e in run.events] == pytest.approx([1.0])
    assert run.values["x"] == pytest.approx(-1.0)
    properties = {
        "high": "always x <= 2.01",
        "high_tight": "always x <= 1.9",
        "low": "always x >= -2.01",
        "low_tight": "always x >= -1.9",
    }
    truth = {"high": "proved", "high_tight": "violated", "low": "proved", "low_tight": "violated"}
    assert verdicts(text, properties) == truth
    assert verdicts(round_trip(text), properties) == truth


def test_an_input_bounded_by_the_locations_of_another_automaton_is_refused(tmp_path):
    other = (
        """  <component id="r">
"""
        + param("y")
        + param("w", ' controlled="false"')
        + """    <location id="1" name="on"><flow>y' == w</flow></location>
  </component>
  <component id="net">
"""
        + param("x")
        + param("t")
        + param("y")
        + param("w", ' controlled="false"')
        + """    <bind component="s" as="s1" />
    <bind component="r" as="r1" />
  </component>
"""
    )
    with pytest.raises(SpecError) as info:
        imported(tmp_path, BY_LOCATION + other, 'system = net\ninitially = "x == 0 & y == 0 & t == 0 & loc(s1) == up"\n')
    d = info.value.diagnostics[0]
    assert Path(d.span.source.name).name == "m.xml" and "bounded differently in the locations of" in d.message


# ---- a name a template reads without declaring it

UNDECLARED = (
    '  <component id="timer">\n'
    + param("x")
    + """    <location id="1" name="run">
      <invariant>t &lt;= 2</invariant>
      <flow>x' == 1 &amp; t' == 1</flow>
    </location>
    <location id="2" name="done"><flow>x' == 0 &amp; t' == 1</flow></location>
    <transition source="1" target="2"><guard>t &gt;= 1</guard></transition>
  </component>
  <component id="net">
"""
    + param("x")
    + param("t")
    + """    <bind component="timer" as="tm"><map key="x">x</map></bind>
  </component>
"""
)


def test_a_name_a_template_reads_undeclared_is_the_networks(tmp_path):
    """CORA's converted models read the network's t without declaring it in the template: the
    network's t. x' = 1 until the jump, which latest takes where t <= 2 ends: x = 2 there."""
    text = imported(tmp_path, UNDECLARED, 'system = net\ninitially = "x == 0 & t == 0 & loc(tm) == run"\n')
    assert "var t = 0" in lines(text)
    model = hybridlang.loads(text)
    run = model.simulate(options=hybridlang.SimOptions(until=3, may="latest"))
    assert [e.time for e in run.events] == pytest.approx([2.0]) and run.values["x"] == pytest.approx(2.0)
    early = model.simulate(options=hybridlang.SimOptions(until=3, may="earliest"))
    assert [e.time for e in early.events] == pytest.approx([1.0]) and early.values["x"] == pytest.approx(1.0)


def test_a_name_declared_nowhere_is_refused_located(tmp_path):
    body = UNDECLARED.replace(param("t"), "")
    with pytest.raises(SpecError) as info:
        imported(tmp_path, body, 'system = net\ninitially = "x == 0"\n')
    d = info.value.diagnostics[0]
    assert (Path(d.span.source.name).name, d.span.line) == (
        "m.xml",
        6,
    ) and "'t' is not a parameter of component 'timer'" in d.message
