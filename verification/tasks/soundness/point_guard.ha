# Soundness task (issue 11), families clock_point and touch: guards that hold at one instant
# only. Today the simulator steps over them, and falsify reports its runs as counterexamples of
# TRUE properties (tests/check/SOUNDNESS_FINDINGS.md, W2); the manifest entry is commented out at the
# end of verification/manifest.toml until that is fixed.
#
# P: x' = 1 from 0; jump B when x >= 1 and x <= 1: true at t = 1 only; taken then (urgent); x
#    frozen at 1 in P.B.
# T: h' = v, v' = -1 from h = 0, v = 1: h = t - t^2 / 2 touches its apex 0.5 at t = 1 (never
#    above); jump B when h >= 0.5 is taken at t = 1; h, v frozen in T.B.
# Q: q' = 1 from 0; jump B when 1 * time - time^2 >= 0.25, i.e. -(time - 0.5)^2 >= 0: true at
#    t = 0.5 only; q frozen at 0.5 in Q.B.
system SoundPointGuard
horizon 2

var x = 0
var h = 0
var v = 1
var q = 0

automaton P {
  initial mode A { flow { x' = 1 }; jump B when x >= 1 and x <= 1 }
  mode B { }
}

automaton T {
  initial mode A { flow { h' = v; v' = -1 }; jump B when h >= 0.5 }
  mode B { }
}

automaton Q {
  initial mode A { flow { q' = 1 }; jump B when 1 * time - time^2 >= 0.25 }
  mode B { }
}

property p_late: eventually P.B within 1.001       # TRUE (proved)
property p_early: reachable P.B within 0.999       # FALSE (unreachable)
property p_max: always x <= 1.001                  # TRUE (proved)
property p_max_below: always x <= 0.999            # FALSE (violated)
property t_late: eventually T.B within 1.001       # TRUE (proved)
property t_max: always h <= 0.5005                 # TRUE (proved)
property q_late: reachable Q.B within 0.5005       # TRUE (witnessed)
property q_max: always q <= 0.5005                 # TRUE (proved)
