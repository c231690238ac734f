"""Sample points of a spec's initial set and parameter ranges, for soundness tests of proofs."""

from __future__ import annotations

import random

import hybridlang


def corners_and_random(m: hybridlang.Model, count: int, seed: int) -> list[tuple[dict, dict]]:
    """(initial values, parameter values) pairs: the corners of the box first, then random points."""
    system = m.system
    boxes = [(v.name, v.initial_set, "var") for v in system.variables if v.initial_set is not None]
    boxes += [(p.name, p.range, "param") for p in system.parameters.values() if p.range is not None]
    rng = random.Random(seed)
    points = []
    corners = min(2 ** len(boxes), count)
    for k in range(count):
        point = {}
        for i, (name, box, _) in enumerate(boxes):
            lo, hi = box.low.value, box.high.value
            point[name] = (hi if k >> i & 1 else lo) if k < corners else rng.uniform(lo, hi)
        points.append(
            (
                {n: x for (n, _, kind), x in zip(boxes, point.values(), strict=True) if kind == "var"},
                {n: x for (n, _, kind), x in zip(boxes, point.values(), strict=True) if kind == "param"},
            )
        )
    return points
