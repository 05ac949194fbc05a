//! `tiller tune`: the bench thesis's rule tables and grid search from files.

use crate::common::*;

const BENCH: &str = "examples/bench_pid.toml";

#[test]
fn golden_tune_bench() {
    golden("tune_bench_zn", &["tune", BENCH, "--json"]);
    golden(
        "tune_bench_grid",
        &["tune", &data("bench_grid.toml"), "--json"],
    );
}

#[test]
fn rule_tables_reproduce_tables_9_and_13_with_q_and_closed_loops() {
    let v = json_of(&["tune", BENCH, "--json"]);
    assert_eq!(v["method"], "zn");
    let num = |x: &serde_json::Value| x.as_f64().unwrap();
    assert!((num(&v["pid"]["kc"]) - 6.2843).abs() < 5e-4);
    assert!((num(&v["pi"]["ti"]) - 3.7413).abs() < 5e-4);
    assert!(v["p"]["ti"].is_null() && v["pi"]["td"].is_null());
    // Table 12: overshoot 13.42 %, settling 6.7 s; the q's at the model's Ts = 0.01 s.
    let cl = &v["pid"]["closed_loop"];
    assert!((num(&cl["overshoot"]) - 13.42).abs() < 0.2);
    assert!((num(&cl["settling_time"]) - 6.7).abs() < 0.1);
    assert_eq!(v["ts"], 0.01);
    assert_eq!(v["q"]["pid"].as_array().unwrap().len(), 3);
    assert_eq!(v["q"]["p"][2], 0.0);
    // --method overrides tuning; cohen-coon is accepted for cc.
    let c = json_of(&["tune", BENCH, "--method", "cc-thesis", "--json"]);
    assert!((num(&c["pid"]["kc"]) - 7.4628).abs() < 5e-4);
    // Its PI (the thesis's Ti formula) closes an unstable loop: said, exit 0.
    assert_eq!(c["pi"]["closed_loop"]["stable"], false);
    assert!(
        c["warnings"][0]
            .as_str()
            .unwrap()
            .contains("PI loop is unstable")
    );
    let cc = json_of(&["tune", BENCH, "--method", "cohen-coon", "--json"]);
    assert_eq!(cc["method"], "cc");
    // The closed-loop rule from the exact delay's ultimate gain and period.
    let z = json_of(&["tune", BENCH, "--method", "zn-closed", "--json"]);
    let (ku, pu) = (num(&z["ultimate"]["ku"]), num(&z["ultimate"]["pu"]));
    assert!((ku - 9.253699).abs() < 1e-6 && (pu - 4.049751).abs() < 1e-6);
    assert!((num(&z["pid"]["td"]) - pu / 8.0).abs() < 1e-12);
    // SIMC and AMIGO have no P row.
    let s = json_of(&["tune", BENCH, "--method", "simc", "--json"]);
    assert!(s["p"].is_null() && s["pid"].is_null() && s["pi"]["kc"].is_number());
    let text = tiller(&["tune", BENCH]);
    assert_eq!(text.code, 0);
    assert!(text.stdout.contains("PID") && text.stdout.contains("q0, q1, q2"));
}

#[test]
fn grid_search_contains_both_thesis_controllers() {
    let v = json_of(&["tune", &data("bench_grid.toml"), "--json"]);
    assert_eq!(v["points"], 176);
    let sols = v["solutions"].as_array().unwrap();
    for (k, a) in [(1.6, 1.3), (2.6, 1.2)] {
        assert!(
            sols.iter()
                .any(|p| (p["k"].as_f64().unwrap() - k).abs() < 1e-9
                    && (p["a"].as_f64().unwrap() - a).abs() < 1e-9),
            "K = {k}, a = {a}"
        );
    }
    assert!(v["best"]["iae"].is_number() && v["nearest"].is_null());
    // Specs nothing meets: empty solutions, the nearest miss, exit 0.
    let text = std::fs::read_to_string(root().join(data("bench_grid.toml")))
        .unwrap()
        .replace("max_overshoot = 30.0", "max_overshoot = 0.1");
    let p = bad("tune-grid-none.toml", &text);
    let v = json_of(&["tune", p.to_str().unwrap(), "--json"]);
    assert!(v["solutions"].as_array().unwrap().is_empty());
    assert!(v["best"].is_null() && v["nearest"]["k"].is_number());
}

