//! System identification: the bench thesis's first-order ARX, higher orders and MIMO
//! recovering known systems, RLS against batch LS, PRBS properties, CSV logs, validation,
//! output-error refinement, FOPDT step fits, and the errors of bad data.

use proptest::prelude::*;
use tiller::IdentError;
use tiller::discretize::{Method, d2c};
use tiller::ident::signal::{multisine, prbs, prbs_period, random_binary};
use tiller::ident::{
    ArxOrders, Column, Detrend, IdData, OeOptions, RlsOptions, StepFit, arx, compare,
    fopdt_from_step, oe_refine, residual_test, rls, rls_best_validation,
};
use tiller::rng::Rng;
use tiller::signal::{CsvTable, parse_f64};

/// Simulates A(q) y = B(q) u(k − nk) + e for one output: `a` = [a1 …], `b` = [b0 …].
fn arx_sim(a: &[f64], b: &[f64], nk: usize, u: &[f64], e: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; u.len()];
    for k in 0..u.len() {
        let mut v = e[k];
        for (i, ai) in a.iter().enumerate() {
            if k > i {
                v -= ai * y[k - i - 1];
            }
        }
        for (i, bi) in b.iter().enumerate() {
            if k >= nk + i {
                v += bi * u[k - nk - i];
            }
        }
        y[k] = v;
    }
    y
}

fn noise(seed: u64, n: usize, sd: f64) -> Vec<f64> {
    let mut r = Rng::new(seed);
    (0..n).map(|_| sd * r.normal()).collect()
}

#[test]
fn bench_thesis_first_order_arx_within_three_sigma_and_its_continuous_model() {
    // G(z) = 0.001699/(z − 0.99733) at Ts = 0.01 s, a PRBS of order 10 held 50 samples,
    // measurement noise of standard deviation 1e-3 on y.
    let (a, b) = (0.99733, 0.001699);
    let u = prbs(10, 50, (-1.0, 1.0), 40_000).unwrap();
    let y0 = arx_sim(&[-a], &[b], 1, &u, &vec![0.0; u.len()]);
    let v = noise(7, u.len(), 1e-3);
    let y: Vec<f64> = y0.iter().zip(&v).map(|(y, v)| y + v).collect();
    let data = IdData::new(0.01, vec![u], vec![y]).unwrap();
    let m = arx(&data, ArxOrders::new(1, 1, 1)).unwrap();
    let (th, sd) = (m.theta(0), m.theta_std(0));
    // θ = [a1, b0] = [−0.99733, 0.001699]: the thesis's θ2′ = −a1, θ1 = b0.
    assert!((th[0] + a).abs() < 3.0 * sd[0], "{th:?} ± {sd:?}");
    assert!((th[1] - b).abs() < 3.0 * sd[1], "{th:?} ± {sd:?}");
    assert!(sd[0] > 0.0 && sd[0] < 1e-3);
    // The thesis's G(s) = 0.1701/(s + 0.2673) (eq. 4.6) from its G(z) by ZOH.
    let exact =
        tiller::lti::Tf::new(&[b], &[1.0, -a], tiller::lti::Domain::Discrete(0.01)).unwrap();
    let gs = d2c(&tiller::lti::tf2ss(&exact).unwrap(), Method::Zoh).unwrap();
    let g = tiller::lti::ss2tf(&gs).unwrap();
    let (num, den) = (g.nums()[0][0].clone(), g.dens()[0][0].clone());
    // The thesis prints 4 digits, truncated (ln(0.99733)/0.01 = −0.26736).
    assert!(
        (num[num.len() - 1] / den[0] - 0.1701).abs() < 1e-4,
        "{num:?}/{den:?}"
    );
    assert!((den[1] / den[0] - 0.2673).abs() < 1e-4, "{den:?}");
    // The estimate's continuous pole −ln(−a1)/Ts is within 3σ of the exact one, σ
    // propagated from a1's: σ_p = σ_a1 / (|a1| Ts).
    let est = d2c(&m.to_ss().unwrap(), Method::Zoh).unwrap();
    let ge = tiller::lti::ss2tf(&est).unwrap();
    let de = ge.dens()[0][0].clone();
    let exact_pole = -a.ln() / 0.01;
    let sp = sd[0] / (a * 0.01);
    assert!(
        (de[1] / de[0] - exact_pole).abs() < 3.0 * sp,
        "{de:?}, σ = {sp}"
    );
}

