"""bench/versus.py: the order of the worker processes, the pooling of their timings, the
report's tables and verdict flags (fake timings), and one real worker process on the current
tree. No timing decides a test."""

from __future__ import annotations

import sys
from pathlib import Path

from paths import ROOT

sys.path.insert(0, str(ROOT))


from bench import versus  # noqa: E402
from bench.versus import NEW, OLD, CheckCase, Timing, Version  # noqa: E402

VERSIONS = {OLD: Version(OLD, Path("/old"), "aaaaaaa", "old subject"), NEW: Version(NEW, Path("/new"), "bbbbbbb", "new subject")}


def fake_runner(log: list[str], seconds: dict[str, float], verdicts: dict[str, str] | None = None):
    """A worker that records which version ran and reports fixed timings."""

    def run(version: Version, job: dict) -> dict:
        log.append(version.label)
        results = []
        for case in job["cases"]:
            s = seconds[version.label]
            if job["kind"] == "check":
                verdict = (verdicts or {}).get(version.label, "violated")
                props = [
                    {
                        "name": "p",
                        "verdict": verdict,
                        "method": "falsify",
                        "seconds": [s],
                        "evidence": "exact" if version.label == NEW else "",
                    }
                ]
                results.append({"name": case["name"], "times": [s], "properties": props})
            else:
                results.append(
                    {"name": case["name"], "times": [s] * job["repeats"], "jumps": 3, "status": "completed", "ok": 5, "runs": 5}
                )
        return {"hybridlang": "x", "python": "3", "results": results}

    return run


def test_schedule_alternates_old_new_new_old():
    assert versus.schedule(4) == [OLD, NEW, NEW, OLD, OLD, NEW, NEW, OLD]
    assert versus.schedule(1, first=NEW) == [NEW, OLD]
    assert versus.schedule(0) == []


def test_interleave_pools_every_process_of_a_version():
    log: list[str] = []
    job = {"kind": "single", "repeats": 3, "cases": [{"name": "a"}, {"name": "b"}]}
    reports = versus.interleave(VERSIONS, job, 2, fake_runner(log, {OLD: 0.010, NEW: 0.011}))
    assert log == [OLD, NEW, NEW, OLD]
    timing = versus.timing_of(reports, "a")
    assert timing.old == [0.010] * 6 and timing.new == [0.011] * 6
    assert abs(timing.ratio - 1.1) < 1e-12 and timing.met


def test_timing_median_ratio_and_target():
    t = Timing([1.0, 3.0, 2.0, 100.0], [2.5, 2.4, 2.6])
    assert t.old_median == 2.5 and t.new_median == 2.5 and t.ratio == 1.0 and t.met
    slow = Timing([1.0], [1.3])
    assert not slow.met and versus.target_cell(slow) == "missed (1.30x)"
    assert versus.target_cell(Timing([1.0], [1.2])) == "met"
    assert versus.span([0.003, 0.001, 0.002], versus.ms) == "1.00-3.00"


def test_a_failed_case_has_no_timing():
    reports = {OLD: [{"results": [{"name": "a", "error": "KeyError: 'p'"}]}], NEW: [{"results": [{"name": "a", "times": [1.0]}]}]}
    assert versus.timing_of(reports, "a") is None


def test_measure_checks_one_case_per_process_and_verdict_changes_flagged():
    log: list[str] = []
    cases = [CheckCase("c1", "x.ha", ["p"], expect={"p": "violated"}), CheckCase("c2", "y.ha", ["p"])]
    run = fake_runner(log, {OLD: 1.0, NEW: 2.0}, verdicts={OLD: "unknown", NEW: "violated"})
    rows = versus.measure_checks(VERSIONS, cases, 1, run)
    assert log == [OLD, NEW, NEW, OLD]  # one round: the first version alternates between the cases
    assert [r.name for r in rows] == ["c1", "c2"]
    prop = rows[0].properties[0]
    assert prop.verdicts == ("unknown", "violated") and prop.verdict_differs and prop.expected == "violated"
    assert rows[0].timing.ratio == 2.0
    assert len(versus.verdict_changes(rows)) == 2
    text = "\n".join(versus.property_table(rows))
    assert "**differs**" in text and "unknown (falsify)" in text and "missed (2.00x)" in text


