//! A Newton step on a residual computed in double-double arithmetic (dd.rs), for the CARE
//! and the DARE with E = I (S allowed), and the residual it leaves for the sharper
//! forward-error bound (bounds.rs).
//!
//! In working precision a Newton step can only bring the residual to the rounding level
//! of its own evaluation, ε times the equation's terms, and that leaves an error of up to
//! condition · ε in X: 1.8·10⁻⁸ for CAREX 4.1 (n = 21, ‖X‖ = 2.4·10⁹), where the terms
//! cancel to a residual 10⁹ times smaller than they are. Evaluated in double-double, the
//! residual of the computed X is exact to about ε² of the terms, and one Newton step on
//! it — the correction itself needs only working precision, being small — removes that
//! error. The residual is of the given equation: B, R and S enter as given (R⁻¹ and
//! (R + BᵀXB)⁻¹ through iterative refinement in double-double), never through a G formed
//! in double.

use super::dd::{DdMat, gemm_acc, solve_refined, two_sum};
use super::{Kind, NEWTON_FROM, Problem, boundary_gap, closed_loop, newton_step, sym};
use crate::c64;
use crate::linalg;
use faer::{Mat, MatRef};

/// Largest order refined: the step costs a Stein or Lyapunov solve and two residuals of
/// about 2n³ double-double terms each, a fraction of the solve below this.
pub(super) const MAX_N: usize = 128;

/// Order from which the residual runs on a second thread beside the closed-loop
/// eigenvalues (below it a thread costs more than it saves).
pub(super) const PARALLEL_FROM: usize = 32;

/// The stack path's first-order bound above which it hands its X to the general path for
/// the double-double residual (about 4500ε). Below it the bound is already within 10⁴ of
/// the rounding of X, and the hand-off (the general path's checks once more) would double
/// the cost at n = 4.
pub(super) const DARE_SHARPEN_FROM: f64 = 1e-12;

/// Whether the double-double step applies: the robust method, E = I, n ≤ [`MAX_N`].
pub(super) fn applies(p: &Problem, robust: bool) -> bool {
    robust && p.e.is_none() && p.a.nrows() <= MAX_N
}

/// Entry-wise a + s·b of two double matrices, exact in double-double.
fn sum_exact(a: MatRef<f64>, b: MatRef<f64>, s: f64) -> DdMat {
    let (r, c) = (a.nrows(), a.ncols());
    let mut d = DdMat::zeros(r, c);
    for j in 0..c {
        for i in 0..r {
            (d.hi[i + j * r], d.lo[i + j * r]) = two_sum(a[(i, j)], s * b[(i, j)]);
        }
    }
    d
}

/// W with Sᵀ added (exactly) when S is given.
fn plus_st(w: DdMat, s: Option<&Mat<f64>>) -> DdMat {
    match s {
        None => w,
        Some(s) => {
            let mut w = w;
            w.add(&DdMat::of(s.as_ref(), true), 1.0);
            w
        }
    }
}

/// The DARE residual Q + AᵀXA − X − WᵀY, W = BᵀXA + Sᵀ, Y = (R + BᵀXB)⁻¹W, in
/// double-double and rounded once (E = I). None when R + BᵀXB is singular.
fn dare_residual_dd(p: &Problem, x: &Mat<f64>) -> Option<Mat<f64>> {
    let (n, m) = (p.a.nrows(), p.b.ncols());
    let (xd, ad, bd) = (
        DdMat::of(x.as_ref(), false),
        DdMat::of(p.a.as_ref(), false),
        DdMat::of(p.b.as_ref(), false),
    );
    let bt = DdMat::of(p.b.as_ref(), true);
    let mut xa = DdMat::zeros(n, n);
    gemm_acc(&mut xa, 1.0, &xd, &ad, false);
    let mut f = sum_exact(p.q.as_ref(), x.as_ref(), -1.0);
    gemm_acc(&mut f, 1.0, &DdMat::of(p.a.as_ref(), true), &xa, true);
    let mut w = DdMat::zeros(m, n);
    gemm_acc(&mut w, 1.0, &bt, &xa, false);
    let w = plus_st(w, p.s.as_ref());
    let mut xb = DdMat::zeros(n, m);
    gemm_acc(&mut xb, 1.0, &xd, &bd, false);
    let mut rbxb = DdMat::of(p.r.as_ref(), false);
    gemm_acc(&mut rbxb, 1.0, &bt, &xb, false);
    let y = solve_refined(&rbxb, &w)?;
    gemm_acc(&mut f, -1.0, &w.t(), &y, true);
    Some(upper_sym(&f))
}

