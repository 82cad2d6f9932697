//! `hilo-zenoh feed publish` (= `hilo bridge zenoh`): a monitor of the session like any
//! other — it subscribes to the plant's monitor feed, `stats` and the latched
//! `plant_info` and `estimate` — that puts what it reads on Zenoh.
//!
//! The loop never waits for it: its iceoryx2 queues overflow safely like any monitor's,
//! so a stalled network (Zenoh blocks the put: congestion control `Block`, which keeps
//! the feed lossless while the link keeps up) or a killed bridge only costs the remote
//! monitors samples, which they see as sequence gaps.
//!
//! Latched samples reach late joiners through a queryable: the bridge keeps the last
//! frame of each and answers `hilo/<session>/feed/latched/*` with them. A query is
//! answered to the one who asks, whereas re-publishing on join would need the bridge
//! to notice joins and would send every remote monitor a second copy each time
//! another joins.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use hilo_wire::messages::{MonitorBatch, PlantInfoMsg, StatsMsg, TelemetryMsg};
use hilo_wire::session::{self, Session, Sub, MONITOR_FEED_BUFFER};
use zenoh::pubsub::Publisher;
use zenoh::qos::CongestionControl;
use zenoh::Wait;

use super::error::FeedError;
use super::frame::{self, Kind};
use super::keys;
use super::process;
use crate::endpoint::{self, Link};

#[derive(clap::Args, Debug, Clone)]
pub struct PublishArgs {
    /// The session whose monitor feed to publish.
    #[arg(long)]
    pub session: String,
    /// Zenoh endpoint(s) to listen on for remote monitors (loopback unless given).
    #[arg(long, value_name = "ENDPOINT", default_value = endpoint::DEFAULT_ENDPOINT)]
    pub listen: Vec<String>,
    /// Create this file once listening and subscribed (for scripts and tests).
    #[arg(long, value_name = "PATH")]
    pub ready_file: Option<PathBuf>,
    /// Niceness (0–19): like a monitor, the bridge yields a contended CPU to the loop.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(i32).range(0..=19))]
    pub nice: i32,
}

/// The last frame of each latched sample, by leaf (`plant_info`, `estimate`).
type Latched = Arc<Mutex<BTreeMap<&'static str, Vec<u8>>>>;

/// How often the bridge drains its queues: 128 batches of 64 cycles last 27 ms of a
/// spinning lockstep loop, so 2 ms leaves room for a loaded machine.
const POLL: Duration = Duration::from_millis(2);

struct Ports {
    feed: Sub<MonitorBatch>,
    stats: Sub<StatsMsg>,
    info: Sub<PlantInfoMsg>,
    estimate: Sub<TelemetryMsg>,
    _sess: Session,
}

impl Ports {
    fn open(name: &str) -> Result<Ports, FeedError> {
        let sess = Session::join(name, "zbridge")?;
        let n = |leaf: &str| session::service_name(&sess.name, leaf);
        Ok(Ports {
            feed: session::subscriber(&sess.monitor_feed()?, &n("monitor"), MONITOR_FEED_BUFFER)?,
            stats: session::subscriber(&sess.stats()?, &n("stats"), 64)?,
            info: session::subscriber(&sess.plant_info()?, &n("plant_info"), 1)?,
            estimate: session::subscriber(&sess.estimate()?, &n("estimate"), 1)?,
            _sess: sess,
        })
    }
}

struct Outs {
    feed: Publisher<'static>,
    stats: Publisher<'static>,
    info: Publisher<'static>,
    estimate: Publisher<'static>,
}

fn publisher(z: &zenoh::Session, key: String) -> Result<Publisher<'static>, FeedError> {
    z.declare_publisher(key.clone())
        .congestion_control(CongestionControl::Block)
        .wait()
        .map_err(|e| FeedError::declare("publisher", &key, e))
}