#[test]
fn arx221_bias_vanishes_as_the_data_grow() {
    let (a, b) = ([-1.5, 0.7], [1.0, 0.5]);
    let mut errs = Vec::new();
    for n in [1_000usize, 10_000, 100_000] {
        let u = random_binary(1, (-1.0, 1.0), n, 3).unwrap();
        let y = arx_sim(&a, &b, 1, &u, &noise(11, n, 0.1));
        let m = arx(
            &IdData::new(1.0, vec![u], vec![y]).unwrap(),
            ArxOrders::new(2, 2, 1),
        )
        .unwrap();
        let th = m.theta(0);
        let want = [a[0], a[1], b[0], b[1]];
        let err = th
            .iter()
            .zip(want)
            .map(|(t, w)| (t - w).abs())
            .fold(0.0, f64::max);
        let sd = m.theta_std(0);
        for i in 0..4 {
            assert!(
                (th[i] - want[i]).abs() < 4.0 * sd[i],
                "n = {n}: {th:?} ± {sd:?}"
            );
        }
        errs.push(err);
    }
    assert!(errs[2] < errs[0] / 5.0 && errs[2] < 5e-3, "{errs:?}");
}

#[test]
fn mimo_arx_recovers_a_coupled_two_by_two_system() {
    // y1(k) = 0.5 y1(k−1) + 0.1 y2(k−1) + u1(k−1) + 0.2 u2(k−1) + e1
    // y2(k) = −0.2 y1(k−1) + 0.3 y2(k−1) + 0.4 u1(k−1) − u2(k−1) + e2
    let n = 50_000;
    let u1 = random_binary(1, (-1.0, 1.0), n, 5).unwrap();
    let u2 = random_binary(2, (-1.0, 1.0), n, 6).unwrap();
    let (e1, e2) = (noise(8, n, 0.05), noise(9, n, 0.05));
    let (mut y1, mut y2) = (vec![0.0; n], vec![0.0; n]);
    for k in 1..n {
        y1[k] = 0.5 * y1[k - 1] + 0.1 * y2[k - 1] + u1[k - 1] + 0.2 * u2[k - 1] + e1[k];
        y2[k] = -0.2 * y1[k - 1] + 0.3 * y2[k - 1] + 0.4 * u1[k - 1] - u2[k - 1] + e2[k];
    }
    let data = IdData::new(0.1, vec![u1, u2], vec![y1, y2]).unwrap();
    let m = arx(&data, ArxOrders::new(1, 1, 1)).unwrap();
    // θ_j = [a_j1, a_j2, b_j1, b_j2], a with the opposite sign of the recursion.
    let want = [[-0.5, -0.1, 1.0, 0.2], [0.2, -0.3, 0.4, -1.0]];
    for (j, w) in want.iter().enumerate() {
        let (th, sd) = (m.theta(j), m.theta_std(j));
        for i in 0..4 {
            assert!(
                (th[i] - w[i]).abs() < 4.0 * sd[i],
                "output {j}: {th:?} ± {sd:?}"
            );
        }
    }
    // The transfer matrix's DC gain equals the difference equation's: (I + A)⁻¹ B at z = 1.
    let g = m.to_tf().unwrap();
    let dc = g.dcgain().unwrap();
    let ss = m.to_ss().unwrap();
    let dc2 = ss.dcgain().unwrap();
    for i in 0..2 {
        for j in 0..2 {
            assert!((dc[(i, j)] - dc2[(i, j)]).abs() < 1e-9);
        }
    }
    let fit = compare(&m, &data).unwrap();
    assert!(
        fit.fit_percent.iter().all(|f| *f > 90.0),
        "{:?}",
        fit.fit_percent
    );
}

