//! Closed-loop simulation of a discrete plant with any tiller-core [`Controller`].
//!
//! Time convention: sample k is at t = k·Ts, k = 0 … N−1. At each sample the plant's
//! output y(k) = C x(k) (or the state x(k), for state-feedback controllers) and the
//! reference r(k) go to the controller, which returns u(k); then
//! x(k+1) = A x(k) + B u(k). The loop allocates nothing: the trace is sized up front.

pub mod ode;

use crate::error::ModelError;
use crate::lti::StateSpace;
use crate::rng::Rng;
use faer::Mat;
use tiller_core::Controller;

/// What the controller measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feedback {
    /// The plant output y = C x (an observer-based controller such as the LQG).
    Output,
    /// The full state x (DLQR, DLQT-I, LQI).
    State,
    /// The first k states x[..k]: the design model's states, when the simulated plant's
    /// state extends them (a marine craft's kinematics η after its velocities ν).
    LeadingStates(usize),
}

/// A piecewise signal over time, for references and input disturbances: breakpoints
/// `t_i` with a value `v_i` and a slope `s_i`, and from each breakpoint until the next,
/// r(t) = v_i + s_i (t − t_i). Profile have zero slopes, a ramp a nonzero one, and samples
/// read from a CSV are steps held until the next sample (zero-order hold). Before the
/// first breakpoint the signal is zero.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    /// (t, value, slope), strictly increasing in t.
    points: Vec<(f64, Vec<f64>, Vec<f64>)>,
}

impl Profile {
    /// Piecewise-constant steps `(t, r)`, each holding from its time on; every `r` must
    /// have `p` entries and the times must strictly increase.
    ///
    /// ```
    /// use tiller::sim::Profile;
    /// let r = Profile::steps(vec![(0.0, vec![1.0]), (2.0, vec![0.5])], 1)?;
    /// assert_eq!(r.at(1.0), vec![1.0]);
    /// assert_eq!(r.at(2.0), vec![0.5]);
    /// # Ok::<(), tiller::ModelError>(())
    /// ```
    pub fn steps(points: Vec<(f64, Vec<f64>)>, p: usize) -> Result<Profile, ModelError> {
        Profile::ramps(
            points
                .into_iter()
                .map(|(t, r)| {
                    let z = vec![0.0; r.len()];
                    (t, r, z)
                })
                .collect(),
            p,
        )
    }

    /// Piecewise-linear segments `(t, r, slope)`: from t on, r + slope·(τ − t) until the
    /// next segment (slopes in units per second).
    ///
    /// ```
    /// use tiller::sim::Profile;
    /// // A ramp of 0.5/s from t = 1 that stops (holds 2.0) at t = 5.
    /// let r = Profile::ramps(vec![(1.0, vec![0.0], vec![0.5]), (5.0, vec![2.0], vec![0.0])], 1)?;
    /// assert_eq!(r.at(3.0), vec![1.0]);
    /// assert_eq!(r.at(9.0), vec![2.0]);
    /// # Ok::<(), tiller::ModelError>(())
    /// ```
    pub fn ramps(points: Vec<(f64, Vec<f64>, Vec<f64>)>, p: usize) -> Result<Profile, ModelError> {
        for (i, (t, r, s)) in points.iter().enumerate() {
            if r.len() != p || s.len() != p {
                return Err(ModelError::Unsupported(format!(
                    "entry {i} has {} values, the loop needs {p}",
                    if r.len() != p { r.len() } else { s.len() }
                )));
            }
            if !t.is_finite() || r.iter().chain(s).any(|v| !v.is_finite()) {
                return Err(ModelError::Unsupported(format!("entry {i} is not finite")));
            }
            if i > 0 && *t <= points[i - 1].0 {
                return Err(ModelError::Unsupported(format!(
                    "entry {i} is at t = {t}, not after entry {} (t = {}): times must strictly increase",
                    i - 1,
                    points[i - 1].0
                )));
            }
        }
        Ok(Profile { points })
    }

    /// Samples from CSV text: a header row naming a `t` column and `p` value columns (every
    /// column but `t`, in order), then one row per sample, each held until the next. Blank
    /// lines and lines starting with `#` are skipped. Errors name the line.
    ///
    /// ```
    /// use tiller::sim::Profile;
    /// let r = Profile::from_csv("t,r_1\n0,0\n0.5,1\n1,0.25\n", 1)?;
    /// assert_eq!(r.at(0.7), vec![1.0]);
    /// # Ok::<(), tiller::ModelError>(())
    /// ```
    pub fn from_csv(text: &str, p: usize) -> Result<Profile, ModelError> {
        let bad = |line: usize, why: String| ModelError::Unsupported(format!("line {line}: {why}"));
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let (hl, header) = lines
            .next()
            .ok_or_else(|| ModelError::Unsupported("the CSV is empty".into()))?;
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        let tcol = names
            .iter()
            .position(|n| n.eq_ignore_ascii_case("t") || n.eq_ignore_ascii_case("time"))
            .ok_or_else(|| bad(hl, format!("no `t` column in the header `{header}`")))?;
        if names.len() != p + 1 {
            return Err(bad(
                hl,
                format!(
                    "the header has {} value columns, the loop needs {p}",
                    names.len() - 1
                ),
            ));
        }
        let mut points = Vec::new();
        for (ln, line) in lines {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if cells.len() != names.len() {
                return Err(bad(
                    ln,
                    format!("{} cells, the header has {}", cells.len(), names.len()),
                ));
            }
            let mut vals = Vec::with_capacity(p);
            let mut t = 0.0;
            for (j, c) in cells.iter().enumerate() {
                let v: f64 = c.parse().map_err(|_| {
                    bad(ln, format!("`{c}` (column `{}`) is not a number", names[j]))
                })?;
                if j == tcol {
                    t = v;
                } else {
                    vals.push(v);
                }
            }
            if let Some((prev, _)) = points.last() {
                if t <= *prev {
                    return Err(bad(
                        ln,
                        format!("t = {t} does not follow {prev}: times must strictly increase"),
                    ));
                }
            }
            points.push((t, vals));
        }
        if points.is_empty() {
            return Err(ModelError::Unsupported("the CSV has no samples".into()));
        }
        Profile::steps(points, p)
    }

    /// No signal (zero: a regulator, or no disturbance).
    pub fn none() -> Profile {
        Profile { points: Vec::new() }
    }

    /// True when the signal is zero throughout.
    pub fn is_none(&self) -> bool {
        self.points.is_empty()
    }

