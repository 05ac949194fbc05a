//! The robust DARE for small systems (n, m ≤ [`CAP`], no S, no E) on stack matrices.
//!
//! Same algorithm and the same checks as the general path — structure-preserving doubling,
//! Newton steps while they lower the residual, residual, symmetry, closed-loop stability —
//! without a heap allocation until the solution is handed back. Any failure returns
//! `None` and the caller reruns the general path, which diagnoses the cause (not
//! stabilisable, not detectable, boundary eigenvalues), so both paths report errors
//! identically.

use super::{MAX_NEWTON, MAX_REL_RESIDUAL, Method, NEWTON_FROM, Report, Solution};
use crate::c64;
use crate::linalg::small::{CAP, Small, SmallLu, eigenvalues};
use faer::MatRef;

/// What the stack path gives back.
pub(super) enum Outcome {
    /// The verified solution.
    Solved(Solution),
    /// A verified X whose first-order bound is loose: the general path's `finish` takes it
    /// on (the double-double step), without solving again.
    Sharpen {
        x: faer::Mat<f64>,
        iterations: usize,
    },
}

/// Iteration cap of the doubling (as the general path).
const MAX_ITER: usize = 60;

/// Whether the fast path can take a problem of this size.
pub(super) fn fits(n: usize, m: usize) -> bool {
    n <= CAP && m <= CAP
}

/// X by doubling, with the step count; `None` on breakdown or no convergence.
fn sda<const C: usize>(a: &Small<C>, g: &Small<C>, h: &Small<C>) -> Option<(Small<C>, usize)> {
    let n = a.r;
    let (mut ak, mut gk, mut hk) = (*a, *g, *h);
    let eye = Small::<C>::eye(n);
    for it in 1..=MAX_ITER {
        let w = eye.axpy(1.0, &gk.mul(&hk));
        let lu = SmallLu::new(&w);
        if lu.rel_pivot.is_nan() || lu.rel_pivot <= f64::EPSILON {
            return None;
        }
        let y1 = lu.solve(&ak);
        let y2 = lu.solve(&gk);
        let a_next = ak.mul(&y1);
        gk = gk.axpy(1.0, &ak.mul(&y2).mul(&ak.t())).sym();
        let dh = ak.tmul(&hk.mul(&y1)).sym();
        hk = hk.axpy(1.0, &dh);
        ak = a_next;
        let (d, hn) = (dh.norm1(), hk.norm1());
        if !(d.is_finite() && hn.is_finite()) {
            return None;
        }
        if d <= 4.0 * f64::EPSILON * hn || hn == 0.0 {
            return Some((hk, it));
        }
    }
    None
}

struct Residual<const C: usize> {
    res: Small<C>,
    rel: f64,
    k: Small<C>,
    kden: Small<C>,
}

/// The DARE residual AᵀXA − X − AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q relative to its terms, and K.
fn residual<const C: usize>(
    a: &Small<C>,
    b: &Small<C>,
    q: &Small<C>,
    r: &Small<C>,
    x: &Small<C>,
) -> Residual<C> {
    let xa = x.mul(a);
    let atxa = a.tmul(&xa);
    let bxa = b.tmul(&xa);
    let kden = r.axpy(1.0, &b.tmul(&x.mul(b)));
    let k = SmallLu::new(&kden).solve(&bxa);
    let quad = bxa.tmul(&k);
    let res = atxa.axpy(-1.0, x).axpy(-1.0, &quad).axpy(1.0, q);
    let scale = atxa.norm_fro() + x.norm_fro() + quad.norm_fro() + q.norm_fro();
    Residual {
        rel: res.norm_fro() / scale.max(f64::MIN_POSITIVE),
        res: res.sym(),
        k,
        kden,
    }
}

/// D with Acᵀ D Ac − D + F = 0 by squared Smith iteration.
fn smith_stein<const C: usize>(ac: &Small<C>, f: &Small<C>) -> Option<Small<C>> {
    let mut y = *f;
    let mut p = *ac;
    for _ in 0..64 {
        let inc = p.tmul(&y.mul(&p));
        let ni = inc.norm_max();
        y = y.axpy(1.0, &inc);
        if !ni.is_finite() {
            return None;
        }
        if ni <= f64::EPSILON * y.norm_max() {
            return Some(y.sym());
        }
        p = p.mul(&p);
    }
    None
}

