//! References and disturbances as profiles: steps, ramps and CSV samples, evaluated in a
//! run exactly as `Profile::at` evaluates them alone.

use tiller::design::dlqr;
use tiller::linalg::diag;
use tiller::lti::{Domain, StateSpace};
use tiller::sim::{Feedback, Limits, Profile, Scenario, Trace, simulate};
use tiller_core::Controller;

/// Echoes the reference as the control (to read back what the loop handed it).
struct Echo;
impl Controller<f64> for Echo {
    fn n_measurements(&self) -> usize {
        1
    }
    fn n_references(&self) -> usize {
        2
    }
    fn n_controls(&self) -> usize {
        2
    }
    fn step(&mut self, _y: &[f64], r: &[f64], u: &mut [f64]) {
        u.copy_from_slice(r);
    }
    fn reset(&mut self) {}
}

fn run(refs: Profile, n_steps: usize) -> Trace {
    let plant = StateSpace::new(
        diag(&[0.5]),
        faer::Mat::zeros(1, 2),
        diag(&[1.0]),
        faer::Mat::zeros(1, 2),
        Domain::Discrete(0.1),
    )
    .unwrap();
    let sc = Scenario {
        feedback: Feedback::Output,
        x0: vec![0.0],
        refs,
        n_steps,
        noise: None,
        limits: Limits::none(),
        disturbances: Profile::none(),
    };
    let mut tr = Trace::with_capacity((1, 2, 1, 2), n_steps);
    simulate(&plant, &mut Echo, &sc, &mut tr).unwrap();
    tr
}

#[test]
fn steps_ramps_and_holds_sample_by_sample() {
    let prof = Profile::ramps(
        vec![
            (0.25, vec![1.0, 0.0], vec![0.0, 2.0]),
            (1.0, vec![-1.0, 1.5], vec![0.0, 0.0]),
            (1.5, vec![0.0, 1.5], vec![-1.0, 0.0]),
        ],
        2,
    )
    .unwrap();
    let tr = run(prof.clone(), 30);
    for k in 0..30 {
        let t = k as f64 * 0.1;
        let want = prof.at(t);
        assert_eq!(&tr.r[2 * k..2 * k + 2], &want[..], "k = {k}");
        // Independent evaluation of the definition.
        let (a, b) = if t < 0.25 - 1e-9 {
            (0.0, 0.0)
        } else if t < 1.0 - 1e-9 {
            (1.0, 2.0 * (t - 0.25))
        } else if t < 1.5 - 1e-9 {
            (-1.0, 1.5)
        } else {
            (-(t - 1.5), 1.5)
        };
        assert!(
            (want[0] - a).abs() < 1e-12 && (want[1] - b).abs() < 1e-12,
            "t = {t}: {want:?}"
        );
    }
    assert!(!prof.is_steps());
}

#[test]
fn a_step_at_a_sample_time_lands_on_that_sample() {
    // 0.3 is not exactly 3 × 0.1 in binary; the step must still start at k = 3.
    let tr = run(Profile::steps(vec![(0.3, vec![1.0, 2.0])], 2).unwrap(), 5);
    assert_eq!(tr.r, vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 1.0, 2.0]);
}

#[test]
fn csv_samples_are_held_until_the_next() {
    let csv = "# measured set points\nt, r_pitch, r_yaw\n0, 0.5, 0\n\n0.2, 1.0, -1\n0.35, 2.0, 3\n";
    let prof = Profile::from_csv(csv, 2).unwrap();
    assert!(prof.is_steps());
    let tr = run(prof, 6);
    assert_eq!(
        tr.r,
        vec![0.5, 0.0, 0.5, 0.0, 1.0, -1.0, 1.0, -1.0, 2.0, 3.0, 2.0, 3.0]
    );
}

