//! The one simulation engine: the plant kinds behind `simulate`, the compile-time-sized
//! kernels it picks itself (bit for bit the general loop), Monte Carlo on any plant, the
//! streaming sinks, and the typed errors of the simulator and the designs.

use tiller::design::{Runtime, dlqr, lqg_velocity, lqi, lqr_sys};
use tiller::discretize::{Method, c2d};
use tiller::linalg::diag;
use tiller::lti::{Domain, StateSpace};
use tiller::plants::{Fossen3Dof, helicopter};
use tiller::signal::{CsvWriter, Sink, Tee, trace_bytes};
use tiller::sim::{
    Feedback, Limits, Noise, Plant, Profile, Scenario, Trace, monte_carlo, seeds, simulate,
    simulate_general,
};
use tiller::{DesignError, SimError};

fn heli() -> (StateSpace, Runtime, Scenario) {
    let h = helicopter();
    let q = diag(&[1.0, 1.0, 500.0, 500.0, 500.0, 500.0]);
    let r = diag(&[1.0, 1.0]);
    let d = lqg_velocity(&h.model, q.as_ref(), r.as_ref(), None, r.as_ref()).unwrap();
    let noise = Noise::new(h.gamma.clone(), &diag(&h.w_var), &diag(&h.v_var), 3).unwrap();
    let sc = Scenario::new(3000)
        .refs(Profile::steps(vec![(0.0, vec![1.5, 0.4]), (75.0, vec![1.3, 0.5])], 2).unwrap())
        .noise(noise)
        .limits(Limits {
            min: Some(vec![-0.4, -0.4]),
            max: Some(vec![0.4, 0.4]),
            rate: None,
        })
        .disturbances(Profile::steps(vec![(40.0, vec![0.02, -0.01])], 2).unwrap());
    (h.model, d.runtime().into(), sc)
}

#[test]
fn fixed_size_kernels_are_the_general_loop_bit_for_bit() {
    // 4×2×2 (helicopter LQG, noise, binding limits, a disturbance) and 3×3×3 (CyberShip I
    // DLQR from x0, where the regulated state crosses exact zeros) run on the
    // compile-time-sized kernel inside `simulate`; the general kernel must agree exactly.
    let (model, rt, sc) = heli();
    let (mut a, mut b) = (
        Trace::with_capacity((4, 2, 2, 2), 3000),
        Trace::with_capacity((4, 2, 2, 2), 3000),
    );
    simulate(&model, &mut rt.clone(), &sc, &mut a).unwrap();
    simulate_general(&model, &mut rt.clone(), &sc, &mut b).unwrap();
    assert!(a.u.iter().any(|u| u.abs() == 0.4), "the limits bind");
    assert_eq!(a, b);
    let ship = c2d(
        &Fossen3Dof::cybership1(0.0).linear_model().unwrap(),
        0.1,
        Method::Zoh,
    )
    .unwrap();
    let one = diag(&[1.0, 1.0, 1.0]);
    let k = dlqr(ship.a(), ship.b(), one.as_ref(), one.as_ref()).unwrap();
    let sc = Scenario::new(2000)
        .feedback(Feedback::State)
        .x0(vec![0.0, 0.3, 0.0]);
    let (mut a, mut b) = (
        Trace::with_capacity((3, 3, 3, 0), 2000),
        Trace::with_capacity((3, 3, 3, 0), 2000),
    );
    simulate(&ship, &mut k.runtime(), &sc, &mut a).unwrap();
    simulate_general(&ship, &mut k.runtime(), &sc, &mut b).unwrap();
    // Bit patterns, so that a −0 against a +0 counts as a difference.
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.x), bits(&b.x));
    assert_eq!(bits(&a.u), bits(&b.u));
    assert!(a.x.contains(&0.0), "x0 has exact zeros");
    // Where every product of a row is −0 (negative entries times a zero state and input)
    // each accumulator set of the compile-time kernel starts from −0 and gemv's from +0
    // (4×2×2: six columns fill all four sets); the loop's flush of subnormals maps the −0
    // to +0, so simulate still gives gemv's bits.
    let neg = StateSpace::new(
        faer::Mat::from_fn(4, 4, |_, _| -0.1),
        faer::Mat::from_fn(4, 2, |_, _| -1.0),
        faer::Mat::from_fn(2, 4, |_, _| 1.0),
        faer::Mat::zeros(2, 2),
        Domain::Discrete(0.1),
    )
    .unwrap();
    let pass = tiller::sim::PassThrough { p: 2, m: 2 };
    let (mut a, mut b) = (
        Trace::with_capacity((4, 2, 2, 2), 5),
        Trace::with_capacity((4, 2, 2, 2), 5),
    );
    simulate(&neg, &mut pass.clone(), &Scenario::new(5), &mut a).unwrap();
    simulate_general(&neg, &mut pass.clone(), &Scenario::new(5), &mut b).unwrap();
    assert_eq!(bits(&b.x), vec![0; 20], "gemv sums from +0");
    assert_eq!(bits(&a.x), bits(&b.x));
    assert_eq!(bits(&a.y), bits(&b.y));
}

