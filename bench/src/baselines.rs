//! Baselines measured in the same run as the loop, so every claim is a ratio:
//! (a) a raw iceoryx2 ping-pong between two processes of a `repr(C)` message the size
//!     of the loop's `StateMsg` (its own prefix and service names: it never meets a loop),
//! (b) the same ping-pong over a Unix domain socket, blocking and spinning,
//! (c) `clock_nanosleep` wake-up latency at a fixed rate (cyclictest-like),
//! (d) the physical floor: an atomic ping-pong between two threads pinned to two cores.
//!
//! The two-process baselines re-execute this binary as `hilo bench-peer KIND …`
//! (hidden), like the launcher does for the roles. The measuring side ("ping", on CPU 1
//! like the plant; the echo side on CPU 0 like the controller) writes a JSON result and
//! an HdrHistogram interval log.

use std::io::{ErrorKind, Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};
use shared::clock::{now_ns, sleep_until_ns};
use shared::histogram::{LatencyHistogram, Summary};

/// Size of the ping-pong message: the loop's `StateMsg` (176 bytes in v2).
pub const MSG_BYTES: usize = std::mem::size_of::<hilo_wire::messages::StateMsg>();
/// Sequence number that tells the echo side to exit.
const STOP: u64 = u64::MAX;

/// The raw iceoryx2 baseline's message: as large as `StateMsg`, its own type name.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("hilo::bench::PingMsg/v1")]
#[repr(C)]
pub struct PingMsg {
    pub seq: u64,
    pub t_ns: u64,
    pub pad: [u8; MSG_BYTES - 16],
}
const _: () = assert!(std::mem::size_of::<PingMsg>() == MSG_BYTES);

