//! Response metrics and performance indices (definitions in docs/metrics.md).
//!
//! - [`step_info`]: MATLAB `stepinfo` semantics on sampled data — rise time between the
//!   interpolated crossings of 10 % and 90 % of the step, settling time at the interpolated
//!   last exit of the band |y − y_f| ≤ 2 % |y_f − y₀|, overshoot and undershoot in percent
//!   of |y_f − y₀|, peak = max |y| and its sample time.
//! - [`regulation_settling`]: the first sample time after which |x| stays within an
//!   absolute band (the USV thesis's regulation settling).
//! - [`mean_square`], [`variance`]: the helicopter thesis's J = (1/N) Σ e² and σ² with
//!   divisor N; [`iae`], [`ise`], [`itae`]: time integrals by the trapezoid rule.
//! - [`Indices`]: all of them per channel for a recorded run; [`RunningIndices`]: the same
//!   accumulated while the run goes, storing nothing.

use crate::signal::Trace;

/// Which tool's definitions [`step_info`] follows (docs/metrics.md compares them).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum StepConvention {
    /// MATLAB `stepinfo`: levels and bands relative to the step Δ = y_f − y₀, crossings
    /// and the settling instant interpolated between samples.
    #[default]
    Matlab,
    /// python-control `step_info`: levels and bands relative to y_f itself (a response
    /// from rest), crossings and the settling instant at samples (the first sample at or
    /// beyond a level; the sample after the last one with |y/y_f − 1| ≥ the threshold),
    /// overshoot (max(sgn·y) − |y_f|)/|y_f| and undershoot −y_min/y_f when opposite in
    /// sign to y_f. `y0` is not used.
    PythonControl,
}

/// Options of [`step_info`] (MATLAB's defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInfoOptions {
    /// Settling band as a fraction of |y_f − y₀| (0.02).
    pub settling_threshold: f64,
    /// Rise-time limits as fractions of the step (0.1, 0.9).
    pub rise_limits: (f64, f64),
    /// The definitions.
    pub convention: StepConvention,
}

impl Default for StepInfoOptions {
    fn default() -> Self {
        StepInfoOptions {
            settling_threshold: 0.02,
            rise_limits: (0.1, 0.9),
            convention: StepConvention::Matlab,
        }
    }
}

impl StepInfoOptions {
    /// python-control's `step_info` with its defaults (2 %, 10–90 %).
    pub fn python_control() -> Self {
        StepInfoOptions {
            convention: StepConvention::PythonControl,
            ..StepInfoOptions::default()
        }
    }
}

/// python-control's definitions (see [`StepConvention::PythonControl`]).
fn step_info_pc(t: &[f64], y: &[f64], yf: f64, o: &StepInfoOptions) -> StepInfo {
    let (peak, peak_time) = first_peak(t, y);
    if yf == 0.0 || !yf.is_finite() {
        return StepInfo {
            rise_time: None,
            settling_time: None,
            overshoot: 0.0,
            undershoot: 0.0,
            peak,
            peak_time,
        };
    }
    let sgn = yf.signum();
    let first = |frac: f64| (0..y.len()).find(|&k| sgn * (y[k] - frac * yf) >= 0.0);
    let rise_time = match (first(o.rise_limits.0), first(o.rise_limits.1)) {
        (Some(a), Some(b)) => Some(t[b] - t[a]),
        _ => None,
    };
    let settled = (0..y.len())
        .rev()
        .find(|&k| (y[k] / yf - 1.0).abs() >= o.settling_threshold)
        .map_or(0, |k| k + 1);
    let settling_time = t.get(settled).copied();
    let y_os = y.iter().map(|v| sgn * v).fold(f64::NEG_INFINITY, f64::max);
    let dy = y_os.abs() - yf.abs();
    let overshoot = if dy > 0.0 {
        (100.0 * dy / yf).abs()
    } else {
        0.0
    };
    let y_us = y
        .iter()
        .copied()
        .fold(y[0], |m, v| if sgn * v < sgn * m { v } else { m });
    let undershoot = if sgn * y_us < 0.0 {
        -100.0 * y_us / yf
    } else {
        0.0
    };
    StepInfo {
        rise_time,
        settling_time,
        overshoot,
        undershoot,
        peak,
        peak_time,
    }
}

