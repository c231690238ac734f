"""z3's exact word on a comparison over a region (check/reach/exactq.py), against closed-form extremes.

Each region is a set of Taylor models whose true extreme of the comparison is known by
calculus; a bound at the extreme must be proved, one just inside it must not, and no bound
below a sampled value of the region may ever be proved.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import hybridlang
from hybridlang.check.numeric import sharpen
from hybridlang.check.numeric.taylor import TM, basis
from hybridlang.check.reach import exactq

B = basis(3, 6)  # d0, d1 in [-1, 1], s in [0, 1]
ZERO = TM.constant(B, 0.0)


def _poly(terms, rem=(0.0, 0.0)) -> TM:
    c = np.zeros(B.size)
    for e, v in terms.items():
        c[B.index[e]] = v
    return TM(B, c, rem)


def _holds(text, x, y, want=True):
    model = hybridlang.loads(
        f"system S\nvar x = 0\nvar y = 0\nautomaton A {{ initial mode M {{ flow {{ x' = 0 }} }} }}\nproperty p: always {text}\n"
    )
    (prop,) = model.system.properties
    return exactq.atom(model.system, model.system.inline(prop.condition.expr), {"x": x, "y": y}, {}, ZERO, want=want)


X = _poly({(1, 0, 0): 1.0})  # d0
Y = _poly({(0, 0, 0): 1.0, (1, 0, 0): -1.0})  # 1 - d0: x y = d0 - d0^2, largest 1/4 at d0 = 1/2


def test_a_product_is_decided_at_its_exact_maximum_where_bounds_never_get():
    product = X * Y
    assert product.range()[1] >= 1.0
    assert sharpen.upper(product, 0.25, budget=200) > 0.25  # (bisection approaches 1/4, never reaches it)
    assert _holds("x * y <= 0.25", X, Y)
    assert not _holds("x * y < 0.25", X, Y)  # attained at d0 = 1/2
    assert not _holds("x * y <= 0.2499", X, Y)


def test_the_remainder_and_the_higher_terms_are_part_of_the_region():
    # x = d0 + e, e in [0, 0.01]: (d0 + e)(1 - d0) is largest at e = 0.01, d0 = 0.495: 0.255025
    # (the float 0.01 is a little above 0.01: the bound proved is 0.2550251)
    x = _poly({(1, 0, 0): 1.0}, rem=(0.0, 0.01))
    assert _holds("x * y <= 0.2550251", x, Y)
    assert not _holds("x * y <= 0.255", x, Y)
    # a term of degree 2 joins the error interval ([0, 0.01] for 0.01 d0^2): the same region
    x2 = _poly({(1, 0, 0): 1.0, (2, 0, 0): 0.01})
    assert _holds("x * y <= 0.2550251", x2, Y)


def test_pi_is_enclosed_not_rounded():
    x = TM.constant(B, math.pi / 4)  # the float, below the true pi / 4
    assert _holds("x * x < (pi / 4)^2", x, ZERO)
    assert not _holds("x * x >= (pi / 4)^2", x, ZERO)


def test_want_false_shows_a_comparison_fails_everywhere():
    assert _holds("x * y > 0.25", X, Y, want=False)
    assert not _holds("x * y > 0.2", X, Y, want=False)


@pytest.mark.parametrize("seed", range(8))
def test_no_bound_below_a_sampled_value_is_ever_proved(seed):
    rng = np.random.default_rng(seed)
    b2 = basis(3, 3)
    x = TM(b2, rng.normal(size=b2.size) * 0.5, (-1e-3, 1e-3))
    y = TM(b2, rng.normal(size=b2.size) * 0.5, (0.0, 0.0))
    pts = np.column_stack([rng.uniform(-1, 1, 3000), rng.uniform(-1, 1, 3000), rng.uniform(0, 1, 3000)])
    top = max(x.value_at(p) * y.value_at(p) for p in pts)
    model = hybridlang.loads(
        "system S\nvar x = 0\nvar y = 0\nautomaton A { initial mode M { flow { x' = 0 } } }\n"
        f"property p: always x * y <= {top - 1e-9!r}\n"
    )
    (prop,) = model.system.properties
    assert not exactq.atom(model.system, model.system.inline(prop.condition.expr), {"x": x, "y": y}, {}, TM.constant(b2, 0.0))


@pytest.mark.parametrize("text", ["sin(x) * y <= 2", "x / y <= 1"])
def test_what_z3_cannot_state_is_not_shown(text):
    assert not _holds(text, X, _poly({(0, 0, 0): 2.0, (0, 1, 0): 0.5}))


def test_only_comparisons_that_multiply_changing_quantities_are_sent_to_z3():
    model = hybridlang.loads(
        "system S\nvar x = 0\nvar y = 0\nconst c = 2\nautomaton A { initial mode M { flow { x' = 0 } } }\n"
        "property a: always c * x <= 1\nproperty b: always x * y <= 1\nproperty d: always x^2 <= 1\n"
    )
    kinds = {p.name: exactq.nonlinear(model.system.inline(p.condition.expr)) for p in model.system.properties}
    assert kinds == {"a": False, "b": True, "d": True}
