//! Figure 3.12 (§3.4.5): success of moving the object to the target with motions generated from
//! the initial state and a target image only, for trained (I, T) and untrained (L, reverse L,
//! J, "|-", C) tools.
//!
//! For each tool and each tested grasping motion of the protocol (64 per tool, Figure 3.4), the
//! target image is the motion's recorded camera image at `st = 30` and the target position is
//! where the object ended in that recording. Eq. 3.4 infers `Cs(0)`, `Ce(0)` of the modulated
//! network (§3.2.3), the generated joint angles and grasp signal are executed in the tabletop
//! world, and a motion succeeds within `n d` when `‖p_final − p_target‖ ≤ n d`, `d = 0.08` m
//! (the object's diameter), `n = 1..5`. The inferred codes and their executions are the cached
//! [`Pipeline::trials`] of the test pairs, shared with Figures 3.7-3.9 and 3.11; the reduction
//! also writes `episodes/<tool>-<motion>.gif` (initial image | target image | executed episode)
//! for the first [`GIFS_PER_TOOL`] tested motions of each tool.
//!
//! Baselines: (a) chance, the same execution from a training code drawn at random (seeded)
//! instead of the inferred one — what the network does when the target image is ignored; (b)
//! "stay", the object left where it starts (many protocol motions never reach the object, so
//! their target is the start and a motion that misses it "succeeds"). "Toward the target" counts,
//! among motions whose target lies more than `MOVED` from the start, those that end closer to it
//! than the object started.

use super::ch3_common::ToolExperiment;
use std::path::{Path, PathBuf};

use babble_nn::mtrnn::{MtrnnModel, MtrnnParams};
use babble_table::{TableModel, ToolKind};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::output::{write_csv_text, write_json};
use crate::plot::{LinePlot, Series, line_plot};
use crate::reproduce::{
    Cell, Claim, Context, Evidence, QUALITATIVE_ALPHA, Reduced, Settings, Verdict, no_difference,
    no_difference_rule, p_text, to_result, typed_results, verdict, weakest,
};
use crate::stats::{compare_rates, mcnemar_exact};
use crate::toolbody::data::feature_dims;
use crate::toolbody::pictures;
use crate::toolbody::{
    Ch3Config, Goal, Modulator, Pipeline, TargetImage, ToolData, TrialRecord, execute, is_trained,
    random_code_motion,
};

/// Object diameter `d` (m), §3.3.2.
pub(crate) const DIAMETER: f64 = 0.08;

/// Targets closer than this to the start (m) do not count for "toward the target".
pub(crate) const MOVED: f64 = 0.02;

/// The pipeline config of a run.
pub fn config(settings: &Settings) -> Ch3Config {
    if settings.quick { Ch3Config::quick() } else { Ch3Config::full() }
}

/// One tested motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct MotionResult {
    /// Index in the tool's `Motion::all_for`.
    pub motion: usize,
    /// Object start to target (m).
    pub initial_distance: f64,
    /// Final object to target with the inferred code (m).
    pub distance: f64,
    /// Final object to target with a random training code (m).
    pub baseline_distance: f64,
    /// Whether the executed generated motion grasped the tool.
    pub grasped: bool,
    /// Eq. 3.4 error of the inferred code.
    pub loss: f64,
}

/// Runs the Figure 3.12 test of `tool` on the modulated network (the pipeline's artefacts):
/// the grasping test motions' cached [`Pipeline::trials`] and their random-code baselines.
pub(crate) fn test_tool(
    pipeline: &Pipeline<'_>,
    model: &MtrnnModel,
    params: &MtrnnParams,
    tool: ToolKind,
) -> Result<Vec<MotionResult>> {
    let c = &pipeline.config;
    if c.generation.st > c.world.protocol.steps {
        let steps = c.world.protocol.steps;
        return Err(Error::data(
            "fig3.12",
            format!("st = {} beyond the {steps} recorded samples", c.generation.st),
        ));
    }
    let pairs = c.test_pairs();
    let trials = pipeline.trials(tool, &pairs, c.generation.st, TargetImage::Recorded)?;
    let ae = pipeline.autoencoder()?;
    let data = pipeline.tool_data(tool, &pairs)?;
    let features = data.features(&ae)?;
    let table = TableModel::new(c.world.clone())?;
    let grasping = c.test_indices().len();
    (0..grasping)
        .into_par_iter()
        .map(|k| test_motion(c, &table, &data, &features, (model, params), &trials[k], k))
        .collect()
}