#[test]
fn bad_pid_files_name_the_key() {
    let base = "[design]\nkind = \"pid\"\ntuning = \"zn\"\nfopdt = { k = 1.0, t = 2.0, l = 0.5 }\n";
    let run = |name: &str, text: &str, want: &str| fails(name, text, &["tune"], 2, want);
    run(
        "tune-l0.toml",
        &base.replace("l = 0.5", "l = 0.0"),
        "design.fopdt.l: must be > 0",
    );
    run(
        "tune-method.toml",
        &base.replace("\"zn\"", "\"zn-open\""),
        "design.tuning: unknown tuning method \"zn-open\"",
    );
    run(
        "tune-nofopdt.toml",
        "[design]\nkind = \"pid\"\ntuning = \"zn\"\n",
        "design.fopdt: missing",
    );
    run(
        "tune-kind.toml",
        &base.replace("\"pid\"", "\"dlqr\""),
        "design.kind: tiller tune needs kind = \"pid\"",
    );
    run(
        "tune-key.toml",
        &format!("{base}ms_maxx = 0.5\n"),
        "design.ms_maxx: unknown key",
    );
    run(
        "tune-wc-rule.toml",
        &format!("{base}wc = 0.5\n"),
        "design.wc: is a loop-shaping key",
    );
    let shape =
        "[design]\nkind = \"pid\"\ntuning = \"loopshape\"\nfopdt = { k = 1.0, t = 2.0, l = 0.5 }\n";
    run(
        "tune-pm.toml",
        &format!("{shape}pm = 190\n"),
        "design.pm: must be a phase margin in (0, 180)",
    );
    run(
        "tune-wc.toml",
        &format!("{shape}wc = -1\n"),
        "design.wc: must be a crossover frequency > 0",
    );
    run(
        "tune-noplant.toml",
        "[design]\nkind = \"pid\"\ntuning = \"loopshape\"\n",
        "design.fopdt: missing: this tuning needs a plant",
    );
    let grid = "[design]\nkind = \"pid\"\ntuning = \"grid\"\nfopdt = { k = 1.0, t = 2.0, l = 0.5 }\n[design.grid]\nk = { from = 1.0, to = 2.0, step = 0.0 }\na = { from = 1.0, to = 2.0, step = 0.5 }\n";
    run("tune-step.toml", grid, "design.grid.k.step: must be > 0");
    run(
        "tune-to.toml",
        &grid.replace("to = 2.0, step = 0.0", "to = 0.5, step = 0.1"),
        "design.grid.k.to: is below from",
    );
    run(
        "tune-rule-grid.toml",
        &format!("{base}criterion = \"iae\"\n"),
        "design.criterion: is a grid-search key",
    );
    // An unknown --method is a usage error.
    let p = bad("tune-ok.toml", base);
    let r = tiller(&["tune", p.to_str().unwrap(), "--method", "pidtune"]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr
            .contains("--method: unknown tuning method \"pidtune\""),
        "{}",
        r.stderr
    );
}

