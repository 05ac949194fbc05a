//! Reference tests against the case-study theses (values copied from ../shared/cases into
//! this file so the repository stands alone). Printed values have four decimals, so the
//! tolerance is 5e-4 absolute unless a test says otherwise.

use super::common::{helicopter, m};
use tiller::analysis::{ctrb_rank, obsv_rank};
use tiller::discretize::{Method, c2d, c2d_tf, d2c, d2c_tf};
use tiller::lti::{Domain, Tf, ss2tf, tf2ss};
use tiller::plants::Fossen3Dof;
use tiller::{Mat, MatRef};

const PRINTED: f64 = 5e-4;

fn assert_close(what: &str, got: MatRef<f64>, want: &Mat<f64>, tol: f64) {
    assert_eq!(
        (got.nrows(), got.ncols()),
        (want.nrows(), want.ncols()),
        "{what}: shape"
    );
    for i in 0..want.nrows() {
        for j in 0..want.ncols() {
            let (g, w) = (got[(i, j)], want[(i, j)]);
            assert!(
                (g - w).abs() <= tol,
                "{what}[{i}][{j}]: got {g}, want {w} (tol {tol})"
            );
        }
    }
}

fn assert_vec(what: &str, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(
        got.len(),
        want.len(),
        "{what}: length of {got:?} vs {want:?}"
    );
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= tol,
            "{what}[{k}]: got {g}, want {w} (tol {tol})"
        );
    }
}

struct UsvExpected {
    xg: f64,
    mass: Mat<f64>,
    a_c: Mat<f64>,
    b_c: Mat<f64>,
    ad: Mat<f64>,
    bd: Mat<f64>,
    tf_num: Vec<Vec<Vec<f64>>>,
    tf_den: Vec<Vec<Vec<f64>>>,
}

fn usv_xg0() -> UsvExpected {
    // usv_xg0_dlqr.toml: eqs. (3.4), (3.9), (4.1), (3.36).
    UsvExpected {
        xg: 0.0,
        mass: m(&[&[19.0, 0.0, 0.0], &[0.0, 35.2, 0.0], &[0.0, 0.0, 1.98]]),
        a_c: m(&[
            &[-0.2105, 0.0, 0.0],
            &[0.0, -0.1705, 0.0],
            &[0.0, 0.0, -0.5051],
        ]),
        b_c: m(&[
            &[0.0526, 0.0, 0.0],
            &[0.0, 0.0284, 0.0],
            &[0.0, 0.0, 0.5051],
        ]),
        ad: m(&[
            &[0.9792, 0.0, 0.0],
            &[0.0, 0.9831, 0.0],
            &[0.0, 0.0, 0.9507],
        ]),
        bd: m(&[
            &[0.0052, 0.0, 0.0],
            &[0.0, 0.0028, 0.0],
            &[0.0, 0.0, 0.0493],
        ]),
        tf_num: vec![
            vec![vec![0.0526], vec![0.0], vec![0.0]],
            vec![vec![0.0], vec![0.0284], vec![0.0]],
            vec![vec![0.0], vec![0.0], vec![0.5051]],
        ],
        tf_den: vec![
            vec![vec![1.0, 0.2105], vec![1.0], vec![1.0]],
            vec![vec![1.0], vec![1.0, 0.1705], vec![1.0]],
            vec![vec![1.0], vec![1.0], vec![1.0, 0.5051]],
        ],
    }
}

fn usv_full() -> UsvExpected {
    // usv_full_dlqr.toml: eqs. (3.1), (3.10), (4.21), (3.37).
    let d2 = vec![1.0, 0.6803, 0.0867];
    UsvExpected {
        xg: -0.04,
        mass: m(&[
            &[19.0, 0.0, 0.0],
            &[0.0, 35.2, -0.704],
            &[0.0, -0.704, 1.98],
        ]),
        a_c: m(&[
            &[-0.2105, 0.0, 0.0],
            &[0.0, -0.1717, -0.0102],
            &[0.0, -0.0610, -0.5087],
        ]),
        b_c: m(&[
            &[0.0526, 0.0, 0.0],
            &[0.0, 0.0286, 0.0102],
            &[0.0, 0.0102, 0.5087],
        ]),
        ad: m(&[
            &[0.9792, 0.0, 0.0],
            &[0.0, 0.9830, -0.0010],
            &[0.0, -0.0059, 0.9504],
        ]),
        bd: m(&[
            &[0.0052, 0.0, 0.0],
            &[0.0, 0.0028, 0.0010],
            &[0.0, 0.0010, 0.0496],
        ]),
        tf_num: vec![
            vec![vec![0.0526], vec![0.0], vec![0.0]],
            // The printed 0.0144 is 0.014451 truncated; 5e-4 absolute covers it.
            vec![vec![0.0], vec![0.0286, 0.0144], vec![0.0102, 0.0]],
            vec![vec![0.0], vec![0.0102, 0.0], vec![0.5087, 0.0867]],
        ],
        tf_den: vec![
            vec![vec![1.0, 0.2105], vec![1.0], vec![1.0]],
            vec![vec![1.0], d2.clone(), d2.clone()],
            vec![vec![1.0], d2.clone(), d2],
        ],
    }
}

