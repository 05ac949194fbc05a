//! Matrix exponential by scaling and squaring with Padé approximants.
//!
//! N. J. Higham, "The scaling and squaring method for the matrix exponential revisited",
//! SIAM J. Matrix Anal. Appl. 26(4), 2005: the degree m ∈ {3, 5, 7, 9, 13} and the number
//! of squarings are chosen from the 1-norm so that the backward error is below the unit
//! roundoff in exact arithmetic.
//!
//! [`expm_zoh`] evaluates the same algorithm on the block matrix [[A, B], [0, 0]]·T without
//! forming it: every polynomial in that matrix is [[p(A), q(A)B], [0, p(0) I]], so only
//! n×n products and one n×m product are needed.

use super::{LuInPlace, gemm, norm1};
use crate::error::{ModelError, Result};
use faer::{Accum, Mat, MatMut, MatRef};

/// θ_m of Higham (2005), table 2.3: the largest ‖A‖₁ for which r_m needs no scaling.
const THETA: [(usize, f64); 5] = [
    (3, 1.495585217958292e-2),
    (5, 2.53939833006323e-1),
    (7, 9.504178996162932e-1),
    (9, 2.097847961257068e0),
    (13, 5.371920351148152e0),
];

/// Coefficients of the [m/m] Padé approximant of exp, up to a common factor:
/// c_j = (2m − j)! m! / ((2m)! j! (m − j)!).
fn pade_coefficients(m: usize) -> Vec<f64> {
    let mut c = vec![1.0; m + 1];
    for j in 1..=m {
        c[j] = c[j - 1] * (m - j + 1) as f64 / (j * (2 * m - j + 1)) as f64;
    }
    c
}

/// Padé degree and number of squarings for a matrix of 1-norm `nrm`.
fn choose(nrm: f64) -> (usize, i32) {
    for &(m, theta) in &THETA[..4] {
        if nrm <= theta {
            return (m, 0);
        }
    }
    let theta13 = THETA[4].1;
    let s = if nrm > theta13 {
        (nrm / theta13).log2().ceil() as i32
    } else {
        0
    };
    (13, s)
}

fn check(a: MatRef<f64>) -> Result<()> {
    if a.ncols() != a.nrows() {
        return Err(ModelError::Shape {
            name: "expm argument",
            expected: "square".into(),
            rows: a.nrows(),
            cols: a.ncols(),
        });
    }
    if !super::all_finite(a) {
        return Err(ModelError::Numerical(
            "expm of a matrix with NaN/Inf entries".into(),
        ));
    }
    Ok(())
}

/// The matrix exponential e^A of a square matrix.
///
/// ```
/// use tiller::linalg::{expm, from_rows};
/// let a = from_rows(&[vec![0.0, 1.0], vec![0.0, 0.0]]).unwrap();
/// let e = expm(a.as_ref()).unwrap();
/// assert!((e[(0, 1)] - 1.0).abs() < 1e-15);
/// ```
pub fn expm(a: MatRef<f64>) -> Result<Mat<f64>> {
    check(a)?;
    let n = a.nrows();
    if n == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    let (phi, _) = scaled_pade(a, None, 1.0)?;
    Ok(phi)
}

/// Φ = e^{AT} and Γ = ∫₀ᵀ e^{Aτ} dτ B: the blocks of exp([[A, B], [0, 0]]·T), computed with
/// the Padé degree and squarings that A·T alone needs (the B block enters linearly, so its
/// relative backward error is that of the A block; see the module notes).
pub fn expm_zoh(a: MatRef<f64>, b: MatRef<f64>, t: f64) -> Result<(Mat<f64>, Mat<f64>)> {
    check(a)?;
    let (n, m) = (a.nrows(), b.ncols());
    if b.nrows() != n {
        return Err(ModelError::Shape {
            name: "B",
            expected: format!("{n} rows"),
            rows: b.nrows(),
            cols: m,
        });
    }
    if !super::all_finite(b) || !t.is_finite() {
        return Err(ModelError::Numerical(
            "expm_zoh with NaN/Inf entries".into(),
        ));
    }
    if n == 0 {
        return Ok((Mat::zeros(0, 0), Mat::zeros(0, m)));
    }
    let (phi, gamma) = scaled_pade(a, Some(b), t)?;
    Ok((phi, gamma.expect("a B block was given")))
}

