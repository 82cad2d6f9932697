//! `hilo-zenoh loop`'s command line.

use super::role::Role;
use super::GatewayError;
use crate::endpoint::Link;

#[derive(clap::Args, Debug, Clone)]
#[command(group(clap::ArgGroup::new("link-side").required(true).args(["listen", "connect"])))]
pub struct LoopArgs {
    /// The local role this gateway serves (it stands in for the other one).
    #[arg(long, value_enum)]
    pub role: Role,
    /// The local iceoryx2 session of that role.
    #[arg(long, default_value = "default")]
    pub session: String,
    /// The name both gateways of a loop share on Zenoh (default: --session). Two loops
    /// on one machine need different local sessions and one link name.
    #[arg(long, value_name = "NAME")]
    pub link: Option<String>,
    /// Accept the other side's gateway on this endpoint (`tcp/127.0.0.1:7447`).
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Option<String>,
    /// Connect to the other side's gateway at this endpoint.
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Option<String>,
    /// Exit when this process (the role that started the gateway) is gone.
    #[arg(long, value_name = "PID")]
    pub parent: Option<u32>,
}

impl LoopArgs {
    /// The link name, validated like a session name (it is one chunk of a Zenoh key).
    pub fn link_name(&self) -> Result<String, GatewayError> {
        let name = self.link.clone().unwrap_or_else(|| self.session.clone());
        hilo_wire::session::validate_session_name(&name)
            .map_err(|_| GatewayError::Usage(format!("--link {name}: 1–32 of [A-Za-z0-9_-]")))?;
        Ok(name)
    }

    pub fn zenoh_link(&self) -> Link {
        match (&self.listen, &self.connect) {
            (Some(l), _) => Link::Listen(vec![l.clone()]),
            (None, Some(c)) => Link::Connect(vec![c.clone()]),
            (None, None) => unreachable!("clap requires --listen or --connect"),
        }
    }
}
