"""Closed-form truths for the paper's two applications, ideal wheels (v_i = u_i).

Pure Python (``math`` only): nothing here integrates anything, so the tests compare the
simulator against an independent answer.  The models are the ones in ``specs/``:

* Kinematics (paper eq. 1, 2, 9): ``x' = v cos(phi)``, ``y' = v sin(phi)``, ``phi' = omega``
  with ``v = (v1 + v2)/2`` and ``omega = (v1 - v2)/(2 b)``.
* Controller (paper Fig. 6):
  - ``Steering`` (S1): both commands ramp, ``u_i' = lambda``, from ``v0 = 0`` to ``v_d``.  The
    robot keeps its heading, so it lasts ``v_d / lambda`` and covers ``v_d**2 / (2 lambda)``.
  - ``Moving`` (S2): ``u1 = u2 = v_d``: a straight line at speed ``v_d``.
  - ``Turning`` (S3): ``u1/u2 = 2`` (left) or ``1/2`` (right) with mean ``v_d``, i.e.
    ``u1, u2 = v_d (1 +- 1/3)``, so ``omega = +-(2 v_d / 3) / (2 b) = +-v_d / R`` with the
    turning radius ``R = 3 b`` (paper: ``R = (p + 1)/(p - 1) b`` with ``p = 2``).  An arc of
    heading change ``delta`` has length ``R |delta|`` and lasts ``R |delta| / v_d``.
  - ``Stationary`` (S4): ``u_i' = -lambda`` down to 0: lasts ``v_d / lambda`` and covers
    ``v_d**2 / (2 lambda)`` in a straight line; then a self-loop at ``u1 = 0`` puts it at rest.
* Planner: parking replaces each corner of the polyline by the tangent arc of radius ``R``;
  following uses the Fig. 8 manoeuvre (see :func:`following`).

Event times are per automaton, in the order the simulator reports them (at one instant the
Controller's jump comes first, then the Planner's, which reacts to the Controller's new mode).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

# --- the robot and the controller, shared by both applications --------------------------------
B = 0.5  # half axle length b [m]
TURN_RATIO = 2.0  # u1/u2 in a left turn (paper: k1/k2 = 2 or 1/2)
R = (TURN_RATIO + 1.0) / (TURN_RATIO - 1.0) * B  # turning radius [m] = 3 b = 1.5

CONTROLLER_MODES = (
    "Steering",
    "Moving",
    "Turning",
    "Moving",
    "Turning",
    "Moving",
    "Stationary",
)


@dataclass(frozen=True)
class Event:
    """One jump: at ``time`` automaton ``automaton`` went from ``source`` to ``target``."""

    time: float
    automaton: str
    source: str
    target: str


@dataclass(frozen=True)
class State:
    """The final (at rest) state of the robot and the instant it came to rest."""

    x: float
    y: float
    phi: float
    time: float


@dataclass(frozen=True)
class Truth:
    """What an ideal-wheel run must produce."""

    events: tuple[Event, ...]  # every jump, Controller's and Planner's, in time order
    final: State

    def of(self, automaton: str) -> tuple[Event, ...]:
        return tuple(e for e in self.events if e.automaton == automaton)

    def mode_sequence(self, automaton: str) -> tuple[str, ...]:
        """Modes visited (initial mode first); a self-loop does not repeat the mode."""
        evs = self.of(automaton)
        seq = [evs[0].source]
        for e in evs:
            if e.target != seq[-1]:
                seq.append(e.target)
        return tuple(seq)


def steering_time(v_d: float, lam: float) -> float:
    """S1 (and S4): a ramp of slope ``lam`` between 0 and ``v_d`` lasts ``v_d / lam``."""
    return v_d / lam


def ramp_distance(v_d: float, lam: float) -> float:
    """Distance covered during a ramp 0 -> v_d (or v_d -> 0): ``v_d**2 / (2 lam)``."""
    return v_d * v_d / (2.0 * lam)


def arc_time(delta: float, v_d: float) -> float:
    """An arc of heading change ``delta`` at angular speed ``v_d / R``: ``R |delta| / v_d``."""
    return R * abs(delta) / v_d


def _wrap(angle: float) -> float:
    """The angle in (-pi, pi]."""
    a = math.fmod(angle + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi


# --- parking (paper 4.1) ----------------------------------------------------------------------
PARKING_VD = 3.0  # desired speed [m/s]
PARKING_LAMBDA = 1.0  # lambda_1 = lambda_2 [m/s^2]
PARKING_PATH = ((0.0, 0.0), (20.0, 0.0), (14.0, 6.0), (14.0, 14.0))  # A, C, E, G
PARKING_LEGS = ("LegAC", "LegCE", "LegEG")
PARKING_ARCS = ("ArcC", "ArcE")


@dataclass(frozen=True)
class Corner:
    """The planner's tangent arc at an inner corner of the polyline."""

    point: tuple[float, float]  # the corner (C or E)
    heading_in: float  # heading of the leg arriving at the corner
    heading_out: float  # heading of the leg leaving it
    delta: float  # signed heading change, > 0 for a left turn
    d: float  # R tan(|delta|/2): distance from the corner to either tangent point
    turn_point: tuple[float, float]  # where the turn starts (on the arriving leg)
    exit_point: tuple[float, float]  # where the turn ends (on the leaving leg)


