//! `hilo clean`: list a session's iceoryx2 nodes and remove the resources of dead ones
//! (every role also does this for its own session at start-up). `--all` does it for
//! every hilo session found in /dev/shm, and removes the per-session management file
//! of sessions with no live process left.

use std::collections::BTreeSet;

use hilo_wire::session::{session_config, validate_session_name, Svc};
use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::prelude::*;
use shared::error::{HiloError, Result};

#[cfg(test)]
mod tests {
    #[test]
    fn session_names_are_recovered_from_shm_file_names() {
        let f = "hilo_my_sess-1_9204dd183d1c4d8e1ff592a30766ffa6765aa8b5_node.0_10_0.global_mgmt";
        assert_eq!(super::session_of_file(f).as_deref(), Some("my_sess-1"));
        assert_eq!(
            super::session_of_file("iox2_x_9204dd183d1c4d8e1ff592a30766ffa6765aa8b5_y"),
            None
        );
        assert_eq!(super::session_of_file("hilo_nohash_here"), None);
    }
}

#[derive(clap::Args, Debug, Clone)]
pub struct CleanArgs {
    /// Session to clean.
    #[arg(long, default_value = "default")]
    pub session: String,
    /// Clean every hilo session found on this machine.
    #[arg(long)]
    pub all: bool,
}

/// Sessions that have files in /dev/shm (`hilo_<session>_…`).
pub fn sessions_on_machine() -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    if let Ok(rd) = std::fs::read_dir("/dev/shm") {
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if let Some(session) = session_of_file(&name) {
                out.insert(session);
            }
        }
    }
    out
}

/// `hilo_<session>_<40 hex digits>_…` → `<session>` (session names may contain `_`).
fn session_of_file(name: &str) -> Option<String> {
    let rest = name.strip_prefix("hilo_")?;
    let parts: Vec<&str> = rest.split('_').collect();
    let hash = parts
        .iter()
        .position(|p| p.len() == 40 && p.bytes().all(|b| b.is_ascii_hexdigit()))?;
    let session = parts[..hash].join("_");
    validate_session_name(&session).ok().map(|_| session)
}

/// Clean one session; returns (alive, removed, failed).
fn clean_session(session: &str, verbose: bool) -> Result<(usize, usize, usize)> {
    let cfg = session_config(session)?;
    let (mut alive, mut removed, mut failed) = (0, 0, 0);
    let _ = Node::<Svc>::list(&cfg, |state| {
        match state {
            NodeState::Alive(v) => {
                alive += 1;
                if verbose {
                    let (name, pid) = v
                        .details()
                        .as_ref()
                        .map(|d| (d.name().to_string(), d.process_id().value()))
                        .unwrap_or_default();
                    println!("  alive  {name:<18} pid {pid}");
                }
            }
            NodeState::Dead(v) => {
                let name = v
                    .details()
                    .as_ref()
                    .map(|d| d.name().to_string())
                    .unwrap_or_default();
                match v.try_remove_stale_resources() {
                    Ok(()) => {
                        removed += 1;
                        if verbose {
                            println!("  dead   {name:<18} removed");
                        }
                    }
                    Err(e) => {
                        failed += 1;
                        println!("  dead   {name:<18} could not be removed: {e:?}");
                    }
                }
            }
            NodeState::Inaccessible(id) => println!("  inaccessible node {id:?} (no permission)"),
            NodeState::Undefined(id) => println!("  undefined node {id:?} (inconsistent files)"),
        }
        CallbackProgression::Continue
    });
    if alive == 0 {
        // Nobody left: the per-prefix management file iceoryx2 keeps can go too.
        for p in hilo_wire::session::session_files(session) {
            if p.to_string_lossy().ends_with("global_mgmt") {
                let _ = std::fs::remove_file(p);
            }
        }
    }
    Ok((alive, removed, failed))
}

pub fn run(args: &CleanArgs) -> i32 {
    let sessions: Vec<String> = if args.all {
        sessions_on_machine().into_iter().collect()
    } else {
        if let Err(e) = validate_session_name(&args.session) {
            shared::say!("hilo: error: {e}");
            return e.exit_code();
        }
        vec![args.session.clone()]
    };
    if sessions.is_empty() {
        println!("hilo clean: no hilo sessions on this machine");
        return 0;
    }
    let mut code = 0;
    for s in &sessions {
        println!("session `{s}`:");
        match clean_session(s, true) {
            Ok((alive, removed, failed)) => {
                println!(
                    "  {alive} alive, {removed} dead node(s) removed{}",
                    if failed > 0 {
                        format!(", {failed} failed")
                    } else {
                        String::new()
                    }
                );
                if failed > 0 {
                    code = 1;
                }
            }
            Err(e) => {
                shared::say!("hilo: error: {}", HiloError::Usage(e.to_string()));
                code = e.exit_code();
            }
        }
    }
    code
}
