//! Pictures of a recorded 7-DOF arm episode for people: the arm's links and the mechanism it
//! works, drawn from two orthographic views side by side, as an animated GIF or a PNG strip.
//!
//! **Arm.** The links are the segments between consecutive joint-frame origins from forward
//! kinematics, `o_0 = 0` (the root, at the torso) → `o_1 … o_n` (`⁰T_i = ⁰T_{i−1} ᵖT_i(q_i)`,
//! [`babble_sim::kinematics`]) → the end-effector origin; joints are dots, the hand is green.
//!
//! **Mechanism** (thesis §2.3.3, §2.4.2.1), from the recorded coordinate s and its handle path
//! `h(s)` ([`babble_sim::mechanisms`]): a circular path (crank, door) is drawn over its travel
//! `[lower, upper]` (the whole circle for the unbounded crank), with the hub/hinge at the centre C
//! and a spoke C → h(s) (the crank arm or the door leaf); a linear path (drawer) is its rail
//! `h(lower) → h(upper)` with the pulled-out part `h(lower) → h(s)`. The handle is a red ring, so
//! a closed loop shows the green hand inside it.
//!
//! **Views** (root frame: x forward, y left, z up), both unmirrored and sharing the horizontal
//! axis +y, so a point has the same column in both:
//! * left, *top* view, seen from above: right = +y, up = −x (the robot faces the bottom edge);
//! * right, *front* view, seen from in front of the robot: right = +y, up = +z.
//!
//! Both views use one scale, fitted once per episode to a cube holding every link point of every
//! sample and the whole mechanism path. A bar under the views shows the elapsed fraction of the
//! episode (no font needed). Pixels are indices into [`PALETTE`].
//!
//! ```
//! use babble_lab::arm_render::{ArmEpisode, ArmRenderer, RenderParams};
//! let model = babble_sim::ArmModel::actoroid().unwrap();
//! let episode = ArmEpisode { time: vec![0.0], q: vec![0.0; 7], dof: 7, mechanism: vec![] };
//! let renderer = ArmRenderer::new(&model, None, &episode, RenderParams::default()).unwrap();
//! let frame = renderer.frame(0);
//! assert_eq!((frame.width, frame.height), renderer.frame_size());
//! ```

use std::path::Path;

use babble_sim::episode::Recording;
use babble_sim::kinematics::{ee_position, forward_kinematics};
use babble_sim::mechanisms::HandlePath;
use babble_sim::{ArmData, ArmModel, Mechanism, SimError};
use babble_table::picture::{self, Picture};
use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::output::{Npz, write_atomic};

/// Colours of the picture, indexed by [`Ink`] (16 entries, as a GIF colour table needs a power
/// of two).
pub(crate) const PALETTE: [[u8; 3]; 16] = [
    [255, 255, 255], // background
    [215, 215, 215], // axes through the root
    [130, 130, 130], // mechanism structure
    [40, 70, 160],   // arm links
    [0, 0, 0],       // joints
    [210, 30, 30],   // handle
    [20, 160, 60],   // hand (end effector)
    [240, 150, 20],  // progress bar
    [90, 90, 90],    // separators
    [60, 60, 60],    // torso marker
    [0, 0, 0],
    [0, 0, 0],
    [0, 0, 0],
    [0, 0, 0],
    [0, 0, 0],
    [0, 0, 0],
];

/// What a pixel shows (its palette index).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub(crate) enum Ink {
    /// Empty space.
    Background = 0,
    /// The root's axes.
    Axis = 1,
    /// Crank circle, door arc, drawer rail, spoke.
    Mechanism = 2,
    /// Arm links.
    Link = 3,
    /// Joint origins.
    Joint = 4,
    /// The mechanism's handle h(s).
    Handle = 5,
    /// The end effector.
    Hand = 6,
    /// Elapsed-time bar.
    Progress = 7,
    /// Gaps between panels and frames.
    Separator = 8,
    /// The root (torso) marker.
    Torso = 9,
}

