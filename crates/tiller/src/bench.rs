//! Standard benchmark workloads, shared by `tiller bench` and `cargo bench`, so users can
//! compare tiller with other tools on their own machine with the same inputs.

use crate::discretize::{Method, c2d};
use crate::lti::{Domain, StateSpace};
use crate::rng::Rng;
use std::time::Instant;

/// Timing of one workload: median and minimum seconds over `reps` repetitions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Median wall time of one repetition (s).
    pub median_s: f64,
    /// Fastest repetition (s).
    pub min_s: f64,
    /// Number of timed repetitions.
    pub reps: usize,
}

/// Runs `f` once to warm up, then repeatedly until `budget_s` seconds have passed
/// (at least 5 and at most `max_reps` repetitions), and returns median and minimum.
pub fn time<F: FnMut()>(mut f: F, budget_s: f64, max_reps: usize) -> Timing {
    f();
    let start = Instant::now();
    let mut t = Vec::new();
    while t.len() < 5 || (t.len() < max_reps && start.elapsed().as_secs_f64() < budget_s) {
        let s = Instant::now();
        f();
        t.push(s.elapsed().as_secs_f64());
    }
    t.sort_by(|a, b| a.total_cmp(b));
    Timing {
        median_s: t[t.len() / 2],
        min_s: t[0],
        reps: t.len(),
    }
}

/// The c2d workload: A = randn(n, n)/√n, B = randn(n, m) with m = max(1, n/4), C = I,
/// D = 0, from seed 1 (row-major fill); discretised by ZOH at Ts = 0.1.
pub fn c2d_workload(n: usize) -> StateSpace {
    let m = (n / 4).max(1);
    let mut r = Rng::new(1);
    let a = crate::linalg::scale(1.0 / (n as f64).sqrt(), r.randn(n, n).as_ref());
    let b = r.randn(n, m);
    StateSpace::new(
        a,
        b,
        faer::Mat::identity(n, n),
        faer::Mat::zeros(n, m),
        Domain::Continuous,
    )
    .expect("workload dimensions are consistent")
}

/// One row of the c2d benchmark.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct C2dRow {
    /// States.
    pub n: usize,
    /// Inputs.
    pub m: usize,
    /// Timing.
    pub timing: Timing,
}

/// Times ZOH c2d at n = 4, 64, 256.
pub fn bench_c2d(budget_s: f64) -> Vec<C2dRow> {
    [4usize, 64, 256]
        .iter()
        .map(|&n| {
            let sys = c2d_workload(n);
            let timing = time(
                || {
                    let d = c2d(&sys, 0.1, Method::Zoh).expect("the workload discretises");
                    std::hint::black_box(d);
                },
                budget_s,
                10_000,
            );
            C2dRow {
                n,
                m: sys.m(),
                timing,
            }
        })
        .collect()
}

/// randn(n, n) scaled to spectral radius `rho`.
fn randn_with_radius(r: &mut Rng, n: usize, rho: f64) -> faer::Mat<f64> {
    let a0 = r.randn(n, n);
    let sr = crate::linalg::eigenvalues(a0.as_ref())
        .expect("a random matrix has eigenvalues")
        .iter()
        .fold(0.0f64, |acc, z| acc.max(z.norm()));
    crate::linalg::scale(rho / sr, a0.as_ref())
}

/// The dare workload: A = randn(n, n) scaled to spectral radius 1.05, B = randn(n, m) with
/// m = ⌈n/4⌉, Q = I, R = I, from seed 2 (row-major fill). The same definition as the
/// Octave/slycot figures in issue 3 (random instances, not the same numbers).
pub fn dare_workload(n: usize) -> crate::riccati::Problem {
    let m = n.div_ceil(4);
    let mut r = Rng::new(2);
    let a = randn_with_radius(&mut r, n, 1.05);
    let b = r.randn(n, m);
    crate::riccati::Problem::new(
        a.as_ref(),
        b.as_ref(),
        faer::Mat::<f64>::identity(n, n).as_ref(),
        faer::Mat::<f64>::identity(m, m).as_ref(),
    )
}

/// One row of the dare benchmark.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DareRow {
    /// States.
    pub n: usize,
    /// Inputs.
    pub m: usize,
    /// Timing of the robust DARE (solve, Newton step and verification included).
    pub timing: Timing,
    /// Relative residual of the solution.
    pub rel_residual: f64,
    /// The reported forward-error bound on X.
    pub forward_error_bound: f64,
}

