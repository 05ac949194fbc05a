//! The logic of a tiller device in embedded Rust: the controller exported by
//! `tiller export examples/usv_xg0_dlqt.toml --lang rust --type f32` ([`controller`])
//! behind the serial protocol of docs/protocol.md, on tiller-core's codec. `#![no_std]`,
//! no allocation: firmware feeds it each byte its UART receives and sends what it writes.
//!
//! ```
//! use tiller_device_example::Firmware;
//! let mut fw = Firmware::new();
//! let mut sent = Vec::new();
//! // HELLO (seq 0) as the host sends it: the device answers with its format and sizes.
//! let mut wire = [0u8; 16];
//! let n = tiller_core::frame::encode_frame(tiller_core::frame::MsgType::Hello, 0, &[], &mut wire).unwrap();
//! for &b in &wire[..n] {
//!     fw.byte(b, &mut |out: &[u8]| sent.extend_from_slice(out));
//! }
//! assert!(!sent.is_empty());
//! ```
#![no_std]

pub mod controller;

use controller::{Controller as Runtime, NR, NU, NY, TS};
use tiller_core::Controller;
use tiller_core::frame::{
    Decoder, Format, Hello, MsgType, control_payload, encode_frame, error_payload, max_frame_len,
    read_reals,
};

/// The largest payload either way (a MEASURE of NY + NR reals, a CONTROL, an ERROR).
const PAYLOAD: usize = 4 + 4 * (NY + NR) + 64;
const WIRE: usize = max_frame_len(PAYLOAD);

/// The device: the decoder, the controller and the cache of the last CONTROL.
pub struct Firmware {
    dec: Decoder<WIRE>,
    ctrl: Runtime,
    seq: u16,
    last: Option<(u32, [f32; NU])>,
    steps: u32,
}

impl Default for Firmware {
    fn default() -> Self {
        Self::new()
    }
}

impl Firmware {
    /// A device at rest.
    pub fn new() -> Self {
        Firmware {
            dec: Decoder::new(),
            ctrl: controller::controller(),
            seq: 0,
            last: None,
            steps: 0,
        }
    }

    /// Controller steps taken (retried samples do not count).
    pub fn steps(&self) -> u32 {
        self.steps
    }

    fn send(&mut self, ty: MsgType, payload: &[u8], write: &mut dyn FnMut(&[u8])) {
        let mut wire = [0u8; WIRE];
        if let Ok(n) = encode_frame(ty, self.seq, payload, &mut wire) {
            self.seq = self.seq.wrapping_add(1);
            write(&wire[..n]);
        }
    }

    /// One received byte; answers go to `write` (docs/protocol.md's device rules: HELLO
    /// resets and is answered, MEASURE steps once, a repeated k is answered from the
    /// cache, RESET resets).
    pub fn byte(&mut self, b: u8, write: &mut dyn FnMut(&[u8])) {
        let mut payload = [0u8; PAYLOAD];
        let (ty, len) = match self.dec.push(b) {
            Some(Ok(f)) => {
                let n = f.payload.len().min(PAYLOAD);
                payload[..n].copy_from_slice(&f.payload[..n]);
                (f.ty, f.payload.len())
            }
            _ => return,
        };
        match ty {
            MsgType::Hello => {
                self.ctrl.reset();
                self.last = None;
                let hello = Hello {
                    format: Format::F32,
                    ny: NY as u16,
                    nr: NR as u16,
                    nu: NU as u16,
                    ts: TS,
                };
                let mut out = [0u8; 15];
                if let Ok(n) = hello.write(&mut out) {
                    self.send(MsgType::Hello, &out[..n], write);
                }
            }
            MsgType::Reset => {
                self.ctrl.reset();
                self.last = None;
            }
            MsgType::Measure => {
                let mut yr = [0.0f32; NY + NR];
                let Ok(k) = read_reals(Format::F32, &payload[..len.min(PAYLOAD)], &mut yr) else {
                    let mut out = [0u8; 64];
                    if let Ok(n) = error_payload(1, "MEASURE of the wrong length", &mut out) {
                        self.send(MsgType::Error, &out[..n], write);
                    }
                    return;
                };
                let u = match self.last {
                    Some((kl, u)) if kl == k => u,
                    _ => {
                        let mut u = [0.0f32; NU];
                        self.ctrl.step(&yr[..NY], &yr[NY..], &mut u);
                        self.steps = self.steps.wrapping_add(1);
                        self.last = Some((k, u));
                        u
                    }
                };
                let mut out = [0u8; 4 + 4 * NU];
                if let Ok(n) = control_payload(Format::F32, k, &u, &mut out) {
                    self.send(MsgType::Control, &out[..n], write);
                }
            }
            _ => {}
        }
    }
}
