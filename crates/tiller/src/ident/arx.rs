//! ARX models, MATLAB's `arx`: A(q) y(k) = B(q) u(k − nk) + e(k), estimated by least
//! squares through a QR factorisation.

use super::data::IdData;
use super::lsq;
use crate::error::IdentError;
use crate::lti::{Domain, StateSpace, TfMatrix, ss2tf};
use faer::reborrow::ReborrowMut as _;
use faer::{Mat, MatMut};
use rayon::prelude::*;

/// The orders of an ARX model: `na` poles (lags of every output), `nb` coefficients of
/// each input polynomial, `nk` samples of input delay.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ArxOrders {
    /// Order of A(q).
    pub na: usize,
    /// Number of coefficients of each B(q).
    pub nb: usize,
    /// Input delay in samples.
    pub nk: usize,
}

impl ArxOrders {
    /// Orders (na, nb, nk).
    pub fn new(na: usize, nb: usize, nk: usize) -> ArxOrders {
        ArxOrders { na, nb, nk }
    }

    /// The largest lag: regression rows start at this sample.
    pub fn lag(&self) -> usize {
        let ub = if self.nb == 0 {
            0
        } else {
            self.nk + self.nb - 1
        };
        self.na.max(ub)
    }

    /// Parameters per output for `ny` outputs and `nu` inputs: ny·na + nu·nb.
    pub fn params(&self, ny: usize, nu: usize) -> usize {
        ny * self.na + nu * self.nb
    }
}

/// An estimated ARX model. For output j,
///
/// y_j(k) + Σ_l Σ_{i=1..na} a_{jl,i} y_l(k − i) = Σ_m Σ_{i=0..nb−1} b_{jm,i} u_m(k − nk − i) + e_j(k),
///
/// and its parameter vector θ_j = [a_{j1,1..na}, …, a_{j ny,1..na}, b_{j1,0..nb−1}, …,
/// b_{j nu,0..nb−1}] (SISO: [a1 … a_na, b0 … b_(nb−1)], MATLAB's order).
#[derive(Clone, Debug, PartialEq)]
pub struct Arx {
    orders: ArxOrders,
    ny: usize,
    nu: usize,
    ts: f64,
    theta: Vec<Vec<f64>>,
    sigma2: Vec<f64>,
    cov: Vec<Mat<f64>>,
    rows: usize,
}

/// Writes the regressor φ(k) of sample `k` into `out`, reading the outputs from `y` (the
/// measured ones for estimation and prediction, the simulated ones for a free run).
#[inline]
pub(crate) fn arx_regressor(
    o: &ArxOrders,
    y: &[Vec<f64>],
    u: &[Vec<f64>],
    k: usize,
    out: &mut [f64],
) {
    // Offsets by addition, not `chunks_exact`: its length division is an integer `div`
    // per call, which cost as much as the copies.
    let (na, nb) = (o.na, o.nb);
    let mut at = 0;
    for yl in y {
        for (v, s) in out[at..at + na].iter_mut().zip(yl[k - na..k].iter().rev()) {
            *v = -s;
        }
        at += na;
    }
    if nb > 0 {
        let hi = k - o.nk + 1;
        for um in u {
            for (v, s) in out[at..at + nb]
                .iter_mut()
                .zip(um[hi - nb..hi].iter().rev())
            {
                *v = *s;
            }
            at += nb;
        }
    }
}

/// Enough regression rows for the parameters.
pub(crate) fn check_rows(data: &IdData, o: &ArxOrders) -> Result<(), IdentError> {
    if data.nu() > 0 && o.nb == 0 && o.na == 0 {
        return Err(IdentError::Structure(
            "na = nb = 0: the model has no parameters".into(),
        ));
    }
    let p = o.params(data.ny(), data.nu());
    let n = data.len();
    let rows = n.saturating_sub(o.lag());
    if p == 0 || rows <= p {
        return Err(IdentError::TooFewSamples {
            samples: n,
            rows,
            params: p,
        });
    }
    Ok(())
}

/// Persistent excitation of each input of order nb: the rank of its nb-lag Hankel matrix.
pub(crate) fn check_excitation(data: &IdData, o: &ArxOrders) -> Result<(), IdentError> {
    let n = data.len();
    if o.nb > 0 {
        for (m, u) in data.inputs().iter().enumerate() {
            let r = lsq::streamed_r(o.nb - 1..n, o.nb, |k0, k1, mut blk| {
                for i in 0..o.nb {
                    for k in k0..k1 {
                        blk[(k - k0, i)] = u[k - i];
                    }
                }
            });
            let rank = lsq::rank(r.as_ref(), n);
            if rank < o.nb {
                return Err(IdentError::NotExciting {
                    input: data.u_names()[m].clone(),
                    order: o.nb,
                    rank,
                });
            }
        }
    }
    Ok(())
}

