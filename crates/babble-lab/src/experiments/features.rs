//! Image features of chapter 3: the autoencoder's reconstructions (Figure 3.13, §3.5.1.2) and
//! the self-organising-map baseline (§3.5.1.1, Figures 3.14-3.16).
//!
//! The autoencoder is the chapter-3 pipeline's own ([`Pipeline::autoencoder`]): the one every
//! chapter-3 figure encodes its images with, trained on the camera images of the tabletop
//! babbling with the trained tools I and T (256 motions, 7,680 images at full size, by
//! Hessian-free; Adam on every fourth image of a smaller network in quick runs). The SOM trains
//! on the same images. Both are scored by the reconstruction mean squared error per pixel on
//! every tool's babbling images ([`Pipeline::tool_images`]): the trained ones and the untrained
//! L, reverse L, J, "|-", C and the bare hand. The SOM reconstructs an image as the eq. 3.5
//! weighted mean of its reference vectors. The thesis states the comparison in words (the
//! autoencoder recovers tools and object, even unknown tools; the SOM blurs the object); babble
//! scores it by the numbers, per image (audit W6): the autoencoder's error against the
//! mean-image baseline's and the SOMs' against the autoencoder's by the one-sided Wilcoxon
//! signed-rank test on the paired images, trained and untrained tools each; unknown tools
//! against trained ones by a bootstrap over images of the ratio of their MSEs. Consecutive frames
//! of a motion are alike, so the images are not independent and the per-image p-values are
//! optimistic; the MSE levels (half the baseline's, twice the trained tools') are babble's.

use std::path::{Path, PathBuf};

use babble_nn::matrix::Matrix;
use babble_nn::som::{Som, SomParams};
use babble_table::ToolKind;
use babble_table::picture::Picture;
use babble_table::render::encode_png;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::output::{read_json, write_atomic, write_csv_text, write_json};
use crate::plot::{LinePlot, Series, line_plot};
use crate::reproduce::{
    Cell, Claim, Context, Evidence, Experiment, QUALITATIVE_ALPHA, Reduced, Settings, Verdict, to_result,
    typed_results, verdict, weakest,
};
use crate::stats::{
    BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED, bootstrap_two_sample_test, mean, wilcoxon_signed_rank,
};
use crate::toolbody::{AeTrainer, Pipeline, is_trained};

use super::fig3_12::config;

/// The chapter-3 pipeline of a run.
fn pipeline<'a>(ctx: &Context<'a>) -> Pipeline<'a> {
    Pipeline::new(config(ctx.settings), ctx.cache, ctx.progress)
}

/// Tools scored: every tool of the tabletop world (bare hand, I, T, L, reverse L, J, "|-", C).
const TOOLS: [ToolKind; 8] = ToolKind::ALL;

/// Per-tool reconstruction MSE of each image with `reconstruct`.
fn per_tool_mse(
    p: &Pipeline<'_>,
    reconstruct: impl Fn(&Matrix) -> Result<Matrix>,
) -> Result<Vec<(ToolKind, Vec<f64>)>> {
    TOOLS
        .iter()
        .map(|&t| {
            let images = p.tool_images(t)?;
            let rec = reconstruct(&images)?;
            Ok((t, per_image_mse(&images, &rec)))
        })
        .collect()
}

/// The mean squared error per pixel of each image (row) of `rec` against `images`.
fn per_image_mse(images: &Matrix, rec: &Matrix) -> Vec<f64> {
    (0..images.rows())
        .map(|r| {
            let (a, b) = (images.row(r), rec.row(r));
            a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / a.len().max(1) as f64
        })
        .collect()
}

/// Reconstruction MSE per tool and its means over trained and untrained tools.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Mse {
    /// MSE per pixel, by tool name.
    pub per_tool: std::collections::BTreeMap<String, f64>,
    /// Mean over the trained tools.
    pub trained_mse: f64,
    /// Mean over the untrained tools.
    pub untrained_mse: f64,
    /// MSE per pixel of each image, in [`Pipeline::tool_images`] order, by tool name: the pairs
    /// of the per-image tests.
    pub per_image: std::collections::BTreeMap<String, Vec<f64>>,
}