#[test]
fn rls_with_unit_forgetting_ends_at_the_batch_estimate() {
    let n = 5_000;
    let u = prbs(9, 3, (-1.0, 1.0), n).unwrap();
    let y = arx_sim(&[-1.2, 0.5], &[0.3, 0.2], 2, &u, &noise(4, n, 0.02));
    let data = IdData::new(0.05, vec![u], vec![y]).unwrap();
    let o = ArxOrders::new(2, 2, 2);
    let batch = arx(&data, o).unwrap();
    let mut iterates = 0;
    let r = rls(&data, o, RlsOptions::default(), |_, _| iterates += 1).unwrap();
    assert_eq!(iterates, n - o.lag());
    for (x, y) in r.theta(0).iter().zip(batch.theta(0)) {
        assert!(
            (x - y).abs() <= 1e-6 * y.abs(),
            "{:?} vs {:?}",
            r.theta(0),
            batch.theta(0)
        );
    }
    // σ²P is the batch covariance to the same accuracy.
    let (cr, cb) = (r.theta_std(0), batch.theta_std(0));
    for (x, y) in cr.iter().zip(&cb) {
        assert!((x / y - 1.0).abs() < 1e-4, "{cr:?} vs {cb:?}");
    }
}

#[test]
fn rls_with_forgetting_tracks_a_parameter_jump() {
    // The gain b jumps from 1 to 2 at sample 3000.
    let n = 6_000;
    let u = random_binary(1, (-1.0, 1.0), n, 12).unwrap();
    let e = noise(13, n, 0.01);
    let mut y = vec![0.0; n];
    for k in 1..n {
        let b = if k < 3000 { 1.0 } else { 2.0 };
        y[k] = 0.6 * y[k - 1] + b * u[k - 1] + e[k];
    }
    let data = IdData::new(1.0, vec![u], vec![y]).unwrap();
    let o = ArxOrders::new(1, 1, 1);
    let mut at = Vec::new();
    let opts = RlsOptions {
        lambda: 0.98,
        ..RlsOptions::default()
    };
    let r = rls(&data, o, opts, |k, th| {
        if k == 2999 || k == n - 1 {
            at.push(th[0][1]);
        }
    })
    .unwrap();
    assert!(
        (at[0] - 1.0).abs() < 0.02 && (at[1] - 2.0).abs() < 0.02,
        "{at:?}"
    );
    assert!((r.theta(0)[1] - 2.0).abs() < 0.02);
    // Without forgetting the estimate averages the two regimes.
    let r1 = rls(&data, o, RlsOptions::default(), |_, _| {}).unwrap();
    assert!((r1.theta(0)[1] - 2.0).abs() > 0.2);
    // A covariance reset also recovers.
    let reset = RlsOptions {
        reset_every: Some(500),
        ..RlsOptions::default()
    };
    let rr = rls(&data, o, reset, |_, _| {}).unwrap();
    assert!((rr.theta(0)[1] - 2.0).abs() < 0.05, "{:?}", rr.theta(0));
}

#[test]
fn best_validation_iterate_is_the_lowest_mse_candidate() {
    let n = 3_000;
    let u = random_binary(2, (-1.0, 1.0), n, 21).unwrap();
    let y = arx_sim(&[-0.9], &[0.4], 1, &u, &noise(22, n, 0.05));
    let data = IdData::new(0.1, vec![u], vec![y]).unwrap();
    let (est, val) = data.split(0.3).unwrap();
    let val = val.unwrap();
    let o = ArxOrders::new(1, 1, 1);
    let sel = rls_best_validation(&est, &val, o, RlsOptions::default(), None).unwrap();
    assert_eq!(sel.candidates, est.len() - 1);
    assert_eq!(sel.stride, 1);
    // No iterate does better, and the chosen model's MSE is what was reported.
    let fit = compare(&sel.model, &val).unwrap();
    assert!((fit.mse[0] - sel.mse).abs() <= 1e-15 * sel.mse.max(1.0));
    let mut best = f64::INFINITY;
    let mut thetas = Vec::new();
    rls(&est, o, RlsOptions::default(), |_, th| {
        thetas.push(th.to_vec())
    })
    .unwrap();
    for th in thetas.iter().step_by(7) {
        let m = tiller::ident::Arx::from_parts(
            o,
            1,
            0.1,
            th.clone(),
            vec![tiller::Mat::zeros(2, 2)],
            vec![0.0],
            0,
        )
        .unwrap();
        if let Ok(c) = compare(&m, &val) {
            best = best.min(c.mse[0]);
        }
    }
    assert!(sel.mse <= best);
    // A stride of 100 evaluates 1 + (iterates / 100) candidates.
    let s100 = rls_best_validation(&est, &val, o, RlsOptions::default(), Some(100)).unwrap();
    assert_eq!(s100.candidates, (est.len() - 1) / 100 + 1);
}

