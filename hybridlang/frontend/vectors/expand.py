"""Vector expressions -> their entries: each entry a scalar AST expression, so that the
compiler, and every stage after it, sees numbers and conditions only.

``Expander.expand`` takes an AST expression and returns it as a ``Shaped`` value; a shape
mistake (``A * x`` with sizes that do not fit, a vector where a number is needed, an index out
of range) is a located error naming both shapes. Names are looked up in a ``Table`` (the
declared vectors, constants and lets; frontend/vectors/declarations.py).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from fractions import Fraction
from typing import Any, Protocol

from ...errors import Diagnostics
from ...ir.nodes import FUNCTIONS
from .. import ast
from .shapes import MAX_ENTRIES, MAX_WORK, SCALAR, Shape, Shaped, indices, plus, scalar, times, total

MAX_INDEX_DEPTH = 50  # constants naming constants, at most this deep, in an index


def whole_constant(node: ast.Expr, consts: Mapping[str, ast.Expr], depth: int = 0) -> int | str:
    """The value of a constant index expression (numbers, scalar constants declared above it,
    + - * / ^ and unary minus), exactly; else why not, as a phrase."""
    value = _exact(node, consts, depth)
    if isinstance(value, str):
        return value
    if value.denominator != 1:
        return f"it is {value}, not a whole number"
    return int(value)


def _exact(node: ast.Expr, consts: Mapping[str, ast.Expr], depth: int) -> Fraction | str:
    if depth > MAX_INDEX_DEPTH:
        return "its constants are nested too deep"
    if isinstance(node, ast.Number):
        try:
            return Fraction(node.text)
        except ValueError:
            return f"{node.text!r} is not a number"
    if isinstance(node, ast.Name):
        found = consts.get(node.name)
        if found is None:
            return f"{node.name!r} is not a constant declared above it"
        return _exact(found, consts, depth + 1)
    if isinstance(node, ast.Unary) and node.op == "-":
        inner = _exact(node.operand, consts, depth + 1)
        return inner if isinstance(inner, str) else -inner
    if isinstance(node, ast.Binary) and node.op in ("+", "-", "*", "/", "^"):
        a = _exact(node.left, consts, depth + 1)
        if isinstance(a, str):
            return a
        b = _exact(node.right, consts, depth + 1)
        if isinstance(b, str):
            return b
        if node.op == "/" and b == 0:
            return "it divides by 0"
        if node.op == "^" and (b.denominator != 1 or abs(b) > 64):
            return "an exponent in an index is a whole number up to 64"
        ops = {"+": lambda: a + b, "-": lambda: a - b, "*": lambda: a * b, "/": lambda: a / b, "^": lambda: a ** int(b)}
        if node.op == "^" and a == 0 and b < 0:
            return "it divides by 0"
        return ops[node.op]()
    return "only numbers, constants and + - * / ^ make an index"


# the functions of vectors and matrices (the compiler's FUNCTIONS take numbers)
VECTOR_FUNCTIONS = ast.VECTOR_FUNCTIONS


class Table(Protocol):
    def lookup(self, node: ast.Name, element: ast.Element | None = None) -> Shaped | None:
        """The value of a declared vector, matrix or vector let; None for a scalar name."""

    def pending(self, name: str) -> bool:
        """Whether ``name`` is a constant not declared yet where it is read."""

    @property
    def scalar_consts(self) -> Mapping[str, ast.Expr]:
        """The scalar constants declared so far: name -> value (for constant indices)."""


class Expander:
    """Expands expressions over one spec's table of shaped names, reporting into ``diag``."""

    def __init__(self, table: Table, diag: Diagnostics):
        self.table = table
        self.diag = diag

    def expand(self, node: ast.Expr) -> Shaped | None:
        rule = _RULES.get(type(node))
        if rule is None:
            return scalar(node)  # numbers, booleans, mode tests: scalars as they are
        return rule(self, node)

    def expand_scalar(self, node: ast.Expr, what: str, want: str) -> ast.Expr | None:
        """``node`` where ``want`` (a number, a condition) is needed (``what`` says where)."""
        out = self.expand(node)
        if out is None:
            return None
        if not out.shape.scalar:
            self.diag.error(node.span, f"{what} must be {want}, but this is {out.shape}")
            return None
        return out.entries[0]

    # ------------------------------------------------------------ leaves

    def _name(self, node: ast.Name) -> Shaped | None:
        found = self.table.lookup(node)
        return found if found is not None else scalar(node)

    def _element(self, node: ast.Element) -> Shaped | None:
        base = self.table.lookup(node.name, node)
        where = self._indices(node)
        if where is None:
            return None
        if base is None and self.table.pending(node.name.name):
            return scalar(ast.Number("0", node.span))  # read too early: reported once constants are known
        if base is None:
            self.diag.error(node.span, f"{node.name.name!r} is not a vector or a matrix: it has no entries to index")
            return None
        dims = base.shape.dims
        if len(where) != len(dims):
            form = f"{node.name.name}[i]" if len(dims) == 1 else f"{node.name.name}[i, j]"
            self.diag.error(node.span, f"{node.name.name!r} is {base.shape}: index it as {form}")
            return None
        for k, (index, size) in enumerate(zip(where, dims)):
            if not 1 <= index <= size:
                what = ("rows", "columns")[k] if len(dims) == 2 else "entries"
                self.diag.error(
                    node.indices[k].span,
                    f"index {index} is out of range: {node.name.name!r} is {base.shape} ({what} 1 to {size})",
                )
                return None
        return scalar(base.entry(*(i - 1 for i in where)))

    def _indices(self, node: ast.Element) -> list[int] | None:
        """The indices, each a whole number or a constant expression of one (``x[n - 1]`` with
        ``const n = 3``): there are no loops, so an index is known when the spec is compiled."""
        out = []
        for index in node.indices:
            if isinstance(index, ast.Number) and index.text.isdigit():
                out.append(int(index.text))
                continue
            value = whole_constant(index, self.table.scalar_consts)
            if isinstance(value, str):
                self.diag.error(
                    index.span,
                    f"an index is a whole number or a constant expression of one (x[2], x[n - 1]), not "
                    f"{index.span.text!r}: {value}",
                )
                return None
            out.append(value)
        return out

    def _list(self, node: ast.ListLiteral) -> Shaped | None:
        shaped: list[Shaped] = []
        entries = 0
        for item in node.items:  # one by one, so that a list too large stops early
            value = self.expand(item)
            if value is None:
                return None
            shaped.append(value)
            entries += value.shape.size
            if entries > MAX_ENTRIES:
                self.diag.error(node.span, f"this matrix has more than {MAX_ENTRIES:,} entries")
                return None
        first = shaped[0].shape
        if first.scalar and all(i.shape.scalar for i in shaped):
            return Shaped(Shape((len(shaped),)), tuple(i.entries[0] for i in shaped))
        if len(first.dims) == 1 and all(i.shape == first for i in shaped):
            return Shaped(Shape((len(shaped), first.dims[0])), tuple(e for i in shaped for e in i.entries))
        for item, value in zip(node.items, shaped):
            if len(value.shape.dims) > 1:
                self.diag.error(item.span, f"the items of a list are numbers or vectors, not matrices (this is {value.shape})")
                return None
            if value.shape != first:
                self.diag.error(
                    item.span,
                    f"the items of a list are all numbers (a vector) or all vectors of one length (the rows of a matrix): "
                    f"the first is {first}, this one {value.shape}",
                )
                return None
        return None  # pragma: no cover - one of the items differs

    # ------------------------------------------------------------ operators

    def _unary(self, node: ast.Unary) -> Shaped | None:
        arg = self.expand(node.operand)
        if arg is None:
            return None
        if node.op == "-":
            return Shaped(arg.shape, tuple(ast.Unary("-", e, node.span) for e in arg.entries))
        if not self._scalar_operand(node.operand, arg, "'not'"):
            return None
        return scalar(ast.Unary(node.op, arg.entries[0], node.span))

    def _binary(self, node: ast.Binary) -> Shaped | None:
        left, right = self.expand(node.left), self.expand(node.right)
        if left is None or right is None:
            return None
        if left.shape.scalar and right.shape.scalar:
            return scalar(ast.Binary(node.op, left.entries[0], right.entries[0], node.span))
        rule = _ARITHMETIC.get(node.op)
        if rule is None:  # comparisons, logic and ^ take numbers
            ok = self._scalar_operand(node.left, left, repr(node.op)) & self._scalar_operand(node.right, right, repr(node.op))
            assert not ok
            return None
        return rule(self, node, left, right)

    def _sum(self, node: ast.Binary, left: Shaped, right: Shaped) -> Shaped | None:
        if left.shape != right.shape:
            verb = "add" if node.op == "+" else "subtract"
            pair = f"{left.shape} and {right.shape}" if node.op == "+" else f"{right.shape} from {left.shape}"
            self.diag.error(node.span, f"cannot {verb} {pair}: the shapes differ")
            return None
        return Shaped(left.shape, tuple(plus(node.op, a, b, node.span) for a, b in zip(left.entries, right.entries)))

    def _product(self, node: ast.Binary, left: Shaped, right: Shaped) -> Shaped | None:
        if left.shape.scalar or right.shape.scalar:
            shape = right.shape if left.shape.scalar else left.shape
            pairs = (
                zip(left.entries * shape.size, right.entries)
                if left.shape.scalar
                else zip(left.entries, right.entries * shape.size)
            )
            return Shaped(shape, tuple(_zero_if_none(times(a, b, node.span), node.span) for a, b in pairs))
        (a, b) = (left.shape.dims, right.shape.dims)
        if len(a) == 1:
            hint = (
                "for the dot product write dot(x, y)" if len(b) == 1 else "vectors are columns; for x^T A write transpose(A) * x"
            )
            self.diag.error(node.span, f"cannot multiply {left.shape} by {right.shape} ({hint})")
            return None
        if a[1] != b[0]:
            self.diag.error(
                node.span,
                f"cannot multiply {left.shape} by {right.shape}: the matrix has {a[1]} columns, "
                f"the {'vector' if len(b) == 1 else 'second matrix'} {b[0]} {'entries' if len(b) == 1 else 'rows'}",
            )
            return None
        columns = 1 if len(b) == 1 else b[1]
        if a[0] * a[1] * columns > MAX_WORK:
            self.diag.error(node.span, f"this product takes more than {MAX_WORK:,} multiplications of entries")
            return None
        entries = []
        for i in range(a[0]):
            for j in range(columns):
                terms = [
                    times(left.entry(i, k), right.entry(k) if len(b) == 1 else right.entry(k, j), node.span) for k in range(a[1])
                ]
                entries.append(total(terms, node.span))
        shape = Shape((a[0],)) if len(b) == 1 else Shape((a[0], b[1]))
        return Shaped(shape, tuple(entries))

    def _quotient(self, node: ast.Binary, left: Shaped, right: Shaped) -> Shaped | None:
        if not right.shape.scalar:
            self.diag.error(node.span, f"cannot divide {left.shape} by {right.shape}: a divisor is a number")
            return None
        return Shaped(left.shape, tuple(ast.Binary("/", e, right.entries[0], node.span) for e in left.entries))

    def _scalar_operand(self, node: ast.Expr, value: Shaped, where: str) -> bool:
        if value.shape.scalar:
            return True
        self.diag.error(node.span, f"{where} needs a number or a condition here, but this is {value.shape}")
        return False

    def _in_range(self, node: ast.InRange) -> Shaped | None:
        parts = [self.expand(n) for n in (node.operand, node.low, node.high)]
        if any(p is None for p in parts):
            return None
        ok = all(self._scalar_operand(n, p, "'in'") for n, p in zip((node.operand, node.low, node.high), parts) if p)
        if not ok:
            return None
        e, lo, hi = (p.entries[0] for p in parts if p is not None)
        return scalar(ast.InRange(e, lo, hi, node.span))

    def _if(self, node: ast.IfThenElse) -> Shaped | None:
        c, a, b = (self.expand(n) for n in (node.condition, node.then, node.otherwise))
        if c is None or a is None or b is None or not self._scalar_operand(node.condition, c, "'if'"):
            return None
        if a.shape != b.shape:
            self.diag.error(node.span, f"the branches of 'if' differ: {a.shape} and {b.shape}")
            return None
        cond = c.entries[0]
        return Shaped(a.shape, tuple(ast.IfThenElse(cond, x, y, node.span) for x, y in zip(a.entries, b.entries)))

    def _any_in(self, node: ast.AnyIn) -> Shaped | None:
        lo, hi = self.expand(node.low), self.expand(node.high)
        if lo is None or hi is None:
            return None
        if not (self._scalar_operand(node.low, lo, "'any in'") & self._scalar_operand(node.high, hi, "'any in'")):
            return None
        return scalar(ast.AnyIn(lo.entries[0], hi.entries[0], node.span))

    # ------------------------------------------------------------ functions

    def _call(self, node: ast.Call) -> Shaped | None:
        fn = node.function.name
        args = [self.expand(a) for a in node.args]
        if any(a is None for a in args):
            return None
        values = [a for a in args if a is not None]
        if fn in VECTOR_FUNCTIONS and fn not in FUNCTIONS:
            return _VECTOR_CALLS[fn](self, node, values)
        for arg, value in zip(node.args, values):
            if not value.shape.scalar:
                self.diag.error(arg.span, f"{fn} takes numbers, but this is {value.shape} (apply it to each entry)")
                return None
        return scalar(ast.Call(node.function, tuple(v.entries[0] for v in values), node.span))

    def _arity(self, node: ast.Call, values: list[Shaped], count: int) -> bool:
        if len(values) == count:
            return True
        plural = "s" if count != 1 else ""
        self.diag.error(node.span, f"{node.function.name} takes {count} argument{plural}, not {len(values)}")
        return False

    def _dot(self, node: ast.Call, values: list[Shaped]) -> Shaped | None:
        if not self._arity(node, values, 2):
            return None
        x, y = values
        if len(x.shape.dims) != 1 or x.shape != y.shape:
            self.diag.error(node.span, f"dot takes two vectors of one length, not {x.shape} and {y.shape}")
            return None
        return scalar(total([times(a, b, node.span) for a, b in zip(x.entries, y.entries)], node.span))

    def _entry_sum(self, node: ast.Call, values: list[Shaped]) -> Shaped | None:
        """The sum of every entry of a vector or a matrix."""
        if not self._arity(node, values, 1):
            return None
        (v,) = values
        if v.shape.scalar:
            self.diag.error(node.span, "sum takes a vector or a matrix, not a number")
            return None
        return scalar(total(list(v.entries), node.span))

    def _norm(self, node: ast.Call, values: list[Shaped]) -> Shaped | None:
        """The Euclidean norm of a vector: sqrt(dot(v, v))."""
        if not self._arity(node, values, 1):
            return None
        (v,) = values
        if len(v.shape.dims) != 1:
            self.diag.error(node.span, f"norm takes a vector, not {v.shape}")
            return None
        squares = total([times(a, a, node.span) for a in v.entries], node.span)
        return scalar(ast.Call(ast.Name("sqrt", node.function.span), (squares,), node.span))

    def _transpose(self, node: ast.Call, values: list[Shaped]) -> Shaped | None:
        if not self._arity(node, values, 1):
            return None
        (m,) = values
        if len(m.shape.dims) != 2:
            self.diag.error(node.span, f"transpose takes a matrix, not {m.shape} (vectors are columns)")
            return None
        rows, columns = m.shape.dims
        flipped = Shape((columns, rows))
        return Shaped(flipped, tuple(m.entry(j, i) for i, j in indices(flipped)))


