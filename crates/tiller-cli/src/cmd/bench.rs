//! `tiller bench`: tiller's standard workloads, in-process.

use super::Output;
use crate::error::CliError;
use crate::output as out;
use serde_json::{Map, Value, json};
use std::fmt::Write;

/// Workload names, in run order.
pub const WORKLOADS: &[&str] = &[
    "c2d",
    "dare",
    "sim",
    "nonlinear",
    "arx",
    "rls",
    "pid_grid",
    "frame_roundtrip",
    "core_lqg_step",
    "core_dlqti_step",
];

/// Runs every workload, or only `only`.
pub fn run(only: Option<&str>, budget: f64) -> Result<Output, CliError> {
    if !(budget.is_finite() && budget >= 0.0) {
        return Err(CliError::usage(format!(
            "--budget: must be a number of seconds >= 0, got {budget}"
        )));
    }
    if let Some(o) = only
        && !WORKLOADS.contains(&o)
    {
        return Err(CliError::usage(format!(
            "--only: unknown workload \"{o}\" (known: {})",
            WORKLOADS.join(", ")
        )));
    }
    let mut json = Map::new();
    let mut t = String::new();
    if only.is_none_or(|o| o == "c2d") {
        let rows = tiller::bench::bench_c2d(budget);
        let _ = writeln!(
            t,
            "c2d (ZOH, Ts = 0.1, A = randn/sqrt(n), B = randn(n, n/4), seed 1)"
        );
        let _ = writeln!(
            t,
            "{:>6} {:>4} {:>14} {:>14} {:>7}",
            "n", "m", "median (ms)", "min (ms)", "reps"
        );
        let mut arr = Vec::new();
        for r in rows {
            let _ = writeln!(
                t,
                "{:>6} {:>4} {:>14.4} {:>14.4} {:>7}",
                r.n,
                r.m,
                r.timing.median_s * 1e3,
                r.timing.min_s * 1e3,
                r.timing.reps
            );
            arr.push(json!({"n": r.n, "m": r.m, "median_s": out::num(r.timing.median_s), "min_s": out::num(r.timing.min_s), "reps": r.timing.reps}));
        }
        json.insert("c2d".into(), Value::Array(arr));
    }
    if only.is_none_or(|o| o == "dare") {
        let rows = tiller::bench::bench_dare(budget);
        let _ = writeln!(
            t,
            "dare (robust; A = randn scaled to spectral radius 1.05, B = randn(n, ceil(n/4)), Q = R = I, seed 2)"
        );
        let _ = writeln!(
            t,
            "{:>6} {:>4} {:>14} {:>14} {:>7} {:>12} {:>12}",
            "n", "m", "median (ms)", "min (ms)", "reps", "residual", "error bound"
        );
        let mut arr = Vec::new();
        for r in rows {
            let _ = writeln!(
                t,
                "{:>6} {:>4} {:>14.4} {:>14.4} {:>7} {:>12.2e} {:>12.2e}",
                r.n,
                r.m,
                r.timing.median_s * 1e3,
                r.timing.min_s * 1e3,
                r.timing.reps,
                r.rel_residual,
                r.forward_error_bound
            );
            arr.push(json!({"n": r.n, "m": r.m, "median_s": out::num(r.timing.median_s), "min_s": out::num(r.timing.min_s), "reps": r.timing.reps, "rel_residual": out::num(r.rel_residual), "forward_error_bound": out::num(r.forward_error_bound)}));
        }
        json.insert("dare".into(), Value::Array(arr));
    }
    if only.is_none_or(|o| o == "sim") {
        let rows = [
            tiller::bench::bench_closed_loop(budget, true),
            tiller::bench::bench_closed_loop(budget, false),
            tiller::bench::bench_monte_carlo(budget),
        ];
        let _ = writeln!(
            t,
            "sim (closed loop, indices on the fly: a random n = 6 plant under LQG, 1e6 samples, sizes fixed at compile time and at run time; the helicopter LQG with noise, 100 Monte-Carlo runs on all cores)"
        );
        let _ = writeln!(
            t,
            "{:>6} {:>4} {:>4} {:>9} {:>5} {:>13} {:>14} {:>14} {:>7}",
            "n", "m", "p", "steps", "runs", "sizes", "median (ms)", "min (ms)", "reps"
        );
        let mut arr = Vec::new();
        for r in rows {
            let _ = writeln!(
                t,
                "{:>6} {:>4} {:>4} {:>9} {:>5} {:>13} {:>14.3} {:>14.3} {:>7}",
                r.n,
                r.m,
                r.p,
                r.steps,
                r.runs,
                r.sizes,
                r.timing.median_s * 1e3,
                r.timing.min_s * 1e3,
                r.timing.reps
            );
            arr.push(json!({"n": r.n, "m": r.m, "p": r.p, "steps": r.steps, "runs": r.runs, "sizes": r.sizes, "median_s": out::num(r.timing.median_s), "min_s": out::num(r.timing.min_s), "reps": r.timing.reps}));
        }
        json.insert("sim".into(), Value::Array(arr));
    }
    if only.is_none_or(|o| o == "nonlinear") {
        let _ = writeln!(
            t,
            "nonlinear (CyberShip I, full Coriolis, RK4, 1e5 steps of 10 ms; n = 6 adds the kinematics)"
        );
        let _ = writeln!(
            t,
            "{:>6} {:>9} {:>14} {:>14} {:>7}",
            "n", "steps", "median (ms)", "min (ms)", "reps"
        );
        let mut arr = Vec::new();
        for kin in [false, true] {
            let r = tiller::bench::bench_nonlinear(budget, kin);
            let _ = writeln!(
                t,
                "{:>6} {:>9} {:>14.3} {:>14.3} {:>7}",
                r.n,
                r.steps,
                r.timing.median_s * 1e3,
                r.timing.min_s * 1e3,
                r.timing.reps
            );
            arr.push(json!({"n": r.n, "m": r.m, "p": r.p, "steps": r.steps, "median_s": out::num(r.timing.median_s), "min_s": out::num(r.timing.min_s), "reps": r.timing.reps}));
        }
        json.insert("nonlinear".into(), Value::Array(arr));
    }
    // One-row workloads: (name, title, two count columns and their values, timing), and
    // the unit of the table (the JSON is in seconds).
    type OneRow = fn(f64) -> ([(&'static str, usize); 2], tiller::bench::Timing);
    let one_rows: [(&str, &str, OneRow, (&str, f64)); 6] = [
        (
            "arx",
            "arx (batch least squares by QR, ARX(4, 4, 1), 8 parameters) on 1e6 samples of a 4th-order ARX system",
            |b| {
                let r = tiller::bench::bench_arx(b);
                ([("samples", r.samples), ("params", r.params)], r.timing)
            },
            ("ms", 1e3),
        ),
        (
            "rls",
            "rls (recursive least squares, lambda = 0.999, ARX(5, 5, 1), 10 parameters) on 1e6 samples of a 4th-order ARX system",
            |b| {
                let r = tiller::bench::bench_rls(b);
                ([("samples", r.samples), ("params", r.params)], r.timing)
            },
            ("ms", 1e3),
        ),
        (
            "pid_grid",
            "pid_grid (K (s + a)^2/s on the angular bench, K = 1:0.2:3, a = 0.5:0.1:2, 30 s steps at 0.01 s)",
            |b| {
                let r = tiller::bench::bench_pid_grid(b);
                ([("points", r.points), ("samples", r.samples)], r.timing)
            },
            ("ms", 1e3),
        ),
        (
            "frame_roundtrip",
            "frame_roundtrip (a MEASURE of 6 f64 values: payload, COBS frame with CRC, decoded byte by byte)",
            |b| {
                let r = tiller::bench::bench_frame_roundtrip(b);
                (
                    [("values", r.values), ("wire_bytes", r.wire_bytes)],
                    r.timing,
                )
            },
            ("us", 1e6),
        ),
        (
            "core_lqg_step",
            "core_lqg_step (one step of the tiller-core velocity-form LQG, plant n = 6, m = p = 2)",
            |b| {
                let r = tiller::bench::bench_core_lqg_step(b);
                ([("states", r.states), ("controls", r.controls)], r.timing)
            },
            ("ns", 1e9),
        ),
        (
            "core_dlqti_step",
            "core_dlqti_step (one step of the tiller-core DLQT-I of CyberShip I, n = 3, m = p = 3)",
            |b| {
                let r = tiller::bench::bench_core_dlqti_step(b);
                ([("states", r.states), ("controls", r.controls)], r.timing)
            },
            ("ns", 1e9),
        ),
    ];
    for (name, what, f, (unit, scale)) in one_rows {
        if only.is_some_and(|o| o != name) {
            continue;
        }
        let ([(c1, v1), (c2, v2)], timing) = f(budget);
        let _ = writeln!(t, "{what}");
        let _ = writeln!(
            t,
            "{c1:>9} {c2:>10} {:>14} {:>14} {:>7}",
            format!("median ({unit})"),
            format!("min ({unit})"),
            "reps"
        );
        let _ = writeln!(
            t,
            "{v1:>9} {v2:>10} {:>14.3} {:>14.3} {:>7}",
            timing.median_s * scale,
            timing.min_s * scale,
            timing.reps
        );
        json.insert(
            name.into(),
            json!([{c1: v1, c2: v2, "median_s": out::num(timing.median_s), "min_s": out::num(timing.min_s), "reps": timing.reps}]),
        );
    }
    Ok(Output {
        json: Value::Object(json),
        text: t,
    })
}
