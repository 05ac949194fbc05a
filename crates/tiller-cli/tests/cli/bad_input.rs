//! Bad input of every kind: exit status 2 (or 1 for a numerical failure) and one line naming the file, the key and the index.

use crate::common::*;
use serde_json::Value;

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
    rejects(
        "method.toml",
        &usv.replace("method = \"zoh\"", "method = \"magic\""),
        "model.discretize.method: unknown method \"magic\" (expected one of: zoh, foh, tustin, euler, backward, matched)",
    );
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
    // CAREX 2.5 at ε = 0: a double Hamiltonian eigenvalue at ±i that roundoff moves to
    // −2.3e-8 ± i; refused, not returned.
    fails(
        "carex25.toml",
        "a = [[3, 1], [4, 2]]\nb = [[1], [1]]\nq = [[-11, -5], [-5, -2]]\nr = [1]\n",
        &["care"],
        1,
        "eigenvalues on the imaginary axis",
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
    fails(
        "lqg_qkf.toml",
        &format!(
            "{model}[design]\nkind = \"lqg\"\nq_lq = [1, 1, 1]\nr_lq = [1]\nq_kf = \"cc'\"\nr_kf = [1]\n"
        ),
        &["design"],
        2,
        "design.q_kf: unknown value \"cc'\"",
    );
    fails(
        "lqg_aug.toml",
        &format!(
            "{model}[design]\nkind = \"lqg\"\naugment = \"position\"\nq_lq = [1, 1, 1]\nr_lq = [1]\nr_kf = [1]\n"
        ),
        &["design"],
        2,
        "design.augment: only \"velocity\" is supported",
    );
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
fn input_checks_that_used_to_let_things_through() {
    // `[]` and `[[]]` alike: no states is refused, not taken as an n = 0 model.
    for a in ["[]", "[[]]"] {
        rejects(
            "empty_a.toml",
            &format!("[model]\na = {a}\nb = {a}\nc = {a}\n"),
            "model.a: is empty: a state-space model needs at least one state",
        );
    }
    // A subnormal sample time has lost its precision (1/Ts overflows).
    rejects(
        "subnormal_ts.toml",
        "[model]\ndomain = \"discrete\"\nts = 1e-320\na = [[0.5]]\nb = [[1.0]]\nc = [[1.0]]\n",
        "model.ts: must be a positive sample time, got 1e-320, a subnormal number",
    );
    // JSON duplicates are errors, as in TOML (serde_json's maps kept the last).
    rejects(
        "dup.json",
        r#"{"model": {"a": [[0.5]], "a": [[0.7]], "b": [[1.0]], "c": [[1.0]], "ts": 1}}"#,
        "the key \"a\" is given twice in one object at line 1",
    );
    // R not positive definite names the file key, not the solver's letter.
    let heli = std::fs::read_to_string(root().join("examples/helicopter_lqg.toml")).unwrap();
    let line = heli.lines().find(|l| l.starts_with("r_kf")).unwrap();
    fails(
        "rkf.toml",
        &heli.replace(line, "r_kf = [[-1.0, 0.0], [0.0, 1.0]]"),
        &["design"],
        2,
        "design.r_kf: is not positive definite (smallest eigenvalue -1)",
    );
    // A negative number for a numeric option is a value the library refuses, not a flag.
    for (ts, want) in [
        ("-1", "--ts: must be positive, got -1"),
        ("1e-320", "--ts: must be a positive sample time, got 1e-320"),
    ] {
        let r = tiller(&["c2d", &data("bench_continuous.toml"), "--ts", ts]);
        assert_eq!(r.code, 2, "{}", r.stderr);
        assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
        assert!(
            r.stderr.starts_with(&format!("error: {want}")),
            "{}",
            r.stderr
        );
    }
    // Tiny and huge numbers print in exponent form, not with 300 digits.
    let p = bad(
        "tiny_ts.toml",
        "[model]\ndomain = \"discrete\"\nts = 1e-300\na = [[0.5]]\nb = [[1.0]]\nc = [[1.0]]\n",
    );
    let r = tiller(&["analyze", p.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout.contains("discrete (Ts = 1e-300) model"),
        "{}",
        r.stdout
    );
    // A warning goes to stderr: stdout stays the tables (or the one JSON object).
    let p = bad(
        "asym_q.toml",
        "a = [[0.9, 0.1], [0.0, 0.8]]\nb = [[0.0], [1.0]]\nq = [[1, 0.2], [0, 1]]\nr = [1]\n",
    );
    for args in [vec!["dare"], vec!["dare", "--json"]] {
        let mut a = args.clone();
        a.insert(1, p.to_str().unwrap());
        let r = tiller(&a);
        assert_eq!(r.code, 0, "{}", r.stderr);
        assert!(!r.stdout.contains("warning:"), "{}", r.stdout);
        assert!(
            r.stderr.starts_with("warning: Q was not symmetric"),
            "{}",
            r.stderr
        );
    }
}

#[test]
fn resource_caps_answer_before_any_work() {
    // Each of these used to abort on allocation or run for minutes; now each is an
    // exit 2 at once, naming the key and the cap (docs/cli.md, "Limits").
    let heli = std::fs::read_to_string(root().join("examples/helicopter_lqg.toml")).unwrap();
    let noisy = heli.replace("[simulation]\n", "[simulation]\nnoise = true\n");
    fails(
        "runs.toml",
        &noisy.replace("[simulation]\n", "[simulation]\nruns = 1e9\n"),
        &["simulate"],
        2,
        "simulation.runs: 1000000000 runs is more than the 100000 allowed",
    );
    fails(
        "runs_total.toml",
        &noisy
            .replace("[simulation]\n", "[simulation]\nruns = 90000\n")
            .replace("t_final = 150.0", "t_final = 1500.0"),
        &["simulate"],
        2,
        "simulation.runs: 90000 runs of 30000 samples is 2.7e9 samples, more than the 1e9 allowed",
    );
    let ship =
        std::fs::read_to_string(root().join("examples/usv_xg0_dlqr_nonlinear.toml")).unwrap();
    fails(
        "substeps.toml",
        &ship.replace("[simulation]\n", "[simulation]\nsubsteps = 1e9\n"),
        &["simulate"],
        2,
        "simulation.substeps: 1000000000 RK4 steps per sample is more than the 10000 allowed",
    );
    let fopdt = std::fs::read_to_string(root().join("examples/bench_fopdt_step.toml")).unwrap();
    fails(
        "long_delay.toml",
        &fopdt.replace("l = 1.1224", "l = 1e6"),
        &["simulate"],
        2,
        "model.params.l: a dead time of 1000000 s is 100000000 samples of Ts = 0.01 s, more than the 10000000 a delay line may hold",
    );
    // A 501-state model is refused at its `a`, before any O(n³) work.
    let n = 501;
    let row = |i: usize| {
        let r: Vec<&str> = (0..n).map(|j| if i == j { "-1" } else { "0" }).collect();
        format!("[{}]", r.join(","))
    };
    let a: Vec<String> = (0..n).map(row).collect();
    let b = vec!["[1]"; n].join(",");
    rejects(
        "big.toml",
        &format!("[model]\na = [{}]\nb = [{b}]\n", a.join(",")),
        "model.a: 501 states is more than the 500 allowed",
    );
    // A file that never ends is read no further than the cap.
    if std::path::Path::new("/dev/zero").exists() {
        let r = tiller(&["analyze", "/dev/zero"]);
        assert_eq!(r.code, 2);
        assert_eq!(
            r.stderr.trim(),
            "error: /dev/zero: is larger than the 16 MB an input file may hold"
        );
    }
}
