//! Errors of the designs.

use super::{ModelError, RiccatiError};
use thiserror::Error;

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
    /// A design for a model of another shape (a TITO decoupler given a 3×3 model).
    #[error("{what} needs a {need} model; this one is {p}x{m}")]
    Shape {
        /// The design.
        what: &'static str,
        /// The shape it needs.
        need: &'static str,
        /// Outputs.
        p: usize,
        /// Inputs.
        m: usize,
    },
    /// A specification the plant cannot meet with the controller structure asked for
    /// (a loop-shaping target whose phase no PI or PID can supply, ...), with the reason.
    #[error("{0}")]
    Unreachable(String),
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
