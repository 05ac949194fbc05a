//! Unit tests of each discretisation method, interconnection, conversions and zeros
//! against closed forms.

use tiller::analysis::{ctrb_rank, is_detectable, is_stabilizable, obsv_rank};
use tiller::discretize::{Method, c2d, c2d_tf, d2c, pade};
use tiller::linalg::{diag, from_rows};
use tiller::lti::{
    Domain, FeedbackSign, StateSpace, Tf, append, feedback, minreal, parallel, series, ss2tf, tf2ss,
};
use tiller::{ModelError, c64};

fn tf(num: &[f64], den: &[f64]) -> Tf {
    Tf::new(num, den, Domain::Continuous).unwrap()
}

fn siso(num: &[f64], den: &[f64]) -> StateSpace {
    tf2ss(&tf(num, den)).unwrap()
}

fn close(a: c64, b: c64, tol: f64) -> bool {
    (a - b).norm() <= tol * (1.0 + b.norm())
}

#[test]
fn first_order_closed_forms() {
    // G = 1/(s + a): ZOH pole e^{-aT}, gain (1 − e^{-aT})/a.
    let (a, t) = (2.0f64, 0.1);
    let g = siso(&[1.0], &[1.0, a]);
    let zoh = ss2tf(&c2d(&g, t, Method::Zoh).unwrap()).unwrap();
    let e = (-a * t).exp();
    assert!((zoh.get(0, 0).den().coeffs()[1] + e).abs() < 1e-15);
    assert!((zoh.get(0, 0).num().coeffs()[0] - (1.0 - e) / a).abs() < 1e-15);
    // Forward Euler: pole 1 − aT. Backward: pole 1/(1 + aT).
    let eu = c2d(&g, t, Method::Euler).unwrap();
    assert!((eu.a()[(0, 0)] - (1.0 - a * t)).abs() < 1e-15);
    let be = c2d(&g, t, Method::Backward).unwrap();
    assert!((be.a()[(0, 0)] - 1.0 / (1.0 + a * t)).abs() < 1e-15);
    // All of them keep the DC gain 1/a except none: check each.
    for m in [
        Method::Zoh,
        Method::Foh,
        Method::Tustin { prewarp: None },
        Method::Euler,
        Method::Backward,
        Method::Matched,
    ] {
        let gd = c2d(&g, t, m).unwrap();
        assert!(
            (gd.dcgain().unwrap()[(0, 0)] - 1.0 / a).abs() < 1e-13,
            "{m:?}"
        );
        assert_eq!(gd.ts(), Some(t));
    }
}

#[test]
fn foh_matches_triangle_hold_closed_form() {
    // For 1/(s + a) the FOH equivalent is ((aT − 1 + e) z + (1 − e − aTe)) / (a² T (z − e)), e = e^{-aT}.
    let (a, t) = (1.5f64, 0.2);
    let e = (-a * t).exp();
    let gd = c2d_tf(&tf(&[1.0], &[1.0, a]), t, Method::Foh).unwrap();
    let k = 1.0 / (a * a * t);
    let want_num = [k * (a * t - 1.0 + e), k * (1.0 - e - a * t * e)];
    for (g, w) in gd.num().coeffs().iter().zip(want_num) {
        assert!((g - w).abs() < 1e-14, "{:?} vs {want_num:?}", gd.num());
    }
    assert!((gd.den().coeffs()[1] + e).abs() < 1e-15);
}

#[test]
fn tustin_is_the_bilinear_substitution_with_prewarp() {
    let g = tf(&[1.0, 2.0], &[1.0, 0.4, 4.0]);
    let t = 0.1;
    let w = 2.0;
    let gd = c2d_tf(&g, t, Method::Tustin { prewarp: Some(w) }).unwrap();
    // At the prewarp frequency the responses agree exactly.
    let z = c64::new(0.0, w * t).exp();
    let hc = g.eval(c64::new(0.0, w)).unwrap();
    let hd = gd.eval(z).unwrap();
    assert!(close(hd, hc, 1e-12), "{hd} vs {hc}");
    // Without prewarp: H_d(z) = H((2/T)(z − 1)/(z + 1)) at any z.
    let gd0 = c2d_tf(&g, t, Method::Tustin { prewarp: None }).unwrap();
    let z = c64::new(0.3, 0.7);
    let s = (z - 1.0) / (z + 1.0) * (2.0 / t);
    assert!(close(gd0.eval(z).unwrap(), g.eval(s).unwrap(), 1e-12));
    // An out-of-range prewarp is refused.
    assert!(
        c2d_tf(
            &g,
            t,
            Method::Tustin {
                prewarp: Some(100.0)
            }
        )
        .is_err()
    );
}

