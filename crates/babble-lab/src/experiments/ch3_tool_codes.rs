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
//!   ([`super::ch3_common`]) of codes and features, all and successful. Rows: among the
//!   successful motions, Ce(0) separates the functions better than the features and than
//!   chance, for the trained and for the untrained tools
//!   ([`super::ch3_common::cluster_claim_by_group`]); and the failed motions blur the clusters:
//!   with the PCA and the centroids of all motions, Ce(0) hits more often on the successful
//!   motions than on the failed ones (Fisher); and, per representation, the components that
//!   Table 3.3 gives the tool function carry it, `Ce(0)`'s PC3 and PC4 and the features' PC8 and
//!   PC9, on every motion ([`super::ch3_common::table_3_3_row`]). Of the features (Figure
//!   3.9-(b)): their PC8-PC9 separate the functions beyond chance over every motion, failed ones
//!   included (label permutation); and their PC8 + PC9 contribution ratio is below `Ce(0)`'s
//!   PC3 + PC4 (a bootstrap over motions refitting both PCAs).
//! * `fig3.11`: the centre of gravity of each tool's `Ce(0)` (mean over the same motions), a
//!   PCA of the seven centres, plotted PC3-PC4 with the tools named. The thesis reads T at
//!   large PC3 / small PC4, I opposite, and C (a small protrusion) on I's side; the claim
//!   checks the sign-free part: C lies nearer to I than to T in PC3-PC4.

use super::ch3_common::ToolExperiment;
use std::path::Path;

use babble_table::protocol::Finish;
use babble_table::{Motion, ToolKind};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::output::{write_csv_text, write_json};
use crate::reproduce::{
    Cell, Claim, Context, Evidence, QUALITATIVE_ALPHA, Reduced, to_result, typed_results,
};
use crate::stats::{bootstrap_items, compare_rates, label_permutation_test};
use crate::toolbody::{Pipeline, TargetImage};

use super::ch3_common::{
    FeaturesBar, Scatter, cell_tool, chance, chance_evidence, cluster_claim_by_group, component,
    contribution_ratios, nearest_centroid_accuracy, nearest_centroid_hits, pca_scores, pick, project,
    relative, scatter, score_columns, smallest_class, table_3_3, table_3_3_row,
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
    let size = if quick { "quick" } else { "full" };
    let ce_pcs = score_columns(&pts.iter().map(|p| p.ce0.clone()).collect::<Vec<_>>())?;
    let feature_pcs = score_columns(&pts.iter().map(|p| p.features.clone()).collect::<Vec<_>>())?;
    let claims = vec![
        function_row(&pts, (&zc, &zf), &labels, (ca, fa), size),
        blur_row(&zc, &labels, &success, ca, size),
        table_3_3_row(("Ce(0)", "tool function"), &ce_pcs, &labels, &table_3_3::CE0_TOOL_FUNCTION, size),
        table_3_3_row(
            ("the image features", "tool function"),
            &feature_pcs,
            &labels,
            &table_3_3::FEATURES_TOOL_FUNCTION,
            size,
        ),
        features_all_row(&zf, &labels, size),
        contribution_row(&pts, (rc, rf), size),
    ];
    Ok(Reduced { claims, figures: figures.iter().map(|f| relative(dir, f)).collect(), ..Reduced::default() })
}

fn pct(x: f64) -> String {
    format!("{:.0} %", 100.0 * x)
}

