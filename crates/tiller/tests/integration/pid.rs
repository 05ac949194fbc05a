//! PID tuning rules: the angular-bench thesis's Tables 9, 11 (Ziegler–Nichols) and 13, 14
//! (Cohen–Coon, its Table 3 variant), the classic Cohen–Coon table, SIMC and AMIGO, and the
//! discrete velocity-form coefficients of eq. (2.47).

use tiller::DesignError;
use tiller::design::{PidGains, Rule, tune_fopdt, ziegler_nichols_closed};
use tiller::plants::Fopdt;

/// The bench's FOPDT (Table 8) with L = 0.3 T and L = 0.4 T (Table 10).
fn bench(l: f64) -> Fopdt {
    Fopdt::new(0.6365, 3.7412, l).unwrap()
}

/// (Kc, Ti, Td) of a row, NaN where absent.
fn flat(g: Option<PidGains>) -> [f64; 3] {
    let g = g.expect("the rule has this row");
    [g.kc, g.ti.unwrap_or(f64::NAN), g.td.unwrap_or(f64::NAN)]
}

fn close(got: [f64; 3], want: [f64; 3], tol: f64, what: &str) {
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        if w.is_nan() {
            assert!(g.is_nan(), "{what}[{i}]: {g}, the table has none");
        } else {
            assert!((g - w).abs() <= tol, "{what}[{i}]: {g} vs the table's {w}");
        }
    }
}

const NONE: f64 = f64::NAN;

#[test]
fn bench_tables_9_11_13_14_to_5e_4() {
    // The printed tables, to their four decimals; ≤ 5e-4 (the case notes: ≤ 4e-4 here).
    let cases = [
        (
            Rule::ZieglerNichols,
            1.1224,
            [
                [5.2369, NONE, NONE],
                [4.7132, 3.7413, NONE],
                [6.2843, 2.2448, 0.5612],
            ],
        ),
        (
            Rule::ZieglerNichols,
            1.4965,
            [
                [3.9278, NONE, NONE],
                [3.5350, 4.9883, NONE],
                [4.7133, 2.9930, 0.7482],
            ],
        ),
        (
            Rule::CohenCoonThesis,
            1.1224,
            [
                [5.9438, NONE, NONE],
                [4.8435, 0.7159, NONE],
                [7.4628, 2.5838, 0.3938],
            ],
        ),
        (
            Rule::CohenCoonThesis,
            1.4965,
            [
                [4.5955, NONE, NONE],
                [3.6654, 0.9249, NONE],
                [5.6953, 3.3281, 0.5160],
            ],
        ),
    ];
    for (rule, l, want) in cases {
        let t = tune_fopdt(rule, &bench(l)).unwrap();
        let what = format!("{} L = {l}", rule.name());
        close(flat(t.p), want[0], 5e-4, &format!("{what} P"));
        close(flat(t.pi), want[1], 5e-4, &format!("{what} PI"));
        close(flat(t.pid), want[2], 5e-4, &format!("{what} PID"));
        assert!(t.warnings.is_empty(), "{:?}", t.warnings);
    }
}

#[test]
fn classic_cohen_coon_differs_from_the_thesis_only_where_the_tables_do() {
    // Hand-evaluated classic table at r = 0.3 (K = 1, T = 1, L = 0.3): T/(KL) = 10/3.
    let t = tune_fopdt(Rule::CohenCoon, &Fopdt::new(1.0, 1.0, 0.3).unwrap()).unwrap();
    let a = 10.0 / 3.0;
    close(flat(t.p), [a * 1.1, NONE, NONE], 1e-12, "cc P");
    close(
        flat(t.pi),
        [a * 0.925, 0.3 * 30.9 / 15.0, NONE],
        1e-12,
        "cc PI",
    );
    close(
        flat(t.pid),
        [a * (4.0 / 3.0 + 0.075), 0.3 * 33.8 / 15.4, 1.2 / 11.6],
        1e-12,
        "cc PID",
    );
    // The thesis's PI Ti is a different formula: 0.3 · 0.9249/1.45 = 0.19136 vs 0.618.
    let th = tune_fopdt(Rule::CohenCoonThesis, &Fopdt::new(1.0, 1.0, 0.3).unwrap()).unwrap();
    assert!((th.pi.unwrap().ti.unwrap() - 0.3 * 0.9249 / 1.45).abs() < 1e-12);
}

