//! Figure 3.8 (§3.4.3): the body modulation seen in the body model's slow context — the `Cs(t)`
//! trajectories of a generated grasping motion and of its non-grasping twin (the same
//! joint-angle motion, Figure 3.4) branch apart after the hand touches the tool (the thesis:
//! "approximately 8 steps").
//!
//! For each tool and each grasping test motion, the cached [`Pipeline::trials`] (target image at
//! `st = 30`) give the inferred codes of the motion and of its twin; each code generates its
//! motion closed loop (eq. 2.3) and the activations `Cs(t)`, `t = 0..29`, are kept. The twins'
//! distance is `d(t) = ‖Cs_g(t) − Cs_n(t)‖` (Euclidean over the 5 Cs activations) and their
//! **branching step** is the first `t ≥ 1` with `d(t) > d(0) + τ`, `τ = 0.05` ([`BRANCH_DELTA`],
//! babble's choice: a twentieth of the activations' range; the inferred twins may start apart,
//! so the rise is measured from `d(0)`). Steps are 0-based samples (sample `t` is row `t`).
//!
//! The same is measured from the training codes of the teaching pairs (I, T: a grasping
//! motion's row shares `Cs(0)` with its twin's, only `Ce(0)` differs, so `d(0) = 0`), which
//! isolates what the modulation does. The plot is PCA of every `Cs(t)` state of the inferred
//! pairs, PC2-PC3 (Table 3.3), for one pair as in the thesis, plus the mean `d(t)`.

use std::path::Path;

use babble_nn::matrix::Matrix;
use babble_nn::mtrnn::{InitialState, MtrnnModel, MtrnnParams, generate};
use babble_table::ToolKind;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::output::{write_csv_text, write_json};
use crate::plot::{LinePlot, Series, line_plot};
use crate::reproduce::{Cell, Claim, Context, Experiment, Reduced, Settings, Verdict};
use crate::toolbody::{Modulator, Pipeline, TargetImage, TrialRecord};

use super::ch3_common::{cell_tool, component, pca_scores, relative, tool_cells};
use super::fig3_12::config;

/// Rise of the twins' `Cs` distance over its start that counts as branching (module doc).
pub const BRANCH_DELTA: f64 = 0.05;
/// The thesis's branching step (§3.4.3, "approximately 8 steps").
pub const THESIS_BRANCH_STEP: f64 = 8.0;

/// A grasping motion and its twin: their `Cs(t)` trajectories (`steps x 5`, row-major).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pair {
    /// The tool.
    pub tool: ToolKind,
    /// The grasping motion's index in `Motion::all_for`.
    pub motion: usize,
    /// `Cs(t)` of the grasping motion.
    pub grasping: Vec<Vec<f64>>,
    /// `Cs(t)` of its non-grasping twin.
    pub non_grasping: Vec<Vec<f64>>,
    /// First grasped sample of the executed grasping motion.
    pub grasped_at: Option<usize>,
}

impl Pair {
    /// `d(t)` (module doc).
    pub fn distances(&self) -> Vec<f64> {
        self.grasping.iter().zip(&self.non_grasping).map(|(a, b)| euclid(a, b)).collect()
    }
}

fn euclid(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt()
}

/// The branching step of distances `d` (module doc); `None` if they never rise by `delta`.
pub fn branch_step(d: &[f64], delta: f64) -> Option<usize> {
    let d0 = *d.first()?;
    (1..d.len()).find(|&t| d[t] > d0 + delta)
}

/// The `Cs` activations over the motion generated from `init` and `x0`.
fn cs_trajectory(
    model: &MtrnnModel,
    params: &MtrnnParams,
    init: InitialState<'_>,
    x0: &[f64],
    steps: usize,
) -> Result<Vec<Vec<f64>>> {
    let cs = model.group_by_name("cs")?;
    let ctx = model
        .contexts()
        .iter()
        .find(|g| g.group == cs)
        .map(|g| g.ctx.clone())
        .ok_or_else(|| Error::data("network", "no slow-context group `cs`"))?;
    let g = generate(model, params, init, x0, steps)?;
    Ok((0..steps).map(|t| g.contexts.row(t)[ctx.clone()].to_vec()).collect())
}

fn trial_trajectory(model: &MtrnnModel, params: &MtrnnParams, t: &TrialRecord) -> Result<Vec<Vec<f64>>> {
    let out: Matrix = t.output_matrix()?;
    cs_trajectory(model, params, InitialState::Code(&t.code), out.row(0), out.rows())
}

