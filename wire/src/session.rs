//! Sessions: one iceoryx2 prefix per session so several loops on one host never see
//! each other, the service names under it, identical service settings for every
//! process, and clean-up of the session's dead nodes at start-up.

use std::time::Duration;

use iceoryx2::node::NodeState;
use iceoryx2::port::client::Client;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::server::Server;
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, publish_subscribe, request_response};

use iceoryx2::service::builder::event::{EventCreateError, EventOpenError, EventOpenOrCreateError};
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeCreateError, PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};

use crate::error::{WireError, WireResult as Result};
use crate::messages::{
    MonitorBatch, PlantInfoMsg, StateMsg, StatsMsg, TelemetryMsg, TorqueMsg, ValidPart,
};
use crate::params::{ParamRequest, ParamResponse};
use crate::telemetry::{self, TelemetryHead};

pub type Svc = ipc::Service;
pub type PubSub<T> = publish_subscribe::PortFactory<Svc, T, ()>;
pub type Pub<T> = Publisher<Svc, T, ()>;
pub type Sub<T> = Subscriber<Svc, T, ()>;
/// The `telemetry` service: a [`TelemetryHead`] and a slice of values sized to the
/// robot ([`crate::telemetry`]).
pub type TelemetrySvc = publish_subscribe::PortFactory<Svc, [f64], TelemetryHead>;
pub type TelemetryPub = Publisher<Svc, [f64], TelemetryHead>;
pub type TelemetrySub = Subscriber<Svc, [f64], TelemetryHead>;
pub type EventSvc = event::PortFactory<Svc>;
pub type Notif = Notifier<Svc>;
pub type Listen = Listener<Svc>;
pub type ParamSvc = request_response::PortFactory<Svc, ParamRequest, (), ParamResponse, ()>;
pub type ParamServer = Server<Svc, ParamRequest, (), ParamResponse, ()>;
pub type ParamClient = Client<Svc, ParamRequest, (), ParamResponse, ()>;
/// What a controller holds between receiving a parameter request and answering it.
pub type ParamActive =
    iceoryx2::active_request::ActiveRequest<Svc, ParamRequest, (), ParamResponse, ()>;
/// `hilo param` clients a session admits at once.
pub const MAX_PARAM_CLIENTS: usize = 8;

/// Queue depth a monitor may ask for on every pub-sub service. The loop never waits
/// for it: queues overflow safely (oldest sample dropped), gaps show in the seq.
pub const MONITOR_BUFFER: usize = 1024;
/// Subscribers the rarely sent services (`plant_info`, `estimate`, `stats`) have room
/// for: the controller plus 16 monitors plus a spare.
pub const MAX_SUBSCRIBERS: usize = 24;
/// Subscribers the loop's own services (`state`, `torque`, `telemetry`) have room for by
/// default: the controller, a restarted controller beside its dead predecessor's port,
/// a Zenoh gateway, and a few `--feed direct` monitors or observers. Monitors normally
/// read the plant's tap (`monitor`, [`MONITOR_FEED_SUBSCRIBERS`]) instead.
///
/// Kept small because an iceoryx2 publisher holds one connection slot per possible
/// subscriber and every send walks all of them (reclaiming returned samples, then
/// delivering): with 24 slots on these three services the 4-joint spinning lockstep
/// round trip was 5–7 % slower at p50 than with 8 (interleaved A/B, docs/performance.md).
pub const LOOP_SUBSCRIBERS: usize = 8;
/// Environment variable that sets the loop's services' subscriber room instead of
/// [`LOOP_SUBSCRIBERS`] (1 to [`MAX_LOOP_SUBSCRIBERS`]). Whoever creates a service sets
/// its room and a process may not ask for more than that, so every process of a session
/// needs the same value: `hilo bench` sets it for its 16-direct-monitor cells.
pub const LOOP_SUBSCRIBERS_ENV: &str = "HILO_LOOP_SUBSCRIBERS";
/// The most [`LOOP_SUBSCRIBERS_ENV`] may ask for.
pub const MAX_LOOP_SUBSCRIBERS: usize = 64;