impl Mse {
    /// The per-image MSEs of the trained (or the untrained) tools, tool after tool in [`TOOLS`]
    /// order (so that two results pair image by image).
    fn images(&self, trained: bool) -> Vec<f64> {
        TOOLS
            .iter()
            .filter(|t| is_trained(**t) == trained)
            .flat_map(|t| self.per_image.get(t.name()).cloned().unwrap_or_default())
            .collect()
    }
}

fn mse_of(per_image: &[(ToolKind, Vec<f64>)]) -> Mse {
    let per_tool: Vec<(ToolKind, f64)> = per_image.iter().map(|(t, v)| (*t, mean(v))).collect();
    let group_mean = |trained: bool| {
        let v: Vec<f64> = per_tool.iter().filter(|(t, _)| is_trained(*t) == trained).map(|p| p.1).collect();
        mean(&v)
    };
    Mse {
        per_tool: per_tool.iter().map(|(t, m)| (t.name().to_string(), *m)).collect(),
        trained_mse: group_mean(true),
        untrained_mse: group_mean(false),
        per_image: per_image.iter().map(|(t, v)| (t.name().to_string(), v.clone())).collect(),
    }
}

/// The share of the mean-image baseline's error the autoencoder must remove for the images to
/// count as recovered (babble's level: MSE <= 0.5 x the baseline's).
pub(crate) const RECOVERY_REDUCTION: f64 = 0.5;
/// How many times the trained tools' MSE the untrained tools' may reach and still count as
/// recovered as well (babble's factor; the thesis gives none).
pub(crate) const UNKNOWN_MAX_RATIO: f64 = 2.0;

/// Evidence that the paired per-image errors `worse` exceed `better`: the effect is
/// `1 - mean(better) / mean(worse)` (the share of `worse`'s error that `better` removes), the
/// one-sided Wilcoxon signed-rank test (`test` names it), `n` the images (0 when they do not
/// pair).
fn paired_evidence(worse: &[f64], better: &[f64], size: f64, test: &str) -> Evidence {
    let n = if worse.len() == better.len() { worse.len() } else { 0 };
    let p = if n == 0 { None } else { wilcoxon_signed_rank(worse, better) };
    let effect = if n == 0 { f64::NAN } else { 1.0 - mean(better) / mean(worse) };
    Evidence::new(effect, size, test, p.map_or(f64::NAN, |t| t.p), QUALITATIVE_ALPHA, n)
}

/// Figure 3.13's recovery (audit W6) on the trained (or the untrained) tools' images: the
/// autoencoder's errors `ae` against the mean-image baseline's, [`paired_evidence`] of size
/// [`RECOVERY_REDUCTION`].
pub(crate) fn recovery_evidence(ae: &Mse, baseline: &Mse, trained: bool) -> Evidence {
    paired_evidence(
        &baseline.images(trained),
        &ae.images(trained),
        RECOVERY_REDUCTION,
        "Wilcoxon signed-rank (mean image > autoencoder, per image)",
    )
}

/// Figures 3.13 and 3.16's unknown tools (audit W6): the effect is
/// `UNKNOWN_MAX_RATIO - MSE_untrained / MSE_trained` of the autoencoder's per-image errors
/// (positive: within the factor), with a percentile-bootstrap 95 % interval and p over images
/// (trained and untrained resampled apart; 2000 resamples, fixed seed), `n` the fewer images.
pub(crate) fn unknown_evidence(ae: &Mse) -> Evidence {
    let (t, u) = (ae.images(true), ae.images(false));
    let margin = |t: &[f64], u: &[f64]| UNKNOWN_MAX_RATIO - mean(u) / mean(t);
    let b = bootstrap_two_sample_test(&t, &u, margin, (BOOTSTRAP_RESAMPLES, 0.95, BOOTSTRAP_SEED));
    let effect = if t.is_empty() || u.is_empty() { f64::NAN } else { margin(&t, &u) };
    Evidence::new(
        effect,
        0.0,
        "bootstrap over images",
        b.map_or(f64::NAN, |b| b.p),
        QUALITATIVE_ALPHA,
        t.len().min(u.len()),
    )
    .with_ci(b.map(|b| b.interval))
}

