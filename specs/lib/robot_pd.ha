# Wheels under computed-torque PD control (paper eq. 3, 10, 11).
#
# With the feedback linearisation of eq. (10) each wheel's angle error e_i (measured as rim
# distance) obeys e'' + kd e' + kp e = 0 (eq. 11).  As first-order states, with the command
# u_i and its acceleration du_i = a_i from the Controller:
#   e_i' = v_i - u_i
#   v_i' = a_i - kd (v_i - u_i) - kp e_i
# A step of u_i (at a turn's start or end) leaves v_i and e_i continuous; kp = 100, kd = 20
# make the loop critically damped (natural frequency 10 rad/s).
import "kinematics.ha"

const kp = 100 unit 1/s^2
const kd = 20 unit 1/s

automaton Wheels {
  var e1 = 0 unit m    # right wheel error [m]
  var e2 = 0 unit m    # left wheel error [m]
  var v1 = v0 unit m/s   # right wheel rim speed [m/s]
  var v2 = v0 unit m/s   # left wheel rim speed [m/s]
  initial mode Track {
    flow {
      e1' = v1 - u1
      e2' = v2 - u2
      v1' = a1 - kd * (v1 - u1) - kp * e1
      v2' = a2 - kd * (v2 - u2) - kp * e2
    }
  }
}
