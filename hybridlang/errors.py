"""Source positions and the two kinds of failure: errors in a spec, and bugs in hybridlang.

A ``SpecError`` carries one or more diagnostics, each pointing into a source file; it renders as
``FILE:LINE:COL: error: MESSAGE`` followed by the source line and a caret. Anything else that goes
wrong is an ``InternalError``: a bug to report, never the user's fault.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field


@dataclass(frozen=True, eq=False)
class SourceFile:
    """The text of one spec file and the name it is reported under."""

    name: str
    text: str
    _line_starts: list[int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        starts = [0]
        find = self.text.find
        i = find("\n")
        while i >= 0:  # str.find, not a loop over characters: a 50 MB file is indexed in a blink
            starts.append(i + 1)
            i = find("\n", i + 1)
        object.__setattr__(self, "_line_starts", starts)

    def position(self, offset: int) -> tuple[int, int]:
        """1-based line and column of a character offset."""
        offset = max(0, min(offset, len(self.text)))
        line = bisect.bisect_right(self._line_starts, offset) - 1
        return line + 1, offset - self._line_starts[line] + 1

    def line_text(self, line: int) -> str:
        start = self._line_starts[line - 1]
        end = self.text.find("\n", start)
        return self.text[start : end if end >= 0 else len(self.text)].rstrip("\r")


@dataclass(frozen=True, eq=False)
class Span:
    """A range of characters ``[start, end)`` of a source file."""

    source: SourceFile
    start: int
    end: int

    @property
    def line(self) -> int:
        return self.source.position(self.start)[0]

    @property
    def column(self) -> int:
        return self.source.position(self.start)[1]

    @property
    def text(self) -> str:
        return self.source.text[self.start : self.end]

    def to(self, other: Span) -> Span:
        """The span from the start of this one to the end of ``other``."""
        return Span(self.source, self.start, max(self.end, other.end))

    def __str__(self) -> str:
        return f"{self.source.name}:{self.line}:{self.column}"

    def __repr__(self) -> str:
        return f"Span({self})"


MAX_SHOWN_LINE = 200  # characters of the source line shown under a message


@dataclass(frozen=True)
class Diagnostic:
    span: Span | None
    message: str
    severity: str = "error"
    file: str | None = None  # for diagnostics with no span (e.g. an unreadable file)

    def render(self) -> str:
        if self.span is None:
            where = f"{self.file}: " if self.file else ""
            return f"{where}{self.severity}: {self.message}"
        line, col = self.span.line, self.span.column
        head = f"{self.span.source.name}:{line}:{col}: {self.severity}: {self.message}"
        text = self.span.source.line_text(line)
        # Show a window of a very long line around the column, so a 1 MB line prints briefly.
        offset = 0
        if len(text) > MAX_SHOWN_LINE:
            offset = max(0, col - 1 - MAX_SHOWN_LINE // 2)
            text = text[offset : offset + MAX_SHOWN_LINE]
        text = "".join(ch if ch.isprintable() or ch == "\t" else "?" for ch in text)
        # Keep tabs so the caret lines up under the source character.
        pad = "".join("\t" if ch == "\t" else " " for ch in text[: col - 1 - offset])
        width = max(1, min(self.span.end - self.span.start, len(text) - (col - 1 - offset)))
        caret = "^" + "~" * (width - 1) if width > 1 else "^"
        return f"{head}\n    {text}\n    {pad}{caret}"


class SpecError(Exception):
    """One or more errors in a spec (syntax, names, types, imports)."""

    def __init__(self, diagnostics: list[Diagnostic]):
        super().__init__(diagnostics[0].message if diagnostics else "error in spec")
        self.diagnostics = list(diagnostics)

    @classmethod
    def at(cls, span: Span | None, message: str) -> SpecError:
        return cls([Diagnostic(span, message)])

    def render(self) -> str:
        return "\n".join(d.render() for d in self.diagnostics)

    def __str__(self) -> str:
        return self.render()


class OptionError(ValueError):
    """An option (of a simulation or a check) has a value that cannot work; the message says which and why."""


class InternalError(Exception):
    """A bug in hybridlang (not in the user's spec)."""


class Diagnostics:
    """Collects errors during a pass, so that all errors of a file are reported at once."""

    def __init__(self) -> None:
        self.items: list[Diagnostic] = []

    def error(self, span: Span | None, message: str) -> None:
        self.items.append(Diagnostic(span, message))

    def __bool__(self) -> bool:
        return bool(self.items)

    def raise_if_any(self) -> None:
        """Raise all errors, sorted by position; at one position only the first reported (a
        keyword used as a name is not also an unknown name)."""
        if self.items:
            seen: set = set()
            unique = []
            for d in self.items:
                key = (d.span.source.name, d.span.start) if d.span else (d.file, d.message)
                if key not in seen:
                    seen.add(key)
                    unique.append(d)
            unique.sort(key=lambda d: (d.span.source.name, d.span.start) if d.span else ("", 0))
            raise SpecError(unique)
