//! Figure 2.12 (§2.5.3): learning cycles until the S-MTRNN's generated motion turns the planar
//! crank 5 times or opens and closes the planar door 10 times, without babbling, after random
//! babbling and after exploratory babbling, beside two controls; plus Figure 2.13 (generated
//! mechanism angle against the teaching signal) and a map of the predicted variance before and
//! after exploration.
//!
//! Conditions (cells task x condition x seed; the babbling artefacts are shared per seed):
//! * `none`: the task learned from random weights;
//! * `random`: S-MTRNN trained on N_r = 15 random motions, then on those and 15 more random
//!   motions (30 in all);
//! * `exploratory`: the same first phase, then on the 15 random motions and the N_e = 15
//!   exploratory ones made from them by eq. 2.17 (`explore::babbling`);
//! * `duplicates` (control, issue #22): the same first phase, then on the 15 random motions and
//!   the same 15 again, no noise: "more data" without new data;
//! * `uniform` (control): as `exploratory`, with the same noise draws, but the amplitude 1 for
//!   every motion (no variance): "noisy data" without the variance's guidance.
//!
//! **Which union (babble's reading).** The thesis trains the S-MTRNN on the exploratory motions
//! after it learned the random ones (Figure 2.11) and compares with "random motor babbling
//! with the same number of motion patterns" (§2.5.3). So every babbling condition continues
//! from the same first-phase network and trains for the same iterations on 30 motions, 15 of
//! which are shared; they differ only in how the other 15 were made. The union keeps the first
//! 15 so the second phase does not forget them.
//!
//! **Set-up** ([`Setup`], config kind `explore`, defaults §2.5 where it speaks): the stiff
//! planar arm (§2.5.2.1), training half teacher-forced (teacher ratio 0.5, choice: trained
//! closed loop the S-MTRNN explains the task as noise and never learns it,
//! `examples/fig2_12_cause_probe.rs`; [`Setup::closed_loop`] keeps that reading) by gradient
//! descent with momentum (§2.5.1.1) at the rates and momenta that
//! `examples/fig2_12_momentum_probe.rs` (first babbling phase),
//! `examples/fig2_12_finetune_probe.rs -- babbling2` (second phase) and
//! `examples/fig2_12_finetune_probe.rs` (fine-tuning, from the babbled networks) chose, the
//! babbling data fixed per experiment and only the network's initial weights varying per seed
//! ("five times with different initial parameters for the neural network", §2.5.3).
//! [`Setup::earlier`] is babble's earlier set-up (flexible joints, Adam 3e-3, teacher ratio 0.5,
//! data per seed, variances in deg² clamped), `configs/explore_earlier.toml`.
//!
//! Fine-tuning (like Figure 2.6): the pre-trained weights with a fresh `Cs(0)` for the task
//! sequence, trained on the teaching signal as on babbling; the network regenerates the
//! sequence from its `Cs(0)` and the first teaching row, and the three joint-angle outputs,
//! unscaled, are the PD set points of an offline run. **First success** ([`first_success`]):
//! a check every `check_every` iterations, and after the first coarse success a replay from the
//! last failed coarse check (the trainer's state is kept, training is deterministic) checked
//! every `resolution` iterations; the result is the first fine success after the last failed
//! coarse check (choice: a success that a later coarse check no longer shows is not searched
//! for). A cell that has not succeeded by the cap is *censored* there: the reduction treats it
//! with Kaplan–Meier medians and the log-rank test (`crate::stats`). **Transfer** per cell: the
//! task's NLL and closed-loop joint-angle error at iteration 0 and the relative change of the
//! weights from the start of fine-tuning to its first success (or the cap).

use std::path::{Path, PathBuf};
use std::time::Instant;

use babble_nn::mtrnn::{Batch, InferenceConfig, TrainConfig, Trainable, Trainer};
use babble_nn::optim::OptimiserConfig;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::config::ConfigError;
use crate::config::Validate;
use crate::dataset::SequenceSet;
use crate::error::{Error, Result};
use crate::explore::babbling::{
    self, ExplorationConfig, MotionPlan, PlanarBabblingConfig, VarianceUnits, motions_changed, noisy_plans,
    plan_change_deg,
};
use crate::explore::planar::PlanarConfig;
use crate::explore::tasks::{PlanarExecution, PlanarTask, PlanarTaskKind, execute_offline, teaching_signal};
use crate::explore::variance::{
    JOINT_ANGLES, SmtrnnTraining, Unit, adam, fresh_smtrnn, momentum, sequence_means, teacher_forced_mode,
    train_smtrnn, trained_variance, unseen_variance, with_more_sequences,
};
use crate::memory::MemoryEstimate;
use crate::output::{read_json, write_csv_text, write_json};
use crate::plot::{Bar, BarPlot, LinePlot, Series, bar_plot, line_plot, success_label};
use crate::reproduce::{
    Cell, Claim, Context, Event, Evidence, Experiment, Reduced, Settings, Verdict, typed_results, verdict,
    weakest,
};
use crate::stats::{
    Correlation, Observation, RateComparison, compare_censored, compare_rates, kaplan_meier, mean, median,
    spearman, std_dev,
};
use crate::training::{
    Flow, Schedule, TrainedModel, TrainingConfig, fine_tune_start, relative_weight_change, run_loop,
    scored_values,
};

/// A condition of Figure 2.12.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Condition {
    /// Direct learning from random weights.
    None,
    /// After random babbling (15 + 15 random motions).
    Random,
    /// After exploratory babbling (15 random + 15 exploratory motions).
    Exploratory,
    /// Control: the 15 random motions twice, no noise.
    Duplicates,
    /// Control: 15 random + the same motions with eq. 2.17's noise at amplitude 1 for all.
    Uniform,
}

impl Condition {
    /// All conditions, in the figure's order (the thesis's three, then the controls).
    pub const ALL: [Condition; 5] =
        [Self::None, Self::Random, Self::Exploratory, Self::Duplicates, Self::Uniform];

    /// The id used in cells and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Random => "random",
            Self::Exploratory => "exploratory",
            Self::Duplicates => "duplicates",
            Self::Uniform => "uniform",
        }
    }

    /// Parses [`Condition::name`].
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Whether its second babbling phase is made by adding noise to the random motions.
    pub fn is_noisy(self) -> bool {
        matches!(self, Self::Exploratory | Self::Uniform)
    }
}

/// The two tasks, in the figure's order.
pub(crate) const TASKS: [PlanarTaskKind; 2] = [PlanarTaskKind::Crank, PlanarTaskKind::Door];

fn task_name(kind: PlanarTaskKind) -> &'static str {
    match kind {
        PlanarTaskKind::Crank => "crank",
        PlanarTaskKind::Door => "door",
    }
}

/// Where the babbling data's random draws come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BabblingData {
    /// One babbling set for the whole experiment, drawn from this seed; only the network's
    /// initial weights vary with the cell's seed (§2.5.3).
    Fixed {
        /// Seed of the babbling motions and of eq. 2.17's noise draws.
        seed: u64,
    },
    /// Each cell seed draws its own babbling and noise (babble's earlier set-up).
    PerSeed,
}

impl BabblingData {
    /// The data seed of cell seed `seed`.
    pub fn seed(self, seed: u64) -> u64 {
        match self {
            Self::Fixed { seed } => seed,
            Self::PerSeed => seed,
        }
    }
}

/// The set-up of Figure 2.12 (config kind `explore`). Defaults: §2.5 where it speaks,
/// "(choice)" where it is silent (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Setup {
    /// The planar arm. Default: stiff joints (no k, d, c), joints 2, 4, 6 moving (§2.5.2.1).
    pub planar: PlanarConfig,
    /// Optimiser of the first babbling phase (the 15 random motions). Default gradient descent
    /// with momentum (§2.5.1.1 names the method; rate and momentum (choice) from
    /// `examples/fig2_12_momentum_probe.rs`, see [`Setup::default`]).
    pub babbling_optimiser: OptimiserConfig,
    /// Optimiser of the second babbling phase (the 30 motions of the union). Default the same
    /// method at its own rate (choice, issue #22: at the first phase's rate the second phase
    /// undid the first; `examples/fig2_12_finetune_probe.rs -- babbling2`, see
    /// [`Setup::default`]).
    pub second_babbling_optimiser: OptimiserConfig,
    /// Optimiser of fine-tuning on the task. Default the same method, momentum 0.9, at rate
    /// 1e-6 (choice: [`choose_fine_tuning`] on `examples/fig2_12_finetune_probe.rs`'s runs from
    /// the babbled and the fresh networks, see [`Setup::default`]).
    pub fine_tune_optimiser: OptimiserConfig,
    /// Teacher ratio `r` of the training input, `x = r T + (1 − r) y` (babbling and
    /// fine-tuning). Default 0.5 (choice, issue #22; [`teacher_forced_mode`]): eq. 2.13 is how
    /// the thesis *generates* offline, and it does not say what enters the network while it
    /// learns. Measured (`examples/fig2_12_cause_probe.rs`, fresh network, 10,000 iterations,
    /// `docs/runs/fig2.12-explore-v2/cause_probe.txt`): trained closed loop (`r = 0`) the
    /// S-MTRNN explains the whole task as noise, its predicted joint variance equal to its
    /// closed-loop joint MSE equal to the signal's own variance (crank 2.6e-2, Adam 3e-3), at
    /// an NLL (-2.5) no better than a predictor that knows each channel's mean and variance
    /// (-2.2), and no run (momentum or Adam, 8 of 8) completes either task; at `r = 0.5`
    /// momentum 3e-6 / 0.5 completes both (8500) and Adam 3e-3 both (4000, 2000). 0 (closed
    /// loop) stays selectable: [`Setup::closed_loop`], `configs/explore_closed_loop.toml`.
    pub teacher_ratio: f64,
    /// Where the babbling data comes from. Default fixed, seed 0 (§2.5.3 varies only the
    /// network's initial parameters).
    pub babbling_data: BabblingData,
    /// Eq. 2.17: σ² = 15 deg², Gaussian noise, variances in scaled units (`explore::babbling`).
    /// Its `seed` is not used here: the noise is drawn from the babbling data's seed.
    pub exploration: ExplorationConfig,
}

impl Default for Setup {
    /// The thesis's set-up (§2.5: stiff arm, momentum descent) at teacher ratio 0.5 (choice,
    /// [`Setup::teacher_ratio`]). Rates and momenta (choice) by probes at that ratio, stiff
    /// arm, data seed 0, network seed 0 (issue #22; the closed-loop probes behind
    /// [`Setup::closed_loop`] are in `docs/results.md`):
    /// * first babbling phase, `examples/fig2_12_momentum_probe.rs -- babbling 10000 r=0.5 3e-6
    ///   1e-5 3e-5 1e-4` (rule: the lowest final NLL): 3e-6 / 0.9 -1.440 (best), 1e-5 / 0.5
    ///   -1.230, 3e-5 / 0.5 -1.194, 3e-6 / 0.5 -0.994; at momentum 0.9 from 1e-5 up it ends
    ///   at +0.50..+0.89 (`docs/runs/fig2.12-explore-v2/cause_probe.txt`, part 3);
    /// * second babbling phase (30 motions), `examples/fig2_12_finetune_probe.rs -- babbling2`,
    ///   network seeds 0-4, random and uniform, rule [`choose_second_babbling`]: 3e-6 / 0.5
    ///   (worst final NLL -1.050; the first phase ends at -1.36..-1.44), 1.5e-6 / 0.9 -1.022;
    ///   at the first phase's own 3e-6 / 0.9 it undoes the first (worst +0.607), as 3e-5 did
    ///   closed loop (`babbling2_probe_teacher05.txt`);
    /// * fine-tuning, `examples/fig2_12_finetune_probe.rs` (rule [`choose_fine_tuning`],
    ///   `finetune_probe_teacher05.txt`): 1e-6 / 0.5, the only setting with no diverged run;
    ///   door none / random / exploratory succeed at 6770 / 2150 / 5960 by 10,000, no crank
    ///   run does (the babbled networks turn the crank 29 and 163 times, too fast); at 3e-6 /
    ///   0.5 the babbled door/random weights blow up (> 100x), at 1e-5 the babbled crank runs
    ///   diverge or blow up too;
    /// * its gradient clipping, the same probe at 1e-6 / 0.5 over the five conditions and both
    ///   tasks to the 30,000 cap with global-norm clips none, 1e5, 1e4, 1e3
    ///   (`finetune_probe_clip.txt`, same rule): a clip of **1e5**, 8 of 10 first successes and
    ///   no divergence; unclipped also 8 but door/uniform's weights blow up (relative change
    ///   1.9e17), 1e4 4 of 10, 1e3 3 of 10 (the tighter clips bind all the time: lower NLL, but
    ///   the crank's generated motion stops at 0.2-0.7 turns).
    fn default() -> Self {
        Self {
            planar: PlanarConfig::default(),
            babbling_optimiser: momentum(3e-6, 0.9),
            second_babbling_optimiser: momentum(3e-6, 0.5),
            fine_tune_optimiser: OptimiserConfig { clip_norm: Some(1e5), ..momentum(1e-6, 0.5) },
            teacher_ratio: 0.5,
            babbling_data: BabblingData::Fixed { seed: 0 },
            exploration: ExplorationConfig::default(),
        }
    }
}

