"""The command line ``hybridlang simulate``, run for real through subprocess.

Every call goes through ``hl`` below, which runs ``python -m hybridlang`` in a temporary folder and
asserts that nothing it printed is a traceback or an internal error. The small specs have closed
forms (thermostat, clock, bouncing ball) so that the numbers the CLI prints and writes are checked
against an independent truth, not against another run of the same code.
"""

from __future__ import annotations

import csv
import importlib.metadata
import json
import math
import os
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
from paths import ROOT

SPECS = ROOT / "specs"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
EVENT_KEYS = {"time", "automaton", "from", "to"}

# ---------------------------------------------------------------- the small specs and their closed forms

# Off: x' = -k x from 22 down to 18; On: x' = k (30 - x) from 18 up to 22.
THERMO = """\
system Thermo
param k = 0.5
const lo = 18
const hi = 22
const heat = 30
horizon 10
automaton Heater {
  var x = 22
  initial mode Off {
    flow { x' = -k * x }
    jump On when x <= lo
  }
  mode On {
    flow { x' = k * (heat - x) }
    jump Off when x >= hi
  }
}
"""
T_OFF = math.log(22 / 18)  # dwell in Off, times 1/k
T_ON = math.log((30 - 18) / (30 - 22))  # dwell in On, times 1/k


def thermo_events(k: float, until: float) -> list[tuple[float, str, str]]:
    events, t, mode = [], 0.0, "Off"
    while True:
        t += (T_OFF if mode == "Off" else T_ON) / k
        if t >= until:
            return events
        target = "On" if mode == "Off" else "Off"
        events.append((t, mode, target))
        mode = target


def thermo_value(k: float, until: float) -> float:
    events = thermo_events(k, until)
    start = events[-1][0] if events else 0.0
    mode = events[-1][2] if events else "Off"
    s = until - start
    return 22 * math.exp(-k * s) if mode == "Off" else 30 - 12 * math.exp(-k * s)


# A clock reset every 2 s: jumps at 2, 4, 6, ...
CLOCK = """\
system Clock
horizon 7
automaton Timer {
  var t = 0
  var c = 0
  initial mode Tick {
    flow { t' = 1; c' = 1 }
    jump Tick when c >= 2 do { c := 0 }
  }
}
"""

# Dropped from h0 = 5 with g = 10: first bounce at t1 = 1 with speed 10; each flight after a bounce
# lasts 2 c^n, so bounces at 1, 2.6, 3.88, ... accumulating at 1 + 2 c / (1 - c) = 9.
BALL = """\
system Ball
param g = 10
param c = 0.8
horizon 3
automaton Ball {
  var h = 5
  var v = 0
  initial mode Fly {
    flow { h' = v; v' = -g }
    jump Fly when h <= 0 and v < 0 do { v := -c * v }
  }
}
"""

INVARIANT = """\
system Inv
horizon 5
automaton Tank {
  var x = 0
  initial mode Filling {
    flow { x' = 2 }
    invariant x <= 3
  }
}
"""

BLOW_UP = """\
system Blow
horizon 2
automaton A {
  var x = 1
  initial mode M {
    flow { x' = x^2 }
  }
}
"""

SQRT_NEGATIVE = """\
system Sq
horizon 3
automaton A {
  var x = 1
  var y = 0
  initial mode M {
    flow { x' = -1; y' = sqrt(x) }
  }
}
"""

ZERO_TIME_LOOP = """\
system Loop
horizon 1
automaton A {
  var x = 0
  initial mode P {
    jump Q when x >= 0
  }
  mode Q {
    jump P when x >= 0
  }
}
"""

# Line 5, column 17: the undefined name y.
UNDEFINED_NAME = """\
system Bad
automaton A {
  var x = 0
  initial mode M {
    flow { x' = y + 1 }
  }
}
"""


# ---------------------------------------------------------------- helpers


