//! MIMO feedback loops in MATLAB's `loopsens` convention: a plant P and a controller K in
//! negative feedback, u = −K y. The loop transfer broken at the plant input, L_i = K P
//! (m×m), and at its output, L_o = P K (p×p); the closed-loop poles; the singular values
//! of L, S = (I + L)⁻¹ and T = L (I + L)⁻¹ over frequency; and the multiloop margins the
//! peak of σ̄(S) guarantees.
//!
//! Multiloop margins (Lehtomaki's disk bound, as in Skogestad and Postlethwaite, §9.2):
//! with α = min_ω σ_(I + L(jω)) = 1/‖S‖∞, the loop stays stable when every channel at
//! the break point is multiplied at once, and independently, by a gain in
//! (1/(1 + α), 1/(1 − α)) or by a phase e^{jφ} with |φ| < 2 arcsin(α/2). For a SISO loop
//! these are the classical GM ≥ Ms/(Ms − 1) and PM ≥ 2 arcsin(1/(2 Ms)). The bounds are
//! guaranteed, not exact: a loop may tolerate more.

use super::freq::{FreqEval, default_range, logspace};
use crate::c64;
use crate::error::{ModelError, Result};
use crate::lti::{Domain, FeedbackSign, StateSpace, absorb_delay, feedback, series};
use faer::Mat;
use faer::linalg::solvers::Solve;
use rayon::prelude::*;

/// Where the loop is broken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoopBreak {
    /// At the plant input (the actuators): L_i = K P.
    Input,
    /// At the plant output (the sensors): L_o = P K.
    Output,
}

/// A plant and a controller in negative feedback (MATLAB's `loopsens`).
#[derive(Clone, Debug)]
pub struct LoopSens {
    /// L_i = K P, broken at the plant input (states: the plant's, then the controller's).
    pub li: StateSpace,
    /// L_o = P K, broken at the plant output (states: the controller's, then the plant's).
    pub lo: StateSpace,
    /// The closed-loop poles (with any discrete delay as states), sorted.
    pub poles: Vec<c64>,
    /// Whether every closed-loop pole is strictly stable.
    pub stable: bool,
}

impl LoopSens {
    /// The loop broken at `at`.
    pub fn at(&self, at: LoopBreak) -> &StateSpace {
        match at {
            LoopBreak::Input => &self.li,
            LoopBreak::Output => &self.lo,
        }
    }
}

/// The loop of `plant` (p×m) and `controller` (m×p, u = −K y): loop transfers and
/// closed-loop poles. A continuous delay in the loop is refused (the closed loop has no
/// finite set of poles: `pade` it first); a discrete one becomes states.
///
/// ```
/// use tiller::analysis::loopsens;
/// use tiller::linalg::diag;
/// use tiller::lti::{Domain, StateSpace};
/// // P = 1/(s + 1), K = 3: the closed-loop pole is at −4.
/// let p = StateSpace::new(diag(&[-1.0]), diag(&[1.0]), diag(&[1.0]), diag(&[0.0]), Domain::Continuous)?;
/// let k = StateSpace::gain(diag(&[3.0]), Domain::Continuous)?;
/// let l = loopsens(&p, &k)?;
/// assert!(l.stable && (l.poles[0].re + 4.0).abs() < 1e-14);
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn loopsens(plant: &StateSpace, controller: &StateSpace) -> Result<LoopSens> {
    if controller.m() != plant.p() || controller.p() != plant.m() {
        return Err(ModelError::BadParameter(format!(
            "loopsens: the controller is {}x{} (outputs x inputs); a {}x{} plant needs a {}x{} controller",
            controller.p(),
            controller.m(),
            plant.p(),
            plant.m(),
            plant.m(),
            plant.p()
        )));
    }
    let li = series(plant, controller)?;
    let lo = series(controller, plant)?;
    let closed = match li.has_delay() && li.domain().is_discrete() {
        true => absorb_delay(&li)?,
        false => li.clone(),
    };
    let m = plant.m();
    let eye = StateSpace::gain(Mat::<f64>::identity(m, m), li.domain())?;
    let cl = feedback(&closed, &eye, FeedbackSign::Negative)?;
    let poles = cl.poles()?;
    let stable = poles.iter().all(|&z| li.domain().is_stable_pole(z));
    Ok(LoopSens {
        li,
        lo,
        poles,
        stable,
    })
}

/// Singular values (descending, absolute) of a loop L and of its sensitivities at each
/// frequency.
#[derive(Clone, Debug)]
pub struct LoopSigma {
    /// The frequencies, rad/s.
    pub w: Vec<f64>,
    /// σ(L(jω)).
    pub l: Vec<Vec<f64>>,
    /// σ(S(jω)), S = (I + L)⁻¹; infinite where I + L is singular (a closed-loop pole on
    /// the stability boundary).
    pub s: Vec<Vec<f64>>,
    /// σ(T(jω)), T = L (I + L)⁻¹ = I − S.
    pub t: Vec<Vec<f64>>,
}