#[test]
fn plants_of_every_kind_run_through_one_entry() {
    // A continuous LTI plant sampled by Plant::sampled equals c2d by ZOH run as discrete.
    let g = StateSpace::new(
        diag(&[-0.5]),
        diag(&[1.0]),
        diag(&[1.0]),
        diag(&[0.0]),
        Domain::Continuous,
    )
    .unwrap();
    let sampled = Plant::sampled(&g, 0.1).unwrap();
    assert_eq!((sampled.dims(), sampled.ts()), ((1, 1, 1), 0.1));
    let gd = c2d(&g, 0.1, Method::Zoh).unwrap();
    let one = diag(&[1.0]);
    let k = dlqr(gd.a(), gd.b(), one.as_ref(), one.as_ref()).unwrap();
    let sc = Scenario::new(50).feedback(Feedback::State).x0(vec![1.0]);
    let mut a = Trace::with_capacity((1, 1, 1, 0), 50);
    let mut b = Trace::with_capacity((1, 1, 1, 0), 50);
    simulate(&sampled, &mut k.runtime(), &sc, &mut a).unwrap();
    simulate(&gd, &mut k.runtime(), &sc, &mut b).unwrap();
    assert_eq!(a, b);
    // An empty x0 is the zero state.
    let mut z = Trace::with_capacity((1, 1, 1, 0), 50);
    simulate(
        &gd,
        &mut k.runtime(),
        &Scenario::new(50).feedback(Feedback::State),
        &mut z,
    )
    .unwrap();
    assert!(z.x.iter().all(|x| *x == 0.0));
    // Continuous models are refused by the discrete loop and by Plant::discrete, and a
    // discrete one by Plant::sampled, each naming what to do.
    let e = simulate(&g, &mut k.runtime(), &sc, &mut a).unwrap_err();
    assert!(matches!(e, SimError::NotDiscrete { .. }), "{e}");
    assert!(e.to_string().contains("sample it first"), "{e}");
    assert!(matches!(
        Plant::discrete(&g),
        Err(SimError::NotDiscrete { .. })
    ));
    assert_eq!(
        Plant::sampled(&gd, 0.1).unwrap_err(),
        SimError::NotContinuous {
            what: "Plant::sampled"
        }
    );
    // A nonlinear plant needs a positive sample time.
    let nl = Fossen3Dof::cybership1(0.0).nonlinear(false).unwrap();
    let rk4 = tiller::sim::ode::Integrator::Rk4 { substeps: 4 };
    assert_eq!(
        Plant::nonlinear(&nl, 0.0, rk4).unwrap_err(),
        SimError::BadSampleTime(0.0)
    );
    assert_eq!(Plant::nonlinear(&nl, 0.1, rk4).unwrap().dims(), (3, 3, 3));
}

