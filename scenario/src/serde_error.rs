//! serde's and toml's errors as this project's one-line "file: field `a.b[2]`: reason":
//! the dotted key comes from the deserializer's path, the reason is reworded into the
//! phrases the hand-written checks use ("expected a number, found string", "missing",
//! "unknown key").

use hilo_model::error::ConfigError;
use serde_path_to_error::{Path, Segment};

/// The sections whose `kind` picks an enum variant, with the noun an unknown value is
/// called in the message.
pub(crate) const TAGGED: &[(&str, &str)] = &[
    ("controller", "controller"),
    ("trajectory", "trajectory"),
    ("external_force", "external force"),
];

/// Other enum-valued fields and their nouns.
const NOUNS: &[(&str, &str)] = &[
    ("robot.name", "robot"),
    ("controller.subtask", "sub-task"),
    ("controller.degrade", "degraded form"),
    ("controller.task_term", "task term"),
    ("controller.form", "impedance form"),
    ("fallback.safe", "safe torque"),
];

pub(crate) fn from_serde(
    file: &str,
    e: serde_path_to_error::Error<toml::de::Error>,
) -> ConfigError {
    let mut field = dotted(e.path());
    let msg = e.inner().message().to_string();
    let reason = if let Some(k) = quoted_after(&msg, "unknown field `") {
        push_key(&mut field, &k);
        "unknown key".to_string()
    } else if let Some(k) = quoted_after(&msg, "missing field `") {
        push_key(&mut field, &k);
        "missing".to_string()
    } else if let Some(v) = quoted_after(&msg, "unknown variant `") {
        if TAGGED.iter().any(|(s, _)| *s == field) {
            field.push_str(".kind");
        }
        let noun = TAGGED
            .iter()
            .map(|(s, n)| (format!("{s}.kind"), *n))
            .chain(NOUNS.iter().map(|(s, n)| (s.to_string(), *n)))
            .find(|(s, _)| *s == field)
            .map_or("value", |(_, n)| n);
        format!("unknown {noun} `{v}` (known: {})", known_list(&msg))
    } else {
        reword(&msg)
    };
    ConfigError::new(
        file,
        if field.is_empty() {
            "(file)".into()
        } else {
            field
        },
        reason,
    )
}

/// `controller.kp[2]`: map keys joined by dots, list indices in brackets; the enum
/// variant segments are left out (in the file the variant is the `kind` key).
fn dotted(path: &Path) -> String {
    let mut out = String::new();
    for seg in path.iter() {
        match seg {
            Segment::Map { key } => push_key(&mut out, key),
            Segment::Seq { index } => out.push_str(&format!("[{index}]")),
            Segment::Enum { .. } | Segment::Unknown => {}
        }
    }
    out
}

fn push_key(path: &mut String, key: &str) {
    if path.rsplit('.').next() == Some(key) && !path.is_empty() {
        return;
    }
    if !path.is_empty() {
        path.push('.');
    }
    path.push_str(key);
}

/// The text between `prefix` and the next backtick.
fn quoted_after(msg: &str, prefix: &str) -> Option<String> {
    let rest = msg.strip_prefix(prefix)?;
    Some(rest.split('`').next().unwrap_or("").to_string())
}

/// "…, expected one of `a`, `b`" or "…, expected `a` or `b`" → "a, b".
fn known_list(msg: &str) -> String {
    let tail = msg.split_once("expected").map_or("", |(_, t)| t);
    tail.split('`')
        .skip(1)
        .step_by(2)
        .collect::<Vec<_>>()
        .join(", ")
}

/// serde's type and length complaints in the project's words.
fn reword(msg: &str) -> String {
    if let Some(rest) = msg.strip_prefix("invalid type: ") {
        if let Some((found, expected)) = rest.split_once(", expected ") {
            return format!(
                "expected {}, found {}",
                expected_words(expected),
                found_word(found)
            );
        }
    }
    if let Some(rest) = msg.strip_prefix("invalid length ") {
        if let Some((n, expected)) = rest.split_once(", expected ") {
            let want: String = expected.chars().filter(char::is_ascii_digit).collect();
            if !want.is_empty() {
                return format!("expected {want} values, found {n}");
            }
        }
    }
    if let Some(rest) = msg.strip_prefix("invalid value: integer `") {
        let v = rest.split('`').next().unwrap_or("");
        return format!("must be an integer ≥ 0, got {v}");
    }
    msg.to_string()
}

fn found_word(found: &str) -> &'static str {
    match found.split_whitespace().next().unwrap_or("") {
        "string" => "string",
        "integer" => "integer",
        "floating" => "float",
        "boolean" => "boolean",
        "sequence" => "array",
        "map" => "table",
        _ => "another type",
    }
}

fn expected_words(expected: &str) -> String {
    match expected {
        "f64" | "f32" => "a number".into(),
        "u8" | "u16" | "u32" | "u64" | "usize" => "an integer".into(),
        "a boolean" => "true or false".into(),
        "a map" => "a table".into(),
        e if e.starts_with("struct ") || e.starts_with("enum ") => "a table".into(),
        e => e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serde_phrases_are_reworded() {
        assert_eq!(
            reword("invalid type: string \"long\", expected f64"),
            "expected a number, found string"
        );
        assert_eq!(
            reword("invalid length 3, expected an array of length 4"),
            "expected 4 values, found 3"
        );
        assert_eq!(
            reword("invalid type: integer `5`, expected struct RunConfig"),
            "expected a table, found integer"
        );
        assert_eq!(
            known_list("unknown variant `x`, expected one of `a`, `b-c`"),
            "a, b-c"
        );
        assert_eq!(
            known_list("unknown variant `x`, expected `a` or `b`"),
            "a, b"
        );
    }
}
