//! Figure 2.9 (§2.4.3.1): fine-tuning iterations until the PR2-like arm's offline generation
//! opens and closes the drawer twice over 0.36 m, directly from random weights (`none`) and
//! after one active-passive babbling motion of the PR2-like arm (`ap1`, §2.4.2: window 4.0–7.0
//! s, switch at n = 20).
//!
//! The pipeline is Figure 2.6's ([`crate::taskbody`]): pre-training on the babbling (eq. 2.4–2.6,
//! cached), fine-tuning on the drawer's teaching signal (§2.4.2.1) from a fresh `Cs(0)`, a
//! closed-loop check every K iterations executed offline on the drawer (with the arm's
//! counterbalance, [`crate::tasks::pr2`]); failed runs count at the cap. The fine-tuned model
//! of each (condition, seed) is cached for [`super::drawer_gen`].

use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::babbling::BabblingConfig;
use crate::dataset::SequenceSet;
use crate::error::{Error, Result};
use crate::output::{read_json, write_csv_text, write_json};
use crate::plot::{Bar, BarPlot, bar_plot, success_label};
use crate::reproduce::{
    Cell, Claim, Context, Event, Evidence, Experiment, QUALITATIVE_ALPHA, Reduced, Settings, typed_results,
};
use crate::stats::{Observation, compare_censored, mean, std_dev};
use crate::tasks::{DemoParams, DrawerTask, Task, demonstration};
use crate::training::{TrainedModel, fine_tune_start, fresh_model};

use super::fig2_6;
use crate::taskbody::{PretrainBudget, Resume, Sizes, fine_tune_to_model, pretrained};

/// One cell's result as stored, read back typed by `reduce`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct DrawerCell {
    /// `none` or `ap1`.
    pub condition: String,
    /// Seed.
    pub seed: u64,
    /// Whether the drawer task succeeded by the cap.
    pub success: bool,
    /// First successful check, or the cap.
    pub iterations: usize,
    /// Pre-training iterations (0 for direct learning).
    pub babbling_iterations: usize,
}

/// Conditions of Figure 2.9.
pub(crate) const CONDITIONS: [&str; 2] = ["none", "ap1"];

/// Sizes of the drawer runs: Figure 2.6's training sizes with the drawer's seed count (5
/// full, §2.4.3.1; 1 quick), a quick cap of 4000 (measured: direct learning succeeds at 1000,
/// ap1 not by 10,000), and the drawer at its thesis length (2 cycles, 400 samples) in both.
pub(crate) fn drawer_sizes(settings: &Settings) -> Sizes {
    let base = if settings.quick { Sizes::quick() } else { Sizes::full() };
    let seeds = settings.seeds_or(if settings.quick { 1 } else { 5 });
    // The PR2 body model: "the average of number of training iterations for motion
    // active-passive motor babbling itself is 20000" (Fig. 2.9 caption).
    let pretrain_budget =
        if settings.quick { base.pretrain_budget } else { PretrainBudget::Fixed { iterations: 20_000 } };
    Sizes {
        seeds,
        max_iterations: if settings.quick { 4000 } else { base.max_iterations },
        pretrain_budget,
        ..base
    }
}

/// The drawer task (thesis defaults: 2 cycles, 400 samples).
pub(crate) fn drawer_task() -> Task {
    Task::Drawer(DrawerTask::default())
}

/// The babbling of `condition` (PR2 protocol) for `seed`.
pub(crate) fn drawer_babbling(condition: &str, seed: u64) -> Result<Option<BabblingConfig>> {
    match condition {
        "none" => Ok(None),
        "ap1" => Ok(Some(BabblingConfig { seed, ..BabblingConfig::pr2_like() })),
        other => Err(Error::data("fig2.9", format!("unknown condition `{other}`"))),
    }
}

/// The drawer teaching signal (cached).
pub fn drawer_teaching(ctx: &Context<'_>, task: &Task) -> Result<SequenceSet> {
    let demo = DemoParams::default();
    let (dir, cached) = ctx.cache.get_or_compute("drawer-teaching", &(task, &demo), |dir| {
        demonstration(task, &demo)?.write_npz(&dir.join("teaching.npz"))
    })?;
    ctx.progress.event(Event::Artefact { name: "drawer-teaching", cached });
    SequenceSet::read_npz(&dir.join("teaching.npz"))
}

