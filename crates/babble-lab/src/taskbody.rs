//! Chapter 2's pipeline (§2.2, §2.3): a body model learned by pre-training the MTRNN on motor
//! babbling, then fine-tuning on a task's teaching signal until the network's closed-loop
//! generation, run offline on the arm, does the task. Figure 2.6 (crank and door), Figure 2.8
//! (online crank on unseen diameters), the PD comparison of §2.3.4.3 and the PR2-like drawer
//! (Figure 2.9) are experiments on top of it.
//!
//! Artefacts, cached per run folder so that the experiments share them as the thesis says
//! ("commonly used for different target tasks", §2.2.2):
//! - `<kind>-teaching`: a task's teaching signal ([`teaching_signal`]);
//! - `fig2.6-pretrained-<mode>-<count>`: **one body model per (babbling condition, seed)**
//!   ([`pretrained`]), trained for the thesis's average babbling iterations of the condition
//!   ([`PretrainBudget::Thesis`], the Fig. 2.6 caption) or to an MSE target
//!   ([`PretrainBudget::TargetMse`]);
//! - `<kind>-finetuned-<condition>`: the fine-tuning of a (task, condition, seed) until success
//!   ([`fine_tuned`]): its checks, the model at its last check (Figure 2.8 runs the crank's
//!   online) and, when the run gets that far, the crank model after
//!   [`Sizes::snapshot_iteration`] iterations (the PD comparison's "90,000 training
//!   iterations", §2.3.4.3);
//! - `<kind>-finetuned-<condition>-snapshot`: that model for a run that succeeded earlier,
//!   trained on from its success ([`snapshot_model`]; only the PD comparison asks for it).
//!
//! Every training runs through the one loop, [`crate::training::run_loop`].

use std::path::Path;

use babble_nn::mtrnn::{Batch, InputMode, Products, TrainConfig, Trainable, Trainer};
use babble_nn::optim::{Method, OptimiserConfig};
use babble_sim::JointModel;
use serde::{Deserialize, Serialize};

use crate::babbling::{self, BabblingConfig, BabblingMode};
use crate::dataset::SequenceSet;
use crate::error::{Error, Result};
use crate::output::{read_json, write_json};
use crate::reproduce::{Context, Event, Settings};
use crate::tasks::{CrankTask, DemoParams, DoorTask, Execution, Task, demonstration, execute_offline};
use crate::training::{
    self, Flow, Schedule, TrainedModel, TrainingConfig, TrainingLog, fine_tune_start, fresh_model,
    nn_sequences, relative_weight_change, run_loop, scored_values, weight_change_concentration,
};

/// Number of joint-angle channels (the first 7 IO channels, Table 2.3).
const JOINT_ANGLES: usize = 7;

/// Quick door: 2 of the 30 cycles at the thesis's speed (1339 samples / 30 cycles = 44.6
/// samples per cycle, so 2 cycles take 90 samples).
const DOOR_QUICK_CYCLES: usize = 2;
/// Samples of the quick door (see [`DOOR_QUICK_CYCLES`]).
const DOOR_QUICK_STEPS: usize = 90;
/// Fine-tuning cap of the quick door.
const DOOR_QUICK_CAP: usize = 20_000;

/// The two tasks of Figure 2.6.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskKind {
    /// Crank turning (§2.3.3).
    Crank,
    /// Door opening and closing (§2.3.3).
    Door,
}

impl TaskKind {
    /// Both tasks, in the figure's order.
    pub const ALL: [TaskKind; 2] = [Self::Crank, Self::Door];

    /// The id used in cells and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Self::Crank => "crank",
            Self::Door => "door",
        }
    }

    /// Parses [`TaskKind::name`].
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Thesis reduction of ap150's fine-tuning iterations against none's (§2.3.4.1, Fig. 2.6:
    /// 60.7 % crank, 66.0 % door), as a fraction.
    pub(crate) fn thesis_reduction(self) -> f64 {
        match self {
            Self::Crank => 0.607,
            Self::Door => 0.660,
        }
    }
}

/// A pre-training condition of Figure 2.6.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Condition {
    /// Direct learning from random weights.
    None,
    /// 150 active-only babbling motions.
    Active150,
    /// 1 active-passive babbling motion.
    Ap1,
    /// 2 active-passive babbling motions.
    Ap2,
    /// 150 active-passive babbling motions.
    Ap150,
}

impl Condition {
    /// All conditions in the figure's order.
    pub const ALL: [Condition; 5] = [Self::None, Self::Active150, Self::Ap1, Self::Ap2, Self::Ap150];

    /// The id used in cells and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Active150 => "active150",
            Self::Ap1 => "ap1",
            Self::Ap2 => "ap2",
            Self::Ap150 => "ap150",
        }
    }

    /// Parses [`Condition::name`].
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Babbling mode and thesis motion count (`None` for direct learning).
    pub fn babbling(self) -> Option<(BabblingMode, usize)> {
        match self {
            Self::None => None,
            Self::Active150 => Some((BabblingMode::Active, 150)),
            Self::Ap1 => Some((BabblingMode::ActivePassive, 1)),
            Self::Ap2 => Some((BabblingMode::ActivePassive, 2)),
            Self::Ap150 => Some((BabblingMode::ActivePassive, 150)),
        }
    }
}

/// Sizes of a run. [`Sizes::full`] is the thesis; [`Sizes::quick`] is CI-sized.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sizes {
    /// Seeds per condition. Full 10 (§2.3.4.1).
    pub seeds: usize,
    /// Fine-tuning iteration cap. Full 160,000 (§2.3.4.1).
    pub max_iterations: usize,
    /// Closed-loop check every K iterations. Full 1000 (babble's; the thesis does not say).
    pub check_every: usize,
    /// Crank turns of the task. Full 10 (§2.3.3).
    pub crank_turns: usize,
    /// Samples of the crank teaching signal. Full 979 (§2.3.3).
    pub crank_steps: usize,
    /// Open-close cycles of the door task. Full 30 (§2.3.3).
    pub door_cycles: usize,
    /// Samples of the door teaching signal. Full 1339 (§2.3.3).
    pub door_steps: usize,
    /// Fine-tuning iteration cap of the door. Full 160,000 (§2.3.4.1).
    pub door_max_iterations: usize,
    /// The door's closed-loop check interval; `None`: [`Sizes::check_every`]. Full 250
    /// (babble's: the door's Adam fine-tunings first succeed after a few thousand iterations,
    /// 4,000 for direct learning at seed 0, so checks every 1000 would resolve a 66 % cut in
    /// steps of a quarter of it).
    #[serde(default)]
    pub door_check_every: Option<usize>,
    /// Motions of the "150" babbling sets. Full 150 (§2.3.2).
    pub large_babbling_count: usize,
    /// How long pre-training runs. Full [`PretrainBudget::Thesis`] (the Fig. 2.6 caption's
    /// average babbling iterations per condition); quick [`PretrainBudget::TargetMse`].
    #[serde(default = "target_mse_budget")]
    pub pretrain_budget: PretrainBudget,
    /// Pre-training iteration cap of [`PretrainBudget::TargetMse`]. Full 160,000 (the thesis's
    /// cap; it trains babbling "until the error is minimised").
    pub babbling_max_iterations: usize,
    /// [`PretrainBudget::TargetMse`] stops below this MSE per scored value. Full 1e-4 (babble's
    /// [`TrainingConfig`] default). Measured under `literal` (session 5): ap1 stops after 761
    /// iterations, ap150 never does by 160,000.
    pub babbling_target_mse: f64,
    /// Optimiser of pre-training. Full: plain gradient descent (eq. 2.5, 2.6) with the
    /// [`TrainingConfig`] default alpha (its docs give the measurements behind it).
    pub optimiser: OptimiserConfig,
    /// Optimiser of fine-tuning. Full: plain gradient descent with alpha
    /// [`FINE_TUNE_ALPHA`]; quick: the pre-training optimiser (Adam).
    pub fine_tune_optimiser: OptimiserConfig,
    /// Optimiser of the door's fine-tuning. Full: Adam, lr [`DOOR_FINE_TUNE_LR`] (babble's
    /// choice, measured: plain gradient descent does not leave the door's plateau, see
    /// [`DOOR_FINE_TUNE_LR`]); quick: the pre-training optimiser (Adam). Sizes written before
    /// it existed fine-tuned the door as the crank.
    #[serde(default = "crank_fine_tuning")]
    pub door_fine_tune_optimiser: OptimiserConfig,
    /// Reading of the §2.3.1 joint friction and damping ([`JointModel`]) of babbling, the
    /// demonstrations and every check. Default `passive-rich`; the run's
    /// [`Settings::joint_model`].
    #[serde(default = "literal_joint_model")]
    pub joint_model: JointModel,
    /// Fine-tuning iterations of the crank model of the PD comparison (§2.3.4.3: "with 90,000
    /// training iterations"): full `Some(90_000)`; quick `None` (the model at its first
    /// successful check, as Figure 2.8 uses). See [`snapshot_model`].
    #[serde(default)]
    pub snapshot_iteration: Option<usize>,
    /// Precision of the fine-tunings' matrix products ([`Products`]): default
    /// [`Products::F32`], the trainer's default, which leaves a single sequence (every
    /// chapter-2 fine-tuning learns one teaching sequence) in `f64`, as every cell on record
    /// ran; [`Products::F32Single`] runs them in `f32` (opt-in: about 1.6x faster a
    /// crank iteration, [`F32_SINGLE_ITERATION_SHARE`], and numbers of its own). Written only
    /// when not the default, so the cache keys of the runs on record stay as they were.
    #[serde(default = "Products::training_default", skip_serializing_if = "is_training_default")]
    pub fine_tune_products: Products,
}

