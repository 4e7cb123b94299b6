# WingbeatSummary: figures of merit and kinematics of one completed wingbeat.
#
# Units SI (REP 103): rad, s/m; other fields non-dimensional.

# Values of the pattern field.
string PATTERN_OVAL="oval"
string PATTERN_FIGURE_OF_EIGHT="figure-of-eight"
string PATTERN_ERRATIC="erratic"

# stamp: ROS (wall-clock) time at which the wingbeat ended; frame_id: the wing frame.
std_msgs/Header header

# Index of the wingbeat summarised, counted from 0.
uint64 wingbeat

# Wingbeat-mean lift over weight (non-dimensional): the mean over the wingbeat of
# WingAero.force_coefficient (2 F_Z / (m g), two wings). 1 = hover.
float64 lift_to_weight

# Wingbeat power loading: mean vertical force / mean input power over the wingbeat (s/m).
float64 power_loading

# Extrema of the Euler angles over the wingbeat (rad).
float64 stroke_max
float64 stroke_min
float64 deviation_max
float64 deviation_min
float64 rotation_max
float64 rotation_min

# Three-harmonic fits of the Euler angles over the wingbeat.
FourierSeries stroke
FourierSeries deviation
FourierSeries rotation

# Shape of the wing-tip path in the stroke plane: one of the PATTERN_* values above.
string pattern

# Coefficients in force during this wingbeat.
Coefficients coefficients
