# The navigator asks for the next high-level action.
std_msgs/Header header
string request_id
string task_id
string goal_text
# Short outcome lines of the last actions, oldest first ("navigate(O3): reached").
string[] history
# Frames stamped in [lookaround_start, lookaround_end] form the panorama; zero stamps mean none.
builtin_interfaces/Time lookaround_start
builtin_interfaces/Time lookaround_end
# A target check instead of a decision: is object check_object_id the goal (answer yes or no)?
# Asked when the decider answered done() next to that object, or navigate() reached it; false for a
# decision request.
bool check
uint32 check_object_id