#[test]
fn damping_tuning_places_the_pi_poles_at_the_overshoots_zeta() {
    // The USV's decoupled yaw loop q22 = 1/(1.98 s + 1), Ti = 0.85 s, zeta of 3.94 %.
    let text = "[design]\nkind = \"pid\"\ntuning = \"damping\"\nfopdt = { k = 1.0, t = 1.98 }\novershoot = 3.94\nti = 0.85\n";
    let p = bad("tune-damping.toml", text);
    let ps = p.to_str().unwrap();
    let v = json_of(&["tune", ps, "--json"]);
    let zeta = v["zeta"].as_f64().unwrap();
    assert!((zeta - 0.7173).abs() < 1e-4, "{zeta}");
    let (re, im) = (
        v["poles"][0][0].as_f64().unwrap(),
        v["poles"][0][1].as_f64().unwrap(),
    );
    assert!((-re / re.hypot(im) - zeta).abs() < 1e-9);
    assert!(v["pi"]["td"].is_null() && v["ki"].is_number());
    // --overshoot and --ti override the file; an unreachable zeta names ti.
    let o = json_of(&["tune", ps, "--overshoot", "2", "--ti", "0.5", "--json"]);
    assert!(o["zeta"].as_f64().unwrap() > zeta);
    fails(
        "tune-damping-far.toml",
        &text.replace("ti = 0.85", "ti = 3.0"),
        &["tune"],
        2,
        "design.ti: ti = 3: needs Ti <= zeta^2 T",
    );
    fails(
        "tune-damping-noos.toml",
        &text.replace("overshoot = 3.94\n", ""),
        &["tune"],
        2,
        "design.overshoot: missing",
    );
}

#[test]
fn loopshape_reproduces_matlab_pidtune() {
    let v = json_of(&["tune", &data("loopshape_third_order.toml"), "--json"]);
    assert_eq!(v["method"], "loopshape");
    assert!(v["fopdt"].is_null() && v["p"].is_null());
    let num = |x: &serde_json::Value| x.as_f64().unwrap();
    let pi = &v["pi"];
    assert!((num(&pi["kp"]) - 1.14).abs() < 0.005);
    assert!((num(&pi["ki"]) - 0.454).abs() < 0.0005);
    assert!((num(&pi["wc"]) - 0.5205).abs() < 1e-9 && (num(&pi["pm"]) - 60.0).abs() < 1e-9);
    assert!(num(&pi["gm_db"]) > 6.0 && num(&pi["ms"]) > 1.0);
    assert!(pi["closed_loop"]["overshoot"].is_number());
    let pid = &v["pid"];
    assert!((num(&pid["td"]) * 4.0 - num(&pid["ti"])).abs() < 1e-12);
    // The FOPDT of the bench with its exact delay, at the default crossovers; the q's at
    // the model's Ts.
    let v = json_of(&["tune", BENCH, "--method", "loopshape", "--json"]);
    assert!((num(&v["pi"]["pm"]) - 60.0).abs() < 1e-9);
    assert_eq!(v["q"]["pi"].as_array().unwrap().len(), 3);
    // IMC with lambda = L on the bench: PI Kc = T/(2KL), Ti = T.
    let v = json_of(&["tune", BENCH, "--method", "imc", "--json"]);
    let want = 3.7412 / (2.0 * 0.6365 * 1.1224);
    assert!((num(&v["pi"]["kc"]) - want).abs() < 1e-12);
    assert_eq!(num(&v["pi"]["ti"]), 3.7412);
}

#[test]
fn rules_on_a_fopdt_fitted_to_the_model() {
    let v = json_of(&["tune", &data("pid_from_model.toml"), "--json"]);
    assert_eq!(v["fopdt_from"], "model");
    let num = |x: &serde_json::Value| x.as_f64().unwrap();
    assert!((num(&v["fopdt"]["k"]) - 2.0).abs() < 1e-12);
    assert!((num(&v["fopdt"]["t"]) - 12.9155).abs() < 2e-3);
    assert!((num(&v["fopdt"]["l"]) - 0.6429).abs() < 2e-3);
    // Ziegler-Nichols P: Kc = T/(K L).
    let kc = num(&v["fopdt"]["t"]) / (2.0 * num(&v["fopdt"]["l"]));
    assert!((num(&v["p"]["kc"]) - kc).abs() < 1e-9);
    // The bench gives its fopdt: that one is used.
    assert_eq!(json_of(&["tune", BENCH, "--json"])["fopdt_from"], "design");
    fails(
        "tune-osc.toml",
        "[model]\nnum = [1.0]\nden = [1.0, 0.2, 1.0]\n[design]\nkind = \"pid\"\ntuning = \"zn\"\n",
        &["tune"],
        2,
        "model: no dominant real pole: the slowest poles are the complex pair -0.100000 ± 0.994987i",
    );
}

