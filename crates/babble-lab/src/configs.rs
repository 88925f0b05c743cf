//! The registry of named configs: what `babble config show NAME` prints and what
//! `babble config check FILE` validates against.
//!
//! Each entry is a config struct whose `Default` is the thesis value; checking a file parses
//! it (unknown fields are errors) and then runs the struct's own [`Validate`] check.

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::config::{self, ConfigError};

/// A config that can check its own values after parsing (linfa's `Params::check`).
pub trait Validate {
    /// Refuses impossible values, naming the field; `origin` names the file.
    fn validate(&self, origin: &str) -> Result<(), ConfigError>;
}

/// One named config kind.
#[derive(Debug, Clone, Copy)]
pub struct ConfigKind {
    /// The name used on the command line (`babble config show babbling`).
    pub name: &'static str,
    /// One line on what it configures.
    pub about: &'static str,
    default_toml: fn() -> String,
    check: fn(&str, &str) -> Result<(), ConfigError>,
}

impl ConfigKind {
    /// The default config as TOML.
    pub fn default_toml(&self) -> String {
        (self.default_toml)()
    }

    /// Parses and validates `text` (from `origin`) as this kind.
    pub fn check(&self, text: &str, origin: &str) -> Result<(), ConfigError> {
        (self.check)(text, origin)
    }
}

fn default_toml_of<T: Default + Serialize>() -> String {
    config::to_toml(&T::default())
}

fn check_as<T: DeserializeOwned + Validate>(text: &str, origin: &str) -> Result<(), ConfigError> {
    config::parse::<T>(text, origin)?.validate(origin)
}

macro_rules! kind {
    ($name:literal, $about:literal, $ty:ty) => {
        ConfigKind {
            name: $name,
            about: $about,
            default_toml: default_toml_of::<$ty>,
            check: check_as::<$ty>,
        }
    };
}

/// Every named config.
pub const KINDS: &[ConfigKind] = &[
    kind!(
        "babbling",
        "active-passive motor babbling of the 7-DOF arm (thesis §2.3.2)",
        crate::babbling::BabblingConfig
    ),
    kind!(
        "sim",
        "one scripted episode of the 7-DOF arm, optionally holding a crank, door or drawer (§2.3.3)",
        babble_sim::episode::EpisodeConfig
    ),
];

/// Joints of the shipped ACTOROID arm that `babble sim` runs (Table 2.1).
const SIM_DOF: usize = 7;

impl Validate for babble_sim::episode::EpisodeConfig {
    fn validate(&self, origin: &str) -> Result<(), ConfigError> {
        let to_config =
            |e: babble_sim::SimError| ConfigError::field(origin, sim_error_field(&e), e.to_string());
        self.check(SIM_DOF).map_err(to_config)?;
        if let Some(m) = &self.mechanism {
            m.build().map_err(to_config)?;
        }
        Ok(())
    }
}

/// The config field (dotted TOML path of an `EpisodeConfig`) a simulator error is about.
fn sim_error_field(e: &babble_sim::SimError) -> String {
    use babble_sim::SimError;
    match e {
        SimError::Param { field, .. } => match field.split_once('.') {
            Some(("crank" | "door" | "drawer", rest)) => format!("mechanism.{rest}"),
            _ => field.clone(),
        },
        SimError::Length { what, .. } => match *what {
            "initial joint angles" => "initial_q",
            "P gains" => "gains.p",
            "D gains" => "gains.d",
            "torque limits" => "gains.torque_limit",
            "disturbance joint torques" => "disturbances.disturbance.joint_torque",
            _ => "schedule.control",
        }
        .into(),
        _ => "(episode)".into(),
    }
}

/// The kind called `name`, or an error listing the known names.
pub fn find(name: &str) -> Result<&'static ConfigKind, ConfigError> {
    KINDS.iter().find(|k| k.name == name).ok_or_else(|| ConfigError {
        origin: "config name".into(),
        line: None,
        field: None,
        message: format!("unknown config `{name}` (known: {})", names().join(", ")),
    })
}

/// The names of all kinds.
pub fn names() -> Vec<&'static str> {
    KINDS.iter().map(|k| k.name).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_default_config_passes_its_own_check() {
        for kind in KINDS {
            kind.check(&kind.default_toml(), kind.name).unwrap_or_else(|e| panic!("{}: {e}", kind.name));
        }
    }

    #[test]
    fn shipped_config_files_parse_and_validate() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        for kind in KINDS {
            let path = dir.join(format!("{}.toml", kind.name));
            let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            kind.check(&text, &path.display().to_string()).unwrap();
        }
    }
}