    /// The breakpoint times.
    pub fn times(&self) -> impl Iterator<Item = f64> + '_ {
        self.points.iter().map(|(t, _, _)| *t)
    }

    /// True when every segment is flat (steps only): then step metrics apply.
    pub fn is_steps(&self) -> bool {
        self.points
            .iter()
            .all(|(_, _, s)| s.iter().all(|v| *v == 0.0))
    }

    /// The value at time t.
    pub fn at(&self, t: f64) -> Vec<f64> {
        let width = self.points.first().map_or(0, |p| p.1.len());
        let mut out = vec![0.0; width];
        self.fill(&mut Cursor::new(), t, &mut out);
        out
    }

    /// out ← r(t), for nondecreasing t along a run. The cursor remembers the segment, so a
    /// run of N samples over P breakpoints costs O(N + P), not O(N·P), and it skips the
    /// work while a flat segment (a step) lasts.
    #[inline(always)]
    fn fill(&self, cur: &mut Cursor, t: f64, out: &mut [f64]) {
        // Half a nanosecond of slack so a step at t = k·Ts lands on sample k despite roundoff.
        if t + 5e-10 >= cur.until {
            self.fill_segment(cur, t, out);
        }
    }

    /// [`Profile::fill`] past the time until which the last values hold.
    #[inline(never)]
    fn fill_segment(&self, cur: &mut Cursor, t: f64, out: &mut [f64]) {
        let tt = t + 5e-10;
        let due = |i: usize| self.points.get(i).is_some_and(|p| p.0 <= tt);
        if !due(cur.i) {
            // Before the first breakpoint: zero until it.
            out.fill(0.0);
            cur.until = self.points.first().map_or(f64::INFINITY, |p| p.0);
            return;
        }
        while due(cur.i + 1) {
            cur.i += 1;
        }
        let (t0, v, s) = &self.points[cur.i];
        let flat = s.iter().all(|x| *x == 0.0);
        for ((o, v), s) in out.iter_mut().zip(v).zip(s) {
            *o = if *s == 0.0 { *v } else { v + s * (t - t0) };
        }
        cur.until = match (flat, self.points.get(cur.i + 1)) {
            (false, _) => f64::NEG_INFINITY,
            (true, Some(next)) => next.0,
            (true, None) => f64::INFINITY,
        };
    }
}

/// Where a run is in a [`Profile`]: the segment, and the time until which the values
/// written last still hold (−∞: recompute every sample).
#[derive(Clone, Copy, Debug)]
struct Cursor {
    i: usize,
    until: f64,
}

impl Cursor {
    fn new() -> Cursor {
        Cursor {
            i: 0,
            until: f64::NEG_INFINITY,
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
    /// The controller's output estimate ŷ(k|k−1), N×p, when it has an observer (else empty).
    pub yhat: Vec<f64>,
    /// The controller's state estimate x̂(k|k−1), N×`nxhat` (else empty).
    pub xhat: Vec<f64>,
    /// Entries of x̂ per sample (0 without an observer).
    pub nxhat: usize,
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
    /// Output estimate i over time (empty without an observer).
    pub fn yhat_of(&self, i: usize) -> Vec<f64> {
        if self.yhat.is_empty() {
            return Vec::new();
        }
        Self::column(&self.yhat, self.dims.2, i)
    }
    /// State estimate i over time (empty without an observer).
    pub fn xhat_of(&self, i: usize) -> Vec<f64> {
        if self.xhat.is_empty() {
            return Vec::new();
        }
        Self::column(&self.xhat, self.nxhat, i)
    }
}

/// Receives every sample of a run: the time, the reference, the measured output (with
/// measurement noise when there is any), the control and the state.
pub trait Sink {
    /// Sample k at time t.
    fn sample(&mut self, t: f64, r: &[f64], y: &[f64], u: &[f64], x: &[f64]);
    /// The controller's estimates ŷ(k|k−1) and x̂(k|k−1) at sample k, handed just before
    /// [`Sink::sample`] of the same k when the controller has an observer. Ignored unless
    /// the sink wants them.
    fn estimate(&mut self, _yhat: &[f64], _xhat: &[f64]) {}
    /// True when the sink records [`Sink::estimate`] (so a run computes ŷ only then).
    fn wants_estimates(&self) -> bool {
        false
    }
}

impl Trace {
    /// An empty trace for a run of `n_steps` samples (storage reserved up front).
    pub fn with_capacity(dims: (usize, usize, usize, usize), n_steps: usize) -> Trace {
        let (n, m, p, nr) = dims;
        Trace {
            t: Vec::with_capacity(n_steps),
            r: Vec::with_capacity(n_steps * nr),
            y: Vec::with_capacity(n_steps * p),
            u: Vec::with_capacity(n_steps * m),
            x: Vec::with_capacity(n_steps * n),
            yhat: Vec::new(),
            xhat: Vec::new(),
            nxhat: 0,
            dims,
        }
    }
}

impl Sink for Trace {
    fn sample(&mut self, t: f64, r: &[f64], y: &[f64], u: &[f64], x: &[f64]) {
        self.t.push(t);
        self.r.extend_from_slice(r);
        self.y.extend_from_slice(y);
        self.u.extend_from_slice(u);
        self.x.extend_from_slice(x);
    }
    fn wants_estimates(&self) -> bool {
        true
    }
    fn estimate(&mut self, yhat: &[f64], xhat: &[f64]) {
        if self.yhat.capacity() == 0 {
            let n = self.t.capacity();
            self.yhat.reserve(n * yhat.len());
            self.xhat.reserve(n * xhat.len());
        }
        self.nxhat = xhat.len();
        self.yhat.extend_from_slice(yhat);
        self.xhat.extend_from_slice(xhat);
    }
}

/// Gaussian process and measurement noise: x(k+1) = A x(k) + B u(k) + G w(k) and
/// y(k) = C x(k) + v(k), with w ~ N(0, W) and v ~ N(0, V) white and independent, drawn
/// from tiller's seeded generator ([`crate::rng::Rng`]): the same seed gives the same run,
/// bit for bit. The measured y(k) is what the controller reads and what the trace records.
#[derive(Clone, Debug)]
pub struct Noise {
    g: Mat<f64>,
    lw: Mat<f64>,
    lv: Mat<f64>,
    /// The seed of the generator.
    pub seed: u64,
}

/// A square root L (L Lᵀ = M) of a covariance: Cholesky, or the square root of a diagonal
/// with zeros (a noise-free channel); an error when M is not symmetric positive
/// (semi)definite.
fn cov_sqrt(name: &str, m: &Mat<f64>) -> Result<Mat<f64>, ModelError> {
    let k = m.nrows();
    if m.ncols() != k {
        return Err(ModelError::BadParameter(format!(
            "{name} must be square, got {}x{}",
            k,
            m.ncols()
        )));
    }
    for i in 0..k {
        for j in 0..k {
            let v = m[(i, j)];
            if !v.is_finite() {
                return Err(ModelError::BadParameter(format!(
                    "{name}[{i}][{j}] is not finite"
                )));
            }
            if (v - m[(j, i)]).abs() > 1e-12 * (v.abs() + m[(j, i)].abs()) {
                return Err(ModelError::BadParameter(format!(
                    "{name} is not symmetric ({name}[{i}][{j}] = {v}, {name}[{j}][{i}] = {})",
                    m[(j, i)]
                )));
            }
        }
    }
    let diagonal = (0..k).all(|i| (0..k).all(|j| i == j || m[(i, j)] == 0.0));
    if diagonal {
        if let Some(i) = (0..k).find(|&i| m[(i, i)] < 0.0) {
            return Err(ModelError::BadParameter(format!(
                "{name}[{i}][{i}] = {} is a negative variance",
                m[(i, i)]
            )));
        }
        return Ok(Mat::from_fn(k, k, |i, j| {
            if i == j {
                m[(i, i)].sqrt()
            } else {
                0.0
            }
        }));
    }
    let llt = m
        .llt(faer::Side::Lower)
        .map_err(|_| ModelError::BadParameter(format!("{name} is not positive definite")))?;
    Ok(llt.L().to_owned())
}

/// Checks that `m` is a covariance (square, finite, symmetric, positive semidefinite:
/// diagonal with nonnegative entries or positive definite); the error names it `name`.
pub fn check_covariance(name: &str, m: &Mat<f64>) -> Result<(), ModelError> {
    cov_sqrt(name, m).map(|_| ())
}

impl Noise {
    /// Process noise entering through `g` (n×q) with covariance `w` (q×q) and measurement
    /// noise with covariance `v` (p×p).
    pub fn new(g: Mat<f64>, w: &Mat<f64>, v: &Mat<f64>, seed: u64) -> Result<Noise, ModelError> {
        if w.nrows() != g.ncols() {
            return Err(ModelError::BadParameter(format!(
                "the process-noise covariance is {}x{} but G has {} columns",
                w.nrows(),
                w.ncols(),
                g.ncols()
            )));
        }
        Ok(Noise {
            lw: cov_sqrt("W (process-noise covariance)", w)?,
            lv: cov_sqrt("V (measurement-noise covariance)", v)?,
            g,
            seed,
        })
    }

    /// The same noise with another seed (Monte-Carlo runs).
    pub fn with_seed(&self, seed: u64) -> Noise {
        Noise {
            seed,
            ..self.clone()
        }
    }
}

/// Actuator limits between the controller and the plant: each control is clamped to
/// [min, max] and its change per sample to rate·Ts (rate in units per second), in that
/// order, from u(−1) = 0. The controller is not told (as with a real actuator: no
/// anti-windup is implied); the trace records the control the plant receives.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Limits {
    /// Lower bounds (m entries), or none.
    pub min: Option<Vec<f64>>,
    /// Upper bounds, or none.
    pub max: Option<Vec<f64>>,
    /// Largest |du/dt| per control, or none.
    pub rate: Option<Vec<f64>>,
}

impl Limits {
    /// No limits.
    pub fn none() -> Limits {
        Limits::default()
    }

