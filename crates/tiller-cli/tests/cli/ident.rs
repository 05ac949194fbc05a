//! `tiller prbs` and `tiller identify`: golden JSON, the model file read back by the other
//! commands, RLS selection and trajectory, the figure, and bad input.

use crate::common::{bad, data, golden, json_of, tiller};

#[test]
fn golden_identify() {
    golden(
        "identify_bench",
        &[
            "identify",
            &data("ident_bench.csv"),
            "--u",
            "u",
            "--y",
            "y",
            "--arx",
            "1,1,1",
            "--validate",
            "0.25",
            "--json",
        ],
    );
    golden(
        "identify_tito",
        &[
            "identify",
            &data("ident_tito.csv"),
            "--u",
            "u1,u2",
            "--y",
            "4,5",
            "--ts",
            "0.1",
            "--arx",
            "1,1,1",
            "--json",
        ],
    );
    golden(
        "prbs_order4",
        &[
            "prbs", "--order", "4", "--hold", "2", "--levels", "0,5", "--json",
        ],
    );
}

#[test]
fn identify_recovers_the_bench_model_and_writes_a_model_every_command_reads() {
    let out = bad("ident-model.toml", "");
    let o = out.to_str().unwrap();
    let v = json_of(&[
        "identify",
        &data("ident_bench.csv"),
        "--u",
        "u",
        "--y",
        "y",
        "--arx",
        "1,1,1",
        "--model-out",
        o,
        "--json",
    ]);
    let (th, sd) = (&v["theta"], &v["theta_std"]);
    for (i, want) in [-0.99733, 0.001699].iter().enumerate() {
        let (t, s) = (th[i].as_f64().unwrap(), sd[i].as_f64().unwrap());
        assert!((t - want).abs() < 3.0 * s, "theta[{i}] = {t} ± {s}");
    }
    assert_eq!(v["model"]["domain"], "discrete");
    assert_eq!(v["ts"].as_f64(), Some(0.01));
    assert_eq!(v["samples"]["total"], 1200);
    assert_eq!(v["validated_on"], "estimation");
    // The file is a [model] table that analyze, d2c, tf and design read unchanged.
    let a = json_of(&["analyze", o, "--json"]);
    assert_eq!(a["n"], 1);
    // The signals keep the log's column names through the transfer function's realisation.
    assert_eq!(a["input_names"], serde_json::json!(["u"]));
    assert_eq!(a["output_names"], serde_json::json!(["y"]));
    let c = json_of(&["d2c", o, "--json"]);
    let pole = c["den"][0][0][1].as_f64().unwrap();
    let cont = v["continuous"]["den"][1].as_f64().unwrap();
    assert!((pole - cont).abs() < 1e-9 * cont, "{pole} vs {cont}");
    let t = json_of(&["tf", o, "--json"]);
    assert_eq!(t["den"][0][0], v["den"]);
    let design = bad(
        "ident-design.toml",
        &format!(
            "{}\n[design]\nkind = \"dlqr\"\nq = [[1.0]]\nr = [[1.0]]\n",
            std::fs::read_to_string(&out).unwrap()
        ),
    );
    let d = tiller(&["design", design.to_str().unwrap(), "--json"]);
    assert_eq!(d.code, 0, "{}", d.stderr);
}

