# The belief over the dependency structure of every joint, published at start and after every change: on
# jointdep/belief/latest the latest only (latched, keep-last 1), on jointdep/belief every revision (latched, deep).
std_msgs/Header header          # stamp: when the belief was computed
uint32 observations             # number of locking observations the belief is conditioned on
uint32 revision                 # increases with every change (observation, segmentation, reset) and start; higher
                                # than every revision published before for the same log, also across restarts
uint32 epoch                    # number of resets of the observation log so far
string exploration              # id of the exploration this belief belongs to ("" = any)
JointDependency[] joints        # one posterior per joint
float64 entropy_sum             # sum of the per-joint entropies [nat]
