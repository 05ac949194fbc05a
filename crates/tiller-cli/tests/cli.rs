//! End-to-end tests of the `tiller` binary: golden JSON for every command on the case
//! files, and one test per kind of bad input (exit status 2, one line naming file, key and
//! index). Regenerate the golden files with `UPDATE_GOLDEN=1 cargo test -p tiller-cli`
//! after checking the new values by hand.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

struct Run {
    code: i32,
    stdout: String,
    stderr: String,
}

fn tiller(args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_tiller"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the binary runs");
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Structural equality with numbers compared to 1e-9 relative (last-digit differences
/// between platforms are not regressions).
fn same(a: &Value, b: &Value, path: &str) -> Result<(), String> {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if (x - y).abs() <= 1e-9 * x.abs().max(y.abs()) + 1e-12 {
                Ok(())
            } else {
                Err(format!("{path}: {x} != {y}"))
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                return Err(format!("{path}: length {} != {}", x.len(), y.len()));
            }
            x.iter()
                .zip(y)
                .enumerate()
                .try_for_each(|(i, (p, q))| same(p, q, &format!("{path}[{i}]")))
        }
        (Value::Object(x), Value::Object(y)) => {
            let kx: Vec<_> = x.keys().collect();
            let ky: Vec<_> = y.keys().collect();
            if kx != ky {
                return Err(format!("{path}: keys {kx:?} != {ky:?}"));
            }
            x.iter()
                .try_for_each(|(k, v)| same(v, &y[k], &format!("{path}.{k}")))
        }
        _ if a == b => Ok(()),
        _ => Err(format!("{path}: {a} != {b}")),
    }
}

fn golden(name: &str, args: &[&str]) {
    let r = tiller(args);
    assert_eq!(r.code, 0, "{args:?}: {}", r.stderr);
    assert_eq!(
        r.stdout.lines().count(),
        1,
        "--json prints exactly one line"
    );
    let got: Value = serde_json::from_str(&r.stdout).expect("stdout is JSON");
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{name}.json"));
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        std::fs::write(&file, serde_json::to_string_pretty(&got).unwrap() + "\n").unwrap();
    }
    let want: Value = serde_json::from_str(
        &std::fs::read_to_string(&file).unwrap_or_else(|_| panic!("missing {}", file.display())),
    )
    .unwrap();
    if let Err(e) = same(&got, &want, name) {
        panic!("{name} differs from its golden file: {e}");
    }
}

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
    assert!(p
        .iter()
        .any(|z| (z[0].as_f64().unwrap() - 0.950231).abs() < 1e-6));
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