/// Fills rows `k0..k1` of [Φ | Y] (column by column: each column is a shifted signal).
pub(crate) fn fill_regression(
    o: &ArxOrders,
    data: &IdData,
    k0: usize,
    k1: usize,
    mut blk: MatMut<'_, f64>,
) {
    let mut c = 0;
    for yl in data.outputs() {
        for i in 1..=o.na {
            let col = blk.rb_mut().col_mut(c).try_as_col_major_mut().unwrap();
            for (d, s) in col.as_slice_mut().iter_mut().zip(&yl[k0 - i..k1 - i]) {
                *d = -s;
            }
            c += 1;
        }
    }
    for um in data.inputs() {
        for i in 0..o.nb {
            let col = blk.rb_mut().col_mut(c).try_as_col_major_mut().unwrap();
            col.as_slice_mut()
                .copy_from_slice(&um[k0 - o.nk - i..k1 - o.nk - i]);
            c += 1;
        }
    }
    for yj in data.outputs() {
        let col = blk.rb_mut().col_mut(c).try_as_col_major_mut().unwrap();
        col.as_slice_mut().copy_from_slice(&yj[k0..k1]);
        c += 1;
    }
}

/// Estimates an ARX model by least squares (MATLAB's `arx(data, [na nb nk])`): one
/// regression row per sample from the largest lag on (no zero initial conditions), solved
/// by QR of [Φ | Y], so the outputs share one factorisation. The parameter covariance is
/// σ_j² (ΦᵀΦ)⁻¹ with σ_j² = RSS_j / (rows − parameters).
///
/// Errors: too few samples, an input that is not persistently exciting of order nb, a
/// regressor matrix of deficient rank.
///
/// ```
/// use tiller::ident::{arx, ArxOrders, IdData};
/// // y(k) = 0.9 y(k−1) + 0.5 u(k−1), noise-free: the estimate is exact.
/// let u: Vec<f64> = (0..50).map(|k| if (k * 7) % 5 < 2 { 1.0 } else { -1.0 }).collect();
/// let mut y = vec![0.0; 50];
/// for k in 1..50 { y[k] = 0.9 * y[k - 1] + 0.5 * u[k - 1]; }
/// let m = arx(&IdData::new(1.0, vec![u], vec![y])?, ArxOrders::new(1, 1, 1))?;
/// assert!((m.theta(0)[0] + 0.9).abs() < 1e-12 && (m.theta(0)[1] - 0.5).abs() < 1e-12);
/// # Ok::<(), tiller::IdentError>(())
/// ```
pub fn arx(data: &IdData, orders: ArxOrders) -> Result<Arx, IdentError> {
    check_rows(data, &orders)?;
    let (ny, nu) = (data.ny(), data.nu());
    let p = orders.params(ny, nu);
    let n = data.len();
    let rows = n - orders.lag();
    let r = lsq::streamed_r(orders.lag()..n, p + ny, |k0, k1, blk| {
        fill_regression(&orders, data, k0, k1, blk)
    });
    let r11 = r.as_ref().submatrix(0, 0, p, p);
    let rank = lsq::rank(r11, rows);
    if rank < p {
        // A full-rank regressor implies inputs exciting of order nb; a deficient one is
        // named after the input when that is the cause.
        check_excitation(data, &orders)?;
        return Err(IdentError::RankDeficient { rank, params: p });
    }
    let theta = lsq::back_substitute(r11, r.as_ref().submatrix(0, p, p, ny));
    let sigma2: Vec<f64> = (0..ny)
        .map(|j| {
            let rss: f64 = (0..=j).map(|i| r[(p + i, p + j)].powi(2)).sum();
            rss / (rows - p) as f64
        })
        .collect();
    let g = lsq::inverse_gram(r11);
    Ok(Arx {
        orders,
        ny,
        nu,
        ts: data.ts(),
        theta: (0..ny)
            .map(|j| (0..p).map(|i| theta[(i, j)]).collect())
            .collect(),
        cov: sigma2.iter().map(|&s| scaled(&g, s)).collect(),
        sigma2,
        rows,
    })
}