/// How long the body model is pre-trained on babbling (§2.3.4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "rule")]
pub enum PretrainBudget {
    /// The thesis's average babbling iterations (Fig. 2.6 caption): 27,000 for 150 active
    /// motions, 5,800 / 10,000 / 20,000 for 1 / 2 / 150 active-passive motions; one active
    /// motion (Figure 2.8 only; the thesis gives no number) gets ap1's 5,800 (choice); other
    /// motion counts fall back to [`PretrainBudget::TargetMse`]. The thesis reports averages
    /// over its runs, so babble runs each body model for the average.
    Thesis,
    /// A fixed number of iterations (the PR2-like drawer: 20,000, §2.4.3).
    Fixed {
        /// Iterations.
        iterations: usize,
    },
    /// Until the MSE per scored value is below [`Sizes::babbling_target_mse`], at most
    /// [`Sizes::babbling_max_iterations`] (babble's rule before the thesis's budgets).
    TargetMse,
}

/// Whether `p` is the trainer's default precision (not written into a [`Sizes`]).
fn is_training_default(p: &Products) -> bool {
    *p == Products::training_default()
}

/// Sizes written before [`Sizes::pretrain_budget`] existed trained to the MSE target.
fn target_mse_budget() -> PretrainBudget {
    PretrainBudget::TargetMse
}

/// The thesis's average babbling iterations of `mode` with `count` motions
/// ([`PretrainBudget::Thesis`]), `None` for a count the thesis does not report.
pub(crate) fn thesis_babbling_iterations(mode: BabblingMode, count: usize) -> Option<usize> {
    match (mode, count) {
        (BabblingMode::Active, 150) => Some(27_000),
        (BabblingMode::Active, 1) | (BabblingMode::ActivePassive, 1) => Some(5_800),
        (BabblingMode::ActivePassive, 2) => Some(10_000),
        (BabblingMode::ActivePassive, 150) => Some(20_000),
        _ => None,
    }
}

/// Summaries written before [`Sizes::joint_model`] existed ran under `literal`.
fn literal_joint_model() -> JointModel {
    JointModel::Literal
}

/// Plain-GD learning rate of fine-tuning on one task sequence (979 / 1339 samples), on the
/// summed error of eq. 2.4. GD's stable step shrinks with the number of scored values the sum
/// runs over, so one sequence tolerates a far larger alpha than 150 babbling sequences.
/// Measured with `examples/lr_probe.rs` on the 979-sample crank, direct learning, 2000
/// iterations (MSE at 200 -> 2000): 1e-3 1.76e-3 -> 1.75e-3, 3e-3 1.80e-3 -> 1.75e-3, 1e-2
/// 2.06e-3 -> 1.79e-3 (an initial jump), 3e-2 diverges to the saturated 0.217; 3e-3 over
/// 20,000 iterations: 1.75e-3 (2000) -> 1.70e-3 (10,000) -> 1.57e-3 (20,000), steady and
/// accelerating; 1e-2 over 20,000: 1.79e-3 -> 1.64e-3 -> 1.49e-3, a little faster after its
/// initial jump but within 3x of the diverging 3e-2, so 3e-3 keeps the stability margin.
/// Whether either reaches a turning crank by the 160,000 cap is what the full run measures.
pub(crate) const FINE_TUNE_ALPHA: f64 = 3e-3;

/// Adam learning rate of the door's fine-tuning (the thesis trains by plain gradient descent,
/// eq. 2.5, with no alpha reported). Measured with `examples/door_rate_probe.rs` on the
/// 1,339-sample `passive-rich` door (full size, seed 0; MSE per scored value; the teaching
/// signal's variance, the MSE of its mean, is 0.0094): plain GD stays on the mean's plateau at
/// every rate, 3e-3 0.0094 -> 0.0089 over 20,000 iterations from direct learning and from ap1's
/// body alike (one cycle of 30), 1e-2 0.0091 at 10,000, and 1e-2 to 3e-4 did no better on the
/// earlier demonstration; Adam at 1e-3 leaves it after 4,000 (direct learning: 30 cycles, MSE
/// 0.0046, at the 4,000th) and 5,000 (ap1: MSE 0.0017 and 29 cycles at 10,000).
pub(crate) const DOOR_FINE_TUNE_LR: f64 = 1e-3;

/// Sizes written before [`Sizes::door_fine_tune_optimiser`] existed: the crank's plain GD.
fn crank_fine_tuning() -> OptimiserConfig {
    gradient_descent(FINE_TUNE_ALPHA)
}

fn adam(lr: f64) -> OptimiserConfig {
    OptimiserConfig { learning_rate: lr, init_learning_rate: lr, ..OptimiserConfig::default() }
}

fn gradient_descent(alpha: f64) -> OptimiserConfig {
    OptimiserConfig {
        method: Method::GradientDescent,
        learning_rate: alpha,
        init_learning_rate: alpha,
        clip_norm: None,
    }
}

impl Sizes {
    /// The thesis's sizes.
    pub fn full() -> Self {
        Self {
            seeds: 10,
            max_iterations: 160_000,
            check_every: 1000,
            crank_turns: 10,
            crank_steps: 979,
            door_cycles: 30,
            door_steps: 1339,
            door_max_iterations: 160_000,
            door_check_every: Some(250),
            large_babbling_count: 150,
            pretrain_budget: PretrainBudget::Thesis,
            babbling_max_iterations: 160_000,
            babbling_target_mse: 1e-4,
            optimiser: TrainingConfig::default().optimiser,
            fine_tune_optimiser: gradient_descent(FINE_TUNE_ALPHA),
            door_fine_tune_optimiser: adam(DOOR_FINE_TUNE_LR),
            joint_model: JointModel::default(),
            snapshot_iteration: Some(PD_COMPARISON_ITERATIONS),
            fine_tune_products: Products::training_default(),
        }
    }

