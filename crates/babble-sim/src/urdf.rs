//! Loading a serial-arm [`ArmModel`] from URDF (via `urdf-rs`): revolute, continuous, prismatic
//! and fixed joints, limits, inertials, `<dynamics damping friction>`, and the babble stiffness
//! extension.
//!
//! Placements follow URDF: `P = Trans(xyz) · Rz(yaw) Ry(pitch) Rx(roll)`. Links attached by fixed
//! joints are merged into the moving body before them (inertia `Xᵀ I X`); their frames stay
//! available by name. A link's inertia must be physical: mass ≥ 0, and for m > 0 a symmetric
//! positive-definite rotational inertia (a massless link must have zero inertia).
//!
//! **Stiffness extension.** URDF has no joint spring. babble reads an optional child of `<joint>`:
//! `<babble_stiffness value="k" rest="q0"/>` (k in N m/rad or N/m, q0 in rad or m, default 0):
//! the joint feels `τ = −k (q − q0)`. Other URDF tools (urdfdom, Pinocchio) ignore the element.
//! `<dynamics damping="d" friction="c"/>` gives viscous damping `−d q̇` and Coulomb friction of
//! magnitude at most `c` (thesis §2.3.1). An `effort` of 0 (or none) means no torque limit.

use std::collections::HashMap;

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

use crate::error::{Result, SimError};
use crate::model::{ArmModel, Frame, Joint, JointKind, JointPassive};
use crate::spatial::{Inertia, Transform};

/// Name of the end-effector link looked up first.
pub const EE_LINK: &str = "ee_link";

impl ArmModel {
    /// Loads a serial arm from a URDF file.
    pub fn from_urdf_file(path: impl AsRef<std::path::Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| SimError::Io { path: path.display().to_string(), message: e.to_string() })?;
        Self::from_urdf_str(&text)
    }

    /// Loads a serial arm from URDF text.
    pub fn from_urdf_str(text: &str) -> Result<Self> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| SimError::Urdf(e.to_string()))?;
        let stiffness = read_stiffness(text)?;
        build_model(&robot, &stiffness)
    }
}

/// Reads every `<joint><babble_stiffness value rest/></joint>` into joint name → (k, q0).
fn read_stiffness(text: &str) -> Result<HashMap<String, (f64, f64)>> {
    let root: xml::Element = text.parse().map_err(|e: xml::BuilderError| SimError::Urdf(e.to_string()))?;
    let mut out = HashMap::new();
    for joint in root.get_children("joint", None) {
        let name = joint.get_attribute("name", None).unwrap_or("").to_owned();
        if let Some(el) = joint.get_child("babble_stiffness", None) {
            let k = parse_attr(el, "value", &name)?.unwrap_or(0.0);
            let rest = parse_attr(el, "rest", &name)?.unwrap_or(0.0);
            out.insert(name, (k, rest));
        }
    }
    Ok(out)
}

fn parse_attr(el: &xml::Element, attr: &str, joint: &str) -> Result<Option<f64>> {
    el.get_attribute(attr, None)
        .map(|s| {
            s.trim().parse::<f64>().map_err(|_| SimError::BadJoint {
                joint: joint.to_owned(),
                problem: format!("babble_stiffness {attr}=\"{s}\" is not a number"),
            })
        })
        .transpose()
}

