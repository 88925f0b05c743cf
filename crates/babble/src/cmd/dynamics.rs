//! `babble dynamics`: rigid-body dynamics of a serial arm as a JSON-lines filter.
//!
//! Each stdin line `{"q":[..],"qd":[..],"tau":[..]}` gives one output line
//! `{"qdd":[..],"ee":[x,y,z],"mass":[[..],..],"bias":[..]}`: forward dynamics, end-effector
//! origin in the root frame, mass matrix M(q) and bias = RNEA(q, q̇, 0). Rigid body only (no
//! passive joint terms, no mechanism), gravity −9.81 m/s² along the root z.

use std::io::{BufRead, BufWriter, Write};
use std::path::PathBuf;

use anyhow::Context;
use babble_sim::{ArmData, ArmModel, dynamics, kinematics};
use clap::Args;
use serde::{Deserialize, Serialize};

use crate::exit::UsageError;

/// Arguments of `babble dynamics`.
#[derive(Debug, Args)]
pub struct DynamicsArgs {
    /// Serial-arm URDF (default: the shipped ACTOROID right arm, assets/actoroid_right_arm.urdf).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Query {
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
}

#[derive(Debug, Serialize)]
struct Answer {
    qdd: Vec<f64>,
    ee: [f64; 3],
    mass: Vec<Vec<f64>>,
    bias: Vec<f64>,
}

/// Loads the model named by `--urdf` (or the shipped arm).
fn load_model(urdf: Option<&PathBuf>) -> anyhow::Result<ArmModel> {
    let model = match urdf {
        Some(path) => {
            ArmModel::from_urdf_file(path).map_err(|e| UsageError(format!("{}: {e}", path.display())))?
        }
        None => ArmModel::actoroid().context("loading the shipped ACTOROID arm")?,
    };
    Ok(model.without_passive())
}

/// Answers one query.
fn answer(model: &ArmModel, data: &mut ArmData, query: &Query) -> babble_sim::Result<Answer> {
    let mass = dynamics::crba(model, data, &query.q)?;
    let mass = (0..model.dof()).map(|r| mass.row(r).iter().copied().collect()).collect();
    let bias = dynamics::bias_forces(model, data, &query.q, &query.qd)?.as_slice().to_vec();
    let qdd = dynamics::forward_dynamics(model, data, &query.q, &query.qd, &query.tau)?.as_slice().to_vec();
    let ee = kinematics::ee_position_at(model, data, &query.q)?;
    let answer = Answer { qdd, ee: [ee.x, ee.y, ee.z], mass, bias };
    check_finite(query, &answer)?;
    Ok(answer)
}

/// Refuses an answer holding NaN or infinity (JSON would print it as `null`), naming the
/// input that produced it.
fn check_finite(query: &Query, answer: &Answer) -> babble_sim::Result<()> {
    for (field, values) in [("q", &query.q), ("qd", &query.qd), ("tau", &query.tau)] {
        if let Some(&value) = values.iter().find(|v| !v.is_finite()) {
            return Err(babble_sim::SimError::Param {
                field: field.into(),
                value,
                reason: "must be finite".into(),
            });
        }
    }
    let out = answer.qdd.iter().chain(&answer.ee).chain(answer.mass.iter().flatten()).chain(&answer.bias);
    if out.into_iter().all(|v| v.is_finite()) {
        return Ok(());
    }
    let value = query.q.iter().chain(&query.qd).chain(&query.tau).fold(0.0_f64, |m, v| m.max(v.abs()));
    Err(babble_sim::SimError::Param {
        field: "q, qd, tau".into(),
        value,
        reason: "are too large: the dynamics are not finite (NaN or infinity) for this state".into(),
    })
}

/// Runs the filter over stdin.
pub fn run(args: DynamicsArgs) -> anyhow::Result<()> {
    let model = load_model(args.urdf.as_ref())?;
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