    /// CI-sized: 3 seeds, 1 crank turn (98 samples, the thesis's speed), "150" babbling sets
    /// of 10 motions pre-trained for at most 2000 iterations, Adam lr 1e-3 (plain GD at alpha
    /// 1e-4 hardly moves in a few thousand iterations), a cap of 20,000 fine-tuning iterations
    /// checked every 250. Measured: direct learning, seed 0, completes the turn at 8000
    /// iterations (0.45 ms per iteration); with a cap of 3000 no condition succeeded (the
    /// generated turn stops at 0.93: the last samples are the last to be learned).
    pub fn quick() -> Self {
        Self {
            seeds: 3,
            max_iterations: 20_000,
            check_every: 250,
            crank_turns: 1,
            crank_steps: 98,
            door_cycles: DOOR_QUICK_CYCLES,
            door_steps: DOOR_QUICK_STEPS,
            door_max_iterations: DOOR_QUICK_CAP,
            door_check_every: None,
            large_babbling_count: 10,
            pretrain_budget: PretrainBudget::TargetMse,
            babbling_max_iterations: 2000,
            babbling_target_mse: 1e-4,
            optimiser: OptimiserConfig::default(),
            fine_tune_optimiser: OptimiserConfig::default(),
            door_fine_tune_optimiser: OptimiserConfig::default(),
            joint_model: JointModel::default(),
            snapshot_iteration: None,
            fine_tune_products: Products::training_default(),
        }
    }

    /// Sizes for `settings` (quick or full; `--seeds` overrides the seed count, `--pretrain-budget`
    /// the pre-training budget).
    pub fn for_settings(settings: &Settings) -> Self {
        let base = if settings.quick { Self::quick() } else { Self::full() };
        Self {
            seeds: settings.seeds_or(base.seeds),
            joint_model: settings.joint_model,
            pretrain_budget: settings.pretrain_budget.unwrap_or(base.pretrain_budget),
            fine_tune_products: settings.fine_tune_products.unwrap_or(base.fine_tune_products),
            ..base
        }
    }

    /// The demonstration and check parameters under [`Sizes::joint_model`].
    pub fn demo(&self) -> DemoParams {
        DemoParams { joint_model: self.joint_model, ..DemoParams::default() }
    }

    /// The crank task at these sizes (thesis crank, fewer turns in quick runs).
    pub fn crank(&self) -> Task {
        Task::Crank(CrankTask { turns: self.crank_turns, steps: self.crank_steps, ..CrankTask::default() })
    }

    /// The door task at these sizes (babble's door, fewer cycles in quick runs).
    pub fn door(&self) -> Task {
        Task::Door(DoorTask { cycles: self.door_cycles, steps: self.door_steps, ..DoorTask::default() })
    }

    /// The task of `kind` at these sizes.
    pub fn task(&self, kind: TaskKind) -> Task {
        match kind {
            TaskKind::Crank => self.crank(),
            TaskKind::Door => self.door(),
        }
    }

    /// The fine-tuning sizes of `kind` (the door has its own cap).
    pub fn for_task(&self, kind: TaskKind) -> Sizes {
        match kind {
            TaskKind::Crank => self.clone(),
            // The PD comparison's snapshot (§2.3.4.3) is of the crank only.
            TaskKind::Door => Sizes {
                max_iterations: self.door_max_iterations,
                check_every: self.door_check_every.unwrap_or(self.check_every),
                fine_tune_optimiser: self.door_fine_tune_optimiser.clone(),
                snapshot_iteration: None,
                ..self.clone()
            },
        }
    }

    /// The babbling set of `condition` for `seed` (`None` for direct learning); "150" sets have
    /// [`Sizes::large_babbling_count`] motions.
    pub fn babbling(&self, condition: Condition, seed: u64) -> Option<BabblingConfig> {
        let (mode, count) = condition.babbling()?;
        let count = if count == 150 { self.large_babbling_count } else { count };
        Some(BabblingConfig { count, mode, seed, joint_model: self.joint_model, ..BabblingConfig::default() })
    }

    /// Training config of pre-training on `babbling` (the network's initial weights from
    /// `babbling.seed`), for as long as [`Sizes::pretrain_budget`] says.
    pub fn pretraining(&self, babbling: &BabblingConfig) -> TrainingConfig {
        let rule = match self.pretrain_budget {
            PretrainBudget::Thesis => thesis_babbling_iterations(babbling.mode, babbling.count),
            PretrainBudget::Fixed { iterations } => Some(iterations),
            PretrainBudget::TargetMse => None,
        };
        let (max_iterations, target_mse) = match rule {
            Some(n) => (n, 0.0),
            None => (self.babbling_max_iterations, self.babbling_target_mse),
        };
        let mut c = TrainingConfig {
            max_iterations,
            target_mse,
            optimiser: self.optimiser.clone(),
            ..TrainingConfig::default()
        };
        c.init.seed = babbling.seed;
        c
    }

    /// The initialisation of fine-tuning and direct learning for `seed`: the initial states
    /// (and, for direct learning, the weights) drawn as [`TrainingConfig::init`] says.
    pub fn tuning(&self, seed: u64) -> TrainingConfig {
        let mut c =
            TrainingConfig { optimiser: self.fine_tune_optimiser.clone(), ..TrainingConfig::default() };
        c.init.seed = seed;
        c.target_mse = 0.0;
        c
    }

    /// These sizes as part of an artefact's cache key: the seed count does not change a cell.
    pub(crate) fn keyed(&self) -> Sizes {
        Sizes { seeds: 0, ..self.clone() }
    }
}

/// Seconds per fine-tuning iteration of the 979-step crank sequence at full size, its
/// closed-loop check every 1000 iterations included, on the reference machine of the estimates
/// (the one [`CALIBRATION_REFERENCE_SECONDS`] was timed on; [`machine_speed`] carries it to
/// another): the `literal` cells `crank/none/seed{0,1,2,9}` of `docs/runs/ch2-literal` (each
/// 160,000 iterations, the cap, 160 checks, no pre-training), 706.0, 318.7, 321.5 and 303.0 s
/// (seed 0 shared the machine with compilers), median 320.1 s, 2.0 ms an iteration; binary 222aa41, AMD
/// EPYC with AVX-512 (2 cores), two cells at a time as `tools/run_cells.sh` runs them, session
/// 19. Before: 3.1 ms (`crank/none/seed0`, 493.1 s, binary 6688d46, a Zen 3
/// EPYC with AVX2, other jobs beside it, session 17) and 7.0 ms (binary e11d22c, an AVX-512
/// EPYC with the two cores each running a cell, session 12), with no calibration to carry
/// them between machines. The estimates babble prints before a run
/// ([`Experiment::expected_seconds`](crate::reproduce::Experiment::expected_seconds)) scale
/// it by the sequence's length for the door and by the batch for babbling.
pub(crate) const CRANK_ITERATION_SECONDS: f64 = 2.0e-3;

/// [`calibration_iteration_seconds`] on the machine where [`CRANK_ITERATION_SECONDS`] was
/// measured: the yardstick that carries the estimates to another machine ([`machine_speed`]).
/// 1.5 ms: the median of eleven runs of 300 in the session the crank constant was measured
/// (`CALIBRATE=1 cargo run --release -p babble-lab --example crank_iteration_probe`, session
/// 19), three with two crank cells running beside them at a lower priority (1.39-1.48 ms) and
/// eight with the machine idle (1.42-2.01 ms). The spread is this virtual machine's from one
/// minute to the next, and an estimate carries it: about ±25 %.
pub(crate) const CALIBRATION_REFERENCE_SECONDS: f64 = 1.5e-3;

/// Median seconds of one bare fine-tuning iteration of the full-size crank's network (the
/// `ch2` preset, one 979-step sequence, the fine-tuning's plain gradient descent in closed
/// loop: [`fine_tune_config`]) on a fixed synthetic sequence and fixed random weights, over
/// `timed` iterations after three untimed ones. It takes about `timed` x 1.5-3 ms; the numbers
/// it trains are thrown away.
pub fn calibration_iteration_seconds(timed: usize) -> Result<f64> {
    let model = calibration_model()?;
    let batch = Batch::new(&model, &[smooth_sequence(979, model.n_io())])?;
    let params = babble_nn::mtrnn::MtrnnParams::random(&model, 1, &Default::default());
    let mut trainer = Trainer::new(&model, params, fine_tune_config(&Sizes::full()))?;
    for _ in 0..3 {
        trainer.iterate(&batch)?;
    }
    let mut samples = Vec::with_capacity(timed);
    for _ in 0..timed.max(1) {
        let t = std::time::Instant::now();
        trainer.iterate(&batch)?;
        samples.push(t.elapsed().as_secs_f64());
    }
    Ok(crate::stats::median(&samples))
}

