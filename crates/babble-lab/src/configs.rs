//! The registry of named configs: what `babble config show NAME` prints and what
//! `babble config check FILE` validates against.
//!
//! Each entry is a config struct whose `Default` is the thesis value; checking a file parses
//! it (unknown fields are errors), then runs [`check_config`]: the struct's own [`Validate`]
//! check and its memory budget ([`crate::memory`]). The commands run the same [`check_config`]
//! on their resolved config, so `config check` says "valid" exactly when the command would
//! start.
//!
//! A file names its kind by its stem (`babbling.toml`), or by the part of the stem before the
//! first `_` (`sim_crank.toml` is a `sim` config); `--kind` overrides both.

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::config::{self, ConfigError, Validate};
use crate::memory::MemoryEstimate;

/// One named config kind.
#[derive(Debug, Clone, Copy)]
pub struct ConfigKind {
    /// The name used on the command line (`babble config show babbling`).
    pub name: &'static str,
    /// One line on what it configures.
    pub about: &'static str,
    default_toml: fn() -> String,
    check: fn(&str, &str) -> Result<(), ConfigError>,
    resolve: fn(&str, &str) -> Result<serde_json::Value, ConfigError>,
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

    /// Parses and validates `text`, then returns the resolved config (every field, defaults
    /// filled in) as JSON: what a run stores in its settings (`Settings::configs`).
    pub fn resolve(&self, text: &str, origin: &str) -> Result<serde_json::Value, ConfigError> {
        (self.resolve)(text, origin)
    }
}

fn default_toml_of<T: Default + Serialize>() -> String {
    config::to_toml(&T::default())
}

/// The checks a command runs on its resolved config before any work: values, then memory.
pub fn check_config<T: Validate + MemoryEstimate>(value: &T, origin: &str) -> Result<(), ConfigError> {
    value.validate(origin)?;
    crate::memory::check(value, origin)
}

fn check_as<T: DeserializeOwned + Validate + MemoryEstimate>(
    text: &str,
    origin: &str,
) -> Result<(), ConfigError> {
    check_config(&config::parse::<T>(text, origin)?, origin)
}

fn resolve_as<T: DeserializeOwned + Serialize + Validate + MemoryEstimate>(
    text: &str,
    origin: &str,
) -> Result<serde_json::Value, ConfigError> {
    let value = config::parse::<T>(text, origin)?;
    check_config(&value, origin)?;
    serde_json::to_value(&value).map_err(|e| ConfigError::field(origin, "(config)", e.to_string()))
}

macro_rules! kind {
    ($name:literal, $about:literal, $ty:ty) => {
        ConfigKind {
            name: $name,
            about: $about,
            default_toml: default_toml_of::<$ty>,
            check: check_as::<$ty>,
            resolve: resolve_as::<$ty>,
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
    kind!(
        "training",
        "training an MTRNN on a dataset: `babble train --config` (thesis §2.2, eq. 2.4-2.6)",
        crate::training::TrainingConfig
    ),
    kind!(
        "table",
        "the tabletop world of chapter 3: `babble table --config` (arm, desk, camera, protocol; §3.3)",
        babble_table::WorldParams
    ),
    kind!(
        "explore",
        "Figure 2.12's set-up (§2.5): planar arm, S-MTRNN optimisers, teacher ratio, babbling data, eq. 2.17 \
         (`babble plan fig2.12 --config FILE`)",
        crate::experiments::fig2_12::Setup
    ),
];

impl Validate for crate::training::TrainingConfig {
    fn validate(&self, origin: &str) -> Result<(), ConfigError> {
        crate::training::TrainingConfig::validate(self, origin)
    }
}

impl Validate for babble_table::WorldParams {
    fn validate(&self, origin: &str) -> Result<(), ConfigError> {
        self.check().map_err(|e| {
            let field = match &e {
                babble_table::TableError::InvalidParameter { field, .. } => *field,
                babble_table::TableError::ImageSizeNotDivisible { .. } => "camera.render_width",
                _ => "(world)",
            };
            ConfigError::field(origin, field, e.to_string())
        })
    }
}

impl MemoryEstimate for babble_table::WorldParams {
    /// One rendered episode (`table render`); `table dataset` checks its own, larger run.
    fn memory_bytes(&self) -> f64 {
        crate::memory::TableRun { params: self, motions: 1 }.memory_bytes()
    }
    fn memory_field(&self) -> &'static str {
        "camera"
    }
}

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

/// The kind of the config file `path`: its stem, else the stem's part before the first `_`
/// (`configs/sim_crank.toml` is `sim`).
pub fn kind_of_path(path: &std::path::Path) -> Result<&'static ConfigKind, ConfigError> {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
    let prefix = stem.split('_').next().unwrap_or(stem);
    find(stem).or_else(|_| find(prefix)).map_err(|e| ConfigError {
        origin: path.display().to_string(),
        line: None,
        field: None,
        message: format!("cannot tell which config this is ({}); pass --kind", e.message),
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
    fn every_shipped_config_file_is_known_by_its_name_and_valid() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        let mut checked = Vec::new();
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().and_then(|e| e.to_str()) != Some("toml") {
                continue;
            }
            let kind = kind_of_path(&path).unwrap_or_else(|e| panic!("{e}"));
            let text = std::fs::read_to_string(&path).unwrap();
            kind.check(&text, &path.display().to_string()).unwrap_or_else(|e| panic!("{e}"));
            checked.push(kind.name);
        }
        // The four shipped files at the time of writing; a new file is checked by the loop.
        for name in ["babbling", "sim", "training", "explore"] {
            assert!(checked.contains(&name), "no configs/{name}*.toml checked: {checked:?}");
        }
        assert!(checked.len() >= 6, "{checked:?}");
    }

    #[test]
    fn the_kind_is_the_stem_or_its_part_before_an_underscore() {
        let kind = |p: &str| kind_of_path(std::path::Path::new(p)).map(|k| k.name);
        assert_eq!(kind("configs/sim_crank.toml").unwrap(), "sim");
        assert_eq!(kind("x/training.toml").unwrap(), "training");
        assert!(kind("x/crank.toml").unwrap_err().to_string().contains("pass --kind"));
    }
}