def hl(*args, cwd: Path, rc: int | None = None) -> subprocess.CompletedProcess:
    """Run ``python -m hybridlang ARGS`` in ``cwd``; never a traceback, never an internal error."""
    env = {k: v for k, v in os.environ.items() if k != "HYBRIDLANG_DEBUG"}
    # the package of this checkout, not whichever copy happens to be installed in the environment
    env["PYTHONPATH"] = str(SPECS.parent) + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.run(
        [sys.executable, "-m", "hybridlang", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=180,
        env=env,
    )
    shown = f"exit {proc.returncode}\n--- stdout\n{proc.stdout}\n--- stderr\n{proc.stderr}"
    assert "Traceback" not in proc.stdout and "Traceback" not in proc.stderr, shown
    assert "internal error" not in proc.stderr, shown
    if rc is not None:
        assert proc.returncode == rc, shown
    return proc


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def only_files(folder: Path) -> set[str]:
    """The names of everything in ``folder`` (a left-over temporary file shows up here)."""
    return {p.name for p in folder.iterdir()}


def failure_reason(proc: subprocess.CompletedProcess) -> str:
    """The one-line reason of a failed run (exit 1) on stderr."""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("hybridlang:"), proc.stderr
    return lines[0]


def usage_reason(proc: subprocess.CompletedProcess) -> str:
    """The reason of a usage error (exit 2): the last line of stderr, an ``error:`` line."""
    lines = proc.stderr.strip().splitlines()
    assert lines and "error:" in lines[-1], proc.stderr
    return lines[-1]


def time_in(message: str, after: str = "t = ") -> float:
    match = re.search(re.escape(after) + r"([-+0-9.eE]+)", message)
    assert match, message
    return float(match.group(1))


TABLE_ROW = re.compile(r"^\s+(-?\d+\.\d{6})\s+(\S+)\s+(\S+) -> (\S+)$")


def table_events(stdout: str) -> list[tuple[float, str, str, str]]:
    return [(float(m[1]), m[2], m[3], m[4]) for m in map(TABLE_ROW.match, stdout.splitlines()) if m]


def event_times(run: dict) -> list[float]:
    return [e["time"] for e in run["events"]]


def grid_of(run: dict) -> list[float]:
    """The sample times without the two samples (before and after) of each jump: the --dt grid and the end."""
    rest = Counter(run["samples"]["time"])
    for t in event_times(run):
        assert rest[t] >= 2, f"jump at t = {t!r} not sampled before and after"
        rest[t] -= 2
    return sorted(rest.elements())


def is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


@pytest.fixture(scope="module")
def thermo(tmp_path_factory):
    """One nominal thermostat run, shared: its folder, stdout and JSON output (dt 0.05)."""
    folder = tmp_path_factory.mktemp("thermo")
    write(folder, "thermo.ha", THERMO)
    proc = hl("simulate", "thermo.ha", "--dt", "0.05", "--out", "run.json", cwd=folder, rc=0)
    return folder, proc.stdout, json.loads((folder / "run.json").read_text())


# ---------------------------------------------------------------- the table and the JSON file


def test_thermostat_jumps_follow_the_closed_form(thermo):
    _, _, data = thermo
    (run,) = data["runs"]
    expected = thermo_events(0.5, 10)
    assert len(expected) == 16
    assert [(e["from"], e["to"]) for e in run["events"]] == [(a, b) for _, a, b in expected]
    assert event_times(run) == pytest.approx([t for t, _, _ in expected], abs=1e-6)
    assert {e["automaton"] for e in run["events"]} == {"Heater"}
    assert run["final"]["time"] == pytest.approx(10)  # the spec's horizon
    assert run["final"]["modes"] == {"Heater": "Off"}
    assert run["final"]["values"]["x"] == pytest.approx(thermo_value(0.5, 10), abs=1e-6)


def test_json_schema(thermo):
    _, _, data = thermo
    assert set(data) == {"runs"} and isinstance(data["runs"], list) and len(data["runs"]) == 1
    run = data["runs"][0]
    assert {"scenario", "events", "final", "samples"} <= set(run)
    assert run["scenario"] is None
    assert isinstance(run["events"], list) and run["events"]
    for event in run["events"]:
        assert set(event) == EVENT_KEYS
        assert is_number(event["time"])
        assert all(isinstance(event[k], str) for k in ("automaton", "from", "to"))
    final = run["final"]
    assert set(final) == {"time", "modes", "values"}
    assert is_number(final["time"])
    assert final["modes"] == {"Heater": "Off"}
    assert set(final["values"]) == {"x"} and all(is_number(v) for v in final["values"].values())
    samples = run["samples"]
    assert isinstance(samples["time"], list) and all(is_number(t) for t in samples["time"])
    assert samples["time"] == sorted(samples["time"])
    assert samples["time"][0] == 0 and samples["time"][-1] == pytest.approx(final["time"])
    for name in final["values"]:
        assert len(samples[name]) == len(samples["time"]) and all(is_number(v) for v in samples[name])
    assert samples["x"][0] == 22 and samples["x"][-1] == pytest.approx(final["values"]["x"])


def test_table_matches_the_json_events(thermo):
    _, stdout, data = thermo
    (run,) = data["runs"]
    rows = table_events(stdout)
    assert len(rows) == len(run["events"]) == 16
    for (t, automaton, source, target), event in zip(rows, run["events"], strict=True):
        assert (automaton, source, target) == (event["automaton"], event["from"], event["to"])
        assert t == pytest.approx(event["time"], abs=1e-6)
    # the final modes and values
    assert re.search(r"final at t = 10\.0+: Heater = Off", stdout), stdout
    shown = re.search(r"^\s+x\s+=\s+(\S+)$", stdout, re.M)
    assert shown and float(shown[1]) == pytest.approx(thermo_value(0.5, 10), rel=1e-8)
    assert "wrote run.json" in stdout


def test_samples_on_the_dt_grid_and_twice_at_each_jump(thermo):
    _, _, data = thermo
    (run,) = data["runs"]
    times, xs = run["samples"]["time"], run["samples"]["x"]
    counts = Counter(times)
    jumps = event_times(run)
    for t in jumps:
        assert counts[t] >= 2, t
        # the state at the jump instant: on the switching threshold
        assert xs[times.index(t)] == pytest.approx(18 if t in jumps[::2] else 22, abs=1e-6)
    assert grid_of(run) == pytest.approx([0.05 * i for i in range(200)] + [10.0], abs=1e-9)
    assert len(times) == 200 + 1 + 2 * len(jumps)


def test_table_columns_are_aligned(thermo):
    _, stdout, _ = thermo
    lines = stdout.splitlines()
    header = next(line for line in lines if line.strip().startswith("time"))
    row = next(line for line in lines if TABLE_ROW.match(line))
    assert header.index("automaton") == row.index("Heater")
    assert header.index("jump") == row.index("Off -> On")


# ---------------------------------------------------------------- CSV and plots


def test_csv_and_png(tmp_path, thermo):
    _, _, data = thermo
    (run,) = data["runs"]
    write(tmp_path, "thermo.ha", THERMO)
    proc = hl("simulate", "thermo.ha", "--dt", "0.05", "--out", "run.csv", "--plot", "fig.png", cwd=tmp_path, rc=0)
    assert "wrote run.csv" in proc.stdout and "wrote fig.png" in proc.stdout
    with open(tmp_path / "run.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    header = (tmp_path / "run.csv").read_text().splitlines()[0].split(",")
    assert {"time", "Heater.mode", "x"} <= set(header)
    assert len(rows) == len(run["samples"]["time"])
    assert [float(r["time"]) for r in rows] == pytest.approx(run["samples"]["time"], abs=1e-12)
    assert [float(r["x"]) for r in rows] == pytest.approx(run["samples"]["x"], abs=1e-9)
    # the mode column switches exactly at the jumps
    modes = [r["Heater.mode"] for r in rows]
    assert modes[0] == "Off" and modes[-1] == "Off"
    switches = [float(rows[i]["time"]) for i in range(1, len(rows)) if modes[i] != modes[i - 1]]
    assert switches == pytest.approx(event_times(run), abs=1e-12)
    png = (tmp_path / "fig.png").read_bytes()
    assert png[:8] == PNG_MAGIC and len(png) > 10_000
    assert only_files(tmp_path) == {"thermo.ha", "run.csv", "fig.png"}  # no temporary file left


# ---------------------------------------------------------------- each flag has its effect


def test_clock_dt_gives_the_sample_grid(tmp_path):
    write(tmp_path, "clock.ha", CLOCK)
    hl("simulate", "clock.ha", "--dt", "0.5", "--out", "c.json", cwd=tmp_path, rc=0)
    (run,) = json.loads((tmp_path / "c.json").read_text())["runs"]
    assert event_times(run) == pytest.approx([2, 4, 6], abs=1e-9)
    assert [(e["from"], e["to"]) for e in run["events"]] == [("Tick", "Tick")] * 3
    times, cs = run["samples"]["time"], run["samples"]["c"]
    for t in event_times(run):
        first = times.index(t)
        last = len(times) - 1 - times[::-1].index(t)
        assert last > first  # the jump instant before and after
        assert cs[first] == pytest.approx(2, abs=1e-9) and cs[last] == pytest.approx(0, abs=1e-9)
    assert grid_of(run) == pytest.approx([0.5 * i for i in range(14)] + [7.0], abs=1e-9)
    assert len(times) == 14 + 1 + 6
    assert run["final"]["time"] == 7 and run["final"]["values"] == pytest.approx({"t": 7, "c": 1}, abs=1e-9)


def test_until_and_set_and_the_default_dt(tmp_path):
    write(tmp_path, "clock.ha", CLOCK)
    hl("simulate", "clock.ha", "--until", "5", "--set", "c=0.5", "--out", "c.json", cwd=tmp_path, rc=0)
    (run,) = json.loads((tmp_path / "c.json").read_text())["runs"]
    assert run["final"]["time"] == 5
    assert event_times(run) == pytest.approx([1.5, 3.5], abs=1e-9)  # c starts at 0.5
    assert run["final"]["values"] == pytest.approx({"t": 5, "c": 1.5}, abs=1e-9)
    times = run["samples"]["time"]
    assert run["samples"]["c"][0] == 0.5
    assert grid_of(run) == pytest.approx([0.005 * i for i in range(1000)] + [5.0], abs=1e-9)  # dt = 5 / 1000
    assert len(times) == 1001 + 4


def test_param_changes_the_rate(tmp_path):
    write(tmp_path, "thermo.ha", THERMO)
    proc = hl("simulate", "thermo.ha", "--param", "k=1", "--until", "3", "--out", "k.json", cwd=tmp_path, rc=0)
    (run,) = json.loads((tmp_path / "k.json").read_text())["runs"]
    expected = thermo_events(1.0, 3)
    assert event_times(run) == pytest.approx([t for t, _, _ in expected], abs=1e-6)
    assert run["final"]["values"]["x"] == pytest.approx(thermo_value(1.0, 3), abs=1e-6)
    assert len(table_events(proc.stdout)) == len(expected) == 9


def test_rtol_and_atol_are_used(tmp_path, thermo):
    _, _, tight = thermo
    write(tmp_path, "thermo.ha", THERMO)
    hl("simulate", "thermo.ha", "--rtol", "1e-4", "--atol", "1e-6", "--out", "loose.json", cwd=tmp_path, rc=0)
    (run,) = json.loads((tmp_path / "loose.json").read_text())["runs"]
    exact = thermo_value(0.5, 10)
    loose_x = run["final"]["values"]["x"]
    assert loose_x == pytest.approx(exact, abs=1e-2)
    assert event_times(run) == pytest.approx([t for t, _, _ in thermo_events(0.5, 10)], abs=1e-2)
    # the tolerances had an effect: the loose run is not the default (1e-9 / 1e-12) one
    assert loose_x != tight["runs"][0]["final"]["values"]["x"]


@pytest.mark.parametrize("method", ["RK45", "Radau"])
def test_methods_agree_on_the_jump_times(tmp_path, thermo, method):
    _, _, reference = thermo
    ref = reference["runs"][0]
    write(tmp_path, "thermo.ha", THERMO)
    hl("simulate", "thermo.ha", "--method", method, "--out", "m.json", cwd=tmp_path, rc=0)
    (run,) = json.loads((tmp_path / "m.json").read_text())["runs"]
    assert [(e["from"], e["to"]) for e in run["events"]] == [(e["from"], e["to"]) for e in ref["events"]]
    assert event_times(run) == pytest.approx(event_times(ref), abs=1e-6)
    assert event_times(run) == pytest.approx([t for t, _, _ in thermo_events(0.5, 10)], abs=1e-6)
    # another integrator really ran: not bit for bit the DOP853 result
    assert (event_times(run), run["final"]["values"]) != (event_times(ref), ref["final"]["values"])


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--rtol", "-1"], "rtol"),
        (["--rtol", "tight"], "rtol"),
        (["--atol", "-1e-9"], "atol"),
        (["--atol", "small"], "atol"),
        (["--param", "nope=1"], "nope"),
        (["--set", "nope=1"], "nope"),
    ],
)
def test_bad_option_values_are_usage_errors(tmp_path, args, needle):
    write(tmp_path, "clock.ha", CLOCK)
    proc = hl("simulate", "clock.ha", *args, "--out", "c.json", cwd=tmp_path, rc=2)
    assert needle in usage_reason(proc)
    assert proc.stdout == ""
    assert only_files(tmp_path) == {"clock.ha"}


