//! The condition of a Riccati equation and a forward-error bound on its computed solution
//! (the quantities SLICOT's SB02QD and SB02SD estimate; defined and computed here in the
//! spectral norm, see docs/riccati.md).
//!
//! Perturbing the data of the (reduced) equation by ΔQ, ΔA, ΔG moves the stabilising X by
//! ΔX = P(ΔQ) + Θ(ΔA) − Π(ΔG) to first order, where P is the inverse of the closed-loop
//! Stein operator Z ↦ Z − ÃᵀZÃ (DARE) or the negated inverse of the Lyapunov operator
//! Z ↦ ÃᵀZ + ZÃ (CARE), Ã = E⁻¹(A − BK) the closed loop, and
//! - DARE: Θ(Z) = P(ZᵀM + MᵀZ), Π(Z) = P(MᵀZM) with M = XÃ;
//! - CARE: Θ(Z) = P(ZᵀX + XZ), Π(Z) = P(XZX), M = X.
//!
//! P is a positive map (P(W) = Σ (Ãᵀ)ʲ W Ãʲ or ∫ e^{Ãᵀt} W e^{Ãt} dt), so its norm
//! induced by the spectral norm is ‖P(I)‖₂ (Russo–Dye), and ‖Θ‖₂ ≤ 2‖P‖‖M‖,
//! ‖Π‖₂ ≤ ‖P‖‖M‖². One solve, with the right-hand side I, therefore gives the condition
//! κ = ‖P‖(‖Q‖ + 2‖A‖‖M‖ + ‖G‖‖M‖²)/‖X‖ (Byers' 1985 bound for the CARE, its analogue
//! for the DARE: an upper bound of the sharper Kenney–Hewer condition that SLICOT
//! estimates with three operator-norm estimates), and the first-order forward-error bound
//! ‖X − X̂‖₂/‖X̂‖₂ ≤ ‖E⁻¹‖² ‖P‖ (‖F(X̂)‖ + e)/‖X̂‖₂, with F(X̂) the computed residual and e a
//! bound on the rounding error committed in computing it.
//!
//! Where the residual is known in double-double (refine.rs), the bound is sharpened
//! to twice the next Newton correction (see [`estimate`]).
//!
//! Both err on the safe side and cost a few matrix products: every factor of a numerator
//! is bounded from above by a Frobenius norm (‖M‖₂ ≤ ‖M‖_F), ‖X‖₂ from below by power
//! iteration.

use super::{Kind, Problem, Reduced};
use crate::linalg::{self, gemm, norm_fro};
use faer::{Accum, Mat, MatMut, MatRef};

/// What [`estimate`] returns: the condition estimate and the forward-error bound.
pub(super) struct Bounds {
    pub condition: f64,
    pub forward_error_bound: f64,
}

/// Most doubling steps of the truncated Smith sums.
pub(super) const MAX_DOUBLINGS: usize = 64;

/// The truncation point of the Smith sums: once ‖Ã^(2ᵏ)‖_F² ≤ this, the tail is bounded
/// by the factor 1/(1 − it) instead of being summed.
pub(super) const TAIL: f64 = 0.5;

