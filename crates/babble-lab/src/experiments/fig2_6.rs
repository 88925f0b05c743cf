//! Figure 2.6 (§2.3.4.1): how many fine-tuning iterations the MTRNN needs before its
//! closed-loop output turns the crank, or opens and closes the door, with and without babbling
//! pre-training.
//!
//! Conditions: `none` (direct learning from random weights), `active150` (pre-trained on 150
//! active-only babbling motions), `ap1`, `ap2`, `ap150` (active-passive babbling, 1, 2, 150
//! motions). Pre-training minimises eq. 2.4 on the babbling set (eq. 2.5, 2.6) for the thesis's
//! average babbling iterations (27,000 / 5,800 / 10,000 / 20,000, Fig. 2.6 caption;
//! [`crate::taskbody::PretrainBudget`]) and is a cached artefact per (condition, seed);
//! fine-tuning starts from its weights with a fresh `Cs(0)` for the crank sequence (§2.2.2).
//! The pipeline lives in [`crate::taskbody`]; the crank fine-tunings are cached artefacts
//! that Figure 2.8 and the PD comparison reuse in the same run folder. Every `check_every` iterations the network generates closed
//! loop (eq. 2.3, `x(t+1) = y(t)`) from the crank's learned `Cs(0)` and the first teaching row;
//! the 7 joint-angle outputs, unscaled to radians, are the PD set points of an offline run
//! ([`execute_offline`]). The cell's result is the first checked iteration at which the crank
//! completes all its turns (the door: all its cycles over the success range, see
//! [`crate::tasks::door`]); a cell that never does counts at the cap (the thesis's 160,000).
//!
//! Cells are `crank/<condition>/seed<s>` and `door/<condition>/seed<s>`; both tasks share the
//! cached pre-trained models of a (condition, seed), since babbling does not know the task.
//!
//! Reading of the thesis: "iterations until success" is measured at the check resolution K
//! (the thesis does not say how often it tested; K = 1000 for full size), and failed runs enter
//! the mean at the cap, which is what a capped measurement can honestly report.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::output::{write_csv_text, write_json};
use crate::plot::{Bar, BarPlot, bar_plot, success_label};
use crate::reproduce::{
    Cell, CellCost, Claim, Context, Evidence, Experiment, QUALITATIVE_ALPHA, Reduced, Settings, Verdict,
    p_text, typed_results, verdict, weakest,
};
use crate::stats::{
    Observation, compare_censored, compare_rates, kaplan_meier, mann_whitney_u, mean, median, std_dev,
};
use crate::taskbody::{Condition, FineTuning, PretrainBudget, Sizes, TaskKind, fine_tuned, weight_change};

/// Figure 2.6: iterations to a successful crank turn after each kind of babbling.
#[derive(Debug, Clone, Copy, Default)]
pub struct Fig2_6;

/// The task of a cell: `params.task`, `crank` when absent (the crank cells predate the door).
fn cell_task(cell: &Cell) -> Result<TaskKind> {
    let name = cell.params["task"].as_str().unwrap_or("crank");
    TaskKind::parse(name).ok_or_else(|| Error::data(&cell.id, format!("unknown task `{name}`")))
}

pub(crate) fn cell_condition(cell: &Cell) -> Result<(Condition, u64)> {
    let name = cell.text("condition");
    let condition =
        Condition::parse(name).ok_or_else(|| Error::data(&cell.id, format!("unknown condition `{name}`")))?;
    Ok((condition, cell.seed()?))
}

