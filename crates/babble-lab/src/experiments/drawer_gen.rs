//! Drawer generalisation (§2.4.3.2) on the PR2-like arm, with the models fine-tuned for
//! Figure 2.9 (`none`, `ap1`; cached, [`super::fig2_9`]) and PD replay as the baseline:
//!
//! - `repeat4`: four open-close cycles instead of the trained two: the network generates
//!   closed loop (eq. 2.3) for 2 × 400 − 1 samples from its trained `Cs(0)`, executed offline on a
//!   drawer task of 4 cycles in 800 samples; success: 4 cycles over 0.36 m;
//! - `ee_only`: `Cs(0)` inferred from the teaching signal's end-effector positions alone (eq.
//!   2.6 on the initial state with the weights fixed, error on the 3 EE nodes at every step,
//!   [`babble_nn::mtrnn::infer_initial_state`]), then online generation feeding back only the
//!   measured EE position; `ee_noise25` adds uniform ±25 mm to that measurement, `ee_delay50`
//!   delays it by 50 samples (the thesis's "Gaussian noise of the interval of −25 and 25 mm":
//!   babble draws uniformly in that interval);
//! - `joint_noise10`: online generation feeding back only the measured joint angles, with
//!   uniform ±10° noise (the PD loop closes on the same noisy angles); PD replay of the
//!   teaching signal under the same noise is the comparison.
//!
//! Success everywhere: the drawer's cycles (2, or 4 for `repeat4`) over 0.36 m. Thesis: without
//! babbling 0 % in (a) and (b), with babbling 100 % in all; PD fails in (c).

use std::path::Path;

use babble_nn::matrix::Matrix;
use babble_nn::mtrnn::{self, InferenceConfig, InitialState};
use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::dataset::SequenceSet;
use crate::error::{Error, Result};
use crate::output::{write_csv_text, write_json};
use crate::plot::{Bar, BarPlot, bar_plot};
use crate::reproduce::{
    Cell, Claim, Context, Evidence, Experiment, QUALITATIVE_ALPHA, Reduced, Settings, to_result,
    typed_results, verdict, weakest,
};
use crate::stats::{compare_rates, mean};
use crate::tasks::{DemoParams, DrawerTask, Execution, SensorNoise, Task, execute_offline, pd_replay};
use crate::training::TrainedModel;

use super::fig2_6;
use super::fig2_8::{EE_DIMS, Feedback, mtrnn_online};
use super::fig2_9::{drawer_sizes, drawer_task, drawer_teaching, fine_tuned_drawer};
use super::pd_compare::replay_targets;

/// The situations of §2.4.3.2.
pub(crate) const SITUATIONS: [&str; 5] = ["repeat4", "ee_only", "ee_noise25", "ee_delay50", "joint_noise10"];
/// End-effector noise of `ee_noise25` \[m\] (§2.4.3.2).
pub(crate) const EE_NOISE_M: f64 = 0.025;
/// End-effector delay of `ee_delay50` \[samples\] (§2.4.3.2).
pub(crate) const EE_DELAY: usize = 50;
/// Joint-angle noise of `joint_noise10` \[deg\] (§2.4.3.2).
pub(crate) const JOINT_NOISE_DEG: f64 = 10.0;
/// Methods compared.
pub(crate) const METHODS: [&str; 3] = ["none", "ap1", "pd"];

/// `Cs(0)` fitted to the end-effector rows of `teaching` alone (module docs).
pub(crate) fn infer_from_ee(model: &TrainedModel, teaching: &SequenceSet) -> Result<Vec<f64>> {
    let seq = teaching.sequences.first().ok_or_else(|| Error::data("drawer", "empty teaching set"))?;
    let scaled = teaching.scaled().remove(0);
    let targets = Matrix::from_vec(seq.steps, teaching.scaling.dims(), scaled)
        .ok_or_else(|| Error::data("drawer", "teaching rows do not match the channels"))?;
    let steps: Vec<usize> = (1..seq.steps).collect();
    let dims: Vec<usize> = EE_DIMS.collect();
    let target = mtrnn::Sequence::scored_at(targets, 0, &steps, &dims);
    Ok(mtrnn::infer_initial_state(&model.model, &model.params, &target, &InferenceConfig::default())?.code)
}

/// The four-cycle drawer (twice the trained length at the trained speed).
fn drawer_four() -> Task {
    Task::Drawer(DrawerTask { cycles: 4, steps: 800, ..DrawerTask::default() })
}