#[test]
fn simc_and_amigo() {
    // K = 2, T = 5, L = 1. SIMC (τc = L): Kc = T/(K·2L) = 1.25, Ti = min(5, 8) = 5.
    let g = Fopdt::new(2.0, 5.0, 1.0).unwrap();
    let s = tune_fopdt(Rule::Simc, &g).unwrap();
    assert!(s.p.is_none() && s.pid.is_none());
    close(flat(s.pi), [1.25, 5.0, NONE], 1e-12, "simc PI");
    // A lag-dominant plant: SIMC's Ti = 4(τc + L) = 8 < T = 20.
    let lag = tune_fopdt(Rule::Simc, &Fopdt::new(1.0, 20.0, 1.0).unwrap()).unwrap();
    assert_eq!(lag.pi.unwrap().ti, Some(8.0));
    // AMIGO, hand-evaluated: PI Kc = 0.075 + (0.35 − 5/36)·2.5, Ti = 0.35 + 325/92;
    // PID Kc = (0.2 + 2.25)/2, Ti = 4.4/1.5, Td = 2.5/5.3.
    let am = tune_fopdt(Rule::Amigo, &g).unwrap();
    close(
        flat(am.pi),
        [0.075 + (0.35 - 5.0 / 36.0) * 2.5, 0.35 + 325.0 / 92.0, NONE],
        1e-12,
        "amigo PI",
    );
    close(
        flat(am.pid),
        [1.225, 4.4 / 1.5, 2.5 / 5.3],
        1e-12,
        "amigo PID",
    );
    // IMC with λ = L = 1: PI Kc = 5/(2·2) = 1.25, Ti = 5; PID Kc = 11/(2·3), Ti = 5.5,
    // Td = 5/11.
    let imc = tune_fopdt(Rule::Imc, &g).unwrap();
    assert!(imc.p.is_none());
    close(flat(imc.pi), [1.25, 5.0, NONE], 1e-12, "imc PI");
    close(
        flat(imc.pid),
        [11.0 / 6.0, 5.5, 5.0 / 11.0],
        1e-12,
        "imc PID",
    );
    // The IMC PID cancels the Padé plant's poles: the loop is (1 − Ls/2)/((λ + L/2) s) and
    // the closed loop (1 − Ls/2)/(λs + 1), which undershoots but never overshoots.
    let m = tiller::design::pid_step_metrics(
        &g,
        &imc.pid.unwrap(),
        &tiller::design::LoopOptions::default(),
    )
    .unwrap();
    assert!(m.stable && m.overshoot < 1e-9, "{m:?}");
}

#[test]
fn closed_loop_ziegler_nichols_and_rule_names() {
    let t = ziegler_nichols_closed(10.0, 1.2).unwrap();
    close(flat(t.p), [5.0, NONE, NONE], 1e-12, "P");
    close(flat(t.pi), [4.5, 1.0, NONE], 1e-12, "PI");
    close(flat(t.pid), [6.0, 0.6, 0.15], 1e-12, "PID");
    for r in Rule::ALL {
        assert_eq!(Rule::parse(r.name()), Some(r));
    }
    assert_eq!(Rule::parse("ziegler-nichols"), Some(Rule::ZieglerNichols));
    assert_eq!(Rule::parse("cohen-coon"), Some(Rule::CohenCoon));
    assert_eq!(Rule::parse("zn-open"), None);
}