impl Experiment for Fig2_6 {
    fn id(&self) -> &'static str {
        "fig2.6"
    }
    fn title(&self) -> &'static str {
        "crank and door: fine-tuning iterations to success with and without (active-passive) babbling"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        if settings.quick {
            return 150.0;
        }
        // Its own part: none. Every cell's work is a shared piece (`cell_seconds`): the crank
        // fine-tunings are shared with Figure 2.8 and the PD comparison, the door fine-tunings
        // with the door sizes, the pre-trainings by both tasks.
        0.0
    }
    fn cell_seconds(&self, settings: &Settings, cell: &Cell) -> Option<CellCost> {
        if settings.quick {
            return None;
        }
        let sizes = Sizes::for_settings(settings);
        let condition = Condition::parse(cell.params["condition"].as_str()?)?;
        let seed = cell.params["seed"].as_u64()?;
        let kind =
            if cell.params["task"].as_str() == Some("door") { TaskKind::Door } else { TaskKind::Crank };
        Some(CellCost { own: 0.0, shared: sizes.body_shares(condition, seed, Some(kind)) })
    }
    fn cells(&self, settings: &Settings) -> Result<Vec<Cell>> {
        let sizes = Sizes::for_settings(settings);
        let seeds = sizes.seeds as u64;
        let crank = Condition::ALL.iter().flat_map(|c| {
            (0..seeds).map(move |s| Cell {
                id: format!("crank/{}/seed{s}", c.name()),
                params: json!({"condition": c.name(), "seed": s}),
            })
        });
        let door = Condition::ALL.iter().flat_map(|c| {
            (0..seeds).map(move |s| Cell {
                id: format!("door/{}/seed{s}", c.name()),
                params: json!({"task": "door", "condition": c.name(), "seed": s}),
            })
        });
        Ok(crank.chain(door).collect())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        let kind = cell_task(cell)?;
        let sizes = Sizes::for_settings(ctx.settings).for_task(kind);
        let (condition, seed) = cell_condition(cell)?;
        let babbling = sizes.babbling(condition, seed);
        let request = FineTuning {
            experiment: "fig2.6",
            cell: &cell.id,
            kind,
            sizes: &sizes,
            babbling: babbling.as_ref(),
            seed,
        };
        let done = fine_tuned(ctx, &request)?;
        let change = weight_change(ctx, &request, &done.model)?;
        let (outcome, babbling_log) = (done.outcome, done.babbling);
        let mut result = json!({
            "condition": condition.name(),
            "seed": seed,
            "success": outcome.success_iteration.is_some(),
            "iterations": outcome.success_iteration.unwrap_or(sizes.max_iterations),
            "babbling_iterations": babbling_log.as_ref().map_or(0, |l| l.iterations),
            "babbling_mse": babbling_log.as_ref().map(|l| l.mse),
            "taught_count": outcome.taught_count,
            "joint_model": sizes.joint_model.name(),
            "checks": outcome.checks,
            "weight_change_relative": change.relative,
            "weight_change_top1_share": change.top1_share,
        });
        if kind != TaskKind::Crank {
            result["task"] = json!(kind.name());
        }
        Ok(result)
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        let sizes = Sizes::for_settings(ctx.settings);
        let typed: Vec<(&Cell, CellResult)> = typed_results(results)?;
        let mut summary = json!({"sizes": sizes});
        let mut reduced = Reduced::default();
        for kind in TaskKind::ALL {
            let mine: Vec<&CellResult> =
                typed.iter().map(|(_, r)| r).filter(|r| r.task_kind() == kind).collect();
            if mine.is_empty() {
                continue; // a run restricted to the other task's cells (`--cells crank/`)
            }
            let (task_summary, bars) = summarise_task(&mine);
            summary[kind.name()] = task_summary;
            let cap = sizes.for_task(kind).max_iterations;
            let stem = dir.join(format!("fig2_6_{}", kind.name()));
            let plot = BarPlot {
                title: format!("{}: fine-tuning iterations to success (cap {cap})", kind.name()),
                y_label: "iterations (mean ± s.d. over seeds)".into(),
                bars,
            };
            let [_, png] = bar_plot(&stem, &plot)?;
            reduced.figures.push(relative(dir, &png));
            // Each task's rows read only its cells (a run on record decides them when those finish).
            let scope = format!("{}/", kind.name());
            reduced.claims.extend(
                claims(kind, &sizes, &mine, ctx.settings.quick)
                    .into_iter()
                    .map(|c| Claim { cells: Some(scope.clone()), ..c }),
            );
        }
        write_json(&dir.join("summary.json"), &summary)?;
        write_cells_csv(&dir.join("cells.csv"), results)?;
        Ok(reduced)
    }
}

/// The fields of a cell's result (`cells/<cell>.json`) that `reduce` scores, read back typed
/// ([`typed_results`]): a missing or mistyped field is an error naming the cell. The stored
/// `checks` are not read (a diverged check's NaN is stored as `null`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct CellResult {
    /// `door` for the door's cells; absent for the crank's (they predate the door).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task: Option<TaskKind>,
    /// Pre-training condition.
    pub condition: Condition,
    /// Seed.
    pub seed: u64,
    /// Whether the task succeeded by the cap.
    pub success: bool,
    /// First successful check, or the cap.
    pub iterations: usize,
    /// Pre-training iterations (0 for direct learning).
    pub babbling_iterations: usize,
    /// Pre-training's last MSE (`null` for direct learning).
    pub babbling_mse: Option<f64>,
    /// The share of the fine-tuning's `Σ|Δw|` carried by its largest 1 % of weight changes
    /// ([`crate::taskbody::weight_change`], claim 2.6-h); absent in cells made before it.
    #[serde(default)]
    pub weight_change_top1_share: Option<f64>,
}

impl CellResult {
    /// The cell's task.
    pub fn task_kind(&self) -> TaskKind {
        self.task.unwrap_or(TaskKind::Crank)
    }
}

/// The task a cell result belongs to (`crank` when it has no `task` key).
fn result_task(r: &Value) -> &str {
    r["task"].as_str().unwrap_or("crank")
}

/// The cells of `c` among `results`.
fn group<'a>(results: &[&'a CellResult], c: Condition) -> Vec<&'a CellResult> {
    results.iter().copied().filter(|r| r.condition == c).collect()
}

