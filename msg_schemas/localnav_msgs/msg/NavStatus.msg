# The navigator's state, published on every change and at 1 Hz.
uint8 IDLE=0
uint8 DECIDING=1
uint8 MOVING=2
uint8 LOOKING_AROUND=3
uint8 SUCCEEDED=4
uint8 FAILED=5
std_msgs/Header header
uint8 state
string task_id
string current_action
uint32 queries
uint32 repeats
float64 distance_travelled_m
