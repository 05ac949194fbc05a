//! Closed-loop simulation of a discrete plant with any tiller-core [`Controller`].
//!
//! Time convention: sample k is at t = k·Ts, k = 0 … N−1. At each sample the plant's
//! output y(k) = C x(k) (or the state x(k), for state-feedback controllers) and the
//! reference r(k) go to the controller, which returns u(k); then
//! x(k+1) = A x(k) + B u(k). The loop allocates nothing: the trace is sized up front.

use crate::error::ModelError;
use crate::lti::StateSpace;
use tiller_core::Controller;

/// What the controller measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feedback {
    /// The plant output y = C x (an observer-based controller such as the LQG).
    Output,
    /// The full state x (DLQR, DLQT-I, LQI).
    State,
}

/// A piecewise-constant reference: `(t, r)` pairs, each holding from its time on.
#[derive(Clone, Debug, PartialEq)]
pub struct Steps {
    points: Vec<(f64, Vec<f64>)>,
}

impl Steps {
    /// Steps sorted by time; every `r` must have `p` entries. Before the first time the
    /// reference is zero.
    pub fn new(mut points: Vec<(f64, Vec<f64>)>, p: usize) -> Result<Steps, ModelError> {
        for (i, (t, r)) in points.iter().enumerate() {
            if r.len() != p {
                return Err(ModelError::Unsupported(format!(
                    "reference {i} has {} values, the loop has {p} references",
                    r.len()
                )));
            }
            if !t.is_finite() || r.iter().any(|v| !v.is_finite()) {
                return Err(ModelError::Unsupported(format!(
                    "reference {i} is not finite"
                )));
            }
        }
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(Steps { points })
    }

    /// No reference (a regulator).
    pub fn none() -> Steps {
        Steps { points: Vec::new() }
    }

    fn fill(&self, t: f64, out: &mut [f64]) {
        out.fill(0.0);
        // Half a nanosecond of slack so a step at t = k·Ts lands on sample k despite roundoff.
        if let Some((_, r)) = self.points.iter().rev().find(|(tk, _)| *tk <= t + 5e-10) {
            out.copy_from_slice(r);
        }
    }
}

/// A simulated run, sample by sample, row-major (sample k of signal i at `k * width + i`).
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// Sample times.
    pub t: Vec<f64>,
    /// References, N×(references).
    pub r: Vec<f64>,
    /// Outputs, N×p.
    pub y: Vec<f64>,
    /// Controls, N×m.
    pub u: Vec<f64>,
    /// States, N×n.
    pub x: Vec<f64>,
    /// (n, m, p, references).
    pub dims: (usize, usize, usize, usize),
}

impl Trace {
    /// Samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// True when no sample was taken.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    fn column(v: &[f64], width: usize, i: usize) -> Vec<f64> {
        v.iter().skip(i).step_by(width.max(1)).copied().collect()
    }
    /// Output i over time.
    pub fn y_of(&self, i: usize) -> Vec<f64> {
        Self::column(&self.y, self.dims.2, i)
    }
    /// Control i over time.
    pub fn u_of(&self, i: usize) -> Vec<f64> {
        Self::column(&self.u, self.dims.1, i)
    }
    /// State i over time.
    pub fn x_of(&self, i: usize) -> Vec<f64> {
        Self::column(&self.x, self.dims.0, i)
    }
    /// Reference i over time.
    pub fn r_of(&self, i: usize) -> Vec<f64> {
        Self::column(&self.r, self.dims.3, i)
    }
}

