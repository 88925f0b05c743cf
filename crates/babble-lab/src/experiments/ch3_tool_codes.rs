//! Figures 3.9 and 3.11 (§3.4.4): the tool function (pull or swing) in the inferred `Ce(0)`.
//!
//! Both read the cached [`Pipeline::trials`] of the grasping test motions (target image at
//! `st = 30`), the motion set of Figure 3.12.
//!
//! * `fig3.9`: PCA of `Ce(0)` (activations) coloured by the target motion's finish (pull or
//!   swing, Figure 3.4-(d)), plotted PC3-PC4 (Table 3.3); the same for the target image's AE
//!   features, PC8-PC9. Left: every motion; right: only the successful ones, the same
//!   projection with the failed points removed (the thesis "removed" them from the left
//!   figure). A motion succeeded when the tool moved the object: in the target motion's
//!   recording the object travelled `‖p(st) − p(0)‖ ≥ toward_threshold` (0.04 m). The thesis's
//!   failures are motions where "the object is away from the tool"; Figure 3.10's "toward the
//!   robot" would count every swing as failed, leaving one class. Scores: nearest-centroid accuracy
//!   ([`super::ch3_common`]) of codes and features, all and successful.
//! * `fig3.11`: the centre of gravity of each tool's `Ce(0)` (mean over the same motions), a
//!   PCA of the seven centres, plotted PC3-PC4 with the tools named. The thesis reads T at
//!   large PC3 / small PC4, I opposite, and C (a small protrusion) on I's side; the claim
//!   checks the sign-free part: C lies nearer to I than to T in PC3-PC4.

use std::path::Path;

use babble_table::protocol::Finish;
use babble_table::{Motion, ToolKind};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::output::{write_csv_text, write_json};
use crate::reproduce::{
    Cell, Claim, Context, Evidence, Experiment, QUALITATIVE_ALPHA, Reduced, Settings, to_result,
    typed_results,
};
use crate::stats::label_permutation_test;
use crate::toolbody::{Pipeline, TargetImage};

use super::ch3_common::{
    Scatter, cell_tool, chance, cluster_claim, component, nearest_centroid_accuracy, pca_scores, project,
    relative, scatter, tool_cells,
};
use super::fig3_12::config;
use crate::toolbody::is_trained;

/// Plotted components (0-based) of `Ce(0)` and of the features (Table 3.3).
const CE_PCS: [usize; 2] = [2, 3];
const FEATURE_PCS: [usize; 2] = [7, 8];

/// One grasping test motion's code and labels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct FunctionPoint {
    /// The tool.
    pub tool: ToolKind,
    /// Index in the tool's `Motion::all_for`.
    pub motion: usize,
    /// Whether the target motion pulls (else swings).
    pub pull: bool,
    /// Whether the target motion's recording moved the object (module doc).
    pub target_success: bool,
    /// Whether the executed generated motion moved it.
    pub executed_success: bool,
    /// `Ce(0)` activations.
    pub ce0: Vec<f64>,
    /// The target image's scaled features.
    pub features: Vec<f64>,
}

/// The grasping test motions of `tool` with their inferred `Ce(0)` (cached trials).
fn function_points(ctx: &Context<'_>, tool: ToolKind) -> Result<Vec<FunctionPoint>> {
    let c = config(ctx.settings);
    let pipeline = Pipeline::new(c.clone(), ctx.cache, ctx.progress);
    let trials = pipeline.trials(tool, &c.test_pairs(), c.generation.st, TargetImage::Recorded)?;
    let all = Motion::all_for(tool);
    let threshold = c.world.protocol.toward_threshold;
    trials
        .iter()
        .take(c.test_indices().len())
        .map(|t| {
            let m =
                all.get(t.motion).ok_or_else(|| Error::data(tool.name(), format!("motion {}", t.motion)))?;
            Ok(FunctionPoint {
                tool,
                motion: t.motion,
                pull: m.finish == Finish::Pull,
                target_success: moved(t.initial_object, t.target_object) >= threshold,
                executed_success: moved(t.initial_object, t.final_object) >= threshold,
                ce0: t.activations()[5..].to_vec(),
                features: t.target_features.clone(),
            })
        })
        .collect()
}

