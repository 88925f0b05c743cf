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
//!
//! What the SOM learns (audit M15) is scored on the same images, each with its labels (bare
//! hand or tool; the Figure 3.4 key pose the arm heads to, [`key_pose_class`]) and the
//! simulator's object centre. For som-a/b, the SOM's best-matching units classify by unit
//! majority, and a k-NN classifies on the autoencoder's 15 features. Both are cross-validated
//! over whole motions and compared image by image by the exact McNemar test. For som-c, a third
//! map (5 x 5, of the bare hand's and T's images, Figure 3.15) is set against the trained
//! tools' 5 x 5 map on hand-vs-T. For som-d and 3.13-a's object, babble's detector
//! ([`object_centre`]) finds the object in each reconstruction. Its distance from the
//! simulator's centre is compared by the one-sided Wilcoxon signed-rank test: the SOMs'
//! against the autoencoder's, the autoencoder's against the mean image's. The thesis gives no
//! labels, classifiers, folds or detector, so all of them are babble's choices.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use babble_nn::matrix::Matrix;
use babble_nn::som::{Som, SomParams};
use babble_table::picture::Picture;
use babble_table::protocol::{Finish, Side};
use babble_table::render::encode_png;
use babble_table::{CameraParams, Motion, ToolKind};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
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
    BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED, bootstrap_two_sample_test, mcnemar_exact, mean, wilcoxon_signed_rank,
};
use crate::toolbody::{AeTrainer, Pipeline, ToolData, is_trained};

use super::fig3_12::config;

/// The chapter-3 pipeline of a run.
fn pipeline<'a>(ctx: &Context<'a>) -> Pipeline<'a> {
    Pipeline::new(config(ctx.settings), ctx.cache, ctx.progress)
}

/// Tools scored: every tool of the tabletop world (bare hand, I, T, L, reverse L, J, "|-", C).
const TOOLS: [ToolKind; 8] = ToolKind::ALL;

/// Per tool, each image's reconstruction MSE with `reconstruct` and its object-position error
/// ([`object_errors`], against the object centres of `labels`).
fn per_tool_scores(
    p: &Pipeline<'_>,
    labels: &BTreeMap<String, ImageLabels>,
    reconstruct: impl Fn(&Matrix) -> Result<Matrix>,
) -> Result<(Mse, ObjectErrors)> {
    let cam = &p.config.world.camera;
    let (mut mse, mut object) = (Vec::new(), ObjectErrors::default());
    for t in TOOLS {
        let images = p.tool_images(t)?;
        let rec = reconstruct(&images)?;
        let truth = labels.get(t.name()).map_or(&[][..], |l| &l.object[..]);
        object.per_image.insert(t.name().to_string(), object_errors(&images, &rec, truth, cam)?);
        mse.push((t, per_image_mse(&images, &rec)));
    }
    Ok((mse_of(&mse), object))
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

// --- Audit M15: what each image shows, where the object is, and who can tell ---------------

/// The key-pose class (one of 11) of sample `t` of motion `m` (audit M15; babble's choice, the thesis
/// names no per-image label of its "motion patterns"): the Figure 3.4 key pose the arm is at
/// or moving to. 0 is the initial pose (a), at `t = 0`. 1-4 are touches 0-3 (b), up to the touch
/// sample `key_steps[0]`. 5-6 are the left / right stretch (c), up to `key_steps[1]`. 7-10 are
/// the finish (d) after it: swing and pull after the left stretch, then after the right.
fn key_pose_class(m: &Motion, t: usize, key_steps: [usize; 3]) -> usize {
    let right = usize::from(m.stretch == Side::Right);
    if t == 0 {
        0
    } else if t <= key_steps[0] {
        1 + m.touch.min(3)
    } else if t <= key_steps[1] {
        5 + right
    } else {
        7 + 2 * right + usize::from(m.finish == Finish::Pull)
    }
}

/// What each image of one tool's [`Pipeline::tool_images`] shows (audit M15).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub(crate) struct ImageLabels {
    /// The image's motion, as its index among the tool's recordings: all images of a motion
    /// fall into one cross-validation fold ([`folds`]).
    pub motion: Vec<usize>,
    /// Its key-pose class, 0-10 ([`key_pose_class`]).
    pub key_pose: Vec<usize>,
    /// The simulator's object centre at the image's sample \[m\]: used by the cell, not
    /// recorded (the object errors are; empty when read back).
    #[serde(skip)]
    pub object: Vec<[f64; 2]>,
}

impl ImageLabels {
    fn len(&self) -> usize {
        self.motion.len()
    }
}

/// The labels of the images [`Pipeline::tool_images`] takes from `d`: sample `j = i * stride`
/// (motion-major) is image `i`.
fn labels_of(d: &ToolData, stride: usize, key_steps: [usize; 3]) -> ImageLabels {
    let mut labels = ImageLabels::default();
    for j in (0..d.len() * d.steps).step_by(stride.max(1)) {
        let (k, t) = (j / d.steps, j % d.steps);
        labels.motion.push(k);
        labels.key_pose.push(key_pose_class(&d.motions[k], t, key_steps));
        labels.object.push(d.object_at(k, t));
    }
    labels
}

/// The labels of every tool's images, by tool name.
fn all_labels(p: &Pipeline<'_>) -> Result<BTreeMap<String, ImageLabels>> {
    let stride = p.config.autoencoder.image_stride;
    let key_steps = p.config.world.protocol.key_steps;
    TOOLS
        .iter()
        .map(|&t| Ok((t.name().to_string(), labels_of(&p.tool_images_data(t)?, stride, key_steps))))
        .collect()
}

/// The centre of camera pixel `index` on the desk \[m\] (row 0 the far edge, as the camera
/// samples it: [`babble_table::camera`]).
fn pixel_centre(cam: &CameraParams, index: usize) -> [f64; 2] {
    let (r, c) = (index / cam.width, index % cam.width);
    let dx = (cam.view_max[0] - cam.view_min[0]) / cam.width as f64;
    let dy = (cam.view_max[1] - cam.view_min[1]) / cam.height as f64;
    [cam.view_min[0] + (c as f64 + 0.5) * dx, cam.view_max[1] - (r as f64 + 0.5) * dy]
}

/// The index of the brightest pixel (the first of equals).
fn brightest(image: &[f64]) -> usize {
    let best =
        image.iter().enumerate().fold((0, f64::NEG_INFINITY), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
    best.0
}

/// Where `image` shows the target object \[m\] (audit M15; babble's detector). The object is
/// the brightest body of the scene: grey 1.0, against the tool's 0.7, the arm's 0.4 and the
/// desk's 0 (`CameraParams`). So the detector takes the 3 x 3 pixels around the brightest
/// pixel and returns their centroid, each weighted by how much brighter than the tool it is.
/// If none is brighter, it returns the brightest pixel's centre.
fn object_centre(image: &[f64], cam: &CameraParams) -> [f64; 2] {
    let peak = brightest(image);
    let (r0, c0) = (peak / cam.width, peak % cam.width);
    let (mut w, mut x, mut y) = (0.0, 0.0, 0.0);
    for r in r0.saturating_sub(1)..(r0 + 2).min(cam.height) {
        for c in c0.saturating_sub(1)..(c0 + 2).min(cam.width) {
            let i = r * cam.width + c;
            let weight = (image[i] - cam.grey_tool).max(0.0);
            let [px, py] = pixel_centre(cam, i);
            (w, x, y) = (w + weight, x + weight * px, y + weight * py);
        }
    }
    if w > 0.0 { [x / w, y / w] } else { pixel_centre(cam, peak) }
}

/// How far above the tool's grey a pixel of an original image must be to hold object (the
/// rounding of the camera's block average).
const OBJECT_MARGIN: f64 = 1e-6;

/// Whether an original camera image shows the object: only the object can make a pixel
/// brighter than the tool's grey (an object partly under the arm still can).
fn shows_object(image: &[f64], cam: &CameraParams) -> bool {
    image.iter().any(|&v| v > cam.grey_tool + OBJECT_MARGIN)
}

/// Each image's object-position error in its reconstruction `rec` \[m\]: the distance of the
/// reconstruction's [`object_centre`] from the simulator's centre `truth`. `None` where the
/// original image does not show the object ([`shows_object`]).
fn object_errors(
    images: &Matrix,
    rec: &Matrix,
    truth: &[[f64; 2]],
    cam: &CameraParams,
) -> Result<Vec<Option<f64>>> {
    let pixels = cam.width * cam.height;
    if images.cols() != pixels || rec.cols() != pixels || truth.len() != images.rows() {
        return Err(Error::data(
            "object position",
            format!(
                "{} images of {} pixels, {} reconstructions of {}, {} object centres; the camera has {pixels}",
                images.rows(),
                images.cols(),
                rec.rows(),
                rec.cols(),
                truth.len()
            ),
        ));
    }
    Ok((0..images.rows())
        .map(|r| {
            let [x, y] = object_centre(rec.row(r), cam);
            let [tx, ty] = truth[r];
            shows_object(images.row(r), cam).then(|| (x - tx).hypot(y - ty))
        })
        .collect())
}

/// Object-position errors per image \[m\] ([`object_errors`]), by tool name, in
/// [`Pipeline::tool_images`] order; `None` where the original image does not show the object.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub(crate) struct ObjectErrors {
    /// The errors, by tool name.
    pub per_image: BTreeMap<String, Vec<Option<f64>>>,
}

