//! `tiller hil` against `tiller device`, two processes joined by a pty relay: the HIL log
//! equals `simulate --csv` column for column, bit for bit, in f64 (helicopter LQG) and in
//! f32 (USV DLQT-I); a device that vanishes mid-run ends it with exit 1, a JSON summary
//! and a log complete up to the last sample; refusals exit 2 with the report.

use crate::common::{
    PtyRelay, assert_log_matches, columns, pty, root, scratch, spawn, tiller, wait_at_most,
};
use serialport::SerialPort;
use std::process::Command;
use std::time::Duration;
use tiller_cli::cmd::design::design_doc;
use tiller_cli::file::Doc;
use tiller_core::frame::Format;
use tiller_hil::{Device, Faults, FaultyLink, SerialLink};

/// The file run by `tiller hil` against `tiller device --type ty`; its log against
/// `simulate --type ty --csv`, column for column over the log's columns.
fn hil_equals_simulate(file: &str, ty: &str, samples: usize) {
    let dir = scratch(&format!("hil-{ty}-{samples}"));
    let (log, sim) = (dir.join("hil.csv"), dir.join("sim.csv"));
    let r = tiller(&[
        "simulate",
        file,
        "--type",
        ty,
        "--csv",
        sim.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let relay = PtyRelay::new();
    let device = spawn(&["device", file, "--port", &relay.ports.0, "--type", ty]);
    let r = tiller(&[
        "hil",
        file,
        "--port",
        &relay.ports.1,
        "--log",
        log.to_str().unwrap(),
        "--json",
    ]);
    drop(relay);
    let dev = wait_at_most(device, Duration::from_secs(20));
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(dev.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["stop_reason"], "completed");
    assert_eq!(v["samples"], samples);
    assert_eq!(v["type"], ty);
    assert_eq!(v["frames_rejected"], 0);
    assert_eq!(v["retries"], 0);
    let rtt = &v["rtt_us"];
    assert!(rtt["min"].as_f64().unwrap() > 0.0);
    assert!(rtt["median"].as_f64().unwrap() <= rtt["p99"].as_f64().unwrap());
    assert_eq!(v["throughput"]["baud_bytes_per_s"], 11520.0);
    assert!(v["throughput"]["bytes_per_s"].as_f64().unwrap() > 0.0);
    // simulate's report rides along: the same indices.
    let s: serde_json::Value =
        serde_json::from_str(&tiller(&["simulate", file, "--type", ty, "--json"]).stdout).unwrap();
    assert_eq!(v["indices"], s["indices"]);
    assert_log_matches(&log, &sim, samples);
}

#[test]
fn hil_against_the_device_process_is_the_simulation_f64_helicopter() {
    hil_equals_simulate("examples/helicopter_lqg.toml", "f64", 3000);
}

#[test]
fn hil_against_the_device_process_is_the_simulation_pid_bench() {
    hil_equals_simulate("examples/bench_pid.toml", "f32", 3000);
}

#[test]
fn hil_against_the_device_process_is_the_simulation_f32_usv() {
    hil_equals_simulate("examples/usv_xg0_dlqt.toml", "f32", 400);
}

#[test]
fn a_device_that_vanishes_ends_the_run_with_exit_1_and_a_complete_log() {
    let file = root().join("examples/helicopter_lqg.toml");
    let mut designed = design_doc(&Doc::load(&file).unwrap()).unwrap();
    let (rt, _) = designed.runtime.take().unwrap();
    let (master, path, keep) = pty();
    // The board unplugged after its HELLO answer and 120 CONTROLs.
    let faults = Faults {
        close_after: Some(121),
        ..Faults::default()
    };
    let device = std::thread::spawn(move || {
        let mut link = FaultyLink::new(SerialLink::from_port(master, "pty master"), faults);
        let mut dev = Device::new(rt, Format::F64, 0.05);
        let _ = dev.serve(&mut link, Duration::from_secs(20));
        dev.steps()
        // The master is dropped here: the slave hangs up.
    });
    let dir = scratch("hil-vanish");
    let log = dir.join("hil.csv");
    let hil = spawn(&[
        "hil",
        "examples/helicopter_lqg.toml",
        "--port",
        &path,
        "--log",
        log.to_str().unwrap(),
        "--json",
    ]);
    std::thread::sleep(Duration::from_millis(300));
    drop(keep);
    let out = wait_at_most(hil, Duration::from_secs(30));
    let steps = device.join().unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["stop_reason"], "device_closed");
    // 120 CONTROLs, less one per extra HELLO answer (HELLOs sent before the device
    // opened its port queue up and are each answered).
    let samples = v["samples"].as_u64().unwrap() as usize;
    assert!((110..=120).contains(&samples) && steps as usize >= samples);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!("stopped at sample k = {samples}")),
        "{stderr}"
    );
    assert!(stderr.contains("the device closed the link"), "{stderr}");
    // The log holds every sample before the fault, equal to the simulation's.
    let sim = dir.join("sim.csv");
    let r = tiller(&[
        "simulate",
        "examples/helicopter_lqg.toml",
        "--csv",
        sim.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0);
    assert_log_matches(&log, &sim, samples);
}