/// The verdict of the unknown-tools row: [`unknown_evidence`] by the one rule, and only if the
/// trained tools' images are recovered at all ([`recovery_evidence`] of the trained tools
/// reproduced; inconclusive if it is, else not reproduced).
pub(crate) fn unknown_verdict(ae: &Mse, baseline: &Mse) -> Verdict {
    let gate = match verdict(&recovery_evidence(ae, baseline, true)) {
        Verdict::Reproduced => Verdict::Reproduced,
        Verdict::Inconclusive => Verdict::Inconclusive,
        _ => Verdict::NotReproduced,
    };
    weakest([verdict(&unknown_evidence(ae)), gate])
}

/// Figure 3.13's recovery row: [`recovery_evidence`] of the trained and of the untrained tools,
/// the weaker deciding.
fn recovery_claim(r: &AutoencoderResult, trainer: &str) -> Claim {
    let evidence = [true, false].map(|t| recovery_evidence(&r.mse, &r.mean_image_baseline, t));
    let (rt, ru) = (
        r.mse.trained_mse / r.mean_image_baseline.trained_mse,
        r.mse.untrained_mse / r.mean_image_baseline.untrained_mse,
    );
    Claim {
        claim: "the autoencoder's 15 features recover the camera images".into(),
        thesis: "qualitative (Fig. 3.13: images recovered)".into(),
        ours: format!(
            "MSE / mean-image MSE: trained {rt:.2}, untrained {ru:.2}; {trainer} training {:.0} s",
            r.training_seconds
        ),
        verdict: weakest(evidence.iter().map(verdict)),
        rule: format!(
            "for trained and for untrained tools each: {}; the weaker group deciding",
            evidence[0].rule(&format!(
                "the autoencoder's MSE is at most {RECOVERY_REDUCTION} x the mean-image baseline's (babble's level)"
            ))
        ),
        test: format!("trained: {}; untrained: {}", evidence[0].summary(), evidence[1].summary()),
        cells: None,
    }
}

/// Figure 3.13's unknown-tools row ([`unknown_verdict`]).
fn unknown_claim(r: &AutoencoderResult) -> Claim {
    let e = unknown_evidence(&r.mse);
    Claim {
        claim: "unknown tools are recovered as well as trained ones".into(),
        thesis: "qualitative (Fig. 3.16: unknown tool shapes recovered)".into(),
        ours: format!("MSE per pixel: trained {:.5}, untrained {:.5}", r.mse.trained_mse, r.mse.untrained_mse),
        verdict: unknown_verdict(&r.mse, &r.mean_image_baseline),
        rule: format!(
            "only if the trained tools' images are recovered (the row above, trained part reproduced; else not \
             reproduced): {}",
            e.rule(&format!(
                "the untrained tools' MSE is below {UNKNOWN_MAX_RATIO} x the trained tools' (babble's factor; the \
                 effect is {UNKNOWN_MAX_RATIO} minus the ratio)"
            ))
        ),
        test: e.summary(),
        cells: None,
    }
}

