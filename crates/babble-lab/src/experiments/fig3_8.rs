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

use super::ch3_common::ToolExperiment;
use std::path::Path;

use babble_nn::matrix::Matrix;
use babble_nn::mtrnn::{InitialState, MtrnnModel, MtrnnParams, generate};
use babble_table::ToolKind;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::output::{write_csv_text, write_json};
use crate::plot::{LinePlot, Series, line_plot};
use crate::reproduce::{
    Cell, Claim, Context, Evidence, QUALITATIVE_ALPHA, Reduced, Verdict, to_result, typed_results, verdict,
};
use crate::stats::mcnemar_exact;
use crate::toolbody::{Modulator, Pipeline, TargetImage, TrialRecord};

use super::ch3_common::{cell_tool, component, pca_scores, relative};
use super::fig3_12::config;

/// Rise of the twins' `Cs` distance over its start that counts as branching (module doc).
pub(crate) const BRANCH_DELTA: f64 = 0.05;
/// The thesis's branching step (§3.4.3, "approximately 8 steps").
pub(crate) const THESIS_BRANCH_STEP: f64 = 8.0;

/// A grasping motion and its twin: their `Cs(t)` trajectories (`steps x 5`, row-major).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Pair {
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
pub(crate) fn branch_step(d: &[f64], delta: f64) -> Option<usize> {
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
    let training = if crate::toolbody::TRAINED_TOOLS.first() == Some(&tool) {
        training_branches(&net.model, &net.params, &teaching)?
    } else {
        Vec::new()
    };
    to_result(cell, &CellResult { tool, pairs, training_branch_steps: training })
}

/// A cell's result (`cells/tool__<tool>.json`), read back typed by `reduce`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct CellResult {
    /// The cell's tool.
    pub tool: ToolKind,
    /// Its inferred grasping / non-grasping pairs.
    pub pairs: Vec<Pair>,
    /// Branching steps of the teaching pairs from their training codes (the first trained
    /// tool's cell only; empty in the others).
    pub training_branch_steps: Vec<Option<usize>>,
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
    for (_, r) in typed_results::<CellResult>(results)? {
        pairs.extend(r.pairs);
        training.extend(r.training_branch_steps);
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
    let mut claim = branch_claim(&pairs);
    claim.ours = format!(
        "{}; mean branching step {mean:.1} ({found} of {} inferred pairs branch), training codes {train_mean:.1} \
         ({train_found} of {}), executed grasp at {grasp_mean:.1} [{}]",
        claim.ours,
        pairs.len(),
        training.len(),
        if quick { "quick" } else { "full" }
    );
    Ok(Reduced {
        claims: vec![claim],
        figures: figures.iter().map(|f| relative(dir, f)).collect(),
        ..Reduced::default()
    })
}

/// Steps around the thesis's 8 within which the median branching step counts as "approximately 8"
/// (babble's reading of "approximately").
pub(crate) const BRANCH_STEP_TOLERANCE: f64 = 3.0;

/// Per inferred pair that grasped at `g`: `mean d(t), t > g` minus `mean d(t), t <= g`, the rise
/// of the twins' `Cs` distance after contact (none when the pair never grasped or grasped last).
pub(crate) fn rise_after_contact(p: &Pair) -> Option<f64> {
    let d = p.distances();
    let g = p.grasped_at?;
    if g + 1 >= d.len() {
        return None;
    }
    Some(crate::stats::mean(&d[g + 1..]) - crate::stats::mean(&d[..=g]))
}

/// Figure 3.8's evidence: the mean rise after contact ([`rise_after_contact`]) in the thesis's
/// direction (positive) of at least [`BRANCH_DELTA`] (the rise that counts as branching), tested
/// by the exact sign test of rising against falling pairs (binomial, two-sided), `n` the pairs
/// that grasped.
pub(crate) fn branch_evidence(rises: &[f64]) -> Evidence {
    let up = rises.iter().filter(|&&r| r > 0.0).count() as u64;
    let down = rises.iter().filter(|&&r| r < 0.0).count() as u64;
    let effect = if rises.is_empty() { f64::NAN } else { crate::stats::mean(rises) };
    Evidence::new(
        effect,
        BRANCH_DELTA,
        "sign test (rise after contact)",
        mcnemar_exact(up, down),
        QUALITATIVE_ALPHA,
        rises.len(),
    )
}

