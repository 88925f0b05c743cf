//! Parameters of the tabletop world: arm, desk, physics, camera and babbling protocol.
//!
//! Every `Default` is the thesis value where the thesis gives one (Table 2.1, §3.3), and a
//! documented choice of this reproduction where it does not (the thesis's Figures 3.3 and 3.4
//! show the layout only as pictures). Coordinates: metres, desk seen from above, `x` to the
//! robot's right, `y` away from the robot; the shoulder (thesis joint 2) is at the origin and
//! the robot stands on the desk edge `y = 0`.

use serde::{Deserialize, Serialize};

use crate::error::{Result, TableError};

/// The planar three-joint arm (thesis joints 2, 4, 6 of the ACTOROID arm, §3.3.1).
///
/// Table 2.1 read in the modified (Craig) DH convention gives the link offsets along the
/// arm: `d3 = 273 mm` (shoulder to elbow) and `d5 = 240 mm` (elbow to wrist); `d1 = 171 mm`
/// is the shoulder offset from the torso, so 171 + 273 + 240 = 684 mm, the thesis's total
/// arm length (§2.3.1) and the hand has no length in the table. The hand length is a choice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArmParams {
    /// Link lengths (m): upper arm, forearm, hand. Default `[0.273, 0.240, 0.10]`
    /// (Table 2.1 `d` of SHOULDER_Y and WRIST_Y; hand 0.10 m chosen: a palm plus fingers).
    pub link_lengths: [f64; 3],
    /// Link widths seen from above (m). Default `[0.06, 0.05, 0.04]` (choice).
    pub link_widths: [f64; 3],
    /// Lower joint limits (deg), joints 2, 4, 6. Default `[-30, 0, -85]` (Table 2.1 q_min of
    /// SHOULDER_R, ELBOW, WRIST_P).
    pub joint_min_deg: [f64; 3],
    /// Upper joint limits (deg). Default `[140, 145, 85]` (Table 2.1 q_max).
    pub joint_max_deg: [f64; 3],
}

impl Default for ArmParams {
    fn default() -> Self {
        Self {
            link_lengths: [0.273, 0.240, 0.10],
            link_widths: [0.06, 0.05, 0.04],
            joint_min_deg: [-30.0, 0.0, -85.0],
            joint_max_deg: [140.0, 145.0, 85.0],
        }
    }
}

/// Desk, bodies and physics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TableParams {
    /// Desk area `[x_min, y_min]` (m). Default `[-0.64, 0.0]` (choice: the camera's view in front
    /// of the robot).
    pub desk_min: [f64; 2],
    /// Desk area `[x_max, y_max]` (m). Default `[0.64, 0.84]`.
    pub desk_max: [f64; 2],
    /// Target object diameter (m). Default 0.08 (§3.3.2).
    pub object_diameter: f64,
    /// Target object mass (kg). Default 0.10 (choice).
    pub object_mass: f64,
    /// Tool mass (kg), spread over the tool's area. Default 0.15 (choice).
    pub tool_mass: f64,
    /// Coulomb friction coefficient between the table and object/tool. Default 0.3 (choice;
    /// §3.3.2 only says "there is friction").
    pub table_friction: f64,
    /// Friction coefficient of body-body contacts (arm, tool, object). Default 0.5 (choice).
    pub contact_friction: f64,
    /// Gravity pressing the bodies on the table (m/s^2). Default 9.81.
    pub gravity: f64,
    /// Physics time step (s). Default 0.01 (20 steps per 0.2 s sample).
    pub dt: f64,
    /// Hand-tool distance below which they count as touching for grasping (m). Default 0.002.
    pub grasp_distance: f64,
    /// Grasp-signal value above which grasping is allowed in a commanded episode. Default 0.5
    /// (midway between the thesis's 0.4 and 0.6, §3.3.3).
    pub grasp_threshold: f64,
}

impl Default for TableParams {
    fn default() -> Self {
        Self {
            desk_min: [-0.64, 0.0],
            desk_max: [0.64, 0.84],
            object_diameter: 0.08,
            object_mass: 0.10,
            tool_mass: 0.15,
            table_friction: 0.3,
            contact_friction: 0.5,
            gravity: 9.81,
            dt: 0.01,
            grasp_distance: 0.002,
            grasp_threshold: 0.5,
        }
    }
}

