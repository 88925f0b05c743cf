//! `babble-sim`: an exact, fast simulator of the flexible-joint 7-DOF ACTOROID right arm of
//! Takahashi's thesis (§2.3.1) and of the crank, door and drawer it works (§2.3.3, §2.4).
//!
//! Layers: [`model`] (immutable [`ArmModel`] from URDF, [`urdf`]; the DH reference in [`dh`]) →
//! [`kinematics`] / [`dynamics`] (FK, Jacobian, RNEA, CRBA, forward dynamics on a reusable
//! [`ArmData`]) → [`sim`] (the [`Simulator`]: passive joint terms, Coulomb friction, limits,
//! [`control`], [`mechanisms`] closed by a ball constraint, prescribed [`drive`]s) →
//! [`episode`] (scripted runs recorded with [`sensing`] noise) and task [`metrics`].
//!
//! ```
//! use babble_sim::{ArmModel, ArmData, dynamics};
//! let model = ArmModel::actoroid().unwrap();
//! let mut data = ArmData::new(&model);
//! let qdd = dynamics::forward_dynamics(&model, &mut data, &[0.0; 7], &[0.0; 7], &[0.0; 7]).unwrap();
//! assert_eq!(qdd.len(), 7);
//! ```

pub mod control;
pub mod dh;
pub mod drive;
pub mod dynamics;
pub mod episode;
pub mod error;
pub mod hooks;
pub mod ik;
pub mod joint_model;
pub mod kinematics;
pub mod linalg;
pub mod mechanisms;
pub mod metrics;
pub mod model;
pub mod sensing;
pub mod sim;
pub mod spatial;
pub mod stepper;
pub mod urdf;

pub use control::{Control, Disturbance, PdGains};
pub use drive::Trajectory;
pub use error::{Result, SimError};
pub use hooks::{GravityCounterbalance, PassiveTorque};
pub use joint_model::JointModel;
pub use kinematics::ArmData;
pub use mechanisms::{Mechanism, MechanismConfig, MechanismKind};
pub use model::{ArmModel, Joint, JointKind, JointPassive};
pub use sim::{Sensors, SimParams, Simulator};
pub use stepper::SampleHold;
