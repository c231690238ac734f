"""Interval arithmetic with outward rounding: the numeric ground of the sound checker.

``core``: the ``Interval`` type, its arithmetic and elementary functions, and the rounding policy
that makes every result contain the exact real one (its docstring is the statement of
soundness); ``rounding``: directed rounding of single floats; ``truth``: three-valued
comparisons; ``walker``: an IR expression enclosed over a box (``evaluate_interval``, and
``enclose_real`` typed for a real expression); ``constants``: enclosures of a system's constants
and constant expressions.
"""

from ....ir.kleene import and3, not3, or3
from .constants import constant_enclosures, range_enclosure, value_enclosure
from .core import ENTIRE, HALF_PI, PI, DomainError, EmptyIntervalError, Interval, PartialDomainError, atan2, from_fraction, hull
from .rounding import LIBM_ULPS
from .truth import (
    certainly,
    certainly_ge,
    certainly_gt,
    certainly_le,
    certainly_lt,
    eq,
    ge,
    gt,
    le,
    lt,
    ne,
    possibly,
    possibly_ge,
    possibly_gt,
    possibly_le,
    possibly_lt,
)
from .walker import enclose_real, evaluate_interval

__all__ = [
    "DomainError",
    "EmptyIntervalError",
    "ENTIRE",
    "HALF_PI",
    "Interval",
    "LIBM_ULPS",
    "PI",
    "PartialDomainError",
    "and3",
    "atan2",
    "certainly",
    "certainly_ge",
    "certainly_gt",
    "certainly_le",
    "certainly_lt",
    "constant_enclosures",
    "eq",
    "enclose_real",
    "evaluate_interval",
    "from_fraction",
    "ge",
    "gt",
    "hull",
    "le",
    "lt",
    "ne",
    "not3",
    "or3",
    "possibly",
    "possibly_ge",
    "possibly_gt",
    "possibly_le",
    "possibly_lt",
    "range_enclosure",
    "value_enclosure",
]