/// A smooth synthetic sequence of `steps` x `n` values inside (0.15, 0.85), each channel a
/// sine of its own frequency: data of a teaching signal's shape for timing a training pass.
pub fn smooth_sequence(steps: usize, n: usize) -> babble_nn::mtrnn::Sequence {
    let values = (0..steps * n)
        .map(|k| 0.5 + 0.35 * (0.1 * (k / n) as f64 * (1.0 + 0.05 * (k % n) as f64)).sin())
        .collect();
    let matrix = babble_nn::matrix::Matrix::from_vec(steps, n, values).expect("steps x n values");
    babble_nn::mtrnn::Sequence::new(matrix, 0)
}

/// The network [`calibration_iteration_seconds`] trains: the `ch2` preset, as the crank's
/// fine-tunings (a test checks the sizes agree).
fn calibration_model() -> Result<babble_nn::mtrnn::MtrnnModel> {
    Ok(babble_nn::mtrnn::MtrnnSpec::ch2().validate()?)
}

/// How fast this machine runs babble's training against the machine the estimates were
/// measured on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MachineSpeed {
    /// [`calibration_iteration_seconds`] here.
    pub iteration_seconds: f64,
    /// The same on the reference machine ([`CALIBRATION_REFERENCE_SECONDS`]).
    pub reference_seconds: f64,
}

impl MachineSpeed {
    /// The factor by which this machine's compute takes longer than the reference's (below 1:
    /// faster).
    pub fn slowdown(&self) -> f64 {
        self.iteration_seconds / self.reference_seconds
    }
}

/// This machine's [`MachineSpeed`], from 100 timed calibration iterations (about 0.2 s).
pub fn machine_speed() -> Result<MachineSpeed> {
    Ok(MachineSpeed {
        iteration_seconds: calibration_iteration_seconds(100)?,
        reference_seconds: CALIBRATION_REFERENCE_SECONDS,
    })
}

/// Seconds per pre-training iteration on 150 babbling motions of 30 samples (`f32` products)
/// on the reference machine of [`CRANK_ITERATION_SECONDS`]: `babble bench mtrnn --preset ch2
/// --batch 150 --steps 30`, median 2.87 ms, two crank cells running beside it (session 19; it
/// was 7.4 ms on the machine of session 9).
pub(crate) const BABBLING_150_ITERATION_SECONDS: f64 = 2.87e-3;

/// A fine-tuning iteration under [`Products::F32Single`] as a share of one in `f64` (the
/// default's single-sequence pass), which the estimates apply to every fine-tuning iteration of
/// such a run: `babble bench mtrnn --preset ch2 --batch 1 --steps 979 --iterations 200` with
/// `--products f32-single` against `--products f64`, seven pairs run alternately (session 21,
/// binary of branch f32-single, AMD EPYC with AVX2, 2 cores, nothing else running): the
/// machine switched between a fast and a slow state, f64 medians 2.63-2.69 ms against
/// f32-single 1.55-1.58 in the fast one (0.59) and 3.33-3.48 against 2.05-2.28 in the slow
/// one (0.60-0.66). The products take half the time (8 `f32` lanes an AVX2 register against 4
/// `f64`); the element-wise passes, in `f64` either way, do not shrink. The door's checks and
/// pre-training are not fine-tuning iterations and keep their costs.
pub(crate) const F32_SINGLE_ITERATION_SHARE: f64 = 0.6;

/// The share of the fine-tuning cap an estimate assumes a fine-tuning of `kind` under
/// `joint_model` uses on average (failures use all of it, successes stop at their first
/// success), measured over the 50 full-size cells of each on record (`iterations` summed over
/// the cells, against 50 x 160,000):
///
/// | task | `passive-rich` (`docs/runs/ch2-passive-rich`) | `literal` (`docs/runs/ch2-literal`) |
/// | --- | --- | --- |
/// | crank, plain GD | 0.84 (6,723,000) | 0.86 (6,895,000) |
/// | door, Adam | 0.040 (321,750) | 0.093 (747,500) |
///
/// Other readings (`scaled`) take `passive-rich`'s. Before session 19 one crank share (0.84)
/// and one door share (0.058, the first nine door cells) served both readings.
pub(crate) fn expected_cap_share(kind: TaskKind, joint_model: JointModel) -> f64 {
    let literal = joint_model == JointModel::Literal;
    match (kind, literal) {
        (TaskKind::Crank, false) => 0.84,
        (TaskKind::Crank, true) => 0.86,
        (TaskKind::Door, false) => 0.040,
        (TaskKind::Door, true) => 0.093,
    }
}

/// Seconds of one closed-loop check of a door fine-tuning (the whole 1,339-step sequence
/// generated and run offline on the arm, every 250 iterations) under `joint_model`, on the
/// reference machine of [`CRANK_ITERATION_SECONDS`]. The crank's checks (every 1000
/// iterations) are inside that constant; the door's are not, and under `literal`, whose exact
/// stick-slip friction makes the offline run slow, they cost more than the door's iterations.
/// Measured from the ten door cells of seed 9 run again in session 19 (binary 222aa41, two at a
/// time; each cell's seconds less its iterations at the crank's per-sample cost and its
/// pre-training, over its checks): `literal` 1.4-2.5 s, median 2.0 (none, active150, ap1, ap2,
/// ap150); `passive-rich` 0.11-0.12 s (ap1, ap2; the others were dominated by their
/// pre-training and the door's demonstration). One check of an untrained network's motion
/// takes 0.39 / 0.24 s (`examples/check_cost_probe.rs`): a trained one moves the door more.
pub(crate) fn door_check_seconds(joint_model: JointModel) -> f64 {
    if joint_model == JointModel::Literal { 2.0 } else { 0.12 }
}

impl Sizes {
    /// Expected seconds of pre-training on `babbling` (the iterations of
    /// [`Sizes::pretraining`], at a per-iteration cost proportional to the motions, with a floor
    /// of a 30-step single-sequence pass).
    pub fn expected_pretrain_seconds(&self, babbling: &BabblingConfig) -> f64 {
        let iterations = self.pretraining(babbling).max_iterations as f64;
        let per = (BABBLING_150_ITERATION_SECONDS * babbling.count as f64 / 150.0)
            .max(CRANK_ITERATION_SECONDS * 30.0 / 979.0);
        iterations * per
    }

    /// The reading and precision a run's numbers were made under, for a report's "ours"
    /// column: `joint model passive-rich`, and `, fine-tuning products f32-single` when the
    /// products are not the default.
    pub(crate) fn reading(&self) -> String {
        let mut s = format!("joint model {}", self.joint_model.name());
        if !is_training_default(&self.fine_tune_products) {
            s += &format!(", fine-tuning products {}", self.fine_tune_products);
        }
        s
    }

    /// Expected seconds of a fine-tuning iteration of the 979-step crank, its checks included:
    /// [`CRANK_ITERATION_SECONDS`], times [`F32_SINGLE_ITERATION_SHARE`] under
    /// [`Products::F32Single`].
    pub(crate) fn fine_tune_iteration_seconds(&self) -> f64 {
        let share =
            if self.fine_tune_products == Products::F32Single { F32_SINGLE_ITERATION_SHARE } else { 1.0 };
        CRANK_ITERATION_SECONDS * share
    }

    /// Expected seconds of one fine-tuning of `kind` (already [`Sizes::for_task`] or not):
    /// [`expected_cap_share`] of its cap at [`Sizes::fine_tune_iteration_seconds`] per 979
    /// samples, and for the door its checks ([`door_check_seconds`]).
    pub fn expected_fine_tune_seconds(&self, kind: TaskKind) -> f64 {
        let sizes = self.for_task(kind);
        let iterations = sizes.max_iterations as f64 * expected_cap_share(kind, sizes.joint_model);
        match kind {
            TaskKind::Crank => {
                iterations * self.fine_tune_iteration_seconds() * sizes.crank_steps as f64 / 979.0
            }
            TaskKind::Door => {
                let checks = iterations / sizes.check_every.max(1) as f64;
                iterations * self.fine_tune_iteration_seconds() * sizes.door_steps as f64 / 979.0
                    + checks * door_check_seconds(sizes.joint_model)
            }
        }
    }

