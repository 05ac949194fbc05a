//! The complementary filter of the angular-bench thesis: the angle from a gyroscope's
//! rate ω (trusted at high frequency) and an accelerometer's angle θ_acc (trusted at low
//! frequency),
//!
//! θ(k) = α (θ(k−1) + ω(k) dt) + (1 − α) θ_acc(k),  0 ≤ α ≤ 1,
//!
//! a first-order low-pass on θ_acc and the matching high-pass on the integrated rate, both
//! with the time constant τ = α dt/(1 − α).

use crate::Real;

/// The complementary filter (module docs).
///
/// ```
/// use tiller_core::ComplementaryFilter;
/// // α = 0.98 at 100 Hz: τ = 0.49 s.
/// let mut f = ComplementaryFilter::new(0.98f32, 0.01).unwrap();
/// let mut theta = 0.0;
/// for _ in 0..1000 {
///     theta = f.update(0.0, 10.0); // at rest, the accelerometer reads 10°
/// }
/// assert!((theta - 10.0).abs() < 1e-3);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComplementaryFilter<R: Real> {
    alpha: R,
    dt: R,
    theta: R,
}

impl<R: Real> ComplementaryFilter<R> {
    /// A filter with weight `alpha` in [0, 1] and step `dt` > 0 (finite), starting at
    /// θ = 0; `None` for values outside those ranges.
    pub fn new(alpha: R, dt: R) -> Option<Self> {
        let (a, h) = (alpha.to_f64(), dt.to_f64());
        if !((0.0..=1.0).contains(&a) && h > 0.0 && h.is_finite()) {
            return None;
        }
        Some(ComplementaryFilter {
            alpha,
            dt,
            theta: R::ZERO,
        })
    }

    /// One sample: the gyroscope rate and the accelerometer angle in; the angle out.
    #[inline]
    pub fn update(&mut self, omega: R, theta_acc: R) -> R {
        let a = self.alpha;
        self.theta =
            (a * (self.theta + omega * self.dt) + (R::ONE - a) * theta_acc).flush_subnormal();
        self.theta
    }

    /// The current angle.
    pub fn angle(&self) -> R {
        self.theta
    }

    /// Starts again from the angle `theta` (for example the first accelerometer reading).
    pub fn reset(&mut self, theta: R) {
        self.theta = theta;
    }

    /// The time constant τ = α dt/(1 − α) in the units of dt (infinite for α = 1: the
    /// gyroscope alone).
    pub fn time_constant(&self) -> f64 {
        let a = self.alpha.to_f64();
        a * self.dt.to_f64() / (1.0 - a)
    }
}