impl ObjectErrors {
    /// The errors of the tools `keep` takes, tool after tool in [`TOOLS`] order.
    fn images(&self, keep: impl Fn(ToolKind) -> bool) -> Vec<Option<f64>> {
        concat(&self.per_image, &TOOLS.into_iter().filter(|&t| keep(t)).collect::<Vec<_>>())
    }
}

/// The images on which both `a` and `b` have an error (the object shown), as paired errors;
/// none when the two do not pair (different lengths).
fn visible_pairs(a: &[Option<f64>], b: &[Option<f64>]) -> (Vec<f64>, Vec<f64>) {
    if a.len() != b.len() {
        return (Vec::new(), Vec::new());
    }
    a.iter().zip(b).filter_map(|(x, y)| Some(((*x)?, (*y)?))).unzip()
}

/// Per-image values, by tool name.
type PerTool<T> = BTreeMap<String, Vec<T>>;

/// The values of `tools` in `per_tool`, concatenated in the order of `tools` (a missing tool
/// gives none).
fn concat<T: Clone>(per_tool: &BTreeMap<String, Vec<T>>, tools: &[ToolKind]) -> Vec<T> {
    tools.iter().flat_map(|t| per_tool.get(t.name()).cloned().unwrap_or_default()).collect()
}

/// The images of some tools, concatenated in their order, with what the classifiers are asked.
#[derive(Debug, Clone, Default, PartialEq)]
struct Samples {
    /// (tool's place in [`TOOLS`], motion): the cross-validation group.
    group: Vec<(usize, usize)>,
    /// 1 for the bare hand, 0 for a tool.
    hand: Vec<usize>,
    /// The key-pose class.
    key_pose: Vec<usize>,
}

fn samples(labels: &BTreeMap<String, ImageLabels>, tools: &[ToolKind]) -> Samples {
    let mut s = Samples::default();
    for &t in tools {
        let Some(l) = labels.get(t.name()) else { continue };
        let place = TOOLS.iter().position(|&u| u == t).unwrap_or(TOOLS.len());
        s.group.extend(l.motion.iter().map(|&m| (place, m)));
        s.hand.extend(std::iter::repeat_n(usize::from(t == ToolKind::Hand), l.len()));
        s.key_pose.extend_from_slice(&l.key_pose);
    }
    s
}

/// Cross-validation folds (babble's choice): 5, of whole motions, so that a motion's nearly
/// equal consecutive frames never sit on both sides.
pub(crate) const FOLDS: usize = 5;
/// Seed of the motions' shuffle into [`FOLDS`].
pub(crate) const FOLD_SEED: u64 = 15;

/// Each image's fold: the distinct groups, sorted, shuffled by `ChaCha8Rng::seed_from_u64(FOLD_SEED)`,
/// dealt round-robin into [`FOLDS`].
fn folds(groups: &[(usize, usize)]) -> Vec<usize> {
    let mut distinct = groups.to_vec();
    distinct.sort_unstable();
    distinct.dedup();
    distinct.shuffle(&mut ChaCha8Rng::seed_from_u64(FOLD_SEED));
    let fold: BTreeMap<(usize, usize), usize> =
        distinct.iter().enumerate().map(|(i, g)| (*g, i % FOLDS)).collect();
    groups.iter().map(|g| fold[g]).collect()
}

/// The first index of the largest count.
fn argmax(counts: &[usize]) -> usize {
    counts.iter().enumerate().fold((0, 0), |b, (i, &n)| if n > b.1 { (i, n) } else { b }).0
}

/// The SOM's cross-validated unit-majority classification (§3.5.1.1: "each input data is
/// classified to the locations of the reference vectors"). An image of fold `f` gets the
/// commonest label of the other folds' images with the same best-matching unit. If no such
/// image exists, it gets the other folds' commonest label. Ties go to the smaller label.
fn unit_majority(units: &[usize], labels: &[usize], folds: &[usize]) -> Vec<usize> {
    let classes = labels.iter().max().map_or(1, |m| m + 1);
    let n_units = units.iter().max().map_or(1, |m| m + 1);
    let mut predicted = vec![0; labels.len()];
    for f in 0..FOLDS {
        let (mut per_unit, mut overall) = (vec![vec![0; classes]; n_units], vec![0; classes]);
        for i in (0..labels.len()).filter(|&i| folds[i] != f) {
            per_unit[units[i]][labels[i]] += 1;
            overall[labels[i]] += 1;
        }
        for i in (0..labels.len()).filter(|&i| folds[i] == f) {
            let counts = &per_unit[units[i]];
            predicted[i] = argmax(if counts.iter().any(|&n| n > 0) { counts } else { &overall });
        }
    }
    predicted
}

/// k of the k-nearest-neighbour classifier on the autoencoder's features (babble's choice).
pub(crate) const KNN_K: usize = 5;

/// For each row of `features`, the [`KNN_K`] nearest rows (Euclidean) in the other folds,
/// nearest first (ties to the lower row).
fn neighbours(features: &Matrix, folds: &[usize]) -> Vec<Vec<usize>> {
    (0..features.rows())
        .into_par_iter()
        .map(|i| {
            let mut best: Vec<(f64, usize)> = Vec::with_capacity(KNN_K + 1);
            for j in (0..features.rows()).filter(|&j| folds[j] != folds[i]) {
                let d: f64 =
                    features.row(i).iter().zip(features.row(j)).map(|(a, b)| (a - b) * (a - b)).sum();
                if best.len() < KNN_K || d < best[best.len() - 1].0 {
                    best.insert(best.partition_point(|b| b.0 <= d), (d, j));
                    best.truncate(KNN_K);
                }
            }
            best.into_iter().map(|b| b.1).collect()
        })
        .collect()
}

/// The commonest label among each image's `neighbours`; a tie goes to the tied label of the
/// nearest neighbour.
fn vote(neighbours: &[Vec<usize>], labels: &[usize]) -> Vec<usize> {
    neighbours
        .iter()
        .map(|nb| {
            let mut count = BTreeMap::new();
            nb.iter().for_each(|&j| *count.entry(labels[j]).or_insert(0) += 1);
            let top = count.values().copied().max().unwrap_or(0);
            nb.iter().map(|&j| labels[j]).find(|l| count[l] == top).unwrap_or(0)
        })
        .collect()
}

