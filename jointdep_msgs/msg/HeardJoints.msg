# What cpd_node has heard of the joint-state stream, published on jointdep/segments/heard (latched,
# keep-last 1) a few times a second while the stream goes on: where it last heard each joint and how many
# motions of it it has counted. With `idle` (no motion in progress: every motion heard so far is counted), a
# joint heard away from where a motion of it started and its count not moved lost that motion: its joint
# states never reached cpd_node, and a planner makes the motion again instead of waiting for its borders.
std_msgs/Header header          # stamp: of the last joint state given to the motion tracker
bool idle                       # no motion in progress
string[] names                  # the world's joints
float64[] positions             # where each was last heard [rad or m]
uint32[] motions                # finished motions of each counted so far (learned, ignored or lost)
