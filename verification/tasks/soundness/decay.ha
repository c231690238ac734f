# Soundness task (issue 11), family decay: a linear flow with an exponential closed form.
#
# x' = -k x, k = 0.5, from x = 4: x = 4 e^(-t/2). A -> B when x <= 2: t* = ln 2 / k
# = 2 ln 2 = 1.3862944; in B x is frozen at 2. min x = 2.
system SoundDecay
horizon 3

var x = 4

automaton C {
  initial mode A {
    flow { x' = -0.5 * x }
    jump B when x <= 2
  }
  mode B { }
}

property reach_late: reachable C.B within 1.3877   # TRUE (witnessed): t* = 1.3862944 (+0.1%)
property reach_early: reachable C.B within 1.3849  # FALSE (unreachable) (-0.1%)
property ev_late: eventually C.B within 1.3877     # TRUE (proved)
property ev_early: eventually C.B within 1.3849    # FALSE (violated)
property min_below: always x >= 1.998              # TRUE (proved): min x = 2
property min_above: always x >= 2.002              # FALSE (violated)
