# A bouncing ball with an uncertain restitution coefficient c in [0.7, 0.8], from h0 = 1 at rest.
# It lands at t0 = sqrt(2 h0 / g) = 0.4515 with speed sqrt(2 g h0); after the k-th bounce its apex
# is c^(2k) h0, reached at t0 (1 + 2c + ... + 2c^(k-1) + c^k). Within t <= 1.5 there are at most
# 2 bounces (the third is at t0 (1 + 2c + 2c^2) >= 1.526 for c >= 0.7).
system Ball
horizon 1.5
const g = 9.81
param c = 0.75 in [0.7, 0.8]
var h = 1
var v = 0
automaton B {
  initial mode Fly {
    flow { h' = v; v' = -g }
    invariant h >= 0
    jump Fly when h <= 0 and v < 0 do { h := 0; v := -c * v }
  }
}
property below_start: always h <= 1
property above_ground: always h >= 0
# after the first landing (t > 0.5) the apex is c^2 <= 0.64 exactly
property apex: always time <= 0.5 or h <= 0.64
property apex_tight: always time <= 0.5 or h <= 0.6399
property rebound: reachable time >= 0.5 and h >= 0.6399
property too_high: reachable time >= 0.5 and h > 0.64
