"""``z3enc.rational``: the exact z3 rational of a Fraction or int, each term made once. The truth:
z3's own reading of the term back as a Fraction, for values that share a numerator or a
denominator (a cache keyed on the wrong part would mix them up), signs, and big integers."""

from __future__ import annotations

from fractions import Fraction

from hybridlang.check.smt.z3enc.polynomials import rational

VALUES = [
    Fraction(0),
    Fraction(1),
    Fraction(-1),
    Fraction(1, 3),
    Fraction(1, 4),
    Fraction(2, 3),
    Fraction(-1, 3),
    Fraction(3, 1),
    Fraction(10**30 + 7, 10**29),
    Fraction(-(2**80), 3**40),
    Fraction(5, 10**40),
]


def test_every_value_reads_back_exactly_twice_in_any_order():
    for value in VALUES + VALUES[::-1] + VALUES:
        assert rational(value).as_fraction() == value


def test_ints_and_equal_fractions_give_the_same_term():
    assert rational(2).eq(rational(Fraction(4, 2)))
    assert rational(-7).as_fraction() == -7
    assert rational(Fraction(6, 4)).as_fraction() == Fraction(3, 2)
