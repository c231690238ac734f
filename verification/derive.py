#!/usr/bin/env python3
"""Where the campaign's truths come from: closed forms checked against the simulator, and the
numerical bounds of the tasks that have no closed form.

    python verification/derive.py [TOPIC ...]     (topics: the functions named derive_*)

Closed forms are the derivations written in the task specs, evaluated here in plain floats and
compared with ``hybridlang simulate`` at the corners of the initial sets. The numerical bounds
(the PD robots, Van der Pol) are maxima over the corners and a grid of the initial box; Van
der Pol is integrated with scipy alone, independently of hybridlang. Nothing here decides a
verdict: the expectations live in manifest.toml.
"""

from __future__ import annotations

import itertools
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

import hybridlang  # noqa: E402

DEG = math.pi / 180


def load(rel: str):
    return hybridlang.load(REPO / rel, allow_imports_outside=True)


def grid(*axes):
    return list(itertools.product(*axes))


# ---------------------------------------------------------------- the paper's robots


def parking_final_x(x0, y0, p0, R=1.5):
    """Ideal wheels: x at rest (specs/lib/parking_planner.ha, verification/tasks/parking_tight.ha)."""
    tcx = 20 - R * math.tan(3 * math.pi / 8)
    d = y0 + (tcx - x0) * math.tan(p0) + R * (math.cos(p0) - 1 - math.sin(p0))
    return 14 + d / 2


PARK_BOX = ((-0.05, 0.05), (-0.05, 0.05), (-0.5 * DEG, 0.5 * DEG))


def derive_parking_ideal():
    m = load("specs/parking_ideal.ha")
    worst = 0.0
    for c in grid(*PARK_BOX):
        run = m.simulate(set=dict(x=c[0], y=c[1], phi=c[2]), until=16)
        closed = parking_final_x(*c)
        worst = max(worst, abs(closed - 14))
        print(
            f"  corner {c[0]:+.2f} {c[1]:+.2f} {c[2] / DEG:+.1f} deg: closed form x - 14 = {closed - 14:+.7f}, "
            f"simulated {run.values['x'] - 14:+.7f} ({run.status.value} at t = {run.time:.4f}), y - 14 = {run.values['y'] - 14:+.1e}"
        )
    print(f"  worst |x - 14| at rest: {worst:.7f}")


def _parks_margin(m, point, tol_y=0.05, tol_phi=0.03, within=16):
    """Smallest |x - 14| over the samples in Stationary with the y and phi conditions met."""
    run = m.simulate(set=dict(x=point[0], y=point[1], phi=point[2]), until=within, dt=0.001)
    s = run.samples
    st = np.array([md == "Stationary" for md in s.mode_of("Controller")])
    ok = st & (np.abs(s["y"] - 14) <= tol_y) & (np.abs(s["phi"] - math.pi / 2) <= tol_phi)
    return (float(np.abs(s["x"][ok] - 14).min()) if ok.any() else math.inf), run


def derive_parking_pd():
    m = load("specs/parking.ha")
    rows = []
    corners = grid(*PARK_BOX)
    inner = grid(*(np.linspace(lo, hi, 5) for lo, hi in PARK_BOX))
    phi_lo, phi_hi, car_gap, y_max = math.inf, -math.inf, math.inf, -math.inf
    for c in dict.fromkeys(corners + inner):
        e, run = _parks_margin(m, c)
        rows.append((e, c))
        s = run.samples
        phi_lo, phi_hi = min(phi_lo, s["phi"].min()), max(phi_hi, s["phi"].max())
        y_max = max(y_max, s["y"].max())
        # distance (sup norm) to the parked cars' boxes of parking_task.ha
        for xlo, xhi in ((15, 17), (11, 13)):
            dx = np.maximum(np.maximum(xlo - s["x"], s["x"] - xhi), 0)
            dy = np.maximum(np.maximum(7 - s["y"], s["y"] - 14), 0)
            car_gap = min(car_gap, float(np.maximum(dx, dy).min()))
    rows.sort(reverse=True)
    for e, c in rows[:4]:
        print(f"  min |x - 14| in Stationary = {e:.5f} at ({c[0]:+.3f}, {c[1]:+.3f}, {c[2] / DEG:+.2f} deg)")
    print(
        f"  nominal: {_parks_margin(m, (0, 0, 0))[0]:.5f}; phi in [{phi_lo:.4f}, {phi_hi:.4f}] (heading_bounds: [-0.05, 2.53]); "
        f"closest approach to a parked car {car_gap:.3f} m; max y {y_max:.4f}"
    )


def derive_following():
    for rel in ("specs/following_ideal.ha", "specs/following.ha"):
        m = load(rel)
        y_min, worst_conv, landing = math.inf, -math.inf, []
        for x0 in np.linspace(5, 9, 41):
            run = m.simulate(set=dict(x=float(x0)), until=10, dt=0.001)
            s = run.samples
            y_min = min(y_min, s["y"].min())
            ctrl = s.mode_of("Controller")
            st = np.array([md == "Stationary" for md in ctrl])
            t = s.time
            ok = st & (np.abs(s["y"] - s["x"]) <= 0.5) & (np.abs(s["phi"] - math.pi / 4) <= 0.03) & (t <= 8)
            worst_conv = max(worst_conv, t[ok].min() if ok.any() else math.inf)
            mv = np.array([md == "Moving" for md in ctrl]) & (np.abs(s["y"] - s["x"]) <= 0.01)
            landing.append(t[mv].min() if mv.any() else math.inf)
        print(
            f"  {rel}: min y = {y_min:.4f} (stays_above: >= -3.5); converges by t = {worst_conv:.4f} (within 8); "
            f"first Moving with |y - x| <= 0.01 at t = {min(landing):.4f} (x0 = 5) .. {max(landing):.4f}"
        )
    x0 = 5
    t_land = 1 + 1.5 * (225 * DEG) / 5 + ((3 + x0) / math.sqrt(2) - 1.5) / 5 + 1.5 * (math.pi / 2) / 5
    print(f"  closed form (ideal wheels, x0 = 5): on the path at t = {t_land:.4f}; min y = 1 - 2.5 - 1.5 = -3.0")