#[test]
fn matched_keeps_dc_gain_and_maps_roots() {
    // (s + 1)/((s + 2)(s + 3)): DC gain 1/6, zero e^{-T}, poles e^{-2T}, e^{-3T}.
    let g = tf(&[1.0, 1.0], &[1.0, 5.0, 6.0]);
    let t = 0.05;
    let gd = c2d_tf(&g, t, Method::Matched).unwrap();
    assert!((gd.dcgain().unwrap() - 1.0 / 6.0).abs() < 1e-14);
    assert!((gd.zeros().unwrap()[0].re - (-t).exp()).abs() < 1e-14);
    let p = gd.poles().unwrap();
    assert!(
        (p[0].re - (-3.0 * t).exp()).abs() < 1e-14 && (p[1].re - (-2.0 * t).exp()).abs() < 1e-14
    );
    // An integrator: 1/(s (s + 1)) must match the low-frequency asymptote 1/s against T/(z − 1).
    let gi = tf(&[1.0], &[1.0, 1.0, 0.0]);
    let gdi = c2d_tf(&gi, t, Method::Matched).unwrap();
    let eps = 1e-7;
    let ratio = gdi.eval(c64::new(1.0 + eps, 0.0)).unwrap().re / (t / eps);
    assert!((ratio - 1.0).abs() < 1e-3, "{ratio}");
    // MIMO is refused.
    let mimo = StateSpace::new(
        diag(&[-1.0]),
        from_rows(&[vec![1.0, 1.0]]).unwrap(),
        diag(&[1.0]),
        from_rows(&[vec![0.0, 0.0]]).unwrap(),
        Domain::Continuous,
    )
    .unwrap();
    assert_eq!(
        c2d(&mimo, 0.1, Method::Matched).unwrap_err(),
        ModelError::NotSiso {
            what: "matched pole-zero discretisation",
            inputs: 2,
            outputs: 1
        }
    );
    assert_eq!(
        tiller::discretize::d2c(&mimo, Method::Zoh)
            .unwrap_err()
            .to_string(),
        "d2c needs a discrete-time model, got a continuous one"
    );
}

#[test]
fn zoh_handles_singular_a() {
    // Double integrator: Φ = [[1, T], [0, 1]], Γ = [T²/2, T].
    let g = siso(&[1.0], &[1.0, 0.0, 0.0]);
    let t = 0.3;
    let gd = c2d(&g, t, Method::Zoh).unwrap();
    let h = ss2tf(&gd).unwrap();
    // T²/2 (z + 1)/(z − 1)²
    let want = [t * t / 2.0, t * t / 2.0];
    for (a, b) in h.get(0, 0).num().coeffs().iter().zip(want) {
        assert!((a - b).abs() < 1e-15);
    }
}

#[test]
fn zoh_block_scaling_is_exact() {
    // Large B relative to A must give the same Γ as the unscaled block exponential.
    let a = from_rows(&[vec![-0.01, 0.0], vec![0.0, -0.02]]).unwrap();
    let b = from_rows(&[vec![1e4], vec![-3e3]]).unwrap();
    let sys = StateSpace::new(
        a,
        b,
        diag(&[1.0, 1.0]),
        from_rows(&[vec![0.0], vec![0.0]]).unwrap(),
        Domain::Continuous,
    )
    .unwrap();
    let t = 0.5;
    let gd = c2d(&sys, t, Method::Zoh).unwrap();
    for (i, (ai, bi)) in [(-0.01f64, 1e4f64), (-0.02, -3e3)].iter().enumerate() {
        let want = bi * ((ai * t).exp() - 1.0) / ai;
        assert!(
            (gd.b()[(i, 0)] - want).abs() <= 1e-14 * want.abs(),
            "{} vs {want}",
            gd.b()[(i, 0)]
        );
    }
}