fn moved(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[0] - a[0]).hypot(b[1] - a[1])
}

/// A cell's result (`cells/tool__<tool>.json`) for Figures 3.9 and 3.11, read back typed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct CellResult {
    /// The cell's tool.
    pub tool: ToolKind,
    /// Its grasping test motions.
    pub points: Vec<FunctionPoint>,
}

fn run(ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
    let tool = cell_tool(cell)?;
    to_result(cell, &CellResult { tool, points: function_points(ctx, tool)? })
}

fn parse(results: &[(Cell, Value)]) -> Result<Vec<FunctionPoint>> {
    let typed: Vec<(&Cell, CellResult)> = typed_results(results)?;
    Ok(typed.into_iter().flat_map(|(_, r)| r.points).collect())
}

/// Scores of one representation: all points and the successful ones.
fn scores(z: &[[f64; 2]], labels: &[usize], success: &[bool]) -> (f64, f64) {
    let (zs, ls): (Vec<[f64; 2]>, Vec<usize>) =
        z.iter().zip(labels).zip(success).filter(|(_, s)| **s).map(|((p, l), _)| (*p, *l)).unzip();
    (
        nearest_centroid_accuracy(z, labels),
        if ls.is_empty() { f64::NAN } else { nearest_centroid_accuracy(&zs, &ls) },
    )
}

fn pick<T: Copy>(v: &[T], keep: &[bool]) -> Vec<T> {
    v.iter().zip(keep).filter(|(_, k)| **k).map(|(x, _)| *x).collect()
}

/// Writes the left (all) and right (successful) scatter plots of one representation.
fn plots(
    dir: &Path,
    stem: &str,
    title: &str,
    z: &[[f64; 2]],
    labels: &[usize],
    pts: &[FunctionPoint],
) -> Result<Vec<std::path::PathBuf>> {
    let success: Vec<bool> = pts.iter().map(|p| p.target_success).collect();
    let trained: Vec<bool> = pts.iter().map(|p| is_trained(p.tool)).collect();
    let mut out = Vec::new();
    for (suffix, keep) in [("all", vec![true; pts.len()]), ("successful", success)] {
        let (zk, lk, tk) = (pick(z, &keep), pick(labels, &keep), pick(&trained, &keep));
        let plot = Scatter {
            title: format!("{title} ({suffix} motions)"),
            points: &zk,
            labels: &lk,
            filled: &tk,
            classes: &["swing", "pull"],
            tags: &[],
        };
        out.push(scatter(&dir.join(format!("{stem}_{suffix}.png")), &plot)?);
    }
    Ok(out)
}

