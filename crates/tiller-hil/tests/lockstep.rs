//! Lockstep HIL against the simulation: the helicopter LQG and the USV DLQT-I run through
//! the device emulator on another thread, over an in-process link, equal `simulate` bit for
//! bit; a lossy link recovers by retries and still equals it; a vanished device stops the
//! run at that sample; a device of other sizes is refused at HELLO.

use std::thread;
use std::time::Duration;
use tiller::linalg::diag;
use tiller::lti::StateSpace;
use tiller::sim::{Feedback, Limits, Noise, Profile, Scenario, Trace, simulate};
use tiller_core::frame::Format;
use tiller_hil::{
    ChannelLink, Device, DeviceExit, FaultCounts, Faults, FaultyLink, HilError, HilHost,
    HilOptions, StopReason, duplex,
};

mod common;

fn heli() -> (StateSpace, tiller::design::LqgDesign, Scenario) {
    let (h, d) = common::heli_lqg();
    let sc = Scenario {
        feedback: Feedback::Output,
        x0: vec![0.1, -0.2, 0.0, 0.0],
        refs: Profile::steps(vec![(0.0, vec![1.5, 0.4]), (75.0, vec![1.3, 0.5])], 2).unwrap(),
        n_steps: 600,
        noise: Some(Noise::new(h.gamma.clone(), &diag(&h.w_var), &diag(&h.v_var), 5).unwrap()),
        limits: Limits {
            min: Some(vec![0.0, 0.0]),
            max: Some(vec![0.55, 5.0]),
            rate: None,
        },
        disturbances: Profile::steps(vec![(10.0, vec![0.05, -0.05])], 2).unwrap(),
    };
    (h.model, d, sc)
}

fn fast() -> HilOptions {
    HilOptions {
        timeout: Duration::from_millis(200),
        ..HilOptions::default()
    }
}

fn trace(sys: &StateSpace, sc: &Scenario, nr: usize) -> Trace {
    Trace::with_capacity((sys.n(), sys.m(), sys.p(), nr), sc.n_steps)
}

/// Serves `rt` (in `format`, sample time `ts`) over `link` on its own thread, with
/// `faults` injected into what it sends; joins to how serving ended, the controller
/// steps taken and the faults injected.
fn spawn_device<R, C>(
    rt: C,
    format: Format,
    ts: f64,
    link: ChannelLink,
    faults: Faults,
) -> thread::JoinHandle<(Result<DeviceExit, String>, u64, FaultCounts)>
where
    R: tiller_core::Real + Send + 'static,
    C: tiller_core::Controller<R> + Send + 'static,
{
    thread::spawn(move || {
        let mut link = FaultyLink::new(link, faults);
        let mut dev = Device::new(rt, format, ts);
        let exit = dev
            .serve(&mut link, Duration::from_secs(10))
            .map_err(|e| e.to_string());
        (exit, dev.steps(), link.counts())
    })
}

/// The bits of a trace's signals.
fn bits(t: &Trace) -> Vec<u64> {
    [&t.y, &t.u, &t.x, &t.r]
        .iter()
        .flat_map(|v| v.iter().map(|x| x.to_bits()))
        .collect()
}

#[test]
fn helicopter_lqg_in_lockstep_is_the_simulation_bit_for_bit() {
    let (sys, d, sc) = heli();
    let mut want = trace(&sys, &sc, 2);
    simulate(&sys, &mut d.runtime(), &sc, &mut want).unwrap();
    let (host_end, dev_end) = duplex();
    let device = spawn_device(d.runtime(), Format::F64, 0.05, dev_end, Faults::default());
    let mut host = HilHost::connect(host_end, (2, 2, 2), 0.05, fast()).unwrap();
    let mut got = trace(&sys, &sc, 2);
    let out = simulate(&sys, &mut host, &sc, &mut got).unwrap();
    assert_eq!(out.diverged_at, None);
    assert_eq!(host.stop_reason(), None);
    assert_eq!(got.len(), sc.n_steps);
    assert!(
        bits(&got) == bits(&want),
        "the HIL run differs from the simulation"
    );
    let rtt = host.stats().rtt_summary().unwrap();
    assert!(rtt[0] > 0.0 && rtt[3] >= rtt[1]);
    drop(host);
    let (exit, steps, _) = device.join().unwrap();
    assert_eq!(exit, Ok(DeviceExit::Closed));
    assert_eq!(steps, sc.n_steps as u64);
}

