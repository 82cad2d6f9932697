//! `hilo bridge zenoh --session S [--listen tcp/127.0.0.1:7447]`: publishes the
//! session's monitor feed on Zenoh for remote monitors (`hilo monitor --zenoh`). It is
//! `hilo-zenoh feed publish`, run from beside this binary (Zenoh's build is kept out of
//! `hilo`); docs/monitor.md, "Remote monitors over Zenoh".

use std::os::unix::process::CommandExt;
use std::process::Command;

use shared::error::HiloError;

#[derive(clap::Args, Debug)]
pub struct BridgeArgs {
    #[command(subcommand)]
    kind: Kind,
}

#[derive(clap::Subcommand, Debug)]
enum Kind {
    /// Publish the session's monitor feed, stats and latched samples over Zenoh.
    Zenoh {
        /// The session to publish.
        #[arg(long, default_value = "default")]
        session: String,
        /// Endpoint(s) to listen on; loopback unless given (`tcp/0.0.0.0:7447` for all
        /// interfaces).
        #[arg(long, value_name = "ENDPOINT", default_value = "tcp/127.0.0.1:7447")]
        listen: Vec<String>,
        /// Create this file once serving (for scripts and tests).
        #[arg(long, value_name = "PATH")]
        ready_file: Option<std::path::PathBuf>,
    },
}

pub fn run(args: &BridgeArgs) -> i32 {
    let Kind::Zenoh {
        session,
        listen,
        ready_file,
    } = &args.kind;
    if let Err(e) = hilo_wire::session::validate_session_name(session) {
        shared::say!("hilo: --session: {e}");
        return 2;
    }
    let exe = match hilo_cli::transport::zenoh_exe("hilo bridge zenoh") {
        Ok(e) => e,
        Err(e) => {
            shared::say!("hilo: {e}");
            return 2;
        }
    };
    let mut cmd = Command::new(&exe);
    cmd.args(["feed", "publish", "--session", session]);
    for l in listen {
        cmd.arg(format!("--listen={l}"));
    }
    if let Some(p) = ready_file {
        cmd.arg(format!("--ready-file={}", p.display()));
    }
    // Replaces this process: signals and the exit status are the bridge's own.
    let err = cmd.exec();
    shared::say!(
        "hilo: {}",
        HiloError::Spawn {
            role: exe.display().to_string(),
            source: err,
        }
    );
    1
}
