//! The overhead camera: rasterises arm, tool and object at 320 x 240 with distinct grey levels
//! and block-averages to 32 x 24 in `[0, 1]` (§3.3.3).
//!
//! Pixel `(r, c)` of the rendered image samples the desk point at its centre,
//! `x = x_min + (c + ½) Δx`, `y = y_max − (r + ½) Δy` (row 0 is the far edge of the desk, the
//! robot is at the bottom). Painter's order: desk, tool, object, arm (the arm moves above the
//! bodies on the table). The camera image is the mean over each `k_r x k_c` block,
//! `I(R, C) = (1 / k_r k_c) Σ_{r,c ∈ block} J(r, c)`, row-major, `height x width`.

use crate::arm::ArmModel;
use crate::error::Result;
use crate::geometry::{PlanarPose, Rect};
use crate::params::CameraParams;
use crate::tools::ToolKind;

/// What the camera sees at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneState {
    /// Joint angles (rad).
    pub joints: [f64; 3],
    /// The tool and its pose (handle-end frame).
    pub tool: ToolKind,
    /// Tool pose.
    pub tool_pose: PlanarPose,
    /// Object centre (m).
    pub object: [f64; 2],
}

/// The camera: parameters plus the grid geometry derived from them.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    params: CameraParams,
    dx: f64,
    dy: f64,
}

/// A grey image, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct GreyImage {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// `height * width` grey levels in `[0, 1]`.
    pub pixels: Vec<f64>,
}

impl Camera {
    /// Builds the camera; refuses sizes that do not divide.
    pub fn new(params: &CameraParams) -> Result<Self> {
        params.check()?;
        let dx = (params.view_max[0] - params.view_min[0]) / params.render_width as f64;
        let dy = (params.view_max[1] - params.view_min[1]) / params.render_height as f64;
        Ok(Self { params: params.clone(), dx, dy })
    }

    /// The camera's parameters.
    pub fn params(&self) -> &CameraParams {
        &self.params
    }

    /// Rasterises the scene at the render resolution.
    pub fn render(&self, arm: &ArmModel, state: &SceneState, object_radius: f64) -> GreyImage {
        let p = &self.params;
        let mut img = GreyImage {
            width: p.render_width,
            height: p.render_height,
            pixels: vec![p.grey_desk; p.render_width * p.render_height],
        };
        for rect in state.tool.rects() {
            self.fill_rect(&mut img, &rect, &state.tool_pose, p.grey_tool);
        }
        self.fill_disk(&mut img, state.object, object_radius, p.grey_object);
        let frames = arm.link_poses(state.joints);
        for (i, frame) in frames.iter().enumerate() {
            self.fill_rect(&mut img, &arm.link_rect(i), frame, p.grey_arm);
        }
        img
    }

    /// What the camera delivers: the render block-averaged to `height x width`.
    pub fn capture(&self, arm: &ArmModel, state: &SceneState, object_radius: f64) -> GreyImage {
        block_average(&self.render(arm, state, object_radius), self.params.width, self.params.height)
    }

    fn pixel_center(&self, r: usize, c: usize) -> [f64; 2] {
        [
            self.params.view_min[0] + (c as f64 + 0.5) * self.dx,
            self.params.view_max[1] - (r as f64 + 0.5) * self.dy,
        ]
    }

    /// Range of pixel rows/columns whose centres may fall in the box `[lo, hi]` (m).
    fn pixel_window(&self, lo: [f64; 2], hi: [f64; 2]) -> (usize, usize, usize, usize) {
        let p = &self.params;
        let col = |x: f64| ((x - p.view_min[0]) / self.dx).floor();
        let row = |y: f64| ((p.view_max[1] - y) / self.dy).floor();
        let clamp_c = |v: f64| v.clamp(0.0, p.render_width as f64) as usize;
        let clamp_r = |v: f64| v.clamp(0.0, p.render_height as f64) as usize;
        (clamp_r(row(hi[1])), clamp_r(row(lo[1]) + 1.0), clamp_c(col(lo[0])), clamp_c(col(hi[0]) + 1.0))
    }

    fn fill_rect(&self, img: &mut GreyImage, rect: &Rect, pose: &PlanarPose, grey: f64) {
        let corners = rect.corners(pose);
        let lo = [0, 1].map(|k| corners.iter().map(|c| c[k]).fold(f64::INFINITY, f64::min));
        let hi = [0, 1].map(|k| corners.iter().map(|c| c[k]).fold(f64::NEG_INFINITY, f64::max));
        let (r0, r1, c0, c1) = self.pixel_window(lo, hi);
        for r in r0..r1 {
            for c in c0..c1 {
                if rect.contains(pose, self.pixel_center(r, c)) {
                    img.pixels[r * img.width + c] = grey;
                }
            }
        }
    }

    fn fill_disk(&self, img: &mut GreyImage, center: [f64; 2], radius: f64, grey: f64) {
        let lo = [center[0] - radius, center[1] - radius];
        let hi = [center[0] + radius, center[1] + radius];
        let (r0, r1, c0, c1) = self.pixel_window(lo, hi);
        for r in r0..r1 {
            for c in c0..c1 {
                let [x, y] = self.pixel_center(r, c);
                if (x - center[0]).powi(2) + (y - center[1]).powi(2) <= radius * radius {
                    img.pixels[r * img.width + c] = grey;
                }
            }
        }
    }
}

/// Mean of each block; `img`'s size must be a multiple of `(width, height)` (checked by
/// [`CameraParams::check`]).
pub fn block_average(img: &GreyImage, width: usize, height: usize) -> GreyImage {
    let (kr, kc) = (img.height / height, img.width / width);
    let norm = 1.0 / (kr * kc) as f64;
    let mut out = vec![0.0; width * height];
    for r in 0..img.height {
        for c in 0..img.width {
            out[(r / kr) * width + c / kc] += img.pixels[r * img.width + c];
        }
    }
    out.iter_mut().for_each(|v| *v *= norm);
    GreyImage { width, height, pixels: out }
}
