//! # tiller-core
//!
//! The part of tiller that runs on a microcontroller: `#![no_std]`, no allocation, no
//! dependencies. Controller runtimes are generic over [`Real`] (f32 or f64) and implement
//! one [`Controller`] step interface, so tiller's simulator runs the very code a device
//! runs.
//!
//! ```
//! use tiller_core::{Controller, StateFeedback};
//! // u = -K x with K = [[1, 2]].
//! let mut c = StateFeedback::<f32, 2, 1>::new([[1.0, 2.0]]);
//! let mut u = [0.0f32];
//! c.step(&[0.5, 0.25], &[], &mut u);
//! assert_eq!(u, [-1.0]);
//! ```
#![no_std]
#![warn(missing_docs)]

#[cfg(test)]
extern crate std;

mod dlqti;
mod filter;
pub mod frame;
mod layout;
mod lqg;
mod lqg_fixed;
mod lqi;
mod pid;
mod real;
mod state_feedback;

pub use dlqti::Dlqti;
pub use filter::ComplementaryFilter;
pub use layout::{Columns, dot, gemv, gemv_fixed, gemv_inline};
pub use lqg::{BadBlock, Lqg};
pub use lqg_fixed::LqgFixed;
pub use lqi::Lqi;
pub use pid::{AntiWindup, IncrementalPi, IncrementalPid, Pid, PidParams};
pub use real::Real;
pub use state_feedback::{StateFeedback, StateFeedbackBuf};

/// A discrete-time controller stepped once per sample.
pub trait Controller<R: Real> {
    /// Number of measurements `y` the controller reads.
    fn n_measurements(&self) -> usize;
    /// Number of references `r` it reads (0 for a regulator).
    fn n_references(&self) -> usize;
    /// Number of controls `u` it writes.
    fn n_controls(&self) -> usize;
    /// One sample: read `y(k)` and `r(k)`, write `u(k)`. The slices must have the
    /// lengths above; the runtimes check them with debug assertions only, since the
    /// caller fixes the sizes once.
    fn step(&mut self, y: &[R], r: &[R], u: &mut [R]);
    /// Back to the initial state (zero memory).
    fn reset(&mut self);
    /// The controller's state estimate for the coming sample (x̂(k|k−1) before
    /// [`Controller::step`] at sample k), or empty for a controller without an observer.
    fn state_estimate(&self) -> &[R] {
        &[]
    }
    /// For a strictly proper controller, whose u(k) does not depend on y(k): writes the
    /// u(k) the next [`Controller::step`] with reference `r` will return, without changing
    /// the state, and returns true. False (the default) when u(k) depends on y(k). A
    /// simulator needs it to close a loop around a plant with direct feedthrough,
    /// y(k) = C x(k) + D u(k).
    fn control_ahead(&self, _r: &[R], _u: &mut [R]) -> bool {
        false
    }
    /// Writes the output estimate ŷ(k|k−1) = C x̂(k|k−1) (p entries) and returns true, or
    /// returns false for a controller without an observer.
    fn output_estimate(&self, _yhat: &mut [R]) -> bool {
        false
    }
}
