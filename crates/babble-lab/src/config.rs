//! TOML configs: loading with errors that name the file, the line and the field, and writing
//! the resolved config next to every output.
//!
//! Every experiment's parameters are a plain struct whose `Default` is the thesis value and
//! which derives `Deserialize` with `#[serde(deny_unknown_fields, default)]`, so that a config
//! file names only what it changes and a misspelt field is an error, not a silent default.
//!
//! ```
//! # use serde::{Deserialize, Serialize};
//! #[derive(Debug, Default, PartialEq, Serialize, Deserialize)]
//! #[serde(deny_unknown_fields, default)]
//! struct P { tau: f64 }
//! let err = babble_lab::config::parse::<P>("taus = 2.0\n", "p.toml").unwrap_err();
//! assert_eq!(err.line, Some(1));
//! assert_eq!(err.field.as_deref(), Some("taus"));
//! ```

use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;

/// A config that can check its own values after parsing (linfa's `Params::check`).
pub trait Validate {
    /// Refuses impossible values, naming the field; `origin` names the file.
    fn validate(&self, origin: &str) -> Result<(), ConfigError>;
}

/// A config that cannot be used: where it is and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", self.render())]
pub struct ConfigError {
    /// The file (or another origin, such as `--set` or a flag name).
    pub origin: String,
    /// 1-based line of the problem, when known.
    pub line: Option<usize>,
    /// Dotted path of the offending field, when known (`babbling.count`).
    pub field: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl ConfigError {
    /// An error about `field` of a config from `origin`, with no line (e.g. a validation error).
    pub fn field(origin: impl Into<String>, field: impl Into<String>, message: impl Into<String>) -> Self {
        Self { origin: origin.into(), line: None, field: Some(field.into()), message: message.into() }
    }

    fn render(&self) -> String {
        let mut s = self.origin.clone();
        if let Some(line) = self.line {
            s.push_str(&format!(":{line}"));
        }
        if let Some(field) = &self.field {
            s.push_str(&format!(": field `{field}`"));
        }
        format!("{s}: {}", self.message)
    }
}

/// Reads and parses the TOML file at `path`.
pub fn load<T: DeserializeOwned>(path: &Path) -> Result<T, ConfigError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError {
        origin: origin.clone(),
        line: None,
        field: None,
        message: format!("cannot read config: {e}"),
    })?;
    parse(&text, &origin)
}

/// Parses TOML `text`; `origin` names it in errors.
pub fn parse<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| locate(&e, text, origin))
}

/// Serialises `value` as TOML (the resolved config written beside outputs).
pub(crate) fn to_toml<T: Serialize>(value: &T) -> String {
    // Serialising plain config structs cannot fail; a failure is a bug in a config type.
    toml::to_string_pretty(value).expect("config types serialise to TOML")
}

/// Turns a toml/serde error into a [`ConfigError`] with the line and the dotted field path.
fn locate(err: &toml::de::Error, text: &str, origin: &str) -> ConfigError {
    let message = err.message().trim().to_string();
    let Some(span) = err.span() else {
        return ConfigError { origin: origin.into(), line: None, field: field_in_message(&message), message };
    };
    let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
    let field = field_at(text, span.start).or_else(|| field_in_message(&message));
    ConfigError { origin: origin.into(), line: Some(line), field, message }
}

/// The key of the `key = value` line containing byte `pos`, prefixed by its `[table]` header.
fn field_at(text: &str, pos: usize) -> Option<String> {
    let pos = pos.min(text.len());
    let line_start = text[..pos].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[pos..].find('\n').map_or(text.len(), |i| pos + i);
    let line = &text[line_start..line_end];
    let key = line.split_once('=').map(|(k, _)| k.trim().trim_matches('"'))?;
    if key.is_empty() || key.starts_with('[') {
        return None;
    }
    let table = text[..line_start]
        .lines()
        .rev()
        .find_map(|l| l.trim().strip_prefix('[').and_then(|r| r.split(']').next()))
        .map(|t| t.trim_matches('[').trim().to_string());
    Some(match table {
        Some(t) if !t.is_empty() => format!("{t}.{key}"),
        _ => key.to_string(),
    })
}

/// The first back-quoted name in a serde message (`unknown field `x``, `missing field `y``).
fn field_in_message(message: &str) -> Option<String> {
    let start = message.find('`')? + 1;
    let len = message[start..].find('`')?;
    Some(message[start..start + len].to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Default, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields, default)]
    struct Inner {
        count: usize,
    }

    #[derive(Debug, Default, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields, default)]
    struct Outer {
        seed: u64,
        inner: Inner,
    }

    #[test]
    fn unknown_field_in_a_table_names_line_and_dotted_field() {
        let text = "seed = 1\n\n[inner]\ncount = 3\ncuont = 4\n";
        let err = parse::<Outer>(text, "x.toml").unwrap_err();
        assert_eq!(err.line, Some(5));
        assert_eq!(err.field.as_deref(), Some("inner.cuont"));
        assert!(err.to_string().starts_with("x.toml:5: field `inner.cuont`: "), "{err}");
    }

    #[test]
    fn wrong_type_names_the_field() {
        let err = parse::<Outer>("seed = \"one\"\n", "y.toml").unwrap_err();
        assert_eq!(err.line, Some(1));
        assert_eq!(err.field.as_deref(), Some("seed"));
    }

    #[test]
    fn written_config_reads_back_equal() {
        let c = Outer { seed: 7, inner: Inner { count: 150 } };
        let back: Outer = parse(&to_toml(&c), "roundtrip").unwrap();
        assert_eq!(back, c);
    }
}
