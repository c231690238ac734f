"""Frozen, self-validating options of a check."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import OptionError

METHODS = ("auto", "falsify", "induction", "bmc", "reach")


@dataclass(frozen=True, kw_only=True)
class CheckOptions:
    method: str = "auto"
    seed: int = 0
    jobs: int = 1
    timeout: float | None = None  # seconds per property (None: no limit)
    falsify_runs: int = 200
    bmc_jumps: int = 12
    order: int | None = None  # Taylor model order (None: by the number of uncertain values, reach.auto_order)
    step: float = 0.05  # initial flowpipe step
    max_boxes: int = 32  # initial-set boxes after splitting

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise OptionError(f"unknown method {self.method!r}; choose one of {', '.join(METHODS)}")
        if self.jobs < 1:
            raise OptionError("--jobs must be at least 1")
        if self.timeout is not None and not self.timeout > 0:
            raise OptionError("--timeout must be positive")
        if self.order is not None and not 1 <= self.order <= 10:
            raise OptionError("the Taylor model order must be between 1 and 10")
        if not self.step > 0:
            raise OptionError("the flowpipe step must be positive")
        if self.falsify_runs < 0 or self.bmc_jumps < 0 or self.max_boxes < 1:
            raise OptionError("falsification runs, BMC jumps and boxes must be non-negative (boxes >= 1)")
