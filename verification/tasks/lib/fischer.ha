# Fischer's mutual exclusion protocol, two processes (a timed automaton: clocks only).
#
# Shared: id (0: free, i: process i claimed the resource). Process i, with its clock x_i:
#   Idle -> Req    as soon as id == 0 (x_i := 0)
#   Req  -> Wait   after its write delay a_i in [0, A] (id := i, x_i := 0)
#   Wait -> CS     after B, if id == i still (x_i := 0)
#   Wait -> Idle   after B, if id is not i (another process overwrote it): retry; written
#                  as id == 0 or id == j, not id != i, which bmc relaxes away at a jump
#   CS   -> Done   after C in the critical section (id := 0)
# The jumps are urgent, so the nondeterministic write delay of the textbook protocol is a
# parameter per process (one round; a retry uses the same delay).  The file importing this one
# declares the timing constants A, B, C.
param a1 = 0.3 in [0, A]
param a2 = 0.6 in [0, A]
var id = 0

automaton P1 {
  var x1 = 0
  initial mode Idle {
    flow { x1' = 1 }
    jump Req when id == 0 do { x1 := 0 }
  }
  mode Req {
    flow { x1' = 1 }
    invariant x1 <= A
    jump Wait when x1 >= a1 do { id := 1; x1 := 0 }
  }
  mode Wait {
    flow { x1' = 1 }
    jump CS when x1 >= B and id == 1 do { x1 := 0 }
    jump Idle when x1 >= B and (id == 0 or id == 2) do { x1 := 0 }
  }
  mode CS {
    flow { x1' = 1 }
    jump Done when x1 >= C do { id := 0 }
  }
  mode Done { }
}

automaton P2 {
  var x2 = 0
  initial mode Idle {
    flow { x2' = 1 }
    jump Req when id == 0 do { x2 := 0 }
  }
  mode Req {
    flow { x2' = 1 }
    invariant x2 <= A
    jump Wait when x2 >= a2 do { id := 2; x2 := 0 }
  }
  mode Wait {
    flow { x2' = 1 }
    jump CS when x2 >= B and id == 2 do { x2 := 0 }
    jump Idle when x2 >= B and (id == 0 or id == 1) do { x2 := 0 }
  }
  mode CS {
    flow { x2' = 1 }
    jump Done when x2 >= C do { id := 0 }
  }
  mode Done { }
}
