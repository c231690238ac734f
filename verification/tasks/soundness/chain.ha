# Soundness task (issue 11), family chain: an integrator chain with a polynomial closed form.
#
# x' = v, v' = 1 from x = 0, v = 1: x = t + t^2 / 2, v = 1 + t. A -> B when x >= 4:
# t^2 + 2 t - 8 = 0, t* = 2 (v = 3 there); in B both are frozen.
system SoundChain
horizon 4

var x = 0
var v = 1

automaton C {
  initial mode A {
    flow { x' = v; v' = 1 }
    jump B when x >= 4
  }
  mode B { }
}

property reach_late: reachable C.B within 2.002    # TRUE (witnessed): at t = 2
property reach_early: reachable C.B within 1.998   # FALSE (unreachable)
property ev_late: eventually C.B within 2.002      # TRUE (proved)
property ev_early: eventually C.B within 1.998     # FALSE (violated)
property max_above: always x <= 4.004              # TRUE (proved): max x = 4
property max_below: always x <= 3.996              # FALSE (violated)
property v_above: always v <= 3.003                # TRUE (proved): max v = 3
property v_below: always v <= 2.997                # FALSE (violated)