/// `values` (in [`TOOLS`] order, as [`samples`] of every tool) cut back into tools.
fn split<T: Clone>(values: &[T], labels: &BTreeMap<String, ImageLabels>) -> BTreeMap<String, Vec<T>> {
    let mut at = 0;
    let mut out = BTreeMap::new();
    for t in TOOLS {
        let n = labels.get(t.name()).map_or(0, ImageLabels::len);
        out.insert(t.name().to_string(), values[at..(at + n).min(values.len())].to_vec());
        at = (at + n).min(values.len());
    }
    out
}

/// A k-NN's cross-validated answers on every tool's images, by tool.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub(crate) struct KnnAnswers {
    /// Hand vs tool (true: the bare hand).
    pub hand: PerTool<bool>,
    /// The key-pose class.
    pub key_pose: PerTool<usize>,
}

/// The cross-validated k-NN's answers ([`neighbours`], [`vote`]) on the `features_of` every
/// tool's images (the autoencoder's, or a SOM's eq. 3.5 features).
fn knn_predictions(
    p: &Pipeline<'_>,
    features_of: impl Fn(&Matrix) -> Result<Matrix>,
    labels: &BTreeMap<String, ImageLabels>,
) -> Result<KnnAnswers> {
    let per_tool = TOOLS.iter().map(|&t| features_of(&p.tool_images(t)?)).collect::<Result<Vec<_>>>()?;
    let features = stack(&per_tool)?;
    let s = samples(labels, &TOOLS);
    if s.hand.len() != features.rows() {
        return Err(Error::data("k-NN", format!("{} labels for {} images", s.hand.len(), features.rows())));
    }
    let nb = neighbours(&features, &folds(&s.group));
    let hand: Vec<bool> = vote(&nb, &s.hand).into_iter().map(|l| l == 1).collect();
    Ok(KnnAnswers { hand: split(&hand, labels), key_pose: split(&vote(&nb, &s.key_pose), labels) })
}

/// The rows of `parts`, one under the other.
fn stack(parts: &[Matrix]) -> Result<Matrix> {
    let cols = parts.first().map_or(0, Matrix::cols);
    let data: Vec<f64> = parts.iter().flat_map(|m| m.as_slice().iter().copied()).collect();
    Matrix::from_vec(data.len() / cols.max(1), cols, data)
        .ok_or_else(|| Error::data("images", "ragged images"))
}

/// What Figure 3.13's cell records per image for the object row and the SOM's rows (audit M15).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct AeImages {
    /// What each tool's images show, by tool name.
    pub labels: BTreeMap<String, ImageLabels>,
    /// The cross-validated k-NN's answers on the autoencoder's features.
    pub knn: KnnAnswers,
    /// The object-position errors of the autoencoder's reconstructions.
    pub object: ObjectErrors,
    /// Those of the mean image (the baseline that knows no scene).
    pub mean_image_object: ObjectErrors,
    /// Those of the original images: the detector's own error, the floor.
    pub original_object: ObjectErrors,
}

// --- Audit M15: the rules ------------------------------------------------------------------

/// Evidence that the classifier right on the images `better` beats the one right on `worse`,
/// on the same images: the effect is the difference in accuracy, the test the exact two-sided
/// McNemar test of the images on which they disagree (`test` names it), `n` the images (0 when
/// they do not pair).
fn mcnemar_evidence(better: &[bool], worse: &[bool], test: &str) -> Evidence {
    let n = if better.len() == worse.len() { better.len() } else { 0 };
    if n == 0 {
        return Evidence::new(f64::NAN, 0.0, test, f64::NAN, QUALITATIVE_ALPHA, 0);
    }
    let pairs = || better.iter().zip(worse);
    let b = pairs().filter(|&(x, y)| *x && !*y).count();
    let c = pairs().filter(|&(x, y)| !*x && *y).count();
    let effect = (b as f64 - c as f64) / n as f64;
    Evidence::new(effect, 0.0, test, mcnemar_exact(b as u64, c as u64), QUALITATIVE_ALPHA, n)
}

/// The share of `true`s.
fn accuracy(right: &[bool]) -> f64 {
    right.iter().filter(|&&r| r).count() as f64 / right.len().max(1) as f64
}

/// Per image, whether `predicted` is `labels`.
fn hits(predicted: &[usize], labels: &[usize]) -> Vec<bool> {
    predicted.iter().zip(labels).map(|(p, l)| p == l).collect()
}

/// One classification task of som-a/b on every tool's images: per image, whether the SOM's
/// unit majority and the autoencoder's k-NN give the right label.
#[derive(Debug, Clone, PartialEq)]
struct Task {
    /// What is classified (`hand vs tool`, `key pose`).
    name: &'static str,
    /// The SOM's hits.
    som: Vec<bool>,
    /// The autoencoder k-NN's hits.
    ae: Vec<bool>,
    /// The same k-NN's hits on the SOM's features, when the cell has them (printed only).
    som_knn: Option<Vec<bool>>,
}

/// Per image, whether `knn`'s answers are right: hand vs tool and key pose; `None` if they do
/// not pair with `s`.
fn knn_hits(knn: &KnnAnswers, s: &Samples) -> Option<[Vec<bool>; 2]> {
    let hand: Vec<usize> = concat(&knn.hand, &TOOLS).into_iter().map(usize::from).collect();
    let key = concat(&knn.key_pose, &TOOLS);
    (hand.len() == s.hand.len() && key.len() == s.key_pose.len())
        .then(|| [hits(&hand, &s.hand), hits(&key, &s.key_pose)])
}

/// The two tasks of som-a/b from Figure 3.13's per-image data and a SOM's best-matching units
/// (both by tool), with the k-NN on the SOM's features `som_knn` when given; none when the
/// images do not pair.
fn som_tasks(ae: &AeImages, units: &BTreeMap<String, Vec<usize>>, som_knn: Option<&KnnAnswers>) -> Vec<Task> {
    let s = samples(&ae.labels, &TOOLS);
    let units = concat(units, &TOOLS);
    let Some([ae_hand, ae_key]) = knn_hits(&ae.knn, &s) else { return Vec::new() };
    if units.len() != s.hand.len() {
        return Vec::new();
    }
    let [som_knn_hand, som_knn_key] =
        som_knn.and_then(|k| knn_hits(k, &s)).map_or([None, None], |h| h.map(Some));
    let f = folds(&s.group);
    vec![
        Task {
            name: "hand vs tool",
            som: hits(&unit_majority(&units, &s.hand, &f), &s.hand),
            ae: ae_hand,
            som_knn: som_knn_hand,
        },
        Task {
            name: "key pose",
            som: hits(&unit_majority(&units, &s.key_pose, &f), &s.key_pose),
            ae: ae_key,
            som_knn: som_knn_key,
        },
    ]
}

/// The McNemar test of som-a/b: the autoencoder k-NN's hits against the SOM's units.
fn task_evidence(t: &Task) -> Evidence {
    mcnemar_evidence(&t.ae, &t.som, "exact McNemar (autoencoder k-NN > SOM units, per image)")
}

/// The second McNemar test of som-a/b: the autoencoder k-NN's hits against the same k-NN's on
/// the SOM's eq. 3.5 features, so that the classifier cannot be what decides; `None` when the
/// cell has no k-NN on the SOM's features.
fn same_classifier_evidence(t: &Task) -> Option<Evidence> {
    t.som_knn.as_ref().map(|h| {
        mcnemar_evidence(
            &t.ae,
            h,
            "exact McNemar (autoencoder k-NN > the same k-NN on the SOM's features, per image)",
        )
    })
}

/// What the SOM rows print when a cell predates the per-image data.
const NO_IMAGES: &str = "no per-image data: the fig3.13 or SOM cell was made before audit M15; rerun them";