/// The overhead camera (§3.3.3: 320 x 240 reduced to 32 x 24).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraParams {
    /// Lower-left corner of the field of view `[x, y]` (m). Default `[-0.64, -0.12]`: the desk
    /// plus the arm's shoulder (4 cm per camera pixel, so the 8 cm object is 2 pixels, "1 to 2
    /// pixels" in §3.4.5).
    pub view_min: [f64; 2],
    /// Upper-right corner `[x, y]` (m). Default `[0.64, 0.84]`.
    pub view_max: [f64; 2],
    /// Rendered width (px). Default 320 (§3.3.3).
    pub render_width: usize,
    /// Rendered height (px). Default 240 (§3.3.3).
    pub render_height: usize,
    /// Camera image width after block averaging (px). Default 32 (§3.3.3).
    pub width: usize,
    /// Camera image height (px). Default 24 (§3.3.3).
    pub height: usize,
    /// Grey level of the empty desk. Default 0.0.
    pub grey_desk: f64,
    /// Grey level of the arm. Default 0.4.
    pub grey_arm: f64,
    /// Grey level of the tool. Default 0.7.
    pub grey_tool: f64,
    /// Grey level of the target object. Default 1.0.
    pub grey_object: f64,
}

impl Default for CameraParams {
    fn default() -> Self {
        Self {
            view_min: [-0.64, -0.12],
            view_max: [0.64, 0.84],
            render_width: 320,
            render_height: 240,
            width: 32,
            height: 24,
            grey_desk: 0.0,
            grey_arm: 0.4,
            grey_tool: 0.7,
            grey_object: 1.0,
        }
    }
}

/// The motor-babbling protocol of §3.3.3 and Figure 3.4.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProtocolParams {
    /// Recorded samples per motion. Default 30 (§3.3.3).
    pub steps: usize,
    /// Sampling interval (s). Default 0.2 (§3.3.3; 30 x 0.2 s = the 6.0 s motion).
    pub sample_dt: f64,
    /// Samples at which key poses 1, 2, 3 are reached. Default `[9, 19, 29]` (choice: the
    /// hand reaches the tool near step 8, as in §3.4.3; the last key pose is the last sample).
    pub key_steps: [usize; 3],
    /// Initial joint angles, Figure 3.4-(a) (deg). Default `[0, 140, -50]` (choice: hand
    /// folded in front of the shoulder, clear of the tool).
    pub initial_joints_deg: [f64; 3],
    /// Tool pose `[x, y, angle]` (m, m, deg) of the tool's handle end; angle 0 = shaft pointing
    /// away from the robot. Default `[-0.12, 0.16, 0]` (choice).
    pub tool_pose: [f64; 3],
    /// The four initial object locations, Figure 3.4-(a) (m). Default (choice) four points
    /// beyond the tool's far end.
    pub object_locations: [[f64; 2]; 4],
    /// Key pose 1, Figure 3.4-(b): touch points as distances from the tool's handle end along
    /// the shaft (m). Default `[0.08, 0.16, 0.24, 0.32]` (choice: the reference shaft is 0.40 m).
    pub touch_offsets: [f64; 4],
    /// How far the fingertip aims inside the shaft's edge at key pose 1 (m), so that the hand
    /// really touches the tool. Default 0.006.
    pub touch_depth: f64,
    /// Angle between the hand and the shaft's far end at key pose 1 (deg): the hand heading is
    /// `tool angle + 90° + touch_angle`, i.e. 90 = perpendicular to the shaft from its right,
    /// less = pointing toward the far end. Default 45 (choice: the wrist's range then lets the
    /// stretched arm hold the shaft pointing ahead).
    pub touch_angle_deg: f64,
    /// Key pose 2, Figure 3.4-(c): stretched arm swung left and right (deg).
    /// Default `[[110, 5, 40], [65, 5, 80]]` (choice).
    pub stretch_joints_deg: [[f64; 3]; 2],
    /// Key pose 3 "swing", Figure 3.4-(d): shoulder swung to the robot's left (deg), elbow
    /// and wrist as at key pose 2. Default 140 (Table 2.1 q_max of SHOULDER_R).
    pub swing_shoulder_deg: f64,
    /// Key pose 3 "pull": the hand is drawn back toward the robot by this distance along the
    /// direction a shaft grasped at key pose 1 points at key pose 2 (m).
    /// Default 0.25 (choice).
    pub pull_distance: f64,
    /// Object displacement toward the robot (decrease of `y`) that counts as "pulled" (m).
    /// Default 0.04 (choice: half the object's diameter).
    pub toward_threshold: f64,
    /// Uniform jitter of object locations (m), drawn from the dataset seed. Default 0.0: the
    /// thesis uses four fixed locations.
    pub object_jitter: f64,
}

impl Default for ProtocolParams {
    fn default() -> Self {
        Self {
            steps: 30,
            sample_dt: 0.2,
            key_steps: [9, 19, 29],
            initial_joints_deg: [0.0, 140.0, -50.0],
            tool_pose: [-0.12, 0.16, 0.0],
            object_locations: [[-0.19, 0.42], [-0.32, 0.52], [-0.22, 0.72], [-0.06, 0.70]],
            touch_offsets: [0.08, 0.16, 0.24, 0.32],
            touch_depth: 0.006,
            touch_angle_deg: 45.0,
            stretch_joints_deg: [[110.0, 5.0, 40.0], [65.0, 5.0, 80.0]],
            swing_shoulder_deg: 140.0,
            pull_distance: 0.25,
            toward_threshold: 0.04,
            object_jitter: 0.0,
        }
    }
}