/// Upper bounds of ‖P(I)‖₂ and ‖P(D)‖₂ (D diagonal, given by its diagonal `d`) for the
/// Stein map P(W) = Σⱼ (Ãᵀ)ʲ W Ãʲ, and with `f` of ‖P(F)‖₂: the squared Smith sums
/// Y = Σ_{j<2ᵏ} (Ãʲ)ᵀ W Ãʲ are stopped once t = ‖Ã^(2ᵏ)‖_F² ≤ [`TAIL`], and since
/// P(W) = Y + (Ã^(2ᵏ))ᵀ P(W) Ã^(2ᵏ), ‖P(W)‖₂ ≤ ‖Y‖_F/(1 − t) for any W. None when the
/// powers do not decay (the closed loop is not stable) or overflow.
fn stein_pair(ac: MatRef<f64>, d: &[f64], f: Option<&Mat<f64>>) -> Option<(f64, f64, Option<f64>)> {
    let n = ac.nrows();
    let mut ys = vec![
        Mat::<f64>::identity(n, n),
        Mat::<f64>::from_fn(n, n, |i, j| if i == j { d[i] } else { 0.0 }),
    ];
    ys.extend(f.cloned());
    let mut p = ac.to_owned();
    // Buffers allocated once (the doubling's own style).
    let (mut yp, mut inc, mut p2) = (
        Mat::<f64>::zeros(n, n),
        Mat::<f64>::zeros(n, n),
        Mat::<f64>::zeros(n, n),
    );
    for step in 0..MAX_DOUBLINGS {
        let t = norm_fro(p.as_ref()).powi(2);
        if !t.is_finite() {
            return None;
        }
        if t <= TAIL {
            let bound = |y: &Mat<f64>| norm_fro(y.as_ref()) / (1.0 - t);
            return Some((bound(&ys[0]), bound(&ys[1]), ys.get(2).map(bound)));
        }
        for (i, y) in ys.iter_mut().enumerate() {
            match (step, i) {
                // Y₁ = I and Y₂ = D: the first terms are PᵀP and PᵀDP, one product each.
                (0, 0) => mul(inc.as_mut(), p.transpose(), p.as_ref()),
                (0, 1) => {
                    let dp = Mat::<f64>::from_fn(n, n, |i, j| d[i] * p[(i, j)]);
                    mul(inc.as_mut(), p.transpose(), dp.as_ref());
                }
                _ => {
                    mul(yp.as_mut(), y.as_ref(), p.as_ref());
                    mul(inc.as_mut(), p.transpose(), yp.as_ref());
                }
            }
            *y += &inc;
        }
        mul(p2.as_mut(), p.as_ref(), p.as_ref());
        std::mem::swap(&mut p, &mut p2);
    }
    None
}

/// dst = a b: the allocation-free kernel for small matrices, faer's parallel product from
/// n = 32 on (where two threads pay for themselves).
fn mul(dst: MatMut<f64>, a: MatRef<f64>, b: MatRef<f64>) {
    if a.nrows() >= 32 {
        faer::linalg::matmul::matmul(
            dst,
            Accum::Replace,
            a,
            b,
            1.0,
            faer::get_global_parallelism(),
        );
    } else {
        gemm(dst, Accum::Replace, a, b);
    }
}

/// Upper bounds ‖Z‖_F of ‖P(I)‖₂ and ‖P(D)‖₂ for the Lyapunov map: P(W) = Z solves
/// ÃᵀZ + ZÃ + W = 0 (Bartels–Stewart, one pair of Schur forms); with `f`, also ‖P(F)‖_F.
fn lyap_pair(ac: MatRef<f64>, d: &[f64], f: Option<&Mat<f64>>) -> Option<(f64, f64, Option<f64>)> {
    let n = ac.nrows();
    let eye = Mat::<f64>::identity(n, n);
    let dm = Mat::<f64>::from_fn(n, n, |i, j| if i == j { d[i] } else { 0.0 });
    let mut rhs = vec![eye.as_ref(), dm.as_ref()];
    rhs.extend(f.map(|f| f.as_ref()));
    let z = linalg::lyap_many(ac.transpose(), &rhs).ok()?;
    let third = z.get(2).map(|m| norm_fro(m.as_ref()));
    Some((norm_fro(z[0].as_ref()), norm_fro(z[1].as_ref()), third))
}

/// ‖M‖₂ from below: ten power-iteration steps on MᵀM (‖M v‖ for a unit v never exceeds
/// ‖M‖₂), at least max |mᵢⱼ|.
fn norm2_est(m: MatRef<f64>) -> f64 {
    let (r, c) = (m.nrows(), m.ncols());
    if r == 0 || c == 0 {
        return 0.0;
    }
    // A start vector with no special symmetry, so it is not orthogonal to the top singular
    // vector of the structured matrices the collections contain.
    let mut v = Mat::<f64>::from_fn(c, 1, |i, _| 1.0 + (i as f64 + 1.0).sqrt() / c as f64);
    let mut mv = Mat::<f64>::zeros(r, 1);
    let mut best: f64 = 0.0;
    for _ in 0..10 {
        let nv = v.norm_l2();
        if !(nv > 0.0 && nv.is_finite()) {
            break;
        }
        v *= faer::Scale(1.0 / nv);
        gemm(mv.as_mut(), Accum::Replace, m, v.as_ref());
        best = best.max(mv.norm_l2());
        gemm(v.as_mut(), Accum::Replace, m.transpose(), mv.as_ref());
    }
    best.max(linalg::norm_max(m))
}