/// ‖M‖₂ from below by ten power-iteration steps on S = MᵀM (formed: on stack matrices
/// that is cheaper than two products per step), as the general path's estimate.
// Index loops over the stack arrays, as in linalg::small.
#[allow(clippy::needless_range_loop)]
fn norm2<const C: usize>(m: &Small<C>) -> f64 {
    let s = m.tmul(m);
    let c = s.r.min(C);
    let mut v = [0.0; C];
    for (i, vi) in v.iter_mut().enumerate().take(c) {
        *vi = 1.0 + (i as f64 + 1.0).sqrt() / c as f64;
    }
    let mut best2: f64 = 0.0;
    for _ in 0..10 {
        let mut w = [0.0; C];
        for i in 0..c {
            for j in 0..c {
                w[i] += s.d[i][j] * v[j];
            }
        }
        let nv2 = v[..c].iter().map(|x| x * x).sum::<f64>();
        let nw2 = w[..c].iter().map(|x| x * x).sum::<f64>();
        let wmax = w[..c].iter().fold(0.0f64, |a, x| a.max(x.abs()));
        if !(nv2 > 0.0 && wmax > 0.0 && nw2.is_finite()) {
            break;
        }
        // ‖Sv‖/‖v‖ never exceeds λ_max(S) = ‖M‖₂²; scaling by the largest entry keeps v
        // bounded without a square root per step.
        best2 = best2.max(nw2 / nv2);
        let inv = 1.0 / wmax;
        for i in 0..c {
            v[i] = w[i] * inv;
        }
    }
    let best = best2.sqrt().sqrt();
    best.max(m.norm_max())
}

impl<const C: usize> super::bounds::View for Small<C> {
    fn rows(&self) -> usize {
        self.r
    }
    fn cols(&self) -> usize {
        self.c
    }
    fn at(&self, i: usize, j: usize) -> f64 {
        self.d[i][j]
    }
}

/// The general path's bounds of ‖P(I)‖₂ and ‖P(D)‖₂ (truncated Smith sums), on stack
/// matrices.
#[allow(clippy::needless_range_loop)]
fn stein_pair<const C: usize>(ac: &Small<C>, d: &[f64]) -> Option<(f64, f64)> {
    let n = ac.r;
    let mut y1 = Small::<C>::eye(n);
    let mut y2 = Small::<C>::zeros(n, n);
    for i in 0..n {
        y2.d[i][i] = d[i];
    }
    let mut p = *ac;
    for _ in 0..super::bounds::MAX_DOUBLINGS {
        let t = p.norm_fro().powi(2);
        if !t.is_finite() {
            return None;
        }
        if t <= super::bounds::TAIL {
            let f = 1.0 / (1.0 - t);
            return Some((y1.norm_fro() * f, y2.norm_fro() * f));
        }
        y1 = y1.axpy(1.0, &p.tmul(&y1.mul(&p)));
        y2 = y2.axpy(1.0, &p.tmul(&y2.mul(&p)));
        p = p.mul(&p);
    }
    None
}

/// The general path's condition estimate and forward-error bound, on stack matrices.
fn bounds<const C: usize>(
    a: &Small<C>,
    b: &Small<C>,
    q: &Small<C>,
    g: &Small<C>,
    x: &Small<C>,
    cur: &Residual<C>,
    rcond: f64,
) -> super::bounds::Bounds {
    use super::bounds::{Bounds, Terms, condition_from, ferr_from, row_bounds};
    let ac = a.axpy(-1.0, &b.mul(&cur.k));
    let (mut r, mut t1, mut t2, mut t3) = ([0.0; C], [0.0; C], [0.0; C], [0.0; C]);
    let terms = Terms {
        kind: super::Kind::Dare,
        a,
        b,
        q,
        s: None,
        e: None,
        x,
        k: &cur.k,
        res: &cur.res,
        rcond,
    };
    row_bounds(&terms, &mut r, &mut t1, &mut t2, &mut t3);
    let Some((p_norm, pd_norm)) = stein_pair(&ac, &r[..a.r]) else {
        return Bounds::finite(f64::INFINITY, f64::INFINITY);
    };
    let nx = norm2(x);
    let condition = condition_from(
        p_norm,
        [
            q.norm_fro(),
            a.norm_fro(),
            g.norm_fro(),
            x.mul(&ac).norm_fro(),
            nx,
        ],
    );
    Bounds::finite(condition, ferr_from(1.0, a.r, pd_norm, nx))
}

