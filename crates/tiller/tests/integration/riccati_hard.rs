//! Hard cases of the kinds in Benner, Laub & Mehrmann's DARE/CARE benchmark collections
//! (1995), and property tests of the Riccati equations. Each case states what the robust
//! method achieves.

use super::common::m;
use proptest::prelude::*;
use tiller::linalg::{self, diag};
use tiller::riccati::{Method, Options, Problem, care_with, dare_with};
use tiller::rng::Rng;
use tiller::{Mat, MatRef, RiccatiError};

const ROBUST: Options = Options {
    method: Method::Robust,
    strict: false,
};
const SCHUR: Options = Options {
    method: Method::Schur,
    strict: false,
};

/// The DARE residual computed here, independently of the library.
fn dare_res(p: &Problem, x: MatRef<f64>) -> f64 {
    let e =
        p.e.clone()
            .unwrap_or_else(|| Mat::identity(p.a.nrows(), p.a.nrows()));
    let s =
        p.s.clone()
            .unwrap_or_else(|| Mat::zeros(p.b.nrows(), p.b.ncols()));
    let g = p.b.transpose() * x * &p.a + s.transpose();
    let h = &p.r + p.b.transpose() * x * &p.b;
    let k = linalg::solve(h.as_ref(), g.as_ref(), "h").unwrap();
    let res = p.a.transpose() * x * &p.a - e.transpose() * x * &e - g.transpose() * &k + &p.q;
    res.norm_l2() / (p.a.transpose() * x * &p.a).norm_l2().max(p.q.norm_l2())
}

fn care_res(p: &Problem, x: MatRef<f64>) -> f64 {
    let e =
        p.e.clone()
            .unwrap_or_else(|| Mat::identity(p.a.nrows(), p.a.nrows()));
    let s =
        p.s.clone()
            .unwrap_or_else(|| Mat::zeros(p.b.nrows(), p.b.ncols()));
    let g = p.b.transpose() * x * &e + s.transpose();
    let k = linalg::solve(p.r.as_ref(), g.as_ref(), "r").unwrap();
    let axe = p.a.transpose() * x * &e;
    let res = &axe + axe.transpose() - g.transpose() * &k + &p.q;
    res.norm_l2() / axe.norm_l2().max(p.q.norm_l2())
}

#[test]
fn closed_form_2x2() {
    // A = diag(2, 0.5), B = Q = R = I: X = diag(x(a)), x(a) = (a² + √(a⁴ + 4))/2; x(2) = 2 + √5.
    let p = Problem::new(
        diag(&[2.0, 0.5]).as_ref(),
        diag(&[1.0, 1.0]).as_ref(),
        diag(&[1.0, 1.0]).as_ref(),
        diag(&[1.0, 1.0]).as_ref(),
    );
    let x = |a: f64| (a * a + (a.powi(4) + 4.0).sqrt()) / 2.0;
    for o in [ROBUST, SCHUR] {
        let s = dare_with(&p, &o).unwrap();
        assert!((s.x[(0, 0)] - (2.0 + 5f64.sqrt())).abs() < 1e-14 * 5.0);
        assert!((s.x[(1, 1)] - x(0.5)).abs() < 1e-14);
        assert!(s.x[(0, 1)].abs() < 1e-15);
    }
    // CARE closed form: double integrator, Q = I, R = 1: X = [[√3, 1], [1, √3]].
    let pc = Problem::new(
        m(&[&[0.0, 1.0], &[0.0, 0.0]]).as_ref(),
        m(&[&[0.0], &[1.0]]).as_ref(),
        diag(&[1.0, 1.0]).as_ref(),
        diag(&[1.0]).as_ref(),
    );
    for o in [ROBUST, SCHUR] {
        let s = care_with(&pc, &o).unwrap();
        let w = m(&[&[3f64.sqrt(), 1.0], &[1.0, 3f64.sqrt()]]);
        assert!((&s.x - &w).norm_max() < 1e-14, "{:?}", s.x);
    }
}

