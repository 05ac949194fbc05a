//! The DAQ board emulator (`tiller device --role daq`): a simulated plant behind a link,
//! sampled and actuated as a data-acquisition board would be. It is the controller of
//! tiller's own simulator: each `step` sends the plant's measurement as MEASURE(k, y) and
//! returns the u of the PC's CONTROL(k, u), so the plant advances by exactly one sample
//! per CONTROL and the board's run is `tiller simulate`'s bit for bit when the PC runs
//! the design's controller.
//!
//! Session rules: the first HELLO is answered (nr = 0) before MEASURE(0); a repeated
//! CONTROL(k − 1) means MEASURE(k) was lost and is answered by resending it, without a
//! plant step; a HELLO before the first CONTROL is answered again with MEASURE(0); RESET,
//! a HELLO later in the run, or the link closing ends the session (the simulator's run
//! stops there, as at a NaN control).

use crate::host::FrameReader;
use crate::{Link, LinkError};
use std::io::Write;
use std::time::{Duration, Instant};
use tiller_core::Controller;
use tiller_core::frame::{
    Format, Hello, MsgType, control_payload, encode_frame, max_frame_len, read_reals,
};

/// How a board session ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SessionEnd {
    /// The run went to its last sample.
    Completed,
    /// The PC sent RESET (its run stopped).
    Reset,
    /// A new HELLO came mid-run (the PC started again); it is answered by the next
    /// session.
    Hello,
    /// The link closed or failed: no further session.
    Closed,
    /// No HELLO came for the idle time.
    Idle,
}

/// The board end: ny measurements out, nu controls in, at sample time ts.
pub struct DaqBoard<L: Link> {
    link: L,
    format: Format,
    ts: f64,
    dims: (usize, usize, usize),
    idle: Duration,
    frames: FrameReader,
    seq: u16,
    k: u32,
    /// The session is open (HELLO answered).
    open: bool,
    /// A HELLO came that the next session answers.
    pending_hello: bool,
    end: Option<SessionEnd>,
    /// The last MEASURE frame sent.
    last: Vec<u8>,
    payload: Vec<u8>,
    log: Option<Box<dyn Write + Send>>,
    applied: u64,
    sessions: u64,
    stop: Option<&'static std::sync::atomic::AtomicBool>,
}

impl<L: Link> DaqBoard<L> {
    /// A board speaking `format` for a plant with `ny` measurements (what the controller
    /// reads), `nr` references (ignored: the PC has them) and `nu` controls; `idle`: how
    /// long to wait for a HELLO before the session ends as `Idle` (within a session the
    /// board waits for the PC however long it takes, unless [`DaqBoard::stop_on`]'s flag
    /// is set).
    pub fn new(
        link: L,
        format: Format,
        (ny, nr, nu): (usize, usize, usize),
        ts: f64,
        idle: Duration,
    ) -> Self {
        DaqBoard {
            link,
            format,
            ts,
            dims: (ny, nr, nu),
            idle,
            frames: FrameReader::new(),
            seq: 0,
            k: 0,
            open: false,
            pending_hello: false,
            end: None,
            last: Vec::new(),
            payload: vec![0u8; 4 + 8 * ny.max(nu).max(2)],
            log: None,
            applied: 0,
            sessions: 0,
            stop: None,
        }
    }

    /// Records every CONTROL applied (`k,u_0,…`, a row per CONTROL, flushed), so a safe
    /// stop is seen; writes the header.
    pub fn log_to(&mut self, mut w: Box<dyn Write + Send>) -> std::io::Result<()> {
        let mut head = vec!["k".to_string()];
        head.extend((0..self.dims.2).map(|i| format!("u_{i}")));
        writeln!(w, "{}", head.join(","))?;
        w.flush()?;
        self.log = Some(w);
        Ok(())
    }

    /// Ends the session at the next idle wait once `flag` is set (SIGTERM): a wait for
    /// the PC's CONTROL is otherwise unbounded, since the PC sets the pace.
    pub fn stop_on(&mut self, flag: &'static std::sync::atomic::AtomicBool) {
        self.stop = Some(flag);
    }

