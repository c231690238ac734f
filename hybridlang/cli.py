"""The command line: ``hybridlang simulate FILE ...``.

Each subcommand is ``run_<name>(args, stdout, stderr) -> int`` so tests can call it with
StringIO. Exit status: 0 success, 1 a run-time failure of a run, 2 a spec or usage error,
70 an internal error (a bug in hybridlang), 130 interrupted.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import traceback
from typing import TextIO

from . import __version__
from .atomic import OutputError
from .errors import InternalError, SpecError
from .model import Model, load
from .output import check_output_path, format_run, write_runs
from .sim.options import METHODS, OptionError, SimOptions

EXIT_OK, EXIT_FAILURE, EXIT_USAGE, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 70, 130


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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hybridlang", description="Hybrid automata: simulate .ha specs.")
    parser.add_argument("--version", action="version", version=f"hybridlang {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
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
    sim.add_argument("--param", action="append", default=[], type=_assignment, metavar="NAME=VALUE", help="override a parameter (repeatable)")
    sim.add_argument("--set", action="append", default=[], type=_assignment, metavar="VAR=VALUE", help="override an initial value (repeatable)")
    sim.add_argument("--plot", metavar="FILE", help="draw the runs (.png, .pdf or .svg)")
    sim.add_argument("--out", metavar="FILE", help="write the runs (.json or .csv)")
    sim.add_argument("--max-jumps-per-instant", type=_positive_int, default=1000, metavar="N", help="more jumps than this at one instant is Zeno behaviour (default 1000)")
    sim.add_argument("--allow-imports-outside", action="store_true", help="let imports leave the folder of the spec")
    sim.add_argument("--quiet", "-q", action="store_true", help="print only failures")
    return parser


def run_simulate(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    for path in (args.out, args.plot):
        if path:
            check_output_path(path, [args.file])
    model = load(args.file, allow_imports_outside=args.allow_imports_outside)
    options = SimOptions(
        until=args.until, rtol=args.rtol, atol=args.atol, method=args.method, dt=args.dt,
        max_jumps_per_instant=args.max_jumps_per_instant,
    )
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
    runs = [
        model.simulate(scenario=name, params=dict(args.param), set=dict(args.set), options=options) for name in scenarios
    ]
    written = []
    if args.out:
        write_runs(args.out, runs)
        written.append(args.out)
    if args.plot:
        from .plot import plot_runs

        plot_runs(runs, args.plot, automata=model.automata, title=f"{model.name} ({os.path.basename(args.file)})")
        written.append(args.plot)
    for run in runs:
        if not args.quiet or not run.ok:
            print(format_run(run), file=stdout)
    if not args.quiet:
        for path in written:
            print(f"wrote {path}", file=stdout)
    failed = [r for r in runs if not r.ok]
    for run in failed:
        label = f"scenario {run.scenario}" if run.scenario else "run"
        print(f"hybridlang: {label} failed: {run.message}", file=stderr)
    return EXIT_FAILURE if failed else EXIT_OK


COMMANDS = {"simulate": run_simulate}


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


__all__ = ["main", "run", "Model"]
