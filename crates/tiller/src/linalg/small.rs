//! Fixed-capacity dense matrices on the stack, for the small systems of control practice.
//!
//! A 4-state DARE costs a few hundred nanoseconds of arithmetic; through general heap
//! matrices it costs tens of microseconds of allocation and kernel dispatch. [`Small`]
//! holds up to [`CAP`]×[`CAP`] entries inline, so a whole solve runs without touching the
//! allocator. Only what the small-system fast paths need is here: products, an LU
//! factorisation with partial pivoting, and the eigenvalues of a real matrix by
//! Householder reduction to Hessenberg form and Francis double-shift QR
//! (Golub & Van Loan, Matrix Computations, 4th ed., algorithms 7.4.2, 7.5.1, 7.5.2).

// Index loops mirror the textbook algorithms they implement.
#![allow(clippy::needless_range_loop)]

use crate::c64;
use faer::{Mat, MatRef};

/// Largest row or column count of a [`Small`].
pub(crate) const CAP: usize = 8;

/// An r×c matrix with r, c ≤ C ≤ [`CAP`], stored inline (entry (i, j) at `d[i][j]`). The
/// capacity is a type parameter so that 4×4 problems move 128-byte values, not 512.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Small<const C: usize = CAP> {
    pub r: usize,
    pub c: usize,
    pub d: [[f64; C]; C],
}

impl<const C: usize> Small<C> {
    pub fn zeros(r: usize, c: usize) -> Self {
        debug_assert!(r <= C && c <= C);
        Small {
            r,
            c,
            d: [[0.0; C]; C],
        }
    }

    pub fn eye(n: usize) -> Self {
        let mut s = Self::zeros(n, n);
        for i in 0..n {
            s.d[i][i] = 1.0;
        }
        s
    }

    /// Copies `m`; `None` when it does not fit.
    pub fn from_mat(m: MatRef<f64>) -> Option<Self> {
        if m.nrows() > C || m.ncols() > C {
            return None;
        }
        let mut s = Self::zeros(m.nrows(), m.ncols());
        for i in 0..s.r {
            for j in 0..s.c {
                s.d[i][j] = m[(i, j)];
            }
        }
        Some(s)
    }

    pub fn to_mat(self) -> Mat<f64> {
        Mat::from_fn(self.r, self.c, |i, j| self.d[i][j])
    }

    pub fn t(&self) -> Self {
        let mut s = Self::zeros(self.c, self.r);
        for i in 0..self.r {
            for j in 0..self.c {
                s.d[j][i] = self.d[i][j];
            }
        }
        s
    }

    /// self · o.
    pub fn mul(&self, o: &Self) -> Self {
        debug_assert_eq!(self.c, o.r);
        let mut s = Self::zeros(self.r, o.c);
        // The .min(C) bounds let the compiler drop the index checks.
        let (r, inner, c) = (self.r.min(C), self.c.min(C), o.c.min(C));
        for i in 0..r {
            for k in 0..inner {
                let a = self.d[i][k];
                for j in 0..c {
                    s.d[i][j] += a * o.d[k][j];
                }
            }
        }
        s
    }

    /// selfᵀ · o.
    pub fn tmul(&self, o: &Self) -> Self {
        debug_assert_eq!(self.r, o.r);
        let mut s = Self::zeros(self.c, o.c);
        let (inner, r, c) = (self.r.min(C), self.c.min(C), o.c.min(C));
        for k in 0..inner {
            for i in 0..r {
                let a = self.d[k][i];
                for j in 0..c {
                    s.d[i][j] += a * o.d[k][j];
                }
            }
        }
        s
    }

    /// self + α·o.
    pub fn axpy(&self, alpha: f64, o: &Self) -> Self {
        debug_assert!(self.r == o.r && self.c == o.c);
        let mut s = *self;
        for i in 0..self.r.min(C) {
            for j in 0..self.c.min(C) {
                s.d[i][j] += alpha * o.d[i][j];
            }
        }
        s
    }

    /// (self + selfᵀ)/2.
    pub fn sym(&self) -> Self {
        let mut s = *self;
        for i in 0..self.r {
            for j in 0..i {
                let v = 0.5 * (self.d[i][j] + self.d[j][i]);
                s.d[i][j] = v;
                s.d[j][i] = v;
            }
        }
        s
    }