/// One fine-tuning run of the rate probe (`examples/fig2_12_finetune_probe.rs`): a task and
/// condition fine-tuned at one (rate, momentum) up to the probe's cap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProbeRun {
    /// Learning rate of the momentum descent (weights and initial states).
    pub learning_rate: f64,
    /// Momentum.
    pub momentum: f64,
    /// Global gradient-norm clipping ([`OptimiserConfig::clip_norm`]); `None` = none.
    pub clip_norm: Option<f64>,
    /// The condition whose start network was fine-tuned.
    pub condition: Condition,
    /// First success ([`first_success`]); `None` if none by the cap.
    pub success: Option<usize>,
    /// NLL per scored value (eq. 2.16) at the last check; `None` if training diverged (a
    /// non-finite loss stopped it).
    pub final_nll: Option<f64>,
    /// Relative weight change from the start to the last check ([`Transfer::weight_change`]).
    pub weight_change: f64,
}

/// A probe run whose weights grew by more than this factor (relative change) counts as
/// diverged even if its loss stayed finite (choice: from fresh weights the crank at 1e-5 / 0.5
/// grew them 8e11-fold in 10,000 iterations and the door at 3e-5 / 0.5 345-fold, while the other
/// finite fresh runs change them 1.8- to 17.5-fold).
pub const PROBE_DIVERGED_WEIGHT_CHANGE: f64 = 100.0;

impl ProbeRun {
    /// Whether the run diverged: a non-finite loss, or weights grown past
    /// [`PROBE_DIVERGED_WEIGHT_CHANGE`].
    pub fn diverged(&self) -> bool {
        self.final_nll.is_none_or(|l| !l.is_finite())
            || self.weight_change.is_nan()
            || self.weight_change > PROBE_DIVERGED_WEIGHT_CHANGE
    }

    /// The run's optimiser: momentum descent at its rate and momentum, with its clipping.
    pub fn optimiser(&self) -> OptimiserConfig {
        OptimiserConfig { clip_norm: self.clip_norm, ..momentum(self.learning_rate, self.momentum) }
    }
}

/// A probe run read back from one line of `examples/fig2_12_finetune_probe.rs`'s table
/// (`task condition rate momentum [clip=C] | success or - | NLL at 0, last, min | weight change |
/// ...`, or `... | diverged: <error> | ...`); `None` for any other line.
pub fn parse_probe_line(line: &str) -> Option<ProbeRun> {
    let fields: Vec<&str> = line.split(" | ").collect();
    let head: Vec<&str> = fields.first()?.split(' ').collect();
    let (learning_rate, momentum) = (head.get(2)?.parse().ok()?, head.get(3)?.parse().ok()?);
    let condition = Condition::parse(head.get(1)?)?;
    let clip_norm = match head.get(4) {
        Some(c) => Some(c.strip_prefix("clip=")?.parse().ok()?),
        None => None,
    };
    let run = ProbeRun {
        learning_rate,
        momentum,
        clip_norm,
        condition,
        success: None,
        final_nll: None,
        weight_change: f64::NAN,
    };
    if fields.get(1)?.starts_with("diverged") {
        return Some(run);
    }
    Some(ProbeRun {
        success: fields[1].parse().ok(),
        final_nll: fields.get(2)?.split(' ').nth(1)?.parse().ok(),
        weight_change: fields.get(3)?.parse().ok()?,
        ..run
    })
}

/// The fine-tuning probe's rule (issue #22): among the (rate, momentum, clipping) settings none
/// of whose runs diverged ([`ProbeRun::diverged`], any task or condition, fresh weights
/// included), the one with the most first successes over all its runs; ties (also "no success
/// anywhere") go to the lowest mean final NLL over the runs from babbled networks (every
/// condition but `none`), then to the smaller rate, then to no clipping. `None` if every
/// setting diverged somewhere.
pub fn choose_fine_tuning(runs: &[ProbeRun]) -> Option<OptimiserConfig> {
    let key = |r: &ProbeRun| (r.learning_rate, r.momentum, r.clip_norm);
    let mut settings: Vec<&ProbeRun> = Vec::new();
    for r in runs {
        if !settings.iter().any(|s| key(s) == key(r)) {
            settings.push(r);
        }
    }
    let score = |setting: &ProbeRun| {
        let of: Vec<&ProbeRun> = runs.iter().filter(|r| key(r) == key(setting)).collect();
        let babbled: Vec<f64> =
            of.iter().filter(|r| r.condition != Condition::None).filter_map(|r| r.final_nll).collect();
        let nll = if babbled.is_empty() { f64::INFINITY } else { mean(&babbled) };
        (of.iter().any(|r| r.diverged()), of.iter().filter(|r| r.success.is_some()).count(), nll)
    };
    // No clipping sorts first; a smaller clip norm is a stronger change.
    let clip_rank = |c: Option<f64>| c.map_or(f64::NEG_INFINITY, |c| -c);
    settings
        .iter()
        .map(|s| (*s, score(s)))
        .filter(|(_, (diverged, _, _))| !diverged)
        .min_by(|(a, (_, sa, na)), (b, (_, sb, nb))| {
            sb.cmp(sa)
                .then(na.total_cmp(nb))
                .then(a.learning_rate.total_cmp(&b.learning_rate))
                .then(clip_rank(a.clip_norm).total_cmp(&clip_rank(b.clip_norm)))
        })
        .map(|(s, _)| s.optimiser())
}

/// One run of the second-phase probe (`examples/fig2_12_finetune_probe.rs -- babbling2`): a
/// condition and network seed trained on the union at one (rate, momentum).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SecondPhaseRun {
    /// Learning rate.
    pub learning_rate: f64,
    /// Momentum.
    pub momentum: f64,
    /// NLL per scored value at the end; `None` if training diverged.
    pub final_nll: Option<f64>,
}

/// A second-phase probe run read back from one line of its table (`condition seed rate momentum
/// | NLL at 100, min, at the end | s`, or `... | diverged: <error> | s`); `None` for any other
/// line.
pub fn parse_second_phase_line(line: &str) -> Option<SecondPhaseRun> {
    let fields: Vec<&str> = line.split(" | ").collect();
    let head: Vec<&str> = fields.first()?.split(' ').collect();
    Condition::parse(head.first()?)?;
    head.get(1)?.parse::<u64>().ok()?;
    let (learning_rate, momentum) = (head.get(2)?.parse().ok()?, head.get(3)?.parse().ok()?);
    let body = fields.get(1)?;
    let final_nll =
        if body.starts_with("diverged") { None } else { Some(body.split(' ').nth(2)?.parse().ok()?) };
    Some(SecondPhaseRun { learning_rate, momentum, final_nll })
}

/// The second-phase probe's rule (issue #22: the phase must not undo the first): among the
/// (rate, momentum) settings none of whose runs diverged (a non-finite loss), the one whose
/// worst final NLL over the conditions and seeds is the lowest; ties to the smaller rate.
/// `None` if every setting diverged somewhere.
pub fn choose_second_babbling(runs: &[SecondPhaseRun]) -> Option<(f64, f64)> {
    let mut settings: Vec<(f64, f64)> = Vec::new();
    for r in runs {
        if !settings.contains(&(r.learning_rate, r.momentum)) {
            settings.push((r.learning_rate, r.momentum));
        }
    }
    let worst = |&(lr, mu): &(f64, f64)| -> Option<f64> {
        runs.iter()
            .filter(|r| r.learning_rate == lr && r.momentum == mu)
            .map(|r| r.final_nll.filter(|l| l.is_finite()))
            .try_fold(f64::NEG_INFINITY, |w, l| Some(w.max(l?)))
    };
    settings
        .iter()
        .filter_map(|s| Some((*s, worst(s)?)))
        .min_by(|(a, wa), (b, wb)| wa.total_cmp(wb).then(a.0.total_cmp(&b.0)))
        .map(|(s, _)| s)
}

impl Setup {
    /// The closed-loop reading (teacher ratio 0: eq. 2.13 read as the training input), the
    /// default before the issue-#22 cause probe: babbling momentum 3e-5 / 0.5, fine-tuning
    /// 1e-6 / 0.9 (their probes, closed loop), and the second phase at the rate
    /// [`choose_second_babbling`] picks from the closed-loop second-phase table
    /// (`docs/runs/fig2.12-explore-v2/babbling2_probe.txt`: 1e-5 / 0.5).
    pub fn closed_loop() -> Self {
        Self {
            teacher_ratio: 0.0,
            babbling_optimiser: momentum(3e-5, 0.5),
            second_babbling_optimiser: momentum(1e-5, 0.5),
            fine_tune_optimiser: momentum(1e-6, 0.9),
            ..Self::default()
        }
    }

    /// babble's set-up before issue #22: the flexible-joint arm (velocities scaled from ±16 rad/s),
    /// Adam 3e-3 and teacher ratio 0.5
    /// for babbling and fine-tuning, babbling data per seed, eq. 2.17's variances in deg² with
    /// the amplitude clamped at 0.
    pub fn earlier() -> Self {
        Self {
            planar: PlanarConfig { stiff_joints: false, velocity_bound: 16.0, ..PlanarConfig::default() },
            babbling_optimiser: adam(3e-3),
            second_babbling_optimiser: adam(3e-3),
            fine_tune_optimiser: adam(3e-3),
            teacher_ratio: 0.5,
            babbling_data: BabblingData::PerSeed,
            exploration: ExplorationConfig {
                units: VarianceUnits::Deg2Clamped,
                ..ExplorationConfig::default()
            },
        }
    }

    /// Refuses impossible values, naming the field.
    pub fn validate(&self, origin: &str) -> std::result::Result<(), ConfigError> {
        self.planar.validate(origin)?;
        self.exploration.validate(origin)?;
        if !(0.0..=1.0).contains(&self.teacher_ratio) {
            return Err(ConfigError::field(
                origin,
                "teacher_ratio",
                format!("must be in [0, 1], got {}", self.teacher_ratio),
            ));
        }
        for (field, o) in [
            ("babbling_optimiser", &self.babbling_optimiser),
            ("second_babbling_optimiser", &self.second_babbling_optimiser),
            ("fine_tune_optimiser", &self.fine_tune_optimiser),
        ] {
            o.check().map_err(|e| ConfigError::field(origin, field, e.to_string()))?;
        }
        Ok(())
    }
}

impl Validate for Setup {
    fn validate(&self, origin: &str) -> std::result::Result<(), ConfigError> {
        Setup::validate(self, origin)
    }
}

impl MemoryEstimate for Setup {
    /// A few 11-channel sequences and one S-MTRNN: far below any machine (a constant 64 MB).
    fn memory_bytes(&self) -> f64 {
        64e6
    }
    fn memory_field(&self) -> &'static str {
        "planar"
    }
}

/// The config kind of [`Setup`] in a run's settings (`--config explore.toml`).
pub(crate) const SETUP_KIND: &str = "explore";

/// Sizes of a run. [`Sizes::full`] is the thesis protocol; [`Sizes::quick`] is CI-sized.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sizes {
    /// Seeds per task and condition. Full 5 (§2.5.3).
    pub seeds: usize,
    /// Random motions N_r (and exploratory N_e). Full 15 (§2.5.2.2).
    pub babbling_count: usize,
    /// S-MTRNN iterations on the random motions, and again on the union. Full 10,000
    /// (babble's; the thesis gives none).
    pub babbling_iterations: usize,
    /// Fine-tuning cap; a cell not done by then is censored. Full 30,000 (babble's; the
    /// thesis's slowest mean is in the thousands).
    pub max_iterations: usize,
    /// Coarse closed-loop check every K iterations. Full 250 (babble's; the thesis does not say).
    pub check_every: usize,
    /// Resolution of the search back to the first success \[iterations\]. Full 10 (babble's:
    /// fine enough for the thesis's Figure 2.13 counts 2350 and 3540).
    pub resolution: usize,
    /// Crank turns. Full 5 (§2.5.2.3).
    pub crank_turns: usize,
    /// Door cycles. Full 10 (§2.5.2.3).
    pub door_cycles: usize,
    /// The set-up (config kind `explore`).
    pub setup: Setup,
}

impl Sizes {
    /// The thesis's protocol with `setup`.
    pub fn full_with(setup: Setup) -> Self {
        Self {
            seeds: 5,
            babbling_count: 15,
            babbling_iterations: 10_000,
            max_iterations: 30_000,
            check_every: 250,
            resolution: 10,
            crank_turns: 5,
            door_cycles: 10,
            setup,
        }
    }

    /// The thesis's protocol.
    pub fn full() -> Self {
        Self::full_with(Setup::default())
    }