/// Figure 3.9-(a)-right against (b)-right (audit W4): [`cluster_claim_by_group`] on the
/// successful motions of `pts`, projected (`zc`, `zf`) with every motion; `all` are the
/// accuracies over every motion, for "ours".
fn function_row(
    pts: &[FunctionPoint],
    (zc, zf): (&[[f64; 2]], &[[f64; 2]]),
    labels: &[usize],
    all: (f64, f64),
    size: &str,
) -> Claim {
    let success: Vec<bool> = pts.iter().map(|p| p.target_success).collect();
    let trained: Vec<bool> = pts.iter().map(|p| is_trained(p.tool)).collect();
    let show = |keep: &[bool]| {
        let l = pick(labels, keep);
        format!(
            "Ce(0) {}, features {}, chance {} ({} motions)",
            pct(nearest_centroid_accuracy(&pick(zc, keep), &l)),
            pct(nearest_centroid_accuracy(&pick(zf, keep), &l)),
            pct(chance(&l)),
            l.len()
        )
    };
    let of_group =
        |t: bool| -> Vec<bool> { trained.iter().zip(&success).map(|(&x, &s)| x == t && s).collect() };
    cluster_claim_by_group(
        (
            "Ce(0) separates pulling from swinging among the successful motions, better than the image \
             features, untrained tools too"
                .into(),
            "qualitative (Fig. 3.9: clustered once failed motions are removed, untrained tools included; DNN \
             features weaker)"
                .into(),
            format!(
                "nearest-centroid accuracy on the successful motions, trained: {}; untrained: {}; pooled: {}; \
                 all {} motions: Ce(0) {}, features {} [{size}]",
                show(&of_group(true)),
                show(&of_group(false)),
                show(&success),
                pts.len(),
                pct(all.0),
                pct(all.1)
            ),
        ),
        &pick(zc, &success),
        &pick(zf, &success),
        &pick(labels, &success),
        &pick(&trained, &success),
        FeaturesBar::BothGroups,
    )
}

/// Figure 3.9-(a)-left against -right (audit M12) by [`failure_blur_evidence`]; `all` is the
/// accuracy over every motion, for "ours".
fn blur_row(zc: &[[f64; 2]], labels: &[usize], success: &[bool], all: f64, size: &str) -> Claim {
    let hits = nearest_centroid_hits(zc, labels);
    let failed: Vec<bool> = success.iter().map(|s| !s).collect();
    let rate = |keep: &[bool]| {
        let h = pick(&hits, keep);
        (h.iter().filter(|&&x| x).count() as f64 / h.len().max(1) as f64, h.len())
    };
    let ((rs, ns), (rf, nf)) = (rate(success), rate(&failed));
    Claim::scored(
        "failed motions blur Ce(0)'s tool-function clusters".into(),
        "Fig. 3.9a: not clustered with the failed motions, clustered once they are removed (§3.4.4)".into(),
        format!(
            "Ce(0) PC3-PC4 nearest-centroid hits (PCA and centroids of all motions): successful {} of {ns}, \
             failed {} of {nf}, all {} [{size}]",
            pct(rs),
            pct(rf),
            pct(all)
        ),
        &failure_blur_evidence(zc, labels, success),
        "Ce(0)'s nearest-centroid hit rate (PCA and centroids of all motions) is higher on the successful \
         motions than on the failed ones",
    )
}

/// Figure 3.9-(a)'s contrast (audit M12): with the PCA and the centroids of every motion, the
/// share of successful motions nearest their own function's centroid minus that of the failed
/// ones (positive: the failed motions are the ones off their cluster), Fisher's exact test of
/// success x hit, `n` the fewer of the successful and failed motions (or of a class).
pub(crate) fn failure_blur_evidence(zc: &[[f64; 2]], labels: &[usize], success: &[bool]) -> Evidence {
    let hits = nearest_centroid_hits(zc, labels);
    let failed: Vec<bool> = success.iter().map(|s| !s).collect();
    let r = compare_rates(&pick(&hits, success), &pick(&hits, &failed));
    Evidence::new(
        r.difference,
        0.0,
        "Fisher (successful vs failed hits)",
        r.fisher.p,
        QUALITATIVE_ALPHA,
        r.n.min(smallest_class(labels)),
    )
}

/// Figure 3.9-(b)-left (audit M13): the features' PC8-PC9 points `zf` of every motion, failed
/// ones included, by [`chance_evidence`].
fn features_all_row(zf: &[[f64; 2]], labels: &[usize], size: &str) -> Claim {
    Claim::scored(
        "the image features' PC8-PC9 almost cluster pulling against swinging, failed motions included".into(),
        "Fig. 3.9b-left: the pull and swing clusters are almost formed even with the failed motions; the \
         features represent the motion and ignore the object (§3.4.4)"
            .into(),
        format!(
            "features' PC8-PC9 nearest-centroid accuracy over all {} motions: {} (chance {}) [{size}]",
            labels.len(),
            pct(nearest_centroid_accuracy(zf, labels)),
            pct(chance(labels))
        ),
        &chance_evidence(zf, labels, "label permutation (features vs chance)"),
        "the features' PC8-PC9 nearest-centroid accuracy over every motion, failed ones included, beats chance \
         (label permutation)",
    )
}