/// som-a / som-b: a `side` x `side` SOM tells apart the labels of the tasks named in `scored`
/// less well than the autoencoder: a k-NN on the autoencoder's features beats both the SOM's
/// units (majority label per unit) and the same k-NN on the SOM's eq. 3.5 features (so that a
/// k-NN against 25 unit majorities cannot decide it alone). Each scored task must show both
/// (exact McNemar, p < 0.05); the weakest decides. The other tasks are printed, not scored.
fn som_pattern_claim(claim: &str, thesis: &str, side: usize, tasks: &[Task], scored: &[&str]) -> Claim {
    let evidence: Vec<(&Task, Vec<(&str, Evidence)>)> = tasks
        .iter()
        .filter(|t| scored.contains(&t.name))
        .filter_map(|t| Some((t, vec![("units", task_evidence(t)), ("k-NN", same_classifier_evidence(t)?)])))
        .collect();
    let rule = format!(
        "for {}, each, against the SOM's units and against the same k-NN on the SOM's features: {}; classification \
         cross-validated over {FOLDS} folds of whole motions (seed {FOLD_SEED}), the SOM's units by the majority \
         label of each unit, the features by a {KNN_K}-NN (the autoencoder's 15, the SOM's eq. 3.5 ones; babble's \
         choices); the weakest deciding",
        scored.join(" and "),
        task_evidence(&Task { name: "", som: vec![], ae: vec![], som_knn: None })
            .rule("the autoencoder k-NN's accuracy exceeds the SOM's (the effect: the difference)")
    );
    if evidence.len() < scored.len() {
        return Claim {
            claim: claim.into(),
            thesis: thesis.into(),
            ours: NO_IMAGES.into(),
            verdict: Verdict::Inconclusive,
            rule,
            test: String::new(),
            cells: None,
        };
    }
    let ours: Vec<String> = tasks
        .iter()
        .map(|t| {
            let note = if scored.contains(&t.name) { "" } else { " (not scored)" };
            let same = t.som_knn.as_ref().map_or(String::new(), |h| {
                format!(", the same k-NN on the SOM's eq. 3.5 features {:.1} %", 100.0 * accuracy(h))
            });
            format!(
                "{}{note}: SOM {side}x{side} {:.1} %, autoencoder k-NN {:.1} %{same}",
                t.name,
                100.0 * accuracy(&t.som),
                100.0 * accuracy(&t.ae)
            )
        })
        .collect();
    Claim {
        claim: claim.into(),
        thesis: thesis.into(),
        ours: ours.join("; "),
        verdict: weakest(evidence.iter().flat_map(|(_, es)| es.iter().map(|(_, e)| verdict(e)))),
        rule,
        test: evidence
            .iter()
            .flat_map(|(t, es)| {
                es.iter().map(move |(against, e)| format!("{} vs SOM {against}: {}", t.name, e.summary()))
            })
            .collect::<Vec<_>>()
            .join("; "),
        cells: None,
    }
}

/// som-c's data: per image of the bare hand and of T, whether the hand+T SOM's and the
/// all-tools SOM's unit majorities ([`unit_majority`], folds over these images) say "hand"
/// exactly for the hand's images; none when the images do not pair.
fn hand_t_hits(
    labels: &BTreeMap<String, ImageLabels>,
    hand_t: &BTreeMap<String, Vec<usize>>,
    all_tools: &BTreeMap<String, Vec<usize>>,
) -> Option<(Vec<bool>, Vec<bool>)> {
    let tools = [ToolKind::Hand, ToolKind::T];
    let s = samples(labels, &tools);
    let (a, b) = (concat(hand_t, &tools), concat(all_tools, &tools));
    if a.len() != s.hand.len() || b.len() != s.hand.len() {
        return None;
    }
    let f = folds(&s.group);
    Some((hits(&unit_majority(&a, &s.hand, &f), &s.hand), hits(&unit_majority(&b, &s.hand, &f), &s.hand)))
}

/// som-c: the 5x5 SOM of the bare hand's and T's images tells them apart better than the 5x5
/// SOM of the trained tools' images, on the same images (exact McNemar, p < 0.05).
fn hand_t_claim(hits: Option<&(Vec<bool>, Vec<bool>)>) -> Claim {
    let (hand_t, all) = hits.map_or((&[][..], &[][..]), |(a, b)| (&a[..], &b[..]));
    let e = mcnemar_evidence(hand_t, all, "exact McNemar (hand+T SOM > trained-tools SOM, per image)");
    let ours = if hits.is_none() {
        NO_IMAGES.to_string()
    } else {
        format!(
            "hand vs T, 5x5 SOM of hand + T images {:.1} %, of I + T images {:.1} %",
            100.0 * accuracy(hand_t),
            100.0 * accuracy(all)
        )
    };
    Claim::scored(
        "an SOM of the bare hand and T alone tells them apart better than the SOM of the trained tools"
            .into(),
        "qualitative (§3.5.1.1, Fig. 3.15: learned accurately with few tools)".into(),
        ours,
        &e,
        &format!(
            "the hand+T SOM's unit-majority accuracy on the hand's and T's images exceeds the I+T SOM's (both 5x5; \
             {FOLDS}-fold cross-validation over whole motions, seed {FOLD_SEED})"
        ),
    )
}

/// Mean of the errors \[m\] in cm, or "none".
fn cm(errors: &[f64]) -> String {
    if errors.is_empty() { "none".into() } else { format!("{:.1} cm", 100.0 * mean(errors)) }
}

/// som-d: each SOM's (`side`, errors) object-position errors exceed the autoencoder's `ae`, on
/// the images of every tool that show the object ([`paired_evidence`], size 0), the weaker
/// deciding.
fn som_object_claim(soms: &[(usize, Option<&ObjectErrors>)], ae: Option<&ObjectErrors>) -> Claim {
    let test = "Wilcoxon signed-rank (SOM > autoencoder object error, per image)";
    let mut evidence = Vec::new();
    let mut ours = Vec::new();
    for &(side, som) in soms {
        let (s, a) = match (som, ae) {
            (Some(s), Some(a)) => visible_pairs(&s.images(|_| true), &a.images(|_| true)),
            _ => (Vec::new(), Vec::new()),
        };
        ours.push(format!("SOM {side}x{side} {}", cm(&s)));
        evidence.push((side, paired_evidence(&s, &a, 0.0, test)));
    }
    let ae_errors: Vec<f64> =
        ae.map_or_else(Vec::new, |a| a.images(|_| true).into_iter().flatten().collect());
    ours.push(format!("autoencoder {}", cm(&ae_errors)));
    let missing = ae.is_none() || soms.iter().any(|(_, s)| s.is_none());
    let rule = Evidence::new(0.0, 0.0, test, f64::NAN, QUALITATIVE_ALPHA, 0).rule(
        "the SOM's error of the object's position exceeds the autoencoder's (the effect: the share of the SOM's \
         error the autoencoder removes)",
    );
    Claim {
        claim: "the SOM recovers the target object's position worse than the autoencoder".into(),
        thesis: "qualitative (§3.5.1.2: the object's features unclear in the SOM)".into(),
        ours: if missing {
            NO_IMAGES.into()
        } else {
            format!("mean object-position error: {}", ours.join(", "))
        },
        verdict: if missing || evidence.is_empty() {
            Verdict::Inconclusive
        } else {
            weakest(evidence.iter().map(|(_, e)| verdict(e)))
        },
        rule: format!(
            "for every SOM (5x5, 10x10), on the images of every tool that show the object: {rule}; the object's position \
             is babble's detector's (the centroid of the pixels brighter than the tool around the brightest); the \
             weaker SOM deciding"
        ),
        test: evidence
            .iter()
            .map(|(s, e)| format!("{s}x{s}: {}", e.summary()))
            .collect::<Vec<_>>()
            .join("; "),
        cells: None,
    }
}

