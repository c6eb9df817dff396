# Hydra's scene-graph update (hydra_msgs/msg/DsgUpdate); layer_contents is
# spark_dsg DynamicSceneGraph.to_binary(include_mesh=False).
std_msgs/Header header
uint8[] layer_contents
uint64[] deleted_nodes
uint64[] deleted_edges
bool full_update
int64 sequence_number