    /// CI-sized with `setup`: 1 seed, 1 crank turn and 1 door cycle (the thesis's speeds), 2000
    /// babbling iterations per phase, cap 6000 checked every 250, searched back every 50.
    pub fn quick_with(setup: Setup) -> Self {
        Self {
            seeds: 1,
            babbling_iterations: 2000,
            max_iterations: 6000,
            resolution: 50,
            crank_turns: 1,
            door_cycles: 1,
            ..Self::full_with(setup)
        }
    }

    /// CI-sized with the thesis's set-up.
    pub fn quick() -> Self {
        Self::quick_with(Setup::default())
    }

    /// Sizes for `settings` (`--seeds` overrides the seed count; an `explore` config, if the
    /// run has one, the set-up).
    pub fn for_settings(settings: &Settings) -> Result<Self> {
        let setup: Setup = settings.config(SETUP_KIND)?.unwrap_or_default();
        let base = if settings.quick { Self::quick_with(setup) } else { Self::full_with(setup) };
        Ok(Self { seeds: settings.seeds_or(base.seeds), ..base })
    }

    /// Refuses sizes that cannot run, naming the field.
    pub fn validate(&self, origin: &str) -> std::result::Result<(), ConfigError> {
        self.setup.validate(origin)?;
        for (field, v) in [
            ("check_every", self.check_every),
            ("resolution", self.resolution),
            ("max_iterations", self.max_iterations),
            ("babbling_count", self.babbling_count),
        ] {
            if v == 0 {
                return Err(ConfigError::field(origin, field, "must be at least 1, got 0"));
            }
        }
        Ok(())
    }

    /// The planar task at these sizes.
    pub fn task(&self, kind: PlanarTaskKind) -> PlanarTask {
        match kind {
            PlanarTaskKind::Crank => PlanarTask { repetitions: self.crank_turns, ..PlanarTask::crank() },
            PlanarTaskKind::Door => PlanarTask { repetitions: self.door_cycles, ..PlanarTask::door() },
        }
    }

    /// Random babbling of cell seed `seed`, motions `first..first + babbling_count`.
    pub fn babbling(&self, seed: u64, first: u64) -> PlanarBabblingConfig {
        PlanarBabblingConfig {
            count: self.babbling_count,
            seed: self.setup.babbling_data.seed(seed),
            first_index: first,
            planar: self.setup.planar.clone(),
            ..Default::default()
        }
    }

    /// S-MTRNN training of the second babbling phase (on the union), network seed `seed`: as
    /// [`Sizes::smtrnn`] with [`Setup::second_babbling_optimiser`].
    pub fn smtrnn_second(&self, seed: u64) -> SmtrnnTraining {
        SmtrnnTraining { optimiser: self.setup.second_babbling_optimiser.clone(), ..self.smtrnn(seed) }
    }

    /// S-MTRNN training of the first babbling phase, network seed `seed`.
    pub fn smtrnn(&self, seed: u64) -> SmtrnnTraining {
        let mut t = SmtrnnTraining {
            iterations: self.babbling_iterations,
            optimiser: self.setup.babbling_optimiser.clone(),
            teacher_ratio: self.setup.teacher_ratio,
            ..Default::default()
        };
        t.init.seed = seed;
        t
    }

    /// Eq. 2.17's parameters for cell seed `seed` (noise drawn from the data seed).
    pub fn exploration(&self, seed: u64) -> ExplorationConfig {
        ExplorationConfig { seed: self.setup.babbling_data.seed(seed), ..self.setup.exploration.clone() }
    }
}

/// Trains the first phase (15 random motions) of `seed`: set, plans and model, cached.
fn first_phase(
    ctx: &Context<'_>,
    sizes: &Sizes,
    seed: u64,
) -> Result<(SequenceSet, Vec<MotionPlan>, TrainedModel)> {
    let (b, t) = (sizes.babbling(seed, 0), sizes.smtrnn(seed));
    let (dir, cached) = ctx.cache.get_or_compute("fig2_12-random15", &(&b, &t), |dir| {
        let plans = babbling::random_plans(&b)?;
        let set = babbling::execute_plans(&b, &plans)?;
        let (model, curve) = train_smtrnn(fresh_smtrnn(&set, &t)?, &set, &t)?;
        set.write_npz(&dir.join("babbling.npz"))?;
        write_json(&dir.join("plans.json"), &plans)?;
        write_json(&dir.join("curve.json"), &curve)?;
        model.save(&dir.join("model"))
    })?;
    ctx.progress.event(Event::Artefact { name: "fig2_12-random15", cached });
    Ok((
        SequenceSet::read_npz(&dir.join("babbling.npz"))?,
        read_json(&dir.join("plans.json"))?,
        TrainedModel::load(&dir.join("model"))?,
    ))
}

/// The union of two sets with one scaling.
fn union(a: &SequenceSet, b: &SequenceSet) -> SequenceSet {
    SequenceSet {
        scaling: a.scaling.clone(),
        sequences: a.sequences.iter().chain(&b.sequences).cloned().collect(),
    }
}

/// What the exploratory artefact records about the variance (for the map and the tests).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct VarianceRecord {
    /// Per-step mean joint-angle variance \[deg²\] of the 15 random motions under the
    /// first-phase network (learned `Cs(0)`).
    pub random_before: Vec<Vec<f64>>,
    /// The same for the 15 exploratory motions under the first-phase network (inferred `Cs(0)`).
    pub exploratory_before: Vec<Vec<f64>>,
    /// All 30 motions under the second-phase network (learned `Cs(0)`).
    pub union_after: Vec<Vec<f64>>,
}

/// What a noisy second phase (`exploratory`, `uniform`) did to the random motions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct NoiseRecord {
    /// Per-sequence mean predicted joint-angle variance v_i, in the units of eq. 2.17's reading
    /// (`ExplorationConfig::units`), under the first-phase network.
    pub variances: Vec<f64>,
    /// The amplitude a_i per motion (1 for `uniform`).
    pub amplitudes: Vec<f64>,
    /// Mean |change| of the commanded angles per motion \[deg\].
    pub plan_change_deg: Vec<f64>,
    /// How many noisy motions' recordings differ from their source's (the cells'
    /// `exploratory_motions_changed`).
    pub motions_changed: usize,
}

fn second_phase_key(sizes: &Sizes, condition: Condition, seed: u64) -> impl Serialize + '_ {
    (
        sizes.babbling(seed, 0),
        sizes.smtrnn(seed),
        sizes.exploration(seed),
        condition,
        sizes.smtrnn_second(seed),
    )
}

/// The second-phase network of a babbling `condition` for `seed`, cached, and its noise record
/// (`None` for the noiseless conditions).
fn second_phase(
    ctx: &Context<'_>,
    sizes: &Sizes,
    condition: Condition,
    seed: u64,
) -> Result<(TrainedModel, Option<NoiseRecord>)> {
    let name = format!("fig2_12-{}-union", condition.name());
    let key = second_phase_key(sizes, condition, seed);
    let (dir, cached) = ctx.cache.get_or_compute(&name, &key, |dir| {
        let (set_a, plans_a, model_a) = first_phase(ctx, sizes, seed)?;
        let (second, noise) = second_set(sizes, condition, seed, (&set_a, &plans_a, &model_a))?;
        if let Some(record) = noise {
            write_json(&dir.join("noise.json"), &record)?;
        }
        let all = union(&set_a, &second);
        let t = sizes.smtrnn_second(seed);
        let start = with_more_sequences(&model_a, second.sequences.len(), &t.init);
        let (model, curve) = train_smtrnn(start, &all, &t)?;
        if condition == Condition::Exploratory {
            let record = variance_map_record(&model_a, &set_a, &second, &model, &all)?;
            write_json(&dir.join("variance.json"), &record)?;
        }
        all.write_npz(&dir.join("babbling.npz"))?;
        write_json(&dir.join("curve.json"), &curve)?;
        model.save(&dir.join("model"))
    })?;
    ctx.progress.event(Event::Artefact { name: &name, cached });
    let noise = if condition.is_noisy() { Some(read_json(&dir.join("noise.json"))?) } else { None };
    Ok((TrainedModel::load(&dir.join("model"))?, noise))
}

/// The 15 motions a babbling `condition` adds in the second phase to the first phase's
/// (set, plans, network), and the noisy conditions' noise record.
fn second_set(
    sizes: &Sizes,
    condition: Condition,
    seed: u64,
    (set_a, plans_a, model_a): (&SequenceSet, &[MotionPlan], &TrainedModel),
) -> Result<(SequenceSet, Option<NoiseRecord>)> {
    Ok(match condition {
        Condition::Exploratory | Condition::Uniform => {
            let (set_n, record) = noisy_motions(sizes, condition, seed, set_a, plans_a, model_a)?;
            (set_n, Some(record))
        }
        Condition::Duplicates => (set_a.clone(), None),
        _ => (babbling::random_babbling(&sizes.babbling(seed, sizes.babbling_count as u64))?, None),
    })
}

/// The second babbling phase of `condition` and `seed` as [`second_phase`] trains it, but with
/// `optimiser` instead of the set-up's second-phase optimiser (the first phase keeps the set-up's,
/// from `ctx`'s cache), not cached: its curve (`(iterations, NLL per scored value)` every 100
/// iterations), or the error that stopped it. For probes (`examples/fig2_12_finetune_probe.rs
/// -- babbling2 ...`).
pub fn second_phase_curve(
    ctx: &Context<'_>,
    sizes: &Sizes,
    condition: Condition,
    seed: u64,
    optimiser: &OptimiserConfig,
) -> Result<Vec<(usize, f64)>> {
    if condition == Condition::None {
        return Err(Error::data("second babbling phase", "the condition `none` does not babble"));
    }
    let (set_a, plans_a, model_a) = first_phase(ctx, sizes, seed)?;
    let (second, _) = second_set(sizes, condition, seed, (&set_a, &plans_a, &model_a))?;
    let all = union(&set_a, &second);
    let t = SmtrnnTraining { optimiser: optimiser.clone(), ..sizes.smtrnn_second(seed) };
    let start = with_more_sequences(&model_a, second.sequences.len(), &t.init);
    Ok(train_smtrnn(start, &all, &t)?.1)
}

/// Eq. 2.17 on the first-phase motions (`exploratory`: amplitudes from the predicted variance;
/// `uniform`: amplitude 1), the noisy plans executed.
fn noisy_motions(
    sizes: &Sizes,
    condition: Condition,
    seed: u64,
    set_a: &SequenceSet,
    plans_a: &[MotionPlan],
    model_a: &TrainedModel,
) -> Result<(SequenceSet, NoiseRecord)> {
    let exploration = sizes.exploration(seed);
    let unit = if exploration.units.in_deg2() { Unit::Deg2 } else { Unit::Scaled };
    let v = sequence_means(&trained_variance(model_a, set_a, unit)?);
    let a = match condition {
        Condition::Uniform => babbling::uniform_amplitudes(plans_a.len()),
        _ => babbling::amplitudes(&exploration, &v)?,
    };
    let b = sizes.babbling(seed, sizes.babbling_count as u64);
    let plans_n = noisy_plans(&exploration, plans_a, &a, &b.planar.moving_limits()?);
    let set_n = babbling::execute_plans(&b, &plans_n)?;
    let record = NoiseRecord {
        variances: v,
        amplitudes: a,
        plan_change_deg: plans_a.iter().zip(&plans_n).map(|(o, n)| plan_change_deg(n, o)).collect(),
        motions_changed: motions_changed(set_a, &set_n),
    };
    Ok((set_n, record))
}

/// The variance map's data: deg² before (first phase) and after (second phase) exploration.
fn variance_map_record(
    model_a: &TrainedModel,
    set_a: &SequenceSet,
    set_e: &SequenceSet,
    model: &TrainedModel,
    all: &SequenceSet,
) -> Result<VarianceRecord> {
    Ok(VarianceRecord {
        random_before: trained_variance(model_a, set_a, Unit::Deg2)?,
        exploratory_before: unseen_variance(model_a, set_e, &InferenceConfig::default(), Unit::Deg2)?,
        union_after: trained_variance(model, all, Unit::Deg2)?,
    })
}

/// The exploratory artefact's variance record for `seed` (computes it if needed).
pub(crate) fn variance_record(ctx: &Context<'_>, sizes: &Sizes, seed: u64) -> Result<VarianceRecord> {
    second_phase(ctx, sizes, Condition::Exploratory, seed)?;
    let name = "fig2_12-exploratory-union";
    let key = second_phase_key(sizes, Condition::Exploratory, seed);
    let (dir, _) = ctx.cache.get_or_compute(name, &key, |_| Ok(()))?;
    read_json(&dir.join("variance.json"))
}

/// The teaching signal of `task` (cached) and the demonstration's mechanism angles.
fn teaching(ctx: &Context<'_>, sizes: &Sizes, task: &PlanarTask) -> Result<(SequenceSet, Vec<f64>)> {
    let planar = &sizes.setup.planar;
    let (dir, cached) = ctx.cache.get_or_compute("fig2_12-teaching", &(task, planar), |dir| {
        let (set, demo) = teaching_signal(task, planar)?;
        if !task.succeeded(&demo.score) {
            return Err(Error::data(
                "planar teaching signal",
                format!(
                    "the demonstration itself fails: {} of {} repetitions",
                    demo.score.count, task.repetitions
                ),
            ));
        }
        set.write_npz(&dir.join("teaching.npz"))?;
        write_json(&dir.join("mechanism.json"), &demo.recording.mechanism)
    })?;
    ctx.progress.event(Event::Artefact { name: "fig2_12-teaching", cached });
    Ok((SequenceSet::read_npz(&dir.join("teaching.npz"))?, read_json(&dir.join("mechanism.json"))?))
}