fn reduce_fig3_9(results: &[(Cell, Value)], dir: &Path, quick: bool) -> Result<Reduced> {
    let pts = parse(results)?;
    let labels: Vec<usize> = pts.iter().map(|p| usize::from(p.pull)).collect();
    let success: Vec<bool> = pts.iter().map(|p| p.target_success).collect();
    let (zc, rc) = project(&pts.iter().map(|p| p.ce0.clone()).collect::<Vec<_>>(), CE_PCS)?;
    let (zf, rf) = project(&pts.iter().map(|p| p.features.clone()).collect::<Vec<_>>(), FEATURE_PCS)?;
    let ((ca, cs), (fa, fs)) = (scores(&zc, &labels, &success), scores(&zf, &labels, &success));
    let n_success = success.iter().filter(|&&s| s).count();
    let summary = json!({
        "points": pts.len(),
        "successful_points": n_success,
        "executed_successful_points": pts.iter().filter(|p| p.executed_success).count(),
        "label": "tool function (finish of the target motion: swing 0, pull 1)",
        "success": "the target motion's recording moved the object >= toward_threshold (0.04 m)",
        "ce0_components": [CE_PCS[0] + 1, CE_PCS[1] + 1],
        "ce0_contribution": rc,
        "features_components": [FEATURE_PCS[0] + 1, FEATURE_PCS[1] + 1],
        "features_contribution": rf,
        "ce0_nearest_centroid_accuracy_all": ca,
        "ce0_nearest_centroid_accuracy_successful": cs,
        "features_nearest_centroid_accuracy_all": fa,
        "features_nearest_centroid_accuracy_successful": fs,
        "chance_all": chance(&labels),
        "chance_successful": chance(&pick(&labels, &success)),
    });
    write_json(&dir.join("summary.json"), &summary)?;
    write_points_csv(&dir.join("points.csv"), &pts, &zc, &zf)?;
    let mut figures = plots(dir, "fig3_9a_ce0", "Fig. 3.9a: Ce(0) PC3-PC4", &zc, &labels, &pts)?;
    figures.extend(plots(dir, "fig3_9b_features", "Fig. 3.9b: AE features PC8-PC9", &zf, &labels, &pts)?);
    let pct = |x: f64| format!("{:.0} %", 100.0 * x);
    let claim = cluster_claim(
        (
            "Ce(0) separates pulling from swinging among the successful motions, better than the image features".into(),
            "qualitative (Fig. 3.9: clustered once failed motions are removed; DNN features weaker)".into(),
            format!(
                "nearest-centroid accuracy, successful: Ce(0) {}, features {}, chance {} ({n_success} of {} motions); all: Ce(0) {}, features {} [{}]",
                pct(cs), pct(fs), pct(chance(&pick(&labels, &success))), pts.len(), pct(ca), pct(fa),
                if quick { "quick" } else { "full" }
            ),
        ),
        &pick(&zc, &success),
        &pick(&zf, &success),
        &pick(&labels, &success),
    );
    Ok(Reduced {
        claims: vec![claim],
        figures: figures.iter().map(|f| relative(dir, f)).collect(),
        ..Reduced::default()
    })
}

fn write_points_csv(path: &Path, pts: &[FunctionPoint], zc: &[[f64; 2]], zf: &[[f64; 2]]) -> Result<()> {
    let rows: Vec<Vec<String>> = pts
        .iter()
        .zip(zc.iter().zip(zf))
        .map(|(p, (c, f))| {
            let mut r = vec![
                p.tool.name().to_string(),
                p.motion.to_string(),
                (if p.pull { "pull" } else { "swing" }).into(),
            ];
            r.extend([p.target_success, p.executed_success].map(|b| b.to_string()));
            r.extend([c[0], c[1], f[0], f[1]].map(|x| x.to_string()));
            r
        })
        .collect();
    let header = [
        "tool",
        "motion",
        "function",
        "target_success",
        "executed_success",
        "ce0_pc3",
        "ce0_pc4",
        "features_pc8",
        "features_pc9",
    ];
    write_csv_text(path, &header, &rows)
}

/// Figure 3.9.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Fig3_9;

impl Experiment for Fig3_9 {
    fn id(&self) -> &'static str {
        "fig3.9"
    }
    fn title(&self) -> &'static str {
        "PCA of the inferred Ce(0) by tool function (pull / swing), all and successful motions, against the image features"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        // The trials are shared with fig3.7 / fig3.12; alone it pays for them.
        if settings.quick { 30.0 } else { 120.0 }
    }
    fn shared_seconds(&self, settings: &Settings) -> Vec<(&'static str, f64)> {
        super::ch3_common::pipeline_seconds(settings)
    }
    fn cells(&self, _: &Settings) -> Result<Vec<Cell>> {
        Ok(tool_cells())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        run(ctx, cell)
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        reduce_fig3_9(results, dir, ctx.settings.quick)
    }
}

