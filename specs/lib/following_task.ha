# Dynamic path following (paper 4.2): the task data, shared by following.ha (PD wheels) and
# following_ideal.ha (ideal wheels).
#
# P_d: y = x, v_d = 5 m/s, v0 = 0, lambda = 5 m/s^2; initial poses Pa0 = (5, 1, -pi/2),
# Pb0 = (7, 1, -pi/2), Pc0 = (9, 1, -pi/2).  Expected Controller modes: Steering, Moving
# (zero time), Turning (left), Moving, Turning (right), Moving, Stationary.

const b = 0.5 unit m        # half axle length [m]
const v_d = 5 unit m/s        # desired speed [m/s]
const v0 = 0 unit m/s         # initial speed [m/s]
const lambda1 = 5.0 unit m/s^2  # steering / braking slope, right wheel [m/s^2]
const lambda2 = 5.0 unit m/s^2  # steering / braking slope, left wheel [m/s^2]

# The controller and the planner use the constants above: import them after.
import "controller.ha"
import "following_planner.ha"

# Pose of the robot's point P0; nominal Pa0, the checker's initial set x0 in [5, 9].
var x = 5 in [5, 9] unit m
var y = 1 unit m
var phi = -pi / 2 unit rad

scenario Pa { x = 5; y = 1; phi = -pi / 2 }
scenario Pb { x = 7; y = 1; phi = -pi / 2 }
scenario Pc { x = 9; y = 1; phi = -pi / 2 }

property stays_above: always y >= -3.5
property converges: eventually (Controller.Stationary and abs(y - x) <= 0.5 and abs(phi - pi/4) <= 0.03) within 8

# What the plots draw besides the runs (paper Figs. 12-13): the desired path y = x.
picture {
  path desired: (0, 0), (15, 15)
}
