//! Double-double matrix arithmetic for the residuals of refine.rs: products accumulated as
//! in Ogita, Rump and Oishi's Dot2 (an error-free two-product and two-sum per term, the
//! errors summed in a second double), so each entry of a product is as accurate as if
//! computed in twice the working precision: |error| ≤ ε|result| + γₙ² Σ|aᵢₖbₖⱼ|, about
//! ε² of the terms where they cancel.
//!
//! The two-product uses a fused multiply-add where the CPU has one (an AVX2 + FMA build of
//! the kernel, chosen at run time) and Dekker's splitting elsewhere: on the baseline
//! x86-64 target `f64::mul_add` is a library call. Both are exact, so the results agree
//! bit for bit. Inputs are finite and far from overflow (Riccati data that passed
//! validation); the splitting would overflow above 2⁹⁹⁶, which no such data reaches.

use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};

/// 2²⁷ + 1: Veltkamp's splitting constant for 53-bit significands.
const SPLIT: f64 = 134_217_729.0;

/// x = h + l with h holding the upper 26 bits, so that products of halves are exact.
#[inline(always)]
fn split(x: f64) -> (f64, f64) {
    let t = SPLIT * x;
    let h = t - (t - x);
    (h, x - h)
}

/// A matrix of unevaluated sums hi + lo, column-major.
#[derive(Clone, Debug)]
pub(super) struct DdMat {
    pub rows: usize,
    pub cols: usize,
    pub hi: Vec<f64>,
    pub lo: Vec<f64>,
}

impl DdMat {
    pub fn zeros(rows: usize, cols: usize) -> DdMat {
        DdMat {
            rows,
            cols,
            hi: vec![0.0; rows * cols],
            lo: vec![0.0; rows * cols],
        }
    }

    /// An exact copy of a double matrix (lo = 0), or of its transpose.
    pub fn of(m: MatRef<f64>, transpose: bool) -> DdMat {
        let (r, c) = if transpose {
            (m.ncols(), m.nrows())
        } else {
            (m.nrows(), m.ncols())
        };
        let mut d = DdMat::zeros(r, c);
        for j in 0..c {
            for i in 0..r {
                d.hi[i + j * r] = if transpose { m[(j, i)] } else { m[(i, j)] };
            }
        }
        d
    }

    /// The transpose (exact).
    pub fn t(&self) -> DdMat {
        let (r, c) = (self.rows, self.cols);
        let mut d = DdMat::zeros(c, r);
        for j in 0..c {
            for i in 0..r {
                d.hi[j + i * c] = self.hi[i + j * r];
                d.lo[j + i * c] = self.lo[i + j * r];
            }
        }
        d
    }

    /// self += s·m (s = ±1, exact), entry by entry in double-double.
    pub fn add(&mut self, m: &DdMat, s: f64) {
        for i in 0..self.hi.len() {
            let (h, e) = two_sum(self.hi[i], s * m.hi[i]);
            self.hi[i] = h;
            self.lo[i] += e + s * m.lo[i];
        }
        self.normalise();
    }

    /// Brings every lo below half an ulp of its hi (fast two-sum), so that hi is the
    /// entry rounded to double.
    pub fn normalise(&mut self) {
        for i in 0..self.hi.len() {
            let s = self.hi[i] + self.lo[i];
            let e = self.lo[i] - (s - self.hi[i]);
            self.hi[i] = s;
            self.lo[i] = e;
        }
    }

    /// Each entry rounded to double.
    pub fn round(&self) -> Mat<f64> {
        Mat::from_fn(self.rows, self.cols, |i, j| {
            let k = i + j * self.rows;
            self.hi[k] + self.lo[k]
        })
    }

    pub fn max_abs(&self) -> f64 {
        self.hi.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }
}

/// s + e = a + b exactly.
#[inline(always)]
pub(super) fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// acc += sign · a·b, a (r×k) and b (k×c) in double-double (a lo or b lo may be zero);
/// the products of the two lo parts (ε² of the terms) are dropped. With `upper`, only the
/// entries on and above the diagonal (a symmetric result's half).
pub(super) fn gemm_acc(acc: &mut DdMat, sign: f64, a: &DdMat, b: &DdMat, upper: bool) {
    debug_assert!(a.cols == b.rows && acc.rows == a.rows && acc.cols == b.cols);
    let (r, kk) = (a.rows, a.cols);
    // The splitting of a's hi, once; a sign folded into a (exact).
    let mut av = vec![0.0; r * kk];
    let mut ah = vec![0.0; r * kk];
    let mut al = vec![0.0; r * kk];
    let mut alo = vec![0.0; r * kk];
    for i in 0..r * kk {
        let v = sign * a.hi[i];
        av[i] = v;
        (ah[i], al[i]) = split(v);
        alo[i] = sign * a.lo[i];
    }
    // Exact operands (X, A, B as given) have no lo parts: their products are skipped.
    let lo = a.lo.iter().chain(&b.lo).any(|&v| v != 0.0);
    let a = Split {
        v: &av,
        h: &ah,
        l: &al,
        lo: &alo,
    };
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        #[target_feature(enable = "avx2,fma")]
        unsafe fn fast(acc: &mut DdMat, a: &Split, b: &DdMat, upper: bool, lo: bool) {
            if lo {
                columns::<true, true>(acc, a, b, upper);
            } else {
                columns::<true, false>(acc, a, b, upper);
            }
        }
        // SAFETY: the CPU has AVX2 and FMA (checked just above).
        unsafe { fast(acc, &a, b, upper, lo) };
        acc.normalise();
        return;
    }
    if lo {
        columns::<false, true>(acc, &a, b, upper);
    } else {
        columns::<false, false>(acc, &a, b, upper);
    }
    acc.normalise();
}

