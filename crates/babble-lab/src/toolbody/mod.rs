//! The chapter-3 tool-body assimilation pipeline (§3.2, Figure 3.2): tabletop babbling data
//! encoded into MTRNN sequences, the body model, its modulation by extra-context (or PB) nodes,
//! and motion generation from an initial state and a target image, executed in the tabletop
//! world.
//!
//! One IO row of the MTRNN (Table 3.2) is
//!
//! ```text
//! T(t) = [ q_1..q_3 (scaled to [0.1, 0.9]) | f_1..f_15 (AE code scaled to [0.1, 0.9]) | g ]
//! ```
//!
//! with the grasp signal `g` in {0.4, 0.6} (§3.3.3). The steps:
//!
//! 1. [`data`]: babbling recordings per tool, the autoencoder's 15 features (eq. 3.1), the
//!    sequences.
//! 2. [`model`]: the body model (§3.2.1, `ch3-body`, non-grasping motions, one `Cs(0)` each) and
//!    the body modulation (§3.2.2): the same weights embedded in `ch3` (or `ch3-pb`), the body
//!    weights and `Cs(0)` frozen, a grasping motion reusing the `Cs(0)` of its non-grasping twin,
//!    only the Ce (PB) weights and `Ce(0)` (PB) trained (eq. 2.5, 2.6).
//! 3. [`generation`]: eq. 3.4 — infer `Cs(0)`, `Ce(0)` from `T(0)` and the target image's
//!    features at `t = st`, generate closed loop, execute the joint angles in the tabletop world,
//!    grasping when the generated grasp signal exceeds the threshold, and measure the distance of
//!    the object to the target.
//! 4. [`trials`]: the test motions' inferred codes, generated motions and executions.
//! 5. [`pictures`]: setup pictures and episode GIFs of generated motions.
//! 6. [`artefacts`]: the cached shared artefacts of `babble reproduce` (datasets, autoencoder,
//!    body model, modulation).

pub mod artefacts;
pub mod data;
pub mod generation;
pub mod model;
pub mod pictures;
pub mod trials;

pub use artefacts::{AeTrainer, Ch3Config, Pipeline, TOOLS, TRAINED_TOOLS, is_trained};
pub use data::{GRASP_DIM, IO_DIMS, JOINT_DIMS, ToolData, feature_dims};
pub use generation::{GenerationConfig, Goal, Trial, execute, infer_motion, random_code_motion};
pub use model::{Modulator, TrainSettings, body_model, embed_body, modulation, twin_index};
pub use trials::{TargetImage, TrialRecord};
