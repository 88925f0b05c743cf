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
//! in the two plotted components, for the network's codes and for the raw image features. The
//! codes are the cached [`Pipeline::trials`] of the test motions (shared with Figures 3.8-3.12).
//! The rows (five of each figure), every group (trained tools I and T; untrained tools) scored
//! in the PCA of all points with its own centroids:
//!
//! * both: the code separates the labels better than chance for the trained and for the
//!   untrained tools, the weaker group deciding
//!   ([`super::ch3_common::cluster_claim_by_group`]), and better than the features: for every
//!   group in `fig3.7` (the thesis: not clustered in the features), for the untrained tools in
//!   `fig3.5` (the thesis: the features cluster trained tools' positions too, "irregularly
//!   located", and mix untrained ones);
//! * `fig3.5`: the features cluster grasping positions for trained tools but not for untrained
//!   ones: the trained tools' features beat chance (label permutation) and hit more often than
//!   the untrained tools' (Fisher), the weaker deciding;
//! * `fig3.5`: the grasping positions are ordered along `Cs(0)`'s PC1: of the components, PC1's
//!   |Spearman ρ| with the position (touch 0..3) is the largest, and beats relabelled positions
//!   (label permutation);
//! * `fig3.7`: the features do not cluster the grasping state, trained or untrained
//!   ([`super::ch3_common::no_cluster_verdict`] per group, the weaker deciding);
//! * `fig3.7`: the robot decides the grasping state: the executed generated motion grasps the
//!   tool when the target motion does more often than always deciding the larger state would
//!   (exact one-sided binomial test), trained and untrained tools each, the weaker deciding;
//! * both, per representation (the code; the features): the components Table 3.3 gives the
//!   figure's label carry it (one-way ANOVA F, [`super::ch3_common::table_3_3_row`]): `Cs(0)`'s
//!   PC1 and the features' PC1, PC3, PC6 and PC7 the grasping position (`fig3.5`), `Ce(0)`'s PC1
//!   and PC4 and the features' PC6 the grasping state (`fig3.7`).

use super::ch3_common::ToolExperiment;
use std::path::Path;

use babble_table::{Motion, ToolKind};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::output::write_json;
use crate::reproduce::{
    Cell, Claim, Context, Evidence, MIN_PER_GROUP, PARTLY_P, QUALITATIVE_ALPHA, Reduced, to_result,
    typed_results, verdict, weakest,
};
use crate::stats::{binomial_test_greater, compare_rates, label_permutation_test, spearman};
use crate::toolbody::{Pipeline, TargetImage};

use super::ch3_common::{
    FeaturesBar, PERMUTATION_RESAMPLES, PERMUTATION_SEED, Scatter, cell_tool, chance, chance_evidence,
    cluster_claim_by_group, nearest_centroid_accuracy, nearest_centroid_hits, no_cluster_rule,
    no_cluster_verdict, pick, project, relative, scatter, score_columns, smallest_class, table_3_3,
    table_3_3_row,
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
    /// Whether the target motion grasps the tool (its label).
    grasp: bool,
    /// Whether the motion generated from the code, executed in the tabletop world, grasped the
    /// tool ([`crate::toolbody::TrialRecord::grasped_at`]): the robot's decision.
    executed_grasp: bool,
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
                executed_grasp: t.grasped_at.is_some(),
                cs0: act[..5].to_vec(),
                ce0: act[5..].to_vec(),
                features: t.target_features.clone(),
            })
        })
        .collect()
}

/// Nearest-centroid accuracies of one tool group in the projections of all points, with the
/// group's own centroids.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
struct GroupScores {
    motions: usize,
    code: f64,
    features: f64,
    chance: f64,
}

fn group_scores(zc: &[[f64; 2]], zf: &[[f64; 2]], labels: &[usize], keep: &[bool]) -> GroupScores {
    let l = pick(labels, keep);
    GroupScores {
        motions: l.len(),
        code: nearest_centroid_accuracy(&pick(zc, keep), &l),
        features: nearest_centroid_accuracy(&pick(zf, keep), &l),
        chance: chance(&l),
    }
}

fn pct(x: f64) -> String {
    format!("{:.0} %", 100.0 * x)
}