fn test_motion(
    c: &Ch3Config,
    table: &TableModel,
    data: &ToolData,
    features: &babble_nn::matrix::Matrix,
    (model, params): (&MtrnnModel, &MtrnnParams),
    trial: &TrialRecord,
    k: usize,
) -> Result<MotionResult> {
    let seq = data.sequence(k, features);
    let st = c.generation.st;
    let goal = Goal::new(seq.row(0).to_vec(), seq.row(st - 1)[feature_dims()].to_vec(), st, data.steps)?;
    let target = trial.target_object;
    let scene = data.scene(k, &c.world);
    let dist = |p: [f64; 2]| (p[0] - target[0]).hypot(p[1] - target[1]);
    let mut rng =
        ChaCha8Rng::seed_from_u64(c.data_seed ^ (data.motion_index[k] as u64 + 1).wrapping_mul(0x9E37_79B9));
    let row = rng.random_range(0..params.n_sequences());
    let base = execute(table, scene, &random_code_motion(model, params, &goal, row)?.outputs)?;
    let last = |r: &babble_table::Recording| r.object_pose.last().map_or([f64::NAN; 2], |p| [p[0], p[1]]);
    Ok(MotionResult {
        motion: trial.motion,
        initial_distance: dist(trial.initial_object),
        distance: dist(trial.final_object),
        baseline_distance: dist(last(&base)),
        grasped: trial.grasped_at.is_some(),
        loss: trial.loss,
    })
}

/// Fraction of `distances` within `n d`.
pub fn within(distances: &[f64], n: f64) -> f64 {
    if distances.is_empty() {
        return f64::NAN;
    }
    distances.iter().filter(|&&x| x <= n * DIAMETER).count() as f64 / distances.len() as f64
}

/// Figure 3.12 (quick: measured about 50 s on 2 shared cores; full, beside the shared
/// pipeline: its trials, 448 inferences and episodes, measured about 60 s with 2 jobs, idle).
pub(crate) const FIG3_12: ToolExperiment = ToolExperiment {
    id: "fig3.12",
    title: "object moved to a target shown as an image, trained and untrained tools (eq. 3.4)",
    seconds: (60.0, 120.0),
    run,
    reduce,
};

/// One tool's test motions (a [`FIG3_12`] cell).
fn run(ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
    let tool = super::ch3_common::cell_tool(cell)?;
    let pipeline = Pipeline::new(config(ctx.settings), ctx.cache, ctx.progress);
    let ae = pipeline.autoencoder()?;
    let teaching = pipeline.teaching(&ae)?;
    let net = pipeline.modulated(&teaching, Modulator::Ce, 0)?;
    let motions = test_tool(&pipeline, &net.model, &net.params, tool)?;
    to_result(cell, &CellResult { tool, motions })
}

/// Summary, CSV, plot, GIFs and claims of the [`FIG3_12`] cells.
fn reduce(ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
    let per_tool = parse_results(results)?;
    let summary = summarise(&per_tool, &config(ctx.settings));
    write_json(&dir.join("summary.json"), &summary)?;
    write_motions_csv(&dir.join("motions.csv"), &per_tool)?;
    let png = plot(dir, &per_tool)?;
    write_gifs(ctx, &dir.join("episodes"), &per_tool)?;
    let (claims, goals) = claims(&per_tool, ctx.settings.quick);
    Ok(Reduced { claims, goals, figures: vec![relative(dir, &png)] })
}

/// Episode GIFs written per tool by `fig3.12` (the first tested motions).
pub(crate) const GIFS_PER_TOOL: usize = 2;