/// Offline closed-loop generation of `steps` rows from `Cs(0)` row 0, run on `task`.
fn offline_longer(
    model: &TrainedModel,
    teaching: &SequenceSet,
    task: &Task,
    steps: usize,
) -> Result<Execution> {
    let targets = model.offline_targets(teaching, steps, 7, "drawer teaching signal")?;
    execute_offline(task, &DemoParams::default(), &targets)
}

/// One situation for a network.
fn run_mtrnn(model: &TrainedModel, teaching: &SequenceSet, situation: &str, seed: u64) -> Result<Execution> {
    let demo = DemoParams::default();
    let task = drawer_task();
    let steps = task.steps();
    let ee = Feedback { joints: false, ee: true };
    let online = |noise: SensorNoise, code: &[f64]| {
        mtrnn_online(&task, &demo, &noise, model, InitialState::Code(code), steps, ee)
    };
    match situation {
        "repeat4" => offline_longer(model, teaching, &drawer_four(), 800),
        "ee_only" | "ee_noise25" | "ee_delay50" => {
            let code = infer_from_ee(model, teaching)?;
            let mut noise = SensorNoise { seed, ..SensorNoise::default() };
            match situation {
                "ee_noise25" => noise.ee_m = EE_NOISE_M,
                "ee_delay50" => noise.ee_delay = EE_DELAY,
                _ => {}
            }
            online(noise, &code)
        }
        "joint_noise10" => {
            let joints = Feedback { joints: true, ee: false };
            let noise = SensorNoise::joints(JOINT_NOISE_DEG, seed);
            mtrnn_online(&task, &demo, &noise, model, InitialState::Sequence(0), steps, joints)
        }
        other => Err(Error::data("drawer-generalization", format!("unknown situation `{other}`"))),
    }
}

/// The cycles a situation needs.
fn needed(situation: &str) -> usize {
    if situation == "repeat4" { 4 } else { 2 }
}

/// Drawer generalisation of §2.4.3.2.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct DrawerGen;

/// One situation's run of a cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct SituationRun {
    /// Whether the drawer completed the situation's cycles.
    pub success: bool,
    /// The drawer's progress.
    pub opening: f64,
    /// Cycles counted (MTRNN runs only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cycles: Option<usize>,
}

/// A cell's result (`cells/<method>__seed<k>.json`), read back typed by `reduce`: the method,
/// the seed and one entry per situation it ran, keyed by the situation's name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct CellResult {
    /// `none`, `ap1` or `pd`.
    pub method: String,
    /// Seed.
    pub seed: u64,
    /// Situation name -> its run.
    #[serde(flatten)]
    pub situations: BTreeMap<String, SituationRun>,
}

impl CellResult {
    /// The situations `method` must have run: PD only `joint_noise10`, the MTRNNs all of
    /// [`SITUATIONS`]; a missing one or a misspelt key is an error naming the cell file.
    fn check(&self, cell: &Cell) -> Result<()> {
        let file = || std::path::Path::new("cells").join(crate::reproduce::cell_file_name(&cell.id));
        let needed: &[&str] = if self.method == "pd" { &["joint_noise10"] } else { &SITUATIONS };
        if let Some(s) = needed.iter().find(|s| !self.situations.contains_key(**s)) {
            return Err(Error::data(file(), format!("cell `{}`: missing field `{s}`", cell.id)));
        }
        if let Some(k) = self.situations.keys().find(|k| !needed.contains(&k.as_str())) {
            return Err(Error::data(
                file(),
                format!("cell `{}`: unknown field `{k}` (expected {needed:?})", cell.id),
            ));
        }
        Ok(())
    }
}

