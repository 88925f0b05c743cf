//! Stage 1 of a step: the dynamics at the current state, M(q), b(q, v), the actuator and
//! passive torques and the generalized force, then the damped mass matrix M̃ = M + h D, its
//! inverse and the free velocity (the module docs of [`super`]).

use super::*;

impl Simulator {
    /// M(q), b(q, v), actuator torques and the generalized force, at the current state.
    pub(super) fn assemble_dynamics(&mut self) {
        let (model, data) = (&self.model, &mut self.data);
        fk_unchecked(model, data, &self.q);
        crba_pass(model, data);
        rnea_pass(model, data, &self.v, None);
        ee_jacobian(model, data);
        let n = model.dof();
        let f_ee = self.disturbance.ee_force();
        for i in 0..n {
            let j = &model.joints()[i];
            self.tau[i] =
                actuator_torque(&self.control, &self.gains, i, self.q[i], self.v[i], self.limits[i]);
            let mut ext = self.disturbance.joint_torque.get(i).copied().unwrap_or(0.0);
            if self.passive_torque.is_some() {
                ext += self.passive_tau[i];
            }
            let ext = ext + (0..3).map(|r| data.jac[(r, i)] * f_ee[r]).sum::<f64>();
            let spring = j.passive.stiffness * (self.q[i] - j.passive.rest);
            self.scratch.force[i] = self.tau[i] + ext - data.tau[i] - spring - j.passive.damping * self.v[i];
        }
        if let (Some(m), true) = (self.mechanism, self.n_coords() > n) {
            self.scratch.force[n] = m.torque + self.disturbance.mechanism_torque - m.damping * self.sd;
        }
    }

    /// M̃ = M + h D, its inverse, and v_free = v + h M̃⁻¹ (f − D v).
    pub(super) fn factor_and_free_velocity(&mut self) -> Result<()> {
        let h = self.params.dt;
        let n = self.model.dof();
        let nc = self.n_coords();
        let sc = &mut self.scratch;
        sc.mt.fill(0.0);
        sc.mt.view_mut((0, 0), (n, n)).copy_from(&self.data.mass);
        for (i, j) in self.model.joints().iter().enumerate() {
            sc.mt[(i, i)] += h * j.passive.damping;
        }
        // Locked joints: unit rows and columns and no force, so that v_free and every
        // column of M̃⁻¹ are 0 there and no other coordinate is coupled to them.
        for l in (0..n).filter(|&l| self.locked[l]) {
            sc.mt.row_mut(l).fill(0.0);
            sc.mt.column_mut(l).fill(0.0);
            sc.mt[(l, l)] = 1.0;
            sc.force[l] = 0.0;
        }
        if let (Some(m), true) = (self.mechanism, nc > n) {
            sc.mt[(n, n)] = m.inertia + h * m.damping;
        }
        cholesky_in_place(&mut sc.mt, "damped mass matrix")?;
        for c in 0..nc {
            sc.unit.fill(0.0);
            sc.unit[c] = 1.0;
            // A locked joint's column of M̃⁻¹ is its unit vector (what the solve gives exactly).
            if c >= n || !self.locked[c] {
                cholesky_solve(&sc.mt, sc.unit.as_mut_slice());
            }
            sc.minv.set_column(c, &sc.unit);
        }
        for c in 0..nc {
            let vc = if c < n { if self.locked[c] { 0.0 } else { self.v[c] } } else { self.sd };
            let dv: f64 = (0..nc).map(|k| sc.minv[(c, k)] * sc.force[k]).sum();
            sc.v_free[c] = vc + h * dv;
        }
        Ok(())
    }
}