    /// The shared work of `condition`'s body for `seed` in an estimate
    /// ([`crate::reproduce::CellCost`]): its pre-training (none for direct learning) and, with
    /// `fine_tuning`, its fine-tuning on that task: the crank's is shared by Figures 2.6 and 2.8
    /// and the PD comparison in one run, the door's by Figure 2.6 and the door sizes.
    pub(crate) fn body_shares(
        &self,
        condition: Condition,
        seed: u64,
        fine_tuning: Option<TaskKind>,
    ) -> Vec<(String, f64)> {
        let mut out = Vec::new();
        if let Some(b) = self.babbling(condition, seed) {
            out.push((
                format!("chapter-2 pre-training {} seed {seed}", condition.name()),
                self.expected_pretrain_seconds(&b),
            ));
        }
        if let Some(kind) = fine_tuning {
            out.push((
                format!("chapter-2 {} fine-tuning {} seed {seed}", kind.name(), condition.name()),
                self.expected_fine_tune_seconds(kind),
            ));
        }
        out
    }
}

/// Fine-tuning iterations of the PD comparison's model (§2.3.4.3).
pub(crate) const PD_COMPARISON_ITERATIONS: usize = 90_000;

/// Pre-trains on the babbling set `set` from random weights (seed in `config.init.seed`);
/// with `checkpoints`, saves there and resumes from there ([`training::train`]).
pub fn pretrain(
    set: &SequenceSet,
    config: &TrainingConfig,
    checkpoints: Option<&Path>,
) -> Result<(TrainedModel, TrainingLog)> {
    training::train(fresh_model(set, config)?, set, config, checkpoints, |_, _| Flow::Continue)
}

/// Generates the crank sequence closed loop from initial state 0 of `model` and runs its 7
/// joint angles (unscaled, rows 1.. of the generation) offline on `task`.
pub fn execute_generated(
    task: &Task,
    demo: &DemoParams,
    model: &TrainedModel,
    teaching: &SequenceSet,
) -> Result<Execution> {
    let steps = teaching.sequences.first().map_or(0, |s| s.steps);
    let targets = model.offline_targets(teaching, steps, JOINT_ANGLES, "crank teaching signal")?;
    execute_offline(task, demo, &targets)
}

/// One closed-loop check during fine-tuning.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// Iterations done.
    pub iteration: usize,
    /// Training MSE per scored value at that iteration.
    pub mse: f64,
    /// Progress of the offline run: crank turns (fractional: max displacement / 2π); door:
    /// largest angle \[deg\] (the field keeps its crank name so older cell files still read).
    pub turns: f64,
    /// Completed turns (door: completed cycles).
    pub count: usize,
}

/// How fine-tuning ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FineTuneOutcome {
    /// Turns or cycles of the teaching signal's own joint angles run offline
    /// ([`taught_count`]); 0 in cells recorded before it was measured.
    #[serde(default)]
    pub taught_count: usize,
    /// First checked iteration whose generation completes exactly the taught turns or cycles
    /// ([`crate::tasks::TaskScore::completes`]); `None` = not by the cap.
    pub success_iteration: Option<usize>,
    /// Every check, in order.
    pub checks: Vec<Check>,
}

/// Fine-tunes `start` on `teaching` (closed loop, every parameter) until the generated motion
/// completes the task's turns, checking every `sizes.check_every` iterations, up to
/// `sizes.max_iterations`. `on_check` sees each check (progress).
pub fn fine_tune_until_success(
    start: TrainedModel,
    teaching: &SequenceSet,
    task: &Task,
    sizes: &Sizes,
    mut on_check: impl FnMut(&Check),
) -> Result<FineTuneOutcome> {
    let resume = Resume::fresh(start);
    fine_tune_to_model(resume, teaching, task, sizes, |c, _| {
        on_check(c);
        Ok(())
    })
    .map(|(outcome, _)| outcome)
}

/// Where a fine-tuning starts: from `model` with `checks` already done (a resumed run; the
/// last check's iteration is the iterations done), or fresh.
#[derive(Debug, Clone)]
pub struct Resume {
    /// The model to continue from.
    pub model: TrainedModel,
    /// The checks done so far (none for a fresh start).
    pub checks: Vec<Check>,
}

impl Resume {
    /// A fresh start from `model`.
    pub fn fresh(model: TrainedModel) -> Self {
        Self { model, checks: Vec::new() }
    }
}

/// [`fine_tune_until_success`] from `from`, also returning the model at the last check (the
/// successful one, or the one at the cap). `on_check` sees each check with the model at it
/// (progress, checkpoints, snapshots); its error stops the run.
pub fn fine_tune_to_model(
    from: Resume,
    teaching: &SequenceSet,
    task: &Task,
    sizes: &Sizes,
    mut on_check: impl FnMut(&Check, &TrainedModel) -> Result<()>,
) -> Result<(FineTuneOutcome, TrainedModel)> {
    let demo = sizes.demo();
    let Resume { model: mut current, mut checks } = from;
    let batch = Batch::new(&current.model, &nn_sequences(teaching, 0))?;
    let tc = fine_tune_config(sizes);
    let mut trainer = Trainer::new(&current.model, current.params.clone(), tc)?;
    let required = task_turns(task);
    let taught = taught_count(task, &demo, teaching)?;
    let completes = |count: usize| (taught.min(required)..=required).contains(&count);
    let outcome = |checks: Vec<Check>, success| FineTuneOutcome {
        taught_count: taught,
        success_iteration: success,
        checks,
    };
    if let Some(last) = checks.last().filter(|c| completes(c.count)) {
        let success = Some(last.iteration);
        return Ok((outcome(checks, success), current));
    }
    let schedule = Schedule {
        done: checks.last().map_or(0, |c| c.iteration),
        max_iterations: sizes.max_iterations,
        every: sizes.check_every,
        stop_below: None,
    };
    let mut success = None;
    run_loop(&mut trainer, &batch, scored_values(&batch), &schedule, |tick| {
        current.params.clone_from(tick.params);
        let run = execute_generated(task, &demo, &current, teaching)?;
        let check = Check {
            iteration: tick.iteration,
            mse: tick.loss,
            turns: run.score.progress,
            count: run.score.count,
        };
        checks.push(check);
        on_check(&check, &current)?;
        if completes(run.score.count) {
            success = Some(tick.iteration);
            return Ok(Flow::Stop);
        }
        Ok(Flow::Continue)
    })?;
    Ok((outcome(checks, success), current))
}

/// Turns or cycles that the teaching signal's own joint angles complete when run offline as
/// set points ([`execute_offline`], as a generated motion is checked).
///
/// A generated motion succeeds when it completes at least this many (capped at the task's
/// count) and no more than the task's count. Under `literal` and for the crank under
/// `passive-rich` the teaching completes all of them, so success is the task's exact count;
/// under `passive-rich` no measured door window gives a teaching signal that covers all 30
/// cycles (28 at the default 30°, `examples/joint_model_probe.rs`), so a generation that
/// reproduces the taught motion is not failed for the cycles the teaching itself misses.
pub(crate) fn taught_count(task: &Task, demo: &DemoParams, teaching: &SequenceSet) -> Result<usize> {
    let targets = crate::tasks::replay_targets(teaching)?;
    Ok(execute_offline(task, demo, &targets)?.score.count)
}

/// Count of [`crate::tasks::TaskScore::count`] that is a success: every taught turn or cycle,
/// no more ([`crate::tasks::TaskScore::completes`]).
pub(crate) fn task_turns(task: &Task) -> usize {
    match task {
        Task::Crank(c) => c.turns,
        Task::Door(d) => d.cycles,
        Task::Drawer(d) => d.cycles,
    }
}

