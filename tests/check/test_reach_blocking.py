"""Runs that stop at an invariant with no jump (docs/language.md 7.6: the states they reached
count): reach follows the flowpipe past where they may stop, a superset of their states, so
``always`` and ``unreachable`` proofs hold, and an ``eventually`` or a temporal formula is never
shown where a run may stop before it holds. Truth by hand: BLOCK's run is x = t up to t = 1,
where x <= 1 ends it; VDP4 (SpaceEx's van_der_pol_fourth_quadrant) starts at (0, 1), where
x' = y > 0 leaves x <= 0 at once: its only state is the start."""

from __future__ import annotations

import pytest

import hybridlang
from hybridlang.check.verdict import Verdict

BLOCK = """system Block
horizon 5
var x = 0
automaton A { initial mode M { flow { x' = 1 }; invariant x <= 1 } }
property stays: always x <= 1.5 within 5
property stays_tight: always x <= 0.999 within 5
property ev: eventually x >= 2 within 5
property ev_true: eventually x >= 0.5 within 5
property reach_x: reachable x >= 1.2 within 5
property reach_one: reachable x >= 0.999 within 5
property f_ev: eventually [0, 5] x >= 2
"""

VDP4 = """system VDP4
horizon 9
var x = 0
var y = 1
automaton V {
  initial mode p {
    flow { x' = y; y' = -x + (1 - x^2) * y }
    invariant x <= 0
    invariant y >= 0
  }
}
property forbidden: always not (x^2 + y^2 > 10)
property near_start: always x^2 + y^2 <= 1.2
property tight: always x^2 + y^2 <= 0.999
"""

TRUE = {"stays", "ev_true", "reach_x", "forbidden", "near_start"}


@pytest.mark.parametrize("source", [BLOCK, VDP4])
def test_reach_never_contradicts_the_truth(source):
    for r in hybridlang.loads(source).check(method="reach"):
        if r.name in TRUE:
            assert r.verdict in (Verdict.PROVED, Verdict.UNREACHABLE, Verdict.UNKNOWN), (r.name, r.verdict)
        else:
            assert r.verdict in (Verdict.VIOLATED, Verdict.WITNESSED, Verdict.UNKNOWN), (r.name, r.verdict, r.reason)


def test_reach_proves_what_the_stopped_runs_keep():
    block = {r.name: r for r in hybridlang.loads(BLOCK).check(method="reach")}
    assert block["stays"].verdict is Verdict.PROVED
    assert block["reach_x"].verdict is Verdict.UNREACHABLE
    # a run may stop before x = 2: neither form of eventually is shown
    assert block["ev"].verdict is Verdict.UNKNOWN and "stop at an invariant" in block["ev"].reason
    assert block["f_ev"].verdict is Verdict.UNKNOWN
    vdp = {r.name: r for r in hybridlang.loads(VDP4).check(method="reach")}
    assert vdp["forbidden"].verdict is Verdict.PROVED
    assert vdp["near_start"].verdict is Verdict.PROVED


def test_the_default_check_decides_both():
    block = {r.name: r.verdict for r in hybridlang.loads(BLOCK).check()}
    assert block["ev"] is Verdict.VIOLATED  # the run stops at x = 1 (validated)
    assert block["stays_tight"] is Verdict.VIOLATED
    assert block["reach_one"] is Verdict.WITNESSED
    vdp = {r.name: r.verdict for r in hybridlang.loads(VDP4).check()}
    assert vdp["forbidden"] is Verdict.PROVED
    assert vdp["tight"] is Verdict.VIOLATED  # the start itself


SOME_STOP = """system SomeStop
horizon 5
var x in [0, 1]
var y = 0
automaton A { initial mode M { flow { x' = 0; y' = 1 }; invariant x <= 0.5 } }
property f_ev: eventually [0, 5] y >= 2
property ev: eventually y >= 2 within 5
property stays: always y <= 5.5 within 5
"""


def test_a_formula_is_not_shown_where_some_runs_stop_and_others_go_on():
    # the runs from x > 0.5 stop at t = 0 (y = 0 for ever), the others reach y = 2 at t = 2: the
    # regions go on to the horizon for the latter, and would show the formula without the guard
    results = {r.name: r for r in hybridlang.loads(SOME_STOP).check(method="reach")}
    assert results["f_ev"].verdict is Verdict.UNKNOWN, results["f_ev"].reason
    assert results["ev"].verdict is Verdict.UNKNOWN
    assert results["stays"].verdict is Verdict.PROVED
