//! The closed loop: a plant ([`Plant`]) and a tiller-core [`Controller`] sampled together,
//! every sample handed to a [`Sink`]. One entry, [`simulate`]; [`simulate_fixed`] for a
//! plant size known at compile time that [`simulate`] does not pick itself.

use super::plant::{Buf, Delayed, DynPlant, FixedPlant, PlantKernel, col_major};
use super::{Feedback, Limits, Outcome, Plant, Scenario, ode};
use crate::error::SimError;
use crate::lti::StateSpace;
use crate::rng::Rng;
use crate::signal::{Cursor, Profile, Sink, Trace};
use tiller_core::Controller;

/// What a loop needs besides the plant's A, B, C (see [`PlantKernel`]), checked against
/// the controller and the scenario; matrices column-major (for [`tiller_core::gemv`]).
pub(super) struct Prepared {
    /// D, when nonzero.
    d: Option<Vec<f64>>,
    g: Vec<f64>,
    lw: Vec<f64>,
    lv: Vec<f64>,
    q: usize,
    ts: f64,
}

/// The controller, the initial state and the references against a plant of (n, m, p).
pub(super) fn check_sizes<C: Controller<f64> + ?Sized>(
    (n, m, p): (usize, usize, usize),
    ctrl: &C,
    sc: &Scenario,
) -> Result<(), SimError> {
    let nr = ctrl.n_references();
    let want_meas = match sc.feedback {
        Feedback::Output => p,
        Feedback::State => n,
        Feedback::LeadingStates(k) if k <= n => k,
        Feedback::LeadingStates(k) => {
            return Err(SimError::LeadingStates { k, n });
        }
    };
    if ctrl.n_measurements() != want_meas || ctrl.n_controls() != m {
        return Err(SimError::ControllerSizes {
            reads: ctrl.n_measurements(),
            writes: ctrl.n_controls(),
            gives: want_meas,
            what: if sc.feedback == Feedback::Output {
                "outputs"
            } else {
                "states"
            },
            takes: m,
        });
    }
    if !sc.x0.is_empty() && sc.x0.len() != n {
        return Err(SimError::InitialState {
            got: sc.x0.len(),
            want: n,
        });
    }
    if sc.refs.points.iter().any(|(_, r, _)| r.len() != nr) {
        return Err(SimError::ReferenceWidth { want: nr });
    }
    if let Some(i) = sc
        .disturbances
        .points
        .iter()
        .position(|(_, d, _)| d.len() != m)
    {
        return Err(SimError::DisturbanceWidth {
            entry: i,
            got: sc.disturbances.points[i].1.len(),
            want: m,
        });
    }
    sc.limits.validate(m)?;
    Ok(())
}

