//! Long runs: streamed to the CSV and summed on the fly in bounded memory, a figure from
//! the run's envelope, and the runs refused before they start because what they must keep
//! would not fit.

use crate::common::*;
use serde_json::Value;

/// Runs `tiller ARGS` under a virtual-memory limit of `kb` KiB (the shell's `ulimit -v`):
/// an allocation beyond it aborts the process.
fn tiller_limited(kb: u64, args: &[&str]) -> Run {
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {kb} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_tiller"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("sh runs");
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

#[test]
fn long_runs_stream_in_bounded_memory() {
    let heli = std::fs::read_to_string(root().join("examples/helicopter_lqg.toml")).unwrap();
    let at = |t_final: &str| heli.replace("t_final = 150.0", &format!("t_final = {t_final}"));
    // 1.4·10^7 samples: the whole trace would take 2.1 GB, more than a run keeps; streamed,
    // the run fits in 200 MB of address space (binary, stacks and all), reports its
    // indices and draws its figure from the run's envelope.
    let p = bad("long_run.toml", &at("700000.0"));
    let ps = p.to_str().unwrap();
    let png = std::env::temp_dir().join(format!("tiller-long-{}.png", std::process::id()));
    let pngs = png.to_str().unwrap();
    let r = tiller_limited(
        200_000,
        &["simulate", ps, "--json", "--quiet", "--plot", pngs],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["n_steps"], 14_000_000);
    assert_eq!(v["figure"]["envelope"], true);
    let figure = std::fs::read(&png).unwrap();
    assert!(figure.starts_with(b"\x89PNG") && figure.len() > 10_000);
    let _ = std::fs::remove_file(&png);
    // The loop settles on the second reference: the error energy is that of the first
    // 150 s (the short run's) spread over the long run.
    let short = json_of(&["simulate", "examples/helicopter_lqg.toml", "--json"]);
    for i in 0..2 {
        let (iae, iae_short) = (
            v["indices"]["iae"][i].as_f64().unwrap(),
            short["indices"]["iae"][i].as_f64().unwrap(),
        );
        assert!(
            (iae - iae_short).abs() < 1e-6 * iae_short,
            "{iae} vs {iae_short}"
        );
    }
    // 2·10^6 samples streamed to a CSV as they come (the trace would take 304 MB).
    let p = bad("long_csv.toml", &at("100000.0"));
    let csv = p.with_extension("csv");
    let r = tiller_limited(
        200_000,
        &[
            "simulate",
            p.to_str().unwrap(),
            "--quiet",
            "--csv",
            csv.to_str().unwrap(),
        ],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 2_000_001, "header and every sample");
    assert!(text.lines().last().unwrap().starts_with("99999.9"));
    let _ = std::fs::remove_file(&csv);
    // An open loop keeps its trace: one too long for memory is refused before it starts.
    let open = std::fs::read_to_string(root().join("examples/bench_fopdt_step.toml")).unwrap();
    let t_line = open.lines().find(|l| l.starts_with("t_final")).unwrap();
    fails(
        "long_open.toml",
        &open.replace(t_line, "t_final = 1e7"),
        &["simulate"],
        2,
        "simulation.t_final: 1000000001 samples: an open-loop run keeps every sample",
    );
}