/// Fine-tuning iterations to success, failures censored at the cap; with `babbling`, the
/// pre-training iterations added (the thesis's "total number of training iterations").
fn observations(g: &[&CellResult], babbling: bool) -> Vec<Observation> {
    let total = |r: &CellResult| r.iterations + if babbling { r.babbling_iterations } else { 0 };
    g.iter().map(|r| Observation::capped(total(r) as f64, r.success)).collect()
}

fn successes(g: &[&CellResult]) -> Vec<bool> {
    g.iter().map(|r| r.success).collect()
}

/// One task's summary (per condition, plus `reduction_ap150_vs_none`, its bootstrap interval,
/// the Kaplan–Meier medians and the log-rank and Fisher p-values) and its bars.
///
/// `iterations_mean` and `iterations_std` count a failed seed at the cap (the restricted mean:
/// a failure is not free); `iterations_mean_successful` and `iterations_std_successful` average
/// the successful seeds only, as the thesis does (§2.3.4.1: "calculated from the number of
/// motions with successful learning"), and `reduction_ap150_vs_none_successful` compares those.
fn summarise_task(results: &[&CellResult]) -> (Value, Vec<Bar>) {
    let mut summary = json!({});
    let mut bars = Vec::new();
    let iterations = |g: &[&CellResult], only_ok: bool| -> Vec<f64> {
        g.iter().filter(|r| r.success || !only_ok).map(|r| r.iterations as f64).collect()
    };
    for c in Condition::ALL {
        let g = group(results, c);
        let (it, ok) = (iterations(&g, false), iterations(&g, true));
        let rate = mean(&successes(&g).iter().map(|&s| f64::from(u8::from(s))).collect::<Vec<_>>());
        let babbling: Vec<f64> = g.iter().map(|r| r.babbling_iterations as f64).collect();
        summary[c.name()] = json!({
            "success_rate": rate,
            "iterations_mean": mean(&it),
            "iterations_std": std_dev(&it),
            "iterations_median_kaplan_meier": kaplan_meier(&observations(&g, false)).median(),
            "iterations_mean_successful": finite_or_null(mean(&ok)),
            "iterations_std_successful": finite_or_null(std_dev(&ok)),
            "seeds": it.len(),
            "babbling_iterations_mean": mean(&babbling),
        });
        bars.push(Bar { label: success_label(c.name(), rate), mean: mean(&it), spread: std_dev(&it) });
    }
    let (ap, none) = (group(results, Condition::Ap150), group(results, Condition::None));
    let cmp = compare_censored(&observations(&ap, false), &observations(&none, false));
    summary["reduction_ap150_vs_none"] = finite_or_null(cmp.reduction);
    summary["reduction_ap150_vs_none_ci95"] = json!(cmp.ci.map(|c| [c.low, c.high]));
    let thesis_way = 1.0 - mean(&iterations(&ap, true)) / mean(&iterations(&none, true));
    summary["reduction_ap150_vs_none_successful"] = finite_or_null(thesis_way);
    summary["p_value_log_rank_ap150_vs_none"] = finite_or_null(cmp.p());
    let rates = compare_rates(&successes(&ap), &successes(&none));
    summary["p_value_fisher_success_ap150_vs_none"] = finite_or_null(rates.fisher.p);
    (summary, bars)
}

