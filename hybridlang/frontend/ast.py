"""The abstract syntax tree: frozen dataclasses, each with the source span it came from.

Nothing here knows about lark; the parser builds these nodes and every later stage reads them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ..errors import Span

# ---------------------------------------------------------------- expressions


@dataclass(frozen=True)
class Number:
    text: str  # the literal as written, so that 0.1 stays exactly one tenth
    span: Span


@dataclass(frozen=True)
class Boolean:
    value: bool
    span: Span


# the functions of vectors and matrices (frontend/vectors writes them as their entries)
VECTOR_FUNCTIONS = ("dot", "transpose", "sum", "norm")


@dataclass(frozen=True)
class Name:
    name: str
    span: Span


@dataclass(frozen=True)
class ModeRef:
    """``Automaton.Mode``: true while that automaton is in that mode."""

    automaton: Name
    mode: Name
    span: Span


@dataclass(frozen=True)
class Call:
    function: Name
    args: tuple[Expr, ...]
    span: Span


@dataclass(frozen=True)
class Unary:
    op: str  # "-" or "not"
    operand: Expr
    span: Span


@dataclass(frozen=True)
class Binary:
    op: str  # + - * / ^ and or implies < <= > >= == !=
    left: Expr
    right: Expr
    span: Span


@dataclass(frozen=True)
class InRange:
    """``e in [lo, hi]``."""

    operand: Expr
    low: Expr
    high: Expr
    span: Span


@dataclass(frozen=True)
class IfThenElse:
    condition: Expr
    then: Expr
    otherwise: Expr
    span: Span


@dataclass(frozen=True)
class AnyIn:
    """``any in [low, high]``: in a reset, some value of the interval (each jump chooses)."""

    low: Expr
    high: Expr
    span: Span


@dataclass(frozen=True)
class Temporal:
    """``always [a, b] P``, ``eventually [a, b] P`` (one operand) or ``P until [a, b] Q`` (two):
    only a property may hold one (the compiler refuses it anywhere else)."""

    op: str  # "always", "eventually", "until"
    start: Expr
    end: Expr
    operands: tuple[Expr, ...]
    span: Span


@dataclass(frozen=True)
class Element:
    """``x[2]``, ``A[1, 2]``: an entry of a vector or a matrix (1-based, integer literals)."""

    name: Name
    indices: tuple[Expr, ...]
    span: Span


@dataclass(frozen=True)
class ListLiteral:
    """``[1, 0, 0]`` (a vector) or ``[[0, 1], [-1, 0]]`` (a matrix, row by row)."""

    items: tuple[Expr, ...]
    span: Span


Expr = Number | Boolean | Name | ModeRef | Call | Unary | Binary | InRange | IfThenElse | AnyIn | Temporal | Element | ListLiteral


def has_temporal(node: object) -> bool:
    """Whether the expression ``node`` holds a temporal operator anywhere."""
    if isinstance(node, Temporal):
        return True
    if isinstance(node, tuple):
        return any(has_temporal(n) for n in node)
    if not dataclasses.is_dataclass(node) or isinstance(node, type):
        return False
    return any(has_temporal(getattr(node, f.name)) for f in dataclasses.fields(node) if f.name != "span")


def mode_refs(node: object) -> list[ModeRef]:
    """The mode tests ``A.M`` of the expression ``node``, in source order."""
    if isinstance(node, ModeRef):
        return [node]
    if isinstance(node, tuple):
        return [r for n in node for r in mode_refs(n)]
    if not dataclasses.is_dataclass(node) or isinstance(node, type):
        return []
    return [r for f in dataclasses.fields(node) if f.name != "span" for r in mode_refs(getattr(node, f.name))]


# ---------------------------------------------------------------- declarations


@dataclass(frozen=True)
class Range:
    low: Expr
    high: Expr
    span: Span


@dataclass(frozen=True)
class SystemDecl:
    name: Name
    span: Span


@dataclass(frozen=True)
class Import:
    path: str
    span: Span


@dataclass(frozen=True)
class Horizon:
    value: Expr
    span: Span


@dataclass(frozen=True)
class Unit:
    """``unit m/s^2``: (base unit, power) in the order written (``1`` contributes none)."""

    factors: tuple[tuple[str, int], ...]
    span: Span


@dataclass(frozen=True)
class Const:
    name: Name
    value: Expr
    span: Span
    unit: Unit | None = None


@dataclass(frozen=True)
class Param:
    name: Name
    value: Expr | None
    range: Range | None
    span: Span
    unit: Unit | None = None
    length: int | None = None  # ``NAME[n]``: a vector of n entries
    entry_ranges: tuple[Range, ...] | None = None  # ``in [[lo1, hi1], ...]``: one range per entry


@dataclass(frozen=True)
class Input:
    """``input w in [a, b]``: a bounded function of time the environment chooses."""

    name: Name
    range: Range | None  # None only for a vector with ``entry_ranges``
    span: Span
    unit: Unit | None = None
    length: int | None = None  # ``NAME[n]``: a vector of n inputs
    entry_ranges: tuple[Range, ...] | None = None  # one range per entry (else ``range`` is every entry's)


@dataclass(frozen=True)
class Var:
    name: Name
    value: Expr | None
    range: Range | None
    span: Span
    unit: Unit | None = None
    length: int | None = None  # ``NAME[n]``: a vector of n entries
    entry_ranges: tuple[Range, ...] | None = None  # ``in [[lo1, hi1], ...]``: one range per entry


@dataclass(frozen=True)
class Let:
    name: Name
    value: Expr
    span: Span
    unit: Unit | None = None


@dataclass(frozen=True)
class Flow:
    """``x' = e`` inside a ``flow { }`` block."""

    variable: Name
    value: Expr
    span: Span
    element: Element | None = None  # ``x[2]`` written as the target (``variable`` is then ``x``)


