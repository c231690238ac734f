# Fischer with A > B: mutual exclusion fails.
# A process that sees the lock free (k == 0) writes its id within A time units (its write delay
# r_i in [0, A]); it then waits B before it checks that the lock is still its own. Mutual
# exclusion holds iff A < B: with A > B, P1 writes at r1 = 0, checks at B, and P2 writes later,
# at r2 in (B, A], then enters B after that while P1 is still inside (CS > A).
system Fischer
horizon 5
const A = 2
const B = 1.5
const CS = 2
param r1 = 0.5 in [0, A]
param r2 = 0.5 in [0, A]
var k = 0

automaton P1 {
  var x1 = 0
  initial mode Idle { flow { x1' = 1 }; jump Req when k == 0 do { x1 := 0 } }
  mode Req { flow { x1' = 1 }; invariant x1 <= A; jump Wait when x1 >= r1 do { k := 1; x1 := 0 } }
  mode Wait {
    flow { x1' = 1 }
    jump Cs when x1 >= B and k == 1 do { x1 := 0 }
    jump Idle when x1 >= B and k != 1 do { x1 := 0 }
  }
  mode Cs { flow { x1' = 1 }; jump Idle when x1 >= CS do { k := 0; x1 := 0 } }
}

automaton P2 {
  var x2 = 0
  initial mode Idle { flow { x2' = 1 }; jump Req when k == 0 do { x2 := 0 } }
  mode Req { flow { x2' = 1 }; invariant x2 <= A; jump Wait when x2 >= r2 do { k := 2; x2 := 0 } }
  mode Wait {
    flow { x2' = 1 }
    jump Cs when x2 >= B and k == 2 do { x2 := 0 }
    jump Idle when x2 >= B and k != 2 do { x2 := 0 }
  }
  mode Cs { flow { x2' = 1 }; jump Idle when x2 >= CS do { k := 0; x2 := 0 } }
}

property mutex: always not (P1.Cs and P2.Cs)