/// Per-sample buffers of a loop: reference, control (as applied), previous applied
/// control and disturbance.
pub(super) struct Signals<U> {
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
    pub(super) fn new(nr: usize, zero: U) -> Signals<U> {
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

/// Runs a scenario of `plant` in closed loop with `ctrl`, handing each sample to `sink` —
/// a [`Trace`] to keep the run, [`crate::metrics::RunningIndices`] to keep only its
/// indices (nothing stored: the path for long and Monte-Carlo runs), or any other
/// [`Sink`] (a CSV writer that streams the run to a file). The loop allocates nothing
/// per sample. A NaN/Inf stops the run at that sample ([`Outcome::diverged_at`]); the
/// sink keeps what came before.
///
/// The plant is a discrete LTI model (a `&StateSpace` converts), a continuous one sampled
/// exactly ([`Plant::sampled`]) or a nonlinear ODE ([`Plant::nonlinear`]). For the small
/// LTI plants of the case studies (states × inputs × outputs 1×1×1, 3×3×3, 4×2×2 and
/// 6×2×2) the loop runs with the plant's sizes fixed at compile time (its products
/// unrolled), with the same numbers bit for bit as the general loop.
///
/// Time convention: sample k is at t = k·Ts, k = 0 … N − 1. At each sample the plant's
/// output y(k) = C x(k) (or the state x(k), for state-feedback controllers) and the
/// reference r(k) go to the controller, which returns u(k); then x(k+1) = A x(k) + B u(k).
///
/// ```
/// use tiller::design::dlqr;
/// use tiller::linalg::diag;
/// use tiller::lti::{Domain, StateSpace};
/// use tiller::sim::{simulate, Feedback, Scenario, Trace};
/// let plant = StateSpace::new(diag(&[1.1]), diag(&[1.0]), diag(&[1.0]), diag(&[0.0]), Domain::Discrete(0.1))?;
/// let one = diag(&[1.0]);
/// let mut k = dlqr(plant.a(), plant.b(), one.as_ref(), one.as_ref()).unwrap().runtime();
/// let sc = Scenario::new(100).feedback(Feedback::State).x0(vec![1.0]);
/// let mut tr = Trace::with_capacity((1, 1, 1, 0), 100);
/// simulate(&plant, &mut k, &sc, &mut tr)?;
/// assert!(tr.x[99].abs() < 1e-6); // the unstable plant is regulated to zero
/// # Ok::<(), tiller::SimError>(())
/// ```
pub fn simulate<'p, C: Controller<f64> + ?Sized, S: Sink + ?Sized>(
    plant: impl Into<Plant<'p>>,
    ctrl: &mut C,
    sc: &Scenario,
    sink: &mut S,
) -> Result<Outcome, SimError> {
    run_plant(plant.into(), &mut ByRef(ctrl), sc, &mut ByRef(sink))
}

/// The engine of [`simulate`], compiled once here: the controller and the sink are called
/// through their vtables (an indirect call or two per sample, next to a sample's hundred
/// nanoseconds), so a caller's build does not compile the ten sample loops (five plant
/// kernels, each in a baseline and an AVX2 build) anew for every controller and sink it
/// uses — which made most of a clean build's time.
fn run_plant(
    plant: Plant,
    ctrl: &mut dyn Controller<f64>,
    sc: &Scenario,
    sink: &mut dyn Sink,
) -> Result<Outcome, SimError> {
    match plant {
        Plant::Lti(sys) => {
            let pr = prepare(&sys, ctrl, sc)?;
            macro_rules! fixed {
                ($n:literal, $m:literal, $p:literal) => {{
                    let mut kern = FixedPlant::<$n, $m, $p>::new(&sys).expect("sizes matched");
                    Ok(run_loop(&pr, &mut kern, ctrl, sc, sink))
                }};
            }
            if sys.has_delay() {
                let mut kern = Delayed::new(&sys, sc.n_steps);
                return Ok(run_loop(&pr, &mut kern, ctrl, sc, sink));
            }
            match (sys.n(), sys.m(), sys.p()) {
                (1, 1, 1) => fixed!(1, 1, 1),
                (3, 3, 3) => fixed!(3, 3, 3),
                (4, 2, 2) => fixed!(4, 2, 2),
                (6, 2, 2) => fixed!(6, 2, 2),
                _ => Ok(run_loop(&pr, &mut DynPlant::new(&sys), ctrl, sc, sink)),
            }
        }
        Plant::Nonlinear {
            ode,
            ts,
            integrator,
        } => continuous_loop(ode, ctrl, sc, ts, integrator, sink),
    }
}

/// A borrowed controller or sink as a sized value, so that any one (`dyn` included)
/// becomes a `&mut dyn` for [`run_plant`].
struct ByRef<'a, T: ?Sized>(&'a mut T);

/// The controller's step compiled for AVX2 (the controller's code inlined here), as it
/// was when the sample loop was instantiated for each controller: the loop runs in an
/// AVX2 build, and a controller called through a vtable would otherwise run its products
/// on two lanes instead of four. The same operations in the same order (no fused
/// multiply-adds), so the numbers are the baseline build's bit for bit.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn step_avx2<C: Controller<f64> + ?Sized>(c: &mut C, y: &[f64], r: &[f64], u: &mut [f64]) {
    c.step(y, r, u)
}

/// [`Controller::output_estimate`] in an AVX2 build (see [`step_avx2`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn output_estimate_avx2<C: Controller<f64> + ?Sized>(c: &C, yhat: &mut [f64]) -> bool {
    c.output_estimate(yhat)
}

/// True when the CPU has AVX2 (the detection is cached by the standard library).
#[inline]
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl<C: Controller<f64> + ?Sized> Controller<f64> for ByRef<'_, C> {
    #[inline]
    fn n_measurements(&self) -> usize {
        self.0.n_measurements()
    }
    #[inline]
    fn n_references(&self) -> usize {
        self.0.n_references()
    }
    #[inline]
    fn n_controls(&self) -> usize {
        self.0.n_controls()
    }
    #[inline]
    fn step(&mut self, y: &[f64], r: &[f64], u: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { step_avx2(self.0, y, r, u) };
        }
        self.0.step(y, r, u)
    }
    #[inline]
    fn reset(&mut self) {
        self.0.reset()
    }
    #[inline]
    fn state_estimate(&self) -> &[f64] {
        self.0.state_estimate()
    }
    #[inline]
    fn control_ahead(&self, r: &[f64], u: &mut [f64]) -> bool {
        self.0.control_ahead(r, u)
    }
    #[inline]
    fn output_estimate(&self, yhat: &mut [f64]) -> bool {
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { output_estimate_avx2(self.0, yhat) };
        }
        self.0.output_estimate(yhat)
    }
}