/// How a drawer fine-tuning ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct DrawerOutcome {
    /// First successful check; `None` = not by the cap.
    pub success_iteration: Option<usize>,
    /// Pre-training iterations (0 for direct learning).
    pub babbling_iterations: usize,
}

/// The model fine-tuned on the drawer after `condition`'s babbling, cached per (condition,
/// seed, sizes).
pub(crate) fn fine_tuned_drawer(
    ctx: &Context<'_>,
    cell: &str,
    sizes: &Sizes,
    condition: &str,
    seed: u64,
) -> Result<(TrainedModel, DrawerOutcome)> {
    let babbling = drawer_babbling(condition, seed)?;
    let name = format!("drawer-finetuned-{condition}");
    let (dir, cached) = ctx.cache.get_or_compute(&name, &(&babbling, seed, sizes), |dir| {
        let (model, outcome) = fine_tune_drawer(ctx, cell, sizes, babbling.as_ref(), seed)?;
        model.save(&dir.join("model"))?;
        write_json(&dir.join("outcome.json"), &outcome)
    })?;
    ctx.progress.event(Event::Artefact { name: &name, cached });
    Ok((TrainedModel::load(&dir.join("model"))?, read_json(&dir.join("outcome.json"))?))
}

fn fine_tune_drawer(
    ctx: &Context<'_>,
    cell: &str,
    sizes: &Sizes,
    babbling: Option<&BabblingConfig>,
    seed: u64,
) -> Result<(TrainedModel, DrawerOutcome)> {
    let task = drawer_task();
    let teaching = drawer_teaching(ctx, &task)?;
    let tune = sizes.tuning(seed);
    let (start, babbling_iterations) = match babbling {
        Some(b) => {
            let (model, log) = pretrained(ctx, b, &sizes.pretraining(b))?;
            (fine_tune_start(&model, &teaching, &tune)?, log.iterations)
        }
        None => (fresh_model(&teaching, &tune)?, 0),
    };
    let cap = sizes.max_iterations as f64;
    let (outcome, model) = fine_tune_to_model(Resume::fresh(start), &teaching, &task, sizes, |c, _| {
        let msg = format!("iteration {}, MSE {:.5}, opening {:.3} m", c.iteration, c.mse, c.turns);
        let fraction = c.iteration as f64 / cap;
        ctx.progress.event(Event::CellProgress { experiment: "fig2.9", cell, fraction, message: &msg });
        Ok(())
    })?;
    Ok((model, DrawerOutcome { success_iteration: outcome.success_iteration, babbling_iterations }))
}

/// Figure 2.9.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Fig2_9;

