"""Serialization round-trips of the flapwing_msgs interfaces through rclpy's typesupport.

Run with the venv made by scripts/setup-ros-venv.sh:

    scripts/setup-ros-venv.sh && .venv/bin/python -m pytest tests/interop -q

No DDS: rclpy.serialization.serialize_message / deserialize_message go through the
Fast CDR typesupport only; rclpy.init() is never called and no node is created.
"""

import math
import os
import struct

import pytest

# Kilted's generated Python classes check field types/sizes only when this is "1" (read at import
# time). Without it, e.g. a 2-element list in a float64[3] field is accepted and serialize_message
# reads past the end of the array (garbage in the third element), silently.
os.environ.setdefault("ROS_PYTHON_CHECK_FIELDS", "1")

try:
    import numpy as np
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import Vector3
    from rclpy.serialization import deserialize_message, serialize_message
    from std_msgs.msg import Header

    from flapwing_msgs.msg import (
        Coefficients,
        CommandStatus,
        DriveSample,
        FourierSeries,
        SensorFrame,
        WingAero,
        WingbeatSummary,
        WingCommand,
        WingPower,
        WingState,
    )
except ImportError as exc:  # pragma: no cover - environment problem, not a test failure mode
    raise ImportError(
        "flapwing_msgs/rclpy not importable: run scripts/setup-ros-venv.sh and use "
        ".venv/bin/python -m pytest tests/interop"
    ) from exc

U64_MAX = 2**64 - 1


# ---- helpers -----------------------------------------------------------------------------


def header(sec=1_700_000_123, nanosec=456_789_012, frame_id="right_wing"):
    return Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=frame_id)


def vec(x, y, z):
    return Vector3(x=float(x), y=float(y), z=float(z))


def coefficients(k_phi=0.71, k_theta=12.5, k_psi=3.25, m_max=0.0625):
    return Coefficients(k_phi=k_phi, k_theta=k_theta, k_psi=k_psi, m_max=m_max)


def fourier(a0, amp, phase):
    return FourierSeries(a0=a0, frequency=2.0 * math.pi, amplitude=amp, phase=phase)


def assert_same(a, b, path="msg"):
    """Field-by-field equality, recursing into nested messages and arrays (bit-exact floats)."""
    assert type(a) is type(b), f"{path}: {type(a).__name__} != {type(b).__name__}"
    if hasattr(a, "get_fields_and_field_types"):
        for name in a.get_fields_and_field_types():
            assert_same(getattr(a, name), getattr(b, name), f"{path}.{name}")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, path
        assert a.tobytes() == b.tobytes(), f"{path}: {a} != {b}"
    elif isinstance(a, float):
        assert struct.pack("<d", a) == struct.pack("<d", b), f"{path}: {a!r} != {b!r}"
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


def roundtrip(msg):
    data = serialize_message(msg)
    assert data[:4] == b"\x00\x01\x00\x00", data[:4].hex()
    back = deserialize_message(data, type(msg))
    assert_same(msg, back)
    assert msg == back  # the generated __eq__ agrees
    return data


# ---- one sample of every message ---------------------------------------------------------