/// Step-response characteristics. Times are in the units of `t`; `None` when undefined
/// (the response never reaches the level, or is still outside the band at the end).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInfo {
    /// Time from the first crossing of y₀ + 0.1 Δ to the first crossing of y₀ + 0.9 Δ.
    pub rise_time: Option<f64>,
    /// Time after which |y − y_f| stays within the band (from t[0]).
    pub settling_time: Option<f64>,
    /// 100 · max(0, (peak in the step direction − y_f)/|Δ|).
    pub overshoot: f64,
    /// 100 · max(0, (excursion against the step direction from y₀)/|Δ|).
    pub undershoot: f64,
    /// max |y|.
    pub peak: f64,
    /// Time of the first sample where |y| reaches its maximum.
    pub peak_time: f64,
}

/// max |y| and the time of its first sample: on an exact plateau MATLAB and python-control
/// both report where the maximum is first reached (a deadbeat step peaks at one sample).
fn first_peak(t: &[f64], y: &[f64]) -> (f64, f64) {
    let (pk, peak) = y
        .iter()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |(i, m), (k, v)| {
            if v.abs() > m { (k, v.abs()) } else { (i, m) }
        });
    (peak, t[pk])
}

/// First time `y` crosses `level` going from `y[0]`'s side, linearly interpolated.
fn first_crossing(t: &[f64], y: &[f64], level: f64, up: bool) -> Option<f64> {
    let reached = |v: f64| if up { v >= level } else { v <= level };
    if reached(y[0]) {
        return Some(t[0]);
    }
    (1..y.len()).find(|&k| reached(y[k])).map(|k| {
        let (y0, y1) = (y[k - 1], y[k]);
        t[k - 1] + (t[k] - t[k - 1]) * (level - y0) / (y1 - y0)
    })
}

/// Step characteristics of samples `y` at times `t` (same length, at least 2), with
/// initial value `y0` and final value `yf` (MATLAB's defaults when `None`: y[0] and the
/// last sample), by MATLAB's definitions or python-control's
/// ([`StepInfoOptions::python_control`]).
///
/// ```
/// use tiller::metrics::{step_info, StepInfoOptions};
/// let t: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.01).collect();
/// let y: Vec<f64> = t.iter().map(|&t| 1.0 - (-t).exp()).collect();
/// let s = step_info(&t, &y, Some(0.0), Some(1.0), &StepInfoOptions::default()).unwrap();
/// assert!((s.rise_time.unwrap() - 9f64.ln()).abs() < 1e-4);   // ln 0.9/0.1 · τ
/// assert!((s.settling_time.unwrap() - 50f64.ln()).abs() < 1e-4); // −ln 0.02 · τ
/// ```
pub fn step_info(
    t: &[f64],
    y: &[f64],
    y0: Option<f64>,
    yf: Option<f64>,
    o: &StepInfoOptions,
) -> Option<StepInfo> {
    if t.len() != y.len() || y.len() < 2 {
        return None;
    }
    let y0 = y0.unwrap_or(y[0]);
    let yf = yf.unwrap_or(y[y.len() - 1]);
    if o.convention == StepConvention::PythonControl {
        return Some(step_info_pc(t, y, yf, o));
    }
    let delta = yf - y0;
    let (peak, peak_time) = first_peak(t, y);
    if delta == 0.0 || !delta.is_finite() {
        return Some(StepInfo {
            rise_time: None,
            settling_time: None,
            overshoot: 0.0,
            undershoot: 0.0,
            peak,
            peak_time,
        });
    }
    let up = delta > 0.0;
    let (lo, hi) = o.rise_limits;
    let rise_time = match (
        first_crossing(t, y, y0 + lo * delta, up),
        first_crossing(t, y, y0 + hi * delta, up),
    ) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };
    let band = o.settling_threshold * delta.abs();
    let err = |k: usize| (y[k] - yf).abs();
    let settling_time = match (0..y.len()).rev().find(|&k| err(k) > band) {
        None => Some(t[0]),
        Some(k) if k + 1 == y.len() => None,
        Some(k) => {
            // Interpolate where |y − y_f| comes down to the band between k and k + 1.
            let (e0, e1) = (err(k), err(k + 1));
            Some(t[k] + (t[k + 1] - t[k]) * (e0 - band) / (e0 - e1))
        }
    };
    let sgn = delta.signum();
    let beyond = y.iter().map(|&v| sgn * (v - yf)).fold(0.0f64, f64::max);
    let against = y.iter().map(|&v| -sgn * (v - y0)).fold(0.0f64, f64::max);
    Some(StepInfo {
        rise_time,
        settling_time,
        overshoot: 100.0 * beyond / delta.abs(),
        undershoot: 100.0 * against / delta.abs(),
        peak,
        peak_time,
    })
}