/// The loop's services' subscriber room: [`LOOP_SUBSCRIBERS_ENV`] if set, else
/// [`LOOP_SUBSCRIBERS`].
pub fn loop_subscribers() -> Result<usize> {
    match std::env::var(LOOP_SUBSCRIBERS_ENV) {
        Err(std::env::VarError::NotPresent) => Ok(LOOP_SUBSCRIBERS),
        Err(std::env::VarError::NotUnicode(v)) => Err(bad_loop_subscribers(&v.to_string_lossy())),
        Ok(v) => parse_loop_subscribers(&v),
    }
}

fn parse_loop_subscribers(v: &str) -> Result<usize> {
    match v.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_LOOP_SUBSCRIBERS).contains(&n) => Ok(n),
        _ => Err(bad_loop_subscribers(v)),
    }
}

fn bad_loop_subscribers(v: &str) -> WireError {
    WireError::Env {
        var: LOOP_SUBSCRIBERS_ENV,
        value: v.to_string(),
        reason: format!("expected a whole number from 1 to {MAX_LOOP_SUBSCRIBERS}"),
    }
}
/// Batches a monitor may queue on `hilo/<session>/monitor`: 128 × 64 = 8192 cycles,
/// 27 ms of a spinning lockstep loop, 8 s at 1 kHz — deep enough that a monitor need
/// wake only every few ms (each wake-up of a monitor on a 2-core machine preempts a
/// loop process), and that a whole short lockstep run fits while a loaded machine
/// starves the monitor (a quarter of this depth lost samples in the recording test).
/// Shared memory: a 16-joint batch is 148 KB, × 130 × 17 subscribers ≈ 330 MB
/// reserved; iceoryx2 reuses the most recently freed sample first, so what is touched
/// is what the monitors actually queue (~19 MB for one monitor that lags a full queue).
pub const MONITOR_FEED_BUFFER: usize = 128;
/// Telemetry the plant's tap may queue (it drains every few ms, niced, so a loaded
/// machine starves it): 1024 cycles, 3.4 ms of a spinning lockstep loop, 1 s at 1 kHz.
/// Deeper costs the loop: what is queued is what the controller's telemetry writes
/// walk through, 1.8 KB apart (a 16-joint sample with room for 160 estimates), and at
/// 4096 the 4-joint spinning lockstep round trip's p99 was 2.1× that of the 4-joint
/// messages' 1024 × 0.3 KB (A/B, docs/performance.md); at 1024 it is ~1.1×. The tap
/// copies only the valid parts (plant/src/tap.rs), so its drains are short.
pub const TAP_TELEMETRY_BUFFER: usize = 1024;
/// Queue depth on the latched, rarely sent services (`plant_info`, `estimate`): a
/// subscriber wants the last sample, and 1.4–1.7 KB samples × [`MONITOR_BUFFER`] ×
/// subscribers would reserve ~40 MB each for nothing.
const LATCHED_BUFFER: usize = 8;
/// 16 monitors and a spare.
pub const MONITOR_FEED_SUBSCRIBERS: usize = 17;
/// A restarted process may meet its dead predecessor's port before clean-up.
pub const MAX_PUBLISHERS: usize = 4;
const MAX_NODES: usize = 48;

/// A validated session name: 1–32 of `[A-Za-z0-9_-]`.
pub fn validate_session_name(name: &str) -> Result<()> {
    let ok = !name.is_empty()
        && name.len() <= 32
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
    if ok {
        Ok(())
    } else {
        Err(WireError::SessionName {
            name: name.to_string(),
        })
    }
}

/// The iceoryx2 file prefix of one session: every file iceoryx2 keeps for it starts so.
pub fn file_prefix(session: &str) -> String {
    format!("hilo_{session}_")
}

/// Where iceoryx2 keeps shared memory.
const SHM_DIR: &str = "/dev/shm";

/// The files in /dev/shm that belong to `session` (any kind).
pub fn session_files(session: &str) -> Vec<std::path::PathBuf> {
    let prefix = file_prefix(session);
    let Ok(rd) = std::fs::read_dir(SHM_DIR) else {
        return Vec::new();
    };
    rd.flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        .map(|e| e.path())
        .collect()
}

/// Remove every file of `session` in /dev/shm. Only for a session nothing uses any
/// more (a private one, or a test's): a live process's files would go too.
pub fn remove_session_files(session: &str) {
    for p in session_files(session) {
        let _ = std::fs::remove_file(p);
    }
}