/// The verdict of [`branch_evidence`] by the one rule, "reproduced" only when the median
/// branching step of the pairs that branch is also within [`BRANCH_STEP_TOLERANCE`] of the
/// thesis's 8 (else at most partly).
pub(crate) fn branch_verdict(rises: &[f64], steps: &[usize]) -> Verdict {
    let v = verdict(&branch_evidence(rises));
    let s: Vec<f64> = steps.iter().map(|&t| t as f64).collect();
    let near =
        !s.is_empty() && (crate::stats::median(&s) - THESIS_BRANCH_STEP).abs() <= BRANCH_STEP_TOLERANCE;
    if v == Verdict::Reproduced && !near { Verdict::Partly } else { v }
}

/// The Figure 3.8 row from the inferred pairs; `ours` holds the rise and the median step.
fn branch_claim(pairs: &[Pair]) -> Claim {
    let rises: Vec<f64> = pairs.iter().filter_map(rise_after_contact).collect();
    let steps: Vec<usize> = pairs.iter().filter_map(|p| branch_step(&p.distances(), BRANCH_DELTA)).collect();
    let e = branch_evidence(&rises);
    let s: Vec<f64> = steps.iter().map(|&t| t as f64).collect();
    let median = if s.is_empty() { f64::NAN } else { crate::stats::median(&s) };
    let mut c = Claim::scored(
        "grasping and non-grasping Cs trajectories branch after the hand touches the tool".into(),
        format!("about {THESIS_BRANCH_STEP} steps (Fig. 3.8)"),
        format!(
            "Cs distance rises by {:.3} after contact (mean of {} grasping pairs), median branching step {median:.0}",
            e.effect,
            rises.len()
        ),
        &e,
        &format!(
            "the twins' Cs distance rises after contact by >= {BRANCH_DELTA} on average (sign test) and the \
             median branching step is within {BRANCH_STEP_TOLERANCE} of {THESIS_BRANCH_STEP} (else at most partly)"
        ),
    );
    c.verdict = branch_verdict(&rises, &steps);
    c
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
pub(crate) const FIG3_8: ToolExperiment = ToolExperiment {
    id: "fig3.8",
    title: "Cs trajectories of generated grasping and non-grasping twins branch after contact",
    seconds: (30.0, 120.0),
    run,
    reduce: |ctx, results, dir| reduce(results, dir, ctx.settings.quick),
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_branching_rule_gives_each_of_its_four_answers() {
        // 9 of 9 grasping pairs rise by 0.1-0.3: sign test p = 2 / 2^9 = 0.0039
        // (scipy.stats.binomtest(9, 9, 0.5)); branching at a median step of 9.
        let rises: Vec<f64> = (0..9).map(|k| 0.1 + 0.025 * k as f64).collect();
        assert_eq!(branch_verdict(&rises, &[7, 8, 9, 9, 10, 11]), Verdict::Reproduced);
        // The same rises, branching at step 20: not "approximately 8", so partly.
        assert_eq!(branch_verdict(&rises, &[19, 20, 21]), Verdict::Partly);
        // A rise below the branching threshold, however consistent: partly.
        let small: Vec<f64> = (0..9).map(|k| 0.01 + 0.001 * k as f64).collect();
        assert_eq!(branch_verdict(&small, &[8]), Verdict::Partly);
        // 5 rise, 4 fall: p = 1 (binomtest(5, 9)); the old rule's "any pair branches" was partly.
        let mixed = [0.3, 0.2, 0.25, 0.4, 0.3, -0.1, -0.05, -0.2, -0.1];
        assert_eq!(branch_verdict(&mixed, &[8, 9]), Verdict::NotReproduced);
        // One pair grasped: too few to decide.
        assert_eq!(branch_verdict(&[0.3], &[8]), Verdict::Inconclusive);
    }

    #[test]
    fn the_rise_is_measured_from_the_contact_step() {
        let flat = vec![vec![0.0; 5]; 6];
        let mut apart = flat.clone();
        (3..6).for_each(|t| apart[t][0] = 0.4);
        let pair =
            Pair { tool: ToolKind::I, motion: 0, grasping: apart, non_grasping: flat, grasped_at: Some(2) };
        assert!((rise_after_contact(&pair).unwrap() - 0.4).abs() < 1e-12);
        assert_eq!(rise_after_contact(&Pair { grasped_at: None, ..pair.clone() }), None);
        assert_eq!(rise_after_contact(&Pair { grasped_at: Some(5), ..pair }), None);
    }

    #[test]
    fn a_misspelt_cell_field_is_an_error_naming_the_cell_file_and_field() {
        let cell = Cell { id: "tool/t".into(), params: json!({"tool": "T"}) };
        let r = json!({"tool": "T", "pairs": [], "training_branch_step": []});
        let err = typed_results::<CellResult>(&[(cell, r)]).unwrap_err().to_string();
        assert!(err.contains("tool__t.json") && err.contains("training_branch_steps"), "{err}");
    }
}
