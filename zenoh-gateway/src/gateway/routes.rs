//! What crosses the link, by side. Plant side → controller side: `state` (the hot
//! path, woken by the `state` event), the latched `plant_info` and `estimate`, the
//! plant's `stats`. Controller side → plant side: `torque` (woken by the `torque`
//! event), `telemetry` (the plant's tap latches Θ̂ from it and feeds the monitors) and
//! the controller's `stats`. `params` (request-response) stays local: `hilo param`
//! runs on the controller's machine.

use hilo_wire::messages::{role as wire_role, StatsMsg};
use hilo_wire::session::{self, Listen, Session};
use hilo_wire::telemetry::MAX_TELEMETRY_VALUES;

use super::inbound::{self, Inbound};
use super::keys;
use super::outbound::{self, Outbound};
use super::role::Role;
use super::GatewayError;

fn ipc(e: hilo_wire::WireError) -> GatewayError {
    GatewayError::Wire(e.to_string())
}

/// For the `chan!` of a channel that wakes nobody.
fn no_event() -> Option<hilo_wire::WireResult<session::EventSvc>> {
    None
}

fn own_stats_plant(s: &StatsMsg) -> bool {
    s.role == wire_role::PLANT
}
fn own_stats_controller(s: &StatsMsg) -> bool {
    s.role == wire_role::CONTROLLER
}

/// The local side's outbound channels (the hot one first) and the event that says the
/// hot one has a sample.
pub fn outbound(
    role: Role,
    sess: &Session,
    z: &zenoh::Session,
    link: &str,
) -> Result<(Listen, Vec<Box<dyn Outbound>>), GatewayError> {
    let n = |leaf: &str| session::service_name(&sess.name, leaf);
    let zp = |leaf: &str, hot: bool| outbound::publisher(z, keys::data_key(link, role, leaf), hot);
    macro_rules! chan {
        ($leaf:literal, $svc:expr, $buf:expr, $hot:expr, $keep:expr, $latched:expr) => {
            Box::new(outbound::Channel {
                leaf: $leaf,
                sub: session::subscriber(&$svc.map_err(ipc)?, &n($leaf), $buf).map_err(ipc)?,
                zpub: zp($leaf, $hot)?,
                keep: $keep,
                latched: $latched.then(|| (Vec::new(), 0)),
            }) as Box<dyn Outbound>
        };
    }
    Ok(match role {
        Role::Plant => (
            session::listener(&sess.state_event().map_err(ipc)?, &n("state")).map_err(ipc)?,
            vec![
                chan!("state", sess.state(), 16, true, |_| true, false),
                chan!("plant_info", sess.plant_info(), 1, false, |_| true, true),
                chan!("estimate", sess.estimate(), 1, false, |_| true, true),
                chan!("stats", sess.stats(), 16, false, own_stats_plant, false),
            ],
        ),
        Role::Controller => (
            session::listener(&sess.torque_event().map_err(ipc)?, &n("torque")).map_err(ipc)?,
            vec![
                chan!("torque", sess.torque(), 16, true, |_| true, false),
                chan!("telemetry", sess.telemetry(), 256, false, |_| true, false),
                chan!(
                    "stats",
                    sess.stats(),
                    16,
                    false,
                    own_stats_controller,
                    false
                ),
            ],
        ),
    })
}

/// The local side's inbound channels: what the remote side's outbound ones put.
pub fn inbound(
    role: Role,
    sess: &Session,
    who: &'static str,
) -> Result<Vec<Box<dyn Inbound>>, GatewayError> {
    let n = |leaf: &str| session::service_name(&sess.name, leaf);
    macro_rules! chan {
        ($leaf:literal, $svc:expr, $event:expr, $latched:expr) => {
            chan!($leaf, $svc, $event, $latched, |svc, name| {
                session::publisher(svc, name)
            })
        };
        // `$open`: how to open the local publisher (telemetry's is sized).
        ($leaf:literal, $svc:expr, $event:expr, $latched:expr, $open:expr) => {
            Box::new(inbound::Channel {
                leaf: $leaf,
                publ: ($open)(&$svc.map_err(ipc)?, &n($leaf)).map_err(ipc)?,
                notify: match $event {
                    Some(ev) => Some(session::notifier(&ev.map_err(ipc)?, &n($leaf)).map_err(ipc)?),
                    None => None,
                },
                latched: $latched.then(Vec::new),
                refused: 0,
                logged: false,
                who,
            }) as Box<dyn Inbound>
        };
    }
    Ok(match role {
        Role::Plant => vec![
            chan!("torque", sess.torque(), Some(sess.torque_event()), false),
            // Remote telemetry may be of any size up to the message's capacities.
            chan!(
                "telemetry",
                sess.telemetry(),
                no_event(),
                false,
                |svc, name| { session::telemetry_publisher(svc, name, MAX_TELEMETRY_VALUES) }
            ),
            chan!("stats", sess.stats(), no_event(), false),
        ],
        Role::Controller => vec![
            chan!("state", sess.state(), Some(sess.state_event()), false),
            chan!("plant_info", sess.plant_info(), no_event(), true),
            chan!("estimate", sess.estimate(), no_event(), true),
            chan!("stats", sess.stats(), no_event(), false),
        ],
    })
}
