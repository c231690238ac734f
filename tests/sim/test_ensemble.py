"""Ensembles (Model.sample / simulate_many / simulate --sample) against the single-run simulator.

The truth is the single-run simulator on the same initial state (itself tested against closed
forms in test_simulator.py and test_paper.py): every run must end in the same status and mode
sequences, at the same time, in the same state to 1e-6.
"""

from __future__ import annotations

import io
import json
import math

import numpy as np
import pytest
from paths import ROOT

import hybridlang
from hybridlang.cli import run as cli_run
from hybridlang.sim.ensemble.lockstep import sample_initial
from hybridlang.sim.result import Status

SPECS = ROOT / "specs"
EXAMPLES = ROOT / "docs" / "examples"
BENCH_SPECS = ROOT / "bench" / "specs"


def assert_matches_single_runs(model, result, tol=1e-6):
    for i in range(len(result)):
        run = model.simulate(
            set=dict(zip(result.variables, result.initial[i].tolist())),
            params=dict(zip(result.parameters, result.params[i].tolist())),
            dt=0,
        )
        assert result.status[i] is run.status, (i, result.messages[i], run.message)
        for automaton in result.automata:
            assert list(result.mode_sequence(i, automaton)) == run.mode_sequence(automaton), (i, automaton)
        assert abs(result.time[i] - run.time) <= tol, i
        for j, name in enumerate(result.variables):
            assert abs(result.final[i, j] - run.values[name]) <= tol, (i, name, result.final[i, j], run.values[name])
        assert len(result.events[i]) == len(run.events)
        for a, b in zip(result.events[i], run.events):
            assert (a.automaton, a.source, a.target) == (b.automaton, b.source, b.target)
            assert abs(a.time - b.time) <= tol


@pytest.mark.parametrize("spec, n", [("parking_ideal.ha", 60), ("parking.ha", 30)])
def test_parking_samples_equal_single_runs(spec, n):
    model = hybridlang.load(SPECS / spec)
    result = model.sample(n, seed=3)
    assert len(result) == n
    assert_matches_single_runs(model, result)
    # the draws are inside the declared initial set, and spread over it
    x = result.initial[:, result.variables.index("x")]
    assert x.min() >= -0.05 and x.max() <= 0.05 and x.max() - x.min() > 0.05


def test_following_scenarios_in_lockstep():
    model = hybridlang.load(SPECS / "following.ha")
    rows = []
    for name in model.scenarios:
        initial, _ = model.nominal(name)
        rows.append([initial[v] for v in model.variables])
    result = model.simulate_many(np.array(rows))
    assert_matches_single_runs(model, result)
    assert all(s is Status.COMPLETED for s in result.status)


def test_ball_bounces_match_closed_form():
    model = hybridlang.load(BENCH_SPECS / "ball20.ha")
    heights = np.array([[10.0, 0.0], [8.0, 0.0], [10.0, 3.0]])
    result = model.simulate_many(heights)
    assert_matches_single_runs(model, result)
    # first run: impacts at t_k = t_1 + 2 v_1 (e + ... + e^(k-1)) / g, v_1 = sqrt(2 g h0)
    g, e, v1 = 9.81, 0.9, math.sqrt(2 * 9.81 * 10.0)
    times = [math.sqrt(2 * 10.0 / g)]
    for k in range(1, 20):
        times.append(times[-1] + 2 * v1 * e**k / g)
    assert [ev.time for ev in result.events[0]] == pytest.approx(times, abs=1e-7)


def test_zeno_ball_is_reported_per_run():
    model = hybridlang.load(EXAMPLES / "ball.ha")
    result = model.simulate_many(np.array([[1.0, 0.0], [2.0, 0.0]]))
    assert_matches_single_runs(model, result)
    assert all(s is Status.ZENO for s in result.status)


def test_parameters_are_sampled_and_time_dependent_flows():
    model = hybridlang.load(EXAMPLES / "thermostat.ha")
    result = model.sample(25, seed=11)
    k = result.params[:, result.parameters.index("k")]
    assert k.min() >= 0.09 and k.max() <= 0.11 and k.max() - k.min() > 0.005
    assert_matches_single_runs(model, result)
    tank = hybridlang.load(EXAMPLES / "tank.ha")
    assert_matches_single_runs(tank, tank.sample(10, seed=1))


