"""Limits of the front end: each gives a clear, located error or a correct result, in bounded
time and memory. The truths are the closed forms of tiny specs (x' = -x from 1 is e^-t)."""

from __future__ import annotations

import math
import os
import resource
import subprocess
import sys

import pytest
from cli_run import ROOT, hl, located

import hybridlang
from hybridlang import SpecError
from hybridlang.frontend.limits import MAX_NESTING, MAX_TOKENS
from hybridlang.frontend.loader import MAX_FILE_BYTES

DECAY = "system S\nhorizon 1\nvar x = 1\nautomaton A {\n  initial mode M { flow { x' = -x } }\n}\n"


def errors(text: str) -> list[tuple[int, int, str]]:
    with pytest.raises(SpecError) as info:
        hybridlang.loads(text, name="t.ha")
    return [(d.span.line, d.span.column, d.message) for d in info.value.diagnostics]


def with_let(expr: str) -> str:
    return DECAY.replace("horizon 1\n", f"horizon 1\nlet a = {expr}\n").replace("x' = -x", "x' = -x + 0 * a")


# ---------------------------------------------------------------- nesting


@pytest.mark.parametrize(
    "expr",
    [
        "(" * 10_000 + "x" + ")" * 10_000,  # parentheses alone add no level
    ],
)
def test_ten_thousand_parentheses_are_read_correctly(expr):
    run = hybridlang.loads(with_let(expr), name="t.ha").simulate()
    assert run.values["x"] == pytest.approx(math.exp(-1), rel=1e-8)


@pytest.mark.parametrize(
    "expr",
    [
        "(x + " * 10_000 + "1" + ")" * 10_000,
        "-" * 10_000 + "x",
        "sin(" * 10_000 + "x" + ")" * 10_000,
        "x" + "^1" * 10_000,
        "if x > 0 then " * 5_000 + "x" + " else 1" * 5_000,
    ],
)
def test_deep_expressions_are_a_located_error(expr):
    ((line, column, message),) = errors(with_let(expr))
    assert (line, column) == (3, 10 if expr.startswith("(") else 9)  # the outermost operator
    assert "nested too deeply" in message and f"the limit is {MAX_NESTING}" in message


@pytest.mark.parametrize("n", [33, 1_000, 20_000])
def test_long_sums_and_products_are_regrouped_not_refused(n):
    """A chain of one operator nests nothing: 1 - 2 + 3 - 4 ... (n terms) is accepted at any
    length and keeps its exact value; so is a product of n factors."""
    total = 1 + sum(-(k + 1) if k % 2 else k + 1 for k in range(1, n))
    terms = "".join(f" {'-' if k % 2 else '+'} {k + 1}" for k in range(1, n))
    product = " * ".join(["1.0001"] * n)
    text = (
        "system S\nhorizon 1\nvar y = 0\nvar z = 0\n"
        f"automaton A {{ initial mode M {{ flow {{ y' = 1{terms}; z' = {product} }} }} }}\n"
    )
    run = hybridlang.loads(text, name="t.ha").simulate(until=1)
    assert run.ok
    assert run.values["y"] == pytest.approx(total, rel=1e-12, abs=1e-9)
    assert run.values["z"] == pytest.approx(1.0001**n, rel=1e-9)


def test_a_long_chain_of_divisions_is_still_refused():
    """a / b / c ... is not regrouped (a / (b / c) could divide by zero where a / b * c does not)."""
    with pytest.raises(hybridlang.SpecError) as err:
        hybridlang.loads(with_let(" / ".join(["2"] * 200)), name="t.ha")
    assert "nested too deeply" in str(err.value)


def test_the_limit_itself_goes_through_every_stage():
    depth = MAX_NESTING - 3  # the flow adds '-', '*' and '+' around the let
    model = hybridlang.loads(with_let("-" * (depth - 1) + "x"), name="t.ha")
    assert model.simulate().values["x"] == pytest.approx(math.exp(-1), rel=1e-8)
    (result,) = model.check(properties=None, method="reach") if model.system.properties else (None,)
    assert result is None