def test_a_dt_too_small_for_the_horizon_is_a_usage_error(tmp_path):
    write(tmp_path, "clock.ha", CLOCK)
    proc = hl("simulate", "clock.ha", "--dt", "1e-12", cwd=tmp_path, rc=2)
    assert "dt" in usage_reason(proc)


def test_max_jumps_per_instant_stops_a_zero_time_loop(tmp_path):
    write(tmp_path, "loop.ha", ZERO_TIME_LOOP)
    proc = hl("simulate", "loop.ha", "--max-jumps-per-instant", "5", cwd=tmp_path, rc=1)
    reason = failure_reason(proc)
    assert "Zeno" in reason and "5" in reason and time_in(reason) == 0
    rows = table_events(proc.stdout)
    assert 5 <= len(rows) <= 6 and all(t == 0 for t, *_ in rows)  # stopped at the limit, not at 1000


def test_scenario_twice_gives_two_runs(tmp_path):
    proc = hl("simulate", SPECS / "following.ha", "--scenario", "Pa", "--scenario", "Pc", "--out", "f.json", cwd=tmp_path, rc=0)
    runs = json.loads((tmp_path / "f.json").read_text())["runs"]
    assert [r["scenario"] for r in runs] == ["Pa", "Pc"]
    # the initial poses of the paper: Pa0 = (5, 1, -pi/2), Pc0 = (9, 1, -pi/2)
    for run, x0 in zip(runs, (5, 9), strict=True):
        assert run["samples"]["x"][0] == x0 and run["samples"]["y"][0] == 1
        assert run["samples"]["phi"][0] == pytest.approx(-math.pi / 2)
    assert "== scenario Pa" in proc.stdout and "== scenario Pc" in proc.stdout and "Pb" not in proc.stdout


