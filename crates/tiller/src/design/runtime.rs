//! [`Runtime`]: any design's tiller-core controller (run-time sizes, f64) as one type, so
//! a caller holding "the designed controller" can clone it (Monte Carlo) and run it with
//! static dispatch (the simulator inlines its step) without knowing the kind.

use tiller_core::Controller;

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
pub enum Runtime {
    /// u = −K x (DLQR, LQR).
    StateFeedback(tiller_core::StateFeedbackBuf<f64, Vec<f64>>),
    /// The velocity-form LQG with its Kalman predictor.
    Lqg(tiller_core::Lqg<f64, Vec<f64>>),
    /// DLQT-I tracking with integral action.
    Dlqti(tiller_core::Dlqti<f64, Vec<f64>>),
    /// MATLAB's LQI.
    Lqi(tiller_core::Lqi<f64, Vec<f64>>),
}

macro_rules! each {
    ($self:expr, $c:ident => $e:expr) => {
        match $self {
            Runtime::StateFeedback($c) => $e,
            Runtime::Lqg($c) => $e,
            Runtime::Dlqti($c) => $e,
            Runtime::Lqi($c) => $e,
        }
    };
}

impl Runtime {
    /// The kind, as `[design] kind` names it for a discrete design.
    pub fn kind(&self) -> &'static str {
        match self {
            Runtime::StateFeedback(_) => "state feedback",
            Runtime::Lqg(_) => "lqg",
            Runtime::Dlqti(_) => "dlqt-i",
            Runtime::Lqi(_) => "lqi",
        }
    }
}

impl Controller<f64> for Runtime {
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
    fn step(&mut self, y: &[f64], r: &[f64], u: &mut [f64]) {
        each!(self, c => c.step(y, r, u))
    }
    fn reset(&mut self) {
        each!(self, c => c.reset())
    }
    #[inline]
    fn state_estimate(&self) -> &[f64] {
        each!(self, c => c.state_estimate())
    }
    #[inline]
    fn control_ahead(&self, r: &[f64], u: &mut [f64]) -> bool {
        each!(self, c => c.control_ahead(r, u))
    }
    #[inline]
    fn output_estimate(&self, yhat: &mut [f64]) -> bool {
        each!(self, c => c.output_estimate(yhat))
    }
}

impl From<tiller_core::StateFeedbackBuf<f64, Vec<f64>>> for Runtime {
    fn from(c: tiller_core::StateFeedbackBuf<f64, Vec<f64>>) -> Runtime {
        Runtime::StateFeedback(c)
    }
}
impl From<tiller_core::Lqg<f64, Vec<f64>>> for Runtime {
    fn from(c: tiller_core::Lqg<f64, Vec<f64>>) -> Runtime {
        Runtime::Lqg(c)
    }
}
impl From<tiller_core::Dlqti<f64, Vec<f64>>> for Runtime {
    fn from(c: tiller_core::Dlqti<f64, Vec<f64>>) -> Runtime {
        Runtime::Dlqti(c)
    }
}
impl From<tiller_core::Lqi<f64, Vec<f64>>> for Runtime {
    fn from(c: tiller_core::Lqi<f64, Vec<f64>>) -> Runtime {
        Runtime::Lqi(c)
    }
}