    pub fn norm1(&self) -> f64 {
        (0..self.c)
            .map(|j| (0..self.r).map(|i| self.d[i][j].abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }

    pub fn norm_fro(&self) -> f64 {
        let mut s = 0.0;
        for i in 0..self.r {
            for j in 0..self.c {
                s += self.d[i][j] * self.d[i][j];
            }
        }
        s.sqrt()
    }

    pub fn norm_max(&self) -> f64 {
        let mut s: f64 = 0.0;
        for i in 0..self.r {
            for j in 0..self.c {
                s = s.max(self.d[i][j].abs());
            }
        }
        s
    }

    /// Whether a symmetric matrix is positive definite (its Cholesky factorisation exists).
    pub fn is_positive_definite(&self) -> bool {
        let n = self.r;
        let mut l = [[0.0f64; C]; C];
        for j in 0..n {
            let mut d = self.d[j][j];
            for k in 0..j {
                d -= l[j][k] * l[j][k];
            }
            if d.is_nan() || d <= 0.0 {
                return false;
            }
            l[j][j] = d.sqrt();
            for i in j + 1..n {
                let mut v = self.d[i][j];
                for k in 0..j {
                    v -= l[i][k] * l[j][k];
                }
                l[i][j] = v / l[j][j];
            }
        }
        true
    }

    pub fn all_finite(&self) -> bool {
        (0..self.r).all(|i| (0..self.c).all(|j| self.d[i][j].is_finite()))
    }
}

/// PA = LU with partial pivoting of a square [`Small`].
pub(crate) struct SmallLu<const C: usize = CAP> {
    lu: Small<C>,
    piv: [usize; C],
    /// Smallest |pivot| / ‖A‖₁ (0 or NaN when A is singular or not finite).
    pub rel_pivot: f64,
}

impl<const C: usize> SmallLu<C> {
    pub fn new(a: &Small<C>) -> Self {
        let n = a.r.min(C);
        debug_assert_eq!(a.r, a.c);
        let anorm = a.norm1();
        let mut lu = *a;
        let mut piv = [0usize; C];
        let mut pmin = f64::INFINITY;
        for k in 0..n {
            let mut p = k;
            for i in k + 1..n {
                if lu.d[i][k].abs() > lu.d[p][k].abs() {
                    p = i;
                }
            }
            piv[k] = p;
            lu.d.swap(k, p);
            let pivot = lu.d[k][k];
            pmin = pmin.min(pivot.abs());
            if pivot == 0.0 {
                continue;
            }
            for i in k + 1..n {
                let l = lu.d[i][k] / pivot;
                lu.d[i][k] = l;
                for j in k + 1..n {
                    lu.d[i][j] -= l * lu.d[k][j];
                }
            }
        }
        let rel_pivot = if n == 0 { 1.0 } else { pmin / anorm };
        SmallLu { lu, piv, rel_pivot }
    }

    /// A⁻¹ b.
    pub fn solve(&self, b: &Small<C>) -> Small<C> {
        let n = self.lu.r.min(C);
        let mut x = *b;
        let nc = x.c.min(C);
        for k in 0..n {
            x.d.swap(k, self.piv[k]);
        }
        for k in 0..n {
            for i in k + 1..n {
                let l = self.lu.d[i][k];
                for j in 0..nc {
                    x.d[i][j] -= l * x.d[k][j];
                }
            }
        }
        for k in (0..n).rev() {
            let p = self.lu.d[k][k];
            for j in 0..nc {
                x.d[k][j] /= p;
            }
            for i in 0..k {
                let u = self.lu.d[i][k];
                for j in 0..nc {
                    x.d[i][j] -= u * x.d[k][j];
                }
            }
        }
        x
    }
}

/// A Householder reflector P = I − β v vᵀ with v[0] = 1 mapping x to a multiple of e₁
/// (Golub & Van Loan, algorithm 5.1.1). Returns (v, β); β = 0 when x is already aligned.
fn house(x: &[f64]) -> ([f64; 3], f64) {
    let mut v = [0.0; 3];
    let k = x.len();
    v[..k].copy_from_slice(x);
    let sigma: f64 = x[1..].iter().map(|t| t * t).sum();
    v[0] = 1.0;
    if sigma == 0.0 {
        return (v, 0.0);
    }
    let mu = (x[0] * x[0] + sigma).sqrt();
    let v0 = if x[0] <= 0.0 {
        x[0] - mu
    } else {
        -sigma / (x[0] + mu)
    };
    let beta = 2.0 * v0 * v0 / (sigma + v0 * v0);
    for t in v[1..k].iter_mut() {
        *t /= v0;
    }
    (v, beta)
}

/// Applies P = I − β v vᵀ (v of length `len`) to rows k..k+len of h, columns `cols`.
fn reflect_rows<const C: usize>(
    h: &mut Small<C>,
    v: &[f64; 3],
    beta: f64,
    k: usize,
    len: usize,
    cols: core::ops::Range<usize>,
) {
    for j in cols {
        let mut s = 0.0;
        for t in 0..len {
            s += v[t] * h.d[k + t][j];
        }
        s *= beta;
        for t in 0..len {
            h.d[k + t][j] -= s * v[t];
        }
    }
}

/// Applies P to columns k..k+len of h, rows `rows`.
fn reflect_cols<const C: usize>(
    h: &mut Small<C>,
    v: &[f64; 3],
    beta: f64,
    k: usize,
    len: usize,
    rows: core::ops::Range<usize>,
) {
    for i in rows {
        let mut s = 0.0;
        for t in 0..len {
            s += h.d[i][k + t] * v[t];
        }
        s *= beta;
        for t in 0..len {
            h.d[i][k + t] -= s * v[t];
        }
    }
}

/// Eigenvalues of the 2×2 block [[a, b], [c, d]].
fn eig2(a: f64, b: f64, c: f64, d: f64) -> (c64, c64) {
    let mean = 0.5 * (a + d);
    let half = 0.5 * (a - d);
    let disc = half * half + b * c;
    if disc >= 0.0 {
        let sq = disc.sqrt();
        // The root of larger modulus first, the other from the determinant, which avoids
        // cancellation.
        let l1 = if mean >= 0.0 { mean + sq } else { mean - sq };
        let det = a * d - b * c;
        let l2 = if l1 != 0.0 { det / l1 } else { mean - sq };
        (c64::new(l1, 0.0), c64::new(l2, 0.0))
    } else {
        let im = (-disc).sqrt();
        (c64::new(mean, im), c64::new(mean, -im))
    }
}

/// Eigenvalues of a square [`Small`], sorted as [`crate::linalg::sort_complex`] sorts;
/// `None` when the QR iteration does not converge (the caller falls back to the general
/// solver) or the matrix is not finite.
pub(crate) fn eigenvalues<const C: usize>(a: &Small<C>, out: &mut [c64; C]) -> Option<usize> {
    let n = a.r;
    if !a.all_finite() {
        return None;
    }
    let mut h = *a;
    // Hessenberg reduction: zero column k below the subdiagonal.
    for k in 0..n.saturating_sub(2) {
        let len = n - k - 1;
        if len < 2 {
            break;
        }
        let mut x = [0.0; C];
        for (t, xi) in x[..len].iter_mut().enumerate() {
            *xi = h.d[k + 1 + t][k];
        }
        let sigma: f64 = x[1..len].iter().map(|t| t * t).sum();
        if sigma == 0.0 {
            continue;
        }
        let mu = (x[0] * x[0] + sigma).sqrt();
        let v0 = if x[0] <= 0.0 {
            x[0] - mu
        } else {
            -sigma / (x[0] + mu)
        };
        let beta = 2.0 * v0 * v0 / (sigma + v0 * v0);
        let mut v = [0.0; C];
        v[0] = 1.0;
        for t in 1..len {
            v[t] = x[t] / v0;
        }
        // H ← P H P with P acting on indices k+1..n.
        for j in 0..n {
            let s: f64 = (0..len).map(|t| v[t] * h.d[k + 1 + t][j]).sum::<f64>() * beta;
            for t in 0..len {
                h.d[k + 1 + t][j] -= s * v[t];
            }
        }
        for i in 0..n {
            let s: f64 = (0..len).map(|t| h.d[i][k + 1 + t] * v[t]).sum::<f64>() * beta;
            for t in 0..len {
                h.d[i][k + 1 + t] -= s * v[t];
            }
        }
        for t in 2..=len {
            h.d[k + t][k] = 0.0;
        }
    }
    let mut count = 0;
    let mut push = |z: c64, count: &mut usize| {
        out[*count] = z;
        *count += 1;
    };
    let mut hi = n as isize - 1;
    let mut iter = 0usize;
    let mut total = 0usize;
    while hi >= 0 {
        let h_u = hi as usize;
        // Deflation: the largest l ≤ hi with a negligible subdiagonal h[l][l-1].
        let mut l = h_u;
        while l > 0 {
            let s = h.d[l - 1][l - 1].abs() + h.d[l][l].abs();
            if h.d[l][l - 1].abs() <= f64::EPSILON * s || h.d[l][l - 1] == 0.0 {
                h.d[l][l - 1] = 0.0;
                break;
            }
            l -= 1;
        }
        if l == h_u {
            push(c64::new(h.d[h_u][h_u], 0.0), &mut count);
            hi -= 1;
            iter = 0;
            continue;
        }
        if l + 1 == h_u {
            let (z1, z2) = eig2(h.d[l][l], h.d[l][h_u], h.d[h_u][l], h.d[h_u][h_u]);
            push(z1, &mut count);
            push(z2, &mut count);
            hi -= 2;
            iter = 0;
            continue;
        }
        iter += 1;
        total += 1;
        if total > 40 * n {
            return None;
        }
        // Francis double shift from the trailing 2×2 block (exceptional shifts every
        // tenth iteration to break cycles).
        let (mut s, mut t) = (
            h.d[h_u - 1][h_u - 1] + h.d[h_u][h_u],
            h.d[h_u - 1][h_u - 1] * h.d[h_u][h_u] - h.d[h_u - 1][h_u] * h.d[h_u][h_u - 1],
        );
        if iter.is_multiple_of(10) {
            let w = h.d[h_u][h_u - 1].abs() + h.d[h_u - 1][h_u - 2].abs();
            s = 1.5 * w;
            t = w * w;
        }
        let mut x = h.d[l][l] * h.d[l][l] + h.d[l][l + 1] * h.d[l + 1][l] - s * h.d[l][l] + t;
        let mut y = h.d[l + 1][l] * (h.d[l][l] + h.d[l + 1][l + 1] - s);
        let mut z = h.d[l + 1][l] * h.d[l + 2][l + 1];
        for k in l..h_u - 1 {
            let (v, beta) = house(&[x, y, z]);
            let c0 = if k > l { k - 1 } else { l };
            reflect_rows(&mut h, &v, beta, k, 3, c0..h_u + 1);
            let r1 = (k + 4).min(h_u + 1);
            reflect_cols(&mut h, &v, beta, k, 3, l..r1);
            x = h.d[k + 1][k];
            y = h.d[k + 2][k];
            if k + 3 <= h_u {
                z = h.d[k + 3][k];
            }
        }
        let k = h_u - 1;
        let (v, beta) = house(&[x, y]);
        reflect_rows(&mut h, &v, beta, k, 2, (k - 1).max(l)..h_u + 1);
        reflect_cols(&mut h, &v, beta, k, 2, l..h_u + 1);
    }
    let ev = &mut out[..count];
    super::sort_complex(ev);
    Some(count)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn eigenvalues_match_the_general_solver() {
        let mut r = Rng::new(7);
        for n in 1..=CAP {
            for _ in 0..50 {
                let a = r.randn(n, n);
                let s = Small::<CAP>::from_mat(a.as_ref()).unwrap();
                let mut out = [c64::new(0.0, 0.0); CAP];
                let k = eigenvalues(&s, &mut out).expect("converges");
                assert_eq!(k, n);
                let want = crate::linalg::eigenvalues(a.as_ref()).unwrap();
                let mut want = want;
                crate::linalg::sort_complex(&mut want);
                for (g, w) in out[..n].iter().zip(&want) {
                    assert!(
                        (g - w).norm() <= 1e-10 * (1.0 + w.norm()),
                        "n={n}: {g} vs {w}"
                    );
                }
            }
        }
    }

    #[test]
    fn eigenvalues_of_structured_matrices() {
        // A Jordan-like block, a rotation, a diagonal and a zero matrix.
        let mut out = [c64::new(0.0, 0.0); CAP];
        let mut rot = Small::<CAP>::zeros(2, 2);
        rot.d[0][1] = -1.0;
        rot.d[1][0] = 1.0;
        assert_eq!(eigenvalues(&rot, &mut out), Some(2));
        assert!((out[0] - c64::new(0.0, -1.0)).norm() < 1e-15);
        let z = Small::<CAP>::zeros(5, 5);
        assert_eq!(eigenvalues(&z, &mut out), Some(5));
        assert!(out[..5].iter().all(|w| w.norm() == 0.0));
        let mut d = Small::<CAP>::eye(6);
        for i in 0..6 {
            d.d[i][i] = i as f64 - 2.5;
        }
        assert_eq!(eigenvalues(&d, &mut out), Some(6));
        for i in 0..6 {
            assert_eq!(out[i].re, i as f64 - 2.5);
        }
        let mut nan = Small::<CAP>::eye(3);
        nan.d[1][2] = f64::NAN;
        assert_eq!(eigenvalues(&nan, &mut out), None);
    }

    #[test]
    fn lu_solves() {
        let mut r = Rng::new(3);
        let a = r.randn(6, 6);
        let b = r.randn(6, 3);
        let (sa, sb) = (
            Small::<CAP>::from_mat(a.as_ref()).unwrap(),
            Small::<CAP>::from_mat(b.as_ref()).unwrap(),
        );
        let x = SmallLu::new(&sa).solve(&sb);
        let res = sa.mul(&x).axpy(-1.0, &sb);
        assert!(res.norm_max() < 1e-12);
        assert!(Small::<CAP>::from_mat(Mat::<f64>::zeros(9, 1).as_ref()).is_none());
    }
}
