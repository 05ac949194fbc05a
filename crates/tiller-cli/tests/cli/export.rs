//! `tiller export`: the generated C compiles with `gcc -std=c99 -O2 -Wall -Wextra -Werror
//! -pedantic` and, driven with the measurements and references of `tiller simulate
//! --type T --csv`, returns its controls bit for bit at every sample (so, closed on the
//! plant, it runs the same trajectory); two prefixed controllers link into one program;
//! the generated Rust module (the embedded-Rust example's, checked in and compiled here)
//! equals the simulation too.

use crate::common::{STRICT_C, export_c, root, run_ok, scratch, tiller};

/// gcc with `args` in `dir`.
fn gcc(dir: &Path, args: &[&str]) {
    run_ok(Command::new("gcc").args(args).current_dir(dir));
}
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

/// The CSV of `simulate --type ty` as columns of f64 (Rust's shortest round-trip text
/// parses back to the very values).
fn simulate_csv(file: &str, ty: &str, dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let csv = dir.join("sim.csv");
    let r = tiller(&[
        "simulate",
        file,
        "--type",
        ty,
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (head, rows)
}

fn col(head: &[String], prefix: &str, n: usize) -> Vec<usize> {
    (0..n)
        .map(|i| {
            head.iter()
                .position(|h| *h == format!("{prefix}{i}"))
                .unwrap_or_else(|| panic!("no column {prefix}{i}"))
        })
        .collect()
}

const DRIVER: &str = r#"#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdint.h>
#include "tiller_controller.h"

/* Reads lines of NY + NR numbers as hexadecimal bit patterns, prints the NU controls'. */
static int get(tiller_real_t *v)
{
    char hex[40];
    if (scanf("%39s", hex) != 1) {
        return 0;
    }
    if (sizeof(tiller_real_t) == 8) {
        uint64_t b = strtoull(hex, NULL, 16);
        memcpy(v, &b, 8);
    } else {
        uint32_t b = (uint32_t)strtoul(hex, NULL, 16);
        memcpy(v, &b, 4);
    }
    return 1;
}

int main(void)
{
    tiller_ctrl_t c;
    tiller_real_t y[TILLER_NY], r[TILLER_NR > 0 ? TILLER_NR : 1], u[TILLER_NU];
    int i;
    tiller_init(&c);
    for (;;) {
        for (i = 0; i < TILLER_NY; i++) {
            if (!get(&y[i])) {
                return 0;
            }
        }
        for (i = 0; i < TILLER_NR; i++) {
            if (!get(&r[i])) {
                return 1;
            }
        }
        tiller_step(&c, y, r, u);
        for (i = 0; i < TILLER_NU; i++) {
            if (sizeof(tiller_real_t) == 8) {
                uint64_t b;
                memcpy(&b, &u[i], 8);
                printf("%016llx ", (unsigned long long)b);
            } else {
                uint32_t b;
                memcpy(&b, &u[i], 4);
                printf("%08lx ", (unsigned long)b);
            }
        }
        printf("\n");
    }
}
"#;

/// Exports `file` in `ty`, compiles it strictly with the driver, feeds it the simulation's
/// measurements (the state columns for state feedback, DLQT-I and LQI, else y) and
/// references, and compares every control bit for bit.
fn c_equals_simulate(file: &str, ty: &str, measures_state: bool) {
    let dir = scratch(&format!("export-{}-{ty}", file.replace(['/', '.'], "_")));
    let r = tiller(&[
        "export",
        file,
        "--lang",
        "c",
        "--type",
        ty,
        "--out",
        dir.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["files"].as_array().unwrap().len(), 2);
    let header = std::fs::read_to_string(dir.join("tiller_controller.h")).unwrap();
    let define = |name: &str| -> usize {
        let l = header
            .lines()
            .find(|l| l.starts_with(&format!("#define {name} ")))
            .unwrap();
        l.rsplit(' ').next().unwrap().parse().unwrap()
    };
    let (ny, nr, nu) = (
        define("TILLER_NY"),
        define("TILLER_NR"),
        define("TILLER_NU"),
    );
    std::fs::write(dir.join("driver.c"), DRIVER).unwrap();
    let mut strict = STRICT_C.to_vec();
    strict.push("tiller_controller.c");
    gcc(&dir, &strict);
    gcc(&dir, &["-O2", "-c", "driver.c"]);
    gcc(
        &dir,
        &["driver.o", "tiller_controller.o", "-o", "driver", "-lm"],
    );

    let (head, rows) = simulate_csv(file, ty, &dir);
    let ycols = col(&head, if measures_state { "x_" } else { "y_" }, ny);
    let rcols = col(&head, "r_", nr);
    let ucols = col(&head, "u_", nu);
    let bits = |v: f64| -> String {
        if ty == "f64" {
            format!("{:016x}", v.to_bits())
        } else {
            format!("{:08x}", (v as f32).to_bits())
        }
    };
    let mut input = String::new();
    for row in &rows {
        for &j in ycols.iter().chain(&rcols) {
            input.push_str(&bits(row[j]));
            input.push(' ');
        }
        input.push('\n');
    }
    let mut child = Command::new(dir.join("driver"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    // Fed from a thread: the driver's replies would fill their pipe while this one
    // still writes.
    let mut stdin = child.stdin.take().unwrap();
    let feeder = std::thread::spawn(move || stdin.write_all(input.as_bytes()).unwrap());
    let out = child.wait_with_output().unwrap();
    feeder.join().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let got: Vec<&str> = text.lines().collect();
    assert_eq!(got.len(), rows.len());
    for (k, (line, row)) in got.iter().zip(&rows).enumerate() {
        let want: Vec<String> = ucols.iter().map(|&j| bits(row[j])).collect();
        let have: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(have, want, "{file} ({ty}): the controls at sample {k}");
    }
}

#[test]
fn exported_c_is_the_simulation_bit_for_bit() {
    for ty in ["f64", "f32"] {
        c_equals_simulate("examples/helicopter_lqg.toml", ty, false);
        c_equals_simulate(
            "crates/tiller-cli/tests/data/lqg_first_order.toml",
            ty,
            false,
        );
        c_equals_simulate("crates/tiller-cli/tests/data/lqg_chain15.toml", ty, false);
        c_equals_simulate("examples/usv_xg0_dlqt.toml", ty, true);
        c_equals_simulate("examples/usv_xg0_dlqr.toml", ty, true);
        c_equals_simulate("examples/usv_full_dlqt.toml", ty, true);
        // The bench's Ziegler-Nichols PID (the case file's tuning, no [simulation]: a unit
        // step over 30 s).
        c_equals_simulate("examples/bench_pid.toml", ty, false);
        // Five states: the dot products' four partial sums and their remainder.
        c_equals_simulate(
            "crates/tiller-cli/tests/data/dlqr_five_states.toml",
            ty,
            true,
        );
        c_equals_simulate(
            "crates/tiller-cli/tests/data/lqi_bench_discrete.toml",
            ty,
            true,
        );
    }
}

#[test]
fn two_prefixed_controllers_share_one_program() {
    let dir = scratch("export-prefix");
    for (file, prefix) in [
        ("examples/helicopter_lqg.toml", "heli"),
        ("examples/usv_xg0_dlqt.toml", "usv"),
    ] {
        export_c(file, "f32", &dir, Some(prefix));
        let mut strict = STRICT_C.to_vec();
        let src = format!("{prefix}.c");
        strict.push(&src);
        gcc(&dir, &strict);
    }
    let h = std::fs::read_to_string(dir.join("usv.h")).unwrap();
    assert!(h.contains("#define USV_NU 3") && h.contains("void usv_step(usv_ctrl_t *c"));
    assert!(!h.contains("tiller_") && !h.contains("TILLER_"));
    std::fs::write(
        dir.join("both.c"),
        "#include \"heli.h\"\n#include \"usv.h\"\n\
         int main(void) {\n  heli_ctrl_t a; usv_ctrl_t b;\n\
         heli_real_t y[HELI_NY] = {0}, r[HELI_NR] = {0}, u[HELI_NU];\n\
         usv_real_t x[USV_NY] = {0}, q[USV_NR] = {0}, v[USV_NU];\n\
         heli_init(&a); usv_init(&b);\n  heli_step(&a, y, r, u); usv_step(&b, x, q, v);\n\
         return (u[0] == 0 && v[0] == 0) ? 0 : 1;\n}\n",
    )
    .unwrap();
    gcc(&dir, &["-std=c99", "-Wall", "-Werror", "-c", "both.c"]);
    gcc(&dir, &["both.o", "heli.o", "usv.o", "-o", "both"]);
    assert!(Command::new(dir.join("both")).status().unwrap().success());
}

#[test]
fn export_refusals_name_the_problem() {
    let dir = scratch("export-refuse");
    let out = dir.to_str().unwrap();
    let r = tiller(&[
        "export",
        "crates/tiller-cli/tests/data/kalman_helicopter.toml",
        "--lang",
        "c",
        "--out",
        out,
    ]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("estimator without a control law")
            && r.stderr
                .contains("dlqr/lqr (state feedback), lqg, dlqt-i, lqi, pid"),
        "{}",
        r.stderr
    );
    let r = tiller(&[
        "export",
        "examples/helicopter_lqg.toml",
        "--lang",
        "fortran",
        "--out",
        out,
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("--lang"), "{}", r.stderr);
    let r = tiller(&[
        "export",
        "examples/helicopter_lqg.toml",
        "--lang",
        "c",
        "--prefix",
        "9lives",
        "--out",
        out,
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("not a C identifier"), "{}", r.stderr);
    let r = tiller(&[
        "export",
        "crates/tiller-cli/tests/data/lqr_lqi_bench.toml",
        "--lang",
        "c",
        "--out",
        out,
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("give the model a ts"), "{}", r.stderr);
    // A PID whose tuning is a search has no one controller to deploy; a rule tuning on a
    // continuous model needs the sample time the PID runs at.
    for (file, says) in [
        ("loopshape_third_order.toml", "searches for its controller"),
        (
            "pid_from_model.toml",
            "design.ts: missing: the PID runs at a sample time",
        ),
    ] {
        let path = format!("crates/tiller-cli/tests/data/{file}");
        let r = tiller(&["export", &path, "--lang", "c", "--out", out]);
        assert_eq!(r.code, 2, "{file}");
        assert!(r.stderr.contains(says), "{file}: {}", r.stderr);
    }
}

/// The module the embedded-Rust example uses, as `tiller export` wrote it.
#[allow(dead_code)]
#[path = "../../../../firmware/embedded-rust/src/controller.rs"]
mod generated;

#[test]
fn the_rust_module_is_checked_in_and_is_the_simulation() {
    let dir = scratch("export-rust");
    let r = tiller(&[
        "export",
        "examples/usv_xg0_dlqt.toml",
        "--lang",
        "rust",
        "--type",
        "f32",
        "--prefix",
        "controller",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let fresh = std::fs::read_to_string(dir.join("controller.rs")).unwrap();
    let kept = root().join("firmware/embedded-rust/src/controller.rs");
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        std::fs::write(&kept, &fresh).unwrap();
    }
    assert_eq!(
        fresh,
        std::fs::read_to_string(&kept).unwrap(),
        "the generated module changed: check it, then UPDATE_GOLDEN=1"
    );
    use tiller_core::Controller;
    let mut c = generated::controller();
    assert_eq!((generated::NY, generated::NR, generated::NU), (3, 3, 3));
    let (head, rows) = simulate_csv("examples/usv_xg0_dlqt.toml", "f32", &dir);
    let (xc, rc, uc) = (
        col(&head, "x_", 3),
        col(&head, "r_", 3),
        col(&head, "u_", 3),
    );
    let mut u = [0.0f32; 3];
    for (k, row) in rows.iter().enumerate() {
        let x: Vec<f32> = xc.iter().map(|&j| row[j] as f32).collect();
        let r: Vec<f32> = rc.iter().map(|&j| row[j] as f32).collect();
        c.step(&x, &r, &mut u);
        for i in 0..3 {
            assert_eq!(u[i] as f64, row[uc[i]], "sample {k}, u_{i}");
        }
    }
}