#[test]
fn d2c_errors() {
    let neg =
        tf2ss(&Tf::new(&[1.0], &[1.0, 0.5], Domain::discrete(0.1).unwrap()).unwrap()).unwrap();
    let e = d2c(&neg, Method::Zoh).unwrap_err();
    assert!(e.to_string().contains("-5.0"), "{e}");
    let m1 = tf2ss(&Tf::new(&[1.0], &[1.0, 1.0], Domain::discrete(0.1).unwrap()).unwrap()).unwrap();
    assert!(d2c(&m1, Method::Tustin { prewarp: None }).is_err());
    assert!(d2c(&siso(&[1.0], &[1.0, 1.0]), Method::Zoh).is_err());
    assert!(c2d(&neg, 0.1, Method::Zoh).is_err());
    assert!(c2d(&siso(&[1.0], &[1.0, 1.0]), -0.1, Method::Zoh).is_err());
}

#[test]
fn pade_orders() {
    // Every order has |P(jω)| = 1 (all-pass) and matches e^{−jωL} at low frequency.
    let l = 1.1224;
    for n in 1..=10 {
        let p = pade(l, n).unwrap();
        for w in [0.01, 0.1, 1.0, 10.0] {
            let h = p.eval(c64::new(0.0, w)).unwrap();
            assert!(
                (h.norm() - 1.0).abs() < 1e-9,
                "order {n} at {w}: |h| = {}",
                h.norm()
            );
        }
        let w = 0.2;
        let h = p.eval(c64::new(0.0, w)).unwrap();
        let exact = c64::new(0.0, -w * l).exp();
        // The phase error of an [n/n] approximant is O((ωL)^(2n+1)).
        assert!(
            (h - exact).norm() < 0.01f64.max((w * l).powi(2 * n as i32 + 1)),
            "order {n}"
        );
    }
    assert!(pade(1.0, 0).is_err() && pade(1.0, 11).is_err() && pade(-1.0, 2).is_err());
}

#[test]
fn interconnections_match_transfer_algebra() {
    let g1 = siso(&[1.0, 3.0], &[1.0, 2.0, 5.0]);
    let g2 = siso(&[2.0, 1.0], &[1.0, 4.0]); // biproper: direct feedthrough 2
    let (t1, t2) = (
        tf(&[1.0, 3.0], &[1.0, 2.0, 5.0]),
        tf(&[2.0, 1.0], &[1.0, 4.0]),
    );
    let s = c64::new(0.4, 1.3);
    let check = |sys: &StateSpace, want: c64| {
        let got = sys.eval(s).unwrap()[(0, 0)];
        assert!(close(got, want, 1e-12), "{got} vs {want}");
    };
    let (h1, h2) = (t1.eval(s).unwrap(), t2.eval(s).unwrap());
    check(&series(&g1, &g2).unwrap(), h1 * h2);
    check(&parallel(&g1, &g2).unwrap(), h1 + h2);
    check(
        &feedback(&g1, &g2, FeedbackSign::Negative).unwrap(),
        h1 / (1.0 + h1 * h2),
    );
    check(
        &feedback(&g2, &g1, FeedbackSign::Positive).unwrap(),
        h2 / (1.0 - h2 * h1),
    );
    let ap = append(&g1, &g2).unwrap();
    assert_eq!((ap.p(), ap.m(), ap.n()), (2, 2, 3));
    assert!(close(ap.eval(s).unwrap()[(1, 1)], h2, 1e-12));
    assert_eq!(ap.eval(s).unwrap()[(0, 1)], c64::new(0.0, 0.0));
    // The transfer-function algebra agrees.
    assert!(close(
        t1.feedback(&t2).unwrap().eval(s).unwrap(),
        h1 / (1.0 + h1 * h2),
        1e-12
    ));
    // Domains never mix.
    let gd = c2d(&g1, 0.1, Method::Zoh).unwrap();
    assert!(matches!(
        series(&g1, &gd),
        Err(ModelError::DomainMismatch { .. })
    ));
    let gd2 = c2d(&g1, 0.2, Method::Zoh).unwrap();
    assert!(matches!(
        parallel(&gd, &gd2),
        Err(ModelError::DomainMismatch { .. })
    ));
    // An ill-posed algebraic loop: D1 D2 = 1 with positive feedback.
    let one = StateSpace::gain(diag(&[1.0]), Domain::Continuous).unwrap();
    assert!(feedback(&one, &one, FeedbackSign::Positive).is_err());
}

