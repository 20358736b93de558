# The segment borders of every joint at once, published by cpd_node at its start and after every change;
# latched (transient-local, keep-last 1), so a node that joins late gets every joint's latest borders at once.
std_msgs/Header header          # stamp: when the borders last changed
uint64 revision                 # increases with every change, also across restarts (see jointdep_core Revisions)
JointSegmentation[] joints      # the latest segmentation of every joint, in the world's joint order
