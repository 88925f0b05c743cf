//! The PD comparison of §2.3.4.3: the MTRNN fine-tuned on the crank after one active-passive
//! babbling motion for 90,000 iterations ("with 90,000 training iterations"; at quick size, the
//! model at its first successful check; [`crate::taskbody::snapshot_model`] of the fine-tuning
//! shared with Figure 2.6 and 2.8 in one run folder), run online (measured joint angles and end effector fed back, see
//! [`super::fig2_8`]), against PD control replaying the teaching signal's joint angles, on the
//! nominal 0.30 m crank under three disturbances the teaching never had:
//!
//! 1. `noise5`: uniform noise of ±5° on every measured joint angle (the thesis's "random noise
//!    between 0 to 5°"), drawn per sample interval, seen by the network's input *and* by the
//!    PD loop (both close on the measured angles, [`crate::tasks::online`]);
//! 2. `friction2`: Coulomb friction c = 2.0 N m on the crank;
//! 3. `torque2`: a constant 2.0 N m torque against the turning direction.
//!
//! plus `nominal` (no disturbance) as the reference. PD replay: the set point of interval k is
//! the teaching row k + 1 (`θ²_{k+1}` of §2.3.3, the same tracking as the demonstration's step
//! 2, active throughout). Success: every turn of the task. The thesis: the MTRNN succeeds in 100 %
//! of 10 seeds in every situation, PD fails.

use std::collections::BTreeMap;
use std::path::Path;

use babble_nn::mtrnn::InitialState;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::babbling::BabblingMode;
use crate::dataset::SequenceSet;
use crate::error::{Error, Result};
use crate::output::{write_csv_text, write_json};
use crate::plot::{Bar, BarPlot, bar_plot};
use crate::reproduce::{
    Cell, CellCost, Claim, Context, Evidence, Experiment, QUALITATIVE_ALPHA, Reduced, Settings,
    typed_results, verdict, weakest,
};
use crate::stats::{compare_rates, mean};
use crate::tasks::{CrankTask, Execution, SensorNoise, Task, pd_replay};
use crate::training::TrainedModel;

use super::fig2_6;
use super::fig2_8::{Feedback, OnlineRun, babbling_of, generalization_sizes, mtrnn_online};
use crate::taskbody::{Condition, FineTuning, Sizes, TaskKind, snapshot_model, teaching_signal};

/// Joint-angle noise amplitude of `noise5` \[deg\] (§2.3.4.3).
pub(crate) const NOISE_DEG: f64 = 5.0;
/// Crank Coulomb friction of `friction2` [N m] (§2.3.4.3).
pub(crate) const CRANK_FRICTION: f64 = 2.0;
/// Resisting torque of `torque2` [N m] (§2.3.4.3).
pub(crate) const RESISTING_TORQUE: f64 = 2.0;

/// The situations of the comparison, the reference first.
pub(crate) const DISTURBANCES: [&str; 4] = ["nominal", "noise5", "friction2", "torque2"];

/// The crank of `sizes` under `disturbance`, and the sensor noise of the run (seed `seed`).
pub fn disturbed(sizes: &Sizes, disturbance: &str, seed: u64) -> Result<(Task, SensorNoise)> {
    let mut crank = CrankTask { turns: sizes.crank_turns, steps: sizes.crank_steps, ..CrankTask::default() };
    let mut noise = SensorNoise { seed, ..SensorNoise::default() };
    match disturbance {
        "nominal" => {}
        "noise5" => noise.joint_deg = NOISE_DEG,
        "friction2" => crank.crank.friction = CRANK_FRICTION,
        "torque2" => crank.crank.resisting_torque = RESISTING_TORQUE,
        other => return Err(Error::data("pd-compare", format!("unknown disturbance `{other}`"))),
    }
    Ok((Task::Crank(crank), noise))
}

pub use crate::tasks::replay_targets;

/// One run of `method` (`mtrnn` with `model`, or `pd`) under `disturbance`.
fn run(
    method: &str,
    model: Option<&TrainedModel>,
    teaching: &SequenceSet,
    sizes: &Sizes,
    disturbance: &str,
    seed: u64,
) -> Result<Execution> {
    let (task, noise) = disturbed(sizes, disturbance, seed)?;
    let demo = sizes.demo();
    match model {
        Some(m) => mtrnn_online(
            &task,
            &demo,
            &noise,
            m,
            InitialState::Sequence(0),
            sizes.crank_steps,
            Feedback::FULL,
        ),
        None if method == "pd" => pd_replay(&task, &demo, &noise, &replay_targets(teaching)?),
        None => Err(Error::data("pd-compare", format!("method `{method}` needs a model"))),
    }
}

