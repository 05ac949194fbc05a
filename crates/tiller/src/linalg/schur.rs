//! Complex Schur decomposition and its reordering.
//!
//! faer exposes no Schur form of its own, so it is taken from faer's complex QZ algorithm
//! on the pair (A, I): then Q^H A Z = S and Q^H Z = T are upper triangular, T is unitary
//! and hence diagonal, and A = Q (S T^H) Q^H. Reordering swaps adjacent diagonal entries
//! with one Givens rotation each (the complex analogue of LAPACK's `ztrexc`): for
//! T₂ = [[a, b], [0, c]] the rotation whose first column is the eigenvector [b, c − a]
//! of c brings c to the top.

use crate::c64;
use crate::error::{ModelError, Result};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::ComputeEigenvectors;
use faer::linalg::gevd::{gen_hessenberg, qz_cplx};
use faer::{Mat, MatRef, Par};

/// A complex Schur form A = U T U^H, U unitary, T upper triangular.
#[derive(Clone, Debug)]
pub struct Schur {
    /// Schur vectors (columns).
    pub u: Mat<c64>,
    /// Upper-triangular factor; its diagonal holds the eigenvalues.
    pub t: Mat<c64>,
}

impl Schur {
    /// The eigenvalues in their current order.
    pub fn eigenvalues(&self) -> Vec<c64> {
        (0..self.t.nrows()).map(|i| self.t[(i, i)]).collect()
    }
}

/// The complex Schur form of a real square matrix.
pub fn schur(a: MatRef<f64>) -> Result<Schur> {
    schur_c(super::to_complex(a).as_ref())
}

/// The complex Schur form of a complex square matrix.
pub fn schur_c(a: MatRef<c64>) -> Result<Schur> {
    let n = a.nrows();
    if a.ncols() != n {
        return Err(ModelError::Shape {
            name: "Schur argument",
            expected: "square".into(),
            rows: n,
            cols: a.ncols(),
        });
    }
    if (0..n).any(|j| (0..n).any(|i| !(a[(i, j)].re.is_finite() && a[(i, j)].im.is_finite()))) {
        return Err(ModelError::Numerical(
            "Schur form of a matrix with NaN/Inf entries".into(),
        ));
    }
    if n == 0 {
        return Ok(Schur {
            u: Mat::zeros(0, 0),
            t: Mat::zeros(0, 0),
        });
    }
    let mut s = a.to_owned();
    let mut t = Mat::<c64>::identity(n, n);
    let mut q = Mat::<c64>::identity(n, n);
    let mut z = Mat::<c64>::identity(n, n);
    let mut alpha = faer::Col::<c64>::zeros(n);
    let mut beta = faer::Col::<c64>::zeros(n);
    let hp = faer::auto!(c64);
    let sp = faer::auto!(c64);
    let mut mem = MemBuffer::new(
        gen_hessenberg::generalized_hessenberg_scratch::<c64>(n, hp)
            .or(qz_cplx::hessenberg_to_qz_scratch::<c64>(n, Par::Seq, sp)),
    );
    gen_hessenberg::generalized_hessenberg(
        s.as_mut(),
        t.as_mut(),
        Some(q.as_mut()),
        Some(z.as_mut()),
        Par::Seq,
        MemStack::new(&mut mem),
        hp,
    );
    qz_cplx::hessenberg_to_qz(
        s.as_mut(),
        t.as_mut(),
        Some(q.as_mut()),
        Some(z.as_mut()),
        alpha.as_mut(),
        beta.as_mut(),
        ComputeEigenvectors::Yes,
        Par::Seq,
        sp,
        MemStack::new(&mut mem),
    );
    // T = Q^H Z is diagonal and unitary: A Q = Q S T^H.
    let mut tt = Mat::<c64>::zeros(n, n);
    for j in 0..n {
        let d = t[(j, j)];
        if d.norm().is_nan() || d.norm() <= 0.5 {
            return Err(ModelError::Numerical(
                "QZ on (A, I) did not converge to a unitary T".into(),
            ));
        }
        let dc = d.conj() / d.norm_sqr();
        for i in 0..=j {
            tt[(i, j)] = s[(i, j)] * dc;
        }
    }
    Ok(Schur { u: q, t: tt })
}

/// A Givens rotation G = [[c, s], [−s̄, c]] (c real) with G^H [f; g] = [r; 0].
fn givens(f: c64, g: c64) -> (f64, c64) {
    let nf = f.norm();
    let ng = g.norm();
    if ng == 0.0 {
        return (1.0, c64::new(0.0, 0.0));
    }
    if nf == 0.0 {
        return (0.0, g / ng);
    }
    let r = nf.hypot(ng);
    let c = nf / r;
    // s chosen so that the first column of G is [f, g]/‖·‖ up to the phase of f.
    let s = (f / nf) * g.conj() / r;
    (c, s.conj())
}