/// A left factor with its hi split (Dekker) once.
struct Split<'a> {
    v: &'a [f64],
    h: &'a [f64],
    l: &'a [f64],
    lo: &'a [f64],
}

/// The product's columns. `FMA`: the two-product's error by a fused multiply-add (one
/// instruction where the CPU has it) instead of Dekker's splitting; both are exact, so
/// the results are the same bit for bit. 4 × 4 blocks keep their accumulators in
/// registers across the sum over k (the loads, not the arithmetic, bound a column at a
/// time); the edges go a column at a time.
#[inline(always)]
fn columns<const FMA: bool, const LO: bool>(acc: &mut DdMat, a: &Split, b: &DdMat, upper: bool) {
    let (r, cols) = (acc.rows, b.cols);
    let full_cols = cols / 4 * 4;
    for j0 in (0..full_cols).step_by(4) {
        let rows = if upper { (j0 + 4).min(r) } else { r };
        let full_rows = rows / 4 * 4;
        for i0 in (0..full_rows).step_by(4) {
            block::<FMA, LO>(acc, a, b, i0, j0);
        }
        for j in j0..j0 + 4 {
            column::<FMA, LO>(acc, a, b, j, full_rows..rows);
        }
    }
    for j in full_cols..cols {
        let rows = if upper { (j + 1).min(r) } else { r };
        column::<FMA, LO>(acc, a, b, j, 0..rows);
    }
}

/// One term of a Dot2 sum: (s, c) += av·bv (+ the lo parts' products).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn term<const FMA: bool, const LO: bool>(
    s: &mut f64,
    c: &mut f64,
    av: f64,
    ah: f64,
    al: f64,
    alo: f64,
    bv: f64,
    (bh, bl): (f64, f64),
    blo: f64,
) {
    let p = av * bv;
    // The two-product: p + pe = av·bv exactly.
    let pe = if FMA {
        av.mul_add(bv, -p)
    } else {
        al * bl - (((p - ah * bh) - al * bh) - ah * bl)
    };
    let t = *s + p;
    let bb = t - *s;
    let q = (*s - (t - bb)) + (p - bb);
    *s = t;
    *c += if LO {
        q + pe + av * blo + alo * bv
    } else {
        q + pe
    };
}

/// Rows `rows` of column j.
#[inline(always)]
fn column<const FMA: bool, const LO: bool>(
    acc: &mut DdMat,
    a: &Split,
    b: &DdMat,
    j: usize,
    rows: std::ops::Range<usize>,
) {
    let (r, kk) = (acc.rows, b.rows);
    let s = &mut acc.hi[j * r + rows.start..j * r + rows.end];
    let c = &mut acc.lo[j * r + rows.start..j * r + rows.end];
    for k in 0..kk {
        let bv = b.hi[k + j * kk];
        let blo = b.lo[k + j * kk];
        let bs = split(bv);
        let col = k * r + rows.start..k * r + rows.end;
        let (av, ah, al, alo) = (
            &a.v[col.clone()],
            &a.h[col.clone()],
            &a.l[col.clone()],
            &a.lo[col],
        );
        for i in 0..s.len() {
            term::<FMA, LO>(
                &mut s[i], &mut c[i], av[i], ah[i], al[i], alo[i], bv, bs, blo,
            );
        }
    }
}

/// The 4 × 4 block at rows i0.., columns j0...
#[inline(always)]
fn block<const FMA: bool, const LO: bool>(
    acc: &mut DdMat,
    a: &Split,
    b: &DdMat,
    i0: usize,
    j0: usize,
) {
    let (r, kk) = (acc.rows, b.rows);
    let mut s = [[0.0f64; 4]; 4];
    let mut c = [[0.0f64; 4]; 4];
    for jj in 0..4 {
        let o = (j0 + jj) * r + i0;
        s[jj].copy_from_slice(&acc.hi[o..o + 4]);
        c[jj].copy_from_slice(&acc.lo[o..o + 4]);
    }
    for k in 0..kk {
        let o = k * r + i0;
        let av: [f64; 4] = a.v[o..o + 4].try_into().expect("4 rows");
        let ah: [f64; 4] = a.h[o..o + 4].try_into().expect("4 rows");
        let al: [f64; 4] = a.l[o..o + 4].try_into().expect("4 rows");
        let alo: [f64; 4] = a.lo[o..o + 4].try_into().expect("4 rows");
        for jj in 0..4 {
            let bi = k + (j0 + jj) * kk;
            let (bv, blo) = (b.hi[bi], b.lo[bi]);
            let bs = split(bv);
            for ii in 0..4 {
                term::<FMA, LO>(
                    &mut s[jj][ii],
                    &mut c[jj][ii],
                    av[ii],
                    ah[ii],
                    al[ii],
                    alo[ii],
                    bv,
                    bs,
                    blo,
                );
            }
        }
    }
    for jj in 0..4 {
        let o = (j0 + jj) * r + i0;
        acc.hi[o..o + 4].copy_from_slice(&s[jj]);
        acc.lo[o..o + 4].copy_from_slice(&c[jj]);
    }
}

