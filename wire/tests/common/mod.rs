//! Helpers shared by hilo-wire's integration tests.

use hilo_wire::now_ns;

/// Remove what a finished session left in /dev/shm: once the ports and the session
/// are dropped both nodes are gone, but iceoryx2 keeps the session's 16-byte
/// management file, which nothing else of a test removes.
pub fn remove_session_files(session: &str) {
    hilo_wire::session::remove_session_files(session)
}

/// A session name of its own for each test run.
pub fn session_name(tag: &str) -> String {
    format!("t-{tag}-{}-{}", std::process::id(), now_ns() % 100_000)
}
