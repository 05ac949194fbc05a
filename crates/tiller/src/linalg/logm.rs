//! Principal matrix square root and logarithm of real matrices.
//!
//! The square root uses the product form of the Denman–Beavers iteration with determinantal
//! scaling (Higham, "Functions of Matrices", SIAM 2008, eq. 6.17 and §6.5). The logarithm
//! uses inverse scaling and squaring: repeated square roots bring A near I, then
//! log(I + X) is evaluated by its [m/m] Padé approximant in partial fractions, which is the
//! m-point Gauss–Legendre rule for ∫₀¹ X (I + tX)⁻¹ dt (Higham 2001, "Evaluating Padé
//! approximants of the matrix logarithm"). m = 8 with ‖X‖₁ ≤ 0.25 keeps the truncation
//! error below the unit roundoff (θ₈ ≈ 0.34 in Higham's table).

use super::{eigenvalues, norm1, solve};
use crate::error::{ModelError, Result};
use faer::{Mat, MatRef};

const PADE_DEGREE: usize = 8;
const X_BOUND: f64 = 0.25;

fn check_square(a: MatRef<f64>, what: &'static str) -> Result<()> {
    if a.nrows() != a.ncols() {
        return Err(ModelError::Shape {
            name: what,
            expected: "square".into(),
            rows: a.nrows(),
            cols: a.ncols(),
        });
    }
    if !super::all_finite(a) {
        return Err(ModelError::Numerical(format!("{what} has NaN/Inf entries")));
    }
    Ok(())
}

/// Errors unless every eigenvalue is off the closed negative real axis, where the
/// principal real square root and logarithm do not exist.
fn check_spectrum(a: MatRef<f64>, what: &str) -> Result<()> {
    let scale = norm1(a).max(f64::MIN_POSITIVE);
    for z in eigenvalues(a)? {
        if z.re <= 0.0 && z.im.abs() <= 1e-12 * scale.max(z.norm()) {
            return Err(ModelError::Singular(format!(
                "{what} has the real eigenvalue {:.6e} <= 0: no real principal {}",
                z.re,
                if what.contains("logarithm") {
                    "logarithm"
                } else {
                    "square root"
                }
            )));
        }
    }
    Ok(())
}

/// The principal square root of a real matrix with no eigenvalues on the closed
/// negative real axis.
///
/// ```
/// use tiller::linalg::{from_rows, sqrtm};
/// let a = from_rows(&[vec![4.0, 1.0], vec![0.0, 9.0]]).unwrap();
/// let r = sqrtm(a.as_ref()).unwrap();
/// assert!(((&r * &r)[(0, 1)] - 1.0).abs() < 1e-13);
/// ```
pub fn sqrtm(a: MatRef<f64>) -> Result<Mat<f64>> {
    check_square(a, "sqrtm argument")?;
    check_spectrum(a, "the argument of the square root")?;
    sqrtm_unchecked(a)
}

fn sqrtm_unchecked(a: MatRef<f64>) -> Result<Mat<f64>> {
    let n = a.nrows();
    let id = Mat::<f64>::identity(n, n);
    let mut m = a.to_owned();
    let mut y = a.to_owned();
    let mut scaling = true;
    for _ in 0..100 {
        let mu = if scaling {
            let det = m.determinant().abs();
            if det.is_finite() && det > 0.0 {
                det.powf(-1.0 / (2.0 * n as f64))
            } else {
                1.0
            }
        } else {
            1.0
        };
        let minv = solve(m.as_ref(), id.as_ref(), "a Denman–Beavers iterate")?;
        let mu2 = mu * mu;
        // Y ← μ Y (I + μ⁻² M⁻¹) / 2 ; M ← (I + (μ² M + μ⁻² M⁻¹)/2) / 2.
        let ynew = faer::Scale(0.5 * mu) * (&y * (&id + faer::Scale(1.0 / mu2) * &minv));
        let mnew = faer::Scale(0.5)
            * (&id + faer::Scale(0.5) * (faer::Scale(mu2) * &m + faer::Scale(1.0 / mu2) * &minv));
        let dm = norm1((&mnew - &id).as_ref());
        let dy = norm1((&ynew - &y).as_ref()) / norm1(ynew.as_ref()).max(f64::MIN_POSITIVE);
        y = ynew;
        m = mnew;
        if dy < 1e-2 {
            scaling = false; // near convergence scaling only disturbs quadratic convergence
        }
        if dm <= (n as f64).sqrt() * f64::EPSILON * 4.0 || dy <= f64::EPSILON * n as f64 {
            return Ok(y);
        }
    }
    Err(ModelError::Numerical(
        "square-root iteration did not converge in 100 steps".into(),
    ))
}

