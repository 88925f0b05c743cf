//! `babble babble`: record a motor-babbling dataset (thesis §2.3.2) as npz.

use std::path::PathBuf;

use babble_lab::babbling::{BabblingConfig, BabblingMode, generate};
use babble_lab::output::RunDir;
use babble_lab::plot::{LinePlot, Series, line_plot};
use clap::{Args, ValueEnum};

use crate::cmd::JointModelArg;
use crate::exit::UsageError;

/// Babbling mode on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Mode {
    /// PD control, then zero torque from the switch step on.
    ActivePassive,
    /// PD control throughout.
    Active,
}

/// `babble babble` arguments; flags override the config file, which overrides the defaults.
#[derive(Debug, Args)]
pub struct BabbleArgs {
    /// Config file (see `babble config show babbling`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Robot (`actoroid` or `pr2-like`).
    #[arg(long)]
    pub robot: Option<String>,
    /// Babble the arm of this URDF instead of `--robot` (channels, scaling and PD gains from its
    /// joints; see `babble_lab::urdf_arm`).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// End-effector link of `--urdf` (default: `ee_link`, else the single leaf of its link tree).
    #[arg(long)]
    pub ee: Option<String>,
    /// Reading of the §2.3.1 joint friction and damping: `passive-rich` (default: c and d in
    /// N cm) or `literal` (N m as printed).
    #[arg(long, value_enum)]
    pub joint_model: Option<JointModelArg>,
    /// Number of motions (thesis: 1, 2, 150).
    #[arg(long)]
    pub count: Option<usize>,
    /// Active-passive or active only.
    #[arg(long, value_enum)]
    pub mode: Option<Mode>,
    /// Switch step n of the recorded window.
    #[arg(long)]
    pub switch_step: Option<usize>,
    /// Seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output folder (default results/babble-<UTC timestamp>).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

impl BabbleArgs {
    /// The validated config: defaults, then the file, then the flags.
    fn resolve(&self) -> anyhow::Result<BabblingConfig> {
        let mut c = match &self.config {
            Some(path) => babble_lab::config::load::<BabblingConfig>(path)?,
            None => BabblingConfig::default(),
        };
        if let Some(r) = &self.robot {
            c.robot = r.clone();
        }
        if let Some(u) = &self.urdf {
            c.urdf = Some(u.clone());
        }
        if let Some(e) = &self.ee {
            c.ee = Some(e.clone());
        }
        if let Some(j) = self.joint_model {
            c.joint_model = j.into();
        }
        if let Some(n) = self.count {
            c.count = n;
        }
        if let Some(m) = self.mode {
            c.mode = match m {
                Mode::ActivePassive => BabblingMode::ActivePassive,
                Mode::Active => BabblingMode::Active,
            };
        }
        if let Some(n) = self.switch_step {
            c.switch_step = n;
        }
        if let Some(s) = self.seed {
            c.seed = s;
        }
        let origin = self.config.as_ref().map_or("command line".to_string(), |p| p.display().to_string());
        babble_lab::configs::check_config(&c, &origin)?;
        if let Some(path) = &c.urdf {
            babble_lab::babbling::robot_model(&c).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        }
        Ok(c)
    }
}

/// Runs `babble babble`.
pub fn run(args: BabbleArgs) -> anyhow::Result<()> {
    let config = args.resolve().map_err(|e| UsageError(format!("{e:#}")))?;
    let run = RunDir::create(args.out.clone().unwrap_or_else(|| RunDir::default_path("babble")))?;
    let _lock = run.lock()?;
    run.write_config(&config)?;
    let started = std::time::Instant::now();
    eprintln!("babbling: {} motions, {:?}, seed {}", config.count, config.mode, config.seed);
    let set = generate(&config)?;
    let path = run.join("babbling.npz");
    set.write_npz(&path)?;
    let joints = LinePlot {
        title: "babbling: joint angles of the first motion".into(),
        x_label: "step (0.1 s)".into(),
        y_label: "angle [rad]".into(),
        series: (0..set.scaling.channels.len().saturating_sub(3) / 3)
            .map(|j| Series {
                label: format!("q{}", j + 1),
                points: (0..set.sequences[0].steps).map(|t| (t as f64, set.sequences[0].row(t)[j])).collect(),
            })
            .collect(),
    };
    line_plot(&run.join("first_motion_angles"), &joints)?;
    eprintln!("wrote {} ({:.1} s)", path.display(), started.elapsed().as_secs_f64());
    Ok(())
}