def test_all_scenarios_quietly(tmp_path):
    proc = hl("simulate", SPECS / "following.ha", "--all-scenarios", "--quiet", "--out", "f.json", cwd=tmp_path, rc=0)
    assert proc.stdout == "" and proc.stderr == ""
    runs = json.loads((tmp_path / "f.json").read_text())["runs"]
    assert [r["scenario"] for r in runs] == ["Pa", "Pb", "Pc"]
    assert [r["samples"]["x"][0] for r in runs] == [5, 7, 9]
    for run in runs:
        assert [e["to"] for e in run["events"] if e["automaton"] == "Controller"][:5] == [
            "Moving",
            "Turning",
            "Moving",
            "Turning",
            "Moving",
        ]


def test_unknown_scenario_lists_the_known_ones(tmp_path):
    proc = hl("simulate", SPECS / "following.ha", "--scenario", "Pz", "--out", "f.json", cwd=tmp_path, rc=2)
    reason = usage_reason(proc)
    assert "Pz" in reason and all(name in reason for name in ("Pa", "Pb", "Pc"))
    assert not (tmp_path / "f.json").exists()


def test_allow_imports_outside(tmp_path):
    write(tmp_path, "shared.ha", "const rate = 3\n")
    write(
        tmp_path,
        "sub/main.ha",
        'system Main\nimport "../shared.ha"\nhorizon 1\n'
        "automaton A {\n  var x = 0\n  initial mode M {\n    flow { x' = rate }\n  }\n}\n",
    )
    refused = hl("simulate", "sub/main.ha", cwd=tmp_path, rc=2)
    assert re.search(r"main\.ha:2:\d+: error: .*--allow-imports-outside", refused.stderr), refused.stderr
    proc = hl("simulate", "sub/main.ha", "--allow-imports-outside", "--out", "a.json", cwd=tmp_path, rc=0)
    (run,) = json.loads((tmp_path / "a.json").read_text())["runs"]
    assert run["final"]["values"]["x"] == pytest.approx(3, abs=1e-9)
    assert "final at t = 1" in proc.stdout


