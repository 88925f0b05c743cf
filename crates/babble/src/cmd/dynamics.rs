//! `babble dynamics`: rigid-body dynamics of a serial arm as a JSON-lines filter.
//!
//! Each stdin line `{"q":[..],"qd":[..],"tau":[..]}` gives one output line
//! `{"qdd":[..],"ee":[x,y,z],"mass":[[..],..],"bias":[..]}`: forward dynamics, end-effector
//! origin in the root frame, mass matrix M(q) and bias = RNEA(q, q̇, 0). Rigid body only (no
//! passive joint terms, no mechanism), gravity −9.81 m/s² along the root z.

use std::io::{BufRead, BufWriter, Write};
use std::path::PathBuf;

use anyhow::Context;
use babble_sim::dynamics::RigidBodySummary;
use babble_sim::urdf::UrdfOptions;
use babble_sim::{ArmData, ArmModel, dynamics};
use clap::Args;
use serde::Deserialize;

use crate::exit::UsageError;

/// Arguments of `babble dynamics`.
#[derive(Debug, Args)]
pub struct DynamicsArgs {
    /// Serial-arm URDF (default: the shipped ACTOROID right arm, assets/actoroid_right_arm.urdf).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// End-effector link of `--urdf` (default: `ee_link`, else the single leaf of its link tree);
    /// joints off the chain to it are held at 0 clamped into their limits.
    #[arg(long, requires = "urdf")]
    pub ee: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Query {
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
}

/// Loads the model named by `--urdf` (or the shipped arm).
fn load_model(urdf: Option<&PathBuf>, ee: Option<&str>) -> anyhow::Result<ArmModel> {
    let model = match urdf {
        Some(path) => ArmModel::from_urdf_file_with(path, &UrdfOptions::with_ee(ee))
            .map_err(|e| UsageError(format!("{}: {e}", path.display())))?,
        None => ArmModel::actoroid().context("loading the shipped ACTOROID arm")?,
    };
    Ok(model.without_passive())
}

/// Answers one query ([`dynamics::summary`]).
fn answer(model: &ArmModel, data: &mut ArmData, query: &Query) -> babble_sim::Result<RigidBodySummary> {
    dynamics::summary(model, data, &query.q, &query.qd, &query.tau)
}

/// Runs the filter over stdin.
pub fn run(args: DynamicsArgs) -> anyhow::Result<()> {
    let model = load_model(args.urdf.as_ref(), args.ee.as_deref())?;
    let mut data = ArmData::new(&model);
    let stdin = std::io::stdin();
    let mut out = BufWriter::new(std::io::stdout().lock());
    for (k, line) in stdin.lock().lines().enumerate() {
        let number = k + 1;
        let line = line.with_context(|| format!("reading stdin line {number}"))?;
        if line.trim().is_empty() {
            continue;
        }
        let query: Query =
            serde_json::from_str(&line).map_err(|e| UsageError(format!("line {number}: {e}")))?;
        let reply =
            answer(&model, &mut data, &query).map_err(|e| UsageError(format!("line {number}: {e}")))?;
        serde_json::to_writer(&mut out, &reply)?;
        out.write_all(b"\n")?;
    }
    out.flush()?;
    Ok(())
}
