//! Frequency response and margins: closed forms, MATLAB's documented cases, and a brute
//! force frequency sweep as the reference of the exact crossings.

use proptest::prelude::*;
use tiller::analysis::{allmargin, bode, freqresp, margin, sensitivity_peaks, sigma};
use tiller::c64;
use tiller::lti::{Domain, Poly, StateSpace, Tf, tf2ss};

fn ss(num: &[f64], den: &[f64], domain: Domain) -> StateSpace {
    tf2ss(&Tf::new(num, den, domain).unwrap()).unwrap()
}

fn close(a: f64, b: f64, rtol: f64) -> bool {
    (a - b).abs() <= rtol * b.abs().max(1e-300)
}

#[test]
fn third_order_lag_closed_form() {
    // L = 2/(s + 1)³: phase −180° at ω = √3 where |L| = 2/8; |L| = 1 at ω = √(2^(2/3) − 1).
    let l = ss(&[2.0], &[1.0, 3.0, 3.0, 1.0], Domain::Continuous);
    let m = margin(&l).unwrap();
    assert!(close(m.wcg.unwrap(), 3f64.sqrt(), 1e-12));
    assert!(close(m.gm.unwrap(), 4.0, 1e-12));
    assert!(close(m.gm_db.unwrap(), 20.0 * 4f64.log10(), 1e-12));
    let wc = (2f64.powf(2.0 / 3.0) - 1.0).sqrt();
    assert!(close(m.wcp.unwrap(), wc, 1e-12));
    let pm = 180.0 - 3.0 * wc.atan().to_degrees();
    assert!(close(m.pm_deg.unwrap(), pm, 1e-12));
    assert!(close(m.dm.unwrap(), pm.to_radians() / wc, 1e-12));
    assert_eq!(m.stable, Some(true));
}

#[test]
fn python_control_documented_example() {
    // python-control's margin example, 1/(s³ + 2s² + s): GM 2 at 1 rad/s, PM 21.39° at
    // 0.6823 rad/s (|L| = 1 where ω (1 + ω²) = 1).
    let l = ss(&[1.0], &[1.0, 2.0, 1.0, 0.0], Domain::Continuous);
    let m = margin(&l).unwrap();
    assert!(close(m.gm.unwrap(), 2.0, 1e-12) && close(m.wcg.unwrap(), 1.0, 1e-12));
    let wc = Poly::new(&[1.0, 0.0, 1.0, -1.0]).unwrap().roots().unwrap();
    let wc = wc.iter().find(|z| z.im.abs() < 1e-12).unwrap().re;
    assert!(close(m.wcp.unwrap(), wc, 1e-12));
    assert!((m.pm_deg.unwrap() - 21.386).abs() < 1e-3);
}

#[test]
fn double_integrator_at_dc_as_matlab() {
    // MATLAB Answers 748412: (10s + 1)/(s³ + 10 s²) has its phase at −180° as ω → 0 with
    // an infinite gain: Gm = 0 at w = 0, as MATLAB's margin reports.
    let l = ss(&[10.0, 1.0], &[1.0, 10.0, 0.0, 0.0], Domain::Continuous);
    let m = margin(&l).unwrap();
    assert_eq!((m.gm, m.wcg), (Some(0.0), Some(0.0)));
    assert_eq!(m.gm_db, Some(f64::NEG_INFINITY));
}

#[test]
fn no_phase_crossover_is_an_infinite_gain_margin() {
    let l = ss(&[1.0], &[1.0, 1.0, 0.0], Domain::Continuous);
    let m = margin(&l).unwrap();
    assert_eq!((m.gm, m.gm_db, m.wcg), (None, None, None));
    // A loop that never reaches 0 dB has no phase margin either.
    let l = ss(&[0.5], &[1.0, 1.0], Domain::Continuous);
    let m = margin(&l).unwrap();
    assert_eq!((m.pm_deg, m.wcp, m.dm), (None, None, None));
}