/// The chain of joints from the root link to the tip, checking it is a serial chain.
fn serial_chain(robot: &urdf_rs::Robot) -> Result<(String, Vec<&urdf_rs::Joint>)> {
    let mut seen = HashMap::new();
    for l in &robot.links {
        if seen.insert(l.name.as_str(), ()).is_some() {
            return Err(SimError::NotSerialChain {
                link: l.name.clone(),
                problem: "is defined twice".into(),
            });
        }
    }
    let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    let mut parent_of: HashMap<&str, &str> = HashMap::new();
    for j in &robot.joints {
        for l in [&j.parent.link, &j.child.link] {
            if !seen.contains_key(l.as_str()) {
                return Err(SimError::NotSerialChain {
                    link: l.clone(),
                    problem: format!("is named by joint `{}` but not defined", j.name),
                });
            }
        }
        if let Some(p) = parent_of.insert(j.child.link.as_str(), j.name.as_str()) {
            return Err(SimError::NotSerialChain {
                link: j.child.link.clone(),
                problem: format!("is the child of two joints (`{p}` and `{}`)", j.name),
            });
        }
        children.entry(j.parent.link.as_str()).or_default().push(j);
    }
    let roots: Vec<&str> =
        robot.links.iter().map(|l| l.name.as_str()).filter(|l| !parent_of.contains_key(l)).collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => {
            return Err(SimError::NotSerialChain {
                link: robot.name.clone(),
                problem: "has no root link (the joints form a loop)".into(),
            });
        }
        many => {
            return Err(SimError::NotSerialChain {
                link: many[1].to_owned(),
                problem: format!("is a second root besides `{}`", many[0]),
            });
        }
    };
    let mut chain = Vec::new();
    let mut link = root;
    while let Some(js) = children.get(link) {
        if js.len() > 1 {
            let names: Vec<&str> = js.iter().map(|j| j.name.as_str()).collect();
            return Err(SimError::NotSerialChain {
                link: link.to_owned(),
                problem: format!("has {} child joints ({})", js.len(), names.join(", ")),
            });
        }
        chain.push(js[0]);
        link = js[0].child.link.as_str();
    }
    Ok((root.to_owned(), chain))
}

/// Refuses an `<origin>` with a NaN or infinite `xyz` or `rpy`; `owner` names its element.
fn check_pose(p: &urdf_rs::Pose, owner: impl FnOnce(String) -> SimError) -> Result<()> {
    if p.xyz.0.iter().chain(&p.rpy.0).all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(owner(format!("origin xyz {:?} rpy {:?} is not finite", p.xyz.0, p.rpy.0)))
    }
}

/// Orientation and origin of a URDF `<origin>`.
fn pose(p: &urdf_rs::Pose) -> (Matrix3<f64>, Vector3<f64>) {
    let [r, pi, y] = p.rpy.0;
    let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), y)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), pi)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), r);
    (rot.into_inner(), Vector3::from(p.xyz.0))
}

/// The link's inertia in its own frame, after checking it is physical.
fn link_inertia(link: &urdf_rs::Link) -> Result<Inertia> {
    let bad = |problem: String| SimError::BadInertia { link: link.name.clone(), problem };
    let m = link.inertial.mass.value;
    let i = &link.inertial.inertia;
    let im = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
    if !(m.is_finite() && m >= 0.0) || im.iter().any(|v| !v.is_finite()) {
        return Err(bad(format!("mass {m} must be finite and >= 0 and the inertia finite")));
    }
    if m == 0.0 {
        if im.iter().any(|v| *v != 0.0) {
            return Err(bad("mass 0 with a non-zero inertia".into()));
        }
        return Ok(Inertia::zero());
    }
    check_pose(&link.inertial.origin, |p| bad(format!("inertial {p}")))?;
    let eig = im.symmetric_eigenvalues();
    let min = eig.min();
    if min <= 0.0 {
        return Err(bad(format!("inertia is not positive definite (smallest eigenvalue {min:e} kg m^2)")));
    }
    let (rot, com) = pose(&link.inertial.origin);
    Ok(Inertia::from_com(m, &com, &(rot * im * rot.transpose())))
}

/// Kind and limits (lower, upper) of a moving joint, or `None` for a fixed joint.
fn joint_kind(j: &urdf_rs::Joint) -> Result<Option<(JointKind, f64, f64)>> {
    use urdf_rs::JointType as T;
    let limits = |kind| {
        let (lo, hi) = (j.limit.lower, j.limit.upper);
        if lo.is_nan() || hi.is_nan() || lo >= hi {
            return Err(SimError::BadJoint {
                joint: j.name.clone(),
                problem: format!("limit lower {lo} must be below upper {hi}"),
            });
        }
        Ok(Some((kind, lo, hi)))
    };
    match j.joint_type {
        T::Fixed => Ok(None),
        T::Revolute => limits(JointKind::Revolute),
        T::Prismatic => limits(JointKind::Prismatic),
        T::Continuous => Ok(Some((JointKind::Revolute, f64::NEG_INFINITY, f64::INFINITY))),
        ref other => Err(SimError::UnsupportedJoint {
            joint: j.name.clone(),
            kind: format!("{other:?}").to_lowercase(),
        }),
    }
}