impl Experiment for DrawerGen {
    fn id(&self) -> &'static str {
        "drawer-generalization"
    }
    fn title(&self) -> &'static str {
        "drawer: four cycles, EE-only generation (noise, delay), joint noise vs PD"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        if settings.quick { 60.0 } else { 20.0 * 3600.0 }
    }
    fn cells(&self, settings: &Settings) -> Result<Vec<Cell>> {
        let seeds = drawer_sizes(settings).seeds as u64;
        Ok(METHODS
            .iter()
            .flat_map(|m| {
                (0..seeds).map(move |s| Cell {
                    id: format!("{m}/seed{s}"),
                    params: json!({"method": m, "seed": s}),
                })
            })
            .collect())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        let sizes = drawer_sizes(ctx.settings);
        let (method, seed) = (cell.text("method"), cell.seed()?);
        let teaching = drawer_teaching(ctx, &drawer_task())?;
        let mut out = CellResult { method: method.into(), seed, situations: BTreeMap::new() };
        if method == "pd" {
            let noise = SensorNoise::joints(JOINT_NOISE_DEG, seed);
            let r = pd_replay(&drawer_task(), &DemoParams::default(), &noise, &replay_targets(&teaching)?)?;
            let run = SituationRun { success: r.score.completes(2), opening: r.score.progress, cycles: None };
            out.situations.insert("joint_noise10".into(), run);
            return to_result(cell, &out);
        }
        let (model, _) = fine_tuned_drawer(ctx, &cell.id, &sizes, method, seed)?;
        for s in SITUATIONS {
            let r = run_mtrnn(&model, &teaching, s, seed)?;
            let run = SituationRun {
                success: r.score.completes(needed(s)),
                opening: r.score.progress,
                cycles: Some(r.score.count),
            };
            out.situations.insert(s.into(), run);
        }
        to_result(cell, &out)
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        let sizes = drawer_sizes(ctx.settings);
        let typed: Vec<(&Cell, CellResult)> = typed_results(results)?;
        for (c, r) in &typed {
            r.check(c)?;
        }
        let mut summary = json!({"sizes": sizes});
        let (mut bars, mut rows) = (Vec::new(), Vec::new());
        for m in METHODS {
            let mine: Vec<&CellResult> = typed.iter().map(|(_, r)| r).filter(|r| r.method == m).collect();
            for s in SITUATIONS {
                if mine.iter().all(|r| !r.situations.contains_key(s)) {
                    continue;
                }
                let wins: Vec<f64> = mine
                    .iter()
                    .map(|r| f64::from(u8::from(r.situations.get(s).is_some_and(|x| x.success))))
                    .collect();
                let rate = mean(&wins);
                summary[m][s] = json!({"success_rate": rate, "seeds": wins.len()});
                bars.push(Bar { label: format!("{m} {s}"), mean: rate, spread: 0.0 });
                rows.push(vec![m.to_string(), s.to_string(), rate.to_string()]);
            }
        }
        write_json(&dir.join("summary.json"), &summary)?;
        write_csv_text(&dir.join("success.csv"), &["method", "situation", "success_rate"], &rows)?;
        let plot = BarPlot {
            title: "Drawer generalisation: success rate by method and situation".into(),
            y_label: "success rate".into(),
            bars,
        };
        let [_, png] = bar_plot(&dir.join("drawer_generalization"), &plot)?;
        Ok(Reduced {
            claims: vec![claim(&summary, &sizes)],
            figures: vec![fig2_6::relative(dir, &png)],
            ..Reduced::default()
        })
    }
}

