# CommandStatus: answer to one WingCommand.
#
# A rejected command changes nothing: coefficients then holds the values still in force.

# stamp: ROS (wall-clock) time at which the command was handled; frame_id: unused (empty).
std_msgs/Header header

# True if the command was applied.
bool accepted

# Name of the offending WingCommand field ("k_phi", "k_theta", "k_psi", "m_max");
# empty if accepted.
string field

# Human-readable reason for a rejection; empty (or informative) if accepted.
string reason

# Integration step index at which the command took effect (if accepted), or the step at
# which it was rejected.
uint64 applied_at_step

# Coefficients in force after the command.
Coefficients coefficients