def _zero_if_none(term: ast.Expr | None, span) -> ast.Expr:
    return ast.Number("0", span) if term is None else term


def _temporal(self: Expander, node: ast.Temporal) -> Shaped | None:
    """``always [a, b] F``, ``F until [a, b] G``: the window's bounds and the operands scalars."""
    start = self.expand_scalar(node.start, "the bound of a window", "a number")
    end = self.expand_scalar(node.end, "the bound of a window", "a number")
    operands = [self.expand_scalar(o, "the operand of a temporal operator", "a condition") for o in node.operands]
    if start is None or end is None or any(o is None for o in operands):
        return None
    return scalar(ast.Temporal(node.op, start, end, tuple(o for o in operands if o is not None), node.span))


_ARITHMETIC: dict[str, Callable[[Expander, ast.Binary, Shaped, Shaped], Shaped | None]] = {
    "+": Expander._sum,
    "-": Expander._sum,
    "*": Expander._product,
    "/": Expander._quotient,
}

_VECTOR_CALLS: dict[str, Callable[[Expander, ast.Call, list[Shaped]], Shaped | None]] = {
    "dot": Expander._dot,
    "transpose": Expander._transpose,
    "sum": Expander._entry_sum,
    "norm": Expander._norm,
}

# the class of an AST expression -> the method that expands it (a rule takes a node of its class)
_RULES: dict[type, Callable[[Expander, Any], Shaped | None]] = {
    ast.Name: Expander._name,
    ast.Element: Expander._element,
    ast.ListLiteral: Expander._list,
    ast.Unary: Expander._unary,
    ast.Binary: Expander._binary,
    ast.InRange: Expander._in_range,
    ast.IfThenElse: Expander._if,
    ast.AnyIn: Expander._any_in,
    ast.Call: Expander._call,
    ast.Temporal: _temporal,
}

__all__ = ["SCALAR", "VECTOR_FUNCTIONS", "Expander", "Table"]