def test_a_guard_that_holds_only_inside_a_step_is_taken():
    """x = x0 + sin(t) peaks at x0 + 1 inside a step: its ends hide the crossing of 0.999, which
    the interior look of each step finds (as the single-run simulator's scan_step does)."""
    model = hybridlang.loads("""system Peak
horizon 5
var x = 0
automaton A { initial mode P { flow { x' = cos(time) }; jump Hit when x >= 0.999 }
              mode Hit { } }""")
    starts = [0.0, 0.0005, -0.5, 0.5, 0.0]
    result = model.simulate_many(np.array([[x0] for x0 in starts]))
    assert_matches_single_runs(model, result)
    assert [ev.time for ev in result.events[0]] == pytest.approx([math.asin(0.999)], abs=1e-6)
    assert [ev.time for ev in result.events[1]] == pytest.approx([math.asin(0.9985)], abs=1e-6)
    assert result.events[2] == ()  # peaks at 0.5
    assert [ev.time for ev in result.events[3]] == pytest.approx([math.asin(0.499)], abs=1e-6)
    assert result.mode_sequence(0, "A") == ("P", "Hit")


VECTOR_FUNCTIONS = """
system Functions
horizon 6
param k = 1 in [0.5, 1.5]
var x = 1 in [0.5, 2]
var y = 0
var c = 0
automaton A {
  initial mode Up {
    flow { x' = if x > 1.2 then -k * x ^ 1.5 else -min(1.5, max(0.2, sqrt(abs(x)))); y' = atan2(x, 1 + time) + exp(-x) * cos(y) }
    jump Down when y >= 1 or (x <= 0.7 and time > 0.5 and c < 3) do { c := c + 1; y := y / 2 }
  }
  mode Down {
    flow { x' = log(1 + x * x) / 4; y' = -tan(0.3) * sin(y) - 0.2 }
    invariant y >= -1
    jump Up when y <= 0 and x >= 0 do { c := c + 1 }
  }
}
"""


def test_vectorized_functions_and_branches_match():
    model = hybridlang.loads(VECTOR_FUNCTIONS)
    result = model.sample(30, seed=5)
    assert_matches_single_runs(model, result)
    assert max(len(ev) for ev in result.events) >= 2


INVARIANT_FAILURE = """
system Leaves
horizon 2
var x = 0 in [-1, 1]
automaton A {
  initial mode Run {
    flow { x' = 1 }
    invariant x <= 0.5
  }
}
"""


def test_failures_carry_status_and_initial_state():
    model = hybridlang.loads(INVARIANT_FAILURE)
    result = model.sample(20, seed=2)
    assert_matches_single_runs(model, result)
    assert all(s is Status.INVARIANT for s in result.status)
    x0 = result.initial[:, 0]
    assert result.time == pytest.approx(np.maximum(0.5 - x0, 0.0), abs=1e-9)


def test_other_methods_run_per_trajectory():
    model = hybridlang.load(EXAMPLES / "thermostat.ha")
    result = model.sample(5, seed=1, method="RK45", until=20)
    for i in range(5):
        run = model.simulate(
            set=dict(zip(result.variables, result.initial[i])),
            params=dict(zip(result.parameters, result.params[i])),
            method="RK45",
            until=20,
            dt=0,
        )
        assert result.final[i].tolist() == [run.values[v] for v in result.variables]


def test_two_jobs_give_the_same_runs(small_chunks):
    model = hybridlang.load(SPECS / "parking_ideal.ha")
    one = model.sample(16, seed=7)
    two = model.sample(16, seed=7, jobs=2)
    assert np.array_equal(one.initial, two.initial)
    assert np.allclose(one.final, two.final, rtol=0, atol=1e-12)
    assert one.status == two.status


def test_sampling_is_seeded_and_keeps_nominal_values():
    model = hybridlang.load(SPECS / "parking.ha")
    a, _ = sample_initial(model.system, 5, 1)
    b, _ = sample_initial(model.system, 5, 1)
    assert np.array_equal(a, b)
    assert np.all(a[:, model.variables.index("a1")] == 1.0)  # no declared set: nominal


def cli(*argv):
    out, err = io.StringIO(), io.StringIO()
    return cli_run(list(argv), out, err), out.getvalue(), err.getvalue()