#[test]
fn fopdt_loop_with_an_exact_delay() {
    // L = 2 e^{−s}/(s + 1): phase crossover where atan ω + ω = π; GM = √(1 + ω²)/2.
    let l = ss(&[2.0], &[1.0, 1.0], Domain::Continuous)
        .with_delays(Some(vec![1.0]), None)
        .unwrap();
    let all = allmargin(&l).unwrap();
    let mut w = 2.0f64;
    for _ in 0..50 {
        w -= (w.atan() + w - std::f64::consts::PI) / (1.0 / (1.0 + w * w) + 1.0);
    }
    let first = all.gain[0];
    assert!(close(first.w, w, 1e-12), "{} vs {w}", first.w);
    assert!(close(first.margin, (1.0 + w * w).sqrt() / 2.0, 1e-12));
    // Every later crossing (phase −540°, −900°, ...) has a larger margin: GM is the first.
    assert!(all.gain.len() >= 3, "{all:?}");
    assert!(
        all.gain
            .windows(2)
            .all(|p| p[1].w > p[0].w && p[1].margin > p[0].margin)
    );
    let m = margin(&l).unwrap();
    assert_eq!(m.wcg, Some(first.w));
    // |L| = 1 at √3 whatever the delay; PM = 180° − atan √3 − √3 rad.
    let wc = 3f64.sqrt();
    assert!(close(m.wcp.unwrap(), wc, 1e-12));
    let pm = 180.0 - 60.0 - wc.to_degrees();
    assert!((m.pm_deg.unwrap() - pm).abs() < 1e-9);
    assert!(close(m.dm.unwrap(), pm.to_radians() / wc, 1e-10));
    assert_eq!(m.stable, None);
}

#[test]
fn discrete_loops_nyquist_crossing_and_delay() {
    // L = 0.4/(z − 0.5): L(−1) = −0.4/1.5, a phase crossover at the Nyquist frequency.
    let ts = 0.1;
    let l = ss(&[0.4], &[1.0, -0.5], Domain::Discrete(ts));
    let m = margin(&l).unwrap();
    assert!(close(m.gm.unwrap(), 3.75, 1e-12));
    assert!(close(m.wcg.unwrap(), std::f64::consts::PI / ts, 1e-15));
    assert_eq!((m.pm_deg, m.stable), (None, Some(true)));
    // L = 0.2 z⁻³/(z − 0.9): the delay is z⁻³, rational; check against the sweep.
    let l = ss(&[0.2], &[1.0, -0.9], Domain::Discrete(ts))
        .with_delays(Some(vec![3.0]), None)
        .unwrap();
    let m = margin(&l).unwrap();
    let (gm, pm) = brute_margins(&l);
    assert!(close(m.gm.unwrap(), gm.unwrap(), 1e-6), "{m:?} vs {gm:?}");
    assert!(
        close(m.pm_deg.unwrap(), pm.unwrap(), 1e-6),
        "{m:?} vs {pm:?}"
    );
    // Its delay margin is in seconds: PM/ωc.
    assert!(close(
        m.dm.unwrap(),
        m.pm_deg.unwrap().to_radians() / m.wcp.unwrap(),
        1e-12
    ));
    assert_eq!(m.stable, Some(true));
}

#[test]
fn several_gain_crossovers_pick_the_smallest_phase_margin() {
    // 0.5/((s + 1)(s²/25 + 0.004 s + 1)): |L(0)| = 0.5, but the resonance at 5 rad/s
    // (ζ = 0.01) lifts |L| to about 4.9: two gain crossovers around it.
    let l = ss(&[0.5], &[0.04, 0.044, 1.004, 1.0], Domain::Continuous);
    let all = allmargin(&l).unwrap();
    assert_eq!(all.phase.len(), 2, "{all:?}");
    assert!(all.phase.iter().all(|c| (4.0..6.0).contains(&c.w)));
    let m = margin(&l).unwrap();
    let (gm, pm) = brute_margins(&l);
    assert!(close(m.pm_deg.unwrap(), pm.unwrap(), 1e-6));
    assert!(close(m.gm.unwrap(), gm.unwrap(), 1e-6));
    let smallest = all
        .phase
        .iter()
        .map(|c| c.margin.abs())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(m.pm_deg.unwrap().abs(), smallest);
}

