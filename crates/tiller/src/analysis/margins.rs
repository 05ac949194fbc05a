//! Stability margins of a SISO open loop L under unity negative feedback, as MATLAB's
//! `margin` and `allmargin` report them, and the peaks of the sensitivity S = 1/(1 + L)
//! and the complementary sensitivity T = L/(1 + L).
//!
//! Crossings are solved, not read off a grid. With L = N/D (the minimal transfer function
//! of the rational part) the gain crossovers |L| = 1 are the positive real roots of
//! |N(jω)|² − |D(jω)|², a real polynomial in ω, and the phase crossovers (L real and
//! negative) roots of Im N(jω) D(−jω); a discrete loop gives the same two conditions as
//! self-reciprocal polynomials in z whose roots on the unit circle are the crossings (its
//! delay of d samples is the factor z⁻ᵈ, rational). Each root is then polished on L itself
//! by bisection to full precision. A continuous delay e^{−sτ} leaves |L| alone but makes
//! the phase condition transcendental: its phase crossovers are bracketed on a sweep whose
//! spacing keeps the delay's rotation per step under π/8, up to ten times the fastest of
//! the loop's dynamics, gain crossovers and 1/τ (`AllMargins::searched_to`), and polished
//! the same way.

use super::freq::{logspace, wrap_pi};
use crate::c64;
use crate::error::{ModelError, Result};
use crate::lti::{Domain, FeedbackSign, Poly, StateSpace, Tf, absorb_delay, feedback, ss2tf};
use faer::Mat;

/// One crossing: its frequency (rad/s) and the margin there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Frequency, rad/s (0 for a crossing at DC).
    pub w: f64,
    /// A gain margin (absolute, 1/|L|), a phase margin (degrees, in (−180, 180]), or a
    /// delay margin (seconds), by the list it is in.
    pub margin: f64,
}

/// Every margin of a loop (MATLAB's `allmargin`).
#[derive(Clone, Debug)]
pub struct AllMargins {
    /// At each phase crossover (phase −180° modulo 360°), the gain margin 1/|L|.
    pub gain: Vec<Crossing>,
    /// At each gain crossover (|L| = 1), the phase margin: phase of L + 180°, wrapped
    /// into (−180°, 180°].
    pub phase: Vec<Crossing>,
    /// At each gain crossover, the smallest extra loop delay that puts the crossing on
    /// −180°: PM/ω with PM taken in [0°, 360°), in seconds (a discrete loop too: MATLAB
    /// gives sample periods there).
    pub delay: Vec<Crossing>,
    /// Whether the unity-feedback loop is stable (its poles, hidden modes included);
    /// `None` for a continuous loop with a delay, whose closed loop has no finite pole set.
    pub stable: Option<bool>,
    /// The highest frequency the phase crossovers were searched to: infinite when they
    /// were solved exactly (no continuous delay).
    pub searched_to: f64,
}

/// The margins MATLAB's `margin` reports: of several crossings, the gain margin nearest
/// 0 dB and the phase margin nearest 0°; the smallest delay margin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Margins {
    /// Gain margin (absolute); `None` when infinite (no phase crossover). 0 when the
    /// phase is −180° at ω → 0 with an infinite gain (a double integrator).
    pub gm: Option<f64>,
    /// 20 log₁₀ gm.
    pub gm_db: Option<f64>,
    /// The phase-crossover frequency where `gm` is measured, rad/s.
    pub wcg: Option<f64>,
    /// Phase margin in degrees; `None` when |L| never crosses 1.
    pub pm_deg: Option<f64>,
    /// The gain-crossover frequency where `pm_deg` is measured, rad/s.
    pub wcp: Option<f64>,
    /// Delay margin in seconds (the smallest of [`AllMargins::delay`]).
    pub dm: Option<f64>,
    /// The gain-crossover frequency of `dm`.
    pub wdm: Option<f64>,
    /// Closed-loop stability, as [`AllMargins::stable`].
    pub stable: Option<bool>,
}

/// Peaks of |S| and |T| over frequency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peaks {
    /// Ms = max |1/(1 + L)|.
    pub ms: f64,
    /// Where Ms is reached, rad/s.
    pub w_ms: f64,
    /// Mt = max |L/(1 + L)|.
    pub mt: f64,
    /// Where Mt is reached, rad/s.
    pub w_mt: f64,
}

