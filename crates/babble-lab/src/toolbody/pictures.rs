//! Pictures of generated motions for people (Figure 3.6, issue item 5): the setup picture
//! (initial scene translucent, target clear) and the episode GIF (initial image | target image
//! | the executed episode), from babble-table's renderer.
//!
//! Grey `g ∈ [0, 1]` maps to the byte `round(255 g)`. The translucent initial scene is
//! `a · initial + (1 − a) · desk` with `a = 0.4` wherever the target shows only desk; the target
//! is drawn as it is everywhere else.

use std::path::{Path, PathBuf};

use babble_table::picture::{self, Picture};
use babble_table::render::frame;
use babble_table::{GreyImage, Recording, SceneState, TableModel};

use super::artefacts::tool_slug;
use super::data::ToolData;
use super::generation::execute;
use super::trials::{TargetImage, TrialRecord, toolless_image};
use crate::error::{Error, Result};
use crate::output::write_atomic;

/// Opacity of the initial scene in the setup picture.
pub(crate) const INITIAL_ALPHA: f64 = 0.4;
/// Width of the separator between panels (px).
const GAP: usize = 4;
/// Grey of separators (byte).
const GAP_GREY: u8 = 128;

fn to_byte(g: f64) -> u8 {
    (255.0 * g.clamp(0.0, 1.0)).round() as u8
}

/// A camera image (`width x height`, grey in `[0, 1]`) enlarged by pixel repetition to the
/// renderer's size.
pub(crate) fn enlarge(table: &TableModel, image: &[f64]) -> Picture {
    let cam = table.camera().params();
    let (w, h) = (cam.render_width, cam.render_height);
    let (kr, kc) = (h / cam.height, w / cam.width);
    let pixels = (0..w * h)
        .map(|i| to_byte(image.get((i / w / kr) * cam.width + (i % w) / kc).copied().unwrap_or(0.0)));
    Picture { width: w, height: h, pixels: pixels.collect() }
}

/// Pictures side by side, separated by grey bars ([`picture::side_by_side`]).
pub fn side_by_side(panels: &[Picture]) -> Picture {
    picture::side_by_side(panels, GAP, GAP_GREY)
}

/// Pictures stacked top to bottom, separated by grey bars ([`picture::stacked`]).
pub fn stacked(panels: &[Picture]) -> Picture {
    picture::stacked(panels, GAP, GAP_GREY)
}

/// The rendered (320 x 240) scene `state`.
pub fn render(table: &TableModel, state: &SceneState) -> GreyImage {
    table.camera().render(table.arm(), state, table.object_radius())
}

/// The setup picture (module doc): `initial` translucent under the clear `target`.
pub(crate) fn setup_picture(table: &TableModel, initial: &GreyImage, target: &GreyImage) -> Picture {
    let desk = table.camera().params().grey_desk;
    let pixels = initial
        .pixels
        .iter()
        .zip(&target.pixels)
        .map(|(&i, &t)| {
            if (t - desk).abs() > 1e-9 {
                to_byte(t)
            } else {
                to_byte(INITIAL_ALPHA * i + (1.0 - INITIAL_ALPHA) * desk)
            }
        })
        .collect();
    Picture { width: target.width, height: target.height, pixels }
}

/// The episode GIF: every sample of `rec` as `initial image | target image | scene | camera`.
pub(crate) fn episode_gif(
    table: &TableModel,
    rec: &Recording,
    initial: &[f64],
    target: &[f64],
) -> Result<Vec<u8>> {
    let (a, b) = (enlarge(table, initial), enlarge(table, target));
    let frames: Vec<Picture> =
        (0..rec.len()).map(|k| side_by_side(&[a.clone(), b.clone(), frame(table, rec, k)])).collect();
    picture::encode_gif(&frames, &picture::grey_palette(), table.params().protocol.sample_dt)
        .map_err(|e| Error::Plot { path: "episode.gif".into(), reason: e.to_string() })
}

/// The image the robot was shown as target for motion `k` of `data` (sample `st`, counted
/// from 1).
pub(crate) fn target_image(
    table: &TableModel,
    data: &ToolData,
    k: usize,
    st: usize,
    target: TargetImage,
) -> Vec<f64> {
    match target {
        TargetImage::Recorded => data.image(k, st - 1).to_vec(),
        TargetImage::WithoutTool => toolless_image(table, data, k, st - 1),
    }
}

/// Re-executes trial `k` (`trials[k]` belongs to motion `k` of `data`) in the tabletop world.
pub fn replay(table: &TableModel, data: &ToolData, trial: &TrialRecord, k: usize) -> Result<Recording> {
    execute(table, data.scene(k, table.params()), &trial.output_matrix()?)
}

/// Writes `dir/<tool>-<motion>.gif` ([`episode_gif`]) for the trials `ks`; returns the paths.
pub(crate) fn write_episode_gifs(
    dir: &Path,
    table: &TableModel,
    data: &ToolData,
    trials: &[TrialRecord],
    ks: &[usize],
    (st, target): (usize, TargetImage),
) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for &k in ks {
        let Some(trial) = trials.get(k) else { continue };
        let rec = replay(table, data, trial, k)?;
        let gif = episode_gif(table, &rec, data.image(k, 0), &target_image(table, data, k, st, target))?;
        let path = dir.join(format!("{}-{}.gif", tool_slug(data.tool), trial.motion));
        write_atomic(&path, &gif)?;
        out.push(path);
    }
    Ok(out)
}
