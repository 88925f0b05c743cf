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
//! Cluster score ([`super::ch3_common`], labels used only to score): nearest-centroid accuracy
//! in the two plotted components, for the network's codes and for the raw image features; the
//! thesis claims the recurrent codes separate better. The codes are the cached
//! [`Pipeline::trials`] of the test motions (shared with Figures 3.8-3.12).

use std::path::Path;

use babble_table::{Motion, ToolKind};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::output::write_json;
use crate::reproduce::{Cell, Context, Experiment, Reduced, Settings, to_result, typed_results};
use crate::toolbody::{Pipeline, TargetImage};

use super::ch3_common::{
    Scatter, cell_tool, chance, cluster_claim, nearest_centroid_accuracy, project, relative, scatter,
    tool_cells,
};
use super::fig3_12::config;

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
    let c = config(ctx.settings);
    let pipeline = Pipeline::new(c.clone(), ctx.cache, ctx.progress);
    let indices = if which == Which::GraspState { c.test_pairs() } else { c.test_indices() };
    let trials = pipeline.trials(tool, &indices, which.st(), TargetImage::Recorded)?;
    let all = Motion::all_for(tool);
    trials
        .iter()
        .map(|t| {
            let m =
                all.get(t.motion).ok_or_else(|| Error::data(tool.name(), format!("motion {}", t.motion)))?;
            let act = t.activations();
            Ok(Point {
                tool,
                touch: m.touch,
                grasp: m.grasp,
                cs0: act[..5].to_vec(),
                ce0: act[5..].to_vec(),
                features: t.target_features.clone(),
            })
        })
        .collect()
}

fn reduce(which: Which, results: &[(Cell, Value)], dir: &Path, quick: bool) -> Result<Reduced> {
    let points: Vec<Point> =
        typed_results::<CellResult>(results)?.into_iter().flat_map(|(_, r)| r.points).collect();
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
    let trained: Vec<bool> = points.iter().map(|p| crate::toolbody::is_trained(p.tool)).collect();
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
    let classes: &[&str] = if which == Which::GraspPosition {
        &["touch 0", "touch 1", "touch 2", "touch 3"]
    } else {
        &["no grasp", "grasp"]
    };
    let title =
        |what: &str, pcs: [usize; 2]| format!("{}: {what} PC{}-PC{}", which.id(), pcs[0] + 1, pcs[1] + 1);
    let mut plot = Scatter {
        title: title(code_name, pc_code),
        points: &zc,
        labels: &labels,
        filled: &trained,
        classes,
        tags: &[],
    };
    scatter(&a, &plot)?;
    plot.title = title("AE features", pc_feat);
    plot.points = &zf;
    scatter(&b, &plot)?;
    let what = if which == Which::GraspPosition { "grasping positions" } else { "grasp states" };
    let claim = cluster_claim(
        (
            format!("the network's {code_name} separates {what} better than the image features"),
            format!("qualitative ({}: clusters in the RNN code, mixed in the DNN features)", which.id()),
            format!(
                "nearest-centroid accuracy: {code_name} {:.0} %, features {:.0} %, chance {:.0} % ({} motions) [{}]",
                100.0 * ac,
                100.0 * af,
                100.0 * chance(&labels),
                points.len(),
                if quick { "quick" } else { "full" }
            ),
        ),
        &zc,
        &zf,
        &labels,
    );
    Ok(Reduced {
        claims: vec![claim],
        figures: vec![relative(dir, &a), relative(dir, &b)],
        ..Reduced::default()
    })
}

/// A cell's result (`cells/tool__<tool>.json`) for Figures 3.5 and 3.7, read back typed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct CellResult {
    /// The cell's tool.
    tool: ToolKind,
    /// Its test motions' codes and labels.
    points: Vec<Point>,
}

fn run(ctx: &Context<'_>, which: Which, cell: &Cell) -> Result<Value> {
    let tool = cell_tool(cell)?;
    to_result(cell, &CellResult { tool, points: run_tool(ctx, which, tool)? })
}

/// Figure 3.5: `Cs(0)` by grasping position.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Fig3_5;

impl Experiment for Fig3_5 {
    fn id(&self) -> &'static str {
        "fig3.5"
    }
    fn title(&self) -> &'static str {
        "PCA of the inferred Cs(0) by grasping position (st = 8), against the image features"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        if settings.quick { 30.0 } else { 60.0 }
    }
    fn shared_seconds(&self, settings: &Settings) -> Vec<(&'static str, f64)> {
        super::ch3_common::pipeline_seconds(settings)
    }
    fn cells(&self, _: &Settings) -> Result<Vec<Cell>> {
        Ok(tool_cells())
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
pub(crate) struct Fig3_7;

impl Experiment for Fig3_7 {
    fn id(&self) -> &'static str {
        "fig3.7"
    }
    fn title(&self) -> &'static str {
        "PCA of the inferred Ce(0) by grasp state (st = 30), against the image features"
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        if settings.quick { 40.0 } else { 120.0 }
    }
    fn shared_seconds(&self, settings: &Settings) -> Vec<(&'static str, f64)> {
        super::ch3_common::pipeline_seconds(settings)
    }
    fn cells(&self, _: &Settings) -> Result<Vec<Cell>> {
        Ok(tool_cells())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        run(ctx, Which::GraspState, cell)
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        reduce(Which::GraspState, results, dir, ctx.settings.quick)
    }
}