/// A SISO loop as N/D with its delay (seconds, or samples).
struct Loop {
    num: Poly,
    den: Poly,
    delay: f64,
    domain: Domain,
}

impl Loop {
    fn new(sys: &StateSpace, what: &'static str) -> Result<Self> {
        if sys.p() != 1 || sys.m() != 1 {
            return Err(ModelError::NotSiso {
                what,
                outputs: sys.p(),
                inputs: sys.m(),
            });
        }
        let g = ss2tf(&sys.without_delays())?;
        Loop::from_tf(g.get(0, 0), sys.io_delay()[(0, 0)])
    }

    fn from_tf(tf: &Tf, delay: f64) -> Result<Self> {
        let whole = !tf.domain().is_discrete() || delay.fract() == 0.0;
        if !(delay.is_finite() && delay >= 0.0 && whole) {
            return Err(ModelError::BadDelay {
                what: "loop delay",
                index: 0,
                value: delay,
                why: "must be finite, >= 0, and whole samples for a discrete loop",
            });
        }
        Ok(Loop {
            num: tf.num().clone(),
            den: tf.den().clone(),
            delay,
            domain: tf.domain(),
        })
    }

    /// The natural frequencies of the loop's poles and zeros (away from the origin), and
    /// 1/τ of a continuous delay: where its dynamics are.
    fn features(&self) -> Result<Vec<f64>> {
        let map = |z: c64| match self.domain {
            Domain::Continuous => z.norm(),
            Domain::Discrete(ts) => z.ln().norm() / ts,
        };
        let mut f: Vec<f64> = self.den.roots()?.into_iter().map(map).collect();
        if !self.num.is_zero() {
            f.extend(self.num.roots()?.into_iter().map(map));
        }
        if self.domain == Domain::Continuous && self.delay > 0.0 {
            f.push(1.0 / self.delay);
        }
        f.retain(|&x| x.is_finite() && x > 1e-12);
        Ok(f)
    }

    /// Stability of the unity-feedback loop from its characteristic polynomial D + N
    /// (D z^d + N with a discrete delay); `None` with a continuous delay.
    fn stable(&self) -> Result<Option<bool>> {
        if self.domain == Domain::Continuous && self.delay > 0.0 {
            return Ok(None);
        }
        let mut e = self.den.coeffs().to_vec();
        e.extend(std::iter::repeat_n(0.0, self.delay as usize));
        let ch = Poly::from_vec(e).add(&self.num);
        if ch.is_zero() || ch.degree() == 0 {
            return Ok(if ch.is_zero() { None } else { Some(true) });
        }
        Ok(Some(
            ch.roots()?.iter().all(|&z| self.domain.is_stable_pole(z)),
        ))
    }

    fn point(&self, w: f64) -> c64 {
        match self.domain {
            Domain::Continuous => c64::new(0.0, w),
            Domain::Discrete(ts) => c64::from_polar(1.0, w * ts),
        }
    }

    fn delay_phase(&self, w: f64) -> f64 {
        match self.domain {
            Domain::Continuous => w * self.delay,
            Domain::Discrete(ts) => w * ts * self.delay,
        }
    }

    /// N e^{−jωτ} and D at ω (the delay's factor on N).
    fn nd(&self, w: f64) -> (c64, c64) {
        let x = self.point(w);
        let ph = self.delay_phase(w);
        let n = self.num.eval(x);
        let n = if ph == 0.0 {
            n
        } else {
            n * c64::from_polar(1.0, -ph)
        };
        (n, self.den.eval(x))
    }

    /// L at ω with its delay; not finite at a pole.
    fn at(&self, w: f64) -> c64 {
        let (n, d) = self.nd(w);
        n / d
    }

    /// The highest frequency of the domain: π/Ts, or infinity.
    fn nyquist(&self) -> f64 {
        self.domain
            .ts()
            .map_or(f64::INFINITY, |ts| core::f64::consts::PI / ts)
    }

    /// L ≈ c x^k near DC (x = s, or z − 1): the order k and the sign of c.
    fn dc_asymptote(&self) -> (i64, f64) {
        let (ln, cn) = low_order(&self.num, self.domain);
        let (ld, cd) = low_order(&self.den, self.domain);
        (ln as i64 - ld as i64, (cn / cd).signum())
    }
}

