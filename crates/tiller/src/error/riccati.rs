//! Errors of the Riccati solvers.

use super::ModelError;
use thiserror::Error;

/// Errors from the Riccati solvers and the designs built on them.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RiccatiError {
    /// A matrix has the wrong shape.
    #[error("{name} must be {expected}, got {rows}x{cols}")]
    Shape {
        /// Matrix name.
        name: &'static str,
        /// Expected shape.
        expected: String,
        /// Actual rows.
        rows: usize,
        /// Actual columns.
        cols: usize,
    },
    /// A matrix holds NaN or an infinity.
    #[error("{name}[{row}][{col}] is not finite ({value})")]
    NotFinite {
        /// Matrix name.
        name: &'static str,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// Value.
        value: f64,
    },
    /// A weight that must be symmetric is not (only with `strict`).
    #[error(
        "{name} is not symmetric (largest asymmetry {defect:.3e}); symmetrise it or drop --strict"
    )]
    NotSymmetric {
        /// `Q` or `R`.
        name: &'static str,
        /// max |M − Mᵀ|.
        defect: f64,
    },
    /// R is not positive definite.
    #[error(
        "R is not positive definite: the solvers need R = R' > 0 (an indefinite R, as in H-infinity problems, is not supported)"
    )]
    RNotPositiveDefinite,
    /// (A, B) is not stabilisable.
    #[error(
        "(A, B) is not stabilisable: the mode {eigenvalue} is not controllable (PBH test), so no stabilising solution exists"
    )]
    NotStabilizable {
        /// The uncontrollable, not strictly stable eigenvalue of A (as text).
        eigenvalue: String,
    },
    /// (Q, A) is not detectable on the stability boundary.
    #[error(
        "(Q, A) is not detectable: the mode {eigenvalue} is not observable through Q (PBH test), so no stabilising solution exists"
    )]
    NotDetectable {
        /// The unobservable eigenvalue (as text).
        eigenvalue: String,
    },
    /// The Hamiltonian/symplectic spectrum touches the stability boundary.
    #[error("no stabilising solution: the {what} has eigenvalues on the {boundary}: {eigenvalue}")]
    Boundary {
        /// `symplectic pencil` or `Hamiltonian matrix`.
        what: &'static str,
        /// `unit circle` or `imaginary axis`.
        boundary: &'static str,
        /// Which eigenvalues, and how near, as text.
        eigenvalue: String,
    },
    /// The method cannot take this problem.
    #[error("{0}")]
    Unsupported(String),
    /// A matrix that must be inverted is singular.
    #[error("{0}")]
    Singular(String),
    /// An iteration did not converge.
    #[error("{0}")]
    NoConvergence(String),
    /// The computed solution fails verification.
    #[error("the computed X fails verification: {0}")]
    Verification(String),
    /// An error from a model operation.
    #[error(transparent)]
    Model(#[from] ModelError),
}

impl RiccatiError {
    /// True for errors caused by the shape or content of the input (as opposed to a
    /// problem that has no solution or a numerical failure).
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            RiccatiError::Shape { .. }
                | RiccatiError::NotFinite { .. }
                | RiccatiError::NotSymmetric { .. }
                | RiccatiError::RNotPositiveDefinite
                | RiccatiError::Unsupported(_)
        ) || matches!(self, RiccatiError::Model(m) if m.is_input_error())
    }
}
