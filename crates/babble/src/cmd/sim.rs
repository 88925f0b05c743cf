//! `babble sim`: run one scripted episode of the 7-DOF ACTOROID arm (mechanism, controller
//! schedule, drive, disturbances, noise; `babble_sim::episode::EpisodeConfig`) and write its
//! recording, task metrics and plots.
//!
//! Output folder: `config.toml` (resolved config; `babble render` reads it back),
//! `episode.npz` (every channel of `Recording::channels()` under its name: `time` and
//! `mechanism` as 1-D arrays of T samples, the others T × width), `metrics.json`,
//! `channels.{svg,png}` (joint angles) and `mechanism.{svg,png}` (the mechanism coordinate, or
//! the end-effector position without a mechanism). The metrics are
//! `babble_lab::tasks::episode`'s, counted with the tasks' own success windows.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use babble_lab::output::{NpzArray, RunDir, write_json, write_npz};
use babble_lab::plot::{LinePlot, Series, line_plot};
use babble_lab::tasks::episode::episode_metrics;
use babble_sim::episode::{EpisodeConfig, Recording, run_episode};
use babble_sim::{ArmModel, MechanismConfig};
use clap::Args;

use crate::exit::UsageError;

/// Arguments of `babble sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// Episode config (see `babble config show sim`, `configs/sim_crank.toml`).
    #[arg(long)]
    pub config: PathBuf,
    /// Simulate the arm of this URDF instead of the shipped ACTOROID arm (no mechanism; the
    /// config's `initial_q` and `gains` then have one entry per moving joint).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// End-effector link of `--urdf` (default: `ee_link`, else the single leaf of its link tree).
    #[arg(long, requires = "urdf")]
    pub ee: Option<String>,
    /// Output folder (default results/sim-<UTC timestamp>).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Loads and validates the config; every failure is a usage error naming file, line and field.
fn load_config(path: &Path) -> anyhow::Result<EpisodeConfig> {
    let config: EpisodeConfig = babble_lab::config::load(path).map_err(|e| UsageError(e.to_string()))?;
    babble_lab::configs::check_config(&config, &path.display().to_string())
        .map_err(|e| UsageError(e.to_string()))?;
    Ok(config)
}

/// The arm of `--urdf` and the config checked against its joints, or the shipped arm and the
/// config checked as above.
fn load_arm(args: &SimArgs) -> anyhow::Result<(ArmModel, EpisodeConfig)> {
    let Some(urdf) = &args.urdf else {
        let model = ArmModel::actoroid().context("loading the shipped ACTOROID arm")?;
        return Ok((model, load_config(&args.config)?));
    };
    let options = babble_sim::urdf::UrdfOptions::with_ee(args.ee.as_deref());
    let model = ArmModel::from_urdf_file_with(urdf, &options)
        .map_err(|e| UsageError(format!("{}: {e}", urdf.display())))?;
    let config: EpisodeConfig =
        babble_lab::config::load(&args.config).map_err(|e| UsageError(e.to_string()))?;
    if config.mechanism.is_some() {
        return Err(UsageError(format!(
            "{}: a mechanism needs the shipped arm (its grasp is set for the ACTOROID hand); drop it to simulate {}",
            args.config.display(),
            urdf.display()
        ))
        .into());
    }
    config.check(model.dof()).map_err(|e| {
        UsageError(format!(
            "{}: {e} (the arm of {} has {} joints)",
            args.config.display(),
            urdf.display(),
            model.dof()
        ))
    })?;
    Ok((model, config))
}

/// Runs `babble sim`.
pub fn run(args: SimArgs) -> anyhow::Result<()> {
    let (model, config) = load_arm(&args)?;
    let run = RunDir::create(args.out.clone().unwrap_or_else(|| RunDir::default_path("sim")))?;
    let _lock = run.lock()?;
    run.write_config(&config)?;
    eprintln!(
        "sim: {} s, {} mechanism, sampled every {} s",
        config.duration,
        config.mechanism.as_ref().map_or("no", mechanism_name),
        config.sample_interval
    );
    let started = Instant::now();
    let rec = run_episode(&model, &config).context("simulating the episode")?;
    let wall = started.elapsed().as_secs_f64();
    write_episode(&run.join("episode.npz"), &rec)?;
    let m = episode_metrics(&config, &rec, wall).context("measuring the episode")?;
    write_json(&run.join("metrics.json"), &m)?;
    plot_channels(&run, &rec, config.mechanism.as_ref())?;
    eprintln!(
        "wrote {} ({} samples, {wall:.1} s; max loop-closure violation {})",
        run.path().display(),
        rec.time.len(),
        m.max_loop_closure_violation_m.map_or("n/a".into(), |v| format!("{v:.2e} m"))
    );
    Ok(())
}

fn mechanism_name(m: &MechanismConfig) -> &'static str {
    match m {
        MechanismConfig::Crank(_) => "crank",
        MechanismConfig::Door(_) => "door",
        MechanismConfig::Drawer(_) => "drawer",
    }
}

/// Every channel under its name: 1-column channels as 1-D arrays, the others T × width.
fn write_episode(path: &Path, rec: &Recording) -> anyhow::Result<()> {
    let t = rec.time.len();
    let arrays: Vec<NpzArray> = rec
        .channels()
        .into_iter()
        .map(|(name, width, data)| {
            let shape = if width == 1 { vec![t] } else { vec![t, width] };
            NpzArray::f64(name, &shape, data)
        })
        .collect();
    write_npz(path, &arrays)?;
    Ok(())
}

/// Column `j` of a row-major channel of `width` columns against time.
fn series(rec: &Recording, data: &[f64], width: usize, j: usize, label: String) -> Series {
    Series {
        label,
        points: rec.time.iter().zip(data.chunks_exact(width)).map(|(t, row)| (*t, row[j])).collect(),
    }
}

/// `channels.{svg,png}` (joint angles) and `mechanism.{svg,png}`.
fn plot_channels(run: &RunDir, rec: &Recording, mechanism: Option<&MechanismConfig>) -> anyhow::Result<()> {
    let joints = LinePlot {
        title: "joint angles".into(),
        x_label: "time [s]".into(),
        y_label: "angle [rad]".into(),
        series: (0..rec.dof).map(|j| series(rec, &rec.q, rec.dof, j, format!("q{}", j + 1))).collect(),
    };
    line_plot(&run.join("channels"), &joints)?;
    let state = match mechanism {
        Some(mc) => LinePlot {
            title: format!("{} coordinate", mechanism_name(mc)),
            x_label: "time [s]".into(),
            y_label: if matches!(mc, MechanismConfig::Drawer(_)) { "s [m]" } else { "s [rad]" }.into(),
            series: vec![series(rec, &rec.mechanism, 1, 0, "s".into())],
        },
        None => LinePlot {
            title: "end-effector position (no mechanism)".into(),
            x_label: "time [s]".into(),
            y_label: "position [m]".into(),
            series: ["x", "y", "z"]
                .iter()
                .enumerate()
                .map(|(j, a)| series(rec, &rec.ee, 3, j, (*a).into()))
                .collect(),
        },
    };
    line_plot(&run.join("mechanism"), &state)?;
    Ok(())
}