fn check_usv(e: UsvExpected) {
    let plant = Fossen3Dof::cybership1(e.xg);
    assert_close("M", plant.mass_matrix().as_ref(), &e.mass, 1e-12);
    let sys = plant.linear_model().unwrap();
    assert_close("A", sys.a(), &e.a_c, PRINTED);
    assert_close("B", sys.b(), &e.b_c, PRINTED);
    let sd = c2d(&sys, 0.1, Method::Zoh).unwrap();
    assert_close("Ad", sd.a(), &e.ad, PRINTED);
    assert_close("Bd", sd.b(), &e.bd, PRINTED);
    assert_eq!(sd.ts(), Some(0.1));
    let g = ss2tf(&sys).unwrap();
    for i in 0..3 {
        for j in 0..3 {
            let t = g.get(i, j);
            assert_vec(
                &format!("num({i},{j})"),
                t.num().coeffs(),
                &e.tf_num[i][j],
                PRINTED,
            );
            assert_vec(
                &format!("den({i},{j})"),
                t.den().coeffs(),
                &e.tf_den[i][j],
                PRINTED,
            );
        }
    }
}

#[test]
fn usv_xg0_model_zoh_and_transfer_matrix() {
    check_usv(usv_xg0());
}

#[test]
fn usv_full_model_zoh_and_transfer_matrix() {
    check_usv(usv_full());
}

#[test]
fn usv_full_tf_numerator_is_not_truncated() {
    // The printed 0.0144 of eq. (3.37) is a truncation of 0.014451...
    let g = ss2tf(&Fossen3Dof::cybership1(-0.04).linear_model().unwrap()).unwrap();
    let c = g.get(1, 1).num().coeffs()[1];
    assert!((c - 0.014451).abs() < 5e-6, "{c}");
}

#[test]
fn helicopter_dc_gain_and_ranks() {
    // eq. (13): Ks = C (I − A)⁻¹ B.
    let sys = helicopter();
    let ks = m(&[&[4.4654, -2.2757], &[0.0324, 1.3932]]);
    assert_close("Ks", sys.dcgain().unwrap().as_ref(), &ks, PRINTED);
    assert_eq!(ctrb_rank(&sys, None).unwrap(), 4);
    assert_eq!(obsv_rank(&sys, None).unwrap(), 4);
    assert!(sys.is_stable().unwrap());
}

#[test]
fn bench_c2d_and_d2c() {
    let ct = Tf::new(&[0.1701], &[1.0, 0.2673], Domain::Continuous).unwrap();
    let dt = c2d_tf(&ct, 0.01, Method::Zoh).unwrap();
    // eq. (4.4)/(4.5): 0.001699/(z − 0.99733).
    assert!(
        (dt.num().coeffs()[0] - 0.001699).abs() < 5e-7,
        "{:?}",
        dt.num()
    );
    assert!(
        (dt.den().coeffs()[1] + 0.99733).abs() < 5e-6,
        "{:?}",
        dt.den()
    );
    // d2c of the *printed* 0.001699/(z − 0.9973) gives s = ln(0.9973)/0.01 = −0.27037, not the
    // thesis's −0.2673: the thesis converted the unrounded pole 0.99733 of eq. (4.4).
    let printed = Tf::new(
        &[0.001699],
        &[1.0, -0.9973],
        Domain::discrete(0.01).unwrap(),
    )
    .unwrap();
    let back = d2c_tf(&printed, Method::Zoh).unwrap();
    let pole = back.poles().unwrap()[0];
    assert!((pole.re + 0.27037).abs() < 5e-6 && pole.im == 0.0, "{pole}");
    // and the unrounded pole gives the thesis's value
    let unrounded = Tf::new(
        &[0.001699],
        &[1.0, -0.99733],
        Domain::discrete(0.01).unwrap(),
    )
    .unwrap();
    let p2 = d2c_tf(&unrounded, Method::Zoh).unwrap().poles().unwrap()[0];
    assert!((p2.re + 0.2673).abs() < 5e-4, "{p2}");
    // state-space d2c gives the same pole
    let ss = d2c(&tf2ss(&printed).unwrap(), Method::Zoh).unwrap();
    assert!((ss.a()[(0, 0)] + 0.27037).abs() < 5e-6);
}
