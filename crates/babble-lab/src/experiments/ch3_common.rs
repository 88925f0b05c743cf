//! What the chapter-3 PCA figures (3.5, 3.7, 3.8, 3.9, 3.11) share: projection on chosen
//! principal components, the nearest-centroid cluster score, scatter plots and the per-tool
//! cells.
//!
//! Cluster score (labels used only to score): nearest-centroid accuracy in the plotted
//! components, `acc = (1/N) Σ_k [argmin_c ‖z_k − μ_c‖ = label_k]`, with the centroids `μ_c` of
//! all points (resubstitution). Chance is the largest class's share.
//!
//! A cluster claim is scored by [`cluster_claim`]: the code must beat the image features on the
//! same motions (exact McNemar test on the per-motion hits) and chance (a label-permutation
//! test of the code's accuracy, fixed seed: the null is a code unrelated to the labels), each
//! at p < 0.05, the weaker deciding ([`crate::reproduce::verdict`]). Where the thesis claims
//! clusters "for the trained and untrained tools", [`cluster_claim_by_group`] scores the trained
//! tools (I, T) and the untrained ones each by [`cluster_claim`], in the projection of all
//! points, with each group's own centroids, the weaker group deciding; where the thesis finds
//! the features clustered for the trained tools too (Figure 3.5), the trained group must beat
//! chance only ([`FeaturesBar`]).
//!
//! A claim that a principal component carries a label (Table 3.3) is scored by
//! [`table_3_3_row`]: the one-way ANOVA F of the label on each component's scores, the table's
//! component among the two largest and beyond relabelled motions ([`label_evidence`]).
//!
//! A claim that points do *not* cluster (Figure 3.7's image features) is scored by
//! [`no_cluster_verdict`], the shape of Figure 3.12's "no gap" row: not reproduced if the
//! accuracy is significantly above chance (label permutation p < 0.05) *and* more than
//! [`NO_CLUSTER_MARGIN`] above it; reproduced if at most that margin above chance; partly
//! otherwise (far above chance, but not significantly).

use std::path::{Path, PathBuf};

use babble_nn::matrix::Matrix;
use babble_nn::pca::Pca;
use babble_table::ToolKind;
use plotters::prelude::*;
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::plot::PALETTE;
use crate::reproduce::{
    Cell, Claim, Context, Evidence, Experiment, MIN_PER_GROUP, PARTLY_P, QUALITATIVE_ALPHA, Reduced,
    Settings, Verdict, verdict, weakest,
};
use crate::stats::{label_permutation_test, mcnemar_exact, one_way_anova};
use crate::toolbody::TOOLS;
use crate::toolbody::artefacts::tool_slug;

/// Whether each point of `z` is nearest its own label's centroid (module doc).
pub(crate) fn nearest_centroid_hits(z: &[[f64; 2]], labels: &[usize]) -> Vec<bool> {
    let classes = labels.iter().max().map_or(0, |m| m + 1);
    let mut sum = vec![[0.0; 2]; classes];
    let mut count = vec![0.0; classes];
    for (p, &l) in z.iter().zip(labels) {
        sum[l][0] += p[0];
        sum[l][1] += p[1];
        count[l] += 1.0;
    }
    let mu: Vec<Option<[f64; 2]>> =
        sum.iter().zip(&count).map(|(s, &n)| (n > 0.0).then(|| [s[0] / n, s[1] / n])).collect();
    let nearest = |p: &[f64; 2]| {
        (0..classes)
            .filter_map(|c| mu[c].map(|m| (c, (p[0] - m[0]).powi(2) + (p[1] - m[1]).powi(2))))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(0, |(c, _)| c)
    };
    z.iter().zip(labels).map(|(p, l)| nearest(p) == *l).collect()
}

/// Nearest-centroid accuracy of `labels` for the points `z` (module doc).
pub(crate) fn nearest_centroid_accuracy(z: &[[f64; 2]], labels: &[usize]) -> f64 {
    let hits = nearest_centroid_hits(z, labels).into_iter().filter(|&h| h).count();
    hits as f64 / z.len().max(1) as f64
}

