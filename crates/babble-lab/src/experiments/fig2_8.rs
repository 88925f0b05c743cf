//! Figure 2.8 (§2.3.4.2): online crank turning on cranks the network never saw (diameters
//! 0.18 and 0.14 m beside the trained 0.30 m), after no, active or active-passive babbling.
//!
//! Each cell pre-trains on its babbling set (cached, shared with Figure 2.6 in the same run),
//! fine-tunes on the 0.30 m crank until the offline generation turns it (Figure 2.6's rule;
//! the thesis uses the network "with minimum training iterations"), then runs the network
//! **online** on every diameter: at each step k the measured joint angles θ_k and end-effector
//! position p_k replace the corresponding inputs of eq. 2.3,
//!
//! `x_i(t) = scale(θ_k, p_k)_i` for the 7 angle and 3 position nodes, `x_i(t) = y_i(t−1)`
//! otherwise,
//!
//! and the predicted joint angles `y_θ(t)`, unscaled, are the PD set points of interval k
//! ([`mtrnn_online`]). Success: the crank completes every turn of the task (10 at full size).
//!
//! Reading of the thesis: the thesis does not say how the first input is formed on an unseen
//! crank; babble feeds the measured attached state at rest (all 24 channels) as `x(0)` and
//! uses the trained sequence's `Cs(0)`.

use std::collections::BTreeMap;
use std::path::Path;

use babble_nn::mtrnn::{Generator, InitialState};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use super::OnlineCell;
use crate::babbling::{BabblingConfig, BabblingMode};
use crate::error::{Error, Result};
use crate::output::{write_csv_text, write_json};
use crate::plot::{Bar, BarPlot, bar_plot};
use crate::reproduce::{
    Cell, CellCost, Claim, Context, Evidence, Experiment, QUALITATIVE_ALPHA, Reduced, Settings, Verdict,
    typed_results, verdict, weakest,
};
use crate::stats::{RateComparison, compare_rates, mcnemar_exact, mean};
use crate::taskbody::{Condition, FineTuning, Sizes, TaskKind, fine_tuned};
use crate::tasks::{CrankTask, DemoParams, Execution, SensorNoise, Task, check_reachable, execute_measured};
use crate::training::TrainedModel;

use super::fig2_6;

/// Joint-angle channels (0..7) of the 24 IO nodes (Table 2.3).
pub(crate) const ANGLE_DIMS: std::ops::Range<usize> = 0..7;
/// End-effector channels (21..24) of the 24 IO nodes (Table 2.3).
pub(crate) const EE_DIMS: std::ops::Range<usize> = 21..24;

/// Crank diameters of Figure 2.8 \[m\] (§2.3.4.2): the trained one first.
pub(crate) const DIAMETERS: [f64; 3] = [0.30, 0.18, 0.14];

/// Conditions of Figure 2.8 (§2.3.4.2, caption): name and babbling (mode, thesis count).
pub(crate) const CONDITIONS: [(&str, Option<(BabblingMode, usize)>); 5] = [
    ("none", None),
    ("active1", Some((BabblingMode::Active, 1))),
    ("ap1", Some((BabblingMode::ActivePassive, 1))),
    ("active150", Some((BabblingMode::Active, 150))),
    ("ap150", Some((BabblingMode::ActivePassive, 150))),
];

/// Which measured channels an online run feeds back into the network.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Feedback {
    /// Feed the measured joint angles (nodes 0..7).
    pub joints: bool,
    /// Feed the measured end-effector position (nodes 21..24).
    pub ee: bool,
}

impl Feedback {
    /// Joint angles and end effector (§2.3.4.2).
    pub const FULL: Feedback = Feedback { joints: true, ee: true };
}

/// The scaled input node values of a measured state (clamped into (0, 1), the IO range).
fn measured_inputs(model: &TrainedModel, s: &babble_sim::Sensors, feedback: Feedback) -> Vec<(usize, f64)> {
    let scale = |c: usize, v: f64| model.scaling.scale_value(c, v).clamp(0.01, 0.99);
    let mut out = Vec::with_capacity(10);
    if feedback.joints {
        out.extend(ANGLE_DIMS.zip(&s.q).map(|(c, v)| (c, scale(c, *v))));
    }
    if feedback.ee {
        out.extend(EE_DIMS.zip(&s.ee).map(|(c, v)| (c, scale(c, *v))));
    }
    out
}

