//! The device emulator: a tiller-core controller behind a link, answering exactly as
//! firmware would (docs/protocol.md). HELLO resets it and is answered with its format,
//! sizes and sample time; each MEASURE(k, y, r) steps it once and is answered with
//! CONTROL(k, u); a repeated k gets the cached CONTROL without a step, so a host's retry
//! never advances the controller twice; RESET resets it.

use crate::host::FrameReader;
use crate::{Link, LinkError};
use std::time::{Duration, Instant};
use tiller_core::frame::{
    Format, Hello, MsgType, control_payload, encode_frame, error_payload, max_frame_len, read_reals,
};
use tiller_core::{Controller, Real};

/// How [`Device::serve`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DeviceExit {
    /// The link closed (the host hung up).
    Closed,
    /// Nothing arrived for the idle timeout.
    Idle,
}

/// A controller in `R` (f32 or f64) served over a link in `format`.
#[derive(Debug)]
pub struct Device<R: Real, C: Controller<R>> {
    ctrl: C,
    format: Format,
    ts: f64,
    seq: u16,
    /// The last sample stepped and its controls.
    last: Option<(u32, Vec<R>)>,
    steps: u64,
    /// Kept across [`Device::serve`] calls, so a frame that straddles an idle return
    /// is not lost.
    frames: FrameReader,
}

impl<R: Real, C: Controller<R>> Device<R, C> {
    /// The emulator of `ctrl`, speaking `format`, at sample time `ts` (what HELLO answers).
    pub fn new(ctrl: C, format: Format, ts: f64) -> Self {
        Device {
            ctrl,
            format,
            ts,
            seq: 0,
            last: None,
            steps: 0,
            frames: FrameReader::new(),
        }
    }

    /// Controller steps taken so far (retries do not count).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    fn send<L: Link>(
        &mut self,
        link: &mut L,
        ty: MsgType,
        payload: &[u8],
    ) -> Result<(), LinkError> {
        let mut wire = vec![0u8; max_frame_len(payload.len())];
        let n = encode_frame(ty, self.seq, payload, &mut wire).expect("sized by max_frame_len");
        self.seq = self.seq.wrapping_add(1);
        link.send(&wire[..n])
    }

    /// Serves frames until the link closes or nothing arrives for `idle`.
    pub fn serve<L: Link>(
        &mut self,
        link: &mut L,
        idle: Duration,
    ) -> Result<DeviceExit, LinkError> {
        let (ny, nr, nu) = (
            self.ctrl.n_measurements(),
            self.ctrl.n_references(),
            self.ctrl.n_controls(),
        );
        let mut yr = vec![R::ZERO; ny + nr];
        let mut u = vec![R::ZERO; nu];
        let mut out = vec![0u8; 4 + 8 * nu.max(16)];
        loop {
            let got = match self.frames.next(link, Instant::now() + idle) {
                Ok(Some(f)) => f,
                Ok(None) => return Ok(DeviceExit::Idle),
                Err(LinkError::Closed(_)) => return Ok(DeviceExit::Closed),
                Err(e) => return Err(e),
            };
            match got {
                (MsgType::Hello, _) => {
                    self.ctrl.reset();
                    self.last = None;
                    let hello = Hello {
                        format: self.format,
                        ny: ny as u16,
                        nr: nr as u16,
                        nu: nu as u16,
                        ts: self.ts,
                    };
                    let n = hello.write(&mut out).expect("15 bytes");
                    self.send(link, MsgType::Hello, &out[..n])?;
                }
                (MsgType::Reset, _) => {
                    self.ctrl.reset();
                    self.last = None;
                }
                (MsgType::Measure, p) => {
                    let Ok(k) = read_reals(self.format, &p, &mut yr) else {
                        let n = error_payload(
                            1,
                            &format!(
                                "MEASURE of {} bytes; this device takes ny={ny} nr={nr}",
                                p.len()
                            ),
                            &mut out,
                        )
                        .expect("room for the code");
                        self.send(link, MsgType::Error, &out[..n])?;
                        continue;
                    };
                    match &self.last {
                        Some((kl, ul)) if *kl == k => u.copy_from_slice(ul),
                        _ => {
                            self.ctrl.step(&yr[..ny], &yr[ny..], &mut u);
                            self.steps += 1;
                            self.last = Some((k, u.clone()));
                        }
                    }
                    let n = control_payload(self.format, k, &u, &mut out).expect("sized");
                    self.send(link, MsgType::Control, &out[..n])?;
                }
                _ => {}
            }
        }
    }
}
