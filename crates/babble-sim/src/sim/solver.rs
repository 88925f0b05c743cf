//! Stage 2 of a step: the contact rows (joint friction, near-limit rows, the hand's ball
//! joint on the mechanism) and the projected Gauss-Seidel solve of their impulses, warm-started
//! from the last step (the module docs of [`super`]).

use super::*;

impl Simulator {
    pub(super) fn coord(&self, c: usize) -> f64 {
        if c < self.model.dof() { self.q[c] } else { self.s }
    }

    /// Friction and near-limit rows.
    pub(super) fn build_rows(&mut self) {
        let h = self.params.dt;
        let n = self.model.dof();
        let nc = self.n_coords();
        let margin = self.params.limit_margin;
        self.scratch.rows.clear();
        for c in (0..nc).filter(|&c| c >= n || !self.locked[c]) {
            let (friction, lower, upper) = match self.model.joints().get(c) {
                Some(j) => (j.passive.friction, j.lower, j.upper),
                None => self
                    .mechanism
                    .map_or((0.0, f64::NEG_INFINITY, f64::INFINITY), |m| (m.friction, m.lower, m.upper)),
            };
            let (x, vf) = (self.coord(c), self.scratch.v_free[c]);
            let reach = margin + h * vf.abs();
            let rows = &mut self.scratch.rows;
            if x - lower < reach {
                rows.push(Row {
                    kind: RowKind::Lower(c),
                    coord: c,
                    sign: 1.0,
                    lo: 0.0,
                    hi: f64::INFINITY,
                    target: (lower - x) / h,
                });
            }
            if upper - x < reach {
                rows.push(Row {
                    kind: RowKind::Upper(c),
                    coord: c,
                    sign: -1.0,
                    lo: 0.0,
                    hi: f64::INFINITY,
                    target: (x - upper) / h,
                });
            }
            if friction > 0.0 {
                rows.push(Row {
                    kind: RowKind::Friction(c),
                    coord: c,
                    sign: 1.0,
                    lo: -h * friction,
                    hi: h * friction,
                    target: 0.0,
                });
            }
        }
        debug_assert!(n <= nc);
    }

    /// Ball rows J_c, G_c = M̃⁻¹ J_cᵀ and (J_c G_c)⁻¹ (only with a mechanism).
    pub(super) fn build_ball_block(&mut self) -> Result<()> {
        let Some(m) = self.mechanism else { return Ok(()) };
        let n = self.model.dof();
        let nc = self.n_coords();
        let sc = &mut self.scratch;
        for r in 0..3 {
            for c in 0..n {
                sc.jc[(r, c)] = if self.locked[c] { 0.0 } else { self.data.jac[(r, c)] };
            }
        }
        if nc > n {
            let t = m.tangent(self.s);
            for r in 0..3 {
                sc.jc[(r, n)] = -t[r];
            }
        }
        for i in 0..nc {
            for r in 0..3 {
                sc.gc[(i, r)] = (0..nc).map(|k| sc.minv[(i, k)] * sc.jc[(r, k)]).sum();
            }
        }
        let acc = Matrix3::from_fn(|r, c| (0..nc).map(|k| sc.jc[(r, k)] * sc.gc[(k, c)]).sum());
        if self.locked.contains(&true) {
            sc.acc_inv = pseudo_inverse(acc);
            return Ok(());
        }
        sc.acc_inv = acc.try_inverse().ok_or(SimError::NotPositiveDefinite {
            what: "loop-closure Delassus matrix (arm singular at the handle)",
            pivot: 0,
            value: acc.determinant(),
        })?;
        Ok(())
    }

    /// Target of the ball rows: J_c v⁺ = target.
    pub(super) fn ball_target(&self) -> Vector3<f64> {
        match (self.mechanism, &self.drive) {
            (Some(m), Some(d)) => m.tangent(self.s) * d.eval(self.time + self.params.dt).1,
            _ => Vector3::zeros(),
        }
    }

    /// A_rk for rows r, k (unit rows: entries of M̃⁻¹).
    pub(super) fn a_unit(&self, r: &Row, k: &Row) -> f64 {
        r.sign * k.sign * self.scratch.minv[(r.coord, k.coord)]
    }

