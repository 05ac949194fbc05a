//! The lockstep HIL host: the device's controller seen as a [`Controller`], so that
//! tiller's own simulator runs the loop. Each sample it sends MEASURE(k, y, r), waits for
//! CONTROL(k, u) and only then lets the plant advance (the USV thesis's event-driven
//! synchronisation). With a lossless link and the same number format the run is the
//! simulation's bit for bit; a link fault stops it at that sample (the control comes back
//! NaN, which the simulator treats as the end of the run) with [`HilHost::stop_reason`].
//!
//! Session rules (docs/protocol.md): the host speaks first with HELLO until answered,
//! adopts the device's number format and checks its sizes and sample time; a retry
//! resends the identical MEASURE (same k and values), and replies to other samples are
//! dropped.

use crate::{Link, LinkError};
use std::time::{Duration, Instant};
use thiserror::Error;
use tiller_core::Controller;
use tiller_core::frame::{
    Decoder, Format, FrameError, Hello, MsgType, encode_frame, max_frame_len, measure_payload,
    read_error, read_reals,
};

/// The largest frame the host decodes (a MEASURE of about 500 f64 values).
pub const MAX_FRAME: usize = 4096;

/// Timeouts and retries of a session.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HilOptions {
    /// How long to wait for each CONTROL (`--timeout-ms`, default 100 ms).
    pub timeout: Duration,
    /// Resends of a MEASURE before the run stops (`--retries`, default 3).
    pub retries: u32,
    /// How long to keep sending HELLO (`--connect-timeout`, default 5 s).
    pub connect_timeout: Duration,
    /// The interval between HELLOs (100 ms).
    pub hello_every: Duration,
}

impl Default for HilOptions {
    fn default() -> Self {
        HilOptions {
            timeout: Duration::from_millis(100),
            retries: 3,
            connect_timeout: Duration::from_secs(5),
            hello_every: Duration::from_millis(100),
        }
    }
}

/// Why a session could not start.
#[derive(Debug, Error)]
pub enum HilError {
    /// The link failed.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// The device answers in another protocol version.
    #[error(
        "the device speaks protocol version {0}; this tiller speaks version {v}",
        v = tiller_core::frame::VERSION
    )]
    Version(u8),
    /// No HELLO answer came.
    #[error("the device did not answer HELLO within {0:?}")]
    NoHello(Duration),
    /// The device's sizes are not the experiment's.
    #[error(
        "dimensions differ: device ny={dny} nr={dnr} nu={dnu}, experiment ny={ny} nr={nr} nu={nu}"
    )]
    Dimensions {
        /// Device measurements.
        dny: u16,
        /// Device references.
        dnr: u16,
        /// Device controls.
        dnu: u16,
        /// Experiment measurements.
        ny: usize,
        /// Experiment references.
        nr: usize,
        /// Experiment controls.
        nu: usize,
    },
    /// The device's sample time is not the experiment's.
    #[error("sample times differ: device ts={device} s, experiment ts={experiment} s")]
    SampleTime {
        /// The device's.
        device: f64,
        /// The experiment's.
        experiment: f64,
    },
    /// The device answered with an ERROR frame.
    #[error("the device reports error {code}: {message}")]
    Device {
        /// Its code.
        code: u8,
        /// Its message.
        message: String,
    },
    /// `tiller run` found a controller device, not a DAQ board (its HELLO has nr ≠ 0).
    #[error(
        "the device answered HELLO with nr={0}: it runs a controller (use `tiller hil`), not a DAQ board (nr=0)"
    )]
    NotDaq(u16),
    /// The frames would not fit the codec's buffer.
    #[error("a MEASURE of {0} values does not fit a {MAX_FRAME}-byte frame")]
    TooLarge(usize),
}

/// Why a run stopped before its end (`stop_reason` in the reports).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// The link closed (EOF, hang-up): `device_closed`.
    DeviceClosed,
    /// No CONTROL after every retry: `timeout`.
    Timeout,
    /// A CONTROL held NaN or Inf: `nan_control`.
    NanControl,
    /// The user stopped the run (SIGINT): `interrupted`.
    Interrupted,
}

