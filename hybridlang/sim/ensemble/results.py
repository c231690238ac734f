"""What an ensemble returns (``EnsembleResult``: the final states, statuses, events of many runs),
how results of parts are joined (``concatenate``), how starts are drawn (``sample_initial``), and
the fallback for methods the lockstep does not vectorize (``per_run``: the single run on each).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, replace

import numpy as np

from ...errors import OptionError
from ...ir.evaluate import EvaluationError, evaluate
from ...ir.initial import conditions_in, start_box
from ...ir.modes import ModeGraph
from ..options import SimOptions
from ..result import Event, Status, html_table, name_position, pandas_module


@dataclass(frozen=True)
class EnsembleResult:
    """Final states of an ensemble; row i of every array is trajectory i."""

    variables: tuple[str, ...]
    parameters: tuple[str, ...]
    automata: tuple[str, ...]
    initial: np.ndarray  # (N, variables)
    params: np.ndarray  # (N, parameters)
    time: np.ndarray  # (N,) final time
    final: np.ndarray  # (N, variables) final state
    modes: tuple[tuple[str, ...], ...]  # final mode of each automaton
    status: tuple[Status, ...]
    messages: tuple[str, ...]
    events: tuple[tuple[Event, ...], ...]
    initial_modes: tuple[str, ...]
    # per trajectory, the instants floating point could not decide (Run.uncertain)
    uncertain: tuple[tuple[tuple[float, str], ...], ...] = ()

    def __len__(self) -> int:
        return len(self.status)

    @property
    def ok(self) -> np.ndarray:
        return np.array([s.ok for s in self.status], dtype=bool)

    def mode_sequence(self, i: int, automaton: str) -> tuple[str, ...]:
        """The modes ``automaton`` visited in trajectory ``i``, in order; a KeyError lists the automata."""
        k = name_position(automaton, self.automata, "automaton")
        jumps = [e for e in self.events[i] if e.automaton == automaton]
        # (where it started: the mode its first jump leaves, else the one it ends in: with several
        # initial modes, runs start in different ones)
        return (jumps[0].source if jumps else self.modes[i][k], *(e.target for e in jumps))

    def to_pandas(self):
        """One row per trajectory: its initial values (``x0``), parameters, final time, final
        values, final modes, status and number of jumps (needs pandas: the ``notebook`` extra)."""
        pd = pandas_module()
        columns: dict = {}
        for j, name in enumerate(self.variables):
            columns[f"{name}0"] = self.initial[:, j]
        for j, name in enumerate(self.parameters):
            columns[name] = self.params[:, j]
        columns["time"] = self.time
        for j, name in enumerate(self.variables):
            columns[name] = self.final[:, j]
        for j, automaton in enumerate(self.automata):
            columns[automaton] = pd.Categorical([m[j] for m in self.modes])
        columns["status"] = pd.Categorical([s.value for s in self.status])
        columns["jumps"] = [len(e) for e in self.events]
        return pd.DataFrame(columns)

    def _repr_html_(self) -> str:
        """The ensemble's summary for Jupyter: runs by status, and the final values' range."""
        counts: dict[str, int] = {}
        for s in self.status:
            counts[s.value] = counts.get(s.value, 0) + 1
        rows: list[tuple[str, ...]] = [(f"runs {status}", str(n), "", "") for status, n in counts.items()]
        for j, name in enumerate(self.variables):
            col = self.final[:, j]
            rows.append((f"final {name}", f"{np.nanmin(col):.6g}", f"{np.nanmedian(col):.6g}", f"{np.nanmax(col):.6g}"))
        return html_table(("", "min / count", "median", "max"), rows, caption=f"ensemble of {len(self)} runs")

    def values(self, name: str) -> np.ndarray:
        """The final values of variable ``name``, one per trajectory; a KeyError lists the variables."""
        return self.final[:, name_position(name, self.variables, "variable")]


def per_run(
    sim, initial: np.ndarray, params: np.ndarray, options: SimOptions, until: float, progress=None, starts: tuple = ()
) -> EnsembleResult:
    """The fallback for methods other than DOP853 (and may-jump policies other than earliest):
    the single-run simulator on each trajectory (``progress``, when given, is told the runs done
    so far). Each run's seed of the random may policy comes from ``options.seed`` and its start,
    so a run draws the same instants however the ensemble is cut into processes."""
    var_names = [v.name for v in sim.system.variables]
    param_names = sim.codegen.param_names
    opts = replace(options, dt=0.0)
    runs = []
    for i in range(len(initial)):
        if options.may == "random" or options.random_inputs:
            opts = replace(opts, seed=_run_seed(options.seed, initial[i], params[i]))
        if starts:  # the combination of initial modes drawn with this start (sample_starts)
            opts = replace(opts, start_modes=starts[i])
        runs.append(
            sim.run(dict(zip(var_names, initial[i].tolist())), dict(zip(param_names, params[i].tolist())), opts, until=until)
        )
        if progress is not None:
            progress(i + 1)
    return EnsembleResult(
        variables=tuple(var_names),
        parameters=tuple(param_names),
        automata=sim.automata,
        initial=initial,
        params=params,
        time=np.array([r.time for r in runs]),
        final=np.array([[r.values[v] for v in var_names] for r in runs]).reshape(len(runs), len(var_names)),
        modes=tuple(tuple(r.modes[a] for a in sim.automata) for r in runs),
        status=tuple(r.status for r in runs),
        messages=tuple(r.message for r in runs),
        events=tuple(r.events for r in runs),
        initial_modes=tuple(sim.mode_names[a][m] for a, m in enumerate(sim.initial_modes)),
        uncertain=tuple(r.uncertain for r in runs),
    )


def _run_seed(seed: int, initial: np.ndarray, params: np.ndarray) -> int:
    digest = hashlib.blake2b(
        np.asarray(initial, dtype=float).tobytes() + np.asarray(params, dtype=float).tobytes(), digest_size=8
    )
    return (seed * 1_000_003 + int.from_bytes(digest.digest(), "little")) % (2**63)


def concatenate(parts: list[EnsembleResult]) -> EnsembleResult:
    first = parts[0]
    return EnsembleResult(
        variables=first.variables,
        parameters=first.parameters,
        automata=first.automata,
        initial=np.concatenate([r.initial for r in parts]),
        params=np.concatenate([r.params for r in parts]),
        time=np.concatenate([r.time for r in parts]),
        final=np.concatenate([r.final for r in parts]),
        modes=sum((r.modes for r in parts), ()),
        status=sum((r.status for r in parts), ()),
        messages=sum((r.messages for r in parts), ()),
        events=sum((r.events for r in parts), ()),
        initial_modes=first.initial_modes,
        uncertain=sum((r.uncertain for r in parts), ()),
    )


def sample_initial(system, n: int, seed: int | None) -> tuple[np.ndarray, np.ndarray]:
    """``sample_starts`` without the modes: the runs then start where the simulator's rule puts
    them (Simulator.start_modes)."""
    initial, params, _ = sample_starts(system, n, seed)
    return initial, params


def sample_starts(system, n: int, seed: int | None) -> tuple[np.ndarray, np.ndarray, tuple[tuple[str, ...], ...]]:
    """N initial states and parameter values drawn uniformly from the declared ranges (``in [a, b]``);
    a variable or parameter without a range keeps its nominal value. Variables are drawn first,
    in declaration order, then parameters. With several combinations of initial modes, each
    draw also draws its combination (uniformly; the third value, one per run, else ``()``), so
    that every alternative of the initial set is sampled. With ``initial COND`` conditions, or
    several combinations, the draws that satisfy the combination's conditions (their mode tests
    decided in it, ir/initial.py) and invariants are kept (uniform on each combination's initial
    set), drawing again until there are N."""
    rng = np.random.default_rng(seed)
    vectors = ModeGraph(system).initial_vectors()
    if not system.initial_conditions and len(vectors) == 1:
        initial, params = _draw(system, n, rng)
        return initial, params, ()
    consts = {name: c.value.value for name, c in system.constants.items()}
    # each combination's states are drawn from the boxes cut by its conditions' bounds (an outer
    # box: a set that is a point in one variable, x == 0, is drawn there, not missed)
    boxes = [start_box(conditions_in(system, v.names), consts) for v in vectors]
    kept: list[tuple[np.ndarray, np.ndarray, list[int]]] = []
    drawn = 0
    while sum(len(k[2]) for k in kept) < n:
        if drawn > 1000 * n + 10_000:
            raise OptionError(
                f"the initial conditions keep fewer than 1 in 1000 of the states drawn from the boxes ({drawn} drawn): "
                "narrow the boxes of the variables"
            )
        combos = rng.integers(0, len(vectors), n) if len(vectors) > 1 else np.zeros(n, dtype=int)
        initial, params = _draw(system, n, rng)
        keep = np.ones(n, dtype=bool)
        for k, box in enumerate(boxes):
            rows = combos == k
            if box is None:
                keep[rows] = False
            elif box and rows.any():
                _redraw(system, initial, params, rows, box, rng)
        drawn += n
        keep &= _satisfying(system, initial, params, [vectors[k].names for k in combos])
        kept.append((initial[keep], params[keep], [int(k) for k in combos[keep]]))
    chosen = [k for part in kept for k in part[2]][:n]
    modes = tuple(tuple(vectors[k].names.values()) for k in chosen) if len(vectors) > 1 else ()
    return np.concatenate([k[0] for k in kept])[:n], np.concatenate([k[1] for k in kept])[:n], modes


def _satisfying(system, initial: np.ndarray, params: np.ndarray, modes: list[dict[str, str]]) -> np.ndarray:
    """Per draw, whether its combination's initial conditions and invariants hold there."""
    consts = {n: c.value.value for n, c in system.constants.items()}
    names = [p for p in system.parameters]
    found: dict[tuple[str, ...], list] = {}
    keep = np.ones(len(initial), dtype=bool)
    for i in range(len(initial)):
        key = tuple(modes[i].values())
        if key not in found:
            invariants = [system.inline(c.expr) for a in system.automata for c in a.mode(modes[i][a.name]).invariants]
            found[key] = list(conditions_in(system, modes[i])) + invariants
        variables = {v.name: float(initial[i, v.index]) for v in system.variables}
        values = {p: float(params[i, j]) for j, p in enumerate(names)}
        try:
            keep[i] = all(evaluate(c, variables=variables, params=values, consts=consts, modes=modes[i]) for c in found[key])
        except EvaluationError:
            keep[i] = False
    return keep