    /// Checks the sizes against m controls and that min ≤ max and rate ≥ 0.
    pub fn validate(&self, m: usize) -> Result<(), ModelError> {
        for (name, v) in [("min", &self.min), ("max", &self.max), ("rate", &self.rate)] {
            if let Some(v) = v {
                if v.len() != m {
                    return Err(ModelError::BadParameter(format!(
                        "saturation {name} has {} entries, the plant has {m} inputs",
                        v.len()
                    )));
                }
                if let Some(i) = v.iter().position(|x| x.is_nan()) {
                    return Err(ModelError::BadParameter(format!(
                        "saturation {name}[{i}] is NaN"
                    )));
                }
            }
        }
        if let (Some(lo), Some(hi)) = (&self.min, &self.max) {
            if let Some(i) = (0..m).find(|&i| lo[i] > hi[i]) {
                return Err(ModelError::BadParameter(format!(
                    "saturation min[{i}] = {} exceeds max[{i}] = {}",
                    lo[i], hi[i]
                )));
            }
        }
        if let Some(r) = &self.rate {
            if let Some(i) = r.iter().position(|x| *x < 0.0) {
                return Err(ModelError::BadParameter(format!(
                    "saturation rate[{i}] = {} is negative",
                    r[i]
                )));
            }
        }
        Ok(())
    }

    /// u ← the limited control, given the previous applied one.
    fn apply(&self, u: &mut [f64], prev: &[f64], ts: f64) {
        for i in 0..u.len() {
            let mut v = u[i];
            if let Some(lo) = &self.min {
                v = v.max(lo[i]);
            }
            if let Some(hi) = &self.max {
                v = v.min(hi[i]);
            }
            if let Some(r) = &self.rate {
                let step = r[i] * ts;
                v = v.clamp(prev[i] - step, prev[i] + step);
            }
            u[i] = v;
        }
    }