/// The data [`estimate`] needs: the original equation and its reduced form (S eliminated,
/// E moved into A and B).
pub(super) struct Parts<'a> {
    pub a: MatRef<'a, f64>,
    pub b: MatRef<'a, f64>,
    pub q: MatRef<'a, f64>,
    pub s: Option<MatRef<'a, f64>>,
    pub e: Option<MatRef<'a, f64>>,
    pub e_inv: Option<MatRef<'a, f64>>,
    pub red_a: MatRef<'a, f64>,
    pub red_q: MatRef<'a, f64>,
    pub red_g: MatRef<'a, f64>,
}

impl<'a> Parts<'a> {
    /// The parts of a problem and its reduction.
    pub(super) fn of(p: &'a Problem, red: &'a Reduced) -> Self {
        Parts {
            a: p.a.as_ref(),
            b: p.b.as_ref(),
            q: p.q.as_ref(),
            s: p.s.as_ref().map(|m| m.as_ref()),
            e: p.e.as_ref().map(|m| m.as_ref()),
            e_inv: red.e_inv.as_ref().map(|m| m.as_ref()),
            red_a: red.a.as_ref(),
            red_q: red.q.as_ref(),
            red_g: red.g.as_ref(),
        }
    }
}

/// Entry access shared by heap and stack matrices, so that both paths compute the same
/// bounds with the same code.
pub(super) trait View {
    fn rows(&self) -> usize;
    fn cols(&self) -> usize;
    fn at(&self, i: usize, j: usize) -> f64;
}

impl View for MatRef<'_, f64> {
    fn rows(&self) -> usize {
        self.nrows()
    }
    fn cols(&self) -> usize {
        self.ncols()
    }
    fn at(&self, i: usize, j: usize) -> f64 {
        self[(i, j)]
    }
}

/// out = |M| v (or |M|ᵀ v).
fn abs_mv<V: View>(m: &V, transpose: bool, v: &[f64], out: &mut [f64]) {
    let (r, c) = if transpose {
        (m.cols(), m.rows())
    } else {
        (m.rows(), m.cols())
    };
    for (i, o) in out.iter_mut().enumerate().take(r) {
        let mut s = 0.0;
        for (j, vj) in v.iter().enumerate().take(c) {
            let e = if transpose { m.at(j, i) } else { m.at(i, j) };
            s += e.abs() * vj;
        }
        *o = s;
    }
}

/// The largest |mᵢⱼ| of each row.
fn row_max<V: View>(m: &V, out: &mut [f64]) {
    for (i, o) in out.iter_mut().enumerate().take(m.rows()) {
        *o = (0..m.cols()).map(|j| m.at(i, j).abs()).fold(0.0, f64::max);
    }
}

/// The data of [`row_bounds`].
pub(super) struct Terms<'a, V: View> {
    pub kind: Kind,
    pub a: &'a V,
    pub b: &'a V,
    pub q: &'a V,
    pub s: Option<&'a V>,
    pub e: Option<&'a V>,
    pub x: &'a V,
    pub k: &'a V,
    pub res: &'a V,
    /// Reciprocal condition of the matrix inverted in the gain.
    pub rcond: f64,
}