    /// Projected Gauss–Seidel with an exact ball block (see module docs).
    pub(super) fn solve_impulses(&mut self) {
        let has_ball = self.mechanism.is_some();
        let m = self.scratch.rows.len();
        let target_c = self.ball_target();
        // Warm start.
        let mut lam = std::mem::take(&mut self.scratch.lam);
        let mut w = std::mem::take(&mut self.scratch.w);
        lam.clear();
        w.clear();
        for r in &self.scratch.rows {
            let warm = match r.kind {
                RowKind::Friction(c) => self.scratch.warm_friction[c],
                RowKind::Lower(c) => self.scratch.warm_lower[c],
                RowKind::Upper(c) => self.scratch.warm_upper[c],
            };
            lam.push(warm.clamp(r.lo, r.hi));
        }
        let mut lam_c = if has_ball { self.scratch.warm_c } else { Vector3::zeros() };
        // Row velocities w = J v⁺ − target for the current impulses.
        self.velocity_into(&lam, &lam_c);
        let v_plus = &self.scratch.v_plus;
        for r in &self.scratch.rows {
            w.push(r.sign * v_plus[r.coord] - r.target);
        }
        let mut w_c = if has_ball { self.ball_velocity(v_plus) - target_c } else { Vector3::zeros() };
        let tol = self.params.solver_tolerance;
        // A and the ball coupling as plain arrays (the same products as `a_unit` and `G_c`
        // lookups, so the same bits), read many times by the sweeps below.
        let (mut a, mut g) =
            (std::mem::take(&mut self.scratch.a_rows), std::mem::take(&mut self.scratch.g_rows));
        a.clear();
        g.clear();
        for rk in &self.scratch.rows {
            for ri in &self.scratch.rows {
                a.push(self.a_unit(rk, ri));
            }
            for r in 0..3 {
                g.push(if has_ball { self.scratch.gc[(rk.coord, r)] } else { 0.0 });
            }
        }
        let rows = &self.scratch.rows;
        for _ in 0..self.params.solver_iterations {
            self.sweeps += 1;
            let mut change: f64 = 0.0;
            for i in 0..m {
                let ri = rows[i];
                let aii = a[i * m + i];
                let new = (lam[i] - w[i] / aii).clamp(ri.lo, ri.hi);
                let delta = new - lam[i];
                if delta == 0.0 {
                    continue;
                }
                lam[i] = new;
                change = change.max((delta * aii).abs());
                // Column i (M̃⁻¹ is symmetric only up to rounding, so not row i).
                for (k, wk) in w.iter_mut().enumerate() {
                    *wk += a[k * m + i] * delta;
                }
                if has_ball {
                    for r in 0..3 {
                        // J_c M̃⁻¹ e_c = row c of G_c (M̃⁻¹ is symmetric).
                        w_c[r] += g[i * 3 + r] * ri.sign * delta;
                    }
                }
            }
            if has_ball {
                change = change.max(w_c.amax());
                let delta = -(self.scratch.acc_inv * w_c);
                lam_c += delta;
                // w_c becomes 0; unit rows see G_cᵀ δ.
                for ((wk, rk), gk) in w.iter_mut().zip(rows).zip(g.chunks_exact(3)) {
                    let gk: f64 = (0..3).map(|r| gk[r] * delta[r]).sum();
                    *wk += rk.sign * gk;
                }
                w_c = Vector3::zeros();
            }
            if change <= tol {
                break;
            }
        }
        self.scratch.a_rows = a;
        self.scratch.g_rows = g;
        self.store_warm_start(&lam, &lam_c);
        self.scratch.lam = lam;
        self.scratch.w = w;
        self.scratch.lam_c = lam_c;
    }

    pub(super) fn store_warm_start(&mut self, lam: &[f64], lam_c: &Vector3<f64>) {
        self.reset_warm_start();
        let sc = &mut self.scratch;
        for (r, l) in sc.rows.iter().zip(lam) {
            match r.kind {
                RowKind::Friction(c) => sc.warm_friction[c] = *l,
                RowKind::Lower(c) => sc.warm_lower[c] = *l,
                RowKind::Upper(c) => sc.warm_upper[c] = *l,
            }
        }
        sc.warm_c = *lam_c;
    }

    /// `scratch.v_plus` = v_free + M̃⁻¹ (Σ rows sign λ e_c) + G_c λ_c.
    pub(super) fn velocity_into(&mut self, lam: &[f64], lam_c: &Vector3<f64>) {
        let sc = &mut self.scratch;
        let nc = sc.v_free.len();
        sc.v_plus.copy_from(&sc.v_free);
        for (r, l) in sc.rows.iter().zip(lam) {
            let (coef, col) = (r.sign * l, r.coord);
            for i in 0..nc {
                sc.v_plus[i] += coef * sc.minv[(i, col)];
            }
        }
        if self.mechanism.is_some() {
            for i in 0..nc {
                sc.v_plus[i] +=
                    sc.gc[(i, 0)] * lam_c[0] + sc.gc[(i, 1)] * lam_c[1] + sc.gc[(i, 2)] * lam_c[2];
            }
        }
    }

    /// J_c v.
    pub(super) fn ball_velocity(&self, v: &DVector<f64>) -> Vector3<f64> {
        let jc = &self.scratch.jc;
        Vector3::from_fn(|r, _| (0..v.len()).map(|c| jc[(r, c)] * v[c]).sum())
    }
}

/// Moore–Penrose inverse of the symmetric positive semi-definite Delassus matrix: directions
/// whose eigenvalue is below 1e-9 of the largest (the hand cannot move that way, e.g. normal
/// to the plane when joints are locked) get no impulse.
fn pseudo_inverse(acc: Matrix3<f64>) -> Matrix3<f64> {
    let eig = acc.symmetric_eigen();
    let top = eig.eigenvalues.amax();
    let mut inv = Matrix3::zeros();
    for k in 0..3 {
        let l = eig.eigenvalues[k];
        if l > 1e-9 * top {
            let e = eig.eigenvectors.column(k);
            inv += e * e.transpose() / l;
        }
    }
    inv
}
