# SensorFrame: what the wing gives the board after one control tick (hardware in the loop,
# docs/hil.md), the same fields as the 80-byte UDP/serial sensor frame. Out on ~/sensors
# (best effort, keep last 1); a recording holds every sensor frame sent as this.
# Units: SI (REP 103); angles of the wing frame as in WingState.

# The watchdog has tripped: the drive is in its safe state.
uint32 STATUS_WATCHDOG=1
# A frame over a limit was refused (or the current limit cut the drive).
uint32 STATUS_LIMIT=2
# A malformed frame was seen since the last sensor frame.
uint32 STATUS_MALFORMED=4
# The state diverged and was reset to rest.
uint32 STATUS_DIVERGED=8
# A frame for a wrong tick was refused (lockstep).
uint32 STATUS_WRONG_TICK=16

# stamp: simulated time at the tick's end in lockstep, else when it was sent;
# frame_id: flapwing/body.
std_msgs/Header header

# seq of the last drive frame applied.
uint32 seq
# The control tick just completed (2^64 - 1 before the first).
uint64 tick
# Simulated time at the tick's end, s.
float64 time
# Stroke angle phi as the encoder reads it (quantised, noisy, delayed if configured), rad.
float64 phi
# Deviation angle theta, rad.
float64 theta
# Rotation angle psi, rad.
float64 psi
# The actuator's current, A (0 for a torque drive).
float64 current
# Lift: the vertical aerodynamic force on the wing in the body frame, N.
float64 lift
# The torque applied on the stroke axis, N m.
float64 torque
# STATUS_* bits.
uint32 status
