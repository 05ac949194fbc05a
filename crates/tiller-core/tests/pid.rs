//! The PID runtimes against their laws written out here: the incremental PID of the bench
//! thesis's eq. (2.47) and the USV thesis's incremental PI, with limits, coefficient
//! changes, resets, f32 against f64 and bad arguments.

mod common;

use common::seq;
use tiller_core::{Controller, IncrementalPi, IncrementalPid};

/// u(k) = sat(u(k−1) + q0 e(k) + q1 e(k−1) + q2 e(k−2)), e = r − y, from zero memory.
fn pid_law(q: [f64; 3], r: &[f64], y: &[f64], lim: Option<(f64, f64)>, u0: f64) -> Vec<f64> {
    let (mut e1, mut e2, mut u1) = (0.0, 0.0, u0);
    let mut out = Vec::new();
    for (r, y) in r.iter().zip(y) {
        let e = r - y;
        let mut u = u1 + q[0] * e + q[1] * e1 + q[2] * e2;
        if let Some((lo, hi)) = lim {
            u = u.max(lo).min(hi);
        }
        out.push(u);
        (e2, e1, u1) = (e1, e, u);
    }
    out
}

#[test]
fn incremental_pid_follows_its_law_through_the_controller_trait() {
    let q = [3.5, -6.25, 2.875];
    let (r, y) = (seq(1, 200), seq(2, 200));
    let mut c = IncrementalPid::<f64>::new(q);
    assert_eq!(
        (c.n_measurements(), c.n_references(), c.n_controls()),
        (1, 1, 1)
    );
    let want = pid_law(q, &r, &y, None, 0.0);
    let mut u = [0.0];
    for k in 0..200 {
        c.step(&[y[k]], &[r[k]], &mut u);
        assert_eq!(u[0], want[k], "k = {k}");
    }
    assert_eq!(c.q(), q);
    // Reset: the first step again.
    c.reset();
    c.step(&[y[0]], &[r[0]], &mut u);
    assert_eq!(u[0], want[0]);
    // f32 within its rounding of f64.
    let mut c32 = IncrementalPid::<f32>::from_f64(&q).unwrap();
    for k in 0..200 {
        let v = c32.update(r[k] as f32, y[k] as f32);
        assert!(
            (f64::from(v) - want[k]).abs() < 1e-4 * (1.0 + want[k].abs()),
            "k = {k}"
        );
    }
    assert!(IncrementalPid::<f64>::from_f64(&[1.0, 2.0]).is_none());
    assert!(IncrementalPid::<f64>::from_f64(&[1.0, 2.0, 3.0, 4.0]).is_none());
}

#[test]
fn limits_clamp_and_remember_the_clamped_output() {
    // A pure integrator in velocity form (q = [1, 0, 0]) on a constant error of 1 would
    // climb by 1 a sample; clamped at 2.5 it stays there and comes off at once when the
    // error reverses (no windup).
    let mut c = IncrementalPid::<f64>::new([1.0, 0.0, 0.0])
        .with_limits(-1.0, 2.5)
        .unwrap();
    let got: Vec<f64> = (0..6).map(|_| c.update(1.0, 0.0)).collect();
    assert_eq!(got, [1.0, 2.0, 2.5, 2.5, 2.5, 2.5]);
    assert_eq!(c.update(0.0, 1.0), 1.5);
    // Against the law with saturation, on random signals.
    let q = [2.0, -3.0, 1.2];
    let (r, y) = (seq(3, 300), seq(4, 300));
    let want = pid_law(q, &r, &y, Some((-0.3, 0.4)), 0.0);
    let mut c = IncrementalPid::<f64>::new(q)
        .with_limits(-0.3, 0.4)
        .unwrap();
    for k in 0..300 {
        assert_eq!(c.update(r[k], y[k]), want[k], "k = {k}");
    }
    // The lower limit too, and equal limits.
    let mut low = IncrementalPid::<f64>::new([1.0, 0.0, 0.0])
        .with_limits(-0.5, 1.0)
        .unwrap();
    assert_eq!(low.update(0.0, 2.0), -0.5);
    let mut fixed = IncrementalPid::<f64>::new([1.0, 0.0, 0.0])
        .with_limits(0.2, 0.2)
        .unwrap();
    assert_eq!(fixed.update(5.0, 0.0), 0.2);
    assert!(
        IncrementalPid::<f64>::new(q)
            .with_limits(1.0, -1.0)
            .is_none()
    );
}

