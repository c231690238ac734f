# A bouncing ball: jump times accumulate (Zeno) near t = 4.06.
system Ball
horizon 10
var h = 1                         # height [m]
var v = 0                         # velocity [m/s]
automaton B {
  initial mode Fall {
    flow { h' = v; v' = -9.81 }
    invariant h >= 0
    jump Fall when h <= 0 and v < 0 do { h := 0; v := -0.8 * v }
  }
}
