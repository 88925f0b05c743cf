//! Multiple-timescale recurrent networks: the MTRNN (eq. 2.1-2.6), the stochastic S-MTRNN
//! (eq. 2.9-2.16), extra-context (§3.2.2) and parametric-bias (§3.5.2) nodes, trained by
//! back-propagation through time, with initial-state inference (eq. 3.4).
//!
//! The pieces follow the model / data split: [`MtrnnSpec`] is validated into an immutable
//! [`MtrnnModel`]; [`MtrnnParams`] holds the weights and per-sequence initial states; a
//! [`Workspace`] holds every buffer of a forward/backward pass.
//!
//! ```
//! use babble_nn::matrix::Matrix;
//! use babble_nn::mtrnn::{Batch, InitConfig, InputMode, MtrnnParams, MtrnnSpec, Sequence, Workspace};
//! let model = MtrnnSpec::ch2().validate().unwrap();
//! let params = MtrnnParams::random(&model, 1, &InitConfig::default());
//! let seq = Sequence::new(Matrix::filled(10, 24, 0.5), 0);
//! let batch = Batch::new(&model, &[seq]).unwrap();
//! let mut ws = Workspace::new();
//! let loss = babble_nn::mtrnn::forward(&model, &params, &batch, &InputMode::ClosedLoop, &mut ws).unwrap();
//! assert!(loss.is_finite());
//! ```

mod bptt;
mod data;
mod forward;
mod generate;
mod inference;
pub mod io;
mod params;
mod spec;
#[cfg(test)]
mod test_batches;
mod train;

pub use bptt::backward;
pub use data::{Batch, InputMode, Sequence};
pub use forward::{Products, Workspace, forward};
pub use generate::{Generated, Generator, InitialState, generate};
pub use inference::{InferenceConfig, Inferred, infer_initial_state};
pub use params::{InitConfig, MtrnnParams, TrainMask, Trainable, learned_init_groups};
pub use spec::{
    Activation, Architecture, Connection, ContextGroup, GroupKind, GroupSpec, MtrnnModel, MtrnnSpec,
};
pub use train::{TrainConfig, Trainer};
