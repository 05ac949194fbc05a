//! Typed errors, one enum per layer. Every variant says what went wrong and where.

use thiserror::Error;

/// Errors from building or combining models (`lti`, `discretize`, `analysis`).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// A matrix has the wrong shape.
    #[error("{name} must be {expected}, got {rows}x{cols}")]
    Shape {
        /// Matrix name (`A`, `B`, ...).
        name: &'static str,
        /// Human-readable expected shape, e.g. `4x2 (n x m)`.
        expected: String,
        /// Actual rows.
        rows: usize,
        /// Actual columns.
        cols: usize,
    },
    /// A matrix or polynomial holds NaN or an infinity.
    #[error("{name}[{row}][{col}] is not finite ({value})")]
    NotFinite {
        /// Matrix name.
        name: &'static str,
        /// Row index (0-based).
        row: usize,
        /// Column index (0-based).
        col: usize,
        /// The offending value.
        value: f64,
    },
    /// A sample time that is zero, negative or not finite.
    #[error("sample time must be positive and finite, got {0}")]
    BadSampleTime(f64),
    /// Two models that live in different time domains were combined.
    #[error("cannot combine {left} and {right} models")]
    DomainMismatch {
        /// Domain of the first operand.
        left: String,
        /// Domain of the second operand.
        right: String,
    },
    /// A polynomial or transfer function is degenerate.
    #[error("{0}")]
    BadPolynomial(String),
    /// Names given for states, inputs or outputs do not match the dimensions.
    #[error("{what} has {got} names but the model has {expected}")]
    Names {
        /// `state_names`, `input_names` or `output_names`.
        what: &'static str,
        /// Number of names given.
        got: usize,
        /// Dimension they must match.
        expected: usize,
    },
    /// An operation is only defined for another kind of model.
    #[error("{0}")]
    Unsupported(String),
    /// The operation is undefined at this point (a pole sits there).
    #[error("{0}")]
    Singular(String),
    /// A numerical routine failed (no convergence, singular pencil, ...).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// A parameter of a method or a physical plant is out of range.
    #[error("{0}")]
    BadParameter(String),
}

/// Result alias for model operations.
pub type Result<T, E = ModelError> = core::result::Result<T, E>;