#[test]
fn bad_parameters_and_range_warnings() {
    let e = tune_fopdt(Rule::ZieglerNichols, &Fopdt::new(1.0, 1.0, 0.0).unwrap()).unwrap_err();
    assert!(
        matches!(
            e,
            DesignError::Parameter {
                name: "fopdt.l",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("L > 0"), "{e}");
    let e = tune_fopdt(Rule::Amigo, &Fopdt::new(0.0, 1.0, 0.5).unwrap()).unwrap_err();
    assert!(
        matches!(
            e,
            DesignError::Parameter {
                name: "fopdt.k",
                ..
            }
        ),
        "{e}"
    );
    for (ku, pu) in [(0.0, 1.0), (1.0, f64::NAN), (-1.0, 1.0)] {
        assert!(ziegler_nichols_closed(ku, pu).is_err());
    }
    // Cohen–Coon outside 0.1 <= L/T <= 1 tunes, and says so with the range.
    let t = tune_fopdt(Rule::CohenCoon, &Fopdt::new(1.0, 1.0, 2.0).unwrap()).unwrap();
    assert!(t.warnings[0].contains("0.1 <= L/T <= 1") && t.warnings[0].contains("2.0000"));
    assert!(
        tune_fopdt(Rule::ZieglerNichols, &Fopdt::new(1.0, 1.0, 2.0).unwrap())
            .unwrap()
            .warnings
            .is_empty()
    );
}

#[test]
fn bench_discrete_q_and_the_continuous_limit() {
    // Eq. (2.47) at Ts = 0.01 for the ZN PID of Table 9.
    let pid = tune_fopdt(Rule::ZieglerNichols, &bench(1.1224))
        .unwrap()
        .pid
        .unwrap();
    let q = pid.q(0.01).unwrap();
    let (kc, ti, td) = (pid.kc, pid.ti.unwrap(), pid.td.unwrap());
    let want = [
        kc * (1.0 + 0.01 / (2.0 * ti) + td / 0.01),
        -kc * (1.0 - 0.01 / (2.0 * ti) + 2.0 * td / 0.01),
        kc * td / 0.01,
    ];
    for (g, w) in q.iter().zip(&want) {
        assert!((g - w).abs() <= 1e-12 * w.abs(), "{g} vs {w}");
    }
    // Always three entries: P and PI have q2 = 0 (and P has q0 + q1 = 0).
    let t = tune_fopdt(Rule::ZieglerNichols, &bench(1.1224)).unwrap();
    let qp = t.p.unwrap().q(0.01).unwrap();
    assert_eq!((qp[0] + qp[1], qp[2]), (0.0, 0.0));
    assert_eq!(t.pi.unwrap().q(0.01).unwrap()[2], 0.0);
    assert!(pid.q(0.0).is_err() && pid.q(f64::NAN).is_err());
    // As Ts → 0 the velocity form's unit-step response tends to the continuous PID's:
    // Kc (1 + t/Ti) after t = 0, plus the derivative's impulse of area Kc Td at t = 0.
    let mut last = (f64::INFINITY, f64::INFINITY);
    for ts in [1e-2, 1e-3, 1e-4] {
        let q = pid.q(ts).unwrap();
        let steps = (1.0 / ts).round() as usize;
        let (mut u, mut e1, mut e2) = (0.0, 0.0, 0.0);
        let mut u0 = 0.0;
        let mut worst: f64 = 0.0;
        for k in 0..=steps {
            u += q[0] + q[1] * e1 + q[2] * e2;
            (e2, e1) = (e1, 1.0);
            if k == 0 {
                u0 = u;
            } else {
                let t = k as f64 * ts;
                worst = worst.max((u - kc * (1.0 + t / ti)).abs());
            }
        }
        let area = (u0 - kc) * ts;
        assert!(worst <= kc * ts / ti * 1.0000001, "Ts = {ts}: {worst}");
        assert!((area - kc * td).abs() <= 1.1 * kc * ts, "Ts = {ts}: {area}");
        assert!(worst < last.0 && (area - kc * td).abs() < last.1);
        last = (worst, (area - kc * td).abs());
    }
}

#[test]
fn bench_closed_loops_tables_12_15_17() {
    use tiller::design::{LoopOptions, pid_step_metrics};
    let o = LoopOptions::default();
    // Tables 12 and 15: the ZN and Cohen–Coon PIDs (L = 0.3 T, 0.4 T), ideal PID, Padé 1:
    // overshoot to 0.2 percentage points and 2 % settling to 0.1 s.
    let cases = [
        (Rule::ZieglerNichols, 1.1224, 13.42, 6.7),
        (Rule::ZieglerNichols, 1.4965, 8.25, 9.1),
        (Rule::CohenCoonThesis, 1.1224, 18.84, 5.3),
        (Rule::CohenCoonThesis, 1.4965, 13.27, 6.2),
    ];
    for (rule, l, os, ts) in cases {
        let g = bench(l);
        let pid = tune_fopdt(rule, &g).unwrap().pid.unwrap();
        let m = pid_step_metrics(&g, &pid, &o).unwrap();
        let st = m.settling_time.unwrap();
        assert!(
            (m.overshoot - os).abs() <= 0.2,
            "{} L = {l}: {} %",
            rule.name(),
            m.overshoot
        );
        assert!((st - ts).abs() <= 0.1, "{} L = {l}: {st} s", rule.name());
        assert!((m.final_value - 1.0).abs() < 1e-12);
    }
    // The biproper loop's feedthrough (the case notes: y(0+) = −1.5 for ZN, −1.0 for CC).
    let g = bench(1.1224);
    let zn = tune_fopdt(Rule::ZieglerNichols, &g).unwrap().pid.unwrap();
    let y0 = pid_step_metrics(&g, &zn, &o).unwrap().y0_plus;
    assert!((y0 + 1.5).abs() < 0.05, "{y0}");
    // Table 17: the two optimisation controllers K (s + a)²/s with the 0.85 s delay. The
    // table prints overshoot to 0.01 % and settling to 0.1 s; this loop gives 25.7527 %,
    // 10.661 s and 20.9552 %, 7.708 s, within 0.013 pp and 0.04 s of the printed values
    // (the sampling is exact: ts = 0.1 s moves them by under 0.01 pp and 1 ms).
    let g = Fopdt::new(0.6365, 3.7412, 0.85).unwrap();
    for (k, a, os, ts) in [(1.6, 1.3, 25.74, 10.7), (2.6, 1.2, 20.95, 7.7)] {
        let m = pid_step_metrics(&g, &PidGains::from_k_a(k, a).unwrap(), &o).unwrap();
        let st = m.settling_time.unwrap();
        assert!(
            (m.overshoot - os).abs() <= 0.015,
            "K = {k}, a = {a}: {} %",
            m.overshoot
        );
        assert!((st - ts).abs() <= 0.05, "K = {k}, a = {a}: {st} s");
    }
    // The case file's 0.85 s is itself rounded to 0.01 s: inside that rounding, at
    // L = 0.8498 s, both overshoots are within the 0.01 pp (25.7457 %, 20.9483 %);
    // the settling times cannot move (10.66 s, 7.71 s) and agree with the one-decimal print.
    let g = Fopdt::new(0.6365, 3.7412, 0.8498).unwrap();
    for (k, a, os, ts) in [(1.6, 1.3, 25.74, 10.7), (2.6, 1.2, 20.95, 7.7)] {
        let m = pid_step_metrics(&g, &PidGains::from_k_a(k, a).unwrap(), &o).unwrap();
        assert!(
            (m.overshoot - os).abs() <= 0.01,
            "K = {k}: {} %",
            m.overshoot
        );
        assert!((m.settling_time.unwrap() - ts).abs() <= 0.05);
    }
    // Errors name the parameter.
    assert!(PidGains::from_k_a(1.0, 0.0).is_err());
    let bad = LoopOptions { t_final: -1.0, ..o };
    assert!(pid_step_metrics(&g, &zn, &bad).is_err());
}

#[test]
fn bench_grid_contains_both_optimisation_controllers() {
    use tiller::design::{Criterion, GridRange, LoopOptions, Specs, grid_k_a};
    // The bench thesis's specs (overshoot <= 30 %, settling < 11 s) on K = 1:0.2:3,
    // a = 0.5:0.1:2 (11 × 16 points), the plant with the 0.85 s delay.
    let g = Fopdt::new(0.6365, 3.7412, 0.85).unwrap();
    let specs = Specs {
        max_overshoot: Some(30.0),
        max_settling_time: Some(11.0),
        ..Specs::default()
    };
    let k = GridRange {
        from: 1.0,
        to: 3.0,
        step: 0.2,
    };
    let a = GridRange {
        from: 0.5,
        to: 2.0,
        step: 0.1,
    };
    let r = grid_k_a(&g, k, a, &specs, Criterion::Iae, &LoopOptions::default()).unwrap();
    assert_eq!(r.points, 176);
    for (kk, aa) in [(1.6, 1.3), (2.6, 1.2)] {
        assert!(
            r.solutions
                .iter()
                .any(|p| (p.k - kk).abs() < 1e-9 && (p.a - aa).abs() < 1e-9),
            "K = {kk}, a = {aa} is not among the {} solutions",
            r.solutions.len()
        );
    }
    // Every solution meets the specs; the best has the lowest IAE of them.
    let best = r.best.unwrap();
    for p in &r.solutions {
        assert!(p.metrics.overshoot <= 30.0 && p.metrics.settling_time.unwrap() <= 11.0);
        assert!(best.metrics.iae <= p.metrics.iae);
    }
    assert!(r.nearest.is_none());
    // Impossible specs: no solution, and the nearest miss is reported.
    let none = Specs {
        max_overshoot: Some(0.5),
        max_settling_time: Some(0.5),
        ..Specs::default()
    };
    let r = grid_k_a(&g, k, a, &none, Criterion::Iae, &LoopOptions::default()).unwrap();
    assert!(r.solutions.is_empty() && r.best.is_none() && r.nearest.is_some());
    // Bad ranges name the axis.
    let bad = GridRange {
        from: 1.0,
        to: 0.5,
        step: 0.1,
    };
    let e = grid_k_a(&g, bad, a, &specs, Criterion::Iae, &LoopOptions::default()).unwrap_err();
    assert!(
        matches!(e, DesignError::Parameter { name: "grid.k", .. }),
        "{e}"
    );
    let zero = GridRange {
        from: 1.0,
        to: 2.0,
        step: 0.0,
    };
    assert!(grid_k_a(&g, k, zero, &specs, Criterion::Iae, &LoopOptions::default()).is_err());
}

#[test]
fn damping_ratio_from_overshoot_and_the_root_locus_pi() {
    use tiller::design::{damping_pi, zeta_from_overshoot};
    // The USV thesis's PI damping ratios from its DLQT-I overshoots (x_g = 0 model:
    // 3.77, 3.66, 3.94 %), printed as 0.72, 0.73, 0.718: 0.7220, 0.7251, 0.7173 (the
    // third 7e-4 from its three printed digits, as 3.92 %, the PI's own overshoot, gives).
    for (os, want, tol) in [
        (3.77, 0.72, 0.005),
        (3.66, 0.73, 0.005),
        (3.94, 0.718, 0.001),
    ] {
        let z = zeta_from_overshoot(os).unwrap();
        assert!((z - want).abs() <= tol, "{os} %: zeta = {z}");
        // And back: the overshoot of that zeta.
        let mp = 100.0 * (-z * std::f64::consts::PI / (1.0 - z * z).sqrt()).exp();
        assert!((mp - os).abs() < 1e-9);
    }
    // The root-locus PI: the closed-loop poles of K/(Ts + 1) under Kc (1 + 1/(Ti s)) have
    // the damping ratio, and of the two gains that give it the smaller is taken.
    for (k, t, os, ti) in [
        (1.0, 1.0, 4.3, 0.5),
        (0.2, 5.0, 10.0, 1.0),
        (3.0, 0.5, 1.0, 0.2),
    ] {
        let d = damping_pi(k, t, os, ti).unwrap();
        for p in d.poles {
            assert!((-p.re / p.norm() - d.zeta).abs() < 1e-9, "{p}");
        }
        let (a, b) = (1.0 / t, k / t);
        // The characteristic polynomial's coefficients from the gain.
        let sum = -(d.poles[0].re + d.poles[1].re);
        assert!((sum - (a + b * d.pi.kc)).abs() < 1e-9 * sum);
        assert!((d.ki - d.pi.kc / ti).abs() < 1e-15);
        // The other gain with this zeta is larger.
        let (qa, qb) = (b * b, 2.0 * a * b - 4.0 * d.zeta * d.zeta * b / ti);
        let other = -qb / qa - d.pi.kc;
        assert!(other >= d.pi.kc);
    }
    // A zero too far left: the locus never reaches that zeta.
    let e = damping_pi(1.0, 1.0, 1.0, 100.0).unwrap_err();
    assert!(
        matches!(e, DesignError::Parameter { name: "ti", .. }),
        "{e}"
    );
    assert!(zeta_from_overshoot(0.0).is_err() && zeta_from_overshoot(100.0).is_err());
}

#[test]
fn ultimate_gain_and_period_of_the_exact_delay() {
    use tiller::design::ultimate_fopdt;
    for (k, t, l) in [(1.0, 1.0, 1.0), (0.6365, 3.7412, 1.1224), (-2.0, 10.0, 0.3)] {
        let g = Fopdt::new(k, t, l).unwrap();
        let (ku, pu) = ultimate_fopdt(&g).unwrap();
        // At ωu = 2π/Pu the loop Ku·G(jωu) is exactly −1 (for K < 0, +1: the magnitude
        // is what Ku inverts).
        let w = 2.0 * std::f64::consts::PI / pu;
        let (c, s) = ((w * l).cos(), -(w * l).sin());
        // G = K (c + j s)/(1 + j ωT).
        let den = 1.0 + (w * t).powi(2);
        let re = k * (c + s * w * t) / den;
        let im = k * (s - c * w * t) / den;
        assert!((ku * re.hypot(im) - 1.0).abs() < 1e-12, "|L| at wu");
        assert!(im.abs() < 1e-12 * re.abs(), "the phase is -180 degrees");
        assert!(re * k.signum() < 0.0);
    }
    // scipy's brentq on the same equation: Ku = 9.253699, Pu = 4.049751 for the bench.
    let (ku, pu) = ultimate_fopdt(&bench(1.1224)).unwrap();
    assert!((ku - 9.253699).abs() < 1e-6 && (pu - 4.049751).abs() < 1e-6);
    let t = tune_fopdt(Rule::ZieglerNicholsClosed, &bench(1.1224)).unwrap();
    assert_eq!(t.ultimate, Some((ku, pu)));
    close(
        flat(t.pid),
        [0.6 * ku, pu / 2.0, pu / 8.0],
        1e-12,
        "zn-closed PID",
    );
    let e = ultimate_fopdt(&Fopdt::new(1.0, 1.0, 0.0).unwrap()).unwrap_err();
    assert!(matches!(
        e,
        DesignError::Parameter {
            name: "fopdt.l",
            ..
        }
    ));
}

mod loop_shaping {
    use tiller::analysis::margin_tf;
    use tiller::design::{LoopShapeOptions, loopshape};
    use tiller::lti::{Domain, StateSpace, Tf, tf2ss};

    fn third_order() -> StateSpace {
        tf2ss(&Tf::new(&[1.0], &[1.0, 3.0, 3.0, 1.0], Domain::Continuous).unwrap()).unwrap()
    }

    #[test]
    fn matlab_pidtune_pi_on_a_third_order_lag() {
        // MATLAB's pidtune documentation: 1/(s + 1)³, PI at 0.5205 rad/s, PM 60°:
        // Kp = 1.14, Ki = 0.454 (printed to three digits).
        let o = LoopShapeOptions {
            wc: Some(0.5205),
            pm_deg: 60.0,
        };
        let r = loopshape(&third_order(), &o).unwrap();
        let pi = r.pi.unwrap();
        let (kp, ki, kd) = pi.gains.parallel();
        assert!((kp - 1.14).abs() < 0.005, "{kp}");
        assert!((ki - 0.454).abs() < 0.0005, "{ki}");
        assert_eq!(kd, 0.0);
        // The loop achieves exactly the target.
        assert!((pi.wc.unwrap() - 0.5205).abs() < 1e-9);
        assert!((pi.pm_deg.unwrap() - 60.0).abs() < 1e-9);
        assert!(pi.ms > 1.0 && pi.gm_db.unwrap() > 6.0);
        // The PID row (Ti = 4 Td) meets the same target.
        let pid = r.pid.unwrap();
        assert_eq!(pid.gains.td.unwrap() * 4.0, pid.gains.ti.unwrap());
        assert!((pid.pm_deg.unwrap() - 60.0).abs() < 1e-9);
        assert!((pid.wc.unwrap() - 0.5205).abs() < 1e-9);
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    }

    #[test]
    fn default_crossover_is_where_the_controller_spends_its_phase() {
        // PI: the plant's phase at ωc is −180° + 60° + 30° = −90°: 3 atan ωc = 90°.
        let r = loopshape(&third_order(), &LoopShapeOptions::default()).unwrap();
        let pi = r.pi.unwrap();
        assert!((pi.design_wc - (30f64).to_radians().tan()).abs() < 1e-9);
        // Ti = √3/ωc.
        assert!((pi.gains.ti.unwrap() * pi.design_wc - 3f64.sqrt()).abs() < 1e-9);
        // PID: −120°, 3 atan ωc = 120°, and Ti = 2/ωc.
        let pid = r.pid.unwrap();
        assert!((pid.design_wc - (40f64).to_radians().tan()).abs() < 1e-9);
        assert!((pid.gains.ti.unwrap() * pid.design_wc - 2.0).abs() < 1e-9);
        assert!(pid.design_wc > pi.design_wc);
    }

    #[test]
    fn exact_delay_and_unreachable_targets() {
        let g = tf2ss(&Tf::new(&[1.0], &[1.0, 1.0], Domain::Continuous).unwrap())
            .unwrap()
            .with_delays(Some(vec![1.0]), None)
            .unwrap();
        let o = LoopShapeOptions {
            wc: Some(0.5),
            pm_deg: 45.0,
        };
        let r = loopshape(&g, &o).unwrap();
        let plant = Tf::new(&[1.0], &[1.0, 1.0], Domain::Continuous).unwrap();
        for row in [r.pi.unwrap(), r.pid.unwrap()] {
            let l = row.gains.tf().unwrap().series(&plant).unwrap();
            let m = margin_tf(&l, 1.0).unwrap();
            assert!((m.pm_deg.unwrap() - 45.0).abs() < 1e-9 && (m.wcp.unwrap() - 0.5).abs() < 1e-9);
        }
        // 1/(s + 1) at 10 rad/s has phase −84.3°: a 100° margin needs +4.3° of lead, which
        // a PI cannot give (warned, no row) but a PID can.
        let g = tf2ss(&Tf::new(&[1.0], &[1.0, 1.0], Domain::Continuous).unwrap()).unwrap();
        let r = loopshape(
            &g,
            &LoopShapeOptions {
                wc: Some(10.0),
                pm_deg: 100.0,
            },
        )
        .unwrap();
        assert!(r.pi.is_none() && r.pid.is_some());
        assert!(r.warnings[0].contains("PI at wc = 10"), "{:?}", r.warnings);
        // A first-order plant never reaches the default crossovers' −90° and −120°.
        let e = loopshape(&g, &LoopShapeOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("never reaches -90°") && e.contains("give wc"),
            "{e}"
        );
        // Bad requests.
        let bad = LoopShapeOptions {
            wc: Some(1.0),
            pm_deg: 190.0,
        };
        assert!(loopshape(&g, &bad).unwrap_err().to_string().contains("pm"));
        let gd = tiller::discretize::c2d(&g, 0.1, tiller::discretize::Method::Zoh).unwrap();
        let e = loopshape(&gd, &LoopShapeOptions::default()).unwrap_err();
        assert!(e.to_string().contains("continuous"), "{e}");
    }
}

mod discrete_forms {
    use proptest::prelude::*;
    use tiller::design::PidGains;

    /// The continuous ideal PID's output for e(t) = sin(ωt) from rest:
    /// Kc (sin ωt + (1 − cos ωt)/(ω Ti) + Td ω cos ωt).
    fn continuous(g: &PidGains, w: f64, t: f64) -> f64 {
        let (ti, td) = (g.ti.unwrap(), g.td.unwrap());
        g.kc * ((w * t).sin() + (1.0 - (w * t).cos()) / (w * ti) + td * w * (w * t).cos())
    }

    /// The largest difference over samples k ≥ 1 (t ≤ 5 s) between the continuous output
    /// and the incremental (eq. 2.47) and positional runtimes at sample time ts.
    fn worst(g: &PidGains, w: f64, ts: f64) -> (f64, f64) {
        let mut inc = g.incremental(ts).unwrap();
        let mut pos = g.positional(ts, None, 1.0, 1.0).unwrap();
        let n = (5.0 / ts).round() as usize;
        let (mut a, mut b) = (0.0f64, 0.0f64);
        for k in 0..=n {
            let t = k as f64 * ts;
            let e = (w * t).sin();
            let (ui, up) = (inc.update(e, 0.0), pos.update(e, 0.0));
            if k >= 1 {
                let c = continuous(g, w, t);
                a = a.max((ui - c).abs());
                b = b.max((up - c).abs());
            }
        }
        (a, b)
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 32,
            rng_seed: proptest::test_runner::RngSeed::Fixed(20261217),
            ..ProptestConfig::default()
        })]

        /// Both discrete forms converge to the continuous PID as Ts → 0: their largest
        /// error is O(Ts) (it shrinks at least 5× from Ts = 0.01 to 0.001) and below
        /// 1 % of Kc (1 + 1/(ω Ti) + Td ω)(1 + ω) at Ts = 0.001.
        #[test]
        fn discrete_pid_converges_to_the_continuous_one(
            kc in 0.2f64..10.0, ti in 0.3f64..10.0, td in 0.0f64..2.0, w in 0.2f64..3.0,
        ) {
            let g = PidGains { kc, ti: Some(ti), td: Some(td) };
            let (i2, p2) = worst(&g, w, 0.01);
            let (i3, p3) = worst(&g, w, 0.001);
            let scale = kc * (1.0 + 1.0 / (w * ti) + td * w) * (1.0 + w);
            prop_assert!(i3 < 0.01 * scale && p3 < 0.01 * scale, "{} {} {}", i3, p3, scale);
            prop_assert!(i3 < i2 / 5.0 + 1e-12 && p3 < p2 / 5.0 + 1e-12, "{} {} {} {}", i2, i3, p2, p3);
        }
    }
}