    fn is_none(&self) -> bool {
        self.min.is_none() && self.max.is_none() && self.rate.is_none()
    }
}

/// A closed-loop scenario: what is measured, where it starts, the references, the length,
/// the noise, the actuator limits and additive input disturbances.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// What the controller reads.
    pub feedback: Feedback,
    /// x(0).
    pub x0: Vec<f64>,
    /// The references.
    pub refs: Profile,
    /// N: samples k = 0 … N − 1.
    pub n_steps: usize,
    /// Noise, or none (a nominal run).
    pub noise: Option<Noise>,
    /// Actuator limits (none by default).
    pub limits: Limits,
    /// A piecewise-constant disturbance d(k) added to the plant input after the limits:
    /// the plant receives u(k) + d(k) (m entries per step; [`Profile::none`] for none).
    pub disturbances: Profile,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Outcome {
    /// Samples handed to the sink.
    pub steps: usize,
    /// The first sample whose state, output or control was NaN/Inf: the run stopped there
    /// and the sink holds the samples before it.
    pub diverged_at: Option<usize>,
}

/// What a loop needs besides the plant's A, B, C (see [`PlantKernel`]), checked against
/// the controller and the scenario; matrices column-major (for [`tiller_core::gemv`]).
struct Prepared {
    /// D, when nonzero.
    d: Option<Vec<f64>>,
    g: Vec<f64>,
    lw: Vec<f64>,
    lv: Vec<f64>,
    q: usize,
    ts: f64,
}

/// The controller, the initial state and the references against a plant of (n, m, p).
fn check_sizes<C: Controller<f64> + ?Sized>(
    (n, m, p): (usize, usize, usize),
    ctrl: &C,
    sc: &Scenario,
) -> Result<(), ModelError> {
    let nr = ctrl.n_references();
    let want_meas = match sc.feedback {
        Feedback::Output => p,
        Feedback::State => n,
        Feedback::LeadingStates(k) if k <= n => k,
        Feedback::LeadingStates(k) => {
            return Err(ModelError::Unsupported(format!(
                "the controller is to read the first {k} states, the plant has {n}"
            )))
        }
    };
    if ctrl.n_measurements() != want_meas || ctrl.n_controls() != m {
        return Err(ModelError::Unsupported(format!(
            "the controller reads {} measurements and writes {} controls; the plant gives {want_meas} ({}) and takes {m}",
            ctrl.n_measurements(),
            ctrl.n_controls(),
            if sc.feedback == Feedback::Output { "outputs" } else { "states" }
        )));
    }
    if sc.x0.len() != n {
        return Err(ModelError::Unsupported(format!(
            "the initial state has {} entries, the plant has {n} states",
            sc.x0.len()
        )));
    }
    if sc.refs.points.iter().any(|(_, r, _)| r.len() != nr) {
        return Err(ModelError::Unsupported(format!(
            "the references have the wrong length: the controller reads {nr}"
        )));
    }
    if let Some(i) = sc
        .disturbances
        .points
        .iter()
        .position(|(_, d, _)| d.len() != m)
    {
        return Err(ModelError::Unsupported(format!(
            "disturbance {i} has {} values, the plant has {m} inputs",
            sc.disturbances.points[i].1.len()
        )));
    }
    sc.limits.validate(m)?;
    Ok(())
}

/// Per-sample buffers of a loop: reference, control (as applied), previous applied
/// control and disturbance.
struct Signals<U> {
    /// Segment cursors of the reference and the disturbance.
    cursors: (Cursor, Cursor),
    r: Vec<f64>,
    u: U,
    u_prev: U,
    d: U,
    /// The output estimate, when the controller has an observer (else empty).
    yhat: Vec<f64>,
}

impl<U: Clone> Signals<U> {
    fn new(nr: usize, zero: U) -> Signals<U> {
        Signals {
            yhat: Vec::new(),
            cursors: (Cursor::new(), Cursor::new()),
            r: vec![0.0; nr],
            u: zero.clone(),
            u_prev: zero.clone(),
            d: zero,
        }
    }
}

/// A vector of a loop: a `Vec` for run-time sizes, an array for compile-time ones.
trait Buf: AsRef<[f64]> + AsMut<[f64]> + Clone {}
impl<T: AsRef<[f64]> + AsMut<[f64]> + Clone> Buf for T {}

/// The plant's side of a discrete loop: its state, input and output vectors and the
/// products y = C x and x(k+1) = A x + B v. Two forms, run-time sizes ([`DynPlant`]) and
/// compile-time sizes ([`FixedPlant`]), so one sample loop serves both and the second
/// unrolls completely.
trait PlantKernel {
    type X: Buf;
    type U: Buf;
    type Y: Buf;
    fn zeros(&self) -> (Self::X, Self::U, Self::Y);
    /// y ← C x.
    fn output(&self, x: &Self::X, y: &mut Self::Y);
    /// xn ← A x + B v, summed as one product [A | B] [x; v].
    fn advance(&mut self, x: &Self::X, v: &Self::U, xn: &mut Self::X);
}

/// [A | B] and C column-major with run-time sizes.
struct DynPlant {
    ab: Vec<f64>,
    c: Vec<f64>,
    /// [x; v] for the product.
    z: Vec<f64>,
    dims: (usize, usize, usize),
}

impl DynPlant {
    fn new(plant: &StateSpace) -> DynPlant {
        let mut ab = col_major(plant.a());
        ab.extend(col_major(plant.b()));
        DynPlant {
            ab,
            c: col_major(plant.c()),
            z: vec![0.0; plant.n() + plant.m()],
            dims: (plant.n(), plant.m(), plant.p()),
        }
    }
}

impl PlantKernel for DynPlant {
    type X = Vec<f64>;
    type U = Vec<f64>;
    type Y = Vec<f64>;
    fn zeros(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (n, m, p) = self.dims;
        (vec![0.0; n], vec![0.0; m], vec![0.0; p])
    }
    #[inline(always)]
    fn output(&self, x: &Vec<f64>, y: &mut Vec<f64>) {
        tiller_core::gemv_inline(&self.c, x, y, false);
    }
    #[inline(always)]
    fn advance(&mut self, x: &Vec<f64>, v: &Vec<f64>, xn: &mut Vec<f64>) {
        let (zx, zv) = self.z.split_at_mut(x.len());
        zx.copy_from_slice(x);
        zv.copy_from_slice(v);
        tiller_core::gemv_inline(&self.ab, &self.z, xn, false);
    }
}

/// A, B, C as arrays of columns, N states, M inputs, P outputs.
struct FixedPlant<const N: usize, const M: usize, const P: usize> {
    a: [[f64; N]; N],
    b: [[f64; N]; M],
    c: [[f64; P]; N],
}

impl<const N: usize, const M: usize, const P: usize> FixedPlant<N, M, P> {
    /// None when the plant is not N × M × P.
    fn new(plant: &StateSpace) -> Option<Self> {
        if (plant.n(), plant.m(), plant.p()) != (N, M, P) {
            return None;
        }
        fn cols<const H: usize, const W: usize>(m: faer::MatRef<f64>) -> [[f64; H]; W] {
            core::array::from_fn(|j| core::array::from_fn(|i| m[(i, j)]))
        }
        Some(FixedPlant {
            a: cols(plant.a()),
            b: cols(plant.b()),
            c: cols(plant.c()),
        })
    }

