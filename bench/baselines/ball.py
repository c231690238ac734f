"""The bouncing ball of bench/specs/ball20.ha written by hand with scipy: state h, v."""

from __future__ import annotations

import numpy as np

from .segments import until_event

G, E = 9.81, 0.9


def rhs(t, s):
    return [s[1], -G]


def simulate(h0: float = 10.0, v0: float = 0.0, *, until: float = 23.8):
    t, s = 0.0, np.array([h0, v0])
    bounces = 0
    while True:
        t, s, hit = until_event(rhs, t, s, until, lambda t, s: s[0], direction=-1.0)
        if not hit:
            return t, s, bounces
        s = np.array([0.0, -E * s[1]])
        bounces += 1