impl StopReason {
    /// The name the reports use.
    pub fn name(self) -> &'static str {
        match self {
            StopReason::DeviceClosed => "device_closed",
            StopReason::Timeout => "timeout",
            StopReason::NanControl => "nan_control",
            StopReason::Interrupted => "interrupted",
        }
    }
}

/// What a session has counted.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HilStats {
    /// Frames that failed the codec's checks (CRC, COBS, version, length).
    pub frames_rejected: u32,
    /// MEASUREs resent after a timeout.
    pub retries: u32,
    /// Replies for other samples (a late answer to a retried MEASURE), dropped.
    pub duplicates: u32,
    /// CONTROLs of the wrong length for the session, dropped.
    pub bad_payloads: u32,
    /// Round trip of each sample, MEASURE sent to CONTROL decoded, µs.
    pub rtt_us: Vec<f64>,
    /// Bytes written to the link (frames and delimiters).
    pub bytes_sent: u64,
    /// Bytes read from the link.
    pub bytes_received: u64,
}

impl HilStats {
    /// (min, median, p99, max) of the round trips, µs; `None` before the first sample.
    pub fn rtt_summary(&self) -> Option<[f64; 4]> {
        if self.rtt_us.is_empty() {
            return None;
        }
        let mut v = self.rtt_us.clone();
        Some(quantiles(&mut v))
    }
}

/// (min, median, p99, max) of a non-empty sample (sorted in place), each the nearest-rank
/// value.
pub fn quantiles(v: &mut [f64]) -> [f64; 4] {
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    [v[0], at(0.5), at(0.99), v[v.len() - 1]]
}

/// The host end of a lockstep session over `L` (see the module docs).
#[derive(Debug)]
pub struct HilHost<L: Link> {
    link: L,
    hello: Hello,
    opts: HilOptions,
    frames: FrameReader,
    seq: u16,
    k: u32,
    stats: HilStats,
    fault: Option<StopReason>,
    /// (ny, nr, nu).
    dims: (usize, usize, usize),
    payload: Vec<u8>,
    wire: Vec<u8>,
}

impl<L: Link> HilHost<L> {
    /// Opens a session: HELLO every `hello_every` until the device answers (or
    /// `connect_timeout`), then checks its sizes (ny measurements, nr references, nu
    /// controls) and sample time `ts` against the experiment's, and adopts its format.
    pub fn connect(
        mut link: L,
        (ny, nr, nu): (usize, usize, usize),
        ts: f64,
        opts: HilOptions,
    ) -> Result<Self, HilError> {
        let values = (ny + nr).max(nu);
        let Opened {
            frames,
            wire,
            seq,
            hello,
            stats,
        } = open(&mut link, values, &opts)?;
        check_hello(&hello, (ny, nr, nu), ts)?;
        Ok(HilHost {
            link,
            hello,
            opts,
            frames,
            seq,
            k: 0,
            stats,
            fault: None,
            dims: (ny, nr, nu),
            payload: vec![0u8; 4 + 8 * values],
            wire,
        })
    }

    /// The device's number format.
    pub fn format(&self) -> Format {
        self.hello.format
    }

