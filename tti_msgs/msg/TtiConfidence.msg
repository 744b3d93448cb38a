# The uncertainty that goes with the TtiEstimate of the same stamp and method (docs/design.md 5.4).

# Same stamp and frame_id as the matching TtiEstimate.
std_msgs/Header header
string method

# Standard error of tti_s [s] (posterior sd, observed information, or the thesis-style
# empirical table); NaN where the method gives none.
float64 standard_error_s

# Interval on the TTI at interval_level (e.g. 0.90) [s]; the upper limit may be +Inf when the
# likelihood does not bound it (a one-sided statement).
float64 interval_lower_s
float64 interval_upper_s
float64 interval_level

# Scalar confidence in [0, 1]; its meaning depends on confidence_kind (CONFIDENCE_* below).
float64 confidence
uint8 confidence_kind

# The method's own fit cost at the estimate (thesis dot product, SSE of eq. 4.15, or
# negative log-likelihood), for the empirical confidence of thesis 4.6.
float64 fit_cost

# No confidence: the estimate is invalid.
uint8 CONFIDENCE_NONE = 0
# Posterior probability that the true TTI lies within +/-20 % of tti_s (thesis 5.2.3 rule).
uint8 CONFIDENCE_POSTERIOR_20PCT = 1
# Empirical: fraction of simulated runs with a similar estimate and fit cost whose error was
# under 20 % of TTI (thesis 4.6).
uint8 CONFIDENCE_EMPIRICAL_20PCT = 2