/// The solution Y of M Y = W to about ε² (M, W in double-double): Y from M's LU in double,
/// then iterative refinement with the residual W − M Y in double-double, each step gaining
/// what κ(M)·ε allows, until the correction is below ε² of Y or stalls below ε^1.5 of it.
/// None when M is singular in double or the steps do not settle.
pub(super) fn solve_refined(m: &DdMat, w: &DdMat) -> Option<DdMat> {
    let lu = m.round().partial_piv_lu();
    let mut y = DdMat::of(lu.solve(w.round().as_ref()).as_ref(), false);
    if !y.hi.iter().all(|v| v.is_finite()) {
        return None;
    }
    let mut prev = f64::INFINITY;
    for _ in 0..8 {
        let mut r = w.clone();
        gemm_acc(&mut r, -1.0, m, &y, false);
        let c = lu.solve(r.round().as_ref());
        let c = DdMat::of(c.as_ref(), false);
        if !c.hi.iter().all(|v| v.is_finite()) {
            return None;
        }
        y.add(&c, 1.0);
        let (cn, yn) = (c.max_abs(), y.max_abs());
        if cn <= f64::EPSILON * f64::EPSILON * yn {
            return Some(y);
        }
        // Stalled where the residual's own accuracy (about κ(M)ε² of Y) stops it: Y is
        // kept when that is still far below ε.
        if cn > 0.5 * prev {
            return (cn <= f64::EPSILON * f64::EPSILON.sqrt() * yn).then_some(y);
        }
        prev = cn;
    }
    // Eight steps that each more than halve the correction and still do not settle: M is
    // too ill-conditioned for the residual to be trusted.
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_are_exact_where_double_rounds() {
        // (1 + 2⁻³⁰)² = 1 + 2⁻²⁹ + 2⁻⁶⁰: the last term is below ε of the rest.
        let e = 2f64.powi(-30);
        let one = |v: f64| DdMat::of(Mat::<f64>::from_fn(1, 1, |_, _| v).as_ref(), false);
        let mut acc = DdMat::zeros(1, 1);
        gemm_acc(&mut acc, 1.0, &one(1.0 + e), &one(1.0 + e), false);
        assert_eq!(acc.hi[0], 1.0 + 2.0 * e);
        assert_eq!(acc.lo[0], e * e);
        // A dot product that cancels to its last term: 10¹⁶·1 − 10¹⁶·1 + 1·2⁻⁶⁰.
        let a = DdMat::of(
            Mat::<f64>::from_fn(1, 3, |_, j| [1e16, -1e16, 1.0][j]).as_ref(),
            false,
        );
        let b = DdMat::of(
            Mat::<f64>::from_fn(3, 1, |i, _| [1.0 + e, 1.0 + e, e * e][i]).as_ref(),
            false,
        );
        let mut acc = DdMat::zeros(1, 1);
        gemm_acc(&mut acc, 1.0, &a, &b, false);
        assert_eq!(acc.hi[0] + acc.lo[0], e * e);
    }

    #[test]
    fn refinement_reaches_double_double() {
        // M = [[1, 1], [1, 1 + 2⁻²⁶]] (κ ≈ 2²⁸), W = M·y with y = [1/3, 1/7] in
        // double-double: the refined Y has both entries to κε² (W's own rounding), where a
        // solve in double is κε ≈ 3·10⁻⁸ off.
        let h = 2f64.powi(-26);
        let m = DdMat::of(
            Mat::<f64>::from_fn(2, 2, |i, j| if i == 1 && j == 1 { 1.0 + h } else { 1.0 }).as_ref(),
            false,
        );
        let y = |v: f64| {
            let hi = 1.0 / v;
            (hi, (-hi).mul_add(v, 1.0) / v)
        };
        let (y0, y1) = (y(3.0), y(7.0));
        let mut yd = DdMat::zeros(2, 1);
        (yd.hi[0], yd.lo[0], yd.hi[1], yd.lo[1]) = (y0.0, y0.1, y1.0, y1.1);
        let mut w = DdMat::zeros(2, 1);
        gemm_acc(&mut w, 1.0, &m, &yd, false);
        let got = solve_refined(&m, &w).unwrap();
        for i in 0..2 {
            let diff = (got.hi[i] - yd.hi[i]) + (got.lo[i] - yd.lo[i]);
            assert!(diff.abs() < 1e-22, "entry {i}: {diff:e}");
        }
    }
}
