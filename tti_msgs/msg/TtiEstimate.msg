# A time-to-intercept estimate from one window of data (thesis ch. 3 and 4, docs/design.md 5).
# Published on /tti/<method family>/estimate, paired with a TtiConfidence of the same stamp.

# stamp: end of integration of the last frame in the window; frame_id: uv_array.
std_msgs/Header header

# Estimator that produced it, e.g. "param_match/thesis", "param_match/poisson",
# "curve_fit/thesis", "curve_fit/profile", "fusion/joint", "track".
string method

# True when tti_s is an estimate to be used; false when status says why not.
bool valid

# Why the estimate is (in)valid (STATUS_* below), with a human-readable message.
uint8 status
string message

# Time to intercept from the header stamp [s].
float64 tti_s

# Range at the header stamp [m]; NaN where the method does not estimate it (curve fit).
float64 range_m

# Closing velocity [m/s]; NaN where not estimated.
float64 closing_velocity_mps

# Source radiant intensity in band [mW/sr]; NaN where not estimated.
float64 intensity_mw_sr

# Best-matching canonical atmosphere (thesis table 3.1, 1..27); -1 where none.
int32 atmosphere_index

# Iterations of the fit or search (Newton-Raphson steps, entries scored, ...).
uint32 iterations

# CPU time spent on this estimate [s].
float64 compute_time_s

# Stamp of the first frame in the window, and how many frames (or bins) it held.
builtin_interfaces/Time window_start
uint32 frames_used

uint8 STATUS_OK = 0
# Newton-Raphson: successive steps grew (thesis 4.3.4.2).
uint8 STATUS_DIVERGED = 1
# Newton-Raphson: the Hessian Dg was singular (thesis 4.3.4.2).
uint8 STATUS_SINGULAR = 2
# The iteration limit was reached before the tolerance (thesis 4.3.4.3).
uint8 STATUS_MAX_ITERATIONS = 3
# Fewer frames or bins than the method needs.
uint8 STATUS_INSUFFICIENT_DATA = 4
# Input of the wrong shape, or with NaN or negative counts.
uint8 STATUS_BAD_INPUT = 5
# No signal: all counts zero or flat, nothing to fit.
uint8 STATUS_NO_SIGNAL = 6
# Saturated pixels in the window: counts are biased low.
uint8 STATUS_SATURATED = 7
# The estimate lies at the edge of the searchable range (a bound, not an estimate).
uint8 STATUS_AT_BOUND = 8
# The data stream stalled or its stamps disagree with the other stream.
uint8 STATUS_STREAM_FAULT = 9
# The track was (re)initialised; the value is a first estimate.
uint8 STATUS_TRACK_RESET = 10
# The data do not fit the model: no source in the prior gives them (a goodness-of-fit test of the
# deviance at the best fit failed: hostile or corrupted data, a faulty sensor, a second source).
# The value fields are those of the best fit, for diagnosis only.
uint8 STATUS_MISFIT = 11
