# Verification task: a bouncing ball with uncertain restitution (polynomial closed form -> bmc).
#
# h' = v, v' = -g; at the floor (h <= 0, v < 0) the ball bounces: v := -c v.
# h0 in [9.5, 10], v0 = 0, c in [0.7, 0.8], g = 9.81.
#
# Closed forms (derived by hand):
#   first impact   t1 = sqrt(2 h0 / g) in [1.39169, 1.42784], speed sqrt(2 g h0)
#   bounce k       speed c^k sqrt(2 g h0); next apex c^(2k) h0; dwell 2 c^k t1
#   apex 1         c^2 h0 in [4.655, 6.4] (max at the corner c = 0.8, h0 = 10), at time
#                  t1 (1 + c) >= 2.3659
#   impacts up to t = 5: at most 3 (c = 0.7, h0 = 9.5: 1.392, 3.340, 4.704; the 4th at 5.659),
#                  so the bounded verdicts below hold for every run up to t = 5, any jumps.
system BouncingBall
horizon 5

const g = 9.81
param c = 0.75 in [0.7, 0.8]
var h = 10 in [9.5, 10]
var v = 0

automaton Ball {
  initial mode Fly {
    flow { h' = v; v' = -g }
    invariant h >= 0
    jump Fly when h <= 0 and v < 0 do { h := 0; v := -c * v }
  }
}

# For the induction method: the energy never exceeds its largest initial value (the flow keeps
# v^2 + 2 g h constant, a bounce multiplies v^2 by c^2 <= 1), so h <= 10 for all time.
invariant energy: v^2 + 2 * g * h <= 2 * g * 10

# TRUE: the ball never rises above its start (energy decreases at every bounce), h <= h0 <= 10;
# tight at t = 0 for h0 = 10.
property never_above_start: always h <= 10
# FALSE, only at the edge of the initial set: h0 in (9.99, 10] breaks it at t = 0.
property start_tightened: always h <= 9.99
# TRUE: the floor is never crossed.
property above_floor: always h >= 0
# TRUE: from t = 2 on every run is past its first bounce (t1 <= 1.428), so h <= c^2 h0 <= 6.4.
property second_arc: always (time >= 2 implies h <= 6.41)
# FALSE, only near the corner c = 0.8, h0 = 10 (needs c^2 h0 > 6.35: c > 0.7969 at h0 = 10,
# h0 > 9.922 at c = 0.8); tightened just past the true bound 6.4.
property second_arc_tightened: always (time >= 2 implies h <= 6.35)
# TRUE: every run has bounced by t1 <= 1.4278 (after the bounce v > 0).
property bounces: eventually v > 0 within 1.45
# FALSE, only at the edge h0 > 1.42^2 g / 2 = 9.8904 (t1 > 1.42 there).
property bounces_early: eventually v > 0 within 1.42
# WITNESSED: c^2 h0 >= 6 for c >= 0.7746 at h0 = 10.
property high_second_arc: reachable time >= 2 and h >= 6
# UNREACHABLE: after the first bounce no arc rises above 6.4.
property too_high_second_arc: reachable time >= 2 and h >= 6.5
