# Verification task: runs that come to rest, and properties about time after the rest (the
# "all time" and "within beyond the horizon" cases).
#
# x = x0 - t, x0 in [4, 5], until x <= 0 (t = x0 in [4, 5]); then A.Stop has no flow: every
# derivative is 0 and the state (x = 0) is kept for ever. Runs go on past the horizon: a
# property with `within 40` looks at t <= 40.
system Rest
horizon 20

var x = 5 in [4, 5]

automaton A {
  initial mode Move {
    flow { x' = -1 }
    jump Stop when x <= 0
  }
  mode Stop { }
}

# TRUE up to the horizon 20 (no within), FALSE from t = 30 on: a checker must not claim it for
# all time because the runs are at rest.
property late: always time <= 30
# TRUE: x >= 0 always (x = 0 exactly at rest).
property stopped: always x >= 0 or time <= 100
# TRUE, with room.
property pos: always x >= -0.1
# FALSE: the same claim as `late`, looked at up to t = 40 (the runs rest from t = x0 on).
property late_within: always time <= 30 within 40
# TRUE: at rest from t <= 5, x = 0.
property rests_late: always x >= 0 or time <= 10 within 40
