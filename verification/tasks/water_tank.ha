# Verification task: the water-level monitor (a linear hybrid automaton: constant rates -> bmc).
#
# The level y rises at 1 while the pump is on and falls at 2 while it is off; the pump reacts
# to the level sensor with a delay of 2 (clock c):
#   On:          y' = 1    until y >= 10, then c := 0
#   SwitchingOff y' = 1    for 2 time units (the pump is still on)
#   Off:         y' = -2   until y <= 5, then c := 0
#   SwitchingOn  y' = -2   for 2 time units
# y0 in [1, 2], c0 = 0.
#
# Closed forms (derived by hand):
#   On ends at t = 10 - y0 in [8, 9] (y = 10); SwitchingOff ends at 12 - y0 in [10, 11] (y = 12);
#   Off ends at 15.5 - y0 in [13.5, 14.5] (y = 5); SwitchingOn at 17.5 - y0 in [15.5, 16.5]
#   (y = 1); then the cycle (16.5 long) repeats from y = 1: On ends at 26.5 - y0 >= 24.5,
#   SwitchingOff at 28.5 - y0 >= 26.5, Off at 32 - y0 >= 30.
#   So y in [1, 12] for all time (both ends reached exactly), and up to t = 28 a run makes at
#   most 6 jumps.
system WaterTank
horizon 28

var y = 1 in [1, 2]
var c = 0

automaton Pump {
  initial mode On {
    flow { y' = 1; c' = 1 }
    invariant y <= 10
    jump SwitchingOff when y >= 10 do { c := 0 }
  }
  mode SwitchingOff {
    flow { y' = 1; c' = 1 }
    invariant c <= 2
    jump Off when c >= 2
  }
  mode Off {
    flow { y' = -2; c' = 1 }
    invariant y >= 5
    jump SwitchingOn when y <= 5 do { c := 0 }
  }
  mode SwitchingOn {
    flow { y' = -2; c' = 1 }
    invariant c <= 2
    jump On when c >= 2
  }
}

# For the induction method: where the level is in each mode (for all time, not only up to the
# horizon). SwitchingOff starts at y = 10 and SwitchingOn at y = 5, each with c = 0.
invariant on_band: Pump.On implies y >= 1 and y <= 10
invariant rising: Pump.SwitchingOff implies y == 10 + c and c <= 2
invariant off_band: Pump.Off implies y >= 5 and y <= 12
invariant falling: Pump.SwitchingOn implies y == 5 - 2 * c and c <= 2

# TRUE (tight at both ends: y = 12 at the end of SwitchingOff, y = 1 at the end of SwitchingOn).
property level_band: always y >= 1 and y <= 12
# FALSE: tightened just past the true maximum 12 (every run reaches 12 at t = 12 - y0).
property level_top_tightened: always y <= 11.99
# FALSE: tightened just past the true minimum 1 (every run reaches 1 at t = 17.5 - y0).
property level_bottom_tightened: always y >= 1.01
# FALSE, only at the edge of the initial set: y(1) = y0 + 1 > 2.9 needs y0 > 1.9.
property start_tightened: always (time <= 1 implies y <= 2.9)
# TRUE (tight: y0 = 1 switches off at exactly t = 11).
property switches_off: eventually Pump.Off within 11
# FALSE, only at the edge y0 < 1.05 of the initial set (Off starts at 12 - y0 > 10.95).
property switches_off_early: eventually Pump.Off within 10.95
# WITNESSED: every run is in SwitchingOn with y <= 1.5 just before t = 17.5 - y0.
property nearly_empty: reachable Pump.SwitchingOn and y <= 1.5
# UNREACHABLE: the level never leaves [1, 12].
property overflow: reachable y > 12
