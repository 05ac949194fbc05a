//! Noise, streaming indices, divergence and Monte-Carlo runs of the simulator.

use tiller::design::lqg_velocity;
use tiller::linalg::diag;
use tiller::lti::{Domain, StateSpace};
use tiller::metrics::{Indices, RunningIndices};
use tiller::plants::helicopter;
use tiller::sim::{
    Feedback, Limits, Noise, Profile, Scenario, Trace, closed_loop, monte_carlo, seeds, simulate,
};
use tiller_core::Controller;

/// A controller that always outputs zero (open loop through the closed-loop machinery).
struct Zero(usize, usize);
impl Controller<f64> for Zero {
    fn n_measurements(&self) -> usize {
        self.0
    }
    fn n_references(&self) -> usize {
        0
    }
    fn n_controls(&self) -> usize {
        self.1
    }
    fn step(&mut self, _y: &[f64], _r: &[f64], u: &mut [f64]) {
        u.fill(0.0);
    }
    fn reset(&mut self) {}
}

fn heli_scenario(noise: Option<Noise>) -> Scenario {
    Scenario {
        feedback: Feedback::Output,
        x0: vec![0.0; 4],
        refs: Profile::steps(vec![(0.0, vec![1.5, 0.4]), (75.0, vec![1.3, 0.5])], 2).unwrap(),
        n_steps: 3000,
        noise,
        limits: Limits::none(),
        disturbances: Profile::none(),
    }
}

fn heli_noise(seed: u64) -> Noise {
    let h = helicopter();
    Noise::new(h.gamma.clone(), &diag(&h.w_var), &diag(&h.v_var), seed).unwrap()
}

fn heli_runtime() -> tiller_core::Lqg<f64, Vec<f64>> {
    let h = helicopter();
    let q = diag(&[1.0, 1.0, 500.0, 500.0, 500.0, 500.0]);
    let r = diag(&[1.0, 1.0]);
    let d = lqg_velocity(&h.model, q.as_ref(), r.as_ref(), None, r.as_ref()).unwrap();
    d.runtime()
}

fn heli_controller() -> Box<dyn Controller<f64>> {
    Box::new(heli_runtime())
}

fn rel_close(a: &[f64], b: &[f64], tol: f64) {
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= tol * y.abs().max(1e-300), "{x} vs {y}");
    }
}

#[test]
fn streaming_indices_equal_the_recorded_ones() {
    let h = helicopter();
    for noise in [None, Some(heli_noise(5))] {
        let sc = heli_scenario(noise);
        let mut tr = Trace::with_capacity((4, 2, 2, 2), 3000);
        simulate(&h.model, heli_controller().as_mut(), &sc, &mut tr).unwrap();
        let mut acc = RunningIndices::new(2, 2, true);
        simulate(&h.model, heli_controller().as_mut(), &sc, &mut acc).unwrap();
        let (want, got) = (Indices::of_trace(&tr), acc.finish());
        for (g, w) in [
            (&got.ise, &want.ise),
            (&got.isu, &want.isu),
            (&got.var_e, &want.var_e),
            (&got.var_u, &want.var_u),
            (&got.iae, &want.iae),
            (&got.ise_dt, &want.ise_dt),
            (&got.itae, &want.itae),
        ] {
            rel_close(g, w, 1e-10);
        }
    }
}

#[test]
fn same_seed_same_run_bit_for_bit_and_other_seeds_differ() {
    let h = helicopter();
    let run = |seed| {
        let mut tr = Trace::with_capacity((4, 2, 2, 2), 3000);
        simulate(
            &h.model,
            heli_controller().as_mut(),
            &heli_scenario(Some(heli_noise(seed))),
            &mut tr,
        )
        .unwrap();
        tr
    };
    let (a, b, c) = (run(42), run(42), run(43));
    assert_eq!(a, b);
    assert_ne!(a.y, c.y);
    // The noise is there: the measured output differs from the nominal run.
    let nominal = closed_loop(
        &h.model,
        heli_controller().as_mut(),
        Feedback::Output,
        &[0.0; 4],
        &heli_scenario(None).refs,
        3000,
    )
    .unwrap();
    assert_ne!(a.y, nominal.y);
    assert_eq!(a.r, nominal.r);
}