/// Times the robust DARE at n = 4, 16, 64, 256.
pub fn bench_dare(budget_s: f64) -> Vec<DareRow> {
    [4usize, 16, 64, 256]
        .iter()
        .map(|&n| {
            let p = dare_workload(n);
            let o = crate::riccati::Options::default();
            let sol = crate::riccati::dare_with(&p, &o).expect("the workload is stabilisable");
            let timing = time(
                || {
                    let s = crate::riccati::dare_with(&p, &o).expect("the workload solves");
                    std::hint::black_box(s);
                },
                budget_s,
                100_000,
            );
            DareRow {
                n,
                m: p.b.ncols(),
                timing,
                rel_residual: sol.report.rel_residual,
                forward_error_bound: sol.report.forward_error_bound,
            }
        })
        .collect()
}

/// Times the helicopter case's whole LQG design (DC gain, precompensator, velocity-form
/// augmentation, DLQR and Kalman DAREs, verification) with the thesis's weights.
pub fn bench_lqg(budget_s: f64) -> Timing {
    let h = crate::plants::helicopter();
    let q = crate::linalg::diag(&[1.0, 1.0, 500.0, 500.0, 500.0, 500.0]);
    let r = crate::linalg::diag(&[1.0, 1.0]);
    time(
        || {
            let d = crate::design::lqg_velocity(&h.model, q.as_ref(), r.as_ref(), None, r.as_ref())
                .expect("the case designs");
            std::hint::black_box(d);
        },
        budget_s,
        100_000,
    )
}

/// One row of the simulation benchmark.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimRow {
    /// Plant states.
    pub n: usize,
    /// Inputs.
    pub m: usize,
    /// Outputs.
    pub p: usize,
    /// Samples per run.
    pub steps: usize,
    /// Runs per repetition (1, or the Monte-Carlo count).
    pub runs: usize,
    /// "run-time" ([`crate::sim::simulate`] with [`tiller_core::Lqg`], as the CLI runs a
    /// file) or "compile-time" ([`crate::sim::simulate_fixed`] with
    /// [`tiller_core::LqgFixed`], sizes fixed in the code).
    pub sizes: &'static str,
    /// Timing of one repetition.
    pub timing: Timing,
}

/// The closed-loop workload: a seeded random stable plant (n = 6, m = 2, p = 2, spectral
/// radius 0.9, Ts = 0.01) under its velocity-form LQG, 10⁶ samples, step references, the
/// indices accumulated on the fly ([`crate::metrics::RunningIndices`], nothing stored).
/// With `fixed`, the same loop with its sizes fixed at compile time
/// ([`crate::sim::simulate_fixed`] and [`tiller_core::LqgFixed`]); otherwise with run-time
/// sizes, as `tiller simulate` runs a file.
pub fn bench_closed_loop(budget_s: f64, fixed: bool) -> SimRow {
    let (plant, d, sc) = closed_loop_design(1_000_000);
    let (m, p) = (plant.m(), plant.p());
    let mut dynamic = d.runtime();
    let mut fixed_rt = d
        .runtime_fixed::<f64, 8, 2, 2>()
        .expect("the workload is n = 6, m = 2, p = 2");
    let timing = time(
        || {
            let mut acc = crate::metrics::RunningIndices::new(p, m, true);
            if fixed {
                tiller_core::Controller::reset(&mut fixed_rt);
                crate::sim::simulate_fixed::<6, 2, 2, _, _>(&plant, &mut fixed_rt, &sc, &mut acc)
            } else {
                tiller_core::Controller::reset(&mut dynamic);
                crate::sim::simulate(&plant, &mut dynamic, &sc, &mut acc)
            }
            .expect("the loop runs");
            std::hint::black_box(acc.finish());
        },
        budget_s,
        50,
    );
    SimRow {
        n: plant.n(),
        m,
        p,
        steps: sc.n_steps,
        runs: 1,
        sizes: if fixed { "compile-time" } else { "run-time" },
        timing,
    }
}

/// The parts of [`bench_closed_loop`]'s workload with `steps` samples: the plant, its LQG
/// runtime and the scenario (for profiling the loop with other sinks).
pub fn closed_loop_workload(
    steps: usize,
) -> (
    StateSpace,
    tiller_core::Lqg<f64, Vec<f64>>,
    crate::sim::Scenario,
) {
    let (plant, d, sc) = closed_loop_design(steps);
    (plant, d.runtime(), sc)
}

