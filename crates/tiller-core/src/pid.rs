//! PID runtimes in velocity form: the angular-bench thesis's incremental PID of
//! eq. (2.47) and the USV thesis's incremental PI. One measurement, one reference, one
//! control; no allocation, no panics on the step path.

use crate::{Controller, Real};

/// The [`Controller`] of a one-measurement, one-reference, one-control runtime with
/// `update(r, y) -> u` and `reset_state()`.
macro_rules! siso_controller {
    ($t:ident) => {
        impl<R: Real> Controller<R> for $t<R> {
            fn n_measurements(&self) -> usize {
                1
            }
            fn n_references(&self) -> usize {
                1
            }
            fn n_controls(&self) -> usize {
                1
            }
            fn step(&mut self, y: &[R], r: &[R], u: &mut [R]) {
                debug_assert!(y.len() == 1 && r.len() == 1 && u.len() == 1);
                if let (Some(&y), Some(&r), Some(u)) = (y.first(), r.first(), u.first_mut()) {
                    *u = self.update(r, y);
                }
            }
            fn reset(&mut self) {
                self.reset_state();
            }
        }
    };
}

/// `x` clamped to [lo, hi] (`lo <= hi` is checked where the limits are set).
#[inline]
fn clamp<R: Real>(x: R, lo: R, hi: R) -> R {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// The incremental PID u(k) = u(k−1) + q0 e(k) + q1 e(k−1) + q2 e(k−2), e = r − y (the
/// bench thesis's eq. 2.47; the host's `PidGains::q` computes q0, q1, q2 from Kc, Ti, Td and
/// Ts). With limits, u(k) is clamped to [u_min, u_max] and the clamped value is the one
/// remembered as u(k−1): the velocity form's own anti-windup, as the integral state is the
/// output itself. Changing the q's ([`IncrementalPid::set_q`]) is bumpless for the same
/// reason: u(k−1) and the past errors are kept.
#[derive(Clone, Debug, PartialEq)]
pub struct IncrementalPid<R: Real> {
    q: [R; 3],
    lo: Option<R>,
    hi: Option<R>,
    e1: R,
    e2: R,
    u1: R,
}

impl<R: Real> IncrementalPid<R> {
    /// A controller with coefficients `q` = [q0, q1, q2], zero memory and no limits.
    pub fn new(q: [R; 3]) -> Self {
        IncrementalPid {
            q,
            lo: None,
            hi: None,
            e1: R::ZERO,
            e2: R::ZERO,
            u1: R::ZERO,
        }
    }

    /// Loads q0, q1, q2 given as f64 (as the host's design produces them); `None` unless
    /// the slice holds three numbers.
    pub fn from_f64(q: &[f64]) -> Option<Self> {
        match q {
            [a, b, c] => Some(Self::new([
                R::from_f64(*a),
                R::from_f64(*b),
                R::from_f64(*c),
            ])),
            _ => None,
        }
    }

    /// The same controller with output limits; `None` unless `lo <= hi`.
    pub fn with_limits(mut self, lo: R, hi: R) -> Option<Self> {
        if lo <= hi {
            self.lo = Some(lo);
            self.hi = Some(hi);
            self.u1 = self.limit(self.u1);
            Some(self)
        } else {
            None
        }
    }

    /// The coefficients.
    pub fn q(&self) -> [R; 3] {
        self.q
    }

    /// New coefficients from the next sample on, keeping u(k−1) and the past errors
    /// (no bump in u).
    pub fn set_q(&mut self, q: [R; 3]) {
        self.q = q;
    }

    /// Starts from control `u0` (clamped to the limits) with zero past errors: a bumpless
    /// switch from manual control at u0.
    pub fn reset_to(&mut self, u0: R) {
        self.e1 = R::ZERO;
        self.e2 = R::ZERO;
        self.u1 = self.limit(u0);
    }

    fn limit(&self, u: R) -> R {
        match (self.lo, self.hi) {
            (Some(lo), Some(hi)) => clamp(u, lo, hi),
            _ => u,
        }
    }

    fn reset_state(&mut self) {
        self.reset_to(R::ZERO);
    }

    /// One sample with reference `r` and measurement `y`: returns u(k).
    #[inline]
    pub fn update(&mut self, r: R, y: R) -> R {
        let e = r - y;
        let u = self.u1 + self.q[0] * e + self.q[1] * self.e1 + self.q[2] * self.e2;
        let u = self.limit(u).flush_subnormal();
        self.e2 = self.e1;
        self.e1 = e;
        self.u1 = u;
        u
    }
}

siso_controller!(IncrementalPid);

/// The USV thesis's incremental PI, u(k) = u(k−1) + K1 (y(k) − y(k−1)) + K2 (y(k−1) − r),
/// with K1 = −Kp and K2 = −Kp h/Ti (proportional action on the measurement, so a
/// reference step does not kick u; integral action on y(k−1) − r). At the first sample
/// after a reset y(k−1) is taken as y(k). Limits clamp u, and the clamped u is the one
/// remembered, as in [`IncrementalPid`].
#[derive(Clone, Debug, PartialEq)]
pub struct IncrementalPi<R: Real> {
    k1: R,
    k2: R,
    lo: Option<R>,
    hi: Option<R>,
    y1: Option<R>,
    u1: R,
}

impl<R: Real> IncrementalPi<R> {
    /// A PI with the gains K1, K2 of the law above.
    pub fn new(k1: R, k2: R) -> Self {
        IncrementalPi {
            k1,
            k2,
            lo: None,
            hi: None,
            y1: None,
            u1: R::ZERO,
        }
    }

    /// The PI of proportional gain `kp` and integral time `ti` at sample time `h`:
    /// K1 = −Kp, K2 = −Kp h/Ti. `None` unless h > 0 and Ti > 0.
    pub fn from_kp_ti(kp: R, ti: R, h: R) -> Option<Self> {
        if h > R::ZERO && ti > R::ZERO {
            Some(Self::new(-kp, -(kp * h / ti)))
        } else {
            None
        }
    }

    /// The same controller with output limits; `None` unless `lo <= hi`.
    pub fn with_limits(mut self, lo: R, hi: R) -> Option<Self> {
        if lo <= hi {
            self.lo = Some(lo);
            self.hi = Some(hi);
            self.u1 = clamp(self.u1, lo, hi);
            Some(self)
        } else {
            None
        }
    }

    /// The gains (K1, K2).
    pub fn gains(&self) -> (R, R) {
        (self.k1, self.k2)
    }

    fn reset_state(&mut self) {
        self.y1 = None;
        self.u1 = match (self.lo, self.hi) {
            (Some(lo), Some(hi)) => clamp(R::ZERO, lo, hi),
            _ => R::ZERO,
        };
    }

    /// One sample with reference `r` and measurement `y`: returns u(k).
    #[inline]
    pub fn update(&mut self, r: R, y: R) -> R {
        let y1 = self.y1.unwrap_or(y);
        let mut u = self.u1 + self.k1 * (y - y1) + self.k2 * (y1 - r);
        if let (Some(lo), Some(hi)) = (self.lo, self.hi) {
            u = clamp(u, lo, hi);
        }
        let u = u.flush_subnormal();
        self.y1 = Some(y);
        self.u1 = u;
        u
    }
}

siso_controller!(IncrementalPi);
