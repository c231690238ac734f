"""Tests for hybridlang.output.plot: synthetic runs are rendered and the files checked."""

from __future__ import annotations

import numpy as np
import pytest

from hybridlang.atomic import OutputError
from hybridlang.output.plot import _stretches, plot_runs
from hybridlang.sim.result import Event, Run, Samples, Status

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
ROBOT = {"Controller": ["Steering", "Moving", "Turning", "Stationary"]}
BALL = {"Ball": ["Fall", "Rise"]}


def make_samples(time: np.ndarray, columns: dict[str, np.ndarray], modes: dict[str, list[str]]) -> Samples:
    """Samples from one array per variable and one mode list per automaton (same length as time)."""
    names = tuple(columns)
    values = np.column_stack([np.asarray(columns[n], float) for n in names])
    rows = tuple(zip(*(modes[a] for a in modes)))
    return Samples(np.asarray(time, float), names, values, tuple(modes), rows)


def make_run(
    samples: Samples,
    events: tuple[Event, ...],
    *,
    scenario: str | None = None,
    status: Status = Status.COMPLETED,
    message: str = "",
) -> Run:
    last = len(samples.time) - 1
    return Run(
        scenario=scenario,
        status=status,
        message=message,
        events=events,
        time=float(samples.time[last]),
        modes={a: samples.mode_of(a)[last] for a in samples.automata},
        values={v: float(samples[v][last]) for v in samples.variables},
        samples=samples,
    )


def circle_run(radius: float = 1.0, *, scenario: str | None = None, status: Status = Status.COMPLETED, message: str = "") -> Run:
    """Half a circle in mode Moving, a jump at t=pi, then half a circle in mode Turning."""
    t1 = np.linspace(0.0, np.pi, 40)
    t2 = np.linspace(np.pi, 2 * np.pi, 40)
    t = np.concatenate([t1, t2])  # pi appears twice: before and after the jump
    columns = {"x": radius * np.cos(t), "y": radius * np.sin(t), "phi": t + np.pi / 2}
    modes = {"Controller": ["Moving"] * 40 + ["Turning"] * 40}
    events = (Event(float(np.pi), "Controller", "Moving", "Turning"),)
    return make_run(make_samples(t, columns, modes), events, scenario=scenario, status=status, message=message)


def ball_run(*, status: Status = Status.COMPLETED, message: str = "") -> Run:
    """A 1-D bouncing ball: falls from h=1, bounces at t=0.45 (v reset), rises."""
    tb = np.sqrt(2 / 9.81)
    t1 = np.linspace(0.0, tb, 30)
    t2 = np.linspace(tb, 2 * tb, 30)
    v_after = 0.8 * 9.81 * tb
    h = np.concatenate([1 - 9.81 * t1**2 / 2, v_after * (t2 - tb) - 9.81 * (t2 - tb) ** 2 / 2])
    v = np.concatenate([-9.81 * t1, v_after - 9.81 * (t2 - tb)])
    modes = {"Ball": ["Fall"] * 30 + ["Rise"] * 30}
    events = (Event(float(tb), "Ball", "Fall", "Rise"),)
    return make_run(make_samples(np.concatenate([t1, t2]), {"h": h, "v": v}, modes), events, status=status, message=message)


def assert_png(path) -> None:
    assert path.is_file()
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC
    assert len(data) > 10_000  # a real figure, not an empty canvas


def test_plane_figure_is_a_png(tmp_path):
    target = tmp_path / "robot.png"
    plot_runs([circle_run()], target, automata=ROBOT, title="Robot")
    assert_png(target)


def test_three_initial_conditions_with_a_failed_run(tmp_path):
    runs = [
        circle_run(1.0, scenario="near"),
        circle_run(2.0, scenario="far"),
        circle_run(3.0, scenario="stuck", status=Status.ZENO, message="too many jumps at t=3.14"),
    ]
    target = tmp_path / "fig13.png"
    plot_runs(runs, target, automata=ROBOT)
    assert_png(target)


def test_time_figure_for_a_system_without_plane(tmp_path):
    target = tmp_path / "ball.png"
    plot_runs([ball_run()], target, automata=BALL)
    assert_png(target)


