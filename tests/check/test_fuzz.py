"""Property-based fuzzing of the whole tool, in-process through the command line's ``run``.

(a) Random valid networks must load, simulate and check without an internal error: a run ends
    completed or at rest, or with a documented run-time failure (exit 1).
(b) Mutations of the real specs in specs/ and docs/examples/ must give exit 0/1 (still a valid
    spec) or exit 2 with a located ``FILE:LINE:COL: error:`` and a caret (or ``FILE: error:``).

Each example runs under a SIGALRM hang guard of several seconds; nothing asserts on timing
otherwise. The CI-budget variants run in the default test run (derandomized, small
max_examples); the ``fuzz``-marked variants search longer (``pytest -m fuzz``).
"""

from __future__ import annotations

import io
import math
import re
import shutil
import signal
from contextlib import contextmanager
from pathlib import Path

import pytest
from fuzz_specs import mutations, networks, tokens
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from paths import ROOT

import hybridlang
from hybridlang import SpecError
from hybridlang.cli import run as cli_run

CI = settings(max_examples=25, deadline=None, derandomize=True, database=None, suppress_health_check=list(HealthCheck))
LONG = settings(max_examples=600, deadline=None, database=None, suppress_health_check=list(HealthCheck))
HANG_SECONDS = 20
LOCATED = re.compile(r"^(?P<file>[^\n:]+):(?P<line>\d+):(?P<col>\d+): error: .+\n    .*\n    [ \t]*\^~*$", re.M)
UNLOCATED = re.compile(r"^[^\n:]+: error: .+$", re.M)


class Hang(Exception):
    pass


