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


def test_property_regions_that_are_boxes_or_half_planes_are_found():
    from hybridlang.output.regions import property_regions

    text = """system R
const c = 2
var x = 0
var y = 0
automaton A { initial mode M { flow { x' = 1; y' = 1 } } }
property cars: always not (x in [1, c] and y in [3, 4]) and not (x in [5, 6] and y in [7, 8])
property floor: always y >= -1
property band: always x <= 9 and x >= -2
property goal: reachable A.M and x in [1, 2] and y in [3, 3 + c]
property other: always x * y <= 100
property timed: always not (x in [0, time] and y in [0, 1])
"""
    found = [(r.property, r.forbidden, r.x, r.y) for r in property_regions(hybridlang.loads(text).system)]
    inf = float("inf")
    assert found == [
        ("cars", True, (1.0, 2.0), (3.0, 4.0)),
        ("cars", True, (5.0, 6.0), (7.0, 8.0)),
        ("floor", True, (-inf, inf), (-inf, -1.0)),
        ("band", True, (9.0, inf), (-inf, inf)),
        ("band", True, (-inf, -2.0), (-inf, inf)),
        ("goal", False, (1.0, 2.0), (3.0, 5.0)),
    ]  # x * y and a bound on time are not boxes: not drawn


def test_the_plane_draws_the_property_regions():
    model = hybridlang.load(ROOT / "verification" / "tasks" / "parking_third_car.ha", allow_imports_outside=True)
    run = model.simulate()
    plane = figure_of([run], automata=model.automata).axes[0]
    red = [p for p in plane.patches if isinstance(p, Rectangle) and p.get_hatch() == "xx"]
    green = [p for p in plane.patches if isinstance(p, Rectangle) and p.get_hatch() == ".."]
    assert len(red) == 4 and len(green) == 1  # parked_cars (two), third_car, car_behind; hits_third_car
    assert {"third_car", "hits_third_car", "car_behind", "parked_cars"} <= {t.get_text() for t in plane.texts}