def test_failed_time_run_renders(tmp_path):
    target = tmp_path / "ball_zeno.png"
    plot_runs([ball_run(status=Status.ZENO, message="jump times accumulate")], target, automata=BALL)
    assert_png(target)


def test_many_variables_are_grouped(tmp_path):
    t = np.linspace(0, 1, 20)
    columns = {f"v{i}": np.sin(t * i) for i in range(12)}
    run = make_run(make_samples(t, columns, {"A": ["Only"] * 20}), ())
    target = tmp_path / "many.png"
    plot_runs([run], target, automata={"A": ["Only"]})
    assert_png(target)


@pytest.mark.parametrize(("suffix", "magic"), [(".svg", b"<?xml"), (".pdf", b"%PDF")])
def test_format_follows_the_extension(tmp_path, suffix, magic):
    target = tmp_path / f"robot{suffix}"
    plot_runs([circle_run()], target, automata=ROBOT)
    assert target.read_bytes().startswith(magic)


def test_unknown_extension_raises_and_writes_nothing(tmp_path):
    target = tmp_path / "robot.bmpx"
    with pytest.raises(OutputError):
        plot_runs([circle_run()], target, automata=ROBOT)
    assert list(tmp_path.iterdir()) == []


def test_missing_folder_raises(tmp_path):
    target = tmp_path / "no" / "such" / "robot.png"
    with pytest.raises(OutputError):
        plot_runs([circle_run()], target, automata=ROBOT)
    assert not (tmp_path / "no").exists()


def test_existing_file_is_replaced_whole(tmp_path):
    target = tmp_path / "robot.png"
    target.write_bytes(b"old")
    plot_runs([circle_run()], target, automata=ROBOT)
    assert_png(target)
    assert [p.name for p in tmp_path.iterdir()] == ["robot.png"]  # no temporary file left


def test_empty_run_list_is_refused(tmp_path):
    with pytest.raises(ValueError):
        plot_runs([], tmp_path / "none.png", automata=ROBOT)


def test_stretches_skip_the_jump_segment_and_use_the_later_mode():
    time = np.array([0.0, 1.0, 2.0, 2.0, 3.0, 4.0])
    modes = ["A", "A", "A", "B", "B", "B"]
    assert _stretches(time, modes) == [("A", 0, 2), ("B", 3, 5)]
    # a mode change without a duplicated instant: the segment takes the later sample's mode
    assert _stretches(np.array([0.0, 1.0, 2.0]), ["A", "B", "B"]) == [("B", 0, 2)]


def test_non_finite_run_renders(tmp_path):
    t = np.linspace(0.0, 1.0, 10)
    x = np.exp(8 * t)
    x[-1] = np.inf
    samples = make_samples(t, {"x": x, "y": t, "phi": t}, {"Controller": ["Moving"] * 10})
    run = make_run(samples, (), status=Status.NON_FINITE, message="x became infinite")
    target = tmp_path / "inf.png"
    plot_runs([run, circle_run()], target, automata=ROBOT)
    assert_png(target)


def test_a_mode_name_has_one_colour_in_every_panel_and_automaton():
    import hybridlang
    from hybridlang.output.plot import _context

    model = hybridlang.loads(
        """system S
horizon 2
var x = 0
automaton A { initial mode Off { flow { x' = 1 }; jump On when x >= 1 }; mode On { } }
automaton B { initial mode On { jump Idle when x >= 0.5 }; mode Idle { } }
"""
    )
    run = model.simulate()
    ctx = _context([run], model.automata)
    a, b = ctx.colours["A"], ctx.colours["B"]
    assert a["On"] == b["On"]  # one name, one colour
    assert len({a["Off"], a["On"], b["Idle"]}) == 3  # two names never share one
    # the same colours whatever the runs show (declaration order, not order of appearance)
    assert _context([], model.automata).colours == ctx.colours