#[test]
fn prbs_has_the_maximal_period_and_a_two_valued_autocorrelation() {
    for n in 2..=16u32 {
        let p = prbs_period(n, 1);
        let u = prbs(n, 1, (-1.0, 1.0), 2 * p).unwrap();
        assert_eq!(&u[..p], &u[p..], "order {n}");
        // No shorter period: the sequence of states returns only after p steps.
        for d in 1..p {
            if p.is_multiple_of(d) {
                assert_ne!(&u[..p - d], &u[d..p], "order {n} repeats after {d}");
            }
        }
        if n <= 12 {
            for tau in 0..p {
                let r: f64 = (0..p).map(|k| u[k] * u[(k + tau) % p]).sum();
                let want = if tau == 0 { p as f64 } else { -1.0 };
                assert_eq!(r, want, "order {n}, lag {tau}");
            }
        }
    }
    // Hold and levels.
    let u = prbs(4, 3, (0.0, 5.0), 45).unwrap();
    assert_eq!(prbs_period(4, 3), 45);
    assert!(u.chunks(3).all(|c| c.iter().all(|v| *v == c[0])));
    assert!(u.iter().all(|v| *v == 0.0 || *v == 5.0));
    // Order 31 starts without an error and stays binary.
    assert_eq!(prbs(31, 1, (-1.0, 1.0), 1000).unwrap().len(), 1000);
    for (o, h, lv) in [
        (1u32, 1, (-1.0, 1.0)),
        (32, 1, (-1.0, 1.0)),
        (5, 0, (-1.0, 1.0)),
        (5, 1, (1.0, 1.0)),
    ] {
        assert!(matches!(prbs(o, h, lv, 10), Err(IdentError::Range { .. })));
    }
}

#[test]
fn multisine_has_its_peak_and_its_harmonics() {
    let u = multisine(64, &[1, 3, 5], 2.0, 128).unwrap();
    let peak = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!((peak - 2.0).abs() < 1e-12);
    assert_eq!(&u[..64], &u[64..]);
    // Energy only at the chosen harmonics (DFT over one period).
    for h in 0..32 {
        let (mut re, mut im) = (0.0, 0.0);
        for (k, v) in u[..64].iter().enumerate() {
            let w = 2.0 * std::f64::consts::PI * (h * k) as f64 / 64.0;
            re += v * w.cos();
            im += v * w.sin();
        }
        let mag = (re * re + im * im).sqrt();
        assert_eq!(mag > 1e-9, [1, 3, 5].contains(&h), "harmonic {h}: {mag}");
    }
    assert!(multisine(64, &[33], 1.0, 10).is_err());
}