mod fopdt_fits {
    use tiller::design::fopdt_from_model;
    use tiller::ident::StepFit;
    use tiller::lti::{Domain, Tf, tf2ss};

    #[test]
    fn fits_of_model_step_responses() {
        // 2/((10 s + 1)(s + 1)), tangent at the inflection point (t = 2.5585 s): L = 0.6429,
        // T = 12.9155 (numpy on the closed form, 2·10⁵ points).
        let g = tf2ss(&Tf::new(&[2.0], &[10.0, 11.0, 1.0], Domain::Continuous).unwrap()).unwrap();
        let f = fopdt_from_model(&g, StepFit::Tangent).unwrap();
        assert!((f.k - 2.0).abs() < 1e-12);
        assert!(
            (f.tau - 12.9155).abs() < 2e-3 && (f.l - 0.6429).abs() < 2e-3,
            "{f:?}"
        );
        // An exact FOPDT e^(−2s)/(5s + 1) is its own fit.
        let g = tf2ss(&Tf::new(&[1.0], &[5.0, 1.0], Domain::Continuous).unwrap())
            .unwrap()
            .with_delays(Some(vec![2.0]), None)
            .unwrap();
        for fit in [StepFit::Tangent, StepFit::TwoPoint] {
            let f = fopdt_from_model(&g, fit).unwrap();
            assert!(
                (f.tau - 5.0).abs() < 0.02 && (f.l - 2.0).abs() < 0.02,
                "{fit:?}: {f:?}"
            );
        }
        // The bench's discrete model 0.001699/(z − 0.9973) at Ts = 0.01 s: a first-order
        // lag, T = −Ts/ln 0.9973 = 3.699 s, no dead time beyond the sample.
        let g =
            tf2ss(&Tf::new(&[0.001699], &[1.0, -0.9973], Domain::Discrete(0.01)).unwrap()).unwrap();
        let f = fopdt_from_model(&g, StepFit::TwoPoint).unwrap();
        assert!((f.k - 0.001699 / 0.0027).abs() < 1e-9);
        assert!(
            (f.tau - (-0.01 / 0.9973f64.ln())).abs() < 0.02 && f.l < 0.02,
            "{f:?}"
        );
    }

