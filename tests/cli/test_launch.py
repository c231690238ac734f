"""The command line's entry point (hybridlang/launch.py): one BLAS thread unless the user chose."""

from __future__ import annotations

import subprocess
import sys

from paths import ROOT

from hybridlang import cli, launch


def test_one_blas_thread_unless_the_user_chose(monkeypatch):
    seen = {}
    monkeypatch.setattr(cli, "main", lambda: seen.update({n: launch.os.environ.get(n) for n in launch.BLAS_THREADS}))
    for name in launch.BLAS_THREADS:
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("MKL_NUM_THREADS", "3")
    launch.main()
    assert seen == {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "3"}


def test_python_dash_m_goes_through_it():
    code = "import runpy, sys; sys.argv = ['hybridlang', '--version']; runpy.run_module('hybridlang', run_name='__main__')"
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.startswith("hybridlang "), done.stderr
    text = (ROOT / "hybridlang" / "__main__.py").read_text()
    assert "from .launch import main" in text