def test_cli_sample_summary_and_files(tmp_path):
    spec = str(SPECS / "parking_ideal.ha")
    csv_path, json_path = tmp_path / "runs.csv", tmp_path / "runs.json"
    code, out, err = cli("simulate", spec, "--sample", "12", "--seed", "4", "--out", str(csv_path))
    assert code == 0, err
    assert "ensemble of 12 runs" in out and "at_rest 12" in out
    assert "Steering -> Moving -> Turning -> Moving -> Turning -> Moving -> Stationary" in out
    rows = csv_path.read_text().splitlines()
    assert len(rows) == 13 and rows[0].startswith("run,status,time,")
    code, out, err = cli(
        "simulate",
        spec,
        "--sample",
        "12",
        "--seed",
        "4",
        "--out",
        str(json_path),
        "--set",
        "phi=0",
        "--set",
        "x=0",
        "--set",
        "y=0",
    )
    assert code == 0, err
    data = json.loads(json_path.read_text())
    assert len(data["runs"]) == 12 and all(r["initial"]["phi"] == 0 for r in data["runs"])
    assert data["runs"][0]["final"]["values"]["x"] == pytest.approx(14, abs=1e-6)


def test_cli_sample_failures_exit_1(tmp_path):
    spec = tmp_path / "leaves.ha"
    spec.write_text(INVARIANT_FAILURE)
    code, out, err = cli("simulate", str(spec), "--sample", "3")
    assert code == 1
    assert "3 runs failed" in out and "invariant" in out and "x = " in out
    assert "Traceback" not in err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--sample", "0"], "must be at least 1"),
        (["--sample", "3", "--scenario", "x"], "cannot be combined with --scenario"),
        (["--jobs", "2"], "--jobs works with --sample"),
        (["--sample", "3", "--set", "nope=1"], "unknown variable"),
        (["--sample", "3", "--out", "x.txt"], "--out takes a .json or .csv file"),
    ],
)
def test_cli_sample_usage_errors(argv, message, capsys):
    code, out, err = cli("simulate", str(SPECS / "parking_ideal.ha"), *argv)
    err += capsys.readouterr().err  # argparse's own errors go to sys.stderr
    assert code == 2
    assert message in err and "Traceback" not in err


def test_the_lockstep_tableau_is_scipys_dop853():
    from scipy.integrate import DOP853

    from hybridlang.sim.ensemble import tableau

    assert tableau.N_STAGES == DOP853.n_stages and tableau.ERROR_ESTIMATOR_ORDER == DOP853.error_estimator_order
    for name in ("A", "B", "C", "E3", "E5", "D", "A_EXTRA", "C_EXTRA"):
        assert np.array_equal(getattr(tableau, name), getattr(DOP853, name)), name


def test_an_ensemble_on_the_command_line_does_not_import_scipy_integrate():
    # (its import is the largest part of the command's start; the lockstep never uses it)
    import subprocess
    import sys

    code = (
        "import sys; from hybridlang.cli import run; import io; "
        f"rc = run(['simulate', {str(SPECS / 'parking_ideal.ha')!r}, '--sample', '5', '-q'], io.StringIO(), io.StringIO()); "
        "print(rc, 'scipy.integrate' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    assert out.split() == ["0", "False"]


def test_the_summary_counts_each_automatons_mode_sequences_over_the_runs():
    from collections import Counter

    from hybridlang.output.ensembles import _sequence_counts, format_summary

    result = hybridlang.load(SPECS / "parking_ideal.ha").sample(30, seed=2)
    counts = _sequence_counts(result)
    for automaton in result.automata:
        assert counts[automaton] == Counter(result.mode_sequence(i, automaton) for i in range(30))
        assert sum(counts[automaton].values()) == 30
    # every run parks: the controller's seven phases, then at rest (README, "The paper's robots")
    (controller,) = counts["Controller"]
    assert len(controller) == 8 and counts["Controller"][controller] == 30
    assert f"mode sequences of Controller (1 distinct):\n          30  {' -> '.join(controller)}" in format_summary(
        result, seed=2, jobs=1
    )


def test_the_crossing_patterns_group_the_runs_as_unique_does():
    """ensemble.crossings._patterns (a stable sort by both bit masks) against np.unique of the
    stacked masks: the same pairs in the same order, each with its runs in ascending order."""
    from hybridlang.sim.ensemble.crossings import _patterns

    rng = np.random.default_rng(5)
    for m in (0, 1, 2, 7, 300):
        hits = rng.integers(0, 4, size=m) << rng.integers(0, 60, size=m)
        befores = rng.integers(0, 3, size=m)
        got = _patterns(hits, befores)
        if not m:
            assert got == {}
            continue
        pairs, inverse = np.unique(np.stack([hits, befores]), axis=1, return_inverse=True)
        want = {tuple(p): np.flatnonzero(inverse.reshape(-1) == j) for j, p in enumerate(pairs.T.tolist())}
        assert list(got) == list(want)
        assert all(np.array_equal(got[key], want[key]) for key in want)