fn run(ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
    let tool = cell_tool(cell)?;
    let c = config(ctx.settings);
    let pipeline = Pipeline::new(c.clone(), ctx.cache, ctx.progress);
    let ae = pipeline.autoencoder()?;
    let teaching = pipeline.teaching(&ae)?;
    let net = pipeline.modulated(&teaching, Modulator::Ce, 0)?;
    let trials = pipeline.trials(tool, &c.test_pairs(), c.generation.st, TargetImage::Recorded)?;
    let n = c.test_indices().len();
    let pairs = (0..n.min(trials.len().saturating_sub(n)))
        .map(|k| {
            Ok(Pair {
                tool,
                motion: trials[k].motion,
                grasping: trial_trajectory(&net.model, &net.params, &trials[k])?,
                non_grasping: trial_trajectory(&net.model, &net.params, &trials[k + n])?,
                grasped_at: trials[k].grasped_at,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    // The teaching pairs cover every trained tool; the first trained tool's cell measures them.
    let training = if c.trained_tools.first() == Some(&tool) {
        training_branches(&net.model, &net.params, &teaching)?
    } else {
        Vec::new()
    };
    Ok(json!({"tool": tool, "pairs": pairs, "training_branch_steps": training}))
}

/// Branching steps of every teaching pair generated from its training codes (module doc).
fn training_branches(
    model: &MtrnnModel,
    params: &MtrnnParams,
    teaching: &crate::toolbody::artefacts::Teaching,
) -> Result<Vec<Option<usize>>> {
    let ms = &teaching.motions;
    let mut out = Vec::new();
    for (g, m) in ms.iter().enumerate().filter(|(_, m)| m.grasp) {
        let Some(n) = ms.iter().position(|b| *b == babble_table::Motion { grasp: false, ..*m }) else {
            continue;
        };
        let seq = |r: usize| &teaching.sequences[r];
        let a = cs_trajectory(model, params, InitialState::Sequence(g), seq(g).row(0), seq(g).rows())?;
        let b = cs_trajectory(model, params, InitialState::Sequence(n), seq(n).row(0), seq(n).rows())?;
        let d: Vec<f64> = a.iter().zip(&b).map(|(x, y)| euclid(x, y)).collect();
        out.push(branch_step(&d, BRANCH_DELTA));
    }
    Ok(out)
}

fn mean_step(steps: &[Option<usize>]) -> (f64, usize) {
    let found: Vec<f64> = steps.iter().flatten().map(|&s| s as f64).collect();
    let mean = if found.is_empty() { f64::NAN } else { found.iter().sum::<f64>() / found.len() as f64 };
    (mean, found.len())
}

fn reduce(results: &[(Cell, Value)], dir: &Path, quick: bool) -> Result<Reduced> {
    let mut pairs: Vec<Pair> = Vec::new();
    let mut training: Vec<Option<usize>> = Vec::new();
    for (c, r) in results {
        let p: Vec<Pair> =
            serde_json::from_value(r["pairs"].clone()).map_err(|e| Error::data(&c.id, e.to_string()))?;
        let t: Vec<Option<usize>> = serde_json::from_value(r["training_branch_steps"].clone())
            .map_err(|e| Error::data(&c.id, e.to_string()))?;
        pairs.extend(p);
        training.extend(t);
    }
    let steps: Vec<Option<usize>> = pairs.iter().map(|p| branch_step(&p.distances(), BRANCH_DELTA)).collect();
    let (mean, found) = mean_step(&steps);
    let (train_mean, train_found) = mean_step(&training);
    let grasped: Vec<Option<usize>> = pairs.iter().map(|p| p.grasped_at).collect();
    let (grasp_mean, n_grasped) = mean_step(&grasped);
    let states: Vec<Vec<f64>> =
        pairs.iter().flat_map(|p| p.grasping.iter().chain(&p.non_grasping).cloned()).collect();
    let (z, ratios) = pca_scores(&states)?;
    let summary = json!({
        "pairs": pairs.len(),
        "branch_delta": BRANCH_DELTA,
        "branch_rule": "first t >= 1 with |Cs_g(t) - Cs_n(t)| > |Cs_g(0) - Cs_n(0)| + delta (0-based samples)",
        "mean_branch_step": mean,
        "pairs_branching": found,
        "branch_steps": steps,
        "training_codes_mean_branch_step": train_mean,
        "training_pairs_branching": train_found,
        "training_pairs": training.len(),
        "mean_grasped_at": grasp_mean,
        "pairs_grasped": n_grasped,
        "thesis_branch_step": THESIS_BRANCH_STEP,
        "plotted_components": [2, 3],
        "contribution_ratios": ratios,
    });
    write_json(&dir.join("summary.json"), &summary)?;
    let steps_n = pairs.first().map_or(0, |p| p.grasping.len());
    let shown = pairs.iter().position(|p| p.grasped_at.is_some()).unwrap_or(0);
    write_trajectories_csv(&dir.join("trajectories.csv"), &pairs, &z, steps_n)?;
    let figures = plots(dir, &pairs, &z, shown, steps_n)?;
    let claim = Claim {
        claim: "grasping and non-grasping Cs trajectories branch after the hand touches the tool".into(),
        thesis: format!("about {THESIS_BRANCH_STEP} steps (Fig. 3.8)"),
        ours: format!(
            "mean branching step {mean:.1} ({found} of {} inferred pairs branch), training codes {train_mean:.1} ({train_found} of {}), executed grasp at {grasp_mean:.1} [{}]",
            pairs.len(),
            training.len(),
            if quick { "quick" } else { "full" }
        ),
        verdict: if (mean - THESIS_BRANCH_STEP).abs() <= 3.0 && 2 * found >= pairs.len() {
            Verdict::Reproduced
        } else if (train_mean - THESIS_BRANCH_STEP).abs() <= 3.0 || found > 0 {
            Verdict::Partly
        } else {
            Verdict::NotReproduced
        },
        rule: "reproduced if at least half the inferred pairs branch, at a mean step within 3 of 8; partly if the training codes do or any inferred pair branches".into(),
        test: "none (a level: the mean branching step)".into(),
    };
    Ok(Reduced {
        claims: vec![claim],
        figures: figures.iter().map(|f| relative(dir, f)).collect(),
        ..Reduced::default()
    })
}

fn plots(
    dir: &Path,
    pairs: &[Pair],
    z: &Matrix,
    shown: usize,
    steps: usize,
) -> Result<Vec<std::path::PathBuf>> {
    let row = |p: usize, second: bool, t: usize| 2 * p * steps + usize::from(second) * steps + t;
    let curve = |second: bool| {
        (0..steps)
            .map(|t| (component(z, row(shown, second, t), 1), component(z, row(shown, second, t), 2)))
            .collect()
    };
    let (tool, motion) = pairs.get(shown).map_or(("-", 0), |p| (p.tool.name(), p.motion));
    let traj = LinePlot {
        title: format!("Fig. 3.8: Cs(t), PC2-PC3 ({tool}, motion {motion} and its twin)"),
        x_label: "PC2".into(),
        y_label: "PC3".into(),
        series: vec![
            Series { label: "grasping".into(), points: curve(false) },
            Series { label: "non-grasping".into(), points: curve(true) },
        ],
    };
    let [_, a] = line_plot(&dir.join("fig3_8"), &traj)?;
    let mean_d: Vec<(f64, f64)> = (0..steps)
        .map(|t| (t as f64, pairs.iter().map(|p| p.distances()[t]).sum::<f64>() / pairs.len().max(1) as f64))
        .collect();
    let dist = LinePlot {
        title: "Fig. 3.8: twins' Cs distance over time (mean over pairs)".into(),
        x_label: "sample t".into(),
        y_label: "|Cs_g(t) - Cs_n(t)|".into(),
        series: vec![Series { label: "inferred pairs".into(), points: mean_d }],
    };
    let [_, b] = line_plot(&dir.join("fig3_8_distance"), &dist)?;
    Ok(vec![a, b])
}

fn write_trajectories_csv(path: &Path, pairs: &[Pair], z: &Matrix, steps: usize) -> Result<()> {
    let mut rows = Vec::new();
    for (p, pair) in pairs.iter().enumerate() {
        for (second, name) in [(false, "grasping"), (true, "non_grasping")] {
            for t in 0..steps {
                let r = 2 * p * steps + usize::from(second) * steps + t;
                let mut row =
                    vec![pair.tool.name().to_string(), pair.motion.to_string(), name.into(), t.to_string()];
                row.extend((0..3).map(|k| component(z, r, k).to_string()));
                rows.push(row);
            }
        }
    }
    write_csv_text(path, &["tool", "motion", "motion_kind", "t", "pc1", "pc2", "pc3"], &rows)
}

/// Figure 3.8.
#[derive(Debug, Clone, Copy, Default)]
pub struct Fig3_8;

impl Experiment for Fig3_8 {
    fn id(&self) -> &'static str {
        "fig3.8"
    }
    fn title(&self) -> &'static str {
        "Cs trajectories of generated grasping and non-grasping twins branch after contact"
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
        reduce(results, dir, ctx.settings.quick)
    }
}