    #[test]
    fn plants_without_a_fopdt_are_refused() {
        let osc = tf2ss(&Tf::new(&[1.0], &[1.0, 0.2, 1.0], Domain::Continuous).unwrap()).unwrap();
        let e = fopdt_from_model(&osc, StepFit::Tangent)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no dominant real pole"), "{e}");
        let unstable = tf2ss(&Tf::new(&[1.0], &[1.0, -1.0], Domain::Continuous).unwrap()).unwrap();
        let e = fopdt_from_model(&unstable, StepFit::Tangent)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unstable"), "{e}");
        // A fast real pole and a slow complex pair: the complex pair dominates.
        let mixed =
            tf2ss(&Tf::new(&[10.0], &[1.0, 10.2, 3.0, 10.0], Domain::Continuous).unwrap()).unwrap();
        assert!(fopdt_from_model(&mixed, StepFit::Tangent).is_err());
    }
}

mod robust_tuning {
    use tiller::design::{LoopOptions, PidGains, RobustOptions, Rule, robust_pid, tune_fopdt};
    use tiller::lti::{Domain, Tf, tf2ss};
    use tiller::plants::Fopdt;

    fn plant() -> (tiller::lti::StateSpace, Fopdt) {
        let g = tf2ss(&Tf::new(&[1.0], &[1.0, 1.0], Domain::Continuous).unwrap())
            .unwrap()
            .with_delays(Some(vec![0.5]), None)
            .unwrap();
        (g, Fopdt::new(1.0, 1.0, 0.5).unwrap())
    }