/// First sample time after which |x| ≤ `band` for the rest of the record; `t[0]` when it
/// is always inside, `None` when the last sample is still outside.
pub fn regulation_settling(t: &[f64], x: &[f64], band: f64) -> Option<f64> {
    match (0..x.len()).rev().find(|&k| x[k].abs() > band) {
        None => t.first().copied(),
        Some(k) if k + 1 == x.len() => None,
        Some(k) => Some(t[k + 1]),
    }
}

/// (1/N) Σ e²: the helicopter thesis's J_ISE (of the error) and J_ISU (of the control).
pub fn mean_square(e: &[f64]) -> f64 {
    e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64
}

/// Variance with divisor N.
pub fn variance(e: &[f64]) -> f64 {
    let n = e.len() as f64;
    let mean = e.iter().sum::<f64>() / n;
    e.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n
}

fn trapezoid(t: &[f64], f: impl Fn(usize) -> f64) -> f64 {
    (1..t.len())
        .map(|k| 0.5 * (t[k] - t[k - 1]) * (f(k) + f(k - 1)))
        .sum()
}

/// ∫ |e| dt (trapezoid).
pub fn iae(t: &[f64], e: &[f64]) -> f64 {
    trapezoid(t, |k| e[k].abs())
}

/// ∫ e² dt (trapezoid).
pub fn ise(t: &[f64], e: &[f64]) -> f64 {
    trapezoid(t, |k| e[k] * e[k])
}

/// ∫ t |e| dt (trapezoid).
pub fn itae(t: &[f64], e: &[f64]) -> f64 {
    trapezoid(t, |k| t[k] * e[k].abs())
}

/// The per-channel indices of a run: J_ISE, J_ISU, σ²_e, σ²_u (divisor N) as in the
/// helicopter thesis, and IAE, ISE-integral and ITAE as trapezoid time integrals as in the
/// bench thesis. The error is e = r − y when the loop tracks one reference per output,
/// −y otherwise (a regulator). Entries are over outputs (`ise`, `var_e`, `iae`, `ise_dt`,
/// `itae`) or inputs (`isu`, `var_u`).
#[derive(Clone, Debug, PartialEq)]
pub struct Indices {
    /// (1/N) Σ e².
    pub ise: Vec<f64>,
    /// (1/N) Σ u².
    pub isu: Vec<f64>,
    /// Variance of e, divisor N.
    pub var_e: Vec<f64>,
    /// Variance of u, divisor N.
    pub var_u: Vec<f64>,
    /// ∫ |e| dt.
    pub iae: Vec<f64>,
    /// ∫ e² dt.
    pub ise_dt: Vec<f64>,
    /// ∫ t |e| dt.
    pub itae: Vec<f64>,
}

impl Indices {
    /// The indices of a recorded run.
    pub fn of_trace(tr: &Trace) -> Indices {
        let (_, m, p, nr) = tr.dims;
        let errs: Vec<Vec<f64>> = (0..p)
            .map(|i| {
                let y = tr.y_of(i);
                if nr == p {
                    tr.r_of(i).iter().zip(&y).map(|(r, y)| r - y).collect()
                } else {
                    y.iter().map(|y| -y).collect()
                }
            })
            .collect();
        let us: Vec<Vec<f64>> = (0..m).map(|i| tr.u_of(i)).collect();
        let per = |v: &[Vec<f64>], f: &dyn Fn(&[f64]) -> f64| v.iter().map(|x| f(x)).collect();
        Indices {
            ise: per(&errs, &mean_square),
            isu: per(&us, &mean_square),
            var_e: per(&errs, &variance),
            var_u: per(&us, &variance),
            iae: per(&errs, &|e| iae(&tr.t, e)),
            ise_dt: per(&errs, &|e| ise(&tr.t, e)),
            itae: per(&errs, &|e| itae(&tr.t, e)),
        }
    }

