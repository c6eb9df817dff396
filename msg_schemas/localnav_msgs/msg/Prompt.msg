# A set-of-marks prompt for the VLM decider.
std_msgs/Header header
string request_id
string task_id
string goal_text
string style
string text
# The current RGB frame with object ids drawn on it (rgb8); empty when no frame arrived yet.
sensor_msgs/Image image
# The stitched look-around panorama (rgb8); empty when the last action was no look-around.
sensor_msgs/Image panorama
uint32[] valid_object_ids
uint32[] valid_room_ids
# A target check's question (DecisionRequest.check): the answer is yes or no, not an action.
bool check