/// The SOM row (audit W6): for each SOM (`side`, errors) and the trained and untrained tools,
/// the SOM's per-image errors against the autoencoder's `ae` ([`paired_evidence`], size 0), the
/// weakest deciding.
fn som_claim(soms: &[(usize, Mse)], ae: &Mse) -> Claim {
    let mut evidence = Vec::new();
    for (side, som) in soms {
        for (trained, group) in [(true, "trained"), (false, "untrained")] {
            let e = paired_evidence(
                &som.images(trained),
                &ae.images(trained),
                0.0,
                "Wilcoxon signed-rank (SOM > autoencoder, per image)",
            );
            evidence.push((format!("{side}x{side} {group}"), e));
        }
    }
    let ours: Vec<String> = soms
        .iter()
        .map(|(side, m)| {
            format!("SOM {side}x{side}: trained {:.5}, untrained {:.5}", m.trained_mse, m.untrained_mse)
        })
        .collect();
    let rule = evidence.first().map_or(String::new(), |(_, e)| {
        e.rule("the SOM's MSE exceeds the autoencoder's (the effect: the share of the SOM's error the autoencoder removes)")
    });
    Claim {
        claim: "the autoencoder's features recover images better than an SOM's".into(),
        thesis: "qualitative (§3.5.1.2: SOM blurs the object)".into(),
        ours: format!(
            "{}; autoencoder: trained {:.5}, untrained {:.5}",
            ours.join("; "),
            ae.trained_mse,
            ae.untrained_mse
        ),
        verdict: if evidence.is_empty() {
            Verdict::Inconclusive
        } else {
            weakest(evidence.iter().map(|(_, e)| verdict(e)))
        },
        rule: format!(
            "for every SOM (5x5, 10x10) and for trained and untrained tools each: {rule}; the weakest deciding"
        ),
        test: evidence
            .iter()
            .map(|(what, e)| format!("{what}: {}", e.summary()))
            .collect::<Vec<_>>()
            .join("; "),
        cells: None,
    }
}

/// Figure 3.13's cell result (`cells/autoencoder.json`, also its `summary.json`), read back typed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct AutoencoderResult {
    /// The autoencoder's reconstruction MSE.
    #[serde(flatten)]
    pub mse: Mse,
    /// The autoencoder's training wall time \[s\] (Hessian-free at full size).
    pub training_seconds: f64,
    /// The mean-image baseline's MSE.
    pub mean_image_baseline: Mse,
}

/// A SOM cell's result (`cells/som<side>x<side>.json`), read back typed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct SomResult {
    /// The SOM's reconstruction MSE.
    #[serde(flatten)]
    pub mse: Mse,
    /// Map side (5 or 10).
    pub side: usize,
    /// Reference vectors, row-major (`side^2 x pixels`).
    pub reference_vectors: Vec<f64>,
}

/// The MSE of "reconstructing" every image as the mean training image: what a network that
/// learned nothing about the scene achieves, the floor any claim of recovery must beat.
fn mean_image_baseline(p: &Pipeline<'_>) -> Result<Mse> {
    let train = p.training_images()?;
    let mut mean = vec![0.0; train.cols()];
    for r in 0..train.rows() {
        mean.iter_mut().zip(train.row(r)).for_each(|(m, v)| *m += v / train.rows() as f64);
    }
    let per_tool = per_tool_mse(p, |x| {
        let mut m = Matrix::zeros(x.rows(), x.cols());
        (0..x.rows()).for_each(|r| m.row_mut(r).copy_from_slice(&mean));
        Ok(m)
    })?;
    Ok(mse_of(&per_tool))
}

/// Figure 3.13: the autoencoder's reconstructions of trained and untrained tools.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Fig3_13;

impl Experiment for Fig3_13 {
    fn id(&self) -> &'static str {
        "fig3.13"
    }
    fn title(&self) -> &'static str {
        "the chapter-3 autoencoder's reconstructions of trained and untrained tools"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        // Full: 200 HF iterations, 476-530 s measured on this machine (158015d, `docs/results.md`).
        if settings.quick { 160.0 } else { 600.0 }
    }
    fn cells(&self, _: &Settings) -> Result<Vec<Cell>> {
        Ok(vec![Cell { id: "autoencoder".into(), params: json!({}) }])
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        let p = pipeline(ctx);
        let net = p.autoencoder()?;
        let info = p.autoencoder_training()?;
        let seconds = info["seconds"].as_f64().ok_or_else(|| Error::data("training.json", "no `seconds`"))?;
        let result = AutoencoderResult {
            mse: mse_of(&per_tool_mse(&p, |x| Ok(net.reconstruct(x)?))?),
            training_seconds: seconds,
            mean_image_baseline: mean_image_baseline(&p)?,
        };
        to_result(cell, &result)
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        let typed: Vec<(&Cell, AutoencoderResult)> = typed_results(results)?;
        let r = &typed.first().ok_or_else(|| Error::data(dir, "no autoencoder cell"))?.1;
        write_json(&dir.join("summary.json"), r)?;
        write_tool_table(&dir.join("reconstruction_mse.csv"), &r.mse)?;
        let p = pipeline(ctx);
        let (net, info) = (p.autoencoder()?, p.autoencoder_training()?);
        let figure = dir.join("reconstructions.png");
        draw_reconstructions(&p, &figure, |x| Ok(net.reconstruct(x)?))?;
        let trainer = match p.config.autoencoder.trainer {
            AeTrainer::HessianFree(_) => "Hessian-free",
            AeTrainer::Adam(_) => "Adam",
        };
        let [_, loss_png] = draw_training_curve(&dir.join("training_loss"), &info, trainer)?;
        let figures = vec![relative(dir, &figure), relative(dir, &loss_png)];
        Ok(Reduced {
            claims: vec![recovery_claim(r, trainer), unknown_claim(r)],
            figures,
            ..Reduced::default()
        })
    }
}

