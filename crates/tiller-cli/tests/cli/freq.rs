//! `tiller bode` and `tiller margins`.

use crate::common::{golden, tiller};
use serde_json::Value;

#[test]
fn golden_margins() {
    golden(
        "margins_loop_fopdt",
        &[
            "margins",
            "crates/tiller-cli/tests/data/loop_fopdt.toml",
            "--json",
        ],
    );
    golden(
        "margins_loop_third_order",
        &[
            "margins",
            "crates/tiller-cli/tests/data/loop_third_order.toml",
            "--json",
        ],
    );
}

#[test]
fn margins_closed_form_and_nulls() {
    let r = tiller(&[
        "margins",
        "crates/tiller-cli/tests/data/loop_third_order.toml",
        "--json",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert!((v["gm_db"].as_f64().unwrap() - 20.0 * 4f64.log10()).abs() < 1e-10);
    assert!((v["wcg"].as_f64().unwrap() - 3f64.sqrt()).abs() < 1e-12);
    assert_eq!(v["stable"], Value::Bool(true));
    // The bench's plant alone never reaches 0 dB: no phase margin, null rather than 0.
    let r = tiller(&["margins", "examples/bench_pid.toml", "--json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert!(v["pm_deg"].is_null() && v["wcp"].is_null() && v["dm"].is_null());
    // Its phase reaches −180° only at the Nyquist frequency π/Ts.
    assert!((v["wcg"].as_f64().unwrap() - std::f64::consts::PI / 0.01).abs() < 1e-9);
}

#[test]
fn bode_shapes() {
    let r = tiller(&[
        "bode",
        "crates/tiller-cli/tests/data/loop_fopdt.toml",
        "--points",
        "50",
        "--json",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    let w = v["w"].as_array().unwrap();
    assert_eq!(w.len(), 50);
    // SISO: flat arrays; the phase is −atan ω − ω in degrees (the delay exactly).
    let ph = v["phase_deg"].as_array().unwrap();
    for (x, p) in w.iter().zip(ph) {
        let x = x.as_f64().unwrap();
        assert!((p.as_f64().unwrap() + (x.atan() + x).to_degrees()).abs() < 1e-9);
    }
    // MIMO: outputs × inputs × points, and the singular values.
    let r = tiller(&[
        "bode",
        "examples/helicopter_lqg.toml",
        "--points",
        "20",
        "--json",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    let mag = v["mag_db"].as_array().unwrap();
    assert_eq!(mag.len(), 2);
    assert_eq!(mag[0].as_array().unwrap().len(), 2);
    assert_eq!(mag[0][0].as_array().unwrap().len(), 20);
    assert_eq!(v["sigma_db"].as_array().unwrap().len(), 2);
    // The automatic range of a discrete model ends at π/Ts.
    let last = v["w"].as_array().unwrap().last().unwrap().as_f64().unwrap();
    assert!((last - std::f64::consts::PI / 0.05).abs() < 1e-9);
}

#[test]
fn bode_plot_is_written() {
    let dir = std::env::temp_dir().join(format!("tiller-bode-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("bode.png");
    let r = tiller(&[
        "bode",
        "crates/tiller-cli/tests/data/loop_third_order.toml",
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("gain margin 12.0412 dB"), "{}", r.stdout);
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    // A MIMO model's figure has the singular-value panel: a taller image (880 px).
    let mimo = dir.join("heli.png");
    let r = tiller(&[
        "bode",
        "examples/helicopter_lqg.toml",
        "--plot",
        mimo.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let b = std::fs::read(&mimo).unwrap();
    let height = u32::from_be_bytes([b[20], b[21], b[22], b[23]]);
    assert_eq!(height, 880);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_frequency_input() {
    let f = "crates/tiller-cli/tests/data/loop_third_order.toml";
    for (args, needle) in [
        (vec!["bode", f, "--points", "1"], "--points"),
        (vec!["bode", f, "--wmin", "10", "--wmax", "1"], "--wmin"),
        (vec!["bode", f, "--wmin", "-1"], "--wmin"),
        (vec!["bode", f, "--plot", "x.jpg"], "--plot"),
        (vec!["margins", "examples/helicopter_lqg.toml"], "SISO"),
    ] {
        let r = tiller(&args);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(needle), "{args:?}: {}", r.stderr);
        assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
    }
}

#[test]
fn decouple_the_usv_pair() {
    let f = "crates/tiller-cli/tests/data/usv_full_continuous.toml";
    golden(
        "decouple_usv_simplified",
        &[
            "decouple",
            f,
            "--outputs",
            "2,3",
            "--inputs",
            "2,3",
            "--json",
        ],
    );
    let r = tiller(&[
        "decouple",
        f,
        "--outputs",
        "2,3",
        "--inputs",
        "2,3",
        "--json",
    ]);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["outputs"], serde_json::json!(["v", "r"]));
    // q11 = 1/(35.2 s + 6) in monic form: 0.028409/(s + 0.170455).
    let num = v["q"]["num"][0][0][0].as_f64().unwrap();
    let den = v["q"]["den"][0][0].as_array().unwrap();
    assert!(
        (num - 1.0 / 35.2).abs() < 1e-12 && (den[1].as_f64().unwrap() - 6.0 / 35.2).abs() < 1e-12
    );
    assert!(v["feedback"].is_null());
    let r = tiller(&[
        "decouple",
        f,
        "--outputs",
        "2,3",
        "--inputs",
        "2,3",
        "--method",
        "inverted",
        "--json",
    ]);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert!(v["feedback"]["d12"]["num"].is_array());
    for (args, needle) in [
        (vec!["decouple", f], "model: is 3x3"),
        (
            vec!["decouple", f, "--outputs", "2,2", "--inputs", "2,3"],
            "--outputs",
        ),
        (
            vec!["decouple", f, "--outputs", "2,4", "--inputs", "2,3"],
            "within 1..=3",
        ),
        (vec!["decouple", f, "--outputs", "2,3"], "go together"),
        (vec!["decouple", f, "--method", "full"], "--method"),
    ] {
        let r = tiller(&args);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(needle), "{args:?}: {}", r.stderr);
    }
}

#[test]
fn rlocus_and_margin_plots() {
    let dir = std::env::temp_dir().join(format!("tiller-rlocus-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("l.toml");
    std::fs::write(&f, "[model]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\n").unwrap();
    let png = dir.join("rl.png");
    let r = tiller(&[
        "rlocus",
        f.to_str().unwrap(),
        "--points",
        "200",
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout.contains("becomes unstable between"),
        "{}",
        r.stdout
    );
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    let r = tiller(&["rlocus", f.to_str().unwrap(), "--points", "50", "--json"]);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["gains"].as_array().unwrap().len(), 50);
    assert_eq!(v["poles"][0].as_array().unwrap().len(), 3);
    let svg = dir.join("m.svg");
    let r = tiller(&[
        "margins",
        "crates/tiller-cli/tests/data/loop_fopdt.toml",
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("Nyquist"));
    let r = tiller(&["rlocus", "crates/tiller-cli/tests/data/loop_fopdt.toml"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("pade"), "{}", r.stderr);
    let _ = std::fs::remove_dir_all(&dir);
}
