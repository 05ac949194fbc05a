//! Optimal design on top of [`crate::riccati`]: LQ regulators, Kalman filters, the
//! velocity-form LQG of the helicopter case study, DLQT-I tracking of the USV case study
//! and MATLAB's LQI, each handing its gains to a tiller-core runtime; and the classical
//! PID tuning rules of the angular-bench case study ([`tune_fopdt`]).

mod controller;
mod decouple;
mod kalman;
mod lq;
mod lqg;
mod pid;
mod runtime;
mod tracking;

pub use controller::{feedback_part, measured_plant};
pub use decouple::{CANCEL_TOL, DecouplerKind, Decoupling, decouple, rga, rga_freq};
pub use kalman::{Kalman, dlqe, lqe};
pub use lq::{Lq, dlqr, dlqr_with, lqr, lqr_sys, lqr_with};
pub use lqg::{LqgDesign, lqg_velocity};
pub use pid::{
    Criterion, DEFAULT_PI_PHASE_DEG, DEFAULT_PID_PHASE_DEG, DampingPi, GridPoint, GridRange,
    GridResult, LoopMetrics, LoopOptions, LoopPlant, LoopShape, LoopShapeOptions, MAX_LOOP_SAMPLES,
    Minimum, Optimum, PidGains, PidPoint, RobustOptions, RobustRow, RobustTuning, Rule, RuleTuning,
    ShapedPid, Specs, Structure, damping_pi, fopdt_from_model, grid_k_a, grid_pid,
    load_disturbance_metrics, loopshape, model_step_metrics, nelder_mead, optimize_pid,
    pid_step_metrics, robust_pid, tune_fopdt, ultimate_fopdt, zeta_from_overshoot,
    ziegler_nichols_closed,
};
pub use runtime::Runtime;
pub use tracking::{Dlqti, Lqi, dlqt_i, lqi};

use crate::error::{DesignError, RiccatiError};

/// Result of a design.
pub type Result<T, E = DesignError> = core::result::Result<T, E>;
use faer::{Mat, MatRef};

/// Row-major copy of a matrix, the layout the tiller-core runtimes load.
pub fn row_major(m: MatRef<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

/// A model without delays, or the error naming the design ([`DesignError::Delayed`]).
pub(crate) fn no_delay(sys: &crate::lti::StateSpace, design: &'static str) -> Result<()> {
    if sys.has_delay() {
        return Err(crate::error::DesignError::Delayed {
            design,
            input: sys.input_delay().to_vec(),
            output: sys.output_delay().to_vec(),
        });
    }
    Ok(())
}

pub(crate) fn dims(
    name: &'static str,
    m: MatRef<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), RiccatiError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(RiccatiError::Shape {
            name,
            expected: format!("{rows}x{cols}"),
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    Ok(())
}

pub(crate) fn cols(m: MatRef<f64>, start: usize, n: usize) -> Mat<f64> {
    m.submatrix(0, start, m.nrows(), n).to_owned()
}