/// Resamples of the cluster claims' label-permutation tests.
pub(crate) const PERMUTATION_RESAMPLES: usize = 2000;
/// Seed of the cluster claims' label-permutation tests.
pub(crate) const PERMUTATION_SEED: u64 = 35;

/// The fewest points of any class of `labels`, 0 with fewer than two classes (nothing to
/// separate): the `n` of a cluster claim, so that a class of one point is inconclusive.
pub(crate) fn smallest_class(labels: &[usize]) -> usize {
    let classes = labels.iter().max().map_or(0, |m| m + 1);
    let counts: Vec<usize> =
        (0..classes).map(|c| labels.iter().filter(|&&l| l == c).count()).filter(|&n| n > 0).collect();
    if counts.len() < 2 { 0 } else { counts.into_iter().min().unwrap_or(0) }
}

/// Evidence that the points `z` cluster `labels` beyond chance: the effect is the
/// nearest-centroid accuracy minus [`chance`], tested one-sided by permuting the labels
/// (`test` names it in the report), `n` the [`smallest_class`].
pub(crate) fn chance_evidence(z: &[[f64; 2]], labels: &[usize], test: &str) -> Evidence {
    let permuted = label_permutation_test(labels, PERMUTATION_RESAMPLES, PERMUTATION_SEED, |l| {
        nearest_centroid_accuracy(z, l)
    });
    Evidence::new(
        nearest_centroid_accuracy(z, labels) - chance(labels),
        0.0,
        test,
        permuted.map_or(f64::NAN, |t| t.p),
        QUALITATIVE_ALPHA,
        smallest_class(labels),
    )
}

/// The two parts of a cluster claim (module doc): the code beats the features (McNemar on the
/// per-motion hits) and chance (label permutation).
fn cluster_evidence(code: &[[f64; 2]], features: &[[f64; 2]], labels: &[usize]) -> [Evidence; 2] {
    let (hc, hf) = (nearest_centroid_hits(code, labels), nearest_centroid_hits(features, labels));
    let discordant =
        |a: bool, b: bool| hc.iter().zip(&hf).filter(|&(&x, &y)| x == a && y == b).count() as u64;
    let (b, c) = (discordant(true, false), discordant(false, true));
    let (ac, af) = (nearest_centroid_accuracy(code, labels), nearest_centroid_accuracy(features, labels));
    let beats_features = Evidence::new(
        ac - af,
        0.0,
        "McNemar (code vs features)",
        mcnemar_exact(b, c),
        QUALITATIVE_ALPHA,
        smallest_class(labels),
    );
    [beats_features, chance_evidence(code, labels, "label permutation (code vs chance)")]
}

/// What "reproduced" asks of a [`cluster_claim`].
const CLUSTER_CONDITION: &str =
    "the code's accuracy beats the features' (McNemar) and chance (label permutation)";

/// A cluster claim scored against the image features and chance (module doc): `code` and
/// `features` are the plotted points of the same motions, `labels` their classes.
pub(crate) fn cluster_claim(
    (claim, thesis, ours): (String, String, String),
    code: &[[f64; 2]],
    features: &[[f64; 2]],
    labels: &[usize],
) -> Claim {
    let [beats_features, beats_chance] = cluster_evidence(code, features, labels);
    let mut row = Claim::scored(claim, thesis, ours, &beats_features, CLUSTER_CONDITION);
    row.verdict = weakest([verdict(&beats_features), verdict(&beats_chance)]);
    row.test = format!("{}; {}", beats_features.summary(), beats_chance.summary());
    row
}

/// The items of `v` where `keep` holds.
pub(crate) fn pick<T: Copy>(v: &[T], keep: &[bool]) -> Vec<T> {
    v.iter().zip(keep).filter(|(_, k)| **k).map(|(x, _)| *x).collect()
}

