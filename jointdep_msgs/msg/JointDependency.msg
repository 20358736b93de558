# Posterior over the master of one joint, P(D^j | data).
string joint                    # the slave joint j
string[] candidates             # candidate masters (joint names), then "independent"
float64[] probability           # posterior probability per candidate, same order, sums to 1 [-]
float64 entropy                 # entropy of the posterior [nat]
