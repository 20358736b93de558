# How far the exploration is, published by the explorer (maxce_node) at its start, at every chosen action and when
# it has done its steps; latched (transient-local, keep-last 1), so a monitor that joins late sees it at once.
uint8 STARTING = 0              # waiting for the graph (servers, joint states, belief_node's state)
uint8 RUNNING = 1               # carrying out its steps
uint8 FINISHED = 2              # has done all its steps
std_msgs/Header header          # stamp: when the progress was published
uint64 revision                 # increases with every publication, also across restarts (from the wall clock, ns)
string explorer                 # fully qualified name of the explorer node
string exploration              # id written into its observations ("" = any)
uint8 phase                     # STARTING, RUNNING or FINISHED
uint32 step                     # the last step chosen (0 before the first)
uint32 steps                    # the number of steps it makes (max_actions)
uint32 belief_revision          # a DependencyBelief revision that holds every observation it has recorded (0: none)
