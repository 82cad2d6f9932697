//! Opening a Zenoh session for one side of a link: it listens on, or connects to, the
//! endpoints given and to nothing else. Multicast and gossip scouting are off, so two
//! hilo sessions on one network never find each other by accident, and a test on
//! loopback reaches only the peer it names.

use zenoh::Wait;

/// How a side reaches its peer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Link {
    /// Accept the peer's connection on these endpoints (`tcp/127.0.0.1:7447`).
    Listen(Vec<String>),
    /// Connect to the peer's endpoints.
    Connect(Vec<String>),
}

/// The default endpoint: loopback only. Listening on another interface takes a flag.
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";

#[derive(Debug, thiserror::Error)]
pub enum EndpointError {
    #[error("zenoh endpoint `{endpoint}`: {reason}")]
    Endpoint { endpoint: String, reason: String },
    #[error("zenoh configuration key `{key}`: {reason}")]
    Config { key: &'static str, reason: String },
    #[error("cannot open the zenoh session ({link}): {reason}")]
    Open { link: String, reason: String },
}

impl Link {
    fn endpoints(&self) -> &[String] {
        match self {
            Link::Listen(e) | Link::Connect(e) => e,
        }
    }

    fn describe(&self) -> String {
        match self {
            Link::Listen(e) => format!("listen on {}", e.join(", ")),
            Link::Connect(e) => format!("connect to {}", e.join(", ")),
        }
    }
}

/// Checks an endpoint's shape before Zenoh sees it (`proto/address`, TCP only here),
/// so a typo is a one-line error naming it.
pub fn check_endpoint(endpoint: &str) -> Result<(), EndpointError> {
    let bad = |reason: &str| EndpointError::Endpoint {
        endpoint: endpoint.to_string(),
        reason: reason.to_string(),
    };
    let (proto, addr) = endpoint
        .split_once('/')
        .ok_or_else(|| bad("expected PROTO/ADDRESS, e.g. tcp/127.0.0.1:7447"))?;
    if proto != "tcp" {
        return Err(bad("only tcp/… endpoints are built in"));
    }
    addr.parse::<std::net::SocketAddr>()
        .map_err(|_| bad("the address is not HOST:PORT with a numeric IP"))?;
    Ok(())
}

/// The Zenoh configuration of one side: peer mode, the given endpoints, no scouting.
pub fn config(link: &Link) -> Result<zenoh::Config, EndpointError> {
    for e in link.endpoints() {
        check_endpoint(e)?;
    }
    let list = serde_list(link.endpoints());
    let mut cfg = zenoh::Config::default();
    let mut set = |key: &'static str, value: &str| {
        cfg.insert_json5(key, value)
            .map_err(|e| EndpointError::Config {
                key,
                reason: e.to_string(),
            })
    };
    set("mode", "\"peer\"")?;
    set("scouting/multicast/enabled", "false")?;
    set("scouting/gossip/enabled", "false")?;
    match link {
        Link::Listen(_) => {
            set("listen/endpoints", &list)?;
            set("connect/endpoints", "[]")?;
        }
        Link::Connect(_) => {
            set("listen/endpoints", "[]")?;
            set("connect/endpoints", &list)?;
        }
    }
    Ok(cfg)
}

/// Opens the session (blocking until Zenoh is up; a connect side retries in the
/// background until its peer appears).
pub fn open(link: &Link) -> Result<zenoh::Session, EndpointError> {
    let cfg = config(link)?;
    zenoh::open(cfg).wait().map_err(|e| EndpointError::Open {
        link: link.describe(),
        reason: e.to_string(),
    })
}

fn serde_list(items: &[String]) -> String {
    let quoted: Vec<String> = items.iter().map(|s| format!("\"{s}\"")).collect();
    format!("[{}]", quoted.join(","))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_are_checked_before_zenoh_sees_them() {
        assert!(check_endpoint("tcp/127.0.0.1:7447").is_ok());
        for bad in [
            "127.0.0.1:7447",
            "udp/127.0.0.1:7447",
            "tcp/localhost",
            "tcp/1.2.3:9",
        ] {
            let err = check_endpoint(bad).unwrap_err().to_string();
            assert!(err.contains(bad), "{err}");
        }
    }

    #[test]
    fn a_config_listens_or_connects_and_never_scouts() {
        let cfg = config(&Link::Listen(vec![DEFAULT_ENDPOINT.into()])).unwrap();
        let json = format!("{cfg}");
        assert!(json.contains("127.0.0.1:7447"), "{json}");
        assert!(config(&Link::Connect(vec!["tcp/nope".into()])).is_err());
    }
}
