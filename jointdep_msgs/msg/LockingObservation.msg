# One observation o_m: the locking state of one joint at the configuration actually reached.
std_msgs/Header header          # stamp: when the locking state was observed
uint32 step                     # exploration step that produced the observation (0-based)
uint32 index                    # which observation of its step (0-based, in the order the step made them)
string joint                    # joint whose locking state was observed
bool locked                     # true if the joint could not be moved
string[] names                  # joint names of the configuration, same order as positions
float64[] positions             # reached joint positions [rad or m], one per name
string source                   # who answered: "sim", "human", "failed_motion", "bag", ...
string exploration              # id of the exploration that made it ("" = any); belief_node ignores others
float64 p_wrong                 # probability that the locked/unlocked answer is wrong, in [0, 0.5) [-]
