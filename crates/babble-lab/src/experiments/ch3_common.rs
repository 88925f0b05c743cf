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
//! at p < 0.05, the weaker deciding ([`crate::reproduce::verdict`]).

use std::path::{Path, PathBuf};

use babble_nn::matrix::Matrix;
use babble_nn::pca::Pca;
use babble_table::ToolKind;
use plotters::prelude::*;
use serde_json::json;

use crate::error::{Error, Result};
use crate::plot::PALETTE;
use crate::reproduce::{Cell, Claim, Evidence, QUALITATIVE_ALPHA, Settings, verdict, weakest};
use crate::stats::{label_permutation_test, mcnemar_exact};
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

/// A cluster claim scored against the image features and chance (module doc): `code` and
/// `features` are the plotted points of the same motions, `labels` their classes.
pub(crate) fn cluster_claim(
    (claim, thesis, ours): (String, String, String),
    code: &[[f64; 2]],
    features: &[[f64; 2]],
    labels: &[usize],
) -> Claim {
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
        labels.len(),
    );
    let chance_level = chance(labels);
    let permuted = label_permutation_test(labels, PERMUTATION_RESAMPLES, PERMUTATION_SEED, |l| {
        nearest_centroid_accuracy(code, l)
    });
    let beats_chance = Evidence::new(
        ac - chance_level,
        0.0,
        "label permutation (code vs chance)",
        permuted.map_or(f64::NAN, |t| t.p),
        QUALITATIVE_ALPHA,
        labels.len(),
    );
    let mut row = Claim::scored(
        claim,
        thesis,
        ours,
        &beats_features,
        "the code's accuracy beats the features' (McNemar) and chance (label permutation)",
    );
    row.verdict = weakest([verdict(&beats_features), verdict(&beats_chance)]);
    row.test = format!("{}; {}", beats_features.summary(), beats_chance.summary());
    row
}

/// The largest class's share of `labels` (the score of always guessing it).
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

/// The chapter-3 work every experiment reads from the artefact cache: tabletop babbling of I
/// and T, the Hessian-free autoencoder, the body model and its Ce modulation. Full size, idle
/// machine, 158015d: 750 s (autoencoder 456 s, body 153 s, modulation 137 s;
/// `babble reproduce fig3.5 ... fig3.17 --jobs 2`, `docs/results.md`). Quick runs count it in
/// each experiment's own estimate.
/// The name of chapter 3's shared pipeline in the estimates.
pub(crate) const PIPELINE: &str = "chapter-3 pipeline";

pub(crate) fn pipeline_seconds(settings: &Settings) -> Vec<(&'static str, f64)> {
    if settings.quick { Vec::new() } else { vec![(PIPELINE, 750.0)] }
}
