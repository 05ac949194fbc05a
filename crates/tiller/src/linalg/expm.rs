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

use super::{norm1, Lu};
use crate::error::{ModelError, Result};
use faer::{Mat, MatRef};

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
    let (m, s) = choose(norm1(a));
    // Scaling by a power of two is exact.
    let a = super::scale(2f64.powi(-s), a);
    let (w, v) = pade_parts(a.as_ref(), m);
    let u = &a * &w;
    let lu = Lu::new((&v - &u).as_ref(), "the Padé denominator of expm")?;
    let mut r = lu.solve((&v + &u).as_ref());
    for _ in 0..s {
        r = &r * &r;
    }
    Ok(r)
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
    let (deg, s) = choose(norm1(a) * t.abs());
    let h = t * 2f64.powi(-s);
    let a = super::scale(h, a);
    let b = super::scale(h, b);
    // With X = [[A, B], [0, 0]]: U = X W(X) = [[A W, W B], [0, 0]], V = [[V_A, ·], [0, c₀ I]],
    // so (V − U)⁻¹(V + U) = [[Q⁻¹ P, Q⁻¹ 2 W B], [0, I]] with Q = V_A − A W, P = V_A + A W.
    let (w, v) = pade_parts(a.as_ref(), deg);
    let u = &a * &w;
    let lu = Lu::new((&v - &u).as_ref(), "the Padé denominator of expm")?;
    let mut phi = lu.solve((&v + &u).as_ref());
    let mut gamma = lu.solve(super::scale(2.0, (&w * &b).as_ref()).as_ref());
    // [[Φ, Γ], [0, I]]² = [[Φ², ΦΓ + Γ], [0, I]].
    for _ in 0..s {
        gamma = &phi * &gamma + &gamma;
        phi = &phi * &phi;
    }
    Ok((phi, gamma))
}

/// W and V of r_m(A) = (V − AW)⁻¹ (V + AW): the odd part of the Padé numerator is A·W(A)
/// and V(A) is its even part.
fn pade_parts(a: MatRef<f64>, m: usize) -> (Mat<f64>, Mat<f64>) {
    let n = a.nrows();
    let c = pade_coefficients(m);
    let id = Mat::<f64>::identity(n, n);
    let a2 = a * a;
    if m == 13 {
        let a4 = &a2 * &a2;
        let a6 = &a4 * &a2;
        let w = &a6 * lin(&[(c[13], &a6), (c[11], &a4), (c[9], &a2)], n)
            + lin(&[(c[7], &a6), (c[5], &a4), (c[3], &a2), (c[1], &id)], n);
        let v = &a6 * lin(&[(c[12], &a6), (c[10], &a4), (c[8], &a2)], n)
            + lin(&[(c[6], &a6), (c[4], &a4), (c[2], &a2), (c[0], &id)], n);
        (w, v)
    } else {
        // Even powers A^0, A^2, ..., A^(m-1).
        let mut pows = vec![id, a2];
        while pows.len() * 2 <= m {
            let next = &pows[pows.len() - 1] * &pows[1];
            pows.push(next);
        }
        let odd: Vec<(f64, &Mat<f64>)> = (0..=m / 2).map(|k| (c[2 * k + 1], &pows[k])).collect();
        let even: Vec<(f64, &Mat<f64>)> = (0..=m / 2).map(|k| (c[2 * k], &pows[k])).collect();
        (lin(&odd, n), lin(&even, n))
    }
}

/// Linear combination Σ c_k M_k.
fn lin(terms: &[(f64, &Mat<f64>)], n: usize) -> Mat<f64> {
    let mut out = Mat::<f64>::zeros(n, n);
    for &(ck, mk) in terms {
        out += faer::Scale(ck) * mk;
    }
    out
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