/// The SOM baseline (§3.5.1.1): 5 x 5 and 10 x 10 maps against the autoencoder.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct SomBaseline;

fn som_params(settings: &Settings, side: usize) -> SomParams {
    SomParams { rows: side, cols: side, epochs: if settings.quick { 5 } else { 20 }, ..SomParams::default() }
}

impl Experiment for SomBaseline {
    fn id(&self) -> &'static str {
        "som"
    }
    fn title(&self) -> &'static str {
        "self-organising-map features against the autoencoder (reconstruction error)"
    }
    fn depends_on(&self) -> &'static [&'static str] {
        &["fig3.13"]
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        if settings.quick { 30.0 } else { 300.0 }
    }
    fn cells(&self, _: &Settings) -> Result<Vec<Cell>> {
        Ok([5, 10].iter().map(|s| Cell { id: format!("som{s}x{s}"), params: json!({"side": s}) }).collect())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        let side = cell.params["side"]
            .as_u64()
            .ok_or_else(|| Error::data(&cell.id, format!("side is not a number: {}", cell.params["side"])))?
            as usize;
        let p = pipeline(ctx);
        let som = Som::train(&p.training_images()?, &som_params(ctx.settings, side))?;
        let mse = mse_of(&per_tool_mse(&p, |x| Ok(som.reconstruct(x)?))?);
        to_result(
            cell,
            &SomResult { mse, side, reference_vectors: som.reference_vectors().as_slice().to_vec() },
        )
    }
    fn reduce(&self, _: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        let out = dir.parent().unwrap_or(dir);
        let ae: AutoencoderResult = read_json(&out.join("fig3.13").join("summary.json"))?;
        let ae = ae.mse;
        let mut summary = json!({"autoencoder": {"per_tool": ae.per_tool, "trained_mse": ae.trained_mse, "untrained_mse": ae.untrained_mse}});
        let mut figures = Vec::new();
        let mut soms = Vec::new();
        for (cell, r) in typed_results::<SomResult>(results)? {
            let side = r.side;
            let path = dir.join(format!("reference_vectors_{side}x{side}.png"));
            draw_reference_vectors(&path, &r.reference_vectors, side)?;
            figures.push(relative(dir, &path));
            let m = &r.mse;
            summary[cell.id.as_str()] = json!({"side": side, "mse": {"per_tool": m.per_tool, "trained_mse": m.trained_mse, "untrained_mse": m.untrained_mse}});
            soms.push((side, r.mse));
        }
        write_json(&dir.join("summary.json"), &summary)?;
        Ok(Reduced { claims: vec![som_claim(&soms, &ae)], figures, ..Reduced::default() })
    }
}

fn relative(dir: &Path, path: &Path) -> PathBuf {
    let out = dir.parent().unwrap_or(dir);
    path.strip_prefix(out).map_or_else(|_| path.to_path_buf(), Path::to_path_buf)
}

fn write_tool_table(path: &Path, r: &Mse) -> Result<()> {
    let rows: Vec<Vec<String>> = TOOLS
        .iter()
        .map(|t| {
            let mse = r.per_tool.get(t.name()).map_or_else(|| "missing".into(), |m| m.to_string());
            vec![t.name().to_string(), is_trained(*t).to_string(), mse]
        })
        .collect();
    write_csv_text(path, &["tool", "trained", "mse"], &rows)
}