fn joint_passive(j: &urdf_rs::Joint, stiffness: &HashMap<String, (f64, f64)>) -> JointPassive {
    let (damping, friction) = j.dynamics.as_ref().map_or((0.0, 0.0), |d| (d.damping, d.friction));
    let (k, rest) = stiffness.get(&j.name).copied().unwrap_or((0.0, 0.0));
    JointPassive { stiffness: k, rest, damping, friction }
}

fn joint_axis(j: &urdf_rs::Joint) -> Result<Unit<Vector3<f64>>> {
    let a = Vector3::from(j.axis.xyz.0);
    let n = a.norm();
    if !(n.is_finite() && n > 1e-12) {
        return Err(SimError::BadJoint {
            joint: j.name.clone(),
            problem: format!("axis {:?} has no direction", j.axis.xyz.0),
        });
    }
    Ok(Unit::new_normalize(a))
}

/// Walks the chain, merging fixed links into the moving body before them.
fn build_model(robot: &urdf_rs::Robot, stiffness: &HashMap<String, (f64, f64)>) -> Result<ArmModel> {
    let (root, chain) = serial_chain(robot)?;
    let links: HashMap<&str, &urdf_rs::Link> = robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    link_inertia(links[root.as_str()])?;
    let mut joints = Vec::new();
    let mut inertias: Vec<Inertia> = Vec::new();
    let mut frames =
        vec![Frame { name: root.clone(), body: None, rot: Matrix3::identity(), pos: Vector3::zeros() }];
    // Pose of the current link in the current body (or the root when no joint moved yet).
    let (mut acc_rot, mut acc_pos) = (Matrix3::identity(), Vector3::zeros());
    for j in chain {
        let child = links[j.child.link.as_str()];
        let inertia = link_inertia(child)?;
        check_pose(&j.origin, |problem| SimError::BadJoint { joint: j.name.clone(), problem })?;
        let (o_rot, o_pos) = pose(&j.origin);
        let (rot, pos) = (acc_rot * o_rot, acc_pos + acc_rot * o_pos);
        match joint_kind(j)? {
            None => {
                if let Some(body) = inertias.last_mut() {
                    *body = body.add(&inertia.to_parent(&Transform::from_pose(&rot, &pos)));
                }
                frames.push(Frame {
                    name: child.name.clone(),
                    body: inertias.len().checked_sub(1),
                    rot,
                    pos,
                });
                (acc_rot, acc_pos) = (rot, pos);
            }
            Some((kind, lower, upper)) => {
                let passive = joint_passive(j, stiffness);
                let effort = if j.limit.effort > 0.0 { j.limit.effort } else { f64::INFINITY };
                let axis = joint_axis(j)?;
                joints.push(Joint {
                    name: j.name.clone(),
                    link: child.name.clone(),
                    kind,
                    placement_rot: rot,
                    placement_pos: pos,
                    axis,
                    lower,
                    upper,
                    effort,
                    passive,
                });
                inertias.push(inertia);
                frames.push(Frame {
                    name: child.name.clone(),
                    body: Some(inertias.len() - 1),
                    rot: Matrix3::identity(),
                    pos: Vector3::zeros(),
                });
                (acc_rot, acc_pos) = (Matrix3::identity(), Vector3::zeros());
            }
        }
    }
    if joints.is_empty() {
        return Err(SimError::NotSerialChain {
            link: root,
            problem: "starts a chain without any moving joint".into(),
        });
    }
    let ee = frames.iter().position(|f| f.name == EE_LINK).unwrap_or(frames.len() - 1);
    let model = ArmModel::new(robot.name.clone(), joints, inertias, frames, ee);
    model.check_passive()?;
    Ok(model)
}
