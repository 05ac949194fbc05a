//! # tiller
//!
//! The std library of the tiller digital-control toolkit: LTI models ([`lti`]),
//! discretisation ([`discretize`]) and structural analysis ([`analysis`]), with the
//! linear algebra faer lacks in [`linalg`].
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
pub mod linalg;
pub mod lti;
pub mod metrics;
pub mod plants;
pub mod riccati;
pub mod rng;
pub mod signal;
pub mod sim;

pub use error::{ModelError, RiccatiError, SimError};
pub use faer::{Mat, MatRef, c64};

// The README's Rust example is compiled and run as a doctest, so it stays true.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
mod readme {}
