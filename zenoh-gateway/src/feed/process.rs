//! The process side of a feed: telling a parent it is ready, and dying with it.

use std::path::Path;

use super::error::FeedError;

/// Create the ready file, if asked for (the caller waits for it before it goes on).
pub fn ready(path: Option<&Path>) -> Result<(), FeedError> {
    if let Some(p) = path {
        std::fs::write(p, b"ready\n").map_err(|source| FeedError::ReadyFile {
            path: p.to_path_buf(),
            source,
        })?;
    }
    Ok(())
}

/// Ask the kernel for SIGTERM when the parent dies, and report whether the parent is
/// still `parent` (it may have died before the request took effect).
pub fn die_with_parent(parent: u32) -> bool {
    // SAFETY: prctl(PR_SET_PDEATHSIG) has no memory-safety preconditions.
    unsafe { libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) };
    parent_alive(parent)
}

/// True while our parent is the process `parent` (a re-parented orphan has another).
pub fn parent_alive(parent: u32) -> bool {
    // SAFETY: getppid has no preconditions.
    unsafe { libc::getppid() as u32 == parent }
}
