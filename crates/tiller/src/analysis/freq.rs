//! Frequency response: G(jω) of a continuous model, G(e^{jωTs}) of a discrete one, with
//! its input and output delays; Bode magnitude and unwrapped phase, singular values,
//! Nyquist.
//!
//! A is reduced once to upper Hessenberg form H = Qᵀ A Q (Householder reflections); each
//! frequency then solves (xI − H) X = Qᵀ B by Gaussian elimination with adjacent-row
//! pivoting, which keeps the Hessenberg shape: O(n² m) per point instead of the O(n³) of a
//! fresh LU (Laub 1981, "Efficient multivariable frequency response computations").

use crate::c64;
use crate::error::{ModelError, Result};
use crate::lti::{Domain, StateSpace};
use faer::Mat;
use rayon::prelude::*;

/// A model prepared for evaluation at many frequencies (the Hessenberg form of A with B
/// and C transformed alike). Build it once, evaluate it at every point.
///
/// ```
/// use tiller::analysis::FreqEval;
/// use tiller::lti::{Domain, Tf, tf2ss};
/// // 1/(s + 1) at ω = 1: 1/(1 + j), |G| = 1/√2, phase −45°.
/// let g = tf2ss(&Tf::new(&[1.0], &[1.0, 1.0], Domain::Continuous)?)?;
/// let h = FreqEval::new(&g)?.at(1.0)?;
/// assert!((h[(0, 0)].norm() - 0.5f64.sqrt()).abs() < 1e-15);
/// assert!((h[(0, 0)].arg().to_degrees() + 45.0).abs() < 1e-12);
/// # Ok::<(), tiller::ModelError>(())
/// ```
#[derive(Clone, Debug)]
pub struct FreqEval {
    n: usize,
    m: usize,
    p: usize,
    /// H, row-major n×n.
    h: Vec<f64>,
    /// Qᵀ B, row-major n×m.
    qb: Vec<f64>,
    /// C Q, row-major p×n.
    cq: Vec<f64>,
    /// D, row-major p×m.
    d: Vec<f64>,
    /// The delay of each channel, row-major p×m: seconds, or samples when discrete.
    delay: Vec<f64>,
    domain: Domain,
    /// ‖H‖₁, the scale of the singularity test.
    scale: f64,
}