#[test]
fn rls_best_validation_trajectory_and_figure() {
    let traj = bad("ident-traj.csv", "");
    let fig = bad("ident-fit.png", "");
    let v = json_of(&[
        "identify",
        &data("ident_bench.csv"),
        "--u",
        "u",
        "--y",
        "y",
        "--arx",
        "1,1,1",
        "--rls",
        "0.999",
        "--select",
        "best-validation",
        "--validate",
        "0.25",
        "--trajectory",
        traj.to_str().unwrap(),
        "--plot",
        fig.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["method"], "rls");
    assert_eq!(v["rls"]["select"], "best-validation");
    assert_eq!(v["rls"]["candidates"], 899);
    assert_eq!(v["validated_on"], "validation");
    assert!(
        v["rls"]["validation_mse"].as_f64().unwrap()
            <= v["mse"][0].as_f64().unwrap() * (1.0 + 1e-12)
    );
    let rows = std::fs::read_to_string(&traj).unwrap();
    let lines: Vec<&str> = rows.lines().collect();
    assert_eq!(lines[0], "k,t,theta_y_1,theta_y_2");
    assert_eq!(lines.len(), 1 + 899);
    assert!(std::fs::metadata(&fig).unwrap().len() > 10_000);
    // Output-error refinement lowers the simulation cost.
    let oe = json_of(&[
        "identify",
        &data("ident_bench.csv"),
        "--u",
        "u",
        "--y",
        "y",
        "--arx",
        "1,1,1",
        "--oe",
        "--json",
    ]);
    assert_eq!(oe["method"], "arx+oe");
    assert!(oe["oe"]["cost"].as_f64().unwrap() <= oe["oe"]["cost_start"].as_f64().unwrap());
    // A mean-removed fit reports the trend, and a delay beyond one sample is an input delay.
    let m = json_of(&[
        "identify",
        &data("ident_bench.csv"),
        "--u",
        "u",
        "--y",
        "y",
        "--arx",
        "1,2,3",
        "--detrend",
        "mean",
        "--json",
    ]);
    assert_eq!(m["input_delay"], 2);
    assert_eq!(m["model"]["input_delay"], serde_json::json!([2]));
    assert_eq!(m["trend"]["method"], "mean");
}

#[test]
fn prbs_writes_csv_and_checks_its_options() {
    let p = bad("prbs.csv", "");
    let r = tiller(&[
        "prbs",
        "--order",
        "5",
        "--amplitude",
        "2",
        "--samples",
        "40",
        "--csv",
        p.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&p).unwrap();
    assert_eq!(text.lines().next(), Some("k,u"));
    assert_eq!(text.lines().count(), 41);
    assert!(
        text.lines()
            .skip(1)
            .all(|l| l.ends_with(",2") || l.ends_with(",-2"))
    );
    // Without --csv the text output is the CSV.
    let s = tiller(&["prbs", "--order", "3"]);
    assert_eq!(s.stdout.lines().count(), 8);
    for (args, want) in [
        (vec!["prbs", "--order", "1"], "--order: must be 2..=31"),
        (vec!["prbs", "--order", "40"], "--order: must be 2..=31"),
        (
            vec!["prbs", "--order", "5", "--hold", "0"],
            "--hold: must be at least 1",
        ),
        (
            vec!["prbs", "--order", "5", "--levels", "1,-1"],
            "--levels:",
        ),
        (
            vec!["prbs", "--order", "5", "--levels", "1"],
            "--levels: expected two numbers",
        ),
        (
            vec!["prbs", "--order", "5", "--amplitude", "-1"],
            "--amplitude: must be a positive number",
        ),
    ] {
        let r = tiller(&args);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(want), "{args:?}: {}", r.stderr);
        assert_eq!(r.stderr.lines().count(), 1);
    }
}

#[test]
fn identify_refuses_bad_logs_and_options_naming_them() {
    let log = data("ident_bench.csv");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--u", "u", "--y", "y", "--arx", "1,1"],
            "--arx: expected three non-negative integers",
        ),
        (
            vec!["--u", "v", "--y", "y", "--arx", "1,1,1"],
            "no column `v` in the header (columns: t, u, y)",
        ),
        (
            vec!["--u", "u", "--y", "y", "--arx", "1,1,1", "--rls", "-0.5"],
            "--rls: lambda = -0.5 is outside (0, 1]",
        ),
        (
            vec!["--u", "u", "--y", "y", "--arx", "1,1,1", "--rls", "1.5"],
            "--rls: lambda = 1.5 is outside (0, 1]",
        ),
        (
            vec![
                "--u",
                "u",
                "--y",
                "y",
                "--arx",
                "1,1,1",
                "--select",
                "best-validation",
            ],
            "--select: needs --rls",
        ),
        (
            vec![
                "--u",
                "u",
                "--y",
                "y",
                "--arx",
                "1,1,1",
                "--rls",
                "1",
                "--select",
                "best-validation",
            ],
            "best-validation needs --validate",
        ),
        (
            vec!["--u", "u", "--y", "u", "--arx", "1,1,1"],
            "column `u` is chosen twice",
        ),
        (
            vec!["--u", "u", "--y", "t", "--arx", "1,1,1"],
            "column `t` is chosen twice",
        ),
        (
            vec![
                "--u",
                "u",
                "--y",
                "y",
                "--arx",
                "1,1,1",
                "--validate",
                "1.5",
            ],
            "--validate: the fraction must lie in (0, 1)",
        ),
        (
            vec![
                "--u",
                "u",
                "--y",
                "y",
                "--arx",
                "1,1,1",
                "--detrend",
                "cubic",
            ],
            "--detrend: unknown",
        ),
        (
            vec!["--u", "u", "--y", "y", "--arx", "600,600,1"],
            "need more rows than parameters",
        ),
    ];
    for (args, want) in cases {
        let mut a = vec!["identify", log.as_str()];
        a.extend(args.iter());
        let r = tiller(&a);
        assert_eq!(r.code, 2, "{a:?}: {}", r.stderr);
        assert!(r.stderr.contains(want), "{a:?}: {}", r.stderr);
        assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
    }
    // Logs: missing and non-numeric cells, a constant input, a k column without --ts.
    let logs = [
        (
            "id-missing.csv",
            "t,u,y\n0,1,0\n0.1,,0\n",
            "id-missing.csv: line 3: column `u` is empty",
        ),
        (
            "id-text.csv",
            "t,u,y\n0,1,0\n0.1,1,high\n",
            "line 3: `high` (column `y`) is not a number",
        ),
        (
            "id-dup.csv",
            "t,u,u\n0,1,0\n",
            "line 1: column `u` appears twice",
        ),
        (
            "id-k.csv",
            "k,u,y\n0,1,0\n1,-1,0.5\n",
            "no sample time: give one, or a `t` or `time` column",
        ),
    ];
    for (name, text, want) in logs {
        let p = bad(name, text);
        let r = tiller(&[
            "identify",
            p.to_str().unwrap(),
            "--u",
            "u",
            "--y",
            "y",
            "--arx",
            "1,1,1",
        ]);
        assert_eq!(r.code, 2, "{name}: {}", r.stderr);
        assert!(r.stderr.contains(want), "{name}: {}", r.stderr);
    }
    let mut c = String::from("t,u,y\n");
    for k in 0..50 {
        c.push_str(&format!(
            "{},1,{}\n",
            k as f64 * 0.1,
            (k as f64 * 0.3).sin()
        ));
    }
    let p = bad("id-const.csv", &c);
    let r = tiller(&[
        "identify",
        p.to_str().unwrap(),
        "--u",
        "u",
        "--y",
        "y",
        "--arx",
        "2,2,1",
        "--json",
    ]);
    assert_eq!(r.code, 2);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert!(
        v["error"]
            .as_str()
            .unwrap()
            .contains("input `u` is not persistently exciting of order 2"),
        "{v}"
    );
}
