//! Reference tests of the Riccati solvers and designs against the case studies
//! (values copied from ../shared/cases). Tolerances: 1e-3 relative on printed values,
//! 5e-4 absolute on small entries (four printed decimals), 0.05 absolute on the DLQT-I P̃
//! printed with one decimal.

use super::common::{helicopter, m};
use tiller::design::{dlqe, dlqr, dlqt_i, lqg_velocity, lqi};
use tiller::discretize::{Method as Disc, c2d};
use tiller::linalg::diag;
use tiller::lti::{Domain, StateSpace};
use tiller::plants::Fossen3Dof;
use tiller::riccati::{Method, Options, Problem, dare_with, laub_dare_steps};
use tiller::{Mat, MatRef};

/// |got − want| ≤ abs + rel·|want| entrywise.
fn close(what: &str, got: MatRef<f64>, want: &Mat<f64>, rel: f64, abs: f64) {
    assert_eq!(
        (got.nrows(), got.ncols()),
        (want.nrows(), want.ncols()),
        "{what}: shape"
    );
    for i in 0..want.nrows() {
        for j in 0..want.ncols() {
            let (g, w) = (got[(i, j)], want[(i, j)]);
            assert!(
                (g - w).abs() <= abs + rel * w.abs(),
                "{what}[{i}][{j}]: got {g}, want {w}"
            );
        }
    }
}

fn rel_diff(a: MatRef<f64>, b: MatRef<f64>) -> f64 {
    (a - b).norm_max() / a.norm_max().max(b.norm_max())
}

fn usv(xg: f64) -> StateSpace {
    c2d(
        &Fossen3Dof::cybership1(xg).linear_model().unwrap(),
        0.1,
        Disc::Zoh,
    )
    .unwrap()
}

fn both_methods(
    sys: &StateSpace,
    q: &Mat<f64>,
    r: &Mat<f64>,
) -> (tiller::riccati::Solution, tiller::riccati::Solution) {
    let p = Problem::new(sys.a(), sys.b(), q.as_ref(), r.as_ref());
    let laub = dare_with(
        &p,
        &Options {
            method: Method::Schur,
            strict: true,
        },
    )
    .unwrap();
    let robust = dare_with(
        &p,
        &Options {
            method: Method::Robust,
            strict: true,
        },
    )
    .unwrap();
    // The two methods agree to 1e-10 relative (issue 3).
    assert!(rel_diff(laub.x.as_ref(), robust.x.as_ref()) < 1e-10);
    assert!(rel_diff(laub.k.as_ref(), robust.k.as_ref()) < 1e-10);
    assert!(laub.report.rel_residual < 1e-12 && robust.report.rel_residual < 1e-12);
    (laub, robust)
}

#[test]
fn usv_dlqr_both_models() {
    let i3 = diag(&[1.0; 3]);
    // eqs. (4.12)/(4.13) (x_g = 0) and (4.24)/(4.25) (full).
    let cases = [
        (
            0.0,
            m(&[
                &[23.8936, 0.0, 0.0],
                &[0.0, 29.6353, 0.0],
                &[0.0, 0.0, 8.7121],
            ]),
            m(&[
                &[0.1218, 0.0, 0.0],
                &[0.0, 0.0820, 0.0],
                &[0.0, 0.0, 0.3995],
            ]),
        ),
        (
            -0.04,
            m(&[
                &[23.8936, 0.0, 0.0],
                &[0.0, 29.7817, -1.0364],
                &[0.0, -1.0364, 8.6744],
            ]),
            m(&[
                &[0.1218, 0.0, 0.0],
                &[0.0, 0.0820, 0.0051],
                &[0.0, -0.0238, 0.3994],
            ]),
        ),
    ];
    for (xg, p, k) in cases {
        let sys = usv(xg);
        let (laub, robust) = both_methods(&sys, &i3, &i3);
        for s in [&laub, &robust] {
            close("P", s.x.as_ref(), &p, 1e-3, 5e-4);
            close("K", s.k.as_ref(), &k, 1e-3, 5e-4);
        }
        let d = dlqr(sys.a(), sys.b(), i3.as_ref(), i3.as_ref()).unwrap();
        close("dlqr K", d.k.as_ref(), &k, 1e-3, 5e-4);
        // The runtime carries the same gain: u = −K x.
        let mut rt = d.runtime_fixed::<3, 3>().unwrap();
        let mut u = [0.0; 3];
        tiller_core::Controller::step(&mut rt, &[2.0, 0.5, 1.0], &[], &mut u);
        assert!((u[0] + 0.2435).abs() < 1e-3, "tau_1(0) = {}", u[0]);
    }
}

