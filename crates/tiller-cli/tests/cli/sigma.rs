//! `tiller sigma`: the singular values of a designed loop or of a model.

use crate::common::{golden, json_of, tiller};

#[test]
fn golden_helicopter_loop() {
    golden(
        "sigma_helicopter_lqg",
        &[
            "sigma",
            "examples/helicopter_lqg.toml",
            "--points",
            "25",
            "--json",
        ],
    );
}

#[test]
fn helicopter_loop_peaks_and_margins() {
    // numpy on a 200 000-point grid of the same loop: Ms = 1.2285073496 at 1.27347 rad/s,
    // Mt = 1.0051206649 at 0.087122 rad/s.
    let v = json_of(&["sigma", "examples/helicopter_lqg.toml", "--json"]);
    let f = |k: &str| v[k].as_f64().unwrap();
    assert!((f("ms") - 1.2285073496).abs() < 1e-8, "{}", v["ms"]);
    assert!((f("w_ms") - 1.27347).abs() < 1e-3);
    assert!((f("mt") - 1.0051206649).abs() < 1e-8);
    assert_eq!(v["stable"], true);
    assert_eq!(v["poles"].as_array().unwrap().len(), 12);
    let alpha = 1.0 / f("ms");
    let gm = v["gain_margin"].as_array().unwrap();
    assert!((gm[0].as_f64().unwrap() - 1.0 / (1.0 + alpha)).abs() < 1e-12);
    assert!((gm[1].as_f64().unwrap() - 1.0 / (1.0 - alpha)).abs() < 1e-12);
    let out = json_of(&[
        "sigma",
        "examples/helicopter_lqg.toml",
        "--at",
        "output",
        "--json",
    ]);
    assert_eq!(out["at"], "output");
    assert!(out["ms"].as_f64().unwrap() > 1.0);
}

#[test]
fn a_model_without_design_gives_its_own_singular_values() {
    let v = json_of(&[
        "sigma",
        "crates/tiller-cli/tests/data/usv_full_continuous.toml",
        "--points",
        "5",
        "--json",
    ]);
    assert_eq!(v["sigma_db"].as_array().unwrap().len(), 3);
    assert!(v.get("ms").is_none());
}

#[test]
fn refusals_say_why() {
    for (args, want) in [
        (
            vec![
                "sigma",
                "crates/tiller-cli/tests/data/kalman_helicopter.toml",
            ],
            "designs an estimator, not a controller",
        ),
        (vec!["sigma", "examples/bench_pid.toml"], "tiller margins"),
        (
            vec!["sigma", "examples/usv_full_dlqr.toml", "--at", "output"],
            "feeds back the whole state",
        ),
        (
            vec!["sigma", "examples/helicopter_lqg.toml", "--at", "middle"],
            "not a break point",
        ),
        (
            vec!["sigma", "examples/helicopter_lqg.toml", "--points", "1"],
            "at least 2 points",
        ),
    ] {
        let r = tiller(&args);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(want), "{args:?}: {}", r.stderr);
        assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
    }
}

#[test]
fn loop_plot_has_three_panels() {
    let dir = std::env::temp_dir().join(format!("tiller-sigma-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("loop.png");
    let r = tiller(&[
        "sigma",
        "examples/helicopter_lqg.toml",
        "--points",
        "100",
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("multiloop margins"), "{}", r.stdout);
    let b = std::fs::read(&png).unwrap();
    assert_eq!(&b[1..4], b"PNG");
    // L, S and T: three 420 px panels and the title.
    assert_eq!(
        u32::from_be_bytes([b[20], b[21], b[22], b[23]]),
        3 * 420 + 40
    );
    let _ = std::fs::remove_dir_all(&dir);
}
