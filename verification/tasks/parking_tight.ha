# Verification task: the parking robot (ideal wheels) with the tolerance of `parks` on x
# tightened around its true worst case.
#
# By hand: with ideal wheels the robot drives the planned lines and arcs exactly, with the
# heading error phi0 until the first turn. From (x0, y0, phi0):
#   first turn starts at x = tCx = 20 - R tan(67.5 deg) = 16.37868 (R = 1.5),
#     y = y0 + (tCx - x0) tan(phi0); it ends with heading exactly 135 deg at
#     (x1, y1) = (tCx - R sin(phi0) + R/sqrt(2), y_tc + R cos(phi0) + R/sqrt(2));
#   the second turn starts where the projection on leg C-E passes tE, at
#     x_te = (x1 + y1 + tEx - tEy) / 2, and ends with heading exactly 90 deg at
#     x = x_te + R (1/sqrt(2) - 1); x stays there; braking starts at y = 9.5 and stops the
#     robot at y = 14 exactly, heading pi/2, at rest (t = 13.80..14.00 < 16).
#   So at rest  x - 14 = D / 2,  D = y0 + (tCx - x0) tan(phi0) + R (cos(phi0) - 1 - sin(phi0)),
#   |x - 14| is largest at the corners (x0, y0, phi0) = (-0.05, -0.05, -0.5 deg): 0.0901691 and
#   (-0.05, 0.05, +0.5 deg): 0.0901120 (the simulator agrees to 1e-9). y and phi are exact, so
#   `parks` with tolerance e on x holds iff e >= 0.0901691.
system ParkingTight
import "../../specs/lib/parking_task.ha"
import "../../specs/lib/robot_ideal.ha"
horizon 20

# FALSE, only near the corners of the initial set (|x - 14| > 0.088 needs |D| > 0.176).
property parks_088: eventually (Controller.Stationary and abs(x - 14) <= 0.088 and abs(y - 14) <= 0.05 and abs(phi - pi/2) <= 0.03) within 16
# FALSE, only very near the two worst corners: tightened just below the truth 0.0901691.
property parks_0900: eventually (Controller.Stationary and abs(x - 14) <= 0.0900 and abs(y - 14) <= 0.05 and abs(phi - pi/2) <= 0.03) within 16
# TRUE: just above the truth 0.0901691.
property parks_0905: eventually (Controller.Stationary and abs(x - 14) <= 0.0905 and abs(y - 14) <= 0.05 and abs(phi - pi/2) <= 0.03) within 16
# TRUE, with room.
property parks_095: eventually (Controller.Stationary and abs(x - 14) <= 0.095 and abs(y - 14) <= 0.05 and abs(phi - pi/2) <= 0.03) within 16
