//! `--foxglove [ADDR]`: where the WebSocket server listens.

use std::net::{IpAddr, Ipv4Addr, SocketAddr};

use crate::error::FoxgloveError;

/// The address without ADDR: loopback only (a viewer on another machine needs an
/// explicit `0.0.0.0:8765`), on Foxglove's usual port.
pub const DEFAULT_ADDR: SocketAddr = SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 8765);

/// `HOST:PORT` (an IP address; `[::1]:8765` for IPv6) or a bare `PORT` on 127.0.0.1.
pub fn parse_addr(text: &str) -> Result<SocketAddr, FoxgloveError> {
    let bad = |reason: String| FoxgloveError::Addr {
        addr: text.to_string(),
        reason,
    };
    let t = text.trim();
    if let Ok(port) = t.parse::<u16>() {
        return Ok(SocketAddr::new(DEFAULT_ADDR.ip(), port));
    }
    t.parse::<SocketAddr>().map_err(|e| {
        bad(format!(
            "not HOST:PORT (an IP address and a port, e.g. 127.0.0.1:8765) or a port: {e}"
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_port_alone_binds_loopback_and_host_port_binds_what_it_says() {
        assert_eq!(
            parse_addr("9000").unwrap(),
            "127.0.0.1:9000".parse().unwrap()
        );
        assert_eq!(
            parse_addr("0.0.0.0:8765").unwrap(),
            "0.0.0.0:8765".parse().unwrap()
        );
        assert_eq!(
            parse_addr("[::1]:1234").unwrap(),
            "[::1]:1234".parse().unwrap()
        );
    }

    #[test]
    fn a_bad_address_names_itself() {
        for bad in ["localhost:8765", "127.0.0.1", "127.0.0.1:99999", ""] {
            let e = parse_addr(bad).unwrap_err().to_string();
            assert!(e.starts_with(&format!("--foxglove {bad}:")), "{e}");
        }
    }
}
