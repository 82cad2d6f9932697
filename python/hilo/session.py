"""Sessions: the iceoryx2 file prefix of a session, its service names, and the service
settings every hilo process opens with (mirrors wire/src/session.rs: with other values
``open_or_create`` fails, because an opener may not ask for more than the creator set)."""

import ctypes
import os
import re
import time

import iceoryx2 as iox2

from . import messages as m

# Service settings, identical to wire/src/session.rs.
MAX_PUBLISHERS = 4
MAX_SUBSCRIBERS = 24
# The loop's own services (state, torque, telemetry): room for LOOP_SUBSCRIBERS
# subscribers unless HILO_LOOP_SUBSCRIBERS says otherwise (every process of a session
# needs the same value: whoever creates a service sets its room).
LOOP_SUBSCRIBERS = 8
LOOP_SUBSCRIBERS_ENV = "HILO_LOOP_SUBSCRIBERS"
MAX_LOOP_SUBSCRIBERS = 64
MAX_NODES = 48
MONITOR_BUFFER = 1024
TAP_TELEMETRY_BUFFER = 1024
LATCHED_BUFFER = 8
SUBSCRIBER_MAX_BORROWED_SAMPLES = 2
SAFE_OVERFLOW = True
EVENT_MAX_NOTIFIERS = 8
EVENT_MAX_LISTENERS = 8
PUBLISHER_MAX_LOANED_SAMPLES = 2

# leaf -> (message type, history, max subscribers, subscriber max buffer); None: the
# loop's room (loop_subscribers()). For the leaves in SLICED the type is the user
# header and the payload a slice of the given element type.
PUBSUB = {
    "state": (m.StateMsg, 0, None, MONITOR_BUFFER),
    "torque": (m.TorqueMsg, 0, None, MONITOR_BUFFER),
    "telemetry": (m.TelemetryHead, 1, None, TAP_TELEMETRY_BUFFER),
    "plant_info": (m.PlantInfoMsg, 1, MAX_SUBSCRIBERS, LATCHED_BUFFER),
}

# Telemetry is a header and a slice of f64 sized to the robot (wire/src/telemetry.rs).
SLICED = {"telemetry": ctypes.c_double}


class HiloError(Exception):
    """One line: which session, service or type, and why."""


def loop_subscribers():
    """The loop's services' subscriber room: HILO_LOOP_SUBSCRIBERS if set, else 8."""
    v = os.environ.get(LOOP_SUBSCRIBERS_ENV)
    if v is None:
        return LOOP_SUBSCRIBERS
    try:
        n = int(v.strip())
    except ValueError:
        n = 0
    if not 1 <= n <= MAX_LOOP_SUBSCRIBERS:
        raise HiloError(
            f"environment variable {LOOP_SUBSCRIBERS_ENV}=`{v}`: expected a whole number from 1 to {MAX_LOOP_SUBSCRIBERS}"
        )
    return n


def _max_subscribers(max_subs):
    return loop_subscribers() if max_subs is None else max_subs


def validate_session_name(name):
    if not re.fullmatch(r"[A-Za-z0-9_-]{1,32}", name or ""):
        raise HiloError(f"invalid session name `{name}`: use 1-32 characters from A-Z a-z 0-9 _ -")


def prefix(session):
    return f"hilo_{session}_"


def service_name(session, leaf):
    return f"hilo/{session}/{leaf}"


def session_config(session):
    validate_session_name(session)
    cfg = iox2.config.default()
    cfg.global_cfg.prefix = iox2.FileName.new(prefix(session))
    return cfg


def constants():
    """The settings above per service, as one dict (a Rust test compares them with the
    static configuration of the services hilo-wire creates)."""
    pubsub = {
        leaf: {
            "type_name": cls.type_name(),
            "payload": "f64 slice" if leaf in SLICED else "type",
            "max_publishers": MAX_PUBLISHERS,
            "max_subscribers": _max_subscribers(max_subs),
            "max_nodes": MAX_NODES,
            "history_size": history,
            "subscriber_max_buffer_size": max_buf,
            "subscriber_max_borrowed_samples": SUBSCRIBER_MAX_BORROWED_SAMPLES,
            "safe_overflow": SAFE_OVERFLOW,
        }
        for leaf, (cls, history, max_subs, max_buf) in PUBSUB.items()
    }
    event = {"max_notifiers": EVENT_MAX_NOTIFIERS, "max_listeners": EVENT_MAX_LISTENERS, "max_nodes": MAX_NODES}
    return {
        "pubsub": pubsub,
        "event": event,
        "prefix_of_s": prefix("s"),
        "state_service_of_s": service_name("s", "state"),
        "max_joints": m.MAX_JOINTS,
        "max_params": m.MAX_PARAMS,
    }