#[test]
fn usv_dlqt_i_over_a_lossy_link_recovers_and_still_equals_the_simulation() {
    let (sys, d) = common::usv_dlqti(0.1);
    let sc = Scenario::new(300)
        .feedback(Feedback::State)
        .refs(Profile::steps(vec![(0.0, vec![1.0, 0.5, 0.2])], 3).unwrap());
    let mut want = trace(&sys, &sc, 3);
    simulate(&sys, &mut d.runtime(), &sc, &mut want).unwrap();
    let (host_end, dev_end) = duplex();
    let device = spawn_device(d.runtime(), Format::F64, 0.1, dev_end, Faults::default());
    let lossy = FaultyLink::new(
        host_end,
        Faults {
            drop_every: Some(17),
            skip: 1,
            ..Faults::default()
        },
    );
    let opts = HilOptions {
        timeout: Duration::from_millis(50),
        retries: 5,
        ..HilOptions::default()
    };
    let mut host = HilHost::connect(lossy, (3, 3, 3), 0.1, opts).unwrap();
    let mut got = trace(&sys, &sc, 3);
    simulate(&sys, &mut host, &sc, &mut got).unwrap();
    assert_eq!(host.stop_reason(), None);
    assert!(
        bits(&got) == bits(&want),
        "a recovered fault changed the run"
    );
    let retries = host.stats().retries;
    let dropped = host.into_link().counts().dropped;
    // Each lost MEASURE cost a retry (a late reply on a loaded machine may cost more).
    assert!(
        dropped > 10 && retries as usize >= dropped,
        "{dropped} dropped, {retries} retries"
    );
    // Every sample stepped the controller once: retries are answered from the cache.
    assert_eq!(device.join().unwrap().1, 300);
}

#[test]
fn a_vanished_device_stops_the_run_at_that_sample() {
    let (sys, d, sc) = heli();
    let mut want = trace(&sys, &sc, 2);
    simulate(&sys, &mut d.runtime(), &sc, &mut want).unwrap();
    let (host_end, dev_end) = duplex();
    // The device answers HELLO and 100 MEASUREs, then its port closes.
    let faults = Faults {
        close_after: Some(101),
        ..Faults::default()
    };
    let device = spawn_device(d.runtime(), Format::F64, 0.05, dev_end, faults);
    let mut host = HilHost::connect(host_end, (2, 2, 2), 0.05, fast()).unwrap();
    let mut got = trace(&sys, &sc, 2);
    let out = simulate(&sys, &mut host, &sc, &mut got).unwrap();
    // The device stopped serving when its port closed under it.
    assert_eq!(device.join().unwrap().0, Ok(DeviceExit::Closed));
    assert_eq!(out.diverged_at, Some(100));
    assert_eq!(host.stop_reason(), Some(StopReason::DeviceClosed));
    assert_eq!(got.len(), 100);
    // What was logged is the simulation's first 100 samples.
    assert_eq!(&got.u[..], &want.u[..200]);
}

#[test]
fn a_device_of_other_sizes_or_silence_is_refused_at_hello() {
    let (_, d, _) = heli();
    let (host_end, dev_end) = duplex();
    let device = spawn_device(d.runtime(), Format::F64, 0.05, dev_end, Faults::default());
    let e = HilHost::connect(host_end, (3, 3, 3), 0.05, fast()).unwrap_err();
    assert!(matches!(e, HilError::Dimensions { .. }));
    assert_eq!(
        e.to_string(),
        "dimensions differ: device ny=2 nr=2 nu=2, experiment ny=3 nr=3 nu=3"
    );
    // The refused host hung up; the device saw it.
    assert_eq!(device.join().unwrap().0, Ok(DeviceExit::Closed));
    // Nobody answers: refused after the connect timeout.
    let (host_end, _silent) = duplex();
    let opts = HilOptions {
        connect_timeout: Duration::from_millis(300),
        ..HilOptions::default()
    };
    let e = HilHost::connect(host_end, (2, 2, 2), 0.05, opts).unwrap_err();
    assert!(e.to_string().contains("did not answer HELLO"), "{e}");
}

