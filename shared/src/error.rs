//! One error type for everything a user can get wrong or the system can refuse.
//!
//! Every variant renders as a single line that names where the problem is
//! (file, field, line, service) and why, because that line is all a user sees.

use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub enum HiloError {
    /// Bad configuration input: a parameter or scenario file, or a preset name.
    /// `file` is the path (or `preset`/`<cli>`), `field` the dotted key.
    Config {
        file: String,
        field: String,
        reason: String,
    },
    /// Bad command-line value or usage.
    Usage(String),
    /// Bad line of line-oriented input (e.g. JSON lines on stdin).
    Input { line: usize, reason: String },
    /// An iceoryx2 operation failed (service name and what happened).
    Ipc { service: String, reason: String },
    /// Anything else from the operating system.
    Io(String),
}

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
    pub fn ipc(service: impl Into<String>, reason: impl fmt::Display) -> Self {
        HiloError::Ipc {
            service: service.into(),
            reason: reason.to_string(),
        }
    }
    /// Process exit code: 2 for bad input of any kind, 1 for runtime failures.
    pub fn exit_code(&self) -> i32 {
        match self {
            HiloError::Config { .. } | HiloError::Usage(_) | HiloError::Input { .. } => 2,
            HiloError::Ipc { .. } | HiloError::Io(_) => 1,
        }
    }
}

impl fmt::Display for HiloError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Keep every message on one line: embedded newlines (e.g. from toml) are flattened.
        let one_line = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
        match self {
            HiloError::Config {
                file,
                field,
                reason,
            } => {
                write!(f, "{file}: field `{field}`: {}", one_line(reason))
            }
            HiloError::Usage(m) => write!(f, "{}", one_line(m)),
            HiloError::Input { line, reason } => {
                write!(f, "input line {line}: {}", one_line(reason))
            }
            HiloError::Ipc { service, reason } => {
                write!(f, "service `{service}`: {}", one_line(reason))
            }
            HiloError::Io(m) => write!(f, "{}", one_line(m)),
        }
    }
}

impl std::error::Error for HiloError {}

impl From<std::io::Error> for HiloError {
    fn from(e: std::io::Error) -> Self {
        HiloError::Io(e.to_string())
    }
}

impl From<hilo_wire::WireError> for HiloError {
    fn from(e: hilo_wire::WireError) -> Self {
        if e.is_usage() {
            HiloError::Usage(e.to_string())
        } else {
            HiloError::Io(e.to_string())
        }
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
