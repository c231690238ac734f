"""The command line: ``hybridlang simulate FILE ...``.

Each subcommand is ``run_<name>(args, stdout, stderr) -> int`` so tests can call it with
StringIO. Exit status: 0 success, 1 a run-time failure of a run, 2 a spec or usage error,
70 an internal error (a bug in hybridlang), 130 interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import math
import os
import signal
import sys
import threading
import time
import traceback
from typing import NoReturn, TextIO

from . import __version__
from .atomic import OutputError, atomic_write_text
from .check.options import METHODS as CHECK_METHODS
from .errors import InternalError, OptionError, SpecError
from .output.runs import check_output_path, format_run, write_runs
from .parallel import INSTALL_HINT, ClusterError
from .sim.options import MAY_POLICIES, METHODS, SimOptions

EXIT_OK, EXIT_FAILURE, EXIT_USAGE, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 70, 130
EXIT_CLUSTER = 75  # the Dask cluster could not be reached or lost a worker (sysexits' EX_TEMPFAIL: try again)


class UsageError(Exception):
    """A command-line mistake: printed as one line, exit status 2."""


def _assignment(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    try:
        number = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{value.strip()!r} is not a number (in {text!r})") from None
    if not math.isfinite(number):
        raise argparse.ArgumentTypeError(f"{value.strip()!r} is not a finite number (in {text!r})")
    return name, number


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError("must be at least 1")
    return value


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (the usage is one --help away)."""

    def error(self, message: str) -> NoReturn:
        usage = self.format_usage() if self.prog == "hybridlang" else ""
        self.exit(EXIT_USAGE, f"{usage}{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="hybridlang", description="Hybrid automata: simulate and check .ha specs.")
    parser.add_argument("--version", action="version", version=f"hybridlang {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    sim = sub.add_parser("simulate", help="simulate a spec: jumps located exactly, final state, plots, traces")
    sim.add_argument("file", help="the .ha spec")
    sim.add_argument("--until", type=_float, help="end time (default: the spec's horizon, else 100)")
    sim.add_argument("--rtol", type=_float, default=1e-9, help="relative tolerance (default 1e-9)")
    sim.add_argument("--atol", type=_float, default=1e-12, help="absolute tolerance (default 1e-12)")
    sim.add_argument("--method", choices=METHODS, default="DOP853", help="integration method (default DOP853)")
    sim.add_argument("--dt", type=_float, help="sample interval of the output (default: end time / 1000)")
    sim.add_argument("--scenario", action="append", default=[], metavar="NAME", help="simulate this scenario (repeatable)")
    sim.add_argument("--all-scenarios", action="store_true", help="simulate every scenario of the spec")
    sim.add_argument(
        "--param", action="append", default=[], type=_assignment, metavar="NAME=VALUE", help="override a parameter (repeatable)"
    )
    sim.add_argument(
        "--set", action="append", default=[], type=_assignment, metavar="VAR=VALUE", help="override an initial value (repeatable)"
    )
    sim.add_argument(
        "--input",
        action="append",
        default=[],
        type=_signal_assignment,
        metavar="NAME=SIGNAL",
        help="the signal of an input: low, mid (default), high, or an expression of time (repeatable)",
    )
    sim.add_argument("--plot", metavar="FILE", help="draw the runs (.png, .pdf or .svg)")
    sim.add_argument(
        "--plot-vars",
        metavar="NAMES",
        help="draw these variables or lets against time (comma-separated, e.g. x,v), instead of the default layout",
    )
    sim.add_argument("--out", metavar="FILE", help="write the runs (.json or .csv)")
    sim.add_argument(
        "--max-jumps-per-instant",
        type=_positive_int,
        default=1000,
        metavar="N",
        help="more jumps than this at one instant is Zeno behaviour (default 1000)",
    )
    sim.add_argument("--allow-imports-outside", action="store_true", help="let imports leave the folder of the spec")
    sim.add_argument("--quiet", "-q", action="store_true", help="print only failures")
    sim.add_argument(
        "--robustness",
        action="store_true",
        help="print each property's robustness on each run (temporal formulas at t = 0; docs/language.md)",
    )
    sim.add_argument("--replay", metavar="F.json", help="re-simulate a counterexample file and say whether it is reproduced")
    sim.add_argument(
        "--sample",
        type=_positive_int,
        metavar="N",
        help="simulate N runs drawn from the declared sets (var/param 'in [a, b]'); summary, final states to --out",
    )
    sim.add_argument(
        "--may",
        choices=MAY_POLICIES,
        default="earliest",
        help="when a may-jump is taken in the window where its guard holds: at its first instant (default), "
        "its last, or one drawn at random (--seed)",
    )
    sim.add_argument("--seed", type=int, default=0, help="seed of --sample and of --may random (default 0)")
    sim.add_argument("--jobs", type=_positive_int, default=1, metavar="N", help="worker processes for --sample (default 1)")
    sim.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="run --sample's chunks on a Dask cluster: 'local' (a LocalCluster here) or a scheduler (tcp://host:8786)",
    )
    chk = sub.add_parser("check", help="decide the spec's properties: proved / violated / witnessed / unreachable / unknown")
    chk.add_argument("file", help="the .ha spec")
    chk.add_argument("--property", action="append", default=[], metavar="NAME", help="check only this property (repeatable)")
    chk.add_argument(
        "--method", choices=CHECK_METHODS, default="auto", help="auto (default): falsify, then induction, bmc, reach"
    )
    chk.add_argument("--json", metavar="FILE", help="write the verdicts as JSON")
    chk.add_argument("--cex-dir", metavar="DIR", help="write each counterexample or witness as DIR/PROPERTY.json")
    chk.add_argument(
        "--plot",
        metavar="FILE",
        help="draw the reach sets the check computed, with a few simulated runs (.png, .pdf, .svg)",
    )
    chk.add_argument(
        "--flowpipe",
        metavar="FILE",
        help="write the enclosures of the reachable states the check computed (.json; docs/formats.md)",
    )
    chk.add_argument(
        "--flowpipe-models",
        action="store_true",
        help="with --flowpipe: write each segment's Taylor models too (as functions of the initial values and time)",
    )
    chk.add_argument(
        "--jobs",
        type=_positive_int,
        default=1,
        metavar="N",
        help="worker processes for the initial-set boxes (the set starts as N boxes)",
    )
    chk.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="analyse the initial-set boxes on a Dask cluster: 'local' (a LocalCluster here) or a scheduler "
        "(tcp://host:8786); the set starts as one box per worker thread",
    )
    chk.add_argument("--seed", type=int, default=0, help="seed of the falsification search (default 0)")
    chk.add_argument("--timeout", type=_float, metavar="S", help="seconds per property for each method")
    chk.add_argument(
        "--total-timeout",
        type=_float,
        metavar="S",
        help="seconds for the whole check: then the verdicts so far are reported, the rest unknown",
    )
    chk.add_argument(
        "--falsify-runs", type=int, default=200, metavar="N", help="simulation budget of falsification (default 200)"
    )
    chk.add_argument("--bmc-jumps", type=int, default=12, metavar="K", help="jump bound of bounded model checking (default 12)")
    chk.add_argument(
        "--order",
        type=int,
        default=None,
        help="Taylor model order of reachability, in the uncertain values and in time alike (default: 6 for up "
        "to 2 uncertain values, 5 for 3 to 5, from 6 on 3 in the values and 6 in time)",
    )
    chk.add_argument(
        "--space-order",
        type=int,
        default=None,
        metavar="Q",
        help="the Taylor models' degree in the uncertain values (jointly), over --order's",
    )
    chk.add_argument(
        "--time-order", type=int, default=None, metavar="K", help="the Taylor models' degree in time, over --order's"
    )
    chk.add_argument("--step", type=_float, default=0.05, help="initial flowpipe step (default 0.05)")
    chk.add_argument(
        "--max-boxes", type=_positive_int, default=32, metavar="N", help="split the initial set into at most N boxes"
    )
    chk.add_argument("--allow-imports-outside", action="store_true", help="let imports leave the folder of the spec")
    chk.add_argument("--quiet", "-q", action="store_true", help="print only the table")
    gra = sub.add_parser("graph", help="draw the spec's automata (modes, flows, invariants, jumps) with Graphviz")
    gra.add_argument("file", help="the .ha spec")
    gra.add_argument(
        "-o", "--output", metavar="FILE", help="write the graph (.svg, .png, .pdf: drawn by Graphviz's dot; .dot: DOT text)"
    )
    gra.add_argument("--allow-imports-outside", action="store_true", help="let imports leave the folder of the spec")
    gra.add_argument("--quiet", "-q", action="store_true", help="do not say which file was written")
    imp = sub.add_parser("import", help="read a SpaceEx model (SX .xml and its .cfg) and write an equivalent .ha spec")
    imp.add_argument("file", help="the SpaceEx model (.xml)")
    imp.add_argument("--cfg", metavar="FILE", help="its configuration (.cfg): the system, initially, forbidden, time-horizon")
    for key, what in (
        ("system", "the component that is the system"),
        ("initially", 'the initial set, e.g. "x == 1 & 0 <= v <= 0.1 & loc(A) == l"'),
        ("forbidden", "the bad states (a property)"),
        ("time-horizon", "the horizon"),
    ):
        imp.add_argument(f"--{key}", metavar="TEXT", help=f"{what}, in place of the .cfg's (as SpaceEx's command line gives it)")
    imp.add_argument("-o", "--output", metavar="OUT.ha", help="write the spec (default: standard output)")
    imp.add_argument("--force", action="store_true", help="replace OUT.ha if it exists")
    imp.add_argument("--quiet", "-q", action="store_true", help="do not say which file was written")
    exp = sub.add_parser("export", help="write the model in another tool's format (SpaceEx, Flow*, dReach)")
    exp.add_argument("file", help="the .ha spec")
    exp.add_argument("--to", required=True, choices=("spaceex", "flowstar", "drh"), help="the format")
    exp.add_argument(
        "-o", "--output", required=True, metavar="OUT", help="the model file (.xml for spaceex, .model for flowstar, .drh)"
    )
    exp.add_argument("--cfg", metavar="FILE", help="SpaceEx's configuration (default: OUT with the suffix .cfg)")
    exp.add_argument("--property", action="append", default=[], metavar="NAME", help="export this property only (repeatable)")
    exp.add_argument("--step", type=_float, default=0.01, help="Flow*'s fixed step, SpaceEx's sampling time (default 0.01)")
    exp.add_argument("--order", type=_positive_int, default=4, help="Flow*'s Taylor model order (default 4)")
    exp.add_argument(
        "--max-jumps", type=_positive_int, default=20, metavar="N", help="Flow*'s max jumps, SpaceEx's iter-max (default 20)"
    )
    exp.add_argument(
        "--bound", type=_float, default=1000.0, metavar="B", help="dReach's bounds of every variable, [-B, B] (default 1000)"
    )
    exp.add_argument("--allow-imports-outside", action="store_true", help="let imports leave the folder of the spec")
    exp.add_argument("--quiet", "-q", action="store_true", help="do not say which files were written")
    lsp = sub.add_parser("lsp", help="a language server for editors, over standard input and output (needs the lsp extra)")
    lsp.add_argument(
        "--stdio", action="store_true", help="speak over standard input and output (the default; for editors that pass it)"
    )
    return parser