/// Bounds rᵢ with |F(X̂) − F̂|ᵢⱼ + |F̂|ᵢⱼ ≤ min(rᵢ, rⱼ) ≤ √(rᵢ rⱼ): the computed residual F̂
/// plus the rounding committed in computing it, row by row. Each product of the
/// equation's terms is off by at most (inner dimension + 4)·ε times the product of its
/// factors' absolute values; the term through the gain also carries the inversion's
/// 1/rcond. Row maxima of such products are bounded through matrix-vector products with
/// the row maxima of the last factor: O(n²) work. `out` has n entries, `t1`, `t2`, `t3`
/// max(n, m) each.
pub(super) fn row_bounds<V: View>(
    t: &Terms<V>,
    out: &mut [f64],
    t1: &mut [f64],
    t2: &mut [f64],
    t3: &mut [f64],
) {
    let n = t.a.rows();
    let m = t.b.cols();
    let eps = f64::EPSILON;
    let lin = (n as f64 + 4.0) * eps;
    let quad = (2.0 * n as f64 + m as f64 + 4.0) * eps / t.rcond.max(f64::MIN_POSITIVE);
    // |F̂| and the Q term.
    row_max(t.res, out);
    row_max(t.q, t1);
    for i in 0..n {
        out[i] += 4.0 * eps * t1[i];
    }
    // The terms linear in X: DARE AᵀXA and EᵀXE (or X), CARE AᵀXE + EᵀXA (E = I: AᵀX + XA).
    let pairs: [(&V, Option<&V>); 2] = match t.kind {
        Kind::Dare => [(t.a, Some(t.a)), (t.e.unwrap_or(t.x), t.e)],
        Kind::Care => [(t.a, t.e), (t.e.unwrap_or(t.x), Some(t.a))],
    };
    for (left, right) in pairs {
        // Row maxima of |left|ᵀ |X| |right|: |left|ᵀ (|X| (row maxima of |right|)).
        match right {
            Some(r) => row_max(r, t1),
            None => t1[..n].iter_mut().for_each(|v| *v = 1.0),
        }
        abs_mv(t.x, false, &t1[..n], t2);
        if t.kind == Kind::Dare && t.e.is_none() && std::ptr::eq(left, t.x) {
            // EᵀXE with E = I is X itself: no product, only the subtraction's rounding.
            row_max(t.x, t3);
        } else if t.kind == Kind::Care && t.e.is_none() && std::ptr::eq(left, t.x) {
            // XA: rows of |X| times the row maxima of |A|.
            t3[..n].copy_from_slice(&t2[..n]);
        } else {
            abs_mv(left, true, &t2[..n], t3);
        }
        for i in 0..n {
            out[i] += lin * t3[i];
        }
    }
    // The term through the gain, (BᵀX(A or E) + Sᵀ)ᵀ K: |A or E|ᵀ |X| |B| (row maxima of
    // |K|), plus |S| (row maxima of |K|).
    row_max(t.k, t1);
    abs_mv(t.b, false, &t1[..m], t2);
    abs_mv(t.x, false, &t2[..n], t3);
    let right = match t.kind {
        Kind::Dare => Some(t.a),
        Kind::Care => t.e,
    };
    match right {
        Some(r) => abs_mv(r, true, &t3[..n], t2),
        None => t2[..n].copy_from_slice(&t3[..n]),
    }
    if let Some(s) = t.s {
        abs_mv(s, false, &t1[..m], t3);
        for i in 0..n {
            t2[i] += t3[i];
        }
    }
    for i in 0..n {
        out[i] += quad * t2[i];
    }
}