/// 3.13-a's object part (and som-e's): the autoencoder's object-position errors against the
/// mean image's, on the images that show the object, trained and untrained tools each
/// ([`paired_evidence`] of size [`RECOVERY_REDUCTION`], the image row's level), the weaker deciding.
fn object_recovery_claim(images: Option<&AeImages>) -> Claim {
    let test = "Wilcoxon signed-rank (mean image > autoencoder object error, per image)";
    let group = |trained: bool| {
        images.map_or((Vec::new(), Vec::new()), |i| {
            let keep = |t: ToolKind| is_trained(t) == trained;
            visible_pairs(&i.mean_image_object.images(keep), &i.object.images(keep))
        })
    };
    let (trained, untrained) = (group(true), group(false));
    let evidence = [&trained, &untrained].map(|(m, a)| paired_evidence(m, a, RECOVERY_REDUCTION, test));
    let ours = images.map_or_else(
        || NO_IMAGES.to_string(),
        |i| {
            let floor = i.original_object.images(|_| true).into_iter().flatten().collect::<Vec<f64>>();
            format!(
                "mean object-position error: autoencoder trained {}, untrained {}; mean image trained {}, untrained {}; \
                 the detector on the originals {} ({} of {} images show the object)",
                cm(&trained.1),
                cm(&untrained.1),
                cm(&trained.0),
                cm(&untrained.0),
                cm(&floor),
                floor.len(),
                i.original_object.images(|_| true).len()
            )
        },
    );
    Claim {
        claim: "the autoencoder's reconstructions recover the target object's position".into(),
        thesis: "qualitative (Fig. 3.13, §3.5.1.2: the target object recovered, even with unknown tools)".into(),
        ours,
        verdict: weakest(evidence.iter().map(verdict)),
        rule: format!(
            "for trained and for untrained tools each, on the images that show the object: {}; the position is \
             babble's detector's (the centroid of the pixels brighter than the tool around the brightest); the weaker \
             group deciding",
            evidence[0].rule(&format!(
                "the autoencoder's error is at most {RECOVERY_REDUCTION} x the mean image's (the image row's level)"
            ))
        ),
        test: format!("trained: {}; untrained: {}", evidence[0].summary(), evidence[1].summary()),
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
    /// Per-image labels, k-NN answers and object-position errors (audit M15); `None` in cells
    /// made before.
    #[serde(default)]
    pub images: Option<AeImages>,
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
    /// The images the map trained on (`trained_tools` in cells made before audit M15).
    #[serde(default)]
    pub trained_on: SomImages,
    /// Each image's best-matching unit, by tool, in [`Pipeline::tool_images`] order (audit M15);
    /// `None` in cells made before.
    #[serde(default)]
    pub units: Option<BTreeMap<String, Vec<usize>>>,
    /// The object-position errors of the map's reconstructions (audit M15); `None` in cells
    /// made before.
    #[serde(default)]
    pub object: Option<ObjectErrors>,
    /// The same k-NN as the autoencoder's, on the map's eq. 3.5 features: what the map's
    /// features hold with the autoencoder's classifier (context of som-a/b, not scored);
    /// `None` in cells made before audit M15.
    #[serde(default)]
    pub knn: Option<KnnAnswers>,
}

/// The images a SOM trains on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum SomImages {
    /// The autoencoder's training images, of the trained tools I and T (Figure 3.14's maps).
    #[default]
    TrainedTools,
    /// The bare hand's and T's images (Figure 3.15, som-c).
    HandAndT,
}

impl SomImages {
    /// The training images.
    fn images(self, p: &Pipeline<'_>) -> Result<Matrix> {
        match self {
            Self::TrainedTools => p.training_images(),
            Self::HandAndT => stack(&[p.tool_images(ToolKind::Hand)?, p.tool_images(ToolKind::T)?]),
        }
    }
}

/// The scores of "reconstructing" every image as the mean training image: what a network that
/// learned nothing about the scene achieves, the floor any claim of recovery must beat.
fn mean_image_baseline(
    p: &Pipeline<'_>,
    labels: &BTreeMap<String, ImageLabels>,
) -> Result<(Mse, ObjectErrors)> {
    let train = p.training_images()?;
    let mut mean = vec![0.0; train.cols()];
    for r in 0..train.rows() {
        mean.iter_mut().zip(train.row(r)).for_each(|(m, v)| *m += v / train.rows() as f64);
    }
    per_tool_scores(p, labels, |x| {
        let mut m = Matrix::zeros(x.rows(), x.cols());
        (0..x.rows()).for_each(|r| m.row_mut(r).copy_from_slice(&mean));
        Ok(m)
    })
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
        let labels = all_labels(&p)?;
        let (mse, object) = per_tool_scores(&p, &labels, |x| Ok(net.reconstruct(x)?))?;
        let (mean_image_baseline, mean_image_object) = mean_image_baseline(&p, &labels)?;
        let (_, original_object) = per_tool_scores(&p, &labels, |x| Ok(x.clone()))?;
        let knn = knn_predictions(&p, |x| Ok(net.features(x)?), &labels)?;
        let images = AeImages { labels, knn, object, mean_image_object, original_object };
        let result =
            AutoencoderResult { mse, training_seconds: seconds, mean_image_baseline, images: Some(images) };
        to_result(cell, &result)
    }
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        let typed: Vec<(&Cell, AutoencoderResult)> = typed_results(results)?;
        let r = &typed.first().ok_or_else(|| Error::data(dir, "no autoencoder cell"))?.1;
        write_json(&dir.join("summary.json"), r)?;
        write_tool_table(&dir.join("reconstruction_mse.csv"), &r.mse)?;
        let p = pipeline(ctx);
        let trainer = match p.config.autoencoder.trainer {
            AeTrainer::HessianFree(_) => "Hessian-free",
            AeTrainer::Adam(_) => "Adam",
        };
        // The figures need the network and the pictures, which a run on record does not keep;
        // the claims come from the cell alone.
        let draw = || -> Result<Vec<PathBuf>> {
            let (net, info) = (p.autoencoder()?, p.autoencoder_training()?);
            let figure = dir.join("reconstructions.png");
            draw_reconstructions(&p, &figure, |x| Ok(net.reconstruct(x)?))?;
            let [_, loss_png] = draw_training_curve(&dir.join("training_loss"), &info, trainer)?;
            Ok(vec![relative(dir, &figure), relative(dir, &loss_png)])
        };
        let figures = ctx.figure_unless_on_record(draw())?.unwrap_or_default();
        Ok(Reduced {
            claims: vec![
                recovery_claim(r, trainer),
                unknown_claim(r),
                object_recovery_claim(r.images.as_ref()),
            ],
            figures,
            ..Reduced::default()
        })
    }
}

/// The SOM baseline (§3.5.1.1): 5 x 5 and 10 x 10 maps of the trained tools' images, and a
/// 5 x 5 map of the bare hand's and T's (Figure 3.15), against the autoencoder.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct SomBaseline;

fn som_params(settings: &Settings, side: usize) -> SomParams {
    SomParams { rows: side, cols: side, epochs: if settings.quick { 5 } else { 20 }, ..SomParams::default() }
}

/// The cell of the hand+T map (som-c).
const HAND_T_CELL: &str = "som5x5-hand-t";

