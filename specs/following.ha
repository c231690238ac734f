# Dynamic path following (paper 4.2), wheels under computed-torque PD control.
system Following
import "lib/following_task.ha"
import "lib/robot_pd.ha"
horizon 10