/// [`closed_loop_workload`] with the design itself (for either runtime).
pub fn closed_loop_design(
    steps: usize,
) -> (StateSpace, crate::design::LqgDesign, crate::sim::Scenario) {
    let (n, m, p) = (6, 2, 2);
    let mut r = Rng::new(3);
    let a = randn_with_radius(&mut r, n, 0.9);
    let plant = StateSpace::new(
        a,
        r.randn(n, m),
        r.randn(p, n),
        faer::Mat::zeros(p, m),
        Domain::Discrete(0.01),
    )
    .expect("workload dimensions are consistent");
    let q = faer::Mat::<f64>::identity(n + p, n + p);
    let rr = faer::Mat::<f64>::identity(m, m);
    let d = crate::design::lqg_velocity(&plant, q.as_ref(), rr.as_ref(), None, rr.as_ref())
        .expect("the workload designs");
    let sc = crate::sim::Scenario {
        feedback: crate::sim::Feedback::Output,
        x0: vec![0.0; n],
        refs: crate::sim::Profile::steps(vec![(0.0, vec![1.0, -0.5])], p).expect("two references"),
        n_steps: steps,
        noise: None,
        limits: crate::sim::Limits::none(),
        disturbances: crate::sim::Profile::none(),
    };
    (plant, d, sc)
}

/// The Monte-Carlo workload: 100 noisy runs of the helicopter LQG experiment (3000 samples
/// each, the case study's references, process noise through Γ and measurement noise with
/// the identified variances), in parallel over the available cores.
pub fn bench_monte_carlo(budget_s: f64) -> SimRow {
    let h = crate::plants::helicopter();
    let q = crate::linalg::diag(&[1.0, 1.0, 500.0, 500.0, 500.0, 500.0]);
    let rr = crate::linalg::diag(&[1.0, 1.0]);
    let d = crate::design::lqg_velocity(&h.model, q.as_ref(), rr.as_ref(), None, rr.as_ref())
        .expect("the case study designs");
    let noise = crate::sim::Noise::new(
        h.gamma.clone(),
        &crate::linalg::diag(&h.w_var),
        &crate::linalg::diag(&h.v_var),
        1,
    )
    .expect("the case study's variances are valid");
    let (runs, steps) = (100, 3000);
    let sc = crate::sim::Scenario {
        feedback: crate::sim::Feedback::Output,
        x0: vec![0.0; 4],
        refs: crate::sim::Profile::steps(vec![(0.0, vec![1.5, 0.4]), (75.0, vec![1.3, 0.5])], 2)
            .expect("two references"),
        n_steps: steps,
        noise: Some(noise),
        limits: crate::sim::Limits::none(),
        disturbances: crate::sim::Profile::none(),
    };
    let rt = d.runtime();
    let seeds = crate::sim::seeds(1, runs);
    let timing = time(
        || {
            let mc =
                crate::sim::monte_carlo(&h.model, &rt, &sc, &seeds, None).expect("the runs run");
            std::hint::black_box(mc);
        },
        budget_s,
        20,
    );
    SimRow {
        n: 4,
        m: 2,
        p: 2,
        steps,
        runs,
        sizes: "run-time",
        timing,
    }
}

/// The nonlinear workload: the nonlinear CyberShip I dynamics (x_g = 0.04 m, full Coriolis,
/// three states ν; `kinematics` adds η = [x, y, ψ]) integrated by RK4 for 10⁵ steps of
/// 10 ms under constant forces.
pub fn bench_nonlinear(budget_s: f64, kinematics: bool) -> SimRow {
    use crate::sim::ode::{Plant, Workspace, rk4_step};
    let ship = crate::plants::Fossen3Dof::cybership1(0.04)
        .nonlinear(kinematics)
        .expect("the CyberShip I parameters are valid");
    let steps = 100_000;
    let tau = [2.0, 0.5, 0.2];
    let mut w = Workspace::new(ship.n());
    let timing = time(
        || {
            let mut x = [0.0; 6];
            let x = &mut x[..ship.n()];
            for _ in 0..steps {
                rk4_step(&ship, x, &tau, 0.01, &mut w);
            }
            std::hint::black_box(x);
        },
        budget_s,
        200,
    );
    SimRow {
        n: ship.n(),
        m: 3,
        p: 3,
        steps,
        runs: 1,
        sizes: "run-time",
        timing,
    }
}