/// The CARE residual Q + AᵀX + XA − WᵀR⁻¹W, W = BᵀX + Sᵀ, in double-double and rounded
/// once (E = I). None when R is singular.
fn care_residual_dd(p: &Problem, x: &Mat<f64>) -> Option<Mat<f64>> {
    let (n, m) = (p.a.nrows(), p.b.ncols());
    let xd = DdMat::of(x.as_ref(), false);
    let mut xa = DdMat::zeros(n, n);
    gemm_acc(&mut xa, 1.0, &xd, &DdMat::of(p.a.as_ref(), false), false);
    let mut f = DdMat::of(p.q.as_ref(), false);
    f.add(&xa, 1.0);
    f.add(&xa.t(), 1.0);
    // (Only the upper half of f is read from here on.)
    let mut w = DdMat::zeros(m, n);
    gemm_acc(&mut w, 1.0, &DdMat::of(p.b.as_ref(), true), &xd, false);
    let w = plus_st(w, p.s.as_ref());
    let y = solve_refined(&DdMat::of(p.r.as_ref(), false), &w)?;
    gemm_acc(&mut f, -1.0, &w.t(), &y, true);
    Some(upper_sym(&f))
}

/// The symmetric matrix whose upper half is `f`'s, rounded to double.
fn upper_sym(f: &DdMat) -> Mat<f64> {
    let n = f.rows;
    let at = |i: usize, j: usize| f.hi[i + j * n] + f.lo[i + j * n];
    Mat::from_fn(n, n, |i, j| if i <= j { at(i, j) } else { at(j, i) })
}

/// The residual of either equation in double-double; None where it cannot be formed.
pub(super) fn residual_dd(p: &Problem, kind: Kind, x: &Mat<f64>) -> Option<Mat<f64>> {
    let f = match kind {
        Kind::Dare => dare_residual_dd(p, x)?,
        Kind::Care => care_residual_dd(p, x)?,
    };
    linalg::all_finite(f.as_ref()).then_some(f)
}

/// What the solver has so far: X, its residual in working precision (relative size
/// `rel`), the gain, the closed-loop poles, and whether a Newton step was kept.
pub(super) struct Current {
    pub x: Mat<f64>,
    pub res: Mat<f64>,
    pub rel: f64,
    pub k: Mat<f64>,
    pub poles: Vec<c64>,
    pub refined: bool,
}

