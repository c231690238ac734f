"""The IR walker of intervals: an expression enclosed over a box of variables, parameters and time."""

from __future__ import annotations

from collections.abc import Collection, Mapping
from numbers import Rational

from ....errors import InternalError
from ....ir.kleene import and3, not3, or3
from ....ir.nodes import Expr, Type
from ....ir.walk import Memo
from .core import PI, DomainError, Interval, PartialDomainError, atan2, from_fraction, hull
from .truth import Truth, eq, ge, gt, le, lt, ne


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
    walker = IntervalWalker(
        variables=variables, params=params, consts=consts, lets=lets, modes=modes, time=time, possible_failures=possible_failures
    )
    return walker.walk(expr)


_FAILED = object()  # a branch that certainly fails wherever it is taken


def _no_value(e: Expr) -> InternalError:
    return InternalError(f"no value for {e.op.value} {e.payload!r}")


class IntervalWalker(Memo["Interval | Truth"]):
    """``evaluate_interval`` as a walker: one rule per operator, each node once per walk.

    A missing or ill-typed value of a leaf (no such variable, no time given) is a bug of the
    caller: ``InternalError``. A possible failure goes to ``on_partial``: ``None`` makes the
    interval operations raise ``PartialDomainError``, a list's ``append`` records it.
    """

    def __init__(
        self,
        *,
        variables: Mapping[str, Interval] | None = None,
        params: Mapping[str, Interval] | None = None,
        consts: Mapping[str, Interval] | None = None,
        lets: Mapping[str, Expr] | None = None,
        modes: Mapping[str, str | Collection[str]] | None = None,
        time: Interval | None = None,
        possible_failures: list[str] | None = None,
    ):
        self.variables = variables
        self.params = params
        self.consts = consts
        self.lets = lets
        self.modes = modes
        self.time = time
        self.on_partial = None if possible_failures is None else possible_failures.append

    def partial(self, message: str) -> None:
        if self.on_partial is None:
            raise PartialDomainError(message)
        self.on_partial(message)

    def conditional(self, e: Expr, condition: str):
        """Value of ``e`` evaluated only where ``condition`` holds (unknown on the box)."""
        try:
            return self(e)
        except DomainError as exc:
            if not exc.certain:
                raise
            self.partial(f"{exc} (where {condition})")
            return _FAILED

    # ------------------------------------------------------------ leaves

    def op_num(self, e: Expr):
        try:
            return from_fraction(e.payload)  # type: ignore[arg-type]
        except (KeyError, TypeError):
            raise _no_value(e) from None

    def op_bool(self, e: Expr):
        return bool(e.payload)

    def op_pi(self, e: Expr):
        return PI

    def op_time(self, e: Expr):
        if self.time is None:
            raise _no_value(e)
        return _as_interval(self.time, "the time")

    def op_var(self, e: Expr):
        try:
            value = self.variables[e.payload]  # type: ignore[index]
        except (KeyError, TypeError):
            raise _no_value(e) from None
        return value if isinstance(value, Interval) else _as_interval(value, f"variable {e.payload!r}")

    def op_param(self, e: Expr):
        try:
            value = self.params[e.payload]  # type: ignore[index]
        except (KeyError, TypeError):
            raise _no_value(e) from None
        return value if isinstance(value, Interval) else _as_interval(value, f"parameter {e.payload!r}")

    def op_const(self, e: Expr):
        try:
            value = self.consts[e.payload]  # type: ignore[index]
        except (KeyError, TypeError):
            raise _no_value(e) from None
        return value if isinstance(value, Interval) else _as_interval(value, f"constant {e.payload!r}")

    def op_let(self, e: Expr):
        try:
            return self(self.lets[e.payload])  # type: ignore[index]
        except (KeyError, TypeError):
            raise _no_value(e) from None

    def op_mode(self, e: Expr):
        try:
            automaton, mode = e.payload  # type: ignore[misc]
            current = self.modes[automaton]  # type: ignore[index]
            if isinstance(current, str):
                return current == mode
            if mode not in current:
                return False
            return True if len(set(current)) == 1 else None
        except (KeyError, TypeError):
            raise _no_value(e) from None

    # ------------------------------------------------------------ logic: the second operand only where it matters

    def op_and(self, e: Expr):
        a = self(e.args[0])
        if a is False:
            return False
        if a is True:
            return self(e.args[1])
        b = self.conditional(e.args[1], "the left side of 'and' holds")
        return False if b is _FAILED else and3(a, b)

    def op_or(self, e: Expr):
        a = self(e.args[0])
        if a is True:
            return True
        if a is False:
            return self(e.args[1])
        b = self.conditional(e.args[1], "the left side of 'or' fails")
        return True if b is _FAILED else or3(a, b)

    def op_implies(self, e: Expr):
        a = self(e.args[0])
        if a is False:
            return True
        if a is True:
            return self(e.args[1])
        b = self.conditional(e.args[1], "the premise of 'implies' holds")
        return True if b is _FAILED else or3(None, b)

    def op_not(self, e: Expr):
        return not3(self(e.args[0]))

    def op_ite(self, e: Expr):
        c = self(e.args[0])
        if c is True:
            return self(e.args[1])
        if c is False:
            return self(e.args[2])
        failures: list[DomainError] = []
        branches = []
        for branch in e.args[1:]:
            try:
                branches.append(self(branch))
            except DomainError as exc:
                if not exc.certain:
                    raise
                failures.append(exc)
        if len(failures) == 2:
            raise DomainError(f"both branches of 'if' fail: {failures[0]}; {failures[1]}")
        if failures:
            self.partial(f"{failures[0]} (in a branch of 'if' that may be taken)")
            return branches[0]
        t, f = branches
        if e.type is Type.BOOL:
            return t if t == f else None
        return hull(t, f)

    # ------------------------------------------------------------ arithmetic and comparisons

    def op_add(self, e: Expr):
        a, b = e.args
        return self(a) + self(b)

    def op_sub(self, e: Expr):
        a, b = e.args
        return self(a) - self(b)

    def op_mul(self, e: Expr):
        a, b = e.args
        x, y = self(a), self(b)
        if a is b or a == b:
            return x.sqr()  # the same real twice: x * x >= 0
        return x * y

    def op_div(self, e: Expr):
        a, b = e.args
        return self(a).div(self(b), on_partial=self.on_partial)

    def op_pow(self, e: Expr):
        a, b = e.args
        return self(a).pow(self(b), on_partial=self.on_partial)

    def op_neg(self, e: Expr):
        return -self(e.args[0])

    def op_lt(self, e: Expr):
        a, b = e.args
        return lt(self(a), self(b))

    def op_le(self, e: Expr):
        a, b = e.args
        return le(self(a), self(b))

    def op_gt(self, e: Expr):
        a, b = e.args
        return gt(self(a), self(b))

    def op_ge(self, e: Expr):
        a, b = e.args
        return ge(self(a), self(b))

    def op_eq(self, e: Expr):
        a, b = e.args
        return eq(self(a), self(b))

    def op_ne(self, e: Expr):
        a, b = e.args
        return ne(self(a), self(b))

    # ------------------------------------------------------------ functions

    def op_sin(self, e: Expr):
        return self(e.args[0]).sin()

    def op_cos(self, e: Expr):
        return self(e.args[0]).cos()

    def op_tan(self, e: Expr):
        return self(e.args[0]).tan(on_partial=self.on_partial)

    def op_asin(self, e: Expr):
        return self(e.args[0]).asin(on_partial=self.on_partial)

    def op_acos(self, e: Expr):
        return self(e.args[0]).acos(on_partial=self.on_partial)

    def op_atan(self, e: Expr):
        return self(e.args[0]).atan()

    def op_atan2(self, e: Expr):
        a, b = e.args
        return atan2(self(a), self(b))

    def op_sqrt(self, e: Expr):
        return self(e.args[0]).sqrt(on_partial=self.on_partial)

    def op_exp(self, e: Expr):
        return self(e.args[0]).exp()

    def op_log(self, e: Expr):
        return self(e.args[0]).log(on_partial=self.on_partial)

    def op_abs(self, e: Expr):
        return abs(self(e.args[0]))

    def op_min(self, e: Expr):
        a, b = e.args
        return self(a).minimum(self(b))

    def op_max(self, e: Expr):
        a, b = e.args
        return self(a).maximum(self(b))