/// `episodes/<tool>-<motion>.gif` for the first [`GIFS_PER_TOOL`] tested motions of each tool:
/// the initial image, the target image and the executed generated motion
/// ([`crate::toolbody::pictures::episode_gif`]).
fn write_gifs(ctx: &Context<'_>, dir: &Path, per_tool: &[(ToolKind, Vec<MotionResult>)]) -> Result<()> {
    let c = config(ctx.settings);
    let pipeline = Pipeline::new(c.clone(), ctx.cache, ctx.progress);
    let table = TableModel::new(c.world.clone())?;
    let pairs = c.test_pairs();
    for (tool, _) in per_tool {
        let trials = pipeline.trials(*tool, &pairs, c.generation.st, TargetImage::Recorded)?;
        let data = pipeline.tool_data(*tool, &pairs)?;
        let ks: Vec<usize> = (0..GIFS_PER_TOOL.min(c.test_indices().len())).collect();
        pictures::write_episode_gifs(
            dir,
            &table,
            &data,
            &trials,
            &ks,
            (c.generation.st, TargetImage::Recorded),
        )?;
    }
    Ok(())
}

/// A cell's result (`cells/tool__<tool>.json`), read back typed by `reduce`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct CellResult {
    /// The cell's tool.
    pub tool: ToolKind,
    /// Its tested motions.
    pub motions: Vec<MotionResult>,
}

fn parse_results(results: &[(Cell, Value)]) -> Result<Vec<(ToolKind, Vec<MotionResult>)>> {
    Ok(typed_results::<CellResult>(results)?.into_iter().map(|(_, r)| (r.tool, r.motions)).collect())
}

fn field(ms: &[MotionResult], f: fn(&MotionResult) -> f64) -> Vec<f64> {
    ms.iter().map(f).collect()
}

fn pooled(
    per_tool: &[(ToolKind, Vec<MotionResult>)],
    trained: bool,
    f: fn(&MotionResult) -> f64,
) -> Vec<f64> {
    per_tool.iter().filter(|(t, _)| is_trained(*t) == trained).flat_map(|(_, m)| field(m, f)).collect()
}

/// `summary.json`: per tool `within_1d`..`within_5d` (and the baseline's), the pooled means.
pub(crate) fn summarise(per_tool: &[(ToolKind, Vec<MotionResult>)], config: &Ch3Config) -> Value {
    let mut tools = serde_json::Map::new();
    for (t, ms) in per_tool {
        let (d, b) = (field(ms, |m| m.distance), field(ms, |m| m.baseline_distance));
        let mut o = json!({"trained": is_trained(*t), "motions": ms.len()});
        for n in 1..=5 {
            o[format!("within_{n}d")] = json!(within(&d, n as f64));
            o[format!("baseline_within_{n}d")] = json!(within(&b, n as f64));
        }
        o["stay_within_2d"] = json!(within(&field(ms, |m| m.initial_distance), 2.0));
        o["toward_target"] = json!(toward(ms, |m| m.distance));
        o["baseline_toward_target"] = json!(toward(ms, |m| m.baseline_distance));
        o["grasped"] = json!(ms.iter().filter(|m| m.grasped).count() as f64 / ms.len().max(1) as f64);
        tools.insert(t.name().to_string(), o);
    }
    let all_d: Vec<f64> = per_tool.iter().flat_map(|(_, m)| field(m, |x| x.distance)).collect();
    let all_b: Vec<f64> = per_tool.iter().flat_map(|(_, m)| field(m, |x| x.baseline_distance)).collect();
    let all_s: Vec<f64> = per_tool.iter().flat_map(|(_, m)| field(m, |x| x.initial_distance)).collect();
    let all: Vec<MotionResult> = per_tool.iter().flat_map(|(_, m)| m.iter().copied()).collect();
    json!({
        "stay_within_1d": within(&all_s, 1.0),
        "stay_within_2d": within(&all_s, 2.0),
        "toward_target": toward(&all, |m| m.distance),
        "baseline_toward_target": toward(&all, |m| m.baseline_distance),
        "moved_targets": all.iter().filter(|m| m.initial_distance > MOVED).count(),
        "tools": tools,
        "trained_within_1d": within(&pooled(per_tool, true, |m| m.distance), 1.0),
        "untrained_within_1d": within(&pooled(per_tool, false, |m| m.distance), 1.0),
        "trained_within_2d": within(&pooled(per_tool, true, |m| m.distance), 2.0),
        "untrained_within_2d": within(&pooled(per_tool, false, |m| m.distance), 2.0),
        "all_within_1d": within(&all_d, 1.0),
        "all_within_2d": within(&all_d, 2.0),
        "baseline_within_1d": within(&all_b, 1.0),
        "baseline_within_2d": within(&all_b, 2.0),
        "test_motions_per_tool": config.test_motions,
        "config": config,
    })
}

