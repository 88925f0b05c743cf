//! `babble render`: draw an episode recorded by `babble sim` (top and front views side by side,
//! `babble_lab::arm_render`) as an animated GIF or a PNG strip of frames.
//!
//! What it reads: the joint angles `q`, `time` and (if present) `mechanism` from episode.npz,
//! and the mechanism's geometry from the episode config, by default the `config.toml` that
//! `babble sim` wrote next to it (`--config` names another). The arm is the shipped ACTOROID
//! arm, the only one `babble sim` runs.

use std::path::{Path, PathBuf};

use anyhow::Context;
use babble_lab::arm_render::{ArmEpisode, ArmRenderer, RenderParams, strip, write_gif, write_png};
use babble_lab::output::Npz;
use babble_sim::ArmModel;
use babble_sim::episode::EpisodeConfig;
use clap::{Args, ValueEnum};

use crate::exit::UsageError;

/// Frames of a PNG strip when `--every` is not given.
const PNG_STRIP_FRAMES: usize = 10;

/// Picture format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Animated GIF, one frame per drawn sample.
    Gif,
    /// One PNG with the drawn samples stacked top to bottom.
    Png,
}

impl Format {
    fn extension(self) -> &'static str {
        match self {
            Format::Gif => "gif",
            Format::Png => "png",
        }
    }
}

/// Arguments of `babble render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The episode.npz written by `babble sim`.
    #[arg(long)]
    pub episode: PathBuf,
    /// Output file (`.gif` or `.png`) or folder (default: episode.<format> beside the npz).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// gif or png (default: from the `--out` extension, else gif).
    #[arg(long, value_enum)]
    pub format: Option<Format>,
    /// Draw every N-th sample (and the last); default 1 for gif, about 10 frames for png.
    #[arg(long)]
    pub every: Option<usize>,
    /// Episode config holding the mechanism (default: config.toml beside the npz).
    #[arg(long)]
    pub config: Option<PathBuf>,
}

/// The output file and its format from `--out` and `--format`.
fn resolve_output(args: &RenderArgs) -> anyhow::Result<(PathBuf, Format)> {
    let ext = args.out.as_ref().and_then(|p| p.extension()).map(|e| e.to_string_lossy().to_lowercase());
    let from_ext = match ext.as_deref() {
        None => None,
        Some("gif") => Some(Format::Gif),
        Some("png") => Some(Format::Png),
        Some(other) => {
            return Err(UsageError(format!(
                "--out: unknown picture extension `.{other}` (use .gif or .png)"
            ))
            .into());
        }
    };
    let format = match (from_ext, args.format) {
        (Some(e), Some(f)) if e != f => {
            return Err(UsageError(format!(
                "--format {} contradicts the --out extension .{}",
                f.extension(),
                e.extension()
            ))
            .into());
        }
        (e, f) => e.or(f).unwrap_or(Format::Gif),
    };
    let file = format!("episode.{}", format.extension());
    let path = match &args.out {
        Some(p) if from_ext.is_some() => p.clone(),
        Some(dir) => dir.join(file),
        None => args.episode.parent().unwrap_or(Path::new(".")).join(file),
    };
    Ok((path, format))
}

/// The episode config: `--config`, or config.toml beside the npz.
fn load_episode_config(args: &RenderArgs) -> anyhow::Result<EpisodeConfig> {
    let path = match &args.config {
        Some(p) => p.clone(),
        None => args.episode.parent().unwrap_or(Path::new(".")).join("config.toml"),
    };
    if !path.exists() {
        return Err(UsageError(format!(
            "{}: no episode config (render needs the mechanism `babble sim` ran with); pass --config",
            path.display()
        ))
        .into());
    }
    babble_lab::config::load(&path).map_err(|e| UsageError(e.to_string()).into())
}

/// Runs `babble render`.
pub fn run(args: RenderArgs) -> anyhow::Result<()> {
    if args.every == Some(0) {
        return Err(UsageError("--every must be at least 1, got 0".into()).into());
    }
    let (out, format) = resolve_output(&args)?;
    let config = load_episode_config(&args)?;
    let npz = Npz::read(&args.episode).map_err(|e| UsageError(e.to_string()))?;
    let episode = ArmEpisode::from_npz(&npz).map_err(|e| UsageError(e.to_string()))?;
    let mechanism =
        config.mechanism.as_ref().map(|m| m.build()).transpose().map_err(|e| UsageError(e.to_string()))?;
    let model = ArmModel::actoroid().context("loading the shipped ACTOROID arm")?;
    let params = RenderParams::default();
    let gap = params.gap;
    let renderer = ArmRenderer::new(&model, mechanism, &episode, params)
        .map_err(|e| UsageError(format!("{}: {e}", args.episode.display())))?;
    let every = args.every.unwrap_or(match format {
        Format::Gif => 1,
        Format::Png => episode.len().div_ceil(PNG_STRIP_FRAMES).max(1),
    });
    let frames = renderer.frames(every);
    match format {
        Format::Gif => {
            let dt = if episode.len() > 1 { episode.time[1] - episode.time[0] } else { 0.1 };
            write_gif(&out, &frames, dt * every as f64)?;
        }
        Format::Png => write_png(&out, &strip(&frames, gap))?,
    }
    eprintln!("wrote {} ({} frames, every {every} samples)", out.display(), frames.len());
    Ok(())
}
