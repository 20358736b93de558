# Whether a node of the graph can do its work yet, and what it still waits for; published by every node on its
# private topic ~/ready at its start and whenever that changes, latched (transient-local, keep-last 1), so a
# client that joins late sees it at once.
std_msgs/Header header          # stamp: when the readiness was published (the node's clock)
string node                     # fully qualified name of the node
bool ready                      # true: nothing left to wait for
string[] waiting_for            # what it still waits for, human-readable ("joint states on /joint_states"); [] if ready
