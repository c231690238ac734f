#!/usr/bin/env python3
"""The ARCH-COMP NLN campaign: every spec of verification/arch/specs/ checked by ``hybridlang
check`` with its default options, one instance at a time and niced, beside Flow* 2.1.0 on the
same instance (flowstar/NAME.model) when a Flow* binary is given. Writes RESULTS.md (whole or not
at all) and RESULTS.json.

    python verification/arch/run.py [--only NAME] [--timeout S] [--jobs N] [--flowstar BIN] [--runners R]

``--timeout S`` (default 300) bounds each tool on each instance: hybridlang gets it as
``--total-timeout S`` (so that it reports what it decided and where its flowpipe stopped) and is
killed at S + 60; Flow* is killed at S. ``--jobs N`` is passed to ``hybridlang check --jobs``
(left out by default: the default options). The Flow* binary comes from ``--flowstar`` or the
environment variable HYBRIDLANG_FLOWSTAR; without either, Flow* is skipped. ``--runners R``
(default 1) runs R of the campaign's processes at once, each hybridlang run and each Flow* run
a task of its own, taken in the instances' order: with R = 2 on a 2-core machine, both tools run
in the same campaign run, side by side, in about half the wall clock; user CPU stays comparable
(each process's own rusage), wall clock and the load column show the sharing.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT))

from hybridlang.atomic import atomic_write_text  # noqa: E402

SPECS = HERE / "specs"
MODELS = HERE / "flowstar"
GRACE = 30.0  # seconds past --total-timeout before hybridlang is killed
ANSI = re.compile(r"\x1b\[[0-9;]*m")


# ---------------------------------------------------------------- records


@dataclass(frozen=True)
class Instance:
    name: str  # the spec's stem: specs/NAME.ha, flowstar/NAME.model
    family: str  # ARCH's benchmark name
    measure: str  # what ARCH reports, computed from the flowpipe (see QUANTITIES)


@dataclass
class ToolRun:
    status: str  # "done", "timeout", "error", "skipped"
    wall: float = 0.0
    user: float = 0.0  # user CPU seconds of the process and its children
    verdicts: dict[str, str] = field(default_factory=dict)
    methods: dict[str, str] = field(default_factory=dict)
    reasons: dict[str, str] = field(default_factory=dict)
    note: str = ""
    load: float = 0.0  # the 1-minute load average when it started


@dataclass
class Row:
    instance: Instance
    hybridlang: ToolRun
    flowstar: ToolRun
    covered: float | None = None  # the flowpipe covers [0, covered]
    horizon: float | None = None
    quantity: str = ""


INSTANCES = (
    Instance("vdp_mu1", "VDP", "max_y"),
    Instance("vdp_mu2", "VDP", "max_y"),
    Instance("cvdp_mu1", "CVDP", "max_y1y2"),
    Instance("cvdp_b13", "CVDP", "max_y1y2"),
    Instance("lalo_w001", "LALO", "width_x4"),
    Instance("lalo_w005", "LALO", "width_x4"),
    Instance("lalo_w01", "LALO", "width_x4"),
    Instance("quad_d01", "QUAD", "x3_final"),
    Instance("quad_d04", "QUAD", "x3_final"),
    Instance("quad_d08", "QUAD", "x3_final"),
    Instance("spre", "SPRE", "modes"),
    Instance("prde_I", "PRDE", "volume"),
    Instance("prde_P", "PRDE", "volume"),
    Instance("prde_IP", "PRDE", "volume"),
    Instance("robe_1", "ROBE", "width_sum"),
    Instance("robe_2", "ROBE", "width_sum"),
    Instance("robe_3", "ROBE", "width_sum"),
    Instance("lovo", "LOVO", "lovo"),
    Instance("brusselator", "Flow* example", "final_box"),
    Instance("jet_engine", "Flow* example", "final_box"),
)


# ---------------------------------------------------------------- running a process


def run_measured(
    cmd: list[str], *, cwd: Path, stdin: Path | None, timeout: float, ok_codes: tuple[int, ...] = (0, 1)
) -> tuple[str, float, float, str]:
    """Runs cmd niced; returns (status, wall, user CPU, stdout+stderr). User CPU is the rusage of
    the process (its children included, since it waits for them) from wait4. An exit status not
    in ``ok_codes`` is an error."""
    started = time.perf_counter()
    with tempfile.TemporaryFile() as out:
        with open(stdin, "rb") if stdin else open(os.devnull, "rb") as inp:
            proc = subprocess.Popen(
                ["nice", "-n", "10", *cmd],
                cwd=cwd,
                stdin=inp,
                stdout=out,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        status, user = "done", 0.0
        deadline = started + timeout
        while True:
            pid, code, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                user = usage.ru_utime
                proc.returncode = os.waitstatus_to_exitcode(code)
                break
            if time.perf_counter() > deadline:
                os.killpg(proc.pid, signal.SIGKILL)
                _, code, usage = os.wait4(proc.pid, 0)
                user, status = usage.ru_utime, "timeout"
                break
            time.sleep(0.2)
        wall = time.perf_counter() - started
        out.seek(0)
        text = out.read().decode("utf-8", "replace")
    if status == "done" and proc.returncode not in ok_codes:
        status = "error"
    return status, wall, user, text


def run_hybridlang(inst: Instance, work: Path, timeout: float, jobs: int | None) -> ToolRun:
    spec = SPECS / f"{inst.name}.ha"
    cmd = [
        sys.executable,
        "-m",
        "hybridlang",
        "check",
        str(spec),
        "--json",
        str(work / "verdicts.json"),
        "--flowpipe",
        str(work / "flowpipe.json"),
        "--total-timeout",
        str(timeout),
        "--quiet",
    ]
    if jobs:
        cmd += ["--jobs", str(jobs)]
    load = os.getloadavg()[0]
    # (hybridlang exits 1 when a property is violated, 3 when one is unknown: both are answers)
    status, wall, user, text = run_measured(cmd, cwd=ROOT, stdin=None, timeout=timeout + GRACE, ok_codes=(0, 1, 3))
    run = ToolRun(status=status, wall=wall, user=user, load=load)
    verdicts = work / "verdicts.json"
    if verdicts.exists():
        for prop in json.loads(verdicts.read_text())["properties"]:
            run.verdicts[prop["name"]] = prop["verdict"]
            run.methods[prop["name"]] = prop["method"]
            run.reasons[prop["name"]] = prop.get("reason") or ""
            if "total timeout" in (prop.get("reason") or "").lower() or "total-timeout" in (prop.get("reason") or ""):
                run.status = "timeout"
    elif status != "timeout":
        run.note = text.strip().splitlines()[-1] if text.strip() else f"no verdicts ({status})"
        run.status = "error"
    return run


def run_flowstar(inst: Instance, binary: Path | None, timeout: float) -> ToolRun:
    model = MODELS / f"{inst.name}.model"
    if binary is None:
        return ToolRun(status="skipped", note="no Flow* binary")
    if not model.exists():
        return ToolRun(status="skipped", note="no model")
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="arch-flowstar-") as scratch:
        status, wall, user, text = run_measured([str(binary)], cwd=Path(scratch), stdin=model, timeout=timeout)
    text = ANSI.sub("", text)
    run = ToolRun(status=status, wall=wall, user=user, load=load)
    found = re.search(r"safety verification on the computed flowpipes:\s*(SAFE|UNSAFE|UNKNOWN)", text)
    if found:
        run.verdicts["first property"] = found.group(1)
    if "Computation not completed" in text:
        run.note = "computation not completed"
    if status == "done" and not found:
        run.status = "error"
        run.note = (text.strip().splitlines() or ["no output"])[-1][:120]
    return run


# ---------------------------------------------------------------- what ARCH reports


def hull(boxes: list[dict[str, list[float] | None]]) -> dict[str, tuple[float, float]]:
    out: dict[str, tuple[float, float]] = {}
    for b in boxes:
        for name, iv in b.items():
            lo, hi = (-math.inf, math.inf) if iv is None else (iv[0], iv[1])
            a, c = out.get(name, (math.inf, -math.inf))
            out[name] = (min(a, lo), max(c, hi))
    return out


def final_box(segments: list[dict], at: float) -> dict[str, tuple[float, float]]:
    """The hull of the segments whose interval holds the instant ``at``."""
    return hull([s["box"] for s in segments if s["t"][0] <= at <= s["t"][1] + 1e-12])


def width(iv: tuple[float, float]) -> float:
    return iv[1] - iv[0]


def fmt(v: float) -> str:
    return f"{v:.4g}"


def box_meets_disc(box: dict, cx: float, cy: float, r: float) -> bool:
    (x0, x1), (y0, y1) = box["x"], box["y"]
    dx = max(x0 - cx, 0.0, cx - x1)
    dy = max(y0 - cy, 0.0, cy - y1)
    return dx * dx + dy * dy <= r * r


def union_length(intervals: list[list[float]]) -> float:
    """The total length of the union of the intervals."""
    total, end = 0.0, -math.inf
    for lo, hi in sorted((a, b) for a, b in intervals):
        if hi > end:
            total += hi - max(lo, end)
            end = hi
    return total


def quantity(inst: Instance, flowpipe: dict) -> str:
    segs, horizon, covered = flowpipe["segments"], flowpipe["horizon"], flowpipe["covered"]
    if not segs:
        return "no segments"
    everything = hull([s["box"] for s in segs])
    end = final_box(segs, horizon) if covered >= horizon else {}
    kind = inst.measure
    if kind == "max_y":
        return f"max y <= {fmt(everything['y'][1])} (to t = {fmt(covered)})"
    if kind == "max_y1y2":
        return f"max y1 <= {fmt(everything['y1'][1])}, max y2 <= {fmt(everything['y2'][1])} (to t = {fmt(covered)})"
    if not end:
        return f"flowpipe stops at t = {fmt(covered)}"
    if kind == "width_x4":
        return f"width of x4 at T: {fmt(width(end['x4']))}"
    if kind == "x3_final":
        return f"x3 at T in [{fmt(end['x3'][0])}, {fmt(end['x3'][1])}]"
    if kind == "volume":
        vol = width(end["x"]) * width(end["y"]) * width(end["z"])
        lo = end["x"][0] + end["y"][0] + end["z"][0]
        hi = end["x"][1] + end["y"][1] + end["z"][1]
        return f"volume of the final box {fmt(vol)}; 10 in [{fmt(lo)}, {fmt(hi)}]: {lo <= 10 <= hi}"
    if kind == "width_sum":
        total = width(end["x"]) + width(end["y"]) + width(end["z"])
        return f"width of x + y + z at T <= {fmt(total)} (sum of the box's widths)"
    if kind == "lovo":
        area = width(end["x"]) * width(end["y"])
        inside = [s["t"] for s in segs if box_meets_disc(s["box"], 1.0, 1.0, 0.161)]
        spent, first, last = (
            union_length(inside),
            min((t[0] for t in inside), default=0.0),
            max((t[1] for t in inside), default=0.0),
        )
        return f"area of the final box {fmt(area)}; time in the guard <= {fmt(spent)} (within [{fmt(first)}, {fmt(last)}])"
    if kind == "modes":
        modes = sorted({m for s in segs for ms in s["modes"].values() for m in ms})
        return "modes reached: " + ", ".join(modes)
    return ", ".join(f"{k} in [{fmt(a)}, {fmt(b)}]" for k, (a, b) in end.items())


# ---------------------------------------------------------------- the report


def completed(run: ToolRun) -> bool:
    """A run whose verdicts mean something: it ended by itself, and (Flow*) computed its flowpipes."""
    return run.status == "done" and "not completed" not in run.note


def verdict_text(run: ToolRun) -> str:
    if run.status == "skipped":
        return "skipped"
    text = ", ".join(f"{k}: {v}" for k, v in run.verdicts.items()) or "-"
    if run.status == "done" and "not completed" in run.note:
        return f"{text}, but computation not completed: verifies nothing"
    return text if run.status == "done" else f"{run.status} ({text})"


def runners_text(runners: int) -> str:
    if runners <= 1:
        return "One process at a time"
    return f"{runners} processes at a time (both tools' runs in one queue, in the instances' order)"


def render(rows: list[Row], args: argparse.Namespace, started: str) -> str:
    lines = [
        "# ARCH-COMP NLN campaign: results",
        "",
        f"Written by `python verification/arch/run.py` on {started}, per-instance timeout {args.timeout:g} s,",
        "hybridlang `check` with its default options (plus `--total-timeout`, `--json`, `--flowpipe`),",
        "Flow* 2.1.0 on the models of flowstar/ (its verdict is for the spec's first property only).",
        f"{runners_text(getattr(args, 'runners', 1))}, `nice -n 10`, on a shared 2-core machine: user CPU is the",
        "comparable figure, wall clock depends on the load. The ratio is hybridlang's user CPU / Flow*'s.",
        "Specifications and sources: the header of each spec; published figures: PUBLISHED.md.",
        "",
        "The timeouts are wall clock (hybridlang's `--total-timeout`): on a loaded machine a niced",
        "process gets a fraction of a core, so compare the user CPU, and the load column (the 1-minute",
        "load average when hybridlang started). The measures come from the exported boxes (hulls of",
        "the regions meeting each segment), looser than the Taylor models the proofs use.",
        "",
        "| instance | hybridlang verdicts | method | wall s | user s | load | ARCH's measure (from the flowpipe) | Flow* | Flow* user s | ratio |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        h, f = r.hybridlang, r.flowstar
        methods = ", ".join(sorted(set(h.methods.values()))) or "-"
        ratio = f"{h.user / f.user:.2g}" if completed(f) and completed(h) and f.user > 0 else "-"
        fs_user = f"{f.user:.1f}" if f.status in ("done", "timeout") else "-"
        lines.append(
            f"| {r.instance.name} | {verdict_text(h)} | {methods} | {h.wall:.1f} | {h.user:.1f} | {f'{h.load:.1f}' if h.load else '-'} | "
            f"{r.quantity or h.note or '-'} | {verdict_text(f)} | {fs_user} | {ratio} |"
        )
    lines += ["", "## Why each open property is open", ""]
    for r in rows:
        for name, verdict in r.hybridlang.verdicts.items():
            if verdict == "unknown":
                reason = " ".join(r.hybridlang.reasons.get(name, "").split())
                lines.append(f"- {r.instance.name} `{name}`: {reason}")
    return "\n".join(lines) + "\n"


def row_of(raw: dict) -> Row:
    return Row(
        Instance(**raw["instance"]),
        ToolRun(**raw["hybridlang"]),
        ToolRun(**raw["flowstar"]),
        raw["covered"],
        raw["horizon"],
        raw["quantity"],
    )


def rerender(args: argparse.Namespace) -> int:
    """RESULTS.md again from the records of a run (its date and timeout come from the records)."""
    raw = json.loads(args.from_json.read_text())
    rows = [row_of(r) for r in raw["rows"]]
    args.timeout = raw["timeout"]
    args.runners = raw.get("runners", 1)
    atomic_write_text(args.out, render(rows, args, raw["started"]))
    print(f"wrote {args.out}")
    return 0


def hybridlang_row(inst: Instance, args: argparse.Namespace) -> Row:
    """hybridlang's run of one instance, with the measures read from its flowpipe."""
    with tempfile.TemporaryDirectory(prefix="arch-hl-") as scratch:
        work = Path(scratch)
        row = Row(inst, run_hybridlang(inst, work, args.timeout, args.jobs), ToolRun(status="skipped"))
        fp = work / "flowpipe.json"
        if fp.exists():
            data = json.loads(fp.read_text())
            row.covered, row.horizon = data["covered"], data["horizon"]
            row.quantity = quantity(inst, data)
    return row