/// Each tool's centre of gravity of `Ce(0)`, in [`Pipeline::trials`] order of the tools.
fn centres(pts: &[FunctionPoint]) -> Vec<(ToolKind, Vec<f64>)> {
    let mut out: Vec<(ToolKind, Vec<f64>, f64)> = Vec::new();
    for p in pts {
        if !out.iter().any(|(t, _, _)| *t == p.tool) {
            out.push((p.tool, vec![0.0; p.ce0.len()], 0.0));
        }
        if let Some((_, sum, n)) = out.iter_mut().find(|(t, _, _)| *t == p.tool) {
            sum.iter_mut().zip(&p.ce0).for_each(|(s, v)| *s += v);
            *n += 1.0;
        }
    }
    out.into_iter().map(|(t, s, n)| (t, s.iter().map(|v| v / n).collect())).collect()
}

fn reduce_fig3_11(results: &[(Cell, Value)], dir: &Path, quick: bool) -> Result<Reduced> {
    let pts = parse(results)?;
    let centres = centres(&pts);
    let (z, ratios) = pca_scores(&centres.iter().map(|(_, c)| c.clone()).collect::<Vec<_>>())?;
    let plotted: Vec<[f64; 2]> =
        (0..z.rows()).map(|r| [component(&z, r, CE_PCS[0]), component(&z, r, CE_PCS[1])]).collect();
    let mut tools = serde_json::Map::new();
    let mut rows = Vec::new();
    for (r, (t, c)) in centres.iter().enumerate() {
        let pcs: Vec<f64> = (0..z.cols()).map(|k| z[(r, k)]).collect();
        tools.insert(t.name().into(), json!({"trained": is_trained(*t), "ce0_centre": c, "pcs": pcs}));
        rows.push(std::iter::once(t.name().to_string()).chain(pcs.iter().map(|v| v.to_string())).collect());
    }
    let at = |tool: ToolKind| centres.iter().position(|(t, _)| *t == tool).map(|r| plotted[r]);
    let dist = |a: Option<[f64; 2]>, b: Option<[f64; 2]>| match (a, b) {
        (Some(a), Some(b)) => (a[0] - b[0]).hypot(a[1] - b[1]),
        _ => f64::NAN,
    };
    let (ci, ct) = (dist(at(ToolKind::C), at(ToolKind::I)), dist(at(ToolKind::C), at(ToolKind::T)));
    let summary = json!({
        "tools": tools,
        "contribution_ratios": ratios,
        "plotted_components": [CE_PCS[0] + 1, CE_PCS[1] + 1],
        "motions_per_centre": "grasping test motions (Fig. 3.9's left set)",
        "c_to_i_distance": ci,
        "c_to_t_distance": ct,
    });
    write_json(&dir.join("summary.json"), &summary)?;
    let header: Vec<String> =
        std::iter::once("tool".to_string()).chain((1..=z.cols()).map(|k| format!("pc{k}"))).collect();
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    write_csv_text(&dir.join("centres.csv"), &header, &rows)?;
    let tags: Vec<String> = centres.iter().map(|(t, _)| format!(" {}", t.name())).collect();
    let labels: Vec<usize> = centres.iter().map(|(t, _)| usize::from(!is_trained(*t))).collect();
    let filled: Vec<bool> = centres.iter().map(|(t, _)| is_trained(*t)).collect();
    let ratio = |k: usize| 100.0 * ratios.get(k).copied().unwrap_or(0.0);
    let plot = Scatter {
        title: format!("Fig. 3.11: Ce(0) centres, PC3 ({:.0} %) - PC4 ({:.0} %)", ratio(2), ratio(3)),
        points: &plotted,
        labels: &labels,
        filled: &filled,
        classes: &["trained", "untrained"],
        tags: &tags,
    };
    let png = scatter(&dir.join("fig3_11.png"), &plot)?;
    let e = c_side_evidence(&pts);
    let claim = Claim::scored(
        "the C-shaped tool's Ce(0) centre lies on the I-shaped tool's side (tool function)".into(),
        "Fig. 3.11: T at large PC3 / small PC4, I and C opposite".into(),
        format!(
            "PC3-PC4 distance C-I {ci:.3}, C-T {ct:.3} (difference {:.3}) [{}]",
            e.effect,
            if quick { "quick" } else { "full" }
        ),
        &e,
        "C's centre is nearer to I's than to T's in PC3-PC4 of the seven centres, beyond what exchanging \
         the I and T labels of their motions gives (label permutation)",
    );
    Ok(Reduced { claims: vec![claim], figures: vec![relative(dir, &png)], ..Reduced::default() })
}

