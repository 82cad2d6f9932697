//! Typed errors of the parameter and model layer.
//!
//! [`ConfigError`] is the one-line "file, field, reason" every bad input reports;
//! [`ParamsError`] adds the failures that have a cause of their own (a file that
//! cannot be read or parsed, an unknown robot or preset name).

use std::fmt;

use thiserror::Error;

/// Bad configuration input: `file` is the path (or `preset`, `<cli>`), `field` the
/// dotted key. Renders as `{file}: field `{field}`: {reason}` on one line.
#[derive(Clone, Debug, PartialEq, Error)]
#[error("{file}: field `{field}`: {}", one_line(reason))]
pub struct ConfigError {
    pub file: String,
    pub field: String,
    pub reason: String,
}

impl ConfigError {
    pub fn new(
        file: impl Into<String>,
        field: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        ConfigError {
            file: file.into(),
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// Everything loading a parameter set can refuse.
#[derive(Debug, Error)]
pub enum ParamsError {
    /// A field of a parameter table is missing, mistyped or out of range.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The parameter file cannot be read.
    #[error("{file}: field `(file)`: cannot read: {source}")]
    Read {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// The parameter file is not TOML.
    #[error("{file}: field `(syntax)`: not valid TOML: {}", one_line(&source.to_string()))]
    Syntax {
        file: String,
        #[source]
        source: toml::de::Error,
    },
    /// A robot name that is not one of the models.
    #[error("unknown robot `{0}` (expected planar4 or quanser4)")]
    UnknownRobot(String),
    /// A preset name (not a file) that the robot does not have.
    #[error(
        "unknown {robot} parameter preset `{name}` (known: {known}; or a path to a .toml file)"
    )]
    UnknownPreset {
        robot: &'static str,
        name: String,
        known: String,
    },
}

impl ParamsError {
    /// The error as file/field/reason, for callers that report every bad input that way
    /// (`file` and `field` are used where the error itself names neither).
    pub fn into_config(self, file: &str, field: &str) -> ConfigError {
        match self {
            ParamsError::Config(c) => c,
            ParamsError::Read { file, source } => {
                ConfigError::new(file, "(file)", format!("cannot read: {source}"))
            }
            ParamsError::Syntax { file, source } => {
                ConfigError::new(file, "(syntax)", format!("not valid TOML: {source}"))
            }
            other => ConfigError::new(file, field, other.to_string()),
        }
    }
}

/// Keep every message on one line: embedded newlines (e.g. from toml) are flattened.
pub fn one_line(s: &str) -> OneLine<'_> {
    OneLine(s)
}

/// [`one_line`]'s result: displays its text with runs of whitespace as one space.
pub struct OneLine<'a>(&'a str);

impl fmt::Display for OneLine<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, word) in self.0.split_whitespace().enumerate() {
            if i > 0 {
                f.write_str(" ")?;
            }
            f.write_str(word)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_config_error_is_one_line_naming_file_and_field() {
        let e = ConfigError::new("arm.toml", "I", "missing\n  (no preset)");
        assert_eq!(e.to_string(), "arm.toml: field `I`: missing (no preset)");
    }

    #[test]
    fn read_errors_keep_their_cause() {
        use std::error::Error as _;
        let e = ParamsError::Read {
            file: "x.toml".into(),
            source: std::io::Error::from(std::io::ErrorKind::NotFound),
        };
        assert!(e.source().is_some());
        assert!(e
            .to_string()
            .starts_with("x.toml: field `(file)`: cannot read"));
        let c = e.into_config("ignored", "ignored");
        assert_eq!((c.file.as_str(), c.field.as_str()), ("x.toml", "(file)"));
    }
}