/// The comparison of §2.3.4.3.
#[derive(Debug, Clone, Copy, Default)]
pub struct PdCompare;

impl Experiment for PdCompare {
    fn id(&self) -> &'static str {
        "pd-compare"
    }
    fn title(&self) -> &'static str {
        "crank under joint noise, crank friction and a resisting torque: MTRNN (ap1) vs PD replay"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        if settings.quick {
            return 40.0;
        }
        // Its own part: training ap1's crank model on from its success to the snapshot, when the
        // run succeeds earlier, and ~2 s of disturbed runs a cell; the fine-tuning itself is
        // shared (`cell_seconds`).
        let sizes = generalization_sizes(settings);
        let expected = sizes.expected_fine_tune_seconds(TaskKind::Crank);
        let snapshot =
            sizes.snapshot_iteration.map_or(0.0, |n| n as f64 * sizes.fine_tune_iteration_seconds());
        sizes.seeds as f64 * ((snapshot - expected).max(0.0) + 2.0 * 2.0)
    }
    fn cell_seconds(&self, settings: &Settings, cell: &Cell) -> Option<CellCost> {
        if settings.quick {
            return None;
        }
        let sizes = generalization_sizes(settings);
        let seed = cell.params["seed"].as_u64()?;
        // Both methods run on ap1's crank body (Figure 2.6's, shared); the MTRNN also trains
        // it on to the snapshot when it succeeded earlier.
        let expected = sizes.expected_fine_tune_seconds(TaskKind::Crank);
        let snapshot =
            sizes.snapshot_iteration.map_or(0.0, |n| n as f64 * sizes.fine_tune_iteration_seconds());
        let own = if cell.params["method"].as_str() == Some("mtrnn") {
            (snapshot - expected).max(0.0)
        } else {
            0.0
        };
        Some(CellCost {
            own: own + 2.0 * 2.0,
            shared: sizes.body_shares(Condition::Ap1, seed, Some(TaskKind::Crank)),
        })
    }
    fn cells(&self, settings: &Settings) -> Result<Vec<Cell>> {
        let sizes = generalization_sizes(settings);
        Ok(["mtrnn", "pd"]
            .iter()
            .flat_map(|m| {
                (0..sizes.seeds as u64).map(move |s| Cell {
                    id: format!("{m}/seed{s}"),
                    params: json!({"method": m, "seed": s}),
                })
            })
            .collect())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        let sizes = generalization_sizes(ctx.settings);
        let (method, seed) = (cell.text("method"), cell.seed()?);
        let teaching = teaching_signal(ctx, TaskKind::Crank, &sizes.crank(), &sizes.demo())?;
        let model = match method {
            "mtrnn" => {
                let babbling = babbling_of(&sizes, "ap1", seed)?;
                debug_assert_eq!(babbling.as_ref().map(|b| b.mode), Some(BabblingMode::ActivePassive));
                let request = FineTuning {
                    experiment: "pd-compare",
                    cell: &cell.id,
                    kind: TaskKind::Crank,
                    sizes: &sizes,
                    babbling: babbling.as_ref(),
                    seed,
                };
                let model = snapshot_model(ctx, &request)?;
                Some(model)
            }
            "pd" => None,
            other => return Err(Error::data(&cell.id, format!("unknown method `{other}`"))),
        };
        let mut runs = BTreeMap::new();
        for d in DISTURBANCES {
            let r = run(method, model.as_ref(), &teaching, &sizes, d, seed)?;
            runs.insert(
                d.to_string(),
                OnlineRun { success: r.score.completes(sizes.crank_turns), turns: r.score.progress },
            );
        }
        let result = CellResult { method: method.to_string(), seed, runs };
        serde_json::to_value(result).map_err(|e| Error::data(&cell.id, e.to_string()))
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        let sizes = generalization_sizes(ctx.settings);
        let mut summary = json!({"sizes": sizes});
        let (mut bars, mut rows) = (Vec::new(), Vec::new());
        let typed: Vec<(&Cell, CellResult)> = typed_results(results)?;
        for m in ["mtrnn", "pd"] {
            let mine: Vec<(&Cell, &CellResult)> =
                typed.iter().filter(|(_, r)| r.method == m).map(|(c, r)| (*c, r)).collect();
            for d in DISTURBANCES {
                let runs = mine.iter().map(|(c, r)| r.run_under(c, d)).collect::<Result<Vec<_>>>()?;
                let wins: Vec<f64> = runs.iter().map(|r| f64::from(u8::from(r.success))).collect();
                let turns: Vec<f64> = runs.iter().map(|r| r.turns).filter(|t| t.is_finite()).collect();
                let rate = mean(&wins);
                summary[m][d] =
                    json!({"success_rate": rate, "turns_mean": mean(&turns), "seeds": wins.len()});
                bars.push(Bar { label: format!("{m} {d}"), mean: rate, spread: 0.0 });
                rows.push(vec![m.to_string(), d.to_string(), rate.to_string(), mean(&turns).to_string()]);
            }
        }
        write_json(&dir.join("summary.json"), &summary)?;
        write_csv_text(
            &dir.join("success.csv"),
            &["method", "disturbance", "success_rate", "turns_mean"],
            &rows,
        )?;
        let plot = BarPlot {
            title: "Crank under disturbances: success rate, MTRNN (ap1, online) vs PD replay".into(),
            y_label: "success rate".into(),
            bars,
        };
        let [_, png] = bar_plot(&dir.join("pd_compare"), &plot)?;
        Ok(Reduced {
            claims: vec![claim(&summary, &sizes)],
            figures: vec![fig2_6::relative(dir, &png)],
            ..Reduced::default()
        })
    }
}

