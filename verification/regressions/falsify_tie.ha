# FIXED (regression spec), was a bug (falsify): float rounding of the simulator is confirmed as a counterexample / witness.
#   hybridlang check falsify_tie.ha          -> off: violated, over: witnessed   (WRONG)
#   hybridlang check falsify_tie.ha --method bmc -> off: proved, over: unreachable (right)
# Exact semantics: y = 1 + t; Delay at t = 9 (y = 10); Off at t = 11 exactly, with y = 12.
# The simulator puts the jump at t = 11.000000000000009 with y = 12.000000000000002, and the
# falsifier accepts a reachable hit with no margin and an eventually failure that rests on a
# mode test (robustness +-BIG) at a timing tie. (verification task water_tank: switches_off,
# overflow.)
system FalsifyTie
horizon 12
var y = 1
var c = 0
automaton A {
  initial mode On {
    flow { y' = 1; c' = 1 }
    jump Delay when y >= 10 do { c := 0 }
  }
  mode Delay {
    flow { y' = 1; c' = 1 }
    jump Off when c >= 2
  }
  mode Off { }
}
property off: eventually A.Off within 11
property over: reachable y > 12