#[test]
fn monte_carlo_runs_a_nonlinear_plant_from_one_runtime() {
    // The nonlinear CyberShip I under DLQR with noise: each run is the single run with its
    // seed, from a reset copy of the one runtime.
    let ship = Fossen3Dof::cybership1(0.0);
    let lin = c2d(&ship.linear_model().unwrap(), 0.1, Method::Zoh).unwrap();
    let nl = ship.nonlinear(false).unwrap();
    let one = diag(&[1.0, 1.0, 1.0]);
    let rt: Runtime = dlqr(lin.a(), lin.b(), one.as_ref(), one.as_ref())
        .unwrap()
        .runtime()
        .into();
    let noise = Noise::new(
        faer::Mat::identity(3, 3),
        &diag(&[1e-4; 3]),
        &diag(&[1e-6; 3]),
        9,
    )
    .unwrap();
    let sc = Scenario::new(300)
        .feedback(Feedback::State)
        .x0(vec![0.2, 0.0, 0.1])
        .noise(noise.clone());
    let rk4 = tiller::sim::ode::Integrator::Rk4 { substeps: 5 };
    let plant = Plant::nonlinear(&nl, 0.1, rk4).unwrap();
    let ticks = std::sync::atomic::AtomicUsize::new(0);
    let tick = || {
        ticks.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    };
    let mc = monte_carlo(&plant, &rt, &sc, &seeds(20, 4), Some(&tick)).unwrap();
    assert_eq!(ticks.into_inner(), 4);
    assert_eq!(mc.seeds, vec![20, 21, 22, 23]);
    let mut acc = tiller::metrics::RunningIndices::new(3, 3, false);
    let one_run = Scenario {
        noise: Some(noise.with_seed(22)),
        ..sc.clone()
    };
    simulate(&plant, &mut rt.clone(), &one_run, &mut acc).unwrap();
    assert_eq!(mc.runs[2], acc.finish());
    assert_ne!(mc.runs[0], mc.runs[1]);
}

#[test]
fn csv_writer_streams_what_a_trace_keeps() {
    let (model, rt, sc) = heli();
    let mut tr = Trace::with_capacity((4, 2, 2, 2), 3000);
    let mut csv = CsvWriter::new(Vec::new(), (4, 2, 2, 2), true).unwrap();
    simulate(&model, &mut rt.clone(), &sc, &mut Tee(&mut tr, &mut csv)).unwrap();
    let text = String::from_utf8(csv.finish().unwrap()).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3001);
    assert_eq!(
        lines[0],
        "t,r_0,r_1,y_0,y_1,yhat_0,yhat_1,u_0,u_1,x_0,x_1,x_2,x_3"
    );
    // Row k holds the trace's sample k, every number in its shortest round-trip form.
    for k in [0, 1, 1500, 2999] {
        let cells: Vec<f64> = lines[k + 1]
            .split(',')
            .map(|c| c.parse().unwrap())
            .collect();
        let mut want = vec![tr.t[k]];
        want.extend_from_slice(&tr.r[2 * k..2 * k + 2]);
        want.extend_from_slice(&tr.y[2 * k..2 * k + 2]);
        want.extend_from_slice(&tr.yhat[2 * k..2 * k + 2]);
        want.extend_from_slice(&tr.u[2 * k..2 * k + 2]);
        want.extend_from_slice(&tr.x[4 * k..4 * k + 4]);
        assert_eq!(cells, want, "row {k}");
    }
    // What keeping it would have cost: 13 numbers and 6 state estimates per sample.
    assert_eq!(trace_bytes((4, 2, 2, 2), 6, 3000), 3000 * 8 * 19);
    assert_eq!(trace_bytes((4, 2, 2, 2), 0, 3000), 3000 * 8 * 11);
    // A failing writer: the run goes on, the first error comes back at the end.
    struct Broken;
    impl std::io::Write for Broken {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            Err(std::io::Error::other("disk full"))
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    // The header alone fits the buffer; the rows do not.
    let mut w = CsvWriter::new(Broken, (1, 1, 1, 0), false).unwrap();
    for k in 0..10_000 {
        w.sample(k as f64, &[], &[1.0], &[2.0], &[3.0]);
    }
    assert_eq!(w.finish().err().unwrap().to_string(), "disk full");
}

