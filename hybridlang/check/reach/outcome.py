"""How the analysis of one box ends: decided properties, or the reason it stopped (``Abort``),
and the counts the analysis keeps on the way (``Tally``)."""

from __future__ import annotations

from dataclasses import dataclass, field


class Abort(Exception):
    """The analysis of this box cannot continue: why, and whether splitting the box may help."""

    def __init__(self, reason: str, *, split_may_help: bool = True):
        super().__init__(reason)
        self.reason = reason
        self.split_may_help = split_may_help


@dataclass
class Tally:
    """What one box's analysis has done so far, shared by its parts."""

    steps: int = 0  # validated flowpipe steps (each attempt counts)
    max_jumps: int = 0  # the most jumps on a path so far
    pieces: int = 0  # splits made in the middle of the analysis (split.py)
    gathered: bool = False  # a crossing was gathered into a box (crossing_gathered.py)
    rescaled: bool = False  # a crossing was integrated in the guard's coordinate (crossing_rescaled.py)
    rescale_failures: list[str] = field(default_factory=list)  # why crossings in the guard's coordinate failed


@dataclass
class BoxOutcome:
    """Result of analysing one initial box: per property, decided (True) or not (with reason)."""

    decided: dict[str, bool]
    reasons: dict[str, str]
    aborted: Abort | None
    steps: int = 0
    jumps: int = 0
    all_rest: bool = False  # every branch came to rest: the verdicts hold for all time
    paths: list[str] = field(default_factory=list)
    # with ReachOptions.record_regions: every region the properties were checked on (Region), and
    # the time up to which they enclose every run from the box (the horizon unless aborted)
    regions: list = field(default_factory=list)
    covered: float = float("inf")


@dataclass(frozen=True)
class Region:
    """An enclosure the analysis computed: every run from the box, at its times inside the
    region's time range in the mode vector ``modes``, has its state in ``box``."""

    t: tuple[float, float]
    modes: tuple[tuple[str, str], ...]  # (automaton, mode)
    box: tuple[tuple[float, float], ...]  # per variable, in the system's order
