# Why an action server rejected a goal at its goal response, which carries no reason (only "accepted").
# Every MoveJoints server publishes one per rejected goal on `<action name>/refusals` (reliable,
# transient-local, the last 50 kept); the client matches goal_id with the goal it was refused.
std_msgs/Header header                  # stamp: when the goal was rejected
unique_identifier_msgs/UUID goal_id     # the rejected goal's id, as the client sent it
uint8 outcome                           # MoveJoints.Result's REJECTED_LIMITS, REJECTED_BUSY or REJECTED_INVALID
string message                          # the reason, naming the joint or field at fault