/// The iceoryx2 configuration of one session (its own file prefix).
pub fn session_config(session: &str) -> Result<Config> {
    validate_session_name(session)?;
    let mut cfg = Config::default();
    let prefix = file_prefix(session);
    cfg.global.prefix = FileName::new(prefix.as_bytes()).map_err(|e| WireError::Name {
        session: session.to_string(),
        what: "file prefix",
        value: prefix.clone(),
        reason: format!("{e:?}"),
    })?;
    Ok(cfg)
}

/// Service names, all under `hilo/<session>/`.
pub fn service_name(session: &str, leaf: &str) -> String {
    format!("hilo/{session}/{leaf}")
}

/// What a start-up clean-up found.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct CleanupReport {
    pub alive: usize,
    pub dead_removed: usize,
    pub dead_failed: usize,
}

/// Remove the resources of this session's dead nodes (processes that were killed).
/// iceoryx2 also does this on node creation by default; doing it explicitly first
/// lets us report it and avoids the "port of a dead node still counted" gap.
pub fn cleanup_dead_nodes(cfg: &Config) -> CleanupReport {
    let mut report = CleanupReport::default();
    let _ = Node::<Svc>::list(cfg, |state| {
        match state {
            NodeState::Alive(_) => report.alive += 1,
            NodeState::Dead(view) => match view.try_remove_stale_resources() {
                Ok(()) => report.dead_removed += 1,
                Err(_) => report.dead_failed += 1,
            },
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => {}
        }
        CallbackProgression::Continue
    });
    report
}

/// True if a live node of `role` (`plant`, `controller`, …) is in the session.
pub fn role_alive(cfg: &Config, role: &str) -> bool {
    use iceoryx2::node::NodeView;
    let want = format!("hilo-{role}");
    let mut found = false;
    let _ = Node::<Svc>::list(cfg, |state| {
        if let NodeState::Alive(v) = &state {
            if v.details()
                .as_ref()
                .is_some_and(|d| d.name().as_str() == want)
            {
                found = true;
                return CallbackProgression::Stop;
            }
        }
        CallbackProgression::Continue
    });
    found
}

/// One process's membership in a session: its node and the service factories.
pub struct Session {
    pub name: String,
    pub cfg: Config,
    pub node: Node<Svc>,
    /// Subscriber room of `state`, `torque` and `telemetry` ([`loop_subscribers`]).
    pub loop_subscribers: usize,
}

impl Session {
    /// Join `session` as `role` (e.g. `plant`): clean up dead nodes, create the node.
    /// Signals are handled by hilo itself (see `signals`), not by iceoryx2.
    pub fn join(session: &str, role: &str) -> Result<Session> {
        set_log_level_from_env_or(LogLevel::Error);
        let cfg = session_config(session)?;
        let loop_subscribers = loop_subscribers()?;
        let cleaned = cleanup_dead_nodes(&cfg);
        if cleaned.dead_removed > 0 || cleaned.dead_failed > 0 {
            eprintln!(
                "{role}: session `{session}`: removed stale resources of {} dead node(s){}",
                cleaned.dead_removed,
                if cleaned.dead_failed > 0 {
                    format!(", {} could not be removed", cleaned.dead_failed)
                } else {
                    String::new()
                }
            );
        }
        let node_name = format!("hilo-{role}");
        let node = NodeBuilder::new()
            .name(&node_name.as_str().try_into().map_err(|e| WireError::Name {
                session: session.to_string(),
                what: "node name",
                value: node_name.clone(),
                reason: format!("{e:?}"),
            })?)
            .config(&cfg)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Svc>()
            .map_err(|source| WireError::Node {
                node: node_name.clone(),
                source,
            })?;
        Ok(Session {
            name: session.to_string(),
            cfg,
            loop_subscribers,
            node,
        })
    }

    fn pubsub<T>(&self, leaf: &str, history: usize) -> Result<PubSub<T>>
    where
        T: std::fmt::Debug + ZeroCopySend,
    {
        self.pubsub_sized(leaf, history, MAX_SUBSCRIBERS, MONITOR_BUFFER)
    }

