"""Imports: files relative to the importer, read once, confined to the top spec's folder.

Each test builds its files in ``tmp_path`` and loads the top-level spec with ``hybridlang.load``;
errors must point at the import line (or at the line of the imported file that is wrong).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import hybridlang
from hybridlang.frontend import loader


def write(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


def load_errors(path: Path, **kw) -> list[tuple[str, int, int, str]]:
    """(file name, line, column, message) of every diagnostic of a spec that must be wrong."""
    with pytest.raises(hybridlang.SpecError) as info:
        hybridlang.load(path, **kw)
    return [(Path(d.span.source.name).name, d.span.line, d.span.column, d.message) for d in info.value.diagnostics]


@pytest.fixture
def project(tmp_path, monkeypatch):
    """A folder ``top/`` for the spec, beside a folder ``outside/``; the current folder is tmp_path."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "top").mkdir()
    (tmp_path / "outside").mkdir()
    return tmp_path / "top"


# ---------------------------------------------------------------- what loads


def test_nested_imports_are_relative_to_the_importing_file(project):
    write(
        project,
        {
            "main.ha": 'system S\nimport "lib/a.ha"\nlet r = ca + cb + cc',
            "lib/a.ha": 'import "b.ha"\nconst ca = 1',
            "lib/b.ha": 'import "deep/c.ha"\nconst cb = 10',
            "lib/deep/c.ha": "const cc = 100\n",
        },
    )
    model = hybridlang.load(project / "main.ha")
    assert list(model.system.constants) == ["cc", "cb", "ca"]  # an import stands where it is written
    files = [Path(f).relative_to(project.resolve()).as_posix() for f in model.system.files]
    assert files == ["main.ha", "lib/a.ha", "lib/b.ha", "lib/deep/c.ha"]


def test_import_back_up_inside_the_top_folder_is_allowed(project):
    write(project, {"main.ha": 'system S\nimport "lib/a.ha"', "lib/a.ha": 'import "../shared.ha"', "shared.ha": "const c = 3"})
    assert hybridlang.load(project / "main.ha").system.constants["c"].value.value == 3


def test_diamond_import_reads_the_shared_file_once(project, monkeypatch):
    write(
        project,
        {
            "main.ha": 'system S\nimport "left.ha"\nimport "right.ha"\nimport "base.ha"',
            "left.ha": 'import "base.ha"\nconst l = b + 1',
            "right.ha": 'import "./base.ha"\nconst r = b + 2',
            "base.ha": "const b = 1\nvar x = 0\nautomaton Base { initial mode M { flow { x' = b } } }",
        },
    )
    reads: list[str] = []
    real = loader.read_spec_text

    def counting(path, display, span=None):
        reads.append(Path(path).resolve().name)
        return real(path, display, span)

    monkeypatch.setattr(loader, "read_spec_text", counting)
    model = hybridlang.load(project / "main.ha")
    assert sorted(reads) == ["base.ha", "left.ha", "main.ha", "right.ha"]
    assert list(model.system.constants) == ["b", "l", "r"]
    assert model.automata == {"Base": ["M"]}
    assert len(model.system.files) == 4


def test_names_of_the_importer_are_visible_in_the_imported_file(project):
    write(
        project,
        {
            "main.ha": 'system S\nconst rate = 2\nimport "lib/plant.ha"\nvar x = 0\nautomaton Ctrl { initial mode Go { jump Stop when x >= limit }; mode Stop {} }',
            # uses a constant declared before the import, a variable and an automaton declared after it
            "lib/plant.ha": "const limit = 3 * rate\nautomaton Plant { initial mode Run { flow { x' = rate }; jump Halt when Ctrl.Stop }; mode Halt {} }",
        },
    )
    model = hybridlang.load(project / "main.ha")
    run = model.simulate(until=5)
    assert run.ok, run.message
    assert [(e.automaton, e.target) for e in run.events] == [("Ctrl", "Stop"), ("Plant", "Halt")]
    assert run.events[0].time == pytest.approx(3.0)  # x = 2 t reaches 6
    assert run.values["x"] == pytest.approx(6.0)


def test_empty_and_comment_only_imported_files_are_fine(project):
    write(
        project,
        {"main.ha": 'system S\nimport "empty.ha"\nimport "notes.ha"\nvar x = 1', "empty.ha": "", "notes.ha": "# nothing\n"},
    )
    assert hybridlang.load(project / "main.ha").variables == ["x"]


