# The VLM's answer, parsed into one action of the paper's action space.
std_msgs/Header header
string request_id
string raw_text
# navigate, explore, find_new_rooms, done (yes or no for a target check); empty when invalid.
string action
# The object id (navigate) or room id (explore) as text; empty otherwise.
string argument
bool valid
string invalid_reason
uint32 prompt_tokens
uint32 generated_tokens
float64 prompt_seconds
float64 generation_seconds
string backend
