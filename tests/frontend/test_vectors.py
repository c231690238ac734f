"""Vectors and matrices (frontend/vectors): written as their entries before the compiler reads
them. The truths: the closed form e^(A t) x0 of a linear system (scipy.linalg.expm), the same
system written entry by entry and with scalars (the same IR, the same run to the last bit),
located errors for each shape and index mistake, and verdicts on bounds just past the true
extremes of a rotation (both sides)."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
import scipy.linalg

import hybridlang
from hybridlang.frontend.spaceex import import_spaceex
from hybridlang.ir.printer import to_source
from hybridlang.lsp import symbols, word_at

# a damped chain of four masses' positions and speeds would need 8 scalars; a 4x4 companion
# matrix with eigenvalues -0.5 +- 1.2i, -0.8, -1.5 (no literal pattern the expansion could
# exploit beyond its zeros)
A4 = np.array(
    [
        [-0.3, 1.0, 0.0, 0.2],
        [-1.2, -0.4, 0.5, 0.0],
        [0.0, -0.6, -0.9, 1.1],
        [0.25, 0.0, -1.0, -1.3],
    ]
)
X0 = np.array([1.0, -0.5, 0.25, 2.0])


def _matrix(a: np.ndarray) -> str:
    return "[" + ", ".join("[" + ", ".join(repr(float(v)) for v in row) + "]" for row in a) + "]"


LINEAR = f"""system Linear
horizon 4
const A = {_matrix(A4)}
var x[4] = [{", ".join(repr(float(v)) for v in X0)}]
automaton P {{ initial mode Run {{ flow {{ x' = A * x }} }} }}
"""


def _flows(system) -> dict[str, str]:
    return {name: to_source(e) for name, e in system.automata[0].modes[0].flows.items()}


def test_a_linear_system_follows_its_matrix_exponential():
    model = hybridlang.loads(LINEAR, name="linear.ha")
    assert [v.name for v in model.system.variables] == ["x[1]", "x[2]", "x[3]", "x[4]"]
    run = model.simulate(dt=0.5)
    for k, t in enumerate(run.samples.time):
        want = scipy.linalg.expm(A4 * t) @ X0
        got = np.array([run.samples[f"x[{i}]"][k] for i in range(1, 5)])
        assert np.allclose(got, want, rtol=1e-7, atol=1e-9), (t, got, want)
    assert run.time == 4


def test_zeros_and_ones_of_a_matrix_vanish_from_its_product():
    spec = """system S
const A = [[0, 1, 0], [0, 0, 1], [-1, -2, -3]]
const B = [0, 0, 1]
input u in [-1, 1]
var x[3] = 0
automaton P { initial mode R { flow { x' = A * x + B * u } } }
"""
    assert _flows(hybridlang.loads(spec).system) == {
        "x[1]": "x[2]",
        "x[2]": "x[3]",
        "x[3]": "-x[1] - 2 * x[2] - 3 * x[3] + u",
    }


def test_an_index_may_be_a_constant_expression():
    spec = """system S
const n = 3
const m = n - 1
var x[3] = [1, 2, 3]
automaton P { initial mode R { flow { x[n]' = x[m] - x[n - 2]; x[1]' = 0; x[2 ^ 1]' = 0 } } }
"""
    assert _flows(hybridlang.loads(spec).system) == {"x[1]": "0", "x[2]": "0", "x[3]": "x[2] - x[1]"}


ENTRIES = """system S
horizon 3
var x[3] = [1, 0, 0.5] in [[0.9, 1.1], [0, 0], [0.4, 0.6]]
automaton P {
  initial mode R {
    flow { x[1]' = x[2]; x[2]' = -x[1] - 0.5 * x[2]; x[3]' = -2 * x[3] + x[1] }
    jump R when x[1] <= -0.2 do { x[1] := -x[1]; x[2] := 0.5 * x[2]; x[3] := x[3] }
  }
}
property p: always x[1] <= 1.2
"""
VECTOR = """system S
horizon 3
const A = [[0, 1, 0], [-1, -0.5, 0], [1, 0, -2]]
var x[3] = [1, 0, 0.5] in [[0.9, 1.1], [0, 0], [0.4, 0.6]]
automaton P {
  initial mode R {
    flow { x' = A * x }
    jump R when x[1] <= -0.2 do { x := [[-1, 0, 0], [0, 0.5, 0], [0, 0, 1]] * x }
  }
}
property p: always x[1] <= 1.2
"""
SCALARS = """system S
horizon 3
var x1 = 1 in [0.9, 1.1]
var x2 = 0 in [0, 0]
var x3 = 0.5 in [0.4, 0.6]
automaton P {
  initial mode R {
    flow { x1' = x2; x2' = -x1 - 0.5 * x2; x3' = x1 - 2 * x3 }
    jump R when x1 <= -0.2 do { x1 := -x1; x2 := 0.5 * x2; x3 := x3 }
  }
}
property p: always x1 <= 1.2
"""


def _ir_text(system) -> list[str]:
    """Everything the backends read, as text: variables with their sets, flows, jumps, properties."""
    out = [f"{v.name} = {v.nominal.value} in {v.initial_set.low.value, v.initial_set.high.value}" for v in system.variables]
    for mode in system.automata[0].modes:
        out += [f"{n}' = {to_source(e)}" for n, e in sorted(mode.flows.items())]
        for j in mode.jumps:
            out.append(f"when {to_source(j.guard.expr)} do " + "; ".join(f"{n} := {to_source(e)}" for n, e in j.resets))
    out += [f"{p.name}: {to_source(p.condition.expr)}" for p in system.properties]
    return out


def test_the_vector_form_is_the_spec_written_entry_by_entry():
    vector = hybridlang.loads(VECTOR, name="v.ha")
    entries = hybridlang.loads(ENTRIES, name="e.ha")
    # x[3]' = x[1] - 2 * x[3] in the product (the row order), -2 * x[3] + x[1] as written
    assert _flows(vector.system)["x[3]"] == "x[1] - 2 * x[3]"
    assert [t.replace("-2 * x[3] + x[1]", "x[1] - 2 * x[3]") for t in _ir_text(entries.system)] == _ir_text(vector.system)


def test_the_vector_form_runs_as_the_scalar_spec_to_the_last_bit():
    vector, scalars = hybridlang.loads(VECTOR, name="v.ha"), hybridlang.loads(SCALARS, name="s.ha")
    renamed = [t for t in _ir_text(scalars.system)]
    assert [t.replace("[", "").replace("]", "") for t in _ir_text(vector.system) if "in (" not in t] == [
        t for t in renamed if "in (" not in t
    ]
    a, b = vector.simulate(), scalars.simulate()
    assert len(a.events) == len(b.events) == 1  # it bounces at x[1] = -0.2, near t = 2.24
    assert [e.time for e in a.events] == [e.time for e in b.events]
    assert [a.values[f"x[{i}]"] for i in (1, 2, 3)] == [b.values[f"x{i}"] for i in (1, 2, 3)]


def test_entries_stand_everywhere_a_number_does():
    spec = """system S
horizon 2
const P = [3, 4]
param k[2] = [1, 2] in [[0.5, 1.5], [1, 3]]
var x[2] = 1 in [0.5, 1.5]
let s = k[1] * x + [0, k[2]]
initial x[1] + x[2] <= 2.5
automaton A {
  initial mode M {
    flow { x' = -s }
    invariant x[1] >= -10
    jump N when x[1] <= 0.5 do { x := [x[2], x[1]] }
  }
  mode N { }
}
scenario sc { x = [1.2, 0.8]; k[2] = 2.5 }
property p: always x[1] <= P[1] and dot(x, x) >= 0
picture { point goal: (P[1], P[2]) }
"""
    model = hybridlang.loads(spec, name="s.ha")
    system = model.system
    assert system.parameters["k[2]"].range.high.value == 3 and system.parameters["k[1]"].nominal.value == 1
    assert system.scenarios["sc"].values["k[2]"].value == 2.5
    assert system.picture[0].points == ((3.0, 4.0),)
    assert system.variables[0].initial_set.low.value == 0.5 == system.variables[1].initial_set.low.value
    # x1' = -x1 (x1 = e^-t hits 0.5 at ln 2), x2' = -(x2 + 2): x2 = 3 e^-t - 2; the jump swaps them
    run = model.simulate(until=1)
    assert run.events[0].time == pytest.approx(math.log(2), abs=1e-9)
    assert run.samples["x[1]"][-1] is not None
    after = [i for i, t in enumerate(run.samples.time) if t == run.events[0].time][-1]
    assert run.samples["x[1]"][after] == pytest.approx(3 * 0.5 - 2, abs=1e-9)
    assert run.samples["x[2]"][after] == pytest.approx(0.5, abs=1e-9)


# each mistake: (spec lines after the header, line, column, message)
HEAD = "system S\nconst A = [[0, 1], [-1, 0]]\nvar x[2] = [1, 0]\nvar y = 0\n"
MISTAKES = [
    (
        "let a = A * [1, 2, 3]",
        5,
        9,
        "cannot multiply a 2x2 matrix by a vector of 3: the matrix has 2 columns, the vector 3 entries",
    ),
    (
        "automaton M { initial mode R { flow { x' = [1, 2, 3] } } }",
        5,
        44,
        "the flow of 'x' is a vector of 2, but this is a vector of 3",
    ),
    (
        "automaton M { initial mode R { jump R when x > 0 } }",
        5,
        44,
        "'>' needs a number or a condition here, but this is a vector of 2",
    ),
    ("let b = x[3]", 5, 11, "index 3 is out of range: 'x' is a vector of 2 (entries 1 to 2)"),
    ("let b = x[0]", 5, 11, "index 0 is out of range: 'x' is a vector of 2 (entries 1 to 2)"),
    ("let b = A[1, 3]", 5, 14, "index 3 is out of range: 'A' is a 2x2 matrix (columns 1 to 2)"),
    ("let b = A[1]", 5, 9, "'A' is a 2x2 matrix: index it as A[i, j]"),
    ("let b = y[1]", 5, 9, "'y' is not a vector or a matrix: it has no entries to index"),
    (
        "let b = x[k]",
        5,
        11,
        "an index is a whole number or a constant expression of one (x[2], x[n - 1]), not 'k': "
        "'k' is not a constant declared above it",
    ),
    (
        "const h = 1 / 2\nlet b = x[h + 1]",
        6,
        11,
        "an index is a whole number or a constant expression of one (x[2], x[n - 1]), not 'h + 1': it is 3/2, not a whole number",
    ),
    ("const n = 3\nlet b = x[n]", 6, 11, "index 3 is out of range: 'x' is a vector of 2 (entries 1 to 2)"),
    (
        "let b = x[y]",
        5,
        11,
        "an index is a whole number or a constant expression of one (x[2], x[n - 1]), not 'y': "
        "'y' is not a constant declared above it",
    ),
    ("let b = x * x", 5, 9, "cannot multiply a vector of 2 by a vector of 2 (for the dot product write dot(x, y))"),
    ("let b = y * A[1]", 5, 13, "'A' is a 2x2 matrix: index it as A[i, j]"),
    (
        "let b = A * A * x - x * A",
        5,
        21,
        "cannot multiply a vector of 2 by a 2x2 matrix (vectors are columns; for x^T A write transpose(A) * x)",
    ),
    ("let b = x + [1, 2, 3]", 5, 9, "cannot add a vector of 2 and a vector of 3: the shapes differ"),
    ("let b = x / x", 5, 9, "cannot divide a vector of 2 by a vector of 2: a divisor is a number"),
    ("var z[2] = [1, 2, 3]", 5, 12, "variable 'z' is a vector of 2, but this is a vector of 3"),
    ("var z[3] in [[0, 1], [0, 1]]", 5, 14, "variable 'z' has 3 entries, but 2 ranges are given"),
    ("var w = [1, 2]", 5, 9, "the value of variable 'w' is a vector of 2: declare a vector as w[n]"),
    ("property p: always x <= 1", 5, 20, "'<=' needs a number or a condition here, but this is a vector of 2"),
    ("let c = sin(x)", 5, 13, "sin takes numbers, but this is a vector of 2 (apply it to each entry)"),
    ("horizon x", 5, 9, "the horizon must be a number, but this is a vector of 2"),
    ("invariant i: x", 5, 14, "invariant 'i' must be a condition (true or false), but this is a vector of 2"),
    ("picture { point p: (A[1, 1], x) }", 5, 30, "a coordinate of point 'p' must be a number, but this is a vector of 2"),
    ("const T = [[[1]]]", 5, 12, "the items of a list are numbers or vectors, not matrices (this is a 1x1 matrix)"),
    ("let c = transpose(x)", 5, 9, "transpose takes a matrix, not a vector of 2 (vectors are columns)"),
    (
        "const C = [[1, 2], [3]]",
        5,
        20,
        "the items of a list are all numbers (a vector) or all vectors of one length (the rows of a matrix): "
        "the first is a vector of 2, this one a vector of 1",
    ),
    ("automaton M { initial mode R { flow { A' = x } } }", 5, 39, "cannot give a flow to const 'A': only variables change"),
    ("scenario s { x = [1, 2, 3] }", 5, 18, "'x' in scenario 's' is a vector of 2, but this is a vector of 3"),
    ("var x = 3", 5, 5, "duplicate name 'x' (already declared as var at e.ha:3:5)"),
    ("let v = A * v", 5, 5, "cyclic definition: v -> v"),
    ("const c = 3\nconst c = [1, 2]\nlet q = c", 6, 7, "duplicate name 'c' (already declared as const at e.ha:5:7)"),
    ("const D = E[1] + 1\nconst E = [1, 2]", 5, 11, "constant 'E' is used before it is declared (at e.ha:6:7)"),
    ("var z[0] = 1", 5, 7, "the length of a vector is a whole number of at least 1, not 0"),
    ("var z[2] in [0, 1, 2]", 5, 13, "a vector's range is [low, high] (for every entry) or [[low, high], ...] (one per entry)"),
]


@pytest.mark.parametrize(("body", "line", "column", "message"), MISTAKES, ids=[m[0] for m in MISTAKES])
def test_shape_and_index_mistakes_are_located(body, line, column, message):
    with pytest.raises(hybridlang.SpecError) as info:
        hybridlang.loads(HEAD + body, name="e.ha")
    [d] = info.value.diagnostics
    assert (d.span.line, d.span.column, d.message) == (line, column, message)
    assert "^" in info.value.render()


def test_a_compiler_error_names_the_entry():
    with pytest.raises(hybridlang.SpecError) as info:
        hybridlang.loads(HEAD + "automaton M { initial mode R { flow { x' = [y > 0, 1] } } }", name="e.ha")
    [d] = info.value.diagnostics
    assert (d.span.line, d.span.column) == (5, 45)  # at the entry
    assert d.message == "the flow of 'x[1]' must be a number, but this is a condition (true or false)"


ROTATION = """system Rotation
horizon 5
const A = [[0, 1, 0], [-1, 0, 0], [0, 0, -1]]
var x[3] = [1, 0, 1] in [[0.9, 1], [0, 0], [0.5, 1]]
automaton P { initial mode Run { flow { x' = A * x } } }
property above: always x[1] >= -1.01
property below: always x[1] >= -0.99
property radius: always dot(x, x) <= 2.01
property radius_low: always dot(x, x) <= 1.99
"""


def test_bounds_just_past_the_true_extremes_are_proved_and_violated():
    # x[1] = r cos t with r = x[1](0) <= 1: its least value is -1 at t = pi (< 5); |x|^2 is
    # largest at t = 0, 1 + 1 = 2 at the corner (1, 0, 1)
    results = {r.name: r for r in hybridlang.loads(ROTATION, name="r.ha").check(seed=0)}
    verdicts = {n: r.verdict.value for n, r in results.items()}
    assert verdicts == {"above": "proved", "below": "violated", "radius": "proved", "radius_low": "violated"}
    assert results["below"].counterexample is not None and results["radius_low"].counterexample is not None


def test_exported_names_have_no_brackets_and_the_round_trip_keeps_the_run(tmp_path):
    model = hybridlang.loads(VECTOR, name="v.ha")
    exported = model.export("spaceex")
    assert "x[" not in exported.model and "x_1" in exported.model
    for fmt in ("flowstar", "drh"):
        text = model.export(fmt).model
        assert "x_3" in text and "x[3]" not in text
    (tmp_path / "v.xml").write_text(exported.model)
    (tmp_path / "v.cfg").write_text(exported.config)
    back = hybridlang.loads(import_spaceex(tmp_path / "v.xml", tmp_path / "v.cfg"), name="back.ha")
    a, b = model.simulate(until=3), back.simulate(until=3)
    assert [e.time for e in a.events] == pytest.approx([e.time for e in b.events], abs=1e-9)
    for i in (1, 2, 3):
        assert a.values[f"x[{i}]"] == pytest.approx(b.values[f"x_{i}"], abs=1e-9)


def test_the_language_server_names_vectors_and_entries():
    found = symbols(hybridlang.loads(VECTOR, name="v.ha").system)
    assert found["x[2]"].text.startswith("var **x[2]** = 0.0 in [0.0, 0.0]")
    assert found["x"].text == "var **x**: 3 entries, x[1] to x[3]"
    assert found["A"].text == "const **A**: 9 entries, A[1,1] to A[3,3]"
    row = "    jump R when x[1] <= -0.2 do { x := A[2, 1] * x }"
    assert word_at(row, 0, row.index("x[1]") + 1) == "x[1]"
    assert word_at(row, 0, row.index("A[2") + 1) == "A[2,1]"
    assert word_at(row, 0, row.index("x }")) == "x"


def test_the_platoon_example_follows_its_matrix_exponential_and_its_bounds_are_decided():
    from paths import ROOT

    model = hybridlang.load(ROOT / "examples" / "platoon.ha")
    a = np.array(
        [
            [0, -1, 0, 0, 0, 0],
            [1, -2, 0, 0, 0, 0],
            [0, 1, 0, -1, 0, 0],
            [0, 2, 1, -2, 0, 0],
            [0, 0, 0, 1, 0, -1],
            [0, 0, 0, 2, 1, -2],
        ]
    )
    x0 = np.array([1, 0, 0.5, 0, 0, 0])
    run = model.simulate(dt=1)  # u at its midpoint, 0
    for k, t in enumerate(run.samples.time):
        got = [run.samples[f"x[{i}]"][k] for i in range(1, 7)]
        assert np.allclose(got, scipy.linalg.expm(a * t) @ x0, rtol=1e-7, atol=1e-9), t
    # the least x[1] over the sets is -0.09950 (the spec's comments): -0.1 just below, -0.099 just above
    verdicts = {r.name: r.verdict.value for r in model.check(properties=["gap", "gap_tight"], seed=0)}
    assert verdicts == {"gap": "proved", "gap_tight": "violated"}


def test_ensembles_graphs_and_output_files_carry_the_entries(tmp_path):
    from hybridlang import cli

    model = hybridlang.loads(LINEAR, name="linear.ha")
    assert "\"x[1]'" in model.graph() or "x[1]'" in model.graph()
    ensemble = model.sample(4, seed=1)
    # no initial set: every run is the nominal one, e^(4 A) x0
    want = scipy.linalg.expm(A4 * 4) @ X0
    assert ensemble.variables == ("x[1]", "x[2]", "x[3]", "x[4]")
    assert np.allclose(ensemble.final, np.tile(want, (4, 1)), rtol=1e-6, atol=1e-9)
    path = tmp_path / "linear.ha"
    path.write_text(LINEAR)
    out, err = io.StringIO(), io.StringIO()
    rc = cli.run(["simulate", str(path), "--dt", "1", "--set", "x[2]=0", "--out", str(tmp_path / "r.csv")], out, err)
    assert rc == 0, err.getvalue()
    header = (tmp_path / "r.csv").read_text().splitlines()[0]
    assert header == "scenario,time,P.mode,x[1],x[2],x[3],x[4]"


def test_expansions_too_large_or_too_deep_are_refused_where_they_are_written():
    def refused(text: str) -> tuple[int, int, str]:
        with pytest.raises(hybridlang.SpecError) as info:
            hybridlang.loads(text, name="big.ha")
        [d] = info.value.diagnostics
        return d.span.line, d.span.column, d.message

    # (1500 x 2) * (2 x 1500): 4.5 million multiplications, refused before any is made
    wide = "system S\nvar x[1500] = 0\nlet M = [x, x]\nlet P = transpose(M) * M\n"
    assert refused(wide) == (4, 9, "this product takes more than 2,000,000 multiplications of entries")
    # 60 nested products of a matrix of names: 61 levels as written, 2 more per product expanded
    deep = "system S\nvar y = 1\nvar x[2] = 0\nlet M = [[y, y], [y, y]]\nlet q = " + "M * (" * 60 + "x" + ")" * 60 + "\n"
    line, column, message = refused(deep)
    assert (line, column) == (5, 9) and message.startswith("this expression is nested too deeply (")
    assert message.endswith("(counted with its vectors expanded)")
    # each product reads both entries of the one inside: 40 of them are 2^40 nodes as a tree
    wide_tree = "system S\nvar y = 1\nvar x[2] = 0\nlet M = [[y, y], [y, y]]\nlet q = " + "M * (" * 40 + "x" + ")" * 40 + "\n"
    assert refused(wide_tree) == (5, 9, "the vectors of this spec expand to more than 2,000,000 scalar operations")
    shallow = "system S\nvar y = 1\nvar x[2] = 0\nlet M = [[y, y], [y, y]]\nlet q = " + "M * (" * 10 + "x" + ")" * 10 + "\n"
    assert len(hybridlang.loads(shallow).system.lets) == 6  # M's four entries, q's two


def test_entries_in_temporal_formulas_and_entry_properties():
    """x = (cos t, -sin t): the entries read inside a formula's window and after entering a mode
    are the scalars of the same spec written by hand (the robustness of always [0, 2] x[1] <= 1.01
    is 0.01, at t = 0), and the check sees the same properties."""
    vector = """system V
horizon 4
const A = [[0, 1], [-1, 0]]
var x[2] = [1, 0]
automaton C {
  initial mode M { flow { x' = A * x }; jump N when x[2] <= -0.99 }
  mode N { flow { x' = A * x } }
}
property f: always [0, 2] x[1] <= 1.01
property e: always dot(x, x) <= 1.01 after entering C.N
"""
    scalar = (
        vector.replace("const A = [[0, 1], [-1, 0]]\n", "")
        .replace("var x[2] = [1, 0]", "var x1 = 1\nvar x2 = 0")
        .replace("x' = A * x", "x1' = x2; x2' = -x1")
        .replace("x[2]", "x2")
        .replace("x[1]", "x1")
        .replace("dot(x, x)", "x1 * x1 + x2 * x2")
    )
    from hybridlang.check.falsify.stl import property_outcome

    a, b = hybridlang.loads(vector), hybridlang.loads(scalar)
    run_a, run_b = a.simulate(until=4), b.simulate(until=4)
    for pa, pb in zip(a.system.properties, b.system.properties, strict=True):
        ra = property_outcome(run_a, pa, a.system, 4.0).robustness
        rb = property_outcome(run_b, pb, b.system, 4.0).robustness
        assert ra == pytest.approx(rb, abs=1e-12), pa.name
    f = a.system.properties[0]
    assert property_outcome(run_a, f, a.system, 4.0).robustness == pytest.approx(0.01, abs=1e-6)


ROTATION_NORM = """system Spin
horizon 7
var p[2] = [3, 4]
automaton R {{ initial mode Go {{ flow {{ p' = [[0, -1], [1, 0]] * p }} }} }}
property radius: always norm(p) <= {r}
property total: always sum(p) <= {s}
"""


@pytest.mark.parametrize(("r", "s", "truth"), [(5.001, 7.072, "proved"), (4.999, 7.07, "violated")])
def test_norm_and_sum_of_a_rotation_just_past_their_truth(r, s, truth):
    # p rotates on the circle of radius 5 (norm 5 for ever); p[1] + p[2] = 5 sqrt(2) cos(t - pi/4
    # + atan2(4, 3) ...) peaks at 5 sqrt(2) = 7.0711 within 2 pi
    model = hybridlang.loads(ROTATION_NORM.format(r=r, s=s), name="spin.ha")
    flows = _flows(model.system)
    assert flows == {"p[1]": "-p[2]", "p[2]": "p[1]"}
    prop = {p.name: to_source(p.condition.expr) for p in model.system.properties}
    assert prop["radius"] == f"sqrt(p[1] * p[1] + p[2] * p[2]) <= {r}"
    assert prop["total"] == f"p[1] + p[2] <= {s}"
    results = {res.name: res.verdict.value for res in model.check(method="auto", timeout=60)}
    assert results["total"] == truth
    if truth == "violated":
        assert results["radius"] == "violated"


@pytest.mark.parametrize(
    ("call", "message"),
    [
        ("sum(3)", "sum takes a vector or a matrix, not a number"),
        ("norm([[1, 2], [3, 4]])", "norm takes a vector, not a 2x2 matrix"),
    ],
)
def test_sum_and_norm_refuse_the_wrong_shapes(call, message):
    with pytest.raises(hybridlang.SpecError) as info:
        hybridlang.loads(f"system S\nhorizon 1\nvar x = 0\nautomaton A {{ initial mode M {{ flow {{ x' = {call} }} }} }}\n")
    assert message in info.value.diagnostics[0].message