#[test]
fn csv_logs_become_data_with_their_sample_time() {
    let text = "# a lab log\ntime, u , y\n0,1,0\n\n0.02,1,0.5\n0.04,-1,0.75\n0.06,1,0.25\n";
    let t = CsvTable::parse(text).unwrap();
    assert_eq!(t.names(), &["time", "u", "y"]);
    assert_eq!((t.header_line(), t.line_of(0), t.line_of(1)), (2, 3, 5));
    let d = IdData::from_table(&t, &[Column::parse("u")], &[Column::parse("3")], None).unwrap();
    assert!((d.ts() - 0.02).abs() < 1e-15);
    assert_eq!(d.u_names(), &["u"]);
    // Given, the sample time wins.
    let d2 =
        IdData::from_table(&t, &[Column::parse("2")], &[Column::parse("y")], Some(0.5)).unwrap();
    assert_eq!(d2.ts(), 0.5);
    let err = |r: Result<IdData, IdentError>| r.unwrap_err().to_string();
    assert_eq!(
        err(IdData::from_table(
            &t,
            &[Column::parse("v")],
            &[Column::parse("y")],
            None
        )),
        "no column `v` in the header (columns: time, u, y)"
    );
    assert!(
        err(IdData::from_table(
            &t,
            &[Column::parse("7")],
            &[Column::parse("y")],
            None
        ))
        .contains("by position")
    );
    assert_eq!(
        err(IdData::from_table(
            &t,
            &[Column::parse("y")],
            &[Column::parse("y")],
            None
        )),
        "column `y` is chosen twice"
    );
    let nonuni = CsvTable::parse("t,u,y\n0,1,0\n0.1,1,0\n0.3,1,0\n").unwrap();
    assert_eq!(
        err(IdData::from_table(
            &nonuni,
            &[Column::parse("u")],
            &[Column::parse("y")],
            None
        )),
        "line 3: the time step 0.1 differs from the mean step 0.15 by more than 1e-6 relative: resample the log, or give the sample time"
    );
    let k = CsvTable::parse("k,u,y\n0,1,0\n1,1,0\n").unwrap();
    assert!(matches!(
        IdData::from_table(&k, &[Column::parse("u")], &[Column::parse("y")], None),
        Err(IdentError::NoSampleTime)
    ));
    // CSV errors name the line and the column.
    let e = |s: &str| CsvTable::parse(s).unwrap_err().to_string();
    assert_eq!(
        e("t,u\n0,1\n1,x\n"),
        "line 3: `x` (column `u`) is not a number"
    );
    assert_eq!(e("t,u\n0,1\n1,\n"), "line 3: column `u` is empty");
    assert_eq!(
        e("t,u\n0,1\n1,nan\n"),
        "line 3: `nan` (column `u`) is not finite"
    );
    assert_eq!(e("t,u\n0,1,2\n"), "line 2: 3 cells, the header has 2");
    assert_eq!(
        e("t,u,t\n"),
        "line 1: column `t` appears twice in the header"
    );
    assert_eq!(e("\n# only a comment\n"), "the CSV is empty");
    assert_eq!(e("t,u\n"), "the CSV has no samples");
}

#[test]
fn a_large_csv_parses_in_parallel_as_it_would_in_one_piece() {
    // 3 MB: above the parallel threshold; an error deep inside names its true line.
    let mut s = String::from("t,u,y\n");
    for k in 0..150_000 {
        s.push_str(&format!(
            "{},{},{}\n",
            k as f64 * 0.001,
            (k % 7) as f64 - 3.0,
            (k as f64).sin()
        ));
    }
    let t = CsvTable::parse(&s).unwrap();
    assert_eq!(t.rows(), 150_000);
    assert_eq!(t.line_of(149_999), 150_001);
    assert_eq!(t.column(2)[12_345], (12_345f64).sin());
    let bad = s.replacen("\n100,", "\n100x,", 1);
    let line = s[..s.find("\n100,").unwrap()].matches('\n').count() + 2;
    let msg = CsvTable::parse(&bad).unwrap_err().to_string();
    assert!(msg.starts_with(&format!("line {line}: ")), "{msg}");
}

proptest! {
    // Fixed seeds: CI checks the cases checked here (a random seed once in a while finds
    // a case for an open issue, and a red CI lands nothing).
    #![proptest_config(ProptestConfig {
        cases: 256,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261217),
        ..ProptestConfig::default()
    })]

    #[test]
    fn parse_f64_rounds_as_the_standard_parser(
        neg in any::<bool>(), int in 0u64..10_000_000_000, frac in 0u64..1_000_000_000,
        fd in 0usize..10, exp in -30i32..30, with_exp in any::<bool>(),
    ) {
        let mut s = String::new();
        if neg { s.push('-'); }
        s.push_str(&int.to_string());
        if fd > 0 { s.push('.'); s.push_str(&format!("{:0w$}", frac % 10u64.pow(fd as u32), w = fd)); }
        if with_exp { s.push_str(&format!("e{exp}")); }
        let want: f64 = s.parse().unwrap();
        prop_assert_eq!(parse_f64(s.as_bytes()).map(f64::to_bits), Some(want.to_bits()), "{}", s);
    }
}