/// Picture sizes (babble's choices; nothing here comes from the thesis).
#[derive(Debug, Clone, PartialEq)]
pub struct RenderParams {
    /// Side of each square view (px). Default 240.
    pub panel: usize,
    /// Gap between the views and between strip frames (px). Default 4.
    pub gap: usize,
    /// Height of the elapsed-time bar (px). Default 6.
    pub bar: usize,
    /// Half-width of a drawn link (px). Default 2.5.
    pub link_radius: f64,
    /// Free border around the fitted cube, as a fraction of its side. Default 0.08.
    pub margin: f64,
}

impl Default for RenderParams {
    fn default() -> Self {
        Self { panel: 240, gap: 4, bar: 6, link_radius: 2.5, margin: 0.08 }
    }
}

/// The arm's drawing strokes on a [`Picture`] whose pixels index [`PALETTE`].
trait Draw {
    /// Paints every pixel whose centre lies within `radius` px of the segment a–b (px coords).
    fn segment(&mut self, a: (f64, f64), b: (f64, f64), radius: f64, ink: Ink);
    /// A filled disk.
    fn disk(&mut self, c: (f64, f64), radius: f64, ink: Ink);
    /// A ring of outer radius `radius` and width `width` (px).
    fn ring(&mut self, c: (f64, f64), radius: f64, width: f64, ink: Ink);
}

impl Draw for Picture {
    fn segment(&mut self, a: (f64, f64), b: (f64, f64), radius: f64, ink: Ink) {
        let (lo_x, hi_x) = (a.0.min(b.0) - radius, a.0.max(b.0) + radius);
        let (lo_y, hi_y) = (a.1.min(b.1) - radius, a.1.max(b.1) + radius);
        let clip = |v: f64, n: usize| v.clamp(0.0, n as f64) as usize;
        let (x0, x1) = (clip(lo_x.floor(), self.width), clip(hi_x.ceil() + 1.0, self.width));
        let (y0, y1) = (clip(lo_y.floor(), self.height), clip(hi_y.ceil() + 1.0, self.height));
        for y in y0..y1 {
            for x in x0..x1 {
                if distance_to_segment((x as f64 + 0.5, y as f64 + 0.5), a, b) <= radius {
                    self.pixels[y * self.width + x] = ink as u8;
                }
            }
        }
    }

    fn disk(&mut self, c: (f64, f64), radius: f64, ink: Ink) {
        self.segment(c, c, radius, ink);
    }

    fn ring(&mut self, c: (f64, f64), radius: f64, width: f64, ink: Ink) {
        let n = 48;
        let at = |k: usize| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            (c.0 + (radius - width / 2.0) * a.cos(), c.1 + (radius - width / 2.0) * a.sin())
        };
        for k in 0..n {
            self.segment(at(k), at(k + 1), width / 2.0, ink);
        }
    }
}

/// Distance from point `p` to the segment a–b (px).
fn distance_to_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 { (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    ((p.0 - a.0 - t * dx).powi(2) + (p.1 - a.1 - t * dy).powi(2)).sqrt()
}

/// One of the two orthographic views.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// From above: right = +y, up = −x.
    Top,
    /// From in front of the robot: right = +y, up = +z.
    Front,
}

impl View {
    /// (right, up) coordinates (m) of a root-frame point in this view.
    pub fn project(self, p: &Vector3<f64>) -> (f64, f64) {
        match self {
            View::Top => (p.y, -p.x),
            View::Front => (p.y, p.z),
        }
    }
}

/// The recorded signals a picture needs: time, joint angles and the mechanism coordinate.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmEpisode {
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Joint angles (rad), row-major `samples × dof`.
    pub q: Vec<f64>,
    /// Joints per row.
    pub dof: usize,
    /// Mechanism coordinate (rad or m) per sample; empty without a mechanism.
    pub mechanism: Vec<f64>,
}

