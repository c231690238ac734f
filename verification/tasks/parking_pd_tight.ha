# Verification task: the parking robot with PD-controlled wheels (specs/parking.ha), with the
# tolerance of `parks` on x tightened around its true worst case, and a third parked car on the
# last leg.
#
# No closed form (the wheel loop lags the commands, so the turns overshoot and the robot never
# comes exactly to rest): the bounds are numerical (verification/derive.py parking_pd: the
# simulator at rtol 1e-9, samples every 1 ms, the 8 corners and a 5 x 5 x 5 grid of the initial
# box). In Stationary with |y - 14| <= 0.05 and |phi - pi/2| <= 0.03, the smallest |x - 14| up
# to t = 16 is largest at the corner (x0, y0, phi0) = (-0.05, 0.05, +0.5 deg): 0.14566
# (nominal run: 0.0565); it is affine-like in the initial values, so the corners bound it.
# The robot drives up the last leg near x = 14 + 0.06 and brakes from y = 9.5: every run crosses
# the box x in [13.5, 14.5], y in [10, 11].
system ParkingPDTight
import "../../specs/lib/parking_task.ha"
import "../../specs/lib/robot_pd.ha"
horizon 20

# FALSE, only near the corner (-0.05, 0.05, +0.5 deg) and its neighbour (0.05, 0.05, +0.5 deg)
# (0.14523), tightened just below the truth 0.14566.
property parks_014: eventually (Controller.Stationary and abs(x - 14) <= 0.14 and abs(y - 14) <= 0.05 and abs(phi - pi/2) <= 0.03) within 16
# TRUE: just above the truth 0.14566.
property parks_015: eventually (Controller.Stationary and abs(x - 14) <= 0.15 and abs(y - 14) <= 0.05 and abs(phi - pi/2) <= 0.03) within 16
# FALSE for every run: the robot drives through a third car on the last leg.
property third_car: always not (x in [13.5, 14.5] and y in [10, 11])
# Flow*'s precision bar on the PD variant: parks with the x tolerance tightened to 0.17
property parks_017: eventually (Controller.Stationary and abs(x - 14) <= 0.17 and abs(y - 14) <= 0.05 and abs(phi - pi/2) <= 0.03) within 16