/// The condition estimate and the forward-error bound of the stabilising solution `x`,
/// with gain `k`, computed residual `res` and the reciprocal condition `rcond` of the
/// matrix inverted in the gain. Infinite when a solve fails.
///
/// `res_dd`, the residual of `x` evaluated in double-double (refine.rs), allows the
/// sharper figure 2‖P(F)‖/‖X‖ — twice the next Newton correction, F being known to about
/// ε² of the terms — plus 2nε times the first-order bound for the rounding of that
/// evaluation; the smaller of the two figures is reported.
pub(super) fn estimate(
    kind: Kind,
    p: &Parts,
    x: &Mat<f64>,
    k: &Mat<f64>,
    res: &Mat<f64>,
    rcond: f64,
    res_dd: Option<&Mat<f64>>,
) -> Bounds {
    let n = x.nrows();
    if n == 0 {
        return Bounds {
            condition: 0.0,
            forward_error_bound: 0.0,
        };
    }
    // The reduced closed loop Ã = E⁻¹(A − BK) and solution X̃ = EᵀXE.
    let ac = p.a - p.b * k;
    let (ac, xt) = match (p.e_inv, p.e) {
        (Some(ei), Some(e)) => (ei * &ac, e.transpose() * x * e),
        _ => (ac, x.clone()),
    };
    let w = n.max(p.b.ncols());
    let (mut r, mut t1, mut t2, mut t3) = (vec![0.0; n], vec![0.0; w], vec![0.0; w], vec![0.0; w]);
    let terms = Terms {
        kind,
        a: &p.a,
        b: &p.b,
        q: &p.q,
        s: p.s.as_ref(),
        e: p.e.as_ref(),
        x: &x.as_ref(),
        k: &k.as_ref(),
        res: &res.as_ref(),
        rcond,
    };
    row_bounds(&terms, &mut r, &mut t1, &mut t2, &mut t3);
    let pair = match kind {
        Kind::Dare => stein_pair(ac.as_ref(), &r, res_dd),
        Kind::Care => lyap_pair(ac.as_ref(), &r, res_dd),
    };
    let Some((p_norm, pd_norm, pf_norm)) = pair else {
        return Bounds::finite(f64::INFINITY, f64::INFINITY);
    };
    let m_norm = match kind {
        Kind::Dare => norm_fro((&xt * &ac).as_ref()),
        Kind::Care => norm_fro(xt.as_ref()),
    };
    let condition = condition_from(
        p_norm,
        [
            norm_fro(p.red_q),
            norm_fro(p.red_a),
            norm_fro(p.red_g),
            m_norm,
            norm2_est(xt.as_ref()),
        ],
    );
    let ei2 = p.e_inv.map_or(1.0, |ei| norm_fro(ei).powi(2));
    let x_norm = norm2_est(x.as_ref());
    let mut forward_error_bound = ferr_from(ei2, n, pd_norm, x_norm);
    if let Some(pf) = pf_norm {
        // Twice the Newton correction: Kantorovich's bound on the distance to the solution
        // from a point whose Newton step is that long. The double-double residual's own
        // error, γₙ² of the terms where the majorant counts γₙ, adds 2nε of it.
        let sharp = 2.0 * ei2 * pf / x_norm.max(f64::MIN_POSITIVE)
            + 2.0 * n as f64 * f64::EPSILON * forward_error_bound;
        forward_error_bound = forward_error_bound.min(sharp);
    }
    Bounds::finite(condition, forward_error_bound)
}

impl Bounds {
    /// Both figures, or both infinite when either is not finite.
    pub(super) fn finite(condition: f64, forward_error_bound: f64) -> Bounds {
        if condition.is_finite() && forward_error_bound.is_finite() {
            Bounds {
                condition,
                forward_error_bound,
            }
        } else {
            Bounds {
                condition: f64::INFINITY,
                forward_error_bound: f64::INFINITY,
            }
        }
    }
}

/// κ = ‖P‖(‖Q‖ + 2‖A‖‖M‖ + ‖G‖‖M‖²)/‖X‖ from ‖P‖ and [‖Q‖, ‖A‖, ‖G‖, ‖M‖, ‖X‖].
pub(super) fn condition_from(p_norm: f64, [q, a, g, m, x]: [f64; 5]) -> f64 {
    p_norm * (q + 2.0 * a * m + g * m * m) / x.max(f64::MIN_POSITIVE)
}

/// The first-order bound ‖E⁻¹‖² · n ‖P(D)‖ / ‖X̂‖: the true residual F satisfies
/// |Fᵢⱼ| ≤ √(dᵢdⱼ), so F = D^½ Z D^½ with |Zᵢⱼ| ≤ 1, ‖Z‖₂ ≤ n, −nD ≤ F ≤ nD, and P, a
/// positive map, gives ‖P(F)‖₂ ≤ n‖P(D)‖₂.
pub(super) fn ferr_from(ei2: f64, n: usize, pd_norm: f64, x_norm: f64) -> f64 {
    ei2 * n as f64 * pd_norm / x_norm.max(f64::MIN_POSITIVE)
}
