//! `tiller device` as a separate process on a pseudo-terminal, with this test as the HIL
//! host on the other end: the run equals the in-process simulation of the same file's
//! design; a missing or busy port is refused (exit 2); a hang-up ends it with exit 0.

use crate::common::{pty, root, spawn, tiller, wait_at_most};
use serialport::SerialPort;

use std::time::Duration;
use tiller::sim::{Feedback, Profile, Scenario, Trace, simulate};
use tiller_cli::cmd::design::design_doc;
use tiller_cli::file::Doc;
use tiller_hil::{HilHost, HilOptions, SerialLink};

#[test]
fn the_device_command_serves_the_helicopter_over_a_pty() {
    let file = root().join("examples/helicopter_lqg.toml");
    let mut designed = design_doc(&Doc::load(&file).unwrap()).unwrap();
    let (mut rt, _) = designed.runtime.take().unwrap();
    let sys = designed.model.clone();
    let sc = Scenario::new(400)
        .feedback(Feedback::Output)
        .refs(Profile::steps(vec![(0.0, vec![1.5, 0.4]), (10.0, vec![1.3, 0.5])], 2).unwrap());
    let mut want = Trace::with_capacity((4, 2, 2, 2), sc.n_steps);
    simulate(&sys, &mut rt, &sc, &mut want).unwrap();

    let (master, path, keep) = pty();
    let child = spawn(&[
        "device",
        "examples/helicopter_lqg.toml",
        "--port",
        &path,
        "--json",
    ]);
    let link = SerialLink::from_port(master, "pty master");
    let mut host = HilHost::connect(link, (2, 2, 2), 0.05, HilOptions::default()).unwrap();
    let mut got = Trace::with_capacity((4, 2, 2, 2), sc.n_steps);
    simulate(&sys, &mut host, &sc, &mut got).unwrap();
    assert_eq!(host.stop_reason(), None);
    assert_eq!(
        got.u, want.u,
        "the device process's controls are the simulation's"
    );
    assert_eq!(got.y, want.y);
    // Hang up: the device process ends, exit 0, and says how many samples it served.
    drop(host);
    drop(keep);
    let out = wait_at_most(child, Duration::from_secs(20));
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["steps"], 400);
    assert_eq!(v["exit"], "closed");
    assert_eq!(v["type"], "f64");
}

#[test]
fn the_device_command_refuses_a_missing_or_busy_port() {
    let r = tiller(&[
        "device",
        "examples/helicopter_lqg.toml",
        "--port",
        "/dev/tiller-no-such-port",
    ]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("/dev/tiller-no-such-port: no such port"),
        "{}",
        r.stderr
    );
    let (master, slave) = serialport::TTYPort::pair().unwrap();
    let path = slave.name().unwrap();
    drop(slave);
    let held = SerialLink::open(&path, 115_200).unwrap();
    let r = tiller(&["device", "examples/helicopter_lqg.toml", "--port", &path]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains(&format!("{path}: port busy")),
        "{}",
        r.stderr
    );
    drop((held, master));
    // An estimator is not a controller a device can run.
    let r = tiller(&[
        "device",
        "crates/tiller-cli/tests/data/kalman_helicopter.toml",
        "--port",
        "/dev/null",
    ]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("not a controller a device can run"),
        "{}",
        r.stderr
    );
}

#[test]
fn sigterm_ends_both_device_roles_with_exit_0_and_the_summary() {
    for role in ["controller", "daq"] {
        let (_master, path, keep) = pty();
        let child = spawn(&[
            "device",
            "examples/helicopter_lqg.toml",
            "--role",
            role,
            "--port",
            &path,
            "--json",
        ]);
        std::thread::sleep(Duration::from_millis(400));
        let killed = std::process::Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let out = wait_at_most(child, Duration::from_secs(20));
        drop(keep);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{role}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["exit"], "terminated", "{role}");
    }
}