def test_depth_after_substituting_lets_is_limited_and_located():
    lets = "".join(f"let a{i} = a{i - 1} + x\n" for i in range(1, 150))
    text = DECAY.replace("horizon 1\n", "horizon 1\nlet a0 = x\n" + lets)
    found = errors(text)
    assert found[0][0] == 4 + MAX_NESTING - 1  # let a100 = a99 + x: 101 levels
    assert all("once its lets are substituted" in m for _, _, m in found)


def test_deep_expression_on_the_command_line_exits_2(tmp_path):
    (tmp_path / "deep.ha").write_text(with_let("-" * 10_000 + "x"))
    proc = hl("simulate", "deep.ha", cwd=tmp_path, rc=2)
    assert located(proc.stderr, "deep.ha")[:2] == (3, 9)


# ---------------------------------------------------------------- big files, long lines


def test_a_one_megabyte_line_of_statements(tmp_path):
    consts = "; ".join(f"const c{i} = {i}" + " " * 40 for i in range(20_000))  # over 1 MB on one line
    assert len(consts) > 1_000_000
    model = hybridlang.loads(DECAY + consts + "\n", name="t.ha")
    assert model.system.constants["c19999"].value.value == 19_999
    assert model.simulate().values["x"] == pytest.approx(math.exp(-1), rel=1e-8)


def test_an_error_at_the_end_of_a_one_megabyte_line_shows_a_window(tmp_path):
    text = DECAY + "let b = " + "x + " * 40 + " 1" + " " * 1_000_000 + ")\n"
    ((line, column, message),) = errors(text)
    assert (line, column) == (7, len("let b = ") + 4 * 40 + 2 + 1_000_000 + 1)
    (tmp_path / "long.ha").write_text(text)
    proc = hl("simulate", "long.ha", cwd=tmp_path, rc=2)
    assert max(len(s) for s in proc.stderr.splitlines()) < 400  # the source line is cut around the column


def _limit_memory(megabytes: int):
    def apply():
        resource.setrlimit(resource.RLIMIT_AS, (megabytes << 20, megabytes << 20))

    return apply