#[test]
fn robust_tuning_keeps_ms_within_the_bound() {
    let dir = std::env::temp_dir().join(format!("tiller-robust-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("robust.toml");
    std::fs::write(
        &f,
        "[design]\nkind = \"pid\"\ntuning = \"robust\"\nms_max = 1.5\nfopdt = { k = 1.0, t = 1.0, l = 0.5 }\n[simulation]\nts = 0.01\nt_final = 15.0\n",
    )
    .unwrap();
    let v = json_of(&["tune", f.to_str().unwrap(), "--json"]);
    let num = |x: &serde_json::Value| x.as_f64().unwrap();
    assert_eq!(v["method"], "robust");
    assert_eq!(num(&v["ms_max"]), 1.5);
    for row in ["pi", "pid"] {
        let r = &v[row];
        assert!(num(&r["ms"]) <= 1.5 + 1e-12, "{row}: {r}");
        assert!(
            num(&r["iae_load"]) <= num(&r["seed_iae_load"]),
            "{row}: {r}"
        );
        assert!(r["closed_loop"]["overshoot"].is_number());
    }
    assert!(v["p"].is_null() && v["q"].is_null());
    // A bound at or below 1 is refused with its key.
    std::fs::write(
        &f,
        "[design]\nkind = \"pid\"\ntuning = \"robust\"\nms_max = 1.0\nfopdt = { k = 1.0, t = 1.0, l = 0.5 }\n",
    )
    .unwrap();
    let r = tiller(&["tune", f.to_str().unwrap()]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr
            .contains("design.ms_max: must be a bound on Ms above 1"),
        "{}",
        r.stderr
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ogata_grid_and_the_optimiser() {
    // The Ogata listing: the same 11 feasible (K, a) as scipy.signal.step on each closed
    // loop (sampled at 1 ms over 20 s), the best by IAE K = 5, a = 0.8 (14.853 %, 2.219 s).
    golden(
        "tune_ogata_grid",
        &["tune", &data("ogata_grid.toml"), "--json"],
    );
    let v = json_of(&["tune", &data("ogata_grid.toml"), "--json"]);
    let num = |x: &serde_json::Value| x.as_f64().unwrap();
    let got: Vec<(f64, f64)> = v["solutions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (num(&p["k"]), num(&p["a"])))
        .collect();
    let want = [
        (3.0, 1.0),
        (3.2, 0.9),
        (3.4, 0.9),
        (3.6, 0.9),
        (3.8, 0.9),
        (4.0, 0.9),
        (4.2, 0.8),
        (4.4, 0.8),
        (4.6, 0.8),
        (4.8, 0.8),
        (5.0, 0.8),
    ];
    assert_eq!(got.len(), want.len(), "{got:?}");
    for (g, w) in got.iter().zip(&want) {
        assert!(
            (g.0 - w.0).abs() < 1e-9 && (g.1 - w.1).abs() < 1e-9,
            "{got:?}"
        );
    }
    let best = &v["best"];
    assert!((num(&best["overshoot"]) - 14.853).abs() < 0.01);
    assert!((num(&best["settling_time"]) - 2.219).abs() < 0.01);
    // The optimiser from the grid's best: still within the specs, no worse by IAE.
    let o = json_of(&[
        "tune",
        &data("ogata_grid.toml"),
        "--method",
        "optimize",
        "--json",
    ]);
    assert_eq!(o["start"]["from"], "grid");
    let ob = &o["best"];
    assert!(num(&ob["iae"]) <= num(&best["iae"]));
    assert!(num(&ob["overshoot"]) <= 15.0 && num(&ob["overshoot"]) >= 10.0);
    assert!(num(&ob["settling_time"]) <= 3.0);
    assert_eq!(o["solutions"].as_array().unwrap().len(), 1);
}

#[test]
fn general_pid_grid_and_its_errors() {
    let base = "[design]\nkind = \"pid\"\ntuning = \"grid\"\nstructure = \"pid\"\nfopdt = { k = 1.0, t = 1.0, l = 0.5 }\n[design.grid]\nkc = { from = 0.5, to = 1.5, step = 0.5 }\nti = { from = 0.8, to = 1.2, step = 0.4 }\ntd = { from = 0.0, to = 0.2, step = 0.2 }\n[design.specs]\nmax_overshoot = 20.0\n[simulation]\nts = 0.01\n";
    let p = bad("tune-pidgrid.toml", base);
    let v = json_of(&["tune", p.to_str().unwrap(), "--json"]);
    assert_eq!(v["structure"], "pid");
    assert_eq!(v["points"], 12);
    let b = &v["best"];
    assert!(b["kc"].is_number() && b["k"].is_null());
    assert!(b["overshoot"].as_f64().unwrap() <= 20.0);
    let run = |name: &str, text: &str, want: &str| fails(name, text, &["tune"], 2, want);
    run(
        "tune-ti0.toml",
        &base.replace("ti = { from = 0.8", "ti = { from = 0.0"),
        "design.grid.ti.from: must be > 0",
    );
    run(
        "tune-structure.toml",
        &base.replace("structure = \"pid\"", "structure = \"pi\""),
        "design.structure: unknown \"pi\"",
    );
    run(
        "tune-pidgrid-ka.toml",
        &base.replace("kc = {", "k = {"),
        "design.grid.k: unknown key",
    );
}

#[test]
fn design_and_check_accept_pid_files() {
    // `tiller design` on kind = "pid" reports the tuning, as `tiller tune` does.
    let d = json_of(&["design", BENCH, "--json"]);
    let t = json_of(&["tune", BENCH, "--json"]);
    assert_eq!(d, t);
    // `tiller check` holds Tables 9 and 13 (L = 0.3 T) to the file's tolerance through
    // [expected.map] (zn_03 -> zn, cc_03 -> cc_thesis); the L = 0.4 T ones stay unchecked.
    let r = tiller(&["check", BENCH, "--json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let with = |status: &str| -> Vec<String> {
        v["results"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|r| r["status"] == status)
            .map(|r| r["key"].as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(with("match"), vec!["cc_03", "zn_03"]);
    assert_eq!(v["matched"], 2);
    assert!(v["missed"].as_array().unwrap().is_empty());
    let unchecked = with("unchecked");
    assert!(unchecked.contains(&"zn_04".to_string()));
}

#[test]
fn exact_delay_evaluation_from_the_file() {
    let base = "[design]\nkind = \"pid\"\ntuning = \"zn\"\ndelay = \"exact\"\nfopdt = { k = 0.6365, t = 3.7412, l = 1.1224 }\n";
    let p = bad("tune-exact.toml", base);
    let v = json_of(&["tune", p.to_str().unwrap(), "--json"]);
    assert_eq!(v["evaluation"]["delay"], "exact");
    assert_eq!(v["pid"]["closed_loop"]["stable"], true);
    // The Padé default reports itself too.
    assert_eq!(
        json_of(&["tune", BENCH, "--json"])["evaluation"]["delay"],
        "pade"
    );
    fails(
        "tune-delay.toml",
        &base.replace("\"exact\"", "\"true\""),
        &["tune"],
        2,
        "design.delay: unknown \"true\" (one of: pade, exact)",
    );
}
