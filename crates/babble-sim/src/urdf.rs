//! Loading a serial-arm [`ArmModel`] from the URDFs people have (via `urdf-rs`): revolute,
//! continuous, prismatic and fixed joints, limits, inertials, `<dynamics damping friction>`, and
//! the babble stiffness extension.
//!
//! **Which chain.** The moving chain runs from the root link to the end-effector link
//! ([`UrdfOptions::ee`]; default: `ee_link` if the URDF has it, else the single leaf of the link
//! tree, else an error listing the leaves). Everything off that chain (a fixed base frame, tool
//! and sensor frames, fingers, links beyond the end effector) is merged into the body it hangs
//! from, as in Pinocchio's reduced models (`buildReducedModel`): an off-chain moving joint is
//! held at [`UrdfOptions::hold`]'s position, default 0 clamped into its limits. All links stay
//! available as frames by name.
//!
//! Placements follow URDF: `P = Trans(xyz) · Rz(yaw) Ry(pitch) Rx(roll)`. Merged inertias are
//! `Xᵀ I X`. A link's inertia must be physical: mass ≥ 0, and for m > 0 a symmetric
//! positive-definite rotational inertia (a massless link must have zero inertia). A continuous
//! joint, or a revolute or prismatic joint whose `<limit>` gives no range (lower = upper = 0, as
//! urdfdom reads a missing range), has limits ±∞. Floating and planar joints are refused naming
//! the joint; a link that is the child of two joints (a closed loop) names the link and joints.
//!
//! **Stiffness extension.** URDF has no joint spring. babble reads an optional child of `<joint>`:
//! `<babble_stiffness value="k" rest="q0"/>` (k in N m/rad or N/m, q0 in rad or m, default 0):
//! the joint feels `τ = −k (q − q₀)`. Other URDF tools (urdfdom, Pinocchio) ignore the element.
//! `<dynamics damping="d" friction="c"/>` gives viscous damping `−d q̇` and Coulomb friction of
//! magnitude at most `c` (thesis §2.3.1). An `effort` of 0 (or none) means no torque limit.
//!
//! ```
//! use babble_sim::{ArmModel, urdf::UrdfOptions};
//! let urdf = r#"<robot name="r"><link name="base"/>
//!   <link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
//!   <link name="tool"/><link name="finger"/>
//!   <joint name="j1" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>
//!   <joint name="tool_joint" type="fixed"><parent link="a"/><child link="tool"/></joint>
//!   <joint name="finger_joint" type="prismatic"><parent link="a"/><child link="finger"/>
//!     <limit lower="0" upper="0.04" effort="1" velocity="1"/></joint></robot>"#;
//! let arm = ArmModel::from_urdf_str_with(urdf, &UrdfOptions::ee("tool")).unwrap();
//! assert_eq!(arm.dof(), 1); // the finger is held and merged
//! assert_eq!(arm.ee_frame().name, "tool");
//! ```

use std::collections::{BTreeMap, HashMap};

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

use crate::error::{Result, SimError};
use crate::model::{ArmModel, Frame, Joint, JointKind, JointPassive};
use crate::spatial::{Inertia, Transform};

/// Name of the end-effector link looked up first.
pub(crate) const EE_LINK: &str = "ee_link";

/// How a URDF becomes a serial arm: the end-effector link and the positions of held joints.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UrdfOptions {
    /// End-effector link. `None`: `ee_link` if present, else the single leaf of the link tree.
    pub ee: Option<String>,
    /// Positions (rad or m) of joints off the chain, by joint name; a joint not named here is
    /// held at 0 clamped into its limits.
    pub hold: BTreeMap<String, f64>,
}

impl UrdfOptions {
    /// The chain to the end-effector link `link`.
    pub fn ee(link: &str) -> Self {
        Self { ee: Some(link.to_owned()), ..Self::default() }
    }

    /// The chain to `ee` if given, else the default end effector.
    pub fn with_ee(ee: Option<&str>) -> Self {
        Self { ee: ee.map(str::to_owned), ..Self::default() }
    }
}

