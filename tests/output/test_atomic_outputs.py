"""Output files after failures and Ctrl-C: the complete file or none (the old file untouched),
no temporary files left behind; refused and unwritable paths are clear usage errors."""

from __future__ import annotations

import errno
import json
import os
import re

import pytest
from cli_run import cli, cli_output, hl
from paths import ROOT

from hybridlang import atomic

PACKAGE = ROOT / "hybridlang"
SPEC = """system Clock
horizon 2
var x = 0 in [0, 0.5]
automaton A {
  initial mode Run { flow { x' = 1 }; jump Stop when x >= 1 }
  mode Stop { }
}
property late: always x <= 0.8
"""


@pytest.fixture
def folder(tmp_path, monkeypatch):
    (tmp_path / "clock.ha").write_text(SPEC)
    (tmp_path / "cex").mkdir()
    monkeypatch.chdir(tmp_path)
    return tmp_path


def interrupt_on_fsync(monkeypatch, exc=KeyboardInterrupt):
    """Interrupt every atomic write at its last moment: the data is written, not yet renamed."""

    def fsync(fd):
        raise exc(errno.ENOSPC, "No space left on device") if exc is OSError else exc()

    monkeypatch.setattr(atomic.os, "fsync", fsync)


@pytest.mark.parametrize(
    "args, target",
    [
        (["simulate", "clock.ha", "--out", "run.json"], "run.json"),
        (["simulate", "clock.ha", "--out", "run.csv"], "run.csv"),
        (["simulate", "clock.ha", "--plot", "run.png"], "run.png"),
        (["simulate", "clock.ha", "--plot", "run.svg"], "run.svg"),
        (["check", "clock.ha", "--method", "falsify", "--json", "verdicts.json"], "verdicts.json"),
        (["check", "clock.ha", "--method", "falsify", "--cex-dir", "cex"], "cex/late.json"),
    ],
)
@pytest.mark.parametrize("exc, rc", [(KeyboardInterrupt, 130), (OSError, 2)])  # OSError: a full disk
def test_an_interrupted_write_leaves_the_old_file_and_no_temporary(folder, monkeypatch, args, target, exc, rc):
    (folder / target).write_text("old contents\n")
    before = set(os.listdir(folder)) | {f"cex/{n}" for n in os.listdir(folder / "cex")}
    interrupt_on_fsync(monkeypatch, exc)
    code, _, err = cli_output(*args)
    assert code == rc, err
    if exc is OSError:
        assert f"hybridlang: error: cannot write {target}: No space left on device" in err
    assert (folder / target).read_text() == "old contents\n"
    after = set(os.listdir(folder)) | {f"cex/{n}" for n in os.listdir(folder / "cex")}
    assert after == before, "a temporary file was left behind"


@pytest.mark.parametrize(
    "args, target",
    [
        (["simulate", "clock.ha", "--out", "run.json"], "run.json"),
        (["check", "clock.ha", "--method", "falsify", "--json", "verdicts.json"], "verdicts.json"),
    ],
)
def test_an_interrupted_first_write_leaves_no_file(folder, monkeypatch, args, target):
    interrupt_on_fsync(monkeypatch)
    code, _, _ = cli_output(*args)
    assert code == 130 and not (folder / target).exists()
    assert not [n for n in os.listdir(folder) if n.endswith(".tmp")]


def test_the_files_written_are_complete(folder):
    rc, _, _ = cli("simulate", "clock.ha", "--out", "run.json", "--plot", "run.png")
    assert rc == 0
    assert json.loads((folder / "run.json").read_text())["runs"][0]["events"][0]["time"] == pytest.approx(1)
    assert (folder / "run.png").read_bytes().startswith(b"\x89PNG")
    rc, _, _ = cli("check", "clock.ha", "--method", "falsify", "--json", "v.json", "--cex-dir", "cex")
    assert rc == 1
    assert json.loads((folder / "v.json").read_text())["properties"][0]["verdict"] == "violated"
    assert json.loads((folder / "cex" / "late.json").read_text())


