"""Side-by-side timing: repetitions of the compared programs interleaved, medians reported."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def interleaved(programs: dict[str, Callable[[], object]], repeats: int, *, warmup: bool = True) -> dict[str, list[float]]:
    """Seconds of each program per repetition. Within a repetition every program runs once; the
    order alternates between repetitions (A B, B A, ...) so a drift in the machine's load falls
    on both sides alike."""
    names = list(programs)
    if warmup:
        for name in names:
            programs[name]()
    times: dict[str, list[float]] = {name: [] for name in names}
    for r in range(repeats):
        order = names if r % 2 == 0 else names[::-1]
        for name in order:
            start = time.perf_counter()
            programs[name]()
            times[name].append(time.perf_counter() - start)
    return times


def median(values: list[float]) -> float:
    return statistics.median(values)


def spread(values: list[float]) -> str:
    """min-max of the repetitions, for the reader to judge the noise."""
    return f"{min(values) * 1e3:.1f}-{max(values) * 1e3:.1f}"