    /// All indices in a fixed order (for Monte-Carlo statistics).
    fn fields_mut(&mut self) -> [&mut Vec<f64>; 7] {
        [
            &mut self.ise,
            &mut self.isu,
            &mut self.var_e,
            &mut self.var_u,
            &mut self.iae,
            &mut self.ise_dt,
            &mut self.itae,
        ]
    }

    fn fields(&self) -> [&Vec<f64>; 7] {
        [
            &self.ise,
            &self.isu,
            &self.var_e,
            &self.var_u,
            &self.iae,
            &self.ise_dt,
            &self.itae,
        ]
    }

    /// Entry-wise mean and sample standard deviation (divisor N − 1, as MATLAB's `std`;
    /// 0 for a single run) over runs of the same loop. `None` for no runs.
    pub fn mean_std(runs: &[Indices]) -> Option<(Indices, Indices)> {
        let first = runs.first()?;
        let nr = runs.len() as f64;
        let mut mean = first.clone();
        let mut std = first.clone();
        for i in 0..7 {
            let len = first.fields()[i].len();
            for j in 0..len {
                let vals = runs.iter().map(|r| r.fields()[i][j]);
                let mu = vals.clone().sum::<f64>() / nr;
                let var = if runs.len() > 1 {
                    vals.map(|v| (v - mu) * (v - mu)).sum::<f64>() / (nr - 1.0)
                } else {
                    0.0
                };
                mean.fields_mut()[i][j] = mu;
                std.fields_mut()[i][j] = var.sqrt();
            }
        }
        Some((mean, std))
    }
}

/// Samples a [`RunningIndices`] holds before folding them into its sums.
const BLOCK: usize = 128;

/// [`block_sums`] in its AVX2 build when the CPU has AVX2: the same operations in the
/// same order on wider lanes (no fused multiply-adds), so the same numbers bit for bit.
fn block_sums_best(v: &[f64], w: &[f64], t: &[f64], shift: f64, error: bool) -> [f64; 6] {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        #[target_feature(enable = "avx2")]
        unsafe fn avx2(v: &[f64], w: &[f64], t: &[f64], shift: f64, error: bool) -> [f64; 6] {
            block_sums(v, w, t, shift, error)
        }
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { avx2(v, w, t, shift, error) };
    }
    block_sums(v, w, t, shift, error)
}

/// A block's sums for one channel: Σ(v − K), Σ(v − K)², Σv², and for an error channel
/// the weighted integrand sums Σ W|e|, Σ W e², Σ W t|e| (see [`RunningIndices::fold`]).
/// Four lanes (samples k mod 4) so that consecutive additions do not wait for each other
/// and the loop vectorises.
#[inline(always)]
fn block_sums(v: &[f64], w: &[f64], t: &[f64], shift: f64, error: bool) -> [f64; 6] {
    let mut s = [[0.0f64; 4]; 6];
    let add = |s: &mut [[f64; 4]; 6], l: usize, x: f64, w: f64, t: f64| {
        let d = x - shift;
        let x2 = x * x;
        s[0][l] += d;
        s[1][l] += d * d;
        s[2][l] += x2;
        if error {
            let wa = w * x.abs();
            s[3][l] += wa;
            s[4][l] += w * x2;
            s[5][l] += t * wa;
        }
    };
    let (vc, wc, tc) = (v.chunks_exact(4), w.chunks_exact(4), t.chunks_exact(4));
    let (vr, wr, tr) = (vc.remainder(), wc.remainder(), tc.remainder());
    for ((vq, wq), tq) in vc.zip(wc).zip(tc) {
        for l in 0..4 {
            add(&mut s, l, vq[l], wq[l], tq[l]);
        }
    }
    for ((x, w), t) in vr.iter().zip(wr).zip(tr) {
        add(&mut s, 0, *x, *w, *t);
    }
    s.map(|q| (q[0] + q[1]) + (q[2] + q[3]))
}