    /// A x + B v with G accumulator sets.
    #[inline(always)]
    fn sum<const G: usize>(&self, x: &[f64; N], v: &[f64; M]) -> [f64; N] {
        let mut c = tiller_core::Columns::<f64, N, G>::new();
        c.add(&self.a, x);
        c.add(&self.b, v);
        c.finish()
    }
}

impl<const N: usize, const M: usize, const P: usize> PlantKernel for FixedPlant<N, M, P> {
    type X = [f64; N];
    type U = [f64; M];
    type Y = [f64; P];
    fn zeros(&self) -> ([f64; N], [f64; M], [f64; P]) {
        ([0.0; N], [0.0; M], [0.0; P])
    }
    #[inline(always)]
    fn output(&self, x: &[f64; N], y: &mut [f64; P]) {
        tiller_core::gemv_fixed(&self.c, x, y, false);
    }
    #[inline(always)]
    fn advance(&mut self, x: &[f64; N], v: &[f64; M], xn: &mut [f64; N]) {
        // gemv's accumulator sets for N rows (4 up to 4 rows, else 2): the order of
        // DynPlant's product, so both kernels give the same numbers for N <= 16.
        *xn = if N <= 4 {
            self.sum::<4>(x, v)
        } else {
            self.sum::<2>(x, v)
        };
    }
}

/// The plant input u + d(t) for the control `u` (the disturbance profile, if any).
#[inline(always)]
fn plant_input(
    sc: &Scenario,
    cur: &mut Cursor,
    t: f64,
    u: &[f64],
    d: &mut [f64],
    input: &mut [f64],
) {
    if sc.disturbances.is_none() {
        for (i, u) in input.iter_mut().zip(u) {
            *i = *u;
        }
    } else {
        sc.disturbances.fill(cur, t, d);
        for ((i, u), d) in input.iter_mut().zip(u).zip(d.iter()) {
            *i = u + d;
        }
    }
}

/// One controller sample at t: the reference, the control from the measurement, the
/// actuator limits, the divergence check, the plant input u + d and the sink. With a
/// direct feedthrough `dm` (column-major D) the output gains D (u + d): for an output-
/// feedback controller from the control it announces before reading y(k)
/// ([`Controller::control_ahead`], limited and disturbed like the real one), for a state-
/// feedback controller after its step. False when x, y or u is not finite (nothing
/// recorded).
#[inline(always)]
fn control_sample<C: Controller<f64> + ?Sized, S: Sink + ?Sized, U: Buf>(
    (t, ts): (f64, f64),
    sc: &Scenario,
    ctrl: &mut C,
    (x, y, dm): (&[f64], &mut [f64], Option<&[f64]>),
    sg: &mut Signals<U>,
    sink: &mut S,
    input: &mut [f64],
) -> bool {
    let Signals {
        cursors,
        r,
        u,
        u_prev,
        d,
        yhat,
    } = sg;
    let (u, u_prev, d) = (u.as_mut(), u_prev.as_mut(), d.as_mut());
    sc.refs.fill(&mut cursors.0, t, r);
    if !yhat.is_empty() && ctrl.output_estimate(yhat) {
        sink.estimate(yhat, ctrl.state_estimate());
    }
    if let (Some(dm), Feedback::Output) = (dm, sc.feedback) {
        // prepare() checked that the controller announces u(k) ahead of y(k).
        ctrl.control_ahead(r, u);
        if !sc.limits.is_none() {
            sc.limits.apply(u, u_prev, ts);
        }
        let mut cur = cursors.1;
        plant_input(sc, &mut cur, t, u, d, input);
        tiller_core::gemv(dm, input, y, true);
    }
    let meas: &[f64] = match sc.feedback {
        Feedback::Output => y,
        Feedback::State => x,
        Feedback::LeadingStates(k) => &x[..k],
    };
    ctrl.step(meas, r, u);
    if !(all_finite(x) & all_finite(y) & all_finite(u)) {
        return false;
    }
    if !sc.limits.is_none() {
        sc.limits.apply(u, u_prev, ts);
        u_prev.copy_from_slice(u);
    }
    plant_input(sc, &mut cursors.1, t, u, d, input);
    if let (Some(dm), Feedback::State | Feedback::LeadingStates(_)) = (dm, sc.feedback) {
        tiller_core::gemv(dm, input, y, true);
        if !all_finite(y) {
            return false;
        }
    }
    sink.sample(t, r, y, u, x);
    true
}

/// No NaN or Inf in `v`, without a branch per entry: an entry is not finite exactly when
/// its exponent bits are all ones (integer operations, which leave the floating-point
/// units to the loop's arithmetic).
#[inline(always)]
fn all_finite(v: &[f64]) -> bool {
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    v.iter()
        .fold(0u64, |acc, x| acc | u64::from(x.to_bits() & EXP == EXP))
        == 0
}

fn prepare<C: Controller<f64> + ?Sized>(
    plant: &StateSpace,
    ctrl: &C,
    sc: &Scenario,
) -> Result<Prepared, ModelError> {
    let ts = plant.ts().ok_or_else(|| {
        ModelError::Unsupported("closed_loop needs a discrete plant (discretise it first)".into())
    })?;
    let (n, m, p) = (plant.n(), plant.m(), plant.p());
    check_sizes((n, m, p), ctrl, sc)?;
    let has_d = (0..p).any(|i| (0..m).any(|j| plant.d()[(i, j)] != 0.0));
    if has_d && sc.feedback == Feedback::Output {
        let mut probe = vec![0.0; m];
        if !ctrl.control_ahead(&vec![0.0; ctrl.n_references()], &mut probe) {
            return Err(ModelError::Unsupported(
                "the plant has a direct feedthrough D != 0 and the controller's u(k) depends on y(k): an algebraic loop (use a strictly proper controller such as the LQG, or a plant without D)".into(),
            ));
        }
    }
    let rm = |a: faer::MatRef<f64>| col_major(a);
    let (g, lw, lv, q) = match &sc.noise {
        None => (Vec::new(), Vec::new(), Vec::new(), 0),
        Some(nz) => {
            if nz.g.nrows() != n || nz.lv.nrows() != p {
                return Err(ModelError::Unsupported(format!(
                    "the noise is for {} states and {} outputs, the plant has {n} and {p}",
                    nz.g.nrows(),
                    nz.lv.nrows()
                )));
            }
            (
                rm(nz.g.as_ref()),
                rm(nz.lw.as_ref()),
                rm(nz.lv.as_ref()),
                nz.g.ncols(),
            )
        }
    };
    Ok(Prepared {
        d: has_d.then(|| rm(plant.d())),
        g,
        lw,
        lv,
        q,
        ts,
    })
}

/// The entries of M column by column.
fn col_major(m: faer::MatRef<f64>) -> Vec<f64> {
    (0..m.ncols())
        .flat_map(|j| (0..m.nrows()).map(move |i| m[(i, j)]))
        .collect()
}

/// Runs a scenario of the discrete `plant` in closed loop with `ctrl`, handing each sample
/// to `sink` — a [`Trace`] to keep the run, or [`crate::metrics::RunningIndices`] to keep
/// only its indices (nothing stored: the fast path for long and Monte-Carlo runs). The
/// loop allocates nothing per sample. A NaN/Inf stops the run at that sample
/// ([`Outcome::diverged_at`]); the sink keeps what came before.
pub fn simulate<C: Controller<f64> + ?Sized, S: Sink + ?Sized>(
    plant: &StateSpace,
    ctrl: &mut C,
    sc: &Scenario,
    sink: &mut S,
) -> Result<Outcome, ModelError> {
    let pr = prepare(plant, ctrl, sc)?;
    Ok(run_loop(&pr, &mut DynPlant::new(plant), ctrl, sc, sink))
}

/// [`simulate`] with the plant's sizes fixed at compile time: N states, M inputs, P
/// outputs. The same loop, with every plant vector an array and the products unrolled;
/// with a compile-time-sized controller too ([`tiller_core::LqgFixed`],
/// [`tiller_core::StateFeedback`]) a sample is straight-line code, several times faster
/// than with run-time sizes. The same order of operations as [`simulate`], so for up to
/// 16 states (and with [`tiller_core::LqgFixed`] for n_a + m ≤ 16) the numbers are
/// [`simulate`]'s with [`tiller_core::Lqg`] bit for bit, up to the sign of an exact zero
/// (equal to rounding above, and with a direct feedthrough, where the two LQG runtimes
/// announce u(k) by different sums). An error when the plant is not N × M × P.
///
/// ```
/// use tiller::design::dlqr;
/// use tiller::linalg::diag;
/// use tiller::lti::{Domain, StateSpace};
/// use tiller::sim::{simulate_fixed, Feedback, Limits, Profile, Scenario, Trace};
/// let plant = StateSpace::new(diag(&[1.1]), diag(&[1.0]), diag(&[1.0]), diag(&[0.0]), Domain::Discrete(0.1))?;
/// let one = diag(&[1.0]);
/// let mut k = dlqr(plant.a(), plant.b(), one.as_ref(), one.as_ref()).unwrap().runtime::<1, 1>().unwrap();
/// let sc = Scenario {
///     feedback: Feedback::State,
///     x0: vec![1.0],
///     refs: Profile::none(),
///     n_steps: 100,
///     noise: None,
///     limits: Limits::none(),
///     disturbances: Profile::none(),
/// };
/// let mut tr = Trace::with_capacity((1, 1, 1, 0), 100);
/// simulate_fixed::<1, 1, 1, _, _>(&plant, &mut k, &sc, &mut tr)?;
/// assert!(tr.x[99].abs() < 1e-6);
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn simulate_fixed<
    const N: usize,
    const M: usize,
    const P: usize,
    C: Controller<f64> + ?Sized,
    S: Sink + ?Sized,
>(
    plant: &StateSpace,
    ctrl: &mut C,
    sc: &Scenario,
    sink: &mut S,
) -> Result<Outcome, ModelError> {
    let mut kern = FixedPlant::<N, M, P>::new(plant).ok_or_else(|| {
        ModelError::Unsupported(format!(
            "simulate_fixed::<{N}, {M}, {P}> was given a plant with {} states, {} inputs and {} outputs",
            plant.n(),
            plant.m(),
            plant.p()
        ))
    })?;
    let pr = prepare(plant, ctrl, sc)?;
    Ok(run_loop(&pr, &mut kern, ctrl, sc, sink))
}

/// The sample loop, in its AVX2 build when the CPU has AVX2.
fn run_loop<K: PlantKernel, C: Controller<f64> + ?Sized, S: Sink + ?Sized>(
    pr: &Prepared,
    kern: &mut K,
    ctrl: &mut C,
    sc: &Scenario,
    sink: &mut S,
) -> Outcome {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { discrete_loop_avx2(pr, kern, ctrl, sc, sink) };
    }
    discrete_loop(pr, kern, ctrl, sc, sink)
}