def parking_corners(
    path: tuple[tuple[float, float], ...] = PARKING_PATH,
) -> tuple[Corner, ...]:
    """Tangent arcs of radius R at each inner corner.

    A circle of radius R tangent to both legs at a corner of heading change ``delta`` touches
    them at distance ``d = R tan(|delta|/2)`` from the corner (right triangle corner - tangent
    point - centre, with the angle ``(pi - |delta|)/2`` at the corner).
    """
    corners = []
    for p, c, n in zip(path, path[1:], path[2:], strict=False):
        h_in = math.atan2(c[1] - p[1], c[0] - p[0])
        h_out = math.atan2(n[1] - c[1], n[0] - c[0])
        delta = _wrap(h_out - h_in)
        d = R * math.tan(abs(delta) / 2.0)
        turn = (c[0] - d * math.cos(h_in), c[1] - d * math.sin(h_in))
        exit_ = (c[0] + d * math.cos(h_out), c[1] + d * math.sin(h_out))
        corners.append(Corner(c, h_in, h_out, delta, d, turn, exit_))
    return tuple(corners)


def parking(
    v_d: float = PARKING_VD,
    lam: float = PARKING_LAMBDA,
    path: tuple[tuple[float, float], ...] = PARKING_PATH,
) -> Truth:
    """The ideal parking run from P0 = (A, heading of AC).

    The robot drives along the planned path (legs joined by the tangent arcs) at ``v_d``, except
    for the first ``v_d**2/(2 lam)`` (Steering) and the last ``v_d**2/(2 lam)`` (Stationary, which
    starts that far before G so the robot stops at G).  Times are accumulated segment by segment:

    * Steering ends at ``t = v_d/lam``, ``v_d**2/(2 lam)`` along the first leg;
    * each straight part of a leg (from the previous exit point, or the end of Steering, to the
      turn point, or the brake point on the last leg) takes ``length / v_d``;
    * each arc takes ``R |delta| / v_d``;
    * braking takes ``v_d/lam``.
    """
    corners = parking_corners(path)
    brake_len = ramp_distance(v_d, lam)
    t = steering_time(v_d, lam)
    events = [Event(t, "Controller", "Steering", "Moving")]
    start = path[0]
    along = ramp_distance(v_d, lam)  # distance already covered on the current leg
    for k, c in enumerate(corners):
        leg_len = math.dist(start, c.point)
        straight = leg_len - c.d - along
        if straight < 0:
            raise ValueError(f"the turn at corner {k + 1} starts before the previous part ends")
        t += straight / v_d
        events.append(Event(t, "Controller", "Moving", "Turning"))
        events.append(Event(t, "Planner", PARKING_LEGS[k], PARKING_ARCS[k]))
        t += arc_time(c.delta, v_d)
        events.append(Event(t, "Controller", "Turning", "Moving"))
        events.append(Event(t, "Planner", PARKING_ARCS[k], PARKING_LEGS[k + 1]))
        start, along = c.point, c.d
    straight = math.dist(start, path[-1]) - along - brake_len
    if straight < 0:
        raise ValueError("braking would have to start before the last turn ends")
    t += straight / v_d
    events.append(Event(t, "Controller", "Moving", "Stationary"))
    t += steering_time(v_d, lam)
    events.append(Event(t, "Controller", "Stationary", "Stationary"))
    h_last = corners[-1].heading_out if corners else 0.0
    return Truth(tuple(events), State(path[-1][0], path[-1][1], h_last, t))