def sample_messages():
    yield WingState(
        header=header(),
        stroke=1.0471975511965976,
        deviation=-0.0872664625997165,
        rotation=0.7853981633974483,
        stroke_rate=-251.32741228718345,
        deviation_rate=12.566370614359172,
        rotation_rate=3141.592653589793,
        angular_velocity=vec(-1.5e2, 2.75e-3, 1.0e3),
        stroke_cycle=0.999999,
        wingbeat=123_456,
        step=U64_MAX,
    )
    yield WingAero(
        header=header(frame_id="left_wing"),
        force=vec(1.25e-4, -3.5e-5, 2.0e-3),
        force_translational=vec(1.0e-4, -3.0e-5, 1.75e-3),
        force_rotational=vec(2.5e-5, -5.0e-6, 2.5e-4),
        moment=vec(-7.5e-7, 1.0e-8, 4.2e-6),
        angle_of_attack=0.6108652381980153,
        force_coefficient=1.0375,
    )
    yield WingPower(
        header=header(nanosec=999_999_999),
        input_torque=-2.5e-6,
        input_power=6.0e-4,
        aerodynamic_power=-4.5e-4,
        spring_power=-1.4e-4,
        gravity_power=-1.0e-5,
        power_loading=3.3333333333333335,
    )
    yield fourier(0.05, [1.2, -0.03, 0.004], [0.0, math.pi / 2, -math.pi])
    yield coefficients()
    yield WingbeatSummary(
        header=header(sec=42, nanosec=0),
        wingbeat=99,
        lift_to_weight=1.0125,
        power_loading=3.75,
        stroke_max=1.2,
        stroke_min=-1.1,
        deviation_max=0.15,
        deviation_min=-0.125,
        rotation_max=0.9,
        rotation_min=-0.85,
        stroke=fourier(0.05, [1.15, 0.01, -0.002], [0.1, 0.2, 0.3]),
        deviation=fourier(-0.01, [0.02, 0.12, 0.001], [1.0, -2.0, 3.0]),
        rotation=fourier(0.0, [0.8, 0.0, 0.05], [-0.5, 0.25, -0.125]),
        pattern=WingbeatSummary.PATTERN_FIGURE_OF_EIGHT,
        coefficients=coefficients(k_phi=0.5),
    )
    yield DriveSample(
        header=header(frame_id=""),
        seq=2**32 - 1,
        tick=U64_MAX,
        u0=-12.5,
        u1=300.0,
        flags=DriveSample.FLAG_ENABLE | DriveSample.FLAG_RESTART,
        arrival_step=U64_MAX - 1,
        malformed=DriveSample.MALFORMED_CRC,
    )
    yield SensorFrame(
        header=header(frame_id="flapwing/body"),
        seq=7,
        tick=1234,
        time=1.235,
        phi=1.1,
        theta=-0.01,
        psi=0.7,
        current=0.6,
        lift=0.08,
        torque=-0.016,
        status=SensorFrame.STATUS_WRONG_TICK | SensorFrame.STATUS_WATCHDOG,
    )
    yield WingCommand(header=header(frame_id=""), k_phi=0.9, k_theta=15.0, k_psi=2.0, m_max=0.08)
    yield CommandStatus(
        header=header(frame_id=""),
        accepted=False,
        source=CommandStatus.SOURCE_COMMAND,
        field="k_theta",
        reason="k_theta must be finite and > 0, got -1",
        applied_at_step=1_000_001,
        coefficients=coefficients(),
    )


@pytest.mark.parametrize("msg", list(sample_messages()), ids=lambda m: type(m).__name__)
def test_roundtrip(msg):
    roundtrip(msg)


def test_every_message_is_covered():
    import flapwing_msgs.msg as pkg

    defined = {n for n in dir(pkg) if n[0].isupper() and hasattr(getattr(pkg, n), "get_fields_and_field_types")}
    covered = {type(m).__name__ for m in sample_messages()}
    assert defined == covered


def test_pattern_constants():
    assert WingbeatSummary.PATTERN_OVAL == "oval"
    assert WingbeatSummary.PATTERN_FIGURE_OF_EIGHT == "figure-of-eight"
    assert WingbeatSummary.PATTERN_ERRATIC == "erratic"


def test_power_loading_non_finite_roundtrips():
    # WingPower.power_loading is documented to blow up near P = 0.
    for value in (math.inf, -math.inf, 1e300, -5e-324):
        roundtrip(WingPower(header=header(), power_loading=value))
    back = deserialize_message(serialize_message(WingPower(power_loading=math.nan)), WingPower)
    assert math.isnan(back.power_loading)


def test_fourier_arrays_are_fixed_size():
    with pytest.raises(AssertionError):
        FourierSeries(check_fields=True, amplitude=[1.0, 2.0])  # float64[3] needs exactly 3