/// Generates the teaching sequence closed loop from initial state 0 and runs its joint angles
/// offline on the task.
pub fn execute_generated(
    task: &PlanarTask,
    planar: &PlanarConfig,
    model: &TrainedModel,
    teaching: &SequenceSet,
) -> Result<PlanarExecution> {
    let steps = teaching.sequences.first().map_or(0, |s| s.steps);
    let targets: Vec<[f64; 3]> = model
        .offline_targets(teaching, steps, 3, "planar teaching signal")?
        .into_iter()
        .map(|row| [row[0], row[1], row[2]])
        .collect();
    execute_offline(task, planar, &targets)
}

/// One closed-loop check.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// Iterations done.
    pub iteration: usize,
    /// Negative log-likelihood per scored value (eq. 2.16) of the last iteration.
    pub loss: f64,
    /// Completed turns or cycles.
    pub count: usize,
    /// Crank: fractional turns; door: largest angle \[deg\].
    pub progress: f64,
}

/// How fine-tuning ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FineTuneOutcome {
    /// First success ([`first_success`]); `None` = not by the cap (censored).
    pub success_iteration: Option<usize>,
    /// The coarse check that first succeeded (`success_iteration` is at most this).
    pub coarse_success_iteration: Option<usize>,
    /// Wall time of the learning cycle (training, checks and the search back) \[s\].
    pub seconds: f64,
    /// Every check, coarse and fine, in the order run.
    pub checks: Vec<Check>,
    /// Mechanism angle of the last check's run \[rad\].
    pub last_mechanism: Vec<f64>,
    /// Transfer: the task at iteration 0 and the weights' change.
    pub transfer: Transfer,
    /// Audit M7-b/c: the generated trace at the check nearest Figure 2.13's iteration.
    pub trace_at_figure: Option<TraceAtFigure>,
}

/// Audit M7-b/c: what the generated mechanism trace does at the check nearest Figure 2.13's
/// iteration (2350 crank, 3540 door; [`figure_2_13_iterations`]) among the checks a cell ran
/// (a cell that succeeded earlier has its last check nearest).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TraceAtFigure {
    /// The check's iteration.
    pub iteration: usize,
    /// Crank: reversals of the crank angle's direction ([`crank_reversals`]); door: `None`.
    pub crank_reversals: Option<usize>,
    /// Door: least-squares slope of the per-cycle peak opening angle \[deg per cycle\]
    /// ([`door_peak_slope_deg`]); crank: `None`. The claim counts |slope| below
    /// [`DOOR_SLOPE_TIE_DEG`] as a tie.
    pub door_peak_slope_deg: Option<f64>,
}

/// A reversal of the crank's direction counts once the angle has moved back by this much from
/// its last extreme \[deg\] (choice: the demonstration turns 1.5° a sample, so PD ripple and
/// solver noise stay far below it, while the thesis's "forward and reverse rotation
/// repeatedly" (§2.5.3) swings through tens of degrees).
pub const REVERSAL_HYSTERESIS_DEG: f64 = 5.0;

/// Reversals of direction of `angle` \[rad\] with [`REVERSAL_HYSTERESIS_DEG`]: a move of the
/// hysteresis from the last extreme in the other direction is one reversal (the first move
/// sets the direction and is not one).
pub fn crank_reversals(angle: &[f64]) -> usize {
    let h = REVERSAL_HYSTERESIS_DEG.to_radians();
    let Some(&first) = angle.first() else { return 0 };
    let (mut dir, mut lo, mut hi, mut n) = (0i8, first, first, 0);
    for &a in angle {
        match dir {
            0 if a - lo >= h => (dir, hi) = (1, a),
            0 if hi - a >= h => (dir, lo) = (-1, a),
            0 => (lo, hi) = (lo.min(a), hi.max(a)),
            1 if hi - a >= h => (dir, lo, n) = (-1, a, n + 1),
            1 => hi = hi.max(a),
            _ if a - lo >= h => (dir, hi, n) = (1, a, n + 1),
            _ => lo = lo.min(a),
        }
    }
    n
}

/// Least-squares slope of the peak angle of each cycle of `steps_per_cycle` samples of `angle`
/// \[rad\], against the cycle's index \[deg per cycle\]; `None` with fewer than 2 whole cycles.
pub fn door_peak_slope_deg(angle: &[f64], steps_per_cycle: usize) -> Option<f64> {
    let peaks: Vec<f64> = angle
        .chunks_exact(steps_per_cycle.max(1))
        .map(|c| c.iter().copied().fold(f64::NEG_INFINITY, f64::max).to_degrees())
        .collect();
    if peaks.len() < 2 {
        return None;
    }
    let xs: Vec<f64> = (0..peaks.len()).map(|k| k as f64).collect();
    let (mx, my) = (mean(&xs), mean(&peaks));
    let sxy: f64 = xs.iter().zip(&peaks).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    Some(sxy / sxx)
}

/// A door's per-cycle peak-angle slope within this of 0 is a tie, left out of the sign test as
/// sign tests leave out zero differences \[deg per cycle\] (choice: a door opened to the same
/// travel limit every cycle has a slope of ~1e-9 from rounding, measured on door/none/seed0 at
/// full size; 0.01 deg per cycle is 0.1° over the 10 cycles, against the thesis's visibly
/// shrinking opening).
pub const DOOR_SLOPE_TIE_DEG: f64 = 0.01;

/// The [`TraceAtFigure`] of `task`'s generated `mechanism` trace at check `iteration`.
pub fn trace_summary(task: &PlanarTask, iteration: usize, mechanism: &[f64]) -> TraceAtFigure {
    let crank = task.kind == PlanarTaskKind::Crank;
    TraceAtFigure {
        iteration,
        crank_reversals: crank.then(|| crank_reversals(mechanism)),
        door_peak_slope_deg: if crank {
            None
        } else {
            door_peak_slope_deg(mechanism, task.steps_per_repetition)
        },
    }
}

/// How much of the task the starting network already has, and how far fine-tuning moved it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Transfer {
    /// NLL per scored value (eq. 2.16) of the teaching signal at iteration 0, under the
    /// training input (teacher ratio).
    pub initial_nll: f64,
    /// Mean squared error of the closed-loop generated joint angles against the teaching
    /// signal at iteration 0 (scaled units, rows 1..).
    pub initial_joint_mse: f64,
    /// `‖w − w₀‖ / ‖w₀‖` over the weights and biases (not the initial states) from the start
    /// of fine-tuning to its first success, or to the cap.
    pub weight_change: f64,
}

/// Where a search for the first success ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct Search {
    /// First fine success after the last failed coarse check; `None` if no check succeeded.
    pub success: Option<usize>,
    /// The first coarse check that succeeded.
    pub coarse: Option<usize>,
}

/// Trains `state` up to `cap` iterations, checking every `coarse` iterations; after the first
/// coarse success at iteration `c`, restores the state of the last failed check `c − coarse`
/// and replays, checking every `resolution` iterations, until the first success (module docs).
/// `train(state, n)` runs `n` iterations and returns the last loss; `check(state, iteration,
/// loss)` says whether the task succeeds. On return `state` is at the success (or the cap).
/// The replay must reproduce the coarse success (training is deterministic): if it does not,
/// this is an error naming the iterations.
pub(crate) fn first_success<S: Clone>(
    state: &mut S,
    cap: usize,
    coarse: usize,
    resolution: usize,
    mut train: impl FnMut(&mut S, usize) -> Result<f64>,
    mut check: impl FnMut(&S, usize, f64) -> Result<bool>,
) -> Result<Search> {
    let (coarse, resolution) = (coarse.max(1), resolution.max(1));
    let mut done = 0;
    while done < cap {
        let n = coarse.min(cap - done);
        let snapshot = state.clone();
        let loss = train(state, n)?;
        if !check(state, done + n, loss)? {
            done += n;
            continue;
        }
        let end = done + n;
        if resolution >= n {
            return Ok(Search { success: Some(end), coarse: Some(end) });
        }
        *state = snapshot;
        while done < end {
            let m = resolution.min(end - done);
            let loss = train(state, m)?;
            done += m;
            if check(state, done, loss)? {
                return Ok(Search { success: Some(done), coarse: Some(end) });
            }
        }
        return Err(Error::data(
            "first-success search",
            format!("the replay of iterations {}..{end} did not reproduce the success at {end}", end - n),
        ));
    }
    Ok(Search { success: None, coarse: None })
}

/// Closed-loop joint-angle MSE (scaled) of `model` regenerating `teaching` from `Cs(0)` of 0.
fn joint_mse(model: &TrainedModel, teaching: &SequenceSet) -> Result<f64> {
    let scaled = teaching.scaled();
    let (seq, steps, dims) = (&scaled[0], teaching.sequences[0].steps, teaching.scaling.dims());
    let g = babble_nn::mtrnn::generate(
        &model.model,
        &model.params,
        babble_nn::mtrnn::InitialState::Sequence(0),
        &seq[..dims],
        steps,
    )?;
    let n = (JOINT_ANGLES * steps.saturating_sub(1)).max(1) as f64;
    let sum: f64 = (1..steps)
        .map(|t| (0..JOINT_ANGLES).map(|j| (g.outputs.row(t)[j] - seq[t * dims + j]).powi(2)).sum::<f64>())
        .sum();
    Ok(sum / n)
}

/// Fine-tunes `start` on `teaching` until the generated motion succeeds on `task`
/// ([`first_success`] at the sizes' coarse check and resolution).
pub fn fine_tune_until_success(
    start: TrainedModel,
    teaching: &SequenceSet,
    task: &PlanarTask,
    sizes: &Sizes,
    mut on_check: impl FnMut(&Check),
) -> Result<FineTuneOutcome> {
    let clock = Instant::now();
    let planar = &sizes.setup.planar;
    let batch = Batch::new(&start.model, &crate::training::nn_sequences(teaching, 0))?;
    let scored = scored_values(&batch);
    let tc = TrainConfig {
        optimiser: sizes.setup.fine_tune_optimiser.clone(),
        input_mode: teacher_forced_mode(sizes.setup.teacher_ratio, start.model.n_io()),
        trainable: Trainable::All,
        ..TrainConfig::default()
    };
    let trainer = Trainer::new(&start.model, start.params.clone(), tc)?;
    // The loss an iteration returns is the one before its update: iteration 0's, on a copy.
    let initial_nll = trainer.clone().iterate(&batch)? / scored;
    let initial_joint_mse = joint_mse(&start, teaching)?;
    let mut current = start.clone();
    let (mut checks, mut last) = (Vec::new(), Vec::new());
    let figure = figure_2_13_iterations(task.kind);
    let mut at_figure: Option<TraceAtFigure> = None;
    let search = first_success(
        &mut (trainer, 0usize),
        sizes.max_iterations,
        sizes.check_every,
        sizes.resolution,
        |(t, at), n| {
            let schedule = Schedule { done: *at, max_iterations: *at + n, every: n, stop_below: None };
            let ended = run_loop(t, &batch, scored, &schedule, |_| Ok(Flow::Continue))?;
            *at += n;
            Ok(ended.loss)
        },
        |(t, _), iteration, loss| {
            current.params.clone_from(t.params());
            let run = execute_generated(task, planar, &current, teaching)?;
            let check = Check { iteration, loss, count: run.score.count, progress: run.score.progress };
            on_check(&check);
            checks.push(check);
            if at_figure.is_none_or(|a| iteration.abs_diff(figure) < a.iteration.abs_diff(figure)) {
                at_figure = Some(trace_summary(task, iteration, &run.recording.mechanism));
            }
            last = run.recording.mechanism;
            Ok(task.succeeded(&run.score))
        },
    )?;
    let weight_change = relative_weight_change(&current.params, &start.params);
    Ok(FineTuneOutcome {
        success_iteration: search.success,
        coarse_success_iteration: search.coarse,
        seconds: clock.elapsed().as_secs_f64(),
        checks,
        last_mechanism: last,
        transfer: Transfer { initial_nll, initial_joint_mse, weight_change },
        trace_at_figure: at_figure,
    })
}

/// What a cell of `condition` fine-tunes, as [`Fig2_12::run_cell`] makes it: the task at
/// `sizes`, its teaching signal, and the network the fine-tuning starts from (`none`: fresh
/// weights of network seed `seed`; a babbling condition: its second-phase network with a
/// fresh `Cs(0)` for the task). The babbling networks and the teaching signal are computed
/// into `ctx`'s cache if it lacks them. For probes of the fine-tuning
/// (`examples/fig2_12_finetune_probe.rs`).
pub fn cell_start(
    ctx: &Context<'_>,
    sizes: &Sizes,
    kind: PlanarTaskKind,
    condition: Condition,
    seed: u64,
) -> Result<(PlanarTask, SequenceSet, TrainedModel)> {
    let (task, teaching, start, _) = start_with_noise(ctx, sizes, kind, condition, seed)?;
    Ok((task, teaching, start))
}

