"""Exporters of a ``System`` to the model files of other tools: SpaceEx, Flow*, dReach.

``export(system, to, options)`` returns an ``Exported`` (the model text, SpaceEx's .cfg text,
the warnings); a construct the format cannot hold is a located ``SpecError``. The formats and what
each holds are in docs/formats.md ("Export to other tools").
"""

from __future__ import annotations

from ...ir.nodes import System
from .common import Exported, ExportOptions, Unsupported, refusal
from .dreach import export_dreach
from .flowstar import export_flowstar
from .spaceex import export_spaceex

FORMATS = ("spaceex", "flowstar", "drh")
SUFFIXES = {"spaceex": (".xml",), "flowstar": (".model",), "drh": (".drh",)}


def export(system: System, to: str, options: ExportOptions | None = None) -> Exported:
    options = options or ExportOptions()
    _refuse_unexported(system, to)
    if to == "spaceex":
        return export_spaceex(system, options)
    if to == "flowstar":
        return export_flowstar(system, options)
    if to == "drh":
        return export_dreach(system, options)
    raise ValueError(f"unknown export format {to!r} (one of {', '.join(FORMATS)})")


def _refuse_unexported(system: System, to: str) -> None:
    """The forms of the language a format cannot hold at all: a located refusal (what a format
    holds in part is refused where it is written)."""
    name = {"spaceex": "SpaceEx", "flowstar": "Flow*", "drh": "dReach"}.get(to, to)
    if to == "drh":  # an 'any in [a, b]' is a variable the jump leaves free (dreach.py); a constant input its value
        for n, i in system.inputs.items():
            if not i.hidden and i.range.low.value != i.range.high.value:
                raise refusal(
                    name,
                    i.span,
                    f"the input {n}",
                    Unsupported(
                        "a time-varying input (dReach's runs have no disturbances; a value constant over a run is a 'param')"
                    ),
                )


__all__ = ["FORMATS", "SUFFIXES", "ExportOptions", "Exported", "export"]
