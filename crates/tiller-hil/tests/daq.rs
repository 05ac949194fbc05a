//! The real-time DAQ loop against the board emulator on another thread: the PC's rows
//! (its measurements and controls) equal `simulate`'s trace bit for bit — with noise,
//! limits and disturbances on the helicopter, over a lossy link on the USV — and every
//! stop (interrupt, a vanished board) sends the safe output, which the board applies and
//! logs.

use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::Duration;

mod common;
use tiller::linalg::diag;
use tiller::lti::StateSpace;
use tiller::sim::{Feedback, Limits, Noise, Profile, Scenario, Trace, simulate};
use tiller_core::frame::Format;
use tiller_hil::{
    ChannelLink, DaqBoard, DaqConfig, DaqHost, DaqRow, Faults, FaultyLink, HilOptions, SessionEnd,
    StopReason, duplex, run_daq,
};

/// A `Write` into a shared buffer, to read the board's log afterwards.
#[derive(Clone, Default)]
struct Shared(Arc<Mutex<Vec<u8>>>);
impl std::io::Write for Shared {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(b);
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The board on its own thread: one session of `sc` on `sys`, faults injected into what
/// it sends; joins to how the session ended and the CONTROLs it applied.
fn spawn_board(
    sys: StateSpace,
    sc: Scenario,
    dims: (usize, usize, usize),
    ts: f64,
    link: ChannelLink,
    faults: Faults,
    log: Shared,
) -> thread::JoinHandle<(Option<SessionEnd>, u64)> {
    thread::spawn(move || {
        let link = FaultyLink::new(link, faults);
        let mut board = DaqBoard::new(link, Format::F64, dims, ts, Duration::from_secs(10));
        board.log_to(Box::new(log)).unwrap();
        let _ = simulate(&sys, &mut board, &sc, &mut ());
        (board.next_session(), board.applied())
    })
}

fn config(sc: &Scenario, ts: f64, nu: usize) -> DaqConfig {
    DaqConfig {
        ts,
        n_steps: sc.n_steps,
        refs: sc.refs.clone(),
        limits: sc.limits.clone(),
        u_min: None,
        u_max: None,
        u_safe: vec![0.0; nu],
    }
}

fn opts() -> HilOptions {
    HilOptions {
        timeout: Duration::from_millis(50),
        ..HilOptions::default()
    }
}

#[test]
fn helicopter_lqg_through_the_daq_loop_is_the_simulation_bit_for_bit() {
    let (h, d) = common::heli_lqg();
    let sc = Scenario {
        feedback: Feedback::Output,
        x0: vec![0.1, -0.2, 0.0, 0.0],
        refs: Profile::steps(vec![(0.0, vec![1.5, 0.4]), (1.0, vec![1.3, 0.5])], 2).unwrap(),
        n_steps: 40,
        noise: Some(Noise::new(h.gamma.clone(), &diag(&h.w_var), &diag(&h.v_var), 5).unwrap()),
        limits: Limits {
            min: Some(vec![0.0, 0.0]),
            max: Some(vec![0.55, 5.0]),
            rate: Some(vec![4.0, 40.0]),
        },
        disturbances: Profile::steps(vec![(0.5, vec![0.05, -0.05])], 2).unwrap(),
    };
    let mut want = Trace::with_capacity((4, 2, 2, 2), sc.n_steps);
    simulate(&h.model, &mut d.runtime(), &sc, &mut want).unwrap();

    let (pc_end, board_end) = duplex();
    let log = Shared::default();
    let board = spawn_board(
        h.model.clone(),
        sc.clone(),
        (2, 2, 2),
        0.05,
        board_end,
        Faults::default(),
        log.clone(),
    );
    let mut host = DaqHost::connect(pc_end, (2, 2), 0.05, opts()).unwrap();
    let (mut ys, mut us) = (Vec::new(), Vec::new());
    let stop = AtomicBool::new(false);
    let out = run_daq(
        &mut host,
        &mut d.runtime(),
        &config(&sc, 0.05, 2),
        &stop,
        &mut |row: DaqRow| {
            ys.extend_from_slice(row.y);
            us.extend_from_slice(row.u);
            assert_eq!(row.t, row.k as f64 * 0.05);
        },
    );
    assert_eq!(out.stop, None);
    assert_eq!(out.samples, 40);
    assert_eq!(out.deadline_misses, 0);
    assert_eq!(ys, want.y, "the measurements the board sent are simulate's");
    assert_eq!(us, want.u, "the PC's controls are simulate's");
    // Paced: 40 samples take at least 39 periods.
    assert!(out.elapsed >= Duration::from_millis(39 * 50));
    let (end, applied) = board.join().unwrap();
    assert_eq!(end, None, "the board's run completed");
    assert_eq!(applied, 40);
    let text = String::from_utf8(log.0.lock().unwrap().clone()).unwrap();
    assert_eq!(text.lines().count(), 41);
    assert!(text.starts_with("k,u_0,u_1\n0,"));
}

fn usv(ts: f64) -> (StateSpace, tiller::design::Dlqti, Scenario) {
    let (sys, d) = common::usv_dlqti(ts);
    let sc = Scenario::new(300)
        .feedback(Feedback::State)
        .refs(Profile::steps(vec![(0.0, vec![1.0, 0.5, 0.2])], 3).unwrap());
    (sys, d, sc)
}

#[test]
fn usv_dlqt_i_over_a_lossy_link_recovers_and_still_equals_the_simulation() {
    let ts = 0.002;
    let (sys, d, sc) = usv(ts);
    let mut want = Trace::with_capacity((3, 3, 3, 3), sc.n_steps);
    simulate(&sys, &mut d.runtime(), &sc, &mut want).unwrap();
    let (pc_end, board_end) = duplex();
    // Every 17th MEASURE the board sends is lost on the line.
    let faults = Faults {
        drop_every: Some(17),
        skip: 1,
        ..Faults::default()
    };
    let board = spawn_board(
        sys.clone(),
        sc.clone(),
        (3, 3, 3),
        ts,
        board_end,
        faults,
        Shared::default(),
    );
    let mut o = opts();
    o.timeout = Duration::from_millis(5);
    let mut host = DaqHost::connect(pc_end, (3, 3), ts, o).unwrap();
    let (mut xs, mut us) = (Vec::new(), Vec::new());
    let out = run_daq(
        &mut host,
        &mut d.runtime(),
        &config(&sc, ts, 3),
        &AtomicBool::new(false),
        &mut |row: DaqRow| {
            xs.extend_from_slice(row.y);
            us.extend_from_slice(row.u);
        },
    );
    assert_eq!(out.stop, None);
    assert_eq!(xs, want.x, "the states the board sent are simulate's");
    assert_eq!(us, want.u);
    assert!(host.stats().retries >= 15, "{:?}", host.stats().retries);
    let (_, applied) = board.join().unwrap();
    assert_eq!(applied, 300, "a retry never steps the plant twice");
}

#[test]
fn an_interrupt_sends_the_safe_output_which_the_board_applies() {
    let ts = 0.002;
    let (sys, d, sc) = usv(ts);
    let (pc_end, board_end) = duplex();
    let log = Shared::default();
    let board = spawn_board(
        sys,
        sc.clone(),
        (3, 3, 3),
        ts,
        board_end,
        Faults::default(),
        log.clone(),
    );
    let mut host = DaqHost::connect(pc_end, (3, 3), ts, opts()).unwrap();
    let stop = AtomicBool::new(false);
    let mut cfg = config(&sc, ts, 3);
    cfg.u_safe = vec![0.25, -0.5, 0.0];
    let out = run_daq(
        &mut host,
        &mut d.runtime(),
        &cfg,
        &stop,
        &mut |row: DaqRow| {
            if row.k == 99 {
                stop.store(true, std::sync::atomic::Ordering::SeqCst);
            }
        },
    );
    assert_eq!(out.stop, Some(StopReason::Interrupted));
    assert_eq!(out.samples, 100);
    let (end, applied) = board.join().unwrap();
    assert_eq!(
        end,
        Some(SessionEnd::Reset),
        "RESET follows the safe output"
    );
    assert_eq!(applied, 101, "100 samples and the safe output");
    let text = String::from_utf8(log.0.lock().unwrap().clone()).unwrap();
    assert_eq!(text.lines().last().unwrap(), "100,0.25,-0.5,0");
}

#[test]
fn a_vanished_board_stops_the_run_with_the_samples_before_it() {
    let ts = 0.002;
    let (sys, d, sc) = usv(ts);
    let (pc_end, board_end) = duplex();
    // HELLO answer and 50 MEASUREs, then the board is unplugged.
    let faults = Faults {
        close_after: Some(51),
        ..Faults::default()
    };
    let board = spawn_board(
        sys,
        sc.clone(),
        (3, 3, 3),
        ts,
        board_end,
        faults,
        Shared::default(),
    );
    let mut host = DaqHost::connect(pc_end, (3, 3), ts, opts()).unwrap();
    let mut rows = 0;
    let out = run_daq(
        &mut host,
        &mut d.runtime(),
        &config(&sc, ts, 3),
        &AtomicBool::new(false),
        &mut |_row: DaqRow| rows += 1,
    );
    let (end, _) = board.join().unwrap();
    assert_eq!(end, Some(SessionEnd::Closed));
    assert!(
        matches!(
            out.stop,
            Some(StopReason::DeviceClosed) | Some(StopReason::Timeout)
        ),
        "{:?}",
        out.stop
    );
    // The board's end closes after MEASURE(49): CONTROL(49) goes out, or finds the
    // link already gone.
    assert!((49..=50).contains(&out.samples), "{}", out.samples);
    assert_eq!(rows, out.samples);
}

#[test]
fn a_controller_device_is_not_a_daq_board() {
    let (sys, d, _) = usv(0.1);
    let _ = sys;
    let (pc_end, dev_end) = duplex();
    let dev = thread::spawn(move || {
        let mut link = dev_end;
        let mut dev = tiller_hil::Device::new(d.runtime(), Format::F64, 0.1);
        let _ = dev.serve(&mut link, Duration::from_secs(5));
    });
    let err = DaqHost::connect(pc_end, (3, 3), 0.1, opts()).unwrap_err();
    assert!(err.to_string().contains("nr=3"), "{err}");
    assert!(err.to_string().contains("not a DAQ board"), "{err}");
    dev.join().unwrap();
}