/// Among motions whose target moved more than [`MOVED`], the fraction for which `distance`
/// ends below the starting distance.
pub(crate) fn toward(ms: &[MotionResult], distance: fn(&MotionResult) -> f64) -> f64 {
    let moved: Vec<&MotionResult> = ms.iter().filter(|m| m.initial_distance > MOVED).collect();
    if moved.is_empty() {
        return f64::NAN;
    }
    moved.iter().filter(|m| distance(m) < m.initial_distance).count() as f64 / moved.len() as f64
}

/// Generated hits against a baseline's on the same motions: the rate difference and the exact
/// McNemar test of the discordant pairs.
fn paired(
    ms: &[&MotionResult],
    hit: impl Fn(&MotionResult) -> bool,
    base: impl Fn(&MotionResult) -> bool,
    test: &str,
) -> Evidence {
    let count = |f: &dyn Fn(&MotionResult) -> bool| ms.iter().filter(|m| f(m)).count();
    let (b, c) = (count(&|m| hit(m) && !base(m)), count(&|m| !hit(m) && base(m)));
    let n = ms.len().max(1) as f64;
    let effect = (count(&hit) as f64 - count(&base) as f64) / n;
    Evidence::new(effect, 0.0, test, mcnemar_exact(b as u64, c as u64), QUALITATIVE_ALPHA, ms.len())
}

/// "More than half": the rate of `hit` minus 1/2 and the exact two-sided binomial test against 1/2.
fn above_half(ms: &[&MotionResult], hit: impl Fn(&MotionResult) -> bool, test: &str) -> Evidence {
    let k = ms.iter().filter(|m| hit(m)).count();
    let rate = k as f64 / ms.len().max(1) as f64;
    Evidence::new(
        rate - 0.5,
        0.0,
        test,
        mcnemar_exact(k as u64, (ms.len() - k) as u64),
        QUALITATIVE_ALPHA,
        ms.len(),
    )
}

/// A row whose verdict is the weakest of `parts` (the first sets the rule text).
fn weakest_row(texts: (String, String, String), parts: &[Evidence], condition: &str) -> Claim {
    let mut c = Claim::scored(texts.0, texts.1, texts.2, &parts[0], condition);
    c.verdict = weakest(parts.iter().map(verdict));
    c.test = parts.iter().map(Evidence::summary).collect::<Vec<_>>().join("; ");
    c
}

