//! Helpers shared by hilo-wire's integration tests.

use hilo_wire::now_ns;

/// A session name of its own for each test run.
pub fn session_name(tag: &str) -> String {
    format!("t-{tag}-{}-{}", std::process::id(), now_ns() % 100_000)
}

/// Remove what a finished session left in /dev/shm: once the ports and the session
/// are dropped both nodes are gone, but iceoryx2 keeps the session's 16-byte
/// management file, which nothing else of a test removes.
pub fn remove_session_files(name: &str) {
    let prefix = format!("hilo_{name}_");
    for e in std::fs::read_dir("/dev/shm")
        .into_iter()
        .flatten()
        .flatten()
    {
        if e.file_name().to_string_lossy().starts_with(&prefix) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}