impl FreqEval {
    /// Reduces the model's A to Hessenberg form.
    pub fn new(sys: &StateSpace) -> Result<Self> {
        let (n, m, p) = (sys.n(), sys.m(), sys.p());
        if m == 0 || p == 0 {
            return Err(ModelError::NoChannels);
        }
        let mut h: Vec<f64> = (0..n * n).map(|k| sys.a()[(k / n, k % n)]).collect();
        let mut qb: Vec<f64> = (0..n * m).map(|k| sys.b()[(k / m, k % m)]).collect();
        let mut cq: Vec<f64> = (0..p * n).map(|k| sys.c()[(k / n, k % n)]).collect();
        hessenberg(n, &mut h, m, &mut qb, p, &mut cq);
        let scale = (0..n)
            .map(|j| (0..n).map(|i| h[i * n + j].abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let io = sys.io_delay();
        Ok(FreqEval {
            n,
            m,
            p,
            h,
            qb,
            cq,
            d: (0..p * m).map(|k| sys.d()[(k / m, k % m)]).collect(),
            delay: (0..p * m).map(|k| io[(k / m, k % m)]).collect(),
            domain: sys.domain(),
            scale,
        })
    }

    /// Outputs.
    pub fn p(&self) -> usize {
        self.p
    }

    /// Inputs.
    pub fn m(&self) -> usize {
        self.m
    }

    /// The model's domain.
    pub fn domain(&self) -> Domain {
        self.domain
    }

    /// The point of the frequency ω (rad/s): jω, or e^{jωTs}.
    pub fn point(&self, w: f64) -> c64 {
        match self.domain {
            Domain::Continuous => c64::new(0.0, w),
            Domain::Discrete(ts) => c64::from_polar(1.0, w * ts),
        }
    }

    /// The phase lag of channel (i, j)'s delay at ω, in radians (ωτ, or ωTs·d).
    pub fn delay_phase(&self, i: usize, j: usize, w: f64) -> f64 {
        let d = self.delay[i * self.m + j];
        match self.domain {
            Domain::Continuous => w * d,
            Domain::Discrete(ts) => w * ts * d,
        }
    }

    /// The response G(jω) (or G(e^{jωTs})) at ω rad/s with the delays, p×m.
    pub fn at(&self, w: f64) -> Result<Mat<c64>> {
        let mut out = vec![c64::new(0.0, 0.0); self.p * self.m];
        self.fill(w, true, &mut out)?;
        Ok(Mat::from_fn(self.p, self.m, |i, j| out[i * self.m + j]))
    }

    /// The rational part's response C (xI − A)⁻¹ B + D at any complex point x; an error
    /// when x is a pole.
    pub fn rational_at_point(&self, x: c64) -> Result<Mat<c64>> {
        let mut out = vec![c64::new(0.0, 0.0); self.p * self.m];
        self.solve(x, &mut out)?;
        Ok(Mat::from_fn(self.p, self.m, |i, j| out[i * self.m + j]))
    }

    /// Writes G at ω into `out` (row-major p×m), with the delays when `delays`.
    fn fill(&self, w: f64, delays: bool, out: &mut [c64]) -> Result<()> {
        self.solve(self.point(w), out)?;
        if delays {
            for i in 0..self.p {
                for j in 0..self.m {
                    let ph = self.delay_phase(i, j, w);
                    if ph != 0.0 {
                        out[i * self.m + j] *= c64::from_polar(1.0, -ph);
                    }
                }
            }
        }
        Ok(())
    }

    fn solve(&self, x: c64, out: &mut [c64]) -> Result<()> {
        let (n, m, p) = (self.n, self.m, self.p);
        let zero = c64::new(0.0, 0.0);
        let mut mm: Vec<c64> = self.h.iter().map(|&v| c64::new(-v, 0.0)).collect();
        for i in 0..n {
            mm[i * n + i] += x;
        }
        let mut r: Vec<c64> = self.qb.iter().map(|&v| c64::new(v, 0.0)).collect();
        // Only an exactly singular pivot is refused: near a pole (or a multiple pole near
        // the origin, whose pivots multiply to xⁿ) the response is large, not undefined.
        let tiny = f64::EPSILON * f64::EPSILON * (self.scale + x.norm());
        for k in 0..n {
            if k + 1 < n && mm[(k + 1) * n + k].norm() > mm[k * n + k].norm() {
                for j in k..n {
                    mm.swap(k * n + j, (k + 1) * n + j);
                }
                for j in 0..m {
                    r.swap(k * m + j, (k + 1) * m + j);
                }
            }
            let piv = mm[k * n + k];
            if piv.norm().is_nan() || piv.norm() <= tiny {
                return Err(pole_error(self.domain, x));
            }
            if k + 1 < n {
                let l = mm[(k + 1) * n + k] / piv;
                if l != zero {
                    for j in k + 1..n {
                        let v = mm[k * n + j];
                        mm[(k + 1) * n + j] -= l * v;
                    }
                    for j in 0..m {
                        let v = r[k * m + j];
                        r[(k + 1) * m + j] -= l * v;
                    }
                }
            }
        }
        for k in (0..n).rev() {
            for j in 0..m {
                let mut s = r[k * m + j];
                for l in k + 1..n {
                    s -= mm[k * n + l] * r[l * m + j];
                }
                r[k * m + j] = s / mm[k * n + k];
            }
        }
        for i in 0..p {
            for j in 0..m {
                let mut s = c64::new(self.d[i * m + j], 0.0);
                for l in 0..n {
                    s += self.cq[i * n + l] * r[l * m + j];
                }
                if !(s.re.is_finite() && s.im.is_finite()) {
                    return Err(pole_error(self.domain, x));
                }
                out[i * m + j] = s;
            }
        }
        Ok(())
    }
}

fn pole_error(domain: Domain, x: c64) -> ModelError {
    ModelError::Singular(format!(
        "{} = {} is a pole of the model: its frequency response is infinite there",
        domain.var(),
        crate::lti::fmt_complex(x)
    ))
}

/// Householder reduction of the row-major n×n `a` to upper Hessenberg form, the same
/// reflections applied to the rows of `b` (n×m) and the columns of `c` (p×n).
fn hessenberg(n: usize, a: &mut [f64], m: usize, b: &mut [f64], p: usize, c: &mut [f64]) {
    let mut v = vec![0.0; n];
    for k in 0..n.saturating_sub(2) {
        let len = n - k - 1;
        let x = |i: usize| a[(k + 1 + i) * n + k];
        let norm = (0..len).map(|i| x(i) * x(i)).sum::<f64>().sqrt();
        if norm == 0.0 {
            continue;
        }
        let alpha = -norm.copysign(x(0));
        for (i, vi) in v.iter_mut().take(len).enumerate() {
            *vi = x(i);
        }
        v[0] -= alpha;
        let vv: f64 = v[..len].iter().map(|t| t * t).sum();
        if vv == 0.0 {
            continue;
        }
        let beta = 2.0 / vv;
        // Rows k+1.. of A (columns k..) and of B: P = I − β v vᵀ from the left.
        for j in k..n {
            let s: f64 = (0..len).map(|i| v[i] * a[(k + 1 + i) * n + j]).sum();
            for i in 0..len {
                a[(k + 1 + i) * n + j] -= beta * s * v[i];
            }
        }
        for j in 0..m {
            let s: f64 = (0..len).map(|i| v[i] * b[(k + 1 + i) * m + j]).sum();
            for i in 0..len {
                b[(k + 1 + i) * m + j] -= beta * s * v[i];
            }
        }
        // Columns k+1.. of A and of C from the right.
        for i in 0..n {
            let s: f64 = (0..len).map(|l| a[i * n + k + 1 + l] * v[l]).sum();
            for l in 0..len {
                a[i * n + k + 1 + l] -= beta * s * v[l];
            }
        }
        for i in 0..p {
            let s: f64 = (0..len).map(|l| c[i * n + k + 1 + l] * v[l]).sum();
            for l in 0..len {
                c[i * n + k + 1 + l] -= beta * s * v[l];
            }
        }
        a[(k + 1) * n + k] = alpha;
        for i in 1..len {
            a[(k + 1 + i) * n + k] = 0.0;
        }
    }
}

/// The response at frequencies `w` (rad/s): `k`-th point, output `i`, input `j`.
#[derive(Clone, Debug)]
pub struct FreqResponse {
    /// Frequencies, rad/s.
    pub w: Vec<f64>,
    p: usize,
    m: usize,
    data: Vec<c64>,
}

impl FreqResponse {
    /// G_ij at the k-th frequency.
    pub fn at(&self, k: usize, i: usize, j: usize) -> c64 {
        self.data[k * self.p * self.m + i * self.m + j]
    }

    /// The p×m matrix at the k-th frequency.
    pub fn matrix(&self, k: usize) -> Mat<c64> {
        Mat::from_fn(self.p, self.m, |i, j| self.at(k, i, j))
    }

    /// Channel (i, j) over all frequencies.
    pub fn channel(&self, i: usize, j: usize) -> Vec<c64> {
        (0..self.w.len()).map(|k| self.at(k, i, j)).collect()
    }

    /// Outputs.
    pub fn p(&self) -> usize {
        self.p
    }

    /// Inputs.
    pub fn m(&self) -> usize {
        self.m
    }
}

fn check_frequencies(w: &[f64], increasing: bool) -> Result<()> {
    if w.is_empty() {
        return Err(ModelError::BadParameter(
            "the frequency grid is empty".into(),
        ));
    }
    for (k, &x) in w.iter().enumerate() {
        if !(x.is_finite() && x >= 0.0) {
            return Err(ModelError::BadParameter(format!(
                "frequency w[{k}] = {x}: frequencies must be finite and >= 0 rad/s"
            )));
        }
        if increasing && k > 0 && x <= w[k - 1] {
            return Err(ModelError::BadParameter(format!(
                "frequency w[{k}] = {x} is not above w[{}] = {}: the grid must increase",
                k - 1,
                w[k - 1]
            )));
        }
    }
    Ok(())
}

/// Evaluates `f` at every frequency in parallel blocks (the order of the results is the
/// grid's, whatever the threads).
fn eval_all(e: &FreqEval, w: &[f64], delays: bool) -> Result<Vec<c64>> {
    let pm = e.p * e.m;
    let mut data = vec![c64::new(0.0, 0.0); w.len() * pm];
    // A block of ~32k flops per task: below that the threads cost more than they save.
    let per = (32_768 / ((e.n + 1) * (e.n + 1) * e.m.max(1)).max(1)).clamp(1, 4096);
    data.par_chunks_mut(per * pm)
        .zip(w.par_chunks(per))
        .try_for_each(|(out, ws)| {
            for (o, &x) in out.chunks_mut(pm).zip(ws) {
                e.fill(x, delays, o)?;
            }
            Ok(())
        })?;
    Ok(data)
}

/// The frequency response at `w` (rad/s, each ≥ 0), delays included (MATLAB's
/// `freqresp`). A frequency that hits a pole is an error naming it.
///
/// ```
/// use tiller::analysis::freqresp;
/// use tiller::lti::{Domain, Tf, tf2ss};
/// // 1/(s + 1) with a 0.5 s input delay at ω = 2: |G| = 1/√5, phase −atan 2 − 1 rad.
/// let g = tf2ss(&Tf::new(&[1.0], &[1.0, 1.0], Domain::Continuous)?)?.with_delays(Some(vec![0.5]), None)?;
/// let r = freqresp(&g, &[2.0])?;
/// let h = r.at(0, 0, 0);
/// assert!((h.norm() - 0.2f64.sqrt()).abs() < 1e-15);
/// assert!((h.arg() + 2f64.atan() + 1.0).abs() < 1e-14);
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn freqresp(sys: &StateSpace, w: &[f64]) -> Result<FreqResponse> {
    check_frequencies(w, false)?;
    let e = FreqEval::new(sys)?;
    Ok(FreqResponse {
        w: w.to_vec(),
        p: e.p,
        m: e.m,
        data: eval_all(&e, w, true)?,
    })
}

/// The frequencies (rad/s) where a model's dynamics are: the poles' and zeros' natural
/// frequencies (a discrete z mapped to |ln z|/Ts), 1/τ of each continuous delay; those at
/// the origin left out.
pub(crate) fn features(sys: &StateSpace) -> Vec<f64> {
    let map = |z: c64| match sys.domain() {
        Domain::Continuous => z.norm(),
        Domain::Discrete(ts) => z.ln().norm() / ts,
    };
    let mut f: Vec<f64> = sys
        .poles()
        .unwrap_or_default()
        .into_iter()
        .map(map)
        .collect();
    if sys.m() == sys.p() {
        f.extend(sys.zeros().unwrap_or_default().into_iter().map(map));
    }
    if !sys.domain().is_discrete() {
        let io = sys.io_delay();
        f.extend(
            (0..sys.p())
                .flat_map(|i| (0..sys.m()).map(move |j| (i, j)))
                .filter_map(|(i, j)| {
                    let t = io[(i, j)];
                    (t > 0.0).then(|| 1.0 / t)
                }),
        );
    }
    f.retain(|&x| x.is_finite() && x > 1e-12);
    f
}

/// MATLAB-style automatic frequency grid: `points` log-spaced frequencies from a decade
/// below the slowest pole or zero (rounded down to a decade) to a decade above the fastest
/// (rounded up), or up to the Nyquist frequency π/Ts of a discrete model; 0.1 to 10 rad/s
/// when the model has no dynamics away from the origin.
///
/// ```
/// use tiller::analysis::default_frequencies;
/// use tiller::lti::{Domain, Tf, tf2ss};
/// let g = tf2ss(&Tf::new(&[1.0], &[1.0, 11.0, 10.0], Domain::Continuous)?)?; // poles 1, 10
/// let w = default_frequencies(&g, 500);
/// assert_eq!(w.len(), 500);
/// assert!((w[0] - 0.1).abs() < 1e-15 && (w[499] - 100.0).abs() < 1e-12);
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn default_frequencies(sys: &StateSpace, points: usize) -> Vec<f64> {
    let (lo, hi) = default_range(sys);
    logspace(lo, hi, points.max(2))
}

pub(crate) fn default_range(sys: &StateSpace) -> (f64, f64) {
    range_of(&features(sys), sys.domain())
}

/// The automatic range of a model whose dynamics are at the frequencies `f`.
pub(crate) fn range_of(f: &[f64], domain: Domain) -> (f64, f64) {
    let (fmin, fmax) = if f.is_empty() {
        (1.0, 1.0)
    } else {
        (
            f.iter().copied().fold(f64::INFINITY, f64::min),
            f.iter().copied().fold(0.0, f64::max),
        )
    };
    let mut lo = 10f64.powf(fmin.log10().floor() - 1.0);
    let mut hi = 10f64.powf(fmax.log10().ceil() + 1.0);
    if let Domain::Discrete(ts) = domain {
        hi = core::f64::consts::PI / ts;
        if lo >= hi / 10.0 {
            lo = hi / 1000.0;
        }
    }
    if lo >= hi {
        lo = hi / 100.0;
    }
    (lo, hi)
}

/// `n` log-spaced points from `lo` to `hi`, both included (`hi` exactly).
///
/// ```
/// let w = tiller::analysis::logspace(0.1, 10.0, 3);
/// assert!((w[1] - 1.0).abs() < 1e-15 && w[2] == 10.0);
/// ```
pub fn logspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![lo];
    }
    let (a, b) = (lo.log10(), hi.log10());
    (0..n)
        .map(|k| {
            if k == n - 1 {
                hi
            } else {
                10f64.powf(a + (b - a) * k as f64 / (n - 1) as f64)
            }
        })
        .collect()
}

