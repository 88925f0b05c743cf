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
//! scores it by the numbers.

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
    Cell, Claim, Context, Experiment, Reduced, Settings, Verdict, to_result, typed_results,
};
use crate::toolbody::{AeTrainer, Pipeline, is_trained};

use super::fig3_12::config;

/// The chapter-3 pipeline of a run.
fn pipeline<'a>(ctx: &Context<'a>) -> Pipeline<'a> {
    Pipeline::new(config(ctx.settings), ctx.cache, ctx.progress)
}

/// Tools scored: every tool of the tabletop world (bare hand, I, T, L, reverse L, J, "|-", C).
const TOOLS: [ToolKind; 8] = ToolKind::ALL;

/// Per-tool reconstruction MSE with `reconstruct`.
fn per_tool_mse(
    p: &Pipeline<'_>,
    reconstruct: impl Fn(&Matrix) -> Result<Matrix>,
) -> Result<Vec<(ToolKind, f64)>> {
    TOOLS
        .iter()
        .map(|&t| {
            let images = p.tool_images(t)?;
            let rec = reconstruct(&images)?;
            Ok((t, babble_nn::autoencoder::mean_squared_error(&images, &rec)))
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
}

fn mse_of(per_tool: &[(ToolKind, f64)]) -> Mse {
    let mean = |trained: bool| {
        let v: Vec<f64> = per_tool.iter().filter(|(t, _)| is_trained(*t) == trained).map(|p| p.1).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let per_tool = per_tool.iter().map(|(t, m)| (t.name().to_string(), *m)).collect();
    Mse { per_tool, trained_mse: mean(true), untrained_mse: mean(false) }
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
        let (tr, un) = (r.mse.trained_mse, r.mse.untrained_mse);
        let (rt, ru) = (tr / r.mean_image_baseline.trained_mse, un / r.mean_image_baseline.untrained_mse);
        let recovers = |x: f64| x <= 0.5;
        let recovery = Claim {
            claim: "the autoencoder's 15 features recover the camera images".into(),
            thesis: "qualitative (Fig. 3.13: images recovered)".into(),
            ours: format!("MSE / mean-image MSE: trained {rt:.2}, untrained {ru:.2}; {trainer} training {:.0} s", r.training_seconds),
            verdict: if recovers(rt) && recovers(ru) { Verdict::Reproduced } else if recovers(rt) { Verdict::Partly } else { Verdict::NotReproduced },
            rule: "reproduced if MSE <= 0.5 x the mean-image baseline on trained and untrained tools; partly if on trained only".into(),
            test: "none (a level against the mean-image baseline)".into(),
        };
        let unknown = Claim {
            claim: "unknown tools are recovered as well as trained ones".into(),
            thesis: "qualitative (Fig. 3.16: unknown tool shapes recovered)".into(),
            ours: format!("MSE per pixel: trained {tr:.5}, untrained {un:.5}"),
            verdict: if !recovers(rt) { Verdict::NotReproduced } else if un <= 2.0 * tr { Verdict::Reproduced } else { Verdict::Partly },
            rule: "only if the images are recovered at all (row above); then reproduced if untrained MSE <= 2 x trained MSE, else partly".into(),
            test: "none (a ratio of two MSEs)".into(),
        };
        let figures = vec![relative(dir, &figure), relative(dir, &loss_png)];
        Ok(Reduced { claims: vec![recovery, unknown], figures, ..Reduced::default() })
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
        let mut summary = json!({"autoencoder": ae.clone()});
        let mut figures = Vec::new();
        let mut worst_margin = f64::INFINITY;
        let mut ours = Vec::new();
        for (cell, r) in typed_results::<SomResult>(results)? {
            let side = r.side;
            let path = dir.join(format!("reference_vectors_{side}x{side}.png"));
            draw_reference_vectors(&path, &r.reference_vectors, side)?;
            figures.push(relative(dir, &path));
            worst_margin = worst_margin
                .min(r.mse.trained_mse / ae.trained_mse)
                .min(r.mse.untrained_mse / ae.untrained_mse);
            ours.push(format!(
                "SOM {side}x{side}: trained {:.5}, untrained {:.5}",
                r.mse.trained_mse, r.mse.untrained_mse
            ));
            summary[cell.id.as_str()] = json!({"side": side, "mse": r.mse});
        }
        write_json(&dir.join("summary.json"), &summary)?;
        let verdict = if worst_margin > 1.0 { Verdict::Reproduced } else { Verdict::NotReproduced };
        let claim = Claim {
            claim: "the autoencoder's features recover images better than an SOM's".into(),
            thesis: "qualitative (§3.5.1.2: SOM blurs the object)".into(),
            ours: format!(
                "{}; autoencoder: trained {:.5}, untrained {:.5}",
                ours.join("; "),
                ae.trained_mse,
                ae.untrained_mse
            ),
            verdict,
            rule: "reproduced if every SOM's MSE exceeds the autoencoder's on trained and on untrained tools"
                .into(),
            test: "none (MSEs of single trained models)".into(),
        };
        Ok(Reduced { claims: vec![claim], figures, ..Reduced::default() })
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
        let r = json!({"per_tool": {"I": 0.01}, "trained_mse": 0.01, "untrained_mse": 0.02, "side": 5, "reference_vector": []});
        let err = typed_results::<SomResult>(&[(cell, r)]).unwrap_err().to_string();
        assert!(err.contains("som5x5.json") && err.contains("reference_vectors"), "{err}");
        let ae = Cell { id: "autoencoder".into(), params: json!({}) };
        let r = json!({"per_tool": {}, "trained_mse": 0.01, "untrained_mse": 0.02, "training_second": 3.0, "mean_image_baseline": {"per_tool": {}, "trained_mse": 0.1, "untrained_mse": 0.1}});
        let err = typed_results::<AutoencoderResult>(&[(ae, r)]).unwrap_err().to_string();
        assert!(err.contains("autoencoder.json") && err.contains("training_seconds"), "{err}");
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
