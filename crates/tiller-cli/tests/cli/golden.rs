//! Golden JSON of every command on the case files, the case values they reproduce, and the tables printed by default.

use crate::common::*;
use serde_json::Value;

#[test]
fn golden_analyze() {
    golden(
        "analyze_helicopter",
        &["analyze", "examples/helicopter_lqg.toml", "--json"],
    );
    golden(
        "analyze_usv_full",
        &["analyze", "examples/usv_full_dlqr.toml", "--json"],
    );
    golden(
        "analyze_bench",
        &["analyze", "examples/bench_pid.toml", "--json"],
    );
}

#[test]
fn golden_conversions() {
    golden(
        "tf_usv_full",
        &[
            "tf",
            "crates/tiller-cli/tests/data/usv_full_continuous.toml",
            "--json",
        ],
    );
    golden(
        "c2d_usv_xg0",
        &["c2d", "examples/usv_xg0_dlqr.toml", "--ts", "0.1", "--json"],
    );
    golden(
        "c2d_bench_tustin",
        &[
            "--json",
            "c2d",
            "crates/tiller-cli/tests/data/bench_continuous.toml",
            "--ts",
            "0.01",
            "--method",
            "tustin",
        ],
    );
    golden("d2c_bench", &["d2c", "examples/bench_pid.toml", "--json"]);
}

#[test]
fn analyze_reproduces_case_values() {
    let r = tiller(&["analyze", "examples/helicopter_lqg.toml", "--json"]);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    // Ks of eq. (13), printed to 4 decimals.
    let ks = [[4.4654, -2.2757], [0.0324, 1.3932]];
    for i in 0..2 {
        for j in 0..2 {
            let g = v["dcgain"][i][j].as_f64().unwrap();
            assert!((g - ks[i][j]).abs() < 5e-4, "Ks[{i}][{j}] = {g}");
        }
    }
    assert_eq!(v["ctrb_rank"], 4);
    assert_eq!(v["obsv_rank"], 4);
    assert_eq!(v["stable"], true);
    assert_eq!(v["domain"], "discrete");
    // The USV file discretises its continuous plant: Ad[2][2] = 0.9504 (eq. 4.21).
    let u: Value =
        serde_json::from_str(&tiller(&["analyze", "examples/usv_full_dlqr.toml", "--json"]).stdout)
            .unwrap();
    assert_eq!(u["ts"], 0.1);
    let p = u["poles"].as_array().unwrap();
    assert!(
        p.iter()
            .any(|z| (z[0].as_f64().unwrap() - 0.950231).abs() < 1e-6)
    );
}

