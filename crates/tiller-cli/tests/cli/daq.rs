//! `tiller run` against `tiller device --role daq`, two processes joined by a pty relay:
//! the run's log equals `simulate --csv` bit for bit (with the [daq] calibration columns
//! beside), a SIGINT sends the safe output, which the board applies and logs, and a
//! controller device or a bad [daq] table is refused with exit 2.

use crate::common::{PtyRelay, columns, root, scratch, spawn, tiller, wait_at_most};
use std::process::Command;
use std::time::Duration;

#[test]
fn the_daq_loop_against_the_board_process_is_the_simulation() {
    let file = "examples/helicopter_lqg.toml";
    let dir = scratch("daq-heli");
    let (log, sim, board_log) = (
        dir.join("run.csv"),
        dir.join("sim.csv"),
        dir.join("board.csv"),
    );
    let r = tiller(&["simulate", file, "--csv", sim.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let relay = PtyRelay::new();
    let board = spawn(&[
        "device",
        file,
        "--role",
        "daq",
        "--port",
        &relay.ports.0,
        "--log",
        board_log.to_str().unwrap(),
        "--json",
    ]);
    let r = tiller(&[
        "run",
        file,
        "--port",
        &relay.ports.1,
        "--samples",
        "40",
        "--log",
        log.to_str().unwrap(),
        "--json",
    ]);
    drop(relay);
    let b = wait_at_most(board, Duration::from_secs(20));
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(b.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["stop_reason"], "completed");
    assert_eq!(v["samples"], 40);
    assert!(
        v["deadline_misses"].as_u64().unwrap() <= 1,
        "{}",
        v["deadline_misses"]
    );
    assert!(v["jitter_us"]["p99"].as_f64().is_some());
    assert!(v["rtt_us"]["median"].as_f64().unwrap() > 0.0);
    let bj: serde_json::Value = serde_json::from_slice(&b.stdout).unwrap();
    assert_eq!(bj["controls_applied"], 40);
    assert_eq!(bj["sessions"], 1);
    let (got, want) = (columns(&log), columns(&sim));
    assert_eq!(got["t"].len(), 40);
    for name in ["t", "r_0", "r_1", "y_0", "y_1", "u_0", "u_1"] {
        assert_eq!(got[name][..], want[name][..40], "column {name}");
    }
    // The calibration: cal_1 = 65 y_1 + 40, computed in f64 from the logged y_1.
    for (c, y) in got["cal_1"].iter().zip(&got["y_1"]) {
        let y: f64 = y.parse().unwrap();
        assert_eq!(c.parse::<f64>().unwrap(), 65.0 * y + 40.0);
    }
    // The board applied each control the PC sent.
    let applied = columns(&board_log);
    assert_eq!(applied["u_0"], got["u_0"]);
    assert_eq!(applied["k"].last().unwrap(), "39");
}

#[test]
fn sigint_sends_the_safe_output_and_the_board_applies_it() {
    let file = "crates/tiller-cli/tests/data/daq_usv_1ms.toml";
    let dir = scratch("daq-sigint");
    let (log, board_log) = (dir.join("run.csv"), dir.join("board.csv"));
    let relay = PtyRelay::new();
    let board = spawn(&[
        "device",
        file,
        "--role",
        "daq",
        "--port",
        &relay.ports.0,
        "--log",
        board_log.to_str().unwrap(),
    ]);
    let run = spawn(&[
        "run",
        file,
        "--port",
        &relay.ports.1,
        "--log",
        log.to_str().unwrap(),
        "--json",
    ]);
    std::thread::sleep(Duration::from_millis(600));
    assert!(
        Command::new("kill")
            .args(["-INT", &run.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    let out = wait_at_most(run, Duration::from_secs(20));
    // Let the board take the safe output and RESET before hanging up.
    std::thread::sleep(Duration::from_millis(200));
    drop(relay);
    let b = wait_at_most(board, Duration::from_secs(20));
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(b.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["stop_reason"], "interrupted");
    let samples = v["samples"].as_u64().unwrap() as usize;
    assert!((50..9000).contains(&samples), "{samples}");
    assert_eq!(columns(&log)["t"].len(), samples);
    let applied = std::fs::read_to_string(&board_log).unwrap();
    assert_eq!(
        applied.lines().last().unwrap(),
        format!("{samples},0,0,0"),
        "the safe output, with the next k"
    );
    assert_eq!(applied.lines().count(), samples + 2);
}

#[test]
fn run_refusals_exit_2() {
    // A controller device is not a DAQ board.
    let relay = PtyRelay::new();
    let device = spawn(&[
        "device",
        "examples/helicopter_lqg.toml",
        "--port",
        &relay.ports.0,
    ]);
    let r = tiller(&[
        "run",
        "examples/helicopter_lqg.toml",
        "--port",
        &relay.ports.1,
        "--json",
    ]);
    drop(relay);
    let _ = wait_at_most(device, Duration::from_secs(20));
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("not a DAQ board"), "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["stop_reason"], "refused");
    // A [daq] of the wrong size, named with its key.
    let dir = scratch("daq-refuse");
    let bad = dir.join("bad_daq.toml");
    let text = std::fs::read_to_string(root().join("examples/helicopter_lqg.toml"))
        .unwrap()
        .replace("adc_gain = [54.545, 65.0]", "adc_gain = [54.545]");
    std::fs::write(&bad, text).unwrap();
    let r = tiller(&["run", bad.to_str().unwrap(), "--port", "/dev/null"]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr
            .contains("daq.adc_gain: 1 entries, one per measurement: 2 expected"),
        "{}",
        r.stderr
    );
    let r = tiller(&[
        "device",
        "examples/helicopter_lqg.toml",
        "--role",
        "plant",
        "--port",
        "/dev/null",
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("--role"), "{}", r.stderr);
}
