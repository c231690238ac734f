# Verification task: a bouncing ball with quadratic air drag (nonlinear flows in two modes with
# guards, no polynomial closed form -> reach).
#
# Fall (v <= 0): h' = v, v' = -g + k v^2;  Rise (v >= 0): h' = v, v' = -g - k v^2.
# Fall -> Rise at the floor (h <= 0): h := 0, v := -c v;  Rise -> Fall at the apex (v <= 0).
# h0 in [4.9, 5.1], v0 = 0, c in [0.75, 0.85], g = 9.81, k = 0.05 / m.
#
# Closed forms (derived by hand; V = sqrt(g/k) = 14.00714 is the terminal speed):
#   fall from rest at H:  v(t) = -V tanh(g t / V), h(t) = H - (V^2/g) ln cosh(g t / V);
#                         impact at t1 = (V/g) acosh(e^(k H)) in [1.04076, 1.06352] with speed
#                         u(H) = V sqrt(1 - e^(-2 k H)) in [8.71795, 8.85340]
#                         (without drag it would be sqrt(2 g H) = 10.0031 at H = 5.1);
#   rise from speed w:    apex after (V/g) atan(w/V), at height ln(1 + w^2/V^2) / (2 k);
#   so apex 2 = ln(1 + c^2 (1 - e^(-2 k H))) / (2 k) in [1.97126, 2.53589] (max at the corner
#   c = 0.85, H = 5.1), reached at t >= 1.66434.
#   Jumps up to t = 3: impact, apex, impact, apex (the second apex at t >= 2.747): at most 4.
#   Edges: t1 > 1.06 iff H > 5.06885; u > 8.85 iff H > 5.09489; apex 2 > 2.52 needs
#   c > 0.84698 at H = 5.1 and H > 5.05295 at c = 0.85 (a corner of the box).
system DragBall
horizon 3

const g = 9.81
const k = 0.05
param c = 0.8 in [0.75, 0.85]
var h = 5 in [4.9, 5.1]
var v = 0

automaton Ball {
  initial mode Fall {
    flow { h' = v; v' = -g + k * v^2 }
    jump Rise when h <= 0 do { h := 0; v := -c * v }
  }
  mode Rise {
    flow { h' = v; v' = -g - k * v^2 }
    jump Fall when v <= 0
  }
}

# TRUE: the start is the highest point (max 5.1 at t = 0).
property below_start: always h <= 5.11
# TRUE: after t = 1.5 every run has bounced once (t1 <= 1.0636) and apex 2 <= 2.53589.
property second_apex: always (time >= 1.5 implies h <= 2.6)
# FALSE, only in the corner c > 0.847, H > 5.053 (apex 2 > 2.52), tightened past 2.53589.
property second_apex_tightened: always (time >= 1.5 implies h <= 2.52)
# TRUE thanks to the drag: the impact speed is at most 8.8534 (10.003 without drag).
property impact_speed: always v >= -9
# FALSE, only at the edge H > 5.09489 of the initial set (impact speed > 8.85).
property impact_speed_tightened: always v >= -8.85
# TRUE: the first bounce is at t1 <= 1.06352.
property bounces: eventually Ball.Rise within 1.07
# FALSE, only at the edge H > 5.06885 of the initial set (t1 > 1.06).
property bounces_early: eventually Ball.Rise within 1.06
# WITNESSED: apex 2 >= 2.4 near the corner c = 0.85, H = 5.1.
property high_bounce: reachable time >= 1.5 and h >= 2.4
# UNREACHABLE: apex 2 <= 2.53589.
property too_high_bounce: reachable time >= 1.5 and h >= 2.6