/// The [`Indices`] of a run accumulated sample by sample, storing nothing but a block of
/// the latest samples: a [`crate::sim::Sink`] for long and Monte-Carlo runs.
///
/// A sample only copies e and u into the block; a full block is folded in at once (so the
/// sums stay in registers and the loops vectorise): its means and centred sums of squares
/// are computed in two passes and merged into the run's by Chan, Golub and LeVeque's
/// pairwise update, and the integrals add the block's trapezoids. The results equal
/// [`Indices::of_trace`] of the same run to rounding.
///
/// ```
/// use tiller::metrics::{Indices, RunningIndices};
/// use tiller::sim::{Sink, Trace};
/// let mut acc = RunningIndices::new(1, 1, true);
/// let mut tr = Trace::with_capacity((0, 1, 1, 1), 1000);
/// for k in 0..1000 {
///     let (t, y) = (k as f64 * 0.01, 1.0 - (-(k as f64) * 0.01).exp());
///     acc.sample(t, &[1.0], &[y], &[0.5], &[]);
///     tr.sample(t, &[1.0], &[y], &[0.5], &[]);
/// }
/// let (got, want) = (acc.finish(), Indices::of_trace(&tr));
/// assert!((got.var_e[0] - want.var_e[0]).abs() < 1e-15);
/// assert!((got.iae[0] - want.iae[0]).abs() < 1e-12);
/// ```
#[derive(Clone, Debug)]
pub struct RunningIndices {
    tracking: bool,
    /// Samples folded into `stats` and `integ`.
    n: usize,
    /// Samples waiting in the block.
    len: usize,
    /// The block's times.
    t: Vec<f64>,
    /// The block's e (outputs first) and u, channel after channel, `BLOCK` each.
    v: Vec<f64>,
    /// Per channel (outputs' e, then inputs' u): mean, centred sum of squares, Σ v².
    stats: Vec<[f64; 3]>,
    /// Per output: IAE, ISE and ITAE integrals.
    integ: Vec<[f64; 3]>,
    /// The time of the last folded sample (the trapezoid's left end), if any.
    last_t: Option<f64>,
    /// Its e per output.
    last_e: Vec<f64>,
    p: usize,
}

impl RunningIndices {
    /// For `p` outputs and `m` inputs; `tracking` when the loop has one reference per
    /// output (e = r − y), a regulator otherwise (e = −y).
    pub fn new(p: usize, m: usize, tracking: bool) -> RunningIndices {
        RunningIndices {
            tracking,
            n: 0,
            len: 0,
            t: vec![0.0; BLOCK],
            v: vec![0.0; BLOCK * (p + m)],
            stats: vec![[0.0; 3]; p + m],
            integ: vec![[0.0; 3]; p],
            last_t: None,
            last_e: vec![0.0; p],
            p,
        }
    }

