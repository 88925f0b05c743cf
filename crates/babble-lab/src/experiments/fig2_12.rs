//! Figure 2.12 (§2.5.3): learning cycles until the S-MTRNN's generated motion turns the planar
//! crank 5 times or opens and closes the planar door 10 times, without babbling, after random
//! babbling and after exploratory babbling; plus Figure 2.13 (generated mechanism angle against
//! the teaching signal) and a map of the predicted variance before and after exploration.
//!
//! Conditions (cells task x condition x seed; the babbling artefacts are shared per seed):
//! * `none`: the task learned from random weights;
//! * `random`: S-MTRNN trained on N_r = 15 random motions, then on those and 15 more random
//!   motions (30 in all);
//! * `exploratory`: the same first phase, then on the 15 random motions and the N_e = 15
//!   exploratory ones made from them by eq. 2.17 (`explore::babbling`).
//!
//! **Which union (babble's reading).** The thesis trains the S-MTRNN on the exploratory motions
//! after it learned the random ones (Figure 2.11) and compares with "random motor babbling
//! with the same number of motion patterns" (§2.5.3). So both conditions continue from the
//! same first-phase network and train for the same iterations on 30 motions, 15 of which are
//! shared; they differ only in how the other 15 were made (noise guided by the variance vs.
//! fresh random draws). The union keeps the first 15 so the second phase does not forget them.
//!
//! Fine-tuning (like Figure 2.6): the pre-trained weights with a fresh `Cs(0)` for the task
//! sequence, trained on the teaching signal with half-teacher-forced input
//! ([`teacher_forced_mode`], as on babbling); every `check_every` iterations the
//! network regenerates the sequence from its `Cs(0)` and the first teaching row, and the
//! three joint-angle outputs, unscaled, are the PD set points of an offline run. A cell's
//! result is the first checked iteration at which the run succeeds (failed cells count at the
//! cap) and the wall time of that learning cycle (training plus checks).

use std::path::{Path, PathBuf};
use std::time::Instant;

use babble_nn::mtrnn::{Batch, InferenceConfig, TrainConfig, Trainable, Trainer};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::dataset::SequenceSet;
use crate::error::{Error, Result};
use crate::explore::babbling::{
    self, ExplorationConfig, MotionPlan, PlanarBabblingConfig, exploratory_plans, plan_change_deg,
};
use crate::explore::planar::PlanarConfig;
use crate::explore::tasks::{PlanarExecution, PlanarTask, PlanarTaskKind, execute_offline, teaching_signal};
use crate::explore::variance::{
    SmtrnnTraining, adam, fresh_smtrnn, sequence_means, teacher_forced_mode, train_smtrnn, trained_variance,
    unseen_variance, with_more_sequences,
};
use crate::output::{read_json, write_csv_text, write_json};
use crate::plot::{Bar, BarPlot, LinePlot, Series, bar_plot, line_plot, success_label};
use crate::reproduce::{
    Cell, Claim, Context, Event, Evidence, Experiment, Reduced, Settings, Verdict, typed_results,
};
use crate::stats::{Observation, compare_censored, kaplan_meier, mean, median, std_dev};
use crate::training::{
    Flow, Schedule, TrainedModel, TrainingConfig, fine_tune_start, run_loop, scored_values,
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
}

impl Condition {
    /// All conditions, in the figure's order.
    pub const ALL: [Condition; 3] = [Self::None, Self::Random, Self::Exploratory];

    /// The id used in cells and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Random => "random",
            Self::Exploratory => "exploratory",
        }
    }

    /// Parses [`Condition::name`].
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// The two tasks, in the figure's order.
pub const TASKS: [PlanarTaskKind; 2] = [PlanarTaskKind::Crank, PlanarTaskKind::Door];

fn task_name(kind: PlanarTaskKind) -> &'static str {
    match kind {
        PlanarTaskKind::Crank => "crank",
        PlanarTaskKind::Door => "door",
    }
}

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
    /// Fine-tuning cap. Full 30,000 (babble's; the thesis's slowest mean is in the thousands).
    pub max_iterations: usize,
    /// Closed-loop check every K iterations. Full 250 (babble's; the thesis does not say).
    pub check_every: usize,
    /// Crank turns. Full 5 (§2.5.2.3).
    pub crank_turns: usize,
    /// Door cycles. Full 10 (§2.5.2.3).
    pub door_cycles: usize,
    /// Adam learning rate of babbling and fine-tuning. Full 3e-3 (babble's: at 1e-3 no quick
    /// cell succeeded within 3000 iterations; at 3e-3 the door did, `none` at 2250).
    pub learning_rate: f64,
    /// σ² of eq. 2.17 and its reading.
    pub exploration: ExplorationConfig,
    /// Teacher ratio of the S-MTRNN's training input, babbling and fine-tuning. Full 0.5
    /// (babble's reading and its measurements: [`teacher_forced_mode`]).
    pub teacher_ratio: f64,
}

