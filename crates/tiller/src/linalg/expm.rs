//! Matrix exponential by scaling and squaring with Padé approximants.
//!
//! N. J. Higham, "The scaling and squaring method for the matrix exponential revisited",
//! SIAM J. Matrix Anal. Appl. 26(4), 2005: the degree m ∈ {3, 5, 7, 9, 13} and the number
//! of squarings are chosen from the 1-norm so that the backward error is below the unit
//! roundoff in exact arithmetic.

use super::{norm1, solve};
use crate::error::{ModelError, Result};
use faer::{Mat, MatRef};

/// θ_m of Higham (2005), table 2.3: the largest ‖A‖₁ for which r_m needs no scaling.
const THETA: [(usize, f64); 5] = [
    (3, 1.495585217958292e-2),
    (5, 2.539398330063230e-1),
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

/// The matrix exponential e^A of a square matrix.
///
/// ```
/// use tiller::linalg::{expm, from_rows};
/// let a = from_rows(&[vec![0.0, 1.0], vec![0.0, 0.0]]).unwrap();
/// let e = expm(a.as_ref()).unwrap();
/// assert!((e[(0, 1)] - 1.0).abs() < 1e-15);
/// ```
pub fn expm(a: MatRef<f64>) -> Result<Mat<f64>> {
    let n = a.nrows();
    if a.ncols() != n {
        return Err(ModelError::Shape {
            name: "expm argument",
            expected: "square".into(),
            rows: n,
            cols: a.ncols(),
        });
    }
    if !super::all_finite(a) {
        return Err(ModelError::Numerical("expm of a matrix with NaN/Inf entries".into()));
    }
    if n == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    let nrm = norm1(a);
    for &(m, theta) in &THETA[..4] {
        if nrm <= theta {
            return pade(a, m);
        }
    }
    let theta13 = THETA[4].1;
    let s = if nrm > theta13 {
        (nrm / theta13).log2().ceil() as i32
    } else {
        0
    };
    // Scaling by a power of two is exact.
    let scaled = super::scale(2f64.powi(-s), a);
    let mut r = pade(scaled.as_ref(), 13)?;
    for _ in 0..s {
        r = &r * &r;
    }
    Ok(r)
}

/// r_m(A) = (V − U)⁻¹ (V + U) with U the odd and V the even part of the Padé numerator.
fn pade(a: MatRef<f64>, m: usize) -> Result<Mat<f64>> {
    let n = a.nrows();
    let c = pade_coefficients(m);
    let id = Mat::<f64>::identity(n, n);
    let a2 = a * a;
    let (u, v) = if m == 13 {
        let a4 = &a2 * &a2;
        let a6 = &a4 * &a2;
        let inner_u = &a6 * lin(&[(c[13], &a6), (c[11], &a4), (c[9], &a2)], n);
        let u_poly = &inner_u + lin(&[(c[7], &a6), (c[5], &a4), (c[3], &a2), (c[1], &id)], n);
        let u = a * &u_poly;
        let inner_v = &a6 * lin(&[(c[12], &a6), (c[10], &a4), (c[8], &a2)], n);
        let v = &inner_v + lin(&[(c[6], &a6), (c[4], &a4), (c[2], &a2), (c[0], &id)], n);
        (u, v)
    } else {
        // Powers A^0, A^2, ..., A^(m-1).
        let mut pows = vec![id.clone(), a2.clone()];
        while pows.len() * 2 <= m {
            let next = pows.last().map(|p| p * &a2).unwrap_or_else(|| id.clone());
            pows.push(next);
        }
        let odd: Vec<(f64, &Mat<f64>)> = (0..=m / 2).map(|k| (c[2 * k + 1], &pows[k])).collect();
        let even: Vec<(f64, &Mat<f64>)> = (0..=m / 2).map(|k| (c[2 * k], &pows[k])).collect();
        (a * lin(&odd, n), lin(&even, n))
    };
    let p = &v + &u;
    let q = &v - &u;
    solve(q.as_ref(), p.as_ref(), "the Padé denominator of expm")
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
    use crate::linalg::from_rows;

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
    fn rejects_non_square_and_nan() {
        assert!(expm(Mat::<f64>::zeros(2, 3).as_ref()).is_err());
        let a = from_rows(&[vec![f64::NAN]]).unwrap();
        assert!(expm(a.as_ref()).is_err());
    }
}
