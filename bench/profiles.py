"""Where the time goes: cProfile of the slowest cases, the top functions by own time."""

from __future__ import annotations

import cProfile
import io
import pstats
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def profile(label: str, fn, top: int = 10) -> dict:
    prof = cProfile.Profile()
    prof.enable()
    fn()
    prof.disable()
    stats = pstats.Stats(prof, stream=io.StringIO())
    total = stats.total_tt
    rows = []
    for (filename, line, name), (_cc, nc, tt, ct, _callers) in sorted(stats.stats.items(), key=lambda kv: -kv[1][2])[:top]:
        where = Path(filename)
        try:
            short = str(where.relative_to(ROOT))
        except ValueError:
            parts = where.parts
            short = "/".join(parts[parts.index("site-packages") + 1 :]) if "site-packages" in parts else where.name
        rows.append({"function": f"{short}:{line}({name})", "calls": nc, "own": tt, "cumulative": ct})
    return {"label": label, "total": total, "rows": rows}