#[test]
fn analyze_reports_a_rank_deficient_model() {
    // The second input drives nothing (a zero column of B): G(s)
    // has normal rank 1 < 2, so no isolated zeros. python-control reports none with the
    // poles and DC gain; tiller used to exit 1 and print nothing.
    let f = bad(
        "rank_deficient.toml",
        "[model]\na = [[-1.0, 0.0], [0.0, -2.0]]\nb = [[1.0, 0.0], [1.0, 0.0]]\nc = [[1.0, 0.0], [0.0, 1.0]]\n",
    );
    let v = json_of(&["analyze", f.to_str().unwrap(), "--json"]);
    assert_eq!(v["normal_rank"], 1);
    assert_eq!(v["zeros"], Value::Array(vec![]));
    assert_eq!(v["poles"].as_array().unwrap().len(), 2);
    close(
        &v["dcgain"],
        &[&[1.0, 0.0], &[0.5, 0.0]],
        1e-12,
        1e-12,
        "dcgain",
    );
    let r = tiller(&["analyze", f.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout
            .contains("zeros: none (normal rank 1 < min(p, m) = 2"),
        "{}",
        r.stdout
    );
    // A full-rank square model keeps its zeros and says its rank.
    let v = json_of(&["analyze", "examples/usv_xg0_dlqr.toml", "--json"]);
    assert_eq!(v["normal_rank"], 3);
}

#[test]
fn delays_are_model_attributes() {
    // The FOPDT example: a 2-state rational part and 112 samples of input delay, not a
    // degree-113 polynomial (whose DC gain came out as 539).
    let (k, tau, ts) = (0.6365f64, 3.7412f64, 0.01f64);
    let eps = 1.1224 - 1.12;
    let a = (-ts / tau).exp();
    let e = (-(ts - eps) / tau).exp();
    let (b1, b2) = (k * (1.0 - e), k * (e - a));
    let near =
        |v: &Value, want: f64| (v.as_f64().unwrap() - want).abs() <= 1e-12 * want.abs().max(1.0);
    let g = json_of(&["tf", "examples/bench_fopdt_step.toml", "--json"]);
    assert_eq!(g["delay"][0][0], 112.0);
    let (num, den) = (&g["num"][0][0], &g["den"][0][0]);
    assert!(near(&num[0], b1) && near(&num[1], b2), "{num}");
    assert!(
        near(&den[0], 1.0) && near(&den[1], -a) && den[2] == 0.0,
        "{den}"
    );
    let r = tiller(&["tf", "examples/bench_fopdt_step.toml"]);
    assert!(
        r.stdout
            .contains("z^-112 · (0.0012917 z + 0.000407359) / (z^2 - 0.997331 z)"),
        "{}",
        r.stdout
    );
    let v = json_of(&["analyze", "examples/bench_fopdt_step.toml", "--json"]);
    assert_eq!(
        (v["n"].as_u64(), v["input_delay"][0].as_f64()),
        (Some(2), Some(112.0))
    );
    assert!(near(&v["zeros"][0][0], -b2 / b1) && v["zeros"].as_array().unwrap().len() == 1);
    assert!(near(&v["dcgain"][0][0], k));
    let poles: Vec<f64> = v["poles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[0].as_f64().unwrap())
        .collect();
    assert!(poles.iter().any(|p| p.abs() < 1e-15) && poles.iter().any(|&p| (p - a).abs() < 1e-12));
    // A design needs the delay as states: refused, naming the key that makes them.
    let fopdt = std::fs::read_to_string(root().join("examples/bench_fopdt_step.toml")).unwrap();
    let head = fopdt.split("[simulation]").next().unwrap();
    fails(
        "fopdt_dlqr.toml",
        &format!("{head}[design]\nkind = \"dlqr\"\nq = [1, 1]\nr = [1]\n"),
        &["design"],
        2,
        "design.kind: \"dlqr\" needs the whole state, and the model has delays, input delay [112], output delay [0] (samples): add absorb_delay = true",
    );
    // absorb_delay = true: 114 states (a shift chain, as the model was before delays were
    // attributes) and the same step, to rounding.
    let absorbed = bad(
        "fopdt_absorbed.toml",
        &fopdt.replace("[model.params]", "absorb_delay = true\n[model.params]"),
    );
    let r = tiller(&["simulate", absorbed.to_str().unwrap()]);
    assert!(r.stdout.contains("n = 114, m = 1, p = 1"), "{}", r.stdout);
    let y = |f: &str| {
        json_of(&["simulate", f, "--json"])["y_final"][0]
            .as_f64()
            .unwrap()
    };
    let (ya, yd) = (
        y(absorbed.to_str().unwrap()),
        y("examples/bench_fopdt_step.toml"),
    );
    assert!((ya - yd).abs() < 1e-13, "{ya} vs {yd}");
    let ss = bad(
        "ss_delay.toml",
        "[model]\na = [[-1.0]]\nb = [[1.0]]\nc = [[1.0]]\ninput_delay = [0.25]\ndiscretize = { ts = 0.1, method = \"zoh\" }\n",
    );
    let v = json_of(&["analyze", ss.to_str().unwrap(), "--json"]);
    assert_eq!(
        (v["n"].as_u64(), v["input_delay"][0].as_f64()),
        (Some(2), Some(2.0))
    );
    // MATLAB's ioDelay on a transfer matrix: split into input and output delays when it
    // can be, refused (naming the entry) when it would need internal delays.
    let tfm = |io: &str| {
        format!(
            "[model]\nnum = [[[1.0], [2.0]], [[3.0], [4.0]]]\nden = [[[1.0, 1.0], [1.0, 2.0]], [[1.0, 3.0], [1.0, 4.0]]]\nio_delay = {io}\n"
        )
    };
    let f = bad("tfm_io.toml", &tfm("[[0.5, 0.7], [1.5, 1.7]]"));
    let g = json_of(&["tf", f.to_str().unwrap(), "--json"]);
    close(
        &g["delay"],
        &[&[0.5, 0.7], &[1.5, 1.7]],
        0.0,
        1e-15,
        "delay",
    );
    let r = tiller(&["tf", f.to_str().unwrap()]);
    assert!(
        r.stdout.contains("(2, 1): exp(-1.5 s) · (3) / (s + 3)"),
        "{}",
        r.stdout
    );
    rejects(
        "tfm_io_bad.toml",
        &tfm("[[1.0, 0.0], [0.0, 1.0]]"),
        "model.io_delay: entry (0, 1) = 0 does not split into output delay 1 + input delay 0",
    );
    // With absorb_delay the same matrix becomes states, column by column; but only on a
    // model that can be sampled, and not with a noise model that would need its states.
    rejects(
        "tfm_io_cont.toml",
        &format!("{}absorb_delay = true\n", tfm("[[1.0, 0.0], [0.0, 1.0]]")),
        "model.absorb_delay: a continuous delay has no finite realisation",
    );
    rejects(
        "ss_io_noise.toml",
        "[model]\na = [[-1.0, 0.0], [0.0, -2.0]]\nb = [[1.0, 0.0], [0.0, 1.0]]\nc = [[1.0, 1.0], [1.0, 1.0]]\nio_delay = [[1.0, 0.0], [0.0, 1.0]]\nabsorb_delay = true\ng = [[1.0], [1.0]]\ndiscretize = { ts = 0.5 }\n",
        "no states that g or [model.noise] could name",
    );
    rejects(
        "tfm_io_huge.toml",
        &format!(
            "{}absorb_delay = true\ndiscretize = {{ ts = 0.001 }}\n",
            tfm("[[1.0, 0.0], [0.0, 1.0]]")
        ),
        "model.io_delay: 2000 samples of delay as states are more than the 500 allowed",
    );
    rejects(
        "neg_delay.toml",
        "[model]\na = [[-1.0]]\nb = [[1.0]]\nc = [[1.0]]\ninput_delay = [-1]\n",
        "model: input_delay[0] = -1: a delay must be finite and >= 0",
    );
}

/// The FOPDT example's step, run on its 2-state rational part behind a 112-sample delay
/// line, is the trajectory its 114-state realisation gave before delays were attributes,
/// bit for bit (the stored run of that build; text equality of shortest round-trip
/// numbers is equality of the values).
#[test]
fn fopdt_step_unchanged_since_delays_became_attributes() {
    let before = std::fs::read_to_string(root().join(data("fopdt_step_pre_delay.txt"))).unwrap();
    let before: Vec<&str> = before.lines().filter(|l| !l.starts_with('#')).collect();
    let csv = scratch("fopdt_bits").join("fopdt.csv");
    let r = tiller(&[
        "simulate",
        "examples/bench_fopdt_step.toml",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("n = 2, m = 1, p = 1"), "{}", r.stdout);
    let y = &columns(&csv)["y_0"];
    assert_eq!((y.len(), before.len()), (3001, 3001));
    let differ: Vec<usize> = (0..y.len()).filter(|&k| y[k] != before[k]).collect();
    assert!(
        differ.is_empty(),
        "{} samples differ, first k = {}: {} against {}",
        differ.len(),
        differ[0],
        y[differ[0]],
        before[differ[0]]
    );
}

/// Wood and Berry's column: dead times that do not split, absorbed column by column.
/// Each channel's step is K(1 − e^(−(k − d)/τ)) from k = d + 1 on (ZOH of a lag, d
/// whole samples of dead time), exactly; the DC gain is the published gain matrix.
#[test]
fn wood_berry_dead_times_that_do_not_split() {
    let f = "examples/wood_berry_step.toml";
    let a = json_of(&["analyze", f, "--json"]);
    assert_eq!(
        a["n"].as_u64(),
        Some(14),
        "2 + 2 lag states, 1 + 6 + 3 delay states"
    );
    close(
        &a["dcgain"],
        &[&[12.8, -18.9], &[6.6, -19.4]],
        1e-12,
        0.0,
        "dcgain",
    );
    // The delay states' poles are exact zeros (isolated before the QR iteration), the
    // lags' e^(−Ts/τ).
    let mut poles: Vec<f64> = a["poles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|z| {
            assert_eq!(z[1].as_f64(), Some(0.0), "real poles only: {z}");
            z[0].as_f64().unwrap()
        })
        .collect();
    poles.sort_by(f64::total_cmp);
    assert_eq!(&poles[..10], &[0.0; 10]);
    for (got, tau) in poles[10..].iter().zip([10.9f64, 14.4, 16.7, 21.0]) {
        assert!(
            (got - (-1.0 / tau).exp()).abs() < 1e-14,
            "{got} against e^(-1/{tau})"
        );
    }
    let dir = scratch("wood_berry");
    let csv = dir.join("wb.csv");
    let r = tiller(&["simulate", f, "--csv", csv.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let cols = columns(&csv);
    // (column, gain, time constant, dead time)
    for (col, k, tau, d) in [
        ("y_0_u_0", 12.8, 16.7, 1.0),
        ("y_0_u_1", -18.9, 21.0, 3.0),
        ("y_1_u_0", 6.6, 10.9, 7.0),
        ("y_1_u_1", -19.4, 14.4, 3.0),
    ] {
        for (k_s, v) in cols[col].iter().enumerate() {
            let t = k_s as f64;
            let want = if t <= d {
                0.0
            } else {
                k * (1.0 - (-(t - d) / tau).exp())
            };
            let got: f64 = v.parse().unwrap();
            assert!(
                (got - want).abs() < 1e-12 * k.abs(),
                "{col} at t = {t}: {got} against {want}"
            );
        }
    }
}

#[test]
fn tables_by_default() {
    let r = tiller(&["analyze", "examples/usv_xg0_dlqr.toml"]);
    assert_eq!(r.code, 0);
    assert!(
        r.stdout
            .contains("discrete (Ts = 0.1) model, n = 3, m = 3, p = 3"),
        "{}",
        r.stdout
    );
    assert!(r.stdout.contains("DC gain ="));
    let t = tiller(&[
        "tf",
        "crates/tiller-cli/tests/data/usv_full_continuous.toml",
    ]);
    assert!(t.stdout.contains("(2, 2): (0.0286"), "{}", t.stdout);
}

#[test]
fn json_files_use_the_same_keys() {
    let p = bad(
        "model.json",
        r#"{"model": {"domain": "discrete", "ts": 0.05, "a": [[0.9, 0.1], [0, 0.8]], "b": [[0], [1]], "c": [[1, 0]]}, "expected": {"ignored": true}}"#,
    );
    let r = tiller(&["analyze", p.to_str().unwrap(), "--json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["n"], 2);
    assert!((v["dcgain"][0][0].as_f64().unwrap() - 0.1 / (0.1 * 0.2)).abs() < 1e-12);
    let bad_json = bad(
        "bad.json",
        r#"{"model": {"a": [[1, 2], [3]], "b": [[1], [1]]}}"#,
    );
    let r = tiller(&["analyze", bad_json.to_str().unwrap()]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("model.a[1]: ragged rows"));
}

#[test]
fn bench_json_shape() {
    // Only the shape is tested here: timings are a benchmark's business, not a test's.
    let r = tiller(&["bench", "--only", "c2d", "--budget", "0", "--json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    let rows = v["c2d"].as_array().unwrap();
    assert_eq!(
        rows.iter()
            .map(|r| r["n"].as_u64().unwrap())
            .collect::<Vec<_>>(),
        vec![4, 64, 256]
    );
    for r in rows {
        for k in ["m", "median_s", "min_s", "reps"] {
            assert!(r[k].is_number(), "{k}");
        }
    }
    assert_eq!(tiller(&["bench", "--only", "nope"]).code, 2);
    let v = json_of(&["bench", "--only", "dare", "--budget", "0", "--json"]);
    let rows = v["dare"].as_array().unwrap();
    assert_eq!(
        rows.iter()
            .map(|r| r["m"].as_u64().unwrap())
            .collect::<Vec<_>>(),
        vec![1, 4, 16, 64]
    );
    for r in rows {
        assert!(r["rel_residual"].as_f64().unwrap() < 1e-12);
    }
}

#[test]
fn golden_riccati_and_design() {
    golden(
        "dare_usv_xg0",
        &["dare", &data("dare_usv_xg0.toml"), "--json"],
    );
    golden(
        "dare_cross_descriptor",
        &["dare", &data("dare_cross_descriptor.toml"), "--json"],
    );
    golden(
        "care_explain",
        &[
            "care",
            &data("care_double_integrator.toml"),
            "--explain",
            "--json",
        ],
    );
    golden(
        "dare_explain_usv",
        &[
            "dare",
            &data("dare_usv_xg0.toml"),
            "--method",
            "schur",
            "--explain",
            "--json",
        ],
    );
    golden(
        "design_helicopter_lqg",
        &["design", "examples/helicopter_lqg.toml", "--json"],
    );
    golden(
        "design_usv_full_dlqr",
        &["design", "examples/usv_full_dlqr.toml", "--json"],
    );
    golden(
        "design_usv_xg0_dlqt",
        &["design", "examples/usv_xg0_dlqt.toml", "--json"],
    );
    golden(
        "design_kalman_helicopter",
        &["design", &data("kalman_helicopter.toml"), "--json"],
    );
    golden(
        "design_lqi_bench",
        &["design", &data("lqr_lqi_bench.toml"), "--json"],
    );
}

#[test]
fn design_reproduces_case_values() {
    // Helicopter, eqs. (13), (14), (39), (40), (49): relative 1e-3, absolute 5e-4.
    let v = json_of(&["design", "examples/helicopter_lqg.toml", "--json"]);
    close(
        &v["ks"],
        &[&[4.4654, -2.2757], &[0.0324, 1.3932]],
        1e-3,
        5e-4,
        "ks",
    );
    close(
        &v["pc"],
        &[&[0.2213, 0.3615], &[-0.0052, 0.7094]],
        1e-3,
        5e-4,
        "pc",
    );
    close(
        &v["k"],
        &[
            &[0.2615, 0.0635, 8.1189, 2.1011, 2.6312, 1.8042],
            &[0.0158, 0.0384, 0.5066, 0.3577, 0.2093, 0.0599],
        ],
        1e-3,
        5e-4,
        "k",
    );
    close(
        &v["ky"],
        &[&[0.2615, 0.0635], &[0.0158, 0.0384]],
        1e-3,
        5e-4,
        "ky",
    );
    // L = 1/φ on the output rows (Q_kf = Ca'Ca, R_kf = I make each output a scalar
    // random walk whose Riccati equation is x² = x + 1).
    let phi_inv = (5f64.sqrt() - 1.0) / 2.0;
    close(
        &v["l"],
        &[
            &[phi_inv, 0.0],
            &[0.0, phi_inv],
            &[0.0; 2],
            &[0.0; 2],
            &[0.0; 2],
            &[0.0; 2],
        ],
        1e-12,
        1e-12,
        "l",
    );
    assert!(v["residual"].as_f64().unwrap() < 1e-12);
    // USV full model DLQR (eq. 4.27).
    let u = json_of(&["design", "examples/usv_full_dlqr.toml", "--json"]);
    close(
        &u["p"],
        &[
            &[23.8936, 0.0, 0.0],
            &[0.0, 29.7817, -1.0364],
            &[0.0, -1.0364, 8.6744],
        ],
        1e-3,
        5e-4,
        "p",
    );
    close(
        &u["k"],
        &[
            &[0.1218, 0.0, 0.0],
            &[0.0, 0.0820, 0.0051],
            &[0.0, -0.0238, 0.3994],
        ],
        1e-3,
        5e-4,
        "k",
    );
    // USV x_g = 0 DLQT-I: K of eq. (4.35), which the thesis prints negated (its
    // Δu = K x̃; tiller's Δu = −K x̃ as MATLAB), and P~ to its printed one decimal.
    let d = json_of(&["design", "examples/usv_xg0_dlqt.toml", "--json"]);
    close(
        &d["k"],
        &[
            &[16.0555, 0.0, 0.0, 0.9590, 0.0, 0.0],
            &[0.0, 21.3753, 0.0, 0.0, 0.9703, 0.0],
            &[0.0, 0.0, 5.4695, 0.0, 0.0, 0.8729],
        ],
        1e-3,
        5e-4,
        "k",
    );
    close(
        &d["p"],
        &[
            &[3218.8, 0.0, 0.0, 200.2, 0.0, 0.0],
            &[0.0, 7826.0, 0.0, 0.0, 365.9, 0.0],
            &[0.0, 0.0, 128.8, 0.0, 0.0, 23.3],
        ],
        1e-3,
        0.05,
        "p",
    );
    // The Schur and robust methods agree on the case DARE.
    let s = json_of(&[
        "dare",
        &data("dare_usv_xg0.toml"),
        "--method",
        "schur",
        "--json",
    ]);
    let r = json_of(&["dare", &data("dare_usv_xg0.toml"), "--json"]);
    for i in 0..3 {
        for j in 0..3 {
            let (a, b) = (
                s["x"][i][j].as_f64().unwrap(),
                r["x"][i][j].as_f64().unwrap(),
            );
            assert!((a - b).abs() <= 1e-10 * 30.0, "x[{i}][{j}]: {a} vs {b}");
        }
    }
    assert_eq!(s["method"], "schur");
    assert_eq!(r["method"], "robust");
    // CARE closed form.
    let c = json_of(&["care", &data("care_double_integrator.toml"), "--json"]);
    let r3 = 3f64.sqrt();
    close(&c["x"], &[&[r3, 1.0], &[1.0, r3]], 1e-13, 1e-13, "x");
    close(&c["k"], &[&[1.0, r3]], 1e-13, 1e-13, "k");
}

#[test]
fn design_tables_by_default() {
    let r = tiller(&["design", "examples/helicopter_lqg.toml"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    for s in [
        "lqg design",
        "Ks (DC gain) =",
        "Ky (first p columns of K) =",
        "L (Kalman predictor gain) =",
    ] {
        assert!(r.stdout.contains(s), "{s} in {}", r.stdout);
    }
    let r = tiller(&[
        "dare",
        &data("dare_usv_xg0.toml"),
        "--method",
        "schur",
        "--explain",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    for s in [
        "Z (symplectic matrix) =",
        "ordered, |lambda| < 1 first",
        "U11",
        "X = U21 U11^-1 =",
    ] {
        assert!(r.stdout.contains(s), "{s} in {}", r.stdout);
    }
}