impl Arx {
    /// A model from its parameters: `theta[j]` for output j (layout as in [`Arx`]),
    /// `cov[j]` the covariance of θ_j (p×p), `sigma2[j]` the noise variance of output j,
    /// `rows` the regression rows behind the estimate.
    pub fn from_parts(
        orders: ArxOrders,
        nu: usize,
        ts: f64,
        theta: Vec<Vec<f64>>,
        cov: Vec<Mat<f64>>,
        sigma2: Vec<f64>,
        rows: usize,
    ) -> Result<Arx, IdentError> {
        let ny = theta.len();
        let p = orders.params(ny, nu);
        if ny == 0 || theta.iter().any(|t| t.len() != p) {
            return Err(IdentError::Structure(format!(
                "ARX({}, {}, {}) with {ny} outputs and {nu} inputs has {p} parameters per output",
                orders.na, orders.nb, orders.nk
            )));
        }
        if cov.len() != ny
            || cov.iter().any(|c| c.nrows() != p || c.ncols() != p)
            || sigma2.len() != ny
        {
            return Err(IdentError::Structure(format!(
                "{ny} covariances of {p}x{p} and {ny} variances expected"
            )));
        }
        if !crate::lti::valid_ts(ts) {
            return Err(crate::ModelError::BadSampleTime(ts).into());
        }
        Ok(Arx {
            orders,
            ny,
            nu,
            ts,
            theta,
            sigma2,
            cov,
            rows,
        })
    }

    /// The orders.
    pub fn orders(&self) -> ArxOrders {
        self.orders
    }
    /// Outputs.
    pub fn ny(&self) -> usize {
        self.ny
    }
    /// Inputs.
    pub fn nu(&self) -> usize {
        self.nu
    }
    /// Sample time.
    pub fn ts(&self) -> f64 {
        self.ts
    }
    /// Regression rows the estimate used.
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// θ of output j.
    pub fn theta(&self, j: usize) -> &[f64] {
        &self.theta[j]
    }
    /// The noise variance σ_j² of each output (residual sum of squares over rows −
    /// parameters).
    pub fn noise_variance(&self) -> &[f64] {
        &self.sigma2
    }
    /// The covariance of θ_j (least squares: σ_j² (ΦᵀΦ)⁻¹).
    pub fn covariance(&self, j: usize) -> &Mat<f64> {
        &self.cov[j]
    }
    /// Standard deviations of θ_j (square roots of the covariance's diagonal).
    pub fn theta_std(&self, j: usize) -> Vec<f64> {
        let c = &self.cov[j];
        (0..c.nrows()).map(|i| c[(i, i)].max(0.0).sqrt()).collect()
    }

    /// A(q) as polynomials in q⁻¹: `a[j][l]` = [δ_jl, a_{jl,1}, …, a_{jl,na}].
    pub fn a(&self) -> Vec<Vec<Vec<f64>>> {
        let na = self.orders.na;
        (0..self.ny)
            .map(|j| {
                (0..self.ny)
                    .map(|l| {
                        let mut p = vec![if j == l { 1.0 } else { 0.0 }];
                        p.extend_from_slice(&self.theta[j][l * na..(l + 1) * na]);
                        p
                    })
                    .collect()
            })
            .collect()
    }

    /// B(q) as polynomials in q⁻¹ with the delay's leading zeros (MATLAB's `B`):
    /// `b[j][m]` = [0 (nk times), b_{jm,0}, …, b_{jm,nb−1}].
    pub fn b(&self) -> Vec<Vec<Vec<f64>>> {
        let (na, nb, nk) = (self.orders.na, self.orders.nb, self.orders.nk);
        let off = self.ny * na;
        (0..self.ny)
            .map(|j| {
                (0..self.nu)
                    .map(|m| {
                        let mut p = vec![0.0; nk];
                        p.extend_from_slice(&self.theta[j][off + m * nb..off + (m + 1) * nb]);
                        p
                    })
                    .collect()
            })
            .collect()
    }

    /// Samples of the input delay beyond the one a sampled plant always has: nk − 1
    /// (0 when nk ≤ 1, or without inputs). [`Arx::to_ss`] and [`Arx::to_tf`] carry it
    /// as the model's input delay, as `tiller tf` shows a delayed model: the rational
    /// part keeps one sample (z⁻¹), so that it has no poles at z = 0 from the delay and
    /// converts to continuous time.
    pub fn input_delay(&self) -> usize {
        if self.orders.nb == 0 {
            0
        } else {
            self.orders.nk.saturating_sub(1)
        }
    }

