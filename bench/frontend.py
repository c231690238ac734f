"""The front end: parse, check and compile (to IR) of parking, and of generated specs of growing size."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import hybridlang

from .timing import interleaved, median

ROOT = Path(__file__).resolve().parent.parent
COLD = """
import time
t0 = time.perf_counter()
import hybridlang
t1 = time.perf_counter()
hybridlang.load({spec!r})
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def ring(n: int) -> str:
    """One automaton with n modes in a ring, each with a flow and one guarded jump with resets."""
    lines = ["system Ring", "horizon 10", "var x = 0", "var c = 0", "automaton A {"]
    for i in range(n):
        lines.append(f"  {'initial ' if i == 0 else ''}mode M{i} {{")
        lines.append(f"    flow {{ x' = {1 + i % 7} }}")
        lines.append(f"    jump M{(i + 1) % n} when x >= 1 do {{ x := 0; c := c + 1 }}")
        lines.append("  }")
    lines.append("}")
    return "\n".join(lines) + "\n"


def run(sizes: list[int], repeats: int, warm_repeats: int) -> dict:
    spec = str(ROOT / "specs" / "parking.ha")
    warm = interleaved({"parking": lambda: hybridlang.load(spec)}, warm_repeats)["parking"]
    cold_import, cold_load = [], []
    for _ in range(repeats):
        out = subprocess.run(
            [sys.executable, "-c", COLD.format(spec=spec)], capture_output=True, text=True, check=True, cwd=ROOT
        ).stdout.split()
        cold_import.append(float(out[0]))
        cold_load.append(float(out[1]))
    model = hybridlang.load(spec)
    codegen = interleaved({"codegen": lambda: _codegen(model)}, repeats)["codegen"]
    texts = {n: ring(n) for n in sizes}
    # all sizes in every repetition (order alternating), so a change in the machine's load falls on all of them
    times = interleaved({n: (lambda text=text: hybridlang.loads(text)) for n, text in texts.items()}, repeats)
    growth = [{"modes": n, "jumps": n, "lines": texts[n].count("\n"), "seconds": median(times[n])} for n in sizes]
    return {
        "warm": median(warm),
        "cold_import": median(cold_import),
        "cold_load": median(cold_load),
        "codegen": median(codegen),
        "growth": growth,
    }


def _codegen(model) -> None:
    """Generate the simulator's code for every mode vector a nominal run visits (a fresh simulator)."""
    from hybridlang.sim.engine import Simulator

    sim = Simulator(model.system)
    run = model.simulate(dt=0)
    seen = {tuple(row) for row in run.samples.modes}
    names = {a: list(modes) for a, modes in model.automata.items()}
    for row in seen:
        sim.codegen.mode_code(tuple(names[a].index(m) for a, m in zip(model.automata, row)), ())
