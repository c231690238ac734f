# Soundness task (issue 11), family priority: two jumps enabled at the same instant.
#
# x' = 1 from 0; at t* = 1.5 both x >= 1.5 and time >= 1.5 hold. The simulator takes the first
# declared (A -> B, docs/language.md 7.3), the checker considers both; B and E have no flow, so
# every property below has the same truth for either choice: x = 1.5 from t* on, in B or E.
system SoundPriority
horizon 3

var x = 0

automaton C {
  initial mode A {
    flow { x' = 1 }
    jump B when x >= 1.5
    jump E when time >= 1.5
  }
  mode B { }
  mode E { }
}

property reach_late: reachable C.B or C.E within 1.5015    # TRUE (witnessed)
property reach_early: reachable C.B or C.E within 1.4985   # FALSE (unreachable)
property ev_late: eventually C.B or C.E within 1.5015      # TRUE (proved)
property ev_early: eventually C.B or C.E within 1.4985     # FALSE (violated)
property max_above: always x <= 1.5015                     # TRUE (proved)
property max_below: always x <= 1.4985                     # FALSE (violated)
property stays: always C.A                                 # FALSE (violated): left at t*
