"""Import errors through the real command line: each is exit 2 with a located message at the
import statement, never a traceback or a hang. (tests/frontend/test_imports.py covers the same cases
in-process, with the path policy; this file checks what a user sees.)"""

from __future__ import annotations

import os

import pytest
from cli_run import hl, located


def project(tmp_path, files: dict[str, str]):
    for name, text in files.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return tmp_path


@pytest.mark.parametrize(
    "files, where, message",
    [
        ({"main.ha": 'system S\nimport "main.ha"\n'}, ("main.ha", 2, 1), "cyclic import: main.ha -> main.ha"),
        (
            {"main.ha": 'system S\nimport "a.ha"\n', "a.ha": 'import "b.ha"\n', "b.ha": '\nimport "a.ha"\n'},
            ("b.ha", 2, 1),
            "cyclic import: a.ha -> b.ha -> a.ha",
        ),
        ({"main.ha": 'system S\nimport "nope.ha"\n'}, ("main.ha", 2, 1), "cannot import 'nope.ha': no such file"),
        ({"main.ha": 'system S\nimport "lib"\n', "lib/x.ha": ""}, ("main.ha", 2, 1), "lib is a folder, not a spec file"),
        ({"main.ha": 'system S\nimport ""\n'}, ("main.ha", 2, 1), "import of an empty file name"),
        (
            {"main.ha": 'system S\nimport "../out.ha"\n'},
            ("main.ha", 2, 1),
            "import '../out.ha' leaves the folder of the top-level spec (allow it with --allow-imports-outside)",
        ),
        (
            {"main.ha": 'system S\nimport "/etc/passwd"\n'},
            ("main.ha", 2, 1),
            "import of an absolute path '/etc/passwd' is not allowed (use a path relative to this file, or --allow-imports-outside)",
        ),
        ({"main.ha": 'system S\nimport "lib/a.ha"\n', "lib/a.ha": "const c = \n"}, ("lib/a.ha", 2, 1), "unexpected end of file"),
    ],
)
def test_import_errors_are_located(tmp_path, files, where, message):
    folder = project(tmp_path / "top", files)
    proc = hl("simulate", "main.ha", cwd=folder, rc=2)
    line, column, text = located(proc.stderr, where[0])
    assert (line, column) == where[1:]
    assert text.startswith(message)


def test_an_unreadable_import(tmp_path):
    folder = project(tmp_path, {"main.ha": 'system S\nimport "secret.ha"\n', "secret.ha": "const c = 1\n"})
    (folder / "secret.ha").chmod(0)
    try:
        if os.access(folder / "secret.ha", os.R_OK):
            pytest.skip("running as a user who can read a chmod 000 file (root)")
        proc = hl("simulate", "main.ha", cwd=folder, rc=2)
        assert located(proc.stderr, "main.ha") == (2, 1, "cannot read secret.ha: permission denied")
    finally:
        (folder / "secret.ha").chmod(0o644)


def test_a_dangling_symlink_import(tmp_path):
    folder = project(tmp_path, {"main.ha": 'system S\nimport "gone.ha"\n'})
    os.symlink(folder / "nowhere.ha", folder / "gone.ha")
    proc = hl("simulate", "main.ha", cwd=folder, rc=2)
    assert located(proc.stderr, "main.ha") == (2, 1, "cannot import 'gone.ha': no such file")


def test_the_policy_is_lifted_by_the_flag(tmp_path):
    project(
        tmp_path, {"top/main.ha": 'system S\nimport "../lib.ha"\nautomaton A { initial mode M { } }\n', "lib.ha": "var x = 1\n"}
    )
    hl("simulate", "main.ha", cwd=tmp_path / "top", rc=2)
    proc = hl("simulate", "main.ha", "--allow-imports-outside", cwd=tmp_path / "top", rc=0)
    assert "x            =  1" in proc.stdout
