"""Hypothesis strategies for the reliability fuzzing: random valid networks of automata, and
mutations of real spec text. Every generated spec obeys the compiler's rules (one initial mode,
jumps to existing modes, each variable's flows from one automaton), so any spec error on one of
them is a defect, not a bad draw."""

from __future__ import annotations

import re

from hypothesis import strategies as st

NUMBERS = st.sampled_from(["0", "1", "2", "0.5", "3", "0.1", "1.5", "10", "0.25", "4"])


def expressions(names: list[str], depth: int = 3) -> st.SearchStrategy[str]:
    """Polynomial and trigonometric arithmetic over ``names``, ``time`` and numbers."""
    leaves = st.one_of(NUMBERS, st.sampled_from(names + ["time", "pi"]))

    def extend(inner):
        return st.one_of(
            st.tuples(inner, st.sampled_from(["+", "-", "*"]), inner).map(lambda t: f"({t[0]} {t[1]} {t[2]})"),
            st.tuples(inner, st.sampled_from(["2", "3"])).map(lambda t: f"{t[0]}^{t[1]}"),
            st.tuples(st.sampled_from(["sin", "cos", "atan", "abs"]), inner).map(lambda t: f"{t[0]}({t[1]})"),
            inner.map(lambda e: f"-{e}"),
            st.tuples(inner, inner).map(lambda t: f"({t[0]}) / (1 + ({t[1]})^2)"),
        )

    return st.recursive(leaves, extend, max_leaves=2**depth)


def conditions(names: list[str], modes: list[str]) -> st.SearchStrategy[str]:
    atom = st.one_of(
        st.tuples(expressions(names, 2), st.sampled_from(["<", "<=", ">", ">=", "=="]), NUMBERS).map(
            lambda t: f"{t[0]} {t[1]} {t[2]}"
        ),
        st.tuples(st.sampled_from(names), NUMBERS, NUMBERS).map(lambda t: f"{t[0]} in [{t[1]}, {t[2]}]"),
    )
    if modes:
        atom = st.one_of(atom, st.sampled_from(modes))
    return st.one_of(
        atom,
        st.tuples(atom, st.sampled_from(["and", "or", "implies"]), atom).map(lambda t: f"({t[0]}) {t[1]} ({t[2]})"),
        atom.map(lambda a: f"not ({a})"),
    )


@st.composite
def networks(draw) -> str:
    """The text of a random valid spec: 1-3 automata of 1-3 modes over 1-3 variables."""
    n_vars = draw(st.integers(1, 3))
    n_params = draw(st.integers(0, 2))
    n_auto = draw(st.integers(1, 3))
    variables = [f"v{i}" for i in range(n_vars)]
    params = [f"p{i}" for i in range(n_params)]
    owner = {v: draw(st.integers(0, n_auto - 1)) for v in variables}
    mode_counts = [draw(st.integers(1, 3)) for _ in range(n_auto)]
    mode_refs = [f"A{a}.M{m}" for a in range(n_auto) for m in range(mode_counts[a])]
    names = variables + params
    horizon = draw(st.sampled_from(["1", "2", "0.5"]))
    lines = ["system Fuzz", f"horizon {horizon}"]
    for p in params:
        lo = draw(st.sampled_from(["0", "0.5", "1"]))
        lines.append(f"param {p} = {lo} + 0.5 in [{lo}, {lo} + 1]")
    for v in variables:
        value = draw(NUMBERS)
        lines.append(f"var {v} = {value} in [{value} - 0.5, {value} + 0.5]" if draw(st.booleans()) else f"var {v} = {value}")
    if draw(st.booleans()):
        lines.append(f"let l0 = {draw(expressions(names, 2))}")
        names = names + ["l0"]
    for a in range(n_auto):
        lines.append(f"automaton A{a} {{")
        for m in range(mode_counts[a]):
            lines.append(f"  {'initial ' if m == 0 else ''}mode M{m} {{")
            flows = [f"{v}' = {draw(expressions(names))}" for v in variables if owner[v] == a and draw(st.booleans())]
            if flows:
                lines.append("    flow { " + "; ".join(flows) + " }")
            if draw(st.integers(0, 4)) == 0:
                lines.append(f"    invariant {draw(conditions(names, []))}")
            for _ in range(draw(st.integers(0, 2))):
                target = draw(st.integers(0, mode_counts[a] - 1))
                guard = draw(conditions(names, [r for r in mode_refs if not r.startswith(f"A{a}.")]))
                resets = draw(st.lists(st.sampled_from(variables), unique=True, max_size=2))
                do = ""
                if resets:
                    do = " do { " + "; ".join(f"{v} := {draw(expressions(names, 2))}" for v in resets) + " }"
                lines.append(f"    jump M{target} when {guard}{do}")
            lines.append("  }")
        lines.append("}")
    if draw(st.booleans()):
        lines.append(f"scenario s0 {{ {variables[0]} = {draw(NUMBERS)} }}")
    lines.append(f"property bounded: always {variables[0]} >= -100 and {variables[0]} <= 100")
    lines.append(f"property visits: reachable A0.M{mode_counts[0] - 1}")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- mutations

