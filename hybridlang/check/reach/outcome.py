"""How the analysis of one box ends: decided properties, or the reason it stopped (``Abort``),
and the counts the analysis keeps on the way (``Tally``)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


class Abort(Exception):
    """The analysis of this box cannot continue: why, and whether splitting the box may help."""

    def __init__(self, reason: str, *, split_may_help: bool = True):
        super().__init__(reason)
        self.reason = reason
        self.split_may_help = split_may_help


class PrecisionLost(Abort):
    """A remainder of the flowpipe grew past ``max_remainder`` (stepping.py): the branch may be
    split where its remainders were still small (split.py ``split_back``). ``order_may_help``:
    the whole box lost it late (``ReachOptions.raise_after``), the next order may get it there."""

    def __init__(self, reason: str, *, split_may_help: bool = True, order_may_help: bool = False):
        super().__init__(reason, split_may_help=split_may_help)
        self.order_may_help = order_may_help


@dataclass
class Tally:
    """What one box's analysis has done so far, shared by its parts."""

    steps: int = 0  # validated flowpipe steps (each attempt counts)
    max_jumps: int = 0  # the most jumps on a path so far
    pieces: int = 0  # splits made in the middle of the analysis (split.py)
    branches: int = 0  # branches forked (jumps enabled together, choices: choices.py)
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
    blocking: str = ""  # where runs may stop at an invariant (the regions past it are a superset)


@dataclass(frozen=True)
class Region:
    """An enclosure the analysis computed: every run from the box, at its times inside the
    region's time range in the mode vector ``modes``, has its state in ``box``."""

    t: tuple[float, float]
    modes: tuple[tuple[str, str], ...]  # (automaton, mode)
    box: tuple[tuple[float, float], ...]  # per variable, in the system's order
    models: RegionModels | None = None  # with ReachOptions.record_models
    # the truth on the whole region (1 true, -1 false, 0 undecided) of each recorded goal's
    # condition (PropertyGoal.recorded), in the order of the goals
    truths: tuple[int, ...] = ()


@dataclass(frozen=True)
class Coordinate:
    """What a normalized variable d_k of the Taylor models stands for: the initial value of a
    variable or a parameter's value, ``centre + radius * u`` with u = ``piece``'s midpoint plus
    its half-width times d_k (u in [-1, 1] over the whole box; ``piece`` its part on one branch)."""

    kind: str  # "var" or "param"
    name: str
    centre: float
    radius: float
    piece: tuple[float, float]


@dataclass(frozen=True, eq=False)
class RegionModels:
    """A region's Taylor models, as functions of d_1 .. d_m in [-1, 1] (``coordinates``) and the
    local time s in [0, 1] (the last exponent), each a polynomial (``coeffs`` over the monomials
    ``exponents``) plus an interval remainder. For every run from the piece that takes the jumps
    ``path``, and every s, the run is at some instant in the time model's value with its state
    in the state models' values (each polynomial evaluated exactly plus its remainder)."""

    coordinates: tuple[Coordinate, ...]
    path: tuple[str, ...]
    exponents: np.ndarray  # (monomials, m + 1): shared by every region of a box
    time: tuple[np.ndarray, tuple[float, float]]
    state: tuple[tuple[np.ndarray, tuple[float, float]], ...]  # per variable, in the system's order