impl Experiment for SomBaseline {
    fn id(&self) -> &'static str {
        "som"
    }
    fn title(&self) -> &'static str {
        "self-organising-map features against the autoencoder (reconstruction, classes, object position)"
    }
    fn depends_on(&self) -> &'static [&'static str] {
        &["fig3.13"]
    }
    fn expected_seconds(&self, settings: &Settings) -> f64 {
        if settings.quick { 40.0 } else { 400.0 }
    }
    fn cells(&self, _: &Settings) -> Result<Vec<Cell>> {
        let mut cells: Vec<Cell> =
            [5, 10].iter().map(|s| Cell { id: format!("som{s}x{s}"), params: json!({"side": s}) }).collect();
        cells
            .push(Cell { id: HAND_T_CELL.into(), params: json!({"side": 5, "images": SomImages::HandAndT}) });
        Ok(cells)
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<Value> {
        let side = cell.params["side"]
            .as_u64()
            .ok_or_else(|| Error::data(&cell.id, format!("side is not a number: {}", cell.params["side"])))?
            as usize;
        let trained_on: SomImages = match cell.params.get("images") {
            None => SomImages::default(),
            Some(v) => serde_json::from_value(v.clone()).map_err(|e| Error::data(&cell.id, e.to_string()))?,
        };
        let p = pipeline(ctx);
        let som = Som::train(&trained_on.images(&p)?, &som_params(ctx.settings, side))?;
        let labels = all_labels(&p)?;
        let (mse, object) = per_tool_scores(&p, &labels, |x| Ok(som.reconstruct(x)?))?;
        let knn = knn_predictions(&p, |x| Ok(som.features(x)?), &labels)?;
        let units = TOOLS
            .iter()
            .map(|&t| {
                let images = p.tool_images(t)?;
                let bmu = (0..images.rows()).map(|r| som.best_matching_unit(images.row(r))).collect();
                Ok((t.name().to_string(), bmu))
            })
            .collect::<Result<BTreeMap<String, Vec<usize>>>>()?;
        let reference_vectors = som.reference_vectors().as_slice().to_vec();
        let (units, object, knn) = (Some(units), Some(object), Some(knn));
        let r = SomResult { mse, side, reference_vectors, trained_on, units, object, knn };
        to_result(cell, &r)
    }
    fn reduce(&self, _: &Context<'_>, results: &[(Cell, Value)], dir: &Path) -> Result<Reduced> {
        let out = dir.parent().unwrap_or(dir);
        let ae: AutoencoderResult = read_json(&out.join("fig3.13").join("summary.json"))?;
        let mut summary = json!({"autoencoder": {"per_tool": ae.mse.per_tool, "trained_mse": ae.mse.trained_mse, "untrained_mse": ae.mse.untrained_mse}});
        let mut figures = Vec::new();
        let typed: Vec<(&Cell, SomResult)> = typed_results(results)?;
        for (cell, r) in &typed {
            let path = dir.join(format!("reference_vectors_{}.png", cell.id.trim_start_matches("som")));
            draw_reference_vectors(&path, &r.reference_vectors, r.side)?;
            figures.push(relative(dir, &path));
            let m = &r.mse;
            summary[cell.id.as_str()] = json!({"side": r.side, "trained_on": r.trained_on, "mse": {"per_tool": m.per_tool, "trained_mse": m.trained_mse, "untrained_mse": m.untrained_mse}});
        }
        write_json(&dir.join("summary.json"), &summary)?;
        Ok(Reduced { claims: som_claims(&ae, &typed), figures, ..Reduced::default() })
    }
}