def test_loads_resolves_imports_from_the_given_folder(project):
    write(project, {"lib.ha": "const c = 7"})
    model = hybridlang.loads('system S\nimport "lib.ha"\nlet r = c', folder=project)
    assert model.system.constants["c"].value.value == 7


# ---------------------------------------------------------------- errors in and across files


def test_error_in_an_imported_file_is_reported_in_that_file(project):
    write(project, {"main.ha": 'system S\nimport "lib/a.ha"', "lib/a.ha": "const c = 1\nlet a = nope"})
    assert load_errors(project / "main.ha") == [("a.ha", 2, 9, "undefined name 'nope'")]


def test_duplicate_across_files_names_the_first_file(project):
    write(project, {"main.ha": 'system S\nimport "a.ha"\nconst c = 2', "a.ha": "\nconst c = 1"})
    ((file, line, column, message),) = load_errors(project / "main.ha")
    assert (file, line, column) == ("main.ha", 3, 7)
    assert "duplicate name 'c' (already declared as const at " in message and "a.ha:2:7)" in message


def test_syntax_errors_of_several_files_in_one_pass(project):
    write(project, {"main.ha": 'system S\nimport "e1.ha"\nimport "e2.ha"', "e1.ha": "const c = (\n", "e2.ha": "const d = 1 1"})
    found = load_errors(project / "main.ha")
    assert [(f, line, col) for f, line, col, _ in found] == [("e1.ha", 1, 11), ("e2.ha", 1, 13)]
    assert found[0][3].startswith("'(' is not closed: the end of the file")  # at the bracket left open
    assert found[1][3].startswith("unexpected '1'; expected ")


def test_imported_file_with_a_system_line(project):
    write(project, {"main.ha": 'system S\nimport "lib.ha"', "lib.ha": "# library\nsystem L\nconst c = 1"})
    assert load_errors(project / "main.ha") == [("lib.ha", 2, 1, "an imported file cannot have a 'system' line")]


def test_missing_file_points_at_the_import_line(project):
    write(project, {"main.ha": 'system S\nvar x = 0\n  import "nope.ha"'})
    assert load_errors(project / "main.ha") == [("main.ha", 3, 3, "cannot import 'nope.ha': no such file")]


def test_missing_file_in_a_nested_import(project):
    write(project, {"main.ha": 'system S\nimport "lib/a.ha"', "lib/a.ha": '\nimport "b.ha"'})
    assert load_errors(project / "main.ha") == [("a.ha", 2, 1, "cannot import 'b.ha': no such file")]


def test_all_bad_imports_of_a_file_in_one_pass(project):
    write(project, {"main.ha": 'system S\nimport "a.ha"\nimport "../x.ha"\nimport "b.ha"'})
    found = load_errors(project / "main.ha")
    assert [(line, col) for _, line, col, _ in found] == [(2, 1), (3, 1), (4, 1)]


def test_empty_import_name(project):
    write(project, {"main.ha": 'system S\nimport ""'})
    assert load_errors(project / "main.ha") == [("main.ha", 2, 1, "import of an empty file name")]


def test_import_of_a_directory(project):
    write(project, {"main.ha": 'system S\nimport "lib"', "lib/a.ha": "const c = 1"})
    ((file, line, column, message),) = load_errors(project / "main.ha")
    assert (file, line, column) == ("main.ha", 2, 1)
    assert message.endswith("lib is a folder, not a spec file")


def test_top_level_spec_that_is_a_directory_or_missing(project):
    for path, fragment in ((project, "is a folder, not a spec file"), (project / "nope.ha", "no such file")):
        with pytest.raises(hybridlang.SpecError) as info:
            hybridlang.load(path)
        (d,) = info.value.diagnostics
        assert fragment in d.message
        assert d.render() == f"{path}: error: {d.message}"


def test_unreadable_file(project):
    write(project, {"main.ha": 'system S\nimport "secret.ha"', "secret.ha": "const c = 1"})
    secret = project / "secret.ha"
    secret.chmod(0)
    try:
        if os.access(secret, os.R_OK):
            pytest.skip("running as a user who can read a chmod 000 file (root)")
        ((file, line, column, message),) = load_errors(project / "main.ha")
        assert (file, line, column) == ("main.ha", 2, 1)
        assert message == "cannot read top/secret.ha: permission denied"
    finally:
        secret.chmod(0o644)


