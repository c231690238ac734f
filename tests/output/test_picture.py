"""`picture { ... }`: reference geometry and mode colours declared in the spec, drawn by the plots
(the paper's parking figure: the planned path, the parked cars, the goal)."""

from __future__ import annotations

import pytest
from matplotlib.patches import Rectangle
from paths import ROOT

import hybridlang
from hybridlang.output.plot import _context, figure_of

SPEC = """system S
const G = 14
var x = 0 unit m
var y = 0 unit m
var box = 1
let path = 2 * box
automaton A { initial mode M { flow { x' = 1; y' = 1 } }; mode N { } }
picture {
  path planned: (0, 0), (20, 0), (G, 6), (G, G)
  box car: [13.5, 14.5], [10, 11]
  point goal: (G, G)
  colour A.M: "navy"
}
"""


def test_the_picture_is_compiled_with_constant_coordinates():
    system = hybridlang.loads(SPEC).system
    kinds = [(d.kind, d.name, d.points) for d in system.picture]
    assert kinds == [
        ("path", "planned", ((0.0, 0.0), (20.0, 0.0), (14.0, 6.0), (14.0, 14.0))),
        ("box", "car", ((13.5, 10.0), (14.5, 11.0))),
        ("point", "goal", ((14.0, 14.0),)),
    ]
    assert system.colours == {("A", "M"): "navy"}  # (and 'box', 'path' stay ordinary names)


def test_the_plane_draws_the_picture_and_the_spec_colours():
    model = hybridlang.loads(SPEC)
    run = model.simulate(until=2)
    plane = figure_of([run], automata=model.automata).axes[0]
    texts = {t.get_text() for t in plane.texts}
    assert {"planned", "car", "goal"} <= texts
    boxes = [p for p in plane.patches if isinstance(p, Rectangle) and p.get_hatch() == "//"]
    assert len(boxes) == 1 and boxes[0].get_xy() == (13.5, 10.0) and boxes[0].get_width() == pytest.approx(1.0)
    assert _context([run], model.automata).colours["A"]["M"] == "navy"


@pytest.mark.parametrize(
    ("item", "message"),
    [
        ('colour B.M: "navy"', "unknown automaton 'B'"),
        ('colour A.Q: "navy"', "automaton 'A' has no mode 'Q'"),
        ('colour A.M: "nocolour"', "'nocolour' is not a colour"),
        ("point p: (x, 1)", "a coordinate of point 'p' must be a constant expression"),
        ("box b: [2, 1], [0, 1]", "box 'b': each range must be [low, high]"),
    ],
)
def test_bad_picture_items_are_located_errors(item, message):
    text = SPEC.split("picture {")[0] + "picture {\n  " + item + "\n}\n"
    with pytest.raises(hybridlang.SpecError) as info:
        hybridlang.loads(text, name="p.ha")
    d = info.value.diagnostics[0]
    assert message in d.message and d.span.line == 9, d.render()


def test_the_paper_specs_draw_their_geometry():
    parking = hybridlang.load(ROOT / "specs" / "parking.ha").system
    assert [d.name for d in parking.picture] == ["planned", "car_right", "car_left", "G"]
    following = hybridlang.load(ROOT / "specs" / "following.ha").system
    assert [d.name for d in following.picture] == ["desired"]
