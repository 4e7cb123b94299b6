# DriveSample: one drive frame of a board under test (hardware in the loop, docs/hil.md), the
# same fields as the 40-byte UDP/serial drive frame. In on ~/drive (best effort, keep last 1)
# from a micro-ROS board; a recording holds every drive frame received on any link as this.
# Units: SI (REP 103).

# The drive is on (clear: drive off, the safe state).
uint32 FLAG_ENABLE=1
# Back to rest; this frame is tick 0 (a rebooted board resyncs).
uint32 FLAG_RESTART=2

# stamp: when the board sent it (its clock), or in a recording when the frame arrived;
# frame_id: unused (empty).
std_msgs/Header header

# The board's counter (wrapping).
uint32 seq
# In lockstep, the control tick this frame is for (0, 1, 2, ...); otherwise 0.
uint64 tick
# The drive value: the stroke torque (N m) or the voltage (V), per the node's actuator.
float64 u0
# The second channel: the piezo's bias rail (V); else 0.
float64 u1
# FLAG_* bits; the others are reserved (0).
uint32 flags