/// Which groups of a [`cluster_claim_by_group`] must beat the image features as well as chance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FeaturesBar {
    /// Trained and untrained tools (Figures 3.7 and 3.9: the thesis finds the features' clusters
    /// mixed or weaker for all tools).
    BothGroups,
    /// Untrained tools only; the trained tools' code must beat chance (Figure 3.5: the thesis
    /// finds the features cluster trained tools' grasping positions too, "irregularly located").
    UntrainedOnly,
}

/// A cluster claim against chance alone (the [`cluster_claim`] shape without the features).
fn chance_claim(
    (claim, thesis, ours): (String, String, String),
    code: &[[f64; 2]],
    labels: &[usize],
) -> Claim {
    let beats_chance = chance_evidence(code, labels, "label permutation (code vs chance)");
    Claim::scored(claim, thesis, ours, &beats_chance, "the code's accuracy beats chance (label permutation)")
}

/// A cluster claim "for the trained and untrained tools" (module doc): [`cluster_claim`] on the
/// points of trained tools (`trained[k]`) and on those of untrained tools, the weaker deciding;
/// with [`FeaturesBar::UntrainedOnly`] the trained group is scored against chance alone. The
/// test column shows both groups.
pub(crate) fn cluster_claim_by_group(
    texts: (String, String, String),
    code: &[[f64; 2]],
    features: &[[f64; 2]],
    labels: &[usize],
    trained: &[bool],
    bar: FeaturesBar,
) -> Claim {
    let group = |t: bool| {
        let keep: Vec<bool> = trained.iter().map(|&x| x == t).collect();
        if t && bar == FeaturesBar::UntrainedOnly {
            chance_claim(texts.clone(), &pick(code, &keep), &pick(labels, &keep))
        } else {
            cluster_claim(texts.clone(), &pick(code, &keep), &pick(features, &keep), &pick(labels, &keep))
        }
    };
    let (tr, un) = (group(true), group(false));
    let rule = match bar {
        FeaturesBar::BothGroups => format!(
            "for trained tools (I, T) and for untrained tools each, in the PCA of all points with the \
             group's own centroids: {}; the weaker group deciding",
            un.rule
        ),
        FeaturesBar::UntrainedOnly => format!(
            "in the PCA of all points with each group's own centroids: for untrained tools, {}; for trained \
             tools (I, T), where the thesis finds the features clustered too, the code beats chance (label \
             permutation, p < {QUALITATIVE_ALPHA}); the weaker group deciding",
            un.rule
        ),
    };
    Claim {
        verdict: weakest([tr.verdict, un.verdict]),
        rule,
        test: format!("trained: {}; untrained: {}", tr.test, un.test),
        ..tr
    }
}

/// Points above chance that a claim of no clusters tolerates (babble's margin, as Figure 3.12's
/// 15-point "no gap" margin: the thesis gives none).
pub(crate) const NO_CLUSTER_MARGIN: f64 = 0.10;

/// The verdict of a claim that points do *not* cluster, on their [`chance_evidence`] (module
/// doc): inconclusive with a class of fewer than [`MIN_PER_GROUP`] points; not reproduced if
/// significantly (p < 0.05) and more than [`NO_CLUSTER_MARGIN`] above chance; reproduced if at
/// most the margin above chance (below chance counts as no clusters: resubstituted
/// nearest-centroid accuracy falls below the larger class's share when classes overlap);
/// partly otherwise.
pub(crate) fn no_cluster_verdict(e: &Evidence) -> Verdict {
    let p = if e.p.is_nan() { 1.0 } else { e.p };
    if e.n < MIN_PER_GROUP || e.effect.is_nan() {
        Verdict::Inconclusive
    } else if e.effect > NO_CLUSTER_MARGIN && p < e.alpha {
        Verdict::NotReproduced
    } else if e.effect <= NO_CLUSTER_MARGIN {
        Verdict::Reproduced
    } else {
        Verdict::Partly
    }
}