#[test]
fn zeros_and_minreal() {
    // (s + 1)(s − 2)/((s + 3)(s + 4)(s + 5)): zeros −1 and 2.
    let num = tf(&[1.0, -1.0, -2.0], &[1.0]).num().clone();
    let g = siso(num.coeffs(), &[1.0, 12.0, 47.0, 60.0]);
    let z = g.zeros().unwrap();
    assert_eq!(z.len(), 2);
    assert!(
        close(z[0], c64::new(-1.0, 0.0), 1e-10) && close(z[1], c64::new(2.0, 0.0), 1e-10),
        "{z:?}"
    );
    // A square MIMO system with a known zero: diag((s + 1)/(s + 2), 1/(s + 3)) has its zero at −1.
    let m = append(&siso(&[1.0, 1.0], &[1.0, 2.0]), &siso(&[1.0], &[1.0, 3.0])).unwrap();
    let zm = m.zeros().unwrap();
    assert_eq!(zm.len(), 1);
    assert!(close(zm[0], c64::new(-1.0, 0.0), 1e-10));
    // Pole-zero cancellation is removed by minreal: (s + 1)/((s + 1)(s + 2)).
    let c = siso(&[1.0, 1.0], &[1.0, 3.0, 2.0]);
    let r = minreal(&c, None).unwrap();
    assert_eq!(r.n(), 1);
    assert!((r.poles().unwrap()[0].re + 2.0).abs() < 1e-10);
    let h = ss2tf(&c).unwrap();
    assert_eq!(h.get(0, 0).den().degree(), 1);
}

#[test]
fn structure_tests() {
    // An uncontrollable, stable second mode: stabilisable, not controllable.
    let a = diag(&[1.0, -2.0]);
    let b = from_rows(&[vec![1.0], vec![0.0]]).unwrap();
    let c = from_rows(&[vec![1.0, 1.0]]).unwrap();
    let sys = StateSpace::new(
        a.clone(),
        b.clone(),
        c,
        from_rows(&[vec![0.0]]).unwrap(),
        Domain::Continuous,
    )
    .unwrap();
    assert_eq!(ctrb_rank(&sys, None).unwrap(), 1);
    assert_eq!(obsv_rank(&sys, None).unwrap(), 2);
    assert!(is_stabilizable(&sys).unwrap());
    // The unstable mode unobservable: not detectable.
    let c2 = from_rows(&[vec![0.0, 1.0]]).unwrap();
    let sys2 = StateSpace::new(
        a,
        b,
        c2,
        from_rows(&[vec![0.0]]).unwrap(),
        Domain::Continuous,
    )
    .unwrap();
    assert!(!is_detectable(&sys2).unwrap());
}

#[test]
fn construction_errors_name_the_matrix() {
    let ok = diag(&[1.0]);
    let e = StateSpace::new(
        from_rows(&[vec![1.0, 2.0]]).unwrap(),
        ok.clone(),
        ok.clone(),
        ok.clone(),
        Domain::Continuous,
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("A must be"), "{e}");
    let e = StateSpace::new(
        ok.clone(),
        diag(&[1.0, 1.0]),
        ok.clone(),
        ok.clone(),
        Domain::Continuous,
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("B must be 1x"), "{e}");
    let e = StateSpace::new(
        diag(&[f64::NAN]),
        ok.clone(),
        ok.clone(),
        ok.clone(),
        Domain::Continuous,
    )
    .unwrap_err();
    assert_eq!(e.to_string(), "A[0][0] is not finite (NaN)");
    assert!(
        StateSpace::new(
            ok.clone(),
            ok.clone(),
            ok.clone(),
            ok.clone(),
            Domain::Discrete(0.0)
        )
        .is_err()
    );
    assert!(Tf::new(&[1.0], &[0.0, 1.0], Domain::Continuous).is_err());
    let e = siso(&[1.0], &[1.0, 0.0]).dcgain().unwrap_err();
    assert!(e.to_string().contains("pole at s = 0"), "{e}");
    let named =
        siso(&[1.0], &[1.0, 1.0]).with_names(Some(vec!["a".into(), "b".into()]), None, None);
    assert!(matches!(
        named,
        Err(ModelError::Names {
            what: "state_names",
            got: 2,
            expected: 1
        })
    ));
}
