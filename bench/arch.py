"""BENCHMARKS.md's section on the ARCH-COMP NLN campaign, rendered from the campaign's own run.

``python verification/arch/run.py`` checks every instance with ``hybridlang check`` at its
defaults and runs Flow* 2.1.0 on the same instance in the same run (``--runners``: one process at a
time, or two side by side, one per core), and
writes verification/arch/RESULTS.json. This section is that run's table: verdicts, user CPU
of both tools and their ratio, with the published figures of the other tools referred to
verification/arch/PUBLISHED.md. It is not re-run by ``python -m bench`` (the campaign takes up
to an hour); ``python -m bench.arch`` rewrites this section of BENCHMARKS.md alone.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from bench.markdown import table

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "verification" / "arch" / "RESULTS.json"
BENCHMARKS = ROOT / "BENCHMARKS.md"
BEGIN, END = "<!-- arch campaign: python -m bench.arch -->", "<!-- end of the arch campaign -->"
DECIDED = {"proved", "unreachable", "violated", "witnessed"}
# what Flow* printed that verifies something: SAFE on a completed computation
FLOWSTAR_DECIDED = {"SAFE", "UNSAFE"}


def _sharing(runners: int) -> str:
    if runners <= 1:
        return "one tool at a time"
    return f"{runners} processes at a time, both tools' runs in one queue in the instances' order (`--runners {runners}`)"


def _verdicts(tool: dict) -> str:
    if tool.get("status") == "skipped":
        return "not run"
    text = ", ".join(f"{k}: {v}" for k, v in tool.get("verdicts", {}).items()) or "-"
    if tool.get("status") == "timeout":
        text = f"timeout ({text})"
    return text + (f"; {tool['note']}" if tool.get("note") else "")


def _decided(row: dict) -> tuple[bool, bool]:
    ours = row["hybridlang"].get("verdicts", {})
    theirs = row.get("flowstar", {})
    h = bool(ours) and all(v in DECIDED for v in ours.values()) and row["hybridlang"].get("status") == "done"
    f = (
        theirs.get("status") == "done"
        and not theirs.get("note")
        and any(v in FLOWSTAR_DECIDED for v in theirs.get("verdicts", {}).values())
    )
    return h, f


def section(results: dict) -> list[str]:
    rows = results["rows"]
    body = []
    decided_h = decided_f = 0
    for row in rows:
        h_ok, f_ok = _decided(row)
        decided_h += h_ok
        decided_f += f_ok
        ours, theirs = row["hybridlang"], row.get("flowstar", {})
        ratio = f"{ours['user'] / theirs['user']:.2f}" if h_ok and f_ok and theirs.get("user") else "-"
        body.append(
            [
                row["instance"]["name"],
                _verdicts(ours),
                f"{ours.get('user', 0.0):.1f}",
                _verdicts(theirs) if theirs else "not run",
                f"{theirs['user']:.1f}" if theirs.get("user") else "-",
                ratio,
                row.get("quantity") or "-",
            ]
        )
    md = [
        BEGIN,
        "## 6. ARCH-COMP NLN campaign, side by side with Flow* 2.1.0",
        "",
        f"From the campaign's own run (`python verification/arch/run.py`, started {results['started']}, per-instance "
        f"timeout {results['timeout']:g} s; verification/arch/RESULTS.md has the reasons of every open property and "
        "FINDINGS.md the profiles): hybridlang's `check` at its default options and Flow* 2.1.0 (built from its public "
        f"source, outside the repository) on the same instance, {_sharing(results.get('runners', 1))}. User CPU "
        "seconds (each process's own); the ratio is "
        'hybridlang / Flow* where both decided. Flow*\'s `SAFE` after "computation not completed" verifies nothing and '
        "is not counted. The other tools' published figures: verification/arch/PUBLISHED.md (what could be found, with "
        "the sources).",
        "",
        f"Decided: hybridlang {decided_h} of {len(rows)} instances, Flow* {decided_f} of {len(rows)}.",
        "",
    ]
    md += table(["instance", "hybridlang", "user s", "Flow*", "user s", "ratio", "ARCH's measure (hybridlang)"], body, "llrlrrl")
    return md + ["", END]


def splice(text: str, new: list[str]) -> str:
    """``text`` with its arch section replaced by ``new`` (or ``new`` added at the end)."""
    block = "\n".join(new)
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        return head + block + rest.split(END, 1)[1]
    return text.rstrip() + "\n\n" + block + "\n"


def main(argv: list[str] | None = None) -> int:
    del argv
    from hybridlang.atomic import atomic_write_text

    if not RESULTS.exists():
        print(f"no campaign results ({RESULTS.relative_to(ROOT)}): run python verification/arch/run.py", file=sys.stderr)
        return 1
    results = json.loads(RESULTS.read_text())
    atomic_write_text(BENCHMARKS, splice(BENCHMARKS.read_text(), section(results)))
    print(f"wrote the ARCH section of {BENCHMARKS.name} ({len(results['rows'])} instances)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