/// The Figure 3.12 claims, and babble's own check beside them (the report's "babble's goals":
/// the inferred motion beats a random code at moving the object toward the target, which the
/// thesis implies but does not claim). Every rate has its baselines beside it, on the same
/// motions: a random training code, the object left in place, and the targets at least 2d from
/// the start.
fn claims(per_tool: &[(ToolKind, Vec<MotionResult>)], quick: bool) -> (Vec<Claim>, Vec<Claim>) {
    let size = if quick { "quick" } else { "full" };
    let all: Vec<&MotionResult> = per_tool.iter().flat_map(|(_, m)| m.iter()).collect();
    let of = |trained: bool| -> Vec<&MotionResult> {
        per_tool.iter().filter(|(t, _)| is_trained(*t) == trained).flat_map(|(_, m)| m.iter()).collect()
    };
    let (trained, untrained) = (of(true), of(false));
    let far: Vec<&MotionResult> =
        all.iter().copied().filter(|m| m.initial_distance >= 2.0 * DIAMETER).collect();
    let within_n = |n: f64| move |m: &MotionResult| m.distance <= n * DIAMETER;
    let base_n = |n: f64| move |m: &MotionResult| m.baseline_distance <= n * DIAMETER;
    let stay_n = |n: f64| move |m: &MotionResult| m.initial_distance <= n * DIAMETER;
    let rate = |ms: &[&MotionResult], f: &dyn Fn(&MotionResult) -> bool| {
        ms.iter().filter(|m| f(m)).count() as f64 / ms.len().max(1) as f64
    };
    let pct = |x: f64| format!("{:.0} %", 100.0 * x);
    let w1 = rate(&all, &within_n(1.0));
    let parts_d = [
        paired(&all, within_n(1.0), base_n(1.0), "McNemar vs random code"),
        paired(&all, within_n(1.0), stay_n(1.0), "McNemar vs object left in place"),
    ];
    let mut within_d = weakest_row(
        (
            "generated motions bring the object within d of the target".into(),
            "about 20-35 % within d (Fig. 3.12)".into(),
            format!(
                "{} within d (random code: {}, object left in place: {}) [{size}]",
                pct(w1),
                pct(rate(&all, &base_n(1.0))),
                pct(rate(&all, &stay_n(1.0)))
            ),
        ),
        &parts_d,
        "the rate beats the random code and the object left in place (McNemar each), and lies in 20-35 % \
         (else at most partly)",
    );
    if within_d.verdict == Verdict::Reproduced && !(0.2..=0.35).contains(&w1) {
        within_d.verdict = Verdict::Partly;
    }
    let parts_2d = [
        above_half(&trained, within_n(2.0), "binomial vs 50 % (trained)"),
        above_half(&untrained, within_n(2.0), "binomial vs 50 % (untrained)"),
        paired(&all, within_n(2.0), base_n(2.0), "McNemar vs random code"),
        paired(&all, within_n(2.0), stay_n(2.0), "McNemar vs object left in place"),
        paired(&far, within_n(2.0), base_n(2.0), "McNemar vs random code, targets >= 2d away"),
    ];
    let within_2d = weakest_row(
        (
            "more than half within 2d, untrained tools too".into(),
            "> 50 % within 2d for trained and untrained tools (Fig. 3.12)".into(),
            format!(
                "trained {}, untrained {}, random code {}, object left in place {}; targets >= 2d away ({}): {} vs random code {} [{size}]",
                pct(rate(&trained, &within_n(2.0))),
                pct(rate(&untrained, &within_n(2.0))),
                pct(rate(&all, &base_n(2.0))),
                pct(rate(&all, &stay_n(2.0))),
                far.len(),
                pct(rate(&far, &within_n(2.0))),
                pct(rate(&far, &base_n(2.0)))
            ),
        ),
        &parts_2d,
        "trained and untrained each above 50 % (binomial) and the rate above the random code, the object \
         left in place and, on targets >= 2d away, the random code (McNemar), the weakest deciding",
    );
    let (tr, un) = (rate(&trained, &within_n(2.0)), rate(&untrained, &within_n(2.0)));
    let hits = |ms: &[&MotionResult]| ms.iter().map(|m| within_n(2.0)(m)).collect::<Vec<bool>>();
    let gap_test = compare_rates(&hits(&trained), &hits(&untrained));
    let gap = Claim {
        claim: "no gap between trained and untrained tools".into(),
        thesis: "no difference in success rate (§3.4.5)".into(),
        ours: format!("within 2d: trained {}, untrained {} [{size}]", pct(tr), pct(un)),
        verdict: no_difference(&gap_test),
        rule: no_difference_rule("trained", "untrained"),
        test: format!("Fisher p = {}; n = {} per group", p_text(gap_test.fisher.p), gap_test.n),
        cells: None,
    };
    let moved: Vec<&MotionResult> = all.iter().copied().filter(|m| m.initial_distance > MOVED).collect();
    let approach = |m: &MotionResult| m.distance < m.initial_distance;
    let base_approach = |m: &MotionResult| m.baseline_distance < m.initial_distance;
    let e = paired(&moved, approach, base_approach, "McNemar vs random code");
    let toward_rate = |f: fn(&MotionResult) -> f64| toward(&all.iter().map(|m| **m).collect::<Vec<_>>(), f);
    let toward = Claim::scored(
        "the inferred motion, not any motion, moves the object toward the target".into(),
        "implied by Fig. 3.12 (motion generated from the target image)".into(),
        format!(
            "{} of {} moved targets approached, random code {} [{size}]",
            pct(toward_rate(|m| m.distance)),
            moved.len(),
            pct(toward_rate(|m| m.baseline_distance))
        ),
        &e,
        "the inferred motions approach moved targets more often than random codes",
    );
    (vec![within_d, within_2d, gap], vec![toward])
}

