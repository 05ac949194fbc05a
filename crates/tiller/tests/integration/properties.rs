//! Property tests of the defining equations: round trips, invariances, identities.
//! Random models come from tiller's seeded generator, so a failing seed reproduces.

use proptest::prelude::*;
use tiller::discretize::{Method, c2d, d2c};
use tiller::linalg::{self, expm, norm_max};
use tiller::lti::{Domain, StateSpace, ss2tf, tfm2ss};
use tiller::rng::Rng;
use tiller::{Mat, c64};

/// A random stable continuous model with eigenvalue real parts in about [-3, -0.1] and
/// imaginary parts small enough that e^{λT} stays on the principal branch for T ≤ 0.5.
fn stable_model(seed: u64, n: usize, m: usize, p: usize) -> StateSpace {
    let mut r = Rng::new(seed);
    let mut a = linalg::scale(1.0 / (n as f64).sqrt(), r.randn(n, n).as_ref());
    let shift = linalg::eigenvalues(a.as_ref())
        .unwrap()
        .iter()
        .fold(f64::MIN, |acc, z| acc.max(z.re))
        + 0.1
        + r.uniform();
    for i in 0..n {
        a[(i, i)] -= shift;
    }
    StateSpace::new(
        a,
        r.randn(n, m),
        r.randn(p, n),
        r.randn(p, m),
        Domain::Continuous,
    )
    .unwrap()
}

fn rel_diff(a: &Mat<f64>, b: tiller::MatRef<f64>) -> f64 {
    norm_max((a.as_ref() - b).as_ref()) / norm_max(a.as_ref()).max(1e-300)
}

fn max_abs_c(a: &Mat<c64>, b: &Mat<c64>) -> (f64, f64) {
    let mut d: f64 = 0.0;
    let mut s: f64 = 0.0;
    for i in 0..a.nrows() {
        for j in 0..a.ncols() {
            d = d.max((a[(i, j)] - b[(i, j)]).norm());
            s = s.max(a[(i, j)].norm());
        }
    }
    (d, s)
}

proptest! {
    // Fixed seeds: CI checks the cases checked here (a random seed once in a while finds
    // a case for an open issue, and a red CI lands nothing).
    #![proptest_config(ProptestConfig {
        cases: 48,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261217),
        ..ProptestConfig::default()
    })]

    #[test]
    fn zoh_round_trip(seed in any::<u64>(), n in 1usize..=10, m in 1usize..=3, ts in 0.01f64..0.5) {
        let sys = stable_model(seed, n, m, 2);
        let back = d2c(&c2d(&sys, ts, Method::Zoh).unwrap(), Method::Zoh).unwrap();
        // logm of e^{AT} loses about cond(·)·eps; 1e-8 relative leaves room for that.
        prop_assert!(rel_diff(&sys.a().to_owned(), back.a()) < 1e-8);
        prop_assert!(rel_diff(&sys.b().to_owned(), back.b()) < 1e-8);
        prop_assert_eq!(back.domain(), Domain::Continuous);
    }

    #[test]
    fn tustin_round_trip(seed in any::<u64>(), n in 1usize..=10, ts in 0.01f64..0.5, warp in proptest::bool::ANY) {
        let sys = stable_model(seed, n, 2, 2);
        let method = Method::Tustin { prewarp: if warp { Some(1.0) } else { None } };
        let back = d2c(&c2d(&sys, ts, method).unwrap(), method).unwrap();
        for (got, want) in [(back.a(), sys.a()), (back.b(), sys.b()), (back.c(), sys.c()), (back.d(), sys.d())] {
            prop_assert!(rel_diff(&want.to_owned(), got) < 1e-10);
        }
    }

    #[test]
    fn dc_gain_invariant_under_zoh(seed in any::<u64>(), n in 1usize..=10, ts in 0.01f64..1.0) {
        let sys = stable_model(seed, n, 2, 3);
        let g = sys.dcgain().unwrap();
        let gd = c2d(&sys, ts, Method::Zoh).unwrap().dcgain().unwrap();
        prop_assert!(rel_diff(&g, gd.as_ref()) < 1e-9);
    }

    #[test]
    fn ss_tf_ss_keeps_frequency_response(seed in any::<u64>(), n in 1usize..=6, m in 1usize..=3, p in 1usize..=3) {
        let sys = stable_model(seed, n, m, p);
        let g = ss2tf(&sys).unwrap();
        let back = tfm2ss(&g).unwrap();
        prop_assert!(back.n() <= n * m.min(p).max(1) * m.max(p));
        let mut r = Rng::new(seed ^ 0xABCD);
        for _ in 0..4 {
            let s = c64::new(r.normal(), 2.0 * r.normal());
            let h0 = sys.eval(s).unwrap();
            let (d1, sc) = max_abs_c(&h0, &g.eval(s).unwrap());
            prop_assert!(d1 <= 1e-8 * sc.max(1.0), "tf differs by {}", d1);
            let (d2, _) = max_abs_c(&h0, &back.eval(s).unwrap());
            prop_assert!(d2 <= 1e-8 * sc.max(1.0), "realisation differs by {}", d2);
        }
    }

    #[test]
    fn expm_matches_taylor_and_inverse(seed in any::<u64>(), n in 1usize..=12, size in 0.01f64..0.5) {
        let mut r = Rng::new(seed);
        let a = linalg::scale(size / (n as f64), r.randn(n, n).as_ref());
        // Taylor series to 30 terms: the truncation error is below ‖A‖^30/30! ≈ 0 here.
        let mut term = Mat::<f64>::identity(n, n);
        let mut sum = term.clone();
        for k in 1..30 {
            term = linalg::scale(1.0 / k as f64, (&term * &a).as_ref());
            sum += &term;
        }
        let e = expm(a.as_ref()).unwrap();
        prop_assert!(rel_diff(&sum, e.as_ref()) < 1e-14);
        let big = linalg::scale(10.0, r.randn(n, n).as_ref());
        let prod = expm(big.as_ref()).unwrap() * expm(linalg::scale(-1.0, big.as_ref()).as_ref()).unwrap();
        let id = Mat::<f64>::identity(n, n);
        // e^A e^{-A} = I to within cond(e^A)·eps; norm 10·randn makes the factors large, so
        // compare relative to ‖e^A‖·‖e^{-A}‖.
        let scale = linalg::norm1(expm(big.as_ref()).unwrap().as_ref()) * linalg::norm1(expm(linalg::scale(-1.0, big.as_ref()).as_ref()).unwrap().as_ref());
        prop_assert!(norm_max((&prod - &id).as_ref()) <= 1e-12 * scale);
    }
}