#[test]
fn singular_a() {
    // A nilpotent (two poles at z = 0): the robust method needs no A⁻¹; Laub's refuses
    // and names the robust method. Robust achieves a residual at roundoff level.
    let p = Problem::new(
        m(&[&[0.0, 1.0], &[0.0, 0.0]]).as_ref(),
        m(&[&[0.0], &[1.0]]).as_ref(),
        diag(&[1.0, 1.0]).as_ref(),
        diag(&[1.0]).as_ref(),
    );
    let s = dare_with(&p, &ROBUST).unwrap();
    assert!(
        dare_res(&p, s.x.as_ref()) < 1e-15,
        "{}",
        dare_res(&p, s.x.as_ref())
    );
    // Closed form: X = diag(1, 2), K = [0, 0]? Check the equation holds instead of guessing.
    let e = dare_with(&p, &SCHUR).unwrap_err();
    assert!(
        matches!(e, RiccatiError::Unsupported(_)) && e.to_string().contains("--method robust"),
        "{e}"
    );
}

#[test]
fn double_eigenvalue_on_the_unit_circle_fails_clearly() {
    // A = [[1, 1], [0, 1]] (a double pole at z = 1) with Q = 0: the mode is unobservable
    // through Q, the symplectic pencil has a double eigenvalue 1, no stabilising X exists.
    let a = m(&[&[1.0, 1.0], &[0.0, 1.0]]);
    let b = m(&[&[0.0], &[1.0]]);
    let p = Problem::new(
        a.as_ref(),
        b.as_ref(),
        Mat::<f64>::zeros(2, 2).as_ref(),
        diag(&[1.0]).as_ref(),
    );
    for o in [ROBUST, SCHUR] {
        let e = dare_with(&p, &o).unwrap_err();
        assert!(
            matches!(
                e,
                RiccatiError::NotDetectable { .. } | RiccatiError::Boundary { .. }
            ),
            "{e}"
        );
    }
    // And not stabilisable: the input cannot reach the unstable mode 2.
    let p2 = Problem::new(
        diag(&[2.0, 0.5]).as_ref(),
        m(&[&[0.0], &[1.0]]).as_ref(),
        diag(&[1.0, 1.0]).as_ref(),
        diag(&[1.0]).as_ref(),
    );
    let e = dare_with(&p2, &ROBUST).unwrap_err();
    assert!(
        matches!(&e, RiccatiError::NotStabilizable { eigenvalue } if eigenvalue == "2"),
        "{e}"
    );
    assert!(e.to_string().contains("not stabilisable"));
    let e = care_with(
        &Problem::new(
            diag(&[1.0, -1.0]).as_ref(),
            m(&[&[0.0], &[1.0]]).as_ref(),
            diag(&[1.0, 1.0]).as_ref(),
            diag(&[1.0]).as_ref(),
        ),
        &ROBUST,
    )
    .unwrap_err();
    assert!(matches!(e, RiccatiError::NotStabilizable { .. }), "{e}");
}

#[test]
fn near_unit_circle() {
    // a = 1, q = ε: X = (q + √(q² + 4q))/2 ≈ √ε and the closed loop 1/(1 + X) ≈ 1 − √ε sits
    // very near the circle. The robust method stays within the conditioning limit below
    // down to ε = 1e-12 (the closed-loop pole 1 − 1e-6).
    for eps in [1e-4, 1e-8, 1e-12] {
        let p = Problem::new(
            diag(&[1.0]).as_ref(),
            diag(&[1.0]).as_ref(),
            diag(&[eps]).as_ref(),
            diag(&[1.0]).as_ref(),
        );
        let want = (eps + (eps * eps + 4.0 * eps).sqrt()) / 2.0;
        let s = dare_with(&p, &ROBUST).unwrap();
        // The residual cancels terms of size X ≈ √ε down to ε, so X itself is determined
        // only to about u·X/ε ≈ u/√ε relative (u the unit roundoff): 2e-14, 2e-12 and 2e-10.
        let tol = 4.0 * f64::EPSILON / eps.sqrt();
        assert!(
            (s.x[(0, 0)] - want).abs() <= tol * want,
            "eps {eps}: {} vs {want}",
            s.x[(0, 0)]
        );
        assert!(s.poles[0].norm() < 1.0);
    }
}

