//! The real-time DAQ loop (the helicopter thesis's "DaqDuino" setup): the controller runs
//! on the PC at a fixed Ts on the monotonic clock, the board is a data-acquisition front
//! end speaking the same protocol (docs/protocol.md, docs/hil.md). After HELLO (answered
//! with nr = 0) the board sends MEASURE(k, y) — and again after applying each CONTROL —
//! and the PC answers CONTROL(k, u).
//!
//! [`run_daq`] is the loop: wait for sample k's start, step the controller with the
//! measurement of MEASURE(k) and r(k), apply the actuator limits, send CONTROL(k, u), log
//! the row, take MEASURE(k + 1) as soon as it comes. Any stop — SIGINT, a timeout, a
//! closed port, a NaN control — sends the safe output with the next k (the board applies
//! it) and RESET, so the plant is left at rest; a completed run ends with RESET.

use crate::host::{FrameReader, Opened, check_hello, closed, open};
use crate::pace::Clock;
use crate::{HilError, HilOptions, HilStats, Link, StopReason};
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use tiller::signal::Profile;
use tiller::sim::Limits;
use tiller_core::Controller;
use tiller_core::frame::{Format, Hello, MsgType, control_payload, encode_frame, read_reals};

/// The PC end of a DAQ session.
#[derive(Debug)]
pub struct DaqHost<L: Link> {
    link: L,
    hello: Hello,
    opts: HilOptions,
    frames: FrameReader,
    seq: u16,
    stats: HilStats,
    wire: Vec<u8>,
    payload: Vec<u8>,
    /// The last CONTROL frame sent (resent when its MEASURE does not come) and when.
    last: Option<(Vec<u8>, Instant)>,
}

impl<L: Link> DaqHost<L> {
    /// Opens a session with a DAQ board: HELLO until it answers, then checks that it is a
    /// board (nr = 0) with the experiment's ny measurements, nu controls and sample time.
    pub fn connect(
        mut link: L,
        (ny, nu): (usize, usize),
        ts: f64,
        opts: HilOptions,
    ) -> Result<Self, HilError> {
        let values = ny.max(nu);
        let Opened {
            frames,
            wire,
            seq,
            hello,
            stats,
        } = open(&mut link, values, &opts)?;
        if hello.nr != 0 {
            return Err(HilError::NotDaq(hello.nr));
        }
        check_hello(&hello, (ny, 0, nu), ts)?;
        Ok(DaqHost {
            link,
            hello,
            opts,
            frames,
            seq,
            stats,
            wire,
            payload: vec![0u8; 4 + 8 * values],
            last: None,
        })
    }

    /// The board's number format.
    pub fn format(&self) -> Format {
        self.hello.format
    }

    /// What the session has counted; `rtt_us` is CONTROL(k) sent to MEASURE(k + 1) in.
    pub fn stats(&self) -> &HilStats {
        &self.stats
    }

    fn send(&mut self, ty: MsgType, n: usize) -> Result<usize, StopReason> {
        let len = encode_frame(ty, self.seq, &self.payload[..n], &mut self.wire)
            .expect("sized at connect");
        self.seq = self.seq.wrapping_add(1);
        self.link.send(&self.wire[..len]).map_err(closed)?;
        self.stats.bytes_sent += len as u64;
        Ok(len)
    }

    /// Waits for MEASURE(k, y). When it does not come within the timeout, the request is
    /// repeated: the last CONTROL resent identically (the board answers a repeated k
    /// with its cached MEASURE, without a plant step), or HELLO before the first sample;
    /// after every retry, `Timeout`.
    pub fn measure(&mut self, k: u32, y: &mut [f64]) -> Result<(), StopReason> {
        let fmt = self.hello.format;
        for attempt in 0..=self.opts.retries {
            if attempt > 0 {
                self.stats.retries += 1;
                match &self.last {
                    Some((frame, _)) => {
                        let f = frame.clone();
                        self.link.send(&f).map_err(closed)?;
                        self.stats.bytes_sent += f.len() as u64;
                    }
                    None => {
                        self.send(MsgType::Hello, 0)?;
                    }
                }
            }
            let deadline = Instant::now() + self.opts.timeout;
            loop {
                let got = self.frames.next(&mut self.link, deadline).map_err(closed);
                self.stats.frames_rejected = self.frames.rejected();
                self.stats.bytes_received = self.frames.received;
                match got? {
                    None => break,
                    Some((MsgType::Measure, p)) => match read_reals(fmt, &p, y) {
                        Ok(kk) if kk == k => {
                            if let Some((_, at)) = &self.last {
                                self.stats.rtt_us.push(at.elapsed().as_secs_f64() * 1e6);
                            }
                            return Ok(());
                        }
                        Ok(_) => self.stats.duplicates += 1,
                        Err(_) => self.stats.bad_payloads += 1,
                    },
                    Some(_) => {}
                }
            }
        }
        Err(StopReason::Timeout)
    }

