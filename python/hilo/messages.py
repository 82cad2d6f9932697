"""The messages that cross process boundaries, as ctypes structures.

Each mirrors a Rust ``#[repr(C)]`` struct of hilo-wire (``wire/src/messages.rs``) field
by field, under the same versioned type name (``type_name()``). iceoryx2 compares only
type name, size and alignment when two processes meet, so a structure with the fields
in another order but the same size would open and mis-read every value: ``check_layout``
compares every field's offset and size with the table ``LAYOUT`` below (written from
the Rust layout; a Rust test holds the two to each other). ``hilo`` runs it on import.
"""

import ctypes

MAX_JOINTS = 16
MAX_PARAMS = 10 * MAX_JOINTS
# Most tunable parameters a law declares (wire/src/params.rs MAX_TUNABLES).
MAX_TUNABLES = 16

FALLBACK = 1 << 0
SAFE_MODE = 1 << 1
LOCKSTEP = 1 << 2
FINAL = 1 << 3

_u32, _u64, _f64 = ctypes.c_uint32, ctypes.c_uint64, ctypes.c_double
_J = _f64 * MAX_JOINTS


class StateMsg(ctypes.Structure):
    """Plant -> controller: the measured state at tick ``seq``."""

    _fields_ = [
        ("seq", _u64),
        ("run_id", _u64),
        ("t_sim", _f64),
        ("t_tick_ns", _u64),
        ("t_pub_ns", _u64),
        ("prev_round_trip_ns", _u64),
        ("n_joints", _u32),
        ("flags", _u32),
        ("f_ext", _f64 * 3),
        ("q", _J),
        ("qd", _J),
        ("tau_applied", _J),
    ]

    @staticmethod
    def type_name():
        return "hilo::State/v3"


class TorqueMsg(ctypes.Structure):
    """Controller -> plant: the torque answering state ``seq``."""

    _fields_ = [
        ("seq", _u64),
        ("run_id", _u64),
        ("t_state_pub_ns", _u64),
        ("t_recv_ns", _u64),
        ("t_compute_start_ns", _u64),
        ("t_compute_end_ns", _u64),
        ("controller_id", _u64),
        ("n_joints", _u32),
        ("_reserved", _u32),
        ("tau", _J),
    ]

    @staticmethod
    def type_name():
        return "hilo::Torque/v2"


class TelemetryMsg(ctypes.Structure):
    """Controller -> monitor: estimates and errors of one cycle."""

    _fields_ = [
        ("seq", _u64),
        ("t_sim", _f64),
        ("n_theta", _u32),
        ("task_dim", _u32),
        ("n_joints", _u32),
        ("_reserved", _u32),
        ("theta_hat_dot_norm", _f64),
        ("manipulability", _f64),
        ("compute_ns", _u64),
        ("x", _f64 * 3),
        ("x_des", _f64 * 3),
        ("task_err", _f64 * 3),
        ("q_des", _J),
        ("joint_err", _J),
        ("theta_hat", _f64 * MAX_PARAMS),
        # The law's reference-model position X_m; NaN: the law has none.
        ("x_m", _f64 * 3),
        ("param_rev", _u32),
        ("n_params", _u32),
        ("param_seq", _u64),
        ("params", _f64 * MAX_TUNABLES),
    ]

    @staticmethod
    def type_name():
        return "hilo::Telemetry/v3"


class TelemetryHead(ctypes.Structure):
    """The ``telemetry`` service's user header: TelemetryMsg's fixed fields and the
    counts of the f64 slice after it (q_des and joint_err: n_joints each, then theta_hat:
    n_theta, then the tunables: n_params; wire/src/telemetry.rs)."""

    _fields_ = [
        ("seq", _u64),
        ("t_sim", _f64),
        ("n_theta", _u32),
        ("task_dim", _u32),
        ("n_joints", _u32),
        ("n_params", _u32),
        ("theta_hat_dot_norm", _f64),
        ("manipulability", _f64),
        ("compute_ns", _u64),
        ("x", _f64 * 3),
        ("x_des", _f64 * 3),
        ("task_err", _f64 * 3),
        ("x_m", _f64 * 3),
        ("param_rev", _u32),
        ("_reserved", _u32),
        ("param_seq", _u64),
    ]

    @staticmethod
    def type_name():
        return "hilo::TelemetryHead/v4"


# Most values one telemetry slice carries (wire/src/telemetry.rs: MAX_TELEMETRY_VALUES).
MAX_TELEMETRY_VALUES = 2 * MAX_JOINTS + MAX_PARAMS + MAX_TUNABLES


class PlantInfoMsg(ctypes.Structure):
    """Plant -> everyone, latched: what is being simulated."""

    _fields_ = [
        ("run_id", _u64),
        ("start_ns", _u64),
        ("robot", ctypes.c_uint8 * 16),
        ("scenario", ctypes.c_uint8 * 64),
        ("n_theta", _u32),
        ("task_dim", _u32),
        ("n_joints", _u32),
        ("substeps", _u32),
        ("lockstep", _u32),
        ("_reserved", _u32),
        ("rate_hz", _f64),
        ("dt", _f64),
        ("planned_cycles", _u64),
        ("theta", _f64 * MAX_PARAMS),
    ]

    @staticmethod
    def type_name():
        return "hilo::PlantInfo/v2"