#[test]
fn coefficient_changes_and_manual_switch_are_bumpless() {
    let (q1, q2) = ([2.0, -1.5, 0.25], [4.0, -3.0, 0.5]);
    let (r, y) = (seq(5, 100), seq(6, 100));
    let mut c = IncrementalPid::<f64>::new(q1);
    for k in 0..50 {
        c.update(r[k], y[k]);
    }
    // After the change, u(k) = u(k−1) + the new q's on the same kept errors.
    let before = c.clone();
    c.set_q(q2);
    let u = c.update(r[50], y[50]);
    let e = r[50] - y[50];
    let (e1, e2) = (r[49] - y[49], r[48] - y[48]);
    let u49 = {
        let mut b = before.clone();
        b.set_q([0.0; 3]);
        b.update(0.0, 0.0) // u(k−1) + 0: the remembered output
    };
    assert_eq!(u, u49 + q2[0] * e + q2[1] * e1 + q2[2] * e2);
    // reset_to(u0): from u0 with zero past errors, clamped to the limits.
    let mut m = IncrementalPid::<f64>::new(q1)
        .with_limits(-1.0, 1.0)
        .unwrap();
    m.reset_to(0.75);
    assert_eq!(m.update(0.0, 0.0), 0.75);
    m.reset_to(7.0);
    assert_eq!(m.update(0.0, 0.0), 1.0);
    m.reset_to(-7.0);
    assert_eq!(m.update(0.0, 0.0), -1.0);
    let want = pid_law(q1, &r, &y, Some((-1.0, 1.0)), 0.3);
    m.reset_to(0.3);
    for k in 0..100 {
        assert_eq!(m.update(r[k], y[k]), want[k]);
    }
}

/// u(k) = sat(u(k−1) + K1 (y(k) − y(k−1)) + K2 (y(k−1) − r)), y(−1) = y(0).
fn pi_law(k1: f64, k2: f64, r: &[f64], y: &[f64], lim: Option<(f64, f64)>) -> Vec<f64> {
    let (mut y1, mut u1) = (y[0], 0.0);
    let mut out = Vec::new();
    for (r, &y) in r.iter().zip(y) {
        let mut u = u1 + k1 * (y - y1) + k2 * (y1 - r);
        if let Some((lo, hi)) = lim {
            u = u.max(lo).min(hi);
        }
        out.push(u);
        (y1, u1) = (y, u);
    }
    out
}

#[test]
fn usv_incremental_pi_follows_its_law() {
    // The USV thesis's surge PI: Kp = 1.93, Ti = 2.2 s at h = 0.1 s.
    let c = IncrementalPi::<f64>::from_kp_ti(1.93, 2.2, 0.1).unwrap();
    let (k1, k2) = c.gains();
    assert_eq!(k1, -1.93);
    assert_eq!(k2, -(1.93 * 0.1 / 2.2));
    let (r, y) = (seq(7, 150), seq(8, 150));
    let want = pi_law(k1, k2, &r, &y, None);
    let mut c = c;
    assert_eq!(
        (c.n_measurements(), c.n_references(), c.n_controls()),
        (1, 1, 1)
    );
    let mut u = [0.0];
    for k in 0..150 {
        c.step(&[y[k]], &[r[k]], &mut u);
        assert_eq!(u[0], want[k], "k = {k}");
    }
    // A reference step does not kick u: the proportional part acts on y only.
    let mut s = IncrementalPi::<f64>::new(-2.0, -0.1);
    assert_eq!(s.update(0.0, 0.0), 0.0);
    assert_eq!(s.update(1.0, 0.0), 0.1);
    // Reset: y(k−1) forgotten, u back to 0.
    c.reset();
    c.step(&[y[0]], &[r[0]], &mut u);
    assert_eq!(u[0], want[0]);
    // Limits.
    let want = pi_law(k1, k2, &r, &y, Some((-0.05, 0.08)));
    let mut l = IncrementalPi::<f64>::new(k1, k2)
        .with_limits(-0.05, 0.08)
        .unwrap();
    for k in 0..150 {
        assert_eq!(l.update(r[k], y[k]), want[k], "k = {k}");
    }
    let mut pos = IncrementalPi::<f64>::new(0.0, -1.0)
        .with_limits(0.5, 2.0)
        .unwrap();
    pos.reset();
    assert_eq!(pos.update(0.0, 0.0), 0.5);
    // After a reset u(k−1) is 0 clamped into the limits: 0.5 + 0.3, not clamp(0 + 0.3).
    pos.reset();
    assert_eq!(pos.update(0.3, 0.0), 0.8);
    assert!(
        IncrementalPi::<f64>::new(1.0, 1.0)
            .with_limits(2.0, 1.0)
            .is_none()
    );
    for (ti, h) in [(0.0, 0.1), (1.0, 0.0), (-1.0, 0.1)] {
        assert!(IncrementalPi::<f64>::from_kp_ti(1.0, ti, h).is_none());
    }
    // f32.
    let mut c32 = IncrementalPi::<f32>::new(k1 as f32, k2 as f32);
    let want = pi_law(k1, k2, &r, &y, None);
    for k in 0..150 {
        let v = c32.update(r[k] as f32, y[k] as f32);
        assert!((f64::from(v) - want[k]).abs() < 1e-4 * (1.0 + want[k].abs()));
    }
}
