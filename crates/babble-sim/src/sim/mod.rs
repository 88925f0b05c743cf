//! The time-stepping simulator: the flexible-joint arm (stiffness, damping, Coulomb friction,
//! joint limits; thesis §2.3.1) driven by PD/torque/passive control (eq. 2.7), optionally closed
//! by a ball constraint to a crank, door or drawer (§2.3.3, §2.4.2.1).
//!
//! **Integrator (velocity-level time stepping, step h ≈ 1 ms).** Coordinates x = (q, s) with s the
//! mechanism coordinate when it moves freely. Per step, with the mass matrix M̃ = diag(M(q), I_m)
//! and damping D = diag(d):
//!
//! `(M̃ + h D) v⁺ = M̃ v + h (τ_act + τ_ext − b(q, v) − K (q − q₀)) + Jᵀ λ`,  `x⁺ = x + h v⁺`
//!
//! (semi-implicit Euler with implicit damping). The impulses λ solve, together, a boxed LCP:
//! * ball constraint `p_ee(q) = h(s)`: rows `J_c = [J_ee, −dh/ds]`, `J_c v⁺ = 0` (λ free);
//! * Coulomb friction on every coordinate with c > 0: row e_i, `v⁺_i = 0` unless |λ_i| = h c_i
//!   (MuJoCo-style frictionloss: a joint sticks exactly while its load stays below c, slips
//!   against a constant c otherwise, and cannot chatter at rest);
//! * joint/travel limits near contact: `v⁺_i ≥ (q_min − q_i)/h`, λ ≥ 0 (and the mirror for q_max),
//!   so a limit is never crossed by a step and stops the joint inelastically.
//!
//! The LCP is solved by projected Gauss–Seidel on `A = J (M̃ + hD)⁻¹ Jᵀ`, warm-started from the
//! previous step, with the three ball rows solved exactly as one block after every sweep, so
//! `J_c v⁺ = 0` holds to round-off. Drift stabilisation: after the position update the constraint
//! is projected back, `x ← x − (M̃+hD)⁻¹ J_cᵀ (J_c (M̃+hD)⁻¹ J_cᵀ)⁻¹ φ`, `φ = p_ee(q) − h(s)`,
//! iterated until |φ| < 1e-12 m. With a prescribed mechanism trajectory the mechanism is not
//! simulated: `J_ee v⁺ = (dh/ds) ṡ(t+h)` and s follows the trajectory (the arm may be passive).
//!
//! **Locked joints** ([`Simulator::lock_joints`]) are taken out of the step rather than held by
//! stiff rows: their rows and columns of M̃ become the identity with no force, so v_free and
//! every column of M̃⁻¹ vanish there, their entries of J_c are 0 and they get no friction or
//! limit rows (the step of the remaining coordinates is then exactly the step of the reduced
//! arm). The ball block's Delassus matrix may then be singular (a planar arm cannot move the
//! hand off its plane): it is inverted on its range only (Moore–Penrose), and the projection
//! stops when the correction it can make is below tolerance.

mod assembly;
mod integration;
mod solver;

use std::sync::Arc;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::control::{Control, Disturbance, PdGains, actuator_torque};
use crate::drive::Trajectory;
use crate::dynamics::{crba_pass, potential_energy, rnea_pass};
use crate::error::{Result, SimError, check_len};
use crate::hooks::PassiveTorque;
use crate::kinematics::{ArmData, ee_jacobian, ee_position, fk_unchecked};
use crate::linalg::{cholesky_in_place, cholesky_solve};
use crate::mechanisms::Mechanism;
use crate::model::ArmModel;

/// Numerical parameters of the stepper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimParams {
    /// Inner time step h (s). Default 0.001 (the "about 1 ms"; OpenHRP3's usual step).
    pub dt: f64,
    /// Maximum projected Gauss–Seidel sweeps per step. Default 100.
    pub solver_iterations: usize,
    /// PGS stops when no sweep changes a row velocity by more than this (m/s or rad/s).
    /// Default 1e-10.
    pub solver_tolerance: f64,
    /// Loop-closure projection target |φ| (m). Default 1e-12.
    pub projection_tolerance: f64,
    /// Limit rows are added when a coordinate is within this distance (rad or m) of a limit,
    /// plus the distance it could travel in one step. Default 0.02.
    pub limit_margin: f64,
}