/// The teaching signal of `task` (cached as npz under `<kind>-teaching`).
pub fn teaching_signal(
    ctx: &Context<'_>,
    kind: TaskKind,
    task: &Task,
    demo: &DemoParams,
) -> Result<SequenceSet> {
    let name = format!("{}-teaching", kind.name());
    let (dir, cached) = ctx.cache.get_or_compute(&name, &(task, demo), |dir| {
        demonstration(task, demo)?.write_npz(&dir.join("teaching.npz"))
    })?;
    ctx.progress.event(Event::Artefact { name: &name, cached });
    SequenceSet::read_npz(&dir.join("teaching.npz"))
}

/// The pre-trained model of (babbling, seed), cached, with its training log.
pub fn pretrained(
    ctx: &Context<'_>,
    babbling: &BabblingConfig,
    config: &TrainingConfig,
) -> Result<(TrainedModel, TrainingLog)> {
    let name = format!("fig2.6-pretrained-{:?}-{}", babbling.mode, babbling.count).to_lowercase();
    let key = (babbling, config);
    let (dir, cached) = ctx.cache.get_or_compute(&name, &key, |dir| {
        let set = babbling::generate(babbling)?;
        // Checkpoints in the cache's work folder: a killed run resumes the pre-training.
        let work = ctx.cache.work_folder(&name, &key)?;
        let (model, log) = pretrain(&set, config, Some(&work))?;
        model.save(&dir.join("model"))?;
        write_json(&dir.join("log.json"), &log)
    })?;
    ctx.cache.finish_work(&name, &key);
    ctx.progress.event(Event::Artefact { name: &name, cached });
    Ok((TrainedModel::load(&dir.join("model"))?, read_json(&dir.join("log.json"))?))
}

/// A fine-tuning of one (task, condition, seed) as [`fine_tuned`] caches it.
#[derive(Debug, Clone)]
pub(crate) struct FineTuned {
    /// Checks and success.
    pub outcome: FineTuneOutcome,
    /// The model at the last check (the successful one, or the one at the cap).
    pub model: TrainedModel,
    /// Pre-training's log (`None` for direct learning).
    pub babbling: Option<TrainingLog>,
    /// The model after [`Sizes::snapshot_iteration`] iterations, when the sizes ask for one
    /// and the run got that far (it stops at its success); [`snapshot_model`] gives it always.
    pub snapshot: Option<TrainedModel>,
}

/// One cached fine-tuning a cell asks for: task `kind` after `babbling` (`None`: direct
/// learning from random weights) for `seed`, at `sizes` (already [`Sizes::for_task`]);
/// `experiment` and `cell` name its progress events. Figures 2.6 and 2.8 and the PD comparison
/// ask for the same ones ([`FineTuning::run`], [`FineTuning::snapshot`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct FineTuning<'a> {
    /// Experiment id of the progress events.
    pub experiment: &'a str,
    /// Cell id of the progress events.
    pub cell: &'a str,
    /// The task.
    pub kind: TaskKind,
    /// Sizes (already [`Sizes::for_task`]).
    pub sizes: &'a Sizes,
    /// The pre-training's babbling; `None` for direct learning.
    pub babbling: Option<&'a BabblingConfig>,
    /// Seed of the fine-tuning's initial states (and of the babbling's model).
    pub seed: u64,
}

/// The cached fine-tuning `request` asks for ([`FineTuning`]).
///
/// The run checkpoints its model and checks every [`CHECKPOINT_CHECKS`] checks in the cache's
/// work folder and resumes from there (exactly, for plain gradient descent, whose state is the
/// parameters; Adam's moments are not kept).
/// The run saves the model at [`Sizes::snapshot_iteration`] when it gets that far;
/// [`snapshot_model`] continues a run that succeeded earlier.
pub(crate) fn fine_tuned(ctx: &Context<'_>, request: &FineTuning<'_>) -> Result<FineTuned> {
    let FineTuning { kind, sizes, babbling, seed, .. } = *request;
    let name = fine_tuned_name(kind, babbling);
    let keyed = sizes.keyed();
    let key = (kind, &keyed, babbling, seed);
    let (dir, cached) = ctx.cache.get_or_compute(&name, &key, |dir| {
        let work = ctx.cache.work_folder(&name, &key)?;
        let done = fine_tune_fresh_or_resumed(ctx, request, &work)?;
        done.model.save(&dir.join("model"))?;
        if let Some(s) = &done.snapshot {
            s.save(&dir.join("snapshot"))?;
        }
        write_json(&dir.join("outcome.json"), &done.outcome)?;
        write_json(&dir.join("babbling.json"), &done.babbling)
    })?;
    ctx.cache.finish_work(&name, &key);
    ctx.progress.event(Event::Artefact { name: &name, cached });
    let snapshot = dir.join("snapshot");
    Ok(FineTuned {
        outcome: read_json(&dir.join("outcome.json"))?,
        model: TrainedModel::load(&dir.join("model"))?,
        babbling: read_json(&dir.join("babbling.json"))?,
        snapshot: if snapshot.is_dir() { Some(TrainedModel::load(&snapshot)?) } else { None },
    })
}

/// The cache name of a [`fine_tuned`] run: `<task>-finetuned-<mode>-<count>` or
/// `<task>-finetuned-none`.
fn fine_tuned_name(kind: TaskKind, babbling: Option<&BabblingConfig>) -> String {
    match babbling {
        Some(b) => format!("{}-finetuned-{:?}-{}", kind.name(), b.mode, b.count).to_lowercase(),
        None => format!("{}-finetuned-none", kind.name()),
    }
}

/// The model after [`Sizes::snapshot_iteration`] fine-tuning iterations of the cached
/// [`fine_tuned`] run of `request` (the PD comparison's "90,000 training iterations", §2.3.4.3), or its
/// final model when the sizes ask for no snapshot or the cap comes first.
///
/// A run that got past the snapshot's iteration saved it on the way. One that succeeded
/// earlier stopped there; it is continued from its successful model to the snapshot's
/// iteration without checks, as a cached artefact of its own (`<run>-snapshot`): with plain
/// gradient descent, whose state is the parameters, that is the model an uninterrupted run
/// would have had (Adam's moments are not kept). So only the experiment that needs a snapshot
/// pays for it, and Figure 2.6's runs stop at their success.
pub(crate) fn snapshot_model(ctx: &Context<'_>, request: &FineTuning<'_>) -> Result<TrainedModel> {
    let FineTuning { cell, kind, sizes, babbling, seed, .. } = *request;
    let done = fine_tuned(ctx, request)?;
    let Some(n) = sizes.snapshot_iteration.filter(|&n| n <= sizes.max_iterations) else {
        return Ok(done.model);
    };
    if let Some(snapshot) = done.snapshot {
        return Ok(snapshot);
    }
    let last = done.outcome.checks.last().map_or(0, |c| c.iteration);
    if last > n {
        return Err(Error::data(
            cell,
            format!("the fine-tuning ran to {last} iterations but kept no model at {n} (a stale cache?)"),
        ));
    }
    let name = format!("{}-snapshot", fine_tuned_name(kind, babbling));
    let key = (kind, sizes.keyed(), babbling, seed, n);
    let (dir, cached) = ctx.cache.get_or_compute(&name, &key, |dir| {
        let teaching = teaching_signal(ctx, kind, &sizes.task(kind), &sizes.demo())?;
        train_on(done.model.clone(), &teaching, sizes, last, n)?.save(&dir.join("model"))
    })?;
    ctx.progress.event(Event::Artefact { name: &name, cached });
    TrainedModel::load(&dir.join("model"))
}

/// Checks between two checkpoints of [`fine_tuned`] (10,000 iterations at full size).
pub(crate) const CHECKPOINT_CHECKS: usize = 10;