/// "ours" of the features' rows: each group's accuracy and chance.
fn features_by_group(pcs: &str, [t, u]: &[GroupScores; 2], size: &str) -> String {
    format!(
        "features' nearest-centroid accuracy ({pcs}): trained {} (chance {}, {} motions), untrained {} \
         (chance {}, {} motions) [{size}]",
        pct(t.features),
        pct(t.chance),
        t.motions,
        pct(u.features),
        pct(u.chance),
        u.motions
    )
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
    let (code_pcs, feature_pcs) = (score_columns(&codes)?, score_columns(&feats)?);
    let (ac, af) = (nearest_centroid_accuracy(&zc, &labels), nearest_centroid_accuracy(&zf, &labels));
    let trained: Vec<bool> = points.iter().map(|p| crate::toolbody::is_trained(p.tool)).collect();
    let untrained: Vec<bool> = trained.iter().map(|t| !t).collect();
    let groups = [group_scores(&zc, &zf, &labels, &trained), group_scores(&zc, &zf, &labels, &untrained)];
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
        "groups": "accuracies in the PCA of all points with each group's own centroids",
        "trained": groups[0],
        "untrained": groups[1],
    });
    let mut summary = summary;
    if which == Which::GraspPosition {
        summary["cs0_touch_abs_spearman"] = json!(touch_rhos(&code_pcs, &labels));
    } else {
        summary["grasp_decisions"] = json!({
            "trained": Decisions::of(&decision_pairs(&points, true)),
            "untrained": Decisions::of(&decision_pairs(&points, false)),
        });
    }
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
    let size = if quick { "quick" } else { "full" };
    let what = if which == Which::GraspPosition { "grasping positions" } else { "grasp states" };
    let show = |g: &GroupScores| {
        format!(
            "{code_name} {}, features {}, chance {} ({} motions)",
            pct(g.code),
            pct(g.features),
            pct(g.chance),
            g.motions
        )
    };
    let code_row = cluster_claim_by_group(
        (
            match which {
                Which::GraspPosition => format!(
                    "the network's {code_name} clusters {what} for trained and untrained tools, and better than \
                     the image features for untrained ones"
                ),
                Which::GraspState => format!(
                    "the network's {code_name} separates {what} better than the image features, untrained tools too"
                ),
            },
            match which {
                Which::GraspPosition => "qualitative (Fig. 3.5: clusters in the RNN code for trained and untrained \
                    tools; the DNN features cluster trained tools' positions, irregularly located, and mix untrained \
                    ones)"
                    .to_string(),
                Which::GraspState => "qualitative (Fig. 3.7: clusters in the RNN code for trained and untrained \
                    tools, not in the DNN features)"
                    .to_string(),
            },
            format!(
                "nearest-centroid accuracy, trained: {}; untrained: {}; all: {code_name} {}, features {} [{size}]",
                show(&groups[0]),
                show(&groups[1]),
                pct(ac),
                pct(af)
            ),
        ),
        &zc,
        &zf,
        &labels,
        &trained,
        match which {
            Which::GraspPosition => FeaturesBar::UntrainedOnly,
            Which::GraspState => FeaturesBar::BothGroups,
        },
    );
    let features_row = match which {
        Which::GraspPosition => trained_only_row(&zf, &labels, &trained, &groups, size),
        Which::GraspState => no_state_clusters_row(&zf, &labels, &trained, &groups, size),
    };
    let mut claims = vec![code_row, features_row];
    match which {
        Which::GraspPosition => claims.push(ordering_row(&code_pcs, &labels, size)),
        Which::GraspState => claims.push(decision_row(&points, size)),
    }
    claims.extend(table_rows(which, (&code_pcs, &feature_pcs), &labels, size));
    Ok(Reduced { claims, figures: vec![relative(dir, &a), relative(dir, &b)], ..Reduced::default() })
}

/// The Table 3.3 rows of the code and of the features (audit M8): the components the table gives
/// the figure's label, by [`table_3_3_row`] on every component's scores (`pcs`).
fn table_rows(which: Which, pcs: (&[Vec<f64>], &[Vec<f64>]), labels: &[usize], size: &str) -> [Claim; 2] {
    let (code, label, code_assigned, feature_assigned): (_, _, &[usize], &[usize]) = match which {
        Which::GraspPosition => (
            "Cs(0)",
            "grasping position",
            &table_3_3::CS0_GRASPING_POSITION,
            &table_3_3::FEATURES_GRASPING_POSITION,
        ),
        Which::GraspState => {
            ("Ce(0)", "grasping state", &table_3_3::CE0_GRASPING_STATE, &table_3_3::FEATURES_GRASPING_STATE)
        }
    };
    [
        table_3_3_row((code, label), pcs.0, labels, code_assigned, size),
        table_3_3_row(("the image features", label), pcs.1, labels, feature_assigned, size),
    ]
}

/// |Spearman ρ| of the grasping position `touch` with each component's scores `pcs`, 0 for a
/// constant component (it orders nothing).
fn touch_rhos(pcs: &[Vec<f64>], touch: &[usize]) -> Vec<f64> {
    pcs.iter().map(|c| abs_rho(touch, c)).collect()
}

/// |Spearman ρ| of `touch` with one component's scores (0 if either is constant).
fn abs_rho(touch: &[usize], scores: &[f64]) -> f64 {
    let t: Vec<f64> = touch.iter().map(|&x| x as f64).collect();
    spearman(&t, scores).map_or(0.0, |r| r.rho.abs())
}

