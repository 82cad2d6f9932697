//! Zenoh key expressions of one link. Each direction has its own prefix, so a gateway
//! subscribes to what the other side sends and never to its own puts:
//! `hilo/loop/<link>/p2c/<leaf>` (plant side → controller side) and
//! `hilo/loop/<link>/c2p/<leaf>`; `hilo/loop/<link>/alive/<role>/<zid>` are the
//! gateways' liveliness tokens.

use super::role::Role;

/// The Zenoh key of `leaf` sent by the gateway standing beside `from`.
pub fn data_key(link: &str, from: Role, leaf: &str) -> String {
    format!("hilo/loop/{link}/{}/{leaf}", direction(from))
}

/// Everything the gateway beside `from` sends (a subscription's key expression).
pub fn data_keys_from(link: &str, from: Role) -> String {
    format!("hilo/loop/{link}/{}/*", direction(from))
}

/// The last chunk of a data key (`state`, `torque`, …).
pub fn leaf(key: &str) -> &str {
    key.rsplit('/').next().unwrap_or(key)
}

/// The liveliness token of one gateway (`zid`: its Zenoh id, unique per process).
pub fn alive_key(link: &str, role: Role, zid: &str) -> String {
    format!("hilo/loop/{link}/alive/{}/{zid}", role.as_str())
}

/// Every liveliness token of `role`'s gateways on the link.
pub fn alive_keys(link: &str, role: Role) -> String {
    format!("hilo/loop/{link}/alive/{}/*", role.as_str())
}

fn direction(from: Role) -> &'static str {
    match from {
        Role::Plant => "p2c",
        Role::Controller => "c2p",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_two_directions_never_share_a_key() {
        let p = data_key("l", Role::Plant, "state");
        assert_eq!(p, "hilo/loop/l/p2c/state");
        assert_eq!(leaf(&p), "state");
        assert!(!data_keys_from("l", Role::Controller).starts_with("hilo/loop/l/p2c"));
        assert_eq!(alive_keys("l", Role::Plant), "hilo/loop/l/alive/plant/*");
    }
}