impl Sizes {
    /// The thesis's protocol.
    pub fn full() -> Self {
        Self {
            seeds: 5,
            babbling_count: 15,
            babbling_iterations: 10_000,
            max_iterations: 30_000,
            check_every: 250,
            crank_turns: 5,
            door_cycles: 10,
            learning_rate: 3e-3,
            exploration: ExplorationConfig::default(),
            teacher_ratio: SmtrnnTraining::default().teacher_ratio,
        }
    }

    /// CI-sized: 1 seed, 1 crank turn and 1 door cycle (the thesis's speeds), 2000 babbling
    /// iterations per phase, cap 6000 checked every 250 (about 60 s wall with 2 jobs).
    pub fn quick() -> Self {
        Self {
            seeds: 1,
            babbling_iterations: 2000,
            max_iterations: 6000,
            crank_turns: 1,
            door_cycles: 1,
            ..Self::full()
        }
    }

    /// Sizes for `settings` (`--seeds` overrides the seed count).
    pub fn for_settings(settings: &Settings) -> Self {
        let base = if settings.quick { Self::quick() } else { Self::full() };
        Self { seeds: settings.seeds_or(base.seeds), ..base }
    }

    /// The planar task at these sizes.
    pub fn task(&self, kind: PlanarTaskKind) -> PlanarTask {
        match kind {
            PlanarTaskKind::Crank => PlanarTask { repetitions: self.crank_turns, ..PlanarTask::crank() },
            PlanarTaskKind::Door => PlanarTask { repetitions: self.door_cycles, ..PlanarTask::door() },
        }
    }

    /// Random babbling of `seed`, motions `first..first + babbling_count`.
    pub fn babbling(&self, seed: u64, first: u64) -> PlanarBabblingConfig {
        PlanarBabblingConfig { count: self.babbling_count, seed, first_index: first, ..Default::default() }
    }

