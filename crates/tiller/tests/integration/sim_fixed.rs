//! The compile-time-sized loop (`simulate_fixed`, `LqgFixed`) against the run-time-sized
//! one (`simulate`, `Lqg`): the same runs, with noise, limits, disturbances, a direct
//! feedthrough, state feedback and divergence.

use tiller::design::{LqgDesign, dlqr, lqg_velocity};
use tiller::linalg::diag;
use tiller::lti::{Domain, StateSpace};
use tiller::plants::helicopter;
use tiller::sim::{
    Feedback, Limits, Noise, Outcome, Profile, Scenario, Trace, simulate, simulate_fixed,
};

fn heli_design(model: &StateSpace) -> LqgDesign {
    let q = diag(&[1.0, 1.0, 500.0, 500.0, 500.0, 500.0]);
    let r = diag(&[1.0, 1.0]);
    lqg_velocity(model, q.as_ref(), r.as_ref(), None, r.as_ref()).unwrap()
}

/// The helicopter's scenario with noise, actuator limits and an input disturbance.
fn heli_scenario() -> Scenario {
    let h = helicopter();
    Scenario {
        feedback: Feedback::Output,
        x0: vec![0.1, -0.2, 0.0, 0.0],
        refs: Profile::steps(vec![(0.0, vec![1.5, 0.4]), (75.0, vec![1.3, 0.5])], 2).unwrap(),
        n_steps: 3000,
        noise: Some(Noise::new(h.gamma.clone(), &diag(&h.w_var), &diag(&h.v_var), 5).unwrap()),
        limits: Limits {
            min: Some(vec![0.0, 0.0]),
            max: Some(vec![0.55, 5.0]),
            rate: Some(vec![0.5, 10.0]),
        },
        disturbances: Profile::steps(vec![(100.0, vec![0.05, -0.05])], 2).unwrap(),
    }
}

fn trace(n: usize, sc: &Scenario) -> Trace {
    Trace::with_capacity((n, 2, 2, 2), sc.n_steps)
}

/// Every entry within 1e-12 relative (the fixed runtime groups its sums per block).
fn close(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
            "{what}[{k}]: {x} vs {y}"
        );
    }
}

#[test]
fn the_fixed_loop_reproduces_the_run_time_loop() {
    let h = helicopter();
    let d = heli_design(&h.model);
    let sc = heli_scenario();
    let mut want = trace(4, &sc);
    simulate(&h.model, &mut d.runtime(), &sc, &mut want).unwrap();
    // The fixed plant with the buffer runtime: the same kernel, bit for bit.
    let mut same = trace(4, &sc);
    simulate_fixed::<4, 2, 2, _, _>(&h.model, &mut d.runtime(), &sc, &mut same).unwrap();
    assert_eq!(same, want);
    // With the fixed runtime too: the same order of additions, the same numbers.
    let mut rt = d.runtime_fixed::<f64, 6, 2, 2>().unwrap();
    let mut got = trace(4, &sc);
    let out = simulate_fixed::<4, 2, 2, _, _>(&h.model, &mut rt, &sc, &mut got).unwrap();
    assert_eq!(
        out,
        Outcome {
            steps: 3000,
            diverged_at: None
        }
    );
    assert!(want.u.contains(&0.55), "the limit binds");
    assert_eq!(got, want);
    close(&got.y, &want.y, "y");
    close(&got.u, &want.u, "u");
    close(&got.x, &want.x, "x");
    close(&got.yhat, &want.yhat, "yhat");
    close(&got.xhat, &want.xhat, "xhat");
}

