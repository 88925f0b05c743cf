//! How the flexible-joint values of thesis §2.3.1 are read: [`JointModel`].
//!
//! §2.3.1 gives, for the ACTOROID arm, "k = 0.2, d = 10.0, and c = 10.0 for joints 1–4, and
//! k = 0.2, d = 50.0, and c = 50.0 for joints 5–7", with no units. Read in N m (the shipped URDF,
//! [`JointModel::Literal`]) the arm can hardly move once its torque is off: Coulomb friction of
//! 10 N m exceeds the static gravity torque of joints 3–4 and the 50 N m of joints 5–7 holds the
//! wrist still, so the passive phase of active-passive babbling is nearly static and a crank or
//! door stops within degrees of where the push ends. That contradicts what §2.2.1 and §2.3.3
//! describe the robot doing ("the joint moves passively under the effect of the inertia,
//! gravity, and joint friction and stiffness"; the crank is pushed "only at the nearest and most
//! distant positions" and coasts between them).
//!
//! A reading maps the printed values to the simulated ones, joint by joint:
//!
//! ```text
//! k' = k,   d' = s_d · d,   c' = s_c · c
//! ```
//!
//! * [`JointModel::Literal`]: `s_c = s_d = 1` (N m and N m s/rad as printed).
//! * [`JointModel::PassiveRich`]: `s_c = s_d =` [`PASSIVE_RICH_SCALE`], the one common factor
//!   chosen by measurement against the thesis's own descriptions (see its docs and
//!   `docs/results.md`, "Passive joint model"): the values read in N cm and N cm s/rad.
//! * [`JointModel::Scaled`]: any other pair of factors, for studies.
//!
//! The stiffness k = 0.2 N m/rad is kept in every reading: it is already negligible beside
//! gravity. The stick-slip Coulomb model of [`crate::sim`] is the same in every reading.

use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError};
use crate::model::ArmModel;

/// Factor on c and d of [`JointModel::PassiveRich`]: 0.01, the thesis's numbers read in N cm
/// (and N cm s/rad) instead of N m.
pub(crate) const PASSIVE_RICH_SCALE: f64 = 0.01;

/// A reading of the §2.3.1 joint friction and damping (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum JointModel {
    /// c and d as printed, in N m and N m s/rad (exact stick-slip Coulomb friction).
    Literal,
    /// c and d × [`PASSIVE_RICH_SCALE`] (N cm, N cm s/rad): the arm moves passively as §2.2.1
    /// and §2.3.3 describe. Default.
    #[default]
    PassiveRich,
    /// c × `friction` and d × `damping`.
    Scaled {
        /// Factor on Coulomb friction c (>= 0).
        friction: f64,
        /// Factor on viscous damping d (>= 0).
        damping: f64,
    },
}

impl JointModel {
    /// The named readings, for listings (`babble config show`).
    pub const NAMED: [JointModel; 2] = [JointModel::Literal, JointModel::PassiveRich];

    /// The reading's name: `literal`, `passive-rich` or `scaled(c x F, d x D)`.
    pub fn name(&self) -> String {
        match self {
            Self::Literal => "literal".into(),
            Self::PassiveRich => "passive-rich".into(),
            Self::Scaled { friction, damping } => format!("scaled(c x {friction}, d x {damping})"),
        }
    }

    /// Parses `literal` or `passive-rich` (the CLI's `--joint-model`).
    pub fn parse(name: &str) -> Option<Self> {
        Self::NAMED.into_iter().find(|m| m.name() == name)
    }

    /// (factor on c, factor on d).
    pub fn factors(&self) -> (f64, f64) {
        match *self {
            Self::Literal => (1.0, 1.0),
            Self::PassiveRich => (PASSIVE_RICH_SCALE, PASSIVE_RICH_SCALE),
            Self::Scaled { friction, damping } => (friction, damping),
        }
    }

    /// Refuses negative or non-finite factors.
    pub fn check(&self) -> Result<()> {
        let (c, d) = self.factors();
        for (name, v) in [("friction", c), ("damping", d)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::BadJoint {
                    joint: "joint_model".into(),
                    problem: format!("{name} factor must be finite and >= 0, got {v}"),
                });
            }
        }
        Ok(())
    }

    /// `model` with every joint's c and d multiplied by this reading's factors.
    pub fn apply(&self, model: ArmModel) -> Result<ArmModel> {
        self.check()?;
        let (sc, sd) = self.factors();
        let mut model = model;
        for i in 0..model.dof() {
            let mut p = model.joints()[i].passive;
            p.friction *= sc;
            p.damping *= sd;
            model = model.with_passive(i, p)?;
        }
        Ok(model)
    }

    /// The ACTOROID arm of §2.3.1 under this reading.
    pub fn actoroid(&self) -> Result<ArmModel> {
        self.apply(ArmModel::actoroid()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literal_reading_is_the_shipped_urdf_and_passive_rich_scales_c_and_d_only() {
        let urdf = ArmModel::actoroid().unwrap();
        assert_eq!(JointModel::Literal.actoroid().unwrap(), urdf);
        let rich = JointModel::PassiveRich.actoroid().unwrap();
        for (a, b) in urdf.joints().iter().zip(rich.joints()) {
            assert_eq!(b.passive.stiffness, a.passive.stiffness);
            assert_eq!(b.passive.friction, a.passive.friction * PASSIVE_RICH_SCALE);
            assert_eq!(b.passive.damping, a.passive.damping * PASSIVE_RICH_SCALE);
        }
    }

    #[test]
    fn readings_round_trip_through_their_names_and_toml() {
        for m in JointModel::NAMED {
            assert_eq!(JointModel::parse(&m.name()), Some(m));
        }
        #[derive(Serialize, Deserialize, PartialEq, Debug)]
        struct W {
            joint_model: JointModel,
        }
        let s = W { joint_model: JointModel::Scaled { friction: 0.1, damping: 0.5 } };
        assert_eq!(toml::from_str::<W>(&toml::to_string(&s).unwrap()).unwrap(), s);
        let lit: W = toml::from_str("joint_model = \"literal\"").unwrap();
        assert_eq!(lit.joint_model, JointModel::Literal);
    }

    #[test]
    fn negative_factor_is_refused() {
        assert!(JointModel::Scaled { friction: -1.0, damping: 1.0 }.check().is_err());
        assert!(JointModel::Scaled { friction: 1.0, damping: f64::NAN }.check().is_err());
    }
}