    /// Sends CONTROL(k, u).
    pub fn control(&mut self, k: u32, u: &[f64]) -> Result<(), StopReason> {
        let n = control_payload(self.hello.format, k, u, &mut self.payload).expect("sized");
        let len = self.send(MsgType::Control, n)?;
        self.last = Some((self.wire[..len].to_vec(), Instant::now()));
        Ok(())
    }

    /// The end of a completed run: RESET, best effort.
    pub fn finish(&mut self) {
        let _ = self.send(MsgType::Reset, 0);
    }

    /// The safe stop: CONTROL(k, u_safe) for the next sample k, then RESET, both best
    /// effort (the link may be what failed).
    pub fn safe_stop(&mut self, k: u32, u_safe: &[f64]) {
        let _ = self.control(k, u_safe);
        let _ = self.send(MsgType::Reset, 0);
    }
}

/// What a DAQ run does besides the controller: its sample time, length, references and
/// actuator handling.
#[derive(Clone, Debug)]
pub struct DaqConfig {
    /// The sample time.
    pub ts: f64,
    /// Samples to run.
    pub n_steps: usize,
    /// The references r(k) = refs(k·Ts).
    pub refs: Profile,
    /// The simulation's actuator limits (`[simulation] saturation`), applied as the
    /// simulator applies them, so the log equals `simulate`'s.
    pub limits: Limits,
    /// `[daq] u_min`, `u_max`: the board's output range, applied after `limits`.
    pub u_min: Option<Vec<f64>>,
    /// See `u_min`.
    pub u_max: Option<Vec<f64>>,
    /// `[daq] u_safe`: the output sent on any stop (default zero).
    pub u_safe: Vec<f64>,
}

/// One sample of a DAQ run, as logged.
#[derive(Clone, Copy, Debug)]
pub struct DaqRow<'a> {
    /// The sample.
    pub k: usize,
    /// t = k·Ts.
    pub t: f64,
    /// r(k).
    pub r: &'a [f64],
    /// The measurement MEASURE(k) brought.
    pub y: &'a [f64],
    /// The control sent.
    pub u: &'a [f64],
    /// Wall-clock time of the CONTROL, s since the first sample's start.
    pub wall_s: f64,
    /// How late the sample's wake-up was, µs.
    pub late_us: f64,
}

/// How a DAQ run went.
#[derive(Clone, Debug, PartialEq)]
pub struct DaqOutcome {
    /// Samples whose CONTROL was sent.
    pub samples: usize,
    /// Why it stopped early, if it did.
    pub stop: Option<StopReason>,
    /// Samples whose CONTROL went out after the next sample's start.
    pub deadline_misses: usize,
    /// Each sample's wake-up lateness, µs.
    pub lateness_us: Vec<f64>,
    /// Wall time of the run.
    pub elapsed: Duration,
}