/// The §2.3.4.3 claim: the MTRNN succeeds under every disturbance, PD under none. Per
/// disturbance Fisher's test of MTRNN against PD, the thesis's gap being 100 points; the
/// A PD-comparison cell's result (`cells/<cell>.json`), read back typed by `reduce`
/// ([`typed_results`]): the method, the seed and one run per disturbance
/// ([`DISTURBANCES`], stored as top-level keys).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct CellResult {
    /// `mtrnn` or `pd`.
    pub method: String,
    /// Seed.
    pub seed: u64,
    /// The run under each disturbance.
    #[serde(flatten)]
    pub runs: BTreeMap<String, OnlineRun>,
}

impl CellResult {
    /// The run under disturbance `d`; an error naming `cell` when the file has none.
    fn run_under(&self, cell: &Cell, d: &str) -> Result<&OnlineRun> {
        self.runs.get(d).ok_or_else(|| {
            let file = std::path::Path::new("cells").join(crate::reproduce::cell_file_name(&cell.id));
            Error::data(file, format!("cell `{}`: no run under `{d}` (field `{d}`)", cell.id))
        })
    }
}

/// weakest disturbance decides.
fn claim(summary: &Value, sizes: &Sizes) -> Claim {
    let rate = |m: &str, d: &str| summary[m][d]["success_rate"].as_f64().unwrap_or(0.0);
    let hard = &DISTURBANCES[1..];
    let parts: Vec<Evidence> = hard
        .iter()
        .map(|d| {
            let cmp = compare_rates(
                &super::summary_outcomes(summary, "mtrnn", d),
                &super::summary_outcomes(summary, "pd", d),
            );
            Evidence::new(cmp.difference, 1.0, "Fisher", cmp.fisher.p, QUALITATIVE_ALPHA, cmp.n)
        })
        .collect();
    let show = |m: &str| -> String {
        let turns = |d: &str| summary[m][d]["turns_mean"].as_f64().unwrap_or(f64::NAN);
        DISTURBANCES
            .iter()
            .map(|d| format!("{d} {:.0} ({:.3} turns)", 100.0 * rate(m, d), turns(d)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let worst = parts.iter().min_by(|a, b| a.effect.total_cmp(&b.effect)).cloned();
    let worst =
        worst.unwrap_or_else(|| Evidence::new(f64::NAN, 1.0, "Fisher", f64::NAN, QUALITATIVE_ALPHA, 0));
    let mut c = Claim::scored(
        "under joint noise, crank friction and a resisting torque the MTRNN turns the crank, PD replay does not"
            .into(),
        "MTRNN (ap1) 100 % in all three situations, PD control fails (§2.3.4.3)".into(),
        format!(
            "success %: MTRNN {}; PD {} ({} seed(s), {} turn(s), {})",
            show("mtrnn"),
            show("pd"),
            sizes.seeds,
            sizes.crank_turns,
            sizes.reading()
        ),
        &worst,
        "the MTRNN's success rate is 100 points above PD's under each disturbance (Fisher per disturbance, \
         the weakest deciding)",
    );
    c.verdict = weakest(parts.iter().map(verdict));
    c.test =
        hard.iter().zip(&parts).map(|(d, e)| format!("{d}: {}", e.summary())).collect::<Vec<_>>().join("; ");
    c
}