    fn pubsub_sized<T>(
        &self,
        leaf: &str,
        history: usize,
        max_subscribers: usize,
        max_buffer: usize,
    ) -> Result<PubSub<T>>
    where
        T: std::fmt::Debug + ZeroCopySend,
    {
        let sizes = Sizes {
            history,
            max_subscribers,
            max_buffer,
        };
        // SAFETY: `type_name` only returns the name the derive pinned; it reads nothing.
        let what = (
            unsafe { <T as ZeroCopySend>::type_name() },
            std::mem::size_of::<T>(),
        );
        self.open_pubsub(leaf, sizes, what, |b| {
            sizes.apply(b.publish_subscribe::<T>()).open_or_create()
        })
    }

    /// Open or create `leaf` with `open` (which picks the payload and header types and
    /// applies `sizes`), waiting out creation races; `what` (type name, size) is what an
    /// incompatible-type error says this binary speaks.
    fn open_pubsub<F>(
        &self,
        leaf: &str,
        sizes: Sizes,
        what: (&'static str, usize),
        open: impl Fn(
            iceoryx2::service::builder::Builder<Svc>,
        ) -> std::result::Result<F, PublishSubscribeOpenOrCreateError>,
    ) -> Result<F> {
        let name = service_name(&self.name, leaf);
        let svc_name = self.svc_name(&name)?;
        let result =
            retry_creation_race(|| open(self.node.service_builder(&svc_name)), pubsub_retry);
        opened(result, name, what, sizes.max_subscribers)
    }

    fn svc_name(&self, name: &str) -> Result<ServiceName> {
        name.try_into().map_err(|e| WireError::Name {
            session: self.name.clone(),
            what: "service name",
            value: name.to_string(),
            reason: format!("{e:?}"),
        })
    }

    fn event(&self, leaf: &str) -> Result<EventSvc> {
        let name = service_name(&self.name, leaf);
        let svc_name = self.svc_name(&name)?;
        retry_creation_race(
            || {
                self.node
                    .service_builder(&svc_name)
                    .event()
                    .max_notifiers(8)
                    .max_listeners(8)
                    .max_nodes(MAX_NODES)
                    .open_or_create()
            },
            event_retry,
        )
        .map_err(|source| WireError::Event {
            service: name,
            source,
        })
    }

    /// Room for [`Session::loop_subscribers`] subscribers, like `torque` and `telemetry`.
    pub fn state(&self) -> Result<PubSub<StateMsg>> {
        self.pubsub_sized("state", 0, self.loop_subscribers, MONITOR_BUFFER)
    }
    pub fn torque(&self) -> Result<PubSub<TorqueMsg>> {
        self.pubsub_sized("torque", 0, self.loop_subscribers, MONITOR_BUFFER)
    }
    /// History 1: a restarted controller (`--resume`) and late monitors get the last Θ̂.
    /// A header and a slice sized to the robot ([`crate::telemetry`]): open publishers
    /// with [`telemetry_publisher`], send with [`send_telemetry`], read with
    /// [`receive_telemetry`].
    pub fn telemetry(&self) -> Result<TelemetrySvc> {
        let sizes = Sizes {
            history: 1,
            max_subscribers: self.loop_subscribers,
            max_buffer: TAP_TELEMETRY_BUFFER,
        };
        // SAFETY: `type_name` only returns the name the derive pinned; it reads nothing.
        let head = unsafe { <TelemetryHead as ZeroCopySend>::type_name() };
        let what = (head, std::mem::size_of::<TelemetryHead>());
        self.open_pubsub("telemetry", sizes, what, |b| {
            let b = b
                .publish_subscribe::<[f64]>()
                .user_header::<TelemetryHead>();
            sizes.apply(b).open_or_create()
        })
    }
    /// Latched: history 1, so a late joiner gets the plant's description.
    pub fn plant_info(&self) -> Result<PubSub<PlantInfoMsg>> {
        self.pubsub_sized("plant_info", 1, MAX_SUBSCRIBERS, LATCHED_BUFFER)
    }
    /// Latched (history 1), published by the plant: the last Θ̂ a controller sent,
    /// kept while controllers come and go (`controller --resume`).
    pub fn estimate(&self) -> Result<PubSub<TelemetryMsg>> {
        self.pubsub_sized("estimate", 1, MAX_SUBSCRIBERS, LATCHED_BUFFER)
    }
    /// Plant (tap thread) → monitors: the loop's state, torque and telemetry in batches
    /// of [`crate::messages::MONITOR_BATCH`], so the hot services keep one subscriber each however
    /// many monitors attach (docs/monitor.md, "Monitors and the loop").
    pub fn monitor_feed(&self) -> Result<PubSub<MonitorBatch>> {
        self.pubsub_sized("monitor", 0, MONITOR_FEED_SUBSCRIBERS, MONITOR_FEED_BUFFER)
    }
    pub fn stats(&self) -> Result<PubSub<StatsMsg>> {
        self.pubsub("stats", 0)
    }
    /// The controller's tunable parameters (`hilo/<session>/params`, request-response):
    /// the controller serves it (`create`: true opens or creates it), `hilo param`
    /// only opens it, so a session without a controller says so at once.
    pub fn params(&self, create: bool) -> Result<ParamSvc> {
        let name = service_name(&self.name, "params");
        let svc_name = self.svc_name(&name)?;
        let b = self
            .node
            .service_builder(&svc_name)
            .request_response::<ParamRequest, ParamResponse>()
            .max_servers(MAX_PUBLISHERS)
            .max_clients(MAX_PARAM_CLIENTS)
            .max_nodes(MAX_NODES)
            .max_active_requests_per_client(2)
            .max_response_buffer_size(2)
            .enable_safe_overflow_for_requests(true)
            .enable_safe_overflow_for_responses(true);
        let fail = |reason: String| WireError::Params {
            service: name.clone(),
            reason,
        };
        if create {
            b.open_or_create().map_err(|e| fail(format!("{e:?}")))
        } else {
            b.open().map_err(|e| match e {
                iceoryx2::service::builder::request_response::RequestResponseOpenError::DoesNotExist => {
                    WireError::NoController {
                        session: self.name.clone(),
                    }
                }
                e => fail(format!("{e:?}")),
            })
        }
    }
    /// Plant → controller wake-ups (used with `--wait event`).
    pub fn state_event(&self) -> Result<EventSvc> {
        self.event("state")
    }
    /// Controller → plant wake-ups (used with `--wait event` in lockstep).
    pub fn torque_event(&self) -> Result<EventSvc> {
        self.event("torque")
    }
}

/// The sizes of a pub-sub service. Every process opens with exactly these settings, so
/// open never asks for more than the creator configured.
#[derive(Clone, Copy)]
struct Sizes {
    history: usize,
    max_subscribers: usize,
    max_buffer: usize,
}

impl Sizes {
    fn apply<P, H>(self, b: PubSubBuilder<P, H>) -> PubSubBuilder<P, H>
    where
        P: std::fmt::Debug + IceoryxSend + ?Sized,
        H: std::fmt::Debug + ZeroCopySend,
    {
        b.max_publishers(MAX_PUBLISHERS)
            .max_subscribers(self.max_subscribers)
            .max_nodes(MAX_NODES)
            .history_size(self.history)
            .subscriber_max_buffer_size(self.max_buffer)
            .subscriber_max_borrowed_samples(2)
            .enable_safe_overflow(true)
    }
}

type PubSubBuilder<P, H> = iceoryx2::service::builder::publish_subscribe::Builder<P, H, Svc>;

/// An open-or-create's result as hilo's error: `what` (type name, size) is what this
/// binary speaks, `asked` the subscriber room it asked for.
fn opened<F>(
    result: std::result::Result<F, PublishSubscribeOpenOrCreateError>,
    name: String,
    (type_name, size): (&'static str, usize),
    asked: usize,
) -> Result<F> {
    match result {
        Ok(f) => Ok(f),
        Err(PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
            PublishSubscribeOpenError::IncompatibleTypes,
        )) => Err(WireError::IncompatibleType {
            service: name,
            type_name,
            size,
        }),
        Err(PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
            PublishSubscribeOpenError::DoesNotSupportRequestedAmountOfSubscribers,
        )) => Err(WireError::SubscriberRoom {
            service: name,
            asked,
        }),
        Err(source) => Err(WireError::PubSub {
            service: name,
            source,
        }),
    }
}