/// Resamples and seed of Figure 3.11's label-permutation test.
pub(crate) const FIG3_11_RESAMPLES: usize = 2000;
const FIG3_11_SEED: u64 = 311;

/// `d(C, T) - d(C, I)` in PC3-PC4 of the PCA of every tool's `Ce(0)` centre, with the I and T
/// motions tagged by `it_tags` (true = I) instead of their tools (NaN without C, I or T).
fn c_side_statistic(pts: &[FunctionPoint], it_tags: &[bool]) -> f64 {
    let mut tags = it_tags.iter();
    let relabelled: Vec<FunctionPoint> = pts
        .iter()
        .map(|p| match p.tool {
            ToolKind::I | ToolKind::T => {
                let i = tags.next().copied().unwrap_or(true);
                FunctionPoint { tool: if i { ToolKind::I } else { ToolKind::T }, ..p.clone() }
            }
            _ => p.clone(),
        })
        .collect();
    let centres = centres(&relabelled);
    let Ok((z, _)) = pca_scores(&centres.iter().map(|(_, c)| c.clone()).collect::<Vec<_>>()) else {
        return f64::NAN;
    };
    let at = |tool: ToolKind| {
        centres
            .iter()
            .position(|(t, _)| *t == tool)
            .map(|r| [component(&z, r, CE_PCS[0]), component(&z, r, CE_PCS[1])])
    };
    match (at(ToolKind::C), at(ToolKind::I), at(ToolKind::T)) {
        (Some(c), Some(i), Some(t)) => (c[0] - t[0]).hypot(c[1] - t[1]) - (c[0] - i[0]).hypot(c[1] - i[1]),
        _ => f64::NAN,
    }
}

/// Figure 3.11's evidence: the effect is `d(C, T) - d(C, I)` (positive: C on I's side, the
/// thesis's reading), tested one-sided by permuting the tool labels among the I and T motions
/// (the null: I and T are exchangeable as seen from C), `n` the fewest motions of C, I or T.
pub(crate) fn c_side_evidence(pts: &[FunctionPoint]) -> Evidence {
    let it: Vec<bool> = pts
        .iter()
        .filter(|p| matches!(p.tool, ToolKind::I | ToolKind::T))
        .map(|p| p.tool == ToolKind::I)
        .collect();
    let count = |t: ToolKind| pts.iter().filter(|p| p.tool == t).count();
    let n = count(ToolKind::C).min(count(ToolKind::I)).min(count(ToolKind::T));
    let effect = c_side_statistic(pts, &it);
    let p = label_permutation_test(&it, FIG3_11_RESAMPLES, FIG3_11_SEED, |tags| c_side_statistic(pts, tags))
        .map_or(f64::NAN, |t| t.p);
    Evidence::new(effect, 0.0, "label permutation (I vs T motions)", p, QUALITATIVE_ALPHA, n)
}

/// Figure 3.11.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Fig3_11;