class Session:
    """One process's membership in a session (node name ``hilo-<role>``, so hilo's
    tools see it as that role)."""

    def __init__(self, session, role):
        iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
        self.name = session
        self.cfg = session_config(session)
        self.cleanup_dead_nodes()
        try:
            self.node = (
                iox2.NodeBuilder.new()
                .name(iox2.NodeName.new(f"hilo-{role}"))
                .config(self.cfg)
                .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
                .create(iox2.ServiceType.Ipc)
            )
        except Exception as e:  # noqa: BLE001 - iceoryx2's own exception types
            raise HiloError(f"node `hilo-{role}`: cannot create it: {e!r}") from None

    def cleanup_dead_nodes(self):
        """Remove what this session's dead nodes (killed processes) left behind."""
        try:
            for st in iox2.Node.list(iox2.ServiceType.Ipc, self.cfg):
                if isinstance(st, iox2.NodeState.Dead):
                    try:
                        st._0.try_remove_stale_resources()
                    except Exception:  # noqa: BLE001 - best effort; node creation cleans up too
                        pass
        except Exception:  # noqa: BLE001
            pass

    def pubsub(self, leaf, cls=None, check=True):
        """Open (or create) the pub-sub service ``hilo/<session>/<leaf>`` with hilo's
        settings. ``cls`` (default: hilo's type for the leaf) is checked against the Rust
        layout first (``check=False`` skips that, to try iceoryx2's own check, which
        compares type name, size and alignment only); a type iceoryx2 finds
        incompatible is named in the error."""
        default, history, max_subs, max_buf = PUBSUB[leaf]
        cls = cls or default
        name = service_name(self.name, leaf)
        if check:
            m.check_layout(cls, name)
        last = None
        for _ in range(3):
            try:
                builder = self.node.service_builder(iox2.ServiceName.new(name))
                if leaf in SLICED:
                    builder = builder.publish_subscribe(iox2.Slice[SLICED[leaf]]).user_header(cls)
                else:
                    builder = builder.publish_subscribe(cls)
                return (
                    builder.max_publishers(MAX_PUBLISHERS)
                    .max_subscribers(_max_subscribers(max_subs))
                    .max_nodes(MAX_NODES)
                    .history_size(history)
                    .subscriber_max_buffer_size(max_buf)
                    .subscriber_max_borrowed_samples(SUBSCRIBER_MAX_BORROWED_SAMPLES)
                    .enable_safe_overflow(SAFE_OVERFLOW)
                    .open_or_create()
                )
            except Exception as e:  # noqa: BLE001
                if "IncompatibleTypes" in repr(e):
                    raise HiloError(
                        f"service `{name}`: incompatible message type: this process speaks `{cls.type_name()}` "
                        f"({m.ctypes.sizeof(cls)} bytes) but the session's service was created with another "
                        "type or layout (a different hilo version?)"
                    ) from None
                last = e
                time.sleep(0.02)  # creation races between processes starting together
        raise HiloError(f"service `{name}`: cannot open or create it: {last!r}")

    def event(self, leaf):
        name = service_name(self.name, leaf)
        last = None
        for _ in range(3):
            try:
                return (
                    self.node.service_builder(iox2.ServiceName.new(name))
                    .event()
                    .max_notifiers(EVENT_MAX_NOTIFIERS)
                    .max_listeners(EVENT_MAX_LISTENERS)
                    .max_nodes(MAX_NODES)
                    .open_or_create()
                )
            except Exception as e:  # noqa: BLE001
                last = e
                time.sleep(0.02)
        raise HiloError(f"service `{name}` (event): cannot open or create it: {last!r}")

    def plant_alive(self):
        """True if a live ``hilo-plant`` node is in the session."""
        try:
            for st in iox2.Node.list(iox2.ServiceType.Ipc, self.cfg):
                if isinstance(st, iox2.NodeState.Alive):
                    d = st._0.details
                    if d is not None and d.name.as_str() == "hilo-plant":
                        return True
        except Exception:  # noqa: BLE001
            return True  # cannot tell: assume it is
        return False