/// The multiplicity of the root at s = 0 (or z = 1) of p and the first non-zero
/// coefficient after it (of s^k, or of (z − 1)^k by synthetic division).
fn low_order(p: &Poly, domain: Domain) -> (usize, f64) {
    let c = p.coeffs();
    match domain {
        Domain::Continuous => {
            let k = c
                .iter()
                .rev()
                .take_while(|&&x| x == 0.0)
                .count()
                .min(c.len() - 1);
            (k, c[c.len() - 1 - k])
        }
        Domain::Discrete(_) => {
            let scale = c.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            let mut q = c.to_vec();
            let mut k = 0;
            while q.len() > 1 {
                let value: f64 = q.iter().sum();
                if value.abs() > 1e-10 * scale * q.len() as f64 {
                    return (k, value);
                }
                // Divide by (z − 1): synthetic division at 1.
                let mut d = Vec::with_capacity(q.len() - 1);
                let mut acc = 0.0;
                for &x in &q[..q.len() - 1] {
                    acc += x;
                    d.push(acc);
                }
                q = d;
                k += 1;
            }
            (k, q[0])
        }
    }
}

/// The coefficients of p(jω₀t) split into real and imaginary polynomials in t.
fn jw_parts(p: &Poly, w0: f64) -> (Poly, Poly) {
    let c = p.coeffs();
    let deg = c.len() - 1;
    let mut re = vec![0.0; deg + 1];
    let mut im = vec![0.0; deg + 1];
    let mut scale = 1.0;
    for k in 0..=deg {
        let a = c[deg - k] * scale;
        // j^k: 1, j, −1, −j.
        match k % 4 {
            0 => re[k] = a,
            1 => im[k] = a,
            2 => re[k] = -a,
            _ => im[k] = -a,
        }
        scale *= w0;
    }
    re.reverse();
    im.reverse();
    (Poly::from_vec(re), Poly::from_vec(im))
}

/// r_m = Σ_l a_l b_{l+m} for m = −(len b − 1) … len a − 1 … as one vector indexed
/// m + M with M = max degree; `a`, `b` ascending.
fn xcorr(a: &[f64], b: &[f64], big_m: usize) -> Vec<f64> {
    let mut r = vec![0.0; 2 * big_m + 1];
    for (l, &x) in a.iter().enumerate() {
        for (q, &y) in b.iter().enumerate() {
            // a_l b_q contributes to m = q − l.
            r[(q + big_m) - l] += x * y;
        }
    }
    r
}

/// Positive real roots (t > 0) of p, |Im| within 1e-6 relative.
fn positive_real_roots(p: &Poly) -> Result<Vec<f64>> {
    if p.is_zero() {
        return Ok(vec![]);
    }
    Ok(p.roots()?
        .into_iter()
        .filter(|z| z.re > 0.0 && z.im.abs() <= 1e-6 * z.norm())
        .map(|z| z.re)
        .collect())
}

/// Angles θ ∈ [0, π] of the roots of p on the unit circle (| |z| − 1 | ≤ 1e-6).
fn circle_roots(p: &Poly) -> Result<Vec<f64>> {
    if p.is_zero() {
        return Ok(vec![]);
    }
    Ok(p.roots()?
        .into_iter()
        .filter(|z| (z.norm() - 1.0).abs() <= 1e-6)
        .map(|z| z.arg().abs())
        .collect())
}

/// A root of f near `w` polished by bisection to the last bit, searched in brackets
/// growing from 1e-10 to 1e-2 relative and kept inside [lo, hi]; a tangency (no sign
/// change) is kept when |f(w)| ≤ 1e-9.
fn polish(f: &dyn Fn(f64) -> f64, w: f64, lo: f64, hi: f64) -> Option<f64> {
    let fw = f(w);
    if fw == 0.0 {
        return Some(w);
    }
    for d in [1e-10, 1e-8, 1e-6, 1e-4, 1e-3, 1e-2] {
        let (a, b) = ((w * (1.0 - d)).max(lo), (w * (1.0 + d)).min(hi));
        let (fa, fb) = (f(a), f(b));
        if fa.is_finite() && fb.is_finite() && fa * fb <= 0.0 {
            return Some(bisect(f, a, b, fa));
        }
    }
    (fw.abs() <= 1e-9).then_some(w)
}