MESSAGES = (StateMsg, TorqueMsg, TelemetryMsg, TelemetryHead, PlantInfoMsg)

# The Rust layout: type name -> (size, alignment, [(field, offset, size)]). Written
# from wire/src/messages.rs, not computed from the classes above, so that a class
# edited by mistake (fields swapped, a type changed) is caught before it opens a service.
_H = [("seq", 0, 8), ("run_id", 8, 8)]
LAYOUT = {
    "hilo::State/v3": (464, 8, _H + [
        ("t_sim", 16, 8), ("t_tick_ns", 24, 8), ("t_pub_ns", 32, 8),
        ("prev_round_trip_ns", 40, 8), ("n_joints", 48, 4), ("flags", 52, 4),
        ("f_ext", 56, 24), ("q", 80, 128), ("qd", 208, 128), ("tau_applied", 336, 128),
    ]),
    "hilo::Torque/v2": (192, 8, _H + [
        ("t_state_pub_ns", 16, 8), ("t_recv_ns", 24, 8), ("t_compute_start_ns", 32, 8),
        ("t_compute_end_ns", 40, 8), ("controller_id", 48, 8), ("n_joints", 56, 4),
        ("_reserved", 60, 4), ("tau", 64, 128),
    ]),
    "hilo::Telemetry/v3": (1832, 8, [
        ("seq", 0, 8), ("t_sim", 8, 8), ("n_theta", 16, 4), ("task_dim", 20, 4),
        ("n_joints", 24, 4), ("_reserved", 28, 4), ("theta_hat_dot_norm", 32, 8),
        ("manipulability", 40, 8), ("compute_ns", 48, 8), ("x", 56, 24),
        ("x_des", 80, 24), ("task_err", 104, 24), ("q_des", 128, 128),
        ("joint_err", 256, 128), ("theta_hat", 384, 1280), ("x_m", 1664, 24),
        ("param_rev", 1688, 4), ("n_params", 1692, 4), ("param_seq", 1696, 8),
        ("params", 1704, 128),
    ]),
    "hilo::TelemetryHead/v4": (168, 8, [
        ("seq", 0, 8), ("t_sim", 8, 8), ("n_theta", 16, 4), ("task_dim", 20, 4),
        ("n_joints", 24, 4), ("n_params", 28, 4), ("theta_hat_dot_norm", 32, 8),
        ("manipulability", 40, 8), ("compute_ns", 48, 8), ("x", 56, 24),
        ("x_des", 80, 24), ("task_err", 104, 24), ("x_m", 128, 24),
        ("param_rev", 152, 4), ("_reserved", 156, 4), ("param_seq", 160, 8),
    ]),
    "hilo::PlantInfo/v2": (1424, 8, [
        ("run_id", 0, 8), ("start_ns", 8, 8), ("robot", 16, 16), ("scenario", 32, 64),
        ("n_theta", 96, 4), ("task_dim", 100, 4), ("n_joints", 104, 4),
        ("substeps", 108, 4), ("lockstep", 112, 4), ("_reserved", 116, 4),
        ("rate_hz", 120, 8), ("dt", 128, 8), ("planned_cycles", 136, 8),
        ("theta", 144, 1280),
    ]),
}


class LayoutError(Exception):
    """A structure's layout differs from the Rust one its type name promises."""


def layout_of(cls):
    """(size, alignment, [(field, offset, size)]) of a ctypes structure."""
    fields = [(f[0], getattr(cls, f[0]).offset, getattr(cls, f[0]).size) for f in cls._fields_]
    return (ctypes.sizeof(cls), ctypes.alignment(cls), fields)


def check_layout(cls, service=None):
    """Raise LayoutError (one line naming the type, the service if given, and the
    first difference) unless ``cls`` has the Rust layout of its ``type_name()``."""
    name = cls.type_name()
    where = f"service `{service}`: " if service else ""
    want = LAYOUT.get(name)
    if want is None:
        raise LayoutError(f"{where}type `{name}` ({cls.__name__}): not a hilo message type (known: {', '.join(LAYOUT)})")
    size, align, fields = layout_of(cls)
    if (size, align) != want[:2]:
        raise LayoutError(
            f"{where}type `{name}` ({cls.__name__}): {size} bytes, alignment {align}; "
            f"the Rust layout is {want[0]} bytes, alignment {want[1]}"
        )
    for got, exp in zip(fields, want[2]):
        if got != exp:
            raise LayoutError(
                f"{where}type `{name}` ({cls.__name__}): field `{got[0]}` at offset {got[1]} ({got[2]} bytes), "
                f"the Rust layout has `{exp[0]}` at offset {exp[1]} ({exp[2]} bytes)"
            )
    if len(fields) != len(want[2]):
        raise LayoutError(f"{where}type `{name}` ({cls.__name__}): {len(fields)} fields, the Rust layout has {len(want[2])}")


def check_all():
    for cls in MESSAGES:
        check_layout(cls)