    /// Folds the block's samples into the sums and empties it.
    ///
    /// Variances: the block's sums are shifted by its first value K (Σ(v − K) and
    /// Σ(v − K)², one pass), which bounds the cancellation to about `BLOCK` ulps since K
    /// is one of the samples; blocks are merged exactly by the pairwise update.
    /// Integrals: the trapezoids of the segments ending in the block are Σ W_k f_k plus
    /// h_0 f(previous sample), with h_k = (t_k − t_{k−1})/2, W_k = h_k + h_{k+1} and
    /// W_last = h_last, so one weight per sample serves every channel.
    #[inline(never)]
    fn fold(&mut self) {
        let len = self.len;
        if len == 0 {
            return;
        }
        let t = &self.t[..len];
        let mut w = [0.0; BLOCK];
        let h = |k: usize| match k.checked_sub(1) {
            Some(j) => 0.5 * (t[k] - t[j]),
            None => self.last_t.map_or(0.0, |tl| 0.5 * (t[0] - tl)),
        };
        for (k, wk) in w[..len].iter_mut().enumerate() {
            *wk = h(k) + if k + 1 < len { h(k + 1) } else { 0.0 };
        }
        let h0 = h(0);
        let w = &w[..len];
        let (na, nb) = (self.n as f64, len as f64);
        let nt = na + nb;
        for (c, st) in self.stats.iter_mut().enumerate() {
            let v = &self.v[c * BLOCK..c * BLOCK + len];
            let integ = self.integ.get_mut(c);
            let [s1, s2, sq, iae, ise, itae] = block_sums_best(v, w, t, v[0], integ.is_some());
            let mean_b = v[0] + s1 / nb;
            let m2_b = (s2 - s1 * (s1 / nb)).max(0.0);
            let delta = mean_b - st[0];
            st[0] += delta * (nb / nt);
            st[1] += m2_b + delta * delta * (na * nb / nt);
            st[2] += sq;
            if let Some(ig) = integ {
                // h0 is 0 before the first block, so these ends then add nothing.
                let (el, tl) = (self.last_e[c], self.last_t.unwrap_or(0.0));
                ig[0] += iae + h0 * el.abs();
                ig[1] += ise + h0 * (el * el);
                ig[2] += itae + h0 * (tl * el.abs());
            }
        }
        for (i, e) in self.last_e.iter_mut().enumerate() {
            *e = self.v[i * BLOCK + len - 1];
        }
        self.last_t = Some(t[len - 1]);
        self.n += len;
        self.len = 0;
    }

    /// The indices so far (NaN entries before the first sample).
    pub fn finish(&self) -> Indices {
        let mut all = self.clone();
        all.fold();
        let nf = all.n as f64;
        let (e, u) = all.stats.split_at(self.p);
        let col = |v: &[[f64; 3]], k: usize, scale: f64| -> Vec<f64> {
            v.iter().map(|a| a[k] * scale).collect()
        };
        Indices {
            ise: col(e, 2, 1.0 / nf),
            isu: col(u, 2, 1.0 / nf),
            var_e: col(e, 1, 1.0 / nf),
            var_u: col(u, 1, 1.0 / nf),
            iae: col(&all.integ, 0, if all.n == 0 { f64::NAN } else { 1.0 }),
            ise_dt: col(&all.integ, 1, if all.n == 0 { f64::NAN } else { 1.0 }),
            itae: col(&all.integ, 2, if all.n == 0 { f64::NAN } else { 1.0 }),
        }
    }
}

