"""``initial COND``: the conditions of the initial set besides the boxes, over the variables,
the parameters and the initial modes (``initial A.Cruise and x <= 1 or A.Climb and x >= 2``).

A run starts in a combination of the automata's initial modes at a state where every condition
holds with its mode tests read in that combination (``ir/initial.py``). A condition may test only
modes marked ``initial`` (any other test is false at the start: a located error), and the nominal
start must satisfy the conditions in at least one combination (the simulator starts there).
"""

from __future__ import annotations

import itertools

from ...ir import nodes as ir
from ...ir.evaluate import EvaluationError, evaluate
from ...ir.nodes import Op, Type
from .. import ast
from .formulas import Formulas
from .names import Context, Declarations, span


class InitialConditions(Formulas):
    """The compiler's part for ``initial COND`` (after the automata)."""

    def _initial_conditions(
        self,
        decls: Declarations,
        variables: tuple[ir.Variable, ...],
        parameters: dict[str, ir.Parameter],
        automata: tuple[ir.Automaton, ...],
    ) -> tuple[ir.Condition, ...]:
        """Each condition typed and checked; the nominal start must satisfy them in some
        combination of initial modes (the simulator's run must be a run of the system)."""
        out = []
        for decl, _ in decls:
            if isinstance(decl, ast.InitialSet):
                expr = self._initial_condition(decl, automata)
                if expr is not None:
                    out.append(ir.Condition(expr, span(decl.condition)))
        if out:
            self._nominal_start_within(tuple(out), variables, parameters, automata)
        return tuple(out)

    def _initial_condition(self, decl: ast.InitialSet, automata: tuple[ir.Automaton, ...]) -> ir.Expr | None:
        expr = self.expr(decl.condition, Context("an initial condition", allow_time=False), Type.BOOL)
        if expr is None:
            return None
        if any(n.op is Op.LET for n in ir.walk(expr)):
            self.diag.error(
                span(decl.condition), "an initial condition is over the variables, parameters and initial modes (no lets)"
            )
            return None
        initials = {a.name: a.initials or (a.initial,) for a in automata}
        wrong = False
        for ref in ast.mode_refs(decl.condition):
            allowed = initials.get(ref.automaton.name)
            if allowed is not None and ref.mode.name not in allowed:
                self.diag.error(
                    ref.span,
                    f"{ref.automaton.name}.{ref.mode.name} is not an initial mode, so it is false at every start: "
                    f"an initial condition tests initial modes ({', '.join(f'{ref.automaton.name}.{m}' for m in allowed)})",
                )
                wrong = True
        return None if wrong else expr

    def _nominal_start_within(
        self,
        conditions: tuple[ir.Condition, ...],
        variables: tuple[ir.Variable, ...],
        parameters: dict[str, ir.Parameter],
        automata: tuple[ir.Automaton, ...],
    ) -> None:
        """An error unless some combination of initial modes holds the nominal start: at each
        condition that fails there when no condition tests a mode, else at the first condition
        that fails in the first combination."""
        nominal = {v.name: v.nominal.value for v in variables}
        params = {p.name: p.nominal.value for p in parameters.values()}
        start = ", ".join(f"{n} = {v:g}" for n, v in {**nominal, **params}.items())
        combos = [
            dict(zip((a.name for a in automata), c)) for c in itertools.product(*(a.initials or (a.initial,) for a in automata))
        ]
        failing: list[list[int]] = []
        for modes in combos:
            failed = []
            for k, c in enumerate(conditions):
                holds = self._holds_at(c, nominal, params, modes)
                if holds is None:
                    return
                if not holds:
                    failed.append(k)
            if not failed:
                return
            failing.append(failed)
        if not any(n.op is Op.MODE for c in conditions for n in ir.walk(c.expr)):
            for k in failing[0]:
                self.diag.error(
                    conditions[k].span,
                    f"the nominal start ({start}) does not satisfy this initial condition: give nominal values that do",
                )
            return
        tried = "; ".join(", ".join(f"{a}.{m}" for a, m in modes.items()) for modes in combos)
        self.diag.error(
            conditions[failing[0][0]].span,
            f"the nominal start ({start}) satisfies the initial conditions in no combination of initial modes "
            f"(tried {tried}): give nominal values that do",
        )

    def _holds_at(self, c: ir.Condition, nominal: dict, params: dict, modes: dict[str, str]) -> bool | None:
        """The condition's truth at the nominal start in ``modes``; None after an error (no value)."""
        try:
            return bool(evaluate(c.expr, variables=nominal, params=params, consts=self.const_values, modes=modes))
        except EvaluationError as exc:
            self.diag.error(c.span, f"the initial condition has no value at the nominal start: {exc}")
            return None
