//! Model validation: fit (MATLAB's `compare`), MSE, and the residual tests of MATLAB's
//! `resid` (whiteness of the one-step prediction errors, their independence of the input).

use super::arx::{Arx, dot};
use super::data::IdData;
use crate::error::IdentError;
use rayon::prelude::*;

/// Mean squared error of `sim` against `y` over samples `from..`.
pub fn mse(y: &[f64], sim: &[f64], from: usize) -> f64 {
    let n = y.len().saturating_sub(from);
    if n == 0 {
        return f64::NAN;
    }
    y[from..]
        .iter()
        .zip(&sim[from..])
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / n as f64
}

/// The normalised-RMSE fit in percent, MATLAB's `compare`: 100 (1 − ‖y − ŷ‖ / ‖y − ȳ‖)
/// over samples `from..` (ȳ the mean over the same samples). 100 is a perfect fit; 0 is
/// no better than the mean; it can be negative.
pub fn fit_percent(y: &[f64], sim: &[f64], from: usize) -> f64 {
    let ys = &y[from.min(y.len())..];
    if ys.is_empty() {
        return f64::NAN;
    }
    let mean = ys.iter().sum::<f64>() / ys.len() as f64;
    let err: f64 = ys
        .iter()
        .zip(&sim[from..])
        .map(|(a, b)| (a - b).powi(2))
        .sum();
    let var: f64 = ys.iter().map(|a| (a - mean).powi(2)).sum();
    100.0 * (1.0 - (err / var).sqrt())
}

/// A model against data: the free-run simulation and its fit and MSE per output, over the
/// samples after the model's largest lag (the first `lag` are the measured initial
/// conditions).
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Simulated outputs, per output (the first `from` samples are the measured ones).
    pub simulated: Vec<Vec<f64>>,
    /// Fit (%) per output.
    pub fit_percent: Vec<f64>,
    /// MSE per output.
    pub mse: Vec<f64>,
    /// First sample the figures count.
    pub from: usize,
}

/// Simulates `model` freely on `data` and scores it ([`Comparison`]).
pub fn compare(model: &Arx, data: &IdData) -> Result<Comparison, IdentError> {
    let simulated = model.simulate(data)?;
    let from = model.orders().lag();
    let fit_percent = (0..data.ny())
        .map(|j| fit_percent(data.y(j), &simulated[j], from))
        .collect();
    let mse = (0..data.ny())
        .map(|j| mse(data.y(j), &simulated[j], from))
        .collect();
    Ok(Comparison {
        simulated,
        fit_percent,
        mse,
        from,
    })
}

/// [`compare`] and [`residual_test`] of `model` on `data`, run side by side (the free
/// run is sequential, so the residual tests fill the other cores meanwhile).
pub fn validate(
    model: &Arx,
    data: &IdData,
    max_lag: usize,
) -> Result<(Comparison, ResidualTest), IdentError> {
    let (c, r) = rayon::join(
        || compare(model, data),
        || residual_test(model, data, max_lag),
    );
    Ok((c?, r?))
}

/// The residual tests on the one-step prediction errors ε (Ljung, *System
/// Identification*, 2nd ed., §16.6): the normalised autocorrelation of each output's ε at
/// lags 1…M and the cross-correlation of each input with each ε at lags −M…M, with
/// MATLAB `resid`'s per-lag 99 % band ±2.576/√N of white noise (N residuals), for plots.
///
/// The verdicts are the portmanteau tests, at the 1 % level: ε is white when
/// N Σ_{τ=1..M} r_εε(τ)² stays below the 99 % quantile of χ²(M), and independent of the
/// inputs when N Σ_{τ=−M..M} r_εu(τ)² stays below that of χ²(2M + 1). (Asking every
/// one of 25 lags to stay inside its own 99 % band would fail a perfect model one time in
/// five.) Quantiles by the Wilson–Hilferty approximation, within 0.5 % for M ≥ 5.
#[derive(Clone, Debug, PartialEq)]
pub struct ResidualTest {
    /// Lags M.
    pub max_lag: usize,
    /// The per-lag band 2.576/√N.
    pub bound: f64,
    /// Per output, N Σ r_εε(τ)² over τ = 1…M.
    pub q_white: Vec<f64>,
    /// Its 99 % limit, the χ²(M) quantile.
    pub q_white_limit: f64,
    /// Per output and input, N Σ r_εu(τ)² over τ = −M…M.
    pub q_independent: Vec<Vec<f64>>,
    /// Its 99 % limit, the χ²(2M + 1) quantile.
    pub q_independent_limit: f64,
    /// Per output, r_εε(τ)/r_εε(0) for τ = 1…M.
    pub autocorrelation: Vec<Vec<f64>>,
    /// Per output and input, r_εu(τ)/√(r_εε(0) r_uu(0)) for τ = −M…M (τ > 0: the input
    /// leads the residual).
    pub cross_correlation: Vec<Vec<Vec<f64>>>,
    /// Every `q_white` within its limit.
    pub white: bool,
    /// Every `q_independent` within its limit.
    pub independent: bool,
}