/// `x` as JSON, `null` when it is not finite (the mean of no successful seed).
fn finite_or_null(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

/// The run's setting in a few words, for the "ours" column.
fn setting(kind: TaskKind, sizes: &Sizes, quick: bool) -> String {
    if quick {
        let length = match kind {
            TaskKind::Crank => format!("{} turn(s)", sizes.crank_turns),
            TaskKind::Door => format!("{} cycle(s)", sizes.door_cycles),
        };
        format!(
            "quick: {length}, {} seeds, cap {}, check every {}, '150' sets of {} motions, Adam lr 1e-3, \
             {}",
            sizes.seeds,
            sizes.for_task(kind).max_iterations,
            sizes.check_every,
            sizes.large_babbling_count,
            sizes.reading()
        )
    } else {
        let task = sizes.for_task(kind);
        let optimiser = match task.fine_tune_optimiser.method {
            babble_nn::optim::Method::Adam { .. } => {
                format!("Adam lr {:e}", task.fine_tune_optimiser.learning_rate)
            }
            babble_nn::optim::Method::Momentum { momentum } => {
                format!("momentum {momentum} lr {:e}", task.fine_tune_optimiser.learning_rate)
            }
            babble_nn::optim::Method::GradientDescent => {
                format!("plain GD alpha {:e}", task.fine_tune_optimiser.learning_rate)
            }
        };
        let budget = match sizes.pretrain_budget {
            PretrainBudget::Thesis => String::new(),
            PretrainBudget::Fixed { iterations } => format!(", pre-training {iterations} iterations"),
            PretrainBudget::TargetMse => format!(
                ", pre-training to MSE {:e} (cap {})",
                sizes.babbling_target_mse, sizes.babbling_max_iterations
            ),
        };
        format!(
            "full: {} seeds, cap {}, check every {}, {optimiser}, {}{budget}",
            sizes.seeds,
            task.max_iterations,
            task.check_every,
            sizes.reading()
        )
    }
}

/// A Kaplan–Meier median, `> cap` when more than half never succeeded.
fn median_text(m: Option<f64>) -> String {
    m.map_or("> cap".into(), |m| format!("{m:.0}"))
}

/// The thesis's ap150 success rate of `kind` (§2.3.4.1: "60 and 80%", crank then door).
fn thesis_ap150_rate(kind: TaskKind) -> f64 {
    match kind {
        TaskKind::Crank => 0.6,
        TaskKind::Door => 0.8,
    }
}

/// The Figure 2.6 claims of `kind` (§2.3.4.1), each scored by the one rule
/// ([`crate::reproduce::verdict`]).
fn claims(kind: TaskKind, sizes: &Sizes, results: &[&CellResult], quick: bool) -> Vec<Claim> {
    vec![
        reduction_claim(kind, sizes, results, quick),
        active_only_reduction_claim(kind, results),
        small_babbling_claim(kind, results),
        trade_off_claim(kind, results),
        active_only_claim(kind, results),
        total_iterations_claim(kind, results),
        overfitting_claim(kind, results),
    ]
}

/// ap150 needs at least the thesis's 60.7 % (crank) / 66.0 % (door) fewer fine-tuning
/// iterations than direct learning at its p < 0.01: log-rank on the censored counts, the
/// reduction of the capped mean.
fn reduction_claim(kind: TaskKind, sizes: &Sizes, results: &[&CellResult], quick: bool) -> Claim {
    let (ap, none) = (group(results, Condition::Ap150), group(results, Condition::None));
    let cmp = compare_censored(&observations(&ap, false), &observations(&none, false));
    let rates = compare_rates(&successes(&ap), &successes(&none));
    let ok = |g: &[&CellResult]| -> Vec<f64> {
        g.iter().filter(|r| r.success).map(|r| r.iterations as f64).collect()
    };
    let thesis_way = 1.0 - mean(&ok(&ap)) / mean(&ok(&none));
    let size = kind.thesis_reduction();
    let evidence = Evidence::new(cmp.reduction, size, "log-rank", cmp.p(), 0.01, cmp.n).with_ci(cmp.ci);
    Claim::scored(
        format!("active-passive babbling (150 motions) cuts the {}'s fine-tuning iterations", kind.name()),
        format!("{:.1} % fewer iterations (ap150 vs none), p < 0.01 (§2.3.4.1, Fig. 2.6)", 100.0 * size),
        format!(
            "{:.1} % fewer (failures at the cap); Kaplan–Meier medians {} vs {}; success {:.0} % vs {:.0} % \
             (Fisher p = {}){} ({})",
            100.0 * cmp.reduction,
            median_text(cmp.medians.0),
            median_text(cmp.medians.1),
            100.0 * rates.rates.0,
            100.0 * rates.rates.1,
            p_text(rates.fisher.p),
            if thesis_way.is_finite() {
                format!("; successful seeds only, as the thesis averages: {:.1} % fewer", 100.0 * thesis_way)
            } else {
                String::new()
            },
            setting(kind, sizes, quick)
        ),
        &evidence,
        &format!(
            ">= {:.1} % fewer iterations, the thesis's reduction (capped mean; failures censored at the cap in \
             the test)",
            100.0 * size
        ),
    )
}

/// Active-only babbling also cuts the fine-tuning iterations against direct learning
/// (§2.3.4.1: "although a reduction in the training iterations can be observed"; no size
/// given): log-rank on the censored counts, active150 against none, p < 0.05.
fn active_only_reduction_claim(kind: TaskKind, results: &[&CellResult]) -> Claim {
    let (active, none) = (group(results, Condition::Active150), group(results, Condition::None));
    let cmp = compare_censored(&observations(&active, false), &observations(&none, false));
    let evidence =
        Evidence::new(cmp.reduction, 0.0, "log-rank", cmp.p(), QUALITATIVE_ALPHA, cmp.n).with_ci(cmp.ci);
    Claim::scored(
        format!("{}: active-only babbling (150 motions) also cuts the fine-tuning iterations", kind.name()),
        "a reduction against direct learning \"can be observed\", no size given (§2.3.4.1, Fig. 2.6)".into(),
        format!(
            "active150 {:.1} % fewer than none (failures at the cap); Kaplan–Meier medians {} vs {}",
            100.0 * cmp.reduction,
            median_text(cmp.medians.0),
            median_text(cmp.medians.1)
        ),
        &evidence,
        "active150 needs fewer iterations than none (capped mean; log-rank, failures censored at the cap)",
    )
}

/// The ap1 and ap2 cells together.
fn small_sets<'a>(results: &[&'a CellResult]) -> Vec<&'a CellResult> {
    [Condition::Ap1, Condition::Ap2].into_iter().flat_map(|c| group(results, c)).collect()
}