    /// The realisation of the difference equation with `nk` samples of delay: the state
    /// holds the past outputs y(k−1…k−na) and inputs u(k−1…k−nk−nb+1), so it is not
    /// minimal for MIMO.
    fn realisation(&self, nk: usize) -> Result<StateSpace, IdentError> {
        let o = ArxOrders { nk, ..self.orders };
        let (ny, nu, na) = (self.ny, self.nu, o.na);
        let mu = if o.nb == 0 { 0 } else { o.nk + o.nb - 1 };
        let n = ny * na + nu * mu;
        let mut c = Mat::zeros(ny, n);
        let mut d = Mat::zeros(ny, nu);
        for j in 0..ny {
            for l in 0..ny {
                for i in 1..=na {
                    c[(j, (i - 1) * ny + l)] = -self.theta[j][l * na + i - 1];
                }
            }
            for m in 0..nu {
                for i in 0..o.nb {
                    let lag = o.nk + i;
                    let v = self.theta[j][ny * na + m * o.nb + i];
                    if lag == 0 {
                        d[(j, m)] = v;
                    } else {
                        c[(j, ny * na + (lag - 1) * nu + m)] = v;
                    }
                }
            }
        }
        // x = [y(k−1); …; y(k−na); u(k−1); …; u(k−mu)], blocks of ny and nu.
        let mut a = Mat::zeros(n, n);
        let mut b = Mat::zeros(n, nu);
        if na > 0 {
            for j in 0..ny {
                for col in 0..n {
                    a[(j, col)] = c[(j, col)];
                }
                for m in 0..nu {
                    b[(j, m)] = d[(j, m)];
                }
            }
            for i in ny..ny * na {
                a[(i, i - ny)] = 1.0;
            }
        }
        if mu > 0 {
            let u0 = ny * na;
            for m in 0..nu {
                b[(u0 + m, m)] = 1.0;
            }
            for i in u0 + nu..n {
                a[(i, i - nu)] = 1.0;
            }
        }
        Ok(StateSpace::new(a, b, c, d, Domain::Discrete(self.ts))?)
    }

    fn delays(&self, s: StateSpace) -> Result<StateSpace, IdentError> {
        let d = self.input_delay();
        if d == 0 {
            return Ok(s);
        }
        Ok(s.with_delays(Some(vec![d as f64; self.nu]), None)?)
    }

    /// The rational part's transfer matrix G(z) in descending powers of z, as `tiller tf`
    /// writes it (SISO: B(z⁻¹) z^(−min(nk, 1)) / A(z⁻¹) brought to positive powers), with
    /// [`Arx::input_delay`] samples of input delay beside it.
    pub fn to_tf(&self) -> Result<TfMatrix, IdentError> {
        let nk = self.orders.nk - self.input_delay();
        if self.ny == 1 && self.nu == 1 {
            let a = &self.a()[0][0];
            let b = &self.b()[0][0][self.input_delay()..];
            let len = a.len().max(b.len());
            let pad = |v: &[f64]| {
                let mut w = v.to_vec();
                w.resize(len, 0.0);
                w
            };
            let g = crate::lti::Tf::new(&pad(b), &pad(a), Domain::Discrete(self.ts))?;
            return Ok(TfMatrix::siso(g));
        }
        Ok(ss2tf(&self.realisation(nk)?)?)
    }

    /// A minimal state-space model: the rational part (from its transfer function for
    /// SISO, a minimal realisation of the difference equation for MIMO) with
    /// [`Arx::input_delay`] samples of input delay.
    pub fn to_ss(&self) -> Result<StateSpace, IdentError> {
        let nk = self.orders.nk - self.input_delay();
        let s = if self.ny == 1 && self.nu == 1 {
            crate::lti::tf2ss(self.to_tf()?.get(0, 0))?
        } else {
            crate::lti::minreal(&self.realisation(nk)?, None)?
        };
        self.delays(s)
    }

    /// One-step-ahead prediction ŷ(k|k−1) = φ(k)ᵀθ from the measured past; the first
    /// `lag` samples are the measured ones.
    pub fn predict(&self, data: &IdData) -> Result<Vec<Vec<f64>>, IdentError> {
        self.per_sample(data, false, |_, _, v| v)
    }

    /// The one-step prediction errors ε(k) = y(k) − φ(k)ᵀθ for k ≥ `lag` (one vector per
    /// output, N − lag long): what the residual tests read, without a copy of the outputs.
    pub fn residuals(&self, data: &IdData) -> Result<Vec<Vec<f64>>, IdentError> {
        self.per_sample(data, true, |j, k, v| data.y(j)[k] - v)
    }

