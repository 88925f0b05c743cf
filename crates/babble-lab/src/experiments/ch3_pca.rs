//! Figures 3.5 and 3.7 (§3.4.1.1, §3.4.2): PCA of the initial states inferred by eq. 3.4 from
//! an initial state and a target image, against PCA of the autoencoder's features of the
//! target image, for trained and untrained tools.
//!
//! * `fig3.5`: `Cs(0)` (activations) of the grasping motions with the target image at
//!   `st = 8` (the hand touching the tool), coloured by grasping position (touch 0..3);
//!   plotted PC1-PC2 of `Cs(0)` and PC1-PC3 of the features (Table 3.3).
//! * `fig3.7`: `Ce(0)` of grasping and non-grasping motions with `st = 30`, coloured by grasp
//!   state; plotted PC1-PC4 of `Ce(0)` and PC1-PC6 of the features (Table 3.3).
//!
//! Cluster score (labels used only to score): nearest-centroid accuracy in the two plotted
//! components, `acc = (1/N) Σ_k [argmin_c ‖z_k − μ_c‖ = label_k]`, with the centroids `μ_c` of
//! all points (resubstitution), for the network's codes and for the raw image features; the
//! thesis claims the recurrent codes separate better. Chance is the largest class's share.

use std::path::{Path, PathBuf};

use babble_nn::matrix::Matrix;
use babble_nn::pca::Pca;
use babble_table::ToolKind;
use plotters::prelude::*;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::output::write_json;
use crate::reproduce::{Cell, Claim, Context, Experiment, Reduced, Settings, Verdict};
use crate::toolbody::data::feature_dims;
use crate::toolbody::{Goal, Modulator, Pipeline, infer_motion};

use super::fig3_12::{TOOLS, config};

/// Which figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Which {
    GraspPosition,
    GraspState,
}

impl Which {
    fn st(self) -> usize {
        match self {
            Which::GraspPosition => 8,
            Which::GraspState => 30,
        }
    }
    /// Plotted components (0-based) of the codes and of the features (Table 3.3).
    fn components(self) -> ([usize; 2], [usize; 2]) {
        match self {
            Which::GraspPosition => ([0, 1], [0, 2]),
            Which::GraspState => ([0, 3], [0, 5]),
        }
    }
    fn id(self) -> &'static str {
        match self {
            Which::GraspPosition => "fig3.5",
            Which::GraspState => "fig3.7",
        }
    }
}

/// One inferred motion's code and labels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Point {
    tool: ToolKind,
    touch: usize,
    grasp: bool,
    cs0: Vec<f64>,
    ce0: Vec<f64>,
    features: Vec<f64>,
}

fn run_tool(ctx: &Context<'_>, which: Which, tool: ToolKind) -> Result<Vec<Point>> {
    let mut c = config(ctx.settings);
    c.generation.st = which.st();
    let pipeline = Pipeline::new(c.clone(), ctx.cache, ctx.progress);
    let ae = pipeline.autoencoder()?;
    let teaching = pipeline.teaching(&ae)?;
    let net = pipeline.modulated(&teaching, Modulator::Ce, 0)?;
    let mut indices = c.test_indices();
    if which == Which::GraspState {
        indices.extend(c.test_indices().iter().map(|i| i - 64));
    }
    let data = pipeline.tool_data(tool, &indices)?;
    let f = data.features(&ae)?;
    (0..data.len())
        .into_par_iter()
        .map(|k| {
            let seq = data.sequence(k, &f);
            let st = which.st();
            let target = seq.row(st - 1)[feature_dims()].to_vec();
            let goal = Goal::new(seq.row(0).to_vec(), target.clone(), st, data.steps)?;
            let trial = infer_motion(&net.model, &net.params, &goal, &c.generation)?;
            let act: Vec<f64> = trial.code.iter().map(|u| 1.0 / (1.0 + (-u).exp())).collect();
            let m = data.motions[k];
            Ok(Point {
                tool,
                touch: m.touch,
                grasp: m.grasp,
                cs0: act[..5].to_vec(),
                ce0: act[5..].to_vec(),
                features: target,
            })
        })
        .collect()
}

/// Nearest-centroid accuracy of `labels` for the rows of `z` (module doc).
pub fn nearest_centroid_accuracy(z: &[[f64; 2]], labels: &[usize]) -> f64 {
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
    let hits = z.iter().zip(labels).filter(|(p, l)| nearest(p) == **l).count();
    hits as f64 / z.len().max(1) as f64
}

