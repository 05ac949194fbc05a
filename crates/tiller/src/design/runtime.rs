//! [`Runtime`]: any design's tiller-core controller (run-time sizes, in f64 or, as a
//! device with single precision runs it, f32) as one type, so a caller holding "the
//! designed controller" can clone it (Monte Carlo) and run it with static dispatch (the
//! simulator inlines its step) without knowing the kind.

use tiller_core::{Controller, Real};

/// The runtime of a designed controller, whichever the design.
///
/// ```
/// use tiller::design::{dlqr, Runtime};
/// use tiller::linalg::diag;
/// use tiller_core::Controller;
/// let one = diag(&[1.0]);
/// let lq = dlqr(diag(&[1.1]).as_ref(), one.as_ref(), one.as_ref(), one.as_ref()).unwrap();
/// let mut k = Runtime::from(lq.runtime());
/// let mut u = [0.0];
/// k.step(&[1.0], &[], &mut u);
/// assert!((u[0] + lq.k[(0, 0)]).abs() < 1e-15); // u = −K x
/// ```
#[derive(Clone, Debug)]
pub enum Runtime<R: Real = f64> {
    /// u = −K x (DLQR, LQR).
    StateFeedback(tiller_core::StateFeedbackBuf<R, Vec<R>>),
    /// The velocity-form LQG with its Kalman predictor.
    Lqg(tiller_core::Lqg<R, Vec<R>>),
    /// DLQT-I tracking with integral action.
    Dlqti(tiller_core::Dlqti<R, Vec<R>>),
    /// MATLAB's LQI.
    Lqi(tiller_core::Lqi<R, Vec<R>>),
    /// The incremental PID of a PID tuning (the bench thesis's eq. 2.47).
    Pid(tiller_core::IncrementalPid<R>),
}

macro_rules! each {
    ($self:expr, $c:ident => $e:expr) => {
        match $self {
            Runtime::StateFeedback($c) => $e,
            Runtime::Lqg($c) => $e,
            Runtime::Dlqti($c) => $e,
            Runtime::Lqi($c) => $e,
            Runtime::Pid($c) => $e,
        }
    };
}

impl<R: Real> Runtime<R> {
    /// The kind, as `[design] kind` names it for a discrete design.
    pub fn kind(&self) -> &'static str {
        match self {
            Runtime::StateFeedback(_) => "state feedback",
            Runtime::Lqg(_) => "lqg",
            Runtime::Dlqti(_) => "dlqt-i",
            Runtime::Lqi(_) => "lqi",
            Runtime::Pid(_) => "pid",
        }
    }
}

impl<R: Real> Controller<R> for Runtime<R> {
    #[inline]
    fn n_measurements(&self) -> usize {
        each!(self, c => c.n_measurements())
    }
    #[inline]
    fn n_references(&self) -> usize {
        each!(self, c => c.n_references())
    }
    #[inline]
    fn n_controls(&self) -> usize {
        each!(self, c => c.n_controls())
    }
    #[inline(always)]
    fn step(&mut self, y: &[R], r: &[R], u: &mut [R]) {
        each!(self, c => c.step(y, r, u))
    }
    fn reset(&mut self) {
        each!(self, c => c.reset())
    }
    #[inline]
    fn state_estimate(&self) -> &[R] {
        each!(self, c => c.state_estimate())
    }
    #[inline]
    fn control_ahead(&self, r: &[R], u: &mut [R]) -> bool {
        each!(self, c => c.control_ahead(r, u))
    }
    #[inline]
    fn output_estimate(&self, yhat: &mut [R]) -> bool {
        each!(self, c => c.output_estimate(yhat))
    }
}

impl<R: Real> From<tiller_core::StateFeedbackBuf<R, Vec<R>>> for Runtime<R> {
    fn from(c: tiller_core::StateFeedbackBuf<R, Vec<R>>) -> Runtime<R> {
        Runtime::StateFeedback(c)
    }
}
impl<R: Real> From<tiller_core::Lqg<R, Vec<R>>> for Runtime<R> {
    fn from(c: tiller_core::Lqg<R, Vec<R>>) -> Runtime<R> {
        Runtime::Lqg(c)
    }
}
impl<R: Real> From<tiller_core::Dlqti<R, Vec<R>>> for Runtime<R> {
    fn from(c: tiller_core::Dlqti<R, Vec<R>>) -> Runtime<R> {
        Runtime::Dlqti(c)
    }
}
impl<R: Real> From<tiller_core::IncrementalPid<R>> for Runtime<R> {
    fn from(c: tiller_core::IncrementalPid<R>) -> Runtime<R> {
        Runtime::Pid(c)
    }
}
impl<R: Real> From<tiller_core::Lqi<R, Vec<R>>> for Runtime<R> {
    fn from(c: tiller_core::Lqi<R, Vec<R>>) -> Runtime<R> {
        Runtime::Lqi(c)
    }
}