def _run_limited(args, cwd, megabytes=1500, timeout=120):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop("HYBRIDLANG_DEBUG", None)
    return subprocess.run(
        [sys.executable, "-m", "hybridlang", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
        preexec_fn=_limit_memory(megabytes),
    )


def test_a_fifty_megabyte_file_of_comments_is_read_in_bounded_memory(tmp_path):
    path = tmp_path / "big.ha"
    with path.open("w") as f:
        f.write(DECAY)
        f.write(("# " + "z" * 97 + "\n") * (50 * 1024 * 1024 // 100))
    assert path.stat().st_size > 50_000_000
    proc = _run_limited(["simulate", "big.ha", "--dt", "0"], tmp_path, megabytes=1200)
    assert proc.returncode == 0, proc.stderr
    assert "x            =  0.367879441" in proc.stdout


def test_a_fifty_megabyte_file_of_declarations_is_refused_before_parsing(tmp_path):
    path = tmp_path / "decls.ha"
    with path.open("w") as f:
        f.write(DECAY)
        for i in range(800_000):
            f.write(f"const k{i} = {i}.5 # padding padding padding padding padding pad\n")
    assert path.stat().st_size > 50_000_000
    proc = _run_limited(["simulate", "decls.ha"], tmp_path, megabytes=1200)
    assert proc.returncode == 2, proc.stderr
    line, _, message = located(proc.stderr, "decls.ha")
    assert f"more than {MAX_TOKENS:,} words" in message
    assert MAX_TOKENS // 4 - 10 < line < MAX_TOKENS // 4 + 10  # four tokens a line: at the first one past the limit


def test_a_file_over_the_size_limit(tmp_path):
    path = tmp_path / "huge.ha"
    with path.open("wb") as f:
        f.truncate(MAX_FILE_BYTES + 1)  # sparse: no disk used
    proc = hl("simulate", "huge.ha", cwd=tmp_path, rc=2)
    assert proc.stderr.startswith(f"huge.ha: error: huge.ha is too large ({MAX_FILE_BYTES + 1} bytes")


def test_a_pipe_or_device_is_not_read(tmp_path):
    os.mkfifo(tmp_path / "fifo.ha")
    (tmp_path / "main.ha").write_text('system S\nimport "fifo.ha"\n')
    proc = hl("simulate", "main.ha", cwd=tmp_path, rc=2, timeout=20)  # reading the FIFO would hang
    assert located(proc.stderr, "main.ha") == (2, 1, "fifo.ha is not a regular file (a device, pipe or socket cannot be a spec)")
    proc = hl("simulate", "/dev/zero", cwd=tmp_path, rc=2, timeout=20)  # reading it would never end
    assert "is not a regular file" in proc.stderr


# ---------------------------------------------------------------- characters and encodings


@pytest.mark.parametrize(
    "data, where, message",
    [
        (b"system S\nvar x = 1\x00\n", (2, 10), "unexpected NUL byte"),
        (b"system S\n\x00", (2, 1), "unexpected NUL byte"),
        (b"system S\nvar x = 1 \x01\n", (2, 11), "unexpected character U+0001"),
        (b"system S\n# caf\xe9\n", (2, 6), "not valid UTF-8 (byte 0xe9); save the file as UTF-8"),
        (b"system S\nvar x = 1\n\xff\xfe", (3, 1), "not valid UTF-8 (byte 0xff); save the file as UTF-8"),
        (b"system S\nvar \xc3\xa9 = 1\n", (2, 5), "unexpected character '\xe9'"),
        (b"system S\nvar x = 1 \xe2\x80\x8b\n", (2, 11), "unexpected character U+200B"),  # zero-width space
    ],
)
def test_bad_bytes_are_located(tmp_path, data, where, message):
    (tmp_path / "bad.ha").write_bytes(data)
    proc = hl("simulate", "bad.ha", cwd=tmp_path, rc=2)
    line, column, text = located(proc.stderr, "bad.ha")
    assert (line, column) == where
    assert text.startswith(message)


def test_a_byte_order_mark_and_crlf_line_ends_are_fine():
    model = hybridlang.loads("\ufeff" + DECAY.replace("\n", "\r\n"), name="t.ha")
    assert model.simulate().values["x"] == pytest.approx(math.exp(-1), rel=1e-8)


# ---------------------------------------------------------------- names from Python


PYTHONIC = """\
system class
horizon 1
param __import__ = 2
const __builtins__ = 3
var eval = 1
var None = 0
var __class__ = 5
let exec = -__import__ * eval
automaton lambda {
  initial mode __init__ {
    flow { eval' = exec; None' = 1 }
    jump __dict__ when None >= 0.5 do { __class__ := __builtins__ }
  }
  mode __dict__ { flow { eval' = exec; None' = 1 } }
}
scenario __main__ { eval = 2 }
property def: always eval <= 2
"""


def test_python_keywords_and_dunder_names_are_ordinary_names():
    model = hybridlang.loads(PYTHONIC, name="t.ha")
    run = model.simulate()
    assert run.ok
    assert [(e.automaton, e.source, e.target) for e in run.events] == [("lambda", "__init__", "__dict__")]
    assert run.events[0].time == pytest.approx(0.5, abs=1e-9)
    assert run.values["eval"] == pytest.approx(math.exp(-2), rel=1e-8)
    assert run.values["__class__"] == 3 and run.values["None"] == pytest.approx(1)
    scen = model.simulate(scenario="__main__")
    assert scen.values["eval"] == pytest.approx(2 * math.exp(-2), rel=1e-8)
    (result,) = model.check(method="reach")
    assert result.verdict.value == "proved"


def test_python_names_cannot_reach_python(tmp_path):
    (tmp_path / "py.ha").write_text(PYTHONIC + "let os = __import__ + 1\nlet open = exec\n")
    proc = hl("simulate", "py.ha", "--out", "run.json", cwd=tmp_path, rc=0)
    assert "lambda = __dict__" in proc.stdout


# ---------------------------------------------------------------- numbers


@pytest.mark.parametrize(
    "literal, message",
    [
        ("1e999", "number 1e999 is out of range"),
        ("1e400", "number 1e400 is out of range"),
        ("1e" + "9" * 5000, "number 1e99999999...999999 is out of range"),  # more digits than Python's int() takes
        ("1" * 401, "number literal is too long"),
        ("nan", "undefined name 'nan'"),
        ("inf", "undefined name 'inf'"),
        ("NaN", "undefined name 'NaN'"),
    ],
)
def test_numbers_that_are_not_doubles(literal, message):
    ((line, column, text),) = errors(f"system S\nvar x = {literal}\n")
    assert (line, column) == (2, 9)
    assert text.startswith(message)


@pytest.mark.parametrize(
    "literal, value",
    [
        ("1e-350", 0.0),
        ("1e-0000000000005", 1e-5),
        ("1.7976931348623157e308", 1.7976931348623157e308),
        ("0." + "0" * 300 + "1e300", 0.1),
    ],
)
def test_extreme_but_valid_numbers(literal, value):
    model = hybridlang.loads(f"system S\nvar x = {literal}\nautomaton A {{ initial mode M {{ }} }}\n", name="t.ha")
    assert model.simulate(until=1).values["x"] == value


def test_a_constant_that_overflows_is_an_error():
    assert errors("system S\nconst c = 1e300 * 1e300\nvar x = c\n") == [
        (2, 11, "constant 'c' is not a finite number"),
        (3, 9, "the value of variable 'x' is not a finite number"),
    ]


# ---------------------------------------------------------------- many modes


def many_modes(n: int) -> str:
    """A clock and an automaton of n modes, each jumping to the next at x = 1, 2, ... (M0 at 0.5)."""
    lines = [
        "system S",
        "horizon 1",
        "var x = 0",
        "automaton Clock { initial mode Run { flow { x' = 1 } } }",
        "automaton A {",
        "  initial mode M0 { jump M1 when x >= 0.5 }",
    ]
    lines += [f"  mode M{i} {{ jump M{(i + 1) % n} when x >= {i + 1} }}" for i in range(1, n)]
    return "\n".join(lines + ["}", ""])


def test_ten_thousand_modes():
    run = hybridlang.loads(many_modes(10_000), name="t.ha").simulate(until=3.5)
    assert [(e.source, e.target) for e in run.events] == [("M0", "M1"), ("M1", "M2"), ("M2", "M3")]
    assert [e.time for e in run.events] == pytest.approx([0.5, 2, 3])


@pytest.mark.slow
def test_a_hundred_thousand_modes(tmp_path):  # about 40 s and 1 GB
    (tmp_path / "modes.ha").write_text(many_modes(100_000))
    proc = _run_limited(["simulate", "modes.ha", "--until", "3.5", "--dt", "0"], tmp_path, megabytes=2500, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "M2 -> M3" in proc.stdout and "final at t = 3.500000: Clock = Run, A = M3" in proc.stdout


def test_no_name_from_the_spec_reaches_the_generated_code():
    """The generated Python is built from the code generator's own names only (v0, p0, _t0)."""
    import re as _re

    from hybridlang.sim.pycode import CodeGenerator

    model = hybridlang.loads(PYTHONIC, name="t.ha")
    generator = CodeGenerator(model.system)
    # ('None' is also the generator's own Python, so the spec's variable None is not looked for)
    spec_names = {"__import__", "__builtins__", "eval", "__class__", "exec", "lambda", "__init__", "__dict__", "class"}
    for modes in ((0,), (1,)):
        source = generator.mode_code(modes, (2.0,)).source
        words = set(_re.findall(r"[A-Za-z_][A-Za-z_0-9]*", source))
        assert not words & spec_names, source