/// Every buffer of one scaling-and-squaring evaluation for an n×n A and n×m B.
struct Work {
    n: usize,
    m: usize,
    ah: Mat<f64>,
    w: Mat<f64>,
    v: Mat<f64>,
    t1: Mat<f64>,
    /// A², A⁴, A⁶, A⁸ (as far as the degree needs).
    pows: [Mat<f64>; 4],
    bh: Mat<f64>,
    g: Mat<f64>,
    gspare: Mat<f64>,
    lu: LuInPlace,
}

impl Work {
    fn new(n: usize, m: usize) -> Work {
        let sq = || Mat::<f64>::zeros(n, n);
        Work {
            n,
            m,
            ah: sq(),
            w: sq(),
            v: sq(),
            t1: sq(),
            pows: [sq(), sq(), sq(), sq()],
            bh: Mat::zeros(n, m),
            g: Mat::zeros(n, m),
            gspare: Mat::zeros(n, m),
            lu: LuInPlace::new(n, n.max(m)),
        }
    }
}

/// Largest n whose buffers are kept between calls (16 n×n buffers: 2 MiB at n = 128).
/// Reuse matters for repeated c2d of small and medium models, where allocation, zeroing
/// and page faults otherwise cost as much as the products; beyond this the products
/// dominate.
const CACHE_MAX_N: usize = 128;

thread_local! {
    static WORK: core::cell::RefCell<Option<Work>> = const { core::cell::RefCell::new(None) };
}

/// Scaling and squaring on X = [[A, B], [0, 0]]·t (B optional), in buffers reused from the
/// previous call on this thread when the sizes match.
///
/// Every polynomial in X is [[p(A), q(A)B], [0, p(0) I]], so with U = X W(X) and V = V(X),
/// (V − U)⁻¹(V + U) = [[Q⁻¹ P, Q⁻¹ 2 W B], [0, I]] where Q = V_A − A W, P = V_A + A W; and
/// [[Φ, Γ], [0, I]]² = [[Φ², ΦΓ + Γ], [0, I]].
fn scaled_pade(
    a: MatRef<f64>,
    b: Option<MatRef<f64>>,
    t: f64,
) -> Result<(Mat<f64>, Option<Mat<f64>>)> {
    let n = a.nrows();
    let m = b.map_or(0, |b| b.ncols());
    let mut work = WORK
        .with(|c| c.borrow_mut().take())
        .filter(|w| w.n == n && w.m == m)
        .unwrap_or_else(|| Work::new(n, m));
    let out = evaluate(&mut work, a, b, t);
    if n <= CACHE_MAX_N {
        WORK.with(|c| *c.borrow_mut() = Some(work));
    }
    out
}

