//! `hilo-zenoh feed mirror`: the remote end of a bridge. It connects to the bridge and
//! re-publishes what arrives into a local iceoryx2 session of its own, where the
//! ordinary monitor reads it (`hilo monitor --zenoh` starts both).
//!
//! The mirror stands in for the plant there: its node is named as the plant's
//! (`hilo-plant`), so a monitor that checks whether the plant is alive sees the mirror;
//! the plant's FINAL state travels in the feed and ends the monitor's run as at home.
//! When the mirror ends (its parent died, a signal, the bridge gone), its node goes,
//! and the monitor sees a vanished plant.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use hilo_wire::messages::{MonitorBatch, PlantInfoMsg, StatsMsg, TelemetryMsg};
use hilo_wire::session::{self, Pub, Session};
use iceoryx2::port::update_connections::UpdateConnections;
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::Subscriber;
use zenoh::sample::Sample;
use zenoh::Wait;

use super::error::FeedError;
use super::frame;
use super::keys;
use super::process;
use crate::endpoint::{self, Link};

#[derive(clap::Args, Debug, Clone)]
pub struct MirrorArgs {
    /// The bridge's Zenoh endpoint(s) (`hilo bridge zenoh --listen …`).
    #[arg(long, value_name = "ENDPOINT", required = true)]
    pub connect: Vec<String>,
    /// The local session to re-publish into (private to this mirror's monitor).
    #[arg(long)]
    pub session: String,
    /// Create this file once the bridge answered and the local services exist.
    #[arg(long, value_name = "PATH")]
    pub ready_file: Option<PathBuf>,
    /// Exit when this process (the monitor that started us) is gone.
    #[arg(long, value_name = "PID")]
    pub parent: Option<u32>,
    /// How long to wait for the bridge to answer at start, s.
    #[arg(long, default_value_t = 15)]
    pub wait_bridge: u64,
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(i32).range(0..=19))]
    pub nice: i32,
}

/// The local session's publishers: the services a monitor reads.
struct Local {
    feed: Pub<MonitorBatch>,
    stats: Pub<StatsMsg>,
    info: Pub<PlantInfoMsg>,
    estimate: Pub<TelemetryMsg>,
    /// Frames of the latched samples already re-published (a late joiner's query and
    /// the subscription may both bring the same one).
    last_info: Vec<u8>,
    last_estimate: Vec<u8>,
    _sess: Session,
}

impl Local {
    fn open(name: &str) -> Result<Local, FeedError> {
        let sess = Session::join(name, "plant")?;
        let n = |leaf: &str| session::service_name(&sess.name, leaf);
        Ok(Local {
            feed: session::publisher(&sess.monitor_feed()?, &n("monitor"))?,
            stats: session::publisher(&sess.stats()?, &n("stats"))?,
            info: session::publisher(&sess.plant_info()?, &n("plant_info"))?,
            estimate: session::publisher(&sess.estimate()?, &n("estimate"))?,
            last_info: Vec::new(),
            last_estimate: Vec::new(),
            _sess: sess,
        })
    }

    /// Re-publish one frame, by the key it came on. A frame that fails its check is
    /// reported and dropped: the monitor then sees a gap, as for a lost sample.
    fn put(&mut self, key: &str, f: &[u8]) {
        let r = match keys::leaf(key) {
            keys::MONITOR => frame::decode_batch(f).map(|b| {
                let _ = session::send(&self.feed, *b);
            }),
            keys::STATS => frame::decode_stats(f).map(|s| {
                let _ = session::send(&self.stats, s);
            }),
            keys::PLANT_INFO if f != self.last_info => frame::decode_plant_info(f).map(|p| {
                self.last_info = f.to_vec();
                let _ = session::send(&self.info, p);
            }),
            keys::ESTIMATE if f != self.last_estimate => frame::decode_estimate(f).map(|t| {
                self.last_estimate = f.to_vec();
                let _ = session::send(&self.estimate, t);
            }),
            _ => Ok(()),
        };
        if let Err(e) = r {
            shared::say!("hilo-zenoh: dropped a frame on `{key}`: {e}");
        }
    }

    /// Let late local subscribers get the latched samples' history.
    fn refresh(&self) {
        let _ = self.info.update_connections();
        let _ = self.estimate.update_connections();
    }
}

type Sub = Subscriber<FifoChannelHandler<Sample>>;

fn subscribe(z: &zenoh::Session, key: String) -> Result<Sub, FeedError> {
    z.declare_subscriber(key.clone())
        .wait()
        .map_err(|e| FeedError::declare("subscriber", &key, e))
}

