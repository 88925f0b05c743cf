//! Experiments for babble: motor babbling, datasets and scaling, task demonstrations, training
//! pipelines, evaluation, one module per thesis figure, and the report. It joins the simulators
//! (`babble-sim`, `babble-table`) with the learning code (`babble-nn`); it never prints.
//!
//! Conventions every experiment follows live here too: [`config`] (TOML configs whose defaults
//! are the thesis values, with errors naming file, line and field) and [`output`] (run folders,
//! atomic writes, npz / CSV / JSON / JSON-lines writers) and [`plot`] (SVG + PNG figures).

pub mod arm_channels;
pub mod arm_render;
pub mod babbling;
pub mod config;
pub mod configs;
pub mod dataset;
pub mod error;
pub mod experiments;
pub mod explore;
pub mod features;
pub mod memory;
pub mod output;
pub mod plot;
pub mod reproduce;
pub mod stats;
pub mod tabletop;
pub mod taskbody;
pub mod tasks;
pub mod toolbody;
pub mod training;
pub mod urdf_arm;

pub use error::{Error, Result};
