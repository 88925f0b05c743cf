//! Small dense linear algebra on preallocated buffers: in-place Cholesky `A = L Lᵀ` and the
//! two triangular solves, so that the inner simulation step allocates nothing.

use nalgebra::DMatrix;

use crate::error::{Result, SimError};

/// Overwrites the lower triangle of the symmetric `a` (n×n) with its Cholesky factor L.
pub(crate) fn cholesky_in_place(a: &mut DMatrix<f64>, what: &'static str) -> Result<()> {
    let n = a.nrows();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err(SimError::NotPositiveDefinite { what, pivot: j, value: d });
        }
        let l = d.sqrt();
        a[(j, j)] = l;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / l;
        }
    }
    Ok(())
}

/// Solves `L Lᵀ x = b` in place (`b` becomes x), with L from [`cholesky_in_place`].
pub(crate) fn cholesky_solve(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solve_inverts_a_spd_matrix() {
        let a = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, -0.2, 0.5, -0.2, 2.0]);
        let mut l = a.clone();
        cholesky_in_place(&mut l, "test").unwrap();
        let mut x = vec![1.0, -2.0, 0.5];
        cholesky_solve(&l, &mut x);
        let r = &a * nalgebra::DVector::from_vec(x) - nalgebra::DVector::from_vec(vec![1.0, -2.0, 0.5]);
        assert!(r.norm() < 1e-14);
    }

    #[test]
    fn cholesky_rejects_an_indefinite_matrix() {
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(matches!(
            cholesky_in_place(&mut a, "test"),
            Err(SimError::NotPositiveDefinite { pivot: 1, .. })
        ));
    }
}
