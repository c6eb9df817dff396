# The point-goal planner's progress toward its current goal.
uint8 IDLE=0
uint8 MOVING=1
uint8 REACHED=2
uint8 BLOCKED=3
uint8 STALE=4
std_msgs/Header header
string goal_id
uint8 state
float64 distance_to_goal_m