/// [`cell_start`] and the noisy conditions' noise record.
fn start_with_noise(
    ctx: &Context<'_>,
    sizes: &Sizes,
    kind: PlanarTaskKind,
    condition: Condition,
    seed: u64,
) -> Result<(PlanarTask, SequenceSet, TrainedModel, Option<NoiseRecord>)> {
    let task = sizes.task(kind);
    let (teaching, _) = teaching(ctx, sizes, &task)?;
    let mut tune = TrainingConfig { preset: "ch2-smtrnn".into(), ..TrainingConfig::default() };
    tune.init.seed = seed;
    let (start, noise) = match condition {
        Condition::None => (fresh_smtrnn(&teaching, &sizes.smtrnn(seed))?, None),
        c => {
            let (model, noise) = second_phase(ctx, sizes, c, seed)?;
            (fine_tune_start(&model, &teaching, &tune)?, noise)
        }
    };
    Ok((task, teaching, start, noise))
}

/// Figure 2.12.
#[derive(Debug, Clone, Copy, Default)]
pub struct Fig2_12;

fn cell_params(cell: &Cell) -> Result<(PlanarTaskKind, Condition, u64)> {
    let task = match cell.params["task"].as_str() {
        Some("crank") => PlanarTaskKind::Crank,
        Some("door") => PlanarTaskKind::Door,
        other => return Err(Error::data(&cell.id, format!("unknown task {other:?}"))),
    };
    let name = cell.text("condition");
    let condition =
        Condition::parse(name).ok_or_else(|| Error::data(&cell.id, format!("unknown condition `{name}`")))?;
    Ok((task, condition, cell.seed()?))
}

impl Experiment for Fig2_12 {
    fn id(&self) -> &'static str {
        "fig2.12"
    }
    fn title(&self) -> &'static str {
        "planar crank and door: learning cycles without, after random and after exploratory babbling, \
         with the duplicates and uniform-noise controls"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        // Earlier set-up, 3 conditions: 561 s of cell time for 5 seeds on an idle machine
        // (c28c42f), about 19 s a cell; 5 conditions and the search back: ~25 s a cell.
        let seeds = Sizes::for_settings(settings).map_or(5, |s| s.seeds) as f64;
        if settings.quick { 150.0 } else { 2.0 * 5.0 * 25.0 * seeds }
    }
    fn cells(&self, settings: &Settings) -> Result<Vec<Cell>> {
        let sizes = Sizes::for_settings(settings)?;
        sizes.validate(SETUP_KIND).map_err(|e| Error::data("fig2.12 set-up", e.to_string()))?;
        let mut cells = Vec::new();
        // Seed-major, so that a partial (resumable) full run covers every task and condition.
        for s in 0..sizes.seeds as u64 {
            for task in TASKS {
                for c in Condition::ALL {
                    cells.push(Cell {
                        id: format!("{}/{}/seed{s}", task_name(task), c.name()),
                        params: json!({"task": task_name(task), "condition": c.name(), "seed": s}),
                    });
                }
            }
        }
        Ok(cells)
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        let sizes = Sizes::for_settings(ctx.settings)?;
        let (kind, condition, seed) = cell_params(cell)?;
        let (task, teaching, start, noise) = start_with_noise(ctx, &sizes, kind, condition, seed)?;
        let cap = sizes.max_iterations as f64;
        let outcome = fine_tune_until_success(start, &teaching, &task, &sizes, |c| {
            let msg =
                format!("iteration {}, NLL {:.4}, {} done ({:.2})", c.iteration, c.loss, c.count, c.progress);
            ctx.progress.event(Event::CellProgress {
                experiment: "fig2.12",
                cell: &cell.id,
                fraction: c.iteration as f64 / cap,
                message: &msg,
            });
        })?;
        Ok(json!({
            "task": task_name(kind),
            "condition": condition.name(),
            "seed": seed,
            "success": outcome.success_iteration.is_some(),
            "iterations": outcome.success_iteration.unwrap_or(sizes.max_iterations),
            "coarse_iterations": outcome.coarse_success_iteration,
            "seconds": outcome.seconds,
            "initial_nll": outcome.transfer.initial_nll,
            "initial_joint_mse": outcome.transfer.initial_joint_mse,
            "weight_change": outcome.transfer.weight_change,
            "exploratory_motions_changed": noise.as_ref().map(|n| n.motions_changed),
            "noise_amplitudes": noise.as_ref().map(|n| &n.amplitudes),
            "trace_at_figure": outcome.trace_at_figure,
            "checks": outcome.checks,
            "last_mechanism": if seed == 0 { json!(outcome.last_mechanism) } else { Value::Null },
        }))
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        let sizes = Sizes::for_settings(ctx.settings)?;
        let typed: Vec<(&Cell, CellResult)> = typed_results(results)?;
        let group = |task: &str, c: Condition| -> Vec<&CellResult> {
            typed.iter().map(|(_, r)| r).filter(|r| r.task == task && r.condition == c).collect()
        };
        let mut summary = json!({"sizes": sizes});
        let mut reduced = Reduced::default();
        let mut changed_min: Option<usize> = None;
        for kind in TASKS {
            let t = task_name(kind);
            let mut bars = Vec::new();
            for c in Condition::ALL {
                let g = group(t, c);
                summary[t][c.name()] = condition_summary(&g);
                let it: Vec<f64> = g.iter().map(|r| r.iterations as f64).collect();
                let rate = mean(&g.iter().map(|r| f64::from(u8::from(r.success))).collect::<Vec<_>>());
                bars.push(Bar {
                    label: success_label(c.name(), rate),
                    mean: mean(&it),
                    spread: std_dev(&it),
                });
            }
            let changed =
                group(t, Condition::Exploratory).iter().filter_map(|r| r.exploratory_motions_changed).min();
            summary[t]["exploratory_motions_changed_min"] = json!(changed);
            changed_min = match (changed_min, changed) {
                (Some(a), Some(b)) => Some(a.min(b)),
                (a, b) => a.or(b),
            };
            comparisons(&mut summary[t], &|c| group(t, c));
            summary[t]["transfer_spearman_initial_joint_mse_vs_iterations"] =
                json!(transfer_correlation(&|c| group(t, c)));
            let plot = BarPlot {
                title: format!("{t}: learning cycles to success (cap {})", sizes.max_iterations),
                y_label: "iterations (mean ± s.d. over seeds)".into(),
                bars,
            };
            reduced.figures.push(relative(dir, &bar_plot(&dir.join(format!("fig2_12_{t}")), &plot)?[1]));
            if let Some(plot) = ctx.figure_unless_on_record(angle_plot(ctx, &sizes, kind, results, dir))? {
                reduced.figures.push(relative(dir, &plot));
            }
            let groups = Condition::ALL.map(|c| group(t, c));
            let (claims, goals) = claims_for(kind, &sizes, &groups, ctx.settings.quick);
            reduced.claims.extend(claims);
            reduced.goals.extend(goals);
        }
        summary["exploratory_motions_changed_min"] = json!(changed_min);
        summary["exploratory_motions"] = json!(sizes.babbling_count);
        write_json(&dir.join("summary.json"), &summary)?;
        write_cells_csv(&dir.join("cells.csv"), results)?;
        let variance = variance_record(ctx, &sizes, 0).and_then(|v| variance_map(&v, dir));
        if let Some(map) = ctx.figure_unless_on_record(variance)? {
            reduced.figures.push(relative(dir, &map));
        }
        Ok(reduced)
    }
}

/// One condition's summary: counts, censoring, medians and transfer.
fn condition_summary(g: &[&CellResult]) -> Value {
    let it: Vec<f64> = g.iter().map(|r| r.iterations as f64).collect();
    let rate = mean(&g.iter().map(|r| f64::from(u8::from(r.success))).collect::<Vec<_>>());
    let secs: Vec<f64> = g.iter().map(|r| r.seconds).collect();
    let of = |f: fn(&CellResult) -> Option<f64>| -> Vec<f64> { g.iter().filter_map(|r| f(r)).collect() };
    let med = |v: Vec<f64>| if v.is_empty() { Value::Null } else { json!(median(&v)) };
    json!({
        "seeds": it.len(),
        "success_rate": rate,
        "censored": g.iter().filter(|r| !r.success).count(),
        "iterations_median": kaplan_meier(&iteration_observations(g)).median(),
        "iterations_median_capped": median(&it),
        "iterations_mean": mean(&it),
        "iterations_std": std_dev(&it),
        "seconds_mean": mean(&secs),
        "initial_nll_median": med(of(|r| r.initial_nll)),
        "initial_joint_mse_median": med(of(|r| r.initial_joint_mse)),
        "weight_change_median": med(of(|r| r.weight_change)),
    })
}

/// Log-rank comparisons of exploratory against random and the controls, and of random
/// against none (does babbling transfer at all?), into `out`.
fn comparisons<'a>(out: &mut Value, group: &dyn Fn(Condition) -> Vec<&'a CellResult>) {
    let obs = |c: Condition| iteration_observations(&group(c));
    let pairs = [
        ("exploratory_vs_random", Condition::Exploratory, Condition::Random),
        ("exploratory_vs_uniform", Condition::Exploratory, Condition::Uniform),
        ("exploratory_vs_duplicates", Condition::Exploratory, Condition::Duplicates),
        ("random_vs_none", Condition::Random, Condition::None),
    ];
    for (name, a, b) in pairs {
        let cmp = compare_censored(&obs(a), &obs(b));
        out[format!("reduction_{name}")] = json!(cmp.reduction);
        out[format!("p_value_log_rank_{name}")] = json!(cmp.p());
        if name == "exploratory_vs_random" {
            out["reduction_exploratory_vs_random_ci95"] = json!(cmp.ci.map(|c| [c.low, c.high]));
        }
    }
}

/// Does a babbled start that is closer to the task learn it faster? Spearman's rank correlation
/// ([`spearman`]) between the closed-loop joint MSE at iteration 0 and the first-success
/// iteration (a failed cell at the cap) over the cells of every babbled condition; `None`
/// with fewer than three cells that record the MSE.
fn transfer_correlation<'a>(group: &dyn Fn(Condition) -> Vec<&'a CellResult>) -> Option<Correlation> {
    let babbled: Vec<&CellResult> =
        Condition::ALL.into_iter().filter(|&c| c != Condition::None).flat_map(group).collect();
    let (mse, iterations): (Vec<f64>, Vec<f64>) =
        babbled.iter().filter_map(|r| r.initial_joint_mse.map(|m| (m, r.iterations as f64))).unzip();
    spearman(&mse, &iterations)
}

/// The fields of a cell's result that `reduce` scores, read back typed ([`typed_results`]): a
/// missing or mistyped field is an error naming the cell. `checks` and `last_mechanism` are
/// not read here (the angle plot reads the latter from seed 0's result). The transfer fields
/// are optional so that cells of the earlier set-up still reduce.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct CellResult {
    /// `crank` or `door`.
    pub task: String,
    /// Babbling condition.
    pub condition: Condition,
    /// Seed.
    pub seed: u64,
    /// Whether the task succeeded by the cap (else the cell is censored at the cap).
    pub success: bool,
    /// First success ([`first_success`]), or the cap.
    pub iterations: usize,
    /// Wall time of the learning cycle \[s\] (a failed cell's: its capped run's).
    pub seconds: f64,
    /// Transfer: NLL per scored value at iteration 0.
    #[serde(default)]
    pub initial_nll: Option<f64>,
    /// Transfer: closed-loop joint-angle MSE (scaled) at iteration 0.
    #[serde(default)]
    pub initial_joint_mse: Option<f64>,
    /// Transfer: relative weight change during fine-tuning.
    #[serde(default)]
    pub weight_change: Option<f64>,
    /// Noisy conditions: how many of the noisy motions differ from their source.
    #[serde(default)]
    pub exploratory_motions_changed: Option<usize>,
    /// Audit M7-b/c: the generated trace at the check nearest Figure 2.13's iteration; `None`
    /// in cells written before it was recorded (their rows 2.13-b/c are inconclusive).
    #[serde(default)]
    pub trace_at_figure: Option<TraceAtFigure>,
}

/// Learning cycles to success, failures censored at the cap.
fn iteration_observations(g: &[&CellResult]) -> Vec<Observation> {
    g.iter().map(|r| Observation::capped(r.iterations as f64, r.success)).collect()
}

/// Wall time to success, failures censored at their capped run's time.
fn time_observations(g: &[&CellResult]) -> Vec<Observation> {
    g.iter().map(|r| Observation::capped(r.seconds, r.success)).collect()
}