impl Default for SimParams {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            solver_iterations: 100,
            solver_tolerance: 1e-10,
            projection_tolerance: 1e-12,
            limit_margin: 0.02,
        }
    }
}

impl SimParams {
    /// Checks that the step and tolerances are positive.
    pub fn check(&self) -> Result<()> {
        let fields = [
            ("sim.dt", self.dt),
            ("sim.solver_tolerance", self.solver_tolerance),
            ("sim.projection_tolerance", self.projection_tolerance),
            ("sim.limit_margin", self.limit_margin),
        ];
        for (field, value) in fields {
            if !(value > 0.0 && value.is_finite()) {
                return Err(SimError::Param { field: field.into(), value, reason: "must be > 0".into() });
            }
        }
        if self.solver_iterations == 0 {
            return Err(SimError::Param {
                field: "sim.solver_iterations".into(),
                value: 0.0,
                reason: "must be >= 1".into(),
            });
        }
        Ok(())
    }
}

/// True (noise-free) sensor readings at the current time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sensors {
    /// Time (s).
    pub time: f64,
    /// Joint angles (rad).
    pub q: Vec<f64>,
    /// Joint velocities (rad/s).
    pub qd: Vec<f64>,
    /// Actuator torques applied during the last step (N m).
    pub tau: Vec<f64>,
    /// End-effector position, root frame (m).
    pub ee: [f64; 3],
    /// Mechanism coordinate: unwrapped crank angle / door angle (rad) or drawer displacement (m).
    pub mechanism: Option<f64>,
    /// Its rate.
    pub mechanism_velocity: Option<f64>,
    /// Force the mechanism exerts on the hand during the last step (N, root frame).
    pub handle_force: [f64; 3],
}

/// What a constraint row is, so its impulse can be warm-started next step.
#[derive(Debug, Clone, Copy, PartialEq)]
enum RowKind {
    Friction(usize),
    Lower(usize),
    Upper(usize),
}

#[derive(Debug, Clone, Copy)]
struct Row {
    kind: RowKind,
    coord: usize,
    sign: f64,
    lo: f64,
    hi: f64,
    target: f64,
}

/// Preallocated buffers of one step.
#[derive(Debug, Clone)]
struct Scratch {
    mt: DMatrix<f64>,
    minv: DMatrix<f64>,
    force: DVector<f64>,
    v_free: DVector<f64>,
    unit: DVector<f64>,
    rows: Vec<Row>,
    /// Ball rows J_c (3 × N).
    jc: DMatrix<f64>,
    /// M̃⁻¹ J_cᵀ (N × 3).
    gc: DMatrix<f64>,
    /// J_c M̃⁻¹ J_cᵀ inverse.
    acc_inv: Matrix3<f64>,
    lam: Vec<f64>,
    w: Vec<f64>,
    /// PGS: the rows' Delassus matrix A (m × m, row-major) and the rows of G_c at their
    /// coordinates, `G_c[coord_i, ·]` (m × 3), rebuilt each step.
    a_rows: Vec<f64>,
    g_rows: Vec<f64>,
    /// v⁺ for the current impulses ([`Simulator::velocity_into`]).
    v_plus: DVector<f64>,
    lam_c: Vector3<f64>,
    warm_friction: Vec<f64>,
    warm_lower: Vec<f64>,
    warm_upper: Vec<f64>,
    warm_c: Vector3<f64>,
}

