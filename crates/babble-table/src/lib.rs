//! `babble-table`: the planar tabletop world of the thesis's chapter 3 (§3.3): a three-joint
//! arm (ACTOROID joints 2, 4, 6) on a desk, a target object, seven tools built from rectangles,
//! grasping, table friction and an overhead camera, plus the motor-babbling protocol of
//! §3.3.3 / Figure 3.4 that produces the teaching data.
//!
//! ```no_run
//! use babble_table::{generate_dataset, ToolKind, WorldParams};
//! let data = generate_dataset(&[ToolKind::I, ToolKind::T], &WorldParams::default(), 0).unwrap();
//! assert_eq!(data.len(), 256);
//! ```

pub mod arm;
pub mod camera;
pub mod dataset;
pub mod error;
pub mod geometry;
pub mod outcome;
pub mod params;
pub mod picture;
pub mod protocol;
pub mod render;
pub mod tools;
pub mod world;

pub use arm::ArmModel;
pub use camera::{Camera, GreyImage, SceneState};
pub use dataset::{ArrayValues, Dataset, DatasetArray, generate_dataset};
pub use error::{Result, TableError};
pub use geometry::{PlanarPose, Rect};
pub use outcome::Outcome;
pub use params::{ArmParams, CameraParams, ProtocolParams, TableParams, WorldParams};
pub use protocol::Motion;
pub use tools::ToolKind;
pub use world::{Episode, GraspCommand, Recording, Scene, TableModel};