# ---------------------------------------------------------------- run-time failures: exit 1, one line


def test_bouncing_ball_bounces_at_the_closed_form_times(tmp_path):
    write(tmp_path, "ball.ha", BALL)
    hl("simulate", "ball.ha", "--out", "b.json", cwd=tmp_path, rc=0)
    (run,) = json.loads((tmp_path / "b.json").read_text())["runs"]
    assert event_times(run) == pytest.approx([1.0, 2.6], abs=1e-6)
    # after the second bounce (speed 6.4), 0.4 s of flight
    assert run["final"]["values"] == pytest.approx({"h": 6.4 * 0.4 - 5 * 0.4**2, "v": 6.4 - 10 * 0.4}, abs=1e-6)


def test_bouncing_ball_is_zeno_over_a_long_horizon(tmp_path):
    write(tmp_path, "ball.ha", BALL)
    proc = hl("simulate", "ball.ha", "--until", "20", cwd=tmp_path, rc=1)
    reason = failure_reason(proc)
    assert "Zeno" in reason and "accumulate" in reason
    assert time_in(reason, "near t = ") == pytest.approx(9, abs=0.05)
    rows = table_events(proc.stdout)
    assert [t for t, *_ in rows[:4]] == pytest.approx([1, 2.6, 3.88, 4.904], abs=1e-6)
    assert all(t < 9 for t, *_ in rows)