#[test]
fn bad_profiles_are_refused_with_the_place() {
    let err = |r: Result<Profile, tiller::SimError>| r.unwrap_err().to_string();
    assert!(
        err(Profile::steps(vec![(1.0, vec![0.0]), (1.0, vec![1.0])], 1))
            .contains("entry 1 is at t = 1, not after entry 0")
    );
    assert!(err(Profile::steps(vec![(0.0, vec![0.0, 1.0])], 1)).contains("entry 0 has 2 values"));
    assert!(err(Profile::steps(vec![(f64::NAN, vec![0.0])], 1)).contains("not finite"));
    assert!(err(Profile::from_csv("time,a\n0,1\n0.1,x\n", 1)).contains("line 3: `x`"));
    assert!(err(Profile::from_csv("a,b\n0,1\n", 1)).contains("no `t` column"));
    assert!(err(Profile::from_csv("t,a,b\n0,1,2\n", 1)).contains("2 value columns"));
    assert!(err(Profile::from_csv("t,a\n0,1,2\n", 1)).contains("line 2: 3 cells"));
    assert!(err(Profile::from_csv("t,a\n", 1)).contains("no samples"));
    assert!(
        err(Profile::from_csv("t,a\n1,0\n0.5,1\n", 1))
            .contains("line 3: t = 0.5 does not follow 1: times must strictly increase")
    );
}

#[test]
fn a_regulator_ignores_an_empty_profile() {
    let plant = StateSpace::new(
        diag(&[1.1]),
        diag(&[1.0]),
        diag(&[1.0]),
        diag(&[0.0]),
        Domain::Discrete(0.1),
    )
    .unwrap();
    let one = diag(&[1.0]);
    let mut k = dlqr(plant.a(), plant.b(), one.as_ref(), one.as_ref())
        .unwrap()
        .runtime_fixed::<1, 1>()
        .unwrap();
    let tr = tiller::sim::closed_loop(
        &plant,
        &mut k,
        Feedback::State,
        &[1.0],
        &Profile::none(),
        50,
    )
    .unwrap();
    assert!(tr.x[49].abs() < 1e-6);
}

/// A biproper 2-state, 2-input, 1-output system for the open-loop checks.
fn biproper() -> StateSpace {
    let a = faer::mat![[0.9, 0.1], [-0.2, 0.7]];
    let b = faer::mat![[1.0, 0.0], [0.5, 1.0]];
    let c = faer::mat![[1.0, -1.0]];
    let d = faer::mat![[0.25, 0.0]];
    StateSpace::new(a, b, c, d, Domain::Discrete(0.5)).unwrap()
}

#[test]
fn impulse_gives_the_markov_parameters_and_step_their_sums() {
    let g = biproper();
    let (a, b, c, d) = (
        g.a().to_owned(),
        g.b().to_owned(),
        g.c().to_owned(),
        g.d().to_owned(),
    );
    for input in 0..2 {
        let imp = tiller::sim::impulse_response(&g, input, 30).unwrap();
        let st = tiller::sim::step_response(&g, input, 30).unwrap();
        // h(0) = D, h(k) = C A^(k−1) B.
        let mut akb = b.col(input).to_owned();
        let mut sum = d[(0, input)];
        assert!((imp.y[0] - d[(0, input)]).abs() < 1e-15);
        assert!((st.y[0] - sum).abs() < 1e-15);
        for k in 1..30 {
            let h = (&c * &akb)[0];
            sum += h;
            assert!((imp.y[k] - h).abs() < 1e-13, "impulse k = {k}");
            assert!((st.y[k] - sum).abs() < 1e-12, "step k = {k}");
            akb = &a * &akb;
        }
        assert_eq!(imp.t[3], 1.5);
        assert_eq!(imp.dims.3, 0);
    }
    assert!(
        tiller::sim::step_response(&g, 2, 5)
            .unwrap_err()
            .to_string()
            .contains("input 2 does not exist")
    );
}

#[test]
fn initial_and_lsim_follow_the_state_equations() {
    let g = biproper();
    let x0 = [1.0, -2.0];
    let tr = tiller::sim::initial_response(&g, &x0, 20).unwrap();
    let mut x = faer::mat![[1.0], [-2.0]];
    for k in 0..20 {
        assert!((tr.y[k] - (g.c() * &x)[(0, 0)]).abs() < 1e-13);
        x = g.a() * &x;
    }
    // A ramp on input 1 and a step on input 0, against the recursion.
    let u = Profile::ramps(vec![(0.0, vec![1.0, 0.0], vec![0.0, 0.2])], 2).unwrap();
    let tr = tiller::sim::lsim(&g, &u, &x0, 20).unwrap();
    let mut x = faer::mat![[1.0], [-2.0]];
    for k in 0..20 {
        let uk = faer::mat![[1.0], [0.2 * 0.5 * k as f64]];
        let y = (g.c() * &x + g.d() * &uk)[(0, 0)];
        assert!((tr.y[k] - y).abs() < 1e-12, "k = {k}");
        assert!((tr.u[2 * k + 1] - uk[(1, 0)]).abs() < 1e-15);
        x = g.a() * &x + g.b() * &uk;
    }
    let cont = StateSpace::new(
        diag(&[-1.0]),
        diag(&[1.0]),
        diag(&[1.0]),
        diag(&[0.0]),
        Domain::Continuous,
    )
    .unwrap();
    assert!(
        tiller::sim::lsim(&cont, &Profile::none(), &[0.0], 3)
            .unwrap_err()
            .to_string()
            .contains("discrete")
    );
    assert!(
        tiller::sim::lsim(&g, &Profile::none(), &[0.0], 3)
            .unwrap_err()
            .to_string()
            .contains("initial state has 1")
    );
}

