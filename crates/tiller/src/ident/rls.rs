//! Recursive least squares with a forgetting factor, for ARX models (the helicopter
//! thesis's estimator), with the thesis's choice of the best iterate on validation data.

use super::arx::{Arx, ArxOrders, arx_regressor, check_excitation, check_rows, scaled};
use super::data::IdData;
use crate::error::IdentError;
use faer::Mat;
use rayon::prelude::*;

/// Options of [`rls`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RlsOptions {
    /// Forgetting factor λ in (0, 1]: 1 weighs every sample equally (recursive batch least
    /// squares), 0.98 forgets with a memory of about 1/(1 − λ) = 50 samples.
    pub lambda: f64,
    /// The prior P₀ = `p0`·I (θ₀ = 0). The default 10⁸ regularises the estimate by about
    /// 10⁻⁸ relative.
    pub p0: f64,
    /// Reset P to P₀ every this many updates (a covariance reset, which keeps a tracking
    /// estimator alert); `None` never resets.
    pub reset_every: Option<usize>,
}

impl Default for RlsOptions {
    fn default() -> Self {
        RlsOptions {
            lambda: 1.0,
            p0: 1e8,
            reset_every: None,
        }
    }
}

impl RlsOptions {
    fn check(&self) -> Result<(), IdentError> {
        if !(self.lambda > 0.0 && self.lambda <= 1.0) {
            return Err(IdentError::Range {
                name: "lambda",
                value: self.lambda,
                range: "(0, 1]",
            });
        }
        if !(self.p0 > 0.0 && self.p0.is_finite()) {
            return Err(IdentError::Range {
                name: "p0",
                value: self.p0,
                range: "(0, inf)",
            });
        }
        if self.reset_every == Some(0) {
            return Err(IdentError::Range {
                name: "reset_every",
                value: 0.0,
                range: "the integers >= 1",
            });
        }
        Ok(())
    }
}

/// The recursive least-squares estimator: one symmetric P for every output (the outputs
/// share their regressor), θ per output. Each [`Rls::update`] costs about 2p²
/// multiply-adds and allocates nothing.
///
/// With g = Pφ and s = λ + φᵀg: θ_j += g (y_j − φᵀθ_j)/s, P = (P − g gᵀ/s)/λ. P is kept as
/// μ·Q: with q = Qφ the update is Q −= (μ/s) (q qᵀ) and μ /= λ, so neither the division
/// by λ nor a separate scaling touches the p² entries. q_i q_j is the same number for
/// (i, j) and (j, i), so Q stays exactly symmetric: with forgetting that matters, as an
/// antisymmetric rounding error is not damped by the update and grows as λ⁻ᵏ (10²⁶ after
/// 3000 samples at λ = 0.98, in a first version that scaled q before the product).
#[derive(Clone, Debug, PartialEq)]
pub struct Rls {
    p: usize,
    theta: Vec<Vec<f64>>,
    q: Vec<f64>,
    mu: f64,
    g: Vec<f64>,
    lambda: f64,
    p0: f64,
    updates: usize,
}

/// μ is folded back into Q above this (λ⁻ᵏ would overflow after 35 000 samples at 0.98).
const MU_MAX: f64 = 1e100;

impl Rls {
    /// An estimator of `p` parameters for `ny` outputs, θ₀ = 0 and P₀ = p0·I.
    pub fn new(p: usize, ny: usize, lambda: f64, p0: f64) -> Result<Rls, IdentError> {
        RlsOptions {
            lambda,
            p0,
            reset_every: None,
        }
        .check()?;
        let mut r = Rls {
            p,
            theta: vec![vec![0.0; p]; ny],
            q: vec![0.0; p * p],
            mu: 1.0,
            g: vec![0.0; 2 * p],
            lambda,
            p0,
            updates: 0,
        };
        r.reset_covariance();
        Ok(r)
    }

    /// P = P₀ (θ kept).
    pub fn reset_covariance(&mut self) {
        self.q.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..self.p {
            self.q[i * self.p + i] = self.p0;
        }
        self.mu = 1.0;
    }