/// The rule text of [`no_cluster_verdict`].
pub(crate) fn no_cluster_rule() -> String {
    format!(
        "a claim of no clusters: not reproduced if the accuracy is above chance by label permutation \
         (p < {QUALITATIVE_ALPHA}) and by more than {:.0} points; reproduced if at most {:.0} points above \
         chance; partly if further above but not significant; inconclusive with fewer than \
         {MIN_PER_GROUP} points in a class",
        100.0 * NO_CLUSTER_MARGIN,
        100.0 * NO_CLUSTER_MARGIN
    )
}

/// The components (0-based) that Table 3.3 gives each label babble has, per representation.
///
/// Table 3.3 ("Representation of main components of PCA"), as the thesis text gives it:
///
/// ```text
///            PC1                  PC2      PC3                  PC4                      PC5     PC6                      PC7       PC8/PC9
/// Cs(0)      grasping position    motion   motion               -                        -       -                        -         -
/// Ce(0)      grasping state       mix      tool function        grasping state and       -       -                        -         -
///                                                               tool function
/// features   grasping position    motion   grasping position    motion                   motion  grasping state and       grasping  motion and
///            and motion                    and motion                                            grasping position        position  tool function
/// ```
///
/// Where it is ambiguous, babble reads it so:
/// * "Motion" (a combination of the four key poses of Figure 3.4) and "mix of information" are
///   no one label, so those entries are not scored; a component named for a label "and motion"
///   is scored for the label.
/// * The table does not say on which motions it was computed. Each label is scored on the
///   motions, and in the PCA, of the figure that plots it: the grasping position on Figure 3.5's
///   (grasping motions, target image at st = 8), the grasping state on Figure 3.7's (grasping
///   and non-grasping, st = 30), the tool function on all of Figure 3.9's (failed motions
///   included, the PCA of its left plots).
/// * Figure 3.7-(b) plots the features' PC1 against PC6 for the grasping state, but the table
///   gives PC1 "grasping position and motion": babble follows the table (grasping state: PC6).
/// * "Among the two largest F", for a label the table gives to several components, does not
///   count the label's other components: each of them must be beaten by at most one component
///   the table does not give the label.
pub(crate) mod table_3_3 {
    /// `Cs(0)`: PC1, grasping position.
    pub(crate) const CS0_GRASPING_POSITION: [usize; 1] = [0];
    /// `Ce(0)`: PC1 and PC4, grasping state.
    pub(crate) const CE0_GRASPING_STATE: [usize; 2] = [0, 3];
    /// `Ce(0)`: PC3 and PC4, tool function.
    pub(crate) const CE0_TOOL_FUNCTION: [usize; 2] = [2, 3];
    /// The image features: PC1, PC3, PC6 and PC7, grasping position.
    pub(crate) const FEATURES_GRASPING_POSITION: [usize; 4] = [0, 2, 5, 6];
    /// The image features: PC6, grasping state.
    pub(crate) const FEATURES_GRASPING_STATE: [usize; 1] = [5];
    /// The image features: PC8 and PC9, tool function.
    pub(crate) const FEATURES_TOOL_FUNCTION: [usize; 2] = [7, 8];
}

/// `η²` of `labels` on one component's `scores` (the share of its variance the label explains;
/// 0 where no ANOVA is possible, e.g. a constant component).
fn eta_squared(scores: &[f64], labels: &[usize]) -> f64 {
    one_way_anova(scores, labels).map_or(0.0, |a| a.eta_squared)
}

/// The one-way ANOVA F of `labels` on each component's scores `pcs` (NaN where none is possible).
fn f_values(pcs: &[Vec<f64>], labels: &[usize]) -> Vec<f64> {
    pcs.iter().map(|c| one_way_anova(c, labels).map_or(f64::NAN, |a| a.f)).collect()
}