#[test]
fn usv_laub_symplectic_matrix_eq_4_5() {
    let sys = usv(0.0);
    let i3 = diag(&[1.0; 3]);
    let steps = laub_dare_steps(sys.a(), sys.b(), i3.as_ref(), i3.as_ref()).unwrap();
    let z = m(&[
        &[0.9792, 0.0, 0.0, 0.0, 0.0, 0.0],
        &[0.0, 0.9831, 0.0, 0.0, 0.0, 0.0],
        &[0.0, 0.0, 0.9533, 0.0, 0.0, -0.0026],
        &[-1.0213, 0.0, 0.0, 1.0213, 0.0, 0.0],
        &[0.0, -1.0172, 0.0, 0.0, 1.0172, 0.0],
        &[0.0, 0.0, -1.0518, 0.0, 0.0, 1.0518],
    ]);
    close("Z", steps.z.as_ref(), &z, 1e-3, 5e-4);
    // The stable eigenvalues come first, and their subspace gives P (eq. 4.12).
    assert!(steps.ordered[..3].iter().all(|l| l.norm() < 1.0));
    assert!(steps.ordered[3..].iter().all(|l| l.norm() > 1.0));
    let p = m(&[
        &[23.8936, 0.0, 0.0],
        &[0.0, 29.6353, 0.0],
        &[0.0, 0.0, 8.7121],
    ]);
    close("P", steps.x.as_ref(), &p, 1e-3, 5e-4);
    // Z U = U S₁₁ for the real basis of the stable subspace.
    let u = tiller::linalg::vcat(steps.u11.as_ref(), steps.u21.as_ref());
    let r = &steps.z * &u - &u * &steps.s11;
    assert!(r.norm_max() < 1e-12);
    // Z is symplectic: Zᵀ J Z = J.
    let n = 3;
    let j = tiller::linalg::block2(
        Mat::<f64>::zeros(n, n).as_ref(),
        Mat::<f64>::identity(n, n).as_ref(),
        (-Mat::<f64>::identity(n, n)).as_ref(),
        Mat::<f64>::zeros(n, n).as_ref(),
    );
    assert!((steps.z.transpose() * &j * &steps.z - &j).norm_max() < 1e-12);
}

#[test]
fn usv_dlqt_i_both_models() {
    let i3 = diag(&[1.0; 3]);
    let cases = [
        (
            0.0,
            m(&[
                &[3218.8, 0.0, 0.0, 200.2, 0.0, 0.0],
                &[0.0, 7826.0, 0.0, 0.0, 365.9, 0.0],
                &[0.0, 0.0, 128.8, 0.0, 0.0, 23.3],
                &[200.2, 0.0, 0.0, 19.9, 0.0, 0.0],
                &[0.0, 365.9, 0.0, 0.0, 27.2, 0.0],
                &[0.0, 0.0, 23.3, 0.0, 0.0, 6.4],
            ]),
            m(&[
                &[-16.0555, 0.0, 0.0, -0.9590, 0.0, 0.0],
                &[0.0, -21.3753, 0.0, 0.0, -0.9703, 0.0],
                &[0.0, 0.0, -5.4695, 0.0, 0.0, -0.8729],
            ]),
        ),
        (
            -0.04,
            m(&[
                &[3218.8, 0.0, 0.0, 200.2, 0.0, 0.0],
                &[0.0, 7828.3, -165.5, 0.0, 365.9, -5.6],
                &[0.0, -165.5, 130.9, 0.0, -7.3, 23.2],
                &[200.2, 0.0, 0.0, 19.9, 0.0, 0.0],
                &[0.0, 365.9, -7.3, 0.0, 27.2, -0.4],
                &[0.0, -5.6, 23.2, 0.0, -0.4, 6.4],
            ]),
            m(&[
                &[-16.0555, 0.0, 0.0, -0.9590, 0.0, 0.0],
                &[0.0, -21.3719, 0.3433, 0.0, -0.9703, -0.0026],
                &[0.0, 0.4912, -5.4553, 0.0, 0.0059, -0.8725],
            ]),
        ),
    ];
    for (xg, p, k_thesis) in cases {
        let sys = usv(xg);
        let t = dlqt_i(&sys, i3.as_ref(), i3.as_ref()).unwrap();
        // The thesis prints its gains negative (Δu = K x̃); tiller's follow MATLAB
        // (Δu = −K x̃).
        let k = -&k_thesis;
        // P̃ is printed with one decimal (the thesis's "x 1e3" scaling aside, the values are P̃).
        close("P~", t.p.as_ref(), &p, 0.0, 0.05 + 1e-9);
        close("K", t.k.as_ref(), &k, 1e-3, 5e-4);
        close(
            "K1",
            t.k1.as_ref(),
            &tiller::Mat::from_fn(3, 3, |i, j| k[(i, j)]),
            1e-3,
            5e-4,
        );
        close(
            "K2",
            t.k2.as_ref(),
            &tiller::Mat::from_fn(3, 3, |i, j| k[(i, j + 3)]),
            1e-3,
            5e-4,
        );
        // Laub and robust agree on the augmented problem too.
        both_methods(
            &StateSpace::new(
                t.a_aug.clone(),
                t.b_aug.clone(),
                t.c_aug.clone(),
                Mat::zeros(3, 3),
                Domain::discrete(0.1).unwrap(),
            )
            .unwrap(),
            &t.q_aug,
            &i3,
        );
    }
}