/// The identification workload: `samples` of a 4th-order ARX system (poles 0.9, 0.8,
/// 0.7 ± 0.2i, B = 1 + 0.5 q⁻¹ + 0.25 q⁻² + 0.125 q⁻³, nk = 1) driven by a PRBS of
/// order 15 held 3 samples, white equation noise of standard deviation 0.1 (seed 3).
pub fn ident_workload(samples: usize) -> crate::ident::IdData {
    let u = crate::ident::signal::prbs(15, 3, (-1.0, 1.0), samples).expect("valid PRBS");
    // A(q) = (1 − 0.9q⁻¹)(1 − 0.8q⁻¹)(1 − 1.4q⁻¹ + 0.53q⁻²).
    let a = [-3.1, 3.63, -1.909, 0.3816];
    let b = [1.0, 0.5, 0.25, 0.125];
    let mut r = Rng::new(3);
    let mut y = vec![0.0; samples];
    for k in 0..samples {
        let mut v = 0.1 * r.normal();
        for (i, ai) in a.iter().enumerate() {
            if k > i {
                v -= ai * y[k - i - 1];
            }
        }
        for (i, bi) in b.iter().enumerate() {
            if k > i {
                v += bi * u[k - i - 1];
            }
        }
        y[k] = v;
    }
    crate::ident::IdData::new(0.01, vec![u], vec![y]).expect("consistent workload")
}

/// One row of the identification benchmark.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdentRow {
    /// Samples.
    pub samples: usize,
    /// Parameters.
    pub params: usize,
    /// Timing.
    pub timing: Timing,
}

/// Times batch least-squares ARX(4, 4, 1) on 10⁶ samples of [`ident_workload`].
pub fn bench_arx(budget_s: f64) -> IdentRow {
    let d = ident_workload(1_000_000);
    let o = crate::ident::ArxOrders::new(4, 4, 1);
    let timing = time(
        || {
            std::hint::black_box(crate::ident::arx(&d, o).expect("the workload identifies"));
        },
        budget_s,
        1000,
    );
    IdentRow {
        samples: d.len(),
        params: 8,
        timing,
    }
}

/// Times recursive least squares (λ = 0.999) of ARX(5, 5, 1), 10 parameters, over 10⁶
/// samples of [`ident_workload`].
pub fn bench_rls(budget_s: f64) -> IdentRow {
    let d = ident_workload(1_000_000);
    let o = crate::ident::ArxOrders::new(5, 5, 1);
    let opts = crate::ident::RlsOptions {
        lambda: 0.999,
        ..Default::default()
    };
    let timing = time(
        || {
            let r = crate::ident::rls(&d, o, opts, |_, _| {}).expect("the workload identifies");
            std::hint::black_box(r);
        },
        budget_s,
        1000,
    );
    IdentRow {
        samples: d.len(),
        params: 10,
        timing,
    }
}

/// One row of the PID grid benchmark.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridRow {
    /// Grid points (closed-loop step responses).
    pub points: usize,
    /// Samples per response.
    pub samples: usize,
    /// Timing.
    pub timing: Timing,
}

/// Times the angular bench's grid search: K (s + a)²/s on K = 1:0.2:3, a = 0.5:0.1:2
/// (176 points), each a 30 s closed-loop unit step sampled every 0.01 s.
pub fn bench_pid_grid(budget_s: f64) -> GridRow {
    use crate::design::{Criterion, GridRange, LoopOptions, Specs, grid_k_a};
    let g = crate::plants::Fopdt::new(0.6365, 3.7412, 0.85).expect("valid plant");
    let specs = Specs {
        max_overshoot: Some(30.0),
        max_settling_time: Some(11.0),
        ..Specs::default()
    };
    let o = LoopOptions {
        ts: 0.01,
        ..LoopOptions::default()
    };
    let k = GridRange {
        from: 1.0,
        to: 3.0,
        step: 0.2,
    };
    let a = GridRange {
        from: 0.5,
        to: 2.0,
        step: 0.1,
    };
    let mut points = 0;
    let timing = time(
        || {
            let r = grid_k_a(&g, k, a, &specs, Criterion::Iae, &o).expect("the grid evaluates");
            points = r.points;
            std::hint::black_box(r);
        },
        budget_s,
        1000,
    );
    GridRow {
        points,
        samples: 3001,
        timing,
    }
}

/// One row of the frame codec benchmark.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameRow {
    /// Reals in the payload.
    pub values: usize,
    /// Bytes on the wire per frame.
    pub wire_bytes: usize,
    /// One encode + decode (the timing of a batch of 1000, divided).
    pub timing: Timing,
}