#[allow(clippy::too_many_arguments)]
fn fine_tune_fresh_or_resumed(ctx: &Context<'_>, request: &FineTuning<'_>, work: &Path) -> Result<FineTuned> {
    let FineTuning { experiment, cell, kind, sizes, .. } = *request;
    let task = sizes.task(kind);
    let teaching = teaching_signal(ctx, kind, &task, &sizes.demo())?;
    let (start, babbling_log) = start_model(ctx, request, &teaching)?;
    let (ckpt, snap) = (work.join("checkpoint"), work.join("snapshot"));
    let resume = if ckpt.join("checks.json").exists() {
        Resume { model: TrainedModel::load(&ckpt)?, checks: read_json(&ckpt.join("checks.json"))? }
    } else {
        Resume::fresh(start)
    };
    let cap = sizes.max_iterations as f64;
    let mut all = resume.checks.clone();
    let wanted = sizes.snapshot_iteration.filter(|&n| n <= sizes.max_iterations);
    let (outcome, model) = fine_tune_to_model(resume, &teaching, &task, sizes, |c, model| {
        let msg = format!("iteration {}, MSE {:.5}, progress {:.2}", c.iteration, c.mse, c.turns);
        let fraction = c.iteration as f64 / cap;
        ctx.progress.event(Event::CellProgress { experiment, cell, fraction, message: &msg });
        if wanted == Some(c.iteration) {
            model.save(&snap)?;
        }
        all.push(*c);
        if c.iteration % (CHECKPOINT_CHECKS * sizes.check_every.max(1)) == 0 {
            model.save(&ckpt)?;
            write_json(&ckpt.join("checks.json"), &all)?;
        }
        Ok(())
    })?;
    let snapshot = if snap.is_dir() { Some(TrainedModel::load(&snap)?) } else { None };
    Ok(FineTuned { outcome, model, babbling: babbling_log, snapshot })
}

/// The model the fine-tuning of `request` starts from, with the pre-training's log: the
/// (cached) pre-trained body model with fresh initial states for `teaching`
/// ([`fine_tune_start`]), or fresh weights for direct learning (log `None`).
pub(crate) fn start_model(
    ctx: &Context<'_>,
    request: &FineTuning<'_>,
    teaching: &SequenceSet,
) -> Result<(TrainedModel, Option<TrainingLog>)> {
    let tune = request.sizes.tuning(request.seed);
    match request.babbling {
        Some(b) => {
            let (model, log) = pretrained(ctx, b, &request.sizes.pretraining(b))?;
            Ok((fine_tune_start(&model, teaching, &tune)?, Some(log)))
        }
        None => Ok((fresh_model(teaching, &tune)?, None)),
    }
}

/// How fine-tuning changed the start model's weights ([`start_model`] to `tuned`): the
/// relative change `‖Δw‖ / ‖w‖` and the share of `Σ|Δw|` carried by the largest 1 % of the
/// weights (claim 2.6-h, "excessive changes only in a small number of weights", §2.3.4.1).
pub(crate) fn weight_change(
    ctx: &Context<'_>,
    request: &FineTuning<'_>,
    tuned: &TrainedModel,
) -> Result<WeightChange> {
    let task = request.sizes.task(request.kind);
    let teaching = teaching_signal(ctx, request.kind, &task, &request.sizes.demo())?;
    let (start, _) = start_model(ctx, request, &teaching)?;
    Ok(WeightChange {
        relative: relative_weight_change(&tuned.params, &start.params),
        top1_share: weight_change_concentration(&tuned.params, &start.params, TOP_WEIGHT_FRACTION),
    })
}

/// The fraction of the weights whose share of the change [`weight_change`] reports (choice).
pub(crate) const TOP_WEIGHT_FRACTION: f64 = 0.01;

/// A fine-tuning's weight change ([`weight_change`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct WeightChange {
    /// `‖Δw‖ / ‖w‖` over weights and biases.
    pub relative: f64,
    /// The share of `Σ|Δw|` the largest 1 % of the changes carry.
    pub top1_share: f64,
}

/// Fine-tunes `model` (after `done` iterations) on `teaching` to `until` iterations, without
/// checks.
fn train_on(
    model: TrainedModel,
    teaching: &SequenceSet,
    sizes: &Sizes,
    done: usize,
    until: usize,
) -> Result<TrainedModel> {
    let batch = Batch::new(&model.model, &nn_sequences(teaching, 0))?;
    let tc = fine_tune_config(sizes);
    let mut trainer = Trainer::new(&model.model, model.params.clone(), tc)?;
    let schedule = Schedule { done, max_iterations: until, every: until.max(1), stop_below: None };
    run_loop(&mut trainer, &batch, scored_values(&batch), &schedule, |_| Ok(Flow::Continue))?;
    Ok(TrainedModel { params: trainer.into_params(), ..model })
}

