//! The remote role's presence on the local session. A controller looks for a live
//! `hilo-plant` node when states stop (and a headless monitor does too): across a
//! gateway the plant is no local node, so the gateway holds a node of that name while
//! the remote side's gateway is on the link (its Zenoh liveliness token), and drops it
//! when the token goes — a dead plant, a dead gateway or a cut link all look like a
//! dead peer, as they would locally.

use std::collections::BTreeSet;
use std::time::Duration;

use hilo_wire::session::Session;
use shared::signals;
use zenoh::sample::SampleKind;
use zenoh::Wait;

use super::keys;
use super::role::Role;
use super::GatewayError;

fn zerr(what: &str) -> impl Fn(zenoh::Error) -> GatewayError + '_ {
    move |e| GatewayError::Zenoh {
        what: what.to_string(),
        reason: e.to_string(),
    }
}

/// Declare this gateway's token and mirror the remote side's until asked to stop.
pub fn run(
    role: Role,
    session: &str,
    link: &str,
    z: &zenoh::Session,
    who: &str,
) -> Result<(), GatewayError> {
    let zid = z.zid().to_string();
    let _token = z
        .liveliness()
        .declare_token(keys::alive_key(link, role, &zid))
        .wait()
        .map_err(zerr("liveliness token"))?;
    let remote = role.remote();
    let sub = z
        .liveliness()
        .declare_subscriber(keys::alive_keys(link, remote))
        .history(true)
        .wait()
        .map_err(zerr("liveliness subscriber"))?;
    let mut peers = BTreeSet::new();
    let mut node: Option<Session> = None;
    while !signals::stop_requested() {
        let Some(s) = sub
            .recv_timeout(Duration::from_millis(50))
            .map_err(zerr("liveliness"))?
        else {
            continue;
        };
        let key = s.key_expr().as_str().to_string();
        match s.kind() {
            SampleKind::Put => peers.insert(key),
            SampleKind::Delete => peers.remove(&key),
        };
        match (peers.is_empty(), node.is_some()) {
            (false, false) => {
                node = Some(
                    Session::join(session, remote.as_str())
                        .map_err(|e| GatewayError::Wire(e.to_string()))?,
                );
                shared::say!("{who}: link up, the {} side is there", remote.as_str());
            }
            (true, true) => {
                node = None;
                shared::say!("{who}: link down, the {} side is gone", remote.as_str());
            }
            _ => {}
        }
    }
    Ok(())
}