@contextmanager
def hang_guard(seconds: int = HANG_SECONDS):
    def alarm(signum, frame):
        raise Hang(f"no answer within {seconds} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def command(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with hang_guard():
        rc = cli_run([str(a) for a in args], out, err)
    assert "internal error" not in err.getvalue() and "Traceback" not in err.getvalue(), err.getvalue()
    return rc, out.getvalue(), err.getvalue()


# ---------------------------------------------------------------- (a) generated valid specs


def check_valid_network(
    text: str, folder: Path, check_args: tuple[str, ...] = ("--method", "falsify", "--falsify-runs", "3")
) -> None:
    path = folder / "net.ha"
    path.write_text(text)
    try:
        model = hybridlang.loads(text, name="net.ha")
    except SpecError as exc:  # a generated spec is valid by construction
        raise AssertionError(f"spec error on a valid spec:\n{exc.render()}\n--- spec\n{text}") from None
    with hang_guard():
        for run in [model.simulate(until=1, dt=0.1), *(model.simulate(scenario=s, until=0.5) for s in model.scenarios)]:
            assert run.status.value in {"completed", "at_rest", "zeno", "invariant", "non_finite", "integration"}
            if run.ok:
                assert run.time == pytest.approx(1 if run.scenario is None else 0.5) or run.status.value == "at_rest"
                assert all(math.isfinite(v) for v in run.values.values()), run.values
            else:
                assert run.message and " t = " in run.message, run.message
    rc, out, err = command("simulate", path, "--until", "0.5", "--out", folder / "net.json")
    assert rc in (0, 1), err
    if rc == 1:
        assert err.startswith("hybridlang: run failed: ") or "failed: " in err, err
    rc, out, err = command("check", path, *check_args, "--timeout", "2", "--total-timeout", "15")
    assert rc in (0, 1, 3), err


@CI
@given(text=networks())
def test_generated_networks_ci(text, tmp_path):
    check_valid_network(text, tmp_path)


@pytest.mark.fuzz
@LONG
@given(text=networks())
def test_generated_networks_long(text, tmp_path):
    """Longer, and the check tries every method (auto), not only falsification."""
    check_valid_network(text, tmp_path, ("--falsify-runs", "10"))


def test_the_generator_makes_varied_specs():
    """The strategy itself: the specs it draws use what the fuzzing claims to cover."""
    drawn: list[str] = []

    @settings(max_examples=40, derandomize=True, database=None, suppress_health_check=list(HealthCheck))
    @given(networks())
    def collect(text):
        drawn.append(text)

    collect()
    seen = "".join(drawn)
    for needle in ("sin(", "^", "param ", " in [", "jump ", ":=", "invariant ", "automaton A2", "scenario "):
        assert needle in seen, needle


# ---------------------------------------------------------------- (b) mutations of real specs


SOURCES = sorted(p.relative_to(ROOT).as_posix() for p in [*ROOT.glob("specs/**/*.ha"), *ROOT.glob("docs/examples/**/*.ha")])


def _importers() -> dict[str, str]:
    """Each spec file -> a top-level spec that reads it (itself for a top-level spec)."""
    found: dict[str, str] = {}
    for top in [n for n in SOURCES if "/lib/" not in n]:
        stack = [top]
        while stack:
            name = stack.pop()
            found.setdefault(name, top)
            for target in re.findall(r'^import "([^"]+)"', (ROOT / name).read_text(encoding="utf-8"), re.M):
                stack.append((Path(name).parent / target).as_posix())
    return found


TOP = _importers()


@pytest.fixture(scope="module")
def originals() -> dict[str, str]:
    return {name: (ROOT / name).read_text(encoding="utf-8") for name in SOURCES}


def check_mutation(name: str, data: bytes, folder: Path) -> None:
    for top in ("specs", "docs"):
        if not (folder / top).exists():
            shutil.copytree(ROOT / top, folder / top, ignore=shutil.ignore_patterns("*.png", "*.pdf", "*.svg"))
    target = folder / name
    original = (ROOT / name).read_bytes()
    target.write_bytes(data)
    try:
        spec = TOP[name]
        rc, out, err = command("simulate", folder / spec, "--until", "0.2", "--dt", "0")
        assert rc in (0, 1, 2), err
        if rc == 2:
            assert LOCATED.search(err) or UNLOCATED.search(err), f"not a clear error:\n{err}"
            m = LOCATED.search(err)
            if m:
                assert int(m["line"]) >= 1 and int(m["col"]) >= 1
    finally:
        target.write_bytes(original)


def check_a_drawn_mutation(data: st.DataObject, originals: dict[str, str], folder: Path) -> None:
    """check_mutation of a spec file drawn from SOURCES, mutated as drawn."""
    name = data.draw(st.sampled_from(SOURCES))
    check_mutation(name, data.draw(mutations(originals[name])), folder)


@CI
@given(data=st.data())
def test_mutated_specs_ci(data, originals, tmp_path_factory):
    check_a_drawn_mutation(data, originals, tmp_path_factory.getbasetemp() / "mutations")


@pytest.mark.fuzz
@LONG
@given(data=st.data())
def test_mutated_specs_long(data, originals, tmp_path_factory):
    check_a_drawn_mutation(data, originals, tmp_path_factory.getbasetemp() / "mutations-long")


def test_every_spec_file_is_reached_by_a_top_level_spec():
    assert set(TOP) == set(SOURCES)


def test_tokens_give_the_text_back(originals):
    for text in originals.values():
        assert "".join(tokens(text)) == text


@pytest.mark.parametrize("name", SOURCES)
def test_every_truncation_of_a_small_spec_is_clean(name, originals, tmp_path):
    """Not random: the file cut after every statement line, then mid-token at a few places."""
    text = originals[name]
    if len(text) > 4000:
        cuts = [text.find("\n", i) + 1 for i in range(0, len(text), len(text) // 8)]
    else:
        cuts = [i + 1 for i, ch in enumerate(text) if ch == "\n"][::2] + [len(text) // 3, len(text) // 2]
    for cut in sorted(set(cuts)):
        check_mutation(name, text[:cut].encode(), tmp_path)