/// Bode data: magnitude in dB and unwrapped phase in degrees, indexed
/// `[output][input][frequency]`.
#[derive(Clone, Debug)]
pub struct Bode {
    /// Frequencies, rad/s.
    pub w: Vec<f64>,
    /// 20 log₁₀ |G_ij(jω)|.
    pub mag_db: Vec<Vec<Vec<f64>>>,
    /// The phase of G_ij, unwrapped along the grid, in degrees.
    pub phase_deg: Vec<Vec<Vec<f64>>>,
}

/// Bode magnitude and phase at `w` (rad/s, positive and increasing), as MATLAB's `bode`:
/// the phase is continuous along the grid and starts from its low-frequency asymptote
/// 90°·k, where G ≈ c s^k as ω → 0 (or c (z − 1)^k), ±180° more for c < 0 on the side
/// the phase comes from: −90° for an integrator, −270° for 1/s³, +180° for −1/(s + 1),
/// −180° for 1/(s − 1). The
/// delays' phase −ωτ is added exactly, so a sparse grid does not lose turns of a delay.
///
/// ```
/// use tiller::analysis::bode;
/// use tiller::lti::{Domain, Tf, tf2ss};
/// // 1/s³: −60 dB per decade, phase −270° (not +90°).
/// let g = tf2ss(&Tf::new(&[1.0], &[1.0, 0.0, 0.0, 0.0], Domain::Continuous)?)?;
/// let b = bode(&g, &[0.1, 1.0, 10.0])?;
/// assert!((b.mag_db[0][0][0] - 60.0).abs() < 1e-9 && b.mag_db[0][0][2] + 60.0 < 1e-9);
/// assert!(b.phase_deg[0][0].iter().all(|p| (p + 270.0).abs() < 1e-9));
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn bode(sys: &StateSpace, w: &[f64]) -> Result<Bode> {
    check_frequencies(w, true)?;
    if w[0] == 0.0 {
        return Err(ModelError::BadParameter(
            "bode needs positive frequencies (the phase at w = 0 is undefined for an integrator)"
                .into(),
        ));
    }
    let e = FreqEval::new(sys)?;
    let (p, m) = (e.p, e.m);
    let g = eval_all(&e, w, false)?;
    // Warm-up: from four decades below the slowest dynamics up to w[0], where the phase
    // is its asymptote, at 20 points per decade.
    let f = features(sys);
    let fmin = f.iter().copied().fold(w[0], f64::min);
    let w_eps = fmin * 1e-4;
    let decades = (w[0] / w_eps).log10();
    let warm = logspace(w_eps, w[0], ((decades * 20.0).ceil() as usize).max(2));
    let gw = eval_all(&e, &warm, false)?;
    let g10 = e.rational_at_point(e.point(10.0 * w_eps))?;
    let mut mag_db = vec![vec![Vec::with_capacity(w.len()); m]; p];
    let mut phase_deg = vec![vec![Vec::with_capacity(w.len()); m]; p];
    for i in 0..p {
        for j in 0..m {
            let at = |data: &[c64], k: usize| data[k * p * m + i * m + j];
            let g0 = at(&gw, 0);
            let mut ph = if g0.norm() > 0.0 && g0.norm().is_finite() {
                let k = (g10[(i, j)].norm() / g0.norm()).log10().round();
                let rest = wrap_pi(g0.arg() - k * core::f64::consts::FRAC_PI_2);
                let mut asym = k * core::f64::consts::FRAC_PI_2;
                // A negative gain: +180° or −180° on the side the phase leaves from, as
                // atan2 puts it (−1/(s + 1) from +180°, 1/(s − 1) from −180°).
                if rest.abs() > core::f64::consts::FRAC_PI_2 {
                    asym += core::f64::consts::PI.copysign(rest);
                }
                asym + wrap_pi(g0.arg() - asym)
            } else {
                0.0
            };
            let mut last = g0.arg();
            for k in 1..warm.len() {
                let a = at(&gw, k).arg();
                ph += wrap_pi(a - last);
                last = a;
            }
            for (k, &wk) in w.iter().enumerate() {
                let v = at(&g, k);
                let a = v.arg();
                ph += wrap_pi(a - last);
                last = a;
                mag_db[i][j].push(20.0 * v.norm().log10());
                phase_deg[i][j].push((ph - e.delay_phase(i, j, wk)).to_degrees());
            }
        }
    }
    Ok(Bode {
        w: w.to_vec(),
        mag_db,
        phase_deg,
    })
}

