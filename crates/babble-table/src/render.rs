//! Pictures of an episode for people: each frame is the rendered scene (320 x 240) beside
//! what the camera delivered (32 x 24, enlarged by pixel repetition), encoded as a PNG strip
//! or an animated GIF.
//!
//! Grey `g ∈ [0, 1]` maps to the byte `round(255 g)`. A small white square in the scene's
//! top-left corner marks the samples at which the tool is held (grasp signal 0.6).

use std::io::Cursor;

use crate::error::{Result, TableError};
use crate::world::{GRASP_HIGH, Recording, TableModel};

/// Width of the separator between panels and frames (px).
const GAP: usize = 4;
/// Grey of separators (byte).
const GAP_GREY: u8 = 128;
/// Side of the grasp marker (px).
const MARK: usize = 10;

/// A grey 8-bit picture, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Picture {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// Bytes, `height * width`.
    pub pixels: Vec<u8>,
}

impl Picture {
    fn filled(width: usize, height: usize, v: u8) -> Self {
        Self { width, height, pixels: vec![v; width * height] }
    }

    fn blit(&mut self, src: &Picture, x0: usize, y0: usize) {
        for r in 0..src.height {
            let dst = (y0 + r) * self.width + x0;
            self.pixels[dst..dst + src.width]
                .copy_from_slice(&src.pixels[r * src.width..(r + 1) * src.width]);
        }
    }
}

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
        for r in 2..2 + MARK {
            left.pixels[r * w + 2..r * w + 2 + MARK].fill(255);
        }
    }
    let (kr, kc) = (h / cam.height, w / cam.width);
    let img = &rec.images[k];
    let right = Picture {
        width: w,
        height: h,
        pixels: (0..w * h).map(|i| to_byte(img[(i / w / kr) * cam.width + (i % w) / kc])).collect(),
    };
    let mut out = Picture::filled(2 * w + GAP, h, GAP_GREY);
    out.blit(&left, 0, 0);
    out.blit(&right, w + GAP, 0);
    out
}

/// The frames at samples `0, every, 2 every, …` (and the last), stacked top to bottom.
pub fn strip(model: &TableModel, rec: &Recording, every: usize) -> Picture {
    let every = every.max(1);
    let mut ks: Vec<usize> = (0..rec.len()).step_by(every).collect();
    if ks.last() != Some(&(rec.len().saturating_sub(1))) && !rec.is_empty() {
        ks.push(rec.len() - 1);
    }
    let frames: Vec<Picture> = ks.iter().map(|&k| frame(model, rec, k)).collect();
    let (fw, fh) = frames.first().map_or((1, 1), |f| (f.width, f.height));
    let mut out = Picture::filled(fw, frames.len() * (fh + GAP), GAP_GREY);
    for (i, f) in frames.iter().enumerate() {
        out.blit(f, 0, i * (fh + GAP));
    }
    out
}

/// Encodes a picture as an 8-bit greyscale PNG.
pub fn encode_png(pic: &Picture) -> Result<Vec<u8>> {
    let err = |e: png::EncodingError| TableError::Encode { format: "png", message: e.to_string() };
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(Cursor::new(&mut bytes), pic.width as u32, pic.height as u32);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(err)?;
        writer.write_image_data(&pic.pixels).map_err(err)?;
        writer.finish().map_err(err)?;
    }
    Ok(bytes)
}

/// Encodes every sample of the episode as an animated GIF, one frame per sample interval.
pub fn encode_gif(model: &TableModel, rec: &Recording) -> Result<Vec<u8>> {
    let err = |e: gif::EncodingError| TableError::Encode { format: "gif", message: e.to_string() };
    let palette: Vec<u8> = (0..=255u8).flat_map(|g| [g, g, g]).collect();
    let delay = (model.params().protocol.sample_dt * 100.0).round() as u16;
    let mut bytes = Vec::new();
    {
        let f0 = frame(model, rec, 0);
        let mut enc =
            gif::Encoder::new(&mut bytes, f0.width as u16, f0.height as u16, &palette).map_err(err)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(err)?;
        for k in 0..rec.len() {
            let f = frame(model, rec, k);
            let mut gf = gif::Frame::from_indexed_pixels(f.width as u16, f.height as u16, f.pixels, None);
            gf.delay = delay;
            enc.write_frame(&gf).map_err(err)?;
        }
    }
    Ok(bytes)
}