/// Gauss–Legendre nodes and weights on [0, 1], by Newton's method on P_m.
fn gauss_legendre01(m: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(m);
    for i in 1..=m {
        // Initial guess (Abramowitz & Stegun 22.16.6), refined by Newton.
        let mut x = (core::f64::consts::PI * (i as f64 - 0.25) / (m as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=m {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = m as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push(((x + 1.0) / 2.0, w / 2.0));
    }
    out
}

/// The principal logarithm of a real matrix with no eigenvalues on the closed negative
/// real axis (an error names the offending eigenvalue otherwise).
///
/// ```
/// use tiller::linalg::{expm, from_rows, logm};
/// let a = from_rows(&[vec![-1.0, 2.0], vec![0.0, -3.0]]).unwrap();
/// let l = logm(expm(a.as_ref()).unwrap().as_ref()).unwrap();
/// assert!((l[(0, 1)] - 2.0).abs() < 1e-12);
/// ```
pub fn logm(a: MatRef<f64>) -> Result<Mat<f64>> {
    check_square(a, "logm argument")?;
    let n = a.nrows();
    if n == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    check_spectrum(a, "the argument of the logarithm")?;
    let id = Mat::<f64>::identity(n, n);
    let mut r = a.to_owned();
    let mut k = 0;
    while norm1((&r - &id).as_ref()) > X_BOUND {
        if k >= 60 {
            return Err(ModelError::Numerical(
                "logm: repeated square roots do not approach the identity".into(),
            ));
        }
        r = sqrtm_unchecked(r.as_ref())?;
        k += 1;
    }
    let x = &r - &id;
    let mut sum = Mat::<f64>::zeros(n, n);
    for (t, w) in gauss_legendre01(PADE_DEGREE) {
        let den = &id + faer::Scale(t) * &x;
        let term = solve(den.as_ref(), x.as_ref(), "a Padé term of logm")?;
        sum += faer::Scale(w) * &term;
    }
    Ok(faer::Scale(2f64.powi(k)) * &sum)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::{expm, from_rows};

    #[test]
    fn gauss_legendre_integrates_polynomials() {
        // An m-point rule is exact to degree 2m − 1: ∫₀¹ t^k dt = 1/(k + 1).
        let rule = gauss_legendre01(PADE_DEGREE);
        for k in 0..(2 * PADE_DEGREE) {
            let q: f64 = rule.iter().map(|(t, w)| w * t.powi(k as i32)).sum();
            assert!((q - 1.0 / (k as f64 + 1.0)).abs() < 1e-14, "k={k}");
        }
    }

    #[test]
    fn scalar_log() {
        for v in [1e-6, 0.3, 1.0, 2.5, 1e5] {
            let a = from_rows(&[vec![v]]).unwrap();
            let l = logm(a.as_ref()).unwrap();
            assert!((l[(0, 0)] - f64::ln(v)).abs() < 1e-13 * (1.0 + f64::ln(v).abs()));
        }
    }

    #[test]
    fn rotation_log() {
        // log of a rotation by 2 rad is the generator with angle 2 (principal branch).
        let t: f64 = 2.0;
        let a = from_rows(&[vec![t.cos(), -t.sin()], vec![t.sin(), t.cos()]]).unwrap();
        let l = logm(a.as_ref()).unwrap();
        assert!((l[(1, 0)] - t).abs() < 1e-13);
        assert!(l[(0, 0)].abs() < 1e-13);
    }

    #[test]
    fn negative_real_eigenvalue_is_an_error() {
        let a = from_rows(&[vec![-0.5, 0.0], vec![0.0, 2.0]]).unwrap();
        let e = logm(a.as_ref()).unwrap_err();
        assert!(e.to_string().contains("-5.0"), "{e}");
        assert!(sqrtm(a.as_ref()).is_err());
    }

    #[test]
    fn exp_log_round_trip_defective() {
        let a = from_rows(&[
            vec![-0.2, 1.0, 0.0],
            vec![0.0, -0.2, 1.0],
            vec![0.0, 0.0, -0.2],
        ])
        .unwrap();
        let l = logm(expm(a.as_ref()).unwrap().as_ref()).unwrap();
        assert!(crate::linalg::norm_max((&l - &a).as_ref()) < 1e-12);
    }
}
