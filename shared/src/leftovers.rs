//! What a finished session leaves on the machine, and its removal. iceoryx2 removes
//! its nodes' and services' files when they are dropped, but keeps one small
//! management file per prefix (`/dev/shm/hilo_<session>_…global_mgmt`) for the next
//! process of that prefix. A session's last process removes it, so a run that ends
//! cleanly leaves nothing behind.

pub use hilo_wire::session::session_files;
use hilo_wire::session::{cleanup_dead_nodes, session_config};

/// Remove the session's management file if no live process of the session is left
/// (dead ones are cleaned first). Returns true if the session is now gone from
/// /dev/shm. Safe to call from every process at exit: the last one wins.
pub fn remove_if_unused(session: &str) -> bool {
    let Ok(cfg) = session_config(session) else {
        return false;
    };
    if cleanup_dead_nodes(&cfg).alive > 0 {
        return false;
    }
    for p in session_files(session) {
        if p.to_string_lossy().ends_with("global_mgmt") {
            let _ = std::fs::remove_file(p);
        }
    }
    session_files(session).is_empty()
}

/// The session of a run's Ψ = 0 comparison run (`[run] compare_without_subtask`):
/// `<session>-nosub`, the session cut so that the name keeps to 32 characters. The
/// launcher, `hilo test` and the tests clean it up under this one name.
pub fn comparison_session(session: &str) -> String {
    let mut end = session.len().min(26);
    while !session.is_char_boundary(end) {
        end -= 1;
    }
    format!("{}-nosub", &session[..end])
}

/// The `--session` a role was started with (`--session=S` or `--session S`), or the
/// default session when the arguments name none.
pub fn session_in_args<S: AsRef<str>>(args: &[S]) -> String {
    let mut it = args.iter().map(AsRef::as_ref);
    while let Some(a) = it.next() {
        if let Some(s) = a.strip_prefix("--session=") {
            return s.to_string();
        }
        if a == "--session" {
            if let Some(s) = it.next() {
                return s.to_string();
            }
        }
    }
    "default".to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_comparison_session_is_a_valid_name() {
        assert_eq!(comparison_session("lab"), "lab-nosub");
        let long = "a".repeat(32);
        let c = comparison_session(&long);
        assert_eq!(c, format!("{}-nosub", "a".repeat(26)));
        assert!(hilo_wire::session::validate_session_name(&c).is_ok());
    }

    #[test]
    fn the_session_is_read_from_either_spelling() {
        assert_eq!(session_in_args(&["--lockstep", "--session=lab"]), "lab");
        assert_eq!(session_in_args(&["--session", "lab2", "x.toml"]), "lab2");
        assert_eq!(session_in_args(&["x.toml"]), "default");
    }

    #[test]
    fn an_unused_session_is_removed_and_a_bad_name_is_left_alone() {
        let session = format!("t-leftovers-{}", std::process::id());
        let prefix = hilo_wire::session::file_prefix(&session);
        let f = std::path::PathBuf::from("/dev/shm").join(format!("{prefix}0123_iox2.global_mgmt"));
        std::fs::write(&f, [0u8; 16]).unwrap();
        assert!(remove_if_unused(&session));
        assert!(!f.exists());
        assert!(!remove_if_unused("not a session name"));
    }
}