#[test]
fn detrending_split_and_decimation() {
    let n = 1000;
    let u: Vec<f64> = (0..n)
        .map(|k| 2.0 + 0.01 * k as f64 + ((k * 7 % 5) as f64 - 2.0))
        .collect();
    let y: Vec<f64> = (0..n).map(|k| 5.0 + (k as f64 * 0.3).sin()).collect();
    let d = IdData::new(0.1, vec![u], vec![y]).unwrap();
    let (est, val) = d.split(0.25).unwrap();
    let val = val.unwrap();
    assert_eq!((est.len(), val.len()), (750, 250));
    let tr = est.trend(Detrend::Linear);
    assert!((tr.u[0].1 - 0.01).abs() < 1e-3, "{:?}", tr.u);
    let dv = val.detrended(&tr, est.len());
    let mean_v = dv.u(0).iter().sum::<f64>() / 250.0;
    assert!(mean_v.abs() < 0.05, "{mean_v}");
    let tm = est.trend(Detrend::Mean);
    assert!((tm.y[0].0 - 5.0).abs() < 0.01 && tm.y[0].1 == 0.0);
    assert!(matches!(d.split(1.0), Err(IdentError::Range { .. })));
    assert!(d.split(0.0).unwrap().1.is_none());
    // Decimation by 4 keeps a slow sine and removes one above the new Nyquist frequency.
    let n = 4000;
    let slow: Vec<f64> = (0..n).map(|k| (0.02 * k as f64).sin()).collect();
    let fast: Vec<f64> = (0..n).map(|k| (2.5 * k as f64).sin()).collect();
    let dd = IdData::new(0.01, vec![fast], vec![slow.clone()])
        .unwrap()
        .decimate(4)
        .unwrap();
    assert_eq!(dd.len(), 1000);
    assert!((dd.ts() - 0.04).abs() < 1e-15);
    let mid = 100..900;
    let err = mid
        .clone()
        .map(|i| (dd.y(0)[i] - slow[4 * i]).abs())
        .fold(0.0, f64::max);
    let leak = mid.map(|i| dd.u(0)[i].abs()).fold(0.0, f64::max);
    assert!(err < 1e-3 && leak < 0.01, "{err} {leak}");
}

#[test]
fn validation_and_residual_tests() {
    let n = 4000;
    let u = random_binary(3, (-1.0, 1.0), n, 31).unwrap();
    let y = arx_sim(&[-1.3, 0.45], &[0.5, 0.3], 1, &u, &noise(32, n, 0.05));
    let data = IdData::new(0.1, vec![u], vec![y]).unwrap();
    let (est, val) = data.split(0.5).unwrap();
    let val = val.unwrap();
    let good = arx(&est, ArxOrders::new(2, 2, 1)).unwrap();
    let rt = residual_test(&good, &val, 25).unwrap();
    assert!(rt.white && rt.independent, "{:?}", rt.autocorrelation);
    assert_eq!(rt.autocorrelation[0].len(), 25);
    assert_eq!(rt.cross_correlation[0][0].len(), 51);
    assert!((rt.bound - 2.576 / ((val.len() - 2) as f64).sqrt()).abs() < 1e-15);
    // A first-order model leaves coloured residuals.
    let poor = arx(&est, ArxOrders::new(1, 1, 1)).unwrap();
    assert!(!residual_test(&poor, &val, 25).unwrap().white);
    let (cg, cp) = (compare(&good, &val).unwrap(), compare(&poor, &val).unwrap());
    assert!(cg.fit_percent[0] > cp.fit_percent[0] && cg.mse[0] < cp.mse[0]);
    // Fit = 100 (1 − ‖e‖/‖y − ȳ‖), checked by hand.
    let (ys, ss) = (&val.y(0)[2..], &cg.simulated[0][2..]);
    let mean = ys.iter().sum::<f64>() / ys.len() as f64;
    let e: f64 = ys.iter().zip(ss).map(|(a, b)| (a - b).powi(2)).sum();
    let v: f64 = ys.iter().map(|a| (a - mean).powi(2)).sum();
    assert!((cg.fit_percent[0] - 100.0 * (1.0 - (e / v).sqrt())).abs() < 1e-9);
    assert!((cg.mse[0] - e / ys.len() as f64).abs() < 1e-15);
}