impl Scratch {
    fn new(nc: usize) -> Self {
        Self {
            mt: DMatrix::zeros(nc, nc),
            minv: DMatrix::zeros(nc, nc),
            force: DVector::zeros(nc),
            v_free: DVector::zeros(nc),
            unit: DVector::zeros(nc),
            rows: Vec::with_capacity(3 * nc),
            jc: DMatrix::zeros(3, nc),
            gc: DMatrix::zeros(nc, 3),
            acc_inv: Matrix3::zeros(),
            lam: Vec::with_capacity(3 * nc),
            w: Vec::with_capacity(3 * nc),
            a_rows: Vec::with_capacity(9 * nc * nc),
            g_rows: Vec::with_capacity(9 * nc),
            v_plus: DVector::zeros(nc),
            lam_c: Vector3::zeros(),
            warm_friction: vec![0.0; nc],
            warm_lower: vec![0.0; nc],
            warm_upper: vec![0.0; nc],
            warm_c: Vector3::zeros(),
        }
    }
}

/// The arm (and its mechanism) in time. See the module docs for the integrator.
#[derive(Debug, Clone)]
pub struct Simulator {
    model: ArmModel,
    data: ArmData,
    mechanism: Option<Mechanism>,
    drive: Option<Trajectory>,
    params: SimParams,
    gains: PdGains,
    limits: Vec<f64>,
    control: Control,
    disturbance: Disturbance,
    time: f64,
    steps: u64,
    sweeps: u64,
    /// Joints held fixed ([`Simulator::lock_joints`]).
    locked: Vec<bool>,
    q: Vec<f64>,
    v: Vec<f64>,
    s: f64,
    sd: f64,
    tau: Vec<f64>,
    handle_force: Vector3<f64>,
    /// The joint-space term added every step ([`Simulator::set_passive_torque`]), its scratch
    /// kinematics and its last torque.
    passive_torque: Option<Arc<dyn PassiveTorque>>,
    passive_data: ArmData,
    passive_tau: Vec<f64>,
    scratch: Scratch,
}

impl Simulator {
    /// A simulator at q = 0, at rest, passive, with the default PD gains.
    pub fn new(model: ArmModel, mechanism: Option<Mechanism>, params: SimParams) -> Result<Self> {
        params.check()?;
        model.check_passive()?;
        if let Some(m) = &mechanism {
            m.check()?;
        }
        let n = model.dof();
        let nc = n + usize::from(mechanism.is_some());
        let limits = model.joints().iter().map(|j| j.effort).collect();
        let data = ArmData::new(&model);
        let mut sim = Self {
            data,
            mechanism,
            drive: None,
            params,
            gains: PdGains::uniform(n, 1000.0, 50.0),
            limits,
            control: Control::Passive,
            disturbance: Disturbance::default(),
            time: 0.0,
            steps: 0,
            sweeps: 0,
            locked: vec![false; n],
            q: vec![0.0; n],
            v: vec![0.0; n],
            s: 0.0,
            sd: 0.0,
            tau: vec![0.0; n],
            handle_force: Vector3::zeros(),
            passive_torque: None,
            passive_data: ArmData::new(&model),
            passive_tau: vec![0.0; n],
            scratch: Scratch::new(nc),
            model,
        };
        sim.set_gains(PdGains::uniform(n, 1000.0, 50.0))?;
        Ok(sim)
    }

    /// Holds `joints` (0-based) fixed where they are from now on, for a set-up that moves only
    /// the others (thesis §2.5.2.1: joints 1, 3, 5, 7 "maintained constant"). A locked joint
    /// is removed from the step (module docs, "Locked joints"): its velocity is zero, nothing
    /// moves it, and it adds no friction or limit rows; its PD torque is still computed and
    /// reported but acts on nothing. Replaces any earlier set; errors on an index out of range.
    pub fn lock_joints(&mut self, joints: &[usize]) -> Result<()> {
        let n = self.model.dof();
        if let Some(&j) = joints.iter().find(|&&j| j >= n) {
            return Err(SimError::Param {
                field: "locked joint".into(),
                value: j as f64,
                reason: format!("the arm has joints 0..{n}"),
            });
        }
        self.locked = (0..n).map(|j| joints.contains(&j)).collect();
        for j in joints {
            self.v[*j] = 0.0;
        }
        self.reset_warm_start();
        Ok(())
    }