#[test]
fn a_direct_feedthrough_and_state_feedback_run_fixed_too() {
    // The helicopter with D ≠ 0: the LQG announces u(k) before reading y(k).
    let h = helicopter();
    let m = &h.model;
    let dm = faer::Mat::from_fn(2, 2, |i, j| 0.1 * (i + 2 * j + 1) as f64);
    let plant = StateSpace::new(
        m.a().to_owned(),
        m.b().to_owned(),
        m.c().to_owned(),
        dm,
        m.domain(),
    )
    .unwrap();
    let d = heli_design(&h.model);
    let sc = Scenario {
        noise: None,
        ..heli_scenario()
    };
    let mut want = trace(4, &sc);
    simulate(&plant, &mut d.runtime(), &sc, &mut want).unwrap();
    let mut got = trace(4, &sc);
    let mut rt = d.runtime_fixed::<f64, 6, 2, 2>().unwrap();
    simulate_fixed::<4, 2, 2, _, _>(&plant, &mut rt, &sc, &mut got).unwrap();
    close(&got.y, &want.y, "y with D");
    close(&got.u, &want.u, "u with D");

    // DLQR state feedback on the fixed loop: the same numbers bit for bit.
    let q = diag(&[1.0; 4]);
    let r = diag(&[1.0; 2]);
    let lq = dlqr(m.a(), m.b(), q.as_ref(), r.as_ref()).unwrap();
    let reg = Scenario {
        feedback: Feedback::State,
        x0: vec![0.3, -0.1, 0.2, 0.0],
        refs: Profile::none(),
        n_steps: 500,
        noise: None,
        limits: Limits::none(),
        disturbances: Profile::none(),
    };
    let dims = (4, 2, 2, 0);
    let (mut a, mut b) = (
        Trace::with_capacity(dims, 500),
        Trace::with_capacity(dims, 500),
    );
    simulate(m, &mut lq.runtime_fixed::<4, 2>().unwrap(), &reg, &mut a).unwrap();
    simulate_fixed::<4, 2, 2, _, _>(m, &mut lq.runtime_fixed::<4, 2>().unwrap(), &reg, &mut b)
        .unwrap();
    assert_eq!(a, b);
    assert!(a.x[4 * 499].abs() < 1e-6);
    // All four states as the leading four: the same run; more states than the plant's is
    // refused.
    let lead = Scenario {
        feedback: Feedback::LeadingStates(4),
        ..reg.clone()
    };
    let mut c = Trace::with_capacity(dims, 500);
    simulate(m, &mut lq.runtime_fixed::<4, 2>().unwrap(), &lead, &mut c).unwrap();
    assert_eq!(a, c);
    let err = simulate(
        m,
        &mut lq.runtime_fixed::<4, 2>().unwrap(),
        &Scenario {
            feedback: Feedback::LeadingStates(5),
            ..reg
        },
        &mut c,
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("the controller is to read the first 5 states, the plant has 4"),
        "{err}"
    );
}

#[test]
fn wrong_sizes_and_divergence() {
    let h = helicopter();
    let d = heli_design(&h.model);
    let sc = heli_scenario();
    let mut tr = trace(4, &sc);
    let err = simulate_fixed::<5, 2, 2, _, _>(&h.model, &mut d.runtime(), &sc, &mut tr)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains(
            "simulate_fixed::<5, 2, 2> was given a plant with 4 states, 2 inputs and 2 outputs"
        ),
        "{err}"
    );
    // A controller of the wrong size is refused as in simulate.
    let other = lqg_velocity(
        &StateSpace::new(
            diag(&[0.9]),
            diag(&[1.0]),
            diag(&[1.0]),
            diag(&[0.0]),
            Domain::Discrete(0.05),
        )
        .unwrap(),
        diag(&[1.0, 1.0]).as_ref(),
        diag(&[1.0]).as_ref(),
        None,
        diag(&[1.0]).as_ref(),
    )
    .unwrap();
    let mut small = other.runtime_fixed::<f64, 2, 1, 1>().unwrap();
    assert!(simulate_fixed::<4, 2, 2, _, _>(&h.model, &mut small, &sc, &mut tr).is_err());
    assert!(d.runtime_fixed::<f64, 6, 2, 1>().is_none());
    // An unstable open loop diverges: the run stops at the sample, as simulate's does.
    let unstable = StateSpace::new(
        diag(&[1e200, 1e200, 1e200, 1e200]),
        h.model.b().to_owned(),
        h.model.c().to_owned(),
        h.model.d().to_owned(),
        h.model.domain(),
    )
    .unwrap();
    let (mut a, mut b) = (trace(4, &sc), trace(4, &sc));
    let x0 = Scenario {
        noise: None,
        ..sc.clone()
    };
    let oa = simulate(&unstable, &mut d.runtime(), &x0, &mut a).unwrap();
    let mut rt = d.runtime_fixed::<f64, 6, 2, 2>().unwrap();
    let ob = simulate_fixed::<4, 2, 2, _, _>(&unstable, &mut rt, &x0, &mut b).unwrap();
    assert!(oa.diverged_at.is_some());
    assert_eq!(oa, ob);
    assert_eq!(a.len(), b.len());
}
