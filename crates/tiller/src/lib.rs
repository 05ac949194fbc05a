//! # tiller
//!
//! The std library of the tiller digital-control toolkit, in the order data flows:
//!
//! - [`lti`]: models — [`lti::StateSpace`] (validated at construction, domain and names
//!   carried), [`lti::Tf`], [`lti::TfMatrix`], conversions and interconnections;
//! - [`discretize`]: `c2d` (ZOH, FOH, Tustin, Euler, backward, matched), `d2c`, Padé;
//! - [`analysis`]: controllability, observability, PBH tests, damping; frequency
//!   response (Bode, singular values, Nyquist), margins and sensitivity peaks;
//! - [`riccati`]: DARE and CARE (robust doubling or Hamiltonian Schur with Newton
//!   refinement, Laub's ordered Schur), with verification;
//! - [`design`]: LQR/DLQR, Kalman filters, the velocity-form LQG, DLQT-I, LQI — each
//!   handing its gains to a tiller-core runtime ([`design::Runtime`]);
//! - [`plants`]: the case studies' physical plants (CyberShip I linear and nonlinear, the
//!   helicopter, FOPDT);
//! - [`signal`]: references and disturbances ([`signal::Profile`]), recorded runs
//!   ([`signal::Trace`]) and sample sinks ([`signal::Sink`], [`signal::CsvWriter`]);
//! - [`sim`]: one closed-loop entry [`sim::simulate`] for any [`sim::Plant`], Monte
//!   Carlo, open loops (`lsim`, step, impulse), ODE integrators;
//! - [`ident`]: system identification — PRBS, ARX by least squares, recursive least
//!   squares, output-error refinement, validation, FOPDT step fits;
//! - [`metrics`]: step metrics (MATLAB's `stepinfo`), regulation settling, indices;
//! - [`linalg`]: what faer lacks (expm, logm, sqrtm, Lyapunov/Sylvester, ordered Schur);
//! - [`export`]: C99 and Rust source of a designed controller, for firmware;
//! - [`rng`]: the seeded generator behind every noisy run; [`bench`]: the standard
//!   workloads of `tiller bench`.
//!
//! Errors are one typed enum per layer: [`ModelError`], [`RiccatiError`], [`DesignError`],
//! [`SimError`], [`IdentError`] (and [`CsvError`] for CSV tables).
//!
//! ```
//! use tiller::lti::{Domain, StateSpace};
//! use tiller::linalg::from_rows;
//! // A first-order lag 1/(s + 1), discretised by ZOH at 0.1 s.
//! let g = StateSpace::new(
//!     from_rows(&[vec![-1.0]]).unwrap(),
//!     from_rows(&[vec![1.0]]).unwrap(),
//!     from_rows(&[vec![1.0]]).unwrap(),
//!     from_rows(&[vec![0.0]]).unwrap(),
//!     Domain::Continuous,
//! ).unwrap();
//! let gd = tiller::discretize::c2d(&g, 0.1, tiller::discretize::Method::Zoh).unwrap();
//! assert!((gd.a()[(0, 0)] - (-0.1f64).exp()).abs() < 1e-15);
//! ```
#![warn(missing_docs)]

pub mod analysis;
pub mod bench;
pub mod design;
pub mod discretize;
pub mod error;
pub mod export;
pub mod ident;
pub mod linalg;
pub mod lti;
pub mod metrics;
pub mod plants;
pub mod riccati;
pub mod rng;
pub mod signal;
pub mod sim;

pub use error::{CsvError, DesignError, IdentError, ModelError, RiccatiError, SimError};
pub use faer::{Mat, MatRef, c64};

// The README's Rust example is compiled and run as a doctest, so it stays true.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
mod readme {}
