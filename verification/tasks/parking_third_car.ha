# Verification task: the parking robot (ideal wheels) with a third parked car standing on the
# last leg of the planned path.
#
# By hand (specs/lib/parking_planner.ha): with ideal wheels the second turn ends with the
# heading exactly 90 deg at x = 14 + (x_te - tEx), |x - 14| <= 0.0902 (see parking_tight.ha),
# and the robot then drives straight up the leg E-G from y < 6.3 to y = 14 (it brakes from
# y = 9.5 and stops at y = 14 exactly). So every run crosses the box x in [13.5, 14.5],
# y in [10, 11] (the nominal run brakes from y = 9.5 at t = 10.9508 and reaches y = 10 at
# t = 10.9508 + 3 - sqrt(8) = 11.1224), and no run gets beyond y = 14.
system ParkingThirdCar
import "../../specs/lib/parking_task.ha"
import "../../specs/lib/robot_ideal.ha"
horizon 20

# FALSE for every run: the robot drives through the third car.
property third_car: always not (x in [13.5, 14.5] and y in [10, 11])
# WITNESSED: the same, as a reachability question.
property hits_third_car: reachable x in [13.5, 14.5] and y in [10, 11]
# TRUE: a car just behind the parking place (y >= 14.2) is never touched (y <= 14).
property car_behind: always not (x in [13.5, 14.5] and y in [14.2, 15])