impl ArmModel {
    /// Loads a serial arm from a URDF file (default [`UrdfOptions`]).
    pub fn from_urdf_file(path: impl AsRef<std::path::Path>) -> Result<Self> {
        Self::from_urdf_file_with(path, &UrdfOptions::default())
    }

    /// Loads a serial arm from URDF text (default [`UrdfOptions`]).
    pub fn from_urdf_str(text: &str) -> Result<Self> {
        Self::from_urdf_str_with(text, &UrdfOptions::default())
    }

    /// Loads the arm a URDF file describes, choosing the chain by `options`.
    pub fn from_urdf_file_with(path: impl AsRef<std::path::Path>, options: &UrdfOptions) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| SimError::Io { path: path.display().to_string(), message: e.to_string() })?;
        Self::from_urdf_str_with(&text, options)
    }

    /// Loads the arm URDF text describes, choosing the chain by `options`.
    pub fn from_urdf_str_with(text: &str, options: &UrdfOptions) -> Result<Self> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| SimError::Urdf(e.to_string()))?;
        let stiffness = read_stiffness(text)?;
        build_model(&robot, &stiffness, options)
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

/// The link tree of a URDF: each link's parent joint and child joints, and its root.
struct Tree<'a> {
    root: &'a str,
    parent: HashMap<&'a str, &'a urdf_rs::Joint>,
    children: HashMap<&'a str, Vec<&'a urdf_rs::Joint>>,
}