/// Figure 2.13-style: the mechanism angle of each condition's last run (seed 0) against the
/// teaching signal's.
fn angle_plot(
    ctx: &Context<'_>,
    sizes: &Sizes,
    kind: PlanarTaskKind,
    results: &[(Cell, Value)],
    dir: &Path,
) -> Result<PathBuf> {
    let task = sizes.task(kind);
    let (_, teaching_angle) = teaching(ctx, sizes, &task)?;
    let dt = task.sample_interval;
    let to_series = |label: String, a: &[f64]| Series {
        label,
        points: a.iter().enumerate().map(|(k, v)| (k as f64 * dt, v.to_degrees())).collect(),
    };
    let mut series = vec![to_series("teaching signal".into(), &teaching_angle)];
    for (_, r) in results.iter().filter(|(_, r)| r["task"] == task_name(kind) && r["seed"] == 0) {
        let angles: Vec<f64> = r["last_mechanism"]
            .as_array()
            .map_or_else(Vec::new, |a| a.iter().filter_map(Value::as_f64).collect());
        let label = format!("{} (iteration {})", r["condition"].as_str().unwrap_or("?"), r["iterations"]);
        series.push(to_series(label, &angles));
    }
    let plot = LinePlot {
        title: format!("{}: generated motion vs teaching signal (seed 0, Fig. 2.13)", task_name(kind)),
        x_label: "time [s]".into(),
        y_label: format!("{} angle [deg]", task_name(kind)),
        series,
    };
    Ok(line_plot(&dir.join(format!("fig2_13_{}", task_name(kind))), &plot)?[1].clone())
}

/// The variance map: per-step predicted joint-angle variance (log10 deg²) of every babbling
/// sequence, before (first-phase network) and after (second-phase network) exploration.
fn variance_map(record: &VarianceRecord, dir: &Path) -> Result<PathBuf> {
    let before: Vec<Vec<f64>> =
        record.random_before.iter().chain(&record.exploratory_before).cloned().collect();
    crate::explore::map::heat_map(
        &dir.join("variance_map"),
        "predicted joint-angle variance, log10 deg² (rows: 15 random then 15 exploratory motions)",
        &[("before exploration", &before), ("after exploration", &record.union_after)],
    )
}

/// The thesis's learning-cycle reduction \[%\] and mean wall times \[s\] (none, random,
/// exploratory) of `kind` (§2.5.3).
fn thesis_numbers(kind: PlanarTaskKind) -> (f64, [f64; 3]) {
    match kind {
        PlanarTaskKind::Crank => (87.2, [2650.2, 2453.0, 273.5]),
        PlanarTaskKind::Door => (75.0, [2130.7, 1916.3, 535.0]),
    }
}

/// The run's setting in a few words, for the "ours" column.
fn setting(kind: PlanarTaskKind, sizes: &Sizes, quick: bool) -> String {
    if quick {
        format!(
            "quick: {} seed(s), {} turn(s)/cycle(s), cap {}, babbling {} iterations per phase",
            sizes.seeds,
            if kind == PlanarTaskKind::Crank { sizes.crank_turns } else { sizes.door_cycles },
            sizes.max_iterations,
            sizes.babbling_iterations
        )
    } else {
        format!(
            "full: {} seeds, cap {} (censored), checks every {} searched back to {}",
            sizes.seeds, sizes.max_iterations, sizes.check_every, sizes.resolution
        )
    }
}

/// The thesis claims of one task (learning cycles; wall time, full size only) and babble's
/// goal on wall time; `groups` are the cells of [`Condition::ALL`], in order.
fn claims_for(
    kind: PlanarTaskKind,
    sizes: &Sizes,
    groups: &[Vec<&CellResult>; 5],
    quick: bool,
) -> (Vec<Claim>, Vec<Claim>) {
    let (thesis_red, thesis_secs) = thesis_numbers(kind);
    let t = task_name(kind);
    let [none, ra, ex, _, _] = groups;
    let mut claims = vec![fewer_cycles_claim(
        kind,
        sizes,
        quick,
        (ex, ra),
        "random babbling",
        (format!("{thesis_red} % fewer, t-test p < 0.05 (§2.5.3, Fig. 2.12)"), thesis_red / 100.0),
    )];
    // Audit M6: Figure 2.12's bars, for which the text gives no number (qualitative).
    claims.push(fewer_cycles_claim(
        kind,
        sizes,
        quick,
        (ex, none),
        "no babbling",
        ("fewer (Fig. 2.12's bars; the text gives no number) (§2.5.3)".into(), 0.0),
    ));
    if quick {
        // Quick runs are a different protocol (1 turn or cycle, small cap): no time claims.
        return (claims, Vec::new());
    }
    claims.push(by_thesis_iterations_claim(kind, sizes, groups));
    claims.push(trace_claim(kind, sizes, groups));
    let secs: Vec<f64> =
        groups[..3].iter().map(|g| mean(&g.iter().map(|r| r.seconds).collect::<Vec<_>>())).collect();
    let time = compare_censored(&time_observations(ex), &time_observations(ra));
    let thesis_time = 1.0 - thesis_secs[2] / thesis_secs[1];
    let evidence =
        Evidence::new(time.reduction, thesis_time, "log-rank", time.p(), 0.05, time.n).with_ci(time.ci);
    claims.push(Claim::scored(
        format!("{t}: exploratory babbling learns in less wall time than random babbling"),
        format!(
            "{} s vs {} s, {:.1} % less ({:.1}x faster) (§2.5.3)",
            thesis_secs[2],
            thesis_secs[1],
            100.0 * thesis_time,
            thesis_secs[1] / thesis_secs[2]
        ),
        format!(
            "{:.1} s vs {:.1} s, {:.1} % less ({})",
            secs[2],
            secs[1],
            100.0 * time.reduction,
            setting(kind, sizes, quick)
        ),
        &evidence,
        &format!(
            ">= {:.1} % less wall time (failures censored at their capped run's time in the test)",
            100.0 * thesis_time
        ),
    ));
    let none_time = compare_censored(&time_observations(ex), &time_observations(&groups[0]));
    let thesis_none_time = 1.0 - thesis_secs[2] / thesis_secs[0];
    let evidence =
        Evidence::new(none_time.reduction, thesis_none_time, "log-rank", none_time.p(), 0.05, none_time.n)
            .with_ci(none_time.ci);
    claims.push(Claim::scored(
        format!("{t}: exploratory babbling learns in less wall time than no babbling"),
        format!(
            "{} s vs {} s, {:.1} % less (§2.5.3)",
            thesis_secs[2],
            thesis_secs[0],
            100.0 * thesis_none_time
        ),
        format!(
            "{:.1} s vs {:.1} s, {:.1} % less ({})",
            secs[2],
            secs[0],
            100.0 * none_time.reduction,
            setting(kind, sizes, quick)
        ),
        &evidence,
        &format!(
            ">= {:.1} % less wall time (failures censored at their capped run's time in the test)",
            100.0 * thesis_none_time
        ),
    ));
    let below = secs.iter().zip(&thesis_secs).all(|(o, t)| *o * 10.0 <= *t);
    let goal = Claim {
        claim: format!("{t}: wall time of the learning cycle (none / random / exploratory)"),
        thesis: format!(
            "10x below the thesis's {} / {} / {} s on an i7-4790 (§2.5.3)",
            thesis_secs[0], thesis_secs[1], thesis_secs[2]
        ),
        ours: format!("{:.1} / {:.1} / {:.1} s ({})", secs[0], secs[1], secs[2], setting(kind, sizes, quick)),
        verdict: if below { Verdict::Reproduced } else { Verdict::NotReproduced },
        rule: "met (\"reproduced\") if every mean is at least 10x below the thesis's (babble's goal, not a \
               thesis claim); a failed cell's time is that of its capped run"
            .into(),
        test: "none (a target on means)".into(),
        cells: None,
    };
    (claims, vec![goal])
}

/// Exploratory babbling against `other` (named `other_name`) in learning cycles: log-rank on
/// the cycles, failures censored at the cap; `thesis` is the thesis's column and its reduction
/// (0 for a qualitative claim).
fn fewer_cycles_claim(
    kind: PlanarTaskKind,
    sizes: &Sizes,
    quick: bool,
    (ex, other): (&[&CellResult], &[&CellResult]),
    other_name: &str,
    (thesis, size): (String, f64),
) -> Claim {
    let cmp = compare_censored(&iteration_observations(ex), &iteration_observations(other));
    let median = |m: Option<f64>| m.map_or("> cap".to_string(), |m| format!("{m:.0}"));
    let evidence = Evidence::new(cmp.reduction, size, "log-rank", cmp.p(), 0.05, cmp.n).with_ci(cmp.ci);
    let at_least = if size > 0.0 { format!(">= {:.1} % ", 100.0 * size) } else { String::new() };
    Claim::scored(
        format!("{}: exploratory babbling needs fewer learning cycles than {other_name}", task_name(kind)),
        thesis,
        format!(
            "{:.1} % fewer (failures at the cap); Kaplan–Meier medians {} vs {} ({})",
            100.0 * cmp.reduction,
            median(cmp.medians.0),
            median(cmp.medians.1),
            setting(kind, sizes, quick)
        ),
        &evidence,
        &format!("{at_least}fewer learning cycles (capped mean; failures censored at the cap in the test)"),
    )
}

/// The iteration of Figure 2.13 \[learning cycles\]: 2350 (crank), 3540 (door) (§2.5.3).
fn figure_2_13_iterations(kind: PlanarTaskKind) -> usize {
    match kind {
        PlanarTaskKind::Crank => 2350,
        PlanarTaskKind::Door => 3540,
    }
}

/// Figure 2.13-a (audit M7): by the iteration the thesis plots, exploratory babbling has learned
/// the task and random and no babbling have not. The share of cells that succeeded by then,
/// exploratory against random and against none (Fisher each, the weaker deciding). Full size
/// only: quick runs have another cap and task length.
fn by_thesis_iterations_claim(kind: PlanarTaskKind, sizes: &Sizes, groups: &[Vec<&CellResult>; 5]) -> Claim {
    let n = figure_2_13_iterations(kind);
    let by = |g: &[&CellResult]| -> Vec<bool> { g.iter().map(|r| r.success && r.iterations <= n).collect() };
    let parts: Vec<(RateComparison, Evidence)> = [1, 0]
        .iter()
        .map(|&other| {
            let cmp = compare_rates(&by(&groups[2]), &by(&groups[other]));
            let e = Evidence::new(cmp.difference, 0.0, "Fisher", cmp.fisher.p, 0.05, cmp.n);
            (cmp, e)
        })
        .collect();
    let evidence: Vec<Evidence> = parts.iter().map(|(_, e)| e.clone()).collect();
    let mut c = Claim::scored(
        format!(
            "{}: by {n} learning cycles exploratory babbling has learned the task, random and none not",
            task_name(kind)
        ),
        format!(
            "the motion matches the teaching signal after exploratory babbling only (§2.5.3, Fig. 2.13 at {n})"
        ),
        format!(
            "succeeded by {n}: exploratory {:.0} %, random {:.0} %, none {:.0} % ({})",
            100.0 * parts[0].0.rates.0,
            100.0 * parts[0].0.rates.1,
            100.0 * parts[1].0.rates.1,
            setting(kind, sizes, false)
        ),
        &evidence[0],
        &format!(
            "a larger share of exploratory cells succeeded by {n} than of random's and of none's (Fisher each, \
             the weaker deciding)"
        ),
    );
    c.verdict = weakest(evidence.iter().map(verdict));
    c.test = format!("vs random: {}; vs none: {}", evidence[0].summary(), evidence[1].summary());
    c
}

/// Figure 2.13-b (crank) and -c (door) (audit M7): at Figure 2.13's iteration, after random and
/// without babbling, the crank turns forward and back repeatedly and the door's opening
/// shrinks from cycle to cycle (§2.5.3). Crank: random and none reverse more often than
/// exploratory (Mann–Whitney each, two-sided p, the direction checked apart; the weaker
/// deciding). Door: random's and none's per-cycle peak-angle slopes are negative (one-sided
/// sign test each, the weaker deciding). Cells without a trace ([`CellResult::trace_at_figure`])
/// are left out.
fn trace_claim(kind: PlanarTaskKind, sizes: &Sizes, groups: &[Vec<&CellResult>; 5]) -> Claim {
    let n = figure_2_13_iterations(kind);
    let t = task_name(kind);
    let (names, parts): (Vec<&str>, Vec<(String, Evidence)>) = [(1usize, "random"), (0, "none")]
        .iter()
        .map(|&(other, name)| (name, trace_evidence(kind, &groups[2], &groups[other])))
        .unzip();
    let evidence: Vec<&Evidence> = parts.iter().map(|p| &p.1).collect();
    let ours = format!(
        "{}; {} ({})",
        parts[0].0,
        parts[1].0.split_once("; ").map_or(parts[1].0.as_str(), |(_, b)| b),
        setting(kind, sizes, false)
    );
    let (claim, thesis, condition) = match kind {
        PlanarTaskKind::Crank => (
            format!("{t}: at {n} learning cycles random and no babbling turn the crank back and forth"),
            format!("\"performed forward and reverse rotation repeatedly\" (§2.5.3, Fig. 2.13 at {n})"),
            "random and none reverse the crank more often than exploratory (Mann–Whitney each, the weaker \
             deciding)"
                .to_string(),
        ),
        PlanarTaskKind::Door => (
            format!(
                "{t}: at {n} learning cycles the door opens less from cycle to cycle after random and no babbling"
            ),
            format!(
                "\"the angle of door opening and closing became gradually smaller\" (§2.5.3, Fig. 2.13 at {n})"
            ),
            "random's and none's per-cycle peak-angle slopes negative (sign test each, the weaker deciding)"
                .to_string(),
        ),
    };
    let mut c = Claim::scored(claim, thesis, ours, evidence[0], &condition);
    c.verdict = weakest(evidence.iter().map(|e| verdict(e)));
    c.test =
        format!("vs {}: {}; vs {}: {}", names[0], evidence[0].summary(), names[1], evidence[1].summary());
    c
}

