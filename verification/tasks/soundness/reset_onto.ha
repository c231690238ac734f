# Soundness task (issue 11), family reset_onto: a reset that lands exactly on another guard.
#
# C1: x' = 1 from 0; at t = 1 A -> B resets y := 0.5, and B (y' = -1) is left by y <= 0.5,
#     which holds at once: B -> D at t = 1 too; y = 0.5 from then on (D has no flow).
# C2: the same clock; at t = 1 A -> B resets w := 0.75; B (w' = -1) is left by w <= 0.5 at
#     t = 1.25 (w = 0.5 from then on).
# y and w start at 1.5 and have no flow in A. min y = min w = 0.5.
system SoundResetOnto
horizon 3

var x = 0
var y = 1.5
var w = 1.5

automaton C1 {
  initial mode A { flow { x' = 1 }; jump B when x >= 1 do { y := 0.5 } }
  mode B { flow { y' = -1 }; jump D when y <= 0.5 }
  mode D { }
}

automaton C2 {
  initial mode A { jump B when time >= 1 do { w := 0.75 } }
  mode B { flow { w' = -1 }; jump D when w <= 0.5 }
  mode D { }
}

property onto_late: reachable C1.D within 1.001     # TRUE (witnessed): at t = 1
property onto_early: reachable C1.D within 0.999    # FALSE (unreachable)
property onto_ev: eventually C1.D within 1.001      # TRUE (proved)
property near_late: reachable C2.D within 1.2513    # TRUE (witnessed): at t = 1.25
property near_early: reachable C2.D within 1.2487   # FALSE (unreachable)
property near_ev: eventually C2.D within 1.2487     # FALSE (violated)
property y_floor: always y >= 0.4995                # TRUE (proved): min y = 0.5
property y_floor_tight: always y >= 0.5005          # FALSE (violated)
property w_floor: always w >= 0.4995                # TRUE (proved): min w = 0.5
