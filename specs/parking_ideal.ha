# Parallel parking (paper 4.1), ideal wheels (v_i = u_i).
system ParkingIdeal
import "lib/parking_task.ha"
import "lib/robot_ideal.ha"
horizon 20
