//! The helicopter LQG's loop (the thesis leaves its singular values as future work): the
//! velocity-form controller as a model, closed with the plant at its input and output.

use super::common::helicopter;
use tiller::Mat;
use tiller::analysis::{LoopBreak, logspace, loop_sigma, loopsens, multiloop_margins};
use tiller::c64;
use tiller::design::{feedback_part, lqg_velocity, measured_plant};
use tiller::linalg::diag;
use tiller::lti::{Domain, FeedbackSign, StateSpace, feedback, series};

fn heli_loop() -> (StateSpace, StateSpace, tiller::design::LqgDesign) {
    let sys = helicopter();
    let q = diag(&[1.0, 1.0, 500.0, 500.0, 500.0, 500.0]);
    let i2 = diag(&[1.0, 1.0]);
    let d = lqg_velocity(&sys, q.as_ref(), i2.as_ref(), None, i2.as_ref()).unwrap();
    let k = feedback_part(&d.controller().unwrap(), 2).unwrap();
    (sys, k, d)
}

/// Each of `got` is within `tol` of a distinct one of `want`.
fn same_set(got: &[c64], want: &[c64], tol: f64) {
    assert_eq!(got.len(), want.len());
    let mut used = vec![false; want.len()];
    for g in got {
        let (j, dist) = want
            .iter()
            .enumerate()
            .filter(|(j, _)| !used[*j])
            .map(|(j, w)| (j, (g - w).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        assert!(dist < tol, "pole {g} is {dist} from the nearest expected");
        used[j] = true;
    }
}

#[test]
fn closed_loop_poles_are_regulator_and_estimator_poles() {
    // The separation principle: plant (4) + controller (6 + 2) = 12 closed-loop poles,
    // the 6 of eig(Aa − Ba K) and the 6 of eig(Aa − L Ca).
    let (sys, k, d) = heli_loop();
    let l = loopsens(&sys, &k).unwrap();
    assert!(l.stable);
    let want: Vec<c64> = d
        .poles_regulator
        .iter()
        .chain(&d.poles_estimator)
        .copied()
        .collect();
    same_set(&l.poles, &want, 1e-6);
}

#[test]
fn loop_singular_values_are_those_of_k_times_p() {
    let (sys, k, _) = heli_loop();
    let l = loopsens(&sys, &k).unwrap();
    let w = logspace(1e-3, core::f64::consts::PI / 0.05, 40);
    for (at, lm) in [(LoopBreak::Input, &l.li), (LoopBreak::Output, &l.lo)] {
        assert_eq!(l.at(at).n(), 12);
        let sg = loop_sigma(lm, &w).unwrap();
        for (i, &x) in w.iter().enumerate() {
            // Independently: the two models evaluated apart and multiplied.
            let z = c64::from_polar(1.0, x * 0.05);
            let (kz, pz) = (k.eval(z).unwrap(), sys.eval(z).unwrap());
            let prod = match at {
                LoopBreak::Input => &kz * &pz,
                LoopBreak::Output => &pz * &kz,
            };
            let s = prod.singular_values().unwrap();
            for j in 0..2 {
                assert!((sg.l[i][j] - s[j]).abs() < 1e-9 * s[0], "{at:?} w={x} σ{j}");
            }
            // S + T = I: σ̄(T) and σ̄(S) are within one of each other.
            assert!((sg.t[i][0] - sg.s[i][0]).abs() <= 1.0 + 1e-12);
        }
        // The velocity form integrates: S → 0 and T → I at low frequency.
        assert!(
            sg.s[0][0] < 1e-2,
            "{at:?} σ̄(S) at 1e-3 rad/s = {}",
            sg.s[0][0]
        );
        assert!((sg.t[0][0] - 1.0).abs() < 1e-2 && (sg.t[0][1] - 1.0).abs() < 1e-2);
    }
}

#[test]
fn multiloop_margins_hold_for_simultaneous_gain_changes() {
    let (sys, k, _) = heli_loop();
    let l = loopsens(&sys, &k).unwrap();
    for at in [LoopBreak::Input, LoopBreak::Output] {
        let m = multiloop_margins(l.at(at)).unwrap();
        assert!(m.ms > 1.0 && m.ms < 3.0, "{at:?}: Ms = {}", m.ms);
        assert!(m.gain.0 < 1.0 && m.gain.1 > 1.0 && m.phase_deg > 0.0);
        // The guarantee: any diagonal gain inside the interval, in every channel at once,
        // keeps the loop stable.
        for (g1, g2) in [
            (m.gain.0 * 1.001, m.gain.1 * 0.999),
            (m.gain.1 * 0.999, m.gain.0 * 1.001),
            (m.gain.1 * 0.999, m.gain.1 * 0.999),
            (m.gain.0 * 1.001, m.gain.0 * 1.001),
        ] {
            let delta = StateSpace::gain(diag(&[g1, g2]), Domain::Discrete(0.05)).unwrap();
            let lp = series(l.at(at), &delta).unwrap();
            let eye = StateSpace::gain(Mat::<f64>::identity(2, 2), Domain::Discrete(0.05)).unwrap();
            let cl = feedback(&lp, &eye, FeedbackSign::Negative).unwrap();
            assert!(
                cl.is_stable().unwrap(),
                "{at:?}: gains ({g1}, {g2}) destabilise"
            );
        }
    }
}

#[test]
fn state_feedback_loop_meets_the_discrete_kalman_inequality() {
    // DLQR: (I + L)ᴴ (R + BᵀPB) (I + L) ⪰ R on the unit circle, L = K (zI − A)⁻¹ B.
    let sys = helicopter();
    let q = diag(&[1.0, 1.0, 10.0, 10.0]);
    let r = diag(&[1.0, 1.0]);
    let lq = tiller::design::dlqr(sys.a(), sys.b(), q.as_ref(), r.as_ref()).unwrap();
    let plant = measured_plant(&sys, true).unwrap();
    let k = feedback_part(&lq.controller(sys.domain()).unwrap(), 4).unwrap();
    let l = loopsens(&plant, &k).unwrap();
    assert!(l.stable);
    let rb = &r + sys.b().transpose() * &lq.p * sys.b();
    for x in logspace(1e-3, core::f64::consts::PI / 0.05, 50) {
        let lz = l.li.eval(c64::from_polar(1.0, x * 0.05)).unwrap();
        let ipl = Mat::<c64>::from_fn(2, 2, |i, j| lz[(i, j)] + if i == j { 1.0 } else { 0.0 });
        let rbc = Mat::<c64>::from_fn(2, 2, |i, j| c64::new(rb[(i, j)], 0.0));
        let lhs = ipl.adjoint() * &rbc * &ipl;
        let diff = Mat::<f64>::from_fn(2, 2, |i, j| (lhs[(i, j)] - r[(i, j)]).re);
        let ev = tiller::linalg::eigenvalues(diff.as_ref()).unwrap();
        assert!(ev.iter().all(|e| e.re > -1e-9), "w = {x}: {ev:?}");
    }
}
