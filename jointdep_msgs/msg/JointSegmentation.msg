# Segment-border probabilities of one joint in joint space (paper eq. 7), learned from F/T change points.
std_msgs/Header header          # stamp: when the segmentation was last updated
string joint                    # name of the joint this segmentation belongs to
float64 lower                   # lower edge of the first bin [rad or m]
float64 upper                   # upper edge of the last bin [rad or m]
float64 bin_width               # width of one bin [rad or m]
float64[] border_probability    # P(segment border in bin q), one entry per bin, each in [0, 1]
uint32 samples                  # number of F/T samples merged into this segmentation
uint32 motions                  # number of finished motions of the joint seen so far (learned or ignored)