fn write_motions_csv(path: &Path, per_tool: &[(ToolKind, Vec<MotionResult>)]) -> Result<()> {
    let rows: Vec<Vec<String>> = per_tool
        .iter()
        .flat_map(|(t, ms)| {
            ms.iter().map(move |m| {
                vec![
                    t.name().to_string(),
                    m.motion.to_string(),
                    m.initial_distance.to_string(),
                    m.distance.to_string(),
                    m.baseline_distance.to_string(),
                    m.grasped.to_string(),
                    m.loss.to_string(),
                ]
            })
        })
        .collect();
    write_csv_text(
        path,
        &[
            "tool",
            "motion",
            "initial_distance_m",
            "distance_m",
            "baseline_distance_m",
            "grasped",
            "eq3_4_loss",
        ],
        &rows,
    )
}

/// Success rate against `n` per tool (Figure 3.12), plus the random-code baseline.
fn plot(dir: &Path, per_tool: &[(ToolKind, Vec<MotionResult>)]) -> Result<PathBuf> {
    let curve = |d: &[f64]| (1..=5).map(|n| (n as f64, 100.0 * within(d, n as f64))).collect();
    let mut series: Vec<Series> = per_tool
        .iter()
        .map(|(t, ms)| Series { label: t.name().to_string(), points: curve(&field(ms, |m| m.distance)) })
        .collect();
    let base: Vec<f64> = per_tool.iter().flat_map(|(_, m)| field(m, |x| x.baseline_distance)).collect();
    series.push(Series { label: "random code (all tools)".into(), points: curve(&base) });
    let p = LinePlot {
        title: "Fig. 3.12: object within n x d of the target (d = 8 cm)".into(),
        x_label: "n (object diameters)".into(),
        y_label: "success rate (%)".into(),
        series,
    };
    let [_, png] = line_plot(&dir.join("fig3_12"), &p)?;
    Ok(png)
}

fn relative(dir: &Path, path: &Path) -> PathBuf {
    let out = dir.parent().unwrap_or(dir);
    path.strip_prefix(out).map_or_else(|_| path.to_path_buf(), Path::to_path_buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_misspelt_cell_field_is_an_error_naming_the_cell_file_and_field() {
        let cell = Cell { id: "tool/l".into(), params: json!({"tool": "L"}) };
        let m = MotionResult {
            motion: 3,
            initial_distance: 0.1,
            distance: 0.05,
            baseline_distance: 0.2,
            grasped: true,
            loss: 0.01,
        };
        let good = to_result(&cell, &CellResult { tool: ToolKind::L, motions: vec![m] }).unwrap();
        assert_eq!(parse_results(&[(cell.clone(), good.clone())]).unwrap(), vec![(ToolKind::L, vec![m])]);
        let mut bad = good;
        bad["motions"][0]["distanse"] = bad["motions"][0]["distance"].take();
        bad["motions"][0].as_object_mut().unwrap().remove("distance");
        let err = parse_results(&[(cell, bad)]).unwrap_err().to_string();
        assert!(err.contains("tool__l.json") && err.contains("distance"), "{err}");
    }
}
