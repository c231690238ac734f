"""What the checker decides properties of: a compiled system and a way to simulate it.

The checker never imports the public façade (``hybridlang.api.Model``); it takes any object with
these members, and ``Model`` is one. So the stages stay in one direction: the api builds on the
checker, not the other way round.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol

from ..ir.nodes import System
from ..sim.options import SimOptions
from ..sim.result import Run


class Subject(Protocol):
    """A system to check, with its simulator (``hybridlang.api.Model`` is one)."""

    @property
    def system(self) -> System: ...

    def simulate(
        self,
        *,
        scenario: str | None = None,
        until: float | None = None,
        params: Mapping[str, float] | None = None,
        set: Mapping[str, float] | None = None,  # noqa: A002 - the CLI's --set
        options: SimOptions | None = None,
        **option_values: Any,
    ) -> Run:
        """One run from the given initial values and parameter values (the rest nominal)."""
        ...

    def nominal(self, scenario: str | None = None) -> tuple[dict[str, float], dict[str, float]]:
        """The nominal initial values and parameter values."""
        ...

    def default_until(self) -> float:
        """The end time of a run when none is given (the spec's horizon, else a default)."""
        ...