impl ArmEpisode {
    /// The true joint angles and mechanism coordinate of a simulator recording.
    pub fn from_recording(rec: &Recording) -> Self {
        Self { time: rec.time.clone(), q: rec.q.clone(), dof: rec.dof, mechanism: rec.mechanism.clone() }
    }

    /// Reads `time` (T), `q` (T × n) and, if present, `mechanism` (T) from an `episode.npz`
    /// written by `babble sim`; shapes are checked and errors name the file and the array.
    pub fn from_npz(npz: &Npz) -> Result<Self> {
        let bad = |reason: String| Error::data(npz.path(), reason);
        let time = npz.get("time")?.data.clone();
        let q = npz.get_rank("q", 2)?;
        if q.shape[0] != time.len() {
            return Err(bad(format!("array `q` has {} rows, `time` has {} samples", q.shape[0], time.len())));
        }
        let mechanism = match npz.get("mechanism") {
            Ok(m) if m.data.len() != time.len() => {
                return Err(bad(format!(
                    "array `mechanism` has {} values, `time` has {} samples",
                    m.data.len(),
                    time.len()
                )));
            }
            Ok(m) => m.data.clone(),
            Err(_) => Vec::new(),
        };
        if time.is_empty() {
            return Err(bad("array `time` is empty: nothing to draw".into()));
        }
        Ok(Self { time, q: q.data.clone(), dof: q.shape[1], mechanism })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
}

/// Sample indices `0, every, 2 every, …` of `len` samples, and always the last one.
pub(crate) fn sample_indices(len: usize, every: usize) -> Vec<usize> {
    let mut ks: Vec<usize> = (0..len).step_by(every.max(1)).collect();
    if let Some(last) = len.checked_sub(1)
        && ks.last() != Some(&last)
    {
        ks.push(last);
    }
    ks
}

/// Root-frame points of the drawn arm at one sample: root, body origins, end effector.
pub(crate) fn link_points(model: &ArmModel, data: &mut ArmData, q: &[f64]) -> Result<Vec<Vector3<f64>>> {
    forward_kinematics(model, data, q)?;
    let mut points = vec![Vector3::zeros()];
    points.extend((0..model.dof()).map(|i| data.body_pose(i).1));
    points.push(ee_position(model, data));
    Ok(points)
}

/// The fixed (time-independent) geometry of a mechanism: polyline of its path over the travel,
/// and its hub/hinge for circular paths.
fn mechanism_path(m: &Mechanism, s_range: (f64, f64)) -> (Vec<Vector3<f64>>, Option<Vector3<f64>>) {
    let (lo, hi) = travel(m, s_range);
    match m.path {
        HandlePath::Circle { centre, .. } => {
            let n = 96;
            ((0..=n).map(|k| m.handle(lo + (hi - lo) * k as f64 / n as f64)).collect(), Some(centre))
        }
        HandlePath::Line { .. } => (vec![m.handle(lo), m.handle(hi)], None),
    }
}

/// The drawn travel of the coordinate: its limits, or for an unbounded circle the whole turn,
/// or for an unbounded line the recorded range.
fn travel(m: &Mechanism, s_range: (f64, f64)) -> (f64, f64) {
    match m.path {
        _ if m.lower.is_finite() && m.upper.is_finite() => (m.lower, m.upper),
        HandlePath::Circle { .. } => (0.0, std::f64::consts::TAU),
        HandlePath::Line { .. } => s_range,
    }
}

/// Maps a view's (right, up) metres to pixel coordinates of a square panel.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Fit {
    /// Centre of the fitted cube (m, root frame).
    centre: Vector3<f64>,
    /// Pixels per metre.
    scale: f64,
    /// Panel side (px).
    side: f64,
}