#[test]
fn noise_has_the_requested_covariances() {
    // x(k+1) = G w(k), y = x + v with a zero controller: y(k) = G w(k−1) + v(k), whose
    // covariance is G W Gᵀ + V. With G = [[1, 0], [1, 1]], W = diag(4, 1), V = diag(0.25, 0):
    // var y0 = 4 + 0.25, var y1 = 4 + 1, cov = 4.
    let plant = StateSpace::new(
        diag(&[0.0, 0.0]),
        diag(&[0.0, 0.0]),
        diag(&[1.0, 1.0]),
        diag(&[0.0, 0.0]),
        Domain::Discrete(1.0),
    )
    .unwrap();
    let g = tiller::linalg::from_rows(&[vec![1.0, 0.0], vec![1.0, 1.0]]).unwrap();
    let noise = Noise::new(g, &diag(&[4.0, 1.0]), &diag(&[0.25, 0.0]), 9).unwrap();
    let n = 200_000;
    let sc = Scenario {
        feedback: Feedback::Output,
        x0: vec![0.0; 2],
        refs: Profile::none(),
        n_steps: n,
        noise: Some(noise),
        limits: Limits::none(),
        disturbances: Profile::none(),
    };
    let mut tr = Trace::with_capacity((2, 2, 2, 0), n);
    simulate(&plant, &mut Zero(2, 2), &sc, &mut tr).unwrap();
    let (y0, y1) = (tr.y_of(0), tr.y_of(1));
    let mean = |v: &[f64]| v[1..].iter().sum::<f64>() / (n - 1) as f64;
    let cov = |a: &[f64], b: &[f64]| {
        let (ma, mb) = (mean(a), mean(b));
        a[1..]
            .iter()
            .zip(&b[1..])
            .map(|(x, y)| (x - ma) * (y - mb))
            .sum::<f64>()
            / (n - 2) as f64
    };
    // Sampling error of a variance estimate: about σ² √(2/N) ≈ 0.3 % here; allow 2 %.
    assert!(
        (cov(&y0, &y0) - 4.25).abs() < 0.02 * 4.25,
        "{}",
        cov(&y0, &y0)
    );
    assert!(
        (cov(&y1, &y1) - 5.0).abs() < 0.02 * 5.0,
        "{}",
        cov(&y1, &y1)
    );
    assert!(
        (cov(&y0, &y1) - 4.0).abs() < 0.02 * 4.0,
        "{}",
        cov(&y0, &y1)
    );
    assert!(mean(&y0).abs() < 0.02);
}

#[test]
fn bad_noise_is_refused() {
    let g = diag(&[1.0, 1.0]);
    assert!(Noise::new(g.clone(), &diag(&[1.0]), &diag(&[1.0]), 0).is_err());
    let e = Noise::new(g.clone(), &diag(&[1.0, -1.0]), &diag(&[1.0]), 0).unwrap_err();
    assert!(e.to_string().contains("negative variance"), "{e}");
    let asym = tiller::linalg::from_rows(&[vec![1.0, 0.5], vec![0.0, 1.0]]).unwrap();
    let e = Noise::new(g.clone(), &asym, &diag(&[1.0]), 0).unwrap_err();
    assert!(e.to_string().contains("not symmetric"), "{e}");
    let indef = tiller::linalg::from_rows(&[vec![1.0, 2.0], vec![2.0, 1.0]]).unwrap();
    let e = Noise::new(g, &indef, &diag(&[1.0]), 0).unwrap_err();
    assert!(e.to_string().contains("not positive definite"), "{e}");
    // Noise sized for another plant.
    let h = helicopter();
    let wrong = Noise::new(diag(&[1.0, 1.0]), &diag(&[1.0, 1.0]), &diag(&[1.0, 1.0]), 0).unwrap();
    let mut acc = RunningIndices::new(2, 2, true);
    let e = simulate(
        &h.model,
        heli_controller().as_mut(),
        &heli_scenario(Some(wrong)),
        &mut acc,
    )
    .unwrap_err();
    assert!(e.to_string().contains("noise is for 2 states"), "{e}");
}