#[test]
fn corrupted_replies_are_rejected_counted_and_recovered() {
    let (sys, d, sc) = heli();
    let mut want = trace(&sys, &sc, 2);
    simulate(&sys, &mut d.runtime(), &sc, &mut want).unwrap();
    let (host_end, dev_end) = duplex();
    // Every 29th CONTROL arrives with a flipped bit.
    let faults = Faults {
        corrupt_every: Some(29),
        skip: 1,
        ..Faults::default()
    };
    let device = spawn_device(d.runtime(), Format::F64, 0.05, dev_end, faults);
    let opts = HilOptions {
        timeout: Duration::from_millis(50),
        retries: 5,
        ..HilOptions::default()
    };
    let mut host = HilHost::connect(host_end, (2, 2, 2), 0.05, opts).unwrap();
    let mut got = trace(&sys, &sc, 2);
    simulate(&sys, &mut host, &sc, &mut got).unwrap();
    assert_eq!(host.stop_reason(), None);
    assert!(bits(&got) == bits(&want));
    let stats = host.stats().clone();
    drop(host);
    let (_, steps, counts) = device.join().unwrap();
    let corrupted = counts.corrupted;
    assert_eq!(steps, sc.n_steps as u64);
    assert!(corrupted > 15, "{corrupted}");
    // Each damaged CONTROL was rejected by the codec (twice when the flipped bit made a
    // zero, a delimiter, inside it) and recovered by one retry.
    let rejected = stats.frames_rejected as usize;
    assert!(
        rejected >= corrupted && rejected <= 2 * corrupted,
        "{rejected} rejected"
    );
    assert!(stats.retries as usize >= corrupted);
}

#[test]
fn an_f32_device_equals_the_f32_simulation_bit_for_bit() {
    use tiller::sim::InF32;
    let (sys, d, sc) = heli();
    // The simulation with the controller in f32 as the device runs it.
    let mut want = trace(&sys, &sc, 2);
    simulate(&sys, &mut InF32::new(d.runtime_in::<f32>()), &sc, &mut want).unwrap();
    let (host_end, dev_end) = duplex();
    let rt = d.runtime_in::<f32>();
    let device = spawn_device(rt, Format::F32, 0.05, dev_end, Faults::default());
    let mut host = HilHost::connect(host_end, (2, 2, 2), 0.05, fast()).unwrap();
    assert_eq!(host.format(), Format::F32);
    let mut got = trace(&sys, &sc, 2);
    simulate(&sys, &mut host, &sc, &mut got).unwrap();
    assert_eq!(host.stop_reason(), None);
    // u, y and x: the plant is f64 on both sides, the controller f32 on both.
    assert!(
        bits(&got) == bits(&want),
        "the f32 HIL run differs from the f32 simulation"
    );
    // And f32 is not f64: the controls differ from the f64 run's in the last digits.
    let mut f64run = trace(&sys, &sc, 2);
    simulate(&sys, &mut d.runtime(), &sc, &mut f64run).unwrap();
    let diff = got
        .u
        .iter()
        .zip(&f64run.u)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        diff > 0.0 && diff < 1e-3,
        "f32 vs f64 controls differ by {diff}"
    );
    drop(host);
    assert_eq!(device.join().unwrap().0, Ok(DeviceExit::Closed));
}