/// The singular values of the square loop `l` and of S and T at `w` (rad/s, ≥ 0),
/// delays included.
///
/// ```
/// use tiller::analysis::loop_sigma;
/// use tiller::linalg::diag;
/// use tiller::lti::{Domain, StateSpace};
/// // L = diag(1/s, 3/s) at ω = 1: |S| = 1/|1 + 1/j| = 1/√2 and 1/|1 + 3/j| = 1/√10.
/// let l = StateSpace::new(diag(&[0.0, 0.0]), diag(&[1.0, 3.0]), diag(&[1.0, 1.0]), diag(&[0.0, 0.0]), Domain::Continuous)?;
/// let s = loop_sigma(&l, &[1.0])?;
/// assert!((s.s[0][0] - 0.5f64.sqrt()).abs() < 1e-15 && (s.s[0][1] - 0.1f64.sqrt()).abs() < 1e-15);
/// assert!((s.l[0][0] - 3.0).abs() < 1e-15);
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn loop_sigma(l: &StateSpace, w: &[f64]) -> Result<LoopSigma> {
    let e = square_loop(l)?;
    for (k, &x) in w.iter().enumerate() {
        if !(x.is_finite() && x >= 0.0) {
            return Err(ModelError::BadParameter(format!(
                "frequency w[{k}] = {x}: frequencies must be finite and >= 0 rad/s"
            )));
        }
    }
    let rows: Vec<[Vec<f64>; 3]> = w
        .par_iter()
        .map(|&x| sigmas_at(&e, x))
        .collect::<Result<_>>()?;
    let mut out = LoopSigma {
        w: w.to_vec(),
        l: Vec::with_capacity(w.len()),
        s: Vec::with_capacity(w.len()),
        t: Vec::with_capacity(w.len()),
    };
    for [a, b, c] in rows {
        out.l.push(a);
        out.s.push(b);
        out.t.push(c);
    }
    Ok(out)
}

fn square_loop(l: &StateSpace) -> Result<FreqEval> {
    if l.m() != l.p() {
        return Err(ModelError::BadParameter(format!(
            "a loop transfer must be square; this one is {}x{}",
            l.p(),
            l.m()
        )));
    }
    FreqEval::new(l)
}

/// σ(L), σ(S), σ(T) at ω.
fn sigmas_at(e: &FreqEval, w: f64) -> Result<[Vec<f64>; 3]> {
    let lw = e.at(w)?;
    let n = lw.nrows();
    let svd = |m: &Mat<c64>| {
        m.singular_values()
            .map_err(|err| ModelError::Numerical(format!("SVD failed: {err:?}")))
    };
    let i_plus_l = Mat::<c64>::from_fn(n, n, |i, j| {
        lw[(i, j)]
            + if i == j {
                c64::new(1.0, 0.0)
            } else {
                c64::new(0.0, 0.0)
            }
    });
    let sl = svd(&lw)?;
    let sr = svd(&i_plus_l)?;
    // σ(S) = 1/σ(I + L), in reverse order; σ(T) from T = I − S itself.
    let ss: Vec<f64> = sr.iter().rev().map(|&x| 1.0 / x).collect();
    let st = match sr[n - 1] > f64::EPSILON * sr[0] {
        true => {
            let s = i_plus_l.partial_piv_lu().solve(Mat::<c64>::identity(n, n));
            let t = Mat::<c64>::from_fn(n, n, |i, j| {
                let one = if i == j { 1.0 } else { 0.0 };
                c64::new(one, 0.0) - s[(i, j)]
            });
            svd(&t)?
        }
        false => vec![f64::INFINITY; n],
    };
    Ok([sl, ss, st])
}

/// The peaks of σ̄(S) and σ̄(T) of a loop and the multiloop margins they guarantee.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MultiloopMargins {
    /// ‖S‖∞ = max_ω σ̄(S(jω)).
    pub ms: f64,
    /// Where it peaks, rad/s.
    pub w_ms: f64,
    /// ‖T‖∞ = max_ω σ̄(T(jω)).
    pub mt: f64,
    /// Where it peaks, rad/s.
    pub w_mt: f64,
    /// The guaranteed gain interval (1/(1 + α), 1/(1 − α)), α = 1/Ms; the upper end is
    /// infinite when Ms ≤ 1.
    pub gain: (f64, f64),
    /// The guaranteed phase margin 2 arcsin(α/2), degrees (60° at most, when α ≥ 1).
    pub phase_deg: f64,
}