    fn stopped(&self) -> bool {
        self.stop
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::SeqCst))
    }

    /// Starts the next session (after [`Controller::step`] has ended one): how the last
    /// one ended, and `Closed` stays final.
    pub fn next_session(&mut self) -> Option<SessionEnd> {
        let end = self.end.take();
        if end == Some(SessionEnd::Closed) {
            self.end = end;
        }
        self.open = false;
        self.k = 0;
        end
    }

    /// How the current session ended, if it has.
    pub fn ended(&self) -> Option<SessionEnd> {
        self.end
    }

    /// CONTROLs applied over every session.
    pub fn applied(&self) -> u64 {
        self.applied
    }

    /// Sessions opened by a HELLO.
    pub fn sessions(&self) -> u64 {
        self.sessions
    }

    fn send(&mut self, ty: MsgType, n: usize) -> Result<Vec<u8>, LinkError> {
        let mut wire = vec![0u8; max_frame_len(n)];
        let len = encode_frame(ty, self.seq, &self.payload[..n], &mut wire).expect("sized");
        self.seq = self.seq.wrapping_add(1);
        wire.truncate(len);
        self.link.send(&wire)?;
        Ok(wire)
    }

    fn answer_hello(&mut self) -> Result<(), LinkError> {
        let (ny, _, nu) = self.dims;
        let hello = Hello {
            format: self.format,
            ny: ny as u16,
            nr: 0,
            nu: nu as u16,
            ts: self.ts,
        };
        let n = hello.write(&mut self.payload).expect("15 bytes");
        self.send(MsgType::Hello, n)?;
        self.open = true;
        Ok(())
    }

    /// Waits for the HELLO that opens a session.
    fn open_session(&mut self) -> Result<bool, LinkError> {
        if std::mem::take(&mut self.pending_hello) {
            self.answer_hello()?;
            self.sessions += 1;
            return Ok(true);
        }
        let deadline = Instant::now() + self.idle;
        while let Some((ty, _)) = self.frames.next(&mut self.link, deadline)? {
            if ty == MsgType::Hello {
                self.answer_hello()?;
                self.sessions += 1;
                return Ok(true);
            }
        }
        self.end = Some(SessionEnd::Idle);
        Ok(false)
    }

    /// One sample: MEASURE(k, y) out, CONTROL(k, u) in; `Err` ends the session.
    fn exchange(&mut self, y: &[f64], u: &mut [f64]) -> Result<(), SessionEnd> {
        let gone = |_| SessionEnd::Closed;
        if !self.open && !self.open_session().map_err(gone)? {
            return Err(SessionEnd::Idle);
        }
        let n = control_payload(self.format, self.k, y, &mut self.payload).expect("sized");
        self.last = self.send(MsgType::Measure, n).map_err(gone)?;
        loop {
            let deadline = Instant::now() + self.idle;
            let Some((ty, p)) = self.frames.next(&mut self.link, deadline).map_err(gone)? else {
                // Silence within a session: the PC is pacing (or paused); wait on.
                if self.stopped() {
                    return Err(SessionEnd::Idle);
                }
                continue;
            };
            match ty {
                MsgType::Control => match read_reals(self.format, &p, u) {
                    Ok(kc) if kc == self.k => {
                        self.record(kc, u);
                        self.k = self.k.wrapping_add(1);
                        return Ok(());
                    }
                    // MEASURE(k) was lost: the PC repeats CONTROL(k − 1).
                    Ok(kc) if kc.wrapping_add(1) == self.k => {
                        let f = self.last.clone();
                        self.link.send(&f).map_err(gone)?;
                    }
                    _ => {}
                },
                MsgType::Hello if self.k == 0 => {
                    self.answer_hello().map_err(gone)?;
                    let f = self.last.clone();
                    self.link.send(&f).map_err(gone)?;
                }
                MsgType::Hello => {
                    self.pending_hello = true;
                    return Err(SessionEnd::Hello);
                }
                MsgType::Reset => return Err(SessionEnd::Reset),
                _ => {}
            }
        }
    }

    fn record(&mut self, k: u32, u: &[f64]) {
        self.applied += 1;
        if let Some(w) = self.log.as_mut() {
            let mut row = k.to_string();
            for v in u {
                row.push_str(&format!(",{v}"));
            }
            row.push('\n');
            if w.write_all(row.as_bytes())
                .and_then(|()| w.flush())
                .is_err()
            {
                self.log = None;
            }
        }
    }
}

impl<L: Link> Controller<f64> for DaqBoard<L> {
    fn n_measurements(&self) -> usize {
        self.dims.0
    }
    fn n_references(&self) -> usize {
        self.dims.1
    }
    fn n_controls(&self) -> usize {
        self.dims.2
    }
    /// The plant's measurement y out, the PC's control in; NaN controls once the session
    /// has ended, which stop the simulator's run.
    fn step(&mut self, y: &[f64], _r: &[f64], u: &mut [f64]) {
        if self.end.is_none() {
            match self.exchange(y, u) {
                Ok(()) => return,
                Err(end) => self.end = Some(end),
            }
        }
        u.iter_mut().for_each(|v| *v = f64::NAN);
    }
    fn reset(&mut self) {
        self.k = 0;
    }
}

impl<L: Link> std::fmt::Debug for DaqBoard<L> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DaqBoard")
            .field("format", &self.format)
            .field("dims", &self.dims)
            .field("k", &self.k)
            .field("end", &self.end)
            .finish()
    }
}