#[test]
fn helicopter_lqg_design() {
    let sys = helicopter();
    let q = diag(&[1.0, 1.0, 500.0, 500.0, 500.0, 500.0]);
    let i2 = diag(&[1.0, 1.0]);
    let d = lqg_velocity(&sys, q.as_ref(), i2.as_ref(), None, i2.as_ref()).unwrap();
    close(
        "Ks",
        d.ks.as_ref(),
        &m(&[&[4.4654, -2.2757], &[0.0324, 1.3932]]),
        1e-3,
        5e-4,
    );
    close(
        "Pc",
        d.pc.as_ref(),
        &m(&[&[0.2213, 0.3615], &[-0.0052, 0.7094]]),
        1e-3,
        5e-4,
    );
    let k = m(&[
        &[0.2615, 0.0635, 8.1189, 2.1011, 2.6312, 1.8042],
        &[0.0158, 0.0384, 0.5066, 0.3577, 0.2093, 0.0599],
    ]);
    close("K", d.k.as_ref(), &k, 1e-3, 5e-4);
    close(
        "Ky",
        d.ky.as_ref(),
        &m(&[&[0.2615, 0.0635], &[0.0158, 0.0384]]),
        1e-3,
        5e-4,
    );
    // L = dlqr(Aaᵀ, Caᵀ, CaᵀCa, I)ᵀ: the estimation DARE has S = diag(φ, φ, 0, 0, 0, 0) with
    // φ = (1 + √5)/2 (the y-block is a pure integrator observed directly: φ solves
    // φ = φ − φ²/(1 + φ) + 1, i.e. φ² = φ + 1), so L₁₁ = L₂₂ = φ/(1 + φ) = 1/φ.
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let mut lw = Mat::<f64>::zeros(6, 2);
    lw[(0, 0)] = 1.0 / phi;
    lw[(1, 1)] = 1.0 / phi;
    close("L", d.kalman.l.as_ref(), &lw, 0.0, 1e-12);
    assert!((d.kalman.p[(0, 0)] - phi).abs() < 1e-12 && (d.kalman.p[(1, 1)] - phi).abs() < 1e-12);
    // dlqe agrees with the duality used by the thesis.
    let dual = dlqr(
        d.aa.transpose(),
        d.ca.transpose(),
        (d.ca.transpose() * &d.ca).as_ref(),
        i2.as_ref(),
    )
    .unwrap();
    assert!((dual.k.transpose() - &d.kalman.l).norm_max() < 1e-12);
    let k2 = dlqe(
        d.aa.as_ref(),
        Mat::<f64>::identity(6, 6).as_ref(),
        d.ca.as_ref(),
        (d.ca.transpose() * &d.ca).as_ref(),
        i2.as_ref(),
    )
    .unwrap();
    assert!((&k2.l - &d.kalman.l).norm_max() < 1e-12);
    // Controllability matrix with Bpc (eq. 22) has rank 4, as with B.
    let bpc = sys.b() * &d.pc;
    let ctrb = tiller::analysis::ctrb(sys.a(), bpc.as_ref()).unwrap();
    assert_eq!(tiller::linalg::rank(ctrb.as_ref(), None).unwrap(), 4);
    assert!(
        d.poles_regulator
            .iter()
            .chain(&d.poles_estimator)
            .all(|z| z.norm() < 1.0)
    );
}

