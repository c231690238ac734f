# Dynamic path following (paper 4.2), ideal wheels (v_i = u_i).
system FollowingIdeal
import "lib/following_task.ha"
import "lib/robot_ideal.ha"
horizon 10

# From Pa0 (the earliest start) the robot is on the path at t = 3.4807 s: after 3.4 s it is not.
property early_landing: reachable Controller.Moving and abs(y - x) <= 0.01 and time <= 3.6
property too_early: reachable Controller.Moving and abs(y - x) <= 0.01 and time <= 3.4