# ---------------------------------------------------------------- the other tasks


def derive_ball():
    g = 9.81
    m = load("verification/tasks/ball.ha")
    for h0, c in grid((9.5, 10), (0.7, 0.8)):
        t1 = math.sqrt(2 * h0 / g)
        run = m.simulate(set=dict(h=h0), params=dict(c=c), until=5, dt=0.0005)
        s = run.samples
        after = s.time >= 2
        print(
            f"  h0 = {h0}, c = {c}: t1 = {t1:.5f} (sim {run.events[0].time:.5f}); apex 2 = {c * c * h0:.4f} "
            f"(sim max h for t >= 2: {s['h'][after].max():.4f}); impacts up to 5: {len(run.events)}"
        )


def derive_drag_ball():
    g, k = 9.81, 0.05
    V = math.sqrt(g / k)
    m = load("verification/tasks/drag_ball.ha")
    for H, c in grid((4.9, 5.1), (0.75, 0.85)):
        t1 = (V / g) * math.acosh(math.exp(k * H))
        u = V * math.sqrt(1 - math.exp(-2 * k * H))
        apex2 = math.log(1 + (c * u / V) ** 2) / (2 * k)
        run = m.simulate(set=dict(h=H), params=dict(c=c), until=3, dt=0.0005)
        s = run.samples
        print(
            f"  H = {H}, c = {c}: t1 = {t1:.5f} (sim {run.events[0].time:.5f}), impact speed {u:.5f} (sim {-s['v'].min():.5f}), "
            f"apex 2 = {apex2:.5f} (sim {s['h'][s.time >= 1.5].max():.5f}), jumps up to 3: {len(run.events)}"
        )


def derive_thermostat():
    m = load("verification/tasks/thermostat.ha")
    for x0, k in grid((19.5, 20.5), (0.09, 0.11)):
        t0 = math.log(x0 / 18) / k
        run = m.simulate(set=dict(x=x0), params=dict(k=k), until=20, dt=0.001)
        s = run.samples
        print(
            f"  x0 = {x0}, k = {k}: first switch {t0:.4f} (sim {run.events[0].time:.4f}); x in [{s['x'].min():.6f}, {s['x'].max():.6f}]; "
            f"jumps up to 20: {len(run.events)}"
        )


def derive_water_tank():
    m = load("verification/tasks/water_tank.ha")
    for y0 in (1.0, 1.5, 2.0):
        run = m.simulate(set=dict(y=y0), until=28, dt=0.001)
        times = ", ".join(f"{e.time:.4f}" for e in run.events)
        print(
            f"  y0 = {y0}: jumps at {times} (closed form {10 - y0}, {12 - y0}, {15.5 - y0}, {17.5 - y0}, {26.5 - y0}, ...); "
            f"y in [{run.samples['y'].min():.6f}, {run.samples['y'].max():.6f}]"
        )


def derive_vanderpol():
    from scipy.integrate import solve_ivp

    def f(_t, s):
        x, y = s
        return [y, (1 - x * x) * y - x]

    xs = np.linspace(1.25, 1.55, 41)
    ys = np.linspace(2.35, 2.45, 41)
    t = np.linspace(0, 7, 70001)
    peaks = []
    for x0, y0 in itertools.product(xs, ys):
        sol = solve_ivp(f, (0, 7), [x0, y0], method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
        yy = sol.sol(t)[1]
        k = int(yy.argmax())
        peaks.append((float(yy[k]), float(x0), float(y0), float(t[k])))
    peaks.sort()
    lo, hi = peaks[0], peaks[-1]
    print(
        f"  max y over t in [0, 7]: {hi[0]:.5f} at x0 = {hi[1]}, y0 = {hi[2]}, t = {hi[3]:.3f}; "
        f"the smallest peak {lo[0]:.5f} at x0 = {lo[1]}, y0 = {lo[2]}"
    )
    for level in (2.6786, 2.67865, 2.67866):
        above = [p for p in peaks if p[0] >= level]
        where = f"x0 >= {min(p[1] for p in above):.4f}, y0 >= {min(p[2] for p in above):.4f}" if above else "none"
        print(f"  peaks >= {level}: {len(above)} of {len(peaks)} grid points ({where})")


def main(argv: list[str]) -> int:
    topics = {name[len("derive_") :]: fn for name, fn in globals().items() if name.startswith("derive_")}
    chosen = argv or list(topics)
    for name in chosen:
        if name not in topics:
            print(f"derive.py: no topic {name!r} (topics: {', '.join(topics)})", file=sys.stderr)
            return 2
        print(f"== {name}")
        topics[name]()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