    /// S-MTRNN training of one babbling phase.
    pub fn smtrnn(&self, seed: u64) -> SmtrnnTraining {
        let mut t = SmtrnnTraining {
            iterations: self.babbling_iterations,
            optimiser: adam(self.learning_rate),
            teacher_ratio: self.teacher_ratio,
            ..Default::default()
        };
        t.init.seed = seed;
        t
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
pub struct VarianceRecord {
    /// Per-step mean joint-angle variance \[deg²\] of the 15 random motions under the
    /// first-phase network (learned `Cs(0)`).
    pub random_before: Vec<Vec<f64>>,
    /// The same for the 15 exploratory motions under the first-phase network (inferred `Cs(0)`).
    pub exploratory_before: Vec<Vec<f64>>,
    /// All 30 motions under the second-phase network (learned `Cs(0)`).
    pub union_after: Vec<Vec<f64>>,
    /// The amplitude a_i of eq. 2.17 per random motion.
    pub amplitudes: Vec<f64>,
    /// Mean |change| of the commanded angles per motion \[deg\].
    pub plan_change_deg: Vec<f64>,
}

/// The second-phase network of `condition` (random or exploratory) for `seed`, cached.
fn second_phase(ctx: &Context<'_>, sizes: &Sizes, condition: Condition, seed: u64) -> Result<TrainedModel> {
    let name = format!("fig2_12-{}-union", condition.name());
    let key = (sizes.babbling(seed, 0), sizes.smtrnn(seed), &sizes.exploration, condition);
    let (dir, cached) = ctx.cache.get_or_compute(&name, &key, |dir| {
        let (set_a, plans_a, model_a) = first_phase(ctx, sizes, seed)?;
        let b = sizes.babbling(seed, sizes.babbling_count as u64);
        let second = match condition {
            Condition::Exploratory => {
                let (set_e, record) = explore(sizes, seed, &set_a, &plans_a, &model_a, &b)?;
                write_json(&dir.join("variance_partial.json"), &record)?;
                set_e
            }
            _ => babbling::random_babbling(&b)?,
        };
        let all = union(&set_a, &second);
        let t = sizes.smtrnn(seed);
        let start = with_more_sequences(&model_a, second.sequences.len(), &t.init);
        let (model, curve) = train_smtrnn(start, &all, &t)?;
        if condition == Condition::Exploratory {
            let mut record: VarianceRecord = read_json(&dir.join("variance_partial.json"))?;
            record.union_after = trained_variance(&model, &all)?;
            write_json(&dir.join("variance.json"), &record)?;
        }
        all.write_npz(&dir.join("babbling.npz"))?;
        write_json(&dir.join("curve.json"), &curve)?;
        model.save(&dir.join("model"))
    })?;
    ctx.progress.event(Event::Artefact { name: &name, cached });
    TrainedModel::load(&dir.join("model"))
}

/// Eq. 2.17 on the first-phase motions: variance, noisy plans, their execution.
fn explore(
    sizes: &Sizes,
    seed: u64,
    set_a: &SequenceSet,
    plans_a: &[MotionPlan],
    model_a: &TrainedModel,
    b: &PlanarBabblingConfig,
) -> Result<(SequenceSet, VarianceRecord)> {
    let before = trained_variance(model_a, set_a)?;
    let v = sequence_means(&before);
    let limits = b.planar.moving_limits()?;
    let exploration = ExplorationConfig { seed, ..sizes.exploration.clone() };
    let plans_e = exploratory_plans(&exploration, plans_a, &v, &limits);
    let set_e = babbling::execute_plans(b, &plans_e)?;
    let v_mean = mean(&v);
    let record = VarianceRecord {
        exploratory_before: unseen_variance(model_a, &set_e, &InferenceConfig::default())?,
        random_before: before,
        union_after: Vec::new(),
        amplitudes: v.iter().map(|&vi| babbling::noise_amplitude(v_mean, vi)).collect(),
        plan_change_deg: plans_a.iter().zip(&plans_e).map(|(a, e)| plan_change_deg(e, a)).collect(),
    };
    Ok((set_e, record))
}

/// The exploratory artefact's variance record for `seed` (computes it if needed).
pub fn variance_record(ctx: &Context<'_>, sizes: &Sizes, seed: u64) -> Result<VarianceRecord> {
    second_phase(ctx, sizes, Condition::Exploratory, seed)?;
    let name = "fig2_12-exploratory-union";
    let key = (sizes.babbling(seed, 0), sizes.smtrnn(seed), &sizes.exploration, Condition::Exploratory);
    let (dir, _) = ctx.cache.get_or_compute(name, &key, |_| Ok(()))?;
    read_json(&dir.join("variance.json"))
}

/// The teaching signal of `task` (cached) and the demonstration's mechanism angles.
fn teaching(ctx: &Context<'_>, task: &PlanarTask) -> Result<(SequenceSet, Vec<f64>)> {
    let planar = PlanarConfig::default();
    let (dir, cached) = ctx.cache.get_or_compute("fig2_12-teaching", &(task, &planar), |dir| {
        let (set, demo) = teaching_signal(task, &planar)?;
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
    model: &TrainedModel,
    teaching: &SequenceSet,
) -> Result<PlanarExecution> {
    let steps = teaching.sequences.first().map_or(0, |s| s.steps);
    let targets: Vec<[f64; 3]> = model
        .offline_targets(teaching, steps, 3, "planar teaching signal")?
        .into_iter()
        .map(|row| [row[0], row[1], row[2]])
        .collect();
    execute_offline(task, &PlanarConfig::default(), &targets)
}

/// One closed-loop check.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// Iterations done.
    pub iteration: usize,
    /// Negative log-likelihood per scored value (eq. 2.16).
    pub loss: f64,
    /// Completed turns or cycles.
    pub count: usize,
    /// Crank: fractional turns; door: largest angle \[deg\].
    pub progress: f64,
}

/// How fine-tuning ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FineTuneOutcome {
    /// First checked iteration that succeeds; `None` = not by the cap.
    pub success_iteration: Option<usize>,
    /// Wall time of the learning cycle (training and checks) \[s\].
    pub seconds: f64,
    /// Every check.
    pub checks: Vec<Check>,
    /// Mechanism angle of the last check's run \[rad\].
    pub last_mechanism: Vec<f64>,
}

/// Fine-tunes `start` on `teaching` until the generated motion succeeds on `task`.
pub fn fine_tune_until_success(
    start: TrainedModel,
    teaching: &SequenceSet,
    task: &PlanarTask,
    sizes: &Sizes,
    mut on_check: impl FnMut(&Check),
) -> Result<FineTuneOutcome> {
    let clock = Instant::now();
    let batch = Batch::new(&start.model, &crate::training::nn_sequences(teaching, 0))?;
    let scored = scored_values(&batch);
    let tc = TrainConfig {
        optimiser: adam(sizes.learning_rate),
        input_mode: teacher_forced_mode(sizes.teacher_ratio, start.model.n_io()),
        trainable: Trainable::All,
        ..TrainConfig::default()
    };
    let mut trainer = Trainer::new(&start.model, start.params.clone(), tc)?;
    let mut current = start;
    let (mut checks, mut last, mut success) = (Vec::new(), Vec::new(), None);
    let schedule = Schedule {
        done: 0,
        max_iterations: sizes.max_iterations,
        every: sizes.check_every,
        stop_below: None,
    };
    run_loop(&mut trainer, &batch, scored, &schedule, |tick| {
        current.params.clone_from(tick.params);
        let run = execute_generated(task, &current, teaching)?;
        let check = Check {
            iteration: tick.iteration,
            loss: tick.loss,
            count: run.score.count,
            progress: run.score.progress,
        };
        on_check(&check);
        checks.push(check);
        last = run.recording.mechanism;
        if task.succeeded(&run.score) {
            success = Some(tick.iteration);
            return Ok(Flow::Stop);
        }
        Ok(Flow::Continue)
    })?;
    Ok(FineTuneOutcome {
        success_iteration: success,
        seconds: clock.elapsed().as_secs_f64(),
        checks,
        last_mechanism: last,
    })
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
    let name = cell.params["condition"].as_str().unwrap_or("");
    let condition =
        Condition::parse(name).ok_or_else(|| Error::data(&cell.id, format!("unknown condition `{name}`")))?;
    let seed = cell.params["seed"]
        .as_u64()
        .ok_or_else(|| Error::data(&cell.id, format!("seed is not a number: {}", cell.params["seed"])))?;
    Ok((task, condition, seed))
}

impl Experiment for Fig2_12 {
    fn id(&self) -> &'static str {
        "fig2.12"
    }
    fn title(&self) -> &'static str {
        "planar crank and door: learning cycles without, after random and after exploratory babbling"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        // Full: 561 s of cell time for 5 seeds (280 s wall, 2 jobs) on an idle machine, c28c42f.
        let seeds = Sizes::for_settings(settings).seeds as f64;
        if settings.quick { 90.0 } else { 120.0 * seeds }
    }
    fn cells(&self, settings: &Settings) -> Result<Vec<Cell>> {
        let sizes = Sizes::for_settings(settings);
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
        let sizes = Sizes::for_settings(ctx.settings);
        let (kind, condition, seed) = cell_params(cell)?;
        let task = sizes.task(kind);
        let (teaching, _) = teaching(ctx, &task)?;
        let mut tune = TrainingConfig { preset: "ch2-smtrnn".into(), ..TrainingConfig::default() };
        tune.init.seed = seed;
        let start = match condition {
            Condition::None => fresh_smtrnn(&teaching, &sizes.smtrnn(seed))?,
            c => fine_tune_start(&second_phase(ctx, &sizes, c, seed)?, &teaching, &tune)?,
        };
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
            "seconds": outcome.seconds,
            "checks": outcome.checks,
            "last_mechanism": if seed == 0 { json!(outcome.last_mechanism) } else { Value::Null },
        }))
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        let sizes = Sizes::for_settings(ctx.settings);
        let typed: Vec<(&Cell, CellResult)> = typed_results(results)?;
        let group = |task: &str, c: Condition| -> Vec<&CellResult> {
            typed.iter().map(|(_, r)| r).filter(|r| r.task == task && r.condition == c).collect()
        };
        let mut summary = json!({"sizes": sizes});
        let mut reduced = Reduced::default();
        for kind in TASKS {
            let t = task_name(kind);
            let mut bars = Vec::new();
            for c in Condition::ALL {
                let g = group(t, c);
                let it: Vec<f64> = g.iter().map(|r| r.iterations as f64).collect();
                let rate = mean(&g.iter().map(|r| f64::from(u8::from(r.success))).collect::<Vec<_>>());
                let secs: Vec<f64> = g.iter().map(|r| r.seconds).collect();
                summary[t][c.name()] = json!({
                    "iterations_mean": mean(&it),
                    "iterations_std": std_dev(&it),
                    "iterations_median": median(&it),
                    "iterations_median_kaplan_meier": kaplan_meier(&iteration_observations(&g)).median(),
                    "seconds_mean": mean(&secs),
                    "seeds": it.len(),
                    "success_rate": rate,
                });
                bars.push(Bar {
                    label: success_label(c.name(), rate),
                    mean: mean(&it),
                    spread: std_dev(&it),
                });
            }
            let (ex, ra) = (group(t, Condition::Exploratory), group(t, Condition::Random));
            let cmp = compare_censored(&iteration_observations(&ex), &iteration_observations(&ra));
            summary[t]["reduction_exploratory_vs_random"] = json!(cmp.reduction);
            summary[t]["reduction_exploratory_vs_random_ci95"] = json!(cmp.ci.map(|c| [c.low, c.high]));
            summary[t]["p_value_log_rank_exploratory_vs_random"] = json!(cmp.p());
            let plot = BarPlot {
                title: format!("{t}: learning cycles to success (cap {})", sizes.max_iterations),
                y_label: "iterations (mean ± s.d. over seeds)".into(),
                bars,
            };
            reduced.figures.push(relative(dir, &bar_plot(&dir.join(format!("fig2_12_{t}")), &plot)?[1]));
            reduced.figures.push(relative(dir, &angle_plot(ctx, &sizes, kind, results, dir)?));
            let groups = Condition::ALL.map(|c| group(t, c));
            let (claims, goals) = claims_for(kind, &sizes, &groups, ctx.settings.quick);
            reduced.claims.extend(claims);
            reduced.goals.extend(goals);
        }
        write_json(&dir.join("summary.json"), &summary)?;
        write_cells_csv(&dir.join("cells.csv"), results)?;
        reduced.figures.push(relative(dir, &variance_map(&variance_record(ctx, &sizes, 0)?, dir)?));
        Ok(reduced)
    }
}