impl<S: Sink + ?Sized> Sink for ByRef<'_, S> {
    #[inline]
    fn sample(&mut self, t: f64, r: &[f64], y: &[f64], u: &[f64], x: &[f64]) {
        self.0.sample(t, r, y, u, x)
    }
    #[inline]
    fn estimate(&mut self, yhat: &[f64], xhat: &[f64]) {
        self.0.estimate(yhat, xhat)
    }
    #[inline]
    fn wants_estimates(&self) -> bool {
        self.0.wants_estimates()
    }
}

/// The loop of [`simulate`] with the general (run-time-sized) plant kernel, whatever the
/// size: the reference the fixed-size kernels are tested against.
#[doc(hidden)]
pub fn simulate_general(
    plant: &StateSpace,
    ctrl: &mut dyn Controller<f64>,
    sc: &Scenario,
    sink: &mut dyn Sink,
) -> Result<Outcome, SimError> {
    let pr = prepare(plant, ctrl, sc)?;
    if plant.has_delay() {
        return Ok(run_loop(
            &pr,
            &mut Delayed::new(plant, sc.n_steps),
            ctrl,
            sc,
            sink,
        ));
    }
    Ok(run_loop(&pr, &mut DynPlant::new(plant), ctrl, sc, sink))
}

/// The plant input u + d(t) for the control `u` (the disturbance profile, if any).
#[inline(always)]
pub(super) fn plant_input(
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
pub(super) fn control_sample<C: Controller<f64> + ?Sized, S: Sink + ?Sized, U: Buf>(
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
pub(super) fn all_finite(v: &[f64]) -> bool {
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    v.iter()
        .fold(0u64, |acc, x| acc | u64::from(x.to_bits() & EXP == EXP))
        == 0
}

pub(super) fn prepare<C: Controller<f64> + ?Sized>(
    plant: &StateSpace,
    ctrl: &C,
    sc: &Scenario,
) -> Result<Prepared, SimError> {
    let ts = plant.ts().ok_or(SimError::NotDiscrete {
        what: "a closed loop of an LTI plant",
        hint: "sample it first (Plant::sampled, or c2d)",
    })?;
    let (n, m, p) = (plant.n(), plant.m(), plant.p());
    check_sizes((n, m, p), ctrl, sc)?;
    let has_d = (0..p).any(|i| (0..m).any(|j| plant.d()[(i, j)] != 0.0));
    if has_d && plant.has_delay() {
        return Err(SimError::Delay(
            "a delayed plant with a direct feedthrough D != 0 is not simulated with delay lines: absorb_delay it first",
        ));
    }
    if plant.has_delay() && sc.feedback != Feedback::Output {
        return Err(SimError::Delay(
            "state feedback on a delayed plant reads only its rational part: absorb_delay the plant (and design on it) so the controller sees the delayed inputs as states",
        ));
    }
    if has_d && sc.feedback == Feedback::Output {
        let mut probe = vec![0.0; m];
        if !ctrl.control_ahead(&vec![0.0; ctrl.n_references()], &mut probe) {
            return Err(SimError::AlgebraicLoop);
        }
    }
    let rm = |a: faer::MatRef<f64>| col_major(a);
    let (g, lw, lv, q) = match &sc.noise {
        None => (Vec::new(), Vec::new(), Vec::new(), 0),
        Some(nz) => {
            if nz.g.nrows() != n || nz.lv.nrows() != p {
                return Err(SimError::NoiseSizes {
                    states: nz.g.nrows(),
                    outputs: nz.lv.nrows(),
                    n,
                    p,
                });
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
/// let mut k = dlqr(plant.a(), plant.b(), one.as_ref(), one.as_ref()).unwrap().runtime_fixed::<1, 1>().unwrap();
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
/// # Ok::<(), tiller::SimError>(())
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
) -> Result<Outcome, SimError> {
    if plant.has_delay() {
        return Err(SimError::Delay(
            "simulate_fixed has no delay lines: use simulate, or absorb_delay the plant",
        ));
    }
    let mut kern = FixedPlant::<N, M, P>::new(plant).ok_or(SimError::FixedSizes {
        want: (N, M, P),
        got: (plant.n(), plant.m(), plant.p()),
    })?;
    let pr = prepare(plant, ctrl, sc)?;
    Ok(run_loop(&pr, &mut kern, ctrl, sc, sink))
}

/// The sample loop, in its AVX2 build when the CPU has AVX2.
pub(super) fn run_loop<K: PlantKernel, C: Controller<f64> + ?Sized, S: Sink + ?Sized>(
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
pub(super) unsafe fn discrete_loop_avx2<
    K: PlantKernel,
    C: Controller<f64> + ?Sized,
    S: Sink + ?Sized,
>(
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
pub(super) fn discrete_loop<K: PlantKernel, C: Controller<f64> + ?Sized, S: Sink + ?Sized>(
    pr: &Prepared,
    kern: &mut K,
    ctrl: &mut C,
    sc: &Scenario,
    sink: &mut S,
) -> Outcome {
    let nr = ctrl.n_references();
    let mut rng = sc.noise.as_ref().map(|nz| Rng::new(nz.seed));
    let (mut x, mut input, mut y) = kern.zeros();
    // The size was checked by prepare() (empty: the zero state).
    if !sc.x0.is_empty() {
        x.as_mut().copy_from_slice(&sc.x0);
    }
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
/// let mut k = dlqr(plant.a(), plant.b(), one.as_ref(), one.as_ref()).unwrap().runtime_fixed::<1, 1>().unwrap();
/// let tr = closed_loop(&plant, &mut k, Feedback::State, &[1.0], &Profile::none(), 100)?;
/// assert!(tr.x[99].abs() < 1e-6); // the unstable plant is regulated to zero
/// # Ok::<(), tiller::SimError>(())
/// ```
pub fn closed_loop(
    plant: &StateSpace,
    ctrl: &mut dyn Controller<f64>,
    feedback: Feedback,
    x0: &[f64],
    refs: &Profile,
    n_steps: usize,
) -> Result<Trace, SimError> {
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
        return Err(SimError::Diverged {
            sample: k,
            t: k as f64 * plant.ts().unwrap_or(0.0),
        });
    }
    Ok(tr)
}

/// Closed loop of a continuous plant ([`ode::Plant`]) with a controller sampled every `ts`:
/// at t = k·Ts the controller reads y(k) = h(x(k)) (or x(k)) and r(k) and writes u(k), which
/// is held while the plant is integrated to t = (k+1)·Ts by `how`. The same time convention,
/// sinks and divergence handling as the discrete loop. Noise enters at the samples as in
/// the discrete loop: y(k) = h(x(k)) + v(k), x(k+1) = φ(x(k), u(k)) + G w(k) with φ the
/// flow over one period (the convention of identified discrete models; the same seed
/// gives the same run).
pub(super) fn continuous_loop<C: Controller<f64> + ?Sized, S: Sink + ?Sized>(
    plant: &dyn ode::Plant,
    ctrl: &mut C,
    sc: &Scenario,
    ts: f64,
    how: ode::Integrator,
    sink: &mut S,
) -> Result<Outcome, SimError> {
    let (n, m, p) = (plant.n(), plant.m(), plant.p());
    if !crate::lti::valid_ts(ts) {
        return Err(SimError::BadSampleTime(ts));
    }
    check_sizes((n, m, p), ctrl, sc)?;
    let nr = ctrl.n_references();
    // Noise as in the discrete loop, at the samples: y(k) = h(x(k)) + v(k) and
    // x(k+1) = φ(x(k), u(k)) + G w(k), φ the flow over one period.
    let noise = match &sc.noise {
        None => None,
        Some(nz) => {
            if nz.g.nrows() != n || nz.lv.nrows() != p {
                return Err(SimError::NoiseSizes {
                    states: nz.g.nrows(),
                    outputs: nz.lv.nrows(),
                    n,
                    p,
                });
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
    let mut x = if sc.x0.is_empty() {
        vec![0.0; n]
    } else {
        sc.x0.clone()
    };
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

/// Passes the reference through as the control: u(k) = r(k). An open loop with noise or
/// of a nonlinear plant runs through the closed-loop simulator with its inputs as the
/// "references" (and with u(k) announced ahead, a plant with D ≠ 0 has no algebraic loop).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PassThrough {
    /// Measurements it is handed (and ignores): the plant's outputs.
    pub p: usize,
    /// Inputs it passes through.
    pub m: usize,
}

impl Controller<f64> for PassThrough {
    fn n_measurements(&self) -> usize {
        self.p
    }
    fn n_references(&self) -> usize {
        self.m
    }
    fn n_controls(&self) -> usize {
        self.m
    }
    fn step(&mut self, _y: &[f64], r: &[f64], u: &mut [f64]) {
        u.copy_from_slice(r);
    }
    fn reset(&mut self) {}
    // u(k) does not read y(k): a plant with direct feedthrough has no algebraic loop.
    fn control_ahead(&self, r: &[f64], u: &mut [f64]) -> bool {
        u.copy_from_slice(r);
        true
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::linalg::diag;
    use crate::sim::{Limits, Noise};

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
