//! The unit set-point step of a PID loop with the plant's delay exact (`[design] delay =
//! "exact"`): y = L_r(s) e^(−sτ) e, e = r − y, with L_r = C·G_r the rational part of the
//! loop, and its stability from the argument of the characteristic quasi-polynomial.

use super::PidGains;
use crate::design::Result;
use crate::error::DesignError;
use crate::linalg::expm;
use crate::lti::{Tf, tf2ss};
use faer::Mat;

/// y(0…n−1) at spacing h of the loop's unit step, and its stability.
///
/// The loop is the rational L_r = D + C (sI − A)⁻¹ B driven by v(t) = e(t − τ): since
/// τ ≥ h, v over the next step is already known, so the state is advanced exactly for v
/// linear between the samples (first-order hold: x⁺ = Φ x + Γ₀ v_k + Γ₁ (v_{k+1} − v_k)),
/// v read from the stored error (its values and left limits) by linear interpolation. The
/// error is second order in h; with τ not a whole number of samples the jumps of v
/// (t = τ, 2τ, … after the reference step) fall between samples and are smeared over one
/// (first order there).
pub(crate) fn exact_step(
    plant: &Tf,
    delay: f64,
    c: &PidGains,
    h: f64,
    n: usize,
) -> Result<(Vec<f64>, bool)> {
    if delay.is_nan() || delay < h {
        return Err(DesignError::Parameter {
            name: "ts",
            value: h,
            need: "a sample interval no longer than the plant's delay for the exact-delay evaluation",
        });
    }
    let l = c.tf()?.series(plant)?;
    if !l.is_proper() {
        return Err(DesignError::Model(crate::ModelError::Improper {
            entry: None,
            num: l.num().degree(),
            den: l.den().degree(),
        }));
    }
    let stable = quasi_stable(&l, delay)?;
    let sys = tf2ss(&l)?;
    let nx = sys.n();
    // [[A, B, 0], [0, 0, 1/h], [0, 0, 0]] h: its exponential holds Φ, Γ₀ and Γ₁.
    let mut m = Mat::<f64>::zeros(nx + 2, nx + 2);
    for i in 0..nx {
        for j in 0..nx {
            m[(i, j)] = sys.a()[(i, j)] * h;
        }
        m[(i, nx)] = sys.b()[(i, 0)] * h;
    }
    m[(nx, nx + 1)] = 1.0;
    let e = expm(m.as_ref())?;
    let phi: Vec<f64> = (0..nx * nx).map(|k| e[(k / nx, k % nx)]).collect();
    let g0: Vec<f64> = (0..nx).map(|i| e[(i, nx)]).collect();
    let g1: Vec<f64> = (0..nx).map(|i| e[(i, nx + 1)]).collect();
    let cc: Vec<f64> = (0..nx).map(|j| sys.c()[(0, j)]).collect();
    let dd = sys.d()[(0, 0)];
    // e(t) at the samples t = j h, as its value (right limit) and its left limit: the
    // reference steps at t = 0, and a biproper loop's y jumps where v = e(t − τ) does, so
    // with τ a whole number of samples every jump sits on a sample and the hold of v
    // between samples is exact up to second order; v(t) = e(t − τ), zero before the step.
    let (mut e_val, mut e_left): (Vec<f64>, Vec<f64>) =
        (Vec::with_capacity(n), Vec::with_capacity(n));
    let v_at = |val: &[f64], left: &[f64], t: f64, from_left: bool| -> f64 {
        if t < 0.0 || (from_left && t <= 0.0) {
            return 0.0;
        }
        let s = t / h;
        let j = s.round();
        if (s - j).abs() < 1e-9 {
            let j = j as usize;
            let pick = if from_left { left } else { val };
            return pick.get(j).copied().unwrap_or(0.0);
        }
        let k = s.floor() as usize;
        let f = s - k as f64;
        let a = val.get(k).copied().unwrap_or(0.0);
        let b = left.get(k + 1).copied().unwrap_or(a);
        a + f * (b - a)
    };
    let (mut x, mut nxt) = (vec![0.0; nx], vec![0.0; nx]);
    let mut y = Vec::with_capacity(n);
    let mut v_end = 0.0; // v at the end of the previous interval (left limit at t_k)
    for k in 0..n {
        let t = k as f64 * h;
        let cx = cc.iter().zip(&x).map(|(p, q)| p * q).sum::<f64>();
        let vk = v_at(&e_val, &e_left, t - delay, false);
        let yk = cx + dd * vk;
        y.push(yk);
        e_val.push(1.0 - yk);
        e_left.push(if k == 0 { 0.0 } else { 1.0 - (cx + dd * v_end) });
        let v1 = v_at(&e_val, &e_left, t + h - delay, true);
        for (i, o) in nxt.iter_mut().enumerate() {
            *o = phi[i * nx..(i + 1) * nx]
                .iter()
                .zip(&x)
                .map(|(p, q)| p * q)
                .sum::<f64>()
                + g0[i] * vk
                + g1[i] * (v1 - vk);
        }
        std::mem::swap(&mut x, &mut nxt);
        v_end = v1;
        if !yk.is_finite() {
            break;
        }
    }
    Ok((y, stable))
}

