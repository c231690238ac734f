# Plant kinematics (paper eq. 1, 2, 9), shared by both wheel models.
#
# Two driven wheels on one axle, half axle length b; v1 (right) and v2 (left) are the wheel
# rim speeds, defined by the wheel model that imports this file (robot_ideal.ha: v_i = u_i;
# robot_pd.ha: computed-torque PD loop).  x, y, phi are declared by the task file.
let v = (v1 + v2) / 2            # forward speed [m/s]
let omega = (v1 - v2) / (2 * b)  # turning rate [rad/s]

automaton Robot {
  initial mode Drive {
    flow {
      x' = v * cos(phi)
      y' = v * sin(phi)
      phi' = omega
    }
  }
}
