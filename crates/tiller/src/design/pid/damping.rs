//! Damping-ratio design: ζ from a target overshoot, and the USV thesis's root-locus PI of
//! a first-order plant.

use super::PidGains;
use crate::design::Result;
use crate::error::DesignError;
/// The damping ratio ζ of a second-order step with overshoot `percent`:
/// Mp = exp(−ζπ/√(1 − ζ²)), so ζ = −ln Mp/√(π² + ln² Mp) (Mp as a fraction). Needs
/// 0 < percent < 100.
///
/// ```
/// // The USV thesis's DLQT-I surge overshoot 3.77 % gives its PI's zeta = 0.72.
/// let z = tiller::design::zeta_from_overshoot(3.77)?;
/// assert!((z - 0.72).abs() < 0.005);
/// # Ok::<(), tiller::DesignError>(())
/// ```
pub fn zeta_from_overshoot(percent: f64) -> Result<f64> {
    if !(percent > 0.0 && percent < 100.0) {
        return Err(DesignError::Parameter {
            name: "overshoot",
            value: percent,
            need: "0 < overshoot < 100 (percent)",
        });
    }
    let l = (percent / 100.0).ln();
    Ok(-l / (std::f64::consts::PI.powi(2) + l * l).sqrt())
}

/// A PI placed by damping ratio ([`damping_pi`]).
#[derive(Clone, Debug, PartialEq)]
pub struct DampingPi {
    /// ζ from the overshoot.
    pub zeta: f64,
    /// The PI Kc (1 + 1/(Ti s)) (`td` is `None`).
    pub pi: PidGains,
    /// Ki = Kc/Ti.
    pub ki: f64,
    /// The two closed-loop poles.
    pub poles: [crate::c64; 2],
}

/// The USV thesis's root-locus PI (its appendix B): for the first-order plant
/// K/(T s + 1) and a PI whose zero is fixed at −1/Ti, the gain Kc at which the closed-loop
/// poles have the damping ratio of a `overshoot` percent step. With b = K/T, a = 1/T the
/// characteristic polynomial is s² + (a + b Kc) s + b Kc/Ti, so ζ holds where
/// (a + b Kc)² = 4ζ² b Kc/Ti: a quadratic in Kc; of its positive roots the smaller is
/// taken. Its discriminant is 16ζ²b²(ζ²/Ti − a)/Ti, so the locus reaches ζ only when
/// Ti ≤ ζ² T (the zero at least 1/ζ² times as far left as the plant's pole); a larger Ti
/// is an error naming Ti, and K must be positive.
///
/// ```
/// use tiller::design::damping_pi;
/// let d = damping_pi(1.0, 1.0, 4.3, 0.5)?;
/// let p = d.poles[0];
/// assert!((-p.re / p.norm() - d.zeta).abs() < 1e-9); // the poles have that zeta
/// # Ok::<(), tiller::DesignError>(())
/// ```
pub fn damping_pi(k: f64, t: f64, overshoot: f64, ti: f64) -> Result<DampingPi> {
    let zeta = zeta_from_overshoot(overshoot)?;
    for (name, value) in [("t", t), ("ti", ti)] {
        if !(value > 0.0 && value.is_finite()) {
            return Err(DesignError::Parameter {
                name,
                value,
                need: "a finite time > 0",
            });
        }
    }
    if !(k.is_finite() && k > 0.0) {
        return Err(DesignError::Parameter {
            name: "k",
            value: k,
            need: "a finite positive plant gain (the PI gain sought is positive)",
        });
    }
    let (a, b) = (1.0 / t, k / t);
    // b² Kc² + (2ab − 4ζ²b/Ti) Kc + a² = 0.
    let (qa, qb, qc) = (b * b, 2.0 * a * b - 4.0 * zeta * zeta * b / ti, a * a);
    let disc = qb * qb - 4.0 * qa * qc;
    let roots = if disc >= 0.0 {
        let s = disc.sqrt();
        // The root without cancellation, then the other from the product qc/qa.
        let r1 = (-qb - qb.signum() * s) / (2.0 * qa);
        vec![r1, qc / (qa * r1)]
    } else {
        Vec::new()
    };
    let kc = roots
        .into_iter()
        .filter(|&r| r > 0.0 && r.is_finite())
        .min_by(f64::total_cmp)
        .ok_or(DesignError::Parameter {
            name: "ti",
            value: ti,
            need: "Ti <= zeta^2 T, the PI zeros from which the root locus reaches the damping ratio",
        })?;
    let (c1, c0) = (a + b * kc, b * kc / ti);
    let d = c1 * c1 - 4.0 * c0;
    let poles = if d < 0.0 {
        let im = (-d).sqrt() / 2.0;
        [
            crate::c64::new(-c1 / 2.0, im),
            crate::c64::new(-c1 / 2.0, -im),
        ]
    } else {
        let s = d.sqrt();
        [
            crate::c64::new((-c1 + s) / 2.0, 0.0),
            crate::c64::new((-c1 - s) / 2.0, 0.0),
        ]
    };
    Ok(DampingPi {
        zeta,
        pi: PidGains {
            kc,
            ti: Some(ti),
            td: None,
        },
        ki: kc / ti,
        poles,
    })
}