/// One part of [`trace_claim`]: the `other` group against exploratory `ex` (crank) or alone
/// (door), as (the "ours" text, the evidence).
fn trace_evidence(kind: PlanarTaskKind, ex: &[&CellResult], other: &[&CellResult]) -> (String, Evidence) {
    let name = other.first().map_or("?", |r| r.condition.name());
    match kind {
        PlanarTaskKind::Crank => {
            let rev = |g: &[&CellResult]| -> Vec<f64> {
                g.iter().filter_map(|r| r.trace_at_figure?.crank_reversals).map(|k| k as f64).collect()
            };
            let (e, o) = (rev(ex), rev(other));
            let p = crate::stats::mann_whitney_u(&o, &e).map_or(f64::NAN, |m| m.p);
            let effect = if e.is_empty() || o.is_empty() { f64::NAN } else { median(&o) - median(&e) };
            let text = format!(
                "median reversals exploratory {}; {name} {}",
                if e.is_empty() { "-".into() } else { format!("{:.1}", median(&e)) },
                if o.is_empty() { "-".into() } else { format!("{:.1}", median(&o)) }
            );
            (text, Evidence::new(effect, 0.0, "Mann-Whitney", p, 0.05, e.len().min(o.len())))
        }
        PlanarTaskKind::Door => {
            let slopes: Vec<f64> = other
                .iter()
                .filter_map(|r| r.trace_at_figure?.door_peak_slope_deg)
                .filter(|s| s.abs() >= DOOR_SLOPE_TIE_DEG)
                .collect();
            let negative = slopes.iter().filter(|s| **s < 0.0).count();
            let p = crate::stats::binomial_test_greater(negative as u64, slopes.len() as u64, 0.5);
            let effect =
                if slopes.is_empty() { f64::NAN } else { negative as f64 / slopes.len() as f64 - 0.5 };
            let text = format!(
                "peak-angle slope; {name}: {negative} of {} negative (ties left out), median {} deg/cycle",
                slopes.len(),
                if slopes.is_empty() { "-".into() } else { format!("{:.2}", median(&slopes)) }
            );
            (text, Evidence::new(effect, 0.0, "sign test", p, 0.05, slopes.len()))
        }
    }
}

fn write_cells_csv(path: &Path, results: &[(Cell, Value)]) -> Result<()> {
    let keys = ["task", "condition", "seed", "success", "iterations", "seconds"];
    let rows: Vec<Vec<String>> = results
        .iter()
        .map(|(_, r)| {
            keys.iter()
                .map(|k| match &r[*k] {
                    Value::String(s) => s.clone(),
                    v => v.to_string(),
                })
                .collect()
        })
        .collect();
    write_csv_text(path, &keys, &rows)
}

