//! TITO decouplers on the USV's coupled (sway, yaw) pair, and the relative gain array.

use tiller::c64;
use tiller::design::{DecouplerKind, decouple, rga};
use tiller::lti::{Domain, Tf, TfMatrix, ss2tf};
use tiller::plants::Fossen3Dof;

/// The (v, r) pair of CyberShip I's continuous transfer matrix (outputs v, r from τv, τr).
fn usv_pair(xg: f64) -> TfMatrix {
    let g = ss2tf(&Fossen3Dof::cybership1(xg).linear_model().unwrap()).unwrap();
    TfMatrix::new(vec![
        vec![g.get(1, 1).clone(), g.get(1, 2).clone()],
        vec![g.get(2, 1).clone(), g.get(2, 2).clone()],
    ])
    .unwrap()
}

/// The same transfer function: equal responses at a spread of frequencies (relative 1e-9).
fn same(a: &Tf, b: &Tf, rtol: f64) -> bool {
    [0.0, 0.05, 0.3, 1.0, 4.0, 30.0].iter().all(|&w| {
        let x = c64::new(0.0, w);
        let (p, q) = (a.eval(x).unwrap(), b.eval(x).unwrap());
        (p - q).norm() <= rtol * q.norm().max(1e-12)
    })
}

fn tf(n: &[f64], d: &[f64]) -> Tf {
    Tf::new(n, d, Domain::Continuous).unwrap()
}

#[test]
fn usv_simplified_decoupler_minimal_forms() {
    // ../shared/cases/README.md: d12 = −0.704 s/(1.98 s + 1), d21 = −0.704 s/(35.2 s + 6),
    // q11 = 1/(35.2 s + 6), q22 = 1/(1.98 s + 1) (m x_g = −0.704 with x_g = −0.04 m).
    let r = decouple(&usv_pair(-0.04), DecouplerKind::Simplified).unwrap();
    let d12 = r.d.get(0, 1);
    let d21 = r.d.get(1, 0);
    assert!(same(d12, &tf(&[-0.704, 0.0], &[1.98, 1.0]), 1e-9));
    assert!(same(d21, &tf(&[-0.704, 0.0], &[35.2, 6.0]), 1e-9));
    // Minimal: first order over first order, the plant's common denominator cancelled.
    assert_eq!((d12.num().degree(), d12.den().degree()), (1, 1));
    assert_eq!((d21.num().degree(), d21.den().degree()), (1, 1));
    let (q11, q22) = (r.q.get(0, 0), r.q.get(1, 1));
    assert!(same(q11, &tf(&[1.0], &[35.2, 6.0]), 1e-9));
    assert!(same(q22, &tf(&[1.0], &[1.98, 1.0]), 1e-9));
    assert_eq!((q11.num().degree(), q11.den().degree()), (0, 1));
    assert_eq!((q22.num().degree(), q22.den().degree()), (0, 1));
    assert!(r.q.get(0, 1).num().is_zero() && r.q.get(1, 0).num().is_zero());
}

#[test]
fn the_thesis_printed_d12_and_d21_swapped() {
    // Eqs. (3.46)/(3.47) as printed (usv_full_dlqt.toml [expected]): the printed d12 has
    // the magnitude of our d21 and the printed d21 that of our d12 (within the 1.5 %
    // rounding of its r-channel denominator), and neither matches its own name.
    let r = decouple(&usv_pair(-0.04), DecouplerKind::Simplified).unwrap();
    let printed_d12 = tf(
        &[0.01017, 0.006919, 0.0008817, 0.0],
        &[0.5051, 0.429, 0.1019, 0.007404],
    );
    let printed_d21 = tf(
        &[0.01017, 0.006919, 0.0008817, 0.0],
        &[0.02861, 0.03391, 0.01231, 0.001253],
    );
    let mag = |t: &Tf, w: f64| t.eval(c64::new(0.0, w)).unwrap().norm();
    for w in [0.1, 0.5, 2.0, 10.0] {
        let (ours12, ours21) = (mag(r.d.get(0, 1), w), mag(r.d.get(1, 0), w));
        assert!(
            (mag(&printed_d12, w) / ours21 - 1.0).abs() < 0.015,
            "w = {w}"
        );
        assert!(
            (mag(&printed_d21, w) / ours12 - 1.0).abs() < 0.015,
            "w = {w}"
        );
        assert!((mag(&printed_d12, w) / ours12 - 1.0).abs() > 0.5, "w = {w}");
    }
}