@dataclass(frozen=True)
class Invariant:
    condition: Expr
    span: Span


@dataclass(frozen=True)
class Reset:
    variable: Name
    value: Expr
    span: Span
    element: Element | None = None  # ``x[2]`` written as the target (``variable`` is then ``x``)


@dataclass(frozen=True)
class Jump:
    target: Name
    guard: Expr | None  # None: always enabled
    resets: tuple[Reset, ...]
    span: Span
    may: bool = False  # a may-jump: it may be taken while its guard holds, it is not urgent
    label: Name | None = None  # ``on LABEL``: a synchronisation label


@dataclass(frozen=True)
class Mode:
    name: Name
    initial: bool
    flows: tuple[Flow, ...]
    invariants: tuple[Invariant, ...]
    jumps: tuple[Jump, ...]
    span: Span


@dataclass(frozen=True)
class Automaton:
    name: Name
    variables: tuple[Var, ...]
    lets: tuple[Let, ...]
    modes: tuple[Mode, ...]
    span: Span


@dataclass(frozen=True)
class Assignment:
    name: Name
    value: Expr
    span: Span
    element: Element | None = None  # ``x[2]`` written as the target (``name`` is then ``x``)


@dataclass(frozen=True)
class PictureItem:
    """One thing a picture draws: a ``path`` through points, a ``box`` (two ranges, x then y), a
    ``point``, or the ``colour`` of a mode (its ``name`` is then the mode, A.M)."""

    kind: str
    name: Name | ModeRef
    values: tuple  # path, point: (x, y) expression pairs; box: two Ranges; colour: the colour text
    span: Span


@dataclass(frozen=True)
class Picture:
    """``picture { ... }``: what plots draw besides the runs."""

    items: tuple[PictureItem, ...]
    span: Span


@dataclass(frozen=True)
class Scenario:
    name: Name
    assignments: tuple[Assignment, ...]
    span: Span


@dataclass(frozen=True)
class Property:
    name: Name
    kind: str  # "always", "eventually", "reachable"; "stl": a formula with no kind in front
    condition: Expr
    within: Expr | None
    span: Span
    window_start: Expr | None = None  # ``within [t1, t2]`` / ``during [t1, t2]``: t1 (``within`` is t2)
    entry: ModeRef | None = None  # ``after entering A.M``: the claim starts at each entry into that mode


@dataclass(frozen=True)
class InvariantDecl:
    """``invariant NAME: EXPR`` at top level: a strengthening for inductive proofs."""

    name: Name
    condition: Expr
    span: Span


@dataclass(frozen=True)
class InitialSet:
    """``initial COND``: a condition every initial state satisfies, besides the boxes."""

    condition: Expr
    span: Span


Declaration = (
    SystemDecl
    | Import
    | Horizon
    | Const
    | Param
    | Var
    | Input
    | Let
    | Automaton
    | Scenario
    | Property
    | InvariantDecl
    | Picture
    | InitialSet
)


@dataclass(frozen=True)
class Module:
    """The declarations of one file, in source order."""

    declarations: tuple[Declaration, ...]
    span: Span
    problems: tuple = ()  # errors that did not stop parsing (keywords as names, bad numbers): the compiler reports them
    uses_vectors: bool = False  # written with vectors or matrices (frontend/vectors makes them scalars)