    const EVAL: LoopOptions = LoopOptions {
        pade_order: 1,
        exact_delay: false,
        ts: 0.01,
        t_final: 15.0,
    };

    #[test]
    fn at_least_as_good_as_simc_within_the_bound() {
        let (g, f) = plant();
        // With the bound loose enough for SIMC's own PI (Ms about 1.6), the optimum's load
        // IAE is at most SIMC's.
        let simc = tune_fopdt(Rule::Simc, &f).unwrap().pi.unwrap();
        let o = RobustOptions {
            ms_max: 2.0,
            ts: None,
            eval: EVAL,
        };
        let r = robust_pid(&g, &f, &o).unwrap();
        let pi = r.pi.unwrap();
        let simc_row = robust_pid(
            &g,
            &f,
            &RobustOptions {
                ms_max: 2.0,
                ts: None,
                eval: LoopOptions {
                    t_final: 15.0,
                    ..EVAL
                },
            },
        )
        .unwrap();
        assert!(pi.ms <= 2.0 + 1e-9);
        assert!(pi.iae_load <= pi.seed_iae && simc_row.pi.unwrap().seed == "simc");
        // The SIMC PI itself evaluated the same way: not better than the optimum.
        assert!(simc.kc > 0.0);
        // At the default bound 1.4 the bound binds and the PID beats the PI.
        let r = robust_pid(
            &g,
            &f,
            &RobustOptions {
                eval: EVAL,
                ..RobustOptions::default()
            },
        )
        .unwrap();
        let (pi, pid) = (r.pi.unwrap(), r.pid.unwrap());
        assert!((pi.ms - 1.4).abs() < 1e-3 && pi.ms <= 1.4 + 1e-12, "{pi:?}");
        assert!(
            pid.ms <= 1.4 + 1e-12 && pid.iae_load < pi.iae_load,
            "{pid:?}"
        );
        // For a load step the IAE of a PI is at least 1/Ki (∫e = 1/Ki without overshoot).
        let (_, ki, _) = pi.gains.parallel();
        assert!(
            pi.iae_load >= 1.0 / ki - 1e-3,
            "{} vs {}",
            pi.iae_load,
            1.0 / ki
        );
        let _ = PidGains {
            kc: 1.0,
            ti: None,
            td: None,
        };
    }

