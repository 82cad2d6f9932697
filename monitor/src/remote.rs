//! `hilo monitor --zenoh ENDPOINT`: a monitor of a loop on another machine. It starts
//! `hilo-zenoh feed mirror` as a child, which connects to the bridge there (`hilo
//! bridge zenoh`) and re-publishes the loop's monitor feed into a private local session
//! (`zmirror-<pid>`); the ordinary monitor then runs on that session, so the terminal
//! view, `--headless`, `--record` and `--foxglove` work unchanged.
//!
//! The mirror dies with this process (PR_SET_PDEATHSIG, and it watches our pid), and
//! the private session's files are removed when the monitor ends.

use std::os::unix::process::CommandExt;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use shared::error::{HiloError, Result};

/// The `hilo-zenoh` binary beside the running one (Zenoh's build is kept out of `hilo`).
pub fn zenoh_exe() -> Result<PathBuf> {
    let me = std::env::current_exe()
        .map_err(|e| HiloError::file("/proc/self/exe", "cannot find own executable", e))?;
    let exe = me.with_file_name("hilo-zenoh");
    if !exe.is_file() {
        return Err(HiloError::Usage(format!(
            "{} is missing: build it with `cargo build --release -p hilo-zenoh` (or without --release for a debug hilo)",
            exe.display()
        )));
    }
    Ok(exe)
}

/// How long the mirror may take to reach its bridge before the monitor gives up.
const READY_WAIT: Duration = Duration::from_secs(20);

/// The running mirror and its private session.
pub struct Mirror {
    child: Child,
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
        let mut cmd = Command::new(zenoh_exe()?);
        cmd.args([
            "feed",
            "mirror",
            "--connect",
            endpoint,
            "--session",
            &session,
        ])
        .arg(format!("--ready-file={}", ready.display()))
        .arg(format!("--parent={pid}"))
        .arg(format!("--wait-bridge={}", READY_WAIT.as_secs()))
        .stdin(Stdio::null())
        .stdout(Stdio::null());
        // SAFETY: prctl is async-signal-safe; the kernel SIGTERMs the mirror when we die.
        unsafe {
            cmd.pre_exec(|| {
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
                Ok(())
            });
        }
        let child = cmd.spawn().map_err(|source| HiloError::Spawn {
            role: "the zenoh mirror (hilo-zenoh feed mirror)".into(),
            source,
        })?;
        let mut m = Mirror {
            child,
            session,
            ready,
        };
        m.wait_ready(endpoint)?;
        Ok(m)
    }

    fn wait_ready(&mut self, endpoint: &str) -> Result<()> {
        let until = Instant::now() + READY_WAIT + Duration::from_secs(5);
        while !self.ready.exists() {
            if let Ok(Some(s)) = self.child.try_wait() {
                return Err(HiloError::peer_died(
                    format!("zenoh mirror of {endpoint}"),
                    format!("{s} before it was ready"),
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
        stop(&mut self.child, Duration::from_secs(5));
        let _ = std::fs::remove_file(&self.ready);
        shared::leftovers::remove_if_unused(&self.session);
    }
}

/// SIGTERM, then SIGKILL after `grace`.
fn stop(child: &mut Child, grace: Duration) {
    if let Ok(Some(_)) = child.try_wait() {
        return;
    }
    // SAFETY: kill on our own child's pid.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let until = Instant::now() + grace;
    while Instant::now() < until {
        if let Ok(Some(_)) = child.try_wait() {
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let _ = child.kill();
    let _ = child.wait();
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