/// Projects `rows` on components `pcs`; returns the points and their contribution ratios.
fn project(rows: &[Vec<f64>], pcs: [usize; 2]) -> Result<(Vec<[f64; 2]>, [f64; 2])> {
    let d = rows.first().map_or(0, Vec::len);
    let m =
        Matrix::from_vec(rows.len(), d, rows.concat()).ok_or_else(|| Error::data("pca", "ragged codes"))?;
    let pca = Pca::fit(&m)?;
    let k = pcs[1] + 1;
    let z = pca.project(&m, k.min(d))?;
    let ratios = pca.contribution_ratios();
    let get = |r: usize, c: usize| if c < z.cols() { z[(r, c)] } else { 0.0 };
    let pts = (0..z.rows()).map(|r| [get(r, pcs[0]), get(r, pcs[1])]).collect();
    let rat = [ratios.get(pcs[0]).copied().unwrap_or(0.0), ratios.get(pcs[1]).copied().unwrap_or(0.0)];
    Ok((pts, rat))
}

fn chance(labels: &[usize]) -> f64 {
    let classes = labels.iter().max().map_or(0, |m| m + 1);
    let best = (0..classes).map(|c| labels.iter().filter(|&&l| l == c).count()).max().unwrap_or(0);
    best as f64 / labels.len().max(1) as f64
}

fn reduce(which: Which, results: &[(Cell, Value)], dir: &Path, quick: bool) -> Result<Reduced> {
    let points: Vec<Point> = results
        .iter()
        .map(|(c, r)| {
            serde_json::from_value::<Vec<Point>>(r["points"].clone())
                .map_err(|e| Error::data(&c.id, e.to_string()))
        })
        .collect::<Result<Vec<_>>>()?
        .concat();
    let labels: Vec<usize> = points
        .iter()
        .map(|p| if which == Which::GraspPosition { p.touch } else { usize::from(p.grasp) })
        .collect();
    let codes: Vec<Vec<f64>> = points
        .iter()
        .map(|p| if which == Which::GraspPosition { p.cs0.clone() } else { p.ce0.clone() })
        .collect();
    let feats: Vec<Vec<f64>> = points.iter().map(|p| p.features.clone()).collect();
    let (pc_code, pc_feat) = which.components();
    let (zc, rc) = project(&codes, pc_code)?;
    let (zf, rf) = project(&feats, pc_feat)?;
    let (ac, af) = (nearest_centroid_accuracy(&zc, &labels), nearest_centroid_accuracy(&zf, &labels));
    let trained: Vec<bool> = points.iter().map(|p| super::fig3_12::is_trained(p.tool)).collect();
    let code_name = if which == Which::GraspPosition { "cs0" } else { "ce0" };
    let summary = json!({
        "points": points.len(),
        "label": if which == Which::GraspPosition { "grasp position (touch 0..3)" } else { "grasp state" },
        "st": which.st(),
        format!("{code_name}_components"): [pc_code[0] + 1, pc_code[1] + 1],
        format!("{code_name}_contribution"): rc,
        format!("{code_name}_nearest_centroid_accuracy"): ac,
        "features_components": [pc_feat[0] + 1, pc_feat[1] + 1],
        "features_contribution": rf,
        "features_nearest_centroid_accuracy": af,
        "chance": chance(&labels),
    });
    write_json(&dir.join("summary.json"), &summary)?;
    let a = dir.join(format!("{}_{code_name}.png", which.id().replace('.', "_")));
    let b = dir.join(format!("{}_features.png", which.id().replace('.', "_")));
    scatter(
        &a,
        &format!("{}: {code_name} PC{}-PC{}", which.id(), pc_code[0] + 1, pc_code[1] + 1),
        &zc,
        &labels,
        &trained,
    )?;
    scatter(
        &b,
        &format!("{}: AE features PC{}-PC{}", which.id(), pc_feat[0] + 1, pc_feat[1] + 1),
        &zf,
        &labels,
        &trained,
    )?;
    let what = if which == Which::GraspPosition { "grasping positions" } else { "grasp states" };
    let claim = Claim {
        claim: format!("the network's {code_name} separates {what} better than the image features"),
        thesis: format!("qualitative ({}: clusters in the RNN code, mixed in the DNN features)", which.id()),
        ours: format!(
            "nearest-centroid accuracy: {code_name} {:.0} %, features {:.0} %, chance {:.0} % ({} motions) [{}]",
            100.0 * ac,
            100.0 * af,
            100.0 * chance(&labels),
            points.len(),
            if quick { "quick" } else { "full" }
        ),
        verdict: if ac > af && ac > chance(&labels) { Verdict::Reproduced } else { Verdict::NotReproduced },
        rule: "reproduced if the code's accuracy in its plotted PCs beats the features' and chance".into(),
    };
    let rel = |p: &Path| {
        p.strip_prefix(dir.parent().unwrap_or(dir)).map_or_else(|_| p.to_path_buf(), Path::to_path_buf)
    };
    Ok(Reduced { claims: vec![claim], figures: vec![rel(&a), rel(&b)] })
}