/// `frame_roundtrip`: a MEASURE of six f64 values (y and r of a 3-output loop) built,
/// COBS-framed with its CRC, and decoded byte by byte by a [`tiller_core::frame::Decoder`]
/// back into six values, 1000 times per repetition.
pub fn bench_frame_roundtrip(budget_s: f64) -> FrameRow {
    use tiller_core::frame::{Decoder, Format, MsgType, encode_frame, measure_payload, read_reals};
    const BATCH: usize = 1000;
    let (y, r) = ([0.1, -0.2, 0.3], [1.0, 0.5, -0.25]);
    let mut payload = [0u8; 64];
    let mut wire = [0u8; 80];
    let mut dec = Decoder::<128>::new();
    let mut one = |k: u32| {
        let n = measure_payload(Format::F64, k, &y, &r, &mut payload).expect("fits");
        let len = encode_frame(MsgType::Measure, k as u16, &payload[..n], &mut wire).expect("fits");
        let mut back = [0.0f64; 6];
        for &b in &wire[..len] {
            if let Some(Ok(f)) = dec.push(b) {
                let kk = read_reals(Format::F64, f.payload, &mut back).expect("six values");
                std::hint::black_box((kk, back));
            }
        }
    };
    let mut k = 0u32;
    let t = time(
        || {
            for _ in 0..BATCH {
                one(std::hint::black_box(k));
                k = k.wrapping_add(1);
            }
        },
        budget_s,
        10_000,
    );
    let per = |x: f64| x / BATCH as f64;
    FrameRow {
        values: 6,
        wire_bytes: {
            let n = measure_payload(Format::F64, 0, &y, &r, &mut payload).expect("fits");
            encode_frame(MsgType::Measure, 0, &payload[..n], &mut wire).expect("fits")
        },
        timing: Timing {
            median_s: per(t.median_s),
            min_s: per(t.min_s),
            reps: t.reps,
        },
    }
}

/// One row of a tiller-core step benchmark.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRow {
    /// The runtime's states (augmented states for the LQG).
    pub states: usize,
    /// Its controls.
    pub controls: usize,
    /// One step (the timing of a batch of 10 000, divided).
    pub timing: Timing,
}

/// Times `steps` calls of `ctrl.step` on measurements and references that change every
/// sample (so nothing is hoisted), per call.
fn time_steps<C: tiller_core::Controller<f64>>(ctrl: &mut C, budget_s: f64) -> Timing {
    const BATCH: usize = 10_000;
    let (ny, nr, nu) = (
        ctrl.n_measurements(),
        ctrl.n_references(),
        ctrl.n_controls(),
    );
    let mut y = vec![0.0; ny];
    let r: Vec<f64> = (0..nr).map(|i| 0.5 + i as f64).collect();
    let mut u = vec![0.0; nu];
    let t = time(
        || {
            for k in 0..BATCH {
                // A bounded, varying measurement: the loop's output stays finite.
                let s = (k % 64) as f64 * 0.01;
                for (i, v) in y.iter_mut().enumerate() {
                    *v = s + i as f64 * 0.001;
                }
                ctrl.step(std::hint::black_box(&y), std::hint::black_box(&r), &mut u);
                std::hint::black_box(&u);
            }
        },
        budget_s,
        10_000,
    );
    let per = |x: f64| x / BATCH as f64;
    Timing {
        median_s: per(t.median_s),
        min_s: per(t.min_s),
        reps: t.reps,
    }
}

/// `core_lqg_step`: one step of the tiller-core velocity-form LQG (the run-time-sized
/// `Lqg`, as the host and the device emulator run it) of [`closed_loop_design`]'s plant,
/// n = 6 (8 augmented states), m = p = 2.
pub fn bench_core_lqg_step(budget_s: f64) -> StepRow {
    let (_, d, _) = closed_loop_design(1);
    let mut rt = d.runtime();
    StepRow {
        states: d.aa.nrows(),
        controls: d.ba.ncols(),
        timing: time_steps(&mut rt, budget_s),
    }
}

/// `core_dlqti_step`: one step of the tiller-core DLQT-I of CyberShip I (x_g = 0, ZOH at
/// 0.1 s, Q = R = I), n = 3, m = p = 3.
pub fn bench_core_dlqti_step(budget_s: f64) -> StepRow {
    let sys = crate::plants::Fossen3Dof::cybership1(0.0)
        .linear_model()
        .expect("the vessel's model");
    let sys = crate::discretize::c2d(&sys, 0.1, crate::discretize::Method::Zoh)
        .expect("the vessel discretises");
    let i3 = faer::Mat::<f64>::identity(3, 3);
    let d = crate::design::dlqt_i(&sys, i3.as_ref(), i3.as_ref()).expect("the case designs");
    let mut rt = d.runtime();
    StepRow {
        states: 3,
        controls: 3,
        timing: time_steps(&mut rt, budget_s),
    }
}
