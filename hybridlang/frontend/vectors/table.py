"""The shaped names of a spec: declared vectors (``var x[3]``, ``param k[2]``, ``input u[2]``),
vector and matrix constants, and lets whose value is a vector or a matrix.

A name's value is its entries, each the scalar name the IR sees (``x[1]``, ``A[1,2]``); an entry
of a constant that is written as a number literal is used as that literal, so that the zeros
and ones of a matrix vanish from its products (``A * x`` with ``A = [[0, 1], [-1, 0]]`` is
``[x[2], -x[1]]``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ...errors import Diagnostics, Span
from .. import ast
from .expand import Expander
from .shapes import Shape, Shaped, entry_names, literal, moved


@dataclass(frozen=True)
class Entry:
    """A declared vector or matrix: its kind ("var", "param", "input", "const", "let"), shape,
    entry names and, for constants, the entries written as literals (None where not)."""

    kind: str
    shape: Shape
    names: tuple[str, ...]
    span: Span
    literals: tuple[ast.Expr | None, ...] = ()


@dataclass
class ShapeTable:
    """The shaped names, filled by declarations.py: vectors as they are declared, constants in
    text order, lets on first use (a let may be used above its declaration)."""

    diag: Diagnostics
    entries: dict[str, Entry] = field(default_factory=dict)
    declared: dict[str, list[tuple[str, Span]]] = field(default_factory=dict)  # every declaration: kind, where
    lets: dict[str, ast.Let] = field(default_factory=dict)
    let_values: dict[str, Shaped | None] = field(default_factory=dict)
    pending_consts: set[str] = field(default_factory=set)  # declared below the constant being read
    scalar_consts: dict[str, ast.Expr] = field(default_factory=dict)  # the scalar constants so far: name -> value
    early: list[tuple[ast.Name, ast.Element | None]] = field(default_factory=list)  # constants read above their declaration
    resolving: list[str] = field(default_factory=list)
    cycles: list[list[str]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.expander = Expander(self, self.diag)

    # ------------------------------------------------------------ declaring

    def declare(self, name: ast.Name, kind: str) -> None:
        """Note a declaration (a second one of a vector's name is reported by report_duplicates:
        the compiler sees only the entries' names)."""
        self.declared.setdefault(name.name, []).append((kind, name.span))

    def add(self, name: ast.Name, kind: str, value: Shaped, literals: bool = False) -> None:
        if name.name in self.entries:
            return  # a duplicate: reported by report_duplicates
        written = tuple(literal_or_none(e) for e in value.entries) if literals else ()
        self.entries[name.name] = Entry(kind, value.shape, tuple(entry_names(name.name, value.shape)), name.span, written)

    # ------------------------------------------------------------ reading

    def lookup(self, node: ast.Name, element: ast.Element | None = None) -> Shaped | None:
        """The value of a shaped name (None for a scalar one); ``element``: read as its entry."""
        entry = self.entries.get(node.name)
        if entry is None and node.name in self.lets:
            self.let_value(node.name)
            entry = self.entries.get(node.name)
        if entry is None:
            if node.name in self.pending_consts:
                self.early.append((node, element))
            return None
        names = [ast.Name(n, node.span) for n in entry.names]
        if entry.literals:
            return Shaped(entry.shape, tuple(moved(w, node.span) if w is not None else n for w, n in zip(entry.literals, names)))
        return Shaped(entry.shape, tuple(names))

    def let_value(self, name: str) -> Shaped | None:
        """The expanded value of let ``name`` (once; a let in its own definition is a cycle)."""
        if name in self.let_values:
            return self.let_values[name]
        if name in self.resolving:
            self.cycles.append(self.resolving[self.resolving.index(name) :] + [name])
            return None
        decl = self.lets[name]
        self.resolving.append(name)
        value = self.expander.expand(decl.value)
        self.resolving.pop()
        self.let_values[name] = value
        if value is not None and not value.shape.scalar:
            self.add(decl.name, "let", value)
        return value

    def report_cycles(self) -> None:
        """Cycles through a vector let (a scalar cycle is the compiler's to report)."""
        for cycle in self.cycles:
            if any(n in self.entries for n in cycle):
                decl = self.lets[cycle[-2]]
                self.diag.error(decl.name.span, "cyclic definition: " + " -> ".join(cycle))

    def report_duplicates(self) -> None:
        for name in self.entries:
            (kind, first), *others = self.declared[name]
            for _, where in others:
                self.diag.error(where, f"duplicate name {name!r} (already declared as {kind} at {first})")

    def report_early(self) -> None:
        for node, element in self.early:
            entry = self.entries.get(node.name)
            if entry is not None and entry.kind == "const":
                self.diag.error(node.span, f"constant {node.name!r} is used before it is declared (at {entry.span})")
            elif element is not None:
                self.diag.error(element.span, f"{node.name!r} is not a vector or a matrix: it has no entries to index")

    def pending(self, name: str) -> bool:
        """Whether ``name`` is a constant declared below the one being read."""
        return name in self.pending_consts


def literal_or_none(e: ast.Expr) -> ast.Expr | None:
    return e if literal(e) is not None else None
