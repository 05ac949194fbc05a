//! The nonlinear CyberShip I model and the ODE integrators.

use tiller::discretize::{Method, c2d};
use tiller::plants::Fossen3Dof;
use tiller::sim::ode::{Integrator, Plant, Workspace, advance};
use tiller::sim::{Feedback, Limits, Plant as SimPlant, Profile, Scenario, Trace, simulate};
use tiller_core::Controller;

/// Piecewise-constant open-loop forces: (from t, τ) pairs, sampled like a controller.
struct Schedule {
    pts: Vec<(f64, [f64; 3])>,
    k: usize,
    ts: f64,
    nmeas: usize,
}
impl Controller<f64> for Schedule {
    fn n_measurements(&self) -> usize {
        self.nmeas
    }
    fn n_references(&self) -> usize {
        0
    }
    fn n_controls(&self) -> usize {
        3
    }
    fn step(&mut self, _y: &[f64], _r: &[f64], u: &mut [f64]) {
        let t = self.k as f64 * self.ts;
        let tau = self
            .pts
            .iter()
            .rev()
            .find(|(t0, _)| *t0 <= t + 1e-9)
            .map_or([0.0; 3], |p| p.1);
        u.copy_from_slice(&tau);
        self.k += 1;
    }
    fn reset(&mut self) {
        self.k = 0;
    }
}

fn manoeuvre(scale: f64, nmeas: usize) -> Schedule {
    Schedule {
        pts: vec![
            (0.0, [2.0 * scale, 0.5 * scale, 0.2 * scale]),
            (5.0, [1.0 * scale, -0.5 * scale, -0.1 * scale]),
            (12.0, [0.5 * scale, 0.2 * scale, 0.3 * scale]),
        ],
        k: 0,
        ts: 0.1,
        nmeas,
    }
}

fn open_loop(plant: &dyn Plant, scale: f64, how: Integrator, secs: f64) -> Trace {
    let n = plant.n();
    let steps = (secs / 0.1).round() as usize + 1;
    let sc = Scenario {
        feedback: Feedback::Output,
        x0: vec![0.0; n],
        refs: Profile::none(),
        n_steps: steps,
        noise: None,
        limits: Limits::none(),
        disturbances: Profile::none(),
    };
    let mut tr = Trace::with_capacity((n, 3, 3, 0), steps);
    let out = simulate(
        SimPlant::Nonlinear {
            ode: plant,
            ts: 0.1,
            integrator: how,
        },
        &mut manoeuvre(scale, 3),
        &sc,
        &mut tr,
    )
    .unwrap();
    assert_eq!(out.diverged_at, None);
    tr
}

const RK4: Integrator = Integrator::Rk4 { substeps: 10 };

#[test]
fn nonlinear_and_linear_responses_agree_to_first_order() {
    // The difference between the nonlinear response and the (exactly discretised) linear one
    // scales with the amplitude squared: halving the forces quarters it.
    for xg in [0.0, 0.04] {
        let ship = Fossen3Dof::cybership1(xg);
        let nl = ship.nonlinear(false).unwrap();
        let lin = c2d(&ship.linear_model().unwrap(), 0.1, Method::Zoh).unwrap();
        let diff = |scale: f64| {
            let a = open_loop(&nl, scale, RK4, 20.0);
            let sc = Scenario {
                feedback: Feedback::Output,
                x0: vec![0.0; 3],
                refs: Profile::none(),
                n_steps: a.len(),
                noise: None,
                limits: Limits::none(),
                disturbances: Profile::none(),
            };
            let mut b = Trace::with_capacity((3, 3, 3, 0), a.len());
            simulate(&lin, &mut manoeuvre(scale, 3), &sc, &mut b).unwrap();
            let peak = b.y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let d =
                a.y.iter()
                    .zip(&b.y)
                    .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            (d, peak)
        };
        let (d1, p1) = diff(0.1);
        let (d2, _) = diff(0.05);
        let (d3, _) = diff(0.025);
        // Second order: ratios near 4, and the difference small against the response.
        for (hi, lo) in [(d1, d2), (d2, d3)] {
            let ratio = hi / lo;
            assert!(
                (3.7..4.3).contains(&ratio),
                "xg = {xg}: ratio {ratio} ({hi:e} / {lo:e})"
            );
        }
        assert!(d1 < 0.05 * p1, "xg = {xg}: {d1} vs peak {p1}");
        assert!(d1 > 0.0);
    }
}