#[test]
fn hil_refusals_exit_2_with_the_report() {
    // No such port.
    let r = tiller(&[
        "hil",
        "examples/helicopter_lqg.toml",
        "--port",
        "/dev/tiller-no-such-port",
        "--json",
    ]);
    assert_eq!(r.code, 2);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["stop_reason"], "refused");
    assert_eq!(v["samples"], 0);
    assert!(
        v["error"]
            .as_str()
            .unwrap()
            .contains("/dev/tiller-no-such-port: no such port")
    );
    // A device running another experiment: its sizes are named at HELLO.
    let relay = PtyRelay::new();
    let device = spawn(&[
        "device",
        "examples/usv_xg0_dlqt.toml",
        "--port",
        &relay.ports.0,
    ]);
    let r = tiller(&[
        "hil",
        "examples/helicopter_lqg.toml",
        "--port",
        &relay.ports.1,
    ]);
    drop(relay);
    let _ = wait_at_most(device, Duration::from_secs(20));
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr
            .contains("dimensions differ: device ny=3 nr=3 nu=3, experiment ny=2 nr=2 nu=2"),
        "{}",
        r.stderr
    );
    // Options out of range, and an estimator that is no controller.
    let r = tiller(&[
        "hil",
        "examples/helicopter_lqg.toml",
        "--port",
        "/dev/null",
        "--timeout-ms",
        "0",
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("--timeout-ms"), "{}", r.stderr);
    // A baud rate the port refuses.
    let (_master, slave) = serialport::TTYPort::pair().unwrap();
    let path = slave.name().unwrap();
    drop(slave);
    let r = tiller(&[
        "hil",
        "examples/helicopter_lqg.toml",
        "--port",
        &path,
        "--baud",
        "0",
    ]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr
            .contains("the baud rate must be a positive integer"),
        "{}",
        r.stderr
    );
    let r = tiller(&[
        "hil",
        "crates/tiller-cli/tests/data/kalman_helicopter.toml",
        "--port",
        "/dev/null",
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("not a controller"), "{}", r.stderr);
}

#[test]
fn ctrl_c_stops_a_paced_run_with_exit_130_and_its_report() {
    let relay = PtyRelay::new();
    let device = spawn(&[
        "device",
        "examples/helicopter_lqg.toml",
        "--port",
        &relay.ports.0,
    ]);
    let dir = scratch("hil-sigint");
    let log = dir.join("hil.csv");
    // 3000 samples paced at 50 ms: 150 s unless interrupted.
    let hil = spawn(&[
        "hil",
        "examples/helicopter_lqg.toml",
        "--port",
        &relay.ports.1,
        "--realtime",
        "--log",
        log.to_str().unwrap(),
        "--json",
    ]);
    std::thread::sleep(Duration::from_millis(800));
    let killed = Command::new("kill")
        .args(["-INT", &hil.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let out = wait_at_most(hil, Duration::from_secs(20));
    drop(relay);
    let _ = wait_at_most(device, Duration::from_secs(20));
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["stop_reason"], "interrupted");
    let samples = v["samples"].as_u64().unwrap() as usize;
    assert!((5..40).contains(&samples), "{samples} samples in 0.8 s");
    assert_eq!(v["deadline_misses"], 0);
    assert_eq!(columns(&log)["t"].len(), samples);
}
