//! Joint-space torques the simulator adds at every inner step, in the shape of rapier's
//! `PhysicsHooks`: a term of a particular arm that is neither its actuators (eq. 2.7) nor its
//! joint model's k, d, c (§2.3.1), evaluated by the simulator at the state each step starts from
//! and applied as an external joint torque (so the recorded actuator torques never contain it).
//!
//! [`GravityCounterbalance`] is the ideal spring counterbalance of the PR2 (§2.4.1): a spring
//! with potential `V(q) = −U_g(q with the distal joints at 0)`, the negative of the arm's
//! gravitational potential with the distal joints at their zero posture. Its torque is
//! `τ_cb,j = −∂V/∂q_j = g_j(q₁..q_k, 0, ..., 0)` (the gravity torque from RNEA at zero velocity
//! and acceleration) on the counterbalanced joints and 0 elsewhere. When the first joint's axis
//! is vertical, U_g does not depend on it, the torque is the exact gradient of V and the
//! counterbalance is conservative (it stores and returns energy like a spring); with the distal
//! joints at zero it cancels gravity on its joints exactly.

use crate::dynamics::bias_forces;
use crate::error::Result;
use crate::kinematics::ArmData;
use crate::model::ArmModel;

/// A joint-space torque added at every inner step ([`crate::Simulator::set_passive_torque`]).
pub trait PassiveTorque: std::fmt::Debug + Send + Sync {
    /// The torque (N m, one per joint) at joint angles `q` and velocities `qd` into `out`,
    /// with `scratch` for the kinematics it needs (the simulator's own state is not touched).
    fn torque(
        &self,
        model: &ArmModel,
        scratch: &mut ArmData,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<()>;
}

/// The ideal gravity counterbalance of the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct GravityCounterbalance {
    /// Joints the spring acts on (indices). PR2: 1, 2, 3 (shoulder lift, upper-arm roll,
    /// elbow flex; §2.4.1).
    pub joints: Vec<usize>,
    /// Joints held at 0 in the spring's potential (indices). PR2: 4, 5, 6.
    pub distal: Vec<usize>,
}

impl PassiveTorque for GravityCounterbalance {
    fn torque(
        &self,
        model: &ArmModel,
        scratch: &mut ArmData,
        q: &[f64],
        _: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        let mut q_ref = q.to_vec();
        for &j in &self.distal {
            if let Some(v) = q_ref.get_mut(j) {
                *v = 0.0;
            }
        }
        let zeros = vec![0.0; q.len()];
        let g = bias_forces(model, scratch, &q_ref, &zeros)?;
        out.iter_mut().for_each(|t| *t = 0.0);
        for &j in &self.joints {
            if let (Some(o), Some(gj)) = (out.get_mut(j), g.get(j)) {
                *o = *gj;
            }
        }
        Ok(())
    }
}