/// The full scaled 24-channel row of a measured state (the first input `x(0)`).
fn measured_row(model: &TrainedModel, s: &babble_sim::Sensors) -> Vec<f64> {
    let mut row = Vec::with_capacity(24);
    crate::arm_channels::push_row(&mut row, s);
    row.iter().enumerate().map(|(c, v)| model.scaling.scale_value(c, *v).clamp(0.01, 0.99)).collect()
}

/// Runs `model` online on `task` for `steps` rows from initial state `init` (module docs),
/// feeding back the measured channels `feedback`; the sensors are imperfect as `noise` says.
pub fn mtrnn_online(
    task: &Task,
    demo: &DemoParams,
    noise: &SensorNoise,
    model: &TrainedModel,
    init: InitialState<'_>,
    steps: usize,
    feedback: Feedback,
) -> Result<Execution> {
    let mut generator: Option<Generator<'_>> = None;
    execute_measured(task, demo, noise, steps, |k, measured| {
        let y = match generator.as_mut() {
            Some(g) => g.step(&measured_inputs(model, measured, feedback))?,
            None => {
                let x0 = measured_row(model, measured);
                let g = generator.insert(Generator::new(&model.model, &model.params, init, &x0)?);
                if k > 0 {
                    return Err(Error::data("online generation", "the generator starts at step 0"));
                }
                g.step(&[])?
            }
        };
        Ok(ANGLE_DIMS.map(|c| model.scaling.unscale_value(c, y[c])).collect())
    })
}

/// Figure 2.6's sizes (joint model included) with this experiment's seed count: 10 full (as
/// Figure 2.6; the thesis gives none for Figure 2.8), 1 quick (to keep `reproduce --quick`
/// short). The crank's fine-tunings are Figure 2.6's ([`fine_tuned`]): in one run folder
/// Figure 2.8 and the PD comparison reuse them.
pub(crate) fn generalization_sizes(settings: &Settings) -> Sizes {
    let seeds = settings.seeds_or(if settings.quick { 1 } else { 10 });
    Sizes { seeds, ..Sizes::for_settings(settings) }
}

/// The crank of `sizes` with diameter `d` \[m\].
pub fn crank_with_diameter(sizes: &Sizes, d: f64) -> Task {
    let mut crank = CrankTask { turns: sizes.crank_turns, steps: sizes.crank_steps, ..CrankTask::default() };
    crank.crank.diameter = d;
    Task::Crank(crank)
}

/// The babbling set of condition `name` for `seed` (`None` for direct learning).
pub(crate) fn babbling_of(sizes: &Sizes, name: &str, seed: u64) -> Result<Option<BabblingConfig>> {
    let (_, b) = CONDITIONS
        .iter()
        .find(|(n, _)| *n == name)
        .ok_or_else(|| Error::data("fig2.8", format!("unknown condition `{name}`")))?;
    Ok(b.map(|(mode, count)| {
        let count = if count == 150 { sizes.large_babbling_count } else { count };
        BabblingConfig { count, mode, seed, joint_model: sizes.joint_model, ..BabblingConfig::default() }
    }))
}

/// Figure 2.8: online crank turning at three diameters.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Fig2_8;

fn diameter_key(d: f64) -> String {
    format!("{d:.2}")
}