/// An angle wrapped into (−π, π].
pub(crate) fn wrap_pi(x: f64) -> f64 {
    let t = core::f64::consts::TAU;
    let mut y = x - t * (x / t).round();
    if y <= -core::f64::consts::PI {
        y += t;
    }
    if y > core::f64::consts::PI {
        y -= t;
    }
    y
}

/// Singular values of G(jω) at each frequency, descending (MATLAB's `sigma`, absolute
/// values: 20 log₁₀ for dB). Input and output delays do not change them.
///
/// ```
/// use tiller::analysis::sigma;
/// use tiller::lti::{Domain, StateSpace};
/// use tiller::linalg::diag;
/// // diag(1/(s + 1), 2/(s + 1)) at ω = 0: σ = 2, 1.
/// let g = StateSpace::new(diag(&[-1.0, -1.0]), diag(&[1.0, 2.0]), diag(&[1.0, 1.0]), diag(&[0.0, 0.0]), Domain::Continuous)?;
/// let s = sigma(&g, &[0.0])?;
/// assert!((s[0][0] - 2.0).abs() < 1e-15 && (s[0][1] - 1.0).abs() < 1e-15);
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn sigma(sys: &StateSpace, w: &[f64]) -> Result<Vec<Vec<f64>>> {
    check_frequencies(w, false)?;
    let e = FreqEval::new(sys)?;
    let g = eval_all(&e, w, false)?;
    let (p, m) = (e.p, e.m);
    g.par_chunks(p * m)
        .map(|blk| {
            let a = Mat::from_fn(p, m, |i, j| blk[i * m + j]);
            a.singular_values()
                .map_err(|err| ModelError::Numerical(format!("SVD failed: {err:?}")))
        })
        .collect()
}