fn bad(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tiller-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs `analyze` on `text` and checks exit 2 and a one-line message containing `want`.
fn rejects(name: &str, text: &str, want: &str) {
    let p = bad(name, text);
    let ps = p.to_str().unwrap();
    let r = tiller(&["analyze", ps]);
    assert_eq!(r.code, 2, "{name}: exit {} ({})", r.code, r.stderr);
    assert_eq!(
        r.stderr.lines().count(),
        1,
        "{name}: one line, got {:?}",
        r.stderr
    );
    assert!(
        r.stderr.contains(ps),
        "{name}: names the file: {}",
        r.stderr
    );
    assert!(
        r.stderr.contains(want),
        "{name}: expected {want:?} in {:?}",
        r.stderr
    );
    assert!(r.stdout.is_empty());
    // With --json, stdout holds only {"error": ...}.
    let j = tiller(&["analyze", ps, "--json"]);
    assert_eq!(j.code, 2);
    let v: Value = serde_json::from_str(&j.stdout).unwrap();
    assert!(v["error"].as_str().unwrap().contains(want));
}

const SS_HEAD: &str = "[model]\ndomain = \"discrete\"\nts = 0.1\n";

#[test]
fn bad_input_state_space() {
    rejects(
        "nonsquare.toml",
        &format!("{SS_HEAD}a = [[1, 2]]\nb = [[1]]\n"),
        "model.a: must be square, is 1x2",
    );
    rejects(
        "ragged.toml",
        &format!("{SS_HEAD}a = [[1, 2], [3]]\nb = [[1], [1]]\n"),
        "model.a[1]: ragged rows: this row has 1 entries, row 0 has 2",
    );
    rejects(
        "b_rows.toml",
        &format!("{SS_HEAD}a = [[1, 0], [0, 1]]\nb = [[1]]\n"),
        "model.b: has 1 rows, must have n = 2",
    );
    rejects(
        "c_cols.toml",
        &format!("{SS_HEAD}a = [[0.5]]\nb = [[1]]\nc = [[1, 2]]\n"),
        "model.c: has 2 columns, must have n = 1",
    );
    rejects(
        "d_shape.toml",
        &format!("{SS_HEAD}a = [[0.5]]\nb = [[1]]\nd = [[1, 2]]\n"),
        "model.d: is 1x2, must be 1x1",
    );
    rejects(
        "nan.toml",
        &format!("{SS_HEAD}a = [[0.5, 0], [0, nan]]\nb = [[1], [1]]\n"),
        "model.a[1][1]: not a finite number (NaN)",
    );
    rejects(
        "inf.toml",
        &format!("{SS_HEAD}a = [[0.5]]\nb = [[inf]]\n"),
        "model.b[0][0]: not a finite number (inf)",
    );
    rejects(
        "no_ts.toml",
        "[model]\ndomain = \"discrete\"\na = [[0.5]]\nb = [[1]]\n",
        "model.ts: missing: a discrete model needs its sample time",
    );
    rejects(
        "neg_ts.toml",
        "[model]\ndomain = \"discrete\"\nts = -0.1\na = [[0.5]]\nb = [[1]]\n",
        "model.ts: must be positive, got -0.1",
    );
    rejects(
        "zero_ts.toml",
        "[model]\nts = 0\na = [[0.5]]\nb = [[1]]\n",
        "model.ts: must be positive, got 0",
    );
    rejects(
        "ts_cont.toml",
        "[model]\ndomain = \"continuous\"\nts = 0.1\na = [[-1]]\nb = [[1]]\n",
        "model.ts: given for a continuous model",
    );
    rejects(
        "domain.toml",
        "[model]\ndomain = \"hybrid\"\na = [[-1]]\nb = [[1]]\n",
        "model.domain: must be \"continuous\" or \"discrete\"",
    );
    rejects(
        "flat.toml",
        "[model]\na = [1, 2]\nb = [[1]]\n",
        "model.a: must be an array of rows",
    );
    rejects(
        "typo.toml",
        "[model]\na = [[-1]]\nb = [[1]]\ntss = 3\n",
        "model.tss: unknown key",
    );
    rejects(
        "names.toml",
        "[model]\na = [[-1]]\nb = [[1]]\nstate_names = [\"x\", \"y\"]\n",
        "model.state_names: has 2 names, the model has 1",
    );
    rejects(
        "string.toml",
        "[model]\na = [[-1, \"x\"]]\nb = [[1]]\n",
        "model.a[0][1]: must be a number, not a string",
    );
    rejects(
        "nomodel.toml",
        "[design]\nkind = \"lqr\"\n",
        "model: missing",
    );
    rejects("syntax.toml", "[model\na = 1\n", "invalid TOML");
    rejects(
        "g_rows.toml",
        &format!("{SS_HEAD}a = [[0.5]]\nb = [[1]]\ng = [[1], [2]]\n"),
        "model.g: has 2 rows, must have n = 1",
    );
    rejects(
        "noise.toml",
        &format!("{SS_HEAD}a = [[0.5]]\nb = [[1]]\n[model.noise]\nw_var = [1, 2]\n"),
        "model.noise.w_var: has 2 entries, must have 1",
    );
    rejects(
        "noise_neg.toml",
        &format!("{SS_HEAD}a = [[0.5]]\nb = [[1]]\n[model.noise]\nv_var = [-1]\n"),
        "model.noise.v_var[0]: a variance must be >= 0",
    );
}

#[test]
fn bad_input_transfer_functions_and_plants() {
    rejects(
        "lead0.toml",
        "[model]\nnum = [1]\nden = [0, 1, 2]\n",
        "model.den[0]: the leading denominator coefficient is zero",
    );
    rejects(
        "mimo_lead0.toml",
        "[model]\nnum = [[[1], [1]]]\nden = [[[1, 1], [0, 1]]]\n",
        "model.den[0][1][0]: the leading denominator coefficient is zero",
    );
    rejects(
        "mimo_ragged.toml",
        "[model]\nnum = [[[1], [1]], [[1]]]\nden = [[[1, 1], [1, 2]], [[1, 1]]]\n",
        "model.num[1]: ragged",
    );
    rejects(
        "tf_nan.toml",
        "[model]\nnum = [1, nan]\nden = [1, 2]\n",
        "model.num[1]: not a finite number",
    );
    rejects(
        "plant.toml",
        "[model]\nplant = \"blimp\"\n",
        "model.plant: unknown plant \"blimp\" (known: fossen3dof, fopdt)",
    );
    let usv = std::fs::read_to_string(root().join("examples/usv_xg0_dlqr.toml")).unwrap();
    rejects(
        "neg_mass.toml",
        &usv.replace("m = 17.6", "m = -17.6"),
        "model.params.m: the mass must be positive, got -17.6",
    );
    rejects("method.toml", &usv.replace("method = \"zoh\"", "method = \"magic\""), "model.discretize.method: unknown method \"magic\" (expected one of: zoh, foh, tustin, euler, backward, matched)");
    rejects(
        "param_typo.toml",
        &usv.replace("x_u = ", "x_uq = "),
        "model.params.x_uq: unknown key",
    );
    rejects(
        "missing_param.toml",
        &usv.replace("iz = 1.80", ""),
        "model.params.iz: missing",
    );
}

#[test]
fn bad_options_and_numerical_failures() {
    // Unknown --method: exit 2.
    let r = tiller(&[
        "c2d",
        "crates/tiller-cli/tests/data/bench_continuous.toml",
        "--ts",
        "0.1",
        "--method",
        "magic",
    ]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("--method: unknown method \"magic\""),
        "{}",
        r.stderr
    );
    let r = tiller(&[
        "c2d",
        "crates/tiller-cli/tests/data/bench_continuous.toml",
        "--ts",
        "-1",
    ]);
    assert_eq!(r.code, 2);
    // c2d of a discrete model / d2c of a continuous one: exit 2 naming the file.
    let r = tiller(&["c2d", "examples/helicopter_lqg.toml", "--ts", "0.1"]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr
            .contains("examples/helicopter_lqg.toml: model: c2d needs a continuous model"),
        "{}",
        r.stderr
    );
    let r = tiller(&["d2c", "crates/tiller-cli/tests/data/bench_continuous.toml"]);
    assert_eq!(r.code, 2);
    // d2c (zoh) of a model with a negative real pole: numerical, exit 1.
    let p = bad(
        "negpole.toml",
        "[model]\nts = 0.1\nnum = [1]\nden = [1, 0.5]\n",
    );
    let r = tiller(&["d2c", p.to_str().unwrap(), "--json"]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(r.stderr.contains("real pole z = -5.0"), "{}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert!(v["error"].is_string());
    // A missing file: exit 2.
    let r = tiller(&["analyze", "no/such/file.toml"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("no/such/file.toml: cannot read"));
    // An integrator: analyze still succeeds with a null DC gain.
    let p = bad("integrator.toml", "[model]\nnum = [1]\nden = [1, 0]\n");
    let r = tiller(&["analyze", p.to_str().unwrap(), "--json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert!(v["dcgain"].is_null());
    assert_eq!(v["stable"], false);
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

const DATA: &str = "crates/tiller-cli/tests/data";

fn data(name: &str) -> String {
    format!("{DATA}/{name}")
}

fn json_of(args: &[&str]) -> Value {
    let r = tiller(args);
    assert_eq!(r.code, 0, "{args:?}: {}", r.stderr);
    serde_json::from_str(&r.stdout).expect("stdout is JSON")
}

/// Every entry of `got` (a JSON matrix) within `abs + rel·|want|` of `want`.
fn close(got: &Value, want: &[&[f64]], rel: f64, abs: f64, what: &str) {
    for (i, row) in want.iter().enumerate() {
        for (j, &w) in row.iter().enumerate() {
            let g = got[i][j].as_f64().unwrap_or(f64::NAN);
            assert!(
                (g - w).abs() <= abs + rel * w.abs(),
                "{what}[{i}][{j}] = {g}, want {w}"
            );
        }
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
    // USV x_g = 0 DLQT-I: K of eq. (4.35) and P~ to its printed one decimal.
    let d = json_of(&["design", "examples/usv_xg0_dlqt.toml", "--json"]);
    close(
        &d["k"],
        &[
            &[-16.0555, 0.0, 0.0, -0.9590, 0.0, 0.0],
            &[0.0, -21.3753, 0.0, 0.0, -0.9703, 0.0],
            &[0.0, 0.0, -5.4695, 0.0, 0.0, -0.8729],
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

/// Runs `args` on a file holding `text`; checks the exit status and a one-line message
/// naming the file and containing `want`.
fn fails(name: &str, text: &str, args: &[&str], code: i32, want: &str) {
    let p = bad(name, text);
    let ps = p.to_str().unwrap();
    let mut a = args.to_vec();
    a.insert(1, ps);
    let r = tiller(&a);
    assert_eq!(r.code, code, "{name}: exit {} ({})", r.code, r.stderr);
    assert_eq!(
        r.stderr.lines().count(),
        1,
        "{name}: one line: {:?}",
        r.stderr
    );
    assert!(
        r.stderr.contains(ps),
        "{name}: names the file: {}",
        r.stderr
    );
    assert!(
        r.stderr.contains(want),
        "{name}: expected {want:?} in {:?}",
        r.stderr
    );
    a.push("--json");
    let j = tiller(&a);
    assert_eq!(j.code, code);
    let v: Value = serde_json::from_str(&j.stdout).unwrap();
    assert!(v["error"].as_str().unwrap().contains(want));
}

#[test]
fn riccati_bad_input() {
    let ab = "a = [[0.9, 0.1], [0.0, 0.8]]\nb = [[0.0], [1.0]]\n";
    fails(
        "b_rows.toml",
        "a = [[1, 0], [0, 1]]\nb = [[1]]\nq = [1, 1]\nr = [1]\n",
        &["dare"],
        2,
        "b: has 1 rows, must have n = 2",
    );
    fails(
        "q_size.toml",
        &format!("{ab}q = [[1, 0, 0]]\nr = [1]\n"),
        &["dare"],
        2,
        "q: must be 2x2 (or a diagonal of 2 entries), got 1x3",
    );
    fails(
        "q_diag.toml",
        &format!("{ab}q = [1, 1, 1]\nr = [1]\n"),
        &["dare"],
        2,
        "q: a diagonal weight needs 2 entries, got 3",
    );
    fails(
        "s_size.toml",
        &format!("{ab}q = [1, 1]\nr = [1]\ns = [[1, 2]]\n"),
        &["dare"],
        2,
        "s: must be 2x1",
    );
    fails(
        "missing_r.toml",
        &format!("{ab}q = [1, 1]\n"),
        &["dare"],
        2,
        "r: missing",
    );
    fails(
        "nan.toml",
        &format!("{ab}q = [1, nan]\nr = [1]\n"),
        &["dare"],
        2,
        "q[1]: not a finite number",
    );
    fails(
        "typo.toml",
        &format!("{ab}q = [1, 1]\nr = [1]\nqq = 1\n"),
        &["dare"],
        2,
        "qq: unknown key",
    );
    fails(
        "r_indef.toml",
        &format!("{ab}q = [1, 1]\nr = [-1]\n"),
        &["dare"],
        2,
        "R is not positive definite",
    );
    fails(
        "r_indef_care.toml",
        &format!("{ab}q = [1, 1]\nr = [0]\n"),
        &["care"],
        2,
        "R is not positive definite",
    );
    // Not stabilisable: the unstable mode 2 is not reachable. No solution exists: exit 1.
    fails(
        "unstab.toml",
        "a = [[2, 0], [0, 0.5]]\nb = [[0], [1]]\nq = [1, 1]\nr = [1]\n",
        &["dare"],
        1,
        "(A, B) is not stabilisable: the mode 2",
    );
    fails(
        "unstab_care.toml",
        "a = [[1, 0], [0, -1]]\nb = [[0], [1]]\nq = [1, 1]\nr = [1]\n",
        &["care"],
        1,
        "(A, B) is not stabilisable: the mode 1",
    );
    // Not detectable on the boundary: an unobservable integrator.
    fails(
        "undet.toml",
        "a = [[1, 0], [0, 0.5]]\nb = [[1], [1]]\nq = [0, 1]\nr = [1]\n",
        &["dare"],
        1,
        "not detectable",
    );
    // Laub's method with singular A: exit 2, recommending the robust method.
    let r = tiller(&["dare", &data("dare_singular_a.toml"), "--method", "schur"]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("use the robust method (--method robust)"),
        "{}",
        r.stderr
    );
    assert_eq!(tiller(&["dare", &data("dare_singular_a.toml")]).code, 0);
    // Laub's method refuses S and E.
    let r = tiller(&[
        "dare",
        &data("dare_cross_descriptor.toml"),
        "--method",
        "schur",
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("S = 0 and E = I only"), "{}", r.stderr);
    // Non-symmetric Q: symmetrised with a warning, or refused under --strict.
    let p = bad(
        "asym.toml",
        &format!("{ab}q = [[1, 0.2], [0, 1]]\nr = [1]\n"),
    );
    let v = json_of(&["dare", p.to_str().unwrap(), "--json"]);
    let w = v["report"]["warnings"][0].as_str().unwrap();
    assert!(w.contains("Q was not symmetric"), "{w}");
    let r = tiller(&["dare", p.to_str().unwrap(), "--strict"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("Q is not symmetric"), "{}", r.stderr);
    assert_eq!(
        tiller(&["dare", p.to_str().unwrap(), "--method", "qz"]).code,
        2
    );
}

#[test]
fn design_bad_input() {
    let model = "[model]\ndomain = \"discrete\"\nts = 0.1\na = [[0.9, 0.1], [0.0, 0.8]]\nb = [[0.0], [1.0]]\nc = [[1.0, 0.0]]\n";
    fails(
        "nodesign.toml",
        model,
        &["design"],
        2,
        "design: missing: the file needs a [design] table",
    );
    fails(
        "kind.toml",
        &format!("{model}[design]\nkind = \"hinf\"\n"),
        &["design"],
        2,
        "design.kind: unknown design kind \"hinf\"",
    );
    fails(
        "dlqr_q.toml",
        &format!("{model}[design]\nkind = \"dlqr\"\nq = [1]\nr = [1]\n"),
        &["design"],
        2,
        "design.q: a diagonal weight needs 2 entries, got 1",
    );
    fails(
        "dlqr_key.toml",
        &format!("{model}[design]\nkind = \"dlqr\"\nq = [1, 1]\nr = [1]\nrr = 2\n"),
        &["design"],
        2,
        "design.rr: unknown key",
    );
    fails(
        "lqr_discrete.toml",
        &format!("{model}[design]\nkind = \"lqr\"\nq = [1, 1]\nr = [1]\n"),
        &["design"],
        2,
        "\"lqr\" does not apply to a discrete model: use kind = \"dlqr\"",
    );
    fails(
        "lqg_q.toml",
        &format!("{model}[design]\nkind = \"lqg\"\nq_lq = [1, 1]\nr_lq = [1]\nr_kf = [1]\n"),
        &["design"],
        2,
        "design.q_lq: a diagonal weight needs 3 entries, got 2",
    );
    fails("lqg_qkf.toml", &format!("{model}[design]\nkind = \"lqg\"\nq_lq = [1, 1, 1]\nr_lq = [1]\nq_kf = \"cc'\"\nr_kf = [1]\n"), &["design"], 2, "design.q_kf: unknown value \"cc'\"");
    fails("lqg_aug.toml", &format!("{model}[design]\nkind = \"lqg\"\naugment = \"position\"\nq_lq = [1, 1, 1]\nr_lq = [1]\nr_kf = [1]\n"), &["design"], 2, "design.augment: only \"velocity\" is supported");
    fails(
        "kalman_noise.toml",
        &format!("{model}[design]\nkind = \"kalman\"\n"),
        &["design"],
        2,
        "design.qn: missing",
    );
    // A plant with a transmission zero at z = 1 has no DC-gain precompensator: exit 1.
    let zero = "[model]\ndomain = \"discrete\"\nts = 0.1\na = [[0.5]]\nb = [[1.0]]\nc = [[1.0]]\nd = [[-2.0]]\n";
    fails(
        "lqg_zero.toml",
        &format!("{zero}[design]\nkind = \"lqg\"\nq_lq = [1, 1]\nr_lq = [1]\nr_kf = [1]\n"),
        &["design"],
        1,
        "Ks",
    );
    // A well-formed LQG on this small plant runs.
    let ok = bad(
        "lqg_ok.toml",
        &format!("{model}[design]\nkind = \"lqg\"\nq_lq = [1, 1, 1]\nr_lq = [1]\nr_kf = [1]\n"),
    );
    let v = json_of(&["design", ok.to_str().unwrap(), "--json"]);
    assert_eq!(v["kind"], "lqg");
    assert_eq!(v["k"][0].as_array().unwrap().len(), 3);
}

#[test]
fn simulate_case_loops() {
    golden(
        "simulate_helicopter",
        &["simulate", "examples/helicopter_lqg.toml", "--json"],
    );
    golden(
        "simulate_usv_xg0_dlqt",
        &["simulate", "examples/usv_xg0_dlqt.toml", "--json"],
    );
    // The USV DLQT-I step metrics, t = k Ts (the thesis prints settling and peak times one
    // sample later): rise 3.03 / 4.14 / 0.97 s, overshoot 3.77 / 3.66 / 3.94 %.
    let v = json_of(&["simulate", "examples/usv_xg0_dlqt.toml", "--json"]);
    for (i, (rise, over, peak)) in [(3.03, 3.77, 6.2), (4.14, 3.66, 8.5), (0.97, 3.94, 2.0)]
        .into_iter()
        .enumerate()
    {
        let s = &v["step_info"][i];
        assert!((s["rise_time"].as_f64().unwrap() - rise).abs() < 0.006);
        assert!((s["overshoot"].as_f64().unwrap() - over).abs() < 0.006);
        assert!((s["peak_time"].as_f64().unwrap() - peak).abs() < 1e-9);
    }
    assert_eq!(v["n_steps"], 400);
    assert!(v["regulation"].is_null());
    // DLQR regulation from x0 = [2, 0.5, 1] (full model): 21.3 / 18.4 s.
    let r = json_of(&["simulate", "examples/usv_full_dlqr.toml", "--json"]);
    assert!((r["regulation"][0].as_f64().unwrap() - 21.3).abs() < 1e-9);
    assert!((r["regulation"][1].as_f64().unwrap() - 18.4).abs() < 1e-9);
    assert!(r["step_info"].is_null());
    // Helicopter: N = 3000 and tiller's nominal J_ISE.
    let h = json_of(&["simulate", "examples/helicopter_lqg.toml", "--json"]);
    assert_eq!(h["n_steps"], 3000);
    assert!((h["indices"]["ise"][0].as_f64().unwrap() - 0.0173727).abs() < 1e-6);
    assert!((h["design"]["ky"][0][0].as_f64().unwrap() - 0.2615).abs() < 5e-4);
    // The CSV: a header and one row per sample.
    let csv = std::env::temp_dir().join(format!("tiller-sim-{}.csv", std::process::id()));
    let r = tiller(&[
        "simulate",
        "examples/helicopter_lqg.toml",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("J_ISE"), "{}", r.stdout);
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // The LQG's observer adds its output estimate ŷ(k|k−1).
    assert_eq!(
        lines[0],
        "t,r_0,r_1,y_0,y_1,yhat_0,yhat_1,u_0,u_1,x_0,x_1,x_2,x_3"
    );
    assert_eq!(lines.len(), 3001);
    assert!(lines[1501].starts_with("75,1.3,0.5,"), "{}", lines[1501]);
    let _ = std::fs::remove_file(csv);
    // Plots: PNG and SVG by extension, text from the bundled font; anything else is refused.
    let dir = std::env::temp_dir();
    let png = dir.join(format!("tiller-sim-{}.png", std::process::id()));
    let svg = dir.join(format!("tiller-sim-{}.svg", std::process::id()));
    for (path, magic) in [(&png, &b"\x89PNG"[..]), (&svg, &b"<svg"[..])] {
        let r = tiller(&[
            "simulate",
            "examples/helicopter_lqg.toml",
            "--plot",
            path.to_str().unwrap(),
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        let bytes = std::fs::read(path).unwrap();
        assert!(
            bytes.len() > 10_000,
            "{} is {} bytes",
            path.display(),
            bytes.len()
        );
        let start = bytes.windows(magic.len()).position(|w| w == magic);
        assert!(
            start.is_some_and(|i| i < 100),
            "{} lacks {magic:?}",
            path.display()
        );
        let _ = std::fs::remove_file(path);
    }
    let svg_text = {
        let r = tiller(&[
            "simulate",
            "examples/usv_xg0_dlqt.toml",
            "--plot",
            svg.to_str().unwrap(),
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        std::fs::read_to_string(&svg).unwrap()
    };
    assert!(svg_text.contains("controls"), "the SVG carries its text");
    let _ = std::fs::remove_file(&svg);
    let r = tiller(&[
        "simulate",
        "examples/helicopter_lqg.toml",
        "--plot",
        "/tmp/x.jpg",
    ]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr
            .contains("--plot /tmp/x.jpg: the plot file must end in .png or .svg"),
        "{}",
        r.stderr
    );
}

#[test]
fn simulate_with_noise_and_monte_carlo() {
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/helicopter_lqg.toml"),
    )
    .unwrap();
    let noisy = base.replace(
        "t_final = 150.0\n",
        "t_final = 150.0\nnoise = true\nseed = 7\nruns = 6\n",
    );
    assert_ne!(noisy, base);
    let f = bad("heli_noisy.toml", &noisy);
    let a = json_of(&["simulate", f.to_str().unwrap(), "--json"]);
    let b = json_of(&["simulate", f.to_str().unwrap(), "--json"]);
    // Same seed, same numbers (bit for bit: the JSON texts are equal).
    assert_eq!(a.to_string(), b.to_string());
    assert_eq!(a["noise"], true);
    assert_eq!(a["seed"], 7);
    let mc = &a["monte_carlo"];
    assert_eq!(mc["runs"], 6);
    assert_eq!(mc["seeds"], serde_json::json!([7, 12]));
    let nominal = json_of(&["simulate", "examples/helicopter_lqg.toml", "--json"]);
    assert!(nominal["monte_carlo"].is_null());
    for i in 0..2 {
        let (m, s) = (
            mc["mean"]["ise"][i].as_f64().unwrap(),
            mc["std"]["ise"][i].as_f64().unwrap(),
        );
        // Noise adds error energy to the nominal loop's; the runs spread.
        assert!(m > nominal["indices"]["ise"][i].as_f64().unwrap());
        assert!(s > 0.0 && s < m);
    }
    // Another seed, another run.
    let other = bad("heli_noisy2.toml", &noisy.replace("seed = 7", "seed = 8"));
    let c = json_of(&["simulate", other.to_str().unwrap(), "--json"]);
    assert_ne!(a["indices"]["ise"], c["indices"]["ise"]);
}

#[test]
fn simulate_bad_input() {
    let head = "[model]\ndomain = \"discrete\"\nts = 0.1\na = [[0.9, 0.1], [0.0, 0.8]]\nb = [[0.0], [1.0]]\nc = [[1.0, 0.0]]\n[design]\nkind = \"dlqt-i\"\nq = [1]\nr = [1]\n";
    fails("nosim.toml", head, &["simulate"], 2, "simulation: missing");
    fails(
        "tfinal.toml",
        &format!("{head}[simulation]\nt_final = -1\n"),
        &["simulate"],
        2,
        "simulation.t_final: must be positive",
    );
    fails(
        "refs.toml",
        &format!("{head}[simulation]\nt_final = 1\nreferences = [{{ t = 0, r = [1, 2] }}]\n"),
        &["simulate"],
        2,
        "simulation.references[0].r: has 2 values, the controller takes 1 references",
    );
    fails(
        "noise.toml",
        &format!("{head}[simulation]\nt_final = 1\nnoise = true\n"),
        &["simulate"],
        2,
        "model.noise: missing: noise = true needs [model.noise] with w (or w_var) and v (or v_var)",
    );
    fails(
        "seed.toml",
        &format!("{head}[simulation]\nt_final = 1\nseed = 3\n"),
        &["simulate"],
        2,
        "simulation.seed: has no effect without noise = true",
    );
    fails(
        "runs.toml",
        &format!("{head}[simulation]\nt_final = 1\nruns = 3\n"),
        &["simulate"],
        2,
        "simulation.runs: Monte-Carlo runs need noise = true",
    );
    fails(
        "runs_frac.toml",
        &format!("{head}[simulation]\nt_final = 1\nnoise = true\nruns = 2.5\n"),
        &["simulate"],
        2,
        "simulation.runs: must be a non-negative integer, got 2.5",
    );
    let noisy_head = head.replace(
        "c = [[1.0, 0.0]]\n",
        "c = [[1.0, 0.0]]\n[model.noise]\nw_var = [0.1, -0.1]\nv_var = [0.01]\n",
    );
    fails(
        "negvar.toml",
        &format!("{noisy_head}[simulation]\nt_final = 1\nnoise = true\n"),
        &["simulate"],
        2,
        "model.noise.w_var[1]: a variance must be >= 0, got -0.1",
    );
    let wide = head.replace(
        "c = [[1.0, 0.0]]\n",
        "c = [[1.0, 0.0]]\n[model.noise]\nw_var = [0.1]\nv_var = [0.01]\n",
    );
    fails(
        "nog.toml",
        &format!("{wide}[simulation]\nt_final = 1\nnoise = true\n"),
        &["simulate"],
        2,
        "model.noise.w_var: has 1 entries, must have 2 (one per column of g, or per state without g)",
    );
    // A state at the edge of the floating-point range overflows in A x: exit 1 naming the
    // sample, and the CSV keeps the sample before it.
    let boom = "[model]\ndomain = \"discrete\"\nts = 1\na = [[1.5]]\nb = [[1.0]]\n[design]\nkind = \"dlqr\"\nq = [1]\nr = [1]\n[simulation]\nt_final = 50\ninitial_state = [1.5e308]\n";
    let bf = bad("boom.toml", boom);
    let csv = std::env::temp_dir().join(format!("tiller-boom-{}.csv", std::process::id()));
    let r = tiller(&[
        "simulate",
        bf.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("diverged at sample 1 (t = 1)"),
        "{}",
        r.stderr
    );
    let kept = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(kept.lines().count(), 2, "{kept}");
    let _ = std::fs::remove_file(csv);
    fails(
        "order.toml",
        &format!("{head}[simulation]\nt_final = 1\nreferences = [{{ t = 0.5, r = [1] }}, {{ t = 0.2, r = [2] }}]\n"),
        &["simulate"],
        2,
        "simulation.references[1].t: times must increase: 0.2 follows 0.5",
    );
    fails(
        "sat.toml",
        &format!("{head}[simulation]\nt_final = 1\nsaturation = {{ min = [1], max = [0] }}\n"),
        &["simulate"],
        2,
        "simulation.saturation: saturation min[0] = 1 exceeds max[0] = 0",
    );
    fails(
        "satkey.toml",
        &format!("{head}[simulation]\nt_final = 1\nsaturation = {{ maximum = [1] }}\n"),
        &["simulate"],
        2,
        "simulation.saturation.maximum: unknown key",
    );
    fails(
        "dist.toml",
        &format!("{head}[simulation]\nt_final = 1\ndisturbances = [{{ t = 0.5, d = [1, 2] }}]\n"),
        &["simulate"],
        2,
        "simulation.disturbances[0].d: has 2 values, the plant has 1 inputs",
    );
    fails(
        "x0.toml",
        &format!("{head}[simulation]\nt_final = 1\ninitial_state = [1]\n"),
        &["simulate"],
        2,
        "simulation.initial_state: has 1 values, the model has 2 states",
    );
    fails(
        "typo.toml",
        &format!("{head}[simulation]\nt_final = 1\nt_finale = 2\n"),
        &["simulate"],
        2,
        "simulation.t_finale: unknown key",
    );
    let kal = "[model]\ndomain = \"discrete\"\nts = 0.1\na = [[0.9]]\nb = [[1.0]]\n[design]\nkind = \"kalman\"\nqn = [1]\nrn = [1]\n[simulation]\nt_final = 1\n";
    fails(
        "kalman.toml",
        kal,
        &["simulate"],
        2,
        "a \"kalman\" design is not a controller to simulate",
    );
    for (name, sim, want) in [
        ("tnm.toml", "t_final = 1.05\n", "simulation.t_final: 1.05 is not a multiple of Ts = 0.1 (the run has N = t_final/Ts samples): use 1 or 1.1"),
        ("cl_ts.toml", "t_final = 1\nts = 0.1\n", "simulation.ts: a closed loop runs at the design's sample time"),
        ("cl_in.toml", "t_final = 1\ninputs = [{ t = 0, u = [1] }]\n", "simulation.inputs: inputs are for open-loop runs"),
        ("slope.toml", "t_final = 1\nreferences = [{ t = 0, r = [0], slope = [1, 2] }]\n", "simulation.references[0].slope: has 2 values, the controller takes 1 references"),
        ("csvmiss.toml", "t_final = 1\nreferences_csv = \"no_such.csv\"\n", "simulation.references_csv: cannot read"),
        ("csvboth.toml", "t_final = 1\nreferences_csv = \"r.csv\"\nreferences = [{ t = 0, r = [1] }]\n", "give either references or references_csv, not both"),
        ("conv.toml", "t_final = 1\nstep_info = \"octave\"\n", "simulation.step_info: unknown convention \"octave\" (matlab or python-control)"),
        ("rk.toml", "t_final = 1\nsubsteps = 4\n", "simulation.substeps: is for a nonlinear plant"),
    ] {
        fails(name, &format!("{head}[simulation]\n{sim}"), &["simulate"], 2, want);
    }
    // A CSV of references, relative to the experiment file; a bad cell names its line.
    let dir = std::env::temp_dir().join(format!("tiller-refcsv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("r.csv"), "t,r\n0,0.5\n3,1\n").unwrap();
    std::fs::write(dir.join("bad.csv"), "t,r\n0,0.5\n3,one\n").unwrap();
    let f = dir.join("refcsv.toml");
    std::fs::write(
        &f,
        format!("{head}[simulation]\nt_final = 6\nreferences_csv = \"r.csv\"\n"),
    )
    .unwrap();
    let out = dir.join("refcsv.csv");
    let r = tiller(&[
        "simulate",
        f.to_str().unwrap(),
        "--csv",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let rows: Vec<String> = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert!(
        rows[1].starts_with("0,0.5,") && rows[31].starts_with("3,1,"),
        "{} / {}",
        rows[1],
        rows[31]
    );
    std::fs::write(
        &f,
        format!("{head}[simulation]\nt_final = 6\nreferences_csv = \"bad.csv\"\n"),
    )
    .unwrap();
    let r = tiller(&["simulate", f.to_str().unwrap()]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr
            .contains("bad.csv: line 3: `one` (column `r`) is not a number"),
        "{}",
        r.stderr
    );
    let _ = std::fs::remove_dir_all(&dir);
    // A well-formed file runs: the integral action drives y to r = 1.
    let ok = bad(
        "sim_ok.toml",
        &format!("{head}[simulation]\nt_final = 60\nreferences = [{{ t = 0, r = [1] }}]\n"),
    );
    let lim = bad(
        "sim_sat.toml",
        &format!("{head}[simulation]\nt_final = 60\nreferences = [{{ t = 0, r = [1] }}]\nsaturation = {{ min = [-0.05], max = [0.05], rate = [0.01] }}\ndisturbances = [{{ t = 30, d = [0.01] }}]\n"),
    );
    let csv = std::env::temp_dir().join(format!("tiller-sat-{}.csv", std::process::id()));
    let r = tiller(&[
        "simulate",
        lim.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&csv).unwrap();
    let u: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
        .collect();
    assert!(
        u.iter().all(|v| v.abs() <= 0.05 + 1e-15),
        "the CSV holds the applied control"
    );
    assert!(u
        .windows(2)
        .all(|w| (w[1] - w[0]).abs() <= 0.01 * 0.1 + 1e-15));
    let _ = std::fs::remove_file(csv);
    let v = json_of(&["simulate", ok.to_str().unwrap(), "--json"]);
    assert!(
        v["step_info"][0]["steady_state_error"]
            .as_f64()
            .unwrap()
            .abs()
            < 1e-6
    );
}

#[test]
fn check_the_case_study_examples() {
    for f in [
        "examples/helicopter_lqg.toml",
        "examples/usv_xg0_dlqr.toml",
        "examples/usv_full_dlqr.toml",
        "examples/usv_xg0_dlqt.toml",
        "examples/usv_full_dlqt.toml",
    ] {
        let v = json_of(&["check", f, "--json"]);
        assert_eq!(v["missed"], serde_json::json!([]), "{f}: {v}");
        assert!(v["matched"].as_u64().unwrap() >= 7, "{f}: {v}");
    }
    // What tiller does not compute is listed, never passed.
    let v = json_of(&["check", "examples/usv_xg0_dlqt.toml", "--json"]);
    let unchecked: Vec<&str> = v["unchecked"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert!(unchecked.contains(&"pi_kp"), "{unchecked:?}");
    let settling = v["results"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["key"] == "settling_time")
        .unwrap();
    assert_eq!(settling["status"], "match");
    assert!(settling["note"].as_str().unwrap().contains("offset 0.1"));
}

#[test]
fn check_reports_misses_and_bad_tables() {
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/usv_xg0_dlqr.toml"),
    )
    .unwrap();
    // A wrong published value: exit 1, the table on stdout names the key.
    let wrong = bad(
        "check_wrong.toml",
        &base.replace("settling_u = 21.3", "settling_u = 22.3"),
    );
    let r = tiller(&["check", wrong.to_str().unwrap()]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stdout.contains("settling_u") && r.stdout.contains("miss"),
        "{}",
        r.stdout
    );
    let r = tiller(&["check", wrong.to_str().unwrap(), "--json"]);
    assert_eq!(r.code, 1);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["missed"], serde_json::json!(["settling_u"]));
    // A shape that does not fit is a miss, not a pass.
    let shape = bad(
        "check_shape.toml",
        &base.replace("settling_u = 21.3", "settling_u = [21.3, 1.0]"),
    );
    let v: Value =
        serde_json::from_str(&tiller(&["check", shape.to_str().unwrap(), "--json"]).stdout)
            .unwrap();
    assert_eq!(v["missed"], serde_json::json!(["settling_u"]));
    // The tolerance decides: 22.3 holds with abs = 1.
    let loose = bad(
        "check_loose.toml",
        &base
            .replace("settling_u = 21.3", "settling_u = 22.3")
            .replace(
                "bd = { abs = 1e-4 }",
                "bd = { abs = 1e-4 }\nsettling_u = { abs = 1.0 }",
            ),
    );
    assert_eq!(tiller(&["check", loose.to_str().unwrap()]).code, 0);
    fails(
        "check_badtol.toml",
        &base.replace("bd = { abs = 1e-4 }", "bd = 1e-4"),
        &["check"],
        2,
        "expected.tolerance.bd: must be a table { rel = .., abs = .. }",
    );
    fails(
        "check_badkey.toml",
        &base.replace("bd = { abs = 1e-4 }", "bd = { absolute = 1e-4 }"),
        &["check"],
        2,
        "expected.tolerance.bd.absolute: unknown key",
    );
    fails(
        "check_none.toml",
        "[model]\ndomain = \"discrete\"\nts = 0.1\na = [[0.5]]\nb = [[1.0]]\n",
        &["check"],
        2,
        "expected: missing: the file has no [expected] table to check",
    );
}

#[test]
fn simulate_open_loop_and_nonlinear_plants() {
    // A continuous first-order lag sampled exactly (ZOH): y(k) = 1 − e^(−k Ts).
    let lag = bad(
        "lag.toml",
        "[model]\ndomain = \"continuous\"\na = [[-1.0]]\nb = [[1.0]]\nc = [[1.0]]\n[simulation]\nts = 0.1\nt_final = 20\ninputs = [{ t = 0, u = [1] }]\n",
    );
    let csv = std::env::temp_dir().join(format!("tiller-lag-{}.csv", std::process::id()));
    let r = tiller(&[
        "simulate",
        lag.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0], "t,y_0,u_0,x_0",
        "no reference columns in an open loop"
    );
    for (k, line) in lines.iter().skip(1).enumerate() {
        let y: f64 = line.split(',').nth(1).unwrap().parse().unwrap();
        assert!(
            (y - (1.0 - (-0.1 * k as f64).exp())).abs() < 1e-13,
            "k = {k}: {y}"
        );
    }
    let _ = std::fs::remove_file(csv);
    let v = json_of(&["simulate", lag.to_str().unwrap(), "--json"]);
    assert_eq!(v["open_loop"], true);
    assert_eq!(v["n_steps"], 200);
    // MATLAB stepinfo of 1 − e^(−t): rise ln 9, settling ln 50 (interpolated on 0.1 s).
    let si = &v["step_info"][0];
    assert!(
        (si["rise_time"].as_f64().unwrap() - 9f64.ln()).abs() < 2e-3,
        "{si}"
    );
    assert!(
        (si["settling_time"].as_f64().unwrap() - 50f64.ln()).abs() < 2e-3,
        "{si}"
    );
    // python-control's convention reports sample times instead.
    let pc = bad(
        "lag_pc.toml",
        &std::fs::read_to_string(&lag).unwrap().replace(
            "[simulation]\n",
            "[simulation]\nstep_info = \"python-control\"\n",
        ),
    );
    let w = json_of(&["simulate", pc.to_str().unwrap(), "--json"]);
    let rise = w["step_info"][0]["rise_time"].as_f64().unwrap();
    assert!(((rise / 0.1) - (rise / 0.1).round()).abs() < 1e-9, "{rise}");
    // A biproper discrete model: the feedthrough shows at k = 0, and a ramp input.
    let bip = bad(
        "biproper.toml",
        "[model]\ndomain = \"discrete\"\nts = 1\na = [[0.5]]\nb = [[1.0]]\nc = [[0.5]]\nd = [[1.0]]\n[simulation]\nt_final = 3\ninputs = [{ t = 0, u = [0], slope = [1] }]\n",
    );
    let v = json_of(&["simulate", bip.to_str().unwrap(), "--json"]);
    // u = 0, 1, 2: y(0) = 0, y(1) = 1, x(2) = 0.5·0 + 1 → y(2) = 0.5 + 2.
    assert_eq!(v["y_final"][0], 2.5);
    assert!(v["step_info"].is_null(), "a ramp is not a step");
    // Open-loop noise: x(k+1) = 0.5 x(k) + w(k), y(k) = x(k) + v(k) with zero input, so
    // var y = σw²/(1 − 0.25) + σv² = 0.01/0.75 + 0.04; the same seed gives the same run.
    let noisy = |seed: u64| {
        bad(
            &format!("ol_noisy_{seed}.toml"),
            &format!("[model]\ndomain = \"discrete\"\nts = 1\na = [[0.5]]\nb = [[1.0]]\nc = [[1.0]]\n[model.noise]\nw_var = [0.01]\nv_var = [0.04]\n[simulation]\nt_final = 20000\ninputs = [{{ t = 0, u = [0] }}]\nnoise = true\nseed = {seed}\n"),
        )
    };
    let ys = |seed: u64| {
        let csv =
            std::env::temp_dir().join(format!("tiller-ol-noise-{seed}-{}.csv", std::process::id()));
        let r = tiller(&[
            "simulate",
            noisy(seed).to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        assert!(r.stdout.contains("with noise"), "{}", r.stdout);
        let text = std::fs::read_to_string(&csv).unwrap();
        let _ = std::fs::remove_file(&csv);
        assert!(text.starts_with("t,y_0,u_0,x_0\n"), "no reference columns");
        text.lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap())
            .collect::<Vec<f64>>()
    };
    let (a, b, c) = (ys(4), ys(4), ys(5));
    assert_eq!(a, b);
    assert_ne!(a, c);
    let var = a.iter().map(|y| y * y).sum::<f64>() / a.len() as f64;
    let want = 0.01 / 0.75 + 0.04;
    assert!(
        (var / want - 1.0).abs() < 0.05,
        "var y = {var}, want {want}"
    );
    let v = json_of(&["simulate", noisy(4).to_str().unwrap(), "--json"]);
    assert_eq!(v["noise"], true);
    // Bad open-loop input.
    let base =
        "[model]\ndomain = \"continuous\"\na = [[-1.0]]\nb = [[1.0]]\nc = [[1.0]]\n[simulation]\n";
    for (name, sim, want) in [
        (
            "nots.toml",
            "t_final = 1\n",
            "simulation.ts: missing: a continuous model needs the output sample time ts",
        ),
        (
            "ol_noise.toml",
            "ts = 0.1\nt_final = 1\nnoise = true\n",
            "model.noise: missing: noise = true needs [model.noise]",
        ),
        (
            "ol_seed.toml",
            "ts = 0.1\nt_final = 1\nseed = 3\n",
            "simulation.seed: has no effect without noise = true",
        ),
        (
            "ol_runs.toml",
            "ts = 0.1\nt_final = 1\nruns = 3\n",
            "simulation.runs: is for a closed loop",
        ),
        (
            "ol_u.toml",
            "ts = 0.1\nt_final = 1\ninputs = [{ t = 0, u = [1, 2] }]\n",
            "simulation.inputs[0].u: has 2 values, the model has 1 inputs",
        ),
        (
            "ol_ts.toml",
            "ts = -0.1\nt_final = 1\n",
            "simulation.ts: must be positive, got -0.1",
        ),
    ] {
        fails(name, &format!("{base}{sim}"), &["simulate"], 2, want);
    }
    fails(
        "ol_dts.toml",
        "[model]\ndomain = \"discrete\"\nts = 0.1\na = [[0.5]]\nb = [[1.0]]\nc = [[1.0]]\n[simulation]\nts = 0.2\nt_final = 1\n",
        &["simulate"],
        2,
        "simulation.ts: the model is discrete with Ts = 0.1; ts = 0.2 would resample it",
    );
    // A first-order-plus-dead-time plant, its delay sampled exactly (L = 3.5 Ts): the step
    // shows from k = 4 on, and matches K (1 − e^(−(t − L)/τ)) at every sample.
    let fo = "[model]\nplant = \"fopdt\"\ndiscretize = { ts = 0.1, method = \"zoh\" }\n[model.params]\nk = 0.6365\ntau = 3.7412\nl = 0.35\ndelay = \"exact\"\n[simulation]\nt_final = 30\ninputs = [{ t = 0, u = [1] }]\n";
    let fof = bad("fopdt.toml", fo);
    let csv = std::env::temp_dir().join(format!("tiller-fopdt-{}.csv", std::process::id()));
    let r = tiller(&[
        "simulate",
        fof.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    for (k, line) in std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .skip(1)
        .enumerate()
    {
        let y: f64 = line.split(',').nth(1).unwrap().parse().unwrap();
        let t = k as f64 * 0.1;
        let want = if t < 0.35 {
            0.0
        } else {
            0.6365 * (1.0 - (-(t - 0.35) / 3.7412).exp())
        };
        assert!((y - want).abs() < 1e-12, "k = {k}: {y} vs {want}");
    }
    let _ = std::fs::remove_file(csv);
    // The Padé version approximates it: the same final value, n = 1 + order.
    let pade = bad(
        "fopdt_pade.toml",
        &fo.replace("delay = \"exact\"", "pade_order = 3"),
    );
    let v = json_of(&["simulate", pade.to_str().unwrap(), "--json"]);
    let w = json_of(&["simulate", fof.to_str().unwrap(), "--json"]);
    let (a, b) = (
        v["y_final"][0].as_f64().unwrap(),
        w["y_final"][0].as_f64().unwrap(),
    );
    assert!((a - b).abs() < 1e-4, "{a} vs {b}");
    for (name, text, want) in [
        (
            "fo_tau.toml",
            fo.replace("tau = 3.7412", "tau = 0"),
            "fopdt: the time constant must be positive",
        ),
        (
            "fo_delay.toml",
            fo.replace("delay = \"exact\"", "delay = \"thiran\""),
            "model.params.delay: unknown delay model \"thiran\" (pade or exact)",
        ),
        (
            "fo_method.toml",
            fo.replace("method = \"zoh\"", "method = \"tustin\""),
            "model.discretize.method: an exact sampled delay is ZOH",
        ),
        (
            "fo_order.toml",
            fo.replace("delay = \"exact\"", "pade_order = 0"),
            "model.params.pade_order: must be a whole number 1 ... 10",
        ),
        (
            "fo_nl.toml",
            fo.replace("[model.params]", "nonlinear = true\n[model.params]"),
            "model.nonlinear: fopdt has no nonlinear model",
        ),
    ] {
        fails(name, &text, &["simulate"], 2, want);
    }
    // The nonlinear CyberShip I under the DLQR designed on its linearisation: at a small
    // initial speed it regulates like the linear model; at the thesis's x0 the Coriolis
    // coupling changes the settling times.
    let usv = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/usv_xg0_dlqr.toml"
    ))
    .unwrap();
    let usv = &usv[..usv.find("[expected]").unwrap()];
    let small = usv.replace(
        "initial_state = [2.0, 0.5, 1.0]",
        "initial_state = [2e-4, 5e-5, 1e-4]\nregulation_band = 2e-6",
    );
    let lin = bad("usv_small.toml", &small);
    let nl = bad(
        "usv_small_nl.toml",
        &small.replace("method = \"zoh\" }", "method = \"zoh\" }\nnonlinear = true"),
    );
    let (a, b) = (
        json_of(&["simulate", lin.to_str().unwrap(), "--json"]),
        json_of(&["simulate", nl.to_str().unwrap(), "--json"]),
    );
    for i in 0..3 {
        let (ta, tb) = (
            a["regulation"][i].as_f64().unwrap(),
            b["regulation"][i].as_f64().unwrap(),
        );
        assert!(
            (ta - tb).abs() <= 0.2,
            "state {i}: linear {ta} s, nonlinear {tb} s"
        );
    }
    let big = bad(
        "usv_big_nl.toml",
        &usv.replace("method = \"zoh\" }", "method = \"zoh\" }\nnonlinear = true"),
    );
    let c = json_of(&["simulate", big.to_str().unwrap(), "--json"]);
    assert_ne!(
        c["regulation"],
        json_of(&["simulate", "examples/usv_xg0_dlqr.toml", "--json"])["regulation"]
    );
    // Monte-Carlo runs of the nonlinear plant, in parallel, reproducible from the seed.
    let mc_nl = bad(
        "nl_runs.toml",
        &format!(
            "{}\nnoise = true\nruns = 3\n",
            usv.replace("method = \"zoh\" }", "method = \"zoh\" }\nnonlinear = true")
                .replace("n_v = 0.0", "n_v = 0.0\n[model.noise]\nw_var = [0.01, 0.01, 0.01]\nv_var = [0.0001, 0.0001, 0.0001]")
        ),
    );
    let m1 = json_of(&["simulate", mc_nl.to_str().unwrap(), "--json"]);
    assert_eq!(m1["monte_carlo"]["runs"], 3);
    assert_eq!(
        m1["monte_carlo"],
        json_of(&["simulate", mc_nl.to_str().unwrap(), "--json"])["monte_carlo"]
    );
    // One noisy run of the nonlinear plant is reproducible from its seed.
    let noisy_nl = bad(
        "nl_noisy.toml",
        &format!(
            "{}\nnoise = true\nseed = 7\n",
            usv.replace("method = \"zoh\" }", "method = \"zoh\" }\nnonlinear = true")
                .replace("n_v = 0.0", "n_v = 0.0\n[model.noise]\nw_var = [0.01, 0.01, 0.01]\nv_var = [0.0001, 0.0001, 0.0001]")
        ),
    );
    let (p1, p2) = (
        json_of(&["simulate", noisy_nl.to_str().unwrap(), "--json"]),
        json_of(&["simulate", noisy_nl.to_str().unwrap(), "--json"]),
    );
    assert_eq!(p1["indices"], p2["indices"]);
    assert_ne!(p1["indices"], c["indices"]);
    fails(
        "quad_lin.toml",
        &usv.replace("n_v = 0.0", "n_v = 0.0\nx_uu = -1.0"),
        &["simulate"],
        2,
        "model.params.x_uu: quadratic damping needs nonlinear = true",
    );
    fails(
        "nl_ss.toml",
        "[model]\ndomain = \"discrete\"\nts = 0.1\na = [[0.5]]\nb = [[1.0]]\nc = [[1.0]]\nnonlinear = true\n[simulation]\nt_final = 1\n",
        &["simulate"],
        2,
        "model.nonlinear: unknown key",
    );
}

#[test]
fn every_example_simulates() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples");
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    let mut ran = 0;
    for n in &names {
        let text = std::fs::read_to_string(format!("{dir}/{n}")).unwrap();
        if !text.contains("[simulation]") {
            continue;
        }
        let v = json_of(&["simulate", &format!("examples/{n}"), "--json"]);
        assert!(v["n_steps"].as_u64().unwrap() > 0, "{n}");
        ran += 1;
    }
    assert!(ran >= 7, "{ran} examples simulated: {names:?}");
}

#[test]
fn simulate_with_kinematics() {
    // The nonlinear CyberShip I regulated from ν(0) = [2, 0.5, 1], with and without the
    // kinematics η̇ = R(ψ) ν: the controller reads ν either way, so ν, the controls and
    // every index are the same, and the trace gains x, y, ψ.
    let usv = std::fs::read_to_string(root().join("examples/usv_xg0_dlqr.toml")).unwrap();
    let zoh = "discretize = { ts = 0.1, method = \"zoh\" }\n";
    let nl = usv.replace(zoh, &format!("{zoh}nonlinear = true\n"));
    let kin = usv.replace(zoh, &format!("{zoh}nonlinear = true\nkinematics = true\n"));
    assert!(nl != usv && kin != nl);
    let (fnl, fkin) = (bad("usv_nl.toml", &nl), bad("usv_kin.toml", &kin));
    let a = json_of(&["simulate", fnl.to_str().unwrap(), "--json"]);
    let b = json_of(&["simulate", fkin.to_str().unwrap(), "--json"]);
    assert_eq!(a["indices"], b["indices"]);
    assert_eq!(a["regulation"], b["regulation"]);
    assert_eq!(
        b["regulation"].as_array().unwrap().len(),
        3,
        "η is not regulated"
    );
    let csv = std::env::temp_dir().join(format!("tiller-kin-{}.csv", std::process::id()));
    let r = tiller(&[
        "simulate",
        fkin.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&csv).unwrap();
    let _ = std::fs::remove_file(&csv);
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,y_0,y_1,y_2,u_0,u_1,u_2,x_0,x_1,x_2,x_3,x_4,x_5"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // ψ̇ = r: the heading against the trapezoid of the sampled yaw rate. The Coriolis
    // coupling makes r swing fast (1 to −1 rad/s in 0.3 s, then a decaying oscillation),
    // so on 0.1 s samples the trapezoid is only good to about 1.5e-2 rad; the kinematics
    // themselves are checked to 1e-10 in the library's tests (tests/nonlinear.rs).
    let mut psi = 0.0;
    for w in rows.windows(2) {
        psi += 0.5 * (w[0][9] + w[1][9]) * (w[1][0] - w[0][0]);
        assert!(
            (w[1][12] - psi).abs() < 3e-2,
            "t = {}: ψ {} vs {psi}",
            w[1][0],
            w[1][12]
        );
    }
    let last = rows.last().unwrap();
    assert!(last[12] < -1.0, "the vessel turned: ψ = {}", last[12]);
    // The position moved forward and sideways.
    assert!(last[10] > 1.0 && last[11].abs() > 0.1, "{last:?}");
    // Bad input.
    fails(
        "kin_lin.toml",
        &usv.replace(zoh, &format!("{zoh}kinematics = true\n")),
        &["simulate"],
        2,
        "model.kinematics: needs nonlinear = true",
    );
    fails(
        "kin_x0.toml",
        &kin.replace(
            "initial_state = [2.0, 0.5, 1.0]",
            "initial_state = [2.0, 0.5, 1.0, 0.0]",
        ),
        &["simulate"],
        2,
        "simulation.initial_state: has 4 values, the plant has 3 states and 3 kinematic ones (give 3 or 6)",
    );
    // A full initial state [ν; η] is taken as given: the start position shifts the path.
    let moved = bad(
        "kin_x6.toml",
        &kin.replace(
            "initial_state = [2.0, 0.5, 1.0]",
            "initial_state = [2.0, 0.5, 1.0, 10.0, -5.0, 0.0]",
        ),
    );
    let c = json_of(&["simulate", moved.to_str().unwrap(), "--json"]);
    assert_eq!(a["indices"], c["indices"]);
    // Noise acts on ν (G padded with zero rows for η): the same noisy run either way.
    let noisy = |text: &str, name: &str| {
        let t = format!(
            "{}\n[model.noise]\nw_var = [0.01, 0.01, 0.01]\nv_var = [1e-4, 1e-4, 1e-4]\n",
            text.replace("t_final = 40.0", "t_final = 40.0\nnoise = true\nseed = 3")
        );
        json_of(&["simulate", bad(name, &t).to_str().unwrap(), "--json"])
    };
    let (na, nb) = (
        noisy(&nl, "usv_nl_noise.toml"),
        noisy(&kin, "usv_kin_noise.toml"),
    );
    assert_eq!(na["indices"], nb["indices"]);
    assert_ne!(na["indices"], a["indices"]);
}
