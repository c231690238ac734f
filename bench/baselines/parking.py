"""Parallel parking (specs/parking_ideal.ha, specs/parking.ha) written by hand with scipy.

State (the spec's variable order): u1, u2, a1, a2, dir, goal, x, y, phi, and for PD wheels
e1, e2, v1, v2. Phases: Steering, Moving, a left turn at C, Moving, a right turn at E,
Moving, braking; the commands stop at 0 (ideal wheels: the robot is then at rest).
"""

from __future__ import annotations

import math

import numpy as np

from .segments import until_event

B, V_D, V0, LAM = 0.5, 3.0, 0.0, 1.0
R = 3 * B  # turn ratio 2: R = (2 + 1) / (2 - 1) b
SPLIT = B / R
KP, KD = 100.0, 20.0
H_AC, H_CE, H_EG = math.atan2(0, 20), math.atan2(6, -6), math.atan2(8, 0)
D_C = R * math.tan(abs(H_CE - H_AC) / 2)
D_E = R * math.tan(abs(H_EG - H_CE) / 2)
T_C = (20 - D_C * math.cos(H_AC), 0 - D_C * math.sin(H_AC))
T_E = (14 - D_E * math.cos(H_CE), 6 - D_E * math.sin(H_CE))
BRAKE = V_D**2 / (2 * LAM)
K_G = (14 - BRAKE * math.cos(H_EG), 14 - BRAKE * math.sin(H_EG))


def rhs_ideal(t, s):
    u1, u2, a1, a2, _dir, _goal, _x, _y, phi = s
    v, w = (u1 + u2) / 2, (u1 - u2) / (2 * B)
    return [a1, a2, 0.0, 0.0, 0.0, 0.0, v * math.cos(phi), v * math.sin(phi), w]


def rhs_pd(t, s):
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


def past(point, heading):
    return lambda t, s: (s[6] - point[0]) * math.cos(heading) + (s[7] - point[1]) * math.sin(heading)


def simulate(x0: float = 0.0, y0: float = 0.0, phi0: float = 0.0, *, pd: bool = False, until: float = 20.0):
    rhs = rhs_pd if pd else rhs_ideal
    s = np.array([V0, V0, LAM, LAM, 1.0, 0.0, x0, y0, phi0] + ([0.0, 0.0, V0, V0] if pd else []))
    t = 0.0
    # Steering until the mean command reaches v_d
    t, s, hit = until_event(rhs, t, s, until, lambda t, s: (s[0] + s[1]) / 2 - V_D)
    if not hit:
        return t, s
    s[0] = s[1] = V_D
    s[2] = s[3] = 0.0
    for point, leg, turn_dir, goal in ((T_C, H_AC, 1.0, H_CE), (T_E, H_CE, -1.0, H_EG)):
        t, s, hit = until_event(rhs, t, s, until, past(point, leg))  # Moving to the turning point
        if not hit:
            return t, s
        s[0], s[1] = V_D * (1 + turn_dir * SPLIT), V_D * (1 - turn_dir * SPLIT)
        s[4], s[5] = turn_dir, goal
        t, s, hit = until_event(rhs, t, s, until, lambda t, s: s[4] * (s[8] - s[5]))  # Turning
        if not hit:
            return t, s
        s[0] = s[1] = V_D
    t, s, hit = until_event(rhs, t, s, until, past(K_G, H_EG))  # Moving to the brake point
    if not hit:
        return t, s
    s[2] = s[3] = -LAM
    t, s, hit = until_event(rhs, t, s, until, lambda t, s: s[0], direction=-1.0)  # braking
    if not hit:
        return t, s
    s[0] = s[1] = s[2] = s[3] = 0.0
    if not pd:
        return t, s  # ideal wheels: every derivative is 0, the robot is at rest
    return until_event(rhs, t, s, until)[:2]  # the wheel loops settle until the end time
