# The belief over the dependency structure of every joint, published after every change.
std_msgs/Header header          # stamp: when the belief was computed
uint32 observations             # number of locking observations the belief is conditioned on
uint32 revision                 # increases with every change (observation, segmentation, reset)
uint32 epoch                    # number of resets of the observation log so far
string exploration              # id of the exploration this belief belongs to ("" = any)
JointDependency[] joints        # one posterior per joint
float64 entropy_sum             # sum of the per-joint entropies [nat]
