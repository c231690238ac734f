"""hybridlang: a language for hybrid automata, an exact simulator and a sound checker.

    import hybridlang
    system = hybridlang.load("specs/parking.ha")
    run = system.simulate()
"""

from __future__ import annotations

from .errors import InternalError, SpecError
from .model import Model, load, loads
from .sim.options import SimOptions
from .sim.result import Event, Run, Samples, Status

__all__ = [
    "Event",
    "InternalError",
    "Model",
    "Run",
    "Samples",
    "SimOptions",
    "SpecError",
    "Status",
    "load",
    "loads",
]

__version__ = "0.1.0"