/// All parameters of the tabletop world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct WorldParams {
    /// The arm.
    pub arm: ArmParams,
    /// Desk, bodies and physics.
    pub table: TableParams,
    /// The camera.
    pub camera: CameraParams,
    /// The babbling protocol.
    pub protocol: ProtocolParams,
}

/// `lo < hi`, both finite.
fn ordered(lo: f64, hi: f64) -> bool {
    lo.is_finite() && hi.is_finite() && lo < hi
}

fn positive(field: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(TableError::InvalidParameter { field, value, reason: "must be positive and finite" })
    }
}

fn non_negative(field: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(TableError::InvalidParameter { field, value, reason: "must be >= 0 and finite" })
    }
}

impl ArmParams {
    fn check(&self) -> Result<()> {
        for i in 0..3 {
            positive("arm.link_lengths", self.link_lengths[i])?;
            positive("arm.link_widths", self.link_widths[i])?;
            if !ordered(self.joint_min_deg[i], self.joint_max_deg[i]) {
                return Err(TableError::InvalidParameter {
                    field: "arm.joint_min_deg",
                    value: self.joint_min_deg[i],
                    reason: "must be below arm.joint_max_deg",
                });
            }
        }
        Ok(())
    }
}

impl TableParams {
    fn check(&self) -> Result<()> {
        for (field, v) in [
            ("table.object_diameter", self.object_diameter),
            ("table.object_mass", self.object_mass),
            ("table.tool_mass", self.tool_mass),
            ("table.dt", self.dt),
            ("table.grasp_distance", self.grasp_distance),
        ] {
            positive(field, v)?;
        }
        non_negative("table.table_friction", self.table_friction)?;
        non_negative("table.contact_friction", self.contact_friction)?;
        non_negative("table.gravity", self.gravity)?;
        for i in 0..2 {
            if !ordered(self.desk_min[i], self.desk_max[i]) {
                return Err(TableError::InvalidParameter {
                    field: "table.desk_min",
                    value: self.desk_min[i],
                    reason: "must be below table.desk_max",
                });
            }
        }
        Ok(())
    }
}

impl CameraParams {
    /// Refuses empty images and render sizes that are not multiples of the camera size.
    pub fn check(&self) -> Result<()> {
        for (field, v) in [
            ("camera.width", self.width),
            ("camera.height", self.height),
            ("camera.render_width", self.render_width),
            ("camera.render_height", self.render_height),
        ] {
            if v == 0 {
                return Err(TableError::InvalidParameter { field, value: 0.0, reason: "must be >= 1" });
            }
        }
        if !self.render_width.is_multiple_of(self.width) || !self.render_height.is_multiple_of(self.height) {
            return Err(TableError::ImageSizeNotDivisible {
                render_width: self.render_width,
                render_height: self.render_height,
                width: self.width,
                height: self.height,
            });
        }
        for i in 0..2 {
            if !ordered(self.view_min[i], self.view_max[i]) {
                return Err(TableError::InvalidParameter {
                    field: "camera.view_min",
                    value: self.view_min[i],
                    reason: "must be below camera.view_max",
                });
            }
        }
        Ok(())
    }
}

impl ProtocolParams {
    fn check(&self, dt: f64) -> Result<()> {
        if self.steps < 2 {
            return Err(TableError::InvalidParameter {
                field: "protocol.steps",
                value: self.steps as f64,
                reason: "must be >= 2",
            });
        }
        positive("protocol.sample_dt", self.sample_dt)?;
        let ratio = self.sample_dt / dt;
        if (ratio - ratio.round()).abs() > 1e-9 || ratio.round() < 1.0 {
            return Err(TableError::InvalidParameter {
                field: "protocol.sample_dt",
                value: self.sample_dt,
                reason: "must be a whole multiple of table.dt",
            });
        }
        let [k1, k2, k3] = self.key_steps;
        if !(0 < k1 && k1 < k2 && k2 < k3 && k3 < self.steps) {
            return Err(TableError::InvalidParameter {
                field: "protocol.key_steps",
                value: k3 as f64,
                reason: "must increase strictly within 1..steps",
            });
        }
        positive("protocol.pull_distance", self.pull_distance)?;
        non_negative("protocol.touch_depth", self.touch_depth)?;
        non_negative("protocol.toward_threshold", self.toward_threshold)?;
        non_negative("protocol.object_jitter", self.object_jitter)
    }

    /// Physics steps per recorded sample.
    pub fn substeps(&self, dt: f64) -> usize {
        (self.sample_dt / dt).round() as usize
    }
}

impl WorldParams {
    /// Checks every parameter group; call before building episodes.
    pub fn check(&self) -> Result<()> {
        self.arm.check()?;
        self.table.check()?;
        self.camera.check()?;
        self.protocol.check(self.table.dt)
    }
}
