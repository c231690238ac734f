#!/usr/bin/env python3
"""A survey of others' SpaceEx models: every .xml of each corpus (a checkout of a public
repository, kept outside this one) imported unchanged with ``hybridlang import`` (with its
.cfg when it has one; without, the variables the import finds unbounded are given 0 by
``--initially``, as the corpora's own tools give their initial sets outside the model), the
result compiled, and the models whose .cfg has a ``forbidden`` set checked briefly. Each failure
is classified (the patterns below): a right refusal, a broken model, or a gap of ours. Writes
verification/spaceex/SURVEY.md (whole or not at all).

    python verification/spaceex/survey.py OWNER/REPO=CHECKOUT [...] [--seconds S]

Models are named by their repository and their path in it.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

import hybridlang  # noqa: E402
from hybridlang.atomic import atomic_write_text  # noqa: E402
from hybridlang.errors import SpecError  # noqa: E402
from hybridlang.frontend.spaceex import import_spaceex  # noqa: E402

# (pattern of the message, class, why)
CLASSES = [
    (r"this is not an SX file|not well-formed XML", "not a model", "not an SX model (another XML file, or an empty one)"),
    (r"which component is the system", "right refusal", "several root components and no .cfg to name the system"),
    (r"no component '.*' in the SX file", "broken model", "binds a component the file does not hold"),
    (r"is not a parameter of component", "broken model", "uses a name its component does not declare"),
    (
        r"no automaton '.*' in the system|no variable or constant '.*' in the system",
        "broken model",
        "its .cfg names what the model has not",
    ),
    (
        r"gives no flow for|is assigned, but no location gives its flow",
        "right refusal",
        "a variable changes freely where it has no flow",
    ),
    (r"bounded by no invariant", "right refusal", "an input with no bounds in the model (its tool gives them elsewhere)"),
    (r"has no value: map it", "right refusal", "a constant with no value in the model or .cfg"),
    (r"bounded on one side only", "right refusal", "an unbounded nondeterministic reset"),
    (r"unexpected character '\['", "right refusal", "a look-up table (HyST's extension of the format)"),
    (
        r"the initial set gives '.*' no bounds",
        "right refusal",
        "its .cfg leaves a variable's initial value unbounded (any real in SpaceEx)",
    ),
    (r"not in every location of any automaton", "right refusal", "an input bounded in some locations only (unbounded elsewhere)"),
    (r"can only be bounded in an invariant", "right refusal", "an input in a constraint other than its bounds"),
]


NOTES = """
## Gaps this survey found, fixed (each with a small model of its own in
tests/frontend/test_spaceex_sets_inputs.py, a closed-form truth and a round trip)

- `initially` that bounds no variable directly (a disk, a triangle): a box around it by
  propagation (outward square roots), cut by the constraints themselves (examples/spaceex's
  hamiltonian_system_1, refused before).
- `initially` as a union of boxes in the same locations: the hull box cut by the disjunction,
  exactly.
- `initially` as alternatives that differ both in locations and in sets (a located refusal
  before): each set tied to its locations by an `initial` condition that tests initial modes
  (tests/frontend/test_spaceex_sets_inputs.py, a clock in two locations with different sets;
  tests/check/test_initial_modes.py for every backend).