/// ap1 and ap2 succeed 100 %, more often than ap150 (60 % / 80 %): Fisher on the success rates
/// for the gap, and at most partly unless ap1 and ap2 each succeed in every run. (At 10 seeds
/// the door's Fisher test cannot reach p < 0.05 even on the thesis's own rates: 20 of 20
/// against 8 of 10 gives one-sided p = C(10,2)/C(30,2) = 0.103.)
fn small_babbling_claim(kind: TaskKind, results: &[&CellResult]) -> Claim {
    let (small, ap) = (small_sets(results), group(results, Condition::Ap150));
    let rates = compare_rates(&successes(&small), &successes(&ap));
    let thesis_gap = 1.0 - thesis_ap150_rate(kind);
    let evidence =
        Evidence::new(rates.difference, thesis_gap, "Fisher", rates.fisher.p, QUALITATIVE_ALPHA, rates.n);
    let per = |c: Condition| {
        mean(&successes(&group(results, c)).iter().map(|&s| f64::from(u8::from(s))).collect::<Vec<_>>())
    };
    let every_time = per(Condition::Ap1) == 1.0 && per(Condition::Ap2) == 1.0;
    let mut c = Claim::scored(
        format!(
            "{}: 1 or 2 active-passive babbling motions succeed every time, more often than 150",
            kind.name()
        ),
        format!(
            "ap1 100 %, ap2 100 % vs ap150 {:.0} % (§2.3.4.1, Fig. 2.6)",
            100.0 * thesis_ap150_rate(kind)
        ),
        format!(
            "ap1 {:.0} %, ap2 {:.0} % vs ap150 {:.0} %",
            100.0 * per(Condition::Ap1),
            100.0 * per(Condition::Ap2),
            100.0 * rates.rates.1
        ),
        &evidence,
        &format!(
            "ap1/ap2's success rate >= {:.0} points above ap150's (the thesis's gap), and ap1 and ap2 succeed \
             in every run (else at most partly)",
            100.0 * thesis_gap
        ),
    );
    if c.verdict == Verdict::Reproduced && !every_time {
        c.verdict = Verdict::Partly;
    }
    c
}

/// The trade-off: 150 motions need fewer fine-tuning iterations than 1 or 2 but succeed less
/// often; scored as the weaker of the two halves (log-rank on iterations, Fisher on successes).
fn trade_off_claim(kind: TaskKind, results: &[&CellResult]) -> Claim {
    let (small, ap) = (small_sets(results), group(results, Condition::Ap150));
    let iterations = compare_censored(&observations(&ap, false), &observations(&small, false));
    let rates = compare_rates(&successes(&small), &successes(&ap));
    let faster =
        Evidence::new(iterations.reduction, 0.0, "log-rank", iterations.p(), QUALITATIVE_ALPHA, iterations.n)
            .with_ci(iterations.ci);
    let surer = Evidence::new(rates.difference, 0.0, "Fisher", rates.fisher.p, QUALITATIVE_ALPHA, rates.n);
    let mut c = Claim::scored(
        format!(
            "{}: trade-off: more babbling motions, fewer iterations but a lower success rate",
            kind.name()
        ),
        "150 motions: much fewer iterations; 1 and 2: higher success (§2.3.4.1)".into(),
        format!(
            "ap150 {:.1} % fewer iterations than ap1/ap2 (log-rank p = {}); success ap1/ap2 {:.0} % vs ap150 {:.0} % (Fisher p = {})",
            100.0 * iterations.reduction,
            p_text(iterations.p()),
            100.0 * rates.rates.0,
            100.0 * rates.rates.1,
            p_text(rates.fisher.p)
        ),
        &faster,
        "ap150 needs fewer iterations than ap1/ap2 (log-rank) and ap1/ap2 succeed more often (Fisher), \
         the weaker half deciding",
    );
    c.verdict = weakest([verdict(&faster), verdict(&surer)]);
    c.test = format!("{}; {}", faster.summary(), surer.summary());
    c
}

/// Active-only babbling: notably low success (qualitative): Fisher, ap150 against active150.
fn active_only_claim(kind: TaskKind, results: &[&CellResult]) -> Claim {
    let (ap, active) = (group(results, Condition::Ap150), group(results, Condition::Active150));
    let rates = compare_rates(&successes(&ap), &successes(&active));
    let evidence = Evidence::new(rates.difference, 0.0, "Fisher", rates.fisher.p, QUALITATIVE_ALPHA, rates.n);
    Claim::scored(
        format!("{}: active-only babbling (150 motions) has a notably low success rate", kind.name()),
        "active150's success rate notably low (§2.3.4.1, Fig. 2.6)".into(),
        format!("success active150 {:.0} % vs ap150 {:.0} %", 100.0 * rates.rates.1, 100.0 * rates.rates.0),
        &evidence,
        "active150 succeeds less often than ap150",
    )
}

