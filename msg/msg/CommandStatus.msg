# CommandStatus: answer to one WingCommand, parameter change or service call, and the report of
# a divergence.
#
# A rejected command changes nothing: coefficients then holds the values still in force.

# Values of `source`: what this status answers.
# A WingCommand on ~/command.
string SOURCE_COMMAND="command"
# A parameter change (the parameter is named in `field`).
string SOURCE_PARAMETER="parameter"
# ~/reset: the wing back to rest.
string SOURCE_RESET="reset"
# ~/pause and ~/resume.
string SOURCE_PAUSE="pause"
string SOURCE_RESUME="resume"
# No request: the state diverged and the wing was reset to rest.
string SOURCE_DIVERGENCE="divergence"

# stamp: ROS (wall-clock) time at which the command was handled; frame_id: unused (empty).
std_msgs/Header header

# True if the command was applied.
bool accepted

# What this status answers (one of the SOURCE_* values above).
string source

# Name of the offending WingCommand field ("k_phi", "k_theta", "k_psi", "m_max") or parameter;
# for an accepted parameter change, the parameter's name; for a divergence, the angle
# ("stroke", "deviation", "rotation"); otherwise empty.
string field

# Human-readable reason for a rejection; empty (or informative) if accepted.
string reason

# Integration step index at which the command took effect (if accepted), or the step at
# which it was rejected.
uint64 applied_at_step

# Coefficients in force after the command.
Coefficients coefficients
