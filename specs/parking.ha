# Parallel parking (paper 4.1), wheels under computed-torque PD control.
system Parking
import "lib/parking_task.ha"
import "lib/robot_pd.ha"
horizon 20
