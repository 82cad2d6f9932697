//! One gateway process: three threads over one Zenoh session — local → Zenoh (woken
//! by the hot service's event), Zenoh → local, and the remote side's presence — and
//! the main thread, which watches for a stop signal, the parent's death and a thread
//! that failed.

use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use hilo_wire::session::Session;
use shared::signals;
use zenoh::Wait;

use super::args::LoopArgs;
use super::outbound::{IDLE_WAIT, REPUT_NS};
use super::role::Role;
use super::{keys, presence, routes, GatewayError};
use crate::endpoint;

/// How long a stopping gateway leaves Zenoh to send its last puts (the plant's final
/// state) before closing the session.
const LINGER: Duration = Duration::from_millis(150);

type Worker = JoinHandle<Result<(), GatewayError>>;

pub fn run(args: &LoopArgs) -> Result<(), GatewayError> {
    hilo_wire::session::validate_session_name(&args.session)
        .map_err(|e| GatewayError::Usage(format!("--session: {e}")))?;
    let link = args.link_name()?;
    let role = args.role;
    let who: &'static str = match role {
        Role::Plant => "hilo-zenoh loop (plant side)",
        Role::Controller => "hilo-zenoh loop (controller side)",
    };
    signals::install();
    let zlink = args.zenoh_link();
    let z = Arc::new(endpoint::open(&zlink)?);
    shared::say!(
        "{who}: local session `{}`, link `{link}`, {zlink:?}",
        args.session
    );
    let workers = [
        spawn("local → zenoh", {
            let (z, s, l) = (z.clone(), args.session.clone(), link.clone());
            move || out_loop(role, &s, &l, &z)
        }),
        spawn("zenoh → local", {
            let (z, s, l) = (z.clone(), args.session.clone(), link.clone());
            move || in_loop(role, &s, &l, &z, who)
        }),
        spawn("presence", {
            let (z, s, l) = (z.clone(), args.session.clone(), link.clone());
            move || presence::run(role, &s, &l, &z, who)
        }),
    ];
    supervise(&workers, args.parent);
    let mut result = Ok(());
    for (name, w) in workers {
        let r = w.join().unwrap_or(Err(GatewayError::Thread(name)));
        if result.is_ok() {
            result = r;
        }
    }
    std::thread::sleep(LINGER);
    let _ = z.close().wait();
    result
}

fn spawn(
    name: &'static str,
    f: impl FnOnce() -> Result<(), GatewayError> + Send + 'static,
) -> (&'static str, Worker) {
    (name, std::thread::spawn(f))
}

/// Until a signal, the parent's death or a finished worker: then ask all to stop.
fn supervise(workers: &[(&'static str, Worker)], parent: Option<u32>) {
    while !signals::stop_requested() {
        std::thread::sleep(Duration::from_millis(20));
        // SAFETY: getppid has no preconditions.
        let orphaned = parent.is_some_and(|p| unsafe { libc::getppid() } as u32 != p);
        if orphaned || workers.iter().any(|(_, w)| w.is_finished()) {
            signals::request_stop();
        }
    }
}

fn wire(e: hilo_wire::WireError) -> GatewayError {
    GatewayError::Wire(e.to_string())
}

/// Local → Zenoh: wake on the hot service's event (or every 10 ms), put what came.
fn out_loop(role: Role, session: &str, link: &str, z: &zenoh::Session) -> Result<(), GatewayError> {
    let sess = Session::join(session, &format!("zenoh-{}", role.as_str())).map_err(wire)?;
    let (listen, mut chans) = routes::outbound(role, &sess, z, link)?;
    let mut last_reput = 0;
    loop {
        let _ = listen.timed_wait(|_| {}, IDLE_WAIT);
        // After the stop request too: the plant's final state is in the queue.
        for c in chans.iter_mut() {
            c.drain()?;
        }
        let now = hilo_wire::now_ns();
        if now.saturating_sub(last_reput) >= REPUT_NS / 5 {
            last_reput = now;
            for c in chans.iter_mut() {
                c.reput(now)?;
            }
        }
        if signals::stop_requested() {
            return Ok(());
        }
    }
}

/// Zenoh → local: decode what the other side put, publish it here.
fn in_loop(
    role: Role,
    session: &str,
    link: &str,
    z: &zenoh::Session,
    who: &'static str,
) -> Result<(), GatewayError> {
    let sess = Session::join(session, &format!("zenoh-{}", role.as_str())).map_err(wire)?;
    let mut chans = routes::inbound(role, &sess, who)?;
    let key = keys::data_keys_from(link, role.remote());
    let zerr = |e: zenoh::Error| GatewayError::Zenoh {
        what: format!("subscriber on `{key}`"),
        reason: e.to_string(),
    };
    let sub = z.declare_subscriber(key.clone()).wait().map_err(zerr)?;
    while !signals::stop_requested() {
        let Some(sample) = sub.recv_timeout(IDLE_WAIT).map_err(zerr)? else {
            continue;
        };
        let leaf = keys::leaf(sample.key_expr().as_str());
        if let Some(c) = chans.iter_mut().find(|c| c.leaf() == leaf) {
            c.deliver(&sample.payload().to_bytes())?;
        }
    }
    for c in &chans {
        if c.refused() > 0 {
            shared::say!(
                "{who}: {} `{}` frame(s) refused in all",
                c.refused(),
                c.leaf()
            );
        }
    }
    Ok(())
}