    /// One update with regressor `phi` (length p) and measured outputs `y` (length ny).
    #[inline]
    pub fn update(&mut self, phi: &[f64], y: &[f64]) {
        // Compile-time sizes up to 16 parameters, so the loops unroll and vectorise; the
        // same operations in the same order either way.
        macro_rules! fixed {
            ($($n:literal)*) => {
                match self.p {
                    $($n => self.update_fixed::<$n>(phi, y),)*
                    _ => self.update_dyn(phi, y),
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16);
        self.updates += 1;
        self.mu /= self.lambda;
        if self.mu > MU_MAX {
            let mu = self.mu;
            self.q.iter_mut().for_each(|v| *v *= mu);
            self.mu = 1.0;
        }
    }

    fn update_dyn(&mut self, phi: &[f64], y: &[f64]) {
        let (p, mu) = (self.p, self.mu);
        let (q, qb) = self.g.split_at_mut(p);
        q.iter_mut().for_each(|v| *v = 0.0);
        qb.iter_mut().for_each(|v| *v = 0.0);
        for i in (0..p.saturating_sub(1)).step_by(2) {
            let (r0, r1) = self.q[i * p..(i + 2) * p].split_at(p);
            let (f0, f1) = (phi[i], phi[i + 1]);
            for (((a, b), x0), x1) in q.iter_mut().zip(qb.iter_mut()).zip(r0).zip(r1) {
                *a += f0 * x0;
                *b += f1 * x1;
            }
        }
        if p % 2 == 1 {
            let f = phi[p - 1];
            for (a, x) in q.iter_mut().zip(&self.q[(p - 1) * p..]) {
                *a += f * x;
            }
        }
        for (a, b) in q.iter_mut().zip(qb.iter()) {
            *a += b;
        }
        let c = mu / (self.lambda + mu * dot(phi, q));
        for (th, &yj) in self.theta.iter_mut().zip(y) {
            let e = (yj - dot(phi, th)) * c;
            for (t, qi) in th.iter_mut().zip(q.iter()) {
                *t += qi * e;
            }
        }
        for (row, &qi) in self.q.chunks_exact_mut(p).zip(q.iter()) {
            for (r, &qj) in row.iter_mut().zip(q.iter()) {
                *r -= c * (qi * qj);
            }
        }
    }

    /// [`Rls::update_dyn`] with p = N known at compile time and the work vectors on the
    /// stack, so the loops unroll and vectorise: the same operations in the same order.
    #[inline]
    fn update_fixed<const N: usize>(&mut self, phi: &[f64], y: &[f64]) {
        let (rows, _) = self.q.as_chunks_mut::<N>();
        let (Ok(qm), Ok(phi)) = (
            <&mut [[f64; N]; N]>::try_from(rows),
            <&[f64; N]>::try_from(phi),
        ) else {
            return;
        };
        let (mut q, mut qb) = ([0.0; N], [0.0; N]);
        for i in (0..N.saturating_sub(1)).step_by(2) {
            for j in 0..N {
                q[j] += phi[i] * qm[i][j];
                qb[j] += phi[i + 1] * qm[i + 1][j];
            }
        }
        if N % 2 == 1 {
            for j in 0..N {
                q[j] += phi[N - 1] * qm[N - 1][j];
            }
        }
        for j in 0..N {
            q[j] += qb[j];
        }
        let c = self.mu / (self.lambda + self.mu * dot(phi, &q));
        for (th, &yj) in self.theta.iter_mut().zip(y) {
            let Ok(th) = <&mut [f64; N]>::try_from(&mut th[..]) else {
                continue;
            };
            let e = (yj - dot(phi, th)) * c;
            for j in 0..N {
                th[j] += q[j] * e;
            }
        }
        for i in 0..N {
            for j in 0..N {
                qm[i][j] -= c * (q[i] * q[j]);
            }
        }
    }

    /// θ of output j.
    pub fn theta(&self, j: usize) -> &[f64] {
        &self.theta[j]
    }
    /// Every output's θ.
    pub fn thetas(&self) -> &[Vec<f64>] {
        &self.theta
    }
    /// P (row-major p×p).
    pub fn covariance(&self) -> Vec<f64> {
        self.q.iter().map(|v| self.mu * v).collect()
    }
    /// Updates so far.
    pub fn updates(&self) -> usize {
        self.updates
    }
}

/// xᵀy with four accumulators: the critical path from one sample to the next is
/// q = Qφ → s → μ/s → Q, so q sums Q's rows in two interleaved halves and the dots
/// shorten their dependent-add chains four-fold.
#[inline(always)]
fn dot(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    for (i, (u, v)) in x.iter().zip(y).enumerate() {
        acc[i % 4] += u * v;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

/// Runs [`Rls`] over `data` for an ARX model of `orders`, one update per regression row
/// (from the largest lag on, as [`super::arx`]). `on_iterate(k, θ)` sees every iterate:
/// the sample k it ends at and θ per output. Returns the final estimate as an [`Arx`]
/// whose covariance is σ² P (σ² from the final model's residuals).
///
/// ```
/// use tiller::ident::{arx, rls, ArxOrders, IdData, RlsOptions};
/// let u: Vec<f64> = (0..200).map(|k| ((k * 37 % 11) as f64 - 5.0) / 5.0).collect();
/// let mut y = vec![0.0; 200];
/// for k in 1..200 { y[k] = 0.8 * y[k - 1] + 0.3 * u[k - 1] + 0.01 * ((k * 13 % 7) as f64 - 3.0); }
/// let d = IdData::new(0.1, vec![u], vec![y])?;
/// let o = ArxOrders::new(1, 1, 1);
/// let r = rls(&d, o, RlsOptions::default(), |_, _| {})?;
/// let b = arx(&d, o)?;
/// assert!((r.theta(0)[0] - b.theta(0)[0]).abs() < 1e-6);
/// # Ok::<(), tiller::IdentError>(())
/// ```
pub fn rls<F>(
    data: &IdData,
    orders: ArxOrders,
    opts: RlsOptions,
    mut on_iterate: F,
) -> Result<Arx, IdentError>
where
    F: FnMut(usize, &[Vec<f64>]),
{
    opts.check()?;
    let (ny, nu) = (data.ny(), data.nu());
    let p = orders.params(ny, nu);
    // The excitation check (a QR of the input's Hankel matrix) runs on another core while
    // this one runs the sequential recursion; its verdict is taken before any result.
    check_rows(data, &orders)?;
    let mut est = Rls::new(p, ny, opts.lambda, opts.p0)?;
    std::thread::scope(|s| {
        let excited = s.spawn(|| check_excitation(data, &orders));
        drive(&mut est, data, &orders, opts.reset_every, &mut on_iterate);
        excited
            .join()
            .unwrap_or_else(|e| std::panic::resume_unwind(e))
    })?;
    finish(data, orders, &est)
}

/// The sample loop of [`rls`]. (An AVX2 build of it was no faster: the p-long rows of
/// the p² loops fill four-wide vectors badly at p = 10.)
fn drive<F: FnMut(usize, &[Vec<f64>])>(
    est: &mut Rls,
    data: &IdData,
    orders: &ArxOrders,
    reset_every: Option<usize>,
    on_iterate: &mut F,
) {
    let mut phi = vec![0.0; est.p];
    let mut yk = vec![0.0; data.ny()];
    for k in orders.lag()..data.len() {
        if let Some(r) = reset_every
            && est.updates > 0
            && est.updates.is_multiple_of(r)
        {
            est.reset_covariance();
        }
        arx_regressor(orders, data.outputs(), data.inputs(), k, &mut phi);
        for (j, v) in yk.iter_mut().enumerate() {
            *v = data.y(j)[k];
        }
        est.update(&phi, &yk);
        on_iterate(k, est.thetas());
    }
}

/// The estimator's θ as an [`Arx`] on `data`: σ² from its one-step residuals, the
/// covariance σ² P.
fn finish(data: &IdData, orders: ArxOrders, est: &Rls) -> Result<Arx, IdentError> {
    let theta = est.thetas().to_vec();
    let (ny, nu) = (data.ny(), data.nu());
    let p = orders.params(ny, nu);
    let rows = data.len() - orders.lag();
    let pm = est.covariance();
    let cov = Mat::from_fn(p, p, |i, j| pm[i * p + j]);
    let zero = Arx::from_parts(
        orders,
        nu,
        data.ts(),
        theta.clone(),
        vec![Mat::zeros(p, p); ny],
        vec![0.0; ny],
        rows,
    )?;
    let pred = zero.predict(data)?;
    let sigma2: Vec<f64> = (0..ny)
        .map(|j| {
            let rss: f64 = (orders.lag()..data.len())
                .map(|k| (data.y(j)[k] - pred[j][k]).powi(2))
                .sum();
            rss / (rows.saturating_sub(p)).max(1) as f64
        })
        .collect();
    let covs = sigma2.iter().map(|&s| scaled(&cov, s)).collect();
    Arx::from_parts(orders, nu, data.ts(), theta, covs, sigma2, rows)
}

/// The RLS iterate with the lowest validation MSE (the helicopter thesis's selection: every
/// iterate is a candidate model; each is simulated freely on the validation data).
#[derive(Clone, Debug, PartialEq)]
pub struct RlsSelection {
    /// The chosen model.
    pub model: Arx,
    /// The sample of the estimation data its iterate ends at.
    pub sample: usize,
    /// Its validation MSE, summed over the outputs.
    pub mse: f64,
    /// Iterates evaluated.
    pub candidates: usize,
    /// Every `stride`-th iterate was a candidate (and the last).
    pub stride: usize,
}

/// At most this many candidates unless a stride is given: every iterate of a lab data
/// set (thousands of samples) is tried; longer runs are strided evenly.
pub const MAX_CANDIDATES: usize = 10_000;

/// Runs [`rls`] on `est` and returns the iterate whose free-run simulation on `val` has
/// the lowest MSE (summed over outputs; diverging candidates are skipped). Candidates are
/// every `stride`-th iterate and the last; `stride = None` takes every iterate when there
/// are at most [`MAX_CANDIDATES`], else the stride that gives that many. Candidates are
/// evaluated in parallel; ties go to the earliest.
pub fn rls_best_validation(
    est: &IdData,
    val: &IdData,
    orders: ArxOrders,
    opts: RlsOptions,
    stride: Option<usize>,
) -> Result<RlsSelection, IdentError> {
    let iterates = est.len().saturating_sub(orders.lag());
    let stride = match stride {
        Some(0) => {
            return Err(IdentError::Range {
                name: "stride",
                value: 0.0,
                range: "the integers >= 1",
            });
        }
        Some(s) => s,
        None => iterates.div_ceil(MAX_CANDIDATES).max(1),
    };
    let mut cands: Vec<(usize, Vec<Vec<f64>>)> = Vec::new();
    let mut count = 0usize;
    let last = rls(est, orders, opts, |k, th| {
        count += 1;
        if count.is_multiple_of(stride) || count == iterates {
            cands.push((k, th.to_vec()));
        }
    })?;
    let nu = est.nu();
    let p = orders.params(est.ny(), nu);
    let scored: Vec<Option<f64>> = cands
        .par_iter()
        .map(|(_, th)| {
            let m = Arx::from_parts(
                orders,
                nu,
                est.ts(),
                th.clone(),
                vec![Mat::zeros(p, p); th.len()],
                vec![0.0; th.len()],
                0,
            )
            .ok()?;
            let sim = m.simulate(val).ok()?;
            let mse: f64 = (0..val.ny())
                .map(|j| super::validate::mse(val.y(j), &sim[j], orders.lag()))
                .sum();
            mse.is_finite().then_some(mse)
        })
        .collect();
    let best = scored
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.map(|s| (i, s)))
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    let Some((i, mse)) = best else {
        return Err(IdentError::Diverged {
            sample: val.len().min(orders.lag()),
        });
    };
    let sample = cands[i].0;
    // The chosen iterate again, with its P: the same updates in the same order.
    let model = if i == scored.len() - 1 {
        last
    } else {
        rls(&est.slice(0, sample + 1), orders, opts, |_, _| {})?
    };
    Ok(RlsSelection {
        model,
        sample,
        mse,
        candidates: scored.len(),
        stride,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_and_dynamic_updates_agree_bit_for_bit_and_keep_p_symmetric() {
        for p in [1usize, 2, 5, 7, 10] {
            let mut a = Rls::new(p, 2, 0.97, 1e4).unwrap();
            let mut b = a.clone();
            let mut x: u64 = 11;
            let mut rnd = || {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            };
            for _ in 0..500 {
                let phi: Vec<f64> = (0..p).map(|_| rnd()).collect();
                let y = [rnd(), rnd()];
                a.update(&phi, &y);
                b.update_dyn(&phi, &y);
                b.updates += 1;
                b.mu /= b.lambda;
            }
            assert_eq!(a.q, b.q, "p = {p}");
            assert_eq!(a.theta, b.theta, "p = {p}");
            let c = a.covariance();
            for i in 0..p {
                for j in 0..p {
                    assert_eq!(c[i * p + j].to_bits(), c[j * p + i].to_bits());
                }
            }
        }
    }
}
