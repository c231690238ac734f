# Digital automaton of the paper (Fig. 6, section 3.2): the higher process.
#
# It drives the commanded wheel rim speeds u1 (right wheel) and u2 (left wheel) and the
# commanded accelerations a1, a2 (the du_i the wheel controller feeds forward):
#   S1 Steering    u_i' = lambda_i, from v0 until the mean command reaches v_d
#   S2 Moving      u1 = u2 = v_d
#   S3 Turning     u1/u2 = turn_ratio (left) or 1/turn_ratio (right), mean v_d
#   S4 Stationary  u_i' = -lambda_i until the commands are 0, then at rest
# Generic: the application's planner (the interface layer) supplies the event trigger as
#   turn_start  (boolean)  a turn must start now
#   turn_dir    (+1 / -1)  left / right, read when the turn starts
#   turn_goal   (rad)      the heading at which that turn ends
#   brake_start (boolean)  braking must start now
# and the application's task file the constants v_d, v0, lambda1, lambda2, b.

# Paper 3.3: R = (p + 1)/(p - 1) b with p = v1/v2 > 1; with p = 2, R = 3 b.
const turn_ratio = 2
const R = (turn_ratio + 1) / (turn_ratio - 1) * b
# In a turn the commands are v_d (1 + dir b/R) and v_d (1 - dir b/R): their ratio is
# turn_ratio^dir, their mean v_d, and omega = (u1 - u2)/(2 b) = dir v_d / R.
const turn_split = b / R

automaton Controller {
  var u1 = v0 unit m/s          # commanded rim speed, right wheel [m/s]
  var u2 = v0 unit m/s          # commanded rim speed, left wheel [m/s]
  var a1 = lambda1 unit m/s^2     # commanded acceleration of u1 [m/s^2]
  var a2 = lambda2 unit m/s^2     # commanded acceleration of u2 [m/s^2]
  var dir = 1          # latched at a turn's start: +1 left, -1 right
  var goal = 0 unit rad         # latched at a turn's start: heading at which it ends [rad]

  initial mode Steering {
    flow { u1' = a1; u2' = a2 }
    jump Moving when (u1 + u2) / 2 >= v_d do { u1 := v_d; u2 := v_d; a1 := 0; a2 := 0 }
  }

  mode Moving {
    jump Turning when turn_start do {
      u1 := v_d * (1 + turn_dir * turn_split)
      u2 := v_d * (1 - turn_dir * turn_split)
      dir := turn_dir
      goal := turn_goal
    }
    jump Stationary when brake_start do { a1 := -lambda1; a2 := -lambda2 }
  }

  mode Turning {
    jump Moving when dir * (phi - goal) >= 0 do { u1 := v_d; u2 := v_d }
  }

  mode Stationary {
    flow { u1' = a1; u2' = a2 }
    # The commands reach 0 together (lambda1 = lambda2): stop exactly, then nothing moves.
    jump Stationary when u1 <= 0 and a1 < 0 do { u1 := 0; u2 := 0; a1 := 0; a2 := 0 }
  }
}
