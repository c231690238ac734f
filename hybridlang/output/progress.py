"""Live progress on a terminal, drawn with rich: one line per property of a check (its verdict
once reached; else the method working on it, its seconds, the boxes done of those known and
the time its flowpipe has reached of the horizon), and the runs done of an ensemble.

Only on a terminal: the command line uses these when standard error is one and ``--quiet`` is
not given; nothing of it reaches standard output, a JSON file or a pipe. The displays read the
checker's ``Progress`` record from rich's refresh thread and never write to it.
"""

from __future__ import annotations

import contextlib
import time as _time
from collections.abc import Iterator, Mapping, Sequence
from typing import TextIO

REFRESH_PER_SECOND = 4


def wanted(stream: TextIO, quiet: bool) -> bool:
    """Whether a live display belongs on ``stream``: a terminal, and not ``--quiet``."""
    if quiet:
        return False
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


class CheckDisplay:
    """The table of a check in progress: ``names`` in order, the verdicts reached so far
    (``decided``) and the checker's ``progress`` (check.state.Progress)."""

    def __init__(self, names: Sequence[str], decided: Mapping, progress):
        self.names, self.decided, self.progress = list(names), decided, progress
        self.started = _time.perf_counter()
        self._last = None

    def rows(self) -> list[tuple[str, str, str, str]]:
        """(property, state, seconds, progress) per property, as the display shows them."""
        progress = self.progress
        working = dict(progress.working)
        detail = dict(progress.detail)
        method = progress.method
        out = []
        for name in self.names:
            result = self.decided.get(name)
            if result is not None:
                out.append((name, f"{result.verdict.value} ({result.method.value})", f"{result.seconds:.1f} s", ""))
                continue
            seconds = progress.seconds(name)
            if name in working:
                out.append((name, method or "working", f"{seconds:.1f} s", _detail(detail)))
            else:
                out.append((name, "waiting" if seconds == 0 else "open", f"{seconds:.1f} s", ""))
        return out

    def __rich__(self):
        from rich.table import Table

        try:
            table = Table(box=None, pad_edge=False, show_header=True, header_style="bold")
            for column in ("property", "now", "seconds", "progress"):
                table.add_column(column, justify="right" if column == "seconds" else "left")
            for row in self.rows():
                table.add_row(*row)
            table.caption = f"checking: {_time.perf_counter() - self.started:.0f} s"
            self._last = table
        except RuntimeError:  # a record changed size while it was read: show the last table
            pass
        return self._last if self._last is not None else ""


def _detail(detail: Mapping[str, float]) -> str:
    parts = []
    if "boxes_total" in detail:
        parts.append(f"boxes {int(detail.get('boxes_done', 0))}/{int(detail['boxes_total'])}")
    if "time" in detail and "horizon" in detail:
        parts.append(f"t = {detail['time']:.3g} of {detail['horizon']:.3g}")
    return ", ".join(parts)


class RunsDisplay:
    """An ensemble in progress: runs done of ``total`` (``done()`` reads the count)."""

    def __init__(self, total: int, done):
        self.total, self.done = total, done
        self.started = _time.perf_counter()

    def __rich__(self):
        n = self.done()
        elapsed = _time.perf_counter() - self.started
        return f"runs done: {n:,} of {self.total:,} ({elapsed:.0f} s)"


@contextlib.contextmanager
def live(display, stream: TextIO) -> Iterator[None]:
    """``display`` shown live on ``stream`` (a terminal) while the block runs, then removed."""
    from rich.console import Console
    from rich.live import Live

    console = Console(file=stream, highlight=False)
    with Live(
        display,
        console=console,
        refresh_per_second=REFRESH_PER_SECOND,
        transient=True,
        redirect_stdout=False,
        redirect_stderr=False,
    ):
        yield