/// Resamples of Figure 3.9's contribution bootstrap. Each refits both PCAs: at the full size (448
/// motions, 5 + 15 dimensions) the 2000 took 0.3-0.4 s (release build, both cores busy).
pub(crate) const CONTRIBUTION_RESAMPLES: usize = 2000;
/// Seed of Figure 3.9's contribution bootstrap.
const CONTRIBUTION_SEED: u64 = 39;

/// `Ce(0)`'s PC3 + PC4 contribution ratio minus the features' PC8 + PC9, both PCAs fitted on
/// the motions `idx` (NaN where a PCA cannot be fitted).
fn contribution_gap(ce0: &[Vec<f64>], features: &[Vec<f64>], idx: &[usize]) -> f64 {
    let share = |rows: &[Vec<f64>], pcs: [usize; 2]| {
        let picked: Vec<Vec<f64>> = idx.iter().map(|&i| rows[i].clone()).collect();
        contribution_ratios(&picked)
            .map_or(f64::NAN, |r| pcs.iter().map(|&c| r.get(c).copied().unwrap_or(0.0)).sum())
    };
    share(ce0, CE_PCS) - share(features, FEATURE_PCS)
}

/// Figure 3.9's contribution ratios (audit M13; §3.4.4: "the contribution ratios of the DNN are
/// comparatively smaller than those of the body model module"): the effect is
/// [`contribution_gap`] on every motion (positive: the thesis's direction), with its percentile
/// bootstrap over motions ([`bootstrap_items`]: 95 % interval and p, both PCAs refitted on each
/// resample, fixed seed); `n` the motions. The percentile interval of these eigenvalue shares
/// leans to the thesis's side: on synthetic scenes of 56 and of 448 motions the estimate sat
/// only a third of the way up its interval.
pub(crate) fn contribution_evidence(ce0: &[Vec<f64>], features: &[Vec<f64>]) -> Evidence {
    let n = ce0.len().min(features.len());
    let all: Vec<usize> = (0..n).collect();
    let b = bootstrap_items(
        n,
        |idx| contribution_gap(ce0, features, idx),
        (CONTRIBUTION_RESAMPLES, 0.95, CONTRIBUTION_SEED),
    );
    Evidence::new(
        contribution_gap(ce0, features, &all),
        0.0,
        "bootstrap over motions (PCAs refitted)",
        b.map_or(f64::NAN, |b| b.p),
        QUALITATIVE_ALPHA,
        n,
    )
    .with_ci(b.map(|b| b.interval))
}