/// A stable plant with direct feedthrough: y = C x + D u, D ≠ 0.
fn with_feedthrough() -> StateSpace {
    let a = faer::mat![[0.9, 0.05], [0.0, 0.8]];
    let b = faer::mat![[0.0], [0.5]];
    let c = faer::mat![[1.0, 0.2]];
    let d = faer::mat![[0.05]];
    StateSpace::new(a, b, c, d, Domain::Discrete(0.1)).unwrap()
}

#[test]
fn loops_around_a_biproper_plant() {
    let g = with_feedthrough();
    // The LQG (designed on the strictly proper part) announces u(k) before reading y(k),
    // so the loop is closed exactly: every recorded y is C x + D u of the same sample.
    let strict = StateSpace::new(
        g.a().to_owned(),
        g.b().to_owned(),
        g.c().to_owned(),
        faer::Mat::zeros(1, 1),
        Domain::Discrete(0.1),
    )
    .unwrap();
    let q = diag(&[1.0, 1.0, 1.0]);
    let r = diag(&[1.0]);
    let d =
        tiller::design::lqg_velocity(&strict, q.as_ref(), r.as_ref(), None, r.as_ref()).unwrap();
    let mut rt = d.runtime();
    let refs = Profile::steps(vec![(0.0, vec![1.0])], 1).unwrap();
    let tr =
        tiller::sim::closed_loop(&g, &mut rt, Feedback::Output, &[0.0, 0.0], &refs, 600).unwrap();
    for k in 0..600 {
        let y = tr.x[2 * k] + 0.2 * tr.x[2 * k + 1] + 0.05 * tr.u[k];
        assert!(
            (tr.y[k] - y).abs() < 1e-12 * (1.0 + y.abs()),
            "k = {k}: {} vs {y}",
            tr.y[k]
        );
    }
    // Integral action removes the model mismatch D: y → r.
    assert!((tr.y[599] - 1.0).abs() < 1e-6, "{}", tr.y[599]);
    // State feedback reads x, so D only enters the recorded output.
    let one = diag(&[1.0, 1.0]);
    let mut k = dlqr(g.a(), g.b(), one.as_ref(), r.as_ref())
        .unwrap()
        .runtime_fixed::<2, 1>()
        .unwrap();
    let tr = tiller::sim::closed_loop(
        &g,
        &mut k,
        Feedback::State,
        &[1.0, -1.0],
        &Profile::none(),
        50,
    )
    .unwrap();
    for kk in 0..50 {
        let y = tr.x[2 * kk] + 0.2 * tr.x[2 * kk + 1] + 0.05 * tr.u[kk];
        assert!((tr.y[kk] - y).abs() < 1e-13, "k = {kk}");
    }
    // A controller whose u(k) reads y(k) would make an algebraic loop: refused.
    struct Prop;
    impl Controller<f64> for Prop {
        fn n_measurements(&self) -> usize {
            1
        }
        fn n_references(&self) -> usize {
            1
        }
        fn n_controls(&self) -> usize {
            1
        }
        fn step(&mut self, y: &[f64], r: &[f64], u: &mut [f64]) {
            u[0] = r[0] - y[0];
        }
        fn reset(&mut self) {}
    }
    let e = tiller::sim::closed_loop(&g, &mut Prop, Feedback::Output, &[0.0, 0.0], &refs, 5)
        .unwrap_err();
    assert!(e.to_string().contains("algebraic loop"), "{e}");
}
