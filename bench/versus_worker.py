"""One measurement process of ``bench/versus.py``: ``python bench/versus_worker.py JOB_JSON``.

Runs in the interpreter of the comparison with one version's tree first on PYTHONPATH, so that
``import hybridlang`` is that version. It uses only the public API that the compared versions
share (``hybridlang.load``, ``Model.simulate``, ``Model.simulate_many``, ``Model.check``) and
the standard library and numpy; it imports nothing from ``bench``. Each case has an untimed
warm-up first, then its timed repetitions. The worker prints one JSON object on stdout
(anything the package prints goes to stderr).

A job: ``{"kind": "single" | "ensemble" | "check", "root": tree, "repeats": k, "cases": [...]}``
with paths relative to ``root``; see ``bench/versus.py`` for the cases.
"""

from __future__ import annotations

import sys
from pathlib import Path

# the script's own folder (bench/) would come first on sys.path: drop it, so that every module
# resolves through PYTHONPATH and the installed packages alone
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]

import contextlib  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
import traceback  # noqa: E402


def timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def single(hybridlang, root: Path, case: dict, repeats: int) -> dict:
    """``Model.simulate(dt=0)`` of one spec (a scenario's), as bench/single.py times it."""
    model = hybridlang.load(root / case["spec"])
    kwargs = {"dt": 0}
    if case.get("scenario"):
        kwargs["scenario"] = case["scenario"]
    run = model.simulate(**kwargs)  # warm-up: code generation of the visited modes
    times = [timed(lambda: model.simulate(**kwargs)) for _ in range(repeats)]
    return {"name": case["name"], "times": times, "status": run.status.value, "jumps": len(run.events), "end": run.time}


def ensemble(hybridlang, root: Path, case: dict, repeats: int) -> dict:
    """``Model.simulate_many`` in lockstep (1 job) on the initial states of an .npz file."""
    import numpy as np

    model = hybridlang.load(root / case["spec"])
    with np.load(case["states"]) as data:
        initial, params = data["initial"], data["params"]
    warm = max(1, min(len(initial), case.get("warmup_runs", 200)))
    model.simulate_many(initial[:warm], params[:warm], jobs=1)  # warm-up: code generation
    out = {}
    times = [timed(lambda: out.__setitem__("r", model.simulate_many(initial, params, jobs=1))) for _ in range(repeats)]
    return {"name": case["name"], "times": times, "ok": int(np.sum(out["r"].ok)), "runs": len(initial)}


def _evidence(result) -> str:
    cex = getattr(result, "counterexample", None)
    evidence = getattr(cex, "evidence", None)
    method = getattr(evidence, "method", "") or ""
    return getattr(method, "value", method)  # an enum since the kinds were typed, a string before


def warm_up_checker(model) -> None:
    """A nominal run of the spec (the simulator's code generation, which falsification uses) and
    the checker's modules and z3 imported (an import only, in both versions, under either layout). No check: z3's answers can depend on the queries made
    before in the same process (the old code's verdict on probes.graze does), so every check case
    gets a fresh process and no solver query before it."""
    import importlib

    model.simulate()
    for name in ("z3", "hybridlang.check.engine", "hybridlang.check.orchestrate"):  # the checker before and after the re-layout
        with contextlib.suppress(ImportError):
            importlib.import_module(name)


def check(hybridlang, root: Path, case: dict, repeats: int) -> dict:
    """``Model.check`` of the named properties (all when none are named): total wall time and,
    per property, the verdict, the method and the seconds the checker reports."""
    model = hybridlang.load(root / case["spec"], allow_imports_outside=True)
    warm_up_checker(model)
    props = case.get("properties") or None
    options = case.get("options") or {}
    totals, runs = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        results = model.check(properties=props, **options)
        totals.append(time.perf_counter() - start)
        runs.append(results)
    per = [
        {
            "name": r.name,
            "verdict": r.verdict.value,
            "method": getattr(r.method, "value", r.method),  # a str before the Method enum
            "seconds": [run[i].seconds for run in runs],
            "evidence": _evidence(r),
        }
        for i, r in enumerate(runs[-1])
    ]
    return {"name": case["name"], "times": totals, "properties": per}


KINDS = {"single": single, "ensemble": ensemble, "check": check}


def run_job(job: dict) -> dict:
    import hybridlang

    root = Path(job["root"])
    measure = KINDS[job["kind"]]
    results = []
    for case in job["cases"]:
        try:
            results.append(measure(hybridlang, root, case, job["repeats"]))
        except Exception as exc:  # one broken case is reported, the others still run
            traceback.print_exc(file=sys.stderr)
            results.append({"name": case["name"], "error": f"{type(exc).__name__}: {exc}"})
    return {"hybridlang": str(Path(hybridlang.__file__).resolve()), "python": platform.python_version(), "results": results}


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: python bench/versus_worker.py JOB_JSON", file=sys.stderr)
        return 2
    job = json.loads(argv[0])
    with contextlib.redirect_stdout(sys.stderr):
        report = run_job(job)
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