fn bisect(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64, mut fa: f64) -> f64 {
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let fm = f(m);
        if fm == 0.0 {
            return m;
        }
        if (fm < 0.0) == (fa < 0.0) {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

fn dedup(v: &mut Vec<f64>) {
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs().max(1e-300));
}

/// Every gain, phase and delay margin of the SISO open loop `l` (MATLAB's `allmargin`).
///
/// ```
/// use tiller::analysis::allmargin;
/// use tiller::lti::{Domain, Tf, tf2ss};
/// // L = 2/(s + 1)³: phase crossover at √3 rad/s, |L| = 1/4 there (GM = 4).
/// let l = tf2ss(&Tf::new(&[2.0], &[1.0, 3.0, 3.0, 1.0], Domain::Continuous)?)?;
/// let m = allmargin(&l)?;
/// assert!((m.gain[0].w - 3f64.sqrt()).abs() < 1e-12 && (m.gain[0].margin - 4.0).abs() < 1e-12);
/// assert_eq!(m.stable, Some(true));
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn allmargin(l: &StateSpace) -> Result<AllMargins> {
    all_of(&Loop::new(l, "margins")?, closed_loop_stable(l)?)
}

/// [`allmargin`] of the loop `l` e^(−s·delay) (z^(−delay) when discrete) given as a
/// transfer function, which may be improper (an ideal PID times a plant). Stability is
/// then that of the characteristic polynomial D + N: only the modes the transfer function
/// shows.
///
/// ```
/// use tiller::analysis::allmargin_tf;
/// use tiller::lti::{Domain, Tf};
/// // An ideal PD (s + 1) on 1/s²: L = (s + 1)/s², |L| = 1 at ω² = (1 + √5)/2.
/// let l = Tf::new(&[1.0, 1.0], &[1.0, 0.0, 0.0], Domain::Continuous)?;
/// let m = allmargin_tf(&l, 0.0)?;
/// let wc = ((1.0 + 5f64.sqrt()) / 2.0).sqrt();
/// assert!((m.phase[0].w - wc).abs() < 1e-12);
/// assert!((m.phase[0].margin - wc.atan().to_degrees()).abs() < 1e-9);
/// assert_eq!(m.stable, Some(true));
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn allmargin_tf(l: &Tf, delay: f64) -> Result<AllMargins> {
    let lp = Loop::from_tf(l, delay)?;
    let stable = lp.stable()?;
    all_of(&lp, stable)
}

fn all_of(lp: &Loop, stable: Option<bool>) -> Result<AllMargins> {
    let top = lp.nyquist();
    let mag = |w: f64| lp.at(w).norm().ln();
    let feats = lp.features()?;
    let w0 = if feats.is_empty() {
        1.0
    } else {
        (feats.iter().map(|f| f.ln()).sum::<f64>() / feats.len() as f64).exp()
    };
    // Gain crossovers.
    let mut wc = Vec::new();
    let mut wg = Vec::new();
    match lp.domain {
        Domain::Continuous => {
            let (nr, ni) = jw_parts(&lp.num, w0);
            let (dr, di) = jw_parts(&lp.den, w0);
            let g = nr
                .mul(&nr)
                .add(&ni.mul(&ni))
                .sub(&dr.mul(&dr).add(&di.mul(&di)));
            for t in positive_real_roots(&g)? {
                wc.extend(polish(&mag, w0 * t, 0.0, top));
            }
            if lp.delay == 0.0 {
                let ph = ni.mul(&dr).sub(&nr.mul(&di));
                let f = |w: f64| {
                    let v = lp.at(w);
                    v.im / v.norm()
                };
                for t in positive_real_roots(&ph)? {
                    wg.extend(polish(&f, w0 * t, 0.0, top));
                }
            }
        }
        Domain::Discrete(ts) => {
            let asc = |p: &Poly| p.coeffs().iter().rev().copied().collect::<Vec<f64>>();
            let n = asc(&lp.num);
            let mut e = vec![0.0; lp.delay as usize];
            e.extend(asc(&lp.den));
            let big_m = n.len().max(e.len()) - 1;
            let (nn, ee) = (xcorr(&n, &n, big_m), xcorr(&e, &e, big_m));
            let g: Vec<f64> = nn.iter().zip(&ee).map(|(a, b)| a - b).collect();
            for th in circle_roots(&Poly::from_vec(g))? {
                if th > 0.0 && th < core::f64::consts::PI {
                    wc.extend(polish(&mag, th / ts, 0.0, top));
                } else if mag(th / ts).abs() <= 1e-9 {
                    wc.push(th / ts);
                }
            }
            let x = xcorr(&e, &n, big_m);
            let s: Vec<f64> = (0..x.len()).map(|k| x[k] - x[x.len() - 1 - k]).collect();
            let f = |w: f64| {
                let v = lp.at(w);
                v.im / v.norm()
            };
            for th in circle_roots(&Poly::from_vec(s))? {
                if th > 1e-9 && th < core::f64::consts::PI * (1.0 - 1e-12) {
                    wg.extend(polish(&f, th / ts, 0.0, top));
                }
            }
            // The Nyquist frequency, where L is real.
            let lpi = lp.at(top);
            if lpi.norm().is_finite() && lpi.re < 0.0 {
                wg.push(top);
            }
        }
    }
    dedup(&mut wc);
    let mut searched_to = f64::INFINITY;
    if lp.domain == Domain::Continuous && lp.delay > 0.0 {
        let fastest = feats
            .iter()
            .chain(&wc)
            .copied()
            .fold(1.0 / lp.delay, f64::max);
        searched_to = 10.0 * fastest;
        wg.extend(delay_phase_crossings(lp, searched_to, &feats));
    }
    wg.retain(|&w| lp.at(w).re < 0.0);
    dedup(&mut wg);
    let mut gain: Vec<Crossing> = Vec::new();
    // DC: L(0) real; with integrators the phase tends to 90° k (+180° for c < 0).
    let (k, c) = lp.dc_asymptote();
    if k == 0 {
        let l0 = lp.at(0.0);
        if l0.norm().is_finite() && l0.re < 0.0 {
            gain.push(Crossing {
                w: 0.0,
                margin: 1.0 / l0.norm(),
            });
        }
    } else if k < 0 {
        let ph = 90 * k + if c < 0.0 { 180 } else { 0 };
        if ph.rem_euclid(360) == 180 {
            gain.push(Crossing {
                w: 0.0,
                margin: 0.0,
            });
        }
    }
    gain.extend(wg.iter().map(|&w| Crossing {
        w,
        margin: 1.0 / lp.at(w).norm(),
    }));
    let mut phase = Vec::new();
    let mut delay = Vec::new();
    for &w in &wc {
        let pm = wrap_pi(lp.at(w).arg() + core::f64::consts::PI).to_degrees();
        phase.push(Crossing { w, margin: pm });
        if w > 0.0 {
            let lag = if pm < 0.0 { pm + 360.0 } else { pm };
            delay.push(Crossing {
                w,
                margin: lag.to_radians() / w,
            });
        }
    }
    Ok(AllMargins {
        gain,
        phase,
        delay,
        stable,
        searched_to,
    })
}

/// Phase crossovers of a continuous loop with a delay: sign changes of Im L on a sweep
/// (log-spaced, 200 points per decade, then linear steps of π/(8τ)), polished.
fn delay_phase_crossings(lp: &Loop, hi: f64, feats: &[f64]) -> Vec<f64> {
    let lo = feats.iter().copied().fold(1.0 / lp.delay, f64::min) * 1e-3;
    let step = core::f64::consts::PI / (8.0 * lp.delay);
    let ratio = 10f64.powf(1.0 / 200.0);
    let mut grid = Vec::new();
    let mut w = lo;
    while w < hi && grid.len() < 4_000_000 {
        grid.push(w);
        w = (w * ratio).min(w + step);
    }
    grid.push(hi);
    let f = |w: f64| {
        let v = lp.at(w);
        v.im / v.norm()
    };
    let vals: Vec<f64> = grid.iter().map(|&w| f(w)).collect();
    let mut out = Vec::new();
    for k in 1..grid.len() {
        let (a, b) = (vals[k - 1], vals[k]);
        if a.is_finite() && b.is_finite() && a * b <= 0.0 && a != b {
            let w = bisect(&f, grid[k - 1], grid[k], a);
            out.push(w);
        }
    }
    out
}

/// Stability of the unity negative feedback loop around `l`, hidden modes included;
/// `None` for a continuous delay, or an ill-posed loop (1 + D = 0).
fn closed_loop_stable(l: &StateSpace) -> Result<Option<bool>> {
    let sys = match l.domain() {
        Domain::Continuous if l.has_delay() => return Ok(None),
        Domain::Discrete(_) => absorb_delay(l)?,
        Domain::Continuous => l.clone(),
    };
    let one = StateSpace::gain(Mat::from_fn(1, 1, |_, _| 1.0), l.domain())?;
    match feedback(&sys, &one, FeedbackSign::Negative) {
        Ok(t) => Ok(Some(t.is_stable()?)),
        Err(ModelError::Singular(_)) => Ok(None),
        Err(e) => Err(e),
    }
}

/// The gain, phase and delay margins as MATLAB's `margin` reports them: the gain margin
/// nearest 0 dB, the phase margin nearest 0°, the smallest delay margin (see
/// [`allmargin`] for every crossing).
///
/// ```
/// use tiller::analysis::margin;
/// use tiller::lti::{Domain, Tf, tf2ss};
/// // L = 1/(s (s + 1)): no phase crossover (GM infinite), PM = 51.8° at 0.786 rad/s.
/// let l = tf2ss(&Tf::new(&[1.0], &[1.0, 1.0, 0.0], Domain::Continuous)?)?;
/// let m = margin(&l)?;
/// assert_eq!(m.gm, None);
/// let wc = ((5f64.sqrt() - 1.0) / 2.0).sqrt();
/// assert!((m.wcp.unwrap() - wc).abs() < 1e-12);
/// assert!((m.pm_deg.unwrap() - (180.0 - 90.0 - wc.atan().to_degrees())).abs() < 1e-10);
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn margin(l: &StateSpace) -> Result<Margins> {
    Ok(pick(&allmargin(l)?))
}

/// [`margin`] of a loop given as a transfer function and its delay (see [`allmargin_tf`]).
pub fn margin_tf(l: &Tf, delay: f64) -> Result<Margins> {
    Ok(pick(&allmargin_tf(l, delay)?))
}

fn pick(all: &AllMargins) -> Margins {
    let g = all
        .gain
        .iter()
        .min_by(|a, b| a.margin.ln().abs().total_cmp(&b.margin.ln().abs()));
    let p = all
        .phase
        .iter()
        .min_by(|a, b| a.margin.abs().total_cmp(&b.margin.abs()));
    let d = all
        .delay
        .iter()
        .min_by(|a, b| a.margin.total_cmp(&b.margin));
    Margins {
        gm: g.map(|c| c.margin),
        gm_db: g.map(|c| 20.0 * c.margin.log10()),
        wcg: g.map(|c| c.w),
        pm_deg: p.map(|c| c.margin),
        wcp: p.map(|c| c.w),
        dm: d.map(|c| c.margin),
        wdm: d.map(|c| c.w),
        stable: all.stable,
    }
}

/// The peaks Ms of |S| = |1/(1 + L)| and Mt of |T| = |L/(1 + L)| over ω ≥ 0 (up to π/Ts
/// when discrete), found on a sweep (100 points per decade over two decades beyond the
/// loop's dynamics; with a continuous delay, steps of at most π/(8τ) up to a decade above
/// the dynamics and 1/τ, where an improper loop's |S| repeats its oscillation) and refined by golden-section search
/// around each local maximum. A closed-loop pole on the axis gives an infinite peak.
///
/// ```
/// use tiller::analysis::sensitivity_peaks;
/// use tiller::lti::{Domain, Tf, tf2ss};
/// // L = 1/s: S = s/(s + 1) → 1 at high frequency, T = 1/(s + 1) → 1 at DC.
/// let l = tf2ss(&Tf::new(&[1.0], &[1.0, 0.0], Domain::Continuous)?)?;
/// let p = sensitivity_peaks(&l)?;
/// assert!((p.ms - 1.0).abs() < 1e-6 && (p.mt - 1.0).abs() < 1e-12);
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn sensitivity_peaks(l: &StateSpace) -> Result<Peaks> {
    peaks_of(&Loop::new(l, "sensitivity peaks")?)
}

/// [`sensitivity_peaks`] of a loop given as a transfer function and its delay.
pub fn sensitivity_peaks_tf(l: &Tf, delay: f64) -> Result<Peaks> {
    peaks_of(&Loop::from_tf(l, delay)?)
}

fn peaks_of(lp: &Loop) -> Result<Peaks> {
    let feats = lp.features()?;
    let (lo, hi) = super::freq::range_of(&feats, lp.domain);
    let (lo, hi) = match lp.domain {
        Domain::Continuous => (lo / 100.0, hi * 100.0),
        Domain::Discrete(_) => (lo / 100.0, lp.nyquist()),
    };
    let mut grid = vec![0.0];
    if lp.domain == Domain::Continuous && lp.delay > 0.0 {
        let step = core::f64::consts::PI / (8.0 * lp.delay);
        let ratio = 10f64.powf(0.01);
        // Two decades above the dynamics is enough in the log part; with a delay the
        // linear part (16 points per turn of the delay) goes one decade beyond them.
        let top = (hi / 10.0).max(10.0 * feats.iter().copied().fold(1.0 / lp.delay, f64::max));
        let mut w = lo;
        while w < top && grid.len() < 4_000_000 {
            grid.push(w);
            w = (w * ratio).min(w + step);
        }
        grid.push(top);
    } else {
        let n = ((hi / lo).log10() * 100.0).ceil() as usize + 1;
        grid.extend(logspace(lo, hi, n.max(2)));
    }
    // S = D/(D + N), T = N/(D + N): finite at the poles of L (S = 0, T = 1 there).
    let ratio = |top: f64, w: f64| {
        let (n, d) = lp.nd(w);
        let den = (d + n).norm();
        if den == 0.0 { f64::INFINITY } else { top / den }
    };
    let s = |w: f64| ratio(lp.nd(w).1.norm(), w);
    let t = |w: f64| ratio(lp.nd(w).0.norm(), w);
    let (ms, w_ms) = peak(&s, &grid);
    let (mt, w_mt) = peak(&t, &grid);
    Ok(Peaks { ms, w_ms, mt, w_mt })
}

/// The maximum of f over the grid, refined around every local maximum within 1e-3 of
/// the best grid value by golden-section search on the neighbouring interval.
fn peak(f: &dyn Fn(f64) -> f64, grid: &[f64]) -> (f64, f64) {
    let v: Vec<f64> = grid
        .iter()
        .map(|&w| {
            let x = f(w);
            if x.is_nan() { f64::INFINITY } else { x }
        })
        .collect();
    let best = v.iter().copied().fold(0.0, f64::max);
    let mut out = (0.0, 0.0);
    for k in 0..v.len() {
        let left = k == 0 || v[k] >= v[k - 1];
        let right = k + 1 == v.len() || v[k] >= v[k + 1];
        if !(left && right) || v[k] < best * (1.0 - 1e-3) {
            continue;
        }
        let (mut x, mut fx) = (grid[k], v[k]);
        if v[k].is_finite() && k > 0 && k + 1 < v.len() {
            let (wx, fw) = golden(f, grid[k - 1], grid[k + 1]);
            if fw > fx {
                (x, fx) = (wx, fw);
            }
        }
        if fx > out.0 {
            out = (fx, x);
        }
    }
    out
}

fn golden(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..200 {
        if b - a <= 1e-13 * b.abs() {
            break;
        }
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    if fc > fd { (c, fc) } else { (d, fd) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn low_order_counts_roots_at_one() {
        // (z − 1)² (z − 0.5) = z³ − 2.5 z² + 2 z − 0.5: order 2, then (z − 0.5) at 1 = 0.5.
        let p = Poly::new(&[1.0, -2.5, 2.0, -0.5]).unwrap();
        let (k, c) = low_order(&p, Domain::Discrete(1.0));
        assert_eq!(k, 2);
        assert!((c - 0.5).abs() < 1e-12);
        let q = Poly::new(&[3.0, 2.0, 0.0, 0.0]).unwrap();
        assert_eq!(low_order(&q, Domain::Continuous), (2, 2.0));
    }

    #[test]
    fn xcorr_lags() {
        // a = 1 + 2x, b = 3 + 4x: r_m = Σ a_l b_{l+m}: r_-1 = a_1 b_0 = 6, r_0 = 3 + 8, r_1 = 4.
        assert_eq!(xcorr(&[1.0, 2.0], &[3.0, 4.0], 1), vec![6.0, 11.0, 4.0]);
    }
}