/// Image size of the camera (32 x 24, §3.3.3).
const W: usize = 32;
const H: usize = 24;
const ZOOM: usize = 4;

/// A grey picture of `cols x rows` images, each zoomed `ZOOM` times with a 2-pixel gap.
fn canvas(cols: usize, rows: usize) -> Picture {
    Picture::filled(cols * (W * ZOOM + 2), rows * (H * ZOOM + 2), 128)
}

/// Draws `image` (greys in [0, 1]) zoomed into cell `(col, row)` of a [`canvas`].
fn put(canvas: &mut Picture, col: usize, row: usize, image: &[f64]) {
    let (x0, y0) = (col * (W * ZOOM + 2), row * (H * ZOOM + 2));
    for y in 0..H * ZOOM {
        for x in 0..W * ZOOM {
            let v = image[(y / ZOOM) * W + x / ZOOM].clamp(0.0, 1.0);
            canvas.pixels[(y0 + y) * canvas.width + x0 + x] = (v * 255.0).round() as u8;
        }
    }
}

fn save(canvas: &Picture, path: &Path) -> Result<()> {
    write_atomic(path, &encode_png(canvas)?)
}

/// Rows: per tool, originals (top) and reconstructions (bottom) of 4 frames of one motion.
fn draw_reconstructions(
    p: &Pipeline<'_>,
    path: &Path,
    reconstruct: impl Fn(&Matrix) -> Result<Matrix>,
) -> Result<()> {
    let frames = 4;
    let mut canvas = canvas(frames, 2 * TOOLS.len());
    // Motion 37 of the protocol (non-grasping), frames 0, 9, 19, 29 (key poses, Figure 3.4).
    let motion = 37;
    for (k, &tool) in TOOLS.iter().enumerate() {
        let d = p.tool_data(tool, &[motion])?;
        let mut picked = Matrix::zeros(frames, d.pixels);
        for (i, f) in [0, 9, 19, 29].into_iter().enumerate() {
            let at = f.min(d.steps - 1) * d.pixels;
            picked.row_mut(i).copy_from_slice(&d.images[at..at + d.pixels]);
        }
        let rec = reconstruct(&picked)?;
        for i in 0..frames {
            put(&mut canvas, i, 2 * k, picked.row(i));
            put(&mut canvas, i, 2 * k + 1, rec.row(i));
        }
    }
    save(&canvas, path)
}

/// The autoencoder's training objective against wall time, from `training.json`'s history,
/// labelled with the `trainer`'s name.
fn draw_training_curve(stem: &Path, info: &Value, trainer: &str) -> Result<[PathBuf; 2]> {
    let points: Vec<(f64, f64)> = info["history"]
        .as_array()
        .map(|h| h.iter().filter_map(|p| Some((p["elapsed_s"].as_f64()?, p["loss"].as_f64()?))).collect())
        .unwrap_or_default();
    let plot = LinePlot {
        title: format!("autoencoder training by {trainer}"),
        x_label: "wall time [s]".into(),
        y_label: "objective (cross-entropy per image + weight cost)".into(),
        series: vec![Series { label: trainer.into(), points }],
    };
    line_plot(stem, &plot)
}

