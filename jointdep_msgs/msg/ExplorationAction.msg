# The action chosen by the exploration strategy: where to move, and which joint to query there.
std_msgs/Header header          # stamp: when the action was chosen
uint32 step                     # exploration step (0-based)
string strategy                 # "maxce", "entropy" or "random"
string[] names                  # joint names of the target configuration
float64[] target                # target joint positions [rad or m], one per name
string query_joint              # joint whose locking state is queried at the reached configuration
float64 score                   # strategy score of the action (expected KL [nat] for maxce)
