"""The public face of a compiled spec: ``load`` a file, then ``simulate`` it."""

from __future__ import annotations

import contextlib
import gc
import os
from collections.abc import Mapping
from pathlib import Path

from .errors import OptionError
from .frontend.compiler import compile_loaded
from .frontend.loader import load_files
from .ir import nodes as ir
from .sim import result as _result
from .sim.engine import Simulator
from .sim.options import SimOptions
from .sim.result import Run

DEFAULT_UNTIL = 100.0
MAX_SAMPLES = 10_000_000


class Model:
    """A checked, compiled hybrid system. Build it with ``load`` or ``loads``."""

    def __init__(self, system: ir.System):
        self.system = system
        self._simulator: Simulator | None = None

    # ------------------------------------------------------------ what the spec declares

    @property
    def name(self) -> str:
        return self.system.name

    @property
    def scenarios(self) -> list[str]:
        return list(self.system.scenarios)

    @property
    def variables(self) -> list[str]:
        return [v.name for v in self.system.variables]

    @property
    def parameters(self) -> list[str]:
        return list(self.system.parameters)

    @property
    def automata(self) -> dict[str, list[str]]:
        """Each automaton's modes, in declaration order."""
        return {a.name: list(a.mode_names) for a in self.system.automata}

    @property
    def horizon(self) -> float | None:
        return self.system.horizon.value if self.system.horizon else None

    def default_until(self) -> float:
        return self.horizon if self.horizon is not None else DEFAULT_UNTIL

    def nominal(self, scenario: str | None = None) -> tuple[dict[str, float], dict[str, float]]:
        """The initial values and parameter values of a run: nominal ones, then the scenario's."""
        initial = {v.name: v.nominal.value for v in self.system.variables}
        params = {p.name: p.nominal.value for p in self.system.parameters.values()}
        if scenario is not None:
            if scenario not in self.system.scenarios:
                known = ", ".join(self.system.scenarios) or "none"
                raise OptionError(f"unknown scenario {scenario!r} (scenarios: {known})")
            for name, value in self.system.scenarios[scenario].values.items():
                (params if name in params else initial)[name] = value.value
        return initial, params

    # ------------------------------------------------------------ simulation

    def _with_signals(self, option_values: dict) -> dict:
        """``inputs={"w": "high", "u": "sin(time)", ...}`` as SimOptions' signals (frontend/signals.py)."""
        if "inputs" not in option_values or isinstance(option_values["inputs"], tuple):
            return option_values
        from .frontend.signals import signals

        try:
            fixed, random = signals(self.system, option_values["inputs"])
        except KeyError as exc:
            raise OptionError(str(exc.args[0])) from None
        except ValueError as exc:
            raise OptionError(str(exc)) from None
        return {**option_values, "inputs": fixed, "random_inputs": random}

    def simulate(
        self,
        *,
        scenario: str | None = None,
        until: float | None = None,
        params: Mapping[str, float] | None = None,
        set: Mapping[str, float] | None = None,  # noqa: A002 - the CLI's --set
        options: SimOptions | None = None,
        **option_values,
    ) -> Run:
        """Simulate one run from the nominal values (or a scenario's), with overrides.

        ``params`` and ``set`` override parameter and initial values; remaining keywords are
        ``SimOptions`` fields (``rtol``, ``atol``, ``method``, ``dt``, ``max_jumps_per_instant``).
        """
        if options is None:
            options = SimOptions(until=until, **self._with_signals(option_values))
        elif until is not None or option_values:
            raise TypeError("give either options=SimOptions(...) or option keywords, not both")
        initial, param_values = self.nominal(scenario)
        for name, value in (params or {}).items():
            if name not in param_values:
                raise OptionError(f"unknown parameter {name!r} (parameters: {', '.join(param_values) or 'none'})")
            param_values[name] = float(value)
        for name, value in (set or {}).items():
            if name not in initial:
                raise OptionError(f"unknown variable {name!r} (variables: {', '.join(initial) or 'none'})")
            initial[name] = float(value)
        end = options.until if options.until is not None else self.default_until()
        if options.dt and end / options.dt > MAX_SAMPLES:
            raise OptionError(
                f"a sample interval of {options.dt:g} gives more than {MAX_SAMPLES:.0e} samples up to t = {end:g}; "
                f"choose a larger --dt"
            )
        if self._simulator is None:
            self._simulator = Simulator(self.system)
        return self._simulator.run(initial, param_values, options, until=end, scenario=scenario)

    def sample(
        self,
        n: int,
        *,
        seed: int | None = 0,
        jobs: int = 1,
        dask=None,
        until: float | None = None,
        options: SimOptions | None = None,
        **option_values,
    ):
        """Simulate ``n`` runs from initial states and parameter values drawn uniformly from the
        declared sets (``in [a, b]`` of var and param; the rest keep their nominal values).

        All runs advance in lockstep (vectorized DOP853, exact event location per run);
        ``jobs`` > 1 splits them over that many processes, ``dask`` over a Dask cluster (see
        ``simulate_many``). Returns an ``EnsembleResult``.
        """
        from .sim.ensemble.lockstep import sample_starts

        if not isinstance(n, int) or n < 1:
            raise OptionError(f"the number of runs must be a whole number >= 1, not {n!r}")
        initial, params, modes = sample_starts(self.system, n, seed)
        return self.simulate_many(
            initial, params, jobs=jobs, dask=dask, until=until, options=options, starts=modes, **option_values
        )

    def simulate_many(
        self,
        initial,
        params=None,
        *,
        jobs: int = 1,
        dask=None,
        until: float | None = None,
        options: SimOptions | None = None,
        progress=None,
        starts=(),
        **option_values,
    ):
        """Simulate one run per row of ``initial`` (values of ``variables``, in that order) with
        the parameter values of the same row of ``params`` (``parameters`` order; default: nominal).
        ``progress``, when given, is called with the number of runs done so far. ``starts``,
        when given, is per row the combination of initial modes the run starts in (one mode name
        per automaton; default: the simulator's rule, ``SimOptions.start_modes``).

        The runs are split into contiguous chunks of at least ``MIN_RUNS_PER_CHUNK`` runs
        (``sim/ensemble/lockstep.py``; smaller ensembles run in this process), over ``jobs``
        local processes (at most one per core) or over the workers of a Dask cluster: ``dask`` is
        ``"local"`` (a LocalCluster on this machine, closed at the end), a scheduler's address
        (``"tcp://host:8786"``) or a ``distributed.Client``. The runs are the same either way."""
        import numpy as np

        from .parallel import executor
        from .sim.ensemble.lockstep import simulate_parallel

        if options is None:
            options = SimOptions(until=until, **self._with_signals(option_values))
        elif until is not None or option_values:
            raise TypeError("give either options=SimOptions(...) or option keywords, not both")
        if not isinstance(jobs, int) or jobs < 1:
            raise OptionError(f"jobs must be a whole number >= 1, not {jobs!r}")
        initial = np.atleast_2d(np.asarray(initial, dtype=float))
        if initial.shape[1] != len(self.system.variables):
            raise OptionError(f"each initial state needs {len(self.system.variables)} values ({', '.join(self.variables)})")
        if params is None:
            nominal = [p.nominal.value for p in self.system.parameters.values()]
            params = np.tile(np.array(nominal, dtype=float), (len(initial), 1))
        params = np.asarray(params, dtype=float).reshape(len(initial), len(self.system.parameters))
        end = options.until if options.until is not None else self.default_until()
        if self._simulator is None:
            self._simulator = Simulator(self.system)
        local = min(jobs, os.cpu_count() or 1)  # (more processes than cores only add their start-up)
        with executor(jobs=local if dask is None else jobs, dask=dask) as workers:
            return simulate_parallel(self._simulator, initial, params, options, end, workers, progress, tuple(starts))

    # ------------------------------------------------------------ checking

    def export(self, to: str, **options):
        """The model in another tool's format, as ``hybridlang export`` writes it: ``to`` is
        ``spaceex``, ``flowstar`` or ``drh``; keywords are ``ExportOptions`` fields (``step``,
        ``order``, ``max_jumps``, ``bound``, ``properties``). Returns an ``Exported`` (``model``
        text, SpaceEx's ``config`` text, ``warnings``); what the format cannot hold is a located
        ``SpecError`` (docs/formats.md, "Export to other tools")."""
        from .output.export import ExportOptions
        from .output.export import export as export_system

        if "properties" in options:
            options["properties"] = tuple(options["properties"])
        return export_system(self.system, to, ExportOptions(**options))

    def check(self, *, properties: list[str] | None = None, options=None, **option_values):
        """Decide the spec's properties (or the named ones): a list of ``PropertyResult``.

        Keywords are ``CheckOptions`` fields (``method``, ``seed``, ``jobs``, ``timeout``, ...);
        ``dask="local"``, a scheduler's address or a ``distributed.Client`` analyses reach's
        initial-set boxes on a Dask cluster instead of ``jobs`` local processes.
        """
        from .check.options import CheckOptions
        from .check.orchestrate import check_model

        if options is None:
            options = CheckOptions(**option_values)
        elif option_values:
            raise TypeError("give either options=CheckOptions(...) or option keywords, not both")
        return check_model(self, properties=properties, options=options)

    # ------------------------------------------------------------ pictures

    def graph(self, path: str | os.PathLike[str] | None = None) -> str:
        """The automata as a Graphviz DOT digraph (its text); with ``path``, also drawn there in
        the format its extension names (.svg, .png, .pdf need Graphviz's ``dot``; .dot the text)."""
        from .output.graph import dot_text, write_graph

        if path is not None:
            write_graph(path, self.system)
        return dot_text(self.system)


def _draw_runs(runs, path, title):
    from .output.plot import draw_runs

    return draw_runs(runs, path, title)


_result.DRAWING.draw = _draw_runs  # Run.plot: the figures live in output/, above the simulator


@contextlib.contextmanager
def _collector_paused():
    """The front end allocates many small objects and frees none of them until it is done: the
    cyclic garbage collector's full passes over them made loading superlinear in the spec's
    size (10,000 modes: 1.6x the time per mode of 1,000). It is paused while a spec loads."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def load(path: str | os.PathLike[str], *, allow_imports_outside: bool = False) -> Model:
    """Parse, check and compile a spec file (and its imports); raises ``SpecError``."""
    with _collector_paused():
        return Model(compile_loaded(load_files(path, allow_outside=allow_imports_outside)))


def loads(text: str, *, name: str = "<string>", folder: str | os.PathLike[str] | None = None) -> Model:
    """Like ``load`` for spec text; its imports are resolved from ``folder`` (default: the current one)."""
    base = Path(folder) if folder is not None else Path.cwd()
    anchor = base / "<string>.ha"
    with _collector_paused():
        return Model(compile_loaded(load_files(anchor, text=text, display=name)))
