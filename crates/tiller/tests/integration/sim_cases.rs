//! Case-study closed loops (conventions of ../shared/cases/README.md) with the metrics.
//! Tolerances: printed values must round or truncate to what is printed (the thesis does
//! both), unless stated.

use tiller::design::{dlqr, dlqt_i, lqg_velocity};
use tiller::discretize::{Method, c2d};
use tiller::linalg::diag;
use tiller::lti::StateSpace;
use tiller::metrics::{StepInfoOptions, mean_square, regulation_settling, step_info, variance};
use tiller::plants::{Fossen3Dof, helicopter};
use tiller::sim::{Feedback, Profile, closed_loop};

fn usv(xg: f64) -> StateSpace {
    c2d(
        &Fossen3Dof::cybership1(xg).linear_model().unwrap(),
        0.1,
        Method::Zoh,
    )
    .unwrap()
}

fn near(what: &str, got: f64, want: f64, tol: f64) {
    assert!((got - want).abs() <= tol, "{what}: got {got}, want {want}");
}

/// A value printed to `unit` (0.01, 0.001) either rounded or truncated toward zero (the
/// USV thesis does both: 3.5768 is printed 3.57; ../shared/cases/README.md).
fn printed(what: &str, got: f64, want: f64, unit: f64) {
    let rounded = (got - want).abs() <= 0.5 * unit + 1e-3 * unit;
    let truncated =
        want.abs() <= got.abs() && got.abs() < want.abs() + unit && got.signum() == want.signum();
    assert!(rounded || truncated, "{what}: got {got}, printed {want}");
}

#[test]
fn usv_dlqt_i_unit_steps_both_models() {
    // All three references stepped at once, 40 s. The thesis reports y(k) at t = (k+1) Ts:
    // its settling and peak times are tiller's plus one sample (0.1 s); rise times and
    // overshoots do not depend on the shift.
    let cases = [
        (
            0.0,
            [3.03, 4.14, 0.97],
            [8.20, 11.12, 2.69],
            [3.77, 3.66, 3.94],
            [6.30, 8.60, 2.10],
        ),
        (
            -0.04,
            [3.03, 4.20, 0.94],
            [8.20, 11.08, 2.92],
            [3.77, 3.57, 5.15],
            [6.30, 8.60, 2.00],
        ),
    ];
    for (xg, rise, settle, over, peak) in cases {
        let sys = usv(xg);
        let d = dlqt_i(&sys, diag(&[1.0; 3]).as_ref(), diag(&[1.0; 3]).as_ref()).unwrap();
        let mut rt = d.runtime();
        let refs = Profile::steps(vec![(0.0, vec![1.0; 3])], 3).unwrap();
        let tr = closed_loop(&sys, &mut rt, Feedback::State, &[0.0; 3], &refs, 401).unwrap();
        for i in 0..3 {
            let s = step_info(
                &tr.t,
                &tr.y_of(i),
                Some(0.0),
                Some(1.0),
                &StepInfoOptions::default(),
            )
            .unwrap();
            let w = format!("xg {xg} output {i}");
            printed(&format!("{w} rise"), s.rise_time.unwrap(), rise[i], 0.01);
            printed(
                &format!("{w} settling"),
                s.settling_time.unwrap() + 0.1,
                settle[i],
                0.01,
            );
            printed(&format!("{w} overshoot"), s.overshoot, over[i], 0.01);
            near(&format!("{w} peak time"), s.peak_time + 0.1, peak[i], 1e-9);
            // Integral action: no steady-state error.
            near(
                &format!("{w} final"),
                *tr.y_of(i).last().unwrap(),
                1.0,
                1e-3,
            );
        }
    }
}

#[test]
fn usv_dlqr_regulation_both_models() {
    // x0 = [2, 0.5, 1] at once; settling = first sample after which |x_i| <= 0.02.
    for (xg, settle, u0) in [
        (0.0, vec![21.3, 18.7, 5.5], vec![(0, -0.243), (1, -0.041)]),
        (-0.04, vec![21.3, 18.4], vec![(1, -0.046)]),
    ] {
        let sys = usv(xg);
        let one = diag(&[1.0; 3]);
        let lq = dlqr(sys.a(), sys.b(), one.as_ref(), one.as_ref()).unwrap();
        let mut rt = lq.runtime_fixed::<3, 3>().unwrap();
        let tr = closed_loop(
            &sys,
            &mut rt,
            Feedback::State,
            &[2.0, 0.5, 1.0],
            &Profile::none(),
            400,
        )
        .unwrap();
        for (i, want) in settle.iter().enumerate() {
            let got = regulation_settling(&tr.t, &tr.x_of(i), 0.02).unwrap();
            near(&format!("xg {xg} state {i} settling"), got, *want, 0.05);
        }
        for (i, want) in u0 {
            printed(&format!("xg {xg} u{i}(0)"), tr.u_of(i)[0], want, 1e-3);
        }
    }
}