    /// `f(j, k, φ(k)ᵀθ_j)` for every output j and sample k ≥ lag, in parallel blocks (each
    /// reads only measured data); below the lag the measured output, or nothing when
    /// `from_lag` (the vectors then start at sample lag).
    fn per_sample<F>(
        &self,
        data: &IdData,
        from_lag: bool,
        f: F,
    ) -> Result<Vec<Vec<f64>>, IdentError>
    where
        F: Fn(usize, usize, f64) -> f64 + Sync,
    {
        self.check_data(data)?;
        let (lag, n) = (self.orders.lag(), data.len());
        let (head, skip) = if from_lag {
            (0, lag.min(n))
        } else {
            (lag.min(n), 0)
        };
        const BLOCK: usize = 1 << 14;
        let mut out: Vec<Vec<f64>> = Vec::with_capacity(self.ny);
        for (j, th) in self.theta.iter().enumerate() {
            let mut o_j = vec![0.0; n - skip];
            o_j[..head].copy_from_slice(&data.y(j)[..head]);
            o_j.par_chunks_mut(BLOCK)
                .enumerate()
                .for_each(|(c, chunk)| {
                    let k0 = (c * BLOCK + skip).max(lag);
                    let at = k0 - (c * BLOCK + skip);
                    let part = &mut chunk[at..];
                    self.terms(th, data, true, k0, part);
                    for (k, v) in (k0..).zip(part.iter_mut()) {
                        *v = f(j, k, *v);
                    }
                });
            out.push(o_j);
        }
        Ok(out)
    }

    /// Writes φ(k)ᵀθ for k = k0… into `out` (k0 ≥ lag), the output terms only when
    /// `outputs`: one shifted axpy per coefficient over the block, so the sums run along
    /// contiguous slices (vectorised) instead of a regressor rebuilt per sample. Each
    /// sample's terms are added in the regressor's order.
    fn terms(&self, th: &[f64], data: &IdData, outputs: bool, k0: usize, out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // The same operations in the same order on wider lanes (no fused
            // multiply-adds): the same numbers bit for bit.
            #[target_feature(enable = "avx2")]
            unsafe fn avx2(
                m: &Arx,
                th: &[f64],
                d: &IdData,
                outputs: bool,
                k0: usize,
                out: &mut [f64],
            ) {
                m.terms_body(th, d, outputs, k0, out)
            }
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { avx2(self, th, data, outputs, k0, out) };
        }
        self.terms_body(th, data, outputs, k0, out)
    }

    #[inline(always)]
    fn terms_body(&self, th: &[f64], data: &IdData, outputs: bool, k0: usize, out: &mut [f64]) {
        let o = self.orders;
        let (na, nb, len) = (o.na, o.nb, out.len());
        out.iter_mut().for_each(|v| *v = 0.0);
        let mut at = 0;
        for yl in data.outputs() {
            if outputs {
                for i in 1..=na {
                    let c = -th[at + i - 1];
                    for (v, s) in out.iter_mut().zip(&yl[k0 - i..k0 - i + len]) {
                        *v += c * s;
                    }
                }
            }
            at += na;
        }
        for um in data.inputs() {
            for i in 0..nb {
                let c = th[at + i];
                let from = k0 - o.nk - i;
                for (v, s) in out.iter_mut().zip(&um[from..from + len]) {
                    *v += c * s;
                }
            }
            at += nb;
        }
    }

    /// Free-run simulation from the measured inputs, started from the measured first
    /// `lag` outputs (MATLAB's `compare` with those as initial conditions).
    ///
    /// The input part Σ b u of each sample does not depend on the simulated outputs, so it
    /// is computed first, in parallel; the sequential recursion then only adds the
    /// −Σ a y terms, the most recent output last, which keeps its critical path to one
    /// multiply and one add per sample.
    pub fn simulate(&self, data: &IdData) -> Result<Vec<Vec<f64>>, IdentError> {
        self.check_data(data)?;
        let o = self.orders;
        let (n, lag, ny, na) = (data.len(), o.lag(), self.ny, o.na);
        const BLOCK: usize = 1 << 14;
        let mut sim: Vec<Vec<f64>> = Vec::with_capacity(ny);
        for (j, th) in self.theta.iter().enumerate() {
            // The input terms first, in parallel blocks; the output recursion after.
            let mut x = vec![0.0; n];
            x.par_chunks_mut(BLOCK).enumerate().for_each(|(c, chunk)| {
                let k0 = (c * BLOCK).max(lag);
                if k0 < c * BLOCK + chunk.len() {
                    self.terms(th, data, false, k0, &mut chunk[k0 - c * BLOCK..]);
                }
            });
            let head = lag.min(n);
            x[..head].copy_from_slice(&data.y(j)[..head]);
            sim.push(x);
        }
        if ny == 1 {
            // SISO: the y(k − 1) term last, so only one product and one subtraction lie
            // on the sample-to-sample chain.
            let a = &self.theta[0][..na];
            let y = &mut sim[0];
            for k in lag..n {
                let mut acc = y[k];
                for i in (2..=na).rev() {
                    acc -= a[i - 1] * y[k - i];
                }
                if na >= 1 {
                    acc -= a[0] * y[k - 1];
                }
                if !acc.is_finite() {
                    return Err(IdentError::Diverged { sample: k });
                }
                y[k] = acc;
            }
            return Ok(sim);
        }
        for k in lag..n {
            for j in 0..ny {
                let a = &self.theta[j][..ny * na];
                let mut acc = sim[j][k];
                for (l, al) in a.chunks_exact(na.max(1)).enumerate().rev() {
                    for i in (1..=na).rev() {
                        acc -= al[i - 1] * sim[l][k - i];
                    }
                }
                if !acc.is_finite() {
                    return Err(IdentError::Diverged { sample: k });
                }
                sim[j][k] = acc;
            }
        }
        Ok(sim)
    }

    fn check_data(&self, data: &IdData) -> Result<(), IdentError> {
        if data.ny() != self.ny || data.nu() != self.nu {
            return Err(IdentError::Structure(format!(
                "the model has {} outputs and {} inputs, the data {} and {}",
                self.ny,
                self.nu,
                data.ny(),
                data.nu()
            )));
        }
        if data.len() <= self.orders.lag() {
            return Err(IdentError::TooFewSamples {
                samples: data.len(),
                rows: 0,
                params: self.orders.params(self.ny, self.nu),
            });
        }
        Ok(())
    }
}

