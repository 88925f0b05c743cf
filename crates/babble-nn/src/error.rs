//! The one error type of `babble-nn`.

/// Everything that can go wrong in `babble-nn`. Variants carry the numbers involved.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter failed validation before any work began.
    #[error("invalid parameter `{field}`: {reason}")]
    InvalidParameter {
        /// The offending field, dotted path (e.g. `groups.cs.tau`).
        field: String,
        /// What is wrong with it, with the numbers.
        reason: String,
    },
    /// Data did not have the shape the model expects.
    #[error("shape mismatch in {what}: expected {expected}, got {actual}")]
    Shape {
        /// What was being checked.
        what: String,
        /// Expected size.
        expected: usize,
        /// Actual size.
        actual: usize,
    },
    /// Training produced a non-finite value; the last good parameters were kept.
    #[error("training diverged at iteration {iteration}: {what} is not finite")]
    Diverged {
        /// The iteration at which the non-finite value appeared.
        iteration: usize,
        /// What became non-finite (loss, gradient, ...).
        what: String,
    },
    /// Reading or writing a model file failed.
    #[error("model file {path}: {reason}")]
    ModelFile {
        /// The file.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// Input data were empty (no images, no cases).
    #[error("{what} is empty")]
    EmptyData {
        /// What was empty.
        what: String,
    },
    /// A data value lay outside its allowed range.
    #[error("{what}: value {value} at index {index} is outside [{min}, {max}]")]
    OutOfRange {
        /// What was being checked (e.g. `images`).
        what: String,
        /// Flat index of the first offending value.
        index: usize,
        /// The value.
        value: f64,
        /// Allowed minimum.
        min: f64,
        /// Allowed maximum.
        max: f64,
    },
}

/// `Result` with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