/// The Nyquist curve of a SISO model: G(jω) at each frequency, delays included.
///
/// ```
/// use tiller::analysis::nyquist;
/// use tiller::lti::{Domain, Tf, tf2ss};
/// let g = tf2ss(&Tf::new(&[2.0], &[1.0, 1.0], Domain::Continuous)?)?;
/// let z = nyquist(&g, &[0.0, 1.0])?;
/// assert!((z[0].re - 2.0).abs() < 1e-15 && (z[1].im + 1.0).abs() < 1e-15);
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn nyquist(sys: &StateSpace, w: &[f64]) -> Result<Vec<c64>> {
    if sys.p() != 1 || sys.m() != 1 {
        return Err(ModelError::NotSiso {
            what: "nyquist",
            outputs: sys.p(),
            inputs: sys.m(),
        });
    }
    Ok(freqresp(sys, w)?.channel(0, 0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::from_rows;

    #[test]
    fn hessenberg_matches_direct_evaluation() {
        let a = from_rows(&[
            vec![-1.0, 2.0, 0.5, 0.1],
            vec![0.3, -2.0, 1.0, -0.7],
            vec![1.1, 0.2, -3.0, 0.4],
            vec![-0.5, 0.9, 0.8, -0.6],
        ])
        .unwrap();
        let b = from_rows(&[
            vec![1.0, 0.0],
            vec![0.5, 2.0],
            vec![0.0, -1.0],
            vec![0.3, 0.3],
        ])
        .unwrap();
        let c = from_rows(&[vec![1.0, 0.0, 2.0, -1.0], vec![0.0, 1.0, 0.0, 0.5]]).unwrap();
        let d = from_rows(&[vec![0.1, 0.0], vec![0.0, 0.2]]).unwrap();
        for domain in [Domain::Continuous, Domain::Discrete(0.1)] {
            let sys = StateSpace::new(a.clone(), b.clone(), c.clone(), d.clone(), domain).unwrap();
            let e = FreqEval::new(&sys).unwrap();
            for w in [0.0, 0.3, 1.0, 7.0, 30.0] {
                let x = e.point(w);
                let h = e.at(w).unwrap();
                let r = sys.eval(x).unwrap();
                for i in 0..2 {
                    for j in 0..2 {
                        assert!((h[(i, j)] - r[(i, j)]).norm() < 1e-13 * (1.0 + r[(i, j)].norm()));
                    }
                }
            }
        }
    }

    #[test]
    fn a_pole_on_the_axis_is_named() {
        let g = StateSpace::new(
            from_rows(&[vec![0.0, 1.0], vec![-4.0, 0.0]]).unwrap(),
            from_rows(&[vec![0.0], vec![1.0]]).unwrap(),
            from_rows(&[vec![1.0, 0.0]]).unwrap(),
            from_rows(&[vec![0.0]]).unwrap(),
            Domain::Continuous,
        )
        .unwrap();
        // At the pole ±2j itself: refused, or (roundoff) a response beyond 1e12.
        match freqresp(&g, &[1.0, 2.0]) {
            Err(e) => assert!(e.to_string().contains("pole"), "{e}"),
            Ok(r) => assert!(r.at(1, 0, 0).norm() > 1e12),
        }
        assert!(
            bode(&g, &[1.0, 1.0])
                .unwrap_err()
                .to_string()
                .contains("increase")
        );
        assert!(freqresp(&g, &[f64::NAN]).is_err());
    }

    #[test]
    fn wrap() {
        assert_eq!(wrap_pi(core::f64::consts::PI), core::f64::consts::PI);
        assert_eq!(wrap_pi(-core::f64::consts::PI), core::f64::consts::PI);
        assert!((wrap_pi(7.0) - (7.0 - core::f64::consts::TAU)).abs() < 1e-15);
    }
}
