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
    #[error(
        "no stabilising solution: the {what} has eigenvalues on (or within roundoff of) the {boundary} (closest: {eigenvalue})"
    )]
    Boundary {
        /// `symplectic pencil` or `Hamiltonian matrix`.
        what: &'static str,
        /// `unit circle` or `imaginary axis`.
        boundary: &'static str,
        /// Closest eigenvalue, as text.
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

/// Errors from the designs ([`crate::design`]): a model of the wrong kind for the design, a
/// runtime asked for at a sample time the design does not have, or an error of the
/// Riccati equation or model operation underneath.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DesignError {
    /// The design needs a discrete (or continuous) model.
    #[error("{design} is designed on a {needs} model{hint}")]
    Domain {
        /// The design.
        design: &'static str,
        /// `discrete` or `continuous`.
        needs: &'static str,
        /// What to do, starting with its separator (or empty).
        hint: &'static str,
    },
    /// The design needs as many inputs as outputs.
    #[error("{why} needs as many inputs as outputs; the model has {m} inputs and {p} outputs")]
    NotSquare {
        /// What needs it.
        why: &'static str,
        /// Inputs.
        m: usize,
        /// Outputs.
        p: usize,
    },
    /// A discrete design's runtime asked for at another sample time.
    #[error("the design is discrete with Ts = {ts}; the runtime cannot run it at h = {h}")]
    SampleTime {
        /// The design's sample time.
        ts: f64,
        /// The one asked for.
        h: f64,
    },
    /// A continuous design's runtime needs the rate it runs at.
    #[error("a continuous {design} design needs the controller's sample time h > 0, got {h:?}")]
    NoSampleTime {
        /// The design.
        design: &'static str,
        /// What was given.
        h: Option<f64>,
    },
    /// A state-space design on a model with input or output delays: its A, B, C are only
    /// the rational part, so a state feedback would ignore the delay.
    #[error(
        "{design} needs the whole state: the model has delays (inputs {input:?}, outputs {output:?}); absorb_delay turns them into states (pade for a continuous model)"
    )]
    Delayed {
        /// The design.
        design: &'static str,
        /// The input delays.
        input: Vec<f64>,
        /// The output delays.
        output: Vec<f64>,
    },
    /// A design parameter outside its range (a tuning rule's dead time L ≤ 0, ...).
    #[error("{name} = {value}: needs {need}")]
    Parameter {
        /// The parameter, as the files name it.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        need: &'static str,
    },
    /// An error of the Riccati equation (or its data) underneath.
    #[error(transparent)]
    Riccati(#[from] RiccatiError),
    /// An error of a model operation (a DC gain at a pole, ...).
    #[error(transparent)]
    Model(#[from] ModelError),
}

impl DesignError {
    /// True for errors caused by the input (a model or weights that do not fit the design);
    /// false for a problem without a stabilising solution or a numerical failure.
    pub fn is_input_error(&self) -> bool {
        match self {
            DesignError::Riccati(e) => e.is_input_error(),
            DesignError::Model(e) => e.is_input_error(),
            _ => true,
        }
    }
}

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
