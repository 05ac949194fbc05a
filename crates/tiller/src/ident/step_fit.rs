//! First-order-plus-dead-time fits K e^(−Ls)/(T s + 1) from step-response data: the
//! tangent at the inflection point (Ziegler–Nichols' reaction curve, the bench thesis's
//! Figure 10) and the two-point 28.3 %/63.2 % method (Smith). The classical-control
//! tuning rules take their (K, T, L) from here.

use crate::error::IdentError;
use crate::plants::Fopdt;

/// The fit method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepFit {
    /// The tangent at the steepest point: L where it crosses the initial value, L + T
    /// where it crosses the final value.
    Tangent,
    /// t₂₈ and t₆₃, the first crossings of 28.3 % and 63.2 % of the change:
    /// T = 1.5 (t₆₃ − t₂₈), L = t₆₃ − T.
    TwoPoint,
}

/// Fits a FOPDT to a step response: `y` sampled at the increasing times `t`, after a step
/// of amplitude `du` applied at `t[0]`. The initial value is `y[0]`, the final value the
/// mean of the last 5 % of the samples (at least one), K = (y_final − y[0])/du. Slopes are
/// central differences of the samples as given: filter noisy data first. A negative dead
/// time (a response faster than first order at the start) is reported as L = 0.
///
/// ```
/// use tiller::ident::{fopdt_from_step, StepFit};
/// // 2 (1 − e^(−(t − 1)/3)) after 1 s of dead time, sampled every 0.01 s.
/// let t: Vec<f64> = (0..3000).map(|k| k as f64 * 0.01).collect();
/// let y: Vec<f64> = t.iter().map(|&t| if t < 1.0 { 0.0 } else { 2.0 * (1.0 - (-(t - 1.0) / 3.0).exp()) }).collect();
/// let f = fopdt_from_step(&t, &y, 1.0, StepFit::TwoPoint)?;
/// assert!((f.k - 2.0).abs() < 1e-3 && (f.tau - 3.0).abs() < 0.01 && (f.l - 1.0).abs() < 0.01);
/// # Ok::<(), tiller::IdentError>(())
/// ```
pub fn fopdt_from_step(
    t: &[f64],
    y: &[f64],
    du: f64,
    method: StepFit,
) -> Result<Fopdt, IdentError> {
    let bad = |m: &str| IdentError::StepFit(m.to_string());
    if t.len() != y.len() {
        return Err(IdentError::Length {
            what: "the step response".into(),
            got: y.len(),
            want: t.len(),
        });
    }
    if t.len() < 3 {
        return Err(bad("need at least 3 samples"));
    }
    if let Some(k) = t.iter().chain(y).position(|v| !v.is_finite()) {
        return Err(bad(&format!("sample {} is not finite", k % t.len())));
    }
    if let Some(k) = (1..t.len()).find(|&k| t[k] <= t[k - 1]) {
        return Err(bad(&format!("the times must increase (sample {k})")));
    }
    if !(du != 0.0 && du.is_finite()) {
        return Err(bad("the step amplitude must be finite and nonzero"));
    }
    let tail = (t.len() / 20).max(1);
    let yf = y[t.len() - tail..].iter().sum::<f64>() / tail as f64;
    let (y0, dy) = (y[0], yf - y[0]);
    let scale = y
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    if dy.abs() <= 1e-12 * scale {
        return Err(bad("the response does not change"));
    }
    let k = dy / du;
    let (tau, l) = match method {
        StepFit::Tangent => {
            // The steepest slope in the direction of the change.
            let mut best = (0usize, 0.0f64);
            for i in 1..t.len() - 1 {
                let s = (y[i + 1] - y[i - 1]) / (t[i + 1] - t[i - 1]);
                if s * dy.signum() > best.1 * dy.signum() {
                    best = (i, s);
                }
            }
            let (i, s) = best;
            if s * dy.signum() <= 0.0 {
                return Err(bad("no rising slope toward the final value"));
            }
            let l = t[i] + (y0 - y[i]) / s - t[0];
            (dy / s, l)
        }
        StepFit::TwoPoint => {
            let cross = |frac: f64| -> Option<f64> {
                let target = y0 + frac * dy;
                (1..t.len()).find_map(|i| {
                    let (a, b) = (
                        (y[i - 1] - target) * dy.signum(),
                        (y[i] - target) * dy.signum(),
                    );
                    (a < 0.0 && b >= 0.0).then(|| t[i - 1] + (t[i] - t[i - 1]) * (-a) / (b - a))
                })
            };
            let (Some(t28), Some(t63)) = (cross(0.283), cross(0.632)) else {
                return Err(bad("the response never reaches 63.2 % of its change"));
            };
            let tau = 1.5 * (t63 - t28);
            (tau, t63 - tau - t[0])
        }
    };
    Ok(Fopdt::new(k, tau, l.max(0.0))?)
}
