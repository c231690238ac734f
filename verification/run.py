#!/usr/bin/env python3
"""The verification campaign: check every task of ``verification/manifest.toml`` and compare.

    python verification/run.py [--fast] [--jobs N] [--task NAME ...] [--no-cross] [--results FILE]

Each task names a spec, the properties to check and the verdict each one must get; the truth
of every property is derived by hand (closed forms) or, where no closed form exists,
numerically, and written next to the property in its spec. For every task the campaign

1. checks the properties with the Python API (``Model.check(method="auto", seed=0, jobs=N)``)
   and compares each verdict with its expectation;
2. replays every counterexample and witness in the simulator
   (``Model.simulate(set=cex.initial, params=cex.params, until=cex.until)``): the reference
   evaluator (``hybridlang.ir.evaluate``) must find the violation (the hit) on the samples, or
   the row is REPLAY FAILED; the product's own replay check (``simulate --replay``: the same
   jumps, the failure at the recorded instant) is run too, and where only it disagrees the
   report lists the counterexample under "replay disagreements"; a counterexample must also
   carry its independent evidence (an exact z3 model of that run, check/evidence/exactrun.py, or an
   enclosure of it, check/evidence/validate.py), shown in the
   verdict table, else the row is NO EVIDENCE;
3. samples every ``proved`` / ``unreachable`` verdict of ``auto``: the falsifier (nominal
   point, corners, random points, then a robustness-guided search; ``--samples`` runs, seed 1)
   must find no run that violates (hits) it, else the row is a SOUNDNESS FAILURE;
4. cross-checks: each single method of the task's ``cross`` list (``bmc``, ``reach``,
   ``falsify``) is run alone; any verdict it decides must agree with the truth. This catches a
   proof method that would wrongly prove a property whose only counterexamples sit at the edge
   of the initial set, where ``auto``'s falsifier finds them first and hides the proof attempt.

A verdict of ``proved`` / ``unreachable`` where the truth is ``violated`` / ``witnessed`` is a
SOUNDNESS FAILURE; the reverse is a WRONG COUNTEREXAMPLE; ``unknown`` where a verdict is expected
is UNDECIDED. ``unknown-ok`` expectations (``expect = "unknown-ok"`` with a ``truth`` and a
``why``) accept ``unknown`` and the true verdict. ``verification/RESULTS.md`` (or ``--results``)
is written atomically; the exit status is 0 when every verdict matches its expectation and
every counterexample replays, else 1 (2 for a broken manifest).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import os
import platform
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
MANIFEST = HERE / "manifest.toml"
RESULTS = HERE / "RESULTS.md"

if str(REPO) not in sys.path:  # run from a checkout without installing
    sys.path.insert(0, str(REPO))

import hybridlang  # noqa: E402
from hybridlang.check.falsify.cexfile import check_replay  # noqa: E402
from hybridlang.check.falsify.search import falsify_search, sample_interval  # noqa: E402
from hybridlang.ir.evaluate import EvaluationError, evaluate  # noqa: E402
from hybridlang.sim.options import SimOptions  # noqa: E402

HOLDS = {"always": "proved", "eventually": "proved", "reachable": "unreachable"}
FAILS = {"always": "violated", "eventually": "violated", "reachable": "witnessed"}
VERDICTS = ("proved", "violated", "witnessed", "unreachable")
METHODS = ("falsify", "induction", "bmc", "reach")

# statuses of a row; every one but OK* is a mismatch
OK = "ok"
OK_UNKNOWN = "ok (unknown-ok)"
OK_DECIDED = "ok (unknown-ok, now decided: tighten the manifest)"
SOUNDNESS = "SOUNDNESS FAILURE"
WRONG_CEX = "WRONG COUNTEREXAMPLE"
UNDECIDED = "UNDECIDED"
REPLAY = "REPLAY FAILED"
NO_EVIDENCE = "NO EVIDENCE"
ERROR = "ERROR"


class ManifestError(Exception):
    pass


# ---------------------------------------------------------------- the manifest


@dataclass(frozen=True)
class Expectation:
    truth: str  # proved / violated / witnessed / unreachable
    decidable: bool  # False: "unknown-ok", the product may answer unknown
    why: str = ""  # for unknown-ok: why the product cannot decide it yet

    @property
    def text(self) -> str:
        return self.truth if self.decidable else f"unknown-ok ({self.truth})"


@dataclass(frozen=True)
class Task:
    name: str
    spec: Path
    fast: bool
    expect: dict[str, Expectation]
    options: dict = field(default_factory=dict)  # CheckOptions overrides (max_boxes, timeout, ...)
    cross: tuple[str, ...] = ()
    note: str = ""


def _toml():
    try:
        import tomllib  # Python 3.11+
    except ModuleNotFoundError:  # pragma: no cover - Python 3.10
        try:
            import tomli as tomllib  # type: ignore[no-redef]
        except ModuleNotFoundError:
            raise ManifestError("reading manifest.toml needs Python 3.11 (tomllib) or the tomli package") from None
    return tomllib


def load_manifest(path: Path = MANIFEST) -> list[Task]:
    """The tasks of the manifest, validated (spec files exist, verdicts fit the kinds later)."""
    with open(path, "rb") as fh:
        data = _toml().load(fh)
    tasks = []
    seen = set()
    for i, raw in enumerate(data.get("task", [])):
        where = f"{path.name}: task {i + 1}"
        try:
            name = raw["name"]
            spec = (path.parent / raw["spec"]).resolve()
            fast = raw["fast"]
            expect_raw = raw["expect"]
        except KeyError as exc:
            raise ManifestError(f"{where}: missing key {exc.args[0]!r}") from None
        if name in seen:
            raise ManifestError(f"{where}: duplicate task name {name!r}")
        seen.add(name)
        if not isinstance(fast, bool):
            raise ManifestError(f"{where} ({name}): fast must be true or false")
        if not spec.is_file():
            raise ManifestError(f"{where} ({name}): no spec file {raw['spec']!r}")
        expect = {}
        for prop, value in expect_raw.items():
            if isinstance(value, str):
                if value not in VERDICTS:
                    raise ManifestError(
                        f"{where} ({name}): {prop}: expected verdict {value!r} is not one of {', '.join(VERDICTS)} "
                        f"(for unknown-ok write a table with truth and why)"
                    )
                expect[prop] = Expectation(value, True)
            elif isinstance(value, dict):
                if value.get("expect") != "unknown-ok" or value.get("truth") not in VERDICTS or not value.get("why"):
                    raise ManifestError(
                        f'{where} ({name}): {prop}: write {{ expect = "unknown-ok", truth = VERDICT, why = "..." }}'
                    )
                expect[prop] = Expectation(value["truth"], False, value["why"])
            else:
                raise ManifestError(f"{where} ({name}): {prop}: a verdict or an unknown-ok table")
        cross = tuple(raw.get("cross", ()))
        bad = [m for m in cross if m not in METHODS]
        if bad:
            raise ManifestError(f"{where} ({name}): unknown cross method {bad[0]!r} (methods: {', '.join(METHODS)})")
        tasks.append(Task(name, spec, fast, expect, dict(raw.get("options", {})), cross, raw.get("note", "")))
    if not tasks:
        raise ManifestError(f"{path.name}: no [[task]] entries")
    return tasks


# ---------------------------------------------------------------- one property's outcome


@dataclass
class Row:
    task: str
    prop: str
    kind: str
    expected: str
    verdict: str
    bound: str
    method: str
    seconds: float
    status: str
    reason: str = ""
    replay: str = ""  # for counterexamples and witnesses
    replay_agrees: bool = True  # the product's own replay check (simulate --replay) reproduces it
    run: str = "auto"  # the method asked for: auto, or a cross-check method
    sampled: int = 0  # for proved / unreachable verdicts: sampled runs that confirmed it
    evidence: str = ""  # for violated / witnessed verdicts: the independent evidence the run is real

    @property
    def ok(self) -> bool:
        return self.status.startswith(OK)


def classify(expect: Expectation, verdict: str) -> str:
    if verdict == expect.truth:
        return OK if expect.decidable else OK_DECIDED
    if verdict == "unknown":
        return UNDECIDED if expect.decidable else OK_UNKNOWN
    if verdict in ("proved", "unreachable"):
        return SOUNDNESS
    return WRONG_CEX


def _kind_ok(kind: str, truth: str) -> bool:
    return truth in (HOLDS[kind], FAILS[kind])


# ---------------------------------------------------------------- replay of a counterexample


def _instants(run, bound: float, uses_time: bool):
    """(time, variables, modes) at every sample with t <= T; after a rest before T, the last
    state held up to T (on a grid of T / 2000 when the condition reads time)."""
    s = run.samples
    end = bound + 1e-12 * max(1.0, abs(bound))
    last = None
    for k in range(len(s.time)):
        if s.time[k] > end:
            break
        last = (
            {name: float(s.values[k, i]) for i, name in enumerate(s.variables)},
            dict(zip(s.automata, s.modes[k], strict=True)),
        )
        yield float(s.time[k]), last[0], last[1]
    if last is not None and run.status.value == "at_rest" and run.time < bound:
        if uses_time:
            step = bound / 2000
            t = run.time + step
            while t < bound:
                yield t, last[0], last[1]
                t += step
        yield bound, last[0], last[1]


def replay(model, prop, cex) -> tuple[bool, bool, str]:
    """Re-simulate ``cex``: (confirmed, the product's replay check agrees, one line).

    Confirmed: the reference evaluator finds the violation (the hit) on the replayed run. The
    product's check (``hybridlang simulate --replay``) also demands the recorded jumps and the
    recorded failure instant; where only that disagrees, the row stays ok and the report lists
    it under "replay disagreements"."""
    from hybridlang.ir.nodes import Op, walk

    dt = sample_interval(cex.until)
    run = model.simulate(set=cex.initial, params=cex.params, until=cex.until, dt=dt)
    product_ok, product_text = check_replay(model, cex, run, SimOptions(until=cex.until, dt=dt))
    # independently: the reference evaluator on every sample with t <= T
    system = model.system
    cond = system.inline(prop.condition.expr)
    consts = {n: c.value.value for n, c in system.constants.items()}
    bound = prop.within.value if prop.within is not None else cex.until
    uses_time = any(n.op is Op.TIME for n in walk(cond))
    true_at, false_at = [], []
    for t, variables, modes in _instants(run, bound, uses_time):
        try:
            value = bool(evaluate(cond, variables=variables, params=run.params, consts=consts, modes=modes, time=t))
        except EvaluationError:
            value = False  # no real value: every comparison is false, as in the monitor
        (true_at if value else false_at).append(t)
    kind = prop.kind.value
    if kind == "always":
        mine, where = bool(false_at), (f"fails at t = {false_at[0]:.6g}" if false_at else "holds at every sample")
    elif kind == "reachable":
        mine, where = bool(true_at), (f"reached at t = {true_at[0]:.6g}" if true_at else "never reached")
    else:
        stopped = not run.ok and run.time < bound
        mine = not true_at
        where = (
            f"never holds up to t = {bound:g}"
            + (f" (the run stopped at t = {run.time:.6g}: {run.status.value})" if stopped else "")
            if mine
            else f"holds at t = {true_at[0]:.6g}"
        )
    return mine, product_ok, f"{'confirmed' if mine else 'NOT CONFIRMED'}: reference evaluator: {where}; product: {product_text}"


# ---------------------------------------------------------------- one task


def _check(model, task: Task, method: str, jobs: int):
    options = dict(task.options)
    options.setdefault("seed", 0)
    options.setdefault("timeout", None)
    return model.check(properties=list(task.expect), method=method, jobs=jobs, **options)


def confirm_by_sampling(model, prop, runs: int) -> tuple[int, str]:
    """(runs made, "") when no sampled run refutes the proved property; else (runs, why)."""
    search = falsify_search(model, prop, budget_runs=runs, seed=1, deadline_s=600.0)
    if search.counterexample is None:
        return search.runs, ""
    cex = search.counterexample
    return search.runs, f"a sampled run refutes it: {cex.explanation} (initial {cex.initial}, params {cex.params})"


def run_task(task: Task, *, jobs: int = 1, cross: bool = True, samples: int = 0, log=print) -> tuple[list[Row], float]:
    """Check one task (and its cross-checks); the rows and the wall time."""
    t0 = time.perf_counter()
    rows: list[Row] = []
    try:
        model = hybridlang.load(task.spec, allow_imports_outside=True)
        props = {p.name: p for p in model.system.properties}
        missing = [n for n in task.expect if n not in props]
        if missing:
            raise ManifestError(f"{task.name}: the spec has no property {missing[0]!r} (properties: {', '.join(props)})")
        for n, e in task.expect.items():
            if not _kind_ok(props[n].kind.value, e.truth):
                raise ManifestError(f"{task.name}: {n} is {props[n].kind.value}: {e.truth!r} is not one of its verdicts")
    except Exception as exc:  # a broken task is reported, not fatal for the campaign
        for n, e in task.expect.items():
            rows.append(Row(task.name, n, "?", e.text, "error", "", "", 0.0, ERROR, f"{type(exc).__name__}: {exc}"))
        return rows, time.perf_counter() - t0
    for method in ("auto",) + (task.cross if cross else ()):
        try:
            results = _check(model, task, method, jobs)
        except Exception as exc:
            detail = "".join(traceback.format_exception_only(type(exc), exc)).strip()
            for n, e in task.expect.items():
                rows.append(Row(task.name, n, props[n].kind.value, e.text, "error", "", method, 0.0, ERROR, detail, run=method))
            continue
        for r in results:
            e = task.expect[r.name]
            verdict = r.verdict.value
            status = classify(e, verdict)
            if method != "auto" and status in (UNDECIDED, OK_UNKNOWN, OK_DECIDED):
                status = OK  # a single method may leave a property open; it must only never contradict the truth
            row = Row(
                task.name,
                r.name,
                r.kind.value,
                e.text,
                verdict,
                str(r.bound),
                r.method.value,
                r.seconds,
                status,
                r.reason,
                run=method,
            )
            if r.counterexample is not None:
                ev = r.counterexample.evidence
                row.evidence = f"{ev.method.value}: t in [{ev.time[0]:.6g}, {ev.time[1]:.6g}]" if ev is not None else "none"
                if ev is None and row.ok:
                    row.status = NO_EVIDENCE
                try:
                    confirmed, agrees, text = replay(model, props[r.name], r.counterexample)
                except Exception as exc:
                    confirmed, agrees, text = False, False, f"NOT CONFIRMED: replay raised {type(exc).__name__}: {exc}"
                row.replay, row.replay_agrees = text, agrees
                if confirmed and not agrees:
                    log(f"  replay disagreement: {task.name}.{r.name} [{method}]: {text}")
                if not confirmed and row.ok:
                    row.status = REPLAY
            elif verdict in ("violated", "witnessed"):
                row.replay = "NOT CONFIRMED: no counterexample attached"
                if row.ok:
                    row.status = REPLAY
            elif method == "auto" and verdict in ("proved", "unreachable") and samples > 0:
                row.sampled, refuted = confirm_by_sampling(model, props[r.name], samples)
                if refuted:
                    row.status, row.reason = SOUNDNESS, f"{refuted}; the proof said: {r.reason}"
            rows.append(row)
            if not row.ok:
                log(
                    f"  {'!!! ' if row.status in (SOUNDNESS, WRONG_CEX) else ''}{row.status}: {task.name}.{row.prop} "
                    f"[{method}] expected {row.expected}, got {verdict} ({row.method}): {row.reason}"
                )
    return rows, time.perf_counter() - t0


# ---------------------------------------------------------------- the report


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    return f"{platform.platform()}, {cpu}, {os.cpu_count()} CPUs, Python {platform.python_version()}, hybridlang {hybridlang.__version__}"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def summary(rows: list[Row]) -> str:
    auto = [r for r in rows if r.run == "auto"]
    crossed = [r for r in rows if r.run != "auto"]
    bad = [r for r in rows if not r.ok]
    sound = [r for r in rows if r.status == SOUNDNESS]
    parts = [
        f"{len(auto)} properties: {sum(r.ok for r in auto)} as expected, {sum(not r.ok for r in auto)} mismatches",
        f"{len(crossed)} single-method cross-checks: {sum(not r.ok for r in crossed)} contradictions",
        f"{len(sound)} SOUNDNESS FAILURES" if sound else "no soundness failure",
    ]
    disagree = sum(bool(r.replay) and not r.replay_agrees for r in rows)
    if disagree:
        parts.append(f"{disagree} counterexamples confirmed but not reproduced by the product's replay check")
    unknown_ok = sum(r.status == OK_UNKNOWN for r in auto)
    if unknown_ok:
        parts.append(f"{unknown_ok} unknown-ok")
    return ("PASS" if not bad else "FAIL") + ": " + "; ".join(parts)


def render(rows: list[Row], walls: dict[str, float], tasks: list[Task], *, fast_only: bool, jobs: int, started: str) -> str:
    fast = {t.name: t.fast for t in tasks}
    out = ["# Verification campaign: results", ""]
    out.append(
        f"`python verification/run.py{' --fast' if fast_only else ''} --jobs {jobs}` — "
        f"{'the fast part only' if fast_only else 'every task'}; generated by verification/run.py, do not edit."
    )
    out.append("")
    out.append(f"- date: {started}")
    out.append(f"- machine: {machine()}")
    out.append(f"- wall time: {sum(walls.values()):.1f} s over {len(walls)} tasks")
    out.append("")
    out.append(f"**{summary(rows)}**")
    out.append("")
    out.append("## Verdicts (method auto)")
    out.append("")
    out.append(
        "Sampled: for a `proved` / `unreachable` verdict, the falsifier's runs (nominal point, corners, random "
        "points, robustness-guided search) that confirmed it. Evidence: for a `violated` / `witnessed` verdict, "
        "how the run was shown real independently of the code that found it (`exact`: a z3 model of that one run over "
        "rationals, check/evidence/exactrun.py; `enclosure`: validated Taylor-model enclosures of it, check/evidence/validate.py) and the "
        "time interval on which the failure or hit was shown."
    )
    out.append("")
    out.append("| task | property | expected | verdict | bound | method | seconds | sampled | evidence | status |")
    out.append("|---|---|---|---|---|---|---:|---:|---|---|")
    for r in rows:
        if r.run == "auto":
            status = r.status if r.ok else f"**{r.status}**"
            sampled = str(r.sampled) if r.sampled else ""
            out.append(
                f"| {r.task} | {r.prop} | {r.expected} | {r.verdict} | {_cell(r.bound)} | {r.method} | {r.seconds:.2f} | {sampled} "
                f"| {_cell(r.evidence)} | {status} |"
            )
    out.append("")
    out.append("## Tasks")
    out.append("")
    out.append("| task | spec | fast | wall seconds (with cross-checks) |")
    out.append("|---|---|---|---:|")
    for t in tasks:
        if t.name in walls:
            out.append(
                f"| {t.name} | {os.path.relpath(t.spec, REPO)} | {'yes' if fast[t.name] else 'no'} | {walls[t.name]:.1f} |"
            )
    crossed = [r for r in rows if r.run != "auto"]
    if crossed:
        out.append("")
        out.append("## Cross-checks: each method alone (an open verdict is fine, a contradiction is not)")
        out.append("")
        out.append("| task | property | truth | method | verdict | seconds | status |")
        out.append("|---|---|---|---|---|---:|---|")
        for r in crossed:
            status = r.status if r.ok else f"**{r.status}**"
            out.append(f"| {r.task} | {r.prop} | {r.expected} | {r.run} | {r.verdict} | {r.seconds:.2f} | {status} |")
    bad = [r for r in rows if not r.ok]
    if bad:
        out.append("")
        out.append("## Mismatches")
        out.append("")
        for r in bad:
            out.append(
                f"- **{r.status}** {r.task}.{r.prop} [{r.run}]: expected {r.expected}, got {r.verdict} ({r.method}, {r.bound}). "
                f"{_cell(r.reason)}" + (f" Replay: {_cell(r.replay)}" if r.replay else "")
            )
    disagreements = [r for r in rows if r.replay and not r.replay_agrees]
    if disagreements:
        out.append("")
        out.append(
            "## Replay disagreements (confirmed counterexamples that `hybridlang simulate --replay` reports as not reproduced)"
        )
        out.append("")
        for r in disagreements:
            out.append(f"- {r.task}.{r.prop} [{r.run}, by {r.method}]: {_cell(r.replay)}")
    replays = [r for r in rows if r.replay]
    if replays:
        out.append("")
        out.append("## Counterexample replays")
        out.append("")
        for r in replays:
            out.append(f"- {r.task}.{r.prop} [{r.run}]: {_cell(r.replay)}")
    notes = [(t, n, e) for t in tasks if t.name in walls for n, e in t.expect.items() if not e.decidable]
    if notes:
        out.append("")
        out.append("## unknown-ok: why the product cannot decide these yet")
        out.append("")
        for t, n, e in notes:
            out.append(f"- {t.name}.{n} (truth: {e.truth}): {_cell(e.why)}")
    out.append("")
    return "\n".join(out)


def write_atomically(path: Path, text: str) -> None:
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


# ---------------------------------------------------------------- main


def campaign(
    tasks: list[Task], *, jobs: int = 1, cross: bool = True, samples: int = 0, log=print
) -> tuple[list[Row], dict[str, float]]:
    rows: list[Row] = []
    walls: dict[str, float] = {}
    for task in tasks:
        log(f"== {task.name} ({os.path.relpath(task.spec, REPO)}, {len(task.expect)} properties{', fast' if task.fast else ''})")
        task_rows, wall = run_task(task, jobs=jobs, cross=cross, samples=samples, log=log)
        rows.extend(task_rows)
        walls[task.name] = wall
        mine = [r for r in task_rows if r.run == "auto"]
        log(
            f"   {sum(r.ok for r in mine)}/{len(mine)} as expected, {sum(not r.ok for r in task_rows if r.run != 'auto')} cross-check contradictions, {wall:.1f} s"
        )
    return rows, walls


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Run the hybridlang verification campaign.")
    parser.add_argument("--fast", action="store_true", help="only the tasks marked fast = true")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes per check (CheckOptions.jobs)")
    parser.add_argument("--task", action="append", default=[], help="only this task (repeatable)")
    parser.add_argument("--no-cross", action="store_true", help="skip the single-method cross-checks")
    parser.add_argument(
        "--samples",
        type=int,
        default=None,
        help="sampled runs that must confirm each proved / unreachable verdict (default 1000, 100 with --fast; 0: none)",
    )
    parser.add_argument("--manifest", type=Path, default=MANIFEST)
    parser.add_argument(
        "--results", type=Path, default=RESULTS, help="where to write the report (default verification/RESULTS.md)"
    )
    parser.add_argument("--list", action="store_true", help="list the tasks and exit")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")
    try:
        tasks = load_manifest(args.manifest)
    except (ManifestError, OSError) as exc:
        print(f"run.py: {exc}", file=sys.stderr)
        return 2
    if args.task:
        known = {t.name for t in tasks}
        unknown = [n for n in args.task if n not in known]
        if unknown:
            print(f"run.py: no task {unknown[0]!r} (tasks: {', '.join(sorted(known))})", file=sys.stderr)
            return 2
        tasks = [t for t in tasks if t.name in args.task]
    if args.fast:
        tasks = [t for t in tasks if t.fast]
    if args.list:
        for t in tasks:
            print(f"{t.name:28} {'fast' if t.fast else 'slow'}  {os.path.relpath(t.spec, REPO)}  {', '.join(t.expect)}")
        return 0
    started = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")
    samples = args.samples if args.samples is not None else (100 if args.fast else 1000)
    if samples < 0:
        parser.error("--samples must be at least 0")
    rows, walls = campaign(tasks, jobs=args.jobs, cross=not args.no_cross, samples=samples)
    write_atomically(args.results, render(rows, walls, tasks, fast_only=args.fast, jobs=args.jobs, started=started))
    print(summary(rows))
    sound = [r for r in rows if r.status == SOUNDNESS]
    if sound:
        banner = "!" * 78
        print(banner, file=sys.stderr)
        for r in sound:
            print(
                f"!!! SOUNDNESS FAILURE: {r.task}.{r.prop} [{r.run}]: {r.verdict} by {r.method}, but the truth is {r.expected}",
                file=sys.stderr,
            )
        print(banner, file=sys.stderr)
    print(f"wrote {os.path.relpath(args.results, Path.cwd()) if args.results.is_absolute() else args.results}")
    return 0 if all(r.ok for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