#[test]
fn rk4_and_dormand_prince_agree_on_a_20_s_manoeuvre() {
    let ship = Fossen3Dof::cybership1(0.04);
    for kin in [false, true] {
        let nl = ship.nonlinear(kin).unwrap();
        let a = open_loop(&nl, 1.0, Integrator::Rk4 { substeps: 100 }, 20.0);
        let b = open_loop(
            &nl,
            1.0,
            Integrator::DormandPrince {
                rtol: 1e-12,
                atol: 1e-13,
            },
            20.0,
        );
        let d =
            a.x.iter()
                .zip(&b.x)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        let scale = a.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            d <= 1e-8 * scale.max(1.0),
            "kinematics {kin}: max diff {d:e}"
        );
        assert!(scale > 0.1, "the manoeuvre moves the ship: {scale}");
    }
}

#[test]
fn coriolis_conserves_kinetic_energy_without_damping() {
    // C(ν) is skew-symmetric, so with D = 0 and τ = 0 the energy ½ νᵀ M ν is constant.
    let mut ship = Fossen3Dof::cybership1(0.04);
    ship.x_u = 0.0;
    ship.y_v = 0.0;
    ship.n_r = 0.0;
    let nl = ship.nonlinear(false).unwrap();
    let m = ship.mass_matrix();
    let energy = |x: &[f64]| {
        let mut e = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                e += 0.5 * x[i] * m[(i, j)] * x[j];
            }
        }
        e
    };
    let mut x = vec![0.8, -0.3, 0.5];
    let e0 = energy(&x);
    let mut w = Workspace::new(3);
    for _ in 0..200 {
        advance(
            &nl,
            &mut x,
            &[0.0; 3],
            0.1,
            Integrator::DormandPrince {
                rtol: 1e-12,
                atol: 1e-14,
            },
            &mut w,
        )
        .unwrap();
    }
    assert!(
        (energy(&x) - e0).abs() <= 1e-9 * e0,
        "{} vs {e0}",
        energy(&x)
    );
    // The motion is not trivial: the Coriolis terms exchange energy between the axes.
    assert!((x[0] - 0.8).abs() > 1e-3);
}

#[test]
fn kinematics_integrate_the_heading_and_position() {
    // Pure surge at constant speed with r = 0: x = u t, ψ constant. With a constant yaw
    // rate only (no translation): ψ = r t.
    let ship = Fossen3Dof::cybership1(0.0);
    let nl = ship.nonlinear(true).unwrap();
    let mut dx = [0.0; 6];
    nl.deriv(
        &[0.5, 0.0, 0.0, 1.0, 2.0, std::f64::consts::FRAC_PI_2],
        &[2.0, 0.0, 0.0],
        &mut dx,
    );
    // Heading 90°: surge moves the ship along +y; X_u u = -2 balances τ = 2.
    assert!(dx[3].abs() < 1e-15 && (dx[4] - 0.5).abs() < 1e-15 && dx[5] == 0.0);
    assert!(dx[0].abs() < 1e-15);
    let mut x = vec![0.0, 0.0, 0.2, 0.0, 0.0, 0.0];
    let mut w = Workspace::new(6);
    // τ_r = −N_r r = 0.2 keeps r = 0.2 against the damping (no coupling when u = v = 0).
    for _ in 0..50 {
        advance(
            &nl,
            &mut x,
            &[0.0, 0.0, 0.2],
            0.1,
            Integrator::Rk4 { substeps: 4 },
            &mut w,
        )
        .unwrap();
    }
    assert!(
        (x[2] - 0.2).abs() < 1e-12 && (x[5] - 1.0).abs() < 1e-10,
        "{x:?}"
    );
    assert!(
        ship.nonlinear(false)
            .unwrap()
            .with_quadratic_damping([1.0, 0.0, 0.0])
            .is_err()
    );
}