def _load(args: argparse.Namespace, stderr: TextIO | None = None):
    """The model of ``args.file`` (the ``hybridlang.api`` facade, imported only when needed);
    the compiler's warnings (units that do not agree) go to ``stderr``."""
    from .api import load

    model = load(args.file, allow_imports_outside=args.allow_imports_outside)
    if stderr is not None:
        for warning in model.system.warnings:
            print(warning.render(), file=stderr)
    return model


def _signal_assignment(text: str) -> tuple[str, str]:
    name, eq, value = text.partition("=")
    if not eq or not name.strip() or not value.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=SIGNAL, got {text!r}")
    return name.strip(), value


def _input_signals(model, args: argparse.Namespace) -> tuple:
    """``--input NAME=SIGNAL`` compiled against the spec (frontend/signals.py): the fixed
    signals and the random ones (``random(DT)``)."""
    from .frontend.signals import signals

    out: tuple = ((), ())
    for name, text in args.input:
        try:
            fixed, random = signals(model.system, {name: text})
        except KeyError as exc:
            raise UsageError(str(exc.args[0])) from None
        except ValueError as exc:
            raise UsageError(f"--input {name}: {exc}") from None
        out = (out[0] + fixed, out[1] + random)
    return out


def _sim_options(args: argparse.Namespace) -> SimOptions:
    """The simulator's options given on the command line."""
    return SimOptions(
        until=args.until,
        rtol=args.rtol,
        atol=args.atol,
        method=args.method,
        dt=args.dt,
        max_jumps_per_instant=args.max_jumps_per_instant,
        may=args.may,
        seed=args.seed,
    )