/// Failed task learning after babbling with many motions shows "excessive changes only in a
/// small number of weights" (§2.3.4.1, offered as a sign of overfitting in pre-training; no
/// measure and no size given). Measure (choice): the share of the fine-tuning's `Σ|Δw|` carried
/// by its largest 1 % of weight changes (`weight_change_top1_share`); the failed cells of the two
/// 150-motion conditions (active150, ap150) against the successful cells after any babbling,
/// Mann–Whitney (two-sided p, the failed cells' share larger), p < 0.05. Cells made before the
/// field are left out (too few: inconclusive).
fn overfitting_claim(kind: TaskKind, results: &[&CellResult]) -> Claim {
    let share = |r: &&CellResult| r.weight_change_top1_share.filter(|v| v.is_finite());
    let many = |c: Condition| matches!(c, Condition::Active150 | Condition::Ap150);
    let failed: Vec<f64> =
        results.iter().filter(|r| many(r.condition) && !r.success).filter_map(share).collect();
    let succeeded: Vec<f64> =
        results.iter().filter(|r| r.condition != Condition::None && r.success).filter_map(share).collect();
    let p = mann_whitney_u(&failed, &succeeded).map_or(f64::NAN, |m| m.p);
    let effect = if failed.is_empty() || succeeded.is_empty() {
        f64::NAN
    } else {
        median(&failed) - median(&succeeded)
    };
    let med = |v: &[f64]| if v.is_empty() { "-".to_string() } else { format!("{:.3}", median(v)) };
    let evidence =
        Evidence::new(effect, 0.0, "Mann-Whitney", p, QUALITATIVE_ALPHA, failed.len().min(succeeded.len()));
    Claim::scored(
        format!("{}: failed fine-tuning after 150 babbling motions changes only a few weights excessively", kind.name()),
        "\"excessive changes only in a small number of weights\" when task learning fails after babbling with \
         many motions (§2.3.4.1); no measure given"
            .into(),
        format!(
            "share of Σ|Δw| in the largest 1 % of weight changes, median: failed active150/ap150 {} ({} cells), \
             successful babbled {} ({} cells)",
            med(&failed),
            failed.len(),
            med(&succeeded),
            succeeded.len()
        ),
        &evidence,
        "the failed 150-motion cells' top-1 % share is larger than the successful babbled cells' (Mann-Whitney)",
    )
}

/// Total iterations including babbling: every active-passive condition below direct learning
/// and below active-only babbling (log-rank on the totals, failures censored at babbling + cap),
/// the weakest of the six comparisons deciding.
fn total_iterations_claim(kind: TaskKind, results: &[&CellResult]) -> Claim {
    let aps = [Condition::Ap1, Condition::Ap2, Condition::Ap150];
    let mut parts = Vec::new();
    let mut words = Vec::new();
    for base in [Condition::None, Condition::Active150] {
        let b = observations(&group(results, base), true);
        for ap in aps {
            let cmp = compare_censored(&observations(&group(results, ap), true), &b);
            words.push(format!(
                "{} vs {} {:.1} % (p = {})",
                ap.name(),
                base.name(),
                100.0 * cmp.reduction,
                p_text(cmp.p())
            ));
            parts.push(
                Evidence::new(cmp.reduction, 0.0, "log-rank", cmp.p(), QUALITATIVE_ALPHA, cmp.n)
                    .with_ci(cmp.ci),
            );
        }
    }
    let weakest_part = parts
        .iter()
        .min_by(|a, b| a.effect.partial_cmp(&b.effect).unwrap_or(std::cmp::Ordering::Equal))
        .cloned()
        .unwrap_or_else(|| Evidence::new(f64::NAN, 0.0, "log-rank", f64::NAN, QUALITATIVE_ALPHA, 0));
    let mut c = Claim::scored(
        format!(
            "{}: total iterations including babbling are below direct learning's and active-only's",
            kind.name()
        ),
        "ap1, ap2, ap150 (babbling + fine-tuning) < none and < active150 (§2.3.4.1)".into(),
        format!("fewer total iterations: {}", words.join(", ")),
        &weakest_part,
        "every ap condition's total is below none's and active150's (six log-rank tests, the weakest deciding)",
    );
    c.verdict = weakest(parts.iter().map(verdict));
    c
}

fn write_cells_csv(path: &Path, results: &[(Cell, Value)]) -> Result<()> {
    let rows: Vec<Vec<String>> = results
        .iter()
        .map(|(_, r)| {
            std::iter::once(result_task(r).to_string())
                .chain(
                    ["condition", "seed", "success", "iterations", "babbling_iterations", "babbling_mse"]
                        .iter()
                        .map(|k| match &r[*k] {
                            Value::String(s) => s.clone(),
                            v => v.to_string(),
                        }),
                )
                .collect()
        })
        .collect();
    write_csv_text(
        path,
        &["task", "condition", "seed", "success", "iterations", "babbling_iterations", "babbling_mse"],
        &rows,
    )
}