fn evaluate(
    wk: &mut Work,
    a: MatRef<f64>,
    b: Option<MatRef<f64>>,
    t: f64,
) -> Result<(Mat<f64>, Option<Mat<f64>>)> {
    let n = a.nrows();
    let (deg, s) = choose(norm1(a) * t.abs());
    // Scaling by a power of two is exact.
    let h = t * 2f64.powi(-s);
    scale_into(wk.ah.as_mut(), h, a);
    pade_parts(&wk.ah, deg, &mut wk.pows, &mut wk.w, &mut wk.v, &mut wk.t1);
    // t1 = A W; Q = V − A W goes into t1, P = V + A W into v.
    gemm(
        wk.t1.as_mut(),
        Accum::Replace,
        wk.ah.as_ref(),
        wk.w.as_ref(),
    );
    for j in 0..n {
        let (q, p) = (wk.t1.col_as_slice_mut(j), wk.v.col_as_slice_mut(j));
        for (qi, pi) in q.iter_mut().zip(p.iter_mut()) {
            let au = *qi;
            *qi = *pi - au;
            *pi += au;
        }
    }
    // Higham's choice of degree keeps Q well conditioned; a vanishing pivot only arises
    // from overflow or NaN.
    let piv = wk.lu.factor(wk.t1.as_mut());
    if piv.is_nan() || piv <= f64::EPSILON {
        return Err(ModelError::Singular(format!(
            "the Padé denominator of expm is singular to working precision (smallest relative pivot {piv:.3e})"
        )));
    }
    wk.lu.solve(wk.t1.as_ref(), wk.v.as_mut());
    if let Some(b) = b {
        // Γ₀ = Q⁻¹ 2 W (h B).
        scale_into(wk.bh.as_mut(), 2.0 * h, b);
        gemm(wk.g.as_mut(), Accum::Replace, wk.w.as_ref(), wk.bh.as_ref());
        wk.lu.solve(wk.t1.as_ref(), wk.g.as_mut());
    }
    // Φ lives in v; squarings alternate between v and the spare buffer ah.
    for _ in 0..s {
        if b.is_some() {
            wk.gspare.copy_from(&wk.g);
            gemm(wk.gspare.as_mut(), Accum::Add, wk.v.as_ref(), wk.g.as_ref());
            std::mem::swap(&mut wk.g, &mut wk.gspare);
        }
        gemm(wk.ah.as_mut(), Accum::Replace, wk.v.as_ref(), wk.v.as_ref());
        std::mem::swap(&mut wk.v, &mut wk.ah);
    }
    Ok((wk.v.clone(), b.map(|_| wk.g.clone())))
}

/// dst = s·a.
fn scale_into(mut dst: MatMut<f64>, s: f64, a: MatRef<f64>) {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            dst[(i, j)] = s * a[(i, j)];
        }
    }
}

/// W and V of r_m(A) = (V − AW)⁻¹ (V + AW) into `w` and `v` (`pows` receives the even
/// powers, `t` is scratch): the odd part of the Padé numerator is A·W(A) and V(A) is its
/// even part.
fn pade_parts(
    a: &Mat<f64>,
    m: usize,
    pows: &mut [Mat<f64>; 4],
    w: &mut Mat<f64>,
    v: &mut Mat<f64>,
    t: &mut Mat<f64>,
) {
    let c = pade_coefficients(m);
    // Even powers A^2, A^4, ... as far as the degree needs (A^6 for m = 13, A^(m-1) else).
    let top = if m == 13 { 3 } else { m / 2 };
    gemm(pows[0].as_mut(), Accum::Replace, a.as_ref(), a.as_ref());
    for k in 1..top {
        let (lo, hi) = pows.split_at_mut(k);
        gemm(
            hi[0].as_mut(),
            Accum::Replace,
            lo[k - 1].as_ref(),
            lo[0].as_ref(),
        );
    }
    if m == 13 {
        let (a2, a4, a6) = (&pows[0], &pows[1], &pows[2]);
        lin(t, &[(c[13], a6), (c[11], a4), (c[9], a2)], 0.0);
        lin(w, &[(c[7], a6), (c[5], a4), (c[3], a2)], c[1]);
        gemm(w.as_mut(), Accum::Add, a6.as_ref(), t.as_ref());
        lin(t, &[(c[12], a6), (c[10], a4), (c[8], a2)], 0.0);
        lin(v, &[(c[6], a6), (c[4], a4), (c[2], a2)], c[0]);
        gemm(v.as_mut(), Accum::Add, a6.as_ref(), t.as_ref());
    } else {
        let odd: Vec<(f64, &Mat<f64>)> =
            (1..=m / 2).map(|k| (c[2 * k + 1], &pows[k - 1])).collect();
        let even: Vec<(f64, &Mat<f64>)> = (1..=m / 2).map(|k| (c[2 * k], &pows[k - 1])).collect();
        lin(w, &odd, c[1]);
        lin(v, &even, c[0]);
    }
}

