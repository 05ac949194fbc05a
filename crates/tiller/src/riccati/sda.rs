//! The structure-preserving doubling algorithm for the DARE X = AᵀX(I + GX)⁻¹A + H
//! (E. K.-W. Chu, H.-Y. Fan, W.-W. Lin, C.-S. Wang, "Structure-preserving algorithms for
//! periodic discrete-time algebraic Riccati equations", Int. J. Control 77(8), 2004):
//!
//! A₊ = A (I + GH)⁻¹ A,  G₊ = G + A (I + GH)⁻¹ G Aᵀ,  H₊ = H + Aᵀ H (I + GH)⁻¹ A.
//!
//! H_k converges quadratically to the stabilising X when the symplectic pencil has no
//! eigenvalues on the unit circle; each step costs one LU factorisation and five matrix
//! products, and A is never inverted. All buffers are allocated once: for the small
//! systems of control practice the iteration would otherwise spend most of its time in
//! the allocator.

use super::Result;
use crate::error::RiccatiError;
use crate::linalg::{LuInPlace, gemm as matmul, norm1};
use faer::{Accum, Mat, MatMut};

/// Iteration cap: 2^60 squarings reach |λ|^(2^60) ≈ 0 for any |λ| < 1 − 1e-16.
const MAX_ITER: usize = 60;

/// In place (M + Mᵀ)/2.
fn symmetrize(mut m: MatMut<f64>) {
    for j in 0..m.ncols() {
        for i in 0..j {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

/// Returns X and the number of doubling steps.
pub(super) fn sda_dare(a: &Mat<f64>, g: &Mat<f64>, h: &Mat<f64>) -> Result<(Mat<f64>, usize)> {
    let n = a.nrows();
    let (mut ak, mut gk, mut hk) = (a.clone(), g.clone(), h.clone());
    let mut w = Mat::<f64>::zeros(n, n);
    let mut y = Mat::<f64>::zeros(n, 2 * n);
    let mut a_next = Mat::<f64>::zeros(n, n);
    let mut t = Mat::<f64>::zeros(n, n);
    let mut dh = Mat::<f64>::zeros(n, n);
    let mut lu = LuInPlace::new(n, 2 * n);
    for it in 1..=MAX_ITER {
        // W = I + G_k H_k, factored in place.
        matmul(w.as_mut(), Accum::Replace, gk.as_ref(), hk.as_ref());
        for i in 0..n {
            w[(i, i)] += 1.0;
        }
        let smallest_pivot = lu.factor(w.as_mut());
        // A NaN pivot fails this test too.
        if smallest_pivot.is_nan() || smallest_pivot <= f64::EPSILON {
            return Err(RiccatiError::NoConvergence(format!(
                "the doubling iteration broke down at step {it} (I + G H singular)"
            )));
        }
        // Y = W⁻¹ [A_k G_k].
        y.as_mut().submatrix_mut(0, 0, n, n).copy_from(&ak);
        y.as_mut().submatrix_mut(0, n, n, n).copy_from(&gk);
        lu.solve(w.as_ref(), y.as_mut());
        let (y1, y2) = y.as_ref().split_at_col(n);
        // A₊ = A Y₁; G₊ = G + A Y₂ Aᵀ; H₊ = H + Aᵀ (H Y₁).
        matmul(a_next.as_mut(), Accum::Replace, ak.as_ref(), y1);
        matmul(t.as_mut(), Accum::Replace, ak.as_ref(), y2);
        matmul(gk.as_mut(), Accum::Add, t.as_ref(), ak.transpose());
        symmetrize(gk.as_mut());
        matmul(t.as_mut(), Accum::Replace, hk.as_ref(), y1);
        matmul(dh.as_mut(), Accum::Replace, ak.transpose(), t.as_ref());
        symmetrize(dh.as_mut());
        hk += &dh;
        std::mem::swap(&mut ak, &mut a_next);
        let (d, hn) = (norm1(dh.as_ref()), norm1(hk.as_ref()));
        if !(d.is_finite() && hn.is_finite()) {
            return Err(RiccatiError::NoConvergence(format!(
                "the doubling iteration diverged at step {it}"
            )));
        }
        if d <= 4.0 * f64::EPSILON * hn || hn == 0.0 {
            return Ok((hk, it));
        }
    }
    Err(RiccatiError::NoConvergence(format!(
        "the doubling iteration did not converge in {MAX_ITER} steps (eigenvalues on or very near the unit circle)"
    )))
}