/// Whether every root of Φ(s) = D(s) + N(s) e^(−sτ) (the closed-loop characteristic
/// quasi-polynomial of L = N/D e^(−sτ)) has Re s < 0. A biproper loop is a neutral system:
/// it needs |n₀/d₀| < 1 (the leading coefficients), else root chains reach the right
/// half-plane. Then the number of right-half-plane roots is n/2 − Δ/π, n = deg D and Δ the
/// continuous change of arg Φ(jω) over ω ∈ [0, ∞) (the argument principle on the imaginary
/// axis; the high-frequency factor 1 + (n₀/d₀) e^(−jωτ) of a biproper loop is taken out at
/// the sweep's end, where it winds no more). A root on the axis (Φ(jω) ≈ 0) is unstable.
fn quasi_stable(l: &Tf, tau: f64) -> Result<bool> {
    let (num, den) = (l.num(), l.den());
    let n = den.degree();
    let rho = if num.degree() == n {
        num.coeffs()[0] / den.coeffs()[0]
    } else {
        0.0
    };
    if rho.abs() >= 1.0 {
        return Ok(false);
    }
    let phi = |w: f64| {
        let s = crate::c64::new(0.0, w);
        den.eval(s) + num.eval(s) * crate::c64::from_polar(1.0, -w * tau)
    };
    let roots: Vec<f64> = den
        .roots()?
        .into_iter()
        .chain(if num.is_zero() { vec![] } else { num.roots()? })
        .map(|z| z.norm())
        .filter(|x| *x > 1e-12)
        .collect();
    let fast = roots.iter().copied().fold(1.0 / tau, f64::max);
    let top = 1e3 * fast;
    let slow = roots.iter().copied().fold(1.0 / tau, f64::min) * 1e-3;
    let step = core::f64::consts::PI / (16.0 * tau);
    let scale = |w: f64| (den.coeffs()[0].abs() * w.powi(n as i32)).max(1e-300);
    let (mut w, mut last) = (0.0, phi(0.0));
    if last.norm() == 0.0 {
        return Ok(false);
    }
    let mut total = 0.0;
    let ratio = 10f64.powf(1.0 / 100.0);
    while w < top {
        let next = if w < slow {
            slow
        } else {
            (w * ratio).min(w + step)
        };
        let v = phi(next);
        if v.norm() <= 1e-12 * scale(next).max(1.0) {
            return Ok(false);
        }
        total += (v / last).arg();
        (w, last) = (next, v);
    }
    // Take out the bounded factor's phase at the end: arg(1 + ρ e^(−jωτ)).
    let tail = (crate::c64::new(1.0, 0.0) + crate::c64::from_polar(rho, -w * tau)).arg();
    let rhp = n as f64 / 2.0 - (total - tail) / core::f64::consts::PI;
    Ok(rhp.round() == 0.0 && rhp.abs() < 0.25)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::Domain;

    #[test]
    fn quasi_polynomial_stability_against_the_ultimate_gain() {
        // L = k e^(−s)/(s + 1): stable for k below the ultimate gain 2.2618 (ωu + atan ωu = π).
        for (k, want) in [(1.0, true), (2.2, true), (2.3, false), (5.0, false)] {
            let l = Tf::new(&[k], &[1.0, 1.0], Domain::Continuous).unwrap();
            assert_eq!(quasi_stable(&l, 1.0).unwrap(), want, "k = {k}");
        }
        // A neutral loop with |ρ| ≥ 1 is unstable; below 1 it can be stable.
        let l = Tf::new(&[1.2, 0.5], &[1.0, 1.0], Domain::Continuous).unwrap();
        assert!(!quasi_stable(&l, 0.5).unwrap());
        let l = Tf::new(&[0.3, 0.1], &[1.0, 1.0], Domain::Continuous).unwrap();
        assert!(quasi_stable(&l, 0.5).unwrap());
        // An unstable open loop that feedback does not fix: 0.5/(s − 1).
        let l = Tf::new(&[0.5], &[1.0, -1.0], Domain::Continuous).unwrap();
        assert!(!quasi_stable(&l, 0.1).unwrap());
        // ... and one it does: 3/(s − 1) with a short delay (1 − 3 < 0 at DC, margin left).
        let l = Tf::new(&[3.0], &[1.0, -1.0], Domain::Continuous).unwrap();
        assert!(quasi_stable(&l, 0.1).unwrap());
    }
}

#[cfg(test)]
mod response {
    use super::*;
    use crate::lti::Domain;

    #[test]
    fn method_of_steps_closed_form() {
        // PI Kc = 0.5, Ti = 1 on e^(−0.5 s)/(s + 1) cancels the pole: L = 0.5 e^(−0.5 s)/s,
        // y' = 0.5 (1 − y(t − 0.5)): y = 0.5 (t − 0.5) on [0.5, 1], then
        // y = 0.5 (t − 0.5) − 0.125 (t − 1)² on [1, 1.5].
        let g = Tf::new(&[1.0], &[1.0, 1.0], Domain::Continuous).unwrap();
        let c = PidGains {
            kc: 0.5,
            ti: Some(1.0),
            td: None,
        };
        let h = 0.001;
        let (y, stable) = exact_step(&g, 0.5, &c, h, 1601).unwrap();
        assert!(stable);
        for (t, want) in [
            (0.4, 0.0),
            (0.75, 0.125),
            (1.0, 0.25),
            (1.5, 0.5 - 0.125 * 0.25),
        ] {
            let k = (t / h).round() as usize;
            assert!((y[k] - want).abs() < 1e-6, "t = {t}: {} vs {want}", y[k]);
        }
        // ts above the delay is refused.
        assert!(exact_step(&g, 0.5, &c, 0.6, 10).is_err());
    }
}