fn relative(dir: &Path, path: &Path) -> PathBuf {
    let out = dir.parent().unwrap_or(dir);
    path.strip_prefix(out).map_or_else(|_| path.to_path_buf(), Path::to_path_buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fake training: the state is the iteration count; `succeeds(i)` is the task's outcome.
    fn search(
        cap: usize,
        coarse: usize,
        resolution: usize,
        succeeds: impl Fn(usize) -> bool,
    ) -> (Search, Vec<usize>) {
        let mut checked = Vec::new();
        let mut state = 0usize;
        let s = first_success(
            &mut state,
            cap,
            coarse,
            resolution,
            |it, n| {
                *it += n;
                Ok(0.0)
            },
            |it, at, _| {
                assert_eq!(*it, at, "the state is at the checked iteration");
                checked.push(at);
                Ok(succeeds(at))
            },
        )
        .unwrap();
        (s, checked)
    }

    #[test]
    fn first_success_is_found_at_the_fine_resolution_after_a_coarse_success() {
        // Success from iteration 2347 on: coarse checks at 250, 500, ..., 2500 (first success),
        // then a replay from 2250 checked every 10: 2260, ..., 2350.
        let (s, checked) = search(30_000, 250, 10, |i| i >= 2347);
        assert_eq!(s, Search { success: Some(2350), coarse: Some(2500) });
        assert_eq!(checked.len(), 10 + 10, "{checked:?}");
        assert_eq!(checked[9..12], [2500, 2260, 2270]);
    }

    #[test]
    fn first_success_after_the_last_failed_coarse_check_is_what_is_searched() {
        // A success at 1000-1010 that the coarse checks miss (1000 is checked; succeeds only on
        // 1003..1008) is not found: the search starts from the last failed coarse check.
        let (s, _) = search(30_000, 250, 10, |i| (1003..1008).contains(&i) || i >= 4321);
        assert_eq!(s.success, Some(4330));
    }

    #[test]
    fn a_cell_that_never_succeeds_is_censored_at_the_cap_with_a_check_there() {
        let (s, checked) = search(1000, 300, 10, |_| false);
        assert_eq!(s, Search { success: None, coarse: None });
        assert_eq!(checked, [300, 600, 900, 1000]);
    }

    #[test]
    fn a_replay_that_does_not_reproduce_the_success_is_an_error() {
        let mut state = 0usize;
        let mut calls = 0;
        let err = first_success(
            &mut state,
            1000,
            100,
            10,
            |it, n| {
                *it += n;
                Ok(0.0)
            },
            |_, _, _| {
                calls += 1;
                Ok(calls == 1)
            },
        )
        .unwrap_err();
        assert!(err.to_string().contains("did not reproduce"), "{err}");
    }

    fn cell(condition: Condition, seed: u64, success: bool, iterations: usize) -> CellResult {
        CellResult {
            task: "crank".into(),
            condition,
            seed,
            success,
            iterations,
            seconds: iterations as f64 / 10.0,
            initial_nll: None,
            initial_joint_mse: None,
            weight_change: None,
            exploratory_motions_changed: None,
            trace_at_figure: None,
        }
    }

    #[test]
    fn transfer_correlation_reads_the_babbled_cells_only_with_failures_at_the_cap() {
        // Babbled starts closer to the task (lower joint MSE) learn faster; one failed cell at
        // the cap has the worst start. The fresh network's cells would break the order.
        let mut cells = Vec::new();
        for (i, c) in [Condition::Random, Condition::Exploratory, Condition::Duplicates, Condition::Uniform]
            .into_iter()
            .enumerate()
        {
            for s in 0..2u64 {
                let k = (2 * i as u64 + s) as usize;
                let mut r = cell(c, s, k < 7, if k < 7 { 1000 * (k + 1) } else { 30_000 });
                r.initial_joint_mse = Some(0.1 * (k + 1) as f64);
                cells.push(r);
            }
        }
        for s in 0..5 {
            let mut r = cell(Condition::None, s, true, 100);
            r.initial_joint_mse = Some(9.0);
            cells.push(r);
        }
        let group = |c: Condition| cells.iter().filter(|r| r.condition == c).collect::<Vec<_>>();
        let rho = transfer_correlation(&group).unwrap();
        assert!((rho.rho - 1.0).abs() < 1e-12, "{rho:?}");
        assert!(rho.p < 1e-6, "{rho:?}");
        // Cells made before the field are left out, not read as zero.
        for r in cells.iter_mut().filter(|r| r.condition == Condition::Random) {
            r.initial_joint_mse = None;
        }
        let group = |c: Condition| cells.iter().filter(|r| r.condition == c).collect::<Vec<_>>();
        assert_eq!(transfer_correlation(&group).map(|c| c.rho.signum()), Some(1.0));
        let group =
            |c: Condition| cells.iter().filter(|r| r.condition == c && r.seed > 5).collect::<Vec<_>>();
        assert!(transfer_correlation(&group).is_none(), "no babbled cell");
    }

    /// Five conditions of `seeds` cells; `at(condition, seed)` gives (success, iterations).
    fn groups(seeds: u64, at: impl Fn(Condition, u64) -> (bool, usize)) -> [Vec<CellResult>; 5] {
        let of = |c| {
            (0..seeds)
                .map(|s| {
                    let (ok, it) = at(c, s);
                    cell(c, s, ok, it)
                })
                .collect()
        };
        [
            of(Condition::None),
            of(Condition::Random),
            of(Condition::Exploratory),
            of(Condition::Duplicates),
            of(Condition::Uniform),
        ]
    }

    fn refs(g: &[Vec<CellResult>; 5]) -> [Vec<&CellResult>; 5] {
        std::array::from_fn(|k| g[k].iter().collect())
    }

    #[test]
    fn exploratory_babbling_needs_fewer_cycles_than_none_only_when_the_log_rank_test_says_so() {
        let sizes = Sizes::full_with(Setup::default());
        let row = |g: &[Vec<CellResult>; 5]| {
            let g = refs(g);
            fewer_cycles_claim(
                PlanarTaskKind::Crank,
                &sizes,
                false,
                (&g[2], &g[0]),
                "no babbling",
                (String::new(), 0.0),
            )
        };
        // Exploratory succeeds early in every seed, none never by the cap.
        let fast = |c, s: u64| {
            if c == Condition::Exploratory { (true, 300 + 10 * s as usize) } else { (false, 10_000) }
        };
        assert_eq!(row(&groups(5, fast)).verdict, Verdict::Reproduced);
        // Two seeds, and none succeeds late in one: log-rank p = 0.090 (by hand, as scipy.stats.logrank).
        let close = |c, s: u64| match (c, s) {
            (Condition::Exploratory, _) => (true, 300 + 10 * s as usize),
            (_, 0) => (true, 5000),
            _ => (false, 10_000),
        };
        let partly = row(&groups(2, close));
        assert_eq!(partly.verdict, Verdict::Partly, "{}", partly.test);
        // Identical groups: not reproduced.
        assert_eq!(row(&groups(5, |_, _| (true, 1000))).verdict, Verdict::NotReproduced);
        assert_eq!(row(&groups(1, fast)).verdict, Verdict::Inconclusive);
    }

    #[test]
    fn by_figure_2_13s_iteration_exploratory_has_learned_and_random_and_none_have_not() {
        let sizes = Sizes::full_with(Setup::default());
        let row =
            |g: &[Vec<CellResult>; 5]| by_thesis_iterations_claim(PlanarTaskKind::Crank, &sizes, &refs(g));
        let by = |early: u64| {
            move |c, s: u64| match c {
                Condition::Exploratory => (true, 2000),
                Condition::Random if s < early => (true, 2300),
                _ => (true, 4000),
            }
        };
        // Every exploratory cell by 2350, no other: Fisher 5/5 vs 0/5, p = 0.008.
        assert_eq!(row(&groups(5, by(0))).verdict, Verdict::Reproduced);
        // One random cell by 2350 as well: 5/5 vs 1/5, p = 0.048, but vs none still 0.008.
        assert_eq!(row(&groups(5, by(1))).verdict, Verdict::Reproduced);
        // Two: 5/5 vs 2/5, p = 0.17: not reproduced, though exploratory still leads.
        assert_eq!(row(&groups(5, by(2))).verdict, Verdict::NotReproduced);
        // 6 seeds, two random cells by 2350: 6/6 vs 2/6, p = 0.061 (vs none 6/6 vs 0/6, p = 0.002):
        // the weaker part decides.
        let r = row(&groups(6, by(2)));
        assert_eq!(r.verdict, Verdict::Partly, "{}", r.test);
        assert_eq!(row(&groups(1, by(0))).verdict, Verdict::Inconclusive);
    }

    #[test]
    fn the_default_setup_is_the_thesis_s_and_the_closed_loop_and_earlier_ones_stay_selectable() {
        let s = Setup::default();
        assert!(s.planar.stiff_joints, "§2.5.2.1: stiff joints");
        assert_eq!(s.teacher_ratio, 0.5, "(choice) half teacher-forced: cause probe, issue #22");
        assert!(matches!(s.babbling_optimiser.method, babble_nn::optim::Method::Momentum { .. }), "§2.5.1.1");
        assert!(matches!(s.babbling_data, BabblingData::Fixed { .. }), "§2.5.3: only the network varies");
        let e = Setup::earlier();
        assert!(!e.planar.stiff_joints && e.teacher_ratio == 0.5 && e.babbling_data == BabblingData::PerSeed);
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../configs/explore_earlier.toml"
        ))
        .unwrap();
        assert_eq!(crate::config::parse::<Setup>(&text, "explore_earlier.toml").unwrap(), e);
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/explore.toml"))
                .unwrap();
        assert_eq!(crate::config::parse::<Setup>(&text, "explore.toml").unwrap(), s);
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../configs/explore_closed_loop.toml"
        ))
        .unwrap();
        let c = crate::config::parse::<Setup>(&text, "explore_closed_loop.toml").unwrap();
        assert_eq!(c, Setup::closed_loop());
        assert_eq!(c.teacher_ratio, 0.0, "the closed-loop reading of eq. 2.13 stays selectable");
    }

    fn probe_run(
        lr: f64,
        mu: f64,
        condition: Condition,
        success: Option<usize>,
        nll: f64,
        change: f64,
    ) -> ProbeRun {
        ProbeRun {
            learning_rate: lr,
            momentum: mu,
            clip_norm: None,
            condition,
            success,
            final_nll: nll.is_finite().then_some(nll),
            weight_change: change,
        }
    }

    #[test]
    fn the_fine_tuning_probe_chooses_the_most_successes_then_the_lowest_babbled_nll_and_never_a_diverging_setting()
     {
        use Condition::{None as Fresh, Random};
        // 1e-4 succeeds most but diverges from fresh weights (loss not finite); 1e-5 grows the
        // fresh weights 1e9-fold; 1e-6 and 3e-6 both succeed once: the lower babbled NLL wins.
        let runs = [
            probe_run(1e-4, 0.5, Random, Some(500), -2.0, 0.5),
            probe_run(1e-4, 0.5, Fresh, None, f64::NAN, 1.0),
            probe_run(1e-5, 0.5, Random, Some(900), -1.0, 0.5),
            probe_run(1e-5, 0.5, Fresh, None, 0.3, 1e9),
            probe_run(1e-6, 0.5, Random, None, 0.7, 0.01),
            probe_run(1e-6, 0.5, Fresh, Some(8000), -1.4, 2.0),
            probe_run(3e-6, 0.9, Random, None, 0.5, 0.02),
            probe_run(3e-6, 0.9, Fresh, Some(9000), -1.5, 3.0),
        ];
        assert_eq!(choose_fine_tuning(&runs), Some(momentum(3e-6, 0.9)));
        // No success anywhere: the lowest babbled NLL decides, the fresh runs' NLL does not.
        let none: Vec<ProbeRun> = runs[4..].iter().map(|r| ProbeRun { success: None, ..r.clone() }).collect();
        assert_eq!(choose_fine_tuning(&none), Some(momentum(3e-6, 0.9)));
        // Every setting diverges somewhere: no choice.
        assert_eq!(choose_fine_tuning(&runs[..4]), None);
    }

    /// The runs of a fine-tuning probe table committed under `docs/runs/fig2.12-explore-v2/`.
    fn committed_probe_runs(name: &str) -> Vec<ProbeRun> {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/runs/fig2.12-explore-v2/");
        let text = std::fs::read_to_string(format!("{dir}{name}")).unwrap();
        text.lines().filter_map(parse_probe_line).collect()
    }

    #[test]
    fn the_default_fine_tuning_optimiser_is_what_the_probe_rule_picks_from_the_committed_probe_table() {
        let runs = committed_probe_runs("finetune_probe.txt");
        // Closed loop: 2 tasks x 3 conditions x 5 rates x 2 momenta.
        assert_eq!(runs.len(), 60);
        assert_eq!(
            runs.iter().filter(|r| r.diverged()).count(),
            12,
            "8 non-finite losses, 4 blown-up weights"
        );
        assert_eq!(Some(Setup::closed_loop().fine_tune_optimiser), choose_fine_tuning(&runs));
        // Teacher ratio 0.5 (the default): the 19 runs of its table (crank 1e-6..1e-5, door 1e-6, 3e-6).
        let runs = committed_probe_runs("finetune_probe_teacher05.txt");
        assert_eq!(runs.len(), 19);
        let rate = Setup { fine_tune_optimiser: momentum(1e-6, 0.5), ..Setup::default() }.fine_tune_optimiser;
        assert_eq!(Some(rate), choose_fine_tuning(&runs), "the rate and momentum");
        // Its clipping: the five conditions, both tasks, at that rate and momentum, clips none,
        // 1e5, 1e4, 1e3 to the 30,000 cap.
        let runs = committed_probe_runs("finetune_probe_clip.txt");
        assert_eq!(runs.len(), 40);
        assert_eq!(runs.iter().filter(|r| r.diverged()).count(), 1, "unclipped door/uniform");
        assert_eq!(Some(Setup::default().fine_tune_optimiser), choose_fine_tuning(&runs));
    }

    #[test]
    fn a_probe_table_line_reads_back_as_the_run_it_prints() {
        let r = parse_probe_line("Door random 3e-6 0.9 | - | 0.842 0.733 0.732 | 0.0461 | 0 (23.13) | 20")
            .unwrap();
        assert_eq!(r, probe_run(3e-6, 0.9, Condition::Random, None, 0.733, 0.0461));
        let d =
            parse_probe_line("Crank none 1e-4 0.9 | diverged: training diverged at iteration 9 | 0").unwrap();
        assert!(d.diverged() && d.final_nll.is_none());
        assert_eq!(
            parse_probe_line("Crank none 1e-6 0.5 | 2350 | 1.0 -0.5 -0.6 | 1.5 | 5 (5.0) | 9")
                .unwrap()
                .success,
            Some(2350)
        );
        assert_eq!(parse_probe_line("task condition lr mu | success | NLL"), None);
        let c =
            parse_probe_line("Door uniform 1e-6 0.5 clip=10 | - | 0.6 0.5 0.4 | 0.3 | 0 (1.0) | 20").unwrap();
        assert_eq!(c.clip_norm, Some(10.0));
        assert_eq!(c.optimiser().clip_norm, Some(10.0));
    }

    #[test]
    fn crank_reversals_count_direction_changes_beyond_the_hysteresis_only() {
        // Five turns one way: no reversal. A 30° swing over three periods of a sine: it turns
        // back at each of its 6 extremes (+30, -30, +30, -30, +30, -30, then up to 0): 6. Ripple of 2° (below the 5° hysteresis)
        // on a steady turn: none.
        let turn: Vec<f64> = (0..1200).map(|k| 5.0 * std::f64::consts::TAU * k as f64 / 1199.0).collect();
        assert_eq!(crank_reversals(&turn), 0);
        let swing: Vec<f64> = (0..1200)
            .map(|k| 30f64.to_radians() * (3.0 * std::f64::consts::TAU * k as f64 / 1200.0).sin())
            .collect();
        assert_eq!(crank_reversals(&swing), 6);
        let ripple: Vec<f64> =
            turn.iter().enumerate().map(|(k, a)| a + 2f64.to_radians() * (k as f64 * 0.7).sin()).collect();
        assert_eq!(crank_reversals(&ripple), 0);
        assert_eq!(crank_reversals(&[]), 0);
    }

    #[test]
    fn the_door_peak_slope_is_the_least_squares_slope_of_the_per_cycle_peaks() {
        // Peaks 35, 34, ..., 26 deg over 10 cycles of 120 samples: -1 deg per cycle.
        let angle: Vec<f64> = (0..1200)
            .map(|k| {
                let (cycle, phase) = (k / 120, (k % 120) as f64 / 120.0);
                (35.0 - cycle as f64).to_radians() * (std::f64::consts::PI * phase).sin()
            })
            .collect();
        let slope = door_peak_slope_deg(&angle, 120).unwrap();
        assert!((slope + 1.0).abs() < 0.01, "{slope}");
        assert_eq!(door_peak_slope_deg(&angle[..200], 120), None, "one whole cycle");
    }

    fn with_trace(mut c: CellResult, reversals: Option<usize>, slope: Option<f64>) -> CellResult {
        c.trace_at_figure =
            Some(TraceAtFigure { iteration: 2250, crank_reversals: reversals, door_peak_slope_deg: slope });
        c
    }

    #[test]
    fn figure_2_13_b_random_and_none_reverse_the_crank_more_often_than_exploratory_by_mann_whitney() {
        let sizes = Sizes::full();
        let row = |rev: &dyn Fn(Condition, u64) -> usize| {
            let g = groups(5, |_, _| (false, 30_000));
            let g: [Vec<CellResult>; 5] = std::array::from_fn(|k| {
                g[k].iter().map(|c| with_trace(c.clone(), Some(rev(c.condition, c.seed)), None)).collect()
            });
            trace_claim(PlanarTaskKind::Crank, &sizes, &refs(&g))
        };
        // Exploratory 0-1 reversals, random and none 6-10: fully separated 5 vs 5, two-sided
        // Mann-Whitney (normal approximation, continuity-corrected, ties corrected) p = 0.011 each.
        let apart = |c, s: u64| if c == Condition::Exploratory { (s % 2) as usize } else { 6 + s as usize };
        let r = row(&apart);
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        // None reverses as often as exploratory: the weaker part decides.
        let same = |c, s: u64| match c {
            Condition::Random => 6 + s as usize,
            _ => (s % 2) as usize,
        };
        assert_eq!(row(&same).verdict, Verdict::NotReproduced);
        // Cells written before the trace was recorded: inconclusive.
        let bare = groups(5, |_, _| (false, 30_000));
        assert_eq!(trace_claim(PlanarTaskKind::Crank, &sizes, &refs(&bare)).verdict, Verdict::Inconclusive);
    }

    #[test]
    fn figure_2_13_c_random_and_none_door_openings_shrink_by_a_sign_test() {
        let sizes = Sizes::full();
        let row = |slope: &dyn Fn(Condition, u64) -> f64| {
            let g = groups(5, |_, _| (false, 30_000));
            let g: [Vec<CellResult>; 5] = std::array::from_fn(|k| {
                g[k].iter().map(|c| with_trace(c.clone(), None, Some(slope(c.condition, c.seed)))).collect()
            });
            trace_claim(PlanarTaskKind::Door, &sizes, &refs(&g))
        };
        // All 5 of random's and of none's slopes negative: one-sided sign test p = 1/32 = 0.031.
        let r = row(&|c, _| if c == Condition::Exploratory { 0.1 } else { -0.5 });
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        // 4 of 5 of none's: p = 6/32 = 0.19, not reproduced, though most are negative.
        let four = |c, s: u64| if c == Condition::None && s == 0 { 0.2 } else { -0.5 };
        assert_eq!(row(&four).verdict, Verdict::NotReproduced);
        // A door that opens to its limit every cycle (slope ~1e-9) is a tie, not a shrinking
        // one: with 3 of none's 5 tied, 2 of 2 negative give p = 0.25.
        let flat = |c, s: u64| if c == Condition::None && s < 3 { -4.6e-9 } else { -0.5 };
        assert_eq!(row(&flat).verdict, Verdict::NotReproduced);
    }

    #[test]
    fn a_cell_file_without_the_trace_still_reads() {
        let v = serde_json::json!({"task": "crank", "condition": "none", "seed": 0, "success": false,
            "iterations": 30000, "seconds": 60.0});
        let r: CellResult = serde_json::from_value(v).unwrap();
        assert_eq!(r.trace_at_figure, None);
    }

    #[test]
    fn the_second_babbling_phase_rate_is_what_the_probe_rule_picks_and_no_longer_undoes_the_first() {
        let read = |name: &str| -> Vec<SecondPhaseRun> {
            let path = format!("{}/../../docs/runs/fig2.12-explore-v2/{name}", env!("CARGO_MANIFEST_DIR"));
            std::fs::read_to_string(path).unwrap().lines().filter_map(parse_second_phase_line).collect()
        };
        // Closed loop (the first table): 3 rates x 2 conditions x 5 seeds.
        let closed = read("babbling2_probe.txt");
        assert_eq!(closed.len(), 30);
        let (lr, mu) = choose_second_babbling(&closed).unwrap();
        assert_eq!(Setup::closed_loop().second_babbling_optimiser, momentum(lr, mu));
        // Teacher ratio 0.5 (the default): 4 settings x 2 conditions x 5 seeds.
        let half = read("babbling2_probe_teacher05.txt");
        assert_eq!(half.len(), 40);
        let (lr, mu) = choose_second_babbling(&half).unwrap();
        assert_eq!(Setup::default().second_babbling_optimiser, momentum(lr, mu));
        let worst = half
            .iter()
            .filter(|r| (r.learning_rate, r.momentum) == (lr, mu))
            .filter_map(|r| r.final_nll)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(worst < 0.0, "the chosen second phase ends below the plateau in every run: {worst}");
    }

    #[test]
    fn a_bad_setup_field_is_refused_by_name() {
        let err =
            crate::configs::find(SETUP_KIND).unwrap().check("teacher_ratio = 1.5\n", "x.toml").unwrap_err();
        assert_eq!(err.field.as_deref(), Some("teacher_ratio"), "{err}");
        let err = crate::configs::find(SETUP_KIND)
            .unwrap()
            .check("[exploration]\nsigma2 = -1.0\n", "x.toml")
            .unwrap_err();
        assert_eq!(err.field.as_deref(), Some("sigma2"), "{err}");
    }
}