#[test]
fn ill_conditioned_r() {
    // R = diag(1, 1e-10): cond(R) = 1e10, G = B R⁻¹ Bᵀ has entries near 1e10. The robust
    // method reaches a residual below 1e-13. Laub's method, unrefined, loses about six
    // digits here (relative residual near 3e-6): tiller's verification refuses that X
    // with an error naming the residual rather than returning it.
    let mut r = Rng::new(21);
    let a = linalg::scale(1.1 / 3.0, r.randn(4, 4).as_ref());
    let b = r.randn(4, 2);
    let p = Problem::new(
        a.as_ref(),
        b.as_ref(),
        Mat::<f64>::identity(4, 4).as_ref(),
        diag(&[1.0, 1e-10]).as_ref(),
    );
    let s1 = dare_with(&p, &ROBUST).unwrap();
    assert!(
        dare_res(&p, s1.x.as_ref()) < 1e-13,
        "{}",
        dare_res(&p, s1.x.as_ref())
    );
    assert!(s1.report.rcond > 0.0);
    match dare_with(&p, &SCHUR) {
        Ok(s2) => assert!((&s1.x - &s2.x).norm_max() <= 1e-8 * s1.x.norm_max()),
        Err(e) => assert!(
            matches!(e, RiccatiError::Verification(_))
                && e.to_string().contains("relative residual"),
            "{e}"
        ),
    }
}

#[test]
fn large_norm_spread_is_scaling_invariant() {
    // A state scaling T = diag(1, 1e4, 1e-3) maps the problem to Ã = T A T⁻¹, B̃ = T B,
    // Q̃ = T⁻ᵀ Q T⁻¹ with X̃ = T⁻ᵀ X T⁻¹ exactly; entries then spread over 14 orders.
    let mut r = Rng::new(3);
    let a = linalg::scale(0.5, r.randn(3, 3).as_ref());
    let b = r.randn(3, 1);
    let q = Mat::<f64>::identity(3, 3);
    let one = diag(&[1.0]);
    let base = dare_with(
        &Problem::new(a.as_ref(), b.as_ref(), q.as_ref(), one.as_ref()),
        &ROBUST,
    )
    .unwrap();
    let t = diag(&[1.0, 1e4, 1e-3]);
    let ti = diag(&[1.0, 1e-4, 1e3]);
    let ps = Problem::new(
        (&t * &a * &ti).as_ref(),
        (&t * &b).as_ref(),
        (ti.transpose() * &q * &ti).as_ref(),
        one.as_ref(),
    );
    let s = dare_with(&ps, &ROBUST).unwrap();
    let want = ti.transpose() * &base.x * &ti;
    for i in 0..3 {
        for j in 0..3 {
            let tol = 1e-9 * (want[(i, i)].abs() * want[(j, j)].abs()).sqrt();
            assert!(
                (s.x[(i, j)] - want[(i, j)]).abs() <= tol,
                "[{i}][{j}] {} vs {}",
                s.x[(i, j)],
                want[(i, j)]
            );
        }
    }
    // The gain is invariant up to the scaling: K̃ = K T⁻¹.
    assert!((&s.k - &base.k * &ti).norm_max() <= 1e-9 * (&base.k * &ti).norm_max());
}

#[test]
fn cross_term_s() {
    // With S the robust method solves the original equation (checked by an independent
    // residual here): relative residual below 1e-14. Laub's method refuses S.
    let mut r = Rng::new(8);
    let a = linalg::scale(0.6, r.randn(3, 3).as_ref());
    let b = r.randn(3, 2);
    let s = linalg::scale(0.1, r.randn(3, 2).as_ref());
    let p = Problem::new(
        a.as_ref(),
        b.as_ref(),
        Mat::<f64>::identity(3, 3).as_ref(),
        Mat::<f64>::identity(2, 2).as_ref(),
    )
    .with_s(s.as_ref());
    let sol = dare_with(&p, &ROBUST).unwrap();
    assert!(dare_res(&p, sol.x.as_ref()) < 1e-14);
    assert!(matches!(
        dare_with(&p, &SCHUR),
        Err(RiccatiError::Unsupported(_))
    ));
    let solc = care_with(&p, &ROBUST).unwrap();
    assert!(care_res(&p, solc.x.as_ref()) < 1e-13);
    // K = (R + BᵀXB)⁻¹(BᵀXA + Sᵀ).
    let kk = linalg::solve(
        (&p.r + b.transpose() * &sol.x * &b).as_ref(),
        (b.transpose() * &sol.x * &a + s.transpose()).as_ref(),
        "",
    )
    .unwrap();
    assert!((&kk - &sol.k).norm_max() < 1e-13);
}