def test_invariant_failure_names_mode_time_invariant_and_state(tmp_path):
    write(tmp_path, "inv.ha", INVARIANT)
    reason = failure_reason(hl("simulate", "inv.ha", cwd=tmp_path, rc=1))
    assert "invariant" in reason and "Filling" in reason and "x <= 3" in reason
    assert time_in(reason) == pytest.approx(1.5, abs=1e-6)
    assert time_in(reason.split("state")[-1], "x = ") == pytest.approx(3, abs=1e-6)


def test_blow_up_fails_near_the_escape_time(tmp_path):
    write(tmp_path, "blow.ha", BLOW_UP)
    reason = failure_reason(hl("simulate", "blow.ha", cwd=tmp_path, rc=1))
    assert time_in(reason) == pytest.approx(1, abs=1e-2)  # x = 1 / (1 - t)
    assert "blow up" in reason


def test_sqrt_of_a_negative_number_fails(tmp_path):
    write(tmp_path, "sqrt.ha", SQRT_NEGATIVE)
    reason = failure_reason(hl("simulate", "sqrt.ha", cwd=tmp_path, rc=1))
    assert "sqrt" in reason
    assert time_in(reason) == pytest.approx(1, abs=1e-2)  # x = 1 - t reaches 0 at t = 1


# ---------------------------------------------------------------- output files