    /// Which joints are locked.
    pub fn locked_joints(&self) -> Vec<usize> {
        (0..self.locked.len()).filter(|&j| self.locked[j]).collect()
    }

    /// Inner steps taken and projected Gauss–Seidel sweeps run since the simulator was made
    /// (a measure of the LCP's cost: at most `solver_iterations` sweeps a step).
    pub fn solver_work(&self) -> (u64, u64) {
        (self.steps, self.sweeps)
    }

    /// The arm model.
    pub fn model(&self) -> &ArmModel {
        &self.model
    }

    /// The mechanism, if any.
    pub fn mechanism(&self) -> Option<&Mechanism> {
        self.mechanism.as_ref()
    }

    /// Stepper parameters.
    pub fn params(&self) -> &SimParams {
        &self.params
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Joint angles (rad).
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Joint velocities (rad/s).
    pub fn qd(&self) -> &[f64] {
        &self.v
    }

    /// Mechanism coordinate and rate.
    pub fn mechanism_state(&self) -> Option<(f64, f64)> {
        self.mechanism.map(|_| (self.s, self.sd))
    }

    /// Sets the arm state (and clears the friction warm start).
    pub fn set_state(&mut self, q: &[f64], qd: &[f64]) -> Result<()> {
        check_len("joint angles", self.model.dof(), q.len())?;
        check_len("joint velocities", self.model.dof(), qd.len())?;
        self.q.copy_from_slice(q);
        self.v.copy_from_slice(qd);
        for (v, _) in self.v.iter_mut().zip(&self.locked).filter(|(_, l)| **l) {
            *v = 0.0;
        }
        self.reset_warm_start();
        Ok(())
    }

    /// Sets the mechanism coordinate and rate (no effect without a mechanism).
    pub fn set_mechanism_state(&mut self, s: f64, sd: f64) {
        self.s = s;
        self.sd = sd;
    }

    /// Sets the simulated time (s), e.g. to restart a prescribed trajectory.
    pub fn set_time(&mut self, t: f64) {
        self.time = t;
    }

    /// Replaces the PD gains and torque limits.
    pub fn set_gains(&mut self, gains: PdGains) -> Result<()> {
        let n = self.model.dof();
        gains.check(n)?;
        self.limits = if gains.torque_limit.is_empty() {
            self.model.joints().iter().map(|j| j.effort).collect()
        } else {
            gains.torque_limit.clone()
        };
        self.gains = gains;
        Ok(())
    }

    /// Switches the controller (takes effect from the next step).
    pub fn set_control(&mut self, control: Control) -> Result<()> {
        control.check(self.model.dof())?;
        self.control = control;
        Ok(())
    }

    /// The active controller.
    pub fn control(&self) -> &Control {
        &self.control
    }

    /// Sets the external disturbances (held until changed).
    pub fn set_disturbance(&mut self, d: Disturbance) -> Result<()> {
        d.check(self.model.dof())?;
        self.disturbance = d;
        Ok(())
    }

    /// Drives the mechanism along a prescribed trajectory of absolute time (None = free).
    pub fn set_drive(&mut self, drive: Option<Trajectory>) -> Result<()> {
        if let Some(t) = &drive {
            t.check()?;
            let (s, sd) = t.eval(self.time);
            self.s = s;
            self.sd = sd;
        }
        self.drive = drive;
        let nc = self.n_coords();
        if self.scratch.mt.nrows() != nc {
            self.scratch = Scratch::new(nc);
        }
        Ok(())
    }

    fn reset_warm_start(&mut self) {
        let sc = &mut self.scratch;
        sc.warm_friction
            .iter_mut()
            .chain(sc.warm_lower.iter_mut())
            .chain(sc.warm_upper.iter_mut())
            .for_each(|x| *x = 0.0);
        sc.warm_c = Vector3::zeros();
    }

    /// Number of simulated coordinates (arm + a free mechanism).
    fn n_coords(&self) -> usize {
        self.model.dof() + usize::from(self.mechanism.is_some() && self.drive.is_none())
    }

    /// True readings now.
    pub fn sensors(&mut self) -> Sensors {
        fk_unchecked(&self.model, &mut self.data, &self.q);
        let ee = ee_position(&self.model, &self.data);
        Sensors {
            time: self.time,
            q: self.q.clone(),
            qd: self.v.clone(),
            tau: self.tau.clone(),
            ee: [ee.x, ee.y, ee.z],
            mechanism: self.mechanism.map(|_| self.s),
            mechanism_velocity: self.mechanism.map(|_| self.sd),
            handle_force: [self.handle_force.x, self.handle_force.y, self.handle_force.z],
        }
    }

    /// Loop-closure violation |p_ee(q) − h(s)| (m); 0 without a mechanism.
    pub fn constraint_violation(&mut self) -> f64 {
        let Some(m) = self.mechanism else { return 0.0 };
        fk_unchecked(&self.model, &mut self.data, &self.q);
        (ee_position(&self.model, &self.data) - m.handle(self.s)).norm()
    }

    /// Mechanical energy of the arm, ½ q̇ᵀ M q̇ + U(q) (J); springs and mechanism excluded.
    pub fn arm_energy(&mut self) -> f64 {
        fk_unchecked(&self.model, &mut self.data, &self.q);
        crba_pass(&self.model, &mut self.data);
        let v = DVector::from_column_slice(&self.v);
        0.5 * v.dot(&(&self.data.mass * &v)) + potential_energy(&self.model, &self.data)
    }

    /// Advances by whole steps covering `duration` (s), rounded to the nearest step.
    pub fn step_for(&mut self, duration: f64) -> Result<()> {
        let n = (duration / self.params.dt).round();
        if !(n >= 0.0 && n.is_finite()) {
            return Err(SimError::Param {
                field: "duration".into(),
                value: duration,
                reason: "must be finite and >= 0".into(),
            });
        }
        for _ in 0..n as u64 {
            self.step()?;
        }
        Ok(())
    }

    /// Adds `hook`'s torque at every inner step from now on (evaluated at the state the step
    /// starts from, applied as an external joint torque beside the disturbance's), or none.
    pub fn set_passive_torque(&mut self, hook: Option<Arc<dyn PassiveTorque>>) {
        self.passive_torque = hook;
        self.passive_tau.fill(0.0);
    }

    /// One inner step of length h.
    pub fn step(&mut self) -> Result<()> {
        let h = self.params.dt;
        if let Some(hook) = &self.passive_torque {
            hook.torque(&self.model, &mut self.passive_data, &self.q, &self.v, &mut self.passive_tau)?;
        }
        self.assemble_dynamics();
        self.factor_and_free_velocity()?;
        self.build_rows();
        self.build_ball_block()?;
        self.solve_impulses();
        self.integrate(h);
        self.project_loop_closure();
        self.steps += 1;
        self.time += h;
        self.check_finite()
    }

    fn check_finite(&self) -> Result<()> {
        let n = self.model.dof();
        let values = self.q.iter().chain(&self.v).copied().chain([self.s, self.sd]).enumerate();
        for (k, value) in values {
            if !value.is_finite() {
                let joint = if k < 2 * n { k % n } else { n };
                let name =
                    self.model.joints().get(joint).map_or_else(|| "mechanism".to_owned(), |j| j.name.clone());
                return Err(SimError::Diverged { time: self.time, joint, name, value });
            }
        }
        Ok(())
    }
}

impl Simulator {
    /// Puts the hand on the mechanism's handle at coordinate `s` by inverse kinematics from
    /// `q_guess`, at rest. Errors if no configuration within the joint limits reaches it.
    pub fn attach(&mut self, s: f64, q_guess: &[f64]) -> Result<()> {
        let Some(m) = self.mechanism else {
            return Err(SimError::Param {
                field: "mechanism".into(),
                value: s,
                reason: "attach needs a mechanism".into(),
            });
        };
        let q = crate::ik::solve_position(&self.model, &mut self.data, &m.handle(s), q_guess)?;
        self.set_state(&q, &vec![0.0; q.len()])?;
        self.set_mechanism_state(s, 0.0);
        Ok(())
    }
}
