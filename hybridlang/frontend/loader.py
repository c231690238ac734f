"""Reading a spec and the files it imports, in declaration order.

Policy for specs from other people: an import names a file relative to the importing file, and it
must stay inside the folder of the top-level spec (no ``..`` escapes, no absolute paths), unless
the caller passes ``allow_outside=True`` (the CLI flag ``--allow-imports-outside``). Each file is
read once even if imported twice; a cycle of imports is an error.
"""

from __future__ import annotations

import os
import stat
from dataclasses import dataclass
from pathlib import Path

from ..errors import Diagnostic, SourceFile, Span, SpecError
from . import ast
from .parser import parse

MAX_FILE_BYTES = 64 * 1024 * 1024


@dataclass(frozen=True)
class LoadedFile:
    path: Path
    module: ast.Module
    top_level: bool


@dataclass(frozen=True)
class Loaded:
    """All files of a spec, and their declarations in textual order (imports spliced in place)."""

    files: tuple[LoadedFile, ...]
    declarations: tuple[tuple[ast.Declaration, LoadedFile], ...]


def read_spec_text(path: Path, display: str, span: Span | None = None) -> str:
    """The text of a spec file, or a SpecError saying clearly why it cannot be read."""

    def fail(message: str) -> SpecError:
        if span is not None:
            return SpecError.at(span, message)
        return SpecError([Diagnostic(None, message, file=display)])

    if path.is_dir():
        raise fail(f"{display} is a folder, not a spec file")
    try:
        info = path.stat()
        # a FIFO would block forever and a device like /dev/zero never ends: only regular files
        if not stat.S_ISREG(info.st_mode):
            raise fail(f"{display} is not a regular file (a device, pipe or socket cannot be a spec)")
        if info.st_size > MAX_FILE_BYTES:
            raise fail(f"{display} is too large ({info.st_size} bytes; the limit is {MAX_FILE_BYTES})")
        with path.open("rb") as handle:
            data = handle.read(MAX_FILE_BYTES + 1)  # bounded even if the file grows meanwhile
        if len(data) > MAX_FILE_BYTES:
            raise fail(f"{display} is too large (more than {MAX_FILE_BYTES} bytes)")
    except FileNotFoundError:
        raise fail(f"cannot read {display}: no such file") from None
    except PermissionError:
        raise fail(f"cannot read {display}: permission denied") from None
    except OSError as exc:
        raise fail(f"cannot read {display}: {exc.strerror or exc}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        shown = SourceFile(display, data.decode("utf-8", errors="replace"))
        at = len(data[: exc.start].decode("utf-8", errors="replace"))
        raise SpecError.at(
            Span(shown, at, at + 1), f"not valid UTF-8 (byte 0x{data[exc.start]:02x}); save the file as UTF-8"
        ) from None
    return text.removeprefix("\ufeff")


def load_files(
    path: str | os.PathLike[str], *, allow_outside: bool = False, text: str | None = None, display: str | None = None
) -> Loaded:
    """The top-level file and every file it imports; an import's declarations stand in its place.

    With ``text``, the top-level spec is that text (``path`` then only anchors its imports).
    """
    root = Path(path)
    root_dir = root.resolve().parent
    out: list[LoadedFile] = []
    ordered: list[tuple[ast.Declaration, LoadedFile]] = []
    done: set[Path] = set()
    errors: list[Diagnostic] = []

    def visit(file: Path, display: str, chain: list[Path], span: Span | None) -> None:
        resolved = file.resolve()
        if resolved in chain:
            cycle = " -> ".join(_relative(p, root_dir) for p in chain[chain.index(resolved) :] + [resolved])
            errors.append(Diagnostic(span, f"cyclic import: {cycle}"))
            return
        if resolved in done:
            return
        top = not chain
        try:
            source = text if top and text is not None else read_spec_text(file, display, span)
            module = parse(source, display)
        except SpecError as exc:
            errors.extend(exc.diagnostics)
            done.add(resolved)
            return
        done.add(resolved)
        loaded = LoadedFile(resolved, module, top)
        out.append(loaded)
        for decl in module.declarations:
            if isinstance(decl, ast.Import):
                target = _resolve_import(file, decl, root_dir, allow_outside, errors)
                if target is not None:
                    visit(target, _display(target), chain + [resolved], decl.span)
            else:
                ordered.append((decl, loaded))

    visit(root, display or str(path), [], None)
    if errors:
        raise SpecError(errors)
    return Loaded(tuple(out), tuple(ordered))


def _relative(target: Path, folder: Path) -> str:
    try:
        return target.relative_to(folder).as_posix()
    except ValueError:
        return str(target)


def _display(target: Path) -> str:
    try:
        return os.path.relpath(target, Path.cwd())
    except ValueError:
        return str(target)


def _resolve_import(
    importer: Path, decl: ast.Import, root_dir: Path, allow_outside: bool, errors: list[Diagnostic]
) -> Path | None:
    if not decl.path:
        errors.append(Diagnostic(decl.span, "import of an empty file name"))
        return None
    target = Path(decl.path)
    if target.is_absolute() and not allow_outside:
        errors.append(
            Diagnostic(
                decl.span,
                f"import of an absolute path {decl.path!r} is not allowed (use a path relative to this file, or --allow-imports-outside)",
            )
        )
        return None
    target = (importer.parent / target).resolve()
    if not allow_outside and not target.is_relative_to(root_dir):
        errors.append(
            Diagnostic(
                decl.span, f"import {decl.path!r} leaves the folder of the top-level spec (allow it with --allow-imports-outside)"
            )
        )
        return None
    if not target.exists():
        errors.append(Diagnostic(decl.span, f"cannot import {decl.path!r}: no such file"))
        return None
    return target
