//! Structural analysis: controllability and observability matrices and ranks, PBH
//! stabilisability and detectability, pole damping; frequency response ([`freqresp`],
//! [`bode`], [`sigma`], [`nyquist`]) and the stability margins of a loop ([`margin`],
//! [`allmargin`], [`sensitivity_peaks`]) and its root locus ([`rlocus`]).
//!
//! Rank tolerance: by default MATLAB's `rank` rule, `max(rows, cols) · eps · σ_max`, on the
//! singular values of the matrix tested. For controllability matrices of lightly damped or
//! badly scaled systems this rule is strict; pass an explicit tolerance when in doubt, or
//! use the PBH tests, which work on n×(n+m) matrices instead of powers of A.

mod freq;
mod loops;
mod margins;
mod rlocus;

pub use freq::{
    Bode, FreqEval, FreqResponse, bode, default_frequencies, freqresp, logspace, nyquist, sigma,
};
pub use loops::{
    LoopBreak, LoopSens, LoopSigma, MultiloopMargins, loop_sigma, loopsens, multiloop_margins,
};
pub use margins::{
    AllMargins, Crossing, Margins, Peaks, allmargin, allmargin_tf, margin, margin_tf,
    sensitivity_peaks, sensitivity_peaks_tf,
};
pub use rlocus::{RootLocus, rlocus};

use crate::c64;
use crate::error::{ModelError, Result};
use crate::linalg::{self, rank, rank_c};
use crate::lti::{StateSpace, damp};
use faer::{Mat, MatRef};

/// The controllability matrix [B, AB, …, Aⁿ⁻¹B].
///
/// ```
/// use tiller::analysis::ctrb;
/// use tiller::linalg::from_rows;
/// let a = from_rows(&[vec![0.0, 1.0], vec![0.0, 0.0]]).unwrap();
/// let b = from_rows(&[vec![0.0], vec![1.0]]).unwrap();
/// let c = ctrb(a.as_ref(), b.as_ref()).unwrap();
/// assert_eq!(tiller::linalg::rank(c.as_ref(), None).unwrap(), 2);
/// ```
pub fn ctrb(a: MatRef<f64>, b: MatRef<f64>) -> Result<Mat<f64>> {
    let n = a.nrows();
    if a.ncols() != n || b.nrows() != n {
        return Err(ModelError::Shape {
            name: "B",
            expected: format!("{n} rows to match A ({n}x{n})"),
            rows: b.nrows(),
            cols: b.ncols(),
        });
    }
    let m = b.ncols();
    let mut out = Mat::<f64>::zeros(n, n * m);
    let mut blk = b.to_owned();
    for k in 0..n {
        out.as_mut().submatrix_mut(0, k * m, n, m).copy_from(&blk);
        if k + 1 < n {
            blk = a * &blk;
        }
    }
    Ok(out)
}

/// The observability matrix [C; CA; …; CAⁿ⁻¹].
pub fn obsv(a: MatRef<f64>, c: MatRef<f64>) -> Result<Mat<f64>> {
    if c.ncols() != a.nrows() {
        return Err(ModelError::Shape {
            name: "C",
            expected: format!("{} columns to match A", a.nrows()),
            rows: c.nrows(),
            cols: c.ncols(),
        });
    }
    Ok(ctrb(a.transpose(), c.transpose())?.transpose().to_owned())
}

/// Rank of the controllability matrix (`tol`: see the module notes).
pub fn ctrb_rank(sys: &StateSpace, tol: Option<f64>) -> Result<usize> {
    rank(ctrb(sys.a(), sys.b())?.as_ref(), tol)
}

/// Rank of the observability matrix.
pub fn obsv_rank(sys: &StateSpace, tol: Option<f64>) -> Result<usize> {
    rank(obsv(sys.a(), sys.c())?.as_ref(), tol)
}

/// True when the controllability matrix has full rank n.
pub fn is_controllable(sys: &StateSpace) -> Result<bool> {
    Ok(ctrb_rank(sys, None)? == sys.n())
}

/// True when the observability matrix has full rank n.
pub fn is_observable(sys: &StateSpace) -> Result<bool> {
    Ok(obsv_rank(sys, None)? == sys.n())
}

/// Whether an eigenvalue needs checking by PBH: not strictly stable in this domain.
/// Strictly stable: Re z < 0 in continuous time, |z| < 1 in discrete time (stability
/// does not depend on the sample time, so no Ts is needed here).
pub fn is_strictly_stable(z: c64, discrete: bool) -> bool {
    if discrete { z.norm() < 1.0 } else { z.re < 0.0 }
}

/// PBH test: rank [λI − A, B] = n for every eigenvalue λ of A that is not strictly
/// stable (in discrete time when `discrete`, else in continuous time). Returns the first
/// eigenvalue that fails, if any.
pub fn uncontrollable_unstable_mode(
    a: MatRef<f64>,
    b: MatRef<f64>,
    discrete: bool,
) -> Result<Option<c64>> {
    let n = a.nrows();
    for lam in linalg::eigenvalues(a)? {
        if is_strictly_stable(lam, discrete) {
            continue;
        }
        let mut m = Mat::<c64>::zeros(n, n + b.ncols());
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = c64::new(-a[(i, j)], 0.0);
            }
            m[(i, i)] += lam;
            for j in 0..b.ncols() {
                m[(i, n + j)] = c64::new(b[(i, j)], 0.0);
            }
        }
        // Tolerance relative to the size of the whole pencil, not of λI − A alone (which is
        // singular by construction).
        let scale = linalg::norm1(a)
            .max(linalg::norm1(b))
            .max(lam.norm())
            .max(f64::MIN_POSITIVE);
        let tol = 1e-10 * scale;
        if rank_c(m.as_ref(), Some(tol))? < n {
            return Ok(Some(lam));
        }
    }
    Ok(None)
}

/// (A, B) is stabilisable: every mode that is not strictly stable is controllable (PBH).
pub fn is_stabilizable(sys: &StateSpace) -> Result<bool> {
    Ok(uncontrollable_unstable_mode(sys.a(), sys.b(), sys.domain().is_discrete())?.is_none())
}

/// (C, A) is detectable: every mode that is not strictly stable is observable (PBH).
pub fn is_detectable(sys: &StateSpace) -> Result<bool> {
    Ok(uncontrollable_unstable_mode(
        sys.a().transpose(),
        sys.c().transpose(),
        sys.domain().is_discrete(),
    )?
    .is_none())
}

/// One pole with its damping ratio and natural frequency (MATLAB's `damp`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoleInfo {
    /// The pole (s or z).
    pub pole: c64,
    /// Natural frequency in rad/s (of s = ln(z)/Ts for discrete poles).
    pub wn: f64,
    /// Damping ratio ζ = −Re(s)/|s|.
    pub zeta: f64,
    /// Time constant 1/(ζ ωn) in seconds (infinite for undamped poles).
    pub time_constant: f64,
}

/// Poles with damping ratios and natural frequencies.
pub fn damping(sys: &StateSpace) -> Result<Vec<PoleInfo>> {
    Ok(sys
        .poles()?
        .into_iter()
        .map(|pole| {
            let (wn, zeta) = damp(pole, sys.domain());
            let sigma = zeta * wn;
            PoleInfo {
                pole,
                wn,
                zeta,
                time_constant: if sigma > 0.0 {
                    1.0 / sigma
                } else {
                    f64::INFINITY
                },
            }
        })
        .collect())
}