/// Evidence that component `c` of the scores `pcs` (one column per component) carries `labels`,
/// the table giving the label to the components `assigned` (audit M8). The effect is `c`'s `η²`
/// minus the second largest `η²` of the components not in `assigned` (positive: at most one of
/// those has a larger F, so `c` is among the two largest); tested one-sided by permuting the
/// labels against `c`'s scores (fixed seed); `n` the [`smallest_class`]. For the same labels F
/// rises with `η²` (the group sizes fixed), so ranking and permuting by `η²` is doing so by F,
/// without F's infinity when a component separates the classes perfectly.
pub(crate) fn label_evidence(pcs: &[Vec<f64>], labels: &[usize], assigned: &[usize], c: usize) -> Evidence {
    let mut rivals: Vec<f64> =
        (0..pcs.len()).filter(|k| !assigned.contains(k)).map(|k| eta_squared(&pcs[k], labels)).collect();
    rivals.sort_by(|a, b| b.total_cmp(a));
    let effect =
        pcs.get(c).map_or(f64::NAN, |s| eta_squared(s, labels) - rivals.get(1).copied().unwrap_or(0.0));
    let p = pcs.get(c).and_then(|s| {
        label_permutation_test(labels, PERMUTATION_RESAMPLES, PERMUTATION_SEED, |l| eta_squared(s, l))
    });
    Evidence::new(
        effect,
        0.0,
        &format!("label permutation (F of PC{})", c + 1),
        p.map_or(f64::NAN, |t| t.p),
        QUALITATIVE_ALPHA,
        smallest_class(labels),
    )
}

/// The Table 3.3 row of one representation (`what`, e.g. `Ce(0)`) and one label (`label`, e.g.
/// `grasping state`, classes `labels`): every component in `assigned` by [`label_evidence`],
/// the weakest deciding. `pcs` are the representation's component scores (one column each).
pub(crate) fn table_3_3_row(
    (what, label): (&str, &str),
    pcs: &[Vec<f64>],
    labels: &[usize],
    assigned: &[usize],
    size: &str,
) -> Claim {
    let names: Vec<String> = assigned.iter().map(|c| format!("PC{}", c + 1)).collect();
    let evidence: Vec<Evidence> =
        assigned.iter().map(|&c| label_evidence(pcs, labels, assigned, c)).collect();
    let f = f_values(pcs, labels);
    let mut order: Vec<usize> = (0..f.len()).collect();
    order.sort_by(|&a, &b| f[b].total_cmp(&f[a]));
    let shown: Vec<String> = order.iter().map(|&k| format!("PC{} {:.1}", k + 1, f[k])).collect();
    let (carry, verb, each, it) = match names.len() {
        1 => (names[0].clone(), "carries", names[0].clone(), "it"),
        _ => {
            let all = format!("{} and {}", names[..names.len() - 1].join(", "), names[names.len() - 1]);
            (all.clone(), "carry", format!("each of {all}"), "each")
        }
    };
    Claim {
        claim: format!("Table 3.3: {carry} of {what} {verb} the {label}"),
        thesis: format!("Table 3.3 (§3.4) names {carry} of {what} for the {label}"),
        ours: format!("one-way ANOVA F of the {label}, largest first: {} [{size}]", shown.join(", ")),
        verdict: weakest(evidence.iter().map(verdict)),
        rule: format!(
            "reproduced if {each} is among the two components with the largest one-way ANOVA F of the \
             {label} (not counting the others the table gives it) and its F beats relabelled motions (label \
             permutation, p < {QUALITATIVE_ALPHA}), the weakest deciding; partly if {it} is among the two with \
             p < {PARTLY_P}; not reproduced otherwise; inconclusive with fewer than {MIN_PER_GROUP} motions in \
             a class"
        ),
        test: evidence.iter().map(Evidence::summary).collect::<Vec<_>>().join("; "),
        cells: None,
    }
}

/// The largest class's share of `labels`/// The largest class's share of `labels` (the score of always guessing it).
pub fn chance(labels: &[usize]) -> f64 {
    let classes = labels.iter().max().map_or(0, |m| m + 1);
    let best = (0..classes).map(|c| labels.iter().filter(|&&l| l == c).count()).max().unwrap_or(0);
    best as f64 / labels.len().max(1) as f64
}

