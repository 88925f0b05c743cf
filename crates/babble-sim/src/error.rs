//! The one error type of `babble-sim`: every failure names the link, joint, field or time and
//! carries the numbers involved.

/// Errors of the arm simulator.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The URDF text could not be parsed.
    #[error("malformed URDF: {0}")]
    Urdf(String),
    /// The URDF file could not be read.
    #[error("cannot read URDF file {path}: {message}")]
    Io {
        /// Path that was read.
        path: String,
        /// Operating-system message.
        message: String,
    },
    /// The link tree is not a single serial chain.
    #[error("URDF is not a serial chain: link `{link}` {problem}")]
    NotSerialChain {
        /// Link at which the tree branches or breaks.
        link: String,
        /// What is wrong there.
        problem: String,
    },
    /// A link is the child of two joints: the URDF closes a kinematic loop.
    #[error(
        "URDF has a closed loop: link `{link}` is the child of joints {joints} (only trees are supported)"
    )]
    ClosedLoop {
        /// The link with two parents.
        link: String,
        /// The joints that close the loop.
        joints: String,
    },
    /// A floating joint: the arm's base is not fixed to the root link.
    #[error(
        "joint `{joint}` (to link `{link}`) is floating: a floating base is not supported (babble's arms are fixed at the root link; make the joint fixed or load from link `{link}` on)"
    )]
    FloatingBase {
        /// The floating joint.
        joint: String,
        /// Its child link.
        link: String,
    },
    /// The end-effector link is unknown or cannot be chosen by default.
    #[error("end-effector link {link}: {problem}")]
    EndEffector {
        /// The link asked for, or `(default)`.
        link: String,
        /// What is wrong (with the tree's leaves).
        problem: String,
    },
    /// A joint type that the serial-arm model does not support.
    #[error(
        "joint `{joint}` has unsupported type {kind} (supported: revolute, continuous, prismatic, fixed)"
    )]
    UnsupportedJoint {
        /// Joint name.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A link inertia that is not physical.
    #[error("link `{link}` has a non-physical inertial: {problem}")]
    BadInertia {
        /// Link name.
        link: String,
        /// Mass, eigenvalue or other offending number.
        problem: String,
    },
    /// A joint attribute (axis, limits, dynamics, stiffness) that is invalid.
    #[error("joint `{joint}`: {problem}")]
    BadJoint {
        /// Joint name.
        joint: String,
        /// What is wrong.
        problem: String,
    },
    /// A vector of the wrong length was passed.
    #[error("expected {expected} {what}, got {actual}")]
    Length {
        /// What the vector holds ("joint angles").
        what: &'static str,
        /// Length the model needs.
        expected: usize,
        /// Length that was given.
        actual: usize,
    },
    /// A parameter is out of its valid range.
    #[error("invalid parameter {field} = {value}: {reason}")]
    Param {
        /// Field name (dotted path).
        field: String,
        /// Offending value.
        value: f64,
        /// Why it is invalid.
        reason: String,
    },
    /// A matrix that should be positive definite is not (e.g. a singular mass matrix).
    #[error("{what} is not positive definite (pivot {pivot} = {value:e})")]
    NotPositiveDefinite {
        /// Which matrix.
        what: &'static str,
        /// Row of the failing pivot.
        pivot: usize,
        /// Value of that pivot.
        value: f64,
    },
    /// The simulation produced NaN or infinity.
    #[error("simulation diverged at t = {time} s: coordinate {joint} ({name}) = {value}")]
    Diverged {
        /// Simulated time in seconds.
        time: f64,
        /// Index of the first non-finite coordinate.
        joint: usize,
        /// Its name.
        name: String,
        /// Its value.
        value: f64,
    },
    /// No arm configuration reaches the requested end-effector position.
    #[error(
        "inverse kinematics failed: residual {residual} m after {iterations} iterations (target {target:?})"
    )]
    Unreachable {
        /// Remaining position error in metres.
        residual: f64,
        /// Iterations used.
        iterations: usize,
        /// Target position in the root frame.
        target: [f64; 3],
    },
}

/// Result alias of `babble-sim`.
pub type Result<T> = std::result::Result<T, SimError>;

/// Checks that `actual == expected`, else a [`SimError::Length`] naming `what`.
pub(crate) fn check_len(what: &'static str, expected: usize, actual: usize) -> Result<()> {
    if expected == actual { Ok(()) } else { Err(SimError::Length { what, expected, actual }) }
}
