//! `hilo run --transport zenoh`: plant and controller on this machine, but talking
//! across loopback Zenoh through their gateways, as they would between two machines.
//! The controller gets a local iceoryx2 session of its own (`<session>-zc`): in one
//! session the two gateways would hear each other's local messages and feed them back.

use hilo_cli::transport::Transport;
use shared::error::{HiloError, Result};

/// The flags `hilo run` adds for the loop over Zenoh.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ZenohRunArgs {
    /// How plant and controller reach each other: `iceoryx2` (shared memory) or
    /// `zenoh` (loopback TCP through their gateways, as between two machines).
    #[arg(long, value_enum, default_value_t = Transport::Iceoryx2)]
    pub transport: Transport,
    /// --transport zenoh: the plant's gateway listens here, the controller's connects.
    #[arg(long, value_name = "ENDPOINT", default_value = "tcp/127.0.0.1:7447")]
    pub endpoint: String,
}

/// The controller's local session across the link.
pub fn controller_session(session: &str) -> String {
    format!("{session}-zc")
}

impl ZenohRunArgs {
    pub fn zenoh(&self) -> bool {
        self.transport == Transport::Zenoh
    }

    /// Check the flags before anything starts (the controller's session name fits).
    pub fn validate(&self, session: &str, builtin_controller: bool) -> Result<()> {
        if !self.zenoh() {
            return Ok(());
        }
        if !builtin_controller {
            return Err(HiloError::Usage(
                "--transport zenoh: only with hilo's own controller (not a scenario `command`)"
                    .into(),
            ));
        }
        hilo_wire::session::validate_session_name(&controller_session(session)).map_err(|_| {
            HiloError::Usage(format!(
                "--transport zenoh: --session {session}: at most 29 characters (the controller's is `{session}-zc`)"
            ))
        })?;
        Ok(())
    }

    /// Rewrite the roles' arguments for the loop over Zenoh (unchanged otherwise).
    pub fn apply(&self, session: &str, plant: &mut Vec<String>, controller: &mut Vec<String>) {
        if !self.zenoh() {
            return;
        }
        let link = format!("--link={session}");
        plant.extend([
            "--transport=zenoh".into(),
            format!("--listen={}", self.endpoint),
            link.clone(),
        ]);
        let own = format!("--session={session}");
        for a in controller.iter_mut() {
            if *a == own {
                *a = format!("--session={}", controller_session(session));
            }
        }
        controller.extend([
            "--transport=zenoh".into(),
            format!("--connect={}", self.endpoint),
            link,
        ]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_controller_moves_to_its_own_session_and_connects() {
        let z = ZenohRunArgs {
            transport: Transport::Zenoh,
            endpoint: "tcp/127.0.0.1:9".into(),
        };
        let (mut p, mut c) = (
            vec!["--session=s".to_string()],
            vec!["--session=s".to_string()],
        );
        z.apply("s", &mut p, &mut c);
        assert!(
            p.contains(&"--listen=tcp/127.0.0.1:9".into()) && p.contains(&"--session=s".into())
        );
        assert!(
            c.contains(&"--session=s-zc".into()) && c.contains(&"--link=s".into()),
            "{c:?}"
        );
        assert!(z.validate(&"x".repeat(30), true).is_err());
        assert!(z.validate("s", false).is_err());
    }
}