_TOKEN = re.compile(r"#[^\n]*|\"[^\"\n]*\"|[A-Za-z_][A-Za-z_0-9]*|\d+(?:\.\d*)?(?:[eE][+-]?\d+)?|:=|<=|>=|==|!=|\S|\n")
VOCABULARY = [
    "{",
    "}",
    "(",
    ")",
    "[",
    "]",
    ",",
    ";",
    "\n",
    "'",
    "=",
    ":=",
    "+",
    "-",
    "*",
    "/",
    "^",
    "<=",
    "==",
    "and",
    "not",
    "if",
    "then",
    "else",
    "mode",
    "initial",
    "jump",
    "when",
    "do",
    "flow",
    "var",
    "param",
    "const",
    "let",
    "import",
    "system",
    "automaton",
    "property",
    "always",
    "within",
    "in",
    "x",
    "time",
    "pi",
    "sin",
    "0",
    "1e999",
    "nan",
    '"lib/x.ha"',
    '"../up.ha"',
    '"/etc/passwd"',
    "\x00",
    "\u00e9",
    "\t",
    "#",
    "__import__",
    "lambda",
]


def tokens(text: str) -> list[str]:
    """The text cut into tokens and the whitespace between them (joined, they give the text back)."""
    out, last = [], 0
    for m in _TOKEN.finditer(text):
        if m.start() > last:
            out.append(text[last : m.start()])
        out.append(m.group())
        last = m.end()
    out.append(text[last:])
    return out


@st.composite
def mutations(draw, text: str) -> bytes:
    """Real spec text, broken in one to three ways: tokens deleted, inserted, swapped or
    duplicated, random bytes written in, or the file cut short."""
    data = text
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["delete", "insert", "swap", "duplicate", "bytes", "truncate"]))
        parts = tokens(data)
        significant = [i for i, p in enumerate(parts) if p.strip()]
        if kind == "delete" and significant:
            i = draw(st.sampled_from(significant))
            parts[i] = ""
        elif kind == "insert":
            i = draw(st.integers(0, len(parts)))
            parts.insert(i, " " + draw(st.sampled_from(VOCABULARY)) + " ")
        elif kind == "swap" and len(significant) > 1:
            i, j = draw(st.sampled_from(significant)), draw(st.sampled_from(significant))
            parts[i], parts[j] = parts[j], parts[i]
        elif kind == "duplicate" and significant:
            i = draw(st.sampled_from(significant))
            parts.insert(i, parts[i] + " ")
        elif kind == "truncate":
            joined = "".join(parts)
            parts = [joined[: draw(st.integers(0, len(joined)))]]
        elif kind == "bytes":
            joined = "".join(parts).encode("utf-8")
            at = draw(st.integers(0, len(joined)))
            junk = draw(st.binary(min_size=1, max_size=4))
            return joined[:at] + junk + joined[at:]
        data = "".join(parts)
    return data.encode("utf-8")