impl Experiment for Fig2_8 {
    fn id(&self) -> &'static str {
        "fig2.8"
    }
    fn title(&self) -> &'static str {
        "crank: online generation on unseen diameters (0.18, 0.14 m) after babbling"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        if settings.quick {
            return 80.0;
        }
        // Its own part: the one active motion (not in Figure 2.6) and ~2 s of online runs a
        // cell; the other conditions' crank fine-tunings are shared (`cell_seconds`).
        let sizes = generalization_sizes(settings);
        let own: f64 = (0..sizes.seeds as u64)
            .map(|seed| {
                let b = babbling_of(&sizes, "active1", seed).ok().flatten();
                b.map_or(0.0, |b| sizes.expected_pretrain_seconds(&b))
                    + sizes.expected_fine_tune_seconds(TaskKind::Crank)
            })
            .sum();
        own + 2.0 * (CONDITIONS.len() * sizes.seeds) as f64
    }
    fn cell_seconds(&self, settings: &Settings, cell: &Cell) -> Option<CellCost> {
        if settings.quick {
            return None;
        }
        let sizes = generalization_sizes(settings);
        let name = cell.params["condition"].as_str()?;
        let seed = cell.params["seed"].as_u64()?;
        // Figure 2.6's conditions use its bodies (shared); active1 is this experiment's own.
        Some(match Condition::parse(name) {
            Some(c) => CellCost { own: 2.0, shared: sizes.body_shares(c, seed, Some(TaskKind::Crank)) },
            None => {
                let b = babbling_of(&sizes, name, seed).ok().flatten();
                let pre = b.map_or(0.0, |b| sizes.expected_pretrain_seconds(&b));
                CellCost {
                    own: 2.0 + pre + sizes.expected_fine_tune_seconds(TaskKind::Crank),
                    shared: Vec::new(),
                }
            }
        })
    }
    fn cells(&self, settings: &Settings) -> Result<Vec<Cell>> {
        let sizes = generalization_sizes(settings);
        let demo = sizes.demo();
        for d in DIAMETERS {
            check_reachable(&crank_with_diameter(&sizes, d), &demo)?;
        }
        Ok(CONDITIONS
            .iter()
            .flat_map(|(name, _)| {
                (0..sizes.seeds as u64).map(move |s| Cell {
                    id: format!("{name}/seed{s}"),
                    params: json!({"condition": name, "seed": s}),
                })
            })
            .collect())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        let sizes = generalization_sizes(ctx.settings);
        let (name, seed) = (cell.text("condition"), cell.seed()?);
        let babbling = babbling_of(&sizes, name, seed)?;
        let request = FineTuning {
            experiment: "fig2.8",
            cell: &cell.id,
            kind: TaskKind::Crank,
            sizes: &sizes,
            babbling: babbling.as_ref(),
            seed,
        };
        let done = fine_tuned(ctx, &request)?;
        let (model, success) = (done.model, done.outcome.success_iteration);
        let demo = sizes.demo();
        let mut online = BTreeMap::new();
        for d in DIAMETERS {
            let task = crank_with_diameter(&sizes, d);
            let run = mtrnn_online(
                &task,
                &demo,
                &SensorNoise::default(),
                &model,
                InitialState::Sequence(0),
                sizes.crank_steps,
                Feedback::FULL,
            )?;
            let r = OnlineRun { success: run.score.completes(sizes.crank_turns), turns: run.score.progress };
            online.insert(diameter_key(d), r);
        }
        let result = CellResult {
            condition: name.to_string(),
            seed,
            offline_success: success.is_some(),
            iterations: success.unwrap_or(sizes.max_iterations),
            extra: NoFields {},
            online,
        };
        serde_json::to_value(result).map_err(|e| Error::data(&cell.id, e.to_string()))
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        let sizes = generalization_sizes(ctx.settings);
        let mut summary = json!({"sizes": sizes, "diameters": DIAMETERS});
        let mut bars = Vec::new();
        let mut rows = Vec::new();
        let typed: Vec<(&Cell, CellResult)> = typed_results(results)?;
        for (name, _) in CONDITIONS {
            let mine: Vec<(&Cell, &CellResult)> =
                typed.iter().filter(|(_, r)| r.condition == name).map(|(c, r)| (*c, r)).collect();
            for d in DIAMETERS {
                let key = diameter_key(d);
                let runs = mine.iter().map(|(c, r)| online_at(r, c, &key)).collect::<Result<Vec<_>>>()?;
                let wins: Vec<f64> = runs.iter().map(|r| f64::from(u8::from(r.success))).collect();
                let turns: Vec<f64> = runs.iter().map(|r| r.turns).filter(|t| t.is_finite()).collect();
                let rate = mean(&wins);
                summary[name][&key] =
                    json!({"success_rate": rate, "turns_mean": mean(&turns), "seeds": wins.len()});
                bars.push(Bar { label: format!("{name} {key}"), mean: rate, spread: 0.0 });
                rows.push(vec![name.to_string(), key, rate.to_string(), mean(&turns).to_string()]);
            }
        }
        write_json(&dir.join("summary.json"), &summary)?;
        write_csv_text(
            &dir.join("success.csv"),
            &["condition", "diameter", "success_rate", "turns_mean"],
            &rows,
        )?;
        let plot = BarPlot {
            title: "Crank, online generation: success rate by condition and diameter [m]".into(),
            y_label: "success rate".into(),
            bars,
        };
        let [_, png] = bar_plot(&dir.join("fig2_8"), &plot)?;
        Ok(Reduced {
            claims: claims(&typed, &sizes)?,
            figures: vec![fig2_6::relative(dir, &png)],
            ..Reduced::default()
        })
    }
}