/// Figure 3.5-(a)'s order (audit M9; §3.4.1.1: "when the value of PC1 is large, the robot
/// grasps the bottom of the tool"): the effect is PC1's |Spearman ρ| with the grasping position
/// (`touch`, 0..3) minus the largest |ρ| of the other components `pcs` (positive: PC1 orders
/// the positions best; |ρ| because PCA signs are arbitrary), tested one-sided by permuting the
/// positions against PC1's scores (fixed seed), `n` the [`smallest_class`].
pub(crate) fn ordering_evidence(pcs: &[Vec<f64>], touch: &[usize]) -> Evidence {
    let rhos = touch_rhos(pcs, touch);
    let effect = rhos.first().map_or(f64::NAN, |r1| r1 - rhos[1..].iter().copied().fold(0.0, f64::max));
    let p = pcs.first().and_then(|pc1| {
        label_permutation_test(touch, PERMUTATION_RESAMPLES, PERMUTATION_SEED, |t| abs_rho(t, pc1))
    });
    Evidence::new(
        effect,
        0.0,
        "label permutation (PC1's |Spearman ρ|)",
        p.map_or(f64::NAN, |t| t.p),
        QUALITATIVE_ALPHA,
        smallest_class(touch),
    )
}

/// The row of [`ordering_evidence`] on `Cs(0)`'s components `pcs`.
fn ordering_row(pcs: &[Vec<f64>], touch: &[usize], size: &str) -> Claim {
    let rhos: Vec<String> =
        touch_rhos(pcs, touch).iter().enumerate().map(|(c, r)| format!("PC{} {r:.2}", c + 1)).collect();
    Claim::scored(
        "the grasping positions are ordered along Cs(0)'s PC1".into(),
        "Fig. 3.5a: the clusters lie in the order of the grasping positions; large PC1 = grasping the bottom \
         of the tool (§3.4.1.1)"
            .into(),
        format!("|Spearman ρ| of the grasping position (touch 0..3) with Cs(0): {} [{size}]", rhos.join(", ")),
        &ordering_evidence(pcs, touch),
        "PC1's |Spearman ρ| with the grasping position (touch 0..3) is the largest of the Cs(0) components \
         (sign-free: PCA signs are arbitrary) and beats relabelled positions (label permutation)",
    )
}

/// Figure 3.5-(b)'s contrast (audit M10): the features' accuracy on trained-tool points beats
/// chance (label permutation), and their per-point hit rate on trained points exceeds that on
/// untrained points (Fisher), each group in the features' PCA of all points with its own
/// centroids. `n` of the second part is the smaller group or class.
fn trained_only_evidence(zf: &[[f64; 2]], labels: &[usize], trained: &[bool]) -> [Evidence; 2] {
    let untrained: Vec<bool> = trained.iter().map(|t| !t).collect();
    let (zt, lt) = (pick(zf, trained), pick(labels, trained));
    let (zu, lu) = (pick(zf, &untrained), pick(labels, &untrained));
    let beats_chance = chance_evidence(&zt, &lt, "label permutation (trained tools' features vs chance)");
    let r = compare_rates(&nearest_centroid_hits(&zt, &lt), &nearest_centroid_hits(&zu, &lu));
    let gap = Evidence::new(
        r.difference,
        0.0,
        "Fisher (trained vs untrained hits)",
        r.fisher.p,
        QUALITATIVE_ALPHA,
        r.n.min(smallest_class(&lt)).min(smallest_class(&lu)),
    );
    [beats_chance, gap]
}

fn trained_only_row(
    zf: &[[f64; 2]],
    labels: &[usize],
    trained: &[bool],
    groups: &[GroupScores; 2],
    size: &str,
) -> Claim {
    let evidence = trained_only_evidence(zf, labels, trained);
    Claim {
        claim: "the image features cluster grasping positions for trained tools but not for untrained ones"
            .into(),
        thesis: "Fig. 3.5b: clustered for trained data, mixed for untrained data (§3.4.1.1)".into(),
        ours: features_by_group("PC1-PC3", groups, size),
        verdict: weakest(evidence.iter().map(verdict)),
        rule: format!(
            "reproduced if the features' accuracy on trained-tool points beats chance (label permutation) and \
             their hit rate on trained points exceeds that on untrained points (Fisher), each group with its \
             own centroids in the features' PCA of all points, p < {QUALITATIVE_ALPHA} each, the weaker \
             deciding; partly if in the thesis's direction with p < {PARTLY_P}; not reproduced otherwise; \
             inconclusive with fewer than {MIN_PER_GROUP} points in a group or class"
        ),
        test: format!("{}; {}", evidence[0].summary(), evidence[1].summary()),
        cells: None,
    }
}

/// Figure 3.7-(b)'s absence claim (audit W5): the features' [`chance_evidence`] of trained and
/// of untrained tools, each by [`no_cluster_verdict`].
fn no_state_clusters_evidence(zf: &[[f64; 2]], labels: &[usize], trained: &[bool]) -> [Evidence; 2] {
    [true, false].map(|t| {
        let keep: Vec<bool> = trained.iter().map(|&x| x == t).collect();
        chance_evidence(&pick(zf, &keep), &pick(labels, &keep), "label permutation (features vs chance)")
    })
}