/// dst = Σ c_k M_k + d·I, by contiguous columns so that it vectorises.
fn lin(dst: &mut Mat<f64>, terms: &[(f64, &Mat<f64>)], d: f64) {
    for j in 0..dst.ncols() {
        let col = dst.col_as_slice_mut(j);
        col.fill(0.0);
        for &(ck, mk) in terms {
            for (x, y) in col.iter_mut().zip(mk.col_as_slice(j)) {
                *x += ck * y;
            }
        }
        col[j] += d;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::{block2, from_rows, norm_max};

    #[test]
    fn coefficients_match_higham_table() {
        // Higham (2005) lists b = [120, 60, 12, 1] for m = 3 (same up to the factor 120).
        let c = pade_coefficients(3);
        let b: Vec<f64> = c.iter().map(|x| x * 120.0).collect();
        for (x, y) in b.iter().zip([120.0, 60.0, 12.0, 1.0]) {
            assert!((x - y).abs() < 1e-12);
        }
    }

    #[test]
    fn rotation_generator() {
        // exp([[0, -t], [t, 0]]) = [[cos t, -sin t], [sin t, cos t]], for every Padé degree.
        for t in [1e-3, 0.1, 0.9, 2.0, 5.0, 40.0] {
            let a = from_rows(&[vec![0.0, -t], vec![t, 0.0]]).unwrap();
            let e = expm(a.as_ref()).unwrap();
            let tol = 1e-14 * (1.0 + t);
            assert!((e[(0, 0)] - t.cos()).abs() < tol, "t={t}");
            assert!((e[(1, 0)] - t.sin()).abs() < tol, "t={t}");
        }
    }

    #[test]
    fn jordan_block() {
        // exp(λI + N) = e^λ (I + N + N²/2) for a 3x3 nilpotent N.
        let l = -0.7;
        let a = from_rows(&[vec![l, 1.0, 0.0], vec![0.0, l, 1.0], vec![0.0, 0.0, l]]).unwrap();
        let e = expm(a.as_ref()).unwrap();
        let el = l.exp();
        assert!((e[(0, 0)] - el).abs() < 1e-15);
        assert!((e[(0, 1)] - el).abs() < 1e-15);
        assert!((e[(0, 2)] - el / 2.0).abs() < 1e-15);
        assert_eq!(e[(2, 0)], 0.0);
    }

    #[test]
    fn zoh_blocks_equal_the_full_exponential() {
        // Every Padé degree and some squarings: ‖A T‖ from 0.01 to 60.
        let mut r = crate::rng::Rng::new(3);
        for (k, scale) in [0.01, 0.2, 0.8, 1.9, 5.0, 60.0].iter().enumerate() {
            let n = 3 + k;
            let a = crate::linalg::scale(*scale / n as f64, r.randn(n, n).as_ref());
            let b = r.randn(n, 2);
            let (phi, gamma) = expm_zoh(a.as_ref(), b.as_ref(), 1.0).unwrap();
            let full = expm(
                block2(
                    a.as_ref(),
                    b.as_ref(),
                    Mat::zeros(2, n).as_ref(),
                    Mat::zeros(2, 2).as_ref(),
                )
                .as_ref(),
            )
            .unwrap();
            let ephi = full.submatrix(0, 0, n, n).to_owned();
            let egam = full.submatrix(0, n, n, 2).to_owned();
            assert!(
                norm_max((&phi - &ephi).as_ref()) <= 1e-13 * norm_max(ephi.as_ref()),
                "scale {scale}"
            );
            assert!(
                norm_max((&gamma - &egam).as_ref()) <= 1e-13 * norm_max(egam.as_ref()),
                "scale {scale}"
            );
        }
    }

    #[test]
    fn rejects_non_square_and_nan() {
        assert!(expm(Mat::<f64>::zeros(2, 3).as_ref()).is_err());
        let a = from_rows(&[vec![f64::NAN]]).unwrap();
        assert!(expm(a.as_ref()).is_err());
    }
}