/// The row of [`contribution_evidence`]; `(rc, rf)` are the plotted components' ratios of every
/// motion (Ce(0)'s PC3, PC4; the features' PC8, PC9), for "ours".
fn contribution_row(pts: &[FunctionPoint], (rc, rf): ([f64; 2], [f64; 2]), size: &str) -> Claim {
    let ce0: Vec<Vec<f64>> = pts.iter().map(|p| p.ce0.clone()).collect();
    let features: Vec<Vec<f64>> = pts.iter().map(|p| p.features.clone()).collect();
    let pc = |x: f64| format!("{:.1} %", 100.0 * x);
    Claim::scored(
        "the image features' contribution ratios (PC8, PC9) are smaller than Ce(0)'s (PC3, PC4)".into(),
        "Fig. 3.9: the contribution ratios of the DNN are comparatively smaller than those of the body model \
         module (§3.4.4)"
            .into(),
        format!(
            "contribution ratios: Ce(0) PC3 {} + PC4 {} = {}, features PC8 {} + PC9 {} = {} [{size}]",
            pc(rc[0]),
            pc(rc[1]),
            pc(rc[0] + rc[1]),
            pc(rf[0]),
            pc(rf[1]),
            pc(rf[0] + rf[1])
        ),
        &contribution_evidence(&ce0, &features),
        "Ce(0)'s PC3 + PC4 contribution ratio exceeds the features' PC8 + PC9 (percentile bootstrap over \
         motions refitting both PCAs, fixed seed; p is twice the share of resamples on the far side of 0, so \
         p < 0.05 and p < 0.10 are the 95 % and 90 % intervals excluding 0)",
    )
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

/// Figure 3.9 (the trials are shared with Figures 3.7 and 3.12).
pub(crate) const FIG3_9: ToolExperiment = ToolExperiment {
    id: "fig3.9",
    title: "PCA of the inferred Ce(0) by tool function (pull / swing), all and successful motions, against the image features",
    seconds: (30.0, 120.0),
    run,
    reduce: |ctx, results, dir| reduce_fig3_9(results, dir, ctx.settings.quick),
};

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
pub(crate) const FIG3_11: ToolExperiment = ToolExperiment {
    id: "fig3.11",
    title: "PCA of each tool's centre of gravity of the inferred Ce(0)",
    seconds: (30.0, 120.0),
    run,
    reduce: |ctx, results, dir| reduce_fig3_11(results, dir, ctx.settings.quick),
};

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

    fn motion(tool: ToolKind, pull: bool, success: bool) -> FunctionPoint {
        FunctionPoint {
            tool,
            motion: 0,
            pull,
            target_success: success,
            executed_success: success,
            ce0: Vec::new(),
            features: Vec::new(),
        }
    }

    /// Per function (swing at (0, 0), pull at (10, 0)): `own` successful motions at their
    /// function's place, then `failed_own` failed ones there and `failed_other` failed ones at
    /// the other function's place. Points, labels (pull = 1) and success.
    fn functions(
        own: usize,
        failed_own: usize,
        failed_other: usize,
    ) -> (Vec<[f64; 2]>, Vec<usize>, Vec<bool>) {
        let (mut z, mut labels, mut success) = (Vec::new(), Vec::new(), Vec::new());
        for label in [0, 1] {
            let (here, there) = ([10.0 * label as f64, 0.0], [10.0 * (1 - label) as f64, 0.0]);
            for (at, ok, n) in [(here, true, own), (here, false, failed_own), (there, false, failed_other)] {
                z.extend(vec![at; n]);
                labels.extend(vec![label; n]);
                success.extend(vec![ok; n]);
            }
        }
        (z, labels, success)
    }

    #[test]
    fn failed_motions_blur_ce0s_tool_function_clusters() {
        // 20 of 20 successful motions hit, 0 of 6 failed ones (each 3 at the other function's
        // place, which leaves the centroids nearer their own): Fisher p = 4.3e-6.
        let (z, l, s) = functions(10, 0, 3);
        let e = failure_blur_evidence(&z, &l, &s);
        assert_eq!((e.effect, e.n), (1.0, 6));
        assert_eq!(verdict(&e), Verdict::Reproduced, "{e:?}");
        // 12 of 12 against 8 of 12 failed hits: Fisher p = 0.093 (by hand, math.comb), partly.
        let (z, l, s) = functions(6, 4, 2);
        let e = failure_blur_evidence(&z, &l, &s);
        assert!((e.p - 0.0932).abs() < 1e-3, "{e:?}");
        assert_eq!(verdict(&e), Verdict::Partly);
        // The failed motions sit in their clusters as well: nothing blurred.
        let (z, l, s) = functions(10, 3, 0);
        assert_eq!(verdict(&failure_blur_evidence(&z, &l, &s)), Verdict::NotReproduced);
        // One failed motion: inconclusive.
        let (mut z, mut l, mut s) = functions(10, 0, 0);
        z.push([10.0, 0.0]);
        l.push(0);
        s.push(false);
        assert_eq!(verdict(&failure_blur_evidence(&z, &l, &s)), Verdict::Inconclusive);
    }

    /// Motions of one tool: their Ce(0) points, labels (pull = 1) and whether they succeeded.
    type Motions = (ToolKind, Vec<[f64; 2]>, Vec<usize>, bool);

    /// Motions of `tool` with labels `l` (pull = 1), successful or not.
    fn of_tool(tool: ToolKind, l: &[usize], success: bool) -> Vec<FunctionPoint> {
        l.iter().map(|&x| motion(tool, x == 1, success)).collect()
    }

    #[test]
    fn ce0_separates_pulling_from_swinging_among_successful_motions_for_trained_and_untrained_tools() {
        use super::super::ch3_common::cluster_claim;
        use super::super::ch3_common::fixtures::{nothing, two_clusters};
        let row = |groups: [Motions; 3]| {
            let pts: Vec<FunctionPoint> = groups.iter().flat_map(|(t, _, l, s)| of_tool(*t, l, *s)).collect();
            let zc: Vec<[f64; 2]> = groups.iter().flat_map(|g| g.1.clone()).collect();
            let labels: Vec<usize> = groups.iter().flat_map(|g| g.2.clone()).collect();
            let zf = nothing(zc.len());
            (function_row(&pts, (&zc, &zf), &labels, (0.0, 0.0), "quick"), pts, zc, zf, labels)
        };
        // Trained I and untrained L each cluster against features that carry nothing; L's
        // failed motions, at the wrong place, are left out.
        let (ci, li) = two_clusters(8, 0);
        let (cl, ll) = two_clusters(8, 0);
        let (r, ..) = row([
            (ToolKind::I, ci.clone(), li.clone(), true),
            (ToolKind::L, cl, ll.clone(), true),
            (ToolKind::L, vec![[0.0, 0.0]; 4], vec![1; 4], false),
        ]);
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        assert!(
            r.ours.contains("untrained: Ce(0) 100 %, features 50 %, chance 50 % (16 motions)"),
            "{}",
            r.ours
        );
        // 5 swings and 5 pulls of I: McNemar 5 : 0, p = 2 / 2^5 = 0.0625, partly.
        let (ci, li) = two_clusters(5, 0);
        let (cl, ll) = two_clusters(8, 0);
        let (r, ..) = row([
            (ToolKind::I, ci, li, true),
            (ToolKind::L, cl, ll, true),
            (ToolKind::L, Vec::new(), Vec::new(), false),
        ]);
        assert_eq!(r.verdict, Verdict::Partly, "{}", r.test);
        // The untrained tools' successful codes carry nothing: the pooled rule still said
        // reproduced (the trained points carry it), the split one does not.
        let (ci, li) = two_clusters(12, 0);
        let ll = [vec![0; 4], vec![1; 4]].concat();
        let (r, pts, zc, zf, labels) = row([
            (ToolKind::I, ci, li, true),
            (ToolKind::L, nothing(8), ll, true),
            (ToolKind::L, Vec::new(), Vec::new(), false),
        ]);
        assert!(pts.iter().all(|p| p.target_success));
        assert_eq!(cluster_claim(Default::default(), &zc, &zf, &labels).verdict, Verdict::Reproduced);
        assert_eq!(r.verdict, Verdict::NotReproduced, "{}", r.test);
        // Untrained tools with successful swings only: inconclusive.
        let (ci, li) = two_clusters(8, 0);
        let (r, ..) = row([
            (ToolKind::I, ci, li, true),
            (ToolKind::L, nothing(6), vec![0; 6], true),
            (ToolKind::L, vec![[10.0, 0.0]; 6], vec![1; 6], false),
        ]);
        assert_eq!(r.verdict, Verdict::Inconclusive, "{}", r.test);
    }

    /// `dims` component columns of 16 motions (8 swings, 8 pulls): the pull in `carrying`, none
    /// elsewhere (a fixed pattern of motion index only).
    fn components(dims: usize, carrying: &[usize]) -> (Vec<Vec<f64>>, Vec<usize>) {
        let labels: Vec<usize> = (0..16).map(|k| k / 8).collect();
        let noise = |k: usize, c: usize| ((k * 7 + c * 3) % 5) as f64 - 2.0;
        let pcs = (0..dims)
            .map(|c| {
                let pull = if carrying.contains(&c) { 5.0 } else { 0.0 };
                labels.iter().enumerate().map(|(k, &l)| pull * l as f64 + noise(k, c)).collect()
            })
            .collect();
        (pcs, labels)
    }

    #[test]
    fn ce0s_pc3_and_pc4_and_the_features_pc8_and_pc9_carry_the_tool_function() {
        use super::super::ch3_common::table_3_3::{CE0_TOOL_FUNCTION, FEATURES_TOOL_FUNCTION};
        let row = |what: &str, (pcs, labels): (Vec<Vec<f64>>, Vec<usize>), assigned: &[usize]| {
            table_3_3_row((what, "tool function"), &pcs, &labels, assigned, "quick")
        };
        let r = row("Ce(0)", components(5, &[2, 3]), &CE0_TOOL_FUNCTION);
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        assert_eq!(r.claim, "Table 3.3: PC3 and PC4 of Ce(0) carry the tool function");
        // The function in PC1 and PC2 instead: not reproduced.
        let r = row("Ce(0)", components(5, &[0, 1]), &CE0_TOOL_FUNCTION);
        assert_eq!(r.verdict, Verdict::NotReproduced, "{}", r.test);
        let r = row("the image features", components(15, &[7, 8]), &FEATURES_TOOL_FUNCTION);
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        // PC8 carries it, but so do PC1 and PC2, which the table does not name, and PC9 carries
        // nothing: not reproduced.
        let r = row("the image features", components(15, &[0, 1, 7]), &FEATURES_TOOL_FUNCTION);
        assert_eq!(r.verdict, Verdict::NotReproduced, "{}", r.test);
    }

    #[test]
    fn the_features_almost_cluster_pulling_against_swinging_with_the_failed_motions() {
        use super::super::ch3_common::fixtures::{nothing, two_clusters};
        let (z, l) = two_clusters(8, 0);
        let r = features_all_row(&z, &l, "quick");
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        assert!(r.ours.contains("all 16 motions: 100 % (chance 50 %)"), "{}", r.ours);
        // Six swings and six pulls on a line, 10 of 12 hits: 66 of the 924 relabellings do as
        // well (exact p = 0.071, by enumeration with itertools): partly.
        let x = [0.0, 1.0, 0.0, 4.0, 5.0, 2.0, 5.0, 7.0, 5.0, 7.0, 8.0, 4.0];
        let z: Vec<[f64; 2]> = x.iter().map(|&v| [v, 0.0]).collect();
        let l = [vec![0; 6], vec![1; 6]].concat();
        let e = chance_evidence(&z, &l, "label permutation");
        assert!((e.p - 0.0714).abs() < 0.02, "{e:?}");
        assert_eq!(features_all_row(&z, &l, "quick").verdict, Verdict::Partly);
        // Features that carry nothing: not reproduced.
        let r = features_all_row(&nothing(16), &[vec![0; 8], vec![1; 8]].concat(), "quick");
        assert_eq!(r.verdict, Verdict::NotReproduced, "{}", r.test);
        // One pull: inconclusive.
        let (z, _) = two_clusters(8, 0);
        let r = features_all_row(&z[..9], &[vec![0; 8], vec![1]].concat(), "quick");
        assert_eq!(r.verdict, Verdict::Inconclusive, "{}", r.test);
    }

    /// `n` rows of independent normal values with standard deviations `sd` (seeded).
    fn normal_rows(n: usize, sd: &[f64], seed: u64) -> Vec<Vec<f64>> {
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                sd.iter()
                    .map(|s| {
                        let x: f64 = StandardNormal.sample(&mut rng);
                        s * x
                    })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn the_features_contribution_ratios_are_smaller_than_ce0s() {
        // 56 motions (the quick size); features with 15 equal variances (PC8 + PC9 about 2/15),
        // Ce(0) with standard deviations 2, 1.5, a, a, 0.3: PC3 + PC4 = 2a² / (6.34 + 2a²), equal
        // to 2/15 at a = 0.70. The p values are babble's bootstrap (2000 resamples, seed 39).
        let features = normal_rows(56, &[1.0; 15], 4);
        let e = |a: f64| contribution_evidence(&normal_rows(56, &[2.0, 1.5, a, a, 0.3], 3), &features);
        let r = e(0.92);
        assert!(r.effect > 0.05 && r.p < 0.01 && r.ci.is_some_and(|c| c.low > 0.0), "{r:?}");
        assert_eq!(verdict(&r), Verdict::Reproduced);
        let r = e(0.84);
        assert!((0.05..0.10).contains(&r.p) && r.ci.is_some_and(|c| c.low < 0.0), "{r:?}");
        assert_eq!(verdict(&r), Verdict::Partly, "the 90 % interval excludes 0, the 95 % does not");
        let r = e(0.70);
        assert!(r.effect < 0.0, "{r:?}");
        assert_eq!(verdict(&r), Verdict::NotReproduced);
        let r = contribution_evidence(&normal_rows(1, &[1.0; 5], 3), &normal_rows(1, &[1.0; 15], 4));
        assert_eq!(verdict(&r), Verdict::Inconclusive, "one motion: {r:?}");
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