/// Ask until the bridge answers `hello` (its route to us is then up: our subscribers,
/// declared before, are known to it), or `secs` pass.
fn wait_for_bridge(z: &zenoh::Session, args: &MirrorArgs) -> Result<(), FeedError> {
    let until = Instant::now() + Duration::from_secs(args.wait_bridge);
    while Instant::now() < until && !shared::signals::stop_requested() {
        let replies = z
            .get(keys::key("*", keys::HELLO))
            .timeout(Duration::from_millis(500))
            .wait()
            .map_err(|e| FeedError::declare("query", keys::HELLO, e))?;
        if replies.iter().any(|r| r.result().is_ok()) {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    Err(FeedError::NoBridge {
        endpoint: args.connect.join(", "),
        secs: args.wait_bridge,
    })
}

/// The latched samples the bridge holds (a monitor joining after the plant needs them).
fn query_latched(z: &zenoh::Session, local: &mut Local) -> Result<(), FeedError> {
    let key = keys::latched("*", "*");
    let replies = z
        .get(key.clone())
        .timeout(Duration::from_secs(2))
        .wait()
        .map_err(|e| FeedError::declare("query", &key, e))?;
    for r in replies.iter() {
        if let Ok(s) = r.result() {
            local.put(s.key_expr().as_str(), &s.payload().to_bytes());
        }
    }
    Ok(())
}

/// True when the bridge's liveliness token went away (bridge killed, link broken):
/// the mirror then ends, and its monitor sees the plant's stand-in gone.
fn bridge_gone(sub: &Sub) -> bool {
    let mut gone = false;
    while let Ok(Some(s)) = sub.try_recv() {
        gone = s.kind() == zenoh::sample::SampleKind::Delete;
    }
    gone
}

pub fn run(args: &MirrorArgs) -> Result<(), FeedError> {
    shared::signals::install();
    for e in &args.connect {
        endpoint::check_endpoint(e)?;
    }
    if let Some(p) = args.parent {
        if !process::die_with_parent(p) {
            return Ok(());
        }
    }
    if let Err(e) = shared::realtime::set_nice(args.nice) {
        shared::say!("hilo-zenoh: warning: {e}");
    }
    let mut local = Local::open(&args.session)?;
    let z = endpoint::open(&Link::Connect(args.connect.clone()))?;
    let feed = subscribe(&z, keys::key("*", keys::MONITOR))?;
    let stats = subscribe(&z, keys::key("*", keys::STATS))?;
    let latched = subscribe(&z, keys::latched("*", "*"))?;
    let alive_key = keys::key("*", keys::ALIVE);
    let bridge = z
        .liveliness()
        .declare_subscriber(alive_key.clone())
        .wait()
        .map_err(|e| FeedError::declare("liveliness subscriber", &alive_key, e))?;
    wait_for_bridge(&z, args)?;
    query_latched(&z, &mut local)?;
    local.refresh();
    process::ready(args.ready_file.as_deref())?;
    let subs = Subs {
        feed,
        stats,
        latched,
        bridge,
    };
    let r = pump(&subs, &mut local, args);
    // The local session first: closing Zenoh may take a while, and a parent that runs
    // out of patience kills us before iceoryx2 has removed our services.
    drop(local);
    r
}

struct Subs {
    feed: Sub,
    stats: Sub,
    latched: Sub,
    bridge: Sub,
}

/// Re-publish until a signal, the parent's death or the bridge's.
fn pump(s: &Subs, local: &mut Local, args: &MirrorArgs) -> Result<(), FeedError> {
    let mut last_refresh = Instant::now();
    while !shared::signals::stop_requested() && args.parent.is_none_or(process::parent_alive) {
        // Block on the busiest stream (an event wait, no spinning), then take the rest.
        if let Ok(Some(m)) = s.feed.recv_timeout(Duration::from_millis(10)) {
            local.put(m.key_expr().as_str(), &m.payload().to_bytes());
        }
        for sub in [&s.feed, &s.stats, &s.latched] {
            while let Ok(Some(m)) = sub.try_recv() {
                local.put(m.key_expr().as_str(), &m.payload().to_bytes());
            }
        }
        if bridge_gone(&s.bridge) {
            return Err(FeedError::BridgeGone {
                endpoint: args.connect.join(", "),
            });
        }
        if last_refresh.elapsed() >= Duration::from_millis(10) {
            last_refresh = Instant::now();
            local.refresh();
        }
    }
    Ok(())
}
