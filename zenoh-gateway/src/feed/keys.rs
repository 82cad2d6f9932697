//! The Zenoh key expressions of a session's feed, all under `hilo/<session>/feed/`.
//!
//! The session's name is part of the key so one Zenoh network can carry several
//! sessions' feeds apart; a mirror takes whichever session its bridge serves
//! (`hilo/*/feed/…`), since a link reaches exactly the bridge it names.

/// Monitor batches (the plant's tap).
pub const MONITOR: &str = "monitor";
pub const STATS: &str = "stats";
/// The latched samples, also answered by the bridge's queryable for late joiners.
pub const LATCHED: &str = "latched";
pub const PLANT_INFO: &str = "plant_info";
pub const ESTIMATE: &str = "estimate";
/// A bridge's liveliness token: a mirror learns from its deletion that the bridge
/// died or the link broke.
pub const ALIVE: &str = "alive";
/// Answered by a bridge as soon as it serves: a mirror knows its route is up.
pub const HELLO: &str = "hello";

/// `hilo/<session>/feed/<leaf>`; `session` may be `*` (any).
pub fn key(session: &str, leaf: &str) -> String {
    format!("hilo/{session}/feed/{leaf}")
}

/// `hilo/<session>/feed/latched/<leaf>`.
pub fn latched(session: &str, leaf: &str) -> String {
    key(session, &format!("{LATCHED}/{leaf}"))
}

/// The last segment of a key: what a sample received on a wildcard is.
pub fn leaf(key: &str) -> &str {
    key.rsplit('/').next().unwrap_or(key)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_name_the_session_and_the_leaf() {
        assert_eq!(key("lab", MONITOR), "hilo/lab/feed/monitor");
        assert_eq!(latched("*", "*"), "hilo/*/feed/latched/*");
        assert_eq!(leaf(&latched("lab", PLANT_INFO)), PLANT_INFO);
    }
}