- a controlled variable with no flow and no assignment, bounded by every invariant of one
  automaton and not by `initially`: SpaceEx lets it change freely, a disturbance; an input
  (examples/spaceex's bball_nondet_original, refused before).
- `controlled` is the component's: a variable a network declares uncontrolled but a component
  below controls is a variable (verivital/hyst:src/tests/unit/models/three_hier/tank6.xml,
  refused before).
- an input bounded differently by location (HyST's hybridized models, three refused before):
  `w` in `[lo, hi]` in a location is `lo + (hi - lo) * w_unit` there, `w_unit` in `[0, 1]`.

- a name a template reads without declaring it, which the binding network declares (CORA's
  rendezvous_nonlinear_passive_4d reads the network's `t`): the network's.
- may-jumps on shared labels under `simulate --may latest` and `--may random` (HyST's buck
  converters synchronise every transition on `hop`), tested in tests/sim/test_may_joint.py.

## Left

- a name declared nowhere (`t` in CORA's build_48, a typo in deepPHA's assignment): SpaceEx
  refuses these too; so do we, located.
- the checker fails on a model with no variables (verivital/hyst:src/tests/unit/models/
  no_vars_check/discrete.xml: `ValueError` in reach), outside the importer.
- models without a .cfg are imported with every unbounded variable at 0 (`--initially`): their
  tools give the initial sets elsewhere (CORA's in MATLAB scripts).
"""


def classify(message: str) -> tuple[str, str]:
    for pattern, kind, why in CLASSES:
        if re.search(pattern, message):
            return kind, why
    return "gap", message


def unbounded(message: str) -> str | None:
    found = re.search(r"the initial set gives '([^']+)' no bounds", message)
    return found.group(1) if found else None


def import_model(xml: Path) -> tuple[str | None, str, str]:
    """(text or None, the message, how it was imported)."""
    cfg = xml.with_suffix(".cfg")
    given: list[str] = []
    for _ in range(400):
        overrides = {"initially": " & ".join(given)} if given else {}
        try:
            text = import_spaceex(xml, cfg if cfg.exists() else None, overrides)
            how = ("with its .cfg" if cfg.exists() else "no .cfg") + (f", --initially for {len(given)}" if given else "")
            return text, "", how
        except SpecError as exc:
            message = exc.diagnostics[0].message
            name = unbounded(message)
            if name is None or cfg.exists() or f"{name} == 0" in given:
                return None, message, "with its .cfg" if cfg.exists() else "no .cfg"
            given.append(f"{name} == 0")
    return None, "too many unbounded variables", "no .cfg"


def survey(repo: str, checkout: Path, seconds: float) -> list[tuple[str, ...]]:
    rows = []
    for xml in sorted(checkout.rglob("*.xml")):
        where = f"{repo}:{xml.relative_to(checkout).as_posix()}"
        text, message, how = import_model(xml)
        if text is None:
            kind, why = classify(message)
            rows.append((where, how, kind, why if kind != "gap" else message[:160], ""))
            continue
        try:
            model = hybridlang.loads(text, name=xml.stem + ".ha")
        except SpecError as exc:
            rows.append((where, how, "gap", "imported, does not compile: " + exc.diagnostics[0].message[:120], ""))
            continue
        verdict = ""
        if any(p.name == "forbidden" for p in model.system.properties):
            try:
                results = model.check(properties=["forbidden"], timeout=seconds / 4, seed=1)
                verdict = f"forbidden: {results[0].verdict.value}"
            except Exception as exc:  # noqa: BLE001 - a checker's failure is a finding of the survey
                verdict = f"forbidden: the checker failed ({type(exc).__name__}: {str(exc)[:60]})"
        rows.append((where, how, "imported", "", verdict))
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("corpus", nargs="+", help="OWNER/REPO=CHECKOUT")
    parser.add_argument("--seconds", type=float, default=8.0, help="the check of each model's forbidden set")
    args = parser.parse_args()
    started = time.process_time()
    out = [
        "# Others' SpaceEx models: a survey of the import",
        "",
        "Written by `python verification/spaceex/survey.py` (its docstring says how).",
    ]
    counts = []
    table = ["| model | import | result | why | check |", "|---|---|---|---|---|"]
    for item in args.corpus:
        repo, _, folder = item.partition("=")
        rows = survey(repo, Path(folder), args.seconds)
        tally = {
            k: sum(1 for r in rows if r[2] == k) for k in ("imported", "right refusal", "broken model", "not a model", "gap")
        }
        counts.append(f"| {repo} | {len(rows)} | " + " | ".join(str(v) for v in tally.values()) + " |")
        table += ["| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |" for row in rows]
    out += [
        "",
        "| corpus | .xml files | imported | right refusals | broken models | not models | gaps left |",
        "|---|---|---|---|---|---|---|",
    ]
    out += counts + [NOTES, "## Every model", "", *table, "", f"{time.process_time() - started:.0f} s of CPU.", ""]
    atomic_write_text(ROOT / "verification" / "spaceex" / "SURVEY.md", "\n".join(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