/// [`discrete_loop`] compiled for AVX2: the same operations in the same order (no fused
/// multiply-adds, which would round differently), on four lanes instead of two, so a run
/// is bit for bit the same on every x86-64 CPU.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn discrete_loop_avx2<K: PlantKernel, C: Controller<f64> + ?Sized, S: Sink + ?Sized>(
    pr: &Prepared,
    kern: &mut K,
    ctrl: &mut C,
    sc: &Scenario,
    sink: &mut S,
) -> Outcome {
    discrete_loop(pr, kern, ctrl, sc, sink)
}

/// The sample loop of [`simulate`] and [`simulate_fixed`].
#[inline(always)]
fn discrete_loop<K: PlantKernel, C: Controller<f64> + ?Sized, S: Sink + ?Sized>(
    pr: &Prepared,
    kern: &mut K,
    ctrl: &mut C,
    sc: &Scenario,
    sink: &mut S,
) -> Outcome {
    let nr = ctrl.n_references();
    let mut rng = sc.noise.as_ref().map(|nz| Rng::new(nz.seed));
    let (mut x, mut input, mut y) = kern.zeros();
    // The size was checked by prepare().
    x.as_mut().copy_from_slice(&sc.x0);
    let mut xn = x.clone();
    let mut sg = Signals::new(nr, input.clone());
    if sink.wants_estimates() && !ctrl.state_estimate().is_empty() {
        sg.yhat = vec![0.0; y.as_ref().len()];
    }
    let p = y.as_ref().len();
    let (mut e, mut w, mut ev) = (vec![0.0; pr.q], vec![0.0; pr.q], vec![0.0; p]);
    let gemv = tiller_core::gemv_inline::<f64>;
    for k in 0..sc.n_steps {
        let t = k as f64 * pr.ts;
        kern.output(&x, &mut y);
        if let Some(rng) = rng.as_mut() {
            ev.iter_mut().for_each(|v| *v = rng.normal());
            gemv(&pr.lv, &ev, y.as_mut(), true);
        }
        if !control_sample(
            (t, pr.ts),
            sc,
            ctrl,
            (x.as_ref(), y.as_mut(), pr.d.as_deref()),
            &mut sg,
            sink,
            input.as_mut(),
        ) {
            return Outcome {
                steps: k,
                diverged_at: Some(k),
            };
        }
        kern.advance(&x, &input, &mut xn);
        if let Some(rng) = rng.as_mut() {
            e.iter_mut().for_each(|v| *v = rng.normal());
            gemv(&pr.lw, &e, &mut w, false);
            gemv(&pr.g, &w, xn.as_mut(), true);
        }
        // A regulated state decays through the subnormal range, which is slow to compute
        // in and meaningless (see tiller_core::Real::flush_subnormal).
        for (xi, v) in x.as_mut().iter_mut().zip(xn.as_ref()) {
            *xi = tiller_core::Real::flush_subnormal(*v);
        }
    }
    Outcome {
        steps: sc.n_steps,
        diverged_at: None,
    }
}

/// Runs `n_steps` samples of the discrete `plant` in closed loop with `ctrl` from `x0`,
/// without noise, and records them ([`simulate`] with a [`Trace`]). A diverging run is an
/// error naming the sample.
///
/// ```
/// use tiller::design::dlqr;
/// use tiller::linalg::diag;
/// use tiller::lti::{Domain, StateSpace};
/// use tiller::sim::{closed_loop, Feedback, Profile};
/// let plant = StateSpace::new(diag(&[1.1]), diag(&[1.0]), diag(&[1.0]), diag(&[0.0]), Domain::Discrete(0.1))?;
/// let one = diag(&[1.0]);
/// let mut k = dlqr(plant.a(), plant.b(), one.as_ref(), one.as_ref()).unwrap().runtime::<1, 1>().unwrap();
/// let tr = closed_loop(&plant, &mut k, Feedback::State, &[1.0], &Profile::none(), 100)?;
/// assert!(tr.x[99].abs() < 1e-6); // the unstable plant is regulated to zero
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn closed_loop(
    plant: &StateSpace,
    ctrl: &mut dyn Controller<f64>,
    feedback: Feedback,
    x0: &[f64],
    refs: &Profile,
    n_steps: usize,
) -> Result<Trace, ModelError> {
    let sc = Scenario {
        feedback,
        x0: x0.to_vec(),
        refs: refs.clone(),
        n_steps,
        noise: None,
        limits: Limits::none(),
        disturbances: Profile::none(),
    };
    let dims = (plant.n(), plant.m(), plant.p(), ctrl.n_references());
    let mut tr = Trace::with_capacity(dims, n_steps);
    let out = simulate(plant, ctrl, &sc, &mut tr)?;
    if let Some(k) = out.diverged_at {
        return Err(ModelError::Numerical(format!(
            "the simulation diverged at sample {k} (t = {}): NaN/Inf in the state, output or control",
            k as f64 * plant.ts().unwrap_or(0.0)
        )));
    }
    Ok(tr)
}

/// Open-loop run of a discrete plant (MATLAB's and python-control's `lsim`): the input
/// profile `u` (m channels; steps, ramps or CSV samples, see [`Profile`]) from `x0`,
/// y(k) = C x(k) + D u(k), x(k+1) = A x(k) + B u(k), for k = 0 … N − 1 into `sink` (the
/// sink's reference is empty). Direct feedthrough D is included. A NaN/Inf stops the run
/// at that sample. A continuous plant must be sampled first: `c2d(.., ts, Method::Zoh)`
/// is exact for inputs held between samples.
pub fn lsim_with<S: Sink + ?Sized>(
    plant: &StateSpace,
    u: &Profile,
    x0: &[f64],
    n_steps: usize,
    sink: &mut S,
) -> Result<Outcome, ModelError> {
    let ts = plant.ts().ok_or_else(|| {
        ModelError::Unsupported(
            "lsim needs a discrete plant: sample it first (c2d with ZOH is exact for held inputs)"
                .into(),
        )
    })?;
    let (n, m, p) = (plant.n(), plant.m(), plant.p());
    if x0.len() != n {
        return Err(ModelError::Unsupported(format!(
            "the initial state has {} entries, the plant has {n} states",
            x0.len()
        )));
    }
    if let Some(i) = u.points.iter().position(|(_, v, _)| v.len() != m) {
        return Err(ModelError::Unsupported(format!(
            "input entry {i} has {} values, the plant has {m} inputs",
            u.points[i].1.len()
        )));
    }
    let mut ab = col_major(plant.a());
    ab.extend(col_major(plant.b()));
    let mut cd = col_major(plant.c());
    cd.extend(col_major(plant.d()));
    // z = [x(k); u(k)]: x(k+1) = [A | B] z and y(k) = [C | D] z.
    let mut z = x0.to_vec();
    z.resize(n + m, 0.0);
    let (mut xn, mut y) = (vec![0.0; n], vec![0.0; p]);
    let mut cur = Cursor::new();
    let finite = |v: &[f64]| v.iter().all(|e| e.is_finite());
    for k in 0..n_steps {
        let t = k as f64 * ts;
        u.fill(&mut cur, t, &mut z[n..]);
        tiller_core::gemv(&cd, &z, &mut y, false);
        if !(finite(&z) && finite(&y)) {
            return Ok(Outcome {
                steps: k,
                diverged_at: Some(k),
            });
        }
        sink.sample(t, &[], &y, &z[n..], &z[..n]);
        tiller_core::gemv(&ab, &z, &mut xn, false);
        for (xi, v) in z.iter_mut().zip(&xn) {
            *xi = tiller_core::Real::flush_subnormal(*v);
        }
    }
    Ok(Outcome {
        steps: n_steps,
        diverged_at: None,
    })
}

