"""The notebook surface: Run.plot returns the Figure, to_pandas gives the samples and the
ensemble as DataFrames, and runs, ensembles and verdicts show themselves as HTML tables."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

import hybridlang
from hybridlang.check.verdict import Verdict, Verdicts

pd = pytest.importorskip("pandas")  # the notebook extra (the test extra installs it too)

SPEC = """system Tank
horizon 3
param k = 2 in [1, 3]
var x = 0 in [0, 0.5]
let twice = k * x
automaton A {
  initial mode Fill { flow { x' = 1 }; jump Hold when x >= 1 }
  mode Hold { }
}
property low: always x <= 1.6
property high: reachable x >= 1.2
"""
# x = x0 + t until x = 1 (at t = 1 - x0), then 1


@pytest.fixture(scope="module")
def model():
    return hybridlang.loads(SPEC)


def test_run_plot_returns_the_figure_and_writes_it(model, tmp_path):
    run = model.simulate()
    fig = run.plot()
    assert isinstance(fig, Figure) and fig.axes
    path = tmp_path / "run.png"
    again = run.plot(path, title="the tank")
    assert isinstance(again, Figure) and path.read_bytes().startswith(b"\x89PNG")
    assert again._suptitle.get_text() == "the tank"


def test_run_to_pandas_holds_the_samples_lets_and_modes(model):
    run = model.simulate(dt=0.5)
    frame = run.to_pandas()
    assert list(frame.columns) == ["time", "x", "twice", "A"]
    assert np.array_equal(frame["time"].to_numpy(), run.samples.time)
    assert np.array_equal(frame["x"].to_numpy(), run.samples["x"])
    assert np.allclose(frame["twice"].to_numpy(), 2 * frame["x"].to_numpy())
    assert list(frame["A"]) == run.samples.mode_of("A")
    assert set(frame["A"]) == {"Fill", "Hold"}


def test_ensemble_to_pandas_is_a_row_per_run(model):
    initial = np.array([[0.0], [0.25], [0.5]])
    params = np.array([[1.0], [2.0], [3.0]])
    result = model.simulate_many(initial, params)
    frame = result.to_pandas()
    assert list(frame.columns) == ["x0", "k", "time", "x", "A", "status", "jumps"]
    assert frame["x0"].tolist() == [0.0, 0.25, 0.5] and frame["k"].tolist() == [1.0, 2.0, 3.0]
    assert frame["x"].tolist() == pytest.approx([1.0, 1.0, 1.0])
    assert list(frame["A"]) == ["Hold"] * 3 and frame["jumps"].tolist() == [1, 1, 1]
    assert set(frame["status"]) == {"at_rest"}  # Hold has no flow: every run comes to rest


def test_results_show_themselves_as_html(model):
    run = model.simulate()
    page = run._repr_html_()
    assert page.startswith("<table>") and "<td>mode of A</td><td>Hold</td>" in page and "<td>jumps</td><td>1</td>" in page
    ensemble = model.simulate_many(np.array([[0.0], [0.5]]), np.array([[2.0], [2.0]]))
    page = ensemble._repr_html_()
    assert "ensemble of 2 runs" in page and "<td>runs at_rest</td><td>2</td>" in page
    results = model.check(method="falsify", falsify_runs=20)
    assert isinstance(results, Verdicts) and isinstance(results, list)
    page = results._repr_html_()
    assert "<caption>verdicts</caption>" in page and page.count("<tr>") == 3  # the header and two properties
    by_name = {r.name: r for r in results}
    assert by_name["high"].verdict is Verdict.UNKNOWN or by_name["high"].verdict is Verdict.WITNESSED
    assert "<td>high</td><td>reachable</td>" in by_name["high"]._repr_html_()


def test_html_cells_are_escaped():
    from hybridlang.sim.result import html_table

    assert html_table(("a<b",), [("x & <y>",)]) == (
        "<table><thead><tr><th>a&lt;b</th></tr></thead><tbody><tr><td>x &amp; &lt;y&gt;</td></tr></tbody></table>"
    )
