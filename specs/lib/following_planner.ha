# Interface for dynamic path following (paper 3.3, Fig. 8, 4.2): path planner and event
# trigger, for the desired path y = x approached from below it.
#
# The planned path (Fig. 8), segment by segment (the modes of Planner):
#   Accelerate  straight along phi0 while the Controller steers up to v_d;
#   ArcIn       at once a left turn on the circle C_r, of radius R and centre
#               (x + R cos(phi + pi/2), y + R sin(phi + pi/2)) at the turn's start, until
#               the heading is 135 deg, perpendicular to the path (the Controller is in
#               Moving for zero time in between);
#   Approach    straight towards the path until the signed distance (y - x)/sqrt(2)
#               reaches -R;
#   ArcOut      a right turn until the heading is 45 deg: its centre lies at signed
#               distance -R too, so the turn ends on the path;
#   OnPath      along the path until x >= x_brake, then braking to rest.
# Planner follows the Controller's mode, so each of its guards is false when it is entered.

const path_heading = atan2(1, 1)                 # the path y = x: 45 deg
const approach_heading = path_heading + pi / 2   # perpendicular to it, towards it: 135 deg
const x_brake = 12

automaton Planner {
  initial mode Accelerate {
    jump ArcIn when Controller.Turning
  }
  mode ArcIn {
    jump Approach when Controller.Moving
  }
  mode Approach {
    jump ArcOut when Controller.Turning
  }
  mode ArcOut {
    jump OnPath when Controller.Moving
  }
  mode OnPath {
    # last segment: braking starts here
  }
}

# Signed distance from the path y = x, positive above it.
let path_distance = (y - x) / sqrt(2)

let turn_start = Planner.Accelerate or (Planner.Approach and path_distance >= -R)
let turn_dir = if Planner.Accelerate then 1 else -1
let turn_goal = if Planner.Accelerate then approach_heading else path_heading
let brake_start = Planner.OnPath and x >= x_brake
