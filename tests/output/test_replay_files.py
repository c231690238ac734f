"""Counterexample files given to ``simulate --replay`` are input from elsewhere too: every
mutation of a real one is replayed, or refused with a one-line usage error (exit 2)."""

from __future__ import annotations

import copy
import json

import pytest
from cli_run import cli_output as cli

SPEC = """system Two
horizon 2
var x = 1 in [0.5, 1.5]
automaton A { initial mode M { flow { x' = 1 }; jump N when x >= 2.2 } mode N { flow { x' = 1 } } }
property bad: always x <= 2.5
"""


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    folder = tmp_path_factory.mktemp("replay")
    (folder / "two.ha").write_text(SPEC)
    rc, _, err = cli("check", folder / "two.ha", "--method", "falsify", "--cex-dir", folder)
    assert rc == 1, err
    return folder, (folder / "bad.json").read_text()


def leaves(data, path=()):
    if isinstance(data, dict):
        for k, v in data.items():
            yield from leaves(v, path + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from leaves(v, path + (i,))
    else:
        yield path


def mutants(text: str) -> list[str]:
    base = json.loads(text)
    out = [text[:cut] for cut in range(0, len(text), 11)]
    for path in leaves(base):
        for value in (None, "x", -1, 1e308, [], {}, True, 10**400, "1" * 5000):
            data = copy.deepcopy(base)
            node = data
            for key in path[:-1]:
                node = node[key]
            node[path[-1]] = value
            out.append(json.dumps(data))
    for key in base:
        data = copy.deepcopy(base)
        del data[key]
        out.append(json.dumps(data))
    out += ['{"x": ' + "1" * 5000 + "}", "[" * 100_000 + "]" * 100_000, "NaN", '"text"', "\ufeff{}", ""]
    return out


def test_the_recorded_counterexample_replays(recorded):
    folder, _ = recorded
    rc, out, err = cli("simulate", folder / "two.ha", "--replay", folder / "bad.json")
    assert rc == 0, err
    assert "reproduced" in out


def test_every_mutant_is_replayed_or_refused_in_one_line(recorded, tmp_path):
    folder, text = recorded
    outcomes = {}
    for i, mutant in enumerate(mutants(text)):
        path = tmp_path / f"m{i}.json"
        path.write_text(mutant)
        rc, out, err = cli("simulate", folder / "two.ha", "--replay", path, "--dt", "0")
        assert rc in (0, 1, 2), f"exit {rc} for {mutant[:200]!r}:\n{err}"
        if rc == 2:
            (line,) = err.strip().splitlines()
            assert line.startswith("hybridlang: error: "), line
        outcomes[rc] = outcomes.get(rc, 0) + 1
    assert outcomes.get(2, 0) > 50  # most mutants are refused, not silently accepted


@pytest.mark.parametrize(
    "mutant, needle",
    [
        ('{"x": ' + "1" * 5000 + "}", "is not usable JSON"),  # was an internal error (int digit limit)
        ("[" * 100_000 + "]" * 100_000, "is not usable JSON"),  # was an internal error (RecursionError)
    ],
)
def test_hostile_json(recorded, tmp_path, mutant, needle):
    folder, _ = recorded
    (tmp_path / "m.json").write_text(mutant)
    rc, _, err = cli("simulate", folder / "two.ha", "--replay", tmp_path / "m.json")
    assert rc == 2 and needle in err


def test_an_integer_beyond_any_double(recorded, tmp_path):
    """Was an internal error: OverflowError converting 10**400 to float."""
    folder, text = recorded
    data = json.loads(text)
    data["until"] = 10**400
    (tmp_path / "m.json").write_text(json.dumps(data))
    rc, _, err = cli("simulate", folder / "two.ha", "--replay", tmp_path / "m.json")
    assert rc == 2 and "'until' must be a finite number, got 100000000000...000000" in err
