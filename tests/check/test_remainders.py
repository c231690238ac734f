"""The queued Lohner deviation (check/numeric/remainders.py) and the flowpipes it carries.

Truths: exact rational propagation of deviations through interval matrices whose members are
picked adversarially (every radius pushing the same way), over more steps than the queue keeps
(so that folding into the base is exercised); and for Laub-Loomis (7 values, W = 0.05, the ARCH
instance) scipy's re-integration of sampled runs, which must lie in the flowpipe's segments,
and a bound tightened below the sampled maximum of x4, which must not be proved.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import hybridlang
from hybridlang.check.numeric import remainders
from hybridlang.check.numeric.lohner import Deviation, IMat
from hybridlang.check.numeric.remainders import Queued
from hybridlang.check.verdict import Verdict

integrate = pytest.importorskip("scipy.integrate")

SPECS = Path(__file__).resolve().parents[2] / "verification" / "arch" / "specs"


def _inside(box: IMat, exact: list[Fraction]) -> bool:
    lo, hi = box.lo, box.hi
    return all(Fraction(float(lo[i])) <= x <= Fraction(float(hi[i])) for i, x in enumerate(exact))


def _frac(m: np.ndarray) -> list:
    return [[Fraction(float(x)) for x in row] for row in m]


def _run(seed: int, steps: int, rad_scale: float):
    """Random interval maps and local boxes; the Queued and QR deviations after each step, and
    exact deviations: corners of the start box and of each local box, each step's matrix the
    member of [phi] whose radii all push the deviation's row up (E_ij = rad_ij sign(delta_j))."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 6))
    lo0, hi0 = -np.abs(rng.normal(size=n)) * 1e-3, np.abs(rng.normal(size=n)) * 1e-3
    queued, plain = Queued.from_box(lo0, hi0), Deviation.from_box(lo0, hi0)
    runs = [[Fraction(float(lo0[i] if rng.random() < 0.5 else hi0[i])) for i in range(n)] for _ in range(4)]
    checks = []
    for _ in range(steps):
        A = rng.normal(size=(n, n))
        mid = np.eye(n) + 0.1 * A
        phi = IMat(mid, np.abs(rng.normal(size=(n, n))) * rad_scale)
        llo, lhi = -np.abs(rng.normal(size=n)) * 1e-5, np.abs(rng.normal(size=n)) * 1e-5
        local = IMat.from_bounds(llo, lhi)
        queued, plain = queued.advance(phi, local), plain.advance(phi, local)
        assert queued is not None and plain is not None
        m, r = _frac(phi.mid), _frac(phi.rad)
        new_runs = []
        for delta in runs:
            sign = [1 if x >= 0 else -1 for x in delta]
            image = [sum((m[i][j] + sign[j] * r[i][j]) * delta[j] for j in range(n)) for i in range(n)]
            corner = [Fraction(float(llo[i] if rng.random() < 0.5 else lhi[i])) for i in range(n)]
            new_runs.append([a + b for a, b in zip(image, corner)])
        runs = new_runs
        checks.append((queued.hull(), plain.hull(), runs))
    return checks


@pytest.mark.parametrize("seed", range(8))
def test_every_deviation_stays_in_the_queued_hull_past_the_queue(seed):
    steps = remainders.QUEUE + 12
    for queued, _plain, runs in _run(seed, steps, 2e-3):
        for delta in runs:
            assert _inside(queued, delta)


def test_the_start_box_folded_into_the_base_is_carried_on():
    """A rotation and no local error: after QUEUE + 12 steps the start box lives in the base
    alone; every exact image of a corner of it stays inside the hull."""
    rng = np.random.default_rng(2)
    n = 4
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    queued = Queued.from_box(np.full(n, -1e-3), np.full(n, 1e-3))
    zero = IMat.from_bounds(np.zeros(n), np.zeros(n))
    corners = [[Fraction(s * 1, 1000) for s in signs] for signs in ([1, 1, 1, 1], [1, -1, 1, -1], [-1, -1, 1, 1])]
    q = _frac(Q)
    for _ in range(remainders.QUEUE + 12):
        queued = queued.advance(IMat.point(Q), zero)
        assert queued is not None
        corners = [[sum((q[i][j] * c[j] for j in range(n)), Fraction(0)) for i in range(n)] for c in corners]
        hull = queued.hull()
        assert all(_inside(hull, c) for c in corners)


def test_the_hull_is_never_wider_than_the_plain_lohner_one():
    for queued, plain, _runs in _run(11, 30, 1e-3):
        assert np.all(queued.lo >= plain.lo) and np.all(queued.hi <= plain.hi)


