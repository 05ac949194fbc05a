//! The positional PID against its law written out here (Åström–Hägglund's computer
//! implementation): set-point weights, the derivative filter, the three anti-windup
//! choices, bumpless parameter changes and resets, f32 against f64, bad parameters.

mod common;

use common::seq;
use tiller_core::{AntiWindup, Controller, Pid, PidParams};

#[derive(Clone, Copy)]
enum Aw {
    None,
    Clamp,
    Back(f64),
}

/// The documented law, from zero memory.
fn law(p: &PidParams<f64>, r: &[f64], y: &[f64], lim: Option<(f64, f64)>, aw: Aw) -> Vec<f64> {
    let bi = p.ti.map_or(0.0, |ti| p.kc * p.h / ti);
    let (ad, bd) = match p.n {
        Some(n) if p.td > 0.0 => {
            let ad = p.td / (p.td + n * p.h);
            (ad, p.kc * n * ad)
        }
        _ => (0.0, p.kc * p.td / p.h),
    };
    let (mut i, mut d, mut ed1) = (0.0, 0.0, None::<f64>);
    let mut out = Vec::new();
    for (&r, &y) in r.iter().zip(y) {
        let prop = p.kc * (p.b * r - y);
        let ed = p.c * r - y;
        d = ad * d + bd * (ed - ed1.unwrap_or(ed));
        let v = prop + i + d;
        let u = lim.map_or(v, |(lo, hi)| v.max(lo).min(hi));
        let inc = bi * (r - y);
        match aw {
            Aw::None => i += inc,
            Aw::Clamp => {
                if !((v > u && inc > 0.0) || (v < u && inc < 0.0)) {
                    i += inc;
                }
            }
            Aw::Back(tt) => i += inc + p.h / tt * (u - v),
        }
        ed1 = Some(ed);
        out.push(u);
    }
    out
}

fn params() -> PidParams<f64> {
    PidParams {
        kc: 2.5,
        ti: Some(1.5),
        td: 0.4,
        n: Some(10.0),
        b: 0.7,
        c: 0.0,
        h: 0.05,
    }
}

#[test]
fn follows_its_law_with_each_anti_windup() {
    let (r, y) = (seq(3, 400), seq(4, 400));
    let r: Vec<f64> = r.iter().map(|x| 4.0 * x).collect();
    for (lim, aw, want_aw) in [
        (None, AntiWindup::None, Aw::None),
        (Some((-0.8, 0.6)), AntiWindup::None, Aw::None),
        (Some((-0.8, 0.6)), AntiWindup::Clamping, Aw::Clamp),
        (
            Some((-0.8, 0.6)),
            AntiWindup::BackCalculation { tt: 0.3 },
            Aw::Back(0.3),
        ),
    ] {
        let p = params();
        let mut c = Pid::new(p).unwrap();
        if let Some((lo, hi)) = lim {
            c = c.with_limits(lo, hi, aw).unwrap();
        }
        let want = law(&p, &r, &y, lim, want_aw);
        let mut u = [0.0];
        for k in 0..r.len() {
            c.step(&[y[k]], &[r[k]], &mut u);
            assert!(
                (u[0] - want[k]).abs() <= 1e-12 * want[k].abs().max(1.0),
                "{k}: {} vs {}",
                u[0],
                want[k]
            );
        }
        assert_eq!(
            (c.n_measurements(), c.n_references(), c.n_controls()),
            (1, 1, 1)
        );
        c.reset();
        c.step(&[y[0]], &[r[0]], &mut u);
        assert_eq!(u[0], want[0]);
    }
    // Unfiltered derivative, no integral, error feedback.
    let p = PidParams::ideal(1.2, None, 0.3, 0.01);
    let mut c = Pid::new(p).unwrap();
    let want = law(&p, &r, &y, None, Aw::None);
    for k in 0..r.len() {
        assert!((c.update(r[k], y[k]) - want[k]).abs() < 1e-12 * want[k].abs().max(1.0));
    }
}

#[test]
fn weights_and_filter_shape_the_response() {
    // A set-point step with y = 0: b = 0.7 scales the proportional kick, c = 0 removes the
    // derivative kick; the first sample is Kc b r.
    let p = params();
    let mut c = Pid::new(p).unwrap();
    assert!((c.update(1.0, 0.0) - 2.5 * 0.7).abs() < 1e-15);
    // With c = 1 the derivative reacts to the step: nonzero only after the first sample
    // (no kick at the first sample after reset), then decaying by ad = Td/(Td + N h).
    let p1 = PidParams {
        c: 1.0,
        b: 1.0,
        ti: None,
        ..params()
    };
    let mut c1 = Pid::new(p1).unwrap();
    let u0 = c1.update(0.0, 0.0);
    let u1 = c1.update(1.0, 0.0);
    let u2 = c1.update(1.0, 0.0);
    let ad = 0.4 / (0.4 + 10.0 * 0.05);
    assert_eq!(u0, 0.0);
    assert!((u1 - 2.5 - 2.5 * 10.0 * ad).abs() < 1e-12);
    assert!(((u2 - 2.5) / (u1 - 2.5) - ad).abs() < 1e-12);
}