#[test]
fn a_device_of_another_protocol_version_is_refused_naming_both() {
    use tiller_core::frame::{Hello, cobs_encode, crc16};
    use tiller_hil::Link;
    let (host_end, mut dev_end) = duplex();
    let dev = thread::spawn(move || {
        // Whatever the host sends, answer once with a version-2 HELLO.
        let mut buf = [0u8; 64];
        let _ = dev_end.recv(&mut buf, Duration::from_secs(5));
        let mut body = vec![2u8, 1, 0, 0];
        let mut p = [0u8; 15];
        let hello = Hello {
            format: Format::F64,
            ny: 2,
            nr: 2,
            nu: 2,
            ts: 0.05,
        };
        let n = hello.write(&mut p).unwrap();
        body.extend_from_slice(&p[..n]);
        let crc = crc16(&body);
        body.extend_from_slice(&crc.to_le_bytes());
        let mut wire = vec![0u8; body.len() + 4];
        let m = cobs_encode(&body, &mut wire).unwrap();
        wire.truncate(m);
        wire.push(0);
        dev_end.send(&wire).unwrap();
        thread::sleep(Duration::from_millis(300));
    });
    let err = HilHost::connect(host_end, (2, 2, 2), 0.05, fast()).unwrap_err();
    assert!(matches!(err, HilError::Version(2)), "{err:?}");
    assert_eq!(
        err.to_string(),
        "the device speaks protocol version 2; this tiller speaks version 1"
    );
    dev.join().unwrap();
}

#[test]
fn late_replies_are_retried_dropped_as_duplicates_and_the_run_still_equals_the_simulation() {
    let (sys, d, sc) = heli();
    let sc = Scenario { n_steps: 120, ..sc };
    let mut want = trace(&sys, &sc, 2);
    simulate(&sys, &mut d.runtime(), &sc, &mut want).unwrap();
    let (host_end, dev_end) = duplex();
    // Every 25th CONTROL goes out 60 ms late: after the host's 40 ms timeout.
    let faults = Faults {
        delay_every: Some((25, Duration::from_millis(60))),
        skip: 1,
        ..Faults::default()
    };
    let device = spawn_device(d.runtime(), Format::F64, 0.05, dev_end, faults);
    let opts = HilOptions {
        timeout: Duration::from_millis(40),
        ..HilOptions::default()
    };
    let mut host = HilHost::connect(host_end, (2, 2, 2), 0.05, opts).unwrap();
    let mut got = trace(&sys, &sc, 2);
    simulate(&sys, &mut host, &sc, &mut got).unwrap();
    assert_eq!(host.stop_reason(), None);
    assert!(bits(&got) == bits(&want), "a late reply changed the run");
    let stats = host.stats().clone();
    assert!(stats.retries >= 4, "{stats:?}");
    assert!(stats.duplicates >= 3, "{stats:?}");
    drop(host);
    let (_, steps, counts) = device.join().unwrap();
    assert!(counts.delayed >= 4, "{counts:?}");
    assert_eq!(steps, 120, "a retried sample is not stepped twice");
}

/// A controller that returns NaN from sample `at` on.
#[derive(Clone)]
struct NanAt {
    at: u32,
    k: u32,
}
impl tiller_core::Controller<f64> for NanAt {
    fn n_measurements(&self) -> usize {
        2
    }
    fn n_references(&self) -> usize {
        2
    }
    fn n_controls(&self) -> usize {
        2
    }
    fn step(&mut self, _y: &[f64], _r: &[f64], u: &mut [f64]) {
        let v = if self.k >= self.at { f64::NAN } else { 0.1 };
        u.iter_mut().for_each(|x| *x = v);
        self.k += 1;
    }
    fn reset(&mut self) {
        self.k = 0;
    }
}

#[test]
fn a_nan_control_stops_the_run_at_its_sample_without_a_row() {
    let (sys, _, sc) = heli();
    let (host_end, dev_end) = duplex();
    let device = spawn_device(
        NanAt { at: 50, k: 0 },
        Format::F64,
        0.05,
        dev_end,
        Faults::default(),
    );
    let mut host = HilHost::connect(host_end, (2, 2, 2), 0.05, fast()).unwrap();
    let mut got = trace(&sys, &sc, 2);
    let out = simulate(&sys, &mut host, &sc, &mut got).unwrap();
    assert_eq!(host.stop_reason(), Some(StopReason::NanControl));
    assert_eq!(out.diverged_at, Some(50));
    assert_eq!(got.len(), 50, "no row for the NaN sample");
    assert!(got.u.iter().all(|v| v.is_finite()));
    drop(host);
    let _ = device.join().unwrap();
}