/// Create a publisher, naming the service on failure.
pub fn publisher<T: std::fmt::Debug + ZeroCopySend>(svc: &PubSub<T>, name: &str) -> Result<Pub<T>> {
    svc.publisher_builder()
        .max_loaned_samples(2)
        .create()
        .map_err(|source| WireError::Publisher {
            service: name.to_string(),
            source,
        })
}

/// What gives a full service more subscriber room: said for the loop's own services.
fn room_hint(service: &str) -> String {
    let leaf = service.rsplit('/').next().unwrap_or_default();
    if !matches!(leaf, "state" | "torque" | "telemetry") {
        return String::new();
    }
    format!(
        "; state, torque and telemetry have room for {LOOP_SUBSCRIBERS} by default, more if every process \
         of the session is started with {LOOP_SUBSCRIBERS_ENV}=N (monitors reading the plant's \
         tap, the default feed, take none)"
    )
}

/// Create a publisher of telemetry samples of at most `max_values` values (the
/// publisher's counts: `telemetry::values_len(n, n_theta, n_params)`; every sample of
/// one controller has the same), naming the service on failure.
pub fn telemetry_publisher(
    svc: &TelemetrySvc,
    name: &str,
    max_values: usize,
) -> Result<TelemetryPub> {
    svc.publisher_builder()
        .initial_max_slice_len(max_values.max(1))
        .max_loaned_samples(2)
        .create()
        .map_err(|source| WireError::Publisher {
            service: name.to_string(),
            source,
        })
}