/// The DAQ loop: `ctrl` on the PC, paced at Ts, against the board behind `host`;
/// `log` gets each row as its CONTROL goes out. A set `stop` flag ends the run at the
/// next sample (`Interrupted`). Every stop sends the safe output with the next k.
pub fn run_daq<L: Link, C: Controller<f64> + ?Sized>(
    host: &mut DaqHost<L>,
    ctrl: &mut C,
    cfg: &DaqConfig,
    stop: &AtomicBool,
    log: &mut dyn FnMut(DaqRow),
) -> DaqOutcome {
    let (ny, nr, nu) = (
        ctrl.n_measurements(),
        ctrl.n_references(),
        ctrl.n_controls(),
    );
    let (mut y, mut r, mut u, mut u_prev) =
        (vec![0.0; ny], vec![0.0; nr], vec![0.0; nu], vec![0.0; nu]);
    let mut clock = Clock::new(Duration::from_secs_f64(cfg.ts));
    let period = clock.period();
    let mut misses = 0;
    let start = Instant::now();
    let mut reason = None;
    let mut k = 0usize;
    // MEASURE(k + 1) is taken as soon as the board sends it, right after CONTROL(k), so
    // the round trip is measured; it is used at sample k + 1's start.
    if cfg.n_steps > 0
        && let Err(why) = host.measure(0, &mut y)
    {
        reason = Some(why);
    }
    while reason.is_none() && k < cfg.n_steps {
        let late = clock.wait(k as u64);
        if stop.load(Ordering::SeqCst) {
            reason = Some(StopReason::Interrupted);
            break;
        }
        let t = k as f64 * cfg.ts;
        if nr > 0 {
            let at = cfg.refs.at(t);
            r.copy_from_slice(&at[..nr]);
        }
        ctrl.step(&y, &r, &mut u);
        if !cfg.limits.is_none() {
            cfg.limits.apply(&mut u, &u_prev, cfg.ts);
            u_prev.copy_from_slice(&u);
        }
        for (i, v) in u.iter_mut().enumerate() {
            if let Some(lo) = &cfg.u_min {
                *v = v.max(lo[i]);
            }
            if let Some(hi) = &cfg.u_max {
                *v = v.min(hi[i]);
            }
        }
        if u.iter().any(|v| !v.is_finite()) {
            reason = Some(StopReason::NanControl);
            break;
        }
        if let Err(why) = host.control(k as u32, &u) {
            reason = Some(why);
            break;
        }
        if clock.since(k as u64) > period {
            misses += 1;
        }
        log(DaqRow {
            k,
            t,
            r: &r,
            y: &y,
            u: &u,
            wall_s: start.elapsed().as_secs_f64(),
            late_us: late.as_secs_f64() * 1e6,
        });
        k += 1;
        if k < cfg.n_steps
            && let Err(why) = host.measure(k as u32, &mut y)
        {
            reason = Some(why);
        }
    }
    match reason {
        Some(_) => host.safe_stop(k as u32, &cfg.u_safe),
        // The run is over: the board ends its session (a real board stops its outputs).
        None => host.finish(),
    }
    DaqOutcome {
        samples: k,
        stop: reason,
        deadline_misses: misses,
        lateness_us: clock.lateness_us().to_vec(),
        elapsed: start.elapsed(),
    }
}

/// The DAQ log as CSV, each row flushed as it is written: `t`, `r_i`, the measurements
/// (`y_i`, or `x_i` when the controller reads the state), `u_i` — `simulate --csv`'s
/// names and number format — then `t_wall` (s), `late_us` and, with a calibration,
/// `cal_i` = gain_i·y_i + offset_i.
pub struct DaqLog<W: Write> {
    out: W,
    cal: Option<(Vec<f64>, Vec<f64>)>,
    row: String,
    err: Option<std::io::Error>,
}

impl<W: Write> DaqLog<W> {
    /// Writes the header: `nr` references, `ny` measurements named `y_`/`x_`
    /// (`measured`), `nu` controls, the calibration (gain, offset per measurement).
    pub fn new(
        mut out: W,
        (nr, ny, nu): (usize, usize, usize),
        measured: &str,
        cal: Option<(Vec<f64>, Vec<f64>)>,
    ) -> std::io::Result<Self> {
        let mut head = vec!["t".to_string()];
        head.extend((0..nr).map(|i| format!("r_{i}")));
        head.extend((0..ny).map(|i| format!("{measured}{i}")));
        head.extend((0..nu).map(|i| format!("u_{i}")));
        head.push("t_wall".into());
        head.push("late_us".into());
        if cal.is_some() {
            head.extend((0..ny).map(|i| format!("cal_{i}")));
        }
        writeln!(out, "{}", head.join(","))?;
        out.flush()?;
        Ok(DaqLog {
            out,
            cal,
            row: String::new(),
            err: None,
        })
    }

    /// Writes and flushes one row (the first error is kept for [`DaqLog::finish`]).
    pub fn row(&mut self, row: &DaqRow) {
        use std::fmt::Write as _;
        if self.err.is_some() {
            return;
        }
        self.row.clear();
        let _ = write!(self.row, "{}", row.t);
        for v in row.r.iter().chain(row.y).chain(row.u) {
            let _ = write!(self.row, ",{v}");
        }
        let _ = write!(self.row, ",{},{}", row.wall_s, row.late_us);
        if let Some((g, o)) = &self.cal {
            for (i, v) in row.y.iter().enumerate() {
                let _ = write!(self.row, ",{}", g[i] * v + o[i]);
            }
        }
        self.row.push('\n');
        if let Err(e) = self
            .out
            .write_all(self.row.as_bytes())
            .and_then(|()| self.out.flush())
        {
            self.err = Some(e);
        }
    }

    /// The first write error, if any.
    pub fn finish(mut self) -> std::io::Result<W> {
        match self.err.take() {
            Some(e) => Err(e),
            None => Ok(self.out),
        }
    }
}