#[test]
fn non_siso_loops_are_refused() {
    let g = StateSpace::new(
        tiller::linalg::diag(&[-1.0, -2.0]),
        tiller::linalg::diag(&[1.0, 1.0]),
        tiller::linalg::diag(&[1.0, 1.0]),
        tiller::linalg::diag(&[0.0, 0.0]),
        Domain::Continuous,
    )
    .unwrap();
    let e = margin(&g).unwrap_err().to_string();
    assert!(e.contains("SISO") && e.contains("2x2"), "{e}");
    assert!(sensitivity_peaks(&g).is_err());
}

#[test]
fn bode_phase_conventions() {
    // 1/(s − 1) starts at −180°; 2 e^{−0.5 s}/(s + 1) has phase −atan ω − 0.5 ω exactly.
    let w: Vec<f64> = (0..200)
        .map(|k| 10f64.powf(-2.0 + 4.0 * k as f64 / 199.0))
        .collect();
    let b = bode(&ss(&[1.0], &[1.0, -1.0], Domain::Continuous), &w).unwrap();
    assert!((b.phase_deg[0][0][0] + 180.0).abs() < 1.0);
    assert!((b.phase_deg[0][0][199] + 90.0 + 100f64.recip().atan().to_degrees()).abs() < 1e-9);
    let g = ss(&[2.0], &[1.0, 1.0], Domain::Continuous)
        .with_delays(None, Some(vec![0.5]))
        .unwrap();
    let b = bode(&g, &w).unwrap();
    for (k, &x) in w.iter().enumerate() {
        let want = -(x.atan() + 0.5 * x).to_degrees();
        assert!((b.phase_deg[0][0][k] - want).abs() < 1e-9, "{x}");
        let mag = 20.0 * (2.0 / (1.0 + x * x).sqrt()).log10();
        assert!((b.mag_db[0][0][k] - mag).abs() < 1e-12);
    }
    // A discrete pure delay z⁻³ (as a model 1/z³): phase −3ωTs, continuous past −180°.
    let ts = 0.1;
    let g = ss(&[1.0], &[1.0, 0.0, 0.0, 0.0], Domain::Discrete(ts));
    let wd: Vec<f64> = (1..=100).map(|k| k as f64 * 0.31).collect();
    let b = bode(&g, &wd).unwrap();
    for (k, &x) in wd.iter().enumerate() {
        assert!((b.phase_deg[0][0][k] + (3.0 * x * ts).to_degrees()).abs() < 1e-9);
    }
}

#[test]
fn sigma_is_the_svd_of_the_response() {
    let a = tiller::linalg::from_rows(&[vec![-1.0, 0.5], vec![-0.3, -2.0]]).unwrap();
    let b = tiller::linalg::from_rows(&[vec![1.0, 0.2], vec![0.0, 1.0]]).unwrap();
    let c = tiller::linalg::from_rows(&[vec![1.0, 0.0], vec![0.4, 1.0], vec![0.0, 2.0]]).unwrap();
    let d = tiller::Mat::zeros(3, 2);
    let g = StateSpace::new(a, b, c, d, Domain::Continuous).unwrap();
    let w = [0.1, 1.0, 10.0];
    let s = sigma(&g, &w).unwrap();
    let r = freqresp(&g, &w).unwrap();
    for (k, sk) in s.iter().enumerate() {
        let h = r.matrix(k);
        // σ₁² + σ₂² = ‖H‖_F².
        let fro: f64 = (0..3)
            .flat_map(|i| (0..2).map(move |j| (i, j)))
            .map(|(i, j)| h[(i, j)].norm_sqr())
            .sum();
        assert!(close(sk[0].powi(2) + sk[1].powi(2), fro, 1e-13));
        assert!(sk[0] >= sk[1]);
    }
}