/// Fine-tuning's trainer config: every parameter, closed loop (eq. 2.3), the sizes' optimiser
/// and products (public for `examples/crank_iteration_probe.rs` and `benches/fine_tune.rs`, which time the
/// cells' iteration).
pub fn fine_tune_config(sizes: &Sizes) -> TrainConfig {
    TrainConfig {
        optimiser: sizes.fine_tune_optimiser.clone(),
        input_mode: InputMode::ClosedLoop,
        trainable: Trainable::All,
        products: sizes.fine_tune_products,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::{ArtefactCache, Progress, Silent};

    #[test]
    fn the_estimates_cap_shares_are_those_of_the_fig2_6_cells_on_record() {
        let runs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/runs");
        for (run, joint_model) in
            [("ch2-passive-rich", JointModel::PassiveRich), ("ch2-literal", JointModel::Literal)]
        {
            for kind in [TaskKind::Crank, TaskKind::Door] {
                let dir = runs.join(run).join("fig2.6/cells");
                let (mut cells, mut used) = (0, 0.0);
                for entry in std::fs::read_dir(&dir).unwrap() {
                    let path = entry.unwrap().path();
                    let name = path.file_name().unwrap().to_string_lossy().into_owned();
                    if name.starts_with(&format!("{}__", kind.name())) && name.ends_with(".json") {
                        let record: serde_json::Value = read_json(&path).unwrap();
                        used += record["result"]["iterations"].as_f64().unwrap();
                        cells += 1;
                    }
                }
                assert_eq!(cells, 50, "{run} {kind:?}");
                let measured = used / (50.0 * Sizes::full().for_task(kind).max_iterations as f64);
                let share = expected_cap_share(kind, joint_model);
                assert!((share - measured).abs() < 0.005, "{run} {kind:?}: {share} against {measured:.4}");
            }
        }
    }

    #[test]
    fn the_calibration_times_the_network_and_length_the_crank_fine_tunes() {
        let sizes = Sizes::full();
        let teaching = demonstration(&sizes.crank(), &sizes.demo()).unwrap();
        let start = fresh_model(&teaching, &sizes.tuning(0)).unwrap();
        let calibration = calibration_model().unwrap();
        assert_eq!(start.model.n_io(), calibration.n_io());
        assert_eq!(start.model.n_nodes(), calibration.n_nodes());
        assert_eq!(teaching.max_steps(), 979);
        let seconds = calibration_iteration_seconds(1).unwrap();
        assert!(seconds.is_finite() && seconds > 0.0, "{seconds}");
        let speed = MachineSpeed { iteration_seconds: 3e-3, reference_seconds: 2e-3 };
        assert_eq!(speed.slowdown(), 1.5);
    }

    /// Direct learning of the 1-turn crank by plain gradient descent, checked every 20
    /// iterations up to 60, with a snapshot at 40.
    fn tiny() -> Sizes {
        Sizes {
            max_iterations: 60,
            check_every: 20,
            fine_tune_optimiser: gradient_descent(FINE_TUNE_ALPHA),
            snapshot_iteration: Some(40),
            ..Sizes::quick()
        }
    }

    fn in_cache<T>(root: &Path, f: impl FnOnce(&Context<'_>) -> T) -> T {
        in_cache_with(root, &Silent, f)
    }

    fn in_cache_with<T>(root: &Path, progress: &dyn Progress, f: impl FnOnce(&Context<'_>) -> T) -> T {
        let settings = Settings::new(true, Some(1), vec!["fig2.6".into()]);
        let cache = ArtefactCache::new(root);
        f(&Context { settings: &settings, cache: &cache, progress })
    }

    /// Counts the checks a run reports (its `CellProgress` events).
    #[derive(Default)]
    struct Checks(std::sync::atomic::AtomicUsize);

    impl Progress for Checks {
        fn event(&self, event: Event<'_>) {
            if matches!(event, Event::CellProgress { .. }) {
                self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
        }
    }

    fn run(ctx: &Context<'_>, sizes: &Sizes) -> FineTuned {
        let request = FineTuning {
            experiment: "fig2.6",
            cell: "crank/none/seed0",
            kind: TaskKind::Crank,
            sizes,
            babbling: None,
            seed: 0,
        };
        fine_tuned(ctx, &request).unwrap()
    }

    #[test]
    fn a_fine_tuning_resumed_from_its_checkpoint_ends_where_an_uninterrupted_one_does() {
        let sizes = tiny();
        let whole = tempfile::tempdir().unwrap();
        let uninterrupted = in_cache(whole.path(), |ctx| run(ctx, &sizes));
        assert_eq!(uninterrupted.outcome.checks.len(), 3, "{:?}", uninterrupted.outcome);

        // The same run, stopped after its first check: its checkpoint is put where `fine_tuned`
        // keeps it, then the run is asked for again.
        let parts = tempfile::tempdir().unwrap();
        let reported = Checks::default();
        let resumed = in_cache_with(parts.path(), &reported, |ctx| {
            let name = fine_tuned_name(TaskKind::Crank, None);
            let key = (TaskKind::Crank, &sizes.keyed(), None::<&BabblingConfig>, 0_u64);
            let work = ctx.cache.work_folder(&name, &key).unwrap();
            let task = sizes.task(TaskKind::Crank);
            let teaching = teaching_signal(ctx, TaskKind::Crank, &task, &sizes.demo()).unwrap();
            let start = fresh_model(&teaching, &sizes.tuning(0)).unwrap();
            let first = Sizes { max_iterations: 20, ..sizes.clone() };
            let (outcome, model) =
                fine_tune_to_model(Resume::fresh(start), &teaching, &task, &first, |_, _| Ok(())).unwrap();
            model.save(&work.join("checkpoint")).unwrap();
            write_json(&work.join("checkpoint").join("checks.json"), &outcome.checks).unwrap();
            run(ctx, &sizes)
        });
        assert_eq!(reported.0.into_inner(), 2, "only the checks after the checkpoint ran again");
        assert_eq!(resumed.outcome, uninterrupted.outcome);
        assert_eq!(resumed.model.params, uninterrupted.model.params);
    }

    #[test]
    fn the_snapshot_is_the_model_after_its_iterations_however_it_is_reached() {
        let sizes = tiny();
        let dir = tempfile::tempdir().unwrap();
        in_cache(dir.path(), |ctx| {
            let done = run(ctx, &sizes);
            // The run went past iteration 40 and kept the model there.
            let kept = done.snapshot.clone().expect("the run passed the snapshot's iteration");
            let task = sizes.task(TaskKind::Crank);
            let teaching = teaching_signal(ctx, TaskKind::Crank, &task, &sizes.demo()).unwrap();
            let start = fresh_model(&teaching, &sizes.tuning(0)).unwrap();
            // Training on without checks, in two legs, as `snapshot_model` continues an early
            // success, gives the same bits.
            let half = train_on(start, &teaching, &sizes, 0, 20).unwrap();
            let legs = train_on(half, &teaching, &sizes, 20, 40).unwrap();
            assert_eq!(legs.params, kept.params);
            let request = |experiment, cell, sizes| FineTuning {
                experiment,
                cell,
                kind: TaskKind::Crank,
                sizes,
                babbling: None,
                seed: 0,
            };
            let via = snapshot_model(ctx, &request("pd-compare", "mtrnn/seed0", &sizes)).unwrap();
            assert_eq!(via.params, kept.params);
            // No snapshot asked for: the final model.
            let plain = Sizes { snapshot_iteration: None, ..sizes.clone() };
            let model = snapshot_model(ctx, &request("fig2.8", "none/seed0", &plain)).unwrap();
            assert_eq!(model.params, run(ctx, &plain).model.params);
        });
    }

    #[test]
    fn thesis_budgets_are_the_fig_2_6_caption_averages() {
        use BabblingMode::{Active, ActivePassive};
        let budget = |mode, count| thesis_babbling_iterations(mode, count);
        assert_eq!(budget(Active, 150), Some(27_000));
        assert_eq!(budget(ActivePassive, 1), Some(5_800));
        assert_eq!(budget(ActivePassive, 2), Some(10_000));
        assert_eq!(budget(ActivePassive, 150), Some(20_000));
        let full = Sizes::full();
        for condition in [Condition::Active150, Condition::Ap1, Condition::Ap2, Condition::Ap150] {
            let b = full.babbling(condition, 3).unwrap();
            let config = full.pretraining(&b);
            assert_eq!(Some(config.max_iterations), budget(b.mode, b.count), "{condition:?}");
            assert_eq!(config.target_mse, 0.0, "{condition:?}: a fixed budget, no early stop");
            assert_eq!(config.init.seed, 3, "{condition:?}: the weights' seed is the babbling's");
        }
    }

    #[test]
    fn the_pretrain_budget_setting_replaces_the_full_size_budget_and_the_pretrained_key() {
        use crate::reproduce::{Settings, cache_key};
        let with = |budget| {
            let settings =
                Settings { pretrain_budget: budget, ..Settings::new(false, None, vec!["fig2.6".into()]) };
            Sizes::for_settings(&settings)
        };
        let (default, thesis, mse) =
            (with(None), with(Some(PretrainBudget::Thesis)), with(Some(PretrainBudget::TargetMse)));
        assert_eq!(default.pretrain_budget, PretrainBudget::Thesis);
        assert_eq!(thesis.pretrain_budget, PretrainBudget::Thesis);
        assert_eq!(mse.pretrain_budget, PretrainBudget::TargetMse);
        let b = mse.babbling(Condition::Ap1, 0).unwrap();
        let config = mse.pretraining(&b);
        assert_eq!((config.max_iterations, config.target_mse), (160_000, 1e-4));
        let key = |s: &Sizes| cache_key("pretrained", &(&b, s.pretraining(&b)));
        assert_eq!(key(&default), key(&thesis));
        assert_ne!(key(&thesis), key(&mse), "a converged body must not be read for a thesis-budget one");
    }

    #[test]
    fn f32_single_fine_tuning_has_keys_of_its_own_and_the_default_keeps_the_keys_on_record() {
        // The fine-tuned models on record (`docs/runs/*/cache/crank-finetuned-*`) were keyed
        // by sizes that had no products field: the default must serialise as they did, and
        // `f32-single` (other numbers) must never read them, nor resume their folder.
        use crate::reproduce::{Settings, cache_key};
        let with = |products| Settings {
            fine_tune_products: products,
            ..Settings::new(false, None, vec!["fig2.6".into()])
        };
        let (default, single) = (with(None), with(Some(Products::F32Single)));
        let (a, b) = (Sizes::for_settings(&default), Sizes::for_settings(&single));
        assert_eq!(fine_tune_config(&a).products, Products::F32);
        assert_eq!(fine_tune_config(&b).products, Products::F32Single);
        let text = serde_json::to_string(&a.keyed()).unwrap();
        assert!(!text.contains("fine_tune_products"), "{text}");
        let key = |s: &Sizes| {
            cache_key("crank-finetuned", &(TaskKind::Crank, s.keyed(), None::<&BabblingConfig>, 0_u64))
        };
        assert_ne!(key(&a), key(&b));
        let back: Sizes = serde_json::from_str(&serde_json::to_string(&b).unwrap()).unwrap();
        assert_eq!(back.fine_tune_products, Products::F32Single);
        assert!(default.continued_by(&single).is_err() && single.continued_by(&default).is_err());
        assert!(single.continued_by(&single).is_ok());
        assert!(b.fine_tune_iteration_seconds() < a.fine_tune_iteration_seconds());
    }
}