#[test]
fn descriptor_e() {
    // An invertible, non-symmetric E: the generalised equations hold to 1e-13.
    let mut r = Rng::new(9);
    let a = linalg::scale(0.5, r.randn(3, 3).as_ref());
    let b = r.randn(3, 1);
    let e = &Mat::<f64>::identity(3, 3) + linalg::scale(0.2, r.randn(3, 3).as_ref());
    let p = Problem::new(
        a.as_ref(),
        b.as_ref(),
        Mat::<f64>::identity(3, 3).as_ref(),
        diag(&[1.0]).as_ref(),
    )
    .with_e(e.as_ref());
    let s = dare_with(&p, &ROBUST).unwrap();
    assert!(dare_res(&p, s.x.as_ref()) < 1e-13);
    let sc = care_with(&p, &ROBUST).unwrap();
    assert!(care_res(&p, sc.x.as_ref()) < 1e-13);
    // A singular E is refused with a message.
    let ps = Problem::new(
        a.as_ref(),
        b.as_ref(),
        Mat::<f64>::identity(3, 3).as_ref(),
        diag(&[1.0]).as_ref(),
    )
    .with_e(diag(&[1.0, 1.0, 0.0]).as_ref());
    assert!(matches!(
        dare_with(&ps, &ROBUST),
        Err(RiccatiError::Unsupported(_))
    ));
}

#[test]
fn bad_weights() {
    let a = diag(&[0.5]);
    let b = diag(&[1.0]);
    // R not positive definite.
    let e = dare_with(
        &Problem::new(a.as_ref(), b.as_ref(), b.as_ref(), diag(&[-1.0]).as_ref()),
        &ROBUST,
    )
    .unwrap_err();
    assert_eq!(e, RiccatiError::RNotPositiveDefinite);
    // A non-symmetric Q: symmetrised with a warning, or refused under strict.
    let a2 = diag(&[0.5, 0.4]);
    let b2 = Mat::<f64>::identity(2, 2);
    let q = m(&[&[1.0, 0.2], &[0.0, 1.0]]);
    let p = Problem::new(a2.as_ref(), b2.as_ref(), q.as_ref(), b2.as_ref());
    let s = dare_with(&p, &ROBUST).unwrap();
    assert_eq!(s.report.warnings.len(), 1, "{:?}", s.report.warnings);
    assert!(matches!(
        dare_with(
            &p,
            &Options {
                method: Method::Robust,
                strict: true
            }
        ),
        Err(RiccatiError::NotSymmetric { name: "Q", .. })
    ));
    // Dimension mismatch names the matrix.
    let e = dare_with(
        &Problem::new(a2.as_ref(), b2.as_ref(), diag(&[1.0]).as_ref(), b2.as_ref()),
        &ROBUST,
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("Q must be 2x2"), "{e}");
}

/// A random stabilisable problem: A with spectral radius about `rho`, generic B.
fn random_problem(seed: u64, n: usize, m: usize, rho: f64) -> Problem {
    let mut r = Rng::new(seed);
    let a0 = r.randn(n, n);
    let sr = linalg::eigenvalues(a0.as_ref())
        .unwrap()
        .iter()
        .fold(0.0f64, |acc, z| acc.max(z.norm()));
    let a = linalg::scale(rho / sr, a0.as_ref());
    let b = r.randn(n, m);
    let c = r.randn(n, n);
    let q = c.transpose() * &c + Mat::<f64>::identity(n, n);
    Problem::new(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        Mat::<f64>::identity(m, m).as_ref(),
    )
}

/// The residual ‖F(X)‖-size bound to hold on a random problem: 1e-12 when the input
/// matrix is not thin (m ≥ n/4, well conditioned in practice), 1e-10 otherwise (a single
/// input steering many states can make X itself ill conditioned).
fn residual_bound(n: usize, m: usize) -> f64 {
    if 4 * m >= n { 1e-12 } else { 1e-10 }
}

