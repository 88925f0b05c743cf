//! `babble table dataset` and `babble table render`: the tabletop world of chapter 3 (§3.3).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use babble_lab::output::{NpzArray, write_json, write_npz};
use babble_table::outcome::success_rates;
use babble_table::protocol::{Finish, KeyPoses, Motion, Side, run_motion};
use babble_table::render::{encode_gif, encode_png, strip};
use babble_table::{ArrayValues, Outcome, TableModel, ToolKind, WorldParams};
use clap::{Args, Subcommand, ValueEnum};
use serde::Serialize;

use crate::exit::UsageError;

/// Tabletop subcommands.
#[derive(Debug, Subcommand)]
pub enum TableCommand {
    /// Run the babbling protocol (128 motions per tool) and write the dataset as npz.
    Dataset(DatasetArgs),
    /// Draw one protocol motion: the scene beside the 32 x 24 camera view (PNG strip or GIF).
    Render(RenderArgs),
}

/// Arguments of `babble table dataset`.
#[derive(Debug, Args)]
pub struct DatasetArgs {
    /// Comma-separated tools: hand, I, T, L, RL, J, |-, C (training set: I,T).
    #[arg(long, default_value = "I,T")]
    tools: String,
    /// Output npz file.
    #[arg(long)]
    out: PathBuf,
    /// Seed of all random draws (object jitter, if configured).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// World parameters as TOML (`WorldParams`; omitted fields keep the thesis defaults).
    #[arg(long)]
    config: Option<PathBuf>,
}

/// Key pose 2 choice.
#[derive(Debug, Clone, Copy, ValueEnum, Serialize)]
pub enum StretchArg {
    /// Stretch and swing left.
    Left,
    /// Stretch and swing right.
    Right,
}

/// Key pose 3 choice.
#[derive(Debug, Clone, Copy, ValueEnum, Serialize)]
pub enum FinishArg {
    /// Swing to the robot's left.
    Swing,
    /// Pull back toward the robot.
    Pull,
}

/// Arguments of `babble table render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The tool: hand, I, T, L, RL, J, |-, C.
    #[arg(long, default_value = "T")]
    tool: String,
    /// Initial object location, 0..4 (Figure 3.4-(a)).
    #[arg(long, default_value_t = 0)]
    location: usize,
    /// Touch / grasp position along the tool, 0..4 from the handle end (Figure 3.4-(b)).
    #[arg(long, default_value_t = 0)]
    touch: usize,
    /// Key pose 2 (Figure 3.4-(c)).
    #[arg(long, value_enum, default_value = "right")]
    stretch: StretchArg,
    /// Key pose 3 (Figure 3.4-(d)).
    #[arg(long, value_enum, default_value = "pull")]
    finish: FinishArg,
    /// Grasp the tool on first contact.
    #[arg(long)]
    grasp: bool,
    /// Output file: `.png` (strip of frames) or `.gif` (animation of all 30 samples).
    #[arg(long)]
    out: PathBuf,
    /// PNG strip: draw every n-th sample.
    #[arg(long, default_value_t = 3)]
    every: usize,
    /// Seed of the episode's random draws.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// World parameters as TOML.
    #[arg(long)]
    config: Option<PathBuf>,
}

/// Runs a tabletop subcommand.
pub fn run(cmd: TableCommand) -> anyhow::Result<()> {
    match cmd {
        TableCommand::Dataset(a) => dataset(a),
        TableCommand::Render(a) => render(a),
    }
}

fn usage<E: std::fmt::Display>(e: E) -> UsageError {
    UsageError(e.to_string())
}

/// The resolved configuration written next to every output.
#[derive(Debug, Serialize)]
struct ResolvedDataset<'a> {
    tools: Vec<&'static str>,
    seed: u64,
    params: &'a WorldParams,
}

fn sidecar(out: &Path) -> PathBuf {
    let mut name = out.file_name().unwrap_or_default().to_os_string();
    name.push(".config.json");
    out.with_file_name(name)
}

fn dataset(a: DatasetArgs) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let (tools, params, data) = babble_lab::tabletop::dataset(&a.tools, a.config.as_deref(), a.seed)?;
    let secs = t0.elapsed().as_secs_f64();
    let (n, s) = (data.len(), data.steps);
    let arrays = data.arrays();
    let npz: Vec<NpzArray<'_>> = arrays
        .iter()
        .map(|x| match &x.values {
            ArrayValues::F64(v) => NpzArray::f64(x.name, &x.shape, v),
            ArrayValues::I64(v) => NpzArray::i64(x.name, &x.shape, v),
        })
        .collect();
    write_npz(&a.out, &npz)?;
    let resolved =
        ResolvedDataset { tools: tools.iter().map(|t| t.name()).collect(), seed: a.seed, params: &params };
    write_json(&sidecar(&a.out), &resolved)?;
    println!("{n} motions x {s} steps in {secs:.2} s -> {}", a.out.display());
    print_outcomes(&data, &tools);
    Ok(())
}

fn print_outcomes(data: &babble_table::Dataset, tools: &[ToolKind]) {
    let grasping = success_rates(&data.motions, &data.outcomes, true);
    println!("tool  toward-robot  swing(grasp)  pull(grasp)");
    for &tool in tools {
        let rate =
            |f: Finish| grasping.iter().find(|r| r.tool == tool && r.finish == f).map_or(0.0, |r| r.rate());
        println!(
            "{:<5} {:>12.3}  {:>12.3}  {:>11.3}",
            tool.name(),
            data.toward_fraction(tool),
            rate(Finish::Swing),
            rate(Finish::Pull)
        );
    }
}

fn render(a: RenderArgs) -> anyhow::Result<()> {
    let tool = ToolKind::parse(&a.tool).map_err(usage)?;
    if a.location >= 4 || a.touch >= 4 {
        return Err(UsageError(format!(
            "--location {} / --touch {}: both must be 0..4 (Figure 3.4)",
            a.location, a.touch
        ))
        .into());
    }
    let ext = a.out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("png" | "gif")) {
        return Err(UsageError(format!("--out {}: must end in .png or .gif", a.out.display())).into());
    }
    let params = babble_lab::tabletop::world_params(a.config.as_deref(), 1)?;
    let model = TableModel::new(params).map_err(usage)?;
    let keys = KeyPoses::new(&model).map_err(usage)?;
    let motion = Motion {
        tool,
        object_location: a.location,
        touch: a.touch,
        stretch: match a.stretch {
            StretchArg::Left => Side::Left,
            StretchArg::Right => Side::Right,
        },
        finish: match a.finish {
            FinishArg::Swing => Finish::Swing,
            FinishArg::Pull => Finish::Pull,
        },
        grasp: a.grasp,
    };
    let rec = run_motion(&model, &keys, &motion, a.seed).context("running the motion")?;
    let bytes = if ext.as_deref() == Some("gif") {
        encode_gif(&model, &rec)?
    } else {
        encode_png(&strip(&model, &rec, a.every))?
    };
    std::fs::write(&a.out, bytes).with_context(|| format!("writing {}", a.out.display()))?;
    let o = Outcome::measure(&rec, model.params().protocol.toward_threshold);
    println!(
        "{} -> {}: object moved ({:+.3}, {:+.3}) m, toward robot {:+.3} m ({}), grasped at {:?}",
        tool,
        a.out.display(),
        o.displacement[0],
        o.displacement[1],
        o.toward_robot,
        if o.moved_toward_robot { "pulled" } else { "not pulled" },
        rec.grasped_at
    );
    Ok(())
}
