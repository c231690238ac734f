"""Check results -> the printed table and the JSON file."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence

from .verdict import PropertyResult, Verdict


def format_table(results: Sequence[PropertyResult]) -> str:
    rows = [("property", "kind", "verdict", "bound", "method", "seconds")]
    for r in results:
        rows.append((r.name, r.kind.value, r.verdict.value, str(r.bound), r.method.value, f"{r.seconds:.2f}"))
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = [
        "  ".join(cell.ljust(w) if i != 5 else cell.rjust(w) for i, (cell, w) in enumerate(zip(row, widths))) for row in rows
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    notes = []
    for r in results:
        if r.reason:
            notes.append(f"  {r.name}: {r.reason}")
    if notes:
        lines.append("")
        lines.extend(notes)
    return "\n".join(lines)


def results_to_json(results: Sequence[PropertyResult], cex_paths: dict[str, str]) -> str:
    out = []
    for r in results:
        out.append(
            {
                "name": r.name,
                "kind": r.kind.value,
                "verdict": r.verdict.value,
                "bound": {"text": str(r.bound), "time": r.bound.time, "jumps": r.bound.jumps},
                "method": r.method.value,
                "seconds": round(r.seconds, 4) if math.isfinite(r.seconds) else None,
                "reason": r.reason,
                "counterexample": cex_paths.get(r.name),
                "evidence": _evidence(r),
            }
        )
    return json.dumps({"properties": out}, indent=1, allow_nan=False) + "\n"


def _evidence(r: PropertyResult) -> dict | None:
    from .falsify.cexfile import evidence_to_dict

    cex = r.counterexample
    return evidence_to_dict(cex.evidence) if cex is not None and cex.evidence is not None else None


def exit_status(results: Sequence[PropertyResult]) -> int:
    """1 when an always/eventually property is violated, else 3 when any is unknown, else 0."""
    if any(r.verdict is Verdict.VIOLATED for r in results):
        return 1
    if any(r.verdict is Verdict.UNKNOWN for r in results):
        return 3
    return 0