# --- dynamic path following (paper 4.2) -------------------------------------------------------
FOLLOWING_VD = 5.0  # [m/s]
FOLLOWING_LAMBDA = 5.0  # [m/s^2]
FOLLOWING_Y0 = 1.0
FOLLOWING_PHI0 = -math.pi / 2
FOLLOWING_X_STOP = 12.0  # braking starts when x >= 12
FOLLOWING_SCENARIOS = {"Pa": 5.0, "Pb": 7.0, "Pc": 9.0}  # scenario -> x0
PATH_HEADING = math.pi / 4  # the desired path y = x
APPROACH_HEADING = 3 * math.pi / 4  # perpendicular to the path, towards it


def signed_distance(x: float, y: float) -> float:
    """Signed distance to the path y = x, positive above it: ``(y - x)/sqrt(2)``."""
    return (y - x) / math.sqrt(2.0)


@dataclass(frozen=True)
class FollowingPoints:
    """The corners of the Fig. 8 planned path for one start point (all ideal positions)."""

    steer_end: tuple[float, float]  # end of Steering = start of the left turn
    centre_in: tuple[float, float]  # centre C_r of the left turn
    arc_in_end: tuple[float, float]  # end of the left turn (heading 135 deg)
    arc_out_start: tuple[float, float]  # where (y - x)/sqrt(2) = -R
    centre_out: tuple[float, float]  # centre of the right turn
    landing: tuple[float, float]  # end of the right turn, on the path, heading 45 deg
    brake_start: tuple[float, float]  # x = 12 on the path
    rest: tuple[float, float]
    min_y: float  # lowest y reached (bottom of the left turn)


def _unit(h: float) -> tuple[float, float]:
    return (math.cos(h), math.sin(h))


def following_points(
    x0: float,
    y0: float = FOLLOWING_Y0,
    phi0: float = FOLLOWING_PHI0,
    v_d: float = FOLLOWING_VD,
    lam: float = FOLLOWING_LAMBDA,
) -> FollowingPoints:
    """The Fig. 8 path, point by point.

    1. Steering straight along ``phi0`` for ``s = v_d**2/(2 lam)``:
       ``P1 = P0 + s (cos phi0, sin phi0)``.
    2. Left turn on ``C_r = P1 + R (cos(phi0 + pi/2), sin(phi0 + pi/2))`` (the paper's formula at
       the turn's start) until heading 135 deg; the robot is then at ``C_r + R u(135 - 90 deg)``.
       Its lowest point is ``C_r.y - R`` if the arc passes heading 0, which it does for
       ``phi0 = -pi/2`` (it sweeps -90 deg .. 135 deg).
    3. Straight at 135 deg: ``d/dt (y - x)/sqrt(2) = v_d``, so the signed distance grows at
       ``v_d`` while ``(x + y)`` stays fixed, until it is ``-R``.
    4. Right turn about the centre ``P3 + R u(135 - 90 deg)``, whose signed distance is also
       ``-R`` (the offset is along the path); a quarter turn to heading 45 deg puts the robot at
       ``centre + R u(45 + 90 deg)``, signed distance ``-R + R = 0``: on the path.
    5. Along the path (heading 45 deg) to ``x = 12``, then braking over ``v_d**2/(2 lam)``.
    """
    s = ramp_distance(v_d, lam)
    p1 = (x0 + s * math.cos(phi0), y0 + s * math.sin(phi0))
    n = _unit(phi0 + math.pi / 2)
    c1 = (p1[0] + R * n[0], p1[1] + R * n[1])
    r2 = _unit(APPROACH_HEADING - math.pi / 2)
    p2 = (c1[0] + R * r2[0], c1[1] + R * r2[1])
    gap = -R - signed_distance(*p2)
    if gap < 0:
        raise ValueError("the left turn ends closer than R to the path")
    a = _unit(APPROACH_HEADING)
    p3 = (p2[0] + gap * a[0], p2[1] + gap * a[1])
    c2 = (p3[0] + R * r2[0], p3[1] + R * r2[1])
    r4 = _unit(PATH_HEADING + math.pi / 2)
    p4 = (c2[0] + R * r4[0], c2[1] + R * r4[1])
    if p4[0] >= FOLLOWING_X_STOP:
        raise ValueError("the robot lands on the path beyond x = 12")
    p5 = (FOLLOWING_X_STOP, p4[1] + (FOLLOWING_X_STOP - p4[0]))  # moving along y - x = const
    h = _unit(PATH_HEADING)
    p6 = (p5[0] + s * h[0], p5[1] + s * h[1])
    # The left turn is counter-clockwise: its lowest point (heading 0) is on it if the headings
    # it sweeps, phi0 .. 135 deg, include 0; every later part of the path lies higher.
    sweep_in = (APPROACH_HEADING - phi0) % (2 * math.pi)
    bottom_on_arc = (-phi0) % (2 * math.pi) <= sweep_in
    min_y = c1[1] - R if bottom_on_arc else min(p1[1], p2[1])
    return FollowingPoints(p1, c1, p2, p3, c2, p4, p5, p6, min_y)