/// Create a subscriber with the given queue depth, naming the service on failure.
pub fn subscriber<P, H>(
    svc: &publish_subscribe::PortFactory<Svc, P, H>,
    name: &str,
    buffer: usize,
) -> Result<Subscriber<Svc, P, H>>
where
    P: std::fmt::Debug + IceoryxSend + ?Sized,
    H: std::fmt::Debug + ZeroCopySend,
{
    svc.subscriber_builder()
        .buffer_size(buffer.clamp(1, svc.static_config().subscriber_max_buffer_size()))
        .create()
        .map_err(|source| match source {
            SubscriberCreateError::ExceedsMaxSupportedSubscribers => WireError::SubscribersFull {
                service: name.to_string(),
                max: svc.static_config().max_subscribers(),
                hint: room_hint(name),
            },
            source => WireError::Subscriber {
                service: name.to_string(),
                source,
            },
        })
}

/// Create a notifier on an event service, naming the service on failure.
pub fn notifier(svc: &EventSvc, name: &str) -> Result<Notif> {
    svc.notifier_builder()
        .create()
        .map_err(|source| WireError::Notifier {
            service: name.to_string(),
            source,
        })
}

/// Create a listener on an event service, naming the service on failure.
pub fn listener(svc: &EventSvc, name: &str) -> Result<Listen> {
    svc.listener_builder()
        .create()
        .map_err(|source| WireError::Listener {
            service: name.to_string(),
            source,
        })
}

/// How long a role waits out another process creating the same service before it
/// reports the error: processes start together and open-or-create the same services,
/// and on a loaded machine the creator may be preempted (or stopped) halfway.
const CREATION_RACE_NS: u64 = 2_000_000_000;

/// What an open-or-create error calls for.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Retry {
    /// Another process is creating or removing the service right now: wait it out.
    Race,
    /// Anything else that may pass: two more tries, 20 ms apart.
    Brief,
    /// It will not pass (a different message type): report it at once.
    Never,
}

/// `attempt` until it succeeds or `kind` says stop: a [`Retry::Race`] is waited out
/// for up to [`CREATION_RACE_NS`], a [`Retry::Brief`] error gets three attempts in all.
fn retry_creation_race<F, E>(
    mut attempt: impl FnMut() -> std::result::Result<F, E>,
    kind: fn(&E) -> Retry,
) -> std::result::Result<F, E> {
    let until = crate::now_ns() + CREATION_RACE_NS;
    let mut attempts = 0;
    loop {
        attempts += 1;
        match attempt() {
            Err(e)
                if match kind(&e) {
                    Retry::Race => attempts < 3 || crate::now_ns() < until,
                    Retry::Brief => attempts < 3,
                    Retry::Never => false,
                } =>
            {
                std::thread::sleep(Duration::from_millis(20));
            }
            r => return r,
        }
    }
}