/// The 99 % quantile of χ²(k), Wilson–Hilferty: k (1 − 2/(9k) + z √(2/(9k)))³ with z the
/// standard normal's 99 % quantile.
pub fn chi2_99(k: usize) -> f64 {
    let k = k.max(1) as f64;
    let c = 2.0 / (9.0 * k);
    k * (1.0 - c + 2.326_347_874_040_841 * c.sqrt()).powi(3)
}

/// Lags of [`residual_test`] unless given: MATLAB's `resid` default.
pub const RESID_LAGS: usize = 25;

/// Runs the residual tests of `model` on `data` ([`ResidualTest`]) at lags 1…`max_lag`.
pub fn residual_test(
    model: &Arx,
    data: &IdData,
    max_lag: usize,
) -> Result<ResidualTest, IdentError> {
    let mut eps = model.residuals(data)?;
    let from = model.orders().lag();
    let n = eps[0].len();
    let m = max_lag.min(n.saturating_sub(1));
    let bound = 2.576 / (n as f64).sqrt();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    for e in &mut eps {
        let m = mean(e);
        e.iter_mut().for_each(|x| *x -= m);
    }
    let us: Vec<Vec<f64>> = data
        .inputs()
        .iter()
        .map(|u| {
            let m = mean(&u[from..]);
            u[from..].iter().map(|x| x - m).collect()
        })
        .collect();
    let nf = n as f64;
    let autocorrelation: Vec<Vec<f64>> = eps
        .iter()
        .map(|e| {
            let r = lagged_dots(e, e, m);
            (1..=m)
                .map(|t| if r[0] > 0.0 { r[t] / r[0] } else { 0.0 })
                .collect()
        })
        .collect();
    let cross_correlation: Vec<Vec<Vec<f64>>> = eps
        .iter()
        .map(|e| {
            let re = dot(e, e) / nf;
            us.iter()
                .map(|u| {
                    let norm = (re * (dot(u, u) / nf)).sqrt();
                    // τ ≥ 0: Σ ε(k + τ) u(k); τ < 0: Σ ε(k) u(k + |τ|).
                    let (ahead, behind) = (lagged_dots(e, u, m), lagged_dots(u, e, m));
                    (-(m as isize)..=m as isize)
                        .map(|t| {
                            let s = if t >= 0 {
                                ahead[t as usize]
                            } else {
                                behind[t.unsigned_abs()]
                            };
                            if norm > 0.0 { s / nf / norm } else { 0.0 }
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    let q = |r: &[f64]| n as f64 * r.iter().map(|x| x * x).sum::<f64>();
    let q_white: Vec<f64> = autocorrelation.iter().map(|r| q(r)).collect();
    let q_independent: Vec<Vec<f64>> = cross_correlation
        .iter()
        .map(|per| per.iter().map(|r| q(r)).collect())
        .collect();
    let (q_white_limit, q_independent_limit) = (chi2_99(m), chi2_99(2 * m + 1));
    Ok(ResidualTest {
        max_lag: m,
        bound,
        white: q_white.iter().all(|&v| v <= q_white_limit),
        independent: q_independent
            .iter()
            .flatten()
            .all(|&v| v <= q_independent_limit),
        q_white,
        q_white_limit,
        q_independent,
        q_independent_limit,
        autocorrelation,
        cross_correlation,
    })
}

/// Σ_k a(k + τ) b(k) for τ = 0…m (k from 0 while k + τ < N). All lags are summed block
/// by block, so each block of a and b is read from cache and from memory once
/// (lag by lag, 76 passes over two 8 MB signals were bound by memory bandwidth); blocks run
/// in parallel and their sums are added in block order, so the result does not depend on
/// the number of threads.
pub(crate) fn lagged_dots(a: &[f64], b: &[f64], m: usize) -> Vec<f64> {
    const BLOCK: usize = 2048;
    let n = a.len().min(b.len());
    let partial: Vec<Vec<f64>> = (0..n.div_ceil(BLOCK))
        .into_par_iter()
        .map(|blk| {
            let k0 = blk * BLOCK;
            lagged_block_best(a, b, k0, (k0 + BLOCK).min(n), m)
        })
        .collect();
    let mut out = vec![0.0; m + 1];
    for p in &partial {
        for (o, v) in out.iter_mut().zip(p) {
            *o += v;
        }
    }
    out
}

/// [`lagged_block`] in its AVX2 build when the CPU has AVX2: the same operations in the
/// same order on wider lanes (no fused multiply-adds), so the same sums bit for bit.
fn lagged_block_best(a: &[f64], b: &[f64], k0: usize, k1: usize, m: usize) -> Vec<f64> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        #[target_feature(enable = "avx2")]
        unsafe fn avx2(a: &[f64], b: &[f64], k0: usize, k1: usize, m: usize) -> Vec<f64> {
            lagged_block(a, b, k0, k1, m)
        }
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { avx2(a, b, k0, k1, m) };
    }
    lagged_block(a, b, k0, k1, m)
}

/// The lagged sums of [`lagged_dots`] over the samples k0..k1.
#[inline(always)]
fn lagged_block(a: &[f64], b: &[f64], k0: usize, k1: usize, m: usize) -> Vec<f64> {
    let n = a.len().min(b.len());
    let mut r = vec![0.0; m + 1];
    // Eight lags at a time: each b(k) meets the eight a(k + τ) next to each other,
    // one load of a per product instead of two.
    for t0 in (0..=m).step_by(8) {
        let g = (m + 1 - t0).min(8);
        let mut acc = [0.0; 8];
        let full = k1.min(n.saturating_sub(t0 + 7)).max(k0);
        if g == 8 {
            // Two samples a step into two sets of sums: the adds of one set wait
            // on each other, so two sets keep twice as many in flight.
            let mut acc2 = [0.0; 8];
            let pairs = k0 + (full - k0) / 2 * 2;
            for k in (k0..pairs).step_by(2) {
                let (b0, b1) = (b[k], b[k + 1]);
                if let Ok(w) = <&[f64; 9]>::try_from(&a[k + t0..k + t0 + 9]) {
                    for i in 0..8 {
                        acc[i] += w[i] * b0;
                        acc2[i] += w[i + 1] * b1;
                    }
                }
            }
            for k in pairs..full {
                let bk = b[k];
                if let Ok(w) = <&[f64; 8]>::try_from(&a[k + t0..k + t0 + 8]) {
                    for i in 0..8 {
                        acc[i] += w[i] * bk;
                    }
                }
            }
            for i in 0..8 {
                acc[i] += acc2[i];
            }
        } else {
            for k in k0..full {
                for i in 0..g {
                    acc[i] += a[k + t0 + i] * b[k];
                }
            }
        }
        for k in full..k1 {
            for i in 0..g {
                if k + t0 + i < n {
                    acc[i] += a[k + t0 + i] * b[k];
                }
            }
        }
        r[t0..t0 + g].copy_from_slice(&acc[..g]);
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocked_lagged_dots_equal_the_direct_sums() {
        let n = 5000;
        let a: Vec<f64> = (0..n)
            .map(|k| ((k * 37 % 101) as f64 - 50.0) / 7.0)
            .collect();
        let b: Vec<f64> = (0..n)
            .map(|k| ((k * 11 % 53) as f64 - 26.0) / 3.0)
            .collect();
        let r = lagged_dots(&a, &b, 30);
        for (t, &v) in r.iter().enumerate() {
            let want: f64 = (0..n - t).map(|k| a[k + t] * b[k]).sum();
            assert!((v - want).abs() <= 1e-12 * want.abs().max(1.0), "lag {t}");
        }
        // The AVX2 build and the baseline give the same bits.
        let (x, y) = (
            lagged_block_best(&a, &b, 0, n, 30),
            lagged_block(&a, &b, 0, n, 30),
        );
        assert!(x.iter().zip(&y).all(|(p, q)| p.to_bits() == q.to_bits()));
        // More lags than samples: the empty sums are 0.
        assert_eq!(lagged_dots(&a[..3], &b[..3], 5)[4], 0.0);
    }
}