#[test]
fn output_error_refinement_removes_the_arx_bias_of_measurement_noise() {
    // y = B/A u + white measurement noise: ARX is biased, OE is not.
    let n = 20_000;
    let u = random_binary(4, (-1.0, 1.0), n, 41).unwrap();
    let y0 = arx_sim(&[-1.5, 0.7], &[1.0, 0.5], 1, &u, &vec![0.0; n]);
    let v = noise(42, n, 0.5);
    let y: Vec<f64> = y0.iter().zip(&v).map(|(a, b)| a + b).collect();
    let data = IdData::new(1.0, vec![u], vec![y]).unwrap();
    let start = arx(&data, ArxOrders::new(2, 2, 1)).unwrap();
    let want = [-1.5, 0.7, 1.0, 0.5];
    let bias = |th: &[f64]| {
        th.iter()
            .zip(want)
            .map(|(t, w)| (t - w).abs())
            .fold(0.0, f64::max)
    };
    let fit = oe_refine(&start, &data, OeOptions::default()).unwrap();
    assert!(fit.cost < fit.cost_start);
    assert!(
        bias(fit.model.theta(0)) < bias(start.theta(0)) / 3.0,
        "{:?} vs {:?}",
        fit.model.theta(0),
        start.theta(0)
    );
    let sd = fit.model.theta_std(0);
    for i in 0..4 {
        assert!(
            (fit.model.theta(0)[i] - want[i]).abs() < 4.0 * sd[i],
            "{:?} ± {sd:?}",
            fit.model.theta(0)
        );
    }
    // Its simulation-error cost is the model's own: Σ (y − ŷ)² over the simulated samples.
    let c = compare(&fit.model, &data).unwrap();
    assert!((c.mse[0] * (n - 2) as f64 / fit.cost - 1.0).abs() < 1e-9);
}

#[test]
fn fopdt_fits_from_step_data() {
    // K e^(−0.8 s)/(2 s + 1)·... sampled response of a second-order lag is not FOPDT, so the
    // exact FOPDT is the reference for both methods.
    let t: Vec<f64> = (0..4000).map(|k| k as f64 * 0.01).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t < 0.8 {
                1.0
            } else {
                1.0 + 3.0 * (1.0 - (-(t - 0.8) / 2.0).exp())
            }
        })
        .collect();
    let two = fopdt_from_step(&t, &y, 2.0, StepFit::TwoPoint).unwrap();
    assert!(
        (two.k - 1.5).abs() < 1e-3 && (two.tau - 2.0).abs() < 0.01 && (two.l - 0.8).abs() < 0.01,
        "{two:?}"
    );
    // The tangent at the steepest point of a pure FOPDT: at t = L, slope K du/T.
    let tan = fopdt_from_step(&t, &y, 2.0, StepFit::Tangent).unwrap();
    assert!(
        (tan.tau - 2.0).abs() < 0.02 && (tan.l - 0.8).abs() < 0.02,
        "{tan:?}"
    );
    // A second-order lag 1/(s + 1)²: the tangent at its inflection (t = 1, y = 1 − 2/e,
    // slope 1/e) gives L = 1 − (1 − 2/e) e = 3 − e and T = e.
    let y2: Vec<f64> = t.iter().map(|&t| 1.0 - (1.0 + t) * (-t).exp()).collect();
    let f2 = fopdt_from_step(&t, &y2, 1.0, StepFit::Tangent).unwrap();
    let e = std::f64::consts::E;
    assert!(
        (f2.l - (3.0 - e)).abs() < 0.01 && (f2.tau - e).abs() < 0.02,
        "{f2:?}"
    );
    assert!(fopdt_from_step(&t, &vec![1.0; t.len()], 1.0, StepFit::Tangent).is_err());
    assert!(fopdt_from_step(&t[..2], &y[..2], 1.0, StepFit::TwoPoint).is_err());
}

