"""The IR walker of intervals: an expression enclosed over a box of variables, parameters and time."""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from numbers import Rational

from ....errors import InternalError
from ....ir.kleene import and3, not3, or3
from ....ir.nodes import Expr, Op, Type
from .core import PI, DomainError, Interval, PartialDomainError, atan2, from_fraction, hull
from .truth import Truth, eq, ge, gt, le, lt, ne

_COMPARE: dict[Op, Callable[[Interval, Interval], Truth]] = {Op.LT: lt, Op.LE: le, Op.GT: gt, Op.GE: ge, Op.EQ: eq, Op.NE: ne}


def _as_interval(x: object, what: str) -> Interval:
    if isinstance(x, Interval):
        return x
    if isinstance(x, (float, Rational)) and not isinstance(x, bool):
        return Interval(x)
    raise InternalError(f"evaluate_interval: {what} is {x!r}, not an Interval")


def evaluate_interval(
    expr: Expr,
    *,
    variables: Mapping[str, Interval] | None = None,
    params: Mapping[str, Interval] | None = None,
    consts: Mapping[str, Interval] | None = None,
    lets: Mapping[str, Expr] | None = None,
    modes: Mapping[str, str | Collection[str]] | None = None,
    time: Interval | None = None,
    possible_failures: list[str] | None = None,
) -> Interval | Truth:
    """Enclose ``expr`` over a box: an Interval for a real expression, True / False / None for a
    boolean one (holds everywhere / nowhere / unknown). Mirrors ``evaluate.evaluate``.

    ``consts`` are enclosures of the constants (see ``constant_enclosures``). A mode in ``modes``
    may be one name or a collection of possible names. Values given as floats, ints or Fractions
    are taken as exact points (ints and Fractions enclosed outward).

    Failures: ``DomainError`` if the expression certainly has no value on the box. A possible
    failure (partial domain, see the module docstring) raises ``PartialDomainError`` if
    ``possible_failures`` is None; otherwise its message is appended there and evaluation
    continues over the part inside the domain, so a non-empty list means "unknown". As in the
    reference evaluator, ``and``/``or``/``implies``/``if`` evaluate their second operand only
    where it matters; a certain failure there under an unknown condition is a possible failure.
    The second operand is still evaluated on the whole box (not narrowed by the condition), so
    ``x > 0 and sqrt(x) > 1`` on ``x in [-1, 4]`` reports a possible failure of ``sqrt``.
    """
    memo: dict[int, Interval | Truth] = {}
    let_values: dict[str, Interval | Truth] = {}

    def partial(message: str) -> None:
        if possible_failures is None:
            raise PartialDomainError(message)
        possible_failures.append(message)

    def ev(e: Expr):
        key = id(e)
        if key in memo:
            return memo[key]
        out = _node(e)
        memo[key] = out
        return out

    def conditional(e: Expr, condition: str):
        """Value of ``e`` evaluated only where ``condition`` holds (unknown on the box)."""
        try:
            return ev(e)
        except DomainError as exc:
            if not exc.certain:
                raise
            partial(f"{exc} (where {condition})")
            return _FAILED

    def _node(e: Expr):
        op = e.op
        try:
            if op is Op.NUM:
                return from_fraction(e.payload)  # type: ignore[arg-type]
            if op is Op.BOOL:
                return bool(e.payload)
            if op is Op.PI:
                return PI
            if op is Op.TIME:
                if time is None:
                    raise TypeError
                return _as_interval(time, "the time")
            if op is Op.VAR:
                return _as_interval(variables[e.payload], f"variable {e.payload!r}")  # type: ignore[index]
            if op is Op.PARAM:
                return _as_interval(params[e.payload], f"parameter {e.payload!r}")  # type: ignore[index]
            if op is Op.CONST:
                return _as_interval(consts[e.payload], f"constant {e.payload!r}")  # type: ignore[index]
            if op is Op.LET:
                name = e.payload
                if name not in let_values:
                    let_values[name] = ev(lets[name])  # type: ignore[index]
                return let_values[name]
            if op is Op.MODE:
                automaton, mode = e.payload  # type: ignore[misc]
                current = modes[automaton]  # type: ignore[index]
                if isinstance(current, str):
                    return current == mode
                if mode not in current:
                    return False
                return True if len(set(current)) == 1 else None
        except (KeyError, TypeError):
            raise InternalError(f"no value for {op.value} {e.payload!r}") from None
        if op is Op.AND:
            a = ev(e.args[0])
            if a is False:
                return False
            if a is True:
                return ev(e.args[1])
            b = conditional(e.args[1], "the left side of 'and' holds")
            return False if b is _FAILED else and3(a, b)
        if op is Op.OR:
            a = ev(e.args[0])
            if a is True:
                return True
            if a is False:
                return ev(e.args[1])
            b = conditional(e.args[1], "the left side of 'or' fails")
            return True if b is _FAILED else or3(a, b)
        if op is Op.IMPLIES:
            a = ev(e.args[0])
            if a is False:
                return True
            if a is True:
                return ev(e.args[1])
            b = conditional(e.args[1], "the premise of 'implies' holds")
            return True if b is _FAILED else or3(None, b)
        if op is Op.NOT:
            return not3(ev(e.args[0]))
        if op is Op.ITE:
            c = ev(e.args[0])
            if c is True:
                return ev(e.args[1])
            if c is False:
                return ev(e.args[2])
            failures: list[DomainError] = []
            branches = []
            for branch in e.args[1:]:
                try:
                    branches.append(ev(branch))
                except DomainError as exc:
                    if not exc.certain:
                        raise
                    failures.append(exc)
            if len(failures) == 2:
                raise DomainError(f"both branches of 'if' fail: {failures[0]}; {failures[1]}")
            if failures:
                partial(f"{failures[0]} (in a branch of 'if' that may be taken)")
                return branches[0]
            t, f = branches
            if e.type is Type.BOOL:
                return t if t == f else None
            return hull(t, f)
        a = [ev(x) for x in e.args]
        if op is Op.ADD:
            return a[0] + a[1]
        if op is Op.SUB:
            return a[0] - a[1]
        if op is Op.MUL:
            if e.args[0] is e.args[1] or e.args[0] == e.args[1]:
                return a[0].sqr()  # the same real twice: x * x >= 0
            return a[0] * a[1]
        if op is Op.DIV:
            return a[0].div(a[1], on_partial=partial)
        if op is Op.POW:
            return a[0].pow(a[1], on_partial=partial)
        if op is Op.NEG:
            return -a[0]
        if op in _COMPARE:
            return _COMPARE[op](a[0], a[1])
        if op is Op.SIN:
            return a[0].sin()
        if op is Op.COS:
            return a[0].cos()
        if op is Op.TAN:
            return a[0].tan(on_partial=partial)
        if op is Op.ASIN:
            return a[0].asin(on_partial=partial)
        if op is Op.ACOS:
            return a[0].acos(on_partial=partial)
        if op is Op.ATAN:
            return a[0].atan()
        if op is Op.ATAN2:
            return atan2(a[0], a[1])
        if op is Op.SQRT:
            return a[0].sqrt(on_partial=partial)
        if op is Op.EXP:
            return a[0].exp()
        if op is Op.LOG:
            return a[0].log(on_partial=partial)
        if op is Op.ABS:
            return abs(a[0])
        if op is Op.MIN:
            return a[0].minimum(a[1])
        if op is Op.MAX:
            return a[0].maximum(a[1])
        raise InternalError(f"evaluate_interval: unhandled operator {op}")

    return ev(expr)


_FAILED = object()  # a branch that certainly fails wherever it is taken
