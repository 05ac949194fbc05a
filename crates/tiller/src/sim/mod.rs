//! Simulation: a plant and a tiller-core controller sampled together, every sample handed
//! to a [`Sink`].
//!
//! One entry for closed loops, [`simulate`] (any [`Plant`]: discrete LTI, continuous LTI
//! sampled exactly, nonlinear ODE), and one for Monte Carlo, [`monte_carlo`] (the same
//! arguments and a seed list); [`lsim`] and the step, impulse and initial responses for
//! open loops of LTI models.
//!
//! Where things live: the run's description in `scenario` ([`Scenario`], [`Limits`],
//! [`Feedback`]), its noise in `noise`, the plant abstraction and its sample-loop
//! kernels in `plant`, the loops in `closed_loop` and `open_loop`, the parallel runs in
//! `monte_carlo`, the integrators in [`ode`]. The signals a run reads and writes
//! ([`Profile`], [`Trace`], [`Sink`]) are in [`crate::signal`], below both this module
//! and [`crate::metrics`], and re-exported here.
//!
//! Time convention: sample k is at t = k·Ts, k = 0 … N − 1. The loops allocate nothing
//! per sample.

mod closed_loop;
mod monte_carlo;
mod noise;
pub mod ode;
mod open_loop;
mod plant;
mod precision;
mod scenario;

pub use crate::signal::{Profile, Sink, Trace};
pub use closed_loop::{PassThrough, closed_loop, simulate, simulate_fixed, simulate_general};
pub use monte_carlo::{MonteCarlo, monte_carlo, seeds};
pub use noise::{Noise, check_covariance};
pub use open_loop::{impulse_response, initial_response, lsim, lsim_with, step_response};
pub use plant::Plant;
pub use precision::InF32;
pub use scenario::{Feedback, Limits, Scenario};

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Outcome {
    /// Samples handed to the sink.
    pub steps: usize,
    /// The first sample whose state, output or control was NaN/Inf: the run stopped there
    /// and the sink holds the samples before it.
    pub diverged_at: Option<usize>,
}