fn pubsub_retry(e: &PublishSubscribeOpenOrCreateError) -> Retry {
    use PublishSubscribeCreateError as C;
    use PublishSubscribeOpenError as O;
    use PublishSubscribeOpenOrCreateError as E;
    match e {
        E::SystemInFlux
        | E::PublishSubscribeOpenError(
            O::HangsInCreation | O::DoesNotExist | O::IsMarkedForDestruction,
        )
        | E::PublishSubscribeCreateError(C::IsBeingCreatedByAnotherInstance | C::AlreadyExists) => {
            Retry::Race
        }
        E::PublishSubscribeOpenError(O::IncompatibleTypes) => Retry::Never,
        _ => Retry::Brief,
    }
}

fn event_retry(e: &EventOpenOrCreateError) -> Retry {
    use EventCreateError as C;
    use EventOpenError as O;
    use EventOpenOrCreateError as E;
    match e {
        E::SystemInFlux
        | E::EventOpenError(O::HangsInCreation | O::DoesNotExist | O::IsMarkedForDestruction)
        | E::EventCreateError(C::IsBeingCreatedByAnotherInstance | C::AlreadyExists) => Retry::Race,
        _ => Retry::Brief,
    }
}

/// Publish `msg`'s valid part (header and n entries, [`ValidPart`]) written straight
/// into the loaned sample; returns how many subscribers received it. The hot path's
/// send: a 4-joint state moves the cache lines it uses, not the 16-joint padding.
#[inline]
pub fn send_valid<T>(p: &Pub<T>, msg: &T) -> Result<usize>
where
    T: std::fmt::Debug + ZeroCopySend + ValidPart,
{
    let mut sample = p
        .loan_uninit()
        .map_err(|e| WireError::Send { source: e.into() })?;
    // SAFETY: the loaned payload is valid for writes of T and lies in iceoryx2's
    // shared memory, which is zero-filled when the service is created and only ever
    // holds written samples, so every byte is initialised; `write_valid` writes the
    // header and n entries, and the entries past n (never read: accessors stop at n)
    // keep an earlier sample's values.
    let sample = unsafe {
        T::write_valid(sample.payload_mut().as_mut_ptr(), msg);
        sample.assume_init()
    };
    sample.send().map_err(|source| WireError::Send { source })
}

/// Publish `msg` packed into a header and a slice of its own length (the valid parts
/// only); returns how many subscribers received it. Fails if `msg` needs more values
/// than the publisher was opened for.
#[inline]
pub fn send_telemetry(p: &TelemetryPub, msg: &TelemetryMsg) -> Result<usize> {
    let mut sample = p
        .loan_slice_uninit(msg.packed_len())
        .map_err(|e| WireError::Send { source: e.into() })?;
    *sample.user_header_mut() = msg.head();
    // Loaned with `msg.packed_len()` values, which is the one length `pack_values`
    // accepts, so it writes every entry. A debug assertion, not an error path: an
    // error branch here cost the spinning lockstep round trip ~4 % at p50 (measured).
    let written = msg.pack_values(sample.payload_mut());
    debug_assert!(written, "loaned with msg.packed_len()");
    // SAFETY: the header was written above and every entry of the slice by
    // `pack_values` (its length is the one loaned).
    let sample = unsafe { sample.assume_init() };
    sample.send().map_err(|source| WireError::Send { source })
}

/// Take the next telemetry sample into `out` (its valid parts, [`telemetry::unpack`]):
/// `Ok(true)` if one was there, `Ok(false)` if the queue is empty. A sample whose
/// counts do not hold together is taken off the queue and refused.
#[inline]
pub fn receive_telemetry(s: &TelemetrySub, out: &mut TelemetryMsg) -> Result<bool> {
    let Some(sample) = s.receive().map_err(|source| WireError::Receive {
        service: "telemetry",
        source,
    })?
    else {
        return Ok(false);
    };
    telemetry::unpack(sample.user_header(), sample.payload(), out).map_err(|source| {
        WireError::Message {
            service: "telemetry",
            source,
        }
    })?;
    Ok(true)
}

/// Telemetry samples [`next_telemetry`] skipped because their counts did not hold
/// together: how many, and why the first was refused.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub struct Refused {
    pub count: u64,
    pub first: Option<crate::messages::MsgError>,
}

