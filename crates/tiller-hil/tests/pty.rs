//! The lockstep run over a pseudo-terminal pair, as over a real serial line: the device
//! emulator on the master end, the host opening the slave by its path; the port lock, a
//! missing port, and a device that hangs up.

use serialport::SerialPort;
use std::thread;
use std::time::Duration;
use tiller::design::lqg_velocity;
use tiller::linalg::diag;
use tiller::plants::helicopter;
use tiller::sim::{Feedback, Profile, Scenario, Trace, simulate};
use tiller_core::frame::Format;
use tiller_hil::{
    Device, Faults, FaultyLink, HilHost, HilOptions, LinkError, SerialLink, StopReason,
};

fn design() -> (tiller::lti::StateSpace, tiller::design::LqgDesign, Scenario) {
    let h = helicopter();
    let q = diag(&[1.0, 1.0, 500.0, 500.0, 500.0, 500.0]);
    let r = diag(&[1.0, 1.0]);
    let d = lqg_velocity(&h.model, q.as_ref(), r.as_ref(), None, r.as_ref()).unwrap();
    let sc = Scenario::new(1000)
        .feedback(Feedback::Output)
        .refs(Profile::steps(vec![(0.0, vec![1.5, 0.4]), (25.0, vec![1.3, 0.5])], 2).unwrap());
    (h.model, d, sc)
}

#[test]
fn helicopter_over_a_pty_is_the_simulation_and_the_port_is_locked() {
    let (sys, d, sc) = design();
    let mut want = Trace::with_capacity((4, 2, 2, 2), sc.n_steps);
    simulate(&sys, &mut d.runtime(), &sc, &mut want).unwrap();
    let (master, slave) = serialport::TTYPort::pair().expect("a pty pair");
    let path = slave.name().expect("the slave's name");
    // The slave end is opened again by its path, as a real port is (the pair's own
    // handle holds serialport's lock; the master is served only once the host has it).
    drop(slave);
    let link = SerialLink::open(&path, 115_200).unwrap();
    let rt = d.runtime();
    let device = thread::spawn(move || {
        let mut link = SerialLink::from_port(master, "pty master");
        let mut dev = Device::new(rt, Format::F64, 0.05);
        let exit = dev.serve(&mut link, Duration::from_secs(10));
        (exit.map_err(|e| e.to_string()), dev.steps())
    });
    // A second opener is told the port is busy.
    match SerialLink::open(&path, 115_200) {
        Err(LinkError::Busy(p)) => assert_eq!(p, path),
        other => panic!("expected busy, got {other:?}"),
    }
    let mut host = HilHost::connect(link, (2, 2, 2), 0.05, HilOptions::default()).unwrap();
    let mut got = Trace::with_capacity((4, 2, 2, 2), sc.n_steps);
    simulate(&sys, &mut host, &sc, &mut got).unwrap();
    assert_eq!(host.stop_reason(), None);
    assert_eq!(got.u, want.u);
    assert_eq!(got.y, want.y);
    let [min, median, p99, max] = host.stats().rtt_summary().unwrap();
    eprintln!("pty round trip (us): min {min:.0} median {median:.0} p99 {p99:.0} max {max:.0}");
    assert!(median < 50_000.0);
    drop(host);
    let (_, steps) = device.join().unwrap();
    assert_eq!(steps, 1000);
}

#[test]
fn a_missing_port_and_a_hang_up_are_named() {
    match SerialLink::open("/dev/tiller-no-such-port", 115_200) {
        Err(e @ LinkError::NoPort(_)) => {
            assert_eq!(e.to_string(), "/dev/tiller-no-such-port: no such port")
        }
        other => panic!("{other:?}"),
    }
    // The device answers HELLO and 50 samples, then its end of the pty closes.
    let (sys, d, sc) = design();
    let (master, slave) = serialport::TTYPort::pair().unwrap();
    let path = slave.name().unwrap();
    drop(slave);
    let link = SerialLink::open(&path, 115_200).unwrap();
    let rt = d.runtime();
    let device = thread::spawn(move || {
        // Serve until 51 frames were answered, then drop the port (the board unplugged).
        let mut link = FaultyLink::new(
            SerialLink::from_port(master, "pty master"),
            Faults {
                close_after: Some(51),
                ..Faults::default()
            },
        );
        let mut dev = Device::new(rt, Format::F64, 0.05);
        let _ = dev.serve(&mut link, Duration::from_secs(10));
    });
    let opts = HilOptions {
        timeout: Duration::from_millis(100),
        retries: 1,
        ..HilOptions::default()
    };
    let mut host = HilHost::connect(link, (2, 2, 2), 0.05, opts).unwrap();
    let mut got = Trace::with_capacity((4, 2, 2, 2), sc.n_steps);
    let out = simulate(&sys, &mut host, &sc, &mut got).unwrap();
    device.join().unwrap();
    // 50 samples, fewer if the host's HELLO was repeated before the device was up (each
    // HELLO is answered, and the answers count against the 51 frames).
    let k = out.diverged_at.expect("the run stops");
    assert!((45..=50).contains(&k), "stopped at {k}");
    assert_eq!(got.len(), k);
    assert_eq!(host.stop_reason(), Some(StopReason::DeviceClosed));
}
