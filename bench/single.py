"""Single runs: hybridlang (spec compiled once, then Model.simulate) against hand-written scipy."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

import hybridlang

from .baselines import ball, following, parking
from .timing import interleaved, median, spread

ROOT = Path(__file__).resolve().parent.parent


@dataclass
class Case:
    name: str
    spec: str
    simulate: dict  # keywords of Model.simulate
    baseline: object  # () -> (t_end, state, ...)


CASES = [
    Case("parking, ideal wheels", "specs/parking_ideal.ha", {}, lambda: parking.simulate()),
    Case("parking, PD wheels", "specs/parking.ha", {}, lambda: parking.simulate(pd=True)),
    *[
        Case(f"following {name}, PD wheels", "specs/following.ha", {"scenario": name}, (lambda s=start: following.simulate(*s)))
        for name, start in following.SCENARIOS.items()
    ],
    Case("bouncing ball, 20 bounces", "bench/specs/ball20.ha", {}, lambda: ball.simulate()),
]


def run(repeats: int) -> list[dict]:
    rows = []
    for case in CASES:
        model = hybridlang.load(ROOT / case.spec)  # compiled once; the runs are timed
        kwargs = dict(case.simulate, dt=0)  # dt=0: no sample grid, as the baseline keeps none

        def product(model=model, kwargs=kwargs):
            return model.simulate(**kwargs)

        times = interleaved({"hybridlang": product, "scipy": case.baseline}, repeats)
        run_ = product()
        t_base, y_base = case.baseline()[:2]
        y_prod = np.array([run_.values[v] for v in model.variables])
        rows.append(
            {
                "case": case.name,
                "spec": case.spec,
                "status": run_.status.value,
                "jumps": len(run_.events),
                "product": median(times["hybridlang"]),
                "baseline": median(times["scipy"]),
                "product_spread": spread(times["hybridlang"]),
                "baseline_spread": spread(times["scipy"]),
                "ratio": median(times["hybridlang"]) / median(times["scipy"]),
                "max_diff": float(max(np.max(np.abs(y_prod - y_base)), abs(run_.time - t_base))),
                "times": times,
            }
        )
    return rows
