# Parallel parking (paper 4.1): the task data, shared by parking.ha (PD wheels) and
# parking_ideal.ha (ideal wheels).
#
# v_d = 3 m/s, v0 = 0, lambda_1 = lambda_2 = 1.0 m/s^2, P0 = (0, 0, 0 deg); the path
# A(0,0) - C(20,0) - E(14,6) - G(14,14); P_f = (14, 14, 90 deg).  Expected Controller modes:
# Steering, Moving, Turning (left), Moving, Turning (right), Moving, Stationary.

const b = 0.5 unit m        # half axle length [m]
const v_d = 3 unit m/s        # desired speed [m/s]
const v0 = 0 unit m/s         # initial speed [m/s]
const lambda1 = 1.0 unit m/s^2  # steering / braking slope, right wheel [m/s^2]
const lambda2 = 1.0 unit m/s^2  # steering / braking slope, left wheel [m/s^2]

# The controller and the planner use the constants above: import them after.
import "controller.ha"
import "parking_planner.ha"

# Pose of the robot's point P0; the initial set is the checker's: +-5 cm, +-0.5 deg.
var x = 0 in [-0.05, 0.05] unit m
var y = 0 in [-0.05, 0.05] unit m
var phi = 0 in [-0.5 * pi / 180, 0.5 * pi / 180] unit rad

# Two parked cars on either side of the parking place x = 14, y <= 14.
property parked_cars: always not (x in [15, 17] and y in [7, 14]) and not (x in [11, 13] and y in [7, 14])
property heading_bounds: always phi >= -0.05 and phi <= 2.53
property parks: eventually (Controller.Stationary and abs(x - 14) <= 0.25 and abs(y - 14) <= 0.05 and abs(phi - pi/2) <= 0.03) within 16

# What the plots draw besides the runs (paper Fig. 10): the planned path A - C - E - G, the two
# parked cars beside the parking place (the regions of parked_cars) and the goal G.
picture {
  path planned: (Ax, Ay), (Cx, Cy), (Ex, Ey), (Gx, Gy)
  box car_right: [15, 17], [7, 14]
  box car_left: [11, 13], [7, 14]
  point G: (Gx, Gy)
}