/// Answers `latched/*` from the store and `hello` with the session's name.
fn serve_queries(
    z: &zenoh::Session,
    name: &str,
    latched: &Latched,
) -> Result<Vec<zenoh::query::Queryable<()>>, FeedError> {
    let store = latched.clone();
    let lkey = keys::latched(name, "*");
    let session = name.to_string();
    let latch = z
        .declare_queryable(lkey.clone())
        .callback(move |q| {
            let frames: Vec<(String, Vec<u8>)> = match store.lock() {
                Ok(s) => s.iter().map(|(l, f)| (l.to_string(), f.clone())).collect(),
                Err(_) => Vec::new(),
            };
            for (leaf, f) in frames {
                let _ = q.reply(keys::latched(&session, &leaf), f).wait();
            }
        })
        .wait()
        .map_err(|e| FeedError::declare("queryable", &lkey, e))?;
    let hkey = keys::key(name, keys::HELLO);
    let answer = name.to_string();
    let reply_key = hkey.clone();
    let hello = z
        .declare_queryable(hkey.clone())
        .callback(move |q| {
            let _ = q
                .reply(reply_key.clone(), answer.clone().into_bytes())
                .wait();
        })
        .wait()
        .map_err(|e| FeedError::declare("queryable", &hkey, e))?;
    Ok(vec![latch, hello])
}

pub fn run(args: &PublishArgs) -> Result<(), FeedError> {
    shared::signals::install();
    for e in &args.listen {
        endpoint::check_endpoint(e)?;
    }
    // Before Zenoh starts its threads, so they all inherit it.
    if let Err(e) = shared::realtime::set_nice(args.nice) {
        shared::say!("hilo-zenoh: warning: {e}");
    }
    let ports = Ports::open(&args.session)?;
    let z = endpoint::open(&Link::Listen(args.listen.clone()))?;
    let name = &args.session;
    let outs = Outs {
        feed: publisher(&z, keys::key(name, keys::MONITOR))?,
        stats: publisher(&z, keys::key(name, keys::STATS))?,
        info: publisher(&z, keys::latched(name, keys::PLANT_INFO))?,
        estimate: publisher(&z, keys::latched(name, keys::ESTIMATE))?,
    };
    let latched = Latched::default();
    let _queryables = serve_queries(&z, name, &latched)?;
    let alive = keys::key(name, keys::ALIVE);
    let _token = z
        .liveliness()
        .declare_token(alive.clone())
        .wait()
        .map_err(|e| FeedError::declare("liveliness token", &alive, e))?;
    process::ready(args.ready_file.as_deref())?;
    shared::say!(
        "hilo-zenoh: publishing session `{name}`'s monitor feed on {}",
        args.listen.join(", ")
    );
    while !shared::signals::stop_requested() {
        forward(&ports, &outs, &latched);
        std::thread::sleep(POLL);
    }
    // Leave the session before Zenoh closes (which may take a while).
    drop(ports);
    Ok(())
}

/// Drain every queue once onto Zenoh. A put fails only when Zenoh is closing: the
/// bridge then stops publishing that sample, as a monitor would lose it.
fn forward(p: &Ports, o: &Outs, latched: &Latched) {
    while let Ok(Some(b)) = p.feed.receive() {
        let _ = o.feed.put(frame::encode_batch(&b)).wait();
    }
    while let Ok(Some(s)) = p.stats.receive() {
        let _ = o.stats.put(frame::encode_one(Kind::Stats, &*s)).wait();
    }
    while let Ok(Some(s)) = p.info.receive() {
        let f = frame::encode_one(Kind::PlantInfo, &*s);
        latch(latched, keys::PLANT_INFO, &f);
        let _ = o.info.put(f).wait();
    }
    while let Ok(Some(s)) = p.estimate.receive() {
        let f = frame::encode_one(Kind::Estimate, &*s);
        latch(latched, keys::ESTIMATE, &f);
        let _ = o.estimate.put(f).wait();
    }
}

fn latch(latched: &Latched, leaf: &'static str, frame: &[u8]) {
    if let Ok(mut s) = latched.lock() {
        s.insert(leaf, frame.to_vec());
    }
}
