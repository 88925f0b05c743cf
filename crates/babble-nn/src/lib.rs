//! Learning machinery for babble: multiple-timescale recurrent networks (MTRNN, S-MTRNN, with
//! extra-context and parametric-bias nodes) trained by back-propagation through time, a deep
//! autoencoder trained by Hessian-free optimisation, self-organising maps and PCA.
//!
//! This crate knows nothing of robots or simulators: it sees sequences of numbers.

pub mod autoencoder;
pub mod error;
pub mod math;
pub mod matrix;
pub mod mtrnn;
pub mod optim;
pub mod pca;
pub mod som;

pub use error::{Error, Result};