/// A PCA fitted on `rows`: the projection on all components and the contribution ratios.
pub(crate) fn pca_scores(rows: &[Vec<f64>]) -> Result<(Matrix, Vec<f64>)> {
    let d = rows.first().map_or(0, Vec::len);
    let m =
        Matrix::from_vec(rows.len(), d, rows.concat()).ok_or_else(|| Error::data("pca", "ragged codes"))?;
    let pca = Pca::fit(&m)?;
    let z = pca.project(&m, d)?;
    Ok((z, pca.contribution_ratios().to_vec()))
}

/// The contribution ratios of a PCA fitted on `rows` (PC1 first).
pub(crate) fn contribution_ratios(rows: &[Vec<f64>]) -> Result<Vec<f64>> {
    let d = rows.first().map_or(0, Vec::len);
    let m =
        Matrix::from_vec(rows.len(), d, rows.concat()).ok_or_else(|| Error::data("pca", "ragged codes"))?;
    Ok(Pca::fit(&m)?.contribution_ratios())
}

/// Every component's scores of a PCA fitted on `rows`, one column per component (PC1 first).
pub(crate) fn score_columns(rows: &[Vec<f64>]) -> Result<Vec<Vec<f64>>> {
    let (z, _) = pca_scores(rows)?;
    Ok((0..z.cols()).map(|c| (0..z.rows()).map(|r| z[(r, c)]).collect()).collect())
}

/// Component `c` (0-based) of row `r` of PCA scores, 0 where the PCA has fewer components.
pub fn component(z: &Matrix, r: usize, c: usize) -> f64 {
    if c < z.cols() { z[(r, c)] } else { 0.0 }
}

/// Projects `rows` on components `pcs`; returns the points and their contribution ratios.
pub fn project(rows: &[Vec<f64>], pcs: [usize; 2]) -> Result<(Vec<[f64; 2]>, [f64; 2])> {
    let (z, ratios) = pca_scores(rows)?;
    let pts = (0..z.rows()).map(|r| [component(&z, r, pcs[0]), component(&z, r, pcs[1])]).collect();
    let ratio = |c: usize| ratios.get(c).copied().unwrap_or(0.0);
    Ok((pts, [ratio(pcs[0]), ratio(pcs[1])]))
}

/// A scatter plot: colour = label, filled = trained tool, ring = untrained tool.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scatter<'a> {
    /// Title.
    pub title: String,
    /// Points.
    pub points: &'a [[f64; 2]],
    /// Class of each point (colour).
    pub labels: &'a [usize],
    /// Filled (trained tool) or ring (untrained tool), per point.
    pub filled: &'a [bool],
    /// Legend name of each class (none drawn if empty).
    pub classes: &'a [&'a str],
    /// Text beside each point (none if empty).
    pub tags: &'a [String],
}