def test_unreadable_file_even_as_root(project, monkeypatch):
    """The same as above where chmod cannot stop the reader: the read itself is refused."""
    write(project, {"main.ha": 'system S\nimport "secret.ha"', "secret.ha": "const c = 1"})
    real = Path.open

    def open_(self, *args, **kwargs):
        if self.name == "secret.ha":
            raise PermissionError(13, "Permission denied")
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Path, "open", open_)
    assert load_errors(project / "main.ha") == [("main.ha", 2, 1, "cannot read top/secret.ha: permission denied")]


# ---------------------------------------------------------------- cycles


def test_self_import(project):
    write(project, {"main.ha": 'system S\nimport "main.ha"'})
    assert load_errors(project / "main.ha") == [("main.ha", 2, 1, "cyclic import: main.ha -> main.ha")]


def test_cycle_names_the_whole_chain(project):
    write(project, {"main.ha": 'system S\nimport "lib/a.ha"', "lib/a.ha": 'import "b.ha"', "lib/b.ha": '\n\nimport "../main.ha"'})
    assert load_errors(project / "main.ha") == [("b.ha", 3, 1, "cyclic import: main.ha -> lib/a.ha -> lib/b.ha -> main.ha")]


def test_cycle_between_imported_files(project):
    write(
        project,
        {"main.ha": 'system S\nimport "a.ha"', "a.ha": 'import "b.ha"\nconst ca = 1', "b.ha": 'import "a.ha"\nconst cb = 1'},
    )
    assert load_errors(project / "main.ha") == [("b.ha", 1, 1, "cyclic import: a.ha -> b.ha -> a.ha")]


def test_cycle_through_files_with_the_same_name_is_unambiguous(project):
    write(project, {"main.ha": 'system S\nimport "a.ha"', "a.ha": 'import "lib/a.ha"', "lib/a.ha": 'import "../a.ha"'})
    ((_, _, _, message),) = load_errors(project / "main.ha")
    assert "lib/a.ha" in message


# ---------------------------------------------------------------- confinement to the top folder


def test_import_outside_the_folder_is_refused(project):
    write(project.parent, {"outside/x.ha": "const c = 1"})
    write(project, {"main.ha": 'system S\nimport "../outside/x.ha"'})
    ((file, line, column, message),) = load_errors(project / "main.ha")
    assert (file, line, column) == ("main.ha", 2, 1)
    assert message == "import '../outside/x.ha' leaves the folder of the top-level spec (allow it with --allow-imports-outside)"


def test_nested_import_escaping_the_folder_is_refused(project):
    write(project.parent, {"outside/x.ha": "const c = 1"})
    write(project, {"main.ha": 'system S\nimport "lib/a.ha"', "lib/a.ha": 'import "../../outside/x.ha"'})
    ((file, line, column, message),) = load_errors(project / "main.ha")
    assert (file, line, column) == ("a.ha", 1, 1)
    assert "leaves the folder of the top-level spec" in message


def test_allow_imports_outside(project):
    write(project.parent, {"outside/x.ha": "const c = 1"})
    write(project, {"main.ha": 'system S\nimport "../outside/x.ha"'})
    model = hybridlang.load(project / "main.ha", allow_imports_outside=True)
    assert model.system.constants["c"].value.value == 1


def test_absolute_path_is_refused_unless_allowed(project):
    target = (project.parent / "outside" / "x.ha").resolve()
    write(project.parent, {"outside/x.ha": "const c = 1"})
    write(project, {"main.ha": f'system S\nimport "{target}"'})
    ((file, line, column, message),) = load_errors(project / "main.ha")
    assert (file, line, column) == ("main.ha", 2, 1)
    assert message.startswith(f"import of an absolute path '{target}' is not allowed")
    assert hybridlang.load(project / "main.ha", allow_imports_outside=True).system.constants["c"].value.value == 1


def test_absolute_path_inside_the_folder_is_refused_too(project):
    write(project, {"lib.ha": "const c = 1", "main.ha": f'system S\nimport "{(project / "lib.ha").resolve()}"'})
    ((_, line, column, message),) = load_errors(project / "main.ha")
    assert (line, column) == (2, 1)
    assert message.startswith("import of an absolute path")


def test_symlink_leading_outside_is_refused(project):
    write(project.parent, {"outside/x.ha": "const c = 1"})
    try:
        (project / "link.ha").symlink_to(project.parent / "outside" / "x.ha")
    except OSError:
        pytest.skip("no symlinks here")
    write(project, {"main.ha": 'system S\nimport "link.ha"'})
    ((_, line, column, message),) = load_errors(project / "main.ha")
    assert (line, column) == (2, 1)
    assert "leaves the folder of the top-level spec" in message