/// The §2.4.3.2 claim: ap1 beats none on 4 cycles, EE-only, EE-only with ±25 mm noise and
/// EE-only with a 50-step delay, and beats PD under joint noise, each by the thesis's 100
/// points (Fisher); the weakest comparison decides. The thesis gives ap1 100 % under EE noise
/// and delay but no rate of none there; babble compares with none in the same situations, whose
/// rate the thesis's 0 % for plain EE-only bounds (choice, audit M5).
fn claim(summary: &Value, sizes: &crate::taskbody::Sizes) -> Claim {
    let rate = |m: &str, s: &str| summary[m][s]["success_rate"].as_f64().unwrap_or(0.0);
    let pairs = [
        ("repeat4", "none"),
        ("ee_only", "none"),
        ("ee_noise25", "none"),
        ("ee_delay50", "none"),
        ("joint_noise10", "pd"),
    ];
    let parts: Vec<Evidence> = pairs
        .iter()
        .map(|(s, base)| {
            let cmp = compare_rates(
                &super::summary_outcomes(summary, "ap1", s),
                &super::summary_outcomes(summary, base, s),
            );
            Evidence::new(cmp.difference, 1.0, "Fisher", cmp.fisher.p, QUALITATIVE_ALPHA, cmp.n)
        })
        .collect();
    let show =
        |m: &str| SITUATIONS.iter().map(|s| format!("{s} {:.0}", 100.0 * rate(m, s))).collect::<Vec<_>>();
    let worst = parts.iter().min_by(|a, b| a.effect.total_cmp(&b.effect)).cloned();
    let worst =
        worst.unwrap_or_else(|| Evidence::new(f64::NAN, 1.0, "Fisher", f64::NAN, QUALITATIVE_ALPHA, 0));
    let mut c = Claim::scored(
        "after babbling the drawer generalises (4 cycles, EE-only with noise and delay, joint noise); PD does not"
            .into(),
        "ap1 100 % in all; none 0 % for 4 cycles and EE-only (with noise and delay: not given, taken as \
         EE-only's); PD fails under 10° joint noise (§2.4.3.2)"
            .into(),
        format!(
            "success %: ap1 {}; none {}; PD joint_noise10 {:.0} ({} seed(s))",
            show("ap1").join(", "),
            show("none").join(", "),
            100.0 * rate("pd", "joint_noise10"),
            sizes.seeds
        ),
        &worst,
        "ap1's success rate is 100 points above none's (4 cycles, EE-only, EE-only with noise, EE-only with \
         delay) and PD's (joint noise), Fisher each, the weakest deciding",
    );
    c.verdict = weakest(parts.iter().map(verdict));
    c.test = pairs
        .iter()
        .zip(&parts)
        .map(|((s, base), e)| format!("{s} vs {base}: {}", e.summary()))
        .collect::<Vec<_>>()
        .join("; ");
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::Verdict;

    fn run(success: bool) -> serde_json::Value {
        json!({"success": success, "opening": 0.3, "cycles": 2})
    }

    /// A summary with ap1 at 100 % everywhere, PD at `pd` under joint noise, none at `none(s)`,
    /// `seeds` runs each.
    fn summary(seeds: u64, none: impl Fn(&str) -> f64, pd: f64) -> Value {
        let mut v = json!({});
        for s in SITUATIONS {
            v["ap1"][s] = json!({"success_rate": 1.0, "seeds": seeds});
            v["none"][s] = json!({"success_rate": none(s), "seeds": seeds});
        }
        v["pd"]["joint_noise10"] = json!({"success_rate": pd, "seeds": seeds});
        v
    }

    #[test]
    fn the_drawer_generalises_only_if_ap1_beats_none_under_ee_noise_and_delay_as_well() {
        let sizes = drawer_sizes(&Settings::new(false, None, Vec::new()));
        let verdict_of = |v: &Value| claim(v, &sizes).verdict;
        assert_eq!(verdict_of(&summary(5, |_| 0.0, 0.0)), Verdict::Reproduced);
        // None copes with EE noise as well as ap1: the old three comparisons said reproduced.
        let noisy = |s: &str| if s == "ee_noise25" { 1.0 } else { 0.0 };
        assert_eq!(verdict_of(&summary(5, noisy, 0.0)), Verdict::NotReproduced);
        // None succeeds in 1 of 5 delayed runs: 100 % vs 20 % (Fisher p = 0.048), short of 100 points.
        let delayed = |s: &str| if s == "ee_delay50" { 0.2 } else { 0.0 };
        assert_eq!(verdict_of(&summary(5, delayed, 0.0)), Verdict::Partly);
        assert_eq!(verdict_of(&summary(1, |_| 0.0, 0.0)), Verdict::Inconclusive);
    }

    #[test]
    fn a_missing_or_misspelt_situation_is_an_error_naming_the_cell_file() {
        let cell = Cell { id: "ap1/seed0".into(), params: json!({"method": "ap1", "seed": 0}) };
        let mut r = json!({"method": "ap1", "seed": 0});
        SITUATIONS.iter().for_each(|s| r[*s] = run(true));
        let good = [(cell.clone(), r.clone())];
        let typed: Vec<(&Cell, CellResult)> = typed_results(&good).unwrap();
        typed[0].1.check(&cell).unwrap();
        r["ee_delay_50"] = r["ee_delay50"].take();
        r.as_object_mut().unwrap().remove("ee_delay50");
        let misspelt = [(cell.clone(), r)];
        let typed: Vec<(&Cell, CellResult)> = typed_results(&misspelt).unwrap();
        let err = typed[0].1.check(&cell).unwrap_err().to_string();
        assert!(err.contains("ap1__seed0.json") && err.contains("ee_delay50"), "{err}");
        let pd = Cell { id: "pd/seed0".into(), params: json!({}) };
        let bad = json!({"method": "pd", "seed": 0, "joint_noise10": {"succes": true, "opening": 0.1}});
        let err = typed_results::<CellResult>(&[(pd, bad)]).unwrap_err().to_string();
        assert!(err.contains("pd__seed0.json") && err.contains("success"), "{err}");
    }
}