@pytest.mark.parametrize(
    "args, needle",
    [
        (["simulate", "clock.ha", "--out", "clock.ha"], "it is the input spec"),
        (["simulate", "clock.ha", "--out", "./sub/../clock.ha"], "it is the input spec"),
        (["simulate", "clock.ha", "--plot", "clock.ha"], "it is the input spec"),
        (["check", "clock.ha", "--json", "clock.ha"], "it is the input spec"),
        (["simulate", "clock.ha", "--out", "other.ha"], "cannot have the .ha extension"),
        (["simulate", "clock.ha", "--out", "missing/run.json"], "folder missing does not exist"),
        (["simulate", "clock.ha", "--plot", "missing/run.png"], "folder missing does not exist"),
        (["check", "clock.ha", "--json", "missing/v.json"], "folder missing does not exist"),
        (["check", "clock.ha", "--cex-dir", "clock.ha"], "--cex-dir clock.ha: it is a file, not a folder"),
        (["check", "clock.ha", "--cex-dir", "clock.ha/sub"], "is a file, not a folder"),
        (["simulate", "clock.ha", "--out", "cex"], "takes a .json or .csv file"),
    ],
)
def test_refused_output_paths(folder, args, needle):
    (folder / "sub").mkdir()
    spec = (folder / "clock.ha").read_text()
    proc = hl(*args, cwd=folder, rc=2)
    assert needle in proc.stderr and proc.stderr.startswith("hybridlang: error: ")
    assert (folder / "clock.ha").read_text() == spec


def test_a_missing_cex_dir_is_created_when_a_counterexample_is_written(folder):
    proc = hl("check", "clock.ha", "--method", "falsify", "--cex-dir", "new/cex", cwd=folder, rc=1)
    assert "wrote new/cex/late.json" in proc.stdout
    assert json.loads((folder / "new" / "cex" / "late.json").read_text())["property"] == "late"
    # nothing to write: no folder is made
    (folder / "safe.ha").write_text(SPEC.replace("x <= 0.8", "x <= 1"))
    hl("check", "safe.ha", "--method", "falsify", "--cex-dir", "empty", cwd=folder, rc=None)
    assert not (folder / "empty").exists()


def test_a_symlink_to_the_spec_is_refused(folder):
    os.symlink(folder / "clock.ha", folder / "link.json")
    proc = hl("simulate", "clock.ha", "--out", "link.json", cwd=folder, rc=2)
    assert "it is the input spec" in proc.stderr
    assert (folder / "clock.ha").read_text() == SPEC


def test_an_unwritable_folder(folder):
    locked = folder / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as a user who can write a read-only folder (root)")
        proc = hl("simulate", "clock.ha", "--out", "locked/run.json", cwd=folder, rc=2)
        assert "hybridlang: error: cannot write locked/run.json" in proc.stderr
    finally:
        locked.chmod(0o700)


def test_a_failed_run_still_writes_whole_files(folder):
    (folder / "blow.ha").write_text("system B\nhorizon 2\nvar x = 1\nautomaton A { initial mode M { flow { x' = x^2 } } }\n")
    rc, _, _ = cli("simulate", "blow.ha", "--out", "blow.json")
    assert rc == 1
    run = json.loads((folder / "blow.json").read_text())["runs"][0]
    assert run["status"] == "integration" and run["final"]["time"] == pytest.approx(1, rel=1e-6)


WRITE_CALL = re.compile(r"open\([^)]*['\"][wax]b?['\"]|\.write_text\(|\.write_bytes\(|savefig\((?!buffer)")


def test_every_writer_goes_through_atomic_write():
    """No module but atomic.py opens a file for writing or saves a figure straight to a path."""
    offenders = []
    for path in PACKAGE.rglob("*.py"):
        if path.name == "atomic.py":
            continue
        for n, line in enumerate(path.read_text().splitlines(), 1):
            if WRITE_CALL.search(line):
                offenders.append(f"{path.relative_to(PACKAGE)}:{n}: {line.strip()}")
    assert not offenders, "\n".join(offenders)