/// ‖S‖∞ and ‖T‖∞ of a square loop `l` (a dense log grid over its dynamics, 100 points a
/// decade, to π/Ts when discrete, each peak refined by golden-section search between its
/// grid neighbours) and the multiloop margins (module docs). Meaningful for a stable
/// closed loop only: check [`LoopSens::stable`] first.
///
/// ```
/// use tiller::analysis::multiloop_margins;
/// use tiller::lti::{Domain, Tf, tf2ss};
/// // L = 1/s: S = s/(s + 1), |S| < 1 everywhere; T = 1/(s + 1) peaks at DC.
/// let l = tf2ss(&Tf::new(&[1.0], &[1.0, 0.0], Domain::Continuous)?)?;
/// let m = multiloop_margins(&l)?;
/// assert!(m.ms <= 1.0 && m.ms > 0.999 && (m.mt - 1.0).abs() < 1e-4);
/// assert!(m.gain.1.is_infinite() && (m.phase_deg - 60.0).abs() < 0.1);
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn multiloop_margins(l: &StateSpace) -> Result<MultiloopMargins> {
    let e = square_loop(l)?;
    let (lo, hi) = default_range(l);
    let (lo, hi) = match l.domain() {
        Domain::Continuous => (lo / 100.0, hi * 100.0),
        Domain::Discrete(ts) => (lo / 100.0, core::f64::consts::PI / ts),
    };
    let points = ((hi / lo).log10() * 100.0).ceil() as usize + 1;
    let w = logspace(lo, hi, points.max(2));
    let sg = loop_sigma(l, &w)?;
    let top = |v: &Vec<f64>| v[0];
    let (ms, w_ms) = refine(&e, &w, &sg.s.iter().map(top).collect::<Vec<_>>(), 1)?;
    let (mt, w_mt) = refine(&e, &w, &sg.t.iter().map(top).collect::<Vec<_>>(), 2)?;
    let alpha = 1.0 / ms;
    let gain = (
        1.0 / (1.0 + alpha),
        if alpha >= 1.0 {
            f64::INFINITY
        } else {
            1.0 / (1.0 - alpha)
        },
    );
    let phase_deg = (2.0 * (alpha / 2.0).min(0.5).asin()).to_degrees();
    Ok(MultiloopMargins {
        ms,
        w_ms,
        mt,
        w_mt,
        gain,
        phase_deg,
    })
}

/// The maximum of σ̄ (index `which` of [`sigmas_at`]) near the grid's largest value.
fn refine(e: &FreqEval, w: &[f64], v: &[f64], which: usize) -> Result<(f64, f64)> {
    let k = (0..v.len())
        .max_by(|&a, &b| v[a].total_cmp(&v[b]))
        .unwrap_or(0);
    if !v[k].is_finite() {
        return Ok((v[k], w[k]));
    }
    let (mut a, mut b) = (w[k.saturating_sub(1)], w[(k + 1).min(w.len() - 1)]);
    let f = |x: f64| -> Result<f64> { Ok(sigmas_at(e, x)?[which][0]) };
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (b - g * (b - a), a + g * (b - a));
    let (mut f1, mut f2) = (f(x1)?, f(x2)?);
    for _ in 0..60 {
        if (b - a) <= 1e-10 * b {
            break;
        }
        if f1 >= f2 {
            b = x2;
            (x2, f2) = (x1, f1);
            x1 = b - g * (b - a);
            f1 = f(x1)?;
        } else {
            a = x1;
            (x1, f1) = (x2, f2);
            x2 = a + g * (b - a);
            f2 = f(x2)?;
        }
    }
    let (x, fx) = if f1 >= f2 { (x1, f1) } else { (x2, f2) };
    Ok(if fx >= v[k] { (fx, x) } else { (v[k], w[k]) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::diag;

    #[test]
    fn siso_margins_are_the_classical_bounds() {
        // L = 2/(s + 1)^2: Ms and the disk bounds from its own |S|.
        let l = crate::lti::tf2ss(
            &crate::lti::Tf::new(&[2.0], &[1.0, 2.0, 1.0], Domain::Continuous).unwrap(),
        )
        .unwrap();
        let m = multiloop_margins(&l).unwrap();
        let p = super::super::sensitivity_peaks(&l).unwrap();
        assert!((m.ms - p.ms).abs() < 1e-7 * p.ms, "{} vs {}", m.ms, p.ms);
        assert!((m.mt - p.mt).abs() < 1e-7 * p.mt, "{} vs {}", m.mt, p.mt);
        assert!((m.gain.1 - p.ms / (p.ms - 1.0)).abs() < 1e-6);
        assert!((m.phase_deg - (2.0 * (0.5 / p.ms).asin()).to_degrees()).abs() < 1e-6);
    }

    #[test]
    fn refusals_name_the_problem() {
        let p = StateSpace::new(
            diag(&[-1.0]),
            Mat::<f64>::from_fn(1, 2, |_, _| 1.0),
            diag(&[1.0]),
            Mat::zeros(1, 2),
            Domain::Continuous,
        )
        .unwrap();
        let k = StateSpace::gain(diag(&[1.0]), Domain::Continuous).unwrap();
        assert!(
            loopsens(&p, &k)
                .unwrap_err()
                .to_string()
                .contains("2x1 controller")
        );
        assert!(
            loop_sigma(&p, &[1.0])
                .unwrap_err()
                .to_string()
                .contains("square")
        );
        let k2 =
            StateSpace::gain(Mat::<f64>::from_fn(2, 1, |_, _| 1.0), Domain::Continuous).unwrap();
        let l = loopsens(&p, &k2).unwrap();
        assert!(
            loop_sigma(&l.li, &[f64::NAN])
                .unwrap_err()
                .to_string()
                .contains("w[0]")
        );
    }
}