/// 1 / (‖M‖₁ ‖M⁻¹‖₁) from the explicit inverse (exact, where the general path estimates).
fn rcond<const C: usize>(m: &Small<C>) -> f64 {
    let lu = SmallLu::new(m);
    let inv = lu.solve(&Small::<C>::eye(m.r));
    let v = 1.0 / (m.norm1() * inv.norm1());
    if v.is_finite() { v } else { 0.0 }
}

/// The robust DARE on validated, symmetric Q and R (R positive definite), S = 0, E = I;
/// `None` when anything fails (the general path then decides what to report).
pub(super) fn dare(
    a: MatRef<f64>,
    b: MatRef<f64>,
    q: MatRef<f64>,
    r: MatRef<f64>,
    warnings: Vec<String>,
) -> Option<Outcome> {
    if a.nrows().max(b.ncols()) <= 4 {
        dare_in::<4>(a, b, q, r, warnings)
    } else {
        dare_in::<CAP>(a, b, q, r, warnings)
    }
}

fn dare_in<const C: usize>(
    a: MatRef<f64>,
    b: MatRef<f64>,
    q: MatRef<f64>,
    r: MatRef<f64>,
    warnings: Vec<String>,
) -> Option<Outcome> {
    let (a, b) = (Small::<C>::from_mat(a)?, Small::<C>::from_mat(b)?);
    let (q, r) = (
        Small::<C>::from_mat(q)?.sym(),
        Small::<C>::from_mat(r)?.sym(),
    );
    let (n, m) = (a.r, b.c);
    // G = B R⁻¹ Bᵀ.
    let rinv = SmallLu::new(&r).solve(&Small::<C>::eye(m)).sym();
    let g = b.mul(&rinv).mul(&b.t()).sym();
    let (x, iterations) = sda(&a, &g, &q)?;
    let x0 = x;
    let mut x = x.sym();
    let unsym = {
        let mut d: f64 = 0.0;
        for i in 0..n {
            for j in 0..i {
                d = d.max((x0.d[i][j] - x0.d[j][i]).abs());
            }
        }
        d / x0.norm_max().max(f64::MIN_POSITIVE)
    };
    let mut cur = residual(&a, &b, &q, &r, &x);
    let mut refined = false;
    let mut steps = 0;
    while cur.rel > NEWTON_FROM && steps < MAX_NEWTON {
        steps += 1;
        let ac = a.axpy(-1.0, &b.mul(&cur.k));
        let Some(dx) = smith_stein(&ac, &cur.res) else {
            break;
        };
        let x1 = x.axpy(1.0, &dx).sym();
        let next = residual(&a, &b, &q, &r, &x1);
        if next.rel < cur.rel {
            (x, cur, refined) = (x1, next, true);
        } else {
            break;
        }
    }
    if !(cur.k.all_finite() && x.all_finite()) || cur.rel.is_nan() || cur.rel > MAX_REL_RESIDUAL {
        return None;
    }
    let ac = a.axpy(-1.0, &b.mul(&cur.k));
    let mut ev = [c64::new(0.0, 0.0); C];
    let count = eigenvalues(&ac, &mut ev)?;
    // Near the unit circle (the general path's threshold) the general path decides, and
    // refuses with the reason.
    let tau = super::threshold_from_norms(
        super::Kind::Dare,
        a.norm1().max(a.t().norm1()),
        g.norm1(),
        q.norm1(),
    );
    if ev[..count]
        .iter()
        .any(|z| z.norm().is_nan() || 1.0 - z.norm() < tau)
    {
        return None;
    }
    let rc = rcond(&cur.kden);
    let b_est = bounds(&a, &b, &q, &g, &x, &cur, rc);
    // A loose bound is sharpened by the general path's double-double step, from this X.
    if b_est.forward_error_bound > super::refine::DARE_SHARPEN_FROM {
        return Some(Outcome::Sharpen {
            x: x.to_mat(),
            iterations,
        });
    }
    Some(Outcome::Solved(Solution {
        x: x.to_mat(),
        k: cur.k.to_mat(),
        poles: ev[..count].to_vec(),
        report: Report {
            method: Method::Robust,
            rel_residual: cur.rel,
            symmetry: unsym,
            rcond: rc,
            condition: b_est.condition,
            forward_error_bound: b_est.forward_error_bound,
            iterations,
            refined,
            warnings,
        },
    }))
}
