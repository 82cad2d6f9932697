//! One error type for everything a user can get wrong or the system can refuse.
//!
//! Every variant renders as a single line that names where the problem is
//! (file, field, line, service, role) and why, because that line is all a user sees.
//! Variants that wrap a lower-level error keep it as `#[source]`, so a caller can walk
//! the chain instead of parsing text.

use std::path::PathBuf;

use thiserror::Error;

/// Flatten a message onto one line (toml and serde errors embed newlines).
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[derive(Debug, Error)]
pub enum HiloError {
    /// Bad configuration input: a parameter or scenario file, or a preset name.
    /// `file` is the path (or `preset`/`<cli>`), `field` the dotted key.
    #[error("{file}: field `{field}`: {}", one_line(.reason))]
    Config {
        file: String,
        field: String,
        reason: String,
    },
    /// Bad command-line value or usage.
    #[error("{}", one_line(.0))]
    Usage(String),
    /// Bad line of line-oriented input (e.g. JSON lines on stdin).
    #[error("input line {line}: {}", one_line(.reason))]
    Input { line: usize, reason: String },
    /// An iceoryx2 operation failed (service name and what happened).
    #[error("service `{service}`: {}", one_line(.reason))]
    Ipc { service: String, reason: String },
    /// A peer process this one depends on went away: `role` is who (`plant`,
    /// `controller`, `monitor`), `status` how (`exited with code 1`, `went silent`, …).
    #[error("the {role} died ({status})")]
    PeerDied { role: String, status: String },
    /// A process could not be started.
    #[error("cannot start {role}: {source}")]
    Spawn {
        role: String,
        #[source]
        source: std::io::Error,
    },
    /// A file or folder could not be read, written or created.
    #[error("{}: {action}: {source}", .path.display())]
    File {
        path: PathBuf,
        /// What was being done, e.g. `cannot write summary`.
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// A file's content could not be encoded, decoded or drawn (a recording, a
    /// histogram log, a plot): the bytes moved, but the format refused them.
    #[error("{}: {action}: {}", .path.display(), one_line(&.source.to_string()))]
    Format {
        path: PathBuf,
        /// What was being done, e.g. `not a readable MCAP file`, `cannot draw`.
        action: String,
        #[source]
        source: BoxError,
    },
    /// A value could not be encoded for output (e.g. a JSON line on stdout).
    #[error("cannot encode {what} as JSON: {source}")]
    Encode {
        what: &'static str,
        #[source]
        source: serde_json::Error,
    },
    /// The terminal (raw mode, events, drawing) refused.
    #[error("terminal: {0}")]
    Terminal(#[source] std::io::Error),
    /// A helper thread of this process ended before it reported ready.
    #[error("the {thread} died at start")]
    ThreadDied { thread: &'static str },
    /// A controller's own factory could not build its law (the SDK's user code);
    /// `reason` is the user's error, which need only be `Display`.
    #[error("{role}: cannot build the law: {}", one_line(.reason))]
    LawBuild { role: &'static str, reason: String },
    /// A run this one started for itself (e.g. the comparison run with the sub-task
    /// off) failed or wrote no summary; the caller says which run it was.
    #[error("{}", one_line(.reason))]
    SubRun { reason: String },
    /// The contract crate refused: a session or service could not be set up, a port
    /// failed, or a peer went away (`WireError::PeerGone`).
    #[error(transparent)]
    Wire(#[from] hilo_wire::WireError),
    /// An operating-system error with no better place to name.
    #[error("{0}")]
    System(#[from] std::io::Error),
    // Other crates' error types join here as `#[from]` variants (one line each, e.g.
    // the model crate's parameter errors); give each an arm in `exit_code` below.
}

/// The cause of a [`HiloError::Format`]: whatever error type the format library has.
pub type BoxError = Box<dyn std::error::Error + Send + Sync>;

impl HiloError {
    pub fn config(
        file: impl Into<String>,
        field: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        HiloError::Config {
            file: file.into(),
            field: field.into(),
            reason: reason.into(),
        }
    }
    pub fn ipc(service: impl Into<String>, reason: impl std::fmt::Display) -> Self {
        HiloError::Ipc {
            service: service.into(),
            reason: reason.to_string(),
        }
    }
    /// A peer that went away: `HiloError::peer_died("plant", "went silent")`.
    pub fn peer_died(role: impl Into<String>, status: impl Into<String>) -> Self {
        HiloError::PeerDied {
            role: role.into(),
            status: status.into(),
        }
    }
    /// A file operation that failed on `path`.
    pub fn file(path: impl Into<PathBuf>, action: &'static str, source: std::io::Error) -> Self {
        HiloError::File {
            path: path.into(),
            action,
            source,
        }
    }
    /// A file's content the format refused on `path`.
    pub fn format(
        path: impl Into<PathBuf>,
        action: impl Into<String>,
        source: impl Into<BoxError>,
    ) -> Self {
        HiloError::Format {
            path: path.into(),
            action: action.into(),
            source: source.into(),
        }
    }
    /// The message without the leading path, for callers that name the file
    /// themselves (`File` and `Format` start with it; other variants do not).
    pub fn without_path(&self) -> String {
        match self {
            HiloError::File { action, source, .. } => format!("{action}: {source}"),
            HiloError::Format { action, source, .. } => {
                format!("{action}: {}", one_line(&source.to_string()))
            }
            other => other.to_string(),
        }
    }
    /// The role of the peer that went away, if that is what this error is.
    pub fn gone_peer(&self) -> Option<&str> {
        match self {
            HiloError::PeerDied { role, .. } => Some(role),
            HiloError::Wire(hilo_wire::WireError::PeerGone { role, .. }) => Some(role),
            _ => None,
        }
    }
    /// Process exit code: 2 for bad input of any kind, 1 for runtime failures.
    pub fn exit_code(&self) -> i32 {
        match self {
            HiloError::Config { .. } | HiloError::Usage(_) | HiloError::Input { .. } => 2,
            HiloError::Wire(e) => e.exit_code(),
            HiloError::Ipc { .. }
            | HiloError::PeerDied { .. }
            | HiloError::Spawn { .. }
            | HiloError::File { .. }
            | HiloError::Format { .. }
            | HiloError::Encode { .. }
            | HiloError::Terminal(_)
            | HiloError::ThreadDied { .. }
            | HiloError::LawBuild { .. }
            | HiloError::SubRun { .. }
            | HiloError::System(_) => 1,
        }
    }
}

/// Two errors are equal when they are the same variant and say the same thing
/// (tests compare errors; causes such as `std::io::Error` have no equality).
impl PartialEq for HiloError {
    fn eq(&self, other: &Self) -> bool {
        std::mem::discriminant(self) == std::mem::discriminant(other)
            && self.to_string() == other.to_string()
    }
}

impl From<hilo_model::error::ConfigError> for HiloError {
    fn from(e: hilo_model::error::ConfigError) -> Self {
        HiloError::config(e.file, e.field, e.reason)
    }
}

impl From<hilo_model::error::ParamsError> for HiloError {
    fn from(e: hilo_model::error::ParamsError) -> Self {
        match e {
            hilo_model::error::ParamsError::UnknownRobot(_)
            | hilo_model::error::ParamsError::UnknownPreset { .. } => {
                HiloError::Usage(e.to_string())
            }
            other => other.into_config("", "").into(),
        }
    }
}

pub type Result<T> = std::result::Result<T, HiloError>;

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    #[test]
    fn messages_stay_on_one_line() {
        let e = HiloError::config("a.toml", "run.rate_hz", "expected\n  a number");
        assert_eq!(
            e.to_string(),
            "a.toml: field `run.rate_hz`: expected a number"
        );
        assert_eq!(e.exit_code(), 2);
        assert_eq!(HiloError::Usage("x\ny".into()).to_string(), "x y");
    }

    #[test]
    fn a_dead_peer_is_its_own_variant_and_a_runtime_failure() {
        let e = HiloError::peer_died("plant", "went silent");
        assert!(matches!(e, HiloError::PeerDied { ref role, .. } if role == "plant"));
        assert_eq!(e.to_string(), "the plant died (went silent)");
        assert_eq!(e.exit_code(), 1);
        assert_eq!(e.gone_peer(), Some("plant"));
        let gone: HiloError = hilo_wire::WireError::PeerGone {
            session: "s".into(),
            role: "controller",
        }
        .into();
        assert_eq!(gone.gone_peer(), Some("controller"));
        assert_eq!(gone.exit_code(), 1);
        assert_eq!(
            HiloError::Terminal(std::io::Error::other("x")).gone_peer(),
            None
        );
    }

    #[test]
    fn wire_errors_keep_their_type_and_exit_code() {
        let bad: HiloError = hilo_wire::WireError::SessionName { name: "a b".into() }.into();
        assert!(matches!(
            bad,
            HiloError::Wire(hilo_wire::WireError::SessionName { .. })
        ));
        assert_eq!(bad.exit_code(), 2, "a bad session name is bad input");
        assert!(bad.to_string().starts_with("invalid session name `a b`"));
    }

    #[test]
    fn format_errors_name_the_path_and_keep_the_cause() {
        let e = HiloError::format("/x/run.mcap", "not a readable MCAP file", "bad\nmagic");
        assert_eq!(
            e.to_string(),
            "/x/run.mcap: not a readable MCAP file: bad magic"
        );
        assert_eq!(e.without_path(), "not a readable MCAP file: bad magic");
        assert_eq!(
            e.source().map(|s| s.to_string()).as_deref(),
            Some("bad\nmagic")
        );
        assert_eq!(e.exit_code(), 1);
    }

    #[test]
    fn file_errors_name_the_path_and_keep_the_cause() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "gone");
        let e = HiloError::file("/x/summary.json", "cannot write summary", io);
        assert_eq!(e.to_string(), "/x/summary.json: cannot write summary: gone");
        assert_eq!(e.source().map(|s| s.to_string()).as_deref(), Some("gone"));
        assert_eq!(e.without_path(), "cannot write summary: gone");
        assert_ne!(
            e,
            HiloError::Usage(e.to_string()),
            "same words, another variant"
        );
        let from: HiloError = std::io::Error::other("boom").into();
        assert!(matches!(from, HiloError::System(_)));
        assert_eq!(from.exit_code(), 1);
    }
}
