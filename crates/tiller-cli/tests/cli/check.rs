//! `tiller check`: the published numbers of the examples held to `[expected]`.

use crate::common::*;
use serde_json::Value;
use std::path::Path;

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