#[test]
fn a_diverging_run_stops_at_the_sample_and_keeps_what_came_before() {
    // x(k+1) = 1e100 x(k) from x0 = 1 overflows at the fourth step: x(3) = 1e300 is
    // finite, x(4) = Inf.
    let plant = StateSpace::new(
        diag(&[1e100]),
        diag(&[1.0]),
        diag(&[1.0]),
        diag(&[0.0]),
        Domain::Discrete(0.5),
    )
    .unwrap();
    let sc = Scenario {
        feedback: Feedback::Output,
        x0: vec![1.0],
        refs: Profile::none(),
        n_steps: 100,
        noise: None,
        limits: Limits::none(),
        disturbances: Profile::none(),
    };
    let mut tr = Trace::with_capacity((1, 1, 1, 0), 100);
    let out = simulate(&plant, &mut Zero(1, 1), &sc, &mut tr).unwrap();
    assert_eq!(out.diverged_at, Some(4));
    assert_eq!(tr.len(), 4);
    assert_eq!(tr.x[3], 1e300);
    let e = closed_loop(
        &plant,
        &mut Zero(1, 1),
        Feedback::Output,
        &[1.0],
        &Profile::none(),
        100,
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("diverged at sample 4 (t = 2)"),
        "{e}"
    );
}

#[test]
fn monte_carlo_is_reproducible_and_spreads() {
    let h = helicopter();
    let sc = heli_scenario(Some(heli_noise(100)));
    let a = monte_carlo(&h.model, &heli_runtime(), &sc, &seeds(100, 12), None).unwrap();
    // A runtime that has already run is reset for each run: the same statistics.
    let mut used = heli_runtime();
    let mut tr = Trace::with_capacity((4, 2, 2, 2), sc.n_steps);
    simulate(&h.model, &mut used, &sc, &mut tr).unwrap();
    let b = monte_carlo(&h.model, &used, &sc, &seeds(100, 12), None).unwrap();
    assert_eq!(a.seeds, (100..112).collect::<Vec<u64>>());
    assert_eq!(a.runs, b.runs);
    assert_eq!(a.mean, b.mean);
    // Run i is the single run with seed 100 + i.
    let mut acc = RunningIndices::new(2, 2, true);
    simulate(
        &h.model,
        heli_controller().as_mut(),
        &heli_scenario(Some(heli_noise(105))),
        &mut acc,
    )
    .unwrap();
    assert_eq!(a.runs[5], acc.finish());
    // Noise adds error energy on top of the nominal run and the runs differ.
    let mut nominal = RunningIndices::new(2, 2, true);
    simulate(
        &h.model,
        heli_controller().as_mut(),
        &heli_scenario(None),
        &mut nominal,
    )
    .unwrap();
    let nominal = nominal.finish();
    for i in 0..2 {
        assert!(a.mean.ise[i] > nominal.ise[i]);
        assert!(a.std.ise[i] > 0.0);
        let lo = a
            .runs
            .iter()
            .map(|r| r.ise[i])
            .fold(f64::INFINITY, f64::min);
        let hi = a.runs.iter().map(|r| r.ise[i]).fold(0.0, f64::max);
        assert!(lo <= a.mean.ise[i] && a.mean.ise[i] <= hi);
    }
    let e = monte_carlo(
        &h.model,
        &heli_runtime(),
        &heli_scenario(None),
        &seeds(1, 3),
        None,
    );
    assert_eq!(e.unwrap_err(), tiller::SimError::NoNoise);
    let e = monte_carlo(&h.model, &heli_runtime(), &sc, &[], None);
    assert_eq!(e.unwrap_err(), tiller::SimError::NoRuns);
}

