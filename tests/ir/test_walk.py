"""The Walker base (ir/walk.py): dispatch by operator, loud on a missing rule, memo per walk, refusals."""

from __future__ import annotations

import pytest

from hybridlang.errors import InternalError
from hybridlang.ir.nodes import Op, apply, num, var
from hybridlang.ir.walk import Memo, Walker, refuse


class Count(Memo[int]):
    """Nodes visited, to show the memo: a shared subtree is walked once per walk."""

    def __init__(self):
        self.visits = 0

    def leaf(self, e):
        self.visits += 1
        return 1

    op_num = op_var = leaf

    def op_add(self, e):
        self.visits += 1
        return 1 + sum(self(a) for a in e.args)

    op_sin = refuse(ValueError, "no {op} here")


def test_dispatch_memo_and_refusal():
    shared = apply(Op.ADD, var("x"), num(1))
    tree = apply(Op.ADD, shared, shared)
    walker = Count()
    assert walker.walk(tree) == 7  # the tree's size, counting the shared subtree twice
    assert walker.visits == 4  # but each distinct node visited once
    with pytest.raises(ValueError, match="no sin here"):
        walker.walk(apply(Op.SIN, var("x")))


def test_a_missing_rule_is_an_internal_error_and_is_listed():
    class Partial(Walker[int]):
        def op_num(self, e):
            return 0

    assert Op.ADD in Partial.missing() and Op.NUM not in Partial.missing()
    with pytest.raises(InternalError, match="Partial has no rule for the operator 'add'"):
        Partial()(apply(Op.ADD, num(1), num(2)))


def test_subclasses_inherit_and_override_rules():
    class Base(Walker[str]):
        def op_num(self, e):
            return "base"

    class Child(Base):
        def op_var(self, e):
            return "child"

    assert Child()(num(1)) == "base" and Child()(var("x")) == "child"
    assert Op.NUM not in Child.missing() and Op.VAR in Base.missing()
