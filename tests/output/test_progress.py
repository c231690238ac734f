"""Live progress (output/progress.py): on a terminal only, one line per property with its
verdict or the method working on it, its seconds, and reach's boxes and time reached."""

from __future__ import annotations

import io

import numpy as np

import hybridlang
from hybridlang import cli
from hybridlang.check.state import Progress
from hybridlang.check.verdict import Bound, Method, PropertyResult, Verdict
from hybridlang.ir.nodes import PropertyKind
from hybridlang.output.progress import CheckDisplay, wanted

SPEC = """system Clock
horizon 2
var x = 0 in [0, 0.5]
automaton A { initial mode Run { flow { x' = 1 } } }
property late: always x <= 0.8
property bounded: always x <= 3
"""


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_rows_show_verdicts_methods_seconds_boxes_and_time():
    progress = Progress(spent={"a": 1.25, "b": 0.5, "c": 0.0})
    progress.working = {"b": 0.0}
    progress.method = "reach"
    progress.detail = {"boxes_done": 2, "boxes_total": 5, "time": 3.25, "horizon": 10}
    progress.seconds = lambda name: progress.spent[name]  # no clock in the test
    decided = {"a": PropertyResult("a", PropertyKind.ALWAYS, Verdict.PROVED, Bound(None), Method.INDUCTION, 1.25)}
    rows = CheckDisplay(["a", "b", "c"], decided, progress).rows()
    assert rows == [
        ("a", "proved (induction)", "1.2 s", ""),
        ("b", "reach", "0.5 s", "boxes 2/5, t = 3.25 of 10"),
        ("c", "waiting", "0.0 s", ""),
    ]


def test_only_a_terminal_gets_a_live_display(tmp_path, monkeypatch):
    (tmp_path / "clock.ha").write_text(SPEC)
    monkeypatch.chdir(tmp_path)
    assert wanted(Terminal(), quiet=False) and not wanted(Terminal(), quiet=True) and not wanted(io.StringIO(), quiet=False)
    out, err = io.StringIO(), Terminal()
    rc = cli.run(["check", "clock.ha", "--json", "v.json"], out, err)
    assert rc == 1  # late is violated
    shown = err.getvalue()
    assert "property" in shown and "late" in shown and "bounded" in shown and "checking:" in shown
    assert out.getvalue().startswith("property  kind")  # the table itself is unchanged, on stdout
    quiet_err = Terminal()
    cli.run(["check", "clock.ha", "--quiet"], io.StringIO(), quiet_err)
    assert quiet_err.getvalue() == ""
    piped = io.StringIO()
    cli.run(["check", "clock.ha"], io.StringIO(), piped)
    assert piped.getvalue() == ""


def test_an_ensemble_on_a_terminal_shows_the_runs_done(tmp_path, monkeypatch):
    (tmp_path / "clock.ha").write_text(SPEC)
    monkeypatch.chdir(tmp_path)
    err = Terminal()
    assert cli.run(["simulate", "clock.ha", "--sample", "50"], io.StringIO(), err) == 0
    assert "runs done:" in err.getvalue() and "of 50" in err.getvalue()
    calls: list[int] = []
    model = hybridlang.loads(SPEC)
    model.simulate_many(np.linspace(0, 0.5, 20)[:, None], progress=calls.append)
    assert calls[-1] == 20 and calls == sorted(calls)  # runs done, never going back
