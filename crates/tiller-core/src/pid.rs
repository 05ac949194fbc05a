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

    /// The coefficients, borrowed (what firmware export reads).
    pub fn coefficients(&self) -> &[R; 3] {
        &self.q
    }

    /// The output limits (u_min, u_max), if set.
    pub fn limits(&self) -> Option<(R, R)> {
        self.lo.zip(self.hi)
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

/// How a [`Pid`] with output limits keeps its integral from winding up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AntiWindup<R: Real> {
    /// None: the integral keeps integrating while u is saturated.
    None,
    /// Conditional integration: the integral is frozen at a sample where u is saturated
    /// and the integral's increment would push further into the limit.
    Clamping,
    /// Back-calculation with tracking time Tt > 0 (s): the integral also integrates
    /// (u − v)/Tt, the difference between the limited and the unlimited output.
    BackCalculation {
        /// Tracking time Tt, s (Åström–Hägglund suggest √(Ti Td), or Ti/2 for a PI).
        tt: R,
    },
}

/// The parameters of a positional [`Pid`]: the ISA form with set-point weights and a
/// filtered derivative,
/// U = Kc [ (b R − Y) + (R − Y)/(Ti s) + Td s (c R − Y)/(1 + s Td/N) ].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidParams<R: Real> {
    /// Proportional gain Kc.
    pub kc: R,
    /// Integral time Ti, s; `None` without integral action.
    pub ti: Option<R>,
    /// Derivative time Td, s (0 without derivative action).
    pub td: R,
    /// Derivative filter N: the filter's time constant is Td/N (typically 5–20); `None`
    /// for an unfiltered derivative.
    pub n: Option<R>,
    /// Set-point weight of the proportional term (1: error feedback; 0: proportional
    /// action on the measurement only, no kick on a set-point step).
    pub b: R,
    /// Set-point weight of the derivative term (0, the usual choice: derivative on the
    /// measurement).
    pub c: R,
    /// Sample time h, s.
    pub h: R,
}

impl<R: Real> PidParams<R> {
    /// An unfiltered PID on the error (b = c = 1) at sample time `h`.
    pub fn ideal(kc: R, ti: Option<R>, td: R, h: R) -> Self {
        PidParams {
            kc,
            ti,
            td,
            n: None,
            b: R::ONE,
            c: R::ONE,
            h,
        }
    }
}

/// The positional PID of Åström and Hägglund's computer implementation ("Advanced PID
/// Control", 2006, §13): with e = r − y,
/// - P(k) = Kc (b r(k) − y(k));
/// - D(k) = ad D(k−1) + bd (ed(k) − ed(k−1)), ed = c r − y, ad = Td/(Td + N h),
///   bd = Kc N ad (backward difference of the filtered derivative; ad = 0, bd = Kc Td/h
///   without a filter);
/// - v(k) = P(k) + I(k) + D(k), u(k) = v(k) clamped to the limits;
/// - I(k+1) = I(k) + Kc h/Ti · e(k) (forward difference), plus (h/Tt)(u(k) − v(k)) with
///   back-calculation, or not at all at a saturated sample that would wind further with
///   clamping ([`AntiWindup`]).
///
/// The first sample after a reset takes ed(k−1) = ed(k) (no derivative kick).
/// [`Pid::set_params`] is bumpless: I absorbs the change of the proportional term at the
/// last (r, y). [`Pid::reset_to`] starts the next sample at u = u0 (a manual-to-automatic
/// switch without a bump).
#[derive(Clone, Debug, PartialEq)]
pub struct Pid<R: Real> {
    p: PidParams<R>,
    bi: R,
    ad: R,
    bd: R,
    lo: Option<R>,
    hi: Option<R>,
    aw: AntiWindup<R>,
    ar: R,
    i: R,
    d: R,
    ed1: Option<R>,
    last: Option<(R, R)>,
    start_at: Option<R>,
}

impl<R: Real> Pid<R> {
    /// A PID with zero memory and no limits; `None` unless h > 0, Ti > 0 (when given),
    /// Td ≥ 0 and N > 0 (when given).
    pub fn new(p: PidParams<R>) -> Option<Self> {
        let (bi, ad, bd) = Self::coefficients(&p)?;
        Some(Pid {
            p,
            bi,
            ad,
            bd,
            lo: None,
            hi: None,
            aw: AntiWindup::None,
            ar: R::ZERO,
            i: R::ZERO,
            d: R::ZERO,
            ed1: None,
            last: None,
            start_at: None,
        })
    }

