"""Export of initial sets tied to initial modes (``initial A.P and x <= 1 or A.Q and x >= 2``):
SpaceEx (one alternative of ``initially`` per combination), Flow* (a start location: Flow*
2.1.0's grammar reads one initial mode), dReach (a start mode whose jump to each combination is
guarded by its conditions). The truth is tests/check/test_initial_modes.py's closed forms: x stays
in [0, 3]; were the sets not tied to the modes, Q from x0 = 0 would reach -2."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import hybridlang
from hybridlang.errors import SpecError
from hybridlang.frontend.spaceex import import_text
from hybridlang.frontend.spaceex.cfg import read_cfg
from hybridlang.output.export import ExportOptions, export

sys.path.insert(0, str(Path(__file__).parents[1] / "check"))
from test_export import flowstar_binary  # noqa: E402
from test_initial_modes import TWO, UNTIED  # noqa: E402

LOW = TWO + "# TRUE: x >= 0 (untied: -2)\nproperty low: always x >= -0.5\n"


def test_spaceex_writes_one_alternative_per_combination_and_reads_it_back():
    exported = export(hybridlang.loads(TWO).system, "spaceex")
    alternatives = 'initially = "loc(A)==P & x >= 0 & x <= 3 & t == 0 & x <= 1 | loc(A)==Q & x >= 0 & x <= 3 & t == 0 & x >= 2"'
    assert alternatives in (exported.config or "")
    back = hybridlang.loads(import_text(exported.model, "m.xml", read_cfg(exported.config or "", "m.cfg")))
    assert back.system.automata[0].initials == ("P", "Q")
    for x0, mode, x in [(0.5, "P", 2.5), (2.5, "Q", 0.5)]:
        run = back.simulate(set={"x": x0}, until=2, dt=0)
        assert run.samples.modes[0] == (mode,) and run.values["x"] == pytest.approx(x, abs=1e-9)
    claims = "property low: always x >= -0.001\nproperty low_tight: always x >= 0.001\n"
    original = {
        r.name: r.verdict.value for r in hybridlang.loads(TWO + claims).check(method="bmc", properties=["low", "low_tight"])
    }
    again = hybridlang.loads(import_text(exported.model, "m.xml", read_cfg(exported.config or "", "m.cfg")) + claims)
    assert original == {"low": "proved", "low_tight": "violated"}
    assert {r.name: r.verdict.value for r in again.check(method="bmc", properties=["low", "low_tight"])} == original


def test_flowstar_starts_in_a_location_that_jumps_to_each_combinations_box():
    model = export(hybridlang.loads(LOW).system, "flowstar", ExportOptions(properties=("low",))).model
    assert "start_ -> P\n    guard { x >= 0 x <= 1 t = 0 }" in model
    assert "start_ -> Q\n    guard { x >= 2 x <= 3 t = 0 }" in model
    init = model[model.index("  init") :]
    assert "start_\n    {\n      x in [0, 3]" in init and "max jumps 21" in model  # one more jump: the start's
    assert "start_ { x <= -1 }" in model  # no bad state there: its states stay in the box


def test_flowstar_and_dreach_refuse_what_they_cannot_start_in():
    for fmt, text, words in [
        ("flowstar", UNTIED, "a union of sets in A.P"),
        ("flowstar", TWO.replace("A.Q and x >= 2", "A.Q and x + 0.5 * x ^ 2 >= 2"), "not a bound of one variable"),
    ]:
        with pytest.raises(SpecError) as info:
            export(hybridlang.loads(text, name="t.ha").system, fmt)
        rendered = info.value.render()
        assert rendered.startswith("t.ha:8:9:") and words in rendered, rendered


def test_dreach_guards_the_start_modes_jumps_by_each_combinations_conditions():
    from drh_syntax import check  # (tests/support: dReach's grammar)

    model = export(hybridlang.loads(TWO).system, "drh").model
    outline = check(model)
    assert sorted(target for target, _ in outline.modes[3]["jumps"]) == [1, 2]
    assert "(x <= 1) ==> @1 (and (x' = x) (t' = t));" in model and "(x >= 2) ==> @2 (and (x' = x) (t' = t));" in model
    assert "init:\n@3 (and (x >= 0) (x <= 3) (t = 0));" in model
    one = TWO.replace("  initial mode Q", "  mode Q").replace(" or A.Q and x >= 2", "")
    single = export(hybridlang.loads(one).system, "drh").model
    check(single)
    init = single.split("init:\n")[1].splitlines()[0]
    assert init == "@1 (and (x >= 0) (x <= 3) (t = 0) (x <= 1));"


@pytest.mark.skipif(flowstar_binary() is None, reason="no flowstar binary (set HYBRIDLANG_FLOWSTAR or put it on PATH)")
def test_flowstar_proves_what_only_the_tied_sets_make_true(tmp_path):
    model = export(hybridlang.loads(LOW).system, "flowstar", ExportOptions(properties=("low",))).model
    proc = subprocess.run(
        [flowstar_binary()], input=model, capture_output=True, text=True, cwd=tmp_path, timeout=600, errors="replace"
    )
    text = re.sub(r"\x1b\[[0-9;]*m", "", proc.stdout + proc.stderr)
    assert proc.returncode == 0 and "safety verification on the computed flowpipes: SAFE" in text, text[-2000:]