def test_out_naming_the_spec_is_refused(tmp_path):
    spec = write(tmp_path, "clock.ha", CLOCK)
    proc = hl("simulate", "clock.ha", "--out", "clock.ha", cwd=tmp_path, rc=2)
    assert "clock.ha" in usage_reason(proc)
    assert spec.read_text() == CLOCK
    assert only_files(tmp_path) == {"clock.ha"}


@pytest.mark.parametrize(
    ("flag", "target", "needle"),
    [
        ("--out", "run.txt", ".json"),  # bad extension
        ("--out", "missing/run.json", "missing"),  # missing folder
        ("--plot", "missing/fig.png", "missing"),
    ],
)
def test_unwritable_outputs_are_usage_errors(tmp_path, flag, target, needle):
    write(tmp_path, "clock.ha", CLOCK)
    proc = hl("simulate", "clock.ha", flag, target, cwd=tmp_path, rc=2)
    assert needle in usage_reason(proc)
    assert only_files(tmp_path) == {"clock.ha"}  # nothing written, no folder made, no temporary file


def test_a_bad_plot_path_writes_nothing(tmp_path):
    write(tmp_path, "clock.ha", CLOCK)
    proc = hl("simulate", "clock.ha", "--out", "run.json", "--plot", "fig.jpg", cwd=tmp_path, rc=2)
    assert ".jpg" in usage_reason(proc)
    assert only_files(tmp_path) == {"clock.ha"}


# ---------------------------------------------------------------- spec and usage errors


def test_spec_error_points_at_the_source(tmp_path):
    write(tmp_path, "bad.ha", UNDEFINED_NAME)
    proc = hl("simulate", "bad.ha", "--out", "bad.json", cwd=tmp_path, rc=2)
    lines = proc.stderr.splitlines()
    assert re.fullmatch(r"bad\.ha:5:17: error: .*\by\b.*", lines[0]), proc.stderr
    source = next(line for line in lines[1:] if "x' = y + 1" in line)
    caret = lines[lines.index(source) + 1]
    assert caret.strip().startswith("^") and caret.index("^") == source.index("y + 1")
    assert proc.stdout == "" and only_files(tmp_path) == {"bad.ha"}


def test_version(tmp_path):
    proc = hl("--version", cwd=tmp_path, rc=0)
    assert proc.stdout.strip() == f"hybridlang {importlib.metadata.version('hybridlang')}"


def test_no_command_is_a_usage_error(tmp_path):
    proc = hl(cwd=tmp_path, rc=2)
    assert "usage" in proc.stderr.lower() and proc.stdout == ""


def test_missing_spec_file(tmp_path):
    proc = hl("simulate", "nowhere.ha", cwd=tmp_path, rc=2)
    assert "nowhere.ha" in proc.stderr and re.search(r"no such file|not found|does not exist", proc.stderr, re.I)
    assert len(proc.stderr.strip().splitlines()) == 1