/// Writes `plot` as a 640 x 480 PNG at `path`.
pub(crate) fn scatter(path: &Path, plot: &Scatter<'_>) -> Result<PathBuf> {
    let err = |e: &dyn std::fmt::Display| Error::Plot { path: path.to_path_buf(), reason: e.to_string() };
    let (x, y) = (bounds(plot.points.iter().map(|p| p[0])), bounds(plot.points.iter().map(|p| p[1])));
    crate::plot::register_font();
    let mut rgb = vec![0u8; 640 * 480 * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (640, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&plot.title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(x.0..x.1, y.0..y.1)
            .map_err(|e| err(&e))?;
        chart.configure_mesh().draw().map_err(|e| err(&e))?;
        let classes = plot.labels.iter().max().map_or(0, |m| m + 1);
        for c in 0..classes {
            let colour = PALETTE[c % PALETTE.len()];
            let circles =
                plot.points.iter().zip(plot.labels).zip(plot.filled).filter(|((_, l), _)| **l == c).map(
                    |((p, _), &f)| {
                        Circle::new((p[0], p[1]), 4, if f { colour.filled() } else { colour.stroke_width(2) })
                    },
                );
            let series = chart.draw_series(circles).map_err(|e| err(&e))?;
            if let Some(name) = plot.classes.get(c) {
                series.label(*name).legend(move |(x, y)| Circle::new((x, y), 4, colour.filled()));
            }
        }
        for (p, tag) in plot.points.iter().zip(plot.tags) {
            chart
                .draw_series(std::iter::once(Text::new(tag.clone(), (p[0], p[1]), ("sans-serif", 16))))
                .map_err(|e| err(&e))?;
        }
        if !plot.classes.is_empty() {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    let png = babble_table::picture::encode_rgb_png(&rgb, 640, 480).map_err(|e| err(&e))?;
    crate::output::write_atomic(path, &png)?;
    Ok(path.to_path_buf())
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo).abs() * 0.1).max(1e-6);
    (lo - pad, hi + pad)
}

/// One cell per tool of Figure 3.12, `tool/<slug>`.
pub(crate) fn tool_cells() -> Vec<Cell> {
    TOOLS.iter().map(|t| Cell { id: format!("tool/{}", tool_slug(*t)), params: json!({"tool": t}) }).collect()
}

/// The tool of a [`tool_cells`] cell.
pub(crate) fn cell_tool(cell: &Cell) -> Result<ToolKind> {
    serde_json::from_value(cell.params["tool"].clone())
        .map_err(|e| Error::data(&cell.id, format!("tool: {e}")))
}

/// `path` relative to the run folder (the parent of the experiment's folder `dir`).
pub fn relative(dir: &Path, path: &Path) -> PathBuf {
    let out = dir.parent().unwrap_or(dir);
    path.strip_prefix(out).map_or_else(|_| path.to_path_buf(), Path::to_path_buf)
}

/// The name of chapter 3's shared pipeline in the estimates.
pub(crate) const PIPELINE: &str = "chapter-3 pipeline";

/// The chapter-3 work every experiment reads from the artefact cache: tabletop babbling of I
/// and T, the Hessian-free autoencoder, the body model and its Ce modulation. Full size, idle
/// machine, 158015d: 750 s (autoencoder 456 s, body 153 s, modulation 137 s;
/// `babble reproduce fig3.5 ... fig3.17 --jobs 2`, `docs/results.md`). Quick runs count it in
/// each experiment's own estimate.
pub(crate) fn pipeline_seconds(settings: &Settings) -> Vec<(&'static str, f64)> {
    if settings.quick { Vec::new() } else { vec![(PIPELINE, 750.0)] }
}

/// A reduction of an experiment's cells into its folder ([`Experiment::reduce`]).
pub(crate) type ReduceFn = fn(&Context<'_>, &[(Cell, Value)], &Path) -> Result<Reduced>;

/// A chapter-3 experiment of one cell per tool ([`tool_cells`]) on the shared pipeline
/// ([`pipeline_seconds`]): Figures 3.5-3.9, 3.11 and 3.12 differ only in these fields.
pub(crate) struct ToolExperiment {
    /// The experiment's id (`fig3.5`).
    pub id: &'static str,
    /// One line on what it reproduces.
    pub title: &'static str,
    /// Expected seconds of its own part, quick and full (the pipeline is shared).
    pub seconds: (f64, f64),
    /// Runs one tool's cell.
    pub run: fn(&Context<'_>, &Cell) -> Result<Value>,
    /// Reduces the cells into `dir`.
    pub reduce: ReduceFn,
}

impl Experiment for ToolExperiment {
    fn id(&self) -> &'static str {
        self.id
    }
    fn title(&self) -> &'static str {
        self.title
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        if settings.quick { self.seconds.0 } else { self.seconds.1 }
    }
    fn shared_seconds(&self, settings: &Settings) -> Vec<(&'static str, f64)> {
        pipeline_seconds(settings)
    }
    fn cells(&self, _: &Settings) -> Result<Vec<Cell>> {
        Ok(tool_cells())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        (self.run)(ctx, cell)
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        (self.reduce)(ctx, results, dir)
    }
}

/// Points whose nearest-centroid hits are known exactly, for the cluster rules' tests.
#[cfg(test)]
pub(crate) mod fixtures {
    /// `n` points of class 0 at (0, 0), `misplaced` of them at class 1's centre instead, then
    /// `n` points of class 1 at (10, 0): with `misplaced < n`, exactly the misplaced points miss
    /// (class 0's centroid, `10 misplaced / n`, stays nearer (0, 0) than (10, 0) is).
    pub(crate) fn two_clusters(n: usize, misplaced: usize) -> (Vec<[f64; 2]>, Vec<usize>) {
        assert!(misplaced < n.max(1));
        let class0 = (0..n).map(|k| if k < misplaced { [10.0, 0.0] } else { [0.0, 0.0] });
        let points = class0.chain((0..n).map(|_| [10.0, 0.0])).collect();
        (points, [vec![0; n], vec![1; n]].concat())
    }

    /// `n` points that carry nothing: all at one place, so every centroid coincides and class 0
    /// wins every tie (every other class misses).
    pub(crate) fn nothing(n: usize) -> Vec<[f64; 2]> {
        vec![[0.0, 0.0]; n]
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::*;
    use super::*;

    #[test]
    fn the_fixtures_miss_exactly_where_they_say() {
        let (z, l) = two_clusters(6, 4);
        assert_eq!(nearest_centroid_hits(&z, &l).iter().filter(|&&h| !h).count(), 4);
        assert_eq!(nearest_centroid_accuracy(&nothing(12), &l), 0.5);
    }

    #[test]
    fn a_cluster_claim_rests_on_its_rarest_class() {
        assert_eq!(smallest_class(&[0, 0, 1, 1, 1, 2, 2]), 2);
        assert_eq!(smallest_class(&[0, 0, 2, 2, 2]), 2, "an absent class does not count");
        assert_eq!(smallest_class(&[1, 1, 1]), 0, "one class: nothing to separate");
        let (z, _) = two_clusters(4, 0);
        let row = cluster_claim(Default::default(), &z, &nothing(8), &[0, 0, 0, 0, 0, 0, 0, 1]);
        assert_eq!(row.verdict, Verdict::Inconclusive, "one point of class 1: {}", row.test);
    }

    fn chance_at(effect: f64, p: f64, n: usize) -> Evidence {
        Evidence::new(effect, 0.0, "label permutation", p, QUALITATIVE_ALPHA, n)
    }

    #[test]
    fn the_no_cluster_rule_gives_each_of_its_four_answers() {
        assert_eq!(
            no_cluster_verdict(&chance_at(0.05, 0.001, 10)),
            Verdict::Reproduced,
            "significant but small"
        );
        assert_eq!(no_cluster_verdict(&chance_at(0.10, 0.001, 10)), Verdict::Reproduced, "at the margin");
        assert_eq!(no_cluster_verdict(&chance_at(-0.2, 0.9, 10)), Verdict::Reproduced, "below chance");
        assert_eq!(no_cluster_verdict(&chance_at(0.3, 0.001, 10)), Verdict::NotReproduced);
        assert_eq!(
            no_cluster_verdict(&chance_at(0.3, 0.2, 10)),
            Verdict::Partly,
            "far above, not significant"
        );
        assert_eq!(
            no_cluster_verdict(&chance_at(0.3, f64::NAN, 10)),
            Verdict::Partly,
            "no test: p read as 1"
        );
        assert_eq!(no_cluster_verdict(&chance_at(0.0, 0.9, 1)), Verdict::Inconclusive);
        assert!(no_cluster_rule().contains("10 points") && no_cluster_rule().contains("partly"));
    }
}