impl Fit {
    /// The cube around `points` (with `margin`) fitted into a `side`-pixel panel.
    fn around(points: &[Vector3<f64>], side: usize, margin: f64) -> Self {
        let (mut lo, mut hi) = (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY));
        for p in points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let extent = (hi - lo).max().max(0.1);
        let side_f = side as f64;
        Self { centre: (lo + hi) / 2.0, scale: side_f / (extent * (1.0 + 2.0 * margin)), side: side_f }
    }

    /// Pixel coordinates (x right, y down) of a root-frame point in `view`.
    fn pixel(&self, view: View, p: &Vector3<f64>) -> (f64, f64) {
        let (r, u) = view.project(p);
        let (rc, uc) = view.project(&self.centre);
        (self.side / 2.0 + (r - rc) * self.scale, self.side / 2.0 - (u - uc) * self.scale)
    }
}

/// Draws frames of one episode: the arm model, the mechanism it held and the fitted views.
#[derive(Debug, Clone)]
pub struct ArmRenderer {
    mechanism: Option<Mechanism>,
    params: RenderParams,
    fit: Fit,
    /// Link points of every sample.
    chains: Vec<Vec<Vector3<f64>>>,
    /// Mechanism coordinate of every sample (empty without one).
    s: Vec<f64>,
    /// Elapsed fraction of the episode at every sample.
    progress: Vec<f64>,
}

impl ArmRenderer {
    /// Runs forward kinematics on every sample of `episode` and fits the views to the arm and
    /// the mechanism. Refuses an episode whose rows are not `model.dof()` wide or whose
    /// mechanism channel does not match `mechanism`.
    pub fn new(
        model: &ArmModel,
        mechanism: Option<Mechanism>,
        episode: &ArmEpisode,
        params: RenderParams,
    ) -> Result<Self> {
        let n = episode.len();
        check_episode(model, mechanism.as_ref(), episode)?;
        let mut data = ArmData::new(model);
        let chains = (0..n)
            .map(|k| link_points(model, &mut data, &episode.q[k * episode.dof..(k + 1) * episode.dof]))
            .collect::<Result<Vec<_>>>()?;
        let mut all: Vec<Vector3<f64>> = chains.iter().flatten().copied().collect();
        if let Some(m) = &mechanism {
            let (path, hub) = mechanism_path(m, min_max(&episode.mechanism));
            all.extend(path.into_iter().chain(hub));
            all.extend(episode.mechanism.iter().map(|&s| m.handle(s)));
        }
        let fit = Fit::around(&all, params.panel, params.margin);
        let (t0, t1) = (episode.time[0], episode.time[n - 1]);
        let progress =
            episode.time.iter().map(|t| if t1 > t0 { (t - t0) / (t1 - t0) } else { 1.0 }).collect();
        Ok(Self { mechanism, params, fit, chains, s: episode.mechanism.clone(), progress })
    }

    /// Number of samples it can draw.
    pub fn len(&self) -> usize {
        self.chains.len()
    }

    /// Whether there is nothing to draw.
    pub fn is_empty(&self) -> bool {
        self.chains.is_empty()
    }

    /// (width, height) of one frame (px): two views, the gap between them, the time bar.
    pub fn frame_size(&self) -> (usize, usize) {
        let p = &self.params;
        (2 * p.panel + p.gap, p.panel + p.gap + p.bar)
    }

    /// Pixel coordinates of a root-frame point in `view`, relative to that view's panel.
    pub fn pixel(&self, view: View, p: &Vector3<f64>) -> (f64, f64) {
        self.fit.pixel(view, p)
    }

    /// Left edge (px) of `view`'s panel in a frame.
    pub fn panel_x(&self, view: View) -> usize {
        match view {
            View::Top => 0,
            View::Front => self.params.panel + self.params.gap,
        }
    }

    /// The link points (root, body origins, end effector) of sample `k`.
    pub fn chain(&self, k: usize) -> &[Vector3<f64>] {
        &self.chains[k]
    }

