"""Ensembles: Model.sample (lockstep; --jobs 1 and 2) against looping the hand-written scipy program."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import hybridlang
from hybridlang.sim.ensemble.lockstep import sample_initial

from .baselines import parking
from .timing import interleaved, median

ROOT = Path(__file__).resolve().parent.parent
SPECS = [("parking, PD wheels", "specs/parking.ha", True), ("parking, ideal wheels", "specs/parking_ideal.ha", False)]
SEED = 1


def run(n: int, loop_runs: int, repeats: int) -> list[dict]:
    rows = []
    for label, spec, pd in SPECS:
        model = hybridlang.load(ROOT / spec)
        initial, params = sample_initial(model.system, n, SEED)
        ix, iy, iphi = (model.variables.index(v) for v in ("x", "y", "phi"))
        starts = initial[:loop_runs]

        def loop(starts=starts, pd=pd, ix=ix, iy=iy, iphi=iphi):
            return [parking.simulate(s[ix], s[iy], s[iphi], pd=pd) for s in starts]

        def lockstep(jobs, model=model, initial=initial, params=params):
            return model.simulate_many(initial, params, jobs=jobs)

        model.simulate_many(initial[:4], params[:4])  # code generation, outside the timings
        times = interleaved({"loop": loop, "jobs1": lambda: lockstep(1), "jobs2": lambda: lockstep(2)}, repeats, warmup=False)
        result = lockstep(1)
        # correctness of what is timed: the ensemble against the baseline and the single-run simulator
        base = loop()
        diff_base = max(float(np.max(np.abs(result.final[i] - b[1]))) for i, b in enumerate(base))
        diff_single = 0.0
        for i in range(min(20, n)):
            r = model.simulate(set=dict(zip(model.variables, initial[i].tolist())), dt=0)
            diff_single = max(diff_single, max(abs(r.values[v] - result.final[i, j]) for j, v in enumerate(model.variables)))
        loop_rate = loop_runs / median(times["loop"])
        rows.append(
            {
                "case": label,
                "spec": spec,
                "n": n,
                "loop_runs": loop_runs,
                "loop_rate": loop_rate,
                "jobs1": median(times["jobs1"]),
                "jobs2": median(times["jobs2"]),
                "rate1": n / median(times["jobs1"]),
                "rate2": n / median(times["jobs2"]),
                "ratio1": n / median(times["jobs1"]) / loop_rate,
                "ratio2": n / median(times["jobs2"]) / loop_rate,
                "diff_base": diff_base,
                "diff_single": diff_single,
                "ok": int(result.ok.sum()),
                "times": times,
            }
        )
    return rows
