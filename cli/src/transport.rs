//! `--transport zenoh`: a plant or a controller on one machine, its peer on another.
//! The role keeps speaking iceoryx2 locally and starts the `hilo-zenoh loop` gateway
//! beside it as a child (found next to the running binary), which carries the loop's
//! messages over Zenoh and dies with the role.

use std::path::{Path, PathBuf};
use std::time::Duration;

use clap::{Args, ValueEnum};
use shared::error::{HiloError, Result};

use crate::supervise::{Proc, Spec};

/// How a role reaches its peer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Default)]
pub enum Transport {
    /// Shared memory on this machine (the peer is in the same --session).
    #[default]
    Iceoryx2,
    /// Zenoh (TCP) to a peer on another machine, through a gateway process.
    Zenoh,
}

#[derive(Args, Clone, Debug, Default)]
pub struct TransportArgs {
    /// How to reach the peer: `iceoryx2` (this machine) or `zenoh` (another machine).
    #[arg(long, value_enum, default_value_t = Transport::Iceoryx2)]
    pub transport: Transport,
    /// --transport zenoh: accept the peer's gateway on this endpoint (tcp/IP:PORT).
    #[arg(long, value_name = "ENDPOINT", conflicts_with = "connect")]
    pub listen: Option<String>,
    /// --transport zenoh: connect to the peer's gateway at this endpoint (tcp/IP:PORT).
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Option<String>,
    /// --transport zenoh: the loop's name on Zenoh, the same on both machines
    /// (default: --session).
    #[arg(long, value_name = "NAME")]
    pub link: Option<String>,
}

/// The gateway while it runs: stopped (SIGTERM, then SIGKILL) when dropped.
pub struct Gateway {
    proc: Option<Proc>,
}

impl Drop for Gateway {
    fn drop(&mut self) {
        if let Some(p) = self.proc.take() {
            crate::supervise::stop_all(&mut [p], Duration::from_secs(2));
        }
    }
}

impl TransportArgs {
    /// The gateway's arguments, or why the flags do not go together.
    pub fn gateway_args(&self, role: &str, session: &str) -> Result<Option<Vec<String>>> {
        let side = match (self.transport, &self.listen, &self.connect) {
            (Transport::Iceoryx2, None, None) => return Ok(None),
            (Transport::Iceoryx2, _, _) => {
                return Err(HiloError::Usage(
                    "--listen/--connect: only with --transport zenoh".into(),
                ))
            }
            (Transport::Zenoh, Some(e), None) => ("--listen", e),
            (Transport::Zenoh, None, Some(e)) => ("--connect", e),
            (Transport::Zenoh, _, _) => {
                return Err(HiloError::Usage(
                    "--transport zenoh: give --listen ENDPOINT or --connect ENDPOINT".into(),
                ))
            }
        };
        let mut a = vec![
            "loop".to_string(),
            format!("--role={role}"),
            format!("--session={session}"),
            format!("{}={}", side.0, side.1),
            format!("--parent={}", std::process::id()),
        ];
        if let Some(l) = &self.link {
            a.push(format!("--link={l}"));
        }
        Ok(Some(a))
    }

    /// Start the gateway if `--transport zenoh` (nothing to do otherwise).
    pub fn start_gateway(&self, role: &str, session: &str) -> Result<Gateway> {
        let Some(args) = self.gateway_args(role, session)? else {
            return Ok(Gateway { proc: None });
        };
        let exe = zenoh_exe("--transport zenoh")?;
        let mut spec = Spec::new(format!("{role}'s zenoh gateway"), &exe, args);
        // Same process group as the role: a test or a launcher stopping the role's
        // group stops its gateway too.
        spec.own_group = false;
        Ok(Gateway {
            proc: Some(Proc::start(&spec)?),
        })
    }

    /// The same flags again (the launcher forwards them to a role).
    pub fn to_args(&self) -> Vec<String> {
        let mut a = Vec::new();
        if self.transport == Transport::Zenoh {
            a.push("--transport=zenoh".into());
        }
        for (flag, v) in [
            ("--listen", &self.listen),
            ("--connect", &self.connect),
            ("--link", &self.link),
        ] {
            if let Some(v) = v {
                a.push(format!("{flag}={v}"));
            }
        }
        a
    }
}

/// `hilo-zenoh` beside `exe` (`target/release/`, an install's `bin/`; a test binary
/// lives in `target/<profile>/deps/`, so one level up too). Zenoh is kept out of `hilo`'s
/// own build, so every use of it runs this binary.
pub fn zenoh_exe_beside(exe: &Path) -> Option<PathBuf> {
    let dir = exe.parent().unwrap_or(Path::new("."));
    [dir, dir.parent().unwrap_or(dir)]
        .into_iter()
        .map(|d| d.join("hilo-zenoh"))
        .find(|p| p.is_file())
}

/// `hilo-zenoh` beside the running binary, or a one-line error for `what` (the flag or
/// command that needs it) saying how to build it.
pub fn zenoh_exe(what: &str) -> Result<PathBuf> {
    let here = std::env::current_exe()
        .map_err(|e| HiloError::Usage(format!("{what}: cannot find the running binary: {e}")))?;
    zenoh_exe_beside(&here).ok_or_else(|| {
        HiloError::Usage(format!(
            "{what}: {} not found; build it with `cargo build --release -p hilo-zenoh` (without --release for a debug hilo)",
            here.with_file_name("hilo-zenoh").display()
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(t: Transport, listen: Option<&str>, connect: Option<&str>) -> TransportArgs {
        TransportArgs {
            transport: t,
            listen: listen.map(Into::into),
            connect: connect.map(Into::into),
            link: None,
        }
    }

    #[test]
    fn zenoh_needs_one_endpoint_and_iceoryx2_none() {
        let e = "tcp/127.0.0.1:7447";
        assert!(args(Transport::Iceoryx2, None, None)
            .gateway_args("plant", "s")
            .unwrap()
            .is_none());
        assert!(args(Transport::Iceoryx2, Some(e), None)
            .gateway_args("plant", "s")
            .is_err());
        assert!(args(Transport::Zenoh, None, None)
            .gateway_args("plant", "s")
            .is_err());
        let a = args(Transport::Zenoh, None, Some(e))
            .gateway_args("controller", "s")
            .unwrap()
            .unwrap();
        assert!(
            a.contains(&format!("--connect={e}")) && a.contains(&"--role=controller".to_string()),
            "{a:?}"
        );
    }
}