fn no_state_clusters_row(
    zf: &[[f64; 2]],
    labels: &[usize],
    trained: &[bool],
    groups: &[GroupScores; 2],
    size: &str,
) -> Claim {
    let evidence = no_state_clusters_evidence(zf, labels, trained);
    Claim {
        claim: "the image features do not cluster the grasping state (trained or untrained)".into(),
        thesis: "Fig. 3.7b: the grasping state is not clustered for trained and untrained data (§3.4.2)"
            .into(),
        ours: features_by_group("PC1-PC6", groups, size),
        verdict: weakest(evidence.iter().map(no_cluster_verdict)),
        rule: format!(
            "for trained tools (I, T) and for untrained tools each, with the group's own centroids in the \
             features' PCA of all points: {}; the weaker group deciding",
            no_cluster_rule()
        ),
        test: format!("trained: {}; untrained: {}", evidence[0].summary(), evidence[1].summary()),
        cells: None,
    }
}

/// The (target grasps, executed motion grasps) pairs of the trained (`trained`) or untrained
/// tools' points.
fn decision_pairs(points: &[Point], trained: bool) -> Vec<(bool, bool)> {
    points
        .iter()
        .filter(|p| crate::toolbody::is_trained(p.tool) == trained)
        .map(|p| (p.grasp, p.executed_grasp))
        .collect()
}

/// How a group's executed motions decided the grasping state against their targets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
struct Decisions {
    /// Motions in the group.
    motions: usize,
    /// Executed motions whose grasp matches the target's.
    matched: usize,
    /// The larger grasp state's share of the targets (always deciding it).
    chance: f64,
    /// Non-grasping targets executed with a grasp.
    grasped_non_grasping: usize,
    /// Grasping targets executed without one (§3.4.2: "the robot can decide not to grasp").
    skipped_grasping: usize,
}

impl Decisions {
    fn of(pairs: &[(bool, bool)]) -> Self {
        let count = |f: fn(&(bool, bool)) -> bool| pairs.iter().filter(|p| f(p)).count();
        let grasping = count(|p| p.0);
        Self {
            motions: pairs.len(),
            matched: count(|p| p.0 == p.1),
            chance: grasping.max(pairs.len() - grasping) as f64 / pairs.len().max(1) as f64,
            grasped_non_grasping: count(|p| !p.0 && p.1),
            skipped_grasping: count(|p| p.0 && !p.1),
        }
    }

    /// The `ours` text of one group.
    fn text(&self) -> String {
        format!(
            "{} of {} match (chance {}); {} non-grasping targets grasped, {} grasping targets not",
            self.matched,
            self.motions,
            pct(self.chance),
            self.grasped_non_grasping,
            self.skipped_grasping
        )
    }
}

/// Figure 3.7's decision (audit M11; §3.4.2: "the robot is said to be able to decide the
/// grasping state"): of one group's (target grasps, executed motion grasps) `pairs`, the share
/// that match minus chance (the larger target state's share), tested by the exact one-sided
/// binomial test of the matches against that share, `n` the smaller target state's count.
pub(crate) fn decision_evidence(pairs: &[(bool, bool)]) -> Evidence {
    let d = Decisions::of(pairs);
    let grasping = pairs.iter().filter(|p| p.0).count();
    let share = d.matched as f64 / d.motions.max(1) as f64;
    Evidence::new(
        if d.motions == 0 { f64::NAN } else { share - d.chance },
        0.0,
        "exact binomial (matches vs the larger state's share)",
        binomial_test_greater(d.matched as u64, d.motions as u64, d.chance),
        QUALITATIVE_ALPHA,
        grasping.min(d.motions - grasping),
    )
}

