//! The structure-preserving doubling algorithm for the DARE X = AᵀX(I + GX)⁻¹A + H
//! (E. K.-W. Chu, H.-Y. Fan, W.-W. Lin, C.-S. Wang, "Structure-preserving algorithms for
//! periodic discrete-time algebraic Riccati equations", Int. J. Control 77(8), 2004):
//!
//! A₊ = A (I + GH)⁻¹ A,  G₊ = G + A (I + GH)⁻¹ G Aᵀ,  H₊ = H + Aᵀ H (I + GH)⁻¹ A.
//!
//! H_k converges quadratically to the stabilising X when the symplectic pencil has no
//! eigenvalues on the unit circle; each step costs one LU factorisation and five matrix
//! products, and A is never inverted.

use super::{sym, Result};
use crate::error::RiccatiError;
use crate::linalg::{self, norm1, Lu};
use faer::Mat;

/// Iteration cap: 2^60 squarings reach |λ|^(2^60) ≈ 0 for any |λ| < 1 − 1e-16.
const MAX_ITER: usize = 60;

/// Returns X and the number of doubling steps.
pub(super) fn sda_dare(a: &Mat<f64>, g: &Mat<f64>, h: &Mat<f64>) -> Result<(Mat<f64>, usize)> {
    let n = a.nrows();
    let id = Mat::<f64>::identity(n, n);
    let (mut ak, mut gk, mut hk) = (a.clone(), g.clone(), h.clone());
    for it in 1..=MAX_ITER {
        let w = &id + &gk * &hk;
        let lu = Lu::new(w.as_ref(), "I + G_k H_k").map_err(|_| {
            RiccatiError::NoConvergence(format!(
                "the doubling iteration broke down at step {it} (I + G H singular)"
            ))
        })?;
        let y = lu.solve(linalg::hcat(ak.as_ref(), gk.as_ref()).as_ref());
        let y1 = y.submatrix(0, 0, n, n);
        let y2 = y.submatrix(0, n, n, n);
        let a_next = &ak * y1;
        let g_next = sym((&gk + &ak * y2 * ak.transpose()).as_ref());
        let h_next = sym((&hk + ak.transpose() * (&hk * y1)).as_ref());
        let dh = norm1((&h_next - &hk).as_ref());
        let hn = norm1(h_next.as_ref());
        if !(dh.is_finite() && hn.is_finite()) {
            return Err(RiccatiError::NoConvergence(format!(
                "the doubling iteration diverged at step {it}"
            )));
        }
        ak = a_next;
        gk = g_next;
        hk = h_next;
        if dh <= 4.0 * f64::EPSILON * hn || hn == 0.0 {
            return Ok((hk, it));
        }
    }
    Err(RiccatiError::NoConvergence(format!(
        "the doubling iteration did not converge in {MAX_ITER} steps (eigenvalues on or very near the unit circle)"
    )))
}