#[test]
fn simulator_errors_name_the_sizes() {
    let (model, mut rt, sc) = heli();
    let mut tr = Trace::with_capacity((4, 2, 2, 2), 10);
    let bad_x0 = sc.clone().x0(vec![0.0; 3]);
    assert_eq!(
        simulate(&model, &mut rt, &bad_x0, &mut tr).unwrap_err(),
        SimError::InitialState { got: 3, want: 4 }
    );
    let bad_d = sc
        .clone()
        .disturbances(Profile::steps(vec![(0.0, vec![1.0])], 1).unwrap());
    assert_eq!(
        simulate(&model, &mut rt, &bad_d, &mut tr).unwrap_err(),
        SimError::DisturbanceWidth {
            entry: 0,
            got: 1,
            want: 2
        }
    );
    let e = simulate(
        &model,
        &mut rt,
        &sc.clone().feedback(Feedback::State),
        &mut tr,
    )
    .unwrap_err();
    assert_eq!(
        e,
        SimError::ControllerSizes {
            reads: 2,
            writes: 2,
            gives: 4,
            what: "states",
            takes: 2
        }
    );
    assert!(e.is_input_error());
    let e = Profile::from_csv("t,a\n0,1\n0.5,oops\n", 1).unwrap_err();
    assert_eq!(
        e,
        SimError::Csv(tiller::CsvError::NotNumber {
            line: 3,
            column: "a".into(),
            cell: "oops".into()
        })
    );
    assert!(
        !SimError::Diverged { sample: 3, t: 0.3 }.is_input_error(),
        "a divergence is a numerical failure"
    );
}