def campaign(chosen: list[Instance], args: argparse.Namespace, binary: Path | None) -> list[Row]:
    """Every chosen instance by both tools: ``args.runners`` processes at a time, the tasks
    (hybridlang's run of an instance, then Flow*'s) taken in order; each line is printed as its
    instance is complete."""
    with ThreadPoolExecutor(max_workers=max(1, args.runners)) as pool:
        tasks = [(pool.submit(hybridlang_row, i, args), pool.submit(run_flowstar, i, binary, args.timeout)) for i in chosen]
        rows = []
        for (mine, theirs), inst in zip(tasks, chosen):
            row = mine.result()
            row.flowstar = theirs.result()
            h = row.hybridlang
            rows.append(row)
            print(
                f"{inst.name:12s} hybridlang {verdict_text(h)} ({h.user:.1f} s user)  "
                f"Flow* {verdict_text(row.flowstar)} ({row.flowstar.user:.1f} s user)  {row.quantity}",
                flush=True,
            )
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", action="append", metavar="NAME", help="run only this instance (repeatable)")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds per tool and instance (default 300)")
    parser.add_argument("--jobs", type=int, default=None, help="passed to hybridlang check --jobs (default: not passed)")
    parser.add_argument("--flowstar", type=Path, default=None, help="the Flow* 2.1.0 binary (default: $HYBRIDLANG_FLOWSTAR)")
    parser.add_argument("--no-flowstar", action="store_true", help="skip Flow*")
    parser.add_argument("--out", type=Path, default=HERE / "RESULTS.md", help="the report (default RESULTS.md here)")
    parser.add_argument(
        "--runners", type=int, default=1, help="processes of the campaign at once (default 1; 2 on a 2-core machine)"
    )
    parser.add_argument(
        "--from-json", type=Path, default=None, help="render the report again from a RESULTS.json, running nothing"
    )
    args = parser.parse_args()
    if args.from_json is not None:
        return rerender(args)
    known = {i.name: i for i in INSTANCES}
    for name in args.only or ():
        if name not in known:
            parser.error(f"unknown instance {name!r}; the instances: {', '.join(known)}")
    chosen = [known[n] for n in args.only] if args.only else list(INSTANCES)
    binary = (
        None
        if args.no_flowstar
        else (args.flowstar or (Path(os.environ["HYBRIDLANG_FLOWSTAR"]) if os.environ.get("HYBRIDLANG_FLOWSTAR") else None))
    )
    if binary is not None and not binary.exists():
        print(f"Flow* binary {binary} not found: Flow* skipped", file=sys.stderr)
        binary = None
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    rows = campaign(chosen, args, binary)
    atomic_write_text(args.out, render(rows, args, started))
    raw = {
        "started": started,
        "timeout": args.timeout,
        "runners": args.runners,
        "rows": [
            {
                "instance": asdict(r.instance),
                "hybridlang": asdict(r.hybridlang),
                "flowstar": asdict(r.flowstar),
                "covered": r.covered,
                "horizon": r.horizon,
                "quantity": r.quantity,
            }
            for r in rows
        ],
    }
    atomic_write_text(args.out.with_suffix(".json"), json.dumps(raw, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