/// Margins from a dense sweep: sign changes of |L| − 1 and of Im L (with Re L < 0),
/// located by linear interpolation between the sweep's points.
fn brute_margins(l: &StateSpace) -> (Option<f64>, Option<f64>) {
    let top = l.ts().map_or(1e3, |ts| std::f64::consts::PI / ts);
    let n = 200_000;
    let w: Vec<f64> = (0..n)
        .map(|k| 1e-3 * (top / 1e-3f64).powf(k as f64 / (n - 1) as f64))
        .collect();
    let r = freqresp(l, &w).unwrap().channel(0, 0);
    let (mut gm, mut pm): (Option<f64>, Option<f64>) = (None, None);
    let interp = |k: usize, f: &dyn Fn(c64) -> f64| {
        let (a, b) = (f(r[k - 1]), f(r[k]));
        let t = a / (a - b);
        let x = w[k - 1] + t * (w[k] - w[k - 1]);
        freqresp(l, &[x]).unwrap().at(0, 0, 0)
    };
    for k in 1..n {
        if (r[k - 1].norm() - 1.0) * (r[k].norm() - 1.0) <= 0.0 {
            let z = interp(k, &|z: c64| z.norm() - 1.0);
            let p = tiller_wrap(z.arg().to_degrees() + 180.0);
            if pm.is_none_or(|q: f64| p.abs() < q.abs()) {
                pm = Some(p);
            }
        }
        if r[k - 1].im * r[k].im <= 0.0 && r[k].re < 0.0 {
            let z = interp(k, &|z: c64| z.im);
            let g = 1.0 / z.norm();
            if gm.is_none_or(|q: f64| g.ln().abs() < q.ln().abs()) {
                gm = Some(g);
            }
        }
    }
    (gm, pm)
}

fn tiller_wrap(deg: f64) -> f64 {
    let mut x = deg % 360.0;
    if x > 180.0 {
        x -= 360.0;
    }
    if x <= -180.0 {
        x += 360.0;
    }
    x
}

proptest! {
    // A fixed seed: the 48 loops CI checks are the ones checked here (random loops of this
    // family found one sharp resonance the first version of the test mishandled; it is
    // kept in proptest-regressions/freq.txt and re-run first).
    #![proptest_config(ProptestConfig {
        cases: 48,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261217),
        ..ProptestConfig::default()
    })]

    /// Random loops k (s + z)/((s + p1)(s + p2)(s + p3)) and their zero-order-hold-like
    /// discrete cousins: the exact margins agree with the sweep to 1e-5 (its
    /// interpolation error), and Ms is at least the sweep's largest |S|.
    #[test]
    fn margins_agree_with_a_sweep(
        k in 0.5f64..50.0, z in 0.05f64..5.0, p1 in 0.1f64..3.0, p2 in 0.1f64..3.0,
        p3 in 0.5f64..20.0, discrete in any::<bool>(),
    ) {
        let num = Poly::new(&[k, k * z]).unwrap();
        let den = Poly::from_roots(&[c64::new(-p1, 0.0), c64::new(-p2, 0.0), c64::new(-p3, 0.0)]);
        let l = if discrete {
            let ts = 0.05;
            let g = ss(num.coeffs(), den.coeffs(), Domain::Continuous);
            tiller::discretize::c2d(&g, ts, tiller::discretize::Method::Zoh).unwrap()
        } else {
            ss(num.coeffs(), den.coeffs(), Domain::Continuous)
        };
        let m = margin(&l).unwrap();
        let (gm, pm) = brute_margins(&l);
        match (m.gm, gm) {
            (Some(a), Some(b)) => prop_assert!(close(a, b, 1e-5), "gm {} vs {}", a, b),
            (a, b) => prop_assert_eq!(a.is_some(), b.is_some(), "gm {:?} vs {:?}", a, b),
        }
        match (m.pm_deg, pm) {
            (Some(a), Some(b)) => prop_assert!((a - b).abs() < 1e-4, "pm {} vs {}", a, b),
            (a, b) => prop_assert_eq!(a.is_some(), b.is_some(), "pm {:?} vs {:?}", a, b),
        }
        let peaks = sensitivity_peaks(&l).unwrap();
        let top = l.ts().map_or(1e3, |ts| std::f64::consts::PI / ts);
        let w: Vec<f64> = (0..20_000).map(|i| 1e-3 * (top / 1e-3f64).powf(i as f64 / 19_999.0)).collect();
        // The sweep is a lower bound of a peak; a fine sweep around its best point (2001
        // points between its neighbours) is the reference the refined peak must reach
        // and not exceed by more than 1e-4 (a sharp resonance, Ms near 100, is narrower
        // than the coarse sweep's spacing).
        let s_of = |x: c64| 1.0 / (1.0 + x).norm();
        let t_of = |x: c64| (x / (1.0 + x)).norm();
        for (name, f, got) in [("ms", &s_of as &dyn Fn(c64) -> f64, peaks.ms), ("mt", &t_of, peaks.mt)] {
            let r = freqresp(&l, &w).unwrap().channel(0, 0);
            let vals: Vec<f64> = r.iter().map(|&x| f(x)).collect();
            let (k, coarse) = vals.iter().copied().enumerate().fold((0, 0.0), |a, (i, v)| if v > a.1 { (i, v) } else { a });
            let (lo, hi) = (w[k.saturating_sub(1)], w[(k + 1).min(w.len() - 1)]);
            let fine_w: Vec<f64> = (0..=2000).map(|i| lo + (hi - lo) * i as f64 / 2000.0).collect();
            let fine = freqresp(&l, &fine_w).unwrap().channel(0, 0).iter().map(|&x| f(x)).fold(coarse, f64::max);
            prop_assert!(got >= fine * (1.0 - 1e-9), "{} {} below the sweep's {}", name, got, fine);
            prop_assert!(got <= fine * (1.0 + 1e-4), "{} {} above the fine sweep's {}", name, got, fine);
        }
    }
}