impl<'a> Tree<'a> {
    /// Builds the tree, refusing duplicate or undefined links, floating joints, closed loops
    /// and a second root.
    fn new(robot: &'a urdf_rs::Robot) -> Result<Self> {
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
        let mut parent: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        for j in &robot.joints {
            if matches!(j.joint_type, urdf_rs::JointType::Floating) {
                return Err(SimError::FloatingBase { joint: j.name.clone(), link: j.child.link.clone() });
            }
            for l in [&j.parent.link, &j.child.link] {
                if !seen.contains_key(l.as_str()) {
                    return Err(SimError::NotSerialChain {
                        link: l.clone(),
                        problem: format!("is named by joint `{}` but not defined", j.name),
                    });
                }
            }
            if let Some(p) = parent.insert(j.child.link.as_str(), j) {
                return Err(SimError::ClosedLoop {
                    link: j.child.link.clone(),
                    joints: format!("`{}` and `{}`", p.name, j.name),
                });
            }
            children.entry(j.parent.link.as_str()).or_default().push(j);
        }
        let roots: Vec<&str> =
            robot.links.iter().map(|l| l.name.as_str()).filter(|l| !parent.contains_key(l)).collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] if robot.joints.is_empty() => {
                return Err(SimError::NotSerialChain {
                    link: robot.name.clone(),
                    problem: "has no links".into(),
                });
            }
            [] => {
                let j = &robot.joints[0];
                return Err(SimError::ClosedLoop {
                    link: j.child.link.clone(),
                    joints: format!("`{}` (every link has a parent joint, so there is no root)", j.name),
                });
            }
            many => {
                return Err(SimError::NotSerialChain {
                    link: many[1].to_owned(),
                    problem: format!("is a second root besides `{}`", many[0]),
                });
            }
        };
        let tree = Tree { root, parent, children };
        tree.check_reachable(robot)?;
        Ok(tree)
    }

    /// Refuses links that the root does not reach (they can only form a loop among themselves).
    fn check_reachable(&self, robot: &urdf_rs::Robot) -> Result<()> {
        let mut reached = std::collections::HashSet::from([self.root]);
        let mut stack = vec![self.root];
        while let Some(l) = stack.pop() {
            for j in self.children.get(l).into_iter().flatten() {
                if reached.insert(j.child.link.as_str()) {
                    stack.push(j.child.link.as_str());
                }
            }
        }
        match robot.links.iter().find(|l| !reached.contains(l.name.as_str())) {
            None => Ok(()),
            Some(l) => Err(SimError::ClosedLoop {
                link: l.name.clone(),
                joints: format!(
                    "`{}` (the joints form a cycle the root does not reach)",
                    self.parent[l.name.as_str()].name
                ),
            }),
        }
    }

    /// Links without child joints, in file order.
    fn leaves(&self, robot: &'a urdf_rs::Robot) -> Vec<&'a str> {
        robot.links.iter().map(|l| l.name.as_str()).filter(|l| !self.children.contains_key(l)).collect()
    }

    /// The end-effector link `options` names, or the default one.
    fn end_effector(&self, robot: &'a urdf_rs::Robot, options: &UrdfOptions) -> Result<&'a str> {
        let leaves = self.leaves(robot);
        let list = || leaves.iter().map(|l| format!("`{l}`")).collect::<Vec<_>>().join(", ");
        let find = |name: &str| robot.links.iter().find(|l| l.name == name).map(|l| l.name.as_str());
        match &options.ee {
            Some(name) => find(name).ok_or_else(|| SimError::EndEffector {
                link: format!("`{name}`"),
                problem: format!("is not a link of this URDF (its leaves: {})", list()),
            }),
            None => match (find(EE_LINK), leaves.as_slice()) {
                (Some(ee), _) => Ok(ee),
                (None, [one]) => Ok(*one),
                (None, _) => Err(SimError::EndEffector {
                    link: "(default)".into(),
                    problem: format!(
                        "the link tree has {} leaves ({}) and no `{EE_LINK}`: name the end-effector link (--ee LINK)",
                        leaves.len(),
                        list()
                    ),
                }),
            },
        }
    }

    /// The joints from the root to `ee`, base first.
    fn chain_to(&self, ee: &str) -> Vec<&'a urdf_rs::Joint> {
        let mut chain = Vec::new();
        let mut link = ee;
        while let Some(j) = self.parent.get(link) {
            chain.push(*j);
            link = j.parent.link.as_str();
        }
        chain.reverse();
        chain
    }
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

/// Kind and limits (lower, upper) of a moving joint, or `None` for a fixed joint. A revolute or
/// prismatic joint with lower = upper = 0 (no range given) has limits ±∞.
fn joint_kind(j: &urdf_rs::Joint) -> Result<Option<(JointKind, f64, f64)>> {
    use urdf_rs::JointType as T;
    let limits = |kind| {
        let (lo, hi) = (j.limit.lower, j.limit.upper);
        if lo == 0.0 && hi == 0.0 {
            return Ok(Some((kind, f64::NEG_INFINITY, f64::INFINITY)));
        }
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

/// Pose (rotation, origin) of a joint's child link in its parent link for joint position `q`.
fn joint_pose(j: &urdf_rs::Joint, q: f64) -> Result<(Matrix3<f64>, Vector3<f64>)> {
    check_pose(&j.origin, |problem| SimError::BadJoint { joint: j.name.clone(), problem })?;
    let (rot, pos) = pose(&j.origin);
    let Some((kind, _, _)) = joint_kind(j)? else { return Ok((rot, pos)) };
    let axis = joint_axis(j)?;
    Ok(match kind {
        JointKind::Revolute => (rot * Rotation3::from_axis_angle(&axis, q).matrix(), pos),
        JointKind::Prismatic => (rot, pos + rot * (axis.into_inner() * q)),
    })
}

/// Position at which an off-chain joint is held: `options.hold`, else 0 clamped into its limits.
fn held_position(j: &urdf_rs::Joint, options: &UrdfOptions) -> Result<f64> {
    let Some((_, lo, hi)) = joint_kind(j)? else { return Ok(0.0) };
    match options.hold.get(&j.name) {
        Some(&q) if q.is_finite() && (lo..=hi).contains(&q) => Ok(q),
        Some(&q) => Err(SimError::BadJoint {
            joint: j.name.clone(),
            problem: format!("held position {q} is outside its limits [{lo}, {hi}]"),
        }),
        None => Ok(0.0_f64.clamp(lo, hi)),
    }
}

/// The bodies, joints and frames of the arm being built.
struct Builder<'a> {
    tree: &'a Tree<'a>,
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    options: &'a UrdfOptions,
    on_chain: std::collections::HashSet<&'a str>,
    inertias: Vec<Inertia>,
    frames: Vec<Frame>,
}

impl Builder<'_> {
    /// Adds link `name` at pose (rot, pos) of the current body (the root while `inertias` is
    /// empty) and, recursively, every off-chain subtree hanging from it.
    fn attach(&mut self, name: &str, rot: Matrix3<f64>, pos: Vector3<f64>) -> Result<()> {
        let link = self.links[name];
        let inertia = link_inertia(link)?;
        if let Some(body) = self.inertias.last_mut() {
            *body = body.add(&inertia.to_parent(&Transform::from_pose(&rot, &pos)));
        }
        self.frames.push(Frame { name: name.to_owned(), body: self.inertias.len().checked_sub(1), rot, pos });
        let off: Vec<&urdf_rs::Joint> = self
            .tree
            .children
            .get(name)
            .into_iter()
            .flatten()
            .filter(|j| !self.on_chain.contains(j.name.as_str()))
            .copied()
            .collect();
        for j in off {
            let (r, p) = joint_pose(j, held_position(j, self.options)?)?;
            self.attach(&j.child.link, rot * r, pos + rot * p)?;
        }
        Ok(())
    }
}

/// Walks the chain to the end effector, merging fixed and off-chain links into the moving body
/// before them.
fn build_model(
    robot: &urdf_rs::Robot,
    stiffness: &HashMap<String, (f64, f64)>,
    options: &UrdfOptions,
) -> Result<ArmModel> {
    let tree = Tree::new(robot)?;
    let ee = tree.end_effector(robot, options)?;
    let chain = tree.chain_to(ee);
    for name in options.hold.keys() {
        if chain.iter().any(|j| &j.name == name) {
            return Err(SimError::BadJoint {
                joint: name.clone(),
                problem: format!("is on the chain to `{ee}` and cannot be held"),
            });
        }
        if !robot.joints.iter().any(|j| &j.name == name) {
            return Err(SimError::BadJoint {
                joint: name.clone(),
                problem: "is not a joint of this URDF".into(),
            });
        }
    }
    let mut b = Builder {
        tree: &tree,
        links: robot.links.iter().map(|l| (l.name.as_str(), l)).collect(),
        options,
        on_chain: chain.iter().map(|j| j.name.as_str()).collect(),
        inertias: Vec::new(),
        frames: Vec::new(),
    };
    b.attach(tree.root, Matrix3::identity(), Vector3::zeros())?;
    let mut joints = Vec::new();
    // Pose of the current link in the current body (or the root when no joint moved yet).
    let (mut acc_rot, mut acc_pos) = (Matrix3::identity(), Vector3::zeros());
    for j in &chain {
        let (o_rot, o_pos) = joint_pose(j, 0.0)?;
        let (rot, pos) = (acc_rot * o_rot, acc_pos + acc_rot * o_pos);
        match joint_kind(j)? {
            None => {
                b.attach(&j.child.link, rot, pos)?;
                (acc_rot, acc_pos) = (rot, pos);
            }
            Some((kind, lower, upper)) => {
                let effort = if j.limit.effort > 0.0 { j.limit.effort } else { f64::INFINITY };
                joints.push(Joint {
                    name: j.name.clone(),
                    link: j.child.link.clone(),
                    kind,
                    placement_rot: rot,
                    placement_pos: pos,
                    axis: joint_axis(j)?,
                    lower,
                    upper,
                    effort,
                    velocity: if j.limit.velocity > 0.0 { j.limit.velocity } else { f64::INFINITY },
                    passive: joint_passive(j, stiffness),
                });
                b.inertias.push(Inertia::zero());
                b.attach(&j.child.link, Matrix3::identity(), Vector3::zeros())?;
                (acc_rot, acc_pos) = (Matrix3::identity(), Vector3::zeros());
            }
        }
    }
    if joints.is_empty() {
        return Err(SimError::NotSerialChain {
            link: ee.to_owned(),
            problem: format!("is reached from the root `{}` without any moving joint", tree.root),
        });
    }
    let ee_frame = b.frames.iter().position(|f| f.name == ee).expect("the end effector is a frame");
    let model = ArmModel::new(robot.name.clone(), joints, b.inertias, b.frames, ee_frame);
    model.check_passive()?;
    Ok(model)
}
