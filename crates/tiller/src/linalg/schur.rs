//! Complex Schur decomposition and its reordering.
//!
//! faer exposes no Schur form, so tiller computes its own: Householder reduction to upper
//! Hessenberg form, then the implicitly shifted complex QR iteration with Wilkinson shifts
//! and Givens rotations (Golub & Van Loan, Matrix Computations, 4th ed., §7.4–7.5, in its
//! complex single-shift form), accumulating the unitary U. Reordering swaps adjacent
//! diagonal entries with one Givens rotation each (the complex analogue of LAPACK's
//! `ztrexc`): for T₂ = [[a, b], [0, c]] the rotation whose first column is the eigenvector
//! [b, c − a] of c brings c to the top.

use crate::c64;
use crate::error::{ModelError, Result};
use faer::{Mat, MatRef};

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
    let mut t = a.to_owned();
    let mut u = Mat::<c64>::identity(n, n);
    hessenberg(&mut t, &mut u);
    shifted_qr(&mut t, &mut u)?;
    for j in 0..n {
        for i in j + 1..n {
            t[(i, j)] = c64::new(0.0, 0.0);
        }
    }
    Ok(Schur { u, t })
}

/// T ← Hᵀ T H with Householder reflectors H zeroing T below its subdiagonal; U ← U H.
fn hessenberg(t: &mut Mat<c64>, u: &mut Mat<c64>) {
    let n = t.nrows();
    let zero = c64::new(0.0, 0.0);
    let mut v = vec![zero; n];
    for k in 0..n.saturating_sub(2) {
        let len = n - k - 1;
        let norm = (0..len)
            .map(|i| t[(k + 1 + i, k)].norm_sqr())
            .sum::<f64>()
            .sqrt();
        let x0 = t[(k + 1, k)];
        let tail = (1..len).map(|i| t[(k + 1 + i, k)].norm_sqr()).sum::<f64>();
        if tail == 0.0 {
            continue;
        }
        // v = x − α e₁ with α = −e^{i arg x₀}‖x‖ (no cancellation in v₀).
        let phase = if x0.norm() == 0.0 {
            c64::new(1.0, 0.0)
        } else {
            x0 / x0.norm()
        };
        let alpha = -phase * norm;
        for i in 0..len {
            v[i] = t[(k + 1 + i, k)];
        }
        v[0] -= alpha;
        let vv: f64 = v[..len].iter().map(|z| z.norm_sqr()).sum();
        let beta = 2.0 / vv;
        // Rows k+1.. of T: T ← (I − β v v^H) T.
        for j in 0..n {
            let mut s = zero;
            for i in 0..len {
                s += v[i].conj() * t[(k + 1 + i, j)];
            }
            s *= beta;
            for i in 0..len {
                t[(k + 1 + i, j)] -= v[i] * s;
            }
        }
        // Columns k+1.. of T and U: X ← X (I − β v v^H).
        for m in [&mut *t, &mut *u] {
            for r in 0..n {
                let mut s = zero;
                for i in 0..len {
                    s += m[(r, k + 1 + i)] * v[i];
                }
                s *= beta;
                for i in 0..len {
                    m[(r, k + 1 + i)] -= s * v[i].conj();
                }
            }
        }
        t[(k + 1, k)] = alpha;
        for i in 1..len {
            t[(k + 1 + i, k)] = zero;
        }
    }
}

/// A rotation R = [[c, s], [−s̄, c]] (c real) with R [f; g] = [r; 0].
fn rot(f: c64, g: c64) -> (f64, c64) {
    let (nf, ng) = (f.norm(), g.norm());
    if ng == 0.0 {
        return (1.0, c64::new(0.0, 0.0));
    }
    if nf == 0.0 {
        return (0.0, g.conj() / ng);
    }
    let r = nf.hypot(ng);
    (nf / r, (f / nf) * g.conj() / r)
}

/// The eigenvalue of [[a, b], [c, d]] nearer to d (Wilkinson's shift).
fn wilkinson(a: c64, b: c64, c: c64, d: c64) -> c64 {
    let half = (a - d) * 0.5;
    let disc = (half * half + b * c).sqrt();
    let (l1, l2) = ((a + d) * 0.5 + disc, (a + d) * 0.5 - disc);
    if (l1 - d).norm() <= (l2 - d).norm() {
        l1
    } else {
        l2
    }
}

/// Reduces an upper Hessenberg T to upper triangular form by implicitly shifted QR steps,
/// T ← R T R^H, U ← U R^H for each rotation R.
fn shifted_qr(t: &mut Mat<c64>, u: &mut Mat<c64>) -> Result<()> {
    let n = t.nrows();
    let zero = c64::new(0.0, 0.0);
    let mut hi = n - 1;
    let mut iter = 0usize;
    let mut total = 0usize;
    while hi > 0 {
        // The active block l..=hi: the subdiagonal below row l is negligible.
        let mut l = hi;
        while l > 0 {
            let s = t[(l - 1, l - 1)].norm() + t[(l, l)].norm();
            let sub = t[(l, l - 1)].norm();
            if sub <= f64::EPSILON * s || sub < f64::MIN_POSITIVE {
                t[(l, l - 1)] = zero;
                break;
            }
            l -= 1;
        }
        if l == hi {
            hi -= 1;
            iter = 0;
            continue;
        }
        iter += 1;
        total += 1;
        if total > 60 * n {
            return Err(ModelError::Numerical(format!(
                "the Schur QR iteration did not converge in {} sweeps",
                60 * n
            )));
        }
        let mu = if iter.is_multiple_of(11) {
            // An exceptional shift breaks the rare cycles of the Wilkinson shift.
            t[(hi, hi)] + c64::new(0.75 * t[(hi, hi - 1)].norm(), 0.0)
        } else {
            wilkinson(
                t[(hi - 1, hi - 1)],
                t[(hi - 1, hi)],
                t[(hi, hi - 1)],
                t[(hi, hi)],
            )
        };
        let (mut x, mut y) = (t[(l, l)] - mu, t[(l + 1, l)]);
        for k in l..hi {
            let (c, s) = rot(x, y);
            let sc = s.conj();
            // Rows k, k+1 (columns from k−1, or l for the first rotation, to the end).
            let j0 = if k > l { k - 1 } else { l };
            for j in j0..n {
                let (p, q) = (t[(k, j)], t[(k + 1, j)]);
                t[(k, j)] = p * c + s * q;
                t[(k + 1, j)] = q * c - sc * p;
            }
            // Columns k, k+1 of T (rows up to the bulge) and of U.
            let i1 = (k + 2).min(hi);
            for i in 0..=i1 {
                let (p, q) = (t[(i, k)], t[(i, k + 1)]);
                t[(i, k)] = p * c + q * sc;
                t[(i, k + 1)] = q * c - p * s;
            }
            for i in 0..n {
                let (p, q) = (u[(i, k)], u[(i, k + 1)]);
                u[(i, k)] = p * c + q * sc;
                u[(i, k + 1)] = q * c - p * s;
            }
            if k > l {
                t[(k + 1, k - 1)] = zero;
            }
            if k + 1 < hi {
                x = t[(k + 1, k)];
                y = t[(k + 2, k)];
            }
        }
    }
    Ok(())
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