#[test]
fn actuator_limits_and_input_disturbances() {
    let h = helicopter();
    let base = heli_scenario(None);
    let limits = Limits {
        min: Some(vec![0.0, 0.0]),
        max: Some(vec![0.5, 5.0]),
        rate: Some(vec![0.5, 10.0]),
    };
    let sc = Scenario {
        limits: limits.clone(),
        disturbances: Profile::steps(vec![(100.0, vec![0.05, -0.05])], 2).unwrap(),
        ..base.clone()
    };
    let mut tr = Trace::with_capacity((4, 2, 2, 2), 3000);
    simulate(&h.model, heli_controller().as_mut(), &sc, &mut tr).unwrap();
    let (u0, u1) = (tr.u_of(0), tr.u_of(1));
    // The recorded control is the applied one: inside the bounds, and its change per sample
    // within rate·Ts (from u(−1) = 0).
    let ts = 0.05;
    let mut prev = [0.0, 0.0];
    for k in 0..3000 {
        for (i, u) in [u0[k], u1[k]].into_iter().enumerate() {
            assert!(u >= limits.min.as_ref().unwrap()[i] && u <= limits.max.as_ref().unwrap()[i]);
            let rate = limits.rate.as_ref().unwrap()[i];
            assert!(
                (u - prev[i]).abs() <= rate * ts * (1.0 + 1e-12),
                "k={k} i={i}"
            );
            prev[i] = u;
        }
    }
    // The bound binds early (u_l wants 0.6) ...
    assert!(u0[..400].contains(&0.5));
    // ... and the velocity-form integral action still brings y to r, and rejects the input
    // disturbance: after it the control shifts by −d to keep y = r.
    let (y0, y1) = (tr.y_of(0), tr.y_of(1));
    assert!((y0[1999] - 1.3).abs() < 1e-6 && (y1[1999] - 0.5).abs() < 1e-6);
    assert!((y0[2999] - 1.3).abs() < 1e-6 && (y1[2999] - 0.5).abs() < 1e-6);
    assert!((u0[2999] - (u0[1999] - 0.05)).abs() < 1e-6);
    assert!((u1[2999] - (u1[1999] + 0.05)).abs() < 1e-6);
    // Loose limits change nothing.
    let loose = Scenario {
        limits: Limits {
            min: Some(vec![-100.0; 2]),
            max: Some(vec![100.0; 2]),
            rate: Some(vec![1e6; 2]),
        },
        ..base.clone()
    };
    let mut a = Trace::with_capacity((4, 2, 2, 2), 3000);
    let mut b = Trace::with_capacity((4, 2, 2, 2), 3000);
    simulate(&h.model, heli_controller().as_mut(), &loose, &mut a).unwrap();
    simulate(&h.model, heli_controller().as_mut(), &base, &mut b).unwrap();
    assert_eq!(a, b);
    // Bad limits and disturbances are refused, naming the problem.
    let bad = |l: Limits| Limits::validate(&l, 2).unwrap_err().to_string();
    assert!(
        bad(Limits {
            min: Some(vec![1.0, 0.0]),
            max: Some(vec![0.0, 1.0]),
            rate: None
        })
        .contains("min[0] = 1 exceeds max[0] = 0")
    );
    assert!(
        bad(Limits {
            rate: Some(vec![1.0, -1.0]),
            ..Limits::none()
        })
        .contains("rate[1] = -1 is negative")
    );
    assert!(
        bad(Limits {
            max: Some(vec![1.0]),
            ..Limits::none()
        })
        .contains("max has 1 entries, the plant has 2 inputs")
    );
    let wrong_d = Scenario {
        disturbances: Profile::steps(vec![(1.0, vec![1.0])], 1).unwrap(),
        ..base
    };
    let mut acc = RunningIndices::new(2, 2, true);
    let e = simulate(&h.model, heli_controller().as_mut(), &wrong_d, &mut acc).unwrap_err();
    assert!(
        e.to_string()
            .contains("disturbance 0 has 1 values, the plant has 2 inputs"),
        "{e}"
    );
}