#[test]
fn root_locus_crossing_and_branches() {
    use tiller::analysis::rlocus;
    // L = 1/(s (s + 1)(s + 2)): s³ + 3s² + 2s + k = 0 has roots ±j√2 at k = 6 (Routh).
    let l = ss(&[1.0], &[1.0, 3.0, 2.0, 0.0], Domain::Continuous);
    let r = rlocus(&l, Some(&[0.0, 6.0]), 0).unwrap();
    let at6 = &r.poles[1];
    assert!(
        at6.iter()
            .any(|p| (p.re + 3.0).abs() < 1e-9 && p.im.abs() < 1e-9)
    );
    assert_eq!(
        at6.iter()
            .filter(|p| p.re.abs() < 1e-9 && (p.im.abs() - 2f64.sqrt()).abs() < 1e-9)
            .count(),
        2
    );
    // The default gains: 0 first, then increasing; the branches continuous (no jump larger
    // than the locus moves between neighbouring gains would allow).
    let r = rlocus(&l, None, 400).unwrap();
    assert_eq!(r.gains[0], 0.0);
    assert!(r.gains.windows(2).all(|w| w[1] > w[0]));
    for b in 0..3 {
        for k in 1..r.poles.len() {
            let step = (r.poles[k][b] - r.poles[k - 1][b]).norm();
            let scale = 1.0 + r.poles[k][b].norm();
            assert!(step < 0.2 * scale, "branch {b} jumps at k = {}", r.gains[k]);
        }
    }
    // A discrete loop's delay z⁻² adds two poles at the origin.
    let ld = ss(&[0.5], &[1.0, -0.5], Domain::Discrete(0.1))
        .with_delays(Some(vec![2.0]), None)
        .unwrap();
    let r = rlocus(&ld, Some(&[0.0, 1.0]), 0).unwrap();
    assert_eq!(r.open_poles.len(), 3);
    // A continuous delay is refused.
    let lc = ss(&[1.0], &[1.0, 1.0], Domain::Continuous)
        .with_delays(Some(vec![1.0]), None)
        .unwrap();
    assert!(
        rlocus(&lc, None, 10)
            .unwrap_err()
            .to_string()
            .contains("pade")
    );
    assert!(rlocus(&l, Some(&[1.0, 0.5]), 0).is_err());
}
