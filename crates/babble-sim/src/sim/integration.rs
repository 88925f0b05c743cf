//! Stage 3 of a step: semi-implicit Euler with the solved impulses and the projection back
//! onto the loop closure (the module docs of [`super`]).

use super::*;

impl Simulator {
    /// x⁺ = x + h v⁺ (semi-implicit Euler); the mechanism follows its drive if prescribed.
    pub(super) fn integrate(&mut self, h: f64) {
        let n = self.model.dof();
        let (lam, lam_c) = (std::mem::take(&mut self.scratch.lam), self.scratch.lam_c);
        self.velocity_into(&lam, &lam_c);
        self.scratch.lam = lam;
        let v_plus = &self.scratch.v_plus;
        for i in 0..n {
            self.v[i] = v_plus[i];
            self.q[i] += h * v_plus[i];
        }
        match (&self.drive, self.mechanism.is_some()) {
            (Some(d), true) => {
                let (s, sd) = d.eval(self.time + h);
                self.s = s;
                self.sd = sd;
            }
            (None, true) => {
                self.sd = v_plus[n];
                self.s += h * self.sd;
            }
            _ => {}
        }
        self.handle_force = self.scratch.lam_c / h;
    }

    /// Projects (q, s) back onto p_ee(q) = h(s) (module docs).
    pub(super) fn project_loop_closure(&mut self) {
        let Some(m) = self.mechanism else { return };
        let n = self.model.dof();
        let free = self.n_coords() > n;
        for _ in 0..8 {
            fk_unchecked(&self.model, &mut self.data, &self.q);
            let phi = ee_position(&self.model, &self.data) - m.handle(self.s);
            if phi.amax() < self.params.projection_tolerance {
                break;
            }
            let mu = self.scratch.acc_inv * phi;
            let gc = &self.scratch.gc;
            let dx = DVector::from_fn(gc.nrows(), |i, _| {
                gc[(i, 0)] * mu[0] + gc[(i, 1)] * mu[1] + gc[(i, 2)] * mu[2]
            });
            if dx.amax() < self.params.projection_tolerance {
                // What is left of φ lies where the free coordinates cannot move the hand
                // (locked joints: normal to the plane of motion).
                break;
            }
            for i in 0..n {
                self.q[i] -= dx[i];
            }
            if free {
                self.s -= dx[n];
            }
        }
    }
}