def test_a_counterexample_plot_is_titled_with_its_property_and_marks_the_instant(tmp_path):
    import hybridlang
    from hybridlang.output.plot import figure_of

    model = hybridlang.loads(
        "system S\nhorizon 3\nvar x = 0\nvar y = 0\n"
        "automaton A { initial mode Go { flow { x' = 1; y' = 0.5 }; jump Stop when x >= 2 }; mode Stop { } }\n"
    )
    run = model.simulate()
    fig = figure_of([run], automata=model.automata, title="S: property p fails at t = 1.5", mark=(1.5, "p fails at t = 1.5"))
    assert fig._suptitle.get_text() == "S: property p fails at t = 1.5"
    plane, *timed = fig.axes
    # a red star in the plane at the run's state then (x = 1.5, y = 0.75), a red line at t = 1.5 in every time panel
    stars = [ln for ln in plane.lines if ln.get_marker() == "*"]
    assert len(stars) == 1 and stars[0].get_xdata()[0] == pytest.approx(1.5) and stars[0].get_ydata()[0] == pytest.approx(0.75)
    for ax in timed:
        marks = [ln for ln in ax.lines if ln.get_linestyle() == "--" and ln.get_color() == "red"]
        assert len(marks) == 1 and list(marks[0].get_xdata()) == [1.5, 1.5]
    assert any("p fails at t = 1.5" in t.get_text() for t in plane.texts)


def test_plot_vars_draws_the_named_variables_and_lets_against_time(tmp_path):
    import io

    import hybridlang
    from hybridlang import cli
    from hybridlang.output.plot import figure_of

    spec = "system S\nhorizon 2\nvar x = 0\nvar y = 0\nlet speed = 2 * x\nautomaton A { initial mode M { flow { x' = 1; y' = 1 } } }\n"
    model = hybridlang.loads(spec)
    run = model.simulate()
    fig = figure_of([run], automata=model.automata, variables=["speed", "y"])
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels[:2] == ["speed", "y"]  # the time layout, although x and y would give the plane
    (line,) = fig.axes[0].lines[:1]
    assert np.allclose(line.get_ydata(), 2 * run.samples["x"])
    with pytest.raises(KeyError, match="variable or let names: x, y, speed"):
        figure_of([run], automata=model.automata, variables=["nope"])
    path = tmp_path / "s.ha"
    path.write_text(spec)
    out, err = io.StringIO(), io.StringIO()
    assert cli.run(["simulate", str(path), "--plot", str(tmp_path / "p.png"), "--plot-vars", "speed"], out, err) == 0
    assert (tmp_path / "p.png").read_bytes().startswith(b"\x89PNG")
    err = io.StringIO()
    assert cli.run(["simulate", str(path), "--plot", str(tmp_path / "q.png"), "--plot-vars", "sped"], io.StringIO(), err) == 2
    assert "--plot-vars: no variable or let 'sped' (variables and lets: x, y, speed)" in err.getvalue()
    assert not (tmp_path / "q.png").exists()


def test_an_ensemble_plot_has_the_envelope_the_final_states_and_the_failures(tmp_path):
    import hybridlang
    from hybridlang.output.plot import ensemble_figure, plot_ensemble

    model = hybridlang.loads(
        "system F\nhorizon 3\nvar x = 0 in [-1, 1]\nvar v = 1 in [0.5, 1.5]\n"
        "automaton A { initial mode Go { flow { x' = v }; invariant x <= 2.5 } }\n"
    )
    # (the grid avoids x0 + 3 v = 2.5 exactly: a run that reaches the boundary at the horizon is a corner)
    initial = np.array([[x0, v0] for x0 in np.linspace(-0.99, 0.99, 10) for v0 in np.linspace(0.5, 1.5, 10)])
    result = model.simulate_many(initial)
    # x0 + 3 v > 2.5: the invariant fails before the horizon
    assert int((~result.ok).sum()) == int((initial[:, 0] + 3 * initial[:, 1] > 2.5).sum())
    runs = [model.simulate(set={"x": x0, "v": v0}) for x0, v0 in initial[::7]]
    fig = ensemble_figure(result, runs, automata=model.automata, title="F")
    x_panel, v_panel, hist = fig.axes
    assert x_panel.get_ylabel() == "x" and v_panel.get_ylabel() == "v"
    # the histogram counts every run once: completed in blue, failed in red
    heights = sum(p.get_height() for p in hist.patches)
    assert heights == len(result)
    red = [line for line in x_panel.lines if line.get_color() == "red"]
    assert len(red) == sum(1 for r in runs if not r.ok) > 0
    plot_ensemble(result, runs, tmp_path / "e.png", automata=model.automata, title="F")
    assert (tmp_path / "e.png").read_bytes().startswith(b"\x89PNG")
