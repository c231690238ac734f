# A bouncing ball, 20 bounces before the end time (the 20th at t = 23.66, the 21st at 24.01).
system Ball20
horizon 23.8
var h = 10                        # height [m]
var v = 0                         # velocity [m/s]
automaton B {
  initial mode Fall {
    flow { h' = v; v' = -9.81 }
    invariant h >= 0
    jump Fall when h <= 0 and v < 0 do { h := 0; v := -0.9 * v }
  }
}
