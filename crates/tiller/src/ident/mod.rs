//! System identification: from a logged experiment to a discrete model.
//!
//! - [`signal`]: excitation — PRBS from maximum-length shift registers, random binary
//!   signals, multisines;
//! - [`IdData`]: input–output data from a CSV log ([`IdData::from_table`]), trend removal,
//!   estimation/validation split, decimation;
//! - [`arx`]: ARX(na, nb, nk) by least squares through QR (MATLAB's `arx`), SISO and
//!   MIMO, with the parameter covariance; [`rls`]: recursive least squares with forgetting
//!   and the best iterate on validation data ([`rls_best_validation`]); [`oe_refine`]:
//!   output-error refinement by Levenberg–Marquardt;
//! - [`compare`] (fit %, MSE) and [`residual_test`] (MATLAB's `resid`);
//! - [`fopdt_from_step`]: first-order-plus-dead-time fits from step data.
//!
//! Conventions and their sources: docs/ident.md.
//!
//! ```
//! use tiller::ident::{arx, compare, signal::prbs, ArxOrders, IdData};
//! // The bench thesis's G(z) = 0.001699/(z − 0.99733) driven by a PRBS.
//! let u = prbs(10, 20, (-1.0, 1.0), 20_000)?;
//! let mut y = vec![0.0; u.len()];
//! for k in 1..u.len() { y[k] = 0.99733 * y[k - 1] + 0.001699 * u[k - 1]; }
//! let data = IdData::new(0.01, vec![u], vec![y])?;
//! let m = arx(&data, ArxOrders::new(1, 1, 1))?;
//! assert!((m.theta(0)[0] + 0.99733).abs() < 1e-9);
//! assert!(compare(&m, &data)?.fit_percent[0] > 99.99);
//! # Ok::<(), tiller::IdentError>(())
//! ```

mod arx;
mod data;
mod lsq;
mod oe;
mod rls;
pub mod signal;
mod step_fit;
mod validate;

pub use arx::{Arx, ArxOrders, arx};
pub use data::{Column, Detrend, IdData, Trend};
pub use oe::{OeFit, OeOptions, oe_refine};
pub use rls::{MAX_CANDIDATES, Rls, RlsOptions, RlsSelection, rls, rls_best_validation};
pub use step_fit::{StepFit, fopdt_from_step};
pub use validate::{
    Comparison, RESID_LAGS, ResidualTest, chi2_99, compare, fit_percent, mse, residual_test,
    validate,
};