impl Experiment for Fig3_11 {
    fn id(&self) -> &'static str {
        "fig3.11"
    }
    fn title(&self) -> &'static str {
        "PCA of each tool's centre of gravity of the inferred Ce(0)"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        if settings.quick { 30.0 } else { 120.0 }
    }
    fn shared_seconds(&self, settings: &Settings) -> Vec<(&'static str, f64)> {
        super::ch3_common::pipeline_seconds(settings)
    }
    fn cells(&self, _: &Settings) -> Result<Vec<Cell>> {
        Ok(tool_cells())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        run(ctx, cell)
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        reduce_fig3_11(results, dir, ctx.settings.quick)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::{Verdict, verdict};

    /// Motions of `tool` with `Ce(0)` uniformly within `spread` of `centre` (seeded by the tool).
    fn around(tool: ToolKind, centre: [f64; 5], n: usize, spread: f64) -> Vec<FunctionPoint> {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(tool as u64);
        (0..n)
            .map(|k| {
                let ce0 = centre.iter().map(|c| c + spread * rng.random_range(-1.0..1.0)).collect();
                FunctionPoint {
                    tool,
                    motion: k,
                    pull: k % 2 == 0,
                    target_success: true,
                    executed_success: true,
                    ce0,
                    features: vec![0.0; 3],
                }
            })
            .collect()
    }

    /// Seven tools: C at `c`, I and T apart in dimensions 2-3, the four others spread far
    /// apart in dimensions 0-1 (so those make PC1-PC2 and the I-T axis falls in PC3-PC4).
    fn scene(c: [f64; 5], n: usize, spread: f64) -> Vec<FunctionPoint> {
        let mut pts = around(ToolKind::I, [0.0, 0.0, 0.8, 0.1, 0.0], n, spread);
        pts.extend(around(ToolKind::T, [0.0, 0.0, 0.1, 0.8, 0.0], n, spread));
        pts.extend(around(ToolKind::C, c, n, spread));
        let others = [[4.0, 0.0], [-4.0, 0.0], [0.0, 3.0], [0.0, -3.0]];
        for (t, o) in
            [ToolKind::L, ToolKind::ReverseL, ToolKind::J, ToolKind::SideBar].into_iter().zip(others)
        {
            pts.extend(around(t, [o[0], o[1], 0.45, 0.45, 0.0], n, spread));
        }
        pts
    }

    #[test]
    fn the_c_on_is_side_rule_gives_each_of_its_four_answers() {
        // C right beside I, tight clusters: reproduced.
        let e = c_side_evidence(&scene([0.0, 0.0, 0.75, 0.12, 0.0], 12, 0.02));
        assert!(e.effect > 0.0 && e.p < 0.05, "{e:?}");
        assert_eq!(verdict(&e), Verdict::Reproduced);
        // C slightly on I's side, with spreads that make I and T nearly exchangeable: not
        // significant at 0.10. The old geometric rule (C nearer I) called this "reproduced".
        let e = c_side_evidence(&scene([0.0, 0.0, 0.47, 0.43, 0.0], 6, 0.9));
        assert!(e.effect > 0.0, "{e:?}");
        assert_eq!(verdict(&e), Verdict::NotReproduced, "{e:?}");
        // C on T's side.
        let e = c_side_evidence(&scene([0.0, 0.0, 0.12, 0.75, 0.0], 12, 0.02));
        assert!(e.effect < 0.0);
        assert_eq!(verdict(&e), Verdict::NotReproduced);
        // One motion of C: inconclusive.
        let e = c_side_evidence(&scene([0.0, 0.0, 0.75, 0.12, 0.0], 1, 0.02));
        assert_eq!(verdict(&e), Verdict::Inconclusive);
    }

    #[test]
    fn a_partly_answer_needs_p_below_010_in_the_right_direction() {
        let e = Evidence { p: 0.07, ..c_side_evidence(&scene([0.0, 0.0, 0.75, 0.12, 0.0], 12, 0.02)) };
        assert_eq!(verdict(&e), Verdict::Partly);
    }

    #[test]
    fn a_missing_points_field_is_an_error_naming_the_cell_file() {
        let cell = Cell { id: "tool/c".into(), params: json!({"tool": "C"}) };
        let err = typed_results::<CellResult>(&[(cell, json!({"tool": "C", "point": []}))])
            .unwrap_err()
            .to_string();
        assert!(err.contains("tool__c.json") && err.contains("points"), "{err}");
    }
}
