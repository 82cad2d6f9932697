"""``serve(update)``: a hilo controller's loop, as ``hilo controller`` runs it.

Each received state: ``FINAL`` ends the run; a new ``run_id`` is a new plant run
(``start(state)`` is called, the re-send cache cleared); a state already answered (the
plant re-sent it) gets the cached torque again with the re-send's ``t_pub_ns`` echoed,
without calling ``update``; any other state is answered with ``update(state)``, stamped
with the receive time and the compute start/end (CLOCK_MONOTONIC ns, the plant's clock),
and the torque event is notified after every send (a plant waiting with ``--wait
event`` blocks on it). Telemetry (q_des, joint error) is published after the torque
when a ``desired(t)`` function is given.
"""

import argparse
import ctypes
import json
import math
import os
import signal
import sys
import time

import iceoryx2 as iox2
import numpy as np

from . import messages as m
from .session import HiloError, Session, service_name

_CLOCK = time.CLOCK_MONOTONIC
PLANT_SILENT_NS = 2_000_000_000


def now_ns():
    return time.clock_gettime_ns(_CLOCK)


def parser(description="hilo controller in Python"):
    """The command line of ``hilo controller`` (the launcher passes the same arguments
    to a ``command`` controller). Add your own options to the returned parser."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("scenario", nargs="?", help="scenario file (TOML); passed by the launcher, not read by serve()")
    p.add_argument("--session", default="default", help="session name (default: default)")
    p.add_argument("--duration", type=float, help="ignored here: the plant ends the run")
    p.add_argument("--rate", type=float, help="loop rate, Hz (sizes the tracking window)")
    p.add_argument("--lockstep", action="store_true", help="the plant runs unpaced (nothing changes here)")
    p.add_argument("--wait", choices=["event", "spin", "hybrid"], default="event", help="block on the state event or busy-poll (hybrid: taken as event here)")
    p.add_argument("--cpu", type=int, help="pin this process to CPU N")
    p.add_argument("--fifo", type=int, help="SCHED_FIFO priority where permitted")
    p.add_argument("--mlock", action="store_true", help="accepted; not applied from Python")
    p.add_argument("--report", default=os.environ.get("HILO_REPORT") or None,
                   help="write this process's final report (JSON) here (default: $HILO_REPORT, which hilo run sets)")
    p.add_argument("--stay", action="store_true", help="keep running after the plant's final state")
    p.add_argument("--wait-for-plant", action="store_true", help="when the plant goes away, wait for a new one")
    p.add_argument("--resume", action="store_true", help="accepted for compatibility; no estimates here")
    p.add_argument("--no-subtask", action="store_true", help="accepted for compatibility")
    return p


class _Stop:
    requested = False


def _on_signal(signum, _frame):
    _Stop.requested = True


class _Tracking:
    """The last 2 s (or the last half of a shorter run) of ‖q_d − q‖², as hilo's
    controller reports it."""

    def __init__(self, rate_hz, window_s=2.0):
        self.cap = max(1, int(math.ceil(rate_hz * window_s)))
        self.sq = np.zeros(self.cap)
        self.mx = np.zeros(self.cap)
        self.head = self.len = self.total = 0
        self.rate = rate_hz

    def push(self, err):
        self.sq[self.head] = float(np.dot(err, err))
        self.mx[self.head] = float(np.max(np.abs(err))) if len(err) else 0.0
        self.head = (self.head + 1) % self.cap
        self.len = min(self.len + 1, self.cap)
        self.total += 1

    def summary(self):
        n = min(self.len, max(self.total // 2, 1))
        if self.len == 0:
            return dict(rms_joint_rad=0.0, max_joint_rad=0.0, rms_task_m=0.0, final_task_m=0.0, window_s=0.0)
        idx = [(self.head - 1 - i) % self.cap for i in range(n)]
        return dict(
            rms_joint_rad=float(math.sqrt(self.sq[idx].mean())),
            max_joint_rad=float(self.mx[idx].max()),
            rms_task_m=0.0,
            final_task_m=0.0,
            window_s=n / self.rate,
        )


def _summary(ns):
    if not ns:
        return dict(p50=0, p90=0, p99=0, p999=0, p9999=0, max=0, count=0)
    a = np.sort(np.asarray(ns, dtype=np.int64))
    q = lambda p: int(a[min(len(a) - 1, int(math.ceil(p * len(a))) - 1)])  # noqa: E731
    return dict(p50=q(0.5), p90=q(0.9), p99=q(0.99), p999=q(0.999), p9999=q(0.9999), max=int(a[-1]), count=len(a))


class State:
    """What ``update`` sees: numpy views of the received state's first n entries. The
    views are refilled every cycle: copy what you keep."""

    __slots__ = ("msg", "n", "q", "qd", "tau_applied", "f_ext")

    def __init__(self, msg):
        self.msg = msg
        self.n = 0
        self.f_ext = np.ctypeslib.as_array(msg.f_ext)
        self._views(0)

    def _views(self, n):
        self.n = n
        self.q = np.ctypeslib.as_array(self.msg.q)[:n]
        self.qd = np.ctypeslib.as_array(self.msg.qd)[:n]
        self.tau_applied = np.ctypeslib.as_array(self.msg.tau_applied)[:n]

    @property
    def t(self):
        return self.msg.t_sim

    @property
    def seq(self):
        return self.msg.seq

    @property
    def flags(self):
        return self.msg.flags


def serve(update, start=None, desired=None, args=None, name="python"):
    """Answer the plant's states in ``args.session`` until its run ends.

    ``update(state) -> tau`` (n numbers); ``start(state)`` on each new plant run;
    ``desired(t) -> q_d`` (optional) for telemetry and the report's tracking figures.
    Returns the process exit code (0: the run ended, or SIGINT/SIGTERM)."""
    if args is None:
        args = parser().parse_args()
    try:
        return _serve(update, start, desired, args, name)
    except (HiloError, m.LayoutError) as e:
        print(f"controller: error: {e}", file=sys.stderr)
        return 1
    except (iox2.ReceiveError, iox2.SendError, iox2.LoanError, iox2.NotifierNotifyError, iox2.ListenerWaitError) as e:
        print(f"controller: error: session `{args.session}`: {type(e).__name__}: {e}", file=sys.stderr)
        return 1


def _serve(update, start, desired, args, name):
    m.check_all()
    if args.cpu is not None:
        os.sched_setaffinity(0, {args.cpu})
    if args.fifo is not None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(args.fifo))
        except OSError as e:
            print(f"controller: SCHED_FIFO {args.fifo} not permitted ({e}); running without", file=sys.stderr)
    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    sess = Session(args.session, "controller")
    n = lambda leaf: service_name(args.session, leaf)  # noqa: E731
    state_sub = sess.pubsub("state").subscriber_builder().buffer_size(4).create()
    torque_pub = sess.pubsub("torque").publisher_builder().max_loaned_samples(2).create()
    tel_pub = None
    if desired:
        # A Python law sends q_des and the joint error: at most 2 * MAX_JOINTS values.
        tel_pub = (
            sess.pubsub("telemetry")
            .publisher_builder()
            .initial_max_slice_len(2 * m.MAX_JOINTS)
            .max_loaned_samples(2)
            .create()
        )
    torque_notify = sess.event("torque").notifier_builder().create()
    state_listen = sess.event("state").listener_builder().create() if args.wait == "event" else None
    from iceoryx2 import Duration

    tick = Duration.from_millis(10)
    print(f"controller: session `{args.session}`, {name} (Python), waiting for the plant", file=sys.stderr)

    s = m.StateMsg()
    st = State(s)
    t_msg = m.TorqueMsg()
    tau_view = np.ctypeslib.as_array(t_msg.tau)
    tel = m.TelemetryHead()
    # A Python law has no reference model: X_m is absent (NaN), not the origin.
    tel.x_m[:] = [math.nan] * 3
    controller_id = now_ns()
    run_id = None
    last = None  # a copy of the last TorqueMsg sent
    resent = cycles = 0
    compute = []
    tracking = _Tracking(args.rate or 1000.0)
    last_rx = 0
    size = ctypes.sizeof(m.StateMsg)

    def send(msg):
        sample = torque_pub.loan_uninit()
        sample.write_payload(msg).send()
        torque_notify.notify()

    while True:
        # Wait for the newest state (drain: answer the newest, not a stale one).
        got = False
        spins = 0
        next_check = last_rx + PLANT_SILENT_NS
        while True:
            while True:
                sample = state_sub.receive()
                if sample is None:
                    break
                ctypes.memmove(ctypes.addressof(s), sample.payload_ptr, size)
                got = True
                del sample
            if got:
                break
            if state_listen is not None:
                state_listen.timed_wait(tick)
                check = True
            else:
                spins += 1
                check = spins % 1024 == 0
            if check:
                if _Stop.requested:
                    return _finish(args, name, cycles, resent, compute, tracking)
                if last_rx and now_ns() >= next_check:
                    next_check = now_ns() + PLANT_SILENT_NS
                    if not sess.plant_alive():
                        if not args.wait_for_plant:
                            print("controller: the plant is gone (no state for 2 s, no live plant node); exiting", file=sys.stderr)
                            _finish(args, name, cycles, resent, compute, tracking)
                            return 1
                        last_rx, last = 0, None
        t_recv = now_ns()
        last_rx = t_recv
        if s.flags & m.FINAL:
            last = None
            if args.stay:
                continue
            return _finish(args, name, cycles, resent, compute, tracking)
        nj = min(s.n_joints, m.MAX_JOINTS)
        if run_id != s.run_id:
            if run_id is not None:
                print("controller: a new plant run started; following it", file=sys.stderr)
            run_id, last = s.run_id, None
            st._views(nj)
            if start is not None:
                start(st)
        elif last is not None and last.seq == s.seq and last.run_id == s.run_id:
            last.t_state_pub_ns = s.t_pub_ns
            send(last)
            resent += 1
            continue
        if st.n != nj:
            st._views(nj)
        c0 = now_ns()
        try:
            tau = update(st)
            c1 = now_ns()
            tau_view[:nj] = tau
            ok = True
        except Exception as e:  # noqa: BLE001 - a law's failure: the plant's fallback covers it
            c1 = now_ns()
            print(f"controller: no torque for state {s.seq} (t = {s.t_sim:.3f} s): {e!r}; the plant's fallback takes over", file=sys.stderr)
            tau_view[:nj] = math.nan
            ok = False
        t_msg.seq, t_msg.run_id, t_msg.t_state_pub_ns = s.seq, s.run_id, s.t_pub_ns
        t_msg.t_recv_ns, t_msg.t_compute_start_ns, t_msg.t_compute_end_ns = t_recv, c0, c1
        t_msg.controller_id, t_msg.n_joints = controller_id, nj
        send(t_msg)
        last = m.TorqueMsg.from_buffer_copy(t_msg)
        cycles += 1
        compute.append(c1 - c0)
        if ok and desired is not None:
            qd = np.asarray(desired(s.t_sim), dtype=float)[:nj]
            err = qd - st.q
            tracking.push(err)
            tel.seq, tel.t_sim, tel.n_joints, tel.compute_ns = s.seq, s.t_sim, nj, c1 - c0
            try:
                _send_telemetry(tel_pub, tel, qd, err)
            except Exception:  # noqa: BLE001 - telemetry never stops the loop
                pass


def _send_telemetry(tel_pub, head, q_des, joint_err):
    """One telemetry sample: the header, then q_des and joint_err back to back (no
    estimates, no tunables: n_theta = n_params = 0)."""
    nj = head.n_joints
    sample = tel_pub.loan_slice_uninit(2 * nj)
    ctypes.memmove(sample.user_header_ptr, ctypes.byref(head), ctypes.sizeof(head))
    values = np.ctypeslib.as_array(ctypes.cast(sample.payload_ptr, ctypes.POINTER(ctypes.c_double)), shape=(2 * nj,))
    values[:nj] = q_des
    values[nj:] = joint_err
    sample.assume_init().send()


def _finish(args, name, cycles, resent, compute, tracking):
    c = _summary(compute)
    tr = tracking.summary()
    print(
        f"controller: done: {cycles} cycles, compute p50 {c['p50'] / 1e3:.2f}µs p99 {c['p99'] / 1e3:.2f}µs, "
        f"joint RMS error {tr['rms_joint_rad']:.3e} rad over the last {tr['window_s']:.1f} s",
        file=sys.stderr,
    )
    if args.report:
        report = dict(
            controller=name,
            cycles=cycles,
            resent=resent,
            compute_ns=c,
            tracking=tr,
            estimates=dict(theta_true=[], theta_hat_final=[], rel_err_final=0.0),
            manipulability_mean=0.0,
            update_errors=0,
        )
        tmp = args.report + ".tmp"
        with open(tmp, "w") as f:
            json.dump(report, f, indent=2)
        os.replace(tmp, args.report)
    return 0