/// Runs `n_steps` samples of the discrete `plant` in closed loop with `ctrl` from `x0`.
///
/// ```
/// use tiller::design::dlqr;
/// use tiller::linalg::diag;
/// use tiller::lti::{Domain, StateSpace};
/// use tiller::sim::{closed_loop, Feedback, Steps};
/// let plant = StateSpace::new(diag(&[1.1]), diag(&[1.0]), diag(&[1.0]), diag(&[0.0]), Domain::Discrete(0.1))?;
/// let one = diag(&[1.0]);
/// let mut k = dlqr(plant.a(), plant.b(), one.as_ref(), one.as_ref()).unwrap().runtime::<1, 1>().unwrap();
/// let tr = closed_loop(&plant, &mut k, Feedback::State, &[1.0], &Steps::none(), 100)?;
/// assert!(tr.x[99].abs() < 1e-6); // the unstable plant is regulated to zero
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn closed_loop(
    plant: &StateSpace,
    ctrl: &mut dyn Controller<f64>,
    feedback: Feedback,
    x0: &[f64],
    refs: &Steps,
    n_steps: usize,
) -> Result<Trace, ModelError> {
    let ts = plant.ts().ok_or_else(|| {
        ModelError::Unsupported("closed_loop needs a discrete plant (discretise it first)".into())
    })?;
    let (n, m, p) = (plant.n(), plant.m(), plant.p());
    let nr = ctrl.n_references();
    let want_meas = match feedback {
        Feedback::Output => p,
        Feedback::State => n,
    };
    if ctrl.n_measurements() != want_meas || ctrl.n_controls() != m {
        return Err(ModelError::Unsupported(format!(
            "the controller reads {} measurements and writes {} controls; the plant gives {want_meas} ({}) and takes {m}",
            ctrl.n_measurements(),
            ctrl.n_controls(),
            if feedback == Feedback::Output { "outputs" } else { "states" }
        )));
    }
    if x0.len() != n {
        return Err(ModelError::Unsupported(format!(
            "the initial state has {} entries, the plant has {n} states",
            x0.len()
        )));
    }
    if (0..p).any(|i| (0..m).any(|j| plant.d()[(i, j)] != 0.0)) {
        return Err(ModelError::Unsupported(
            "closed_loop: the plant has a direct feedthrough D != 0 (an algebraic loop with the controller); not supported yet".into(),
        ));
    }
    if refs.points.iter().any(|(_, r)| r.len() != nr) {
        return Err(ModelError::Unsupported(format!(
            "the references have the wrong length: the controller reads {nr}"
        )));
    }
    // Row-major copies: the loop is plain slices.
    let rm = |a: faer::MatRef<f64>| crate::design::row_major(a);
    let (a, b, c) = (rm(plant.a()), rm(plant.b()), rm(plant.c()));
    let mut tr = Trace {
        t: Vec::with_capacity(n_steps),
        r: vec![0.0; n_steps * nr],
        y: vec![0.0; n_steps * p],
        u: vec![0.0; n_steps * m],
        x: vec![0.0; n_steps * n],
        dims: (n, m, p, nr),
    };
    let mut x = x0.to_vec();
    let mut xn = vec![0.0; n];
    for k in 0..n_steps {
        let t = k as f64 * ts;
        tr.t.push(t);
        let (yk, rk, uk) = (
            &mut tr.y[k * p..(k + 1) * p],
            &mut tr.r[k * nr..(k + 1) * nr],
            &mut tr.u[k * m..(k + 1) * m],
        );
        for (i, yi) in yk.iter_mut().enumerate() {
            *yi = (0..n).map(|j| c[i * n + j] * x[j]).sum();
        }
        refs.fill(t, rk);
        let meas: &[f64] = match feedback {
            Feedback::Output => yk,
            Feedback::State => &x,
        };
        ctrl.step(meas, rk, uk);
        tr.x[k * n..(k + 1) * n].copy_from_slice(&x);
        for (i, xi) in xn.iter_mut().enumerate() {
            *xi = (0..n).map(|j| a[i * n + j] * x[j]).sum::<f64>()
                + (0..m).map(|j| b[i * m + j] * uk[j]).sum::<f64>();
        }
        std::mem::swap(&mut x, &mut xn);
    }
    Ok(tr)
}
