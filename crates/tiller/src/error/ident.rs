//! Errors of CSV tables and of system identification.

use super::ModelError;
use thiserror::Error;

/// Errors from reading a numeric CSV table ([`crate::signal::CsvTable`]). Lines are
/// 1-based line numbers of the file (the header is the first line that is neither blank
/// nor a `#` comment); columns are named as in the header.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CsvError {
    /// No header row.
    #[error("the CSV is empty")]
    Empty,
    /// A header but no rows.
    #[error("the CSV has no samples")]
    NoSamples,
    /// Two header columns with the same name.
    #[error("line {line}: column `{name}` appears twice in the header")]
    DuplicateColumn {
        /// The header's line.
        line: usize,
        /// The repeated name.
        name: String,
    },
    /// A header column with no name.
    #[error("line {line}: header column {column} has no name")]
    EmptyName {
        /// The header's line.
        line: usize,
        /// The column (1-based).
        column: usize,
    },
    /// A row with another number of cells than the header.
    #[error("line {line}: {got} cells, the header has {want}")]
    Cells {
        /// The row's line.
        line: usize,
        /// Cells in the row.
        got: usize,
        /// Columns in the header.
        want: usize,
    },
    /// An empty cell.
    #[error("line {line}: column `{column}` is empty")]
    Missing {
        /// The row's line.
        line: usize,
        /// The column's name.
        column: String,
    },
    /// A cell that is not a number.
    #[error("line {line}: `{cell}` (column `{column}`) is not a number")]
    NotNumber {
        /// The row's line.
        line: usize,
        /// The column's name.
        column: String,
        /// The cell as written.
        cell: String,
    },
    /// A cell holding NaN or an infinity.
    #[error("line {line}: `{cell}` (column `{column}`) is not finite")]
    NotFinite {
        /// The row's line.
        line: usize,
        /// The column's name.
        column: String,
        /// The cell as written.
        cell: String,
    },
}

/// Errors from system identification ([`crate::ident`]): data that do not fit (columns,
/// lengths, sample times, with the column and line), orders the data cannot support,
/// inputs that do not excite the model, and options outside their range.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum IdentError {
    /// A malformed CSV log.
    #[error(transparent)]
    Csv(#[from] CsvError),
    /// A column asked for that the header does not have.
    #[error("no column `{name}` in the header (columns: {columns})")]
    NoColumn {
        /// What was asked for.
        name: String,
        /// The header's names, comma-separated.
        columns: String,
    },
    /// A column chosen twice (as two signals, or as a signal and the time).
    #[error("column `{name}` is chosen twice")]
    ColumnTwice {
        /// Its name.
        name: String,
    },
    /// No sample time given and no `t`/`time` column to read it from.
    #[error("no sample time: give one, or a `t` or `time` column")]
    NoSampleTime,
    /// A time column that is not uniformly spaced.
    #[error(
        "line {line}: the time step {dt} differs from the mean step {mean} by more than 1e-6 relative: resample the log, or give the sample time"
    )]
    NonUniformTime {
        /// The row's line.
        line: usize,
        /// The step ending at that row.
        dt: f64,
        /// The mean step.
        mean: f64,
    },
    /// Signals of different lengths.
    #[error("{what} has {got} samples, {want} expected")]
    Length {
        /// The signal.
        what: String,
        /// Its samples.
        got: usize,
        /// The samples of the others.
        want: usize,
    },
    /// A sample that is NaN or infinite.
    #[error("{what}, sample {sample}, is not finite ({value})")]
    NotFinite {
        /// The signal.
        what: String,
        /// The sample (0-based).
        sample: usize,
        /// Its value.
        value: f64,
    },
    /// A model without outputs or inputs where the method needs them.
    #[error("{0}")]
    Structure(String),
    /// Too few samples for the orders.
    #[error(
        "{samples} samples give {rows} regression rows for {params} parameters per output: need more rows than parameters (fewer or lower orders, or more data)"
    )]
    TooFewSamples {
        /// Samples in the data.
        samples: usize,
        /// Regression rows (samples after the largest lag).
        rows: usize,
        /// Parameters per output.
        params: usize,
    },
    /// An input that does not excite the model's order.
    #[error(
        "input `{input}` is not persistently exciting of order {order}: its Hankel matrix of {order} lags has rank {rank} (a constant input excites order 1 only)"
    )]
    NotExciting {
        /// The input's name.
        input: String,
        /// The order needed (nb).
        order: usize,
        /// The rank found.
        rank: usize,
    },
    /// A regressor matrix of deficient rank.
    #[error(
        "the regressor matrix has rank {rank} < {params} parameters: the data do not determine the model (lower the orders, or excite the plant more)"
    )]
    RankDeficient {
        /// Its numerical rank.
        rank: usize,
        /// Parameters per output.
        params: usize,
    },
    /// An option outside its range.
    #[error("{name} = {value} is outside {range}")]
    Range {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range, in words or interval notation.
        range: &'static str,
    },
    /// A free-run simulation that diverged.
    #[error(
        "the simulated output is not finite at sample {sample}: the model is unstable on these data"
    )]
    Diverged {
        /// The first sample that was not finite.
        sample: usize,
    },
    /// Step data a FOPDT cannot be fitted to.
    #[error("no FOPDT fit: {0}")]
    StepFit(String),
    /// An error of a model operation (building the transfer function or state space).
    #[error(transparent)]
    Model(#[from] ModelError),
}

impl IdentError {
    /// True for errors caused by the data or options; false for a model that fails
    /// numerically (a diverging simulation, a failing conversion).
    pub fn is_input_error(&self) -> bool {
        match self {
            IdentError::Diverged { .. } => false,
            IdentError::Model(m) => m.is_input_error(),
            _ => true,
        }
    }
}
