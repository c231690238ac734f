"""The verification campaign (verification/manifest.toml): every verdict matches its expectation.

Each task of the manifest is one test: its properties are checked with method auto (and the
task's single-method cross-checks), every verdict must equal the truth derived in the spec (or
be unknown where the manifest says unknown-ok), and every counterexample must replay in the
simulator. The fast tasks run by default (about 40 s on 2 cores); the others are marked slow
and run with ``-m slow`` or ``HYBRIDLANG_SLOW=1`` (tests/conftest.py). The last tests cover the harness itself.
"""

from __future__ import annotations

import importlib.util
import sys

import pytest
from paths import ROOT


def _load_runner():
    spec = importlib.util.spec_from_file_location("verification_run", ROOT / "verification" / "run.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module


campaign = _load_runner()
TASKS = campaign.load_manifest()


def _param(task):
    return pytest.param(task, id=task.name) if task.fast else pytest.param(task, id=task.name, marks=pytest.mark.slow)


def _explain(rows) -> str:
    lines = []
    for r in rows:
        if not r.ok:
            lines.append(
                f"{r.status}: {r.task}.{r.prop} [{r.run}] expected {r.expected}, got {r.verdict} by {r.method} ({r.bound}): "
                f"{r.reason}" + (f"; replay: {r.replay}" if r.replay else "")
            )
    return "\n".join(lines)


@pytest.mark.parametrize("task", [_param(t) for t in TASKS])
def test_campaign_task(task):
    # a slow task carries the slow marker (tests/conftest.py skips it unless asked for)
    rows, _wall = campaign.run_task(task, jobs=1, cross=True, samples=50, log=lambda *_: None)
    auto = [r for r in rows if r.run == "auto"]
    assert all(r.sampled >= 1 for r in auto if r.verdict in ("proved", "unreachable"))
    assert [r.prop for r in auto] == list(task.expect)
    soundness = [r for r in rows if r.status == campaign.SOUNDNESS]
    assert not soundness, "SOUNDNESS FAILURE\n" + _explain(soundness)
    assert all(r.ok for r in rows), _explain(rows)
    for r in rows:
        if r.verdict in ("violated", "witnessed"):
            assert r.replay.startswith("confirmed"), r.replay


# ---------------------------------------------------------------- the harness itself


def test_fast_part_is_a_real_campaign():
    fast = [t for t in TASKS if t.fast]
    verdicts = {e.truth for t in fast for e in t.expect.values() if e.decidable}
    assert verdicts == {"proved", "violated", "witnessed", "unreachable"}
    assert sum(len(t.expect) for t in fast) >= 50


def test_unknown_ok_entries_are_few_and_explained():
    entries = [(t.name, n, e) for t in TASKS for n, e in t.expect.items() if not e.decidable]
    assert len(entries) <= 10
    for _task, _name, e in entries:
        assert len(e.why) > 20


def test_the_paper_specs_are_referenced_in_place_with_all_their_properties():
    import hybridlang

    by_spec = {}
    for t in TASKS:
        by_spec.setdefault(t.spec, set()).update(t.expect)
    for name in ("parking.ha", "parking_ideal.ha", "following.ha", "following_ideal.ha"):
        path = (ROOT / "specs" / name).resolve()
        assert path in by_spec, f"specs/{name} is not a task"
        model = hybridlang.load(path)
        assert {p.name for p in model.system.properties} == by_spec[path]


def test_every_task_property_exists_and_fits_its_kind():
    import hybridlang

    for t in TASKS:
        model = hybridlang.load(t.spec, allow_imports_outside=True)
        kinds = {p.name: p.kind.value for p in model.system.properties}
        for name, e in t.expect.items():
            assert name in kinds, f"{t.name}: no property {name}"
            assert e.truth in (campaign.HOLDS[kinds[name]], campaign.FAILS[kinds[name]]), f"{t.name}.{name}"


@pytest.mark.parametrize(
    ("truth", "decidable", "verdict", "status"),
    [
        ("proved", True, "proved", campaign.OK),
        ("violated", True, "proved", campaign.SOUNDNESS),
        ("witnessed", True, "unreachable", campaign.SOUNDNESS),
        ("proved", True, "violated", campaign.WRONG_CEX),
        ("unreachable", True, "witnessed", campaign.WRONG_CEX),
        ("proved", True, "unknown", campaign.UNDECIDED),
        ("proved", False, "unknown", campaign.OK_UNKNOWN),
        ("proved", False, "proved", campaign.OK_DECIDED),
        ("violated", False, "proved", campaign.SOUNDNESS),
    ],
)
def test_classify(truth, decidable, verdict, status):
    assert campaign.classify(campaign.Expectation(truth, decidable, "why" if not decidable else ""), verdict) == status


def test_manifest_errors_are_reported(tmp_path):
    spec = tmp_path / "s.ha"
    spec.write_text("system S\nvar x = 0\nautomaton A { initial mode M { flow { x' = 1 } } }\nproperty p: always x >= 0\n")
    bad = tmp_path / "m.toml"
    bad.write_text('[[task]]\nname = "t"\nspec = "s.ha"\nfast = true\n[task.expect]\np = "holds"\n')
    with pytest.raises(campaign.ManifestError, match="not one of"):
        campaign.load_manifest(bad)
    bad.write_text(
        '[[task]]\nname = "t"\nspec = "s.ha"\nfast = true\n[task.expect]\np = { expect = "unknown-ok", truth = "proved" }\n'
    )
    with pytest.raises(campaign.ManifestError, match="why"):
        campaign.load_manifest(bad)
    bad.write_text('[[task]]\nname = "t"\nspec = "nope.ha"\nfast = true\n[task.expect]\np = "proved"\n')
    with pytest.raises(campaign.ManifestError, match="no spec file"):
        campaign.load_manifest(bad)


def test_a_wrong_expectation_fails_the_run_and_writes_the_report(tmp_path):
    # x = x0 + t <= 3: p holds, q fails for x0 > 0.5; the manifest claims p fails
    spec = tmp_path / "s.ha"
    spec.write_text(
        "system S\nhorizon 2\nvar x = 0 in [0, 1]\nautomaton A { initial mode M { flow { x' = 1 } } }\n"
        "property p: always x <= 3.5\nproperty q: always x <= 2.5\n"
    )
    manifest = tmp_path / "m.toml"
    manifest.write_text('[[task]]\nname = "t"\nspec = "s.ha"\nfast = true\n[task.expect]\np = "violated"\nq = "violated"\n')
    results = tmp_path / "RESULTS.md"
    status = campaign.main(["--manifest", str(manifest), "--results", str(results)])
    assert status == 1
    text = results.read_text()
    assert "| t | p | violated | proved |" in text and "SOUNDNESS FAILURE" in text
    assert "| t | q | violated | violated |" in text
    assert "confirmed: reference evaluator: fails at t = " in text
    assert not [f for f in tmp_path.iterdir() if f.name.endswith(".tmp")]


SAMPLED = """system S
horizon 2
var x = 0 in [0, 1]
automaton A { initial mode M { flow { x' = 1 } } }
property p: always x <= 3.5
# FALSE only for x0 > 0.95 (the last 5% of the initial set)
property q: always x <= 2.95
"""


def test_sampling_refutes_a_false_proved_verdict_and_confirms_a_true_one():
    import hybridlang

    model = hybridlang.loads(SAMPLED)
    props = {p.name: p for p in model.system.properties}
    runs, why = campaign.confirm_by_sampling(model, props["p"], 40)
    assert runs == 40 and why == ""
    runs, why = campaign.confirm_by_sampling(model, props["q"], 40)
    assert "refutes" in why and runs <= 40


def test_a_wrong_proof_is_a_soundness_failure_when_sampling_refutes_it(tmp_path, monkeypatch):
    # a checker that lies: every property "proved"; the manifest's truth for q is wrong too,
    # so only the sampling can catch it
    import hybridlang
    from hybridlang.check.verdict import Bound, Method, PropertyResult, Verdict
    from hybridlang.ir.nodes import PropertyKind

    spec = tmp_path / "s.ha"
    spec.write_text(SAMPLED)
    task = campaign.Task("t", spec, True, {"p": campaign.Expectation("proved", True), "q": campaign.Expectation("proved", True)})

    def lying_check(self, properties=None, **_kw):
        return [
            PropertyResult(n, PropertyKind.ALWAYS, Verdict.PROVED, Bound(2.0), Method.REACH, 0.0, "trust me") for n in properties
        ]

    monkeypatch.setattr(hybridlang.Model, "check", lying_check)
    rows, _ = campaign.run_task(task, cross=False, samples=30, log=lambda *_: None)
    status = {r.prop: r.status for r in rows}
    assert status == {"p": campaign.OK, "q": campaign.SOUNDNESS}
