"""Dynamic path following with PD wheels (specs/following.ha) written by hand with scipy.

State (the spec's variable order): u1, u2, a1, a2, dir, goal, x, y, phi, e1, e2, v1, v2.
Phases: Steering up to v_d, at once a left turn to 135 deg, the approach until the signed
distance from y = x reaches -R, a right turn to 45 deg, along the path until x = 12, braking.
"""

from __future__ import annotations

import math

import numpy as np

from .segments import until_event

B, V_D, V0, LAM = 0.5, 5.0, 0.0, 5.0
R = 3 * B
SPLIT = B / R
KP, KD = 100.0, 20.0
PATH = math.atan2(1, 1)
APPROACH = PATH + math.pi / 2
X_BRAKE = 12.0
SCENARIOS = {"Pa": (5.0, 1.0, -math.pi / 2), "Pb": (7.0, 1.0, -math.pi / 2), "Pc": (9.0, 1.0, -math.pi / 2)}


def rhs(t, s):
    u1, u2, a1, a2, _dir, _goal, _x, _y, phi, e1, e2, v1, v2 = s
    v, w = (v1 + v2) / 2, (v1 - v2) / (2 * B)
    return [
        a1,
        a2,
        0.0,
        0.0,
        0.0,
        0.0,
        v * math.cos(phi),
        v * math.sin(phi),
        w,
        v1 - u1,
        v2 - u2,
        a1 - KD * (v1 - u1) - KP * e1,
        a2 - KD * (v2 - u2) - KP * e2,
    ]


def turning(t, s):
    return s[4] * (s[8] - s[5])


def simulate(x0: float, y0: float, phi0: float, *, until: float = 10.0):
    s = np.array([V0, V0, LAM, LAM, 1.0, 0.0, x0, y0, phi0, 0.0, 0.0, V0, V0])
    t, s, hit = until_event(rhs, 0.0, s, until, lambda t, s: (s[0] + s[1]) / 2 - V_D)  # Steering
    if not hit:
        return t, s
    s[2] = s[3] = 0.0
    s[0], s[1], s[4], s[5] = V_D * (1 + SPLIT), V_D * (1 - SPLIT), 1.0, APPROACH  # at once: turn left
    t, s, hit = until_event(rhs, t, s, until, turning)
    if not hit:
        return t, s
    s[0] = s[1] = V_D
    t, s, hit = until_event(rhs, t, s, until, lambda t, s: (s[7] - s[6]) / math.sqrt(2) + R)  # approach
    if not hit:
        return t, s
    s[0], s[1], s[4], s[5] = V_D * (1 - SPLIT), V_D * (1 + SPLIT), -1.0, PATH  # turn right
    t, s, hit = until_event(rhs, t, s, until, turning)
    if not hit:
        return t, s
    s[0] = s[1] = V_D
    t, s, hit = until_event(rhs, t, s, until, lambda t, s: s[6] - X_BRAKE)  # along the path
    if not hit:
        return t, s
    s[2] = s[3] = -LAM
    t, s, hit = until_event(rhs, t, s, until, lambda t, s: s[0], direction=-1.0)  # braking
    if not hit:
        return t, s
    s[0] = s[1] = s[2] = s[3] = 0.0
    return until_event(rhs, t, s, until)[:2]