def test_render_has_every_section_and_the_header():
    singles = [versus.SingleRow("ball", Timing([0.030, 0.032], [0.031, 0.033]), (20, 20), ("completed", "completed"))]
    ensembles = [versus.EnsembleRow("parking", 2000, Timing([2.0, 2.2], [2.9, 3.0]), (2000, 2000))]
    checks = versus.check_rows(
        [CheckCase("t", "t.ha", ["p"])],
        {
            OLD: [
                {
                    "results": [
                        {
                            "name": "t",
                            "times": [1.0],
                            "properties": [
                                {"name": "p", "verdict": "violated", "method": "bmc", "seconds": [0.5], "evidence": ""}
                            ],
                        }
                    ]
                }
            ],
            NEW: [
                {
                    "results": [
                        {
                            "name": "t",
                            "times": [3.0],
                            "properties": [
                                {"name": "p", "verdict": "violated", "method": "falsify", "seconds": [2.5], "evidence": "exact"}
                            ],
                        }
                    ]
                }
            ],
        },
    )
    meta = versus.Meta(
        "2026-01-01 00:00 UTC",
        "Linux, x86_64, 2 CPUs",
        "3.11",
        VERSIONS[OLD],
        VERSIONS[NEW],
        (0.5, 0, 0),
        (0.7, 0, 0),
        12.0,
        "python -m bench.versus --quick",
        versus.QUICK,
    )
    md = versus.render(meta, singles, ensembles, checks)
    for part in (
        "# bbbbbbb against aaaaaaa",
        "load average 0.50 at the start, 0.70 at the end",
        "## 1. Single runs",
        "## 2. Ensembles",
        "## 3. Checker",
        "## Where the cost went",
        "| ball | 20 / 20 | 31.00 | 32.00 | 1.032 |",
        "missed (1.40x)",
        "violated (bmc)",
        "violated (falsify)",
        "| method |",
        "Verdicts that differ between the versions: none.",
    ):
        assert part in md, part
    assert "ensembles" not in versus.cost_lines(singles, [], checks)[0]
    assert "parking" in versus.cost_lines(singles, ensembles, checks)[0]  # it missed the target
    assert "+2.00 s are in the 1 whose new violated / witnessed verdict carries evidence" in md
    for line in md.splitlines():
        if line.startswith("|"):
            assert line.endswith("|")


def test_check_cases_take_properties_and_expectations_from_the_manifest():
    cases = {c.name: c for c in versus.check_cases(("fischer_broken",), ("specs/parking_ideal.ha",))}
    assert cases["fischer_broken"].spec == "verification/tasks/fischer_broken.ha"
    assert cases["fischer_broken"].expect["mutex"] == "violated" and "both_in" in cases["fischer_broken"].properties
    assert cases["specs/parking_ideal.ha"].properties is None and cases["specs/parking_ideal.ha"].expect["parks"] == "proved"


def test_worker_runs_a_tiny_case_on_the_current_tree():
    job = {"kind": "single", "repeats": 1, "cases": [{"name": "ball", "spec": "bench/specs/ball20.ha", "scenario": None}]}
    report = versus.run_worker(Version(NEW, ROOT, "test"), job, timeout=300)
    assert Path(report["hybridlang"]) == (ROOT / "hybridlang" / "__init__.py").resolve()
    (result,) = report["results"]
    assert result["name"] == "ball" and result["status"] == "completed" and result["jumps"] == 20
    assert len(result["times"]) == 1 and isinstance(result["times"][0], float) and result["times"][0] > 0
