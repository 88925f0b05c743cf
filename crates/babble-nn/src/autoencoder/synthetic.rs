//! Seeded synthetic desk images for tests and timings: a bright disc (the object) and a grey
//! bar-shaped "tool" on a dark background, rendered with 2 x 2 supersampling into grey values in
//! `[0, 1]` (row-major, `height` rows of `width` pixels, as the camera of §3.3.3).
//!
//! [`ToolShape::Bar`] and [`ToolShape::Tee`] play the trained tools (I and T), [`ToolShape::Ell`]
//! an untrained one (L), so that generalisation to unseen shapes can be exercised.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::matrix::Matrix;

/// Shape of the synthetic tool.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ToolShape {
    /// A straight bar (the I-shaped tool).
    Bar,
    /// A bar with a cross piece at one end (T).
    Tee,
    /// A bar with a side piece at one end (L, "untrained").
    Ell,
}

/// Axis-aligned rectangle in pixel units `[x0, x1) x [y0, y1)`.
#[derive(Clone, Copy, Debug)]
struct Rect {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
}

impl Rect {
    fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }
}

/// One scene: the object disc and the tool's rectangles.
#[derive(Clone, Debug)]
struct Scene {
    disc: (f64, f64, f64),
    tool: Vec<Rect>,
}

impl Scene {
    fn random(rng: &mut ChaCha8Rng, shape: ToolShape, width: f64, height: f64) -> Self {
        let r = rng.random_range(0.06 * height..0.12 * height);
        let disc = (rng.random_range(r..width - r), rng.random_range(r..height - r), r);
        let (len, thick) =
            (rng.random_range(0.25 * width..0.45 * width), rng.random_range(0.06 * height..0.1 * height));
        let (arm, margin) = (0.125 * height, 0.13 * height);
        let x0 = rng.random_range(0.0..width - len);
        let y0 = rng.random_range(margin..height - thick - margin);
        let bar = Rect { x0, y0, x1: x0 + len, y1: y0 + thick };
        let mut tool = vec![bar];
        match shape {
            ToolShape::Bar => {}
            ToolShape::Tee => {
                tool.push(Rect { x0: x0 + len - thick, y0: y0 - arm, x1: x0 + len, y1: y0 + thick + arm })
            }
            ToolShape::Ell => {
                tool.push(Rect { x0: x0 + len - thick, y0, x1: x0 + len, y1: y0 + thick + arm })
            }
        }
        Self { disc, tool }
    }

    /// Grey value at a point: object 1.0 over tool 0.6 over background 0.
    fn shade(&self, x: f64, y: f64) -> f64 {
        let (cx, cy, r) = self.disc;
        if (x - cx).powi(2) + (y - cy).powi(2) <= r * r {
            1.0
        } else if self.tool.iter().any(|t| t.contains(x, y)) {
            0.6
        } else {
            0.0
        }
    }

    fn render(&self, width: usize, out: &mut [f64]) {
        const SUB: [f64; 2] = [0.25, 0.75];
        for (i, px) in out.iter_mut().enumerate() {
            let (x, y) = ((i % width) as f64, (i / width) as f64);
            let sum: f64 = SUB
                .iter()
                .flat_map(|&dy| SUB.iter().map(move |&dx| (dx, dy)))
                .map(|(dx, dy)| self.shade(x + dx, y + dy))
                .sum();
            *px = sum / 4.0;
        }
    }
}

/// `n` images (one per row, `width * height` columns) of random scenes with tools of the given
/// shapes, taken in turn (bars when `shapes` is empty); deterministic in `seed`. Sizes scale
/// with the image, which should be at least 8 x 8 pixels.
pub fn desk_images(n: usize, width: usize, height: usize, shapes: &[ToolShape], seed: u64) -> Matrix {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut images = Matrix::zeros(n, width * height);
    for i in 0..n {
        let shape = shapes.get(i % shapes.len().max(1)).copied().unwrap_or(ToolShape::Bar);
        let scene = Scene::random(&mut rng, shape, width as f64, height as f64);
        scene.render(width, images.row_mut(i));
    }
    images
}
