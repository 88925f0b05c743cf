//! The one error type of `babble-table`: every refusal names the field and the numbers.

use thiserror::Error;

/// Everything that can go wrong when building or running a tabletop episode.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum TableError {
    /// A tool name that is not one of the seven tools or the bare hand.
    #[error("unknown tool `{name}` (expected one of: hand, I, T, L, RL, J, |-, C)")]
    UnknownTool {
        /// The name that was given.
        name: String,
    },
    /// A parameter outside its valid range.
    #[error("invalid parameter `{field}` = {value}: {reason}")]
    InvalidParameter {
        /// Dotted field name, e.g. `camera.width`.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// The high-resolution image is not an integer multiple of the camera image.
    #[error("render size {render_width}x{render_height} is not divisible by camera size {width}x{height}")]
    ImageSizeNotDivisible {
        /// Rendered width in pixels.
        render_width: usize,
        /// Rendered height in pixels.
        render_height: usize,
        /// Camera (reduced) width in pixels.
        width: usize,
        /// Camera (reduced) height in pixels.
        height: usize,
    },
    /// A body placed (partly) outside the desk.
    #[error(
        "{body} at ({x:.3}, {y:.3}) m lies (partly) off the desk [{min_x}, {max_x}] x [{min_y}, {max_y}] m"
    )]
    OffDesk {
        /// "tool" or "object".
        body: &'static str,
        /// Offending point x (m).
        x: f64,
        /// Offending point y (m).
        y: f64,
        /// Desk bounds (m).
        min_x: f64,
        /// Desk bounds (m).
        max_x: f64,
        /// Desk bounds (m).
        min_y: f64,
        /// Desk bounds (m).
        max_y: f64,
    },
    /// Two bodies overlap in the initial scene.
    #[error("initial scene: {a} overlaps {b} (penetration {depth:.4} m)")]
    Overlap {
        /// First body ("tool", "object", "arm link 2", ...).
        a: String,
        /// Second body.
        b: String,
        /// Penetration depth (m).
        depth: f64,
    },
    /// A pose that inverse kinematics cannot reach.
    #[error(
        "hand target ({x:.3}, {y:.3}) m is out of reach: wrist distance {distance:.3} m, reach [{min:.3}, {max:.3}] m"
    )]
    Unreachable {
        /// Target x (m).
        x: f64,
        /// Target y (m).
        y: f64,
        /// Shoulder-to-wrist distance needed (m).
        distance: f64,
        /// Smallest reachable wrist distance (m).
        min: f64,
        /// Largest reachable wrist distance (m).
        max: f64,
    },
    /// A joint angle outside its range of motion (Table 2.1).
    #[error("joint {joint} angle {value_deg:.2} deg is outside its range [{min_deg}, {max_deg}] deg")]
    JointOutOfRange {
        /// Joint index 0..3 (thesis joints 2, 4, 6).
        joint: usize,
        /// The angle (deg).
        value_deg: f64,
        /// Range (deg).
        min_deg: f64,
        /// Range (deg).
        max_deg: f64,
    },
    /// Sequences of mismatched or wrong lengths.
    #[error("{what}: expected {expected} samples, got {got}")]
    LengthMismatch {
        /// Which sequence.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A non-finite value in a command.
    #[error("{what}: non-finite value at sample {step}")]
    NonFinite {
        /// Which sequence.
        what: &'static str,
        /// Sample index.
        step: usize,
    },
    /// The physics produced a non-finite state.
    #[error("simulation diverged at physics step {step} ({body})")]
    Diverged {
        /// Physics step index.
        step: usize,
        /// Which body.
        body: &'static str,
    },
    /// Image encoding failed (render).
    #[error("encoding {format}: {message}")]
    Encode {
        /// "png" or "gif".
        format: &'static str,
        /// The encoder's message.
        message: String,
    },
}

/// `Result` with [`TableError`].
pub type Result<T> = std::result::Result<T, TableError>;