/// The fields of a cell's result that `reduce` scores, read back typed ([`typed_results`]): a
/// missing or mistyped field is an error naming the cell. `checks` and `last_mechanism` are
/// not read here (the angle plot reads the latter from seed 0's result).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellResult {
    /// `crank` or `door`.
    pub task: String,
    /// Babbling condition.
    pub condition: Condition,
    /// Seed.
    pub seed: u64,
    /// Whether the task succeeded by the cap.
    pub success: bool,
    /// First successful check, or the cap.
    pub iterations: usize,
    /// Wall time of the learning cycle \[s\] (a failed cell's: its capped run's).
    pub seconds: f64,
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
    let (_, teaching_angle) = teaching(ctx, &task)?;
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
            "full: {} seeds, cap {}, check every {}",
            sizes.seeds, sizes.max_iterations, sizes.check_every
        )
    }
}

/// The thesis claims of one task (learning cycles; wall time, full size only) and babble's
/// goal on wall time; `groups` are the cells of [`Condition::ALL`], in order.
fn claims_for(
    kind: PlanarTaskKind,
    sizes: &Sizes,
    groups: &[Vec<&CellResult>; 3],
    quick: bool,
) -> (Vec<Claim>, Vec<Claim>) {
    let (thesis_red, thesis_secs) = thesis_numbers(kind);
    let t = task_name(kind);
    let [_, ra, ex] = groups;
    let cmp = compare_censored(&iteration_observations(ex), &iteration_observations(ra));
    let median = |m: Option<f64>| m.map_or("> cap".to_string(), |m| format!("{m:.0}"));
    let evidence =
        Evidence::new(cmp.reduction, thesis_red / 100.0, "log-rank", cmp.p(), 0.05, cmp.n).with_ci(cmp.ci);
    let mut claims = vec![Claim::scored(
        format!("{t}: exploratory babbling needs fewer learning cycles than random babbling"),
        format!("{thesis_red} % fewer, t-test p < 0.05 (§2.5.3, Fig. 2.12)"),
        format!(
            "{:.1} % fewer (failures at the cap); Kaplan–Meier medians {} vs {} ({})",
            100.0 * cmp.reduction,
            median(cmp.medians.0),
            median(cmp.medians.1),
            setting(kind, sizes, quick)
        ),
        &evidence,
        &format!(
            ">= {thesis_red} % fewer learning cycles (capped mean; failures censored at the cap in the test)"
        ),
    )];
    if quick {
        // Quick runs are a different protocol (1 turn or cycle, small cap): no time claim.
        return (claims, Vec::new());
    }
    let secs: Vec<f64> =
        groups.iter().map(|g| mean(&g.iter().map(|r| r.seconds).collect::<Vec<_>>())).collect();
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
    };
    (claims, vec![goal])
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
