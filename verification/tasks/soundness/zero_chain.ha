# Soundness task (issue 11), family zero_chain: a zero-time chain of three jumps.
#
# x' = 2 from 0: x = 3 at t* = 1.5, where A -> B (y := 1), then at once B -> E (its guard
# y >= 1 holds; x := 0), then E -> D (x <= 0 holds; z := 2). D has no flow: x = 0, y = 1, z = 2
# from t* on. No property is about B or E, which the chain only passes through.
system SoundZeroChain
horizon 3

var x = 0
var y = 0
var z = 0

automaton C {
  initial mode A { flow { x' = 2 }; jump B when x >= 3 do { y := 1 } }
  mode B { jump E when y >= 1 do { x := 0 } }
  mode E { jump D when x <= 0 do { z := 2 } }
  mode D { }
}

property reach_late: reachable C.D within 1.5015     # TRUE (witnessed): at t* = 1.5
property reach_early: reachable C.D within 1.4985    # FALSE (unreachable)
property ev_late: eventually C.D within 1.5015       # TRUE (proved)
property ev_early: eventually C.D within 1.4985      # FALSE (violated)
property max_above: always x <= 3.003                # TRUE (proved): max x = 3
property z_before: always z <= 1 within 1.4985       # TRUE (proved): z = 0 before t*
property z_after: always z <= 1                      # FALSE (violated): z = 2 from t* on
property final: always C.D implies (x <= 0 and y >= 1 and z >= 2)   # TRUE (proved)