def test_on_a_turning_contracting_flow_the_queue_is_narrower_than_qr():
    """x' = A x with A a rotation of -I + 3 N (N the shift: all eigenvalues -1, strongly
    non-normal): after 40 steps of 0.1 the QR box wraps to 4.5 times the queued hull."""
    from scipy.linalg import expm

    rng = np.random.default_rng(0)
    n = 7
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    P = expm(0.1 * (Q @ (-np.eye(n) + np.diag(np.full(n - 1, 3.0), 1)) @ Q.T))
    queued = Queued.from_box(np.full(n, -1e-4), np.full(n, 1e-4))
    plain = Deviation.from_box(np.full(n, -1e-4), np.full(n, 1e-4))
    for _ in range(40):
        phi = IMat(P, np.full((n, n), 1e-4))
        local = IMat.from_bounds(np.full(n, -1e-6), np.full(n, 1e-6))
        queued, plain = queued.advance(phi, local), plain.advance(phi, local)
    assert float(np.max(queued.hull().rad)) * 4 < float(np.max(plain.hull().rad))


def _lalo(_t, x):
    x1, x2, x3, x4, x5, x6, x7 = x
    return [
        1.4 * x3 - 0.9 * x1,
        2.5 * x5 - 1.5 * x2,
        0.6 * x7 - 0.8 * x2 * x3,
        2 - 1.3 * x3 * x4,
        0.7 * x1 - x4 * x5,
        0.3 * x1 - 3.1 * x6,
        1.8 * x6 - 1.5 * x2 * x7,
    ]


CENTRE = np.array([1.2, 1.05, 1.5, 2.4, 1.0, 0.1, 0.45])


def _lalo_starts(w: float, count: int) -> list[np.ndarray]:
    rng = np.random.default_rng(5)
    corners = [CENTRE + w * np.array([1 if k >> i & 1 else -1 for i in range(7)]) for k in range(0, 128, 9)]
    return corners + [CENTRE + rng.uniform(-w, w, size=7) for _ in range(count)]


def test_laub_loomis_w005_flowpipe_holds_every_scipy_run_and_a_tightened_bound_is_not_proved():
    text = (SPECS / "lalo_w005.ha").read_text()
    starts = _lalo_starts(0.05, 8)
    times = np.linspace(0.0, 20.0, 401)
    runs = [integrate.solve_ivp(_lalo, (0, 20), s, t_eval=times, rtol=1e-11, atol=1e-13, method="DOP853").y.T for s in starts]
    sampled_max = max(float(r[:, 3].max()) for r in runs)
    tight = f"property tight: always x4 < {sampled_max - 1e-4!r} within 20\n"
    model = hybridlang.loads(text + tight, name="lalo_w005_tight.ha")
    res = model.check(method="reach", max_boxes=1, flowpipe=True)
    verdicts = {r.name: r for r in res}
    assert verdicts["safe"].verdict is Verdict.PROVED, verdicts["safe"].reason
    assert verdicts["tight"].verdict is not Verdict.PROVED
    pipe = res.flowpipe
    assert pipe is not None
    lo = np.array([s.t[0] for s in pipe.segments])
    hi = np.array([s.t[1] for s in pipe.segments])
    names = [f"x{i}" for i in range(1, 8)]
    checked = 0
    for run in runs:
        for t, u in zip(times, run):
            for i in np.flatnonzero((lo <= t) & (t <= hi)).tolist():
                box = pipe.segments[i].box
                for name, value in zip(names, u):
                    a, b = box[name]
                    assert a - 1e-9 <= value <= b + 1e-9, (name, t, value, (a, b))
                checked += 1
    assert checked > 5000


def test_a_step_whose_error_per_unit_time_does_not_fall_with_it_is_held():
    """LALO W = 0.1 at order 3 in the values: the core step's error per unit time stays 1.2e-2
    (the truncation in the values, proportional to the step) while the step shrinks from 0.044
    to the floor 0.001. The step control goes back to where the shrinking began and holds it;
    an error that falls with the step (the time's truncation, as h^7) keeps shrinking it."""
    from hybridlang.check.reach.options import ReachOptions
    from hybridlang.check.reach.stepping import Stepper

    def stepper() -> Stepper:
        s = Stepper.__new__(Stepper)
        s.opt, s._shrunk, s._hold = ReachOptions(), None, None
        return s

    flat, h = stepper(), 0.044
    for _ in range(20):
        h *= flat._shrink(h, 0.012)
    assert h >= 0.044 * 0.999 and flat._hold == pytest.approx(0.044)
    falling, h = stepper(), 0.044
    while 0.05 * (h / 0.044) ** 6 > falling.opt.step_rtol:
        h *= falling._shrink(h, 0.05 * (h / 0.044) ** 6)
    assert falling._hold is None and h < 0.044 * 0.8