impl PingMsg {
    fn new(seq: u64) -> Self {
        PingMsg {
            seq,
            t_ns: now_ns(),
            pad: [0; MSG_BYTES - 16],
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
pub enum PeerKind {
    /// iceoryx2 ping (measures).
    IoxPing,
    /// iceoryx2 echo.
    IoxPong,
    /// Unix domain socket ping (measures).
    UdsPing,
    /// Unix domain socket echo (binds the socket).
    UdsPong,
    /// clock_nanosleep to absolute deadlines at --rate.
    Nanosleep,
    /// Atomic ping-pong between two threads on CPUs 0 and 1.
    Floor,
}

/// `hilo bench-peer`: one side of a baseline (started by `hilo bench`).
#[derive(clap::Args, Debug, Clone)]
pub struct PeerArgs {
    #[arg(value_enum)]
    pub kind: PeerKind,
    /// Busy-poll (`spin`) or block (`event`: iceoryx2 listener / blocking socket reads).
    #[arg(long, value_enum, default_value_t = hilo_cli::WaitMode::Spin)]
    pub wait: hilo_cli::WaitMode,
    /// Rendezvous name: iceoryx2 prefix and service names, or the socket path.
    #[arg(long, default_value = "hilo_bench")]
    pub name: String,
    #[arg(long, default_value_t = 100_000)]
    pub iters: u64,
    #[arg(long, default_value_t = 10_000)]
    pub warmup: u64,
    /// Nanosleep rate, Hz.
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// Pin to this CPU.
    #[arg(long)]
    pub cpu: Option<usize>,
    #[arg(long)]
    pub fifo: Option<i32>,
    #[arg(long)]
    pub mlock: bool,
    /// Write the result JSON here (measuring side).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write an HdrHistogram interval log here (measuring side).
    #[arg(long)]
    pub hist_log: Option<PathBuf>,
}

/// What a measuring peer reports.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct PeerResult {
    pub kind: String,
    pub wait: String,
    /// Round trips (ping-pong) or wake-ups (nanosleep) measured, after the warm-up.
    pub iters: u64,
    /// Round trip, or for nanosleep the wake-up latency (woke − deadline).
    pub latency_ns: Summary,
    /// nanosleep only: |(w_k − w_{k−1}) − T|.
    pub period_jitter_ns: Summary,
    pub wall_s: f64,
}

pub fn peer_main(a: &PeerArgs) -> i32 {
    match peer(a) {
        Ok(()) => 0,
        Err(e) => {
            shared::say!("bench-peer {:?}: error: {e}", a.kind);
            1
        }
    }
}

fn peer(a: &PeerArgs) -> Result<(), String> {
    shared::signals::install();
    if a.kind != PeerKind::Floor {
        shared::realtime::apply("bench-peer", a.cpu, a.fifo, a.mlock);
    }
    let spin = a.wait == hilo_cli::WaitMode::Spin;
    let t0 = now_ns();
    let (lat, jit) = match a.kind {
        PeerKind::IoxPing => (iox_ping(a, spin)?, LatencyHistogram::new()),
        PeerKind::IoxPong => return iox_pong(a, spin),
        PeerKind::UdsPing => {
            let s = connect_retry(&a.name, Duration::from_secs(10))?;
            (
                uds_ping(s, a.iters, a.warmup, spin).map_err(|e| e.to_string())?,
                LatencyHistogram::new(),
            )
        }
        PeerKind::UdsPong => {
            let _ = std::fs::remove_file(&a.name);
            let l = UnixListener::bind(&a.name).map_err(|e| format!("{}: {e}", a.name))?;
            let (s, _) = l.accept().map_err(|e| e.to_string())?;
            let _ = std::fs::remove_file(&a.name);
            return uds_pong(s, spin).map_err(|e| e.to_string());
        }
        PeerKind::Nanosleep => nanosleep_wakeups(a.rate, a.iters + a.warmup, a.warmup),
        PeerKind::Floor => (
            atomic_floor(a.iters, a.warmup, Some((0, 1))),
            LatencyHistogram::new(),
        ),
    };
    let wall = (now_ns() - t0) as f64 * 1e-9;
    let res = PeerResult {
        kind: format!("{:?}", a.kind),
        wait: a.wait.as_str().into(),
        iters: lat.count(),
        latency_ns: lat.summary(),
        period_jitter_ns: jit.summary(),
        wall_s: wall,
    };
    if let Some(p) = &a.hist_log {
        let d = Duration::from_secs_f64(wall);
        let tag = if a.kind == PeerKind::Nanosleep {
            "wake_latency"
        } else {
            "round_trip"
        };
        shared::histlog::write_interval_log(
            p,
            &format!("hilo bench baseline {:?} wait={}", a.kind, a.wait.as_str()),
            &[(tag, &lat, d), ("period_jitter", &jit, d)],
        )
        .map_err(|e| format!("{}: {e}", p.display()))?;
    }
    if let Some(p) = &a.out {
        shared::report::write_json(p, &res).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    Ok(())
}

// ---------------------------------------------------------------- iceoryx2

type Svc = ipc::Service;

struct IoxPorts {
    _node: Node<Svc>,
    tx: iceoryx2::port::publisher::Publisher<Svc, PingMsg, ()>,
    rx: iceoryx2::port::subscriber::Subscriber<Svc, PingMsg, ()>,
    notify: iceoryx2::port::notifier::Notifier<Svc>,
    listen: iceoryx2::port::listener::Listener<Svc>,
}

/// Open the two directions `ping` and `pong` under the bench's own prefix, so the
/// baseline never meets a loop's services.
fn iox_ports(name: &str, ping_side: bool) -> Result<IoxPorts, String> {
    set_log_level_from_env_or(LogLevel::Error);
    let mut cfg = Config::default();
    cfg.global.prefix =
        FileName::new(format!("{name}_").as_bytes()).map_err(|e| format!("{e:?}"))?;
    let node = NodeBuilder::new()
        .config(&cfg)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()
        .map_err(|e| format!("node: {e:?}"))?;
    let open = |leaf: &str| -> Result<_, String> {
        let sn: ServiceName = format!("hilo-bench/{leaf}")
            .as_str()
            .try_into()
            .map_err(|e| format!("{e:?}"))?;
        let mut last = String::new();
        for _ in 0..50 {
            match node
                .service_builder(&sn)
                .publish_subscribe::<PingMsg>()
                .max_publishers(1)
                .max_subscribers(1)
                .subscriber_max_buffer_size(4)
                .enable_safe_overflow(true)
                .open_or_create()
            {
                Ok(s) => return Ok(s),
                Err(e) => last = format!("{e:?}"),
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        Err(format!("service {leaf}: {last}"))
    };
    let open_ev = |leaf: &str| -> Result<_, String> {
        let sn: ServiceName = format!("hilo-bench/{leaf}")
            .as_str()
            .try_into()
            .map_err(|e| format!("{e:?}"))?;
        let mut last = String::new();
        for _ in 0..50 {
            match node.service_builder(&sn).event().open_or_create() {
                Ok(s) => return Ok(s),
                Err(e) => last = format!("{e:?}"),
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        Err(format!("event {leaf}: {last}"))
    };
    let (out, back) = if ping_side {
        ("ping", "pong")
    } else {
        ("pong", "ping")
    };
    let s_out = open(out)?;
    let s_back = open(back)?;
    let e_out = open_ev(out)?;
    let e_back = open_ev(back)?;
    let tx = s_out
        .publisher_builder()
        .create()
        .map_err(|e| format!("publisher: {e:?}"))?;
    let rx = s_back
        .subscriber_builder()
        .buffer_size(4)
        .create()
        .map_err(|e| format!("subscriber: {e:?}"))?;
    let notify = e_out
        .notifier_builder()
        .create()
        .map_err(|e| format!("notifier: {e:?}"))?;
    let listen = e_back
        .listener_builder()
        .create()
        .map_err(|e| format!("listener: {e:?}"))?;
    Ok(IoxPorts {
        _node: node,
        tx,
        rx,
        notify,
        listen,
    })
}

/// Wait for a message with `seq >= want` (older echoes of the handshake are dropped).
/// `None` on timeout or stop request.
fn iox_wait(p: &IoxPorts, want: u64, spin: bool, timeout_ns: u64) -> Option<PingMsg> {
    let until = now_ns().saturating_add(timeout_ns);
    let mut n: u32 = 0;
    loop {
        while let Ok(Some(s)) = p.rx.receive() {
            if s.seq >= want {
                return Some(*s);
            }
        }
        if spin {
            std::hint::spin_loop();
            n = n.wrapping_add(1);
            if n.is_multiple_of(4096) && (now_ns() > until || shared::signals::stop_requested()) {
                return None;
            }
        } else {
            let _ = p.listen.timed_wait(|_| {}, Duration::from_millis(20));
            if now_ns() > until || shared::signals::stop_requested() {
                return None;
            }
        }
    }
}

fn iox_ping(a: &PeerArgs, spin: bool) -> Result<LatencyHistogram, String> {
    let p = iox_ports(&a.name, true)?;
    // Handshake: offer seq 0 until the echo side answers (connections are lazy).
    let t_end = now_ns() + 10_000_000_000;
    loop {
        let _ = p.tx.send_copy(PingMsg::new(0));
        let _ = p.notify.notify();
        if iox_wait(&p, 0, spin, 5_000_000).is_some() {
            break;
        }
        if now_ns() > t_end {
            return Err("no iceoryx2 echo peer within 10 s".into());
        }
    }
    let mut h = LatencyHistogram::new();
    for i in 1..=(a.warmup + a.iters) {
        let t0 = now_ns();
        p.tx.send_copy(PingMsg::new(i))
            .map_err(|e| format!("send: {e:?}"))?;
        if !spin {
            let _ = p.notify.notify();
        }
        if iox_wait(&p, i, spin, 5_000_000_000).is_none() {
            return Err(format!("echo {i} did not arrive within 5 s"));
        }
        let t1 = now_ns();
        if i > a.warmup {
            h.record(t1 - t0);
        }
    }
    let _ = p.tx.send_copy(PingMsg::new(STOP));
    let _ = p.notify.notify();
    std::thread::sleep(Duration::from_millis(20));
    Ok(h)
}

fn iox_pong(a: &PeerArgs, spin: bool) -> Result<(), String> {
    let p = iox_ports(&a.name, false)?;
    loop {
        let Some(m) = iox_wait(&p, 0, spin, 30_000_000_000) else {
            return Err("no ping within 30 s".into());
        };
        if m.seq == STOP {
            return Ok(());
        }
        p.tx.send_copy(m).map_err(|e| format!("send: {e:?}"))?;
        if !spin {
            let _ = p.notify.notify();
        }
    }
}

// ---------------------------------------------------------------- Unix domain socket

fn connect_retry(path: &str, within: Duration) -> Result<UnixStream, String> {
    let until = std::time::Instant::now() + within;
    loop {
        match UnixStream::connect(path) {
            Ok(s) => return Ok(s),
            Err(e) if std::time::Instant::now() > until => return Err(format!("{path}: {e}")),
            Err(_) => std::thread::sleep(Duration::from_millis(5)),
        }
    }
}

/// Read exactly `buf.len()` bytes; spinning on `WouldBlock` when the socket is non-blocking.
/// `Ok(false)` on EOF.
fn read_full(s: &mut UnixStream, buf: &mut [u8]) -> std::io::Result<bool> {
    let mut got = 0;
    while got < buf.len() {
        match s.read(&mut buf[got..]) {
            Ok(0) => return Ok(false),
            Ok(n) => got += n,
            Err(e) if e.kind() == ErrorKind::WouldBlock => std::hint::spin_loop(),
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(true)
}

fn write_full(s: &mut UnixStream, buf: &[u8]) -> std::io::Result<()> {
    let mut put = 0;
    while put < buf.len() {
        match s.write(&buf[put..]) {
            Ok(n) => put += n,
            Err(e) if e.kind() == ErrorKind::WouldBlock => std::hint::spin_loop(),
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// The measuring side of the socket ping-pong: `iters` round trips of `MSG_BYTES` after
/// `warmup`, then a STOP message. `spin`: non-blocking reads in a busy loop.
pub fn uds_ping(
    mut s: UnixStream,
    iters: u64,
    warmup: u64,
    spin: bool,
) -> std::io::Result<LatencyHistogram> {
    s.set_nonblocking(spin)?;
    let mut h = LatencyHistogram::new();
    let mut buf = [0u8; MSG_BYTES];
    for i in 1..=(warmup + iters) {
        buf[..8].copy_from_slice(&i.to_le_bytes());
        let t0 = now_ns();
        write_full(&mut s, &buf)?;
        if !read_full(&mut s, &mut buf)? {
            return Err(std::io::Error::new(
                ErrorKind::UnexpectedEof,
                "echo side closed",
            ));
        }
        let t1 = now_ns();
        let seq = u64::from_le_bytes(buf[..8].try_into().expect("8 bytes"));
        if seq != i {
            return Err(std::io::Error::other(format!("echo {seq} for {i}")));
        }
        if i > warmup {
            h.record(t1 - t0);
        }
    }
    buf[..8].copy_from_slice(&STOP.to_le_bytes());
    write_full(&mut s, &buf)?;
    Ok(h)
}

/// The echo side: returns at STOP or EOF.
pub fn uds_pong(mut s: UnixStream, spin: bool) -> std::io::Result<()> {
    s.set_nonblocking(spin)?;
    let mut buf = [0u8; MSG_BYTES];
    loop {
        if !read_full(&mut s, &mut buf)? {
            return Ok(());
        }
        if buf[..8] == STOP.to_le_bytes() {
            return Ok(());
        }
        write_full(&mut s, &buf)?;
    }
}

// ---------------------------------------------------------------- nanosleep

/// Sleep to absolute deadlines at `rate_hz` with plain `clock_nanosleep` (no spin):
/// wake-up latency `w_k − t_k` and period jitter `|(w_k − w_{k−1}) − T|`.
pub fn nanosleep_wakeups(
    rate_hz: f64,
    n: u64,
    warmup: u64,
) -> (LatencyHistogram, LatencyHistogram) {
    let period = (1e9 / rate_hz).round() as u64;
    let mut lat = LatencyHistogram::new();
    let mut jit = LatencyHistogram::new();
    let t0 = now_ns() + period;
    let mut w_prev = 0;
    for k in 0..n {
        let t_k = t0 + k * period;
        sleep_until_ns(t_k);
        let w = now_ns();
        if k >= warmup {
            lat.record(w.saturating_sub(t_k));
            if k > warmup {
                jit.record((w - w_prev).abs_diff(period));
            }
        }
        w_prev = w;
        if k.is_multiple_of(256) && shared::signals::stop_requested() {
            break;
        }
    }
    (lat, jit)
}

// ---------------------------------------------------------------- atomic floor

/// Two threads ping-pong a counter through one cache line each way: the least a
/// round trip between two cores can cost. `cpus`: pin the pinger and the echo thread.
pub fn atomic_floor(iters: u64, warmup: u64, cpus: Option<(usize, usize)>) -> LatencyHistogram {
    #[repr(align(128))]
    struct Line(AtomicU64);
    let ping = Arc::new(Line(AtomicU64::new(0)));
    let pong = Arc::new(Line(AtomicU64::new(0)));
    let total = warmup + iters;
    let echo = {
        let (ping, pong) = (ping.clone(), pong.clone());
        std::thread::spawn(move || {
            if let Some((_, c)) = cpus {
                let _ = shared::realtime::pin_to_cpu(c);
            }
            let mut last = 0;
            while last < total {
                let v = ping.0.load(Ordering::Acquire);
                if v != last {
                    pong.0.store(v, Ordering::Release);
                    last = v;
                } else {
                    std::hint::spin_loop();
                }
            }
        })
    };
    if let Some((c, _)) = cpus {
        let _ = shared::realtime::pin_to_cpu(c);
    }
    let mut h = LatencyHistogram::new();
    for i in 1..=total {
        let t0 = now_ns();
        ping.0.store(i, Ordering::Release);
        while pong.0.load(Ordering::Acquire) != i {
            std::hint::spin_loop();
        }
        let t1 = now_ns();
        if i > warmup {
            h.record(t1 - t0);
        }
    }
    let _ = echo.join();
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_floor_counts_every_round_trip_after_warmup() {
        let h = atomic_floor(300, 50, None);
        assert_eq!(h.count(), 300);
    }

    #[test]
    fn uds_ping_pong_blocking_and_spinning_count_every_round_trip() {
        for spin in [false, true] {
            let (a, b) = UnixStream::pair().unwrap();
            let echo = std::thread::spawn(move || uds_pong(b, spin));
            let h = uds_ping(a, 200, 20, spin).unwrap();
            assert_eq!(h.count(), 200, "spin={spin}");
            echo.join().unwrap().unwrap();
        }
    }

    #[test]
    fn nanosleep_records_one_wakeup_per_tick() {
        let (lat, jit) = nanosleep_wakeups(2000.0, 30, 5);
        assert_eq!(lat.count(), 25);
        assert_eq!(jit.count(), 24);
    }
}