/// One online run of a Figure 2.8 cell.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct OnlineRun {
    /// Whether the crank completed every turn.
    pub success: bool,
    /// Turns (max displacement / 2π).
    pub turns: f64,
}

/// A Figure 2.8 cell's result: the online run per diameter (`"0.30"`, `"0.18"`, `"0.14"`), no
/// further fields.
pub(crate) type CellResult = OnlineCell<OnlineRun, NoFields>;

/// No further fields (Figure 2.8's cells).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct NoFields {}

/// The online run at diameter `key`.
fn online_at<'a>(r: &'a CellResult, cell: &Cell, key: &str) -> Result<&'a OnlineRun> {
    r.online_at(cell, key, "diameter")
}

/// The online outcomes of `condition` at diameter `d`, one per seed, in seed order.
fn online_wins(typed: &[(&Cell, CellResult)], condition: &str, d: f64) -> Result<Vec<(u64, bool)>> {
    let key = diameter_key(d);
    let mut wins: Vec<(u64, bool)> = typed
        .iter()
        .filter(|(_, r)| r.condition == condition)
        .map(|(c, r)| online_at(r, c, &key).map(|run| (r.seed, run.success)))
        .collect::<Result<_>>()?;
    wins.sort_by_key(|&(seed, _)| seed);
    Ok(wins)
}

/// The babbling conditions of Figure 2.8 (all but `none`).
fn babbled() -> impl Iterator<Item = &'static str> {
    CONDITIONS[1..].iter().map(|(c, _)| *c)
}

/// The unseen diameters \[m\].
const UNSEEN: [f64; 2] = [0.18, 0.14];

/// Offline success rate without babbling from which the thesis's "very high" counts as met
/// (choice: the thesis gives no number).
pub(crate) const VERY_HIGH: f64 = 0.8;

/// The Figure 2.8 claims, from the typed cells.
fn claims(typed: &[(&Cell, CellResult)], sizes: &Sizes) -> Result<Vec<Claim>> {
    Ok(vec![generalisation_claim(typed, sizes)?, overfitting_claim(typed)?])
}

/// Outcomes of `conditions` at `diameters`, pooled.
fn pooled(typed: &[(&Cell, CellResult)], conditions: &[&str], diameters: &[f64]) -> Result<Vec<bool>> {
    let mut out = Vec::new();
    for c in conditions {
        for &d in diameters {
            out.extend(online_wins(typed, c, d)?.into_iter().map(|(_, w)| w));
        }
    }
    Ok(out)
}

/// Fisher's test of the babbling conditions (pooled) against none at `diameters` (pooled).
fn babbled_vs_none(typed: &[(&Cell, CellResult)], diameters: &[f64]) -> Result<(RateComparison, Evidence)> {
    let babbled: Vec<&str> = babbled().collect();
    let cmp = compare_rates(&pooled(typed, &babbled, diameters)?, &pooled(typed, &["none"], diameters)?);
    // n: the seeds of the smallest condition (a run count per diameter).
    let n = CONDITIONS
        .iter()
        .map(|(c, _)| online_wins(typed, c, diameters[0]).map(|w| w.len()))
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .min()
        .unwrap_or(0);
    let e = Evidence::new(cmp.difference, 0.0, "Fisher", cmp.fisher.p, QUALITATIVE_ALPHA, n);
    Ok((cmp, e))
}