/// The som experiment's rows: som-f (R27, reconstruction error), som-a and som-b (classes),
/// som-c (the hand+T map), som-d (the object's position).
fn som_claims(ae: &AutoencoderResult, typed: &[(&Cell, SomResult)]) -> Vec<Claim> {
    let maps: Vec<&SomResult> =
        typed.iter().map(|(_, r)| r).filter(|r| r.trained_on == SomImages::TrainedTools).collect();
    let by_side = |side: usize| maps.iter().find(|r| r.side == side).copied();
    let tasks = |side: usize| match (ae.images.as_ref(), by_side(side)) {
        (Some(i), Some(r)) => r.units.as_ref().map_or_else(Vec::new, |u| som_tasks(i, u, r.knn.as_ref())),
        _ => Vec::new(),
    };
    let hand_t = typed.iter().find(|(c, _)| c.id == HAND_T_CELL).and_then(|(_, r)| r.units.as_ref());
    let hits = match (ae.images.as_ref(), hand_t, by_side(5).and_then(|r| r.units.as_ref())) {
        (Some(i), Some(a), Some(b)) => hand_t_hits(&i.labels, a, b),
        _ => None,
    };
    let objects: Vec<(usize, Option<&ObjectErrors>)> =
        maps.iter().map(|r| (r.side, r.object.as_ref())).collect();
    let soms: Vec<(usize, Mse)> = maps.iter().map(|r| (r.side, r.mse.clone())).collect();
    vec![
        som_claim(&soms, &ae.mse),
        som_pattern_claim(
            "a 5x5 SOM's units tell the bare hand from the tools and the key poses less well than the autoencoder's features",
            "qualitative (§3.5.1.1, Fig. 3.14: neither hand vs tools nor the motion patterns learned)",
            5,
            &tasks(5),
            &["hand vs tool", "key pose"],
        ),
        som_pattern_claim(
            "a 10x10 SOM's units still tell the key poses less well than the autoencoder's features",
            "qualitative (§3.5.1.1: the motion patterns still not learned at 10x10)",
            10,
            &tasks(10),
            &["key pose"],
        ),
        hand_t_claim(hits.as_ref()),
        som_object_claim(&objects, ae.images.as_ref().map(|i| &i.object)),
    ]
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
        AutoencoderResult { mse: ae, training_seconds: 1.0, mean_image_baseline: baseline, images: None }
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

    // --- Audit M15 ---------------------------------------------------------------------------

    fn motion(touch: usize, stretch: Side, finish: Finish) -> Motion {
        Motion { tool: ToolKind::T, object_location: 0, touch, stretch, finish, grasp: false }
    }

    #[test]
    fn an_images_key_pose_is_the_figure_3_4_pose_its_arm_heads_to() {
        let keys = [9, 19, 29];
        let m = motion(2, Side::Right, Finish::Pull);
        let classes: Vec<usize> =
            [0, 1, 9, 10, 19, 20, 29].iter().map(|&t| key_pose_class(&m, t, keys)).collect();
        assert_eq!(classes, [0, 3, 3, 6, 6, 10, 10]);
        assert_eq!(key_pose_class(&motion(0, Side::Left, Finish::Swing), 25, keys), 7);
    }

    #[test]
    fn labels_follow_the_stride_of_the_scored_images() {
        let (steps, n) = (30, 2);
        let motions = vec![motion(0, Side::Left, Finish::Swing), motion(3, Side::Right, Finish::Pull)];
        let object: Vec<f64> = (0..n * steps).flat_map(|j| [j as f64, 0.5]).collect();
        let d = ToolData {
            tool: ToolKind::T,
            motions,
            motion_index: vec![0, 127],
            steps,
            pixels: 1,
            joints: vec![0.0; n * steps * 3],
            images: vec![0.0; n * steps],
            grasp: vec![0.0; n * steps],
            object,
        };
        let l = labels_of(&d, 4, [9, 19, 29]);
        // Samples 0, 4, ..., 56: 15 images; image 8 (sample 32) is motion 1's frame 2.
        assert_eq!(l.len(), 15);
        assert_eq!((l.motion[8], l.key_pose[8], l.object[8]), (1, 4, [32.0, 0.5]));
        assert_eq!((l.motion[7], l.key_pose[7]), (0, 7), "sample 28 is motion 0's swing");
    }

    #[test]
    fn the_detector_finds_the_object_the_tabletop_camera_draws() {
        let model = babble_table::TableModel::new(babble_table::WorldParams::default()).unwrap();
        let cam = &model.params().camera;
        let p = &model.params().protocol;
        let pose = babble_table::PlanarPose::new(p.tool_pose[0], p.tool_pose[1], p.tool_pose[2].to_radians());
        // Each protocol object location, and one off the pixel grid, with T on the desk.
        for object in p.object_locations.iter().copied().chain([[0.013, 0.587]]) {
            let state = babble_table::SceneState {
                joints: p.initial_joints_deg.map(f64::to_radians),
                tool: ToolKind::T,
                tool_pose: pose,
                object,
            };
            let image = model.camera().capture(model.arm(), &state, model.object_radius()).pixels;
            assert!(shows_object(&image, cam), "{object:?}");
            let [x, y] = object_centre(&image, cam);
            // Within half a camera pixel (4 cm) of the simulator's centre.
            assert!((x - object[0]).hypot(y - object[1]) < 0.02, "{object:?}: found {x:.3}, {y:.3}");
        }
        // No pixel brighter than the tool: no object shown; the detector falls back on the
        // brightest pixel's centre.
        let mut image = vec![0.0; cam.width * cam.height];
        image[5 * cam.width + 7] = cam.grey_tool;
        assert!(!shows_object(&image, cam));
        assert_eq!(object_centre(&image, cam), pixel_centre(cam, 5 * cam.width + 7));
        let e = object_errors(
            &Matrix::from_vec(1, image.len(), image.clone()).unwrap(),
            &Matrix::from_vec(1, image.len(), image).unwrap(),
            &[[0.0, 0.0]],
            cam,
        )
        .unwrap();
        assert_eq!(e, [None]);
    }

    #[test]
    fn folds_hold_whole_motions_and_depend_on_the_seed_only() {
        let groups: Vec<(usize, usize)> = (0..40).flat_map(|m| [(m % 3, m), (m % 3, m)]).collect();
        let f = folds(&groups);
        assert!(f.chunks(2).all(|c| c[0] == c[1]), "a motion's images share a fold");
        assert!((0..FOLDS).all(|k| f.iter().filter(|&&x| x == k).count() == 16), "{f:?}");
        assert_eq!(f, folds(&groups), "seeded");
    }

    #[test]
    fn unit_majority_reads_the_other_folds_only() {
        // Unit 0 holds label 1 on folds 1-4; unit 1 appears only in fold 0 (falls back on the
        // other folds' commonest label, 1); unit 2 ties 1:1 (the smaller label, 0).
        let units = [0, 0, 0, 0, 0, 1, 2, 2];
        let labels = [0, 1, 1, 1, 1, 0, 1, 0];
        let folds = [0, 1, 2, 3, 4, 0, 1, 2];
        assert_eq!(unit_majority(&units, &labels, &folds), [1, 1, 1, 1, 1, 1, 0, 1]);
    }

    #[test]
    fn the_knn_votes_among_the_other_folds_nearest() {
        // Points on a line; point 0's five nearest outside fold 0 are points 2..7.
        let x: Vec<f64> = (0..10).map(f64::from).collect();
        let features = Matrix::from_vec(10, 1, x).unwrap();
        let folds = [0, 0, 1, 1, 2, 2, 3, 3, 4, 4];
        let nb = neighbours(&features, &folds);
        assert_eq!(nb[0], [2, 3, 4, 5, 6]);
        let labels = [1, 1, 1, 0, 0, 1, 1, 0, 0, 0];
        assert_eq!(vote(&nb, &labels)[0], 1, "1, 0, 0, 1, 1 from points 2-6: label 1 wins 3 to 2");
        let tie = vote(&[vec![3, 2, 4, 5]], &labels);
        assert_eq!(tie, [0], "2 to 2: the nearest's label");
    }

    /// Per-image hits: `k` of the first classifier's and `m` of the second's right on `n` images,
    /// the disagreements all `b` one way and `c` the other.
    fn paired_hits(b: usize, c: usize, both: usize, neither: usize) -> (Vec<bool>, Vec<bool>) {
        let mut x = Vec::new();
        x.extend(std::iter::repeat_n((true, false), b));
        x.extend(std::iter::repeat_n((false, true), c));
        x.extend(std::iter::repeat_n((true, true), both));
        x.extend(std::iter::repeat_n((false, false), neither));
        x.into_iter().unzip()
    }

    /// A task where the autoencoder's k-NN alone is right on `b` images and the SOM (its units,
    /// and the k-NN on its features alike) alone on `c`.
    fn task(name: &'static str, b: usize, c: usize) -> Task {
        let (ae, som) = paired_hits(b, c, 20, 5);
        Task { name, som_knn: Some(som.clone()), som, ae }
    }

    #[test]
    fn the_soms_units_tell_classes_apart_less_well_than_the_autoencoder() {
        // Exact McNemar, two-sided binomial: 10 to 0, p = 2 / 2^10 = 0.0020; 9 to 2,
        // p = 2 (1 + 11 + 55) / 2^11 = 0.0654 (scipy.stats.binomtest(2, 11).pvalue).
        let e = task_evidence(&task("key pose", 9, 2));
        assert!((e.p - 134.0 / 2048.0).abs() < 1e-12, "{e:?}");
        let both = ["hand vs tool", "key pose"];
        let row = |tasks: &[Task], scored: &[&str]| som_pattern_claim("c", "t", 5, tasks, scored);
        let r = row(&[task("hand vs tool", 10, 0), task("key pose", 10, 0)], &both);
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        assert!(r.ours.starts_with("hand vs tool: SOM 5x5 57.1 %, autoencoder k-NN 85.7 %"), "{}", r.ours);
        assert_eq!(
            row(&[task("hand vs tool", 10, 0), task("key pose", 9, 2)], &both).verdict,
            Verdict::Partly
        );
        assert_eq!(
            row(&[task("hand vs tool", 4, 4), task("key pose", 10, 0)], &both).verdict,
            Verdict::NotReproduced,
            "the SOM as good on one task"
        );
        // The 10x10 row scores the key pose only: hand vs tool is printed, not scored.
        let r = row(&[task("hand vs tool", 4, 4), task("key pose", 10, 0)], &["key pose"]);
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        assert!(
            r.ours.contains("hand vs tool (not scored)") && !r.test.contains("hand vs tool"),
            "{}",
            r.ours
        );
        // The SOM's units lose to the autoencoder's k-NN, but the same k-NN on the SOM's features
        // is as good: the classifier, not the features, made the difference (the rule before
        // this said reproduced).
        let mut unfair = task("key pose", 10, 0);
        unfair.som_knn = Some(unfair.ae.clone());
        let r = row(&[task("hand vs tool", 10, 0), unfair.clone()], &both);
        assert_eq!(r.verdict, Verdict::NotReproduced, "{}", r.test);
        assert!(r.test.contains("key pose vs SOM k-NN"), "{}", r.test);
        // Cells made before M15 have no tasks; a cell without the k-NN on the SOM's features
        // cannot be scored either.
        let r = row(&[], &both);
        assert_eq!(r.verdict, Verdict::Inconclusive);
        assert_eq!(r.ours, NO_IMAGES);
        unfair.som_knn = None;
        assert_eq!(row(&[task("hand vs tool", 10, 0), unfair], &both).verdict, Verdict::Inconclusive);
    }

    #[test]
    fn the_tasks_pair_the_soms_units_with_the_autoencoders_answers_image_by_image() {
        // Every tool: 10 images, 2 a motion, key poses 0-4 twice. The SOM's unit is the key
        // pose, so its units hold the key pose but mix the hand with the tools.
        let of = |_| ImageLabels {
            motion: (0..10).map(|i| i / 2).collect(),
            key_pose: (0..10).map(|i| i % 5).collect(),
            object: Vec::new(),
        };
        let labels: BTreeMap<String, ImageLabels> = TOOLS.map(|t| (t.name().to_string(), of(t))).into();
        let per_tool = |f: &dyn Fn(ToolKind, &ImageLabels) -> Vec<usize>| -> PerTool<usize> {
            TOOLS.map(|t| (t.name().to_string(), f(t, &labels[t.name()]))).into()
        };
        let knn = KnnAnswers {
            hand: TOOLS.map(|t| (t.name().to_string(), vec![t == ToolKind::Hand; 10])).into(),
            key_pose: per_tool(&|_, l| l.key_pose.clone()),
        };
        let images = AeImages {
            labels: labels.clone(),
            knn: knn.clone(),
            object: ObjectErrors::default(),
            mean_image_object: ObjectErrors::default(),
            original_object: ObjectErrors::default(),
        };
        let units = per_tool(&|_, l| l.key_pose.clone());
        let tasks = som_tasks(&images, &units, Some(&knn));
        assert_eq!(tasks.iter().map(|t| t.name).collect::<Vec<_>>(), ["hand vs tool", "key pose"]);
        assert_eq!(
            (accuracy(&tasks[0].som), accuracy(&tasks[0].ae)),
            (0.875, 1.0),
            "the hand's 10 images lost"
        );
        assert_eq!(accuracy(&tasks[1].som), 1.0);
        let r = som_pattern_claim("c", "t", 5, &tasks, &["hand vs tool", "key pose"]);
        assert!(
            r.ours
                .contains("key pose: SOM 5x5 100.0 %, autoencoder k-NN 100.0 %, the same k-NN on the SOM's"),
            "{}",
            r.ours
        );
        // 10 to 0 on hand vs tool (p = 0.002), equal on the key pose: not reproduced.
        assert_eq!(r.verdict, Verdict::NotReproduced, "{}", r.test);
        // Units for fewer images than the labels: no tasks.
        let short = per_tool(&|_, l| l.key_pose[..9].to_vec());
        assert!(som_tasks(&images, &short, None).is_empty());
    }

    /// Labels of `hand` and `t` images of the bare hand and T, two images a motion.
    fn hand_t_labels(hand: usize, t: usize) -> BTreeMap<String, ImageLabels> {
        let of = |n: usize| ImageLabels {
            motion: (0..n).map(|i| i / 2).collect(),
            key_pose: vec![0; n],
            object: vec![[0.0, 0.5]; n],
        };
        [(ToolKind::Hand, of(hand)), (ToolKind::T, of(t))].map(|(k, l)| (k.name().to_string(), l)).into()
    }

    #[test]
    fn a_hand_and_t_som_tells_them_apart_better() {
        let labels = hand_t_labels(20, 40);
        let units = |hand: Vec<usize>, t: Vec<usize>| -> BTreeMap<String, Vec<usize>> {
            [("hand".to_string(), hand), ("T".to_string(), t)].into()
        };
        // The hand+T map gives the hand its own units; the I+T map mixes hand and T in unit 0.
        let separate = units(vec![1; 20], vec![0; 40]);
        let mixed = units(vec![0; 20], vec![0; 40]);
        let hits = hand_t_hits(&labels, &separate, &mixed).unwrap();
        assert!(hits.0.iter().all(|&h| h) && hits.1.iter().filter(|&&h| h).count() == 40, "{hits:?}");
        let r = hand_t_claim(Some(&hits));
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        assert!(r.ours.contains("hand + T images 100.0 %, of I + T images 66.7 %"), "{}", r.ours);
        // 9 to 2 disagreements: p = 0.0654, partly.
        assert_eq!(hand_t_claim(Some(&paired_hits(9, 2, 30, 0))).verdict, Verdict::Partly);
        // Both maps separate them: not reproduced.
        let same = hand_t_hits(&labels, &separate, &separate).unwrap();
        assert_eq!(hand_t_claim(Some(&same)).verdict, Verdict::NotReproduced);
        // The map or the images missing: inconclusive.
        assert_eq!(hand_t_claim(None).verdict, Verdict::Inconclusive);
        assert!(hand_t_hits(&labels, &units(vec![1; 19], vec![0; 40]), &mixed).is_none());
    }

    /// Object errors of every tool: `values` dealt out in [`TOOLS`] order, `None` where NaN.
    fn object(values: &[f64]) -> ObjectErrors {
        let chunk = values.len().div_ceil(TOOLS.len()).max(1);
        let mut chunks = values.chunks(chunk);
        let per_image = TOOLS
            .iter()
            .map(|t| {
                let v = chunks.next().unwrap_or(&[]).iter().map(|&x| (!x.is_nan()).then_some(x)).collect();
                (t.name().to_string(), v)
            })
            .collect();
        ObjectErrors { per_image }
    }

    #[test]
    fn the_som_recovers_the_objects_position_worse() {
        // The AE 3 cm off everywhere; images 3 and 7 do not show the object (NaN on both).
        let hide = |v: Vec<f64>| -> Vec<f64> {
            v.into_iter().enumerate().map(|(k, x)| if k % 8 == 3 { f64::NAN } else { x }).collect()
        };
        let ae = object(&hide(vec![0.03; 16]));
        let worse = object(&hide(vec![0.10; 16]));
        let r = som_object_claim(&[(5, Some(&worse)), (10, Some(&worse))], Some(&ae));
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        assert!(r.test.contains("n = 14 per group"), "the hidden images are left out: {}", r.test);
        assert!(r.ours.contains("SOM 5x5 10.0 cm") && r.ours.ends_with("autoencoder 3.0 cm"), "{}", r.ours);
        // Ten images, the SOM better on the ranks 1, 2 and 10: one-sided p = 0.070 (the
        // Wilcoxon case of `the_autoencoder_recovers_images_better_than_every_som`).
        let signs = [-1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -1.0];
        let close: Vec<f64> =
            signs.iter().enumerate().map(|(k, s)| 0.05 + s * 0.001 * (k + 1) as f64).collect();
        let (ae10, close10) = (object(&[0.05; 10]), object(&close));
        let r = som_object_claim(&[(5, Some(&object(&[0.1; 10]))), (10, Some(&close10))], Some(&ae10));
        assert_eq!(r.verdict, Verdict::Partly, "{}", r.test);
        // The 10x10 map as good as the autoencoder: not reproduced.
        let r = som_object_claim(&[(5, Some(&worse)), (10, Some(&ae))], Some(&ae));
        assert_eq!(r.verdict, Verdict::NotReproduced, "{}", r.test);
        // A map or the autoencoder without the data: inconclusive.
        assert_eq!(
            som_object_claim(&[(5, Some(&worse)), (10, None)], Some(&ae)).verdict,
            Verdict::Inconclusive
        );
        assert_eq!(som_object_claim(&[(5, Some(&worse))], None).verdict, Verdict::Inconclusive);
    }

    /// Per-image data with the autoencoder's object errors `ae` and the mean image's `mean`
    /// (both dealt out as [`object`]).
    fn ae_images(ae: &[f64], mean: &[f64]) -> AeImages {
        AeImages {
            labels: BTreeMap::new(),
            knn: KnnAnswers::default(),
            object: object(ae),
            mean_image_object: object(mean),
            original_object: object(&vec![0.01; ae.len()]),
        }
    }

    #[test]
    fn the_autoencoder_recovers_the_objects_position() {
        // 8 images per tool: I and T (trained) are images 8-23, the others untrained.
        let mean = pattern(64, 2.0);
        let r = object_recovery_claim(Some(&ae_images(&pattern(64, 0.3), &mean)));
        assert_eq!(r.verdict, Verdict::Reproduced, "{}", r.test);
        assert!(r.ours.contains("the detector on the originals 1.0 cm (64 of 64 images"), "{}", r.ours);
        // 40 % less error: significant, short of half: partly.
        assert_eq!(
            object_recovery_claim(Some(&ae_images(&pattern(64, 1.2), &mean))).verdict,
            Verdict::Partly
        );
        // Untrained tools' objects (the first 8 and the last 40 images) placed no better than by
        // the mean image: not reproduced.
        let ae: Vec<f64> = (0..64).map(|k| if (8..24).contains(&k) { 0.03 } else { 1.1 * mean[k] }).collect();
        assert_eq!(object_recovery_claim(Some(&ae_images(&ae, &mean))).verdict, Verdict::NotReproduced);
        // A cell made before M15: inconclusive.
        let r = object_recovery_claim(None);
        assert_eq!((r.verdict, r.ours.as_str()), (Verdict::Inconclusive, NO_IMAGES));
    }

    #[test]
    fn cells_made_before_the_per_image_data_still_read_back() {
        let cell = Cell { id: "som5x5".into(), params: json!({"side": 5}) };
        let r = json!({"per_tool": {}, "trained_mse": 0.01, "untrained_mse": 0.02, "per_image": {}, "side": 5, "reference_vectors": []});
        let (_, som) = typed_results::<SomResult>(&[(cell, r)]).unwrap().remove(0);
        assert_eq!((som.trained_on, som.units, som.object), (SomImages::TrainedTools, None, None));
        let ae = Cell { id: "autoencoder".into(), params: json!({}) };
        let m = json!({"per_tool": {}, "trained_mse": 0.1, "untrained_mse": 0.1, "per_image": {}});
        let r = json!({"per_tool": {}, "trained_mse": 0.01, "untrained_mse": 0.02, "per_image": {}, "training_seconds": 3.0, "mean_image_baseline": m});
        let (_, ae) = typed_results::<AutoencoderResult>(&[(ae, r)]).unwrap().remove(0);
        assert!(ae.images.is_none());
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