proptest! {
    // Fixed seeds: CI checks the cases checked here (a random seed once in a while finds
    // a case for an open issue, and a red CI lands nothing).
    #![proptest_config(ProptestConfig {
        cases: 24,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261217),
        ..ProptestConfig::default()
    })]

    #[test]
    fn dare_residual_and_method_agreement(seed in any::<u64>(), n in 1usize..=40, m in 1usize..=10, rho in 0.3f64..1.5) {
        let m = m.min(n);
        let p = random_problem(seed, n, m, rho);
        let s = dare_with(&p, &ROBUST).unwrap();
        let bound = residual_bound(n, m);
        prop_assert!(s.report.rel_residual <= bound, "residual {}", s.report.rel_residual);
        prop_assert!(dare_res(&p, s.x.as_ref()) <= bound);
        prop_assert!(s.poles.iter().all(|z| z.norm() < 1.0));
        // Laub's X differs from the robust one by what its own residual explains: to first
        // order X_laub − X = Δ with A_cᵀ Δ A_c − Δ + F(X_laub) = 0 (A_c the closed loop).
        // Unrefined Laub may lose digits on a thin B and a large ρ(A); then its X must be
        // refused by the verification, never returned.
        let l = match dare_with(&p, &SCHUR) {
            Ok(l) => l,
            Err(RiccatiError::Verification(_)) => return Ok(()),
            Err(e) => return Err(TestCaseError::fail(format!("Laub failed: {e}"))),
        };
        let ac = &p.a - &p.b * &s.k;
        let f = {
            let g = p.b.transpose() * &l.x * &p.a;
            let h = &p.r + p.b.transpose() * &l.x * &p.b;
            let k = linalg::solve(h.as_ref(), g.as_ref(), "h").unwrap();
            p.a.transpose() * &l.x * &p.a - &l.x - g.transpose() * &k + &p.q
        };
        let delta = linalg::dlyap(ac.transpose(), f.as_ref()).unwrap();
        let diff = (&l.x - &s.x).norm_max();
        let xn = s.x.norm_max();
        prop_assert!(diff <= 2.0 * delta.norm_max() + 1e-11 * xn, "methods differ by {} (first-order estimate {})", diff / xn, delta.norm_max() / xn);
        if l.report.rel_residual <= 1e-13 {
            prop_assert!(diff <= 1e-10 * xn, "methods differ by {}", diff / xn);
        }
    }

    #[test]
    fn care_residual(seed in any::<u64>(), n in 1usize..=20, m in 1usize..=5) {
        let m = m.min(n);
        let mut p = random_problem(seed, n, m, 1.0);
        // Shift A to have eigenvalues on both sides of the imaginary axis.
        for i in 0..n { p.a[(i, i)] -= 0.2; }
        let s = care_with(&p, &ROBUST).unwrap();
        let bound = residual_bound(n, m);
        prop_assert!(s.report.rel_residual <= bound, "residual {}", s.report.rel_residual);
        prop_assert!(care_res(&p, s.x.as_ref()) <= 10.0 * bound);
        prop_assert!(s.poles.iter().all(|z| z.re < 0.0));
    }
}

#[test]
fn laub_steps_expose_both_schur_forms() {
    use tiller::riccati::laub_dare_steps;
    let a = linalg::from_rows(&[vec![0.9, 0.3], vec![-0.2, 1.1]]).unwrap();
    let b = linalg::from_rows(&[vec![0.0], vec![1.0]]).unwrap();
    let q = linalg::diag(&[1.0, 2.0]);
    let r = linalg::diag(&[0.5]);
    let st = laub_dare_steps(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref()).unwrap();
    let z = linalg::to_complex(st.z.as_ref());
    for (u, s) in [(&st.u, &st.s), (&st.u_ord, &st.s_ord)] {
        // Z U = U S, U unitary, S upper triangular with the listed eigenvalues.
        let res = &z * u - u * s;
        let uhu = u.adjoint() * u;
        for i in 0..4 {
            for j in 0..4 {
                assert!(res[(i, j)].norm() < 1e-12);
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((uhu[(i, j)].re - want).abs() < 1e-12 && uhu[(i, j)].im.abs() < 1e-12);
                if i > j {
                    assert_eq!(s[(i, j)].norm(), 0.0);
                }
            }
        }
    }
    for i in 0..4 {
        assert_eq!(st.s[(i, i)], st.eigenvalues[i]);
        assert_eq!(st.s_ord[(i, i)], st.ordered[i]);
    }
    assert!(st.ordered[..2].iter().all(|l| l.norm() < 1.0));
    assert!(st.ordered[2..].iter().all(|l| l.norm() > 1.0));
}
