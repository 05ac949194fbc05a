//! Steady-state Kalman filters. Both gains are returned under unambiguous names: the
//! **predictor** gain L (x̂(k+1|k) = A x̂(k|k−1) + B u + L (y − C x̂(k|k−1)), MATLAB's
//! `kalman` L and python-control's `dlqe` L) and the **filter** gain M
//! (x̂(k|k) = x̂(k|k−1) + M (y − C x̂(k|k−1)), MATLAB's M).

use super::Result;
use crate::c64;
use crate::riccati::{self, Options, Problem, Report};
use faer::{Mat, MatRef};

/// A steady-state Kalman design.
#[derive(Clone, Debug)]
pub struct Kalman {
    /// Predictor gain L = A P Cᵀ (C P Cᵀ + Rn)⁻¹ (discrete) or P Cᵀ Rn⁻¹ (continuous).
    pub l: Mat<f64>,
    /// Filter (measurement-update) gain M = P Cᵀ (C P Cᵀ + Rn)⁻¹; for continuous designs
    /// equal to L.
    pub m: Mat<f64>,
    /// A-priori error covariance P (the DARE/CARE solution).
    pub p: Mat<f64>,
    /// A-posteriori covariance Z = (I − M C) P (discrete); P for continuous designs.
    pub z: Mat<f64>,
    /// Estimator poles eig(A − L C).
    pub poles: Vec<c64>,
    /// Solver report.
    pub report: Report,
}

fn check(
    a: MatRef<f64>,
    g: MatRef<f64>,
    c: MatRef<f64>,
    qn: MatRef<f64>,
    rn: MatRef<f64>,
) -> Result<()> {
    let n = a.nrows();
    super::dims("G", g, n, g.ncols())?;
    super::dims("C", c, c.nrows(), n)?;
    super::dims("Qn", qn, g.ncols(), g.ncols())?;
    super::dims("Rn", rn, c.nrows(), c.nrows())?;
    Ok(())
}

/// Discrete Kalman filter for x(k+1) = A x + B u + G w, y = C x + v, E[wwᵀ] = Qn,
/// E[vvᵀ] = Rn: P solves the dual DARE (Aᵀ, Cᵀ, G Qn Gᵀ, Rn).
///
/// ```
/// use tiller::design::dlqe;
/// use tiller::linalg::{diag, from_rows};
/// let a = from_rows(&[vec![0.9]]).unwrap();
/// let one = diag(&[1.0]);
/// let k = dlqe(a.as_ref(), one.as_ref(), one.as_ref(), one.as_ref(), one.as_ref()).unwrap();
/// assert!((&k.l - &(&a * &k.m)).norm_max() < 1e-15); // L = A M
/// ```
pub fn dlqe(
    a: MatRef<f64>,
    g: MatRef<f64>,
    c: MatRef<f64>,
    qn: MatRef<f64>,
    rn: MatRef<f64>,
) -> Result<Kalman> {
    check(a, g, c, qn, rn)?;
    let w = g * qn * g.transpose();
    let s = riccati::dare_with(
        &Problem::new(a.transpose(), c.transpose(), w.as_ref(), rn),
        &Options::default(),
    )?;
    let p = s.x;
    let l = s.k.transpose().to_owned();
    let pct = &p * c.transpose();
    let den = c * &pct + rn;
    let m = crate::linalg::solve_right(pct.as_ref(), den.as_ref(), "C P C' + Rn")?;
    let z = riccati::sym((&p - &m * c * &p).as_ref());
    Ok(Kalman {
        l,
        m,
        p,
        z,
        poles: s.poles,
        report: s.report,
    })
}

/// Continuous Kalman(–Bucy) filter: P solves the dual CARE, L = P Cᵀ Rn⁻¹.
pub fn lqe(
    a: MatRef<f64>,
    g: MatRef<f64>,
    c: MatRef<f64>,
    qn: MatRef<f64>,
    rn: MatRef<f64>,
) -> Result<Kalman> {
    check(a, g, c, qn, rn)?;
    let w = g * qn * g.transpose();
    let s = riccati::care_with(
        &Problem::new(a.transpose(), c.transpose(), w.as_ref(), rn),
        &Options::default(),
    )?;
    let l = s.k.transpose().to_owned();
    Ok(Kalman {
        m: l.clone(),
        l,
        z: s.x.clone(),
        p: s.x,
        poles: s.poles,
        report: s.report,
    })
}