/// The font every babble plot uses (plot.rs registers the same file under the same name).
const FONT: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // Registering the shipped font cannot fail in a way worth reporting: on failure the
        // plot reports FontUnavailable with its path.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

const COLOURS: [RGBColor; 4] =
    [RGBColor(220, 50, 47), RGBColor(38, 139, 210), RGBColor(133, 153, 0), RGBColor(211, 54, 130)];

/// A scatter plot: colour = label, filled = trained tool, ring = untrained tool.
fn scatter(path: &Path, title: &str, z: &[[f64; 2]], labels: &[usize], trained: &[bool]) -> Result<PathBuf> {
    let err = |e: &dyn std::fmt::Display| Error::Plot { path: path.to_path_buf(), reason: e.to_string() };
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for p in z {
        (x0, x1, y0, y1) = (x0.min(p[0]), x1.max(p[0]), y0.min(p[1]), y1.max(p[1]));
    }
    let pad = |a: f64, b: f64| ((b - a).abs() * 0.1).max(1e-6);
    let (px, py) = (pad(x0, x1), pad(y0, y1));
    register_font();
    let mut rgb = vec![0u8; 640 * 480 * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (640, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(x0 - px..x1 + px, y0 - py..y1 + py)
            .map_err(|e| err(&e))?;
        chart.configure_mesh().draw().map_err(|e| err(&e))?;
        for ((p, &l), &t) in z.iter().zip(labels).zip(trained) {
            let c = COLOURS[l % COLOURS.len()];
            let style = if t { c.filled() } else { c.stroke_width(2) };
            chart.draw_series(std::iter::once(Circle::new((p[0], p[1]), 4, style))).map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    let png = crate::plot::encode_png(&rgb, 640, 480, png::ColorType::Rgb).map_err(|e| err(&e))?;
    crate::output::write_atomic(path, &png)?;
    Ok(path.to_path_buf())
}

fn cells() -> Vec<Cell> {
    TOOLS
        .iter()
        .map(|t| Cell {
            id: format!("tool/{}", crate::toolbody::artefacts::tool_slug(*t)),
            params: json!({"tool": t}),
        })
        .collect()
}

fn run(ctx: &Context<'_>, which: Which, cell: &Cell) -> Result<Value> {
    let tool: ToolKind = serde_json::from_value(cell.params["tool"].clone())
        .map_err(|e| Error::data(&cell.id, e.to_string()))?;
    Ok(json!({"tool": tool, "points": run_tool(ctx, which, tool)?}))
}

/// Figure 3.5: `Cs(0)` by grasping position.
#[derive(Debug, Clone, Copy, Default)]
pub struct Fig3_5;

impl Experiment for Fig3_5 {
    fn id(&self) -> &'static str {
        "fig3.5"
    }
    fn title(&self) -> &'static str {
        "PCA of the inferred Cs(0) by grasping position (st = 8), against the image features"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        if settings.quick { 30.0 } else { 1000.0 }
    }
    fn cells(&self, _: &Settings) -> Result<Vec<Cell>> {
        Ok(cells())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        run(ctx, Which::GraspPosition, cell)
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        reduce(Which::GraspPosition, results, dir, ctx.settings.quick)
    }
}

/// Figure 3.7: `Ce(0)` by grasp state.
#[derive(Debug, Clone, Copy, Default)]
pub struct Fig3_7;

impl Experiment for Fig3_7 {
    fn id(&self) -> &'static str {
        "fig3.7"
    }
    fn title(&self) -> &'static str {
        "PCA of the inferred Ce(0) by grasp state (st = 30), against the image features"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        if settings.quick { 40.0 } else { 2000.0 }
    }
    fn cells(&self, _: &Settings) -> Result<Vec<Cell>> {
        Ok(cells())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        run(ctx, Which::GraspState, cell)
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        reduce(Which::GraspState, results, dir, ctx.settings.quick)
    }
}