/// Σ aᵢ bᵢ over the shorter length, in four interleaved partial sums (long dot products
/// of the residual tests run at the speed of the loads instead of the adds' latency).
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for i in 0..4 {
            s[i] += x[i] * y[i];
        }
    }
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

/// `s·m`.
pub(crate) fn scaled(m: &Mat<f64>, s: f64) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| s * m[(i, j)])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two outputs, two inputs, pseudo-random signals, and several orders.
    fn data(n: usize) -> IdData {
        let mut rng = crate::rng::Rng::new(7);
        let mut rnd = || rng.uniform() - 0.5;
        let u: Vec<Vec<f64>> = (0..2).map(|_| (0..n).map(|_| rnd()).collect()).collect();
        let y: Vec<Vec<f64>> = (0..2).map(|_| (0..n).map(|_| rnd()).collect()).collect();
        IdData::new(0.1, u, y).unwrap()
    }

    #[test]
    fn block_terms_are_the_regressor_products() {
        let d = data(40_000);
        for o in [
            ArxOrders::new(2, 3, 2),
            ArxOrders::new(1, 1, 0),
            ArxOrders::new(0, 2, 1),
            ArxOrders::new(3, 0, 1),
        ] {
            let m = arx(&d, o).unwrap();
            let (lag, p) = (o.lag(), o.params(2, 2));
            let pred = m.predict(&d).unwrap();
            let eps = m.residuals(&d).unwrap();
            let mut phi = vec![0.0; p];
            for j in 0..2 {
                assert_eq!(&pred[j][..lag], &d.y(j)[..lag]);
                for k in (lag..d.len()).step_by(997).chain([d.len() - 1]) {
                    arx_regressor(&o, d.outputs(), d.inputs(), k, &mut phi);
                    let want: f64 = phi.iter().zip(m.theta(j)).map(|(a, b)| a * b).sum();
                    assert!((pred[j][k] - want).abs() < 1e-12, "{o:?} y{j} k={k}");
                    assert!((eps[j][k - lag] - (d.y(j)[k] - want)).abs() < 1e-12);
                }
                // The AVX2 build and the baseline give the same bits.
                let mut a = vec![0.0; 5000];
                let mut b = a.clone();
                m.terms(m.theta(j), &d, true, lag + 3, &mut a);
                m.terms_body(m.theta(j), &d, true, lag + 3, &mut b);
                assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
            }
        }
    }
}