/// [`lsim_with`] into a [`Trace`]; a diverging run is an error naming the sample.
///
/// ```
/// use tiller::lti::{Domain, StateSpace};
/// use tiller::linalg::diag;
/// use tiller::sim::{lsim, Profile};
/// // y = 0.5 x + u: a biproper first-order system.
/// let g = StateSpace::new(diag(&[0.5]), diag(&[1.0]), diag(&[0.5]), diag(&[1.0]), Domain::Discrete(1.0))?;
/// let tr = lsim(&g, &Profile::steps(vec![(0.0, vec![1.0])], 1)?, &[0.0], 3)?;
/// assert_eq!(tr.y, vec![1.0, 1.5, 1.75]);
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn lsim(
    plant: &StateSpace,
    u: &Profile,
    x0: &[f64],
    n_steps: usize,
) -> Result<Trace, ModelError> {
    let mut tr = Trace::with_capacity((plant.n(), plant.m(), plant.p(), 0), n_steps);
    let out = lsim_with(plant, u, x0, n_steps, &mut tr)?;
    if let Some(k) = out.diverged_at {
        return Err(ModelError::Numerical(format!(
            "the simulation diverged at sample {k}: NaN/Inf in the state or output"
        )));
    }
    Ok(tr)
}

/// The unit-step response from input `input` (others zero) and zero state, N samples
/// (MATLAB's `step(sys, t)` for one input channel).
pub fn step_response(
    plant: &StateSpace,
    input: usize,
    n_steps: usize,
) -> Result<Trace, ModelError> {
    let u = unit_input(plant, input, "step_response")?;
    lsim(
        plant,
        &Profile::steps(vec![(0.0, u)], plant.m())?,
        &vec![0.0; plant.n()],
        n_steps,
    )
}

/// The unit-pulse response from input `input`: u(0) = 1, then zero, from zero state —
/// the Markov parameters D, CB, CAB, … (python-control's discrete `impulse_response`;
/// MATLAB's `impulse` of a discrete model is the same pulse).
pub fn impulse_response(
    plant: &StateSpace,
    input: usize,
    n_steps: usize,
) -> Result<Trace, ModelError> {
    let u = unit_input(plant, input, "impulse_response")?;
    let ts = plant
        .ts()
        .ok_or_else(|| ModelError::Unsupported("impulse_response needs a discrete plant".into()))?;
    let z = vec![0.0; plant.m()];
    let prof = Profile::steps(vec![(0.0, u), (ts, z)], plant.m())?;
    lsim(plant, &prof, &vec![0.0; plant.n()], n_steps)
}

/// The free response from x0 with zero input (MATLAB's `initial`).
pub fn initial_response(
    plant: &StateSpace,
    x0: &[f64],
    n_steps: usize,
) -> Result<Trace, ModelError> {
    lsim(plant, &Profile::none(), x0, n_steps)
}

fn unit_input(plant: &StateSpace, input: usize, what: &str) -> Result<Vec<f64>, ModelError> {
    if input >= plant.m() {
        return Err(ModelError::Unsupported(format!(
            "{what}: input {input} does not exist, the plant has {} inputs",
            plant.m()
        )));
    }
    let mut u = vec![0.0; plant.m()];
    u[input] = 1.0;
    Ok(u)
}

/// Monte-Carlo runs of one noisy scenario: the indices of every run, their mean and sample
/// standard deviation.
#[derive(Clone, Debug)]
pub struct MonteCarlo {
    /// Run i used the seed `seeds[i]`.
    pub seeds: Vec<u64>,
    /// The indices of each run.
    pub runs: Vec<crate::metrics::Indices>,
    /// Entry-wise mean over the runs.
    pub mean: crate::metrics::Indices,
    /// Entry-wise sample standard deviation (divisor N − 1).
    pub std: crate::metrics::Indices,
}

/// `runs` runs of a noisy scenario in parallel (rayon), run i with seed `noise.seed + i`,
/// each with a fresh controller from `make` and nothing stored but its indices. The runs
/// are independent, so the result does not depend on the number of threads: the same
/// seed gives the same statistics, bit for bit. A diverging run is an error naming the
/// run, its seed and the sample.
pub fn monte_carlo(
    plant: &StateSpace,
    make: &(dyn Fn() -> Box<dyn Controller<f64>> + Sync),
    sc: &Scenario,
    runs: usize,
) -> Result<MonteCarlo, ModelError> {
    monte_carlo_with(plant, make, sc, runs, &|| {})
}

/// [`monte_carlo`], calling `done` after each run finishes (from the worker thread that
/// ran it: a progress bar's tick).
pub fn monte_carlo_with(
    plant: &StateSpace,
    make: &(dyn Fn() -> Box<dyn Controller<f64>> + Sync),
    sc: &Scenario,
    runs: usize,
    done: &(dyn Fn() + Sync),
) -> Result<MonteCarlo, ModelError> {
    let run =
        |c: &mut dyn Controller<f64>, s: &Scenario, acc: &mut crate::metrics::RunningIndices| {
            simulate(plant, c, s, acc)
        };
    monte_carlo_runs((plant.m(), plant.p()), make, sc, runs, done, &run)
}

/// [`monte_carlo_with`] for a continuous (nonlinear) plant, each run by
/// [`simulate_continuous`] with the controller sampled every `ts`.
#[allow(clippy::too_many_arguments)]
pub fn monte_carlo_continuous(
    plant: &dyn ode::Plant,
    ts: f64,
    how: ode::Integrator,
    make: &(dyn Fn() -> Box<dyn Controller<f64>> + Sync),
    sc: &Scenario,
    runs: usize,
    done: &(dyn Fn() + Sync),
) -> Result<MonteCarlo, ModelError> {
    let run =
        |c: &mut dyn Controller<f64>, s: &Scenario, acc: &mut crate::metrics::RunningIndices| {
            simulate_continuous(plant, c, s, ts, how, acc)
        };
    monte_carlo_runs((plant.m(), plant.p()), make, sc, runs, done, &run)
}

/// The runs themselves, each by `run` into its own [`crate::metrics::RunningIndices`].
type McRun<'a> = dyn Fn(
        &mut dyn Controller<f64>,
        &Scenario,
        &mut crate::metrics::RunningIndices,
    ) -> Result<Outcome, ModelError>
    + Sync
    + 'a;