#[test]
fn design_errors_and_sample_times() {
    let one = diag(&[1.0]);
    let gc = StateSpace::new(
        diag(&[1.0]),
        one.clone(),
        one.clone(),
        diag(&[0.0]),
        Domain::Continuous,
    )
    .unwrap();
    let e = lqg_velocity(
        &gc,
        diag(&[1.0, 1.0]).as_ref(),
        one.as_ref(),
        None,
        one.as_ref(),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            DesignError::Domain {
                needs: "discrete",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.is_input_error());
    // lqr_sys picks the equation by the domain: the CARE here (closed-loop pole −√2).
    let k = lqr_sys(&gc, one.as_ref(), one.as_ref()).unwrap();
    assert!((k.poles[0].re + 2f64.sqrt()).abs() < 1e-12);
    // No stabilising solution is a numerical failure, reported through the design error.
    let stuck = StateSpace::new(
        diag(&[2.0]),
        diag(&[0.0]),
        one.clone(),
        diag(&[0.0]),
        Domain::Discrete(0.1),
    )
    .unwrap();
    let e = lqr_sys(&stuck, one.as_ref(), one.as_ref()).unwrap_err();
    assert!(
        matches!(e, DesignError::Riccati(_)) && !e.is_input_error(),
        "{e}"
    );
    // LQI runtimes compare sample times to a relative tolerance, as models do.
    let gd = StateSpace::new(
        diag(&[0.9]),
        one.clone(),
        one.clone(),
        diag(&[0.0]),
        Domain::Discrete(0.1),
    )
    .unwrap();
    let d = lqi(&gd, diag(&[1.0, 1.0]).as_ref(), one.as_ref()).unwrap();
    assert!(d.runtime(Some(0.1 + 1e-12)).is_ok());
    assert_eq!(
        d.runtime(Some(0.2)).unwrap_err(),
        DesignError::SampleTime { ts: 0.1, h: 0.2 }
    );
}

/// The array-backed runtimes of DLQT-I and LQI (`runtime_fixed::<LEN>`, as firmware holds
/// them) run the loop of the heap-backed ones bit for bit; any other length is refused.
#[test]
fn array_backed_tracking_runtimes_are_the_heap_ones() {
    let ship = c2d(
        &Fossen3Dof::cybership1(0.0).linear_model().unwrap(),
        0.1,
        Method::Zoh,
    )
    .unwrap();
    let i3 = diag(&[1.0; 3]);
    let refs = Profile::steps(vec![(0.0, vec![1.0, 0.5, -0.2])], 3).unwrap();
    let sc = Scenario::new(400).feedback(Feedback::State).refs(refs);
    let run = |ctrl: &mut dyn tiller_core::Controller<f64>, sc: &Scenario| {
        let mut tr = Trace::with_capacity((3, 3, 3, 3), sc.n_steps);
        simulate(&ship, ctrl, sc, &mut tr).unwrap();
        tr
    };
    let t = tiller::design::dlqt_i(&ship, i3.as_ref(), i3.as_ref()).unwrap();
    // The length is a constant expression of the sizes (tiller-core's const fn).
    const DLQTI: usize = tiller_core::Dlqti::<f64, Vec<f64>>::storage_len(3, 3, 3);
    assert_eq!(t.storage_len(), DLQTI);
    let heap = run(&mut t.runtime(), &sc);
    let fixed = run(&mut t.runtime_fixed::<DLQTI>().unwrap(), &sc);
    assert_eq!((heap.y.clone(), heap.u.clone()), (fixed.y, fixed.u));
    assert!(t.runtime_fixed::<{ DLQTI - 1 }>().is_none());
    let q = diag(&[1.0, 1.0, 1.0, 10.0, 10.0, 10.0]);
    let d = lqi(&ship, q.as_ref(), i3.as_ref()).unwrap();
    let sc = sc.feedback(Feedback::Output);
    const LQI: usize = tiller_core::Lqi::<f64, Vec<f64>>::storage_len(3, 3, 3);
    assert_eq!(d.storage_len(), LQI);
    let heap = run(&mut d.runtime(None).unwrap(), &sc);
    let fixed = run(&mut d.runtime_fixed::<LQI>(None).unwrap().unwrap(), &sc);
    assert_eq!((heap.y, heap.u), (fixed.y, fixed.u));
    assert!(d.runtime_fixed::<{ LQI + 1 }>(None).unwrap().is_none());
    assert!(matches!(
        d.runtime_fixed::<LQI>(Some(0.2)),
        Err(DesignError::SampleTime { .. })
    ));
}

/// A run's envelope holds, for each interval, the minimum and the maximum of every signal
/// of the kept trace over it (estimates included), at the interval's first and last
/// times; a run short enough is kept as it is.
#[test]
fn the_envelope_is_the_traces_minima_and_maxima_per_interval() {
    let (model, rt, sc) = heli();
    let mut full = Trace::with_capacity((4, 2, 2, 2), sc.n_steps);
    let mut env = tiller::signal::Envelope::new((4, 2, 2, 2), sc.n_steps, 100);
    simulate(&model, &mut rt.clone(), &sc, &mut Tee(&mut full, &mut env)).unwrap();
    let env = env.finish();
    assert_eq!((env.len(), env.nxhat), (200, full.nxhat));
    let bucket = 30; // 3000 samples in 100 intervals
    let check = |whole: &[f64], kept: &[f64], w: usize, what: &str| {
        for b in 0..100 {
            for j in 0..w {
                let col = (b * bucket..(b + 1) * bucket).map(|k| whole[k * w + j]);
                let lo = col.clone().fold(f64::INFINITY, f64::min);
                let hi = col.fold(f64::NEG_INFINITY, f64::max);
                assert_eq!(kept[2 * b * w + j], lo, "{what} {j} interval {b} min");
                assert_eq!(kept[(2 * b + 1) * w + j], hi, "{what} {j} interval {b} max");
            }
        }
    };
    check(&full.y, &env.y, 2, "y");
    check(&full.u, &env.u, 2, "u");
    check(&full.x, &env.x, 4, "x");
    check(&full.r, &env.r, 2, "r");
    check(&full.yhat, &env.yhat, 2, "yhat");
    check(&full.xhat, &env.xhat, full.nxhat, "xhat");
    assert_eq!(
        (env.t[0], env.t[1], env.t[2]),
        (full.t[0], full.t[29], full.t[30])
    );
    // At most 2 × buckets samples: the run itself.
    let mut small = tiller::signal::Envelope::new((4, 2, 2, 2), sc.n_steps, 1500);
    simulate(&model, &mut rt.clone(), &sc, &mut small).unwrap();
    let small = small.finish();
    assert_eq!((small.t, small.y, small.xhat), (full.t, full.y, full.xhat));
}