/// The row of [`decision_evidence`], trained and untrained tools each, the weaker deciding.
fn decision_row(points: &[Point], size: &str) -> Claim {
    let pairs = [decision_pairs(points, true), decision_pairs(points, false)];
    let evidence = [decision_evidence(&pairs[0]), decision_evidence(&pairs[1])];
    Claim {
        claim: "the robot decides the grasping state: the executed motion grasps the tool when the target \
                motion does, trained and untrained tools"
            .into(),
        thesis: "the robot recognises the grasping state from the target image; a few motions are misassigned, \
                 and it can decide not to grasp when the object still reaches the target: \"the robot is said to \
                 be able to decide the grasping state\" (§3.4.2)"
            .into(),
        ours: format!(
            "executed grasp against the target's, trained: {}; untrained: {} [{size}]",
            Decisions::of(&pairs[0]).text(),
            Decisions::of(&pairs[1]).text()
        ),
        verdict: weakest(evidence.iter().map(verdict)),
        rule: format!(
            "for trained tools (I, T) and for untrained tools each: reproduced if the executed generated motion \
             grasps the tool exactly when its target motion does more often than the larger grasp state's \
             share of the targets (exact one-sided binomial test, p < {QUALITATIVE_ALPHA}); partly if above \
             that share with p < {PARTLY_P}; not reproduced otherwise; inconclusive with fewer than \
             {MIN_PER_GROUP} targets of a grasp state; the weaker group deciding"
        ),
        test: format!("trained: {}; untrained: {}", evidence[0].summary(), evidence[1].summary()),
        cells: None,
    }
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
pub(crate) const FIG3_5: ToolExperiment = ToolExperiment {
    id: "fig3.5",
    title: "PCA of the inferred Cs(0) by grasping position (st = 8), against the image features",
    seconds: (30.0, 60.0),
    run: |ctx, cell| run(ctx, Which::GraspPosition, cell),
    reduce: |ctx, results, dir| reduce(Which::GraspPosition, results, dir, ctx.settings.quick),
};

/// Figure 3.7: `Ce(0)` by grasp state.
pub(crate) const FIG3_7: ToolExperiment = ToolExperiment {
    id: "fig3.7",
    title: "PCA of the inferred Ce(0) by grasp state (st = 30), against the image features",
    seconds: (40.0, 120.0),
    run: |ctx, cell| run(ctx, Which::GraspState, cell),
    reduce: |ctx, results, dir| reduce(Which::GraspState, results, dir, ctx.settings.quick),
};

#[cfg(test)]
mod tests {
    use super::super::ch3_common::cluster_claim;
    use super::super::ch3_common::fixtures::{nothing, two_clusters};
    use super::super::ch3_common::label_evidence;
    use super::*;
    use crate::reproduce::Verdict;

    /// The trained group's points, then the untrained group's: points, labels and trained flags.
    fn groups(
        trained: (Vec<[f64; 2]>, Vec<usize>),
        untrained: (Vec<[f64; 2]>, Vec<usize>),
    ) -> (Vec<[f64; 2]>, Vec<usize>, Vec<bool>) {
        let flags = [vec![true; trained.1.len()], vec![false; untrained.1.len()]].concat();
        ([trained.0, untrained.0].concat(), [trained.1, untrained.1].concat(), flags)
    }

    fn code_row(code: &[[f64; 2]], features: &[[f64; 2]], labels: &[usize], trained: &[bool]) -> Claim {
        cluster_claim_by_group(Default::default(), code, features, labels, trained, FeaturesBar::BothGroups)
    }

    #[test]
    fn cs0_need_not_beat_features_that_cluster_trained_tools_grasping_positions_as_the_thesis_finds() {
        // Trained tools: the features cluster as well as Cs(0) (the thesis: "clustered", only
        // "irregularly located"); untrained tools: Cs(0) clusters, the features carry nothing.
        let (code, labels, trained) = groups(two_clusters(8, 0), two_clusters(8, 0));
        let features = [two_clusters(8, 0).0, nothing(16)].concat();
        let fig3_5 = cluster_claim_by_group(
            Default::default(),
            &code,
            &features,
            &labels,
            &trained,
            FeaturesBar::UntrainedOnly,
        );
        assert_eq!(fig3_5.verdict, Verdict::Reproduced, "{}", fig3_5.test);
        assert!(fig3_5.test.starts_with("trained: label permutation"), "{}", fig3_5.test);
        // Asking the trained group to beat the features too (no discordant pairs) fails it.
        assert_eq!(code_row(&code, &features, &labels, &trained).verdict, Verdict::NotReproduced);
        // Trained codes that carry nothing still fail the chance part.
        let (code, labels, trained) =
            groups((nothing(16), [vec![0; 8], vec![1; 8]].concat()), two_clusters(8, 0));
        let row = cluster_claim_by_group(
            Default::default(),
            &code,
            &nothing(32),
            &labels,
            &trained,
            FeaturesBar::UntrainedOnly,
        );
        assert_eq!(row.verdict, Verdict::NotReproduced, "{}", row.test);
    }

    #[test]
    fn cs0_separates_grasping_positions_better_than_the_features_for_trained_and_untrained_tools() {
        // Clustered codes against features that carry nothing, 8 per class in each group: the
        // features miss the 8 class-1 points (McNemar 8 : 0, p = 2 / 2^8 = 0.0078).
        let (code, labels, trained) = groups(two_clusters(8, 0), two_clusters(8, 0));
        let row = code_row(&code, &nothing(32), &labels, &trained);
        assert_eq!(row.verdict, Verdict::Reproduced, "{}", row.test);
        assert!(row.test.starts_with("trained: McNemar") && row.test.contains("; untrained: McNemar"));
        assert!(row.rule.contains("trained tools (I, T) and for untrained tools each"), "{}", row.rule);
        // 5 per class in the trained group: 5 : 0 discordant, p = 2 / 2^5 = 0.0625, partly.
        let (code, labels, trained) = groups(two_clusters(5, 0), two_clusters(8, 0));
        let row = code_row(&code, &nothing(26), &labels, &trained);
        assert_eq!(row.verdict, Verdict::Partly, "{}", row.test);
        // Untrained tools whose codes carry nothing either: not reproduced.
        let (code, labels, trained) =
            groups(two_clusters(8, 0), (nothing(16), [vec![0; 8], vec![1; 8]].concat()));
        let row = code_row(&code, &nothing(32), &labels, &trained);
        assert_eq!(row.verdict, Verdict::NotReproduced, "{}", row.test);
        // One untrained motion of class 1: inconclusive.
        let (code, labels, trained) = groups(two_clusters(8, 0), (vec![[0.0, 0.0], [10.0, 0.0]], vec![0, 1]));
        let row = code_row(&code, &nothing(18), &labels, &trained);
        assert_eq!(row.verdict, Verdict::Inconclusive, "{}", row.test);
    }

    #[test]
    fn pooled_clusters_do_not_carry_the_cs0_and_ce0_rows_without_the_untrained_tools() {
        // 12 per class of trained tools clustered; 4 per class of untrained tools whose codes are
        // the features (nothing). Pooled, the trained points carry the row (McNemar 12 : 0); the
        // old pooled rule said reproduced, the untrained group alone does not cluster.
        let untrained = (nothing(8), [vec![0; 4], vec![1; 4]].concat());
        let (code, labels, trained) = groups(two_clusters(12, 0), untrained);
        let features = nothing(32);
        let pooled = cluster_claim(Default::default(), &code, &features, &labels);
        assert_eq!(pooled.verdict, Verdict::Reproduced, "{}", pooled.test);
        let row = code_row(&code, &features, &labels, &trained);
        assert_eq!(row.verdict, Verdict::NotReproduced, "{}", row.test);
    }

    #[test]
    fn the_features_cluster_grasping_positions_for_trained_tools_but_not_for_untrained_ones() {
        let scores = |z: &[[f64; 2]], labels: &[usize], trained: &[bool]| {
            let untrained: Vec<bool> = trained.iter().map(|t| !t).collect();
            [group_scores(z, z, labels, trained), group_scores(z, z, labels, &untrained)]
        };
        let row = |(z, labels, trained): (Vec<[f64; 2]>, Vec<usize>, Vec<bool>)| {
            trained_only_row(&z, &labels, &trained, &scores(&z, &labels, &trained), "quick")
        };
        // Trained 16 of 16 hits, untrained (nothing) 8 of 16: Fisher p = 0.0024, and 12 of 12
        // against 8 of 12 below: p = 0.093 (two-sided, the sum of the hypergeometric
        // probabilities no larger than the observed, by hand with Python's math.comb, as
        // scipy.stats.fisher_exact).
        let mixed = (nothing(16), [vec![0; 8], vec![1; 8]].concat());
        let r = row(groups(two_clusters(8, 0), mixed.clone()));
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        assert!(r.ours.contains("trained 100 %") && r.ours.contains("untrained 50 %"), "{}", r.ours);
        // Trained 12 of 12, untrained 8 of 12: Fisher p = 0.093, partly.
        let r = row(groups(two_clusters(6, 0), two_clusters(6, 4)));
        assert_eq!(r.verdict, Verdict::Partly, "{}", r.test);
        // The untrained tools cluster as well: no gap, not reproduced.
        let r = row(groups(two_clusters(8, 0), two_clusters(8, 0)));
        assert_eq!(r.verdict, Verdict::NotReproduced, "{}", r.test);
        // Nor when the trained tools' features carry nothing (they cannot beat chance).
        let r = row(groups(mixed.clone(), mixed));
        assert_eq!(r.verdict, Verdict::NotReproduced, "{}", r.test);
        // One untrained motion: inconclusive.
        let r = row(groups(two_clusters(8, 0), (vec![[0.0, 0.0]], vec![0])));
        assert_eq!(r.verdict, Verdict::Inconclusive, "{}", r.test);
    }

    /// Twelve motions, three per grasping position (touch 0..3), and two components that carry no
    /// order (|Spearman ρ| 0.02 each, scipy.stats.spearmanr).
    fn twelve_positions() -> (Vec<usize>, [Vec<f64>; 2]) {
        let touch = (0..12).map(|k| k / 3).collect();
        let flat = [
            vec![0.5, -1.0, 1.5, -0.5, 1.0, -1.5, 0.0, 1.2, -1.2, 0.3, -0.3, 0.8],
            vec![2.0, -1.0, 0.0, 1.0, -2.0, 0.5, -0.5, 1.5, -1.5, 0.2, -0.2, 0.9],
        ];
        (touch, flat)
    }

    #[test]
    fn the_grasping_positions_are_ordered_along_cs0s_pc1() {
        let (touch, [a, b]) = twelve_positions();
        // PC1 = the position, slightly jittered: |ρ| 0.97 against 0.02; no relabelling does as
        // well (p = 1 / 2001).
        let pc1: Vec<f64> = touch.iter().zip(&a).map(|(&t, x)| t as f64 + 0.1 * x).collect();
        let row = ordering_row(&[pc1.clone(), a.clone(), b.clone()], &touch, "quick");
        assert_eq!(row.verdict, Verdict::Reproduced, "{}", row.test);
        assert!(row.ours.contains("PC2 0.02"), "{}", row.ours);
        // A looser order, |ρ| 0.54 (scipy.stats.spearmanr): a permutation p of 0.079 (20,000
        // numpy permutations; babble's 2000 give the same within Monte-Carlo error): partly.
        let loose = vec![1.0, 4.0, 7.0, 2.0, 10.0, 5.0, 11.0, 3.0, 8.0, 6.0, 12.0, 9.0];
        let e = ordering_evidence(&[loose, a.clone(), b.clone()], &touch);
        assert!(e.effect > 0.5 && (0.05..0.10).contains(&e.p), "{e:?}");
        assert_eq!(verdict(&e), Verdict::Partly);
        // The order lies along PC2, not PC1: not reproduced, however significant.
        let e = ordering_evidence(&[a.clone(), pc1.clone(), b.clone()], &touch);
        assert!(e.effect < 0.0, "{e:?}");
        assert_eq!(verdict(&e), Verdict::NotReproduced);
        // One motion at the last position: inconclusive.
        let short = |c: &[f64]| c[..10].to_vec();
        let e = ordering_evidence(&[short(&pc1), short(&a), short(&b)], &touch[..10]);
        assert_eq!(verdict(&e), Verdict::Inconclusive, "{e:?}");
    }

    #[test]
    fn the_components_carry_the_labels_table_3_3_gives_them() {
        use super::super::ch3_common::table_3_3_row;
        // Twelve motions, six per grasping state; `a`, `b` carry nothing (η² 0.005 and 5e-5).
        let labels = [vec![0; 6], vec![1; 6]].concat();
        let (_, [a, b]) = twelve_positions();
        let carry = |scale: f64, noise: &[f64]| -> Vec<f64> {
            labels.iter().zip(noise).map(|(&l, x)| scale * l as f64 + 0.5 * x).collect()
        };
        let row = |pcs: &[Vec<f64>], assigned: &[usize]| {
            table_3_3_row(("Ce(0)", "grasping state"), pcs, &labels, assigned, "quick")
        };
        // PC1 carries the state: reproduced (no relabelling does as well, p = 1 / 2001).
        let r = row(&[carry(3.0, &a), a.clone(), b.clone()], &[0]);
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        assert_eq!(r.claim, "Table 3.3: PC1 of Ce(0) carries the grasping state");
        assert!(
            r.ours.starts_with("one-way ANOVA F of the grasping state, largest first: PC1 "),
            "{}",
            r.ours
        );
        // PC1 and PC2 the table's, PC3 not: PC2 has only the third largest F, yet only one
        // component the table does not name (PC3) beats it: reproduced.
        let pcs = [carry(4.0, &a), carry(1.5, &b), carry(4.0, &b), a.clone(), b.clone()];
        let r = row(&pcs, &[0, 1]);
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        assert!(r.ours.contains("largest first: PC1") && r.ours.contains(", PC2 "), "{}", r.ours);
        // A looser PC1 (η² 0.30, F 4.23, scipy.stats.f_oneway p = 0.067): 40,000 numpy
        // relabellings give p = 0.079, babble's 2000 the same within Monte-Carlo error: partly.
        let loose = vec![0.1, 0.5, -0.3, 0.8, 0.2, 0.4, 0.6, 0.9, 0.3, 1.0, 0.5, 0.7];
        let e = label_evidence(&[loose, a.clone(), b.clone()], &labels, &[0], 0);
        assert!(e.effect > 0.25 && (0.05..0.10).contains(&e.p), "{e:?}");
        assert_eq!(verdict(&e), Verdict::Partly);
        // The state lies in PC2 and PC3, not in the table's PC1: not reproduced.
        let r = row(&[a.clone(), carry(3.0, &a), carry(3.0, &b), b.clone()], &[0]);
        assert_eq!(r.verdict, Verdict::NotReproduced, "{}", r.test);
        // The weakest assignment decides: PC1 carries the state, the table's PC2 does not.
        let r = row(&[carry(3.0, &a), a.clone(), b.clone()], &[0, 1]);
        assert_eq!(r.verdict, Verdict::NotReproduced, "{}", r.test);
        assert!(
            r.test.contains("F of PC1") && r.test.contains("; label permutation (F of PC2)"),
            "{}",
            r.test
        );
        // One motion in a class: inconclusive.
        let one = [vec![0; 11], vec![1]].concat();
        let r = table_3_3_row(("Ce(0)", "grasping state"), &[a.clone(), b.clone()], &one, &[0], "quick");
        assert_eq!(r.verdict, Verdict::Inconclusive, "{}", r.test);
    }

    /// `grasping` grasping and `non` non-grasping targets of `tool`, the first `skipped` grasping
    /// ones executed without a grasp and the first `grasped` non-grasping ones with one.
    fn decided(
        tool: ToolKind,
        (grasping, non): (usize, usize),
        (skipped, grasped): (usize, usize),
    ) -> Vec<Point> {
        let point = |grasp: bool, executed_grasp: bool| Point {
            tool,
            touch: 0,
            grasp,
            executed_grasp,
            cs0: vec![],
            ce0: vec![],
            features: vec![],
        };
        let targets = (0..grasping).map(|k| point(true, k >= skipped));
        targets.chain((0..non).map(|k| point(false, k < grasped))).collect()
    }

    #[test]
    fn the_robot_decides_the_grasping_state_for_trained_and_untrained_tools() {
        let row = |trained: Vec<Point>, untrained: Vec<Point>| {
            decision_row(&[trained, untrained].concat(), "quick")
        };
        // 11 of 12 decisions right in each group against chance 50 %: binomial p = 13 / 4096 =
        // 0.0032 (scipy.stats.binomtest(11, 12, 0.5, alternative="greater")).
        let good = |tool| decided(tool, (6, 6), (1, 0));
        let r = row(good(ToolKind::T), good(ToolKind::C));
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        assert!(
            r.ours.contains(
                "trained: 11 of 12 match (chance 50 %); 0 non-grasping targets grasped, 1 grasping"
            ),
            "{}",
            r.ours
        );
        let e = decision_evidence(&decision_pairs(&good(ToolKind::I), true));
        assert!((e.p - 13.0 / 4096.0).abs() < 1e-12 && (e.effect - 5.0 / 12.0).abs() < 1e-12, "{e:?}");
        // 9 of 12 untrained decisions right: p = 0.073 (stats_reference.json): partly.
        let r = row(good(ToolKind::I), decided(ToolKind::L, (6, 6), (2, 1)));
        assert_eq!(r.verdict, Verdict::Partly, "{}", r.test);
        // Untrained motions that always grasp match the 8 grasping targets of 12: no better than
        // always deciding the larger state (effect 0): not reproduced.
        let r = row(good(ToolKind::T), decided(ToolKind::J, (8, 4), (0, 4)));
        assert_eq!(r.verdict, Verdict::NotReproduced, "{}", r.test);
        // Untrained targets that all grasp: nothing to decide, inconclusive.
        let r = row(good(ToolKind::T), decided(ToolKind::J, (6, 0), (0, 0)));
        assert_eq!(r.verdict, Verdict::Inconclusive, "{}", r.test);
        assert!(
            r.test.starts_with("trained: exact binomial") && r.test.contains("; untrained: "),
            "{}",
            r.test
        );
    }

    fn state_row((z, labels, trained): (Vec<[f64; 2]>, Vec<usize>, Vec<bool>)) -> Claim {
        let untrained: Vec<bool> = trained.iter().map(|t| !t).collect();
        let scores = [group_scores(&z, &z, &labels, &trained), group_scores(&z, &z, &labels, &untrained)];
        no_state_clusters_row(&z, &labels, &trained, &scores, "quick")
    }

    #[test]
    fn the_features_do_not_cluster_the_grasping_state_trained_or_untrained() {
        // 7 of 12 hits in each group (chance 50 %): 8 points above chance, within the margin.
        let r = state_row(groups(two_clusters(6, 5), two_clusters(6, 5)));
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        assert!(r.ours.contains("trained 58 % (chance 50 %"), "{}", r.ours);
        // The trained tools' features cluster (16 of 16, permutation p < 0.05): not reproduced.
        let r = state_row(groups(two_clusters(8, 0), two_clusters(6, 5)));
        assert_eq!(r.verdict, Verdict::NotReproduced, "{}", r.test);
        // 4 of 4 on 2 + 2 trained motions: 50 points above chance, but a third of the
        // relabellings do as well (p ~ 1/3): partly.
        let r = state_row(groups(two_clusters(2, 0), two_clusters(6, 5)));
        assert_eq!(r.verdict, Verdict::Partly, "{}", r.test);
        // Untrained motions of one grasp state only: inconclusive.
        let r = state_row(groups(two_clusters(6, 5), (nothing(6), vec![1; 6])));
        assert_eq!(r.verdict, Verdict::Inconclusive, "{}", r.test);
    }

    #[test]
    fn ce0_beating_the_features_does_not_show_the_features_fail_to_cluster() {
        // The old rows asked only that Ce(0) beat the features: codes 40 of 40, features 32 of
        // 40 (McNemar 8 : 0, p = 0.0078) is reproduced there, yet the features are 30 points
        // above chance.
        let (code, labels) = two_clusters(20, 0);
        let (features, _) = two_clusters(20, 8);
        let old = cluster_claim(Default::default(), &code, &features, &labels);
        assert_eq!(old.verdict, Verdict::Reproduced, "{}", old.test);
        let trained: Vec<bool> = (0..40usize).map(|k| k.is_multiple_of(2)).collect();
        let r = state_row((features, labels, trained));
        assert_eq!(r.verdict, Verdict::NotReproduced, "{}", r.test);
    }
}