def following(
    x0: float,
    y0: float = FOLLOWING_Y0,
    phi0: float = FOLLOWING_PHI0,
    v_d: float = FOLLOWING_VD,
    lam: float = FOLLOWING_LAMBDA,
) -> Truth:
    """The ideal following run from ``(x0, y0, phi0)``.

    Times: Steering ``v_d/lam``; Moving for zero time (the left turn starts when Steering ends);
    left turn ``R * 5pi/4 / v_d`` (from -90 deg to 135 deg); approach ``gap / v_d`` with
    ``gap = -R - (y2 - x2)/sqrt(2)``; right turn ``R * (pi/2) / v_d``; along the path
    ``sqrt(2) (12 - x4) / v_d``; braking ``v_d/lam``.  The time spent before braking,
    ``x = 12``, does not depend on ``x0``: a larger x0 lands later but further along.
    """
    pts = following_points(x0, y0, phi0, v_d, lam)
    sweep_in = (APPROACH_HEADING - phi0) % (2 * math.pi)
    t1 = steering_time(v_d, lam)
    t2 = t1 + arc_time(sweep_in, v_d)
    t3 = t2 + math.dist(pts.arc_in_end, pts.arc_out_start) / v_d
    t4 = t3 + arc_time(APPROACH_HEADING - PATH_HEADING, v_d)
    t5 = t4 + math.dist(pts.landing, pts.brake_start) / v_d
    t6 = t5 + steering_time(v_d, lam)
    events = (
        Event(t1, "Controller", "Steering", "Moving"),
        Event(t1, "Controller", "Moving", "Turning"),
        Event(t1, "Planner", "Accelerate", "ArcIn"),
        Event(t2, "Controller", "Turning", "Moving"),
        Event(t2, "Planner", "ArcIn", "Approach"),
        Event(t3, "Controller", "Moving", "Turning"),
        Event(t3, "Planner", "Approach", "ArcOut"),
        Event(t4, "Controller", "Turning", "Moving"),
        Event(t4, "Planner", "ArcOut", "OnPath"),
        Event(t5, "Controller", "Moving", "Stationary"),
        Event(t6, "Controller", "Stationary", "Stationary"),
    )
    return Truth(events, State(pts.rest[0], pts.rest[1], PATH_HEADING, t6))


def landing_time(x0: float) -> float:
    """When the right turn ends (the robot is on the path), start ``(x0, 1, -pi/2)``.

    ``1 + 1.5 * 5pi/4 / 5 + ((x0 + 3)/sqrt(2) - 1.5)/5 + 1.5 * (pi/2) / 5`` for the paper's data.
    """
    return following(x0).of("Controller")[4].time
