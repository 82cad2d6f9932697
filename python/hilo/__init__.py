"""hilo for Python: the wire messages as ctypes structures (same versioned type names
and layout as the Rust ones) and ``serve(update)``, a controller's loop.

    import hilo
    def update(s):            # s.q, s.qd: numpy views of the n joints; s.t: sim time
        return -10.0 * s.q
    raise SystemExit(hilo.serve(update))
"""

from .messages import (  # noqa: F401
    FINAL, LOCKSTEP, FALLBACK, SAFE_MODE, MAX_JOINTS, MAX_PARAMS, LAYOUT, LayoutError,
    StateMsg, TorqueMsg, TelemetryMsg, TelemetryHead, PlantInfoMsg, check_layout, check_all,
    layout_of,
)
from .session import HiloError, Session, constants, prefix, service_name  # noqa: F401
from .serve import State, now_ns, parser, serve  # noqa: F401

check_all()
