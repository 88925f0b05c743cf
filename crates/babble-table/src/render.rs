//! Pictures of an episode for people: each frame is the rendered scene (320 x 240) beside
//! what the camera delivered (32 x 24, enlarged by pixel repetition), encoded as a PNG strip
//! or an animated GIF.
//!
//! Grey `g ∈ [0, 1]` maps to the byte `round(255 g)`. A small white square in the scene's
//! top-left corner marks the samples at which the tool is held (grasp signal 0.6).

use crate::error::Result;
pub use crate::picture::Picture;
use crate::picture::{self, grey_palette, side_by_side, stacked};
use crate::world::{GRASP_HIGH, Recording, TableModel};

/// Width of the separator between panels and frames (px).
const GAP: usize = 4;
/// Grey of separators (byte).
const GAP_GREY: u8 = 128;
/// Side of the grasp marker (px).
const MARK: usize = 10;

fn to_byte(g: f64) -> u8 {
    (255.0 * g.clamp(0.0, 1.0)).round() as u8
}

/// Frame `k`: scene beside the enlarged camera image.
pub fn frame(model: &TableModel, rec: &Recording, k: usize) -> Picture {
    let cam = model.camera().params();
    let (w, h) = (cam.render_width, cam.render_height);
    let scene = model.camera().render(model.arm(), &rec.scene_state(k), model.object_radius());
    let mut left =
        Picture { width: w, height: h, pixels: scene.pixels.iter().map(|&g| to_byte(g)).collect() };
    if rec.grasp[k] >= GRASP_HIGH {
        left.fill_rect(2, 2, MARK, MARK, 255);
    }
    let (kr, kc) = (h / cam.height, w / cam.width);
    let img = &rec.images[k];
    let right = Picture {
        width: w,
        height: h,
        pixels: (0..w * h).map(|i| to_byte(img[(i / w / kr) * cam.width + (i % w) / kc])).collect(),
    };
    side_by_side(&[left, right], GAP, GAP_GREY)
}

/// The frames at samples `0, every, 2 every, …` (and the last), stacked top to bottom.
pub fn strip(model: &TableModel, rec: &Recording, every: usize) -> Picture {
    let every = every.max(1);
    let mut ks: Vec<usize> = (0..rec.len()).step_by(every).collect();
    if ks.last() != Some(&(rec.len().saturating_sub(1))) && !rec.is_empty() {
        ks.push(rec.len() - 1);
    }
    let frames: Vec<Picture> = ks.iter().map(|&k| frame(model, rec, k)).collect();
    stacked(&frames, GAP, GAP_GREY)
}

/// Encodes a grey picture (bytes are greys) as a PNG ([`picture::encode_png`]).
pub fn encode_png(pic: &Picture) -> Result<Vec<u8>> {
    picture::encode_png(pic, &grey_palette())
}

/// Encodes every sample of the episode as an animated GIF, one frame per sample interval.
pub fn encode_gif(model: &TableModel, rec: &Recording) -> Result<Vec<u8>> {
    let frames: Vec<Picture> = (0..rec.len()).map(|k| frame(model, rec, k)).collect();
    picture::encode_gif(&frames, &grey_palette(), model.params().protocol.sample_dt)
}