fn monte_carlo_runs(
    (m, p): (usize, usize),
    make: &(dyn Fn() -> Box<dyn Controller<f64>> + Sync),
    sc: &Scenario,
    runs: usize,
    done: &(dyn Fn() + Sync),
    run_one: &McRun,
) -> Result<MonteCarlo, ModelError> {
    use rayon::prelude::*;
    let noise = sc.noise.as_ref().ok_or_else(|| {
        ModelError::Unsupported(
            "Monte-Carlo runs need noise: without it every run is the same".into(),
        )
    })?;
    if runs == 0 {
        return Err(ModelError::BadParameter("runs must be at least 1".into()));
    }
    let seeds: Vec<u64> = (0..runs as u64)
        .map(|i| noise.seed.wrapping_add(i))
        .collect();
    let results: Vec<Result<crate::metrics::Indices, ModelError>> = seeds
        .par_iter()
        .map(|&seed| {
            let mut ctrl = make();
            let run = Scenario {
                noise: Some(noise.with_seed(seed)),
                ..sc.clone()
            };
            let tracking = ctrl.n_references() == p;
            let mut acc = crate::metrics::RunningIndices::new(p, m, tracking);
            let out = run_one(ctrl.as_mut(), &run, &mut acc)?;
            done();
            if let Some(k) = out.diverged_at {
                return Err(ModelError::Numerical(format!(
                    "the run with seed {seed} diverged at sample {k}"
                )));
            }
            Ok(acc.finish())
        })
        .collect();
    let runs_ok = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    let (mean, std) = crate::metrics::Indices::mean_std(&runs_ok).expect("at least one run");
    Ok(MonteCarlo {
        seeds,
        runs: runs_ok,
        mean,
        std,
    })
}

/// Closed loop of a continuous plant ([`ode::Plant`]) with a controller sampled every `ts`:
/// at t = k·Ts the controller reads y(k) = h(x(k)) (or x(k)) and r(k) and writes u(k), which
/// is held while the plant is integrated to t = (k+1)·Ts by `how`. The same time convention,
/// sinks and divergence handling as [`simulate`]. Noise enters at the samples as in the
/// discrete loop: y(k) = h(x(k)) + v(k), x(k+1) = φ(x(k), u(k)) + G w(k) with φ the flow
/// over one period (the convention of identified discrete models; the same seed gives
/// the same run).
pub fn simulate_continuous<S: Sink + ?Sized>(
    plant: &dyn ode::Plant,
    ctrl: &mut dyn Controller<f64>,
    sc: &Scenario,
    ts: f64,
    how: ode::Integrator,
    sink: &mut S,
) -> Result<Outcome, ModelError> {
    let (n, m, p) = (plant.n(), plant.m(), plant.p());
    if !(ts.is_finite() && ts > 0.0) {
        return Err(ModelError::BadParameter(format!(
            "the sample time must be positive and finite, got {ts}"
        )));
    }
    check_sizes((n, m, p), ctrl, sc)?;
    let nr = ctrl.n_references();
    // Noise as in the discrete loop, at the samples: y(k) = h(x(k)) + v(k) and
    // x(k+1) = φ(x(k), u(k)) + G w(k), φ the flow over one period.
    let noise = match &sc.noise {
        None => None,
        Some(nz) => {
            if nz.g.nrows() != n || nz.lv.nrows() != p {
                return Err(ModelError::Unsupported(format!(
                    "the noise is for {} states and {} outputs, the plant has {n} and {p}",
                    nz.g.nrows(),
                    nz.lv.nrows()
                )));
            }
            Some((
                col_major(nz.g.as_ref()),
                col_major(nz.lw.as_ref()),
                col_major(nz.lv.as_ref()),
                nz.g.ncols(),
                Rng::new(nz.seed),
            ))
        }
    };
    let mut noise = noise;
    let q = noise.as_ref().map_or(0, |nz| nz.3);
    let (mut e, mut wq, mut ev) = (vec![0.0; q], vec![0.0; q], vec![0.0; p]);
    let mut w = ode::Workspace::new(n);
    let mut x = sc.x0.clone();
    let mut y = vec![0.0; p];
    let mut sg = Signals::new(nr, vec![0.0; m]);
    if sink.wants_estimates() && !ctrl.state_estimate().is_empty() {
        sg.yhat = vec![0.0; p];
    }
    let mut input = vec![0.0; m];
    for k in 0..sc.n_steps {
        let t = k as f64 * ts;
        plant.output(&x, &mut y);
        if let Some((_, _, lv, _, rng)) = noise.as_mut() {
            ev.iter_mut().for_each(|v| *v = rng.normal());
            tiller_core::gemv(lv, &ev, &mut y, true);
        }
        if !control_sample(
            (t, ts),
            sc,
            ctrl,
            (&x, &mut y, None),
            &mut sg,
            sink,
            &mut input,
        ) {
            return Ok(Outcome {
                steps: k,
                diverged_at: Some(k),
            });
        }
        if ode::advance(plant, &mut x, &input, ts, how, &mut w).is_err() {
            // The integrator gave up inside this period: the run stops at the next sample.
            return Ok(Outcome {
                steps: k + 1,
                diverged_at: Some(k + 1),
            });
        }
        if let Some((g, lw, _, _, rng)) = noise.as_mut() {
            e.iter_mut().for_each(|v| *v = rng.normal());
            tiller_core::gemv(lw, &e, &mut wq, false);
            tiller_core::gemv(g, &wq, &mut x, true);
        }
    }
    Ok(Outcome {
        steps: sc.n_steps,
        diverged_at: None,
    })
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::linalg::diag;

    /// The AVX2 build of the sample loop must give the baseline's numbers exactly: it
    /// only widens the lanes, it never fuses or reorders an operation.
    #[test]
    fn the_avx2_loop_is_bit_for_bit_the_baseline_loop() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("no AVX2 on this CPU: only the baseline loop runs here");
            return;
        }
        let h = crate::plants::helicopter();
        let q = diag(&[1.0, 1.0, 500.0, 500.0, 500.0, 500.0]);
        let r = diag(&[1.0, 1.0]);
        let d = crate::design::lqg_velocity(&h.model, q.as_ref(), r.as_ref(), None, r.as_ref())
            .unwrap();
        let noise = Noise::new(h.gamma.clone(), &diag(&h.w_var), &diag(&h.v_var), 7).unwrap();
        let sc = Scenario {
            feedback: Feedback::Output,
            x0: vec![0.1, -0.2, 0.0, 0.0],
            refs: Profile::steps(vec![(0.0, vec![1.5, 0.4]), (75.0, vec![1.3, 0.5])], 2).unwrap(),
            n_steps: 3000,
            noise: Some(noise),
            limits: Limits::none(),
            disturbances: Profile::none(),
        };
        let run = |avx2: bool| {
            let mut c = d.runtime();
            let pr = prepare(&h.model, &c, &sc).unwrap();
            let mut kern = DynPlant::new(&h.model);
            let mut tr = Trace::with_capacity((4, 2, 2, 2), sc.n_steps);
            let out = if avx2 {
                // SAFETY: AVX2 was detected above.
                unsafe { discrete_loop_avx2(&pr, &mut kern, &mut c, &sc, &mut tr) }
            } else {
                discrete_loop(&pr, &mut kern, &mut c, &sc, &mut tr)
            };
            assert_eq!(out.steps, sc.n_steps);
            tr
        };
        let (a, b) = (run(false), run(true));
        assert!(a.y.iter().any(|v| *v != 0.0));
        assert_eq!(a.y, b.y);
        assert_eq!(a.u, b.u);
        assert_eq!(a.x, b.x);
    }
}