/// Swaps the adjacent eigenvalues at positions k and k + 1.
fn swap(sch: &mut Schur, k: usize) {
    let n = sch.t.nrows();
    let a = sch.t[(k, k)];
    let b = sch.t[(k, k + 1)];
    let c = sch.t[(k + 1, k + 1)];
    if a == c {
        return;
    }
    // Rotation with first column ∝ [b, c − a] (the eigenvector of c).
    let (cs, sn) = givens(b, c - a);
    // G = [[cs, −s̄], [s, cs]]... applied as T ← G^H T G, U ← U G, with g1 = [cs, sn].
    let g11 = c64::new(cs, 0.0);
    let g21 = sn;
    let g12 = -sn.conj();
    let g22 = c64::new(cs, 0.0);
    // Columns k, k+1 of T and U: X ← X G.
    for i in 0..n {
        let (x, y) = (sch.t[(i, k)], sch.t[(i, k + 1)]);
        sch.t[(i, k)] = x * g11 + y * g21;
        sch.t[(i, k + 1)] = x * g12 + y * g22;
        let (x, y) = (sch.u[(i, k)], sch.u[(i, k + 1)]);
        sch.u[(i, k)] = x * g11 + y * g21;
        sch.u[(i, k + 1)] = x * g12 + y * g22;
    }
    // Rows k, k+1 of T: X ← G^H X.
    for j in 0..n {
        let (x, y) = (sch.t[(k, j)], sch.t[(k + 1, j)]);
        sch.t[(k, j)] = g11.conj() * x + g21.conj() * y;
        sch.t[(k + 1, j)] = g12.conj() * x + g22.conj() * y;
    }
    sch.t[(k + 1, k)] = c64::new(0.0, 0.0);
    sch.t[(k, k)] = c;
    sch.t[(k + 1, k + 1)] = a;
}

/// Reorders a Schur form so that the eigenvalues with `select(λ)` true come first (in
/// their original relative order); returns how many were selected.
pub fn reorder(sch: &mut Schur, select: impl Fn(c64) -> bool) -> usize {
    let n = sch.t.nrows();
    let mut placed = 0;
    for j in 0..n {
        if select(sch.t[(j, j)]) {
            // Bubble entry j up to position `placed`.
            let mut k = j;
            while k > placed {
                swap(sch, k - 1);
                k -= 1;
            }
            placed += 1;
        }
    }
    placed
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn residual(a: &Mat<f64>, s: &Schur) -> f64 {
        let ac = crate::linalg::to_complex(a.as_ref());
        let r = &ac * &s.u - &s.u * &s.t;
        let mut m: f64 = 0.0;
        for j in 0..r.ncols() {
            for i in 0..r.nrows() {
                m = m.max(r[(i, j)].norm());
            }
        }
        m
    }

    #[test]
    fn schur_and_reorder_keep_the_similarity() {
        let mut r = Rng::new(11);
        for n in [1usize, 2, 5, 12, 30] {
            let a = r.randn(n, n);
            let mut s = schur(a.as_ref()).unwrap();
            let scale = crate::linalg::norm1(a.as_ref());
            assert!(residual(&a, &s) < 1e-13 * scale * n as f64, "n={n}");
            for i in 0..n {
                for j in 0..i {
                    assert_eq!(s.t[(i, j)], c64::new(0.0, 0.0));
                }
            }
            let k = reorder(&mut s, |z| z.re < 0.0);
            let ev = s.eigenvalues();
            assert!(ev[..k].iter().all(|z| z.re < 0.0) && ev[k..].iter().all(|z| z.re >= 0.0));
            assert!(
                residual(&a, &s) < 1e-12 * scale * n as f64,
                "n={n} after reorder"
            );
            // U stays unitary.
            let uhu = s.u.adjoint() * &s.u;
            for i in 0..n {
                for j in 0..n {
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((uhu[(i, j)] - c64::new(want, 0.0)).norm() < 1e-13);
                }
            }
        }
    }

    #[test]
    fn cyclic_permutation_converges() {
        // nalgebra's Schur hangs on this matrix (see DEPS.md); eigenvalues are the 8th roots of 1.
        let n = 8;
        let a = Mat::from_fn(n, n, |i, j| if (i + 1) % n == j { 1.0 } else { 0.0 });
        let s = schur(a.as_ref()).unwrap();
        for z in s.eigenvalues() {
            assert!((z.norm() - 1.0).abs() < 1e-12);
        }
    }
}