    fn coefficients(p: &PidParams<R>) -> Option<(R, R, R)> {
        let ok_ti = p.ti.is_none_or(|ti| ti > R::ZERO);
        let ok_n = p.n.is_none_or(|n| n > R::ZERO);
        if !(p.h > R::ZERO && ok_ti && ok_n && p.td >= R::ZERO) {
            return None;
        }
        let bi = p.ti.map_or(R::ZERO, |ti| p.kc * p.h / ti);
        // With Td = 0 both forms give a_d = b_d = 0 (n h > 0 was checked).
        let (ad, bd) = match p.n {
            Some(n) => {
                let ad = p.td / (p.td + n * p.h);
                (ad, p.kc * n * ad)
            }
            None => (R::ZERO, p.kc * p.td / p.h),
        };
        Some((bi, ad, bd))
    }

    /// The same controller with output limits [lo, hi] and an anti-windup scheme; `None`
    /// unless lo ≤ hi and (back-calculation) Tt > 0.
    pub fn with_limits(mut self, lo: R, hi: R, aw: AntiWindup<R>) -> Option<Self> {
        if lo > hi {
            return None;
        }
        self.ar = match aw {
            AntiWindup::BackCalculation { tt } if tt > R::ZERO => self.p.h / tt,
            AntiWindup::BackCalculation { .. } => return None,
            _ => R::ZERO,
        };
        self.lo = Some(lo);
        self.hi = Some(hi);
        self.aw = aw;
        Some(self)
    }

    /// The parameters.
    pub fn params(&self) -> PidParams<R> {
        self.p
    }

    /// The integral state I(k) (the part of u the integral carries).
    pub fn integral(&self) -> R {
        self.i
    }

    /// New parameters from the next sample on, bumpless: I changes by the change of the
    /// proportional term at the last (r, y), so u does not jump. `false` (and nothing
    /// changed) when the parameters are invalid, as for [`Pid::new`]. A new h rescales the
    /// tracking gain of back-calculation.
    pub fn set_params(&mut self, p: PidParams<R>) -> bool {
        let Some((bi, ad, bd)) = Self::coefficients(&p) else {
            return false;
        };
        if let Some((r, y)) = self.last {
            let old = self.p.kc * (self.p.b * r - y);
            let new = p.kc * (p.b * r - y);
            self.i = self.i + old - new;
        }
        if let AntiWindup::BackCalculation { tt } = self.aw {
            self.ar = p.h / tt;
        }
        self.p = p;
        (self.bi, self.ad, self.bd) = (bi, ad, bd);
        true
    }

    /// Starts the next sample at u = u0 (clamped to the limits): I is set so that
    /// P + I = u0 there, with the derivative state zero.
    pub fn reset_to(&mut self, u0: R) {
        self.d = R::ZERO;
        self.ed1 = None;
        self.start_at = Some(self.limit(u0));
    }

    fn limit(&self, u: R) -> R {
        match (self.lo, self.hi) {
            (Some(lo), Some(hi)) => clamp(u, lo, hi),
            _ => u,
        }
    }

    fn reset_state(&mut self) {
        self.i = R::ZERO;
        self.d = R::ZERO;
        self.ed1 = None;
        self.last = None;
        self.start_at = None;
    }

    /// One sample with reference `r` and measurement `y`: returns u(k).
    #[inline]
    pub fn update(&mut self, r: R, y: R) -> R {
        let p = &self.p;
        let prop = p.kc * (p.b * r - y);
        let ed = p.c * r - y;
        let ed1 = self.ed1.unwrap_or(ed);
        self.d = (self.ad * self.d + self.bd * (ed - ed1)).flush_subnormal();
        if let Some(u0) = self.start_at.take() {
            // reset_to cleared D and ed(k−1): D(k) is 0 here, so P + I = u0.
            self.i = u0 - prop;
        }
        let v = prop + self.i + self.d;
        let u = self.limit(v);
        let inc = self.bi * (r - y);
        // Clamping freezes the integral when the limit cut v (v ≠ u) and the increment
        // has the sign of the cut: it would wind further into the limit.
        let wind = match self.aw {
            AntiWindup::Clamping => (v - u) * inc > R::ZERO,
            _ => false,
        };
        if !wind {
            self.i += inc;
        }
        self.i = (self.i + self.ar * (u - v)).flush_subnormal();
        self.ed1 = Some(ed);
        self.last = Some((r, y));
        u.flush_subnormal()
    }
}

siso_controller!(Pid);