/// `path` relative to the run folder holding `dir` (for the report's figure links).
pub(crate) fn relative(dir: &Path, path: &Path) -> PathBuf {
    let out = dir.parent().unwrap_or(dir);
    path.strip_prefix(out).map_or_else(|_| path.to_path_buf(), Path::to_path_buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(c: &str, seed: u64, success: bool, it: f64) -> (Cell, Value) {
        let r = json!({"condition": c, "seed": seed, "success": success, "iterations": it as u64, "babbling_iterations": 0, "babbling_mse": null, "checks": []});
        (Cell { id: format!("crank/{c}/seed{seed}"), params: json!({}) }, r)
    }

    fn typed(results: &[(Cell, Value)]) -> Vec<CellResult> {
        typed_results(results).unwrap().into_iter().map(|(_, r)| r).collect()
    }

    #[test]
    fn successful_means_leave_out_the_capped_failures_as_the_thesis_does() {
        let results = [
            cell("none", 0, false, 160_000.0),
            cell("none", 1, true, 100_000.0),
            cell("ap150", 0, true, 40_000.0),
            cell("ap150", 1, true, 60_000.0),
        ];
        let cells = typed(&results);
        let refs: Vec<&CellResult> = cells.iter().collect();
        let (s, _) = summarise_task(&refs);
        assert_eq!(s["none"]["iterations_mean"], 130_000.0, "a failure counts at the cap");
        assert_eq!(s["none"]["iterations_mean_successful"], 100_000.0);
        assert_eq!(s["none"]["success_rate"], 0.5);
        let reduction = s["reduction_ap150_vs_none"].as_f64().unwrap();
        assert!((reduction - (1.0 - 50_000.0 / 130_000.0)).abs() < 1e-12);
        let thesis_way = s["reduction_ap150_vs_none_successful"].as_f64().unwrap();
        assert!((thesis_way - 0.5).abs() < 1e-12, "{thesis_way}");
        assert!(s["active150"]["iterations_mean_successful"].is_null(), "no seed: no mean");
        assert_eq!(s["ap150"]["iterations_median_kaplan_meier"], 40_000.0);
    }

    #[test]
    fn a_misspelt_field_is_an_error_naming_the_cell_and_the_field() {
        let (c, mut r) = cell("none", 0, true, 100.0);
        r["iteration"] = r["iterations"].take();
        r.as_object_mut().unwrap().remove("iterations");
        let err = typed_results::<CellResult>(&[(c, r)]).unwrap_err().to_string();
        assert!(err.contains("crank__none__seed0.json") && err.contains("iterations"), "{err}");
    }

    #[test]
    fn capped_failures_are_censored_not_averaged() {
        // Five seeds each: ap150 succeeds by 60,000 in four, direct learning fails four of five.
        let mut results = Vec::new();
        for s in 0..5 {
            results.push(cell(
                "ap150",
                s,
                s != 4,
                if s == 4 { 160_000.0 } else { 40_000.0 + 5_000.0 * s as f64 },
            ));
            results.push(cell("none", s, s == 0, if s == 0 { 100_000.0 } else { 160_000.0 }));
        }
        let cells = typed(&results);
        let refs: Vec<&CellResult> = cells.iter().collect();
        let sizes = Sizes::full();
        let c = reduction_claim(TaskKind::Crank, &sizes, &refs, false);
        // 1 - 70,000 / 148,000 = 52.7 % fewer; log-rank p = 0.0316 (scipy.stats.logrank on
        // these samples; Welch on the capped counts: 0.022): significant at 0.10, not at the
        // thesis's 0.01.
        assert_eq!(c.verdict, Verdict::Partly, "{c:?}");
        assert!(c.test.starts_with("log-rank p = 0.0"), "{}", c.test);
        let one_seed: Vec<&CellResult> = refs.iter().copied().filter(|r| r.seed == 0).collect();
        assert_eq!(reduction_claim(TaskKind::Crank, &sizes, &one_seed, false).verdict, Verdict::Inconclusive);
    }

    /// Ten seeds of `condition`, succeeding at `iterations` (`None`: failing at the cap).
    fn seeds(condition: &str, successes: usize, iterations: f64) -> Vec<(Cell, Value)> {
        (0..10)
            .map(|s| {
                let ok = (s as usize) < successes;
                cell(condition, s, ok, if ok { iterations } else { 160_000.0 })
            })
            .collect()
    }

    fn scored(results: &[(Cell, Value)], claim: impl Fn(&[&CellResult]) -> Claim) -> Verdict {
        let cells = typed(results);
        let refs: Vec<&CellResult> = cells.iter().collect();
        claim(&refs).verdict
    }

    #[test]
    fn the_reduction_must_reach_the_thesis_size() {
        let sizes = Sizes::full();
        let reduction = |r: &[&CellResult]| reduction_claim(TaskKind::Crank, &sizes, r, false);
        // Direct learning fails all ten; ap150 succeeds in all ten at 70,000: 1 - 70/160 =
        // 56 % fewer, far beyond p < 0.01 but below the thesis's 60.7 %.
        let short = [seeds("none", 0, 0.0), seeds("ap150", 10, 70_000.0)].concat();
        assert_eq!(scored(&short, reduction), Verdict::Partly, "the old 40 % rule said reproduced");
        let enough = [seeds("none", 0, 0.0), seeds("ap150", 10, 50_000.0)].concat();
        assert_eq!(scored(&enough, reduction), Verdict::Reproduced, "69 % fewer");
    }

    #[test]
    fn small_babbling_that_fails_once_is_at_most_partly() {
        let small = |r: &[&CellResult]| small_babbling_claim(TaskKind::Crank, r);
        let all = [seeds("ap150", 0, 0.0), seeds("ap1", 10, 90_000.0), seeds("ap2", 10, 90_000.0)].concat();
        assert_eq!(scored(&all, small), Verdict::Reproduced);
        let one_miss =
            [seeds("ap150", 0, 0.0), seeds("ap1", 10, 90_000.0), seeds("ap2", 9, 90_000.0)].concat();
        assert_eq!(scored(&one_miss, small), Verdict::Partly, "ap2 9 of 10 is not every time");
        let none_better =
            [seeds("ap150", 6, 50_000.0), seeds("ap1", 5, 90_000.0), seeds("ap2", 5, 90_000.0)].concat();
        assert_eq!(scored(&none_better, small), Verdict::NotReproduced);
        assert_eq!(scored(&one_miss[..11], small), Verdict::Inconclusive, "one ap1 seed");
    }

    #[test]
    fn active_only_babbling_is_scored_against_direct_learning() {
        let active = |r: &[&CellResult]| active_only_reduction_claim(TaskKind::Crank, r);
        let cuts = [seeds("none", 0, 0.0), seeds("active150", 10, 80_000.0)].concat();
        assert_eq!(scored(&cuts, active), Verdict::Reproduced);
        let same = [seeds("none", 5, 100_000.0), seeds("active150", 5, 100_000.0)].concat();
        assert_eq!(scored(&same, active), Verdict::NotReproduced);
    }

    /// `condition`'s cell `seed`, succeeding or not, with `share` of its weight change in the
    /// largest 1 % of weights (`None`: a cell made before the field).
    fn shared(condition: &str, seed: u64, success: bool, share: Option<f64>) -> (Cell, Value) {
        let (c, mut r) = cell(condition, seed, success, if success { 50_000.0 } else { 160_000.0 });
        if let Some(v) = share {
            r["weight_change_top1_share"] = json!(v);
        }
        (c, r)
    }

    #[test]
    fn overfitting_needs_the_failed_150_motion_cells_to_concentrate_their_weight_change() {
        let over = |r: &[&CellResult]| overfitting_claim(TaskKind::Crank, r);
        // Failed active150 / ap150 cells carry 30-39 % of Σ|Δw| in their top 1 %, successful
        // babbled cells 10-19 %: Mann-Whitney p = 0.0027 (5 vs 10, no overlap; normal
        // approximation with continuity correction, z = 24.5 / sqrt(66.7)).
        let mut clear = Vec::new();
        for s in 0..5 {
            clear.push(shared(
                if s < 3 { "ap150" } else { "active150" },
                s,
                false,
                Some(0.30 + 0.02 * s as f64),
            ));
            clear.push(shared("ap1", s, true, Some(0.10 + 0.02 * s as f64)));
            clear.push(shared("ap2", s, true, Some(0.11 + 0.02 * s as f64)));
            clear.push(shared("none", s, false, Some(0.9)));
        }
        assert_eq!(scored(&clear, over), Verdict::Reproduced);
        // Direct learning's cells are not in either group: its shares cannot decide.
        let c = overfitting_claim(TaskKind::Crank, &typed(&clear).iter().collect::<Vec<_>>());
        assert!(c.ours.contains("(5 cells)") && c.ours.contains("(10 cells)"), "{}", c.ours);
        // Three failed cells just above three successful ones: the thesis's direction, p = 0.081
        // (z = 4 / sqrt(5.25)).
        let weak = [
            shared("ap150", 0, false, Some(0.40)),
            shared("ap150", 1, false, Some(0.41)),
            shared("active150", 2, false, Some(0.42)),
            shared("ap1", 0, true, Some(0.20)),
            shared("ap1", 1, true, Some(0.21)),
            shared("ap2", 0, true, Some(0.22)),
        ];
        assert_eq!(scored(&weak, over), Verdict::Partly);
        // The failed cells spread their change more widely than the successful ones.
        let other_way: Vec<_> = clear
            .iter()
            .map(|(c, r)| {
                let mut r = r.clone();
                if let Some(v) = r["weight_change_top1_share"].as_f64() {
                    r["weight_change_top1_share"] = json!(1.0 - v);
                }
                (c.clone(), r)
            })
            .collect();
        assert_eq!(scored(&other_way, over), Verdict::NotReproduced);
        // Cells made before the field: nothing to score.
        let old: Vec<_> =
            (0..5).flat_map(|s| [shared("ap150", s, false, None), shared("ap1", s, true, None)]).collect();
        assert_eq!(scored(&old, over), Verdict::Inconclusive);
    }
}