    /// Why the run stopped early, if it did.
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.fault
    }

    /// What the session has counted.
    pub fn stats(&self) -> &HilStats {
        &self.stats
    }

    /// Ends the session, handing the link back.
    pub fn into_link(self) -> L {
        self.link
    }

    /// One round trip for sample k; `Err` names the fault.
    fn exchange(&mut self, y: &[f64], r: &[f64], u: &mut [f64]) -> Result<(), StopReason> {
        let fmt = self.hello.format;
        let n = measure_payload(fmt, self.k, y, r, &mut self.payload).expect("sized at connect");
        let sent = Instant::now();
        for attempt in 0..=self.opts.retries {
            if attempt > 0 {
                self.stats.retries += 1;
            }
            let len = encode_frame(
                MsgType::Measure,
                self.seq,
                &self.payload[..n],
                &mut self.wire,
            )
            .expect("sized at connect");
            self.seq = self.seq.wrapping_add(1);
            self.link.send(&self.wire[..len]).map_err(closed)?;
            self.stats.bytes_sent += len as u64;
            let deadline = Instant::now() + self.opts.timeout;
            loop {
                let got = self.frames.next(&mut self.link, deadline).map_err(closed);
                self.stats.frames_rejected = self.frames.rejected();
                self.stats.bytes_received = self.frames.received;
                match got? {
                    None => break,
                    Some((MsgType::Control, p)) => match read_reals(fmt, &p, u) {
                        Ok(k) if k == self.k => {
                            self.stats.rtt_us.push(sent.elapsed().as_secs_f64() * 1e6);
                            if u.iter().any(|v| !v.is_finite()) {
                                return Err(StopReason::NanControl);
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
}

/// A session just opened: the frame reader, the wire buffer, the next seq, the device's
/// HELLO answer and what was counted on the way.
pub(crate) struct Opened {
    pub(crate) frames: FrameReader,
    pub(crate) wire: Vec<u8>,
    pub(crate) seq: u16,
    pub(crate) hello: Hello,
    pub(crate) stats: HilStats,
}

/// Opens a session whose frames carry at most `values` reals: [`handshake`] on fresh
/// buffers.
pub(crate) fn open<L: Link>(
    link: &mut L,
    values: usize,
    opts: &HilOptions,
) -> Result<Opened, HilError> {
    if max_frame_len(4 + 8 * values) > MAX_FRAME {
        return Err(HilError::TooLarge(values));
    }
    let mut frames = FrameReader::new();
    let mut wire = vec![0u8; MAX_FRAME];
    let (mut seq, mut sent) = (0u16, 0u64);
    let hello = handshake(link, &mut frames, &mut wire, opts, &mut seq, &mut sent)?;
    let stats = HilStats {
        frames_rejected: frames.rejected(),
        bytes_sent: sent,
        bytes_received: frames.received,
        ..HilStats::default()
    };
    Ok(Opened {
        frames,
        wire,
        seq,
        hello,
        stats,
    })
}

/// HELLO every `hello_every` until the device answers (or `connect_timeout`): its answer.
/// An ERROR frame instead is the device's refusal.
pub(crate) fn handshake<L: Link>(
    link: &mut L,
    frames: &mut FrameReader,
    wire: &mut [u8],
    opts: &HilOptions,
    seq: &mut u16,
    sent: &mut u64,
) -> Result<Hello, HilError> {
    let start = Instant::now();
    loop {
        if start.elapsed() >= opts.connect_timeout {
            return Err(HilError::NoHello(opts.connect_timeout));
        }
        let n = encode_frame(MsgType::Hello, *seq, &[], wire).map_err(frame_bug)?;
        *seq = seq.wrapping_add(1);
        link.send(&wire[..n])?;
        *sent += n as u64;
        let deadline = Instant::now() + opts.hello_every;
        if let Some(v) = frames.foreign_version {
            return Err(HilError::Version(v));
        }
        while let Some((ty, p)) = frames.next(link, deadline)? {
            match ty {
                MsgType::Hello => {
                    return Hello::read(&p).map_err(|_| HilError::Device {
                        code: 0,
                        message: format!("a HELLO answer of {} bytes, not 15", p.len()),
                    });
                }
                MsgType::Error => {
                    let (code, message) = read_error(&p).unwrap_or((0, "(unreadable)"));
                    return Err(HilError::Device {
                        code,
                        message: message.to_string(),
                    });
                }
                _ => {}
            }
        }
    }
}

/// The device's sizes and sample time against the experiment's.
pub(crate) fn check_hello(
    hello: &Hello,
    (ny, nr, nu): (usize, usize, usize),
    ts: f64,
) -> Result<(), HilError> {
    if (
        usize::from(hello.ny),
        usize::from(hello.nr),
        usize::from(hello.nu),
    ) != (ny, nr, nu)
    {
        return Err(HilError::Dimensions {
            dny: hello.ny,
            dnr: hello.nr,
            dnu: hello.nu,
            ny,
            nr,
            nu,
        });
    }
    if (hello.ts - ts).abs() > 1e-9 * ts.abs().max(hello.ts.abs()) {
        return Err(HilError::SampleTime {
            device: hello.ts,
            experiment: ts,
        });
    }
    Ok(())
}

pub(crate) fn closed(e: LinkError) -> StopReason {
    match e {
        LinkError::Timeout(_) => StopReason::Timeout,
        _ => StopReason::DeviceClosed,
    }
}

fn frame_bug(e: FrameError) -> HilError {
    HilError::Device {
        code: 0,
        message: format!("internal: a frame could not be encoded ({e:?})"),
    }
}

/// Frames from a link: bytes are taken one at a time from what has arrived, so a read
/// that brings the end of one frame and the start of the next loses neither.
#[derive(Debug)]
pub(crate) struct FrameReader {
    dec: Box<Decoder<MAX_FRAME>>,
    inbox: std::collections::VecDeque<u8>,
    /// Bytes read from the link so far.
    pub(crate) received: u64,
    /// The protocol version of a frame rejected for its version, if one came.
    pub(crate) foreign_version: Option<u8>,
}

impl FrameReader {
    pub(crate) fn new() -> Self {
        FrameReader {
            dec: Box::new(Decoder::new()),
            inbox: std::collections::VecDeque::new(),
            received: 0,
            foreign_version: None,
        }
    }

    /// Frames rejected so far.
    pub(crate) fn rejected(&self) -> u32 {
        self.dec.stats().rejected
    }

    /// The next whole frame, or `Ok(None)` once `deadline` passes; rejected frames are
    /// counted and skipped.
    pub(crate) fn next<L: Link>(
        &mut self,
        link: &mut L,
        deadline: Instant,
    ) -> Result<Option<(MsgType, Vec<u8>)>, LinkError> {
        let mut buf = [0u8; 256];
        loop {
            while let Some(b) = self.inbox.pop_front() {
                match self.dec.push(b) {
                    Some(Ok(f)) => return Ok(Some((f.ty, f.payload.to_vec()))),
                    Some(Err(FrameError::Version(v))) => self.foreign_version = Some(v),
                    _ => {}
                }
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            match link.recv(&mut buf, deadline - now) {
                Ok(n) => {
                    self.received += n as u64;
                    self.inbox.extend(&buf[..n]);
                }
                Err(LinkError::Timeout(_)) => return Ok(None),
                Err(e) => return Err(e),
            }
        }
    }
}

impl<L: Link> Controller<f64> for HilHost<L> {
    fn n_measurements(&self) -> usize {
        self.dims.0
    }
    fn n_references(&self) -> usize {
        self.dims.1
    }
    fn n_controls(&self) -> usize {
        self.dims.2
    }

    /// One sample over the link; after a fault every control is NaN, which ends the
    /// simulator's run at this sample.
    fn step(&mut self, y: &[f64], r: &[f64], u: &mut [f64]) {
        if self.fault.is_none() {
            match self.exchange(y, r, u) {
                Ok(()) => {
                    self.k = self.k.wrapping_add(1);
                    return;
                }
                Err(reason) => self.fault = Some(reason),
            }
        }
        u.iter_mut().for_each(|v| *v = f64::NAN);
    }

    /// Sends RESET (best effort) and starts again from sample 0.
    fn reset(&mut self) {
        if let Ok(n) = encode_frame(MsgType::Reset, self.seq, &[], &mut self.wire) {
            self.seq = self.seq.wrapping_add(1);
            if self.link.send(&self.wire[..n]).is_ok() {
                self.stats.bytes_sent += n as u64;
            }
        }
        self.k = 0;
    }
}
