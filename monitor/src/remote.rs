//! `hilo monitor --zenoh ENDPOINT`: a monitor of a loop on another machine. It starts
//! `hilo-zenoh feed mirror` as a child, which connects to the bridge there (`hilo
//! bridge zenoh`) and re-publishes the loop's monitor feed into a private local session
//! (`zmirror-<pid>`); the ordinary monitor then runs on that session, so the terminal
//! view, `--headless`, `--record` and `--foxglove` work unchanged.
//!
//! The mirror dies with this process (PR_SET_PDEATHSIG, and it watches our pid), and
//! the private session's files are removed when the monitor ends.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use hilo_cli::supervise::{self, Proc, Sink, Spec};
use hilo_cli::transport::zenoh_exe;
use shared::error::{HiloError, Result};

/// How long the mirror may take to reach its bridge before the monitor gives up.
const READY_WAIT: Duration = Duration::from_secs(20);

/// The running mirror and its private session.
pub struct Mirror {
    proc: Option<Proc>,
    pub session: String,
    ready: PathBuf,
}

impl Mirror {
    /// Start the mirror and wait until the bridge answered it and the local session's
    /// services exist (its ready file), so the monitor opened next misses nothing the
    /// bridge sends from then on.
    pub fn start(endpoint: &str) -> Result<Mirror> {
        let pid = std::process::id();
        let session = format!("zmirror-{pid}");
        let ready = std::env::temp_dir().join(format!("hilo-{session}.ready"));
        let _ = std::fs::remove_file(&ready);
        let args = vec![
            "feed".to_string(),
            "mirror".into(),
            format!("--connect={endpoint}"),
            format!("--session={session}"),
            format!("--ready-file={}", ready.display()),
            format!("--parent={pid}"),
            format!("--wait-bridge={}", READY_WAIT.as_secs()),
        ];
        let exe = zenoh_exe("--zenoh")?;
        let spec = Spec {
            stdout: Sink::Null,
            // The monitor's group: a Ctrl-C at the terminal reaches the mirror too.
            own_group: false,
            ..Spec::new("the zenoh mirror (hilo-zenoh feed mirror)", &exe, args)
        };
        let mut m = Mirror {
            proc: Some(Proc::start(&spec)?),
            session,
            ready,
        };
        m.wait_ready(endpoint)?;
        Ok(m)
    }

    fn wait_ready(&mut self, endpoint: &str) -> Result<()> {
        let until = Instant::now() + READY_WAIT + Duration::from_secs(5);
        while !self.ready.exists() {
            if let Some(s) = self.proc.as_mut().and_then(Proc::poll) {
                return Err(HiloError::peer_died(
                    format!("zenoh mirror of {endpoint}"),
                    format!("{} before it was ready", supervise::describe(&s)),
                ));
            }
            if Instant::now() > until || shared::signals::stop_requested() {
                return Err(HiloError::Usage(format!(
                    "--zenoh {endpoint}: no answer from a bridge there"
                )));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Ok(())
    }
}

impl Drop for Mirror {
    fn drop(&mut self) {
        if let Some(p) = self.proc.take() {
            supervise::stop_all(&mut [p], Duration::from_secs(5));
        }
        let _ = std::fs::remove_file(&self.ready);
        shared::leftovers::remove_if_unused(&self.session);
    }
}

/// `--zenoh`'s argument checked before anything starts (`tcp/HOST:PORT`).
pub fn check_endpoint(endpoint: &str) -> Result<()> {
    let ok = endpoint
        .strip_prefix("tcp/")
        .is_some_and(|a| a.parse::<std::net::SocketAddr>().is_ok());
    if ok {
        Ok(())
    } else {
        Err(HiloError::Usage(format!(
            "--zenoh {endpoint}: expected tcp/HOST:PORT with a numeric IP, e.g. tcp/127.0.0.1:7447"
        )))
    }
}