/// 2.8-a/c: without babbling online generation fails on the unseen cranks (0 % at 0.18 m and
/// at 0.14 m), with babbling it succeeds, down to 0.14 m. Two Fisher tests of the babbling
/// conditions pooled against none, the weaker deciding: the unseen diameters pooled, and 0.14 m
/// alone (so 0.18 m cannot carry the claim); "reproduced" also needs none at 0 % on both.
fn generalisation_claim(typed: &[(&Cell, CellResult)], sizes: &Sizes) -> Result<Claim> {
    let (cmp, both) = babbled_vs_none(typed, &UNSEEN)?;
    let (small, smallest) = babbled_vs_none(typed, &UNSEEN[1..])?;
    let mut cells = Vec::new();
    for (c, _) in CONDITIONS {
        let mut per_d = Vec::new();
        for d in DIAMETERS {
            let runs: Vec<&OnlineRun> = typed
                .iter()
                .filter(|(_, r)| r.condition == c)
                .map(|(cell, r)| online_at(r, cell, &diameter_key(d)))
                .collect::<Result<_>>()?;
            let rate = runs.iter().filter(|r| r.success).count() as f64 / runs.len().max(1) as f64;
            let turns: Vec<f64> = runs.iter().map(|r| r.turns).filter(|t| t.is_finite()).collect();
            per_d.push(format!("{:.0} ({:.3} turns)", 100.0 * rate, mean(&turns)));
        }
        cells.push(format!("{c} {}", per_d.join("/")));
    }
    let none_fails = pooled(typed, &["none"], &UNSEEN)?.iter().all(|w| !w);
    let mut c = Claim::scored(
        "after babbling, online generation turns cranks of unseen diameters".into(),
        "none: 0 % at 0.18 and 0.14 m; with babbling above 0 %, down to 0.14 m (§2.3.4.2, Fig. 2.8)".into(),
        format!(
            "success % (mean turns) at 0.30/0.18/0.14 m: {}; unseen cranks pooled: babbling {:.0} % vs none {:.0} %; \
             0.14 m: babbling {:.0} % vs none {:.0} % ({} seed(s), {} turn(s); a turn counts from 0.995; {})",
            cells.join(", "),
            100.0 * cmp.rates.0,
            100.0 * cmp.rates.1,
            100.0 * small.rates.0,
            100.0 * small.rates.1,
            sizes.seeds,
            sizes.crank_turns,
            sizes.reading()
        ),
        &both,
        "the babbling conditions (pooled) succeed more often than none on the unseen cranks (0.18 and 0.14 m \
         pooled) and at 0.14 m alone, the weaker deciding, and none succeeds in no run at 0.18 or 0.14 m (else \
         at most partly)",
    );
    c.verdict = weakest([verdict(&both), verdict(&smallest)]);
    if c.verdict == Verdict::Reproduced && !none_fails {
        c.verdict = Verdict::Partly;
    }
    c.test = format!("unseen pooled: {}; 0.14 m: {}", both.summary(), smallest.summary());
    Ok(c)
}

