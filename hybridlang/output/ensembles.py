"""Ensembles -> the summary printed by ``simulate --sample`` and the final-state files of ``--out``."""

from __future__ import annotations

import csv
import io
import json
import math
from collections import Counter
from pathlib import Path

import numpy as np

from ..atomic import OutputError, atomic_write_text
from ..sim.ensemble.lockstep import EnsembleResult

MAX_SEQUENCES = 8  # most frequent mode sequences shown per automaton
MAX_FAILURES = 10  # failed runs listed with their initial states


def _number(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _assignments(names, values) -> str:
    return ", ".join(f"{n} = {float(v):.9g}" for n, v in zip(names, values))


def _sequence_counts(result: EnsembleResult) -> dict[str, Counter]:
    """Each automaton's mode sequences over the runs (``mode_sequence`` of every run), counted in
    one pass over the events (5,000 runs: one pass instead of one per automaton)."""
    position = {a: k for k, a in enumerate(result.automata)}
    counts: dict[str, Counter] = {a: Counter() for a in result.automata}
    for events, final in zip(result.events, result.modes):
        seqs: list[list[str]] = [[] for _ in result.automata]
        for e in events:
            seq = seqs[position[e.automaton]]
            if not seq:  # (the mode it started in: several initial modes start runs in different ones)
                seq.append(e.source)
            seq.append(e.target)
        for k, seq in enumerate(seqs):
            if not seq:
                seq.append(final[k])
        for automaton, seq in zip(result.automata, seqs):
            counts[automaton][tuple(seq)] += 1
    return counts


def format_summary(
    result: EnsembleResult, *, seed: int | None, jobs: int, seconds: float | None = None, cluster: str | None = None
) -> str:
    """``jobs``: the chunks simulated side by side; ``cluster``: the Dask cluster they ran on."""
    n = len(result)
    ok = result.ok
    on = f" on the Dask cluster {cluster}" if cluster and jobs > 1 else ""
    lines = [
        f"== ensemble of {n} runs (seed {seed}, {jobs} job{'s' if jobs != 1 else ''}{on})"
        + (f" in {seconds:.3f} s" if seconds is not None else "")
    ]
    statuses = Counter(s.value for s in result.status)
    lines.append("  status: " + ", ".join(f"{k} {v}" for k, v in statuses.most_common()))
    lines.append(f"  final time: min {result.time.min():.6f}, mean {result.time.mean():.6f}, max {result.time.max():.6f}")
    width = max([len("variable")] + [len(v) for v in result.variables])
    lines.append(f"  {'variable':<{width}}  {'min':>15}  {'mean':>15}  {'max':>15}")
    for j, name in enumerate(result.variables):
        col = result.final[:, j]
        col = col[np.isfinite(col)]
        if len(col):
            lines.append(f"  {name:<{width}}  {col.min():15.9g}  {col.mean():15.9g}  {col.max():15.9g}")
        else:
            lines.append(f"  {name:<{width}}  {'(no finite value)':>15}")
    for automaton, counts in _sequence_counts(result).items():
        if len(counts) == 1 and len(next(iter(counts))) == 1:
            continue  # one mode, never left
        lines.append(f"  mode sequences of {automaton} ({len(counts)} distinct):")
        for seq, count in counts.most_common(MAX_SEQUENCES):
            lines.append(f"    {count:>8}  {' -> '.join(seq)}")
        if len(counts) > MAX_SEQUENCES:
            rest = sum(c for _, c in counts.most_common()[MAX_SEQUENCES:])
            lines.append(f"    {rest:>8}  ({len(counts) - MAX_SEQUENCES} other sequences)")
    failed = np.flatnonzero(~ok)
    if len(failed):
        lines.append(f"  {len(failed)} run{'s' if len(failed) != 1 else ''} failed:")
        for i in failed[:MAX_FAILURES].tolist():
            start = _assignments(result.variables, result.initial[i])
            if result.parameters:
                start += "; " + _assignments(result.parameters, result.params[i])
            lines.append(f"    run {i} ({start}): {result.status[i].value}: {result.messages[i]}")
        if len(failed) > MAX_FAILURES:
            lines.append(f"    ... and {len(failed) - MAX_FAILURES} more (all are in --out)")
    return "\n".join(lines)


def ensemble_to_json(result: EnsembleResult) -> str:
    runs = []
    for i in range(len(result)):
        runs.append(
            {
                "index": i,
                "status": result.status[i].value,
                "message": result.messages[i],
                "initial": {k: _number(v) for k, v in zip(result.variables, result.initial[i])},
                "params": {k: _number(v) for k, v in zip(result.parameters, result.params[i])},
                "final": {
                    "time": float(result.time[i]),
                    "modes": dict(zip(result.automata, result.modes[i])),
                    "values": {k: _number(v) for k, v in zip(result.variables, result.final[i])},
                },
                "mode_sequences": {a: list(result.mode_sequence(i, a)) for a in result.automata},
            }
        )
    return json.dumps({"runs": runs}, indent=1, allow_nan=False) + "\n"


def ensemble_to_csv(result: EnsembleResult) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(
        ["run", "status", "time"]
        + [f"{a}.mode" for a in result.automata]
        + list(result.variables)
        + [f"initial.{v}" for v in result.variables]
        + [f"param.{p}" for p in result.parameters]
        + ["message"]
    )
    for i in range(len(result)):
        writer.writerow(
            [i, result.status[i].value, repr(float(result.time[i]))]
            + list(result.modes[i])
            + [repr(float(x)) for x in result.final[i]]
            + [repr(float(x)) for x in result.initial[i]]
            + [repr(float(x)) for x in result.params[i]]
            + [result.messages[i]]
        )
    return buffer.getvalue()


def write_ensemble(path: str, result: EnsembleResult) -> None:
    """All final states as JSON or CSV, written whole or not at all."""
    suffix = Path(path).suffix.lower()
    if suffix == ".json":
        atomic_write_text(path, ensemble_to_json(result))
    elif suffix == ".csv":
        atomic_write_text(path, ensemble_to_csv(result))
    else:
        raise OutputError(f"cannot write {path}: --out takes a .json or .csv file")