#[test]
fn helicopter_lqg_loop_indices_and_steady_state() {
    // N = 3000 samples, reference [1.5, 0.4] switching to [1.3, 0.5] at k = 1500, zero
    // initial conditions, noise off.
    let h = helicopter();
    let q = diag(&[1.0, 1.0, 500.0, 500.0, 500.0, 500.0]);
    let r = diag(&[1.0, 1.0]);
    let d = lqg_velocity(&h.model, q.as_ref(), r.as_ref(), None, r.as_ref()).unwrap();
    let mut rt = d.runtime();
    let refs = Profile::steps(vec![(0.0, vec![1.5, 0.4]), (75.0, vec![1.3, 0.5])], 2).unwrap();
    let tr = closed_loop(&h.model, &mut rt, Feedback::Output, &[0.0; 4], &refs, 3000).unwrap();
    assert_eq!(tr.r_of(0)[1499], 1.5);
    assert_eq!(tr.r_of(0)[1500], 1.3);
    // The observer's estimates are recorded: x̂ = [ŷ; Δx̂] (n_a = 6), ŷ = C_a x̂ its first
    // two entries, and without noise the innovation y − ŷ dies out (zero initial
    // conditions of plant and observer agree, so it is tiny throughout).
    assert_eq!((tr.yhat.len(), tr.nxhat, tr.xhat.len()), (6000, 6, 18000));
    for k in [0, 10, 1499, 1500, 2999] {
        for i in 0..2 {
            assert_eq!(tr.yhat[2 * k + i], tr.xhat[6 * k + i]);
            near(&format!("ŷ{i}({k})"), tr.yhat_of(i)[k], tr.y_of(i)[k], 1e-9);
        }
    }
    // Integral action forces u_ss = Ks⁻¹ r at both levels (1e-6 after 75 s).
    for (k, rr) in [(1499usize, [1.5, 0.4]), (2999, [1.3, 0.5])] {
        for i in 0..2 {
            let want = d.pc[(i, 0)] * rr[0] + d.pc[(i, 1)] * rr[1];
            near(&format!("u{i}({k})"), tr.u_of(i)[k], want, 1e-6);
            near(&format!("y{i}({k})"), tr.y_of(i)[k], rr[i], 1e-6);
        }
    }
    // tiller's nominal indices (Table 2 of the thesis does not follow from its model; see
    // docs/case-studies.md). Recorded to catch regressions.
    let e0: Vec<f64> = tr
        .r_of(0)
        .iter()
        .zip(tr.y_of(0))
        .map(|(r, y)| r - y)
        .collect();
    let e1: Vec<f64> = tr
        .r_of(1)
        .iter()
        .zip(tr.y_of(1))
        .map(|(r, y)| r - y)
        .collect();
    let idx = [
        mean_square(&e0),
        mean_square(&e1),
        mean_square(&tr.u_of(0)),
        mean_square(&tr.u_of(1)),
        variance(&e0),
        variance(&e1),
        variance(&tr.u_of(0)),
        variance(&tr.u_of(1)),
    ];
    eprintln!(
        "helicopter indices [ise0, ise1, isu0, isu1, var_e0, var_e1, var_u0, var_u1] = {idx:?}"
    );
    let want = RECORDED;
    for (i, (g, w)) in idx.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= 1e-6 * w.abs().max(1e-3),
            "index {i}: {g} vs recorded {w}"
        );
    }
}

/// Recorded by this test on 2026-12-16 (see the eprintln above).
const RECORDED: [f64; 8] = [
    0.01737271749460838,
    0.0011000257388053614,
    0.22438931553507505,
    0.09767338666280259,
    0.017142903016713423,
    0.0010711356149127147,
    0.0004009152683801261,
    0.001550374136181334,
];
