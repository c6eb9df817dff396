# An instruction for the handheld operator (or a pose target for a robot).
uint8 STOP=0
uint8 WALK_TO=1
uint8 TURN_TO=2
uint8 LOOK_AROUND=3
std_msgs/Header header
uint8 command
geometry_msgs/Pose target
string text