/// One Newton step on the double-double residual `f0` of `cur.x`, kept when that residual
/// drops, the residual of the given equation does not rise and the closed loop stays
/// clear of the boundary threshold `tau`. Returns the double-double residual of the X
/// kept, for the sharper bound.
pub(super) fn step(
    p: &Problem,
    kind: Kind,
    cur: &mut Current,
    tau: f64,
    resid: impl Fn(&Mat<f64>) -> Option<(Mat<f64>, f64, Mat<f64>)>,
    f0: Mat<f64>,
) -> Mat<f64> {
    let Some(dx) = newton_step(p, &cur.k, &f0, kind) else {
        return f0;
    };
    let x1 = sym((&cur.x + &dx).as_ref());
    let Some(f1) = residual_dd(p, kind, &x1) else {
        return f0;
    };
    if linalg::norm_fro(f1.as_ref()) < linalg::norm_fro(f0.as_ref())
        && let Some((res1, rel1, k1)) = resid(&x1)
        && rel1 <= cur.rel.max(NEWTON_FROM)
        && let Ok(poles1) = closed_loop(p, &k1)
        && poles1.iter().all(|&z| boundary_gap(kind, z) >= tau)
    {
        *cur = Current {
            x: x1,
            res: res1,
            rel: rel1,
            k: k1,
            poles: poles1,
            refined: true,
        };
        return f1;
    }
    f0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_residual_keeps_what_double_loses() {
        // X = [[1 + e]], A = [[−1]], B = R = [[1]], Q = [[fl(x² + 2x)]] = [[3 + 4e]]: the
        // CARE residual is q − 2x − x² = −e², which double evaluates to 0.
        let e = 2f64.powi(-30);
        let x = 1.0 + e;
        let one = |v: f64| Mat::<f64>::from_fn(1, 1, |_, _| v);
        let q = x * x + 2.0 * x;
        let p = Problem::new(
            one(-1.0).as_ref(),
            one(1.0).as_ref(),
            one(q).as_ref(),
            one(1.0).as_ref(),
        );
        let f = residual_dd(&p, Kind::Care, &one(x)).unwrap();
        assert_eq!(f[(0, 0)], -e * e);
        // DARE with A = 0: Q − X − 0 = (3 + 4e) − (1 + e) = 2 + 3e, exact.
        let p = Problem::new(
            one(0.0).as_ref(),
            one(1.0).as_ref(),
            one(q).as_ref(),
            one(3.0).as_ref(),
        );
        let f = residual_dd(&p, Kind::Dare, &one(x)).unwrap();
        assert_eq!(f[(0, 0)], 2.0 + 3.0 * e);
    }

    /// A 2×2 problem with integer data whose residual is an exact fraction: F = N − wwᵀ/d
    /// with N the integers nearest wwᵀ/d, so |F| ≤ 1/2 while the terms are about 2²⁰
    /// (DARE) or 2⁴⁹ (CARE). `want` is F from exact integers, rounded twice (2ε).
    fn fraction_case(kind: Kind) -> (Problem, Mat<f64>, [[f64; 2]; 2]) {
        let (x, a): ([i128; 2], [i128; 2]) = match kind {
            Kind::Dare => ([262_145, 262_147], [3, 5]),
            Kind::Care => ([67_108_865, 67_108_867], [3, 5]),
        };
        // DARE, B = [1; 1], R = 1: w = BᵀXA = (a₁x₁, a₂x₂), d = R + BᵀXB = 1 + x₁ + x₂;
        // CARE, B = [1; 1], R = 7: w = BᵀX = (x₁, x₂), d = 7.
        let (w, d, r) = match kind {
            Kind::Dare => ([a[0] * x[0], a[1] * x[1]], 1 + x[0] + x[1], 1),
            Kind::Care => (x, 7, 7),
        };
        let nearest = |i: usize, j: usize| (2 * w[i] * w[j] + d).div_euclid(2 * d);
        // Q = N − (AᵀXA − X) (DARE) or N − (AᵀX + XA) (CARE), A and X diagonal.
        let lin = |i: usize| match kind {
            Kind::Dare => a[i] * a[i] * x[i] - x[i],
            Kind::Care => 2 * a[i] * x[i],
        };
        let q = Mat::<f64>::from_fn(2, 2, |i, j| {
            (nearest(i, j) - if i == j { lin(i) } else { 0 }) as f64
        });
        let diag =
            |v: [i128; 2]| Mat::<f64>::from_fn(2, 2, |i, j| if i == j { v[i] as f64 } else { 0.0 });
        let b = Mat::<f64>::from_fn(2, 1, |_, _| 1.0);
        let rm = Mat::<f64>::from_fn(1, 1, |_, _| r as f64);
        let p = Problem::new(diag(a).as_ref(), b.as_ref(), q.as_ref(), rm.as_ref());
        let want =
            [0, 1].map(|i| [0, 1].map(|j| (nearest(i, j) * d - w[i] * w[j]) as f64 / d as f64));
        (p, diag(x), want)
    }

    #[test]
    fn the_residuals_are_exact_fractions_where_double_loses_digits() {
        for kind in [Kind::Dare, Kind::Care] {
            let (p, x, want) = fraction_case(kind);
            let f = residual_dd(&p, kind, &x).unwrap();
            let plain = match kind {
                Kind::Dare => super::super::dare_residual(&p, &x),
                Kind::Care => super::super::care_residual(&p, &x),
            }
            .unwrap()
            .0;
            let mut worst_plain: f64 = 0.0;
            for i in 0..2 {
                for j in 0..2 {
                    let w = want[i][j];
                    assert!(
                        (f[(i, j)] - w).abs() <= 2.0 * f64::EPSILON * w.abs(),
                        "{kind:?} ({i}, {j}): {:e} against {w:e}",
                        f[(i, j)]
                    );
                    worst_plain = worst_plain.max((plain[(i, j)] - w).abs() / w.abs());
                }
            }
            // In double the same residual is wrong in its leading digits.
            assert!(worst_plain > 1e-12, "{kind:?}: {worst_plain:e}");
        }
    }
}