#[test]
fn windup_is_bounded_by_clamping_and_back_calculation() {
    // A large constant error against a tight limit for 200 samples, then the error flips:
    // without anti-windup the integral has grown by Kc h/Ti · e · 200 and u stays stuck at
    // the limit long after; with either scheme u leaves the limit within a few samples.
    let run = |aw: AntiWindup<f64>| {
        let mut c = Pid::new(PidParams {
            td: 0.0,
            n: None,
            b: 1.0,
            ..params()
        })
        .unwrap()
        .with_limits(-1.0, 1.0, aw)
        .unwrap();
        for _ in 0..200 {
            c.update(1.0, -1.0);
        }
        let stuck = (0..400).take_while(|_| c.update(-1.0, 1.0) >= 1.0).count();
        (stuck, c.integral())
    };
    let (none, _) = run(AntiWindup::None);
    let (clamp, _) = run(AntiWindup::Clamping);
    let (back, _) = run(AntiWindup::BackCalculation { tt: 0.2 });
    assert!(none > 100, "{none}");
    assert!(clamp <= 2 && back <= 2, "{clamp} {back}");
}

#[test]
fn bumpless_parameter_changes_and_manual_switch() {
    let (r, y) = (seq(5, 100), seq(6, 100));
    let mut c = Pid::new(params()).unwrap();
    for k in 0..50 {
        c.update(r[k], y[k]);
    }
    // Change Kc and b (not the derivative filter's ad): at the same (r, y) as the last
    // sample the new controller's output equals the old one's — I absorbed the change of
    // the proportional term, and with ed unchanged the derivative only decays by ad.
    let mut d = c.clone();
    let p2 = PidParams {
        kc: 4.0,
        b: 0.3,
        ..params()
    };
    assert!(d.set_params(p2));
    assert_ne!(d.integral(), c.integral());
    let old = c.update(r[49], y[49]);
    let new = d.update(r[49], y[49]);
    assert!((new - old).abs() < 1e-12, "{old} {new}");
    assert_eq!(d.params(), p2);
    // Invalid parameters are refused and change nothing.
    let before = d.clone();
    assert!(!d.set_params(PidParams {
        ti: Some(0.0),
        ..params()
    }));
    assert_eq!(d, before);
    // A manual-to-automatic switch at u0 = 0.4: the next output is exactly 0.4.
    d.reset_to(0.4);
    assert!((d.update(r[60], y[60]) - 0.4).abs() < 1e-15);
    // Clamped into the limits.
    let mut e = Pid::new(params())
        .unwrap()
        .with_limits(-0.2, 0.2, AntiWindup::Clamping)
        .unwrap();
    e.reset_to(3.0);
    assert_eq!(e.update(0.0, 0.0), 0.2);
}

#[test]
fn f32_tracks_f64_and_bad_parameters_are_refused() {
    let (r, y) = (seq(7, 300), seq(8, 300));
    let p = params();
    let p32 = PidParams {
        kc: p.kc as f32,
        ti: p.ti.map(|t| t as f32),
        td: p.td as f32,
        n: p.n.map(|n| n as f32),
        b: p.b as f32,
        c: p.c as f32,
        h: p.h as f32,
    };
    let mut c = Pid::new(p)
        .unwrap()
        .with_limits(-1.0, 1.0, AntiWindup::BackCalculation { tt: 0.5 })
        .unwrap();
    let mut c32 = Pid::new(p32)
        .unwrap()
        .with_limits(-1.0, 1.0, AntiWindup::BackCalculation { tt: 0.5 })
        .unwrap();
    for k in 0..300 {
        let a = c.update(r[k], y[k]);
        let b = c32.update(r[k] as f32, y[k] as f32);
        assert!((a - b as f64).abs() < 1e-4, "{k}");
    }
    for bad in [
        PidParams { h: 0.0, ..p },
        PidParams {
            ti: Some(-1.0),
            ..p
        },
        PidParams { td: -0.1, ..p },
        PidParams { n: Some(0.0), ..p },
        PidParams { h: f64::NAN, ..p },
    ] {
        assert!(Pid::new(bad).is_none());
    }
    let ok = Pid::new(p).unwrap();
    assert!(
        ok.clone()
            .with_limits(1.0, -1.0, AntiWindup::None)
            .is_none()
    );
    assert!(
        ok.with_limits(-1.0, 1.0, AntiWindup::BackCalculation { tt: 0.0 })
            .is_none()
    );
}

#[test]
fn equal_limits_pin_the_output() {
    // lo = hi is a valid (if degenerate) limit: u is that value whatever the error.
    let mut c = Pid::new(params())
        .unwrap()
        .with_limits(0.5, 0.5, AntiWindup::Clamping)
        .unwrap();
    for (r, y) in [(1.0, 0.0), (-3.0, 2.0), (0.0, 0.0)] {
        assert_eq!(c.update(r, y), 0.5);
    }
}

#[test]
fn a_new_sample_time_rescales_back_calculation() {
    // set_params with a new h before any sample equals a controller built at that h: the
    // tracking gain h/Tt follows h.
    let (r, y) = (seq(9, 300), seq(10, 300));
    let r: Vec<f64> = r.iter().map(|x| 6.0 * x).collect();
    let aw = AntiWindup::BackCalculation { tt: 0.3 };
    let p2 = PidParams {
        h: 0.02,
        ..params()
    };
    let mut a = Pid::new(params())
        .unwrap()
        .with_limits(-0.5, 0.5, aw)
        .unwrap();
    assert!(a.set_params(p2));
    let want = law(&p2, &r, &y, Some((-0.5, 0.5)), Aw::Back(0.3));
    for k in 0..r.len() {
        assert!((a.update(r[k], y[k]) - want[k]).abs() < 1e-12, "{k}");
    }
}