#[test]
fn ideal_and_inverted_give_the_diagonal_plant() {
    let g = usv_pair(-0.04);
    for kind in [DecouplerKind::Ideal, DecouplerKind::Inverted] {
        let r = decouple(&g, kind).unwrap();
        // Q = diag(g11, g22), and G·D is that Q at every frequency.
        for w in [0.0, 0.2, 1.0, 5.0] {
            let x = c64::new(0.0, w);
            let gx = g.eval(x).unwrap();
            let dx = r.d.eval(x).unwrap();
            let qx = &gx * &dx;
            assert!((qx[(0, 0)] - gx[(0, 0)]).norm() < 1e-9 * gx[(0, 0)].norm());
            assert!((qx[(1, 1)] - gx[(1, 1)]).norm() < 1e-9 * gx[(1, 1)].norm());
            assert!(qx[(0, 1)].norm() < 1e-9 && qx[(1, 0)].norm() < 1e-9);
        }
    }
    // The inverted form's feedback blocks are the simplified decoupler's d12, d21.
    let inv = decouple(&g, DecouplerKind::Inverted).unwrap();
    let simp = decouple(&g, DecouplerKind::Simplified).unwrap();
    let (f12, f21) = inv.feedback.unwrap();
    assert!(same(&f12, simp.d.get(0, 1), 1e-9) && same(&f21, simp.d.get(1, 0), 1e-9));
}

#[test]
fn decoupler_errors_and_the_rga() {
    // x_g = 0: g12 = g21 = 0 (no coupling): the decouplers are the identity.
    let r = decouple(&usv_pair(0.0), DecouplerKind::Simplified).unwrap();
    assert!(r.d.get(0, 1).num().is_zero() && r.d.get(1, 0).num().is_zero());
    // A 3×3 model is refused with its size.
    let g3 = ss2tf(&Fossen3Dof::cybership1(-0.04).linear_model().unwrap()).unwrap();
    let e = decouple(&g3, DecouplerKind::Ideal).unwrap_err().to_string();
    assert!(e.contains("2x2") && e.contains("3x3"), "{e}");
    // The USV pair's steady-state RGA: the coupling is weak (λ11 close to 1).
    let l = rga(usv_pair(-0.04).dcgain().unwrap().as_ref()).unwrap();
    assert!(
        (l[(0, 0)] + l[(0, 1)] - 1.0).abs() < 1e-12 && (l[(0, 0)] + l[(1, 0)] - 1.0).abs() < 1e-12
    );
    assert!((l[(0, 0)] - 1.0).abs() < 0.05, "{:?}", l);
    let singular = tiller::linalg::from_rows(&[vec![1.0, 2.0], vec![2.0, 4.0]]).unwrap();
    assert!(rga(singular.as_ref()).is_err());
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig {
        cases: 64,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261217),
        ..Default::default()
    })]

    /// A common factor (s + c) cancels: the reduced transfer function has the degrees of
    /// the original and the same response (relative 1e-8).
    #[test]
    fn minreal_cancels_a_common_factor(
        z in 0.1f64..10.0, p1 in 0.1f64..10.0, p2 in 0.1f64..10.0, c in 0.1f64..10.0, k in 0.1f64..10.0,
    ) {
        proptest::prop_assume!((c - p1).abs() > 0.05 && (c - p2).abs() > 0.05 && (c - z).abs() > 0.05);
        let base = tf(&[k, k * z], &[1.0, p1 + p2, p1 * p2]);
        let f = tf(&[1.0, c], &[1.0, c]);
        let g = base.series(&f).unwrap().minreal(None).unwrap();
        proptest::prop_assert_eq!((g.num().degree(), g.den().degree()), (1, 2));
        proptest::prop_assert!(same(&g, &base, 1e-8));
    }
}

#[test]
fn rga_over_frequency() {
    use tiller::design::rga_freq;
    // The USV's 3×3 model: Λ(jω) rows and columns sum to 1 at every frequency; at DC it is
    // the steady-state RGA.
    let g = Fossen3Dof::cybership1(-0.04).linear_model().unwrap();
    let w = [0.0, 0.1, 0.5, 2.0, 10.0];
    let l = rga_freq(&g, &w).unwrap();
    let one = c64::new(1.0, 0.0);
    for lk in &l {
        for i in 0..3 {
            let row: c64 = (0..3).map(|j| lk[(i, j)]).sum();
            let col: c64 = (0..3).map(|j| lk[(j, i)]).sum();
            assert!((row - one).norm() < 1e-10 && (col - one).norm() < 1e-10);
        }
    }
    let l0 = rga(g.dcgain().unwrap().as_ref()).unwrap();
    for i in 0..3 {
        for j in 0..3 {
            assert!((l[0][(i, j)].re - l0[(i, j)]).abs() < 1e-10 && l[0][(i, j)].im.abs() < 1e-12);
        }
    }
    // Surge is decoupled at every frequency: λ11 = 1.
    assert!(l.iter().all(|lk| (lk[(0, 0)] - one).norm() < 1e-10));
}
