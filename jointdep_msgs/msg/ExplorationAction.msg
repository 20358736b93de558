# The action chosen by the exploration strategy: where to move, and which joint to query there.
# Published when the action is chosen (outcome OUTCOME_PENDING) and again, with the same header and the
# motion's outcome, when the step is recorded; a subscriber keeping the last message per step has both.
uint8 OUTCOME_PENDING = 255     # the motion has not ended yet
uint8 OUTCOME_NONE = 254        # the action moves no joint
std_msgs/Header header          # stamp: when the action was chosen
uint32 step                     # exploration step (0-based)
string strategy                 # "maxce", "maxce-plan", "entropy" or "random"
string[] names                  # joint names of the target configuration
float64[] target                # target joint positions [rad or m], one per name
string[] moved                  # the joints the motion drives (their target differs from where they stand)
string query_joint              # joint whose locking state is queried at the reached configuration
float64 score                   # strategy score of the action (expected KL [nat] for maxce)
string[] plan_names             # maxce-plan: the joints of the motions planned after this one, in order
float64[] plan_targets          # their targets [rad or m], one per plan_names entry (empty for one step)
uint8 outcome                   # the motion's outcome, a MoveJoints Result outcome constant (REACHED 0,
                                # BLOCKED 1, ...), OUTCOME_NONE or OUTCOME_PENDING
