# Soundness task (issue 11), family clock_set of tests/support/soundness_systems.py: a clock from an
# initial set, properties tightened 1e-3 past and short of the true event times and maximum.
#
# x' = 2 from x0 in [0, 0.5]; A -> B when x >= 2, then x is frozen (B has no flow).
# x = x0 + 2 t reaches 2 at t = (2 - x0) / 2: the first run (x0 = 0.5) at t = 0.75, the last
# (x0 = 0) at t = 1. x never exceeds 2, and every run reaches 2.
system SoundClockSet
horizon 2

var x = 0 in [0, 0.5]

automaton C {
  initial mode A {
    flow { x' = 2 }
    jump B when x >= 2
  }
  mode B { }
}

property reach_late: reachable C.B within 0.751    # TRUE (witnessed): x0 = 0.5 at t = 0.75
property reach_early: reachable C.B within 0.749   # FALSE (unreachable): no run before t = 0.75
property ev_late: eventually C.B within 1.001      # TRUE (proved): every run by t = 1
property ev_early: eventually C.B within 0.999     # FALSE (violated): x0 = 0 jumps at t = 1
property max_above: always x <= 2.002              # TRUE (proved): max x = 2
property max_below: always x <= 1.998              # FALSE (violated): x = 2 from the jump on