# ---- explicit little-endian CDR layout of WingState ------------------------------------
#
# Offsets in bytes, counted from the start of the serialized buffer; CDR alignment is counted
# from offset 4 (after the encapsulation header), so "aligned to 8" means (offset - 4) % 8 == 0.
# With frame_id = "right_wing" (10 chars):
#
#   buf  cdr   size  field
#     0    -     4   encapsulation header 00 01 00 00 (CDR_LE, options 0)
#     4    0     4   header.stamp.sec          int32
#     8    4     4   header.stamp.nanosec      uint32
#    12    8     4   header.frame_id length    uint32 = 11 (10 chars + NUL)
#    16   12    11   "right_wing\0"
#    27   23     1   padding to 8 (left uninitialised by rclpy: do not compare it)
#    28   24     8   stroke                    float64
#    36   32     8   deviation
#    44   40     8   rotation
#    52   48     8   stroke_rate
#    60   56     8   deviation_rate
#    68   64     8   rotation_rate
#    76   72     8   angular_velocity.x
#    84   80     8   angular_velocity.y
#    92   88     8   angular_velocity.z
#   100   96     8   stroke_cycle
#   108  104     8   wingbeat                  uint64
#   116  112     8   step                      uint64
#   124  120         end (total 124 bytes)
#
# A frame_id of another length moves everything after it: the float64 block starts at the next
# multiple of 8 (CDR offset) after 12 + len(frame_id) + 1.

LAYOUT_FRAME_ID = "right_wing"
LAYOUT_FLOATS = [  # (name, value, buffer offset)
    ("stroke", 0.5, 28),
    ("deviation", -0.25, 36),
    ("rotation", 1.125, 44),
    ("stroke_rate", -100.0, 52),
    ("deviation_rate", 2.0e-3, 60),
    ("rotation_rate", 3.0e3, 68),
    ("angular_velocity.x", -1.0, 76),
    ("angular_velocity.y", 0.1, 84),
    ("angular_velocity.z", 7.0e-9, 92),
    ("stroke_cycle", 0.75, 100),
]
LAYOUT_SEC, LAYOUT_NSEC = 1_234_567, 890_123_456
LAYOUT_WINGBEAT, LAYOUT_STEP = 41, 0x0102030405060708


def layout_message():
    m = WingState(header=header(LAYOUT_SEC, LAYOUT_NSEC, LAYOUT_FRAME_ID))
    for name, value, _ in LAYOUT_FLOATS:
        if name.startswith("angular_velocity."):
            setattr(m.angular_velocity, name.split(".")[1], value)
        else:
            setattr(m, name, value)
    m.wingbeat, m.step = LAYOUT_WINGBEAT, LAYOUT_STEP
    return m


def cdr_align(pos, n):
    """Pad buffer position pos to alignment n, alignment counted from after the 4-byte header."""
    return pos + (-(pos - 4)) % n


def hand_encode():
    """What a hand-written little-endian CDR encoder (e.g. the future Rust one) must produce."""
    out = bytearray(b"\x00\x01\x00\x00")
    out += struct.pack("<iI", LAYOUT_SEC, LAYOUT_NSEC)
    s = LAYOUT_FRAME_ID.encode() + b"\x00"
    out += struct.pack("<I", len(s)) + s
    out += b"\x00" * (cdr_align(len(out), 8) - len(out))
    out += struct.pack("<10d", *(v for _, v, _ in LAYOUT_FLOATS))
    out += struct.pack("<QQ", LAYOUT_WINGBEAT, LAYOUT_STEP)
    return bytes(out)


def test_wingstate_cdr_layout():
    data = serialize_message(layout_message())
    assert data[:4] == b"\x00\x01\x00\x00"  # CDR little-endian, options 0
    assert len(data) == 124
    assert struct.unpack_from("<iI", data, 4) == (LAYOUT_SEC, LAYOUT_NSEC)
    assert struct.unpack_from("<I", data, 12) == (len(LAYOUT_FRAME_ID) + 1,)
    assert data[16:27] == LAYOUT_FRAME_ID.encode() + b"\x00"
    assert cdr_align(27, 8) == 28
    for name, value, offset in LAYOUT_FLOATS:
        assert (offset - 4) % 8 == 0, name
        (got,) = struct.unpack_from("<d", data, offset)
        assert got == value, f"{name} at {offset}: {got!r} != {value!r}"
    assert struct.unpack_from("<QQ", data, 108) == (LAYOUT_WINGBEAT, LAYOUT_STEP)
    # Byte-exact apart from the one padding byte rclpy leaves uninitialised.
    ours = hand_encode()
    assert len(ours) == len(data)
    assert data[:27] == ours[:27] and data[28:] == ours[28:]


def test_hand_encoded_wingstate_decodes_in_rclpy():
    back = deserialize_message(hand_encode(), WingState)
    assert_same(back, layout_message())
