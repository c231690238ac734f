"""Counterexample files: JSON written atomically, read back with one-line errors, and replayed.

Format (every key required)::

    {"spec": "specs/parking.ha", "property": "parks", "kind": "eventually",
     "initial": {"x": 0.05, ...}, "params": {"k": 0.1, ...}, "until": 16.0, "time": 16.0,
     "events": [{"time": 3.0, "automaton": "Controller", "from": "Steering", "to": "Moving"}, ...],
     "robustness": -0.0065, "explanation": "abs(x - 14) = 0.0565 > 0.05 at t = 13.6 in ...",
     "evidence": {"method": "enclosure", "time": [13.59, 13.61], "state": {"x": [14.0564, 14.0566], ...},
                  "modes": "Controller.Stationary, ...", "summary": "validated: ..."}}

``evidence`` (written by ``check``, optional when read) is why the run is real: an enclosure of
it computed independently of the simulator (validate.py), with the time interval on which the
failure (or hit) was shown and the state's enclosure there (empty when the evidence is that the
condition never holds on [0, T]).

``hybridlang simulate FILE --replay F.json`` simulates from ``initial`` and ``params`` until
``until`` and ``check_replay`` says whether the recorded jumps and the property's failure (or
hit) at ``time`` are reproduced.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass

from ...atomic import atomic_write_text
from ...ir.inputs import Pieces
from ...ir.nodes import Property, PropertyKind
from ...sim.options import MAY_POLICIES, SimOptions
from ...sim.result import Run
from ..subject import Subject, signal_expr
from ..verdict import Counterexample, Evidence, EvidenceMethod
from .search import sample_interval
from .stl import property_outcome

JUMP_TIME_TOLERANCE = 1e-6
KINDS = tuple(k.value for k in PropertyKind)
METHODS = tuple(m.value for m in EvidenceMethod)


class CounterexampleFileError(ValueError):
    """A counterexample file cannot be read or has the wrong shape; the message is one line."""


@dataclass(frozen=True)
class CounterexampleFile:
    spec: str  # the spec it was found on, as written
    counterexample: Counterexample


# ---------------------------------------------------------------- writing


def counterexample_to_dict(cex: Counterexample, spec_path: str | os.PathLike[str]) -> dict:
    return {
        "spec": os.fspath(spec_path),
        "property": cex.property,
        "kind": cex.kind.value,
        "initial": {k: float(v) for k, v in cex.initial.items()},
        "params": {k: float(v) for k, v in cex.params.items()},
        "until": float(cex.until),
        "time": float(cex.time),
        "events": [{"time": float(t), "automaton": a, "from": s, "to": d} for t, a, s, d in cex.events],
        "robustness": float(cex.robustness),
        "explanation": cex.explanation,
        **({"evidence": evidence_to_dict(cex.evidence)} if cex.evidence is not None else {}),
        **({"inputs": {k: _signal_json(v) for k, v in cex.inputs.items()}} if cex.inputs else {}),
        **({"may": {"policy": cex.may, "seed": int(cex.seed)}} if cex.may != "earliest" else {}),
        **({"start_modes": list(cex.start_modes)} if cex.start_modes else {}),
    }


def evidence_to_dict(evidence: Evidence) -> dict:
    return {
        "method": evidence.method.value,
        "time": [float(evidence.time[0]), float(evidence.time[1])],
        "state": {name: [float(lo), float(hi)] for name, (lo, hi) in evidence.state.items()},
        "modes": evidence.modes,
        "summary": evidence.summary,
    }


def write_counterexample(path: str | os.PathLike[str], cex: Counterexample, spec_path: str | os.PathLike[str]) -> None:
    """Write ``cex`` as JSON, whole or not at all; raises ValueError for non-finite numbers."""
    try:
        text = json.dumps(counterexample_to_dict(cex, spec_path), indent=1, allow_nan=False)
    except ValueError:
        raise ValueError(f"counterexample of {cex.property!r} has a non-finite number; not written") from None
    atomic_write_text(path, text + "\n")


# ---------------------------------------------------------------- reading


def read_counterexample(path: str | os.PathLike[str]) -> CounterexampleFile:
    """Read and check a counterexample file; raises ``CounterexampleFileError``."""
    where = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as handle:
            text = handle.read()
    except OSError as exc:
        raise CounterexampleFileError(f"cannot read counterexample {where}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise CounterexampleFileError(f"counterexample {where} is not UTF-8 text") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise CounterexampleFileError(
            f"counterexample {where} is not JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})"
        ) from None
    except (ValueError, RecursionError) as exc:  # a 5000-digit integer; brackets nested 100,000 deep
        raise CounterexampleFileError(f"counterexample {where} is not usable JSON: {exc}") from None
    return CounterexampleFile(*_from_dict(data, where))


def _from_dict(data: object, where: str) -> tuple[str, Counterexample]:
    def bad(message: str) -> CounterexampleFileError:
        return CounterexampleFileError(f"counterexample {where}: {message}")

    if not isinstance(data, dict):
        raise bad(f"expected a JSON object, got {_type(data)}")
    required = ("spec", "property", "kind", "initial", "params", "until", "time", "events", "robustness", "explanation")
    missing = [k for k in required if k not in data]
    if missing:
        raise bad(f"missing key{'s' if len(missing) > 1 else ''} {', '.join(repr(k) for k in missing)}")

    def string(key: str, value: object) -> str:
        if not isinstance(value, str):
            raise bad(f"{key!r} must be a string, got {_type(value)}")
        return value

    def number(key: str, value: object) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise bad(f"{key!r} must be a number, got {_type(value)}")
        try:
            x = float(value)
        except OverflowError:  # a JSON integer beyond any double
            x = math.inf
        if not math.isfinite(x):
            shown = repr(value) if len(repr(value)) <= 24 else repr(value)[:12] + "..." + repr(value)[-6:]
            raise bad(f"{key!r} must be a finite number, got {shown}")
        return x

    def numbers(key: str, value: object) -> dict[str, float]:
        if not isinstance(value, dict):
            raise bad(f"{key!r} must be an object of name: number, got {_type(value)}")
        return {name: number(f"{key}.{name}", x) for name, x in value.items()}

    def signals(key: str, value: object) -> dict[str, float | Pieces]:
        """name: a number (a constant signal) or [[from, value], ...] (piecewise constant, from 0)."""
        if not isinstance(value, dict):
            raise bad(f"{key!r} must be an object of name: signal, got {_type(value)}")
        out: dict[str, float | Pieces] = {}
        for name, x in value.items():
            if not isinstance(x, list):
                out[name] = number(f"{key}.{name}", x)
                continue
            pieces = []
            for k, piece in enumerate(x):
                if not (isinstance(piece, list) and len(piece) == 2):
                    raise bad(f"{key}.{name}[{k}] must be [from, value], got {_type(piece)}")
                pieces.append((number(f"{key}.{name}[{k}][0]", piece[0]), number(f"{key}.{name}[{k}][1]", piece[1])))
            starts = [t for t, _ in pieces]
            if not pieces or starts[0] != 0 or starts != sorted(set(starts)):
                raise bad(f"{key}.{name} must start at 0 and increase: {starts}")
            out[name] = tuple(pieces)
        return out

    def may_policy(value: object) -> tuple[str, int]:
        """{"policy": one of MAY_POLICIES, "seed": an integer}: the may-jump policy of the run."""
        if not isinstance(value, dict) or set(value) != {"policy", "seed"}:
            raise bad(f"'may' must be an object with 'policy' and 'seed', got {_type(value)}")
        policy = string("may.policy", value["policy"])
        if policy not in MAY_POLICIES:
            raise bad(f"'may.policy' must be one of {', '.join(MAY_POLICIES)}, got {policy!r}")
        seed = value["seed"]
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise bad(f"'may.seed' must be a non-negative integer, got {_type(seed)}")
        return policy, seed

    spec = string("spec", data["spec"])
    kind = string("kind", data["kind"])
    if kind not in KINDS:
        raise bad(f"'kind' must be one of {', '.join(KINDS)}, got {kind!r}")
    until = number("until", data["until"])
    if until < 0:
        raise bad(f"'until' must be >= 0, got {until:g}")
    if not isinstance(data["events"], list):
        raise bad(f"'events' must be a list, got {_type(data['events'])}")
    events = []
    for i, ev in enumerate(data["events"]):
        if not isinstance(ev, dict):
            raise bad(f"events[{i}] must be an object, got {_type(ev)}")
        lost = [k for k in ("time", "automaton", "from", "to") if k not in ev]
        if lost:
            raise bad(f"events[{i}] is missing {', '.join(repr(k) for k in lost)}")
        events.append(
            (
                number(f"events[{i}].time", ev["time"]),
                string(f"events[{i}].automaton", ev["automaton"]),
                string(f"events[{i}].from", ev["from"]),
                string(f"events[{i}].to", ev["to"]),
            )
        )
    evidence = None
    if "evidence" in data:
        ev = data["evidence"]
        if not isinstance(ev, dict):
            raise bad(f"'evidence' must be an object, got {_type(ev)}")
        lost = [k for k in ("method", "time", "state", "modes", "summary") if k not in ev]
        if lost:
            raise bad(f"'evidence' is missing {', '.join(repr(k) for k in lost)}")

        def pair(key: str, value: object) -> tuple[float, float]:
            if not isinstance(value, list) or len(value) != 2:
                raise bad(f"{key!r} must be a list of two numbers, got {_type(value)}")
            return number(key, value[0]), number(key, value[1])

        if not isinstance(ev["state"], dict):
            raise bad(f"'evidence.state' must be an object, got {_type(ev['state'])}")
        method_text = string("evidence.method", ev["method"])
        if method_text not in METHODS:
            raise bad(f"'evidence.method' must be one of {', '.join(METHODS)}, got {method_text!r}")
        method = EvidenceMethod(method_text)
        evidence = Evidence(
            method=method,
            time=pair("evidence.time", ev["time"]),
            state={name: pair(f"evidence.state.{name}", x) for name, x in ev["state"].items()},
            modes=string("evidence.modes", ev["modes"]),
            summary=string("evidence.summary", ev["summary"]),
        )
    policy = may_policy(data["may"]) if "may" in data else ("earliest", 0)
    cex = Counterexample(
        property=string("property", data["property"]),
        kind=PropertyKind(kind),
        initial=numbers("initial", data["initial"]),
        params=numbers("params", data["params"]),
        until=until,
        time=number("time", data["time"]),
        events=tuple(events),
        robustness=number("robustness", data["robustness"]),
        explanation=string("explanation", data["explanation"]),
        evidence=evidence,
        inputs=signals("inputs", data["inputs"]) if "inputs" in data else {},
        may=policy[0],
        seed=policy[1],
        start_modes=_start_modes(data.get("start_modes", [])),
    )
    return spec, cex


def _start_modes(value: object) -> tuple[str, ...]:
    """``start_modes``: a list of mode names, one per automaton."""
    if not isinstance(value, list) or not all(isinstance(m, str) for m in value):
        raise CounterexampleFileError(f"'start_modes' must be a list of mode names, not {_type(value)}")
    return tuple(value)


def _type(value: object) -> str:
    if value is None:
        return "null"
    return {bool: "a boolean", int: "a number", float: "a number", str: "a string", list: "a list", dict: "an object"}.get(
        type(value), type(value).__name__
    )


# ---------------------------------------------------------------- replay


def replay_property(model: Subject, cex: Counterexample) -> Property:
    """The property ``cex`` is about, checked against the spec; raises ``CounterexampleFileError``."""
    for p in model.system.properties:
        if p.name == cex.property:
            if p.kind is not cex.kind:
                raise CounterexampleFileError(
                    f"the counterexample is for {cex.kind.value} property {cex.property!r}, but the spec's {cex.property!r} is {p.kind.value}"
                )
            return p
    known = ", ".join(p.name for p in model.system.properties) or "none"
    raise CounterexampleFileError(f"the spec has no property {cex.property!r} (properties: {known})")


def replay_options(cex: Counterexample, options: SimOptions) -> SimOptions:
    """The options of a replay run: the user's, until the recorded end, sampled like the falsifier
    unless the user chose a sample interval."""
    dt = options.dt if options.dt is not None else sample_interval(cex.until)
    return SimOptions(
        until=cex.until,
        rtol=options.rtol,
        atol=options.atol,
        method=options.method,
        dt=dt,
        max_jumps_per_instant=options.max_jumps_per_instant,
        zeno_window=options.zeno_window,
        inputs=replay_signals(cex),
        may=cex.may,
        seed=cex.seed,
        start_modes=cex.start_modes,
    )


def replay_signals(cex: Counterexample) -> tuple:
    """The inputs' signals the counterexample's run had (``SimOptions.inputs``)."""
    return tuple((name, signal_expr(value)) for name, value in cex.inputs.items())


def _signal_json(value: float | Pieces) -> float | list[list[float]]:
    return float(value) if isinstance(value, (int, float)) else [[float(t), float(v)] for t, v in value]


def check_replay(model: Subject, cex: Counterexample, run: Run, options: SimOptions) -> tuple[bool, str]:
    """Whether ``run`` (simulated with ``options`` from ``cex``) reproduces ``cex``, and a line saying so.

    Reproduced: the same jumps in the same order, each within 1e-6 of its recorded time, and
    the property fails (is hit, for reachable) at the recorded time, to within one sample
    interval of the falsifier (``until / 2000``) plus 1e-6.
    """
    prop = replay_property(model, cex)
    problems = []
    recorded = [(a, s, d) for _, a, s, d in cex.events]
    got = [(e.automaton, e.source, e.target) for e in run.events]
    if recorded != got:
        i = next((k for k, (x, y) in enumerate(zip(recorded, got, strict=False)) if x != y), min(len(recorded), len(got)))
        mine = f"{got[i][0]} {got[i][1]} -> {got[i][2]} at t = {run.events[i].time:.9g}" if i < len(got) else "no jump"
        theirs = (
            f"{recorded[i][0]} {recorded[i][1]} -> {recorded[i][2]} at t = {cex.events[i][0]:.9g}"
            if i < len(recorded)
            else "no jump"
        )
        problems.append(f"jump {i + 1} is {mine}, recorded {theirs} ({len(got)} jumps, {len(recorded)} recorded)")
    else:
        worst = max((abs(e.time - r[0]) for e, r in zip(run.events, cex.events, strict=True)), default=0.0)
        if worst > JUMP_TIME_TOLERANCE:
            problems.append(f"the jump times differ by up to {worst:.3g} (tolerance 1e-6)")
    # monitor on samples as fine as the falsifier's (re-simulate if the run was sampled coarser)
    dt = sample_interval(cex.until)
    mrun = run
    if options.dt is None or options.dt == 0 or options.dt > dt:
        fine = replay_options(
            cex,
            SimOptions(
                rtol=options.rtol,
                atol=options.atol,
                method=options.method,
                max_jumps_per_instant=options.max_jumps_per_instant,
                zeno_window=options.zeno_window,
            ),
        )
        mrun = model.simulate(set=cex.initial, params=cex.params, options=fine)
    outcome = property_outcome(mrun, prop, model.system, cex.until)
    tol = dt + JUMP_TIME_TOLERANCE * max(1.0, abs(cex.time))
    failed = outcome.holds if prop.kind is PropertyKind.REACHABLE else not outcome.holds
    verb = "reached" if prop.kind is PropertyKind.REACHABLE else "violated"
    if not failed:
        problems.append(f"property {prop.name} is not {verb} ({outcome.explanation})")
    elif abs(outcome.instant - cex.time) > tol:
        problems.append(f"property {prop.name} is {verb} at t = {outcome.instant:.6g}, recorded t = {cex.time:.6g}")
    if problems:
        return False, "replay does NOT reproduce: " + "; ".join(problems)
    jumps = f"the {len(got)} recorded jumps" if len(got) != 1 else "the recorded jump"
    return (
        True,
        f"replay: reproduced {jumps} (times within 1e-6); property {prop.name} is {verb} at t = {outcome.time:.6g} as recorded",
    )
