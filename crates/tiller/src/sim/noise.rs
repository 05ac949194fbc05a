//! Gaussian process and measurement noise of a run, and the covariance checks.

use crate::error::SimError;
use faer::Mat;

/// Gaussian process and measurement noise: x(k+1) = A x(k) + B u(k) + G w(k) and
/// y(k) = C x(k) + v(k), with w ~ N(0, W) and v ~ N(0, V) white and independent, drawn
/// from tiller's seeded generator ([`crate::rng::Rng`]): the same seed gives the same run,
/// bit for bit. The measured y(k) is what the controller reads and what the trace records.
#[derive(Clone, Debug)]
pub struct Noise {
    pub(crate) g: Mat<f64>,
    pub(crate) lw: Mat<f64>,
    pub(crate) lv: Mat<f64>,
    /// The seed of the generator.
    pub seed: u64,
}

/// A square root L (L Lᵀ = M) of a covariance: Cholesky, or the square root of a diagonal
/// with zeros (a noise-free channel); an error when M is not symmetric positive
/// (semi)definite.
fn cov_sqrt(name: &str, m: &Mat<f64>) -> Result<Mat<f64>, SimError> {
    let k = m.nrows();
    if m.ncols() != k {
        return Err(SimError::CovarianceShape {
            name: name.to_string(),
            rows: k,
            cols: m.ncols(),
        });
    }
    for i in 0..k {
        for j in 0..k {
            let v = m[(i, j)];
            if !v.is_finite() {
                return Err(SimError::CovarianceNotFinite {
                    name: name.to_string(),
                    row: i,
                    col: j,
                });
            }
            if (v - m[(j, i)]).abs() > 1e-12 * (v.abs() + m[(j, i)].abs()) {
                return Err(SimError::CovarianceNotSymmetric {
                    name: name.to_string(),
                    row: i,
                    col: j,
                    value: v,
                    mirror: m[(j, i)],
                });
            }
        }
    }
    let diagonal = (0..k).all(|i| (0..k).all(|j| i == j || m[(i, j)] == 0.0));
    if diagonal {
        if let Some(i) = (0..k).find(|&i| m[(i, i)] < 0.0) {
            return Err(SimError::NegativeVariance {
                name: name.to_string(),
                index: i,
                value: m[(i, i)],
            });
        }
        return Ok(Mat::from_fn(k, k, |i, j| {
            if i == j { m[(i, i)].sqrt() } else { 0.0 }
        }));
    }
    let llt = m
        .llt(faer::Side::Lower)
        .map_err(|_| SimError::CovarianceNotPositiveDefinite {
            name: name.to_string(),
        })?;
    Ok(llt.L().to_owned())
}

/// Checks that `m` is a covariance (square, finite, symmetric, positive semidefinite:
/// diagonal with nonnegative entries or positive definite); the error names it `name`.
pub fn check_covariance(name: &str, m: &Mat<f64>) -> Result<(), SimError> {
    cov_sqrt(name, m).map(|_| ())
}

impl Noise {
    /// Process noise entering through `g` (n×q) with covariance `w` (q×q) and measurement
    /// noise with covariance `v` (p×p).
    pub fn new(g: Mat<f64>, w: &Mat<f64>, v: &Mat<f64>, seed: u64) -> Result<Noise, SimError> {
        if w.nrows() != g.ncols() {
            return Err(SimError::NoiseChannels {
                rows: w.nrows(),
                cols: w.ncols(),
                g_cols: g.ncols(),
            });
        }
        Ok(Noise {
            lw: cov_sqrt("W (process-noise covariance)", w)?,
            lv: cov_sqrt("V (measurement-noise covariance)", v)?,
            g,
            seed,
        })
    }

    /// The same noise with another seed (Monte-Carlo runs).
    pub fn with_seed(&self, seed: u64) -> Noise {
        Noise {
            seed,
            ..self.clone()
        }
    }
}
