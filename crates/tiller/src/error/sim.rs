//! Errors of the simulator and the signals it reads.

use super::{CsvError, ModelError};
use thiserror::Error;

/// Errors from the simulator ([`crate::sim`]) and the signals it reads
/// ([`crate::signal`]): sizes that do not match (as numbers), profile and CSV entries
/// (with the entry, line and column), covariances, actuator limits, and runs that
/// diverge (with the sample).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// A profile entry has the wrong number of values.
    #[error("entry {entry} has {got} values, the loop needs {want}")]
    ProfileWidth {
        /// The entry (0-based).
        entry: usize,
        /// Values it has.
        got: usize,
        /// Values the loop needs.
        want: usize,
    },
    /// A profile entry holds NaN or an infinity.
    #[error("entry {entry} is not finite")]
    ProfileNotFinite {
        /// The entry (0-based).
        entry: usize,
    },
    /// Profile times that do not strictly increase.
    #[error(
        "entry {entry} is at t = {t}, not after entry {} (t = {prev}): times must strictly increase",
        entry - 1
    )]
    ProfileOrder {
        /// The entry (0-based, at least 1).
        entry: usize,
        /// Its time.
        t: f64,
        /// The time of the entry before it.
        prev: f64,
    },
    /// A malformed CSV table (empty, ragged, a cell that is not a number).
    #[error(transparent)]
    Csv(#[from] CsvError),
    /// A CSV header without a time column.
    #[error("line {line}: no `t` column in the header `{header}`")]
    CsvNoTime {
        /// The header's line (1-based).
        line: usize,
        /// The header as read.
        header: String,
    },
    /// A CSV header with the wrong number of value columns.
    #[error("line {line}: the header has {got} value columns, the loop needs {want}")]
    CsvColumns {
        /// The header's line (1-based).
        line: usize,
        /// Value columns (all but the time).
        got: usize,
        /// Values the loop needs.
        want: usize,
    },
    /// CSV times that do not strictly increase.
    #[error("line {line}: t = {t} does not follow {prev}: times must strictly increase")]
    CsvOrder {
        /// The row's line (1-based).
        line: usize,
        /// Its time.
        t: f64,
        /// The time of the row before it.
        prev: f64,
    },
    /// A covariance that is not square.
    #[error("{name} must be square, got {rows}x{cols}")]
    CovarianceShape {
        /// Which covariance.
        name: String,
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// A covariance entry that is NaN or infinite.
    #[error("{name}[{row}][{col}] is not finite")]
    CovarianceNotFinite {
        /// Which covariance.
        name: String,
        /// Row (0-based).
        row: usize,
        /// Column (0-based).
        col: usize,
    },
    /// A covariance that is not symmetric.
    #[error(
        "{name} is not symmetric ({name}[{row}][{col}] = {value}, {name}[{col}][{row}] = {mirror})"
    )]
    CovarianceNotSymmetric {
        /// Which covariance.
        name: String,
        /// Row (0-based).
        row: usize,
        /// Column (0-based).
        col: usize,
        /// The entry at (row, col).
        value: f64,
        /// The entry at (col, row).
        mirror: f64,
    },
    /// A diagonal covariance with a negative entry.
    #[error("{name}[{index}][{index}] = {value} is a negative variance")]
    NegativeVariance {
        /// Which covariance.
        name: String,
        /// The diagonal entry (0-based).
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A full covariance that is not positive definite.
    #[error("{name} is not positive definite")]
    CovarianceNotPositiveDefinite {
        /// Which covariance.
        name: String,
    },
    /// A process-noise covariance whose size differs from the columns of G.
    #[error("the process-noise covariance is {rows}x{cols} but G has {g_cols} columns")]
    NoiseChannels {
        /// Rows of W.
        rows: usize,
        /// Columns of W.
        cols: usize,
        /// Columns of G.
        g_cols: usize,
    },
    /// Noise sized for another plant.
    #[error("the noise is for {states} states and {outputs} outputs, the plant has {n} and {p}")]
    NoiseSizes {
        /// Rows of G.
        states: usize,
        /// Size of V.
        outputs: usize,
        /// The plant's states.
        n: usize,
        /// The plant's outputs.
        p: usize,
    },
    /// An actuator-limit vector of the wrong length.
    #[error("saturation {name} has {got} entries, the plant has {want} inputs")]
    LimitWidth {
        /// `min`, `max` or `rate`.
        name: &'static str,
        /// Entries given.
        got: usize,
        /// The plant's inputs.
        want: usize,
    },
    /// An actuator limit that is NaN.
    #[error("saturation {name}[{index}] is NaN")]
    LimitNan {
        /// `min`, `max` or `rate`.
        name: &'static str,
        /// The entry (0-based).
        index: usize,
    },
    /// A lower limit above the upper one.
    #[error("saturation min[{index}] = {min} exceeds max[{index}] = {max}")]
    LimitOrder {
        /// The entry (0-based).
        index: usize,
        /// The lower limit.
        min: f64,
        /// The upper limit.
        max: f64,
    },
    /// A negative rate limit.
    #[error("saturation rate[{index}] = {value} is negative")]
    NegativeRate {
        /// The entry (0-based).
        index: usize,
        /// Its value.
        value: f64,
    },
    /// State feedback of more leading states than the plant has.
    #[error("the controller is to read the first {k} states, the plant has {n}")]
    LeadingStates {
        /// States the controller reads.
        k: usize,
        /// The plant's states.
        n: usize,
    },
    /// A controller whose sizes do not fit the plant.
    #[error(
        "the controller reads {reads} measurements and writes {writes} controls; the plant gives {gives} ({what}) and takes {takes}"
    )]
    ControllerSizes {
        /// Measurements the controller reads.
        reads: usize,
        /// Controls it writes.
        writes: usize,
        /// Measurements the plant gives.
        gives: usize,
        /// `outputs` or `states`.
        what: &'static str,
        /// The plant's inputs.
        takes: usize,
    },
    /// An initial state of the wrong length.
    #[error("the initial state has {got} entries, the plant has {want} states")]
    InitialState {
        /// Entries given.
        got: usize,
        /// The plant's states.
        want: usize,
    },
    /// References of another width than the controller reads.
    #[error("the references have the wrong length: the controller reads {want}")]
    ReferenceWidth {
        /// References the controller reads.
        want: usize,
    },
    /// A disturbance entry of another width than the plant's inputs.
    #[error("disturbance {entry} has {got} values, the plant has {want} inputs")]
    DisturbanceWidth {
        /// The entry (0-based).
        entry: usize,
        /// Values it has.
        got: usize,
        /// The plant's inputs.
        want: usize,
    },
    /// An open-loop input entry of another width than the plant's inputs.
    #[error("input entry {entry} has {got} values, the plant has {want} inputs")]
    InputWidth {
        /// The entry (0-based).
        entry: usize,
        /// Values it has.
        got: usize,
        /// The plant's inputs.
        want: usize,
    },
    /// An input channel that does not exist.
    #[error("{what}: input {input} does not exist, the plant has {m} inputs")]
    NoSuchInput {
        /// The function asked.
        what: &'static str,
        /// The channel asked for (0-based).
        input: usize,
        /// The plant's inputs.
        m: usize,
    },
    /// A loop that needs a discrete plant was given a continuous one.
    #[error("{what} needs a discrete plant: {hint}")]
    NotDiscrete {
        /// The function asked.
        what: &'static str,
        /// How to get one.
        hint: &'static str,
    },
    /// A continuous model was expected.
    #[error("{what} takes a continuous model; a discrete one is simulated as it is")]
    NotContinuous {
        /// The function asked.
        what: &'static str,
    },
    /// A sample time that is zero, negative, subnormal or not finite.
    #[error("the sample time must be positive, finite and not subnormal, got {}", crate::lti::Short(*.0))]
    BadSampleTime(f64),
    /// A plant with D ≠ 0 under a controller whose u(k) reads y(k).
    #[error(
        "the plant has a direct feedthrough D != 0 and the controller's u(k) depends on y(k): an algebraic loop (use a strictly proper controller such as the LQG, or a plant without D)"
    )]
    AlgebraicLoop,
    /// A delayed plant the simulator's delay lines do not cover.
    #[error("{0}")]
    Delay(&'static str),
    /// [`crate::sim::simulate_fixed`] given a plant of other sizes.
    #[error(
        "simulate_fixed::<{}, {}, {}> was given a plant with {} states, {} inputs and {} outputs",
        want.0, want.1, want.2, got.0, got.1, got.2
    )]
    FixedSizes {
        /// (N, M, P) of the call.
        want: (usize, usize, usize),
        /// (n, m, p) of the plant.
        got: (usize, usize, usize),
    },
    /// Monte-Carlo runs of a scenario without noise.
    #[error("Monte-Carlo runs need noise: without it every run is the same")]
    NoNoise,
    /// Monte-Carlo runs with no seed.
    #[error("runs must be at least 1")]
    NoRuns,
    /// A run that met NaN/Inf in its state, output or control.
    #[error(
        "the simulation diverged at sample {sample} (t = {t}): NaN/Inf in the state, output or control"
    )]
    Diverged {
        /// The first sample that was not finite.
        sample: usize,
        /// Its time.
        t: f64,
    },
    /// A Monte-Carlo run that diverged.
    #[error("the run with seed {seed} diverged at sample {sample}")]
    RunDiverged {
        /// The run's seed.
        seed: u64,
        /// The first sample that was not finite.
        sample: usize,
    },
    /// A full trace that would not fit in memory: keep fewer signals, or stream.
    #[error(
        "keeping every sample of {samples} samples would take {bytes} bytes, more than the {limit} allowed: stream the run (a CSV file or indices only) instead"
    )]
    TraceTooLarge {
        /// Samples of the run.
        samples: usize,
        /// Bytes the trace would take.
        bytes: u128,
        /// The allowance.
        limit: u128,
    },
    /// An error from a model operation (sampling a continuous plant).
    #[error(transparent)]
    Model(#[from] ModelError),
}

impl SimError {
    /// True for errors caused by the input (sizes, files, parameters); false for a run
    /// that diverged or a numerical failure.
    pub fn is_input_error(&self) -> bool {
        match self {
            SimError::Diverged { .. } | SimError::RunDiverged { .. } => false,
            SimError::Model(m) => m.is_input_error(),
            _ => true,
        }
    }
}