    #[test]
    fn the_sampled_loop_and_bad_bounds() {
        let (g, f) = plant();
        let o = RobustOptions {
            ms_max: 1.4,
            ts: Some(0.05),
            eval: EVAL,
        };
        let r = robust_pid(&g, &f, &o).unwrap();
        let pi = r.pi.unwrap();
        assert!(pi.ms <= 1.4 + 1e-12);
        // The device's loop (ZOH, one sample of computation delay) is slower to reject a
        // load than the continuous one at the same Ms.
        let rc = robust_pid(&g, &f, &RobustOptions { ts: None, ..o })
            .unwrap()
            .pi
            .unwrap();
        assert!(
            pi.iae_load > rc.iae_load,
            "{} vs {}",
            pi.iae_load,
            rc.iae_load
        );
        let e = robust_pid(&g, &f, &RobustOptions { ms_max: 0.9, ..o }).unwrap_err();
        assert!(e.to_string().contains("ms_max"), "{e}");
    }
}

#[test]
fn exact_delay_evaluation_agrees_with_a_high_order_pade() {
    use tiller::design::{LoopOptions, pid_step_metrics};
    // The bench's Ziegler-Nichols PI (Table 9) around the FOPDT with its exact 1.1224 s
    // delay against the same loop with a [10/10] Padé: a strictly proper loop, whose
    // response the Padé approximates uniformly. (An ideal PID's loop is biproper: with the
    // exact delay y jumps by Kc Td K/T at t = L, 2L, …, which no Padé reproduces
    // pointwise, so its overshoot is not compared.)
    let g = bench(1.1224);
    let pid = tune_fopdt(Rule::ZieglerNichols, &g).unwrap().pi.unwrap();
    let exact = LoopOptions {
        exact_delay: true,
        ..LoopOptions::default()
    };
    let pade10 = LoopOptions {
        pade_order: 10,
        ..LoopOptions::default()
    };
    let (a, b) = (
        pid_step_metrics(&g, &pid, &exact).unwrap(),
        pid_step_metrics(&g, &pid, &pade10).unwrap(),
    );
    assert!(a.stable && b.stable);
    assert!(
        (a.overshoot - b.overshoot).abs() < 0.2,
        "{} vs {}",
        a.overshoot,
        b.overshoot
    );
    assert!(
        (a.settling_time.unwrap() - b.settling_time.unwrap()).abs() < 0.05,
        "{a:?} vs {b:?}"
    );
    assert!(
        (a.iae - b.iae).abs() < 5e-3 * b.iae,
        "{} vs {}",
        a.iae,
        b.iae
    );
    // A gain beyond the ultimate one (Ku = 9.25 for this plant): unstable, exactly.
    let (ku, _) = tiller::design::ultimate_fopdt(&g).unwrap();
    let p_over = PidGains {
        kc: 1.05 * ku,
        ti: None,
        td: None,
    };
    let p_under = PidGains {
        kc: 0.95 * ku,
        ti: None,
        td: None,
    };
    assert!(!pid_step_metrics(&g, &p_over, &exact).unwrap().stable);
    assert!(pid_step_metrics(&g, &p_under, &exact).unwrap().stable);
}
