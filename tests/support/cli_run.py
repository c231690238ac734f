"""Helpers for the reliability tests: run the real command line in a subprocess and insist that
whatever happens, it is a clean outcome (no traceback, no internal error, no hang)."""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

from paths import ROOT

from hybridlang.cli import run as cli_run


def hl(*args, cwd: Path, timeout: float = 120, rc: int | None = None, env: dict | None = None) -> subprocess.CompletedProcess:
    """``python -m hybridlang ARGS`` in ``cwd``; a timeout here is a hang (the test fails)."""
    environment = {k: v for k, v in os.environ.items() if k != "HYBRIDLANG_DEBUG"}
    environment["PYTHONPATH"] = str(ROOT) + os.pathsep + environment.get("PYTHONPATH", "")
    environment.update(env or {})
    proc = subprocess.run(
        [sys.executable, "-m", "hybridlang", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=environment,
        errors="replace",
    )
    assert_clean(proc)
    if rc is not None:
        assert proc.returncode == rc, shown(proc)
    return proc


def started(*args, cwd: Path) -> subprocess.Popen:
    """``python -m hybridlang ARGS`` started in ``cwd`` (PYTHONPATH: the repository), stdout and
    stderr piped as text."""
    return subprocess.Popen(
        [sys.executable, "-m", "hybridlang", *map(str, args)],
        cwd=cwd,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def finished(proc: subprocess.Popen, timeout: float) -> subprocess.CompletedProcess:
    """The outcome of a ``started`` command, waited for up to ``timeout`` s; asserts it is clean."""
    out, err = proc.communicate(timeout=timeout)
    done = subprocess.CompletedProcess(proc.args, proc.returncode, out, err)
    assert_clean(done)
    return done


def cli_output(*args) -> tuple[int, str, str]:
    """``hybridlang ARGS`` run in this process: its exit code, stdout and stderr."""
    out, err = io.StringIO(), io.StringIO()
    rc = cli_run([str(a) for a in args], out, err)
    return rc, out.getvalue(), err.getvalue()


def cli(*args) -> tuple[int, str, str]:
    """``cli_output(ARGS)``, asserting that stderr shows no traceback and no internal error."""
    rc, out, err = cli_output(*args)
    assert "Traceback" not in err and "internal error" not in err, err
    return rc, out, err


def shown(proc: subprocess.CompletedProcess) -> str:
    return f"exit {proc.returncode}\n--- stdout\n{proc.stdout[-3000:]}\n--- stderr\n{proc.stderr[-3000:]}"


def assert_clean(proc: subprocess.CompletedProcess) -> None:
    assert "Traceback" not in proc.stdout + proc.stderr, shown(proc)
    assert "internal error" not in proc.stderr, shown(proc)
    assert proc.returncode in (0, 1, 2, 3, 130), shown(proc)


def located(stderr: str, file: str) -> tuple[int, int, str]:
    """Line, column and message of the first ``FILE:LINE:COL: error: MESSAGE``; asserts a caret follows."""
    lines = stderr.splitlines()
    for i, line in enumerate(lines):
        if line.startswith(f"{file}:") and ": error: " in line:
            where, message = line.split(": error: ", 1)
            _, ln, col = where.rsplit(":", 2)
            assert i + 2 < len(lines) and lines[i + 2].strip().startswith("^"), stderr
            return int(ln), int(col), message
    raise AssertionError(f"no located error for {file}:\n{stderr}")