/// The SOM's reference vectors as images on its grid (Figure 3.14).
fn draw_reference_vectors(path: &Path, refs: &[f64], side: usize) -> Result<()> {
    let mut canvas = canvas(side, side);
    for (u, image) in refs.chunks(W * H).enumerate().take(side * side) {
        put(&mut canvas, u % side, u / side, image);
    }
    save(&canvas, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_misspelt_cell_field_is_an_error_naming_the_cell_file_and_field() {
        let cell = Cell { id: "som5x5".into(), params: json!({"side": 5}) };
        let r = json!({"per_tool": {"I": 0.01}, "trained_mse": 0.01, "untrained_mse": 0.02, "per_image": {}, "side": 5, "reference_vector": []});
        let err = typed_results::<SomResult>(&[(cell, r)]).unwrap_err().to_string();
        assert!(err.contains("som5x5.json") && err.contains("reference_vectors"), "{err}");
        let ae = Cell { id: "autoencoder".into(), params: json!({}) };
        let r = json!({"per_tool": {}, "trained_mse": 0.01, "untrained_mse": 0.02, "per_image": {}, "training_second": 3.0, "mean_image_baseline": {"per_tool": {}, "trained_mse": 0.1, "untrained_mse": 0.1, "per_image": {}}});
        let err = typed_results::<AutoencoderResult>(&[(ae, r)]).unwrap_err().to_string();
        assert!(err.contains("autoencoder.json") && err.contains("training_seconds"), "{err}");
    }

    /// Per-image errors of every tool: `trained` spread over I and T, `untrained` over the six
    /// others, in contiguous chunks in [`TOOLS`] order (so [`Mse::images`] gives them back).
    fn errors(trained: &[f64], untrained: &[f64]) -> Mse {
        let mut per_image = Vec::new();
        for (group, values) in [(true, trained), (false, untrained)] {
            let tools: Vec<ToolKind> = TOOLS.into_iter().filter(|&t| is_trained(t) == group).collect();
            let chunk = values.len().div_ceil(tools.len()).max(1);
            let mut chunks = values.chunks(chunk);
            per_image.extend(tools.into_iter().map(|t| (t, chunks.next().unwrap_or(&[]).to_vec())));
        }
        mse_of(&per_image)
    }

    /// `n` baseline-like errors around 0.1 (a fixed pattern) scaled by `by`.
    fn pattern(n: usize, by: f64) -> Vec<f64> {
        (0..n).map(|k| by * (0.1 + 0.01 * (k % 7) as f64)).collect()
    }

    fn ae_result(ae: Mse, baseline: Mse) -> AutoencoderResult {
        AutoencoderResult { mse: ae, training_seconds: 1.0, mean_image_baseline: baseline }
    }

    #[test]
    fn the_autoencoders_features_recover_the_camera_images() {
        let baseline = errors(&pattern(24, 1.0), &pattern(36, 1.0));
        assert_eq!(baseline.images(true), pattern(24, 1.0), "the groups come back in order");
        let row = |ae: Mse| recovery_claim(&ae_result(ae, baseline.clone()), "Adam");
        // A third of the baseline's error on every image: reproduced.
        let r = row(errors(&pattern(24, 0.3), &pattern(36, 0.3)));
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        assert!(r.ours.starts_with("MSE / mean-image MSE: trained 0.30, untrained 0.30"), "{}", r.ours);
        // 40 % less error on every image: significant, short of babble's half: partly.
        let r = row(errors(&pattern(24, 0.6), &pattern(36, 0.6)));
        assert_eq!(r.verdict, Verdict::Partly, "{}", r.test);
        // Trained tools recovered, untrained ones not (the old rule's "partly"): not reproduced.
        let r = row(errors(&pattern(24, 0.3), &pattern(36, 1.1)));
        assert_eq!(r.verdict, Verdict::NotReproduced, "{}", r.test);
        // No trained image: inconclusive.
        let r = recovery_claim(
            &ae_result(errors(&[], &pattern(36, 0.3)), errors(&[], &pattern(36, 1.0))),
            "Adam",
        );
        assert_eq!(r.verdict, Verdict::Inconclusive, "{}", r.test);
    }

    #[test]
    fn unknown_tools_are_recovered_as_well_as_trained_ones() {
        let baseline = errors(&pattern(40, 1.0), &pattern(40, 1.0));
        // Untrained errors `ratio` times the trained ones on average, spread by a heavy tail.
        let tail = [0.2, 0.2, 0.2, 0.2, 4.2];
        let ae = |ratio: f64| {
            let t = pattern(40, 0.3);
            let u: Vec<f64> = t.iter().enumerate().map(|(k, x)| ratio * x * tail[k % 5]).collect();
            errors(&t, &u)
        };
        let row = |ae: Mse, baseline: &Mse| unknown_claim(&ae_result(ae, baseline.clone()));
        // Untrained errors 1.2 times the trained ones, image by image: reproduced.
        let t = pattern(40, 0.3);
        let scaled = |by: f64| t.iter().map(|x| by * x).collect::<Vec<f64>>();
        let r = row(errors(&t, &scaled(1.2)), &baseline);
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        assert!(r.rule.starts_with("only if the trained tools' images are recovered"), "{}", r.rule);
        // 1.35 times on average, with a heavy tail: the bootstrap's p = 0.086 (2000 resamples,
        // seed 20), its 95 % interval reaching past a ratio of 2: partly.
        let e = unknown_evidence(&ae(1.35));
        assert!(e.effect > 0.0 && (0.05..0.10).contains(&e.p) && e.ci.is_some_and(|c| c.low < 0.0), "{e:?}");
        assert_eq!(unknown_verdict(&ae(1.35), &baseline), Verdict::Partly);
        // Three times the trained error: not reproduced.
        assert_eq!(row(errors(&t, &scaled(3.0)), &baseline).verdict, Verdict::NotReproduced);
        // As well as trained tools, but the trained tools are not recovered: not reproduced.
        let poor = pattern(40, 0.9);
        let poor_u: Vec<f64> = poor.iter().map(|x| 1.2 * x).collect();
        assert_eq!(row(errors(&poor, &poor_u), &baseline).verdict, Verdict::NotReproduced);
        // No untrained image: inconclusive.
        assert_eq!(row(errors(&t, &[]), &baseline).verdict, Verdict::Inconclusive);
    }

    #[test]
    fn the_autoencoder_recovers_images_better_than_every_som() {
        // Ten images whose SOM-minus-autoencoder differences have ranks 1..10, the SOM better on
        // ranks 1, 2 and 10: W+ = 42, z = 1.478, one-sided p = 0.070 (scipy.stats.wilcoxon).
        let ae_values = vec![0.05; 10];
        let signs = [-1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -1.0];
        let close: Vec<f64> =
            signs.iter().enumerate().map(|(k, s)| 0.05 + s * 0.001 * (k + 1) as f64).collect();
        let ae = errors(&ae_values, &ae_values);
        let som = |trained: &[f64], untrained: &[f64]| errors(trained, untrained);
        let worse = vec![0.1; 10];
        let r = som_claim(&[(5, som(&worse, &worse)), (10, som(&worse, &worse))], &ae);
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        assert!(
            r.test.starts_with("5x5 trained: Wilcoxon") && r.test.contains("; 10x10 untrained: "),
            "{}",
            r.test
        );
        let e = paired_evidence(&close, &ae_values, 0.0, "Wilcoxon");
        assert!((e.p - 0.0697).abs() < 1e-3, "{e:?}");
        let r = som_claim(&[(5, som(&worse, &worse)), (10, som(&worse, &close))], &ae);
        assert_eq!(r.verdict, Verdict::Partly, "{}", r.test);
        // The 10x10 SOM as good as the autoencoder on the untrained tools: not reproduced.
        let r = som_claim(&[(5, som(&worse, &worse)), (10, som(&worse, &ae_values))], &ae);
        assert_eq!(r.verdict, Verdict::NotReproduced, "{}", r.test);
        // No SOM: inconclusive.
        assert_eq!(som_claim(&[], &ae).verdict, Verdict::Inconclusive);
    }

    #[test]
    fn training_curve_is_drawn_from_the_training_history() {
        let dir = tempfile::tempdir().unwrap();
        let info = json!({"history": [
            {"elapsed_s": 1.0, "loss": 90.0},
            {"elapsed_s": 2.0, "loss": 60.0},
            {"elapsed_s": 3.5, "loss": 45.0},
        ]});
        let [svg, png] =
            draw_training_curve(&dir.path().join("training_loss"), &info, "Hessian-free").unwrap();
        assert!(png.exists() && std::fs::metadata(&png).unwrap().len() > 0);
        let text = std::fs::read_to_string(svg).unwrap();
        assert!(text.contains("Hessian-free"), "the legend names the optimiser");
    }
}
