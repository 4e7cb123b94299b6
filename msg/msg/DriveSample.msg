# DriveSample: one drive frame of a board under test (hardware in the loop, docs/hil.md), the
# same fields as the 40-byte UDP/serial drive frame. In on ~/drive (best effort, keep last 1)
# from a micro-ROS board; a recording holds every drive frame received on any link as this.
# Units: SI (REP 103).

# The drive is on (clear: drive off, the safe state).
uint32 FLAG_ENABLE=1
# Back to rest; this frame is tick 0 (a rebooted board resyncs).
uint32 FLAG_RESTART=2

# stamp: when the board sent it (its clock), or in a recording when the frame arrived (the
# wing's wall clock); frame_id: unused (empty).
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

# Filled in by the wing when it records a frame (a board leaves them 0):
# the wing's step count when the frame arrived (wall clock: its drive holds from that step on;
# lockstep: the tick it starts begins there);
uint64 arrival_step
# and MALFORMED_* if the frame did not decode (the fields above are then 0).
uint8 malformed

uint8 DECODED=0
uint8 MALFORMED_SHORT=1
uint8 MALFORMED_LONG=2
uint8 MALFORMED_MAGIC=3
uint8 MALFORMED_CRC=4
# Bytes on a serial line that did not make a COBS packet.
uint8 MALFORMED_FRAMING=5