def _say_written(args: argparse.Namespace, written: list[str], stdout: TextIO) -> None:
    """The files written, one line each (not with --quiet)."""
    if not args.quiet:
        for path in written:
            print(f"wrote {path}", file=stdout)


def run_check(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    from .check.falsify.cexfile import write_counterexample
    from .check.options import CheckOptions
    from .check.orchestrate import check_model, select
    from .check.report import exit_status, format_table, results_to_json
    from .check.state import Progress
    from .output.progress import CheckDisplay, live, wanted

    if args.json:
        check_output_path(args.json, [args.file], suffixes=(".json",), option="--json")
    if args.flowpipe:
        check_output_path(args.flowpipe, [args.file], suffixes=(".json",), option="--flowpipe")
    elif args.flowpipe_models:
        raise UsageError("--flowpipe-models needs --flowpipe FILE (the models are written into that file)")
    if args.plot:
        check_output_path(args.plot, [args.file], suffixes=(".png", ".pdf", ".svg"), option="--plot")
    if args.cex_dir:
        _check_cex_dir(args.cex_dir)
    _check_dask(args)
    model = _load(args, stderr)
    options = CheckOptions(
        method=args.method,
        seed=args.seed,
        jobs=args.jobs,
        dask=args.dask,
        timeout=args.timeout,
        falsify_runs=args.falsify_runs,
        bmc_jumps=args.bmc_jumps,
        order=args.order,
        space_order=args.space_order,
        time_order=args.time_order,
        step=args.step,
        max_boxes=args.max_boxes,
        flowpipe=bool(args.flowpipe or args.plot),
        flowpipe_models=args.flowpipe_models,
    )
    if args.total_timeout is not None and not (math.isfinite(args.total_timeout) and args.total_timeout > 0):
        raise UsageError("--total-timeout must be a positive number of seconds")
    try:
        select(model, args.property or None)
    except KeyError as exc:
        raise UsageError(str(exc.args[0])) from None
    decided: dict = {}
    progress = Progress()
    shown: contextlib.AbstractContextManager = contextlib.nullcontext()
    if wanted(stderr, args.quiet):
        names = [p.name for p in select(model, args.property or None)]
        shown = live(CheckDisplay(names, decided, progress), stderr)
    try:
        with shown, _time_limit(args.total_timeout):
            results = check_model(model, properties=args.property or None, options=options, decided=decided, progress=progress)
    except KeyboardInterrupt:
        # Ctrl-C: the verdicts reached so far, the rest unknown; no output file is written
        print(
            format_table(so_far(model, args.property or None, decided, args.method, "interrupted (Ctrl-C)", progress)),
            file=stdout,
        )
        print("hybridlang: interrupted; the verdicts above are those reached so far, no files were written", file=stderr)
        return EXIT_INTERRUPTED
    except _TotalTimeout:
        results = so_far(
            model,
            args.property or None,
            decided,
            args.method,
            f"the total time limit of {args.total_timeout:g} s (--total-timeout) was reached first",
            progress,
        )
        # the enclosures computed so far, up to the time they hold every run (whole or not at all)
        results.flowpipe = progress.pipe.flowpipe() if progress.pipe is not None else None
        if args.flowpipe and results.flowpipe is None and not args.quiet:
            print(f"hybridlang: no flowpipe written to {args.flowpipe}: no time was covered when the check stopped", file=stderr)
    except ClusterError as exc:
        print(
            format_table(so_far(model, args.property or None, decided, args.method, f"the Dask cluster failed: {exc}", progress)),
            file=stdout,
        )
        raise
    except Exception as exc:
        import z3

        if not isinstance(exc, z3.Z3Exception):
            print(
                format_table(so_far(model, args.property or None, decided, args.method, "the checker failed", progress)),
                file=stdout,
            )
            raise
        # z3 itself gave up (out of memory, a resource limit): not a verdict, and not our bug
        results = so_far(model, args.property or None, decided, args.method, f"z3 failed: {exc}", progress)
    cex_paths: dict[str, str] = {}
    if args.cex_dir:
        if any(r.counterexample is not None for r in results):
            try:
                os.makedirs(args.cex_dir, exist_ok=True)
            except OSError as exc:
                raise OutputError(f"cannot create --cex-dir {args.cex_dir}: {exc.strerror or exc}") from None
        for r in results:
            if r.counterexample is not None:
                path = os.path.join(args.cex_dir, f"{r.name}.json")
                write_counterexample(path, r.counterexample, args.file)
                cex_paths[r.name] = path
    if args.json:
        atomic_write_text(args.json, results_to_json(results, cex_paths))
    pipe = getattr(results, "flowpipe", None)
    if args.flowpipe and pipe is not None:
        from .check.flowpipe import flowpipe_to_json

        atomic_write_text(args.flowpipe, flowpipe_to_json(pipe, args.file))
    if args.plot and pipe is not None:
        from .output.reachplot import plot_flowpipe

        covers = "" if pipe.complete else f", covering t <= {pipe.covered:g} of {pipe.horizon:g}"
        plot_flowpipe(
            pipe.segments,
            _corner_runs(model),
            args.plot,
            variables=model.variables,
            title=f"{model.name} ({os.path.basename(args.file)}): reach sets{covers}",
        )
    print(format_table(results), file=stdout)
    if not args.quiet:
        for path in cex_paths.values():
            print(f"wrote {path} (replay: hybridlang simulate {args.file} --replay {path})", file=stdout)
        if args.json:
            print(f"wrote {args.json}", file=stdout)
        if args.flowpipe and pipe is not None:
            reach = "" if pipe.complete else f"; it covers only t <= {pipe.covered:g} of {pipe.horizon:g}"
            print(f"wrote {args.flowpipe} ({len(pipe.segments)} segments{reach})", file=stdout)
        if args.plot and pipe is not None:
            print(f"wrote {args.plot}", file=stdout)
    return exit_status(results)


class _TotalTimeout(BaseException):
    """Raised by the --total-timeout alarm (a BaseException, so no method's handler swallows it)."""


def _corner_runs(model, count: int = 8) -> list:
    """A few runs for a reach picture: from the corners of the declared sets (all low, all high),
    the nominal values, and points drawn with a fixed seed."""
    import numpy as np

    from .sim.ensemble.lockstep import sample_initial

    sets = {v.name: v.initial_set for v in model.system.variables if v.initial_set is not None}
    ranges = {p.name: p.range for p in model.system.parameters.values() if p.range is not None}
    runs = [model.simulate()]
    for end in ("low", "high"):
        start = {n: getattr(s, end).value for n, s in sets.items()}
        values = {n: getattr(r, end).value for n, r in ranges.items()}
        runs.append(model.simulate(set=start, params=values))
    initial, drawn = sample_initial(model.system, max(0, count - len(runs)), 0)
    for row, prow in zip(np.atleast_2d(initial), np.atleast_2d(drawn)):
        runs.append(
            model.simulate(set=dict(zip(model.variables, row.tolist())), params=dict(zip(model.parameters, prow.tolist())))
        )
    return runs


def _check_cex_dir(path: str) -> None:
    """Refuse, before any work, a --cex-dir that is a file or lies below one; a folder that does
    not exist yet is created when the first counterexample is written."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise UsageError(f"--cex-dir {path}: it is a file, not a folder")
    parent = os.path.abspath(path)
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent):
        raise UsageError(f"--cex-dir {path}: {parent} is a file, not a folder")


@contextlib.contextmanager
def _time_limit(seconds: float | None):
    """Raise _TotalTimeout after ``seconds`` of wall time (main thread, where signals arrive)."""
    if seconds is None or threading.current_thread() is not threading.main_thread():
        yield
        return

    def expire(signum, frame):
        raise _TotalTimeout()

    outer, _ = signal.getitimer(signal.ITIMER_REAL)  # a caller's own alarm, given back afterwards
    started = time.monotonic()
    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds if not outer else min(seconds, outer))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        if outer:
            signal.setitimer(signal.ITIMER_REAL, max(1e-3, outer - (time.monotonic() - started)))


def so_far(model, names: list[str] | None, decided: dict, method: str, reason: str, progress=None):
    """One result per selected property: its verdict if reached, else unknown with ``reason``,
    the seconds spent on it and what each method that gave up on it said (``progress``, a
    check.state.Progress)."""
    from .check.orchestrate import property_bound, select
    from .check.verdict import Bound, Method, PropertyResult, Verdict, Verdicts

    def unknown(p) -> PropertyResult:
        seconds = progress.seconds(p.name) if progress is not None else 0.0
        notes = progress.notes.get(p.name, []) if progress is not None else []
        why = reason + (f"; before that: {'; '.join(notes)}" if notes else "")
        return PropertyResult(p.name, p.kind, Verdict.UNKNOWN, Bound(property_bound(model, p)), Method(method), seconds, why)

    return Verdicts(decided.get(p.name) or unknown(p) for p in select(model, names))


def run_simulate(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    # every output is checked before any work, so a typo fails fast and nothing is half written
    if args.out:
        check_output_path(args.out, [args.file], suffixes=(".json", ".csv"), option="--out")
    if args.plot:
        check_output_path(args.plot, [args.file], suffixes=(".png", ".pdf", ".svg"), option="--plot")
    if args.all_scenarios and args.scenario:
        raise UsageError("give --scenario NAME or --all-scenarios, not both")
    if args.plot_vars is not None and not args.plot:
        raise UsageError("--plot-vars chooses what --plot draws: give --plot FILE too")
    if args.sample is not None:
        return _run_sample(args, stdout, stderr)
    if args.jobs != 1:
        raise UsageError("--jobs works with --sample N (a single run uses one process)")
    if args.dask is not None:
        raise UsageError("--dask works with --sample N (a single run uses one process)")
    replay = _prepare_replay(args) if args.replay else None
    model = _load(args, stderr)
    chosen = _plot_vars(model, args.plot_vars)
    if replay is not None:
        _replay_property(model, replay)
    fixed, random = _input_signals(model, args)
    options = dataclasses.replace(_sim_options(args), inputs=fixed, random_inputs=random)
    if replay is not None and replay.inputs:
        from .check.falsify.cexfile import replay_signals

        options = dataclasses.replace(options, inputs=replay_signals(replay))
    if replay is not None and replay.start_modes:
        options = dataclasses.replace(options, start_modes=replay.start_modes)
    scenarios: list[str | None]
    if args.all_scenarios:
        if not model.scenarios:
            raise UsageError(f"{args.file} declares no scenarios")
        scenarios = list(model.scenarios)
    else:
        scenarios = list(dict.fromkeys(args.scenario)) or [None]
    for name in scenarios:
        if name is not None and name not in model.scenarios:
            known = ", ".join(model.scenarios) or "none"
            raise UsageError(f"unknown scenario {name!r} (scenarios of {args.file}: {known})")
    runs = [model.simulate(scenario=name, params=dict(args.param), set=dict(args.set), options=options) for name in scenarios]
    written = []
    robustness = [_robustness(model.system, run) for run in runs] if args.robustness else None
    if args.out:
        write_runs(args.out, runs, robustness)
        written.append(args.out)
    if args.plot:
        from .output.plot import plot_runs

        title, mark = f"{model.name} ({os.path.basename(args.file)})", None
        if replay is not None:
            title, mark = _replay_picture(model, replay)
            runs = [dataclasses.replace(runs[0], scenario="counterexample" if replay.kind.value != "reachable" else "witness")]
        plot_runs(runs, args.plot, automata=model.automata, title=title, mark=mark, variables=chosen)
        written.append(args.plot)
    for k, run in enumerate(runs):
        if not args.quiet or not run.ok:
            print(format_run(run), file=stdout)
        if robustness is not None:
            print(_robustness_text(robustness[k], run), file=stdout)
    _say_written(args, written, stdout)
    for run in runs:
        label = f"scenario {run.scenario}: " if run.scenario else ""
        for warning in run.warnings:
            print(f"hybridlang: warning: {label}{warning}", file=stderr)
    failed = [r for r in runs if not r.ok]
    for run in failed:
        label = f"scenario {run.scenario}" if run.scenario else "run"
        print(f"hybridlang: {label} failed: {run.message}", file=stderr)
    if replay is not None:
        from .check.falsify.cexfile import check_replay

        reproduced, line = check_replay(model, replay, runs[0], options)
        print(line, file=stdout)
        return EXIT_OK if reproduced else EXIT_FAILURE
    return EXIT_FAILURE if failed else EXIT_OK


def _robustness(system, run) -> dict[str, dict[str, object]]:
    """Each property's robustness on ``run`` (its kind's quantitative semantics up to its bound,
    or the run's end; a temporal formula at t = 0): kind, value (None: none), holds, explanation."""
    from .check.falsify.stl import property_outcome

    out: dict[str, dict[str, object]] = {}
    for prop in system.properties:
        outcome = property_outcome(run, prop, system, float(run.time))
        value = float(outcome.robustness)
        known = value == value
        out[prop.name] = {
            "kind": prop.kind.value,
            "robustness": value if known else None,
            "holds": bool(outcome.holds) if known else None,
            "explanation": outcome.explanation or "",
        }
    return out


def _robustness_text(values: dict[str, dict[str, object]], run) -> str:
    """simulate --robustness: the table of ``_robustness`` for one run."""
    lines = ["  robustness" + (f" (scenario {run.scenario})" if run.scenario else "")]
    if not values:
        lines.append("    (the spec has no properties)")
    width = max((len(n) for n in values), default=0)
    for name, v in values.items():
        if v["robustness"] is None:
            lines.append(f"    {name:<{width}}  {v['kind']:<10}  no value: {v['explanation']}")
            continue
        verdict = "holds" if v["holds"] else "fails"
        lines.append(f"    {name:<{width}}  {v['kind']:<10}  {v['robustness']: .9g}  {verdict} on this run")
    return "\n".join(lines)


PLOTTED_SAMPLES = 50  # --sample --plot: the first runs, re-simulated with their trajectories (the envelope)


def _run_sample(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    """simulate --sample N: an ensemble from the declared sets, its summary, its final states."""
    import time

    from .output.ensembles import format_summary, write_ensemble
    from .output.progress import RunsDisplay, live, wanted
    from .sim.ensemble.lockstep import chunk_count, sample_starts

    clashing = [
        flag
        for flag, given in (("--scenario", args.scenario), ("--all-scenarios", args.all_scenarios), ("--replay", args.replay))
        if given
    ]
    if clashing:
        raise UsageError(f"--sample draws its own initial states; it cannot be combined with {', '.join(clashing)}")
    _check_dask(args)
    model = _load(args, stderr)
    chosen = _plot_vars(model, args.plot_vars)
    fixed, random = _input_signals(model, args)
    options = dataclasses.replace(_sim_options(args), inputs=fixed, random_inputs=random)
    initial, params, starts = sample_starts(model.system, args.sample, args.seed)
    for name, value in args.set:  # --set / --param fix a value in every run
        if name not in model.variables:
            raise UsageError(f"unknown variable {name!r} (variables: {', '.join(model.variables) or 'none'})")
        initial[:, model.variables.index(name)] = value
    for name, value in args.param:
        if name not in model.parameters:
            raise UsageError(f"unknown parameter {name!r} (parameters: {', '.join(model.parameters) or 'none'})")
        params[:, model.parameters.index(name)] = value
    done = [0]
    display: contextlib.AbstractContextManager = contextlib.nullcontext()
    if wanted(stderr, args.quiet):
        display = live(RunsDisplay(len(initial), lambda: done[0]), stderr)

    def note_done(n: int) -> None:
        done[0] = n

    with _cluster(args) as cluster:
        workers = cluster.workers if cluster is not None else min(args.jobs, os.cpu_count() or 1)
        start = time.perf_counter()  # (a cluster's start-up is not the ensemble's time)
        with display:
            result = model.simulate_many(
                initial,
                params,
                jobs=args.jobs,
                dask=None if cluster is None else cluster.client,
                options=options,
                progress=note_done,
                starts=starts,
            )
    seconds = time.perf_counter() - start
    parts = chunk_count(len(initial), workers)
    written = []
    if args.out:
        write_ensemble(args.out, result)
        written.append(args.out)
    if args.plot:
        from .output.plot import plot_ensemble

        shown = range(min(PLOTTED_SAMPLES, len(result)))
        runs = [
            dataclasses.replace(
                model.simulate(
                    set=dict(zip(result.variables, result.initial[i].tolist())),
                    params=dict(zip(result.parameters, result.params[i].tolist())),
                    options=options,
                ),
                scenario=f"run {i}",
            )
            for i in shown
        ]
        plot_ensemble(
            result,
            runs,
            args.plot,
            automata=model.automata,
            title=f"{model.name} ({os.path.basename(args.file)}): {len(result):,} sampled runs, seed {args.seed}",
            variables=chosen,
        )
        written.append(args.plot)
    failed = int((~result.ok).sum())
    if not args.quiet or failed:
        print(format_summary(result, seed=args.seed, jobs=parts, seconds=seconds, cluster=args.dask), file=stdout)
    _say_written(args, written, stdout)
    if failed:
        print(f"hybridlang: {failed} of {len(result)} sampled runs failed", file=stderr)
    return EXIT_FAILURE if failed else EXIT_OK


def _prepare_replay(args: argparse.Namespace):
    """--replay: read the counterexample; its initial values, parameters and end time become the run's."""
    from .check.falsify.cexfile import CounterexampleFileError, read_counterexample, replay_options

    clashing = [
        flag
        for flag, given in (
            ("--scenario", args.scenario),
            ("--all-scenarios", args.all_scenarios),
            ("--set", args.set),
            ("--param", args.param),
            ("--until", args.until is not None),
            ("--input", args.input),
        )
        if given
    ]
    if clashing:
        raise UsageError(f"--replay fixes the run; it cannot be combined with {', '.join(clashing)}")
    try:
        cex = read_counterexample(args.replay).counterexample
    except CounterexampleFileError as exc:
        raise UsageError(str(exc)) from None
    if cex.may != "earliest" and (args.may, args.seed) not in (("earliest", 0), (cex.may, cex.seed)):
        raise UsageError(
            f"--replay fixes the run, and its may-jump policy ({cex.may}, seed {cex.seed}); leave out --may and --seed"
        )
    args.set, args.param, args.until = list(cex.initial.items()), list(cex.params.items()), cex.until
    args.dt = replay_options(cex, SimOptions(dt=args.dt)).dt
    if cex.may != "earliest":
        args.may, args.seed = cex.may, cex.seed
    return cex


def _plot_vars(model, text: str | None) -> list[str] | None:
    """The names of --plot-vars (variables or numeric lets), checked against the spec."""
    if text is None:
        return None
    from .ir.nodes import Type

    known = list(model.variables) + [n for n, let in model.system.lets.items() if let.type is Type.REAL]
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise UsageError("--plot-vars needs at least one name")
    unknown = [n for n in names if n not in known]
    if unknown:
        raise UsageError(f"--plot-vars: no variable or let {unknown[0]!r} (variables and lets: {', '.join(known)})")
    return names


def _replay_picture(model, cex) -> tuple[str, tuple[float, str]]:
    """The title and the marked instant of a replayed counterexample's plot: the property, what
    happens to it and when."""
    kind = cex.kind.value
    what = {"always": "fails at", "eventually": "has not held by", "reachable": "is reached at"}[kind]
    at = f"t = {cex.time:.6g}"
    label = f"{cex.property} {what} {at}"
    title = f"{model.name}: property {cex.property} ({kind}) {what} {at}"
    if cex.evidence is not None:
        lo, hi = cex.evidence.time
        title += f" (shown by {cex.evidence.method.value} on [{lo:.6g}, {hi:.6g}])"
    return title, (float(cex.time), label)


def _replay_property(model, cex) -> None:
    from .check.falsify.cexfile import CounterexampleFileError, replay_property

    try:
        replay_property(model, cex)
    except CounterexampleFileError as exc:
        raise UsageError(str(exc)) from None


def run_graph(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    """``hybridlang graph FILE [-o F]``: the DOT text on standard output, or the drawing in F."""
    from .output.graph import dot_text, write_graph

    if args.output:
        check_output_path(args.output, [args.file], suffixes=(".svg", ".png", ".pdf", ".dot"), option="-o")
    model = _load(args, stderr)
    if not args.output:
        stdout.write(dot_text(model.system))
        return EXIT_OK
    write_graph(args.output, model.system)
    _say_written(args, [args.output], stdout)
    return EXIT_OK


def run_import(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    """``hybridlang import FILE.xml [--cfg F.cfg] [--initially TEXT ...] [-o OUT.ha]``: the spec
    text, written whole or not at all."""
    from .frontend.spaceex import import_spaceex

    inputs = [args.file] + ([args.cfg] if args.cfg else [])
    if args.output:
        check_output_path(args.output, inputs, suffixes=(".ha",), option="-o", writes_spec=True)
        if os.path.exists(args.output) and not args.force:
            raise UsageError(f"{args.output} exists; give --force to replace it")
    keys = {"system": args.system, "initially": args.initially, "forbidden": args.forbidden, "time-horizon": args.time_horizon}
    text = import_spaceex(args.file, args.cfg, {k: v for k, v in keys.items() if v is not None})
    if not args.output:
        stdout.write(text)
        return EXIT_OK
    atomic_write_text(args.output, text)
    _say_written(args, [args.output], stdout)
    return EXIT_OK


def run_export(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    """``hybridlang export FILE --to FORMAT -o OUT``: the model in another tool's format (and, for
    SpaceEx, the .cfg beside it); the warnings (where the export is not equivalent) on stderr."""
    from pathlib import Path

    from .output.export import SUFFIXES, ExportOptions, export

    check_output_path(args.output, [args.file], suffixes=SUFFIXES[args.to], option="-o")
    cfg = None
    if args.to == "spaceex":
        cfg = args.cfg or str(Path(args.output).with_suffix(".cfg"))
        check_output_path(cfg, [args.file, args.output], suffixes=(".cfg",), option="--cfg")
    elif args.cfg:
        raise UsageError("--cfg is for --to spaceex")
    if args.step <= 0:
        raise UsageError("--step must be positive")
    if args.bound <= 0:
        raise UsageError("--bound must be positive")
    model = _load(args, stderr)
    options = ExportOptions(
        step=args.step, order=args.order, max_jumps=args.max_jumps, bound=args.bound, properties=tuple(args.property)
    )
    exported = export(model.system, args.to, options)
    for warning in exported.warnings:
        print(warning.render(), file=stderr)
    written = [args.output]
    atomic_write_text(args.output, exported.model)
    if cfg is not None and exported.config is not None:
        atomic_write_text(cfg, exported.config)
        written.append(cfg)
    _say_written(args, written, stdout)
    return EXIT_OK


def run_lsp(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    """``hybridlang lsp``: the language server (hybridlang/lsp.py) until the editor exits."""
    try:
        import pygls  # noqa: F401
    except ImportError:
        raise UsageError("the language server needs pygls: pip install 'hybridlang[lsp]'") from None
    from .lsp import serve

    serve()
    return EXIT_OK


def _check_dask(args: argparse.Namespace) -> None:
    """--dask: its address given, dask installed, not with --jobs; before any work."""
    if args.dask is None:
        return
    if args.jobs != 1:
        raise UsageError("--jobs is for local processes; with --dask the cluster's worker threads do the work")
    if not args.dask.strip():
        raise UsageError("--dask needs 'local' or a scheduler's address (tcp://host:8786)")
    import importlib.util

    if importlib.util.find_spec("distributed") is None:
        raise UsageError(INSTALL_HINT)


def _cluster(args: argparse.Namespace) -> contextlib.AbstractContextManager:
    """The Dask cluster --dask names, connected (and closed at the end), or nothing."""
    if args.dask is None:
        return contextlib.nullcontext()
    from .parallel import connect

    return contextlib.closing(connect(args.dask))


COMMANDS = {"simulate": run_simulate, "check": run_check, "graph": run_graph, "export": run_export, "lsp": run_lsp}
COMMANDS["import"] = run_import


def run(argv: list[str], stdout: TextIO, stderr: TextIO) -> int:
    """Parse ``argv`` and run the command; never raises (but for SystemExit from --help)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code) if isinstance(exc.code, int) else EXIT_USAGE
    try:
        return COMMANDS[args.command](args, stdout, stderr)
    except SpecError as exc:
        print(exc.render(), file=stderr)
        n = len(exc.diagnostics)
        if n > 1:
            print(f"{n} errors", file=stderr)
        return EXIT_USAGE
    except (UsageError, OptionError, OutputError) as exc:
        print(f"hybridlang: error: {exc}", file=stderr)
        return EXIT_USAGE
    except ClusterError as exc:
        print(f"hybridlang: error: {exc}", file=stderr)
        return EXIT_CLUSTER
    except KeyboardInterrupt:
        print("hybridlang: interrupted", file=stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # the reader of our output went away (e.g. `| head`): stop quietly
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, stdout.fileno())
        except (OSError, ValueError, AttributeError):
            pass
        return EXIT_OK
    except (InternalError, Exception) as exc:  # a bug: say so, keep the details for the report
        print(f"hybridlang: internal error (a bug in hybridlang, please report it): {type(exc).__name__}: {exc}", file=stderr)
        if os.environ.get("HYBRIDLANG_DEBUG"):
            traceback.print_exc(file=stderr)
        else:
            print("  (set HYBRIDLANG_DEBUG=1 to see the traceback)", file=stderr)
        return EXIT_INTERNAL


def main(argv: list[str] | None = None) -> int:
    code = run(sys.argv[1:] if argv is None else argv, sys.stdout, sys.stderr)
    sys.exit(code)


__all__ = ["main", "run"]
