# An object-goal task: find and navigate to the closest instance of goal_text.
std_msgs/Header header
string task_id
string goal_text