impl crate::signal::Sink for RunningIndices {
    // Inlined into the simulator's loop: a few stores per sample (the fold is a call
    // once per block).
    #[inline(always)]
    fn sample(&mut self, t: f64, r: &[f64], y: &[f64], u: &[f64], _x: &[f64]) {
        let k = self.len;
        self.t[k] = t;
        let (ve, vu) = self.v.split_at_mut(self.p * BLOCK);
        for (i, yi) in y.iter().enumerate().take(self.p) {
            ve[i * BLOCK + k] = if self.tracking { r[i] - yi } else { -yi };
        }
        for (j, uj) in u.iter().enumerate() {
            vu[j * BLOCK + k] = *uj;
        }
        self.len += 1;
        if self.len == BLOCK {
            self.fold();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The block-wise sums against the recorded definitions: several blocks and a partial
    /// one, uneven time steps, an error with a large mean and a small spread (where a
    /// naive Σe² − N·mean² would lose every digit), and a regulator.
    #[test]
    fn running_indices_equal_the_recorded_ones_over_many_blocks() {
        use crate::sim::{Sink, Trace};
        for tracking in [true, false] {
            let n = 3 * BLOCK + 37;
            let mut acc = RunningIndices::new(2, 1, tracking);
            let mut tr = Trace::with_capacity((0, 1, 2, if tracking { 2 } else { 0 }), n);
            let mut t = 0.0;
            for k in 0..n {
                let kf = k as f64;
                t += 0.01 + 0.003 * (kf * 0.7).sin().abs();
                let y = [1e4 + 1e-3 * (kf * 0.37).sin(), (-(kf) * 0.01).exp() - 0.5];
                let (r, u) = ([0.0, 1.0], [0.2 * (kf * 0.05).cos()]);
                let r: &[f64] = if tracking { &r } else { &[] };
                acc.sample(t, r, &y, &u, &[]);
                tr.sample(t, r, &y, &u, &[]);
            }
            let (got, want) = (acc.finish(), Indices::of_trace(&tr));
            let close = |g: &[f64], w: &[f64], what: &str| {
                for (g, w) in g.iter().zip(w) {
                    assert!((g - w).abs() <= 1e-11 * w.abs(), "{what}: {g} vs {w}");
                }
            };
            close(&got.ise, &want.ise, "ise");
            close(&got.isu, &want.isu, "isu");
            close(&got.var_e, &want.var_e, "var_e");
            close(&got.var_u, &want.var_u, "var_u");
            close(&got.iae, &want.iae, "iae");
            close(&got.ise_dt, &want.ise_dt, "ise_dt");
            close(&got.itae, &want.itae, "itae");
            // The spread of the first error is 1e-3/√2: its variance 5e-7 survives.
            assert!((got.var_e[0] / 5e-7 - 1.0).abs() < 0.01, "{}", got.var_e[0]);
        }
        assert!(RunningIndices::new(1, 1, true).finish().ise[0].is_nan());
    }

    /// The AVX2 build of the block sums gives the baseline's numbers exactly.
    #[test]
    fn block_sums_best_is_block_sums_bit_for_bit() {
        let mut r = crate::rng::Rng::new(4);
        for len in [1, 3, 4, 37, BLOCK] {
            let v: Vec<f64> = (0..len).map(|_| 1e3 + r.normal()).collect();
            let w: Vec<f64> = (0..len).map(|_| 0.01 * r.normal().abs()).collect();
            let t: Vec<f64> = (0..len).map(|k| 0.01 * k as f64).collect();
            for error in [false, true] {
                assert_eq!(
                    block_sums_best(&v, &w, &t, v[0], error),
                    block_sums(&v, &w, &t, v[0], error),
                    "len {len}, error {error}"
                );
            }
        }
    }

    #[test]
    fn python_control_preset_reproduces_python_control() {
        // Reference values: python-control 0.10.2 `step_info(y, T=t)` on the same samples.
        let t: Vec<f64> = (0..=400).map(|k| k as f64 * 0.05).collect();
        let y1: Vec<f64> = t
            .iter()
            .map(|&t| 1.0 - (-0.5 * t).exp() * ((2.0 * t).cos() + 0.25 * (2.0 * t).sin()))
            .collect();
        let y2: Vec<f64> = t
            .iter()
            .map(|&t| -2.0 * (1.0 - (-t).exp()) + 3.0 * t * (-t).exp())
            .collect();
        let o = StepInfoOptions::python_control();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
        let s = step_info(&t, &y1, None, None, &o).unwrap();
        assert!(close(s.rise_time.unwrap(), 0.6000000000000001), "{s:?}");
        assert!(close(s.settling_time.unwrap(), 6.9), "{s:?}");
        assert!(close(s.overshoot, 45.548448789414216), "{s:?}");
        assert_eq!(s.undershoot, 0.0);
        assert!(close(s.peak, 1.4555162493600051) && close(s.peak_time, 1.55));
        let s = step_info(&t, &y2, None, None, &o).unwrap();
        assert!(close(s.rise_time.unwrap(), 3.2500000000000004), "{s:?}");
        assert!(close(s.settling_time.unwrap(), 6.300000000000001), "{s:?}");
        assert_eq!(s.overshoot, 0.0);
        assert!(close(s.undershoot, 7.464934159081461), "{s:?}");
        assert!(close(s.peak, 1.9999998722084755) && close(s.peak_time, 20.0));
        // MATLAB's definitions interpolate, so they differ on the same samples.
        let m = step_info(&t, &y1, None, None, &StepInfoOptions::default()).unwrap();
        assert!((m.rise_time.unwrap() - 0.6).abs() > 1e-4);
    }

    #[test]
    fn peak_time_is_the_first_sample_of_a_plateau() {
        // A deadbeat step reaches 1 at t = 0.1 and stays there: MATLAB and python-control
        // both give PeakTime 0.1, not the last sample (1.9).
        let t: Vec<f64> = (0..20).map(|k| k as f64 * 0.1).collect();
        let y: Vec<f64> = (0..20).map(|k| if k == 0 { 0.0 } else { 1.0 }).collect();
        for o in [
            StepInfoOptions::default(),
            StepInfoOptions::python_control(),
        ] {
            let s = step_info(&t, &y, None, None, &o).unwrap();
            assert_eq!((s.peak, s.peak_time), (1.0, 0.1), "{o:?}");
        }
    }

    #[test]
    fn step_info_of_a_second_order_response() {
        // ζ = 0.5, ωn = 1: overshoot 100 exp(−πζ/√(1−ζ²)) = 16.303 %, peak time π/ωd.
        let (z, w) = (0.5f64, 1.0f64);
        let wd = w * (1.0 - z * z).sqrt();
        let f = |t: f64| {
            1.0 - (-z * w * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin())
        };
        let t: Vec<f64> = (0..=40000).map(|k| k as f64 * 1e-3).collect();
        let y: Vec<f64> = t.iter().map(|&t| f(t)).collect();
        let s = step_info(&t, &y, Some(0.0), Some(1.0), &StepInfoOptions::default()).unwrap();
        assert!((s.overshoot - 16.3034).abs() < 1e-3, "{}", s.overshoot);
        assert!((s.peak_time - std::f64::consts::PI / wd).abs() < 1e-3);
        assert!((s.peak - 1.163034).abs() < 1e-5);
        assert_eq!(s.undershoot, 0.0);
        // Independent reference: the exact crossings of the analytic response by bisection
        // (the first crossing of 0.1 and 0.9; the last exit of the 2 % band).
        let bisect = |g: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64| {
            for _ in 0..100 {
                let c = 0.5 * (a + b);
                if g(a).signum() == g(c).signum() {
                    a = c
                } else {
                    b = c
                }
            }
            0.5 * (a + b)
        };
        let first = |level: f64| {
            let k = (0..t.len()).find(|&k| y[k] >= level).unwrap();
            bisect(&|x| f(x) - level, t[k - 1], t[k])
        };
        let rise = first(0.9) - first(0.1);
        let k = (0..t.len())
            .rev()
            .find(|&k| (y[k] - 1.0).abs() > 0.02)
            .unwrap();
        let settle = bisect(&|x| (f(x) - 1.0).abs() - 0.02, t[k], t[k + 1]);
        // Linear interpolation on a 1 ms grid: errors of order 1e-7.
        assert!(
            (s.rise_time.unwrap() - rise).abs() < 1e-6,
            "{:?} vs {rise}",
            s.rise_time
        );
        assert!(
            (s.settling_time.unwrap() - settle).abs() < 1e-6,
            "{:?} vs {settle}",
            s.settling_time
        );
    }

    #[test]
    fn undefined_cases_and_indices() {
        let t = [0.0, 1.0, 2.0];
        // Still outside the band at the end: no settling time.
        let s = step_info(
            &t,
            &[0.0, 0.5, 1.0],
            Some(0.0),
            Some(2.0),
            &StepInfoOptions::default(),
        )
        .unwrap();
        assert_eq!(s.settling_time, None);
        assert_eq!(s.rise_time, None);
        assert!(step_info(&t, &[0.0], None, None, &StepInfoOptions::default()).is_none());
        // A negative step overshooting downwards.
        let s = step_info(
            &t,
            &[0.0, -1.2, -1.0],
            None,
            None,
            &StepInfoOptions::default(),
        )
        .unwrap();
        assert!((s.overshoot - 20.0).abs() < 1e-12);
        assert_eq!(regulation_settling(&t, &[2.0, 0.01, 0.0], 0.02), Some(1.0));
        assert_eq!(regulation_settling(&t, &[2.0, 0.01, 0.5], 0.02), None);
        assert_eq!(mean_square(&[1.0, -1.0, 2.0]), 2.0);
        assert!((variance(&[1.0, 2.0, 3.0]) - 2.0 / 3.0).abs() < 1e-15);
        assert!((iae(&t, &[1.0, -1.0, 1.0]) - 2.0).abs() < 1e-15);
        assert!((ise(&t, &[1.0, 1.0, 1.0]) - 2.0).abs() < 1e-15);
        assert!((itae(&t, &[1.0, 1.0, 1.0]) - 2.0).abs() < 1e-15);
    }
}