/// 2.8-b: without babbling the network, over-fitted, turns the trained crank offline ("very
/// high" success) but not the unseen cranks online. Per unseen diameter an exact McNemar test
/// paired by seed (offline success on 0.30 m against online success at the diameter), the
/// weaker deciding; "reproduced" also needs an offline rate of at least [`VERY_HIGH`].
fn overfitting_claim(typed: &[(&Cell, CellResult)]) -> Result<Claim> {
    let mut none: Vec<&CellResult> = typed.iter().map(|(_, r)| r).filter(|r| r.condition == "none").collect();
    none.sort_by_key(|r| r.seed);
    let n = none.len();
    let offline = none.iter().filter(|r| r.offline_success).count() as f64 / n.max(1) as f64;
    let mut parts = Vec::new();
    let mut texts = Vec::new();
    for d in UNSEEN {
        let online = online_wins(typed, "none", d)?;
        // Discordant pairs: offline success but online failure (b), and the reverse (c).
        let (mut b, mut c) = (0u64, 0u64);
        for (r, (_, won)) in none.iter().zip(&online) {
            match (r.offline_success, *won) {
                (true, false) => b += 1,
                (false, true) => c += 1,
                _ => {}
            }
        }
        let rate = online.iter().filter(|(_, w)| *w).count() as f64 / online.len().max(1) as f64;
        texts.push(format!("{:.0} % at {d:.2} m", 100.0 * rate));
        parts.push(Evidence::new(
            offline - rate,
            0.0,
            &format!("McNemar (paired by seed, {d:.2} m)"),
            mcnemar_exact(b, c),
            QUALITATIVE_ALPHA,
            n,
        ));
    }
    let mut c = Claim::scored(
        "without babbling, the network turns the trained crank offline but not the unseen ones online (over-fitting)"
            .into(),
        "none: offline success \"very high\", online 0 % at 0.18 and 0.14 m (§2.3.4.2; Fig. 2.6 caption)".into(),
        format!("none: offline {:.0} % on 0.30 m; online {}", 100.0 * offline, texts.join(", ")),
        &parts[0],
        &format!(
            "none's offline rate on the trained crank exceeds its online rate at 0.18 m and at 0.14 m (McNemar each, \
             the weaker deciding), and the offline rate is at least {:.0} % (choice: the thesis's \"very high\" \
             has no number; else at most partly)",
            100.0 * VERY_HIGH
        ),
    );
    c.verdict = weakest(parts.iter().map(verdict));
    if c.verdict == Verdict::Reproduced && offline < VERY_HIGH {
        c.verdict = Verdict::Partly;
    }
    c.test = parts.iter().map(Evidence::summary).collect::<Vec<_>>().join("; ");
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The crank fine-tunings are cached under (task, sizes with the seed count zeroed,
    /// babbling, seed): Figure 2.8 and the PD comparison find Figure 2.6's in the same run
    /// folder only if these are equal, at full size and quick, under both joint readings.
    #[test]
    fn figure_2_8_and_the_pd_comparison_reuse_figure_2_6s_crank_fine_tunings() {
        for (quick, joint_model) in
            [(false, babble_sim::JointModel::PassiveRich), (true, babble_sim::JointModel::Literal)]
        {
            let settings = Settings { joint_model, ..Settings::new(quick, None, Vec::new()) };
            let fig2_6 = Sizes::for_settings(&settings).for_task(TaskKind::Crank);
            let here = generalization_sizes(&settings);
            assert_eq!(fig2_6.keyed(), here.keyed());
            for c in [Condition::None, Condition::Active150, Condition::Ap1, Condition::Ap150] {
                for seed in [0, 7] {
                    assert_eq!(
                        fig2_6.babbling(c, seed),
                        babbling_of(&here, c.name(), seed).unwrap(),
                        "{c:?}"
                    );
                }
            }
        }
    }

    fn cell(id: &str) -> Cell {
        Cell { id: id.into(), params: json!({}) }
    }

    /// A cell of `condition`/`seed` with its offline outcome and its online outcomes at
    /// 0.30, 0.18 and 0.14 m.
    fn result(condition: &str, seed: u64, offline: bool, online: [bool; 3]) -> (Cell, CellResult) {
        let online = DIAMETERS
            .iter()
            .zip(online)
            .map(|(d, success)| {
                (diameter_key(*d), OnlineRun { success, turns: if success { 10.0 } else { 2.0 } })
            })
            .collect();
        let r = CellResult {
            condition: condition.into(),
            seed,
            offline_success: offline,
            iterations: 1000,
            extra: NoFields {},
            online,
        };
        (cell(&format!("{condition}/seed{seed}")), r)
    }

    /// `seeds` cells per condition: babbling conditions online at (0.30, 0.18, 0.14) m as
    /// `babbled`; none offline as `none_offline(seed)` and online as `none_online(seed)`.
    fn run(
        seeds: u64,
        babbled: [bool; 3],
        none_offline: impl Fn(u64) -> bool,
        none_online: impl Fn(u64) -> [bool; 3],
    ) -> Vec<(Cell, CellResult)> {
        let mut out = Vec::new();
        for seed in 0..seeds {
            out.push(result("none", seed, none_offline(seed), none_online(seed)));
            for c in super::babbled() {
                out.push(result(c, seed, true, babbled));
            }
        }
        out
    }

    fn verdicts(cells: &[(Cell, CellResult)]) -> (Verdict, Verdict) {
        let typed: Vec<(&Cell, CellResult)> = cells.iter().map(|(c, r)| (c, r.clone())).collect();
        let sizes = generalization_sizes(&Settings::new(false, None, Vec::new()));
        (generalisation_claim(&typed, &sizes).unwrap().verdict, overfitting_claim(&typed).unwrap().verdict)
    }

    #[test]
    fn generalisation_needs_none_at_zero_and_the_smallest_crank_on_its_own() {
        let fails = |_| [true, false, false];
        // The thesis's picture: babbling turns both unseen cranks, none neither.
        assert_eq!(verdicts(&run(10, [true, true, true], |_| true, fails)).0, Verdict::Reproduced);
        // None turns the 0.18 m crank in 2 of 10 runs: the pooled test still passes (the old
        // rule's only test said "reproduced"), but the thesis's 0 % does not hold.
        let some = |s| [true, s < 2, false];
        assert_eq!(verdicts(&run(10, [true, true, true], |_| true, some)).0, Verdict::Partly);
        // Babbling turns only the 0.18 m crank: pooled over both diameters it beats none
        // (40 of 80 runs against 0 of 20, which the old rule called reproduced), at 0.14 m
        // alone it does not.
        assert_eq!(verdicts(&run(10, [true, true, false], |_| true, fails)).0, Verdict::NotReproduced);
        // One seed decides nothing.
        assert_eq!(verdicts(&run(1, [true, true, true], |_| true, fails)).0, Verdict::Inconclusive);
    }

    #[test]
    fn overfitting_needs_a_very_high_offline_rate_and_online_failure_on_each_unseen_crank() {
        let fails = |_| [true, false, false];
        assert_eq!(verdicts(&run(10, [true; 3], |_| true, fails)).1, Verdict::Reproduced);
        // 7 of 10 offline (McNemar p = 0.016 at each diameter): significant, but not "very high".
        assert_eq!(verdicts(&run(10, [true; 3], |s| s < 7, fails)).1, Verdict::Partly);
        // 3 of 10 offline: p = 0.25.
        assert_eq!(verdicts(&run(10, [true; 3], |s| s < 3, fails)).1, Verdict::NotReproduced);
        // Online success at 0.14 m whenever offline succeeds: no discordant pairs there.
        assert_eq!(
            verdicts(&run(10, [true; 3], |_| true, |_| [true, false, true])).1,
            Verdict::NotReproduced
        );
        assert_eq!(verdicts(&run(1, [true; 3], |_| true, fails)).1, Verdict::Inconclusive);
    }

    #[test]
    fn a_cell_result_with_a_missing_or_misspelt_field_is_an_error_naming_the_cell_and_field() {
        let good = json!({
            "condition": "ap1", "seed": 0, "offline_success": true, "iterations": 5000,
            "online": {"0.30": {"success": true, "turns": 10.0}, "0.18": {"success": false, "turns": 2.5}},
        });
        let results = [(cell("ap1/seed0"), good.clone())];
        let typed: Vec<(&Cell, CellResult)> = typed_results(&results).unwrap();
        assert_eq!(typed[0].1.online["0.18"], OnlineRun { success: false, turns: 2.5 });
        // A diameter the file lacks: named with its cell file.
        let err = online_at(&typed[0].1, typed[0].0, "0.14").unwrap_err().to_string();
        assert!(err.contains("ap1__seed0.json") && err.contains("online.0.14"), "{err}");
        // A misspelt field.
        let mut bad = good.clone();
        bad["ofline_success"] = bad["offline_success"].take();
        bad.as_object_mut().unwrap().remove("offline_success");
        let err = typed_results::<CellResult>(&[(cell("ap1/seed0"), bad)]).unwrap_err().to_string();
        assert!(err.contains("ap1__seed0.json") && err.contains("offline_success"), "{err}");
    }

    #[test]
    fn a_pd_comparison_cell_without_a_disturbance_is_an_error_naming_it() {
        use crate::experiments::pd_compare::CellResult as PdResult;
        let r = json!({"method": "pd", "seed": 1, "nominal": {"success": true, "turns": 10.0}});
        let results = [(cell("pd/seed1"), r)];
        let typed: Vec<(&Cell, PdResult)> = typed_results(&results).unwrap();
        assert_eq!(typed[0].1.runs["nominal"].turns, 10.0);
        let err = typed_results::<PdResult>(&[(cell("pd/seed1"), json!({"method": "pd", "nominal": {}}))])
            .unwrap_err()
            .to_string();
        assert!(err.contains("pd__seed1.json"), "{err}");
    }
}