def _redraw(system, initial: np.ndarray, params: np.ndarray, rows: np.ndarray, box, rng: np.random.Generator) -> None:
    """The ``rows`` drawn again within the declared ranges cut by ``box`` (a name -> (low, high));
    a cut that leaves nothing keeps the draw (the conditions reject it)."""
    count = int(rows.sum())
    ranged = [(v.name, v.initial_set, initial, v.index) for v in system.variables]
    ranged += [(p.name, p.range, params, j) for j, p in enumerate(system.parameters.values())]
    for name, declared, table, column in ranged:
        if name not in box or declared is None:
            continue
        low, high = max(declared.low.value, box[name][0]), min(declared.high.value, box[name][1])
        if low <= high:
            table[rows, column] = rng.uniform(low, high, count)


def _draw(system, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    variables = system.variables
    initial = np.empty((n, len(variables)))
    for v in variables:
        if v.initial_set is None:
            initial[:, v.index] = v.nominal.value
        else:
            initial[:, v.index] = rng.uniform(v.initial_set.low.value, v.initial_set.high.value, n)
    params = np.empty((n, len(system.parameters)))
    for j, p in enumerate(system.parameters.values()):
        if p.range is None:
            params[:, j] = p.nominal.value
        else:
            params[:, j] = rng.uniform(p.range.low.value, p.range.high.value, n)
    return initial, params