#[test]
fn continuous_loop_checks_sizes() {
    let nl = Fossen3Dof::cybership1(0.0).nonlinear(false).unwrap();
    let sc = Scenario {
        feedback: Feedback::Output,
        x0: vec![0.0; 2],
        refs: Profile::none(),
        n_steps: 10,
        noise: None,
        limits: Limits::none(),
        disturbances: Profile::none(),
    };
    let mut tr = Trace::with_capacity((3, 3, 3, 0), 10);
    let e = simulate(
        SimPlant::Nonlinear {
            ode: &nl,
            ts: 0.1,
            integrator: RK4,
        },
        &mut manoeuvre(1.0, 3),
        &sc,
        &mut tr,
    )
    .unwrap_err();
    assert!(e.to_string().contains("initial state has 2 entries"), "{e}");
    let sc = Scenario {
        x0: vec![0.0; 3],
        ..sc
    };
    let e = simulate(
        SimPlant::Nonlinear {
            ode: &nl,
            ts: -0.1,
            integrator: RK4,
        },
        &mut manoeuvre(1.0, 3),
        &sc,
        &mut tr,
    )
    .unwrap_err();
    assert!(e.to_string().contains("sample time"), "{e}");
    let e = simulate(
        SimPlant::Nonlinear {
            ode: &nl,
            ts: 0.1,
            integrator: RK4,
        },
        &mut manoeuvre(1.0, 5),
        &sc,
        &mut tr,
    )
    .unwrap_err();
    assert!(e.to_string().contains("reads 5 measurements"), "{e}");
}

/// A linear continuous plant as an ODE (ẋ = A x + B u, y = C x).
struct LinearOde(tiller::lti::StateSpace);
impl Plant for LinearOde {
    fn n(&self) -> usize {
        self.0.n()
    }
    fn m(&self) -> usize {
        self.0.m()
    }
    fn p(&self) -> usize {
        self.0.p()
    }
    fn deriv(&self, x: &[f64], u: &[f64], dx: &mut [f64]) {
        for (i, d) in dx.iter_mut().enumerate() {
            *d = (0..x.len()).map(|j| self.0.a()[(i, j)] * x[j]).sum::<f64>()
                + (0..u.len()).map(|j| self.0.b()[(i, j)] * u[j]).sum::<f64>();
        }
    }
    fn output(&self, x: &[f64], y: &mut [f64]) {
        for (i, v) in y.iter_mut().enumerate() {
            *v = (0..x.len()).map(|j| self.0.c()[(i, j)] * x[j]).sum::<f64>();
        }
    }
}

#[test]
fn noise_at_the_samples_matches_the_discrete_loop() {
    // The linear CyberShip I under DLQR with process and measurement noise: integrated as
    // an ODE it follows the exact ZOH model's noisy run to the integration error, because
    // the noise enters at the samples in the same order from the same seed.
    let lin = Fossen3Dof::cybership1(0.0).linear_model().unwrap();
    let disc = c2d(&lin, 0.1, Method::Zoh).unwrap();
    let w = tiller::linalg::diag(&[0.01, 0.01, 0.01]);
    let v = tiller::linalg::diag(&[1e-4, 1e-4, 1e-4]);
    let noise = tiller::sim::Noise::new(faer::Mat::identity(3, 3), &w, &v, 42).unwrap();
    let one = tiller::linalg::diag(&[1.0, 1.0, 1.0]);
    let k = tiller::design::dlqr(disc.a(), disc.b(), one.as_ref(), one.as_ref()).unwrap();
    let sc = Scenario {
        feedback: Feedback::State,
        x0: vec![0.5, 0.1, 0.2],
        refs: Profile::none(),
        n_steps: 400,
        noise: Some(noise),
        limits: Limits::none(),
        disturbances: Profile::none(),
    };
    let mut a = Trace::with_capacity((3, 3, 3, 0), 400);
    simulate(&disc, &mut k.runtime_fixed::<3, 3>().unwrap(), &sc, &mut a).unwrap();
    let ode = LinearOde(lin);
    let mut b = Trace::with_capacity((3, 3, 3, 0), 400);
    let how = Integrator::Rk4 { substeps: 20 };
    simulate(
        SimPlant::Nonlinear {
            ode: &ode,
            ts: 0.1,
            integrator: how,
        },
        &mut k.runtime_fixed::<3, 3>().unwrap(),
        &sc,
        &mut b,
    )
    .unwrap();
    let mut c = Trace::with_capacity((3, 3, 3, 0), 400);
    simulate(
        SimPlant::Nonlinear {
            ode: &ode,
            ts: 0.1,
            integrator: how,
        },
        &mut k.runtime_fixed::<3, 3>().unwrap(),
        &sc,
        &mut c,
    )
    .unwrap();
    assert_eq!(b, c, "same seed, same run");
    let dev =
        a.x.iter()
            .zip(&b.x)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
    let size = a.x.iter().map(|p| p.abs()).fold(0.0, f64::max);
    assert!(
        dev < 1e-9 && size > 0.1,
        "max |x_zoh − x_ode| = {dev}, max |x| = {size}"
    );
    assert!(
        a.y.iter().zip(&a.x).any(|(y, x)| y != x),
        "measurement noise is there"
    );
}