/// The next telemetry sample that holds together into `out`, as [`receive_telemetry`]:
/// `Ok(true)` if there was one, `Ok(false)` once the queue is empty. Samples whose
/// counts do not hold together are taken off the queue and counted in `refused`; an
/// observer (the tap, a monitor, replay, a gateway) goes on with the next one.
#[inline]
pub fn next_telemetry(
    s: &TelemetrySub,
    out: &mut TelemetryMsg,
    refused: &mut Refused,
) -> Result<bool> {
    loop {
        match receive_telemetry(s, out) {
            Err(WireError::Message { source, .. }) => {
                refused.count += 1;
                refused.first.get_or_insert(source);
            }
            r => return r,
        }
    }
}

/// Publish a copy of `msg`; returns how many subscribers received it.
#[inline]
pub fn send<T: std::fmt::Debug + ZeroCopySend + Copy>(p: &Pub<T>, msg: T) -> Result<usize> {
    p.send_copy(msg)
        .map_err(|source| WireError::Send { source })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `retry_creation_race` with errors `errs` (then success): the result and attempts.
    fn attempts_for(errs: &[Retry]) -> (std::result::Result<(), Retry>, usize) {
        let mut n = 0;
        let r = retry_creation_race(
            || {
                n += 1;
                match errs.get(n - 1) {
                    Some(&e) => Err(e),
                    None => Ok(()),
                }
            },
            |e: &Retry| *e,
        );
        (r, n)
    }

    #[test]
    fn a_creation_race_is_waited_out_other_errors_get_three_tries_a_type_clash_one() {
        // Six racing attempts (100 ms) are waited out: under the 2 s bound.
        assert_eq!(attempts_for(&[Retry::Race; 6]), (Ok(()), 7));
        assert_eq!(attempts_for(&[Retry::Brief; 2]), (Ok(()), 3));
        assert_eq!(attempts_for(&[Retry::Brief; 3]), (Err(Retry::Brief), 3));
        assert_eq!(attempts_for(&[Retry::Never]), (Err(Retry::Never), 1));
        let t = std::time::Instant::now();
        let (r, n) = attempts_for(&[Retry::Race; 1000]);
        assert_eq!(r, Err(Retry::Race));
        assert!(n < 1000 && t.elapsed() >= Duration::from_nanos(CREATION_RACE_NS));
    }

    #[test]
    fn session_names_are_validated() {
        assert!(validate_session_name("default").is_ok());
        assert!(validate_session_name("ci-42_a").is_ok());
        for bad in ["", "a/b", "sp ace", "dots.no", &"x".repeat(33), "ümlaut"] {
            let e = validate_session_name(bad).unwrap_err();
            assert!(matches!(e, WireError::SessionName { .. }), "{bad}: {e}");
            assert!(e.is_usage());
            assert!(e.to_string().contains("invalid session name"), "{bad}: {e}");
        }
    }

    #[test]
    fn the_loop_subscriber_room_takes_1_to_64_and_names_the_variable_otherwise() {
        assert_eq!(parse_loop_subscribers("1").unwrap(), 1);
        assert_eq!(parse_loop_subscribers(" 24 ").unwrap(), 24);
        assert_eq!(parse_loop_subscribers("64").unwrap(), MAX_LOOP_SUBSCRIBERS);
        for bad in ["0", "65", "-3", "8.5", "", "many"] {
            let e = parse_loop_subscribers(bad).unwrap_err();
            assert!(
                matches!(e, WireError::Env { .. }) && e.is_usage(),
                "{bad}: {e}"
            );
            assert!(
                e.to_string().contains("HILO_LOOP_SUBSCRIBERS=`"),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn a_full_loop_service_says_how_to_get_more_room_other_services_do_not() {
        assert!(room_hint("hilo/s/state").contains(LOOP_SUBSCRIBERS_ENV));
        assert!(room_hint("hilo/s/telemetry").contains(LOOP_SUBSCRIBERS_ENV));
        assert_eq!(room_hint("hilo/s/monitor"), "");
        assert_eq!(room_hint("hilo/s/plant_info"), "");
    }

    #[test]
    fn each_session_has_its_own_prefix() {
        let a = session_config("alpha").unwrap();
        let b = session_config("beta").unwrap();
        assert_ne!(a.global.prefix, b.global.prefix);
        assert_eq!(service_name("alpha", "state"), "hilo/alpha/state");
    }
}
