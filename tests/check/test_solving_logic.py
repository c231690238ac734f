"""``solving.quantifier_free`` picks QF_NRA only for queries without a quantifier, wherever the
quantifier sits (nested under connectives, in a later constraint, under a negation)."""

from __future__ import annotations

import z3

from hybridlang.check.smt.solving import quantifier_free

x, y, tau = z3.Reals("x y tau")
EXISTS = z3.Exists([tau], z3.And(tau >= 0, tau * tau == x))
FORALL = z3.ForAll([tau], z3.Implies(tau > 0, tau * x >= 0))


def test_plain_nonlinear_constraints_are_quantifier_free():
    assert quantifier_free([x * x == 2, z3.Or(x > 0, y < x * y), z3.Not(x == y)])
    assert quantifier_free([])


def test_a_quantifier_anywhere_is_found():
    assert not quantifier_free([EXISTS])
    assert not quantifier_free([x > 0, z3.And(y > 1, z3.Or(x < y, z3.Not(EXISTS)))])
    assert not quantifier_free([x * x == 2, z3.Implies(y > 0, FORALL)])
    assert not quantifier_free([x > 0] * 50 + [z3.If(x > 1, EXISTS, y > 0)])
