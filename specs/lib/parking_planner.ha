# Interface for the parking task (paper 3.3, Fig. 7 and 10): path planner and event trigger.
#
# The desired path is the polyline A - C - E - G.  The planner replaces each inner corner by
# the tangent arc of radius R (the Controller's turning radius): for a heading change delta
# the arc touches both legs at d = R tan(|delta|/2) from the corner (the paper's turning
# point P_t = (x_c - d, y_a) for the first corner).  The mode of Planner is the segment of
# the planned path the robot is on; it follows the Controller's mode, so each of its guards
# is false when it is entered and no two jumps are ever enabled at once.
#
# Event trigger (the Controller's guards):
#   turn_start  on a leg before a corner: the position projected on the leg's direction
#               passes the turning point;
#   turn_goal   the next leg's heading (the turn ends when phi reaches it);
#   brake_start on the last leg: the projected position passes the point
#               v_d^2/(2 lambda) before G, so the robot comes to rest at G.

const Ax = 0
const Ay = 0
const Cx = 20
const Cy = 0
const Ex = 14
const Ey = 6
const Gx = 14
const Gy = 14

# Leg headings: 0, 135 deg, 90 deg.
const hAC = atan2(Cy - Ay, Cx - Ax)
const hCE = atan2(Ey - Cy, Ex - Cx)
const hEG = atan2(Gy - Ey, Gx - Ex)
# Signed heading changes at C (+135 deg, left) and E (-45 deg, right), wrapped to (-pi, pi].
const deltaC = atan2(sin(hCE - hAC), cos(hCE - hAC))
const deltaE = atan2(sin(hEG - hCE), cos(hEG - hCE))
const dirC = deltaC / abs(deltaC)
const dirE = deltaE / abs(deltaE)
# Distance from each corner to its tangent points.
const dC = R * tan(abs(deltaC) / 2)
const dE = R * tan(abs(deltaE) / 2)
# Turning points: d before the corner on the arriving leg.
const tCx = Cx - dC * cos(hAC)
const tCy = Cy - dC * sin(hAC)
const tEx = Ex - dE * cos(hCE)
const tEy = Ey - dE * sin(hCE)
# Brake point: the braking distance before G on the last leg.
const brake_len = v_d^2 / (2 * lambda1)
const kGx = Gx - brake_len * cos(hEG)
const kGy = Gy - brake_len * sin(hEG)

automaton Planner {
  initial mode LegAC {
    jump ArcC when Controller.Turning
  }
  mode ArcC {
    jump LegCE when Controller.Moving
  }
  mode LegCE {
    jump ArcE when Controller.Turning
  }
  mode ArcE {
    jump LegEG when Controller.Moving
  }
  mode LegEG {
    # last segment: braking starts here, and the robot stops at G
  }
}

# The robot has passed a turning point / the brake point: its position projected on the
# current leg's direction is past that point.
let past_tC = (x - tCx) * cos(hAC) + (y - tCy) * sin(hAC) >= 0
let past_tE = (x - tEx) * cos(hCE) + (y - tEy) * sin(hCE) >= 0
let past_kG = (x - kGx) * cos(hEG) + (y - kGy) * sin(hEG) >= 0

let turn_start = (Planner.LegAC and past_tC) or (Planner.LegCE and past_tE)
let turn_dir = if Planner.LegAC then dirC else dirE
let turn_goal = if Planner.LegAC then hCE else hEG
let brake_start = Planner.LegEG and past_kG