impl Experiment for Fig2_9 {
    fn id(&self) -> &'static str {
        "fig2.9"
    }
    fn title(&self) -> &'static str {
        "drawer (PR2-like arm): fine-tuning iterations to success with and without babbling"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        if settings.quick { 60.0 } else { 20.0 * 3600.0 }
    }
    fn cells(&self, settings: &Settings) -> Result<Vec<Cell>> {
        let seeds = drawer_sizes(settings).seeds as u64;
        Ok(CONDITIONS
            .iter()
            .flat_map(|c| {
                (0..seeds).map(move |s| Cell {
                    id: format!("{c}/seed{s}"),
                    params: json!({"condition": c, "seed": s}),
                })
            })
            .collect())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        let sizes = drawer_sizes(ctx.settings);
        let (condition, seed) = (cell.text("condition"), cell.seed()?);
        let (_, outcome) = fine_tuned_drawer(ctx, &cell.id, &sizes, condition, seed)?;
        Ok(json!({
            "condition": condition,
            "seed": seed,
            "success": outcome.success_iteration.is_some(),
            "iterations": outcome.success_iteration.unwrap_or(sizes.max_iterations),
            "babbling_iterations": outcome.babbling_iterations,
        }))
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        let sizes = drawer_sizes(ctx.settings);
        let typed: Vec<(&Cell, DrawerCell)> = typed_results(results)?;
        let per = |c: &str, key: &str| -> Vec<f64> {
            let mine = typed.iter().map(|(_, r)| r).filter(|r| r.condition == c);
            mine.map(|r| match key {
                "iterations" => r.iterations as f64,
                "success" => f64::from(u8::from(r.success)),
                _ => r.babbling_iterations as f64,
            })
            .collect()
        };
        let observed = |c: &str| -> Vec<Observation> {
            let mine = typed.iter().map(|(_, r)| r).filter(|r| r.condition == c);
            mine.map(|r| Observation::capped(r.iterations as f64, r.success)).collect()
        };
        let totals = |c: &str| -> Vec<Observation> {
            let mine = typed.iter().map(|(_, r)| r).filter(|r| r.condition == c);
            mine.map(|r| Observation::capped((r.iterations + r.babbling_iterations) as f64, r.success))
                .collect()
        };
        let mut summary = json!({"sizes": sizes});
        let (mut bars, mut rows) = (Vec::new(), Vec::new());
        for c in CONDITIONS {
            let (it, rate) = (per(c, "iterations"), mean(&per(c, "success")));
            summary[c] = json!({
                "success_rate": rate,
                "iterations_mean": mean(&it),
                "iterations_std": std_dev(&it),
                "seeds": it.len(),
                "babbling_iterations_mean": mean(&per(c, "babbling_iterations")),
            });
            bars.push(Bar { label: success_label(c, rate), mean: mean(&it), spread: std_dev(&it) });
            rows.push(vec![c.to_string(), rate.to_string(), mean(&it).to_string()]);
        }
        let cmp = compare_censored(&observed("ap1"), &observed("none"));
        summary["reduction_ap1_vs_none"] = json!(cmp.reduction);
        summary["reduction_ap1_vs_none_ci95"] = json!(cmp.ci.map(|c| [c.low, c.high]));
        summary["p_value_log_rank_ap1_vs_none"] = json!(cmp.p());
        write_json(&dir.join("summary.json"), &summary)?;
        write_csv_text(
            &dir.join("iterations.csv"),
            &["condition", "success_rate", "iterations_mean"],
            &rows,
        )?;
        let plot = BarPlot {
            title: format!(
                "Drawer (PR2-like arm): fine-tuning iterations to success (cap {})",
                sizes.max_iterations
            ),
            y_label: "iterations (mean ± s.d. over seeds)".into(),
            bars,
        };
        let [_, png] = bar_plot(&dir.join("fig2_9"), &plot)?;
        let evidence = Evidence::new(cmp.reduction, 0.515, "log-rank", cmp.p(), 0.01, cmp.n).with_ci(cmp.ci);
        let median = |m: Option<f64>| m.map_or("> cap".to_string(), |m| format!("{m:.0}"));
        let claim = Claim::scored(
            "one active-passive babbling motion cuts the drawer's fine-tuning iterations".into(),
            "51.5 % fewer iterations (ap1 vs none), p < 0.01 (§2.4.3.1, Fig. 2.9)".into(),
            format!(
                "{:.1} % fewer (failures at the cap); Kaplan–Meier medians {} vs {} ({} seed(s), cap {}, check every {}, {})",
                100.0 * cmp.reduction,
                median(cmp.medians.0),
                median(cmp.medians.1),
                sizes.seeds,
                sizes.max_iterations,
                sizes.check_every,
                if ctx.settings.quick { "Adam lr 1e-3" } else { "plain GD" }
            ),
            &evidence,
            ">= 51.5 % fewer iterations (capped mean; failures censored at the cap in the test)",
        );
        // §2.4.3.1: "the total number of training iterations including active-passive babbling
        // is larger than that of without babbling" (the drawer, unlike Figure 2.6).
        let total = compare_censored(&totals("none"), &totals("ap1"));
        let e = Evidence::new(total.reduction, 0.0, "log-rank", total.p(), QUALITATIVE_ALPHA, total.n)
            .with_ci(total.ci);
        let total_claim = Claim::scored(
            "drawer: the total iterations including babbling are larger than direct learning's".into(),
            "ap1 (babbling ~20,000 + fine-tuning) > none (§2.4.3.1)".into(),
            format!(
                "direct learning needs {:.1} % fewer total iterations than ap1 (babbling included)",
                100.0 * total.reduction
            ),
            &e,
            "none's total is below ap1's babbling + fine-tuning",
        );
        let claims = vec![claim, total_claim];
        Ok(Reduced { claims, figures: vec![fig2_6::relative(dir, &png)], ..Reduced::default() })
    }
}
