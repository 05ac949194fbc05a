//! Errors of models and their operations (`lti`, `discretize`, `analysis`).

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
    /// A sample time that is zero, negative, subnormal or not finite.
    #[error("sample time must be positive, finite and not subnormal, got {}", crate::lti::Short(*.0))]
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
    /// A square model whose transfer matrix is singular for every s: its zeros are not
    /// isolated points (python-control reports none; MATLAB's `tzero` an empty list).
    #[error(
        "the transfer matrix has normal rank {rank} < min(p, m) = {size}: it is singular for every {var}, so the zeros are not isolated"
    )]
    RankDeficient {
        /// The normal rank (rank of G at a generic point).
        rank: usize,
        /// min(p, m).
        size: usize,
        /// `s` or `z`.
        var: &'static str,
    },
    /// An operation defined for square models (m = p) on a non-square one.
    #[error(
        "{what} are computed for square systems; this one has {inputs} inputs and {outputs} outputs"
    )]
    NotSquare {
        /// What was asked for.
        what: &'static str,
        /// Inputs m.
        inputs: usize,
        /// Outputs p.
        outputs: usize,
    },
    /// An operation defined for SISO models on a MIMO one.
    #[error("{what} is for SISO models; this one is {outputs}x{inputs}")]
    NotSiso {
        /// What was asked for.
        what: &'static str,
        /// Inputs m.
        inputs: usize,
        /// Outputs p.
        outputs: usize,
    },
    /// A model without inputs or without outputs where both are needed.
    #[error("the model has no inputs or no outputs")]
    NoChannels,
    /// An improper transfer function (numerator degree above the denominator's), which
    /// has no state-space realisation.
    #[error("{}an improper transfer function (numerator degree {num} > denominator degree {den}) has no state-space realisation", entry.map_or(String::new(), |(i, j)| format!("entry ({i}, {j}): ")))]
    Improper {
        /// The entry (output, input) of a transfer matrix, if it is one.
        entry: Option<(usize, usize)>,
        /// Numerator degree.
        num: usize,
        /// Denominator degree.
        den: usize,
    },
    /// A transfer matrix without entries.
    #[error("empty transfer matrix")]
    EmptyTfMatrix,
    /// An operation for one time domain applied to a model of the other.
    #[error("{what} needs a {needs}-time model, got a {got} one")]
    WrongDomain {
        /// The operation.
        what: &'static str,
        /// "continuous" or "discrete".
        needs: &'static str,
        /// The model's domain.
        got: String,
    },
    /// A method the operation does not implement.
    #[error("{what} supports {supported}, not {method}")]
    MethodNotSupported {
        /// The operation.
        what: &'static str,
        /// The method asked for.
        method: &'static str,
        /// The methods it supports.
        supported: &'static str,
    },
    /// The operation is undefined at this point (a pole sits there).
    #[error("{0}")]
    Singular(String),
    /// A numerical routine failed (no convergence, singular pencil, ...).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// A parameter of a method or a physical plant is out of range.
    #[error("{0}")]
    BadParameter(String),
    /// A delay that is negative, not finite, or (discrete) not a whole number of samples.
    #[error("{what}[{index}] = {value}: {why}")]
    BadDelay {
        /// `input_delay` or `output_delay`.
        what: &'static str,
        /// The channel.
        index: usize,
        /// The value given.
        value: f64,
        /// What a delay must be.
        why: &'static str,
    },
    /// A delay list whose length is not the number of channels.
    #[error("{what} has {got} entries, the model has {want} {channels}")]
    DelayCount {
        /// `input_delay` or `output_delay`.
        what: &'static str,
        /// Entries given.
        got: usize,
        /// Inputs or outputs of the model.
        want: usize,
        /// "inputs" or "outputs".
        channels: &'static str,
    },
    /// An operation whose result cannot carry the model's delays as input or output
    /// delays (a delay inside a feedback loop, between two models in series, ...).
    #[error("{what}: {why}")]
    DelayNotRepresentable {
        /// The operation.
        what: &'static str,
        /// Where the delay is, and what to do.
        why: String,
    },
}

impl ModelError {
    /// True for errors caused by the input (shapes, values, unsupported requests); false
    /// for a numerical failure or an operation undefined at a pole.
    pub fn is_input_error(&self) -> bool {
        !matches!(self, ModelError::Singular(_) | ModelError::Numerical(_))
    }
}

/// Result alias for model operations.
pub type Result<T, E = ModelError> = core::result::Result<T, E>;