#[test]
fn helicopter_runtime_reaches_the_reference() {
    // The runtime on the nominal plant: zero steady-state error and u_ss = Ks⁻¹ r.
    let sys = helicopter();
    let q = diag(&[1.0, 1.0, 500.0, 500.0, 500.0, 500.0]);
    let i2 = diag(&[1.0, 1.0]);
    let d = lqg_velocity(&sys, q.as_ref(), i2.as_ref(), None, i2.as_ref()).unwrap();
    let mut rt = d.runtime();
    let (a, b, c) = (sys.a(), sys.b(), sys.c());
    let mut x = [0.0; 4];
    let mut u = [0.0; 2];
    let r = [1.5, 0.4];
    for _ in 0..3000 {
        let y: Vec<f64> = (0..2)
            .map(|i| (0..4).map(|j| c[(i, j)] * x[j]).sum())
            .collect();
        tiller_core::Controller::step(&mut rt, &y, &r, &mut u);
        let xn: Vec<f64> = (0..4)
            .map(|i| {
                (0..4).map(|j| a[(i, j)] * x[j]).sum::<f64>()
                    + (0..2).map(|j| b[(i, j)] * u[j]).sum::<f64>()
            })
            .collect();
        x.copy_from_slice(&xn);
    }
    assert!(
        (x[0] - 1.5).abs() < 1e-9 && (x[1] - 0.4).abs() < 1e-9,
        "{x:?}"
    );
    let uss = &d.pc * m(&[&[1.5], &[0.4]]);
    assert!(
        (u[0] - uss[(0, 0)]).abs() < 1e-9 && (u[1] - uss[(1, 0)]).abs() < 1e-9,
        "{u:?} vs {uss:?}"
    );
}

#[test]
fn lqi_matches_matlab_form_and_removes_the_offset() {
    // The bench's ZOH model at 0.01 s, y = 0.001699/(z − 0.99733): MATLAB's lqi augments
    // x_i(k+1) = x_i(k) + Ts (r − y). Build that by hand and compare with dlqr.
    let ts = 0.01;
    let sys = StateSpace::new(
        m(&[&[0.99733]]),
        m(&[&[1.0]]),
        m(&[&[0.001699]]),
        m(&[&[0.0]]),
        Domain::Discrete(ts),
    )
    .unwrap();
    let q = diag(&[1.0, 1e6]);
    let r = diag(&[0.1]);
    let d = lqi(&sys, q.as_ref(), r.as_ref()).unwrap();
    let aa = m(&[&[0.99733, 0.0], &[-ts * 0.001699, 1.0]]);
    let ba = m(&[&[1.0], &[0.0]]);
    let want = dlqr(aa.as_ref(), ba.as_ref(), q.as_ref(), r.as_ref()).unwrap();
    assert!(rel_diff(d.k.as_ref(), want.k.as_ref()) < 1e-12);
    assert!(
        d.k[(0, 1)] < 0.0,
        "K_i < 0: more accumulated error, more control"
    );
    // The runtime on the plant: y reaches r = 2 with no steady-state error.
    let mut rt = d.runtime(None).unwrap();
    assert!(d.runtime(Some(0.02)).is_err());
    use tiller_core::Controller;
    // Enough samples for the slowest closed-loop mode to decay by 1e-13.
    let slowest = d.poles.iter().map(|z| z.norm()).fold(0.0f64, f64::max);
    assert!(slowest < 1.0);
    let steps = (-13.0 * 10f64.ln() / slowest.ln()).ceil() as usize;
    let (mut x, mut u) = (0.0, [0.0]);
    for _ in 0..steps {
        rt.step(&[x], &[2.0], &mut u);
        x = 0.99733 * x + u[0];
    }
    assert!((0.001699 * x - 2.0).abs() < 1e-9, "y = {}", 0.001699 * x);
}