    /// Frame of sample `k` (panics if `k >= len()`).
    pub fn frame(&self, k: usize) -> Picture {
        let (w, h) = self.frame_size();
        let p = &self.params;
        let mut out = Picture::filled(w, h, Ink::Separator as u8);
        for view in [View::Top, View::Front] {
            out.blit(&self.panel(view, k), self.panel_x(view), 0);
        }
        out.fill_rect(0, p.panel + p.gap, w, p.bar, Ink::Background as u8);
        let filled = (self.progress[k] * w as f64).round() as usize;
        out.fill_rect(0, p.panel + p.gap, filled, p.bar, Ink::Progress as u8);
        out
    }

    /// The frames of samples `0, every, …` and the last.
    pub fn frames(&self, every: usize) -> Vec<Picture> {
        sample_indices(self.len(), every).into_iter().map(|k| self.frame(k)).collect()
    }

    /// One view of sample `k`.
    fn panel(&self, view: View, k: usize) -> Picture {
        let side = self.params.panel;
        let mut img = Picture::filled(side, side, Ink::Background as u8);
        self.draw_axes(&mut img, view);
        if let Some(m) = &self.mechanism {
            self.draw_mechanism(&mut img, view, m, self.s[k]);
        }
        self.draw_arm(&mut img, view, &self.chains[k]);
        if let Some(m) = &self.mechanism {
            let r = self.params.link_radius;
            img.ring(self.pixel(view, &m.handle(self.s[k])), 2.6 * r, 1.6, Ink::Handle);
        }
        img
    }

    /// Light lines through the root along the view's two axes, and the torso marker.
    fn draw_axes(&self, img: &mut Picture, view: View) {
        let (ox, oy) = self.pixel(view, &Vector3::zeros());
        let side = self.params.panel as f64;
        img.segment((ox, 0.0), (ox, side), 0.5, Ink::Axis);
        img.segment((0.0, oy), (side, oy), 0.5, Ink::Axis);
        let half = 2.0 * self.params.link_radius;
        img.segment((ox - half, oy), (ox + half, oy), half, Ink::Torso);
    }

    fn draw_mechanism(&self, img: &mut Picture, view: View, m: &Mechanism, s: f64) {
        let (path, hub) = mechanism_path(m, min_max(&self.s));
        let px: Vec<(f64, f64)> = path.iter().map(|p| self.pixel(view, p)).collect();
        for pair in px.windows(2) {
            img.segment(pair[0], pair[1], 0.8, Ink::Mechanism);
        }
        let r = self.params.link_radius;
        let handle = self.pixel(view, &m.handle(s));
        match hub {
            Some(c) => {
                let c = self.pixel(view, &c);
                img.segment(c, handle, 0.6 * r, Ink::Mechanism);
                img.disk(c, 1.2 * r, Ink::Mechanism);
            }
            None => img.segment(
                self.pixel(view, &m.handle(travel(m, min_max(&self.s)).0)),
                handle,
                r,
                Ink::Mechanism,
            ),
        }
    }

    fn draw_arm(&self, img: &mut Picture, view: View, chain: &[Vector3<f64>]) {
        let r = self.params.link_radius;
        let px: Vec<(f64, f64)> = chain.iter().map(|p| self.pixel(view, p)).collect();
        for pair in px.windows(2) {
            img.segment(pair[0], pair[1], r, Ink::Link);
        }
        for &joint in &px[1..px.len() - 1] {
            img.disk(joint, 1.3 * r, Ink::Joint);
        }
        if let Some(&hand) = px.last() {
            img.disk(hand, 1.4 * r, Ink::Hand);
        }
    }
}

/// Row width, sample count and mechanism channel agree with the model and the mechanism.
fn check_episode(model: &ArmModel, mechanism: Option<&Mechanism>, episode: &ArmEpisode) -> Result<()> {
    let n = episode.len();
    let length = |what: &'static str, expected: usize, actual: usize| {
        if expected == actual { Ok(()) } else { Err(Error::Sim(SimError::Length { what, expected, actual })) }
    };
    length("joints per recorded row", model.dof(), episode.dof)?;
    length("recorded joint-angle values (samples × joints)", n * episode.dof, episode.q.len())?;
    length("mechanism samples", if mechanism.is_some() { n } else { 0 }, episode.mechanism.len())?;
    if n == 0 {
        return Err(Error::Sim(SimError::Length {
            what: "samples to draw (at least)",
            expected: 1,
            actual: 0,
        }));
    }
    Ok(())
}

fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| (lo.min(x), hi.max(x)))
}

/// The frames stacked top to bottom, `gap` px of separator between two
/// ([`picture::stacked`]).
pub fn strip(frames: &[Picture], gap: usize) -> Picture {
    picture::stacked(frames, gap, Ink::Separator as u8)
}

/// Writes `image` as an indexed PNG with [`PALETTE`] at `path` (atomically).
pub fn write_png(path: &Path, image: &Picture) -> Result<()> {
    let bytes = picture::encode_png(image, &PALETTE).map_err(|e| plot_error(path, e))?;
    write_atomic(path, &bytes)
}

/// Writes `frames` (all the same size) as an endlessly looping GIF with [`PALETTE`] at `path`,
/// each shown for `delay` seconds ([`picture::encode_gif`]).
pub fn write_gif(path: &Path, frames: &[Picture], delay: f64) -> Result<()> {
    let bytes = picture::encode_gif(frames, &PALETTE, delay).map_err(|e| plot_error(path, e))?;
    write_atomic(path, &bytes)
}

fn plot_error(path: &Path, e: babble_table::TableError) -> Error {
    Error::Plot { path: path.to_path_buf(), reason: e.to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use babble_sim::episode::{EpisodeConfig, run_episode};
    use babble_sim::ik::ACTOROID_REACH_POSTURE;
    use babble_sim::mechanisms::CrankParams;
    use babble_sim::{Control, MechanismConfig, Trajectory};

    fn model() -> ArmModel {
        ArmModel::actoroid().unwrap()
    }

    fn still_episode(samples: usize) -> ArmEpisode {
        ArmEpisode {
            time: (0..samples).map(|k| k as f64 * 0.05).collect(),
            q: ACTOROID_REACH_POSTURE.repeat(samples),
            dof: 7,
            mechanism: vec![],
        }
    }

    /// 0.2 s of the crank demonstration (§2.3.3 step 1): passive arm, crank driven at 1.2836 rad/s.
    fn crank_recording() -> (Mechanism, Recording) {
        let params = CrankParams::default();
        let cfg = EpisodeConfig {
            mechanism: Some(MechanismConfig::Crank(params.clone())),
            drive: Some(Trajectory::ConstantVelocity { start: 0.0, velocity: 1.2836 }),
            schedule: vec![babble_sim::episode::ScheduledControl { at: 0.0, control: Control::Passive }],
            duration: 0.2,
            sample_interval: 0.05,
            ..EpisodeConfig::default()
        };
        (params.build().unwrap(), run_episode(&model(), &cfg).unwrap())
    }

    fn ink(img: &Picture, view_x: usize, p: (f64, f64)) -> u8 {
        img.at(view_x + p.0 as usize, p.1 as usize).unwrap_or(u8::MAX)
    }

    #[test]
    fn views_are_unmirrored_and_share_the_y_column() {
        let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
        assert_eq!(View::Top.project(&x), (0.0, -1.0)); // forward is down in the top view
        assert_eq!(View::Front.project(&z), (0.0, 1.0));
        assert_eq!(View::Top.project(&y).0, View::Front.project(&y).0);
        // Unmirrored: right × up points at the viewer (+z from above, +x from the front).
        let (rt, ut) = (Vector3::y(), -Vector3::x());
        assert_eq!(rt.cross(&ut), z);
        assert_eq!(Vector3::y().cross(&z), x);
    }

    #[test]
    fn hand_and_links_are_drawn_where_forward_kinematics_puts_them() {
        let model = model();
        let r = ArmRenderer::new(&model, None, &still_episode(1), RenderParams::default()).unwrap();
        let frame = r.frame(0);
        let ee = babble_sim::kinematics::ee_position_at(
            &model,
            &mut ArmData::new(&model),
            &ACTOROID_REACH_POSTURE,
        )
        .unwrap();
        for view in [View::Top, View::Front] {
            let x0 = r.panel_x(view);
            assert_eq!(ink(&frame, x0, r.pixel(view, &ee)), Ink::Hand as u8, "{view:?}");
            let px: Vec<(f64, f64)> = r.chain(0).iter().map(|p| r.pixel(view, p)).collect();
            let longest = px
                .windows(2)
                .max_by(|a, b| {
                    distance_to_segment(a[0], a[1], a[1]).total_cmp(&distance_to_segment(b[0], b[1], b[1]))
                })
                .unwrap();
            assert!(
                distance_to_segment(longest[0], longest[1], longest[1]) > 40.0,
                "{view:?}: links too short to test"
            );
            let mid = ((longest[0].0 + longest[1].0) / 2.0, (longest[0].1 + longest[1].1) / 2.0);
            assert_eq!(ink(&frame, x0, mid), Ink::Link as u8, "{view:?} link midpoint");
        }
    }

    #[test]
    fn closed_crank_loop_puts_the_hand_inside_the_handle_ring() {
        let (crank, rec) = crank_recording();
        let r = ArmRenderer::new(
            &model(),
            Some(crank),
            &ArmEpisode::from_recording(&rec),
            RenderParams::default(),
        )
        .unwrap();
        let k = rec.time.len() - 1;
        let frame = r.frame(k);
        let handle = crank.handle(rec.mechanism[k]);
        let HandlePath::Circle { centre, .. } = crank.path else { panic!("crank is circular") };
        for view in [View::Top, View::Front] {
            let (x0, (hx, hy)) = (r.panel_x(view), r.pixel(view, &handle));
            assert_eq!(ink(&frame, x0, (hx, hy)), Ink::Hand as u8, "{view:?}: hand at the handle");
            let ring = (-8..=8)
                .flat_map(|dy| (-8..=8).map(move |dx| (hx + f64::from(dx), hy + f64::from(dy))))
                .filter(|&p| ink(&frame, x0, p) == Ink::Handle as u8)
                .count();
            assert!(ring > 10, "{view:?}: {ring} handle-ring pixels around the hand");
        }
        assert_eq!(
            ink(&frame, 0, r.pixel(View::Top, &centre)),
            Ink::Mechanism as u8,
            "crank hub in the top view"
        );
    }

    #[test]
    fn every_link_point_and_the_whole_crank_fit_inside_the_panels() {
        let (crank, rec) = crank_recording();
        let params = RenderParams::default();
        let side = params.panel as f64;
        let r = ArmRenderer::new(&model(), Some(crank), &ArmEpisode::from_recording(&rec), params).unwrap();
        let (circle, _) = mechanism_path(&crank, (0.0, 0.0));
        let points = (0..r.len()).flat_map(|k| r.chain(k).to_vec()).chain(circle);
        for p in points {
            for view in [View::Top, View::Front] {
                let (x, y) = r.pixel(view, &p);
                assert!(
                    (0.0..side).contains(&x) && (0.0..side).contains(&y),
                    "{view:?}: {p:?} at ({x}, {y})"
                );
            }
        }
    }

    #[test]
    fn frames_take_every_nth_sample_and_the_last() {
        assert_eq!(sample_indices(11, 4), vec![0, 4, 8, 10]);
        assert_eq!(sample_indices(9, 4), vec![0, 4, 8]);
        assert_eq!(sample_indices(3, 0), vec![0, 1, 2]);
        let r = ArmRenderer::new(&model(), None, &still_episode(11), RenderParams::default()).unwrap();
        let frames = r.frames(4);
        assert_eq!(frames.len(), 4);
        let s = strip(&frames, 4);
        assert_eq!((s.width, s.height), (frames[0].width, 4 * frames[0].height + 3 * 4));
    }

    #[test]
    fn progress_bar_is_empty_at_the_start_and_full_at_the_end() {
        let r = ArmRenderer::new(&model(), None, &still_episode(5), RenderParams::default()).unwrap();
        let (w, h) = r.frame_size();
        let bar_row =
            |img: &Picture| img.pixels[(h - 1) * w..].iter().filter(|&&i| i == Ink::Progress as u8).count();
        assert_eq!(bar_row(&r.frame(0)), 0);
        assert_eq!(bar_row(&r.frame(2)), w / 2);
        assert_eq!(bar_row(&r.frame(4)), w);
    }

    #[test]
    fn gif_holds_one_frame_per_drawn_sample_with_the_palette_indices() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("e.gif");
        let r = ArmRenderer::new(&model(), None, &still_episode(3), RenderParams::default()).unwrap();
        let frames = r.frames(1);
        write_gif(&path, &frames, 0.05).unwrap();
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::Indexed);
        let mut dec = opts.read_info(std::fs::File::open(&path).unwrap()).unwrap();
        assert_eq!((usize::from(dec.width()), usize::from(dec.height())), r.frame_size());
        let mut n = 0;
        while let Some(f) = dec.read_next_frame().unwrap() {
            assert_eq!(f.delay, 5, "0.05 s is 5 hundredths");
            assert_eq!(&f.buffer[..], &frames[n].pixels[..], "frame {n}");
            n += 1;
        }
        assert_eq!(n, 3);
    }

    #[test]
    fn png_strip_decodes_to_the_palette_colours() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("e.png");
        let r = ArmRenderer::new(&model(), None, &still_episode(2), RenderParams::default()).unwrap();
        let img = strip(&r.frames(1), 4);
        write_png(&path, &img).unwrap();
        let mut dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
        dec.set_transformations(png::Transformations::EXPAND);
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width as usize, info.height as usize), (img.width, img.height));
        assert_eq!(&buf[..info.buffer_size()], &img.rgb(&PALETTE)[..]);
        assert_eq!(&buf[..3], &PALETTE[usize::from(img.pixels[0])]);
    }

    #[test]
    fn episodes_that_do_not_match_the_model_or_the_mechanism_are_refused() {
        let mut six = still_episode(2);
        six.dof = 6;
        let err = ArmRenderer::new(&model(), None, &six, RenderParams::default()).unwrap_err().to_string();
        assert!(err.contains("expected 7 joints per recorded row, got 6"), "{err}");
        let crank = CrankParams::default().build().unwrap();
        let err = ArmRenderer::new(&model(), Some(crank), &still_episode(2), RenderParams::default())
            .unwrap_err()
            .to_string();
        assert!(err.contains("expected 2 mechanism samples, got 0"), "{err}");
    }

    #[test]
    fn npz_episode_reads_back_and_names_a_bad_array() {
        use crate::output::{NpzArray, write_npz};
        let dir = tempfile::tempdir().unwrap();
        let (good, bad) = (dir.path().join("good.npz"), dir.path().join("bad.npz"));
        let (time, q, s) = (vec![0.0, 0.05, 0.1], ACTOROID_REACH_POSTURE.repeat(3), vec![0.0, 0.1, 0.2]);
        write_npz(
            &good,
            &[
                NpzArray::f64("time", &[3], &time),
                NpzArray::f64("q", &[3, 7], &q),
                NpzArray::f64("mechanism", &[3], &s),
            ],
        )
        .unwrap();
        let ep = ArmEpisode::from_npz(&Npz::read(&good).unwrap()).unwrap();
        assert_eq!(ep, ArmEpisode { time: time.clone(), q: q.clone(), dof: 7, mechanism: s });
        write_npz(&bad, &[NpzArray::f64("time", &[3], &time), NpzArray::f64("q", &[2, 7], &q[..14])])
            .unwrap();
        let err = ArmEpisode::from_npz(&Npz::read(&bad).unwrap()).unwrap_err().to_string();
        assert!(err.contains("bad.npz") && err.contains("`q` has 2 rows, `time` has 3 samples"), "{err}");
    }
}