#[test]
fn bad_data_get_errors_that_name_the_problem() {
    let n = 200;
    let u = random_binary(1, (-1.0, 1.0), n, 51).unwrap();
    let y = arx_sim(&[-0.5], &[1.0], 1, &u, &noise(52, n, 0.1));
    let ok = IdData::new(1.0, vec![u.clone()], vec![y.clone()]).unwrap();
    let msg = |e: IdentError| e.to_string();
    // A constant input excites order 1 only.
    let c = IdData::new(1.0, vec![vec![1.0; n]], vec![y.clone()]).unwrap();
    assert_eq!(
        msg(arx(&c, ArxOrders::new(2, 2, 1)).unwrap_err()),
        "input `u1` is not persistently exciting of order 2: its Hankel matrix of 2 lags has rank 1 (a constant input excites order 1 only)"
    );
    let z = IdData::new(1.0, vec![vec![0.0; n]], vec![y.clone()]).unwrap();
    assert!(matches!(
        arx(&z, ArxOrders::new(1, 1, 1)),
        Err(IdentError::NotExciting { rank: 0, .. })
    ));
    assert!(matches!(
        arx(&ok.slice(0, 10), ArxOrders::new(4, 4, 1)),
        Err(IdentError::TooFewSamples {
            samples: 10,
            rows: 6,
            params: 8
        })
    ));
    for lambda in [0.0, -0.5, 1.5, f64::NAN] {
        let e = rls(
            &ok,
            ArxOrders::new(1, 1, 1),
            RlsOptions {
                lambda,
                ..RlsOptions::default()
            },
            |_, _| {},
        );
        assert!(
            matches!(e, Err(IdentError::Range { name: "lambda", .. })),
            "{lambda}"
        );
    }
    let e = rls(
        &ok,
        ArxOrders::new(1, 1, 1),
        RlsOptions {
            lambda: 1.5,
            ..RlsOptions::default()
        },
        |_, _| {},
    )
    .unwrap_err();
    assert_eq!(msg(e), "lambda = 1.5 is outside (0, 1]");
    assert!(matches!(
        IdData::new(1.0, vec![vec![1.0; 3]], vec![vec![1.0; 4]]),
        Err(IdentError::Length {
            got: 3,
            want: 4,
            ..
        })
    ));
    assert_eq!(
        msg(IdData::new(1.0, vec![vec![1.0, f64::NAN]], vec![vec![1.0; 2]]).unwrap_err()),
        "input `u1`, sample 1, is not finite (NaN)"
    );
    assert!(IdData::new(0.0, vec![u], vec![y]).is_err());
    // An output column that only repeats an input makes the regressors dependent.
    let dup = IdData::new(
        1.0,
        vec![ok.u(0).to_vec(), ok.u(0).to_vec()],
        vec![ok.y(0).to_vec()],
    )
    .unwrap();
    assert!(matches!(
        arx(&dup, ArxOrders::new(1, 1, 1)),
        Err(IdentError::RankDeficient { rank: 2, params: 3 })
    ));
}

#[test]
fn chi_square_quantiles_match_the_tables() {
    // χ²₀.₉₉(k) from statistical tables.
    for (k, q) in [
        (5usize, 15.086),
        (10, 23.209),
        (25, 44.314),
        (51, 77.386),
        (100, 135.807),
    ] {
        let got = tiller::ident::chi2_99(k);
        assert!((got / q - 1.0).abs() < 5e-3, "k = {k}: {got} vs {q}");
    }
}
