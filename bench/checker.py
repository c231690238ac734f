"""The checker: Model.check on the paper's specs, its growth with the initial set and the
horizon for the ideal parking ``parks`` property, and set splitting with jobs 1 against 2."""

from __future__ import annotations

import re
import shutil
import tempfile
import time
from pathlib import Path

import hybridlang

from .timing import interleaved, median

ROOT = Path(__file__).resolve().parent.parent
TASK = ROOT / "specs" / "lib" / "parking_task.ha"


def _check(model, **kw):
    start = time.perf_counter()
    results = model.check(**kw)
    return results, time.perf_counter() - start


def verdicts(spec: str, repeats: int, jobs: int = 1) -> dict:
    model = hybridlang.load(ROOT / spec)
    runs = [_check(model, jobs=jobs) for _ in range(repeats)]
    totals = [t for _, t in runs]
    results = runs[-1][0]
    per = {r.name: [] for r in results}
    for res, _ in runs:
        for r in res:
            per[r.name].append(r.seconds)
    return {
        "spec": spec,
        "total": median(totals),
        "repeats": repeats,
        "jobs": jobs,
        "properties": [
            {
                "name": r.name,
                "verdict": r.verdict.value,
                "method": r.method.value,
                "seconds": median(per[r.name]),
                "reason": r.reason,
            }
            for r in results
        ],
    }


def scaled_parking(folder: Path, width: float, horizon: float) -> Path:
    """specs/parking_ideal.ha with the initial set scaled by ``width`` (about its centre) and the horizon given."""
    lib = folder / "lib"
    shutil.copytree(ROOT / "specs" / "lib", lib)
    text = TASK.read_text()

    def scale(m: re.Match) -> str:
        return f"in [{m.group(1)} * {width!r}, {m.group(2)} * {width!r}]"

    text = re.sub(r"in \[(-0\.05|-0\.5 \* pi / 180), (0\.05|0\.5 \* pi / 180)\]", scale, text)
    (lib / "parking_task.ha").write_text(text)
    spec = folder / "parking.ha"
    spec.write_text(f'system ParkingScaled\nimport "lib/parking_task.ha"\nimport "lib/robot_ideal.ha"\nhorizon {horizon!r}\n')
    return spec


def scaling(widths: list[float], horizons: list[float], repeats: int) -> dict:
    rows_w, rows_h = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for kind, values, rows in (("width", widths, rows_w), ("horizon", horizons, rows_h)):
            for v in values:
                folder = Path(tmp) / f"{kind}{v}"
                folder.mkdir()
                spec = scaled_parking(folder, v if kind == "width" else 1.0, v if kind == "horizon" else 20.0)
                model = hybridlang.load(spec)
                out = {}
                times = interleaved(
                    {"t": lambda m=model, out=out: out.__setitem__("r", m.check(properties=["parks"]))}, repeats, warmup=False
                )
                r = out["r"][0]
                rows.append(
                    {
                        kind: v,
                        "verdict": r.verdict.value,
                        "seconds": median(times["t"]),
                        "reason": r.reason,
                        "boxes": boxes(r.reason),
                    }
                )
    return {"widths": rows_w, "horizons": rows_h}


SPLIT_SPEC = "verification/tasks/vanderpol.ha"
# ARCH-COMP Van der Pol, y < 2.7 (the true maximum 2.67868): reach splits the initial set into
# about 30 boxes (one box loses its margin near the peak at t = 6.4)
SPLIT_PROPERTY = "safe_tight"


def splitting(repeats: int) -> dict:
    """Set splitting with jobs 1 against 2, on a property that needs it (the ideal parking
    initial set is decided in one box at every width where ``parks`` holds, and so is the tight
    ``parks_0905``)."""
    model = hybridlang.load(ROOT / SPLIT_SPEC, allow_imports_outside=True)
    outs = {}
    times = interleaved(
        {f"jobs{j}": (lambda j=j: outs.__setitem__(j, model.check(properties=[SPLIT_PROPERTY], jobs=j))) for j in (1, 2)},
        repeats,
        warmup=False,
    )
    return {
        "spec": SPLIT_SPEC,
        "property": SPLIT_PROPERTY,
        "jobs1": median(times["jobs1"]),
        "jobs2": median(times["jobs2"]),
        "verdict1": outs[1][0].verdict.value,
        "verdict2": outs[2][0].verdict.value,
        "reason": outs[1][0].reason,
        "boxes": boxes(outs[1][0].reason),
        "repeats": repeats,
    }


def boxes(reason: str) -> str:
    m = re.search(r"\((\d+) box", reason)
    return m.group(1) if m else "-"


def campaign() -> tuple[str, list[list[str]]]:
    """The verdict table of verification/RESULTS.md (its seconds are the campaign's own timings)."""
    path = ROOT / "verification" / "RESULTS.md"
    if not path.exists():
        return "", []
    lines = path.read_text().splitlines()
    header = next((ln for ln in lines if ln.startswith("- date:")), "")
    rows, inside = [], False
    for ln in lines:
        if ln.startswith("| task | property"):
            inside = True
            continue
        if inside:
            if not ln.startswith("|"):
                break
            if ln.startswith("|---"):
                continue
            rows.append([c.strip() for c in ln.strip("|").split("|")])
    return header, rows
