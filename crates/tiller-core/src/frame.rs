//! The serial frame codec that both ends of a link use (byte layouts in docs/protocol.md).
//!
//! A frame is a body COBS-encoded (Cheshire and Baker, "Consistent Overhead Byte
//! Stuffing", 1999) and followed by one 0x00 delimiter, so a lost or corrupted byte costs
//! at most the frame it is in: the decoder resynchronises at the next 0x00. The body is
//!
//! version u8 (= [`VERSION`]) · type u8 ([`MsgType`]) · seq u16 LE · payload · CRC u16 LE,
//!
//! the CRC being CRC-16/CCITT-FALSE (polynomial 0x1021, initial value 0xFFFF, no
//! reflection, no final XOR; check value 0x29B1) of the bytes before it. Payload values
//! are little-endian; reals are f32 or f64 as negotiated at HELLO ([`Format`]).
//!
//! Everything here works on caller-provided slices: no allocation, no panics on any
//! input.
//!
//! ```
//! use tiller_core::frame::{Decoder, Format, MsgType, encode_frame, measure_payload, read_reals};
//! let mut payload = [0u8; 64];
//! let n = measure_payload(Format::F32, 7, &[0.5f64, -1.0], &[1.0], &mut payload).unwrap();
//! let mut wire = [0u8; 80];
//! let len = encode_frame(MsgType::Measure, 42, &payload[..n], &mut wire).unwrap();
//! assert_eq!(wire[len - 1], 0); // the delimiter; no other byte of the frame is 0
//! assert!(wire[..len - 1].iter().all(|&b| b != 0));
//! let mut dec = Decoder::<128>::new();
//! let mut seen = 0;
//! for &b in &wire[..len] {
//!     if let Some(Ok(f)) = dec.push(b) {
//!         assert_eq!((f.ty, f.seq), (MsgType::Measure, 42));
//!         let mut y = [0.0f64; 3];
//!         let k = read_reals(Format::F32, f.payload, &mut y).unwrap();
//!         assert_eq!((k, y), (7, [0.5, -1.0, 1.0]));
//!         seen += 1;
//!     }
//! }
//! assert_eq!(seen, 1);
//! ```

use crate::Real;

/// The protocol version this codec speaks.
pub const VERSION: u8 = 1;

/// Bytes of a body besides its payload: version, type, seq (2) and CRC (2).
pub const BODY_OVERHEAD: usize = 6;

/// The most bytes a frame with a `payload`-byte payload takes on the wire: the body, one
/// COBS code byte per 254 body bytes (and one to start), and the delimiter.
pub const fn max_frame_len(payload: usize) -> usize {
    let body = payload + BODY_OVERHEAD;
    body + body / 254 + 1 + 1
}

/// Message types.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum MsgType {
    /// Host: empty, opens a session. Device: its [`Hello`] answer.
    Hello = 1,
    /// Reserved for loading gains at run time (an array of f64).
    Config = 2,
    /// k u32, then the measurements y and the references r.
    Measure = 3,
    /// k u32, then the controls u.
    Control = 4,
    /// Empty: back to the initial state.
    Reset = 5,
    /// code u8 and a UTF-8 message.
    Error = 6,
    /// Empty: still alive.
    Heartbeat = 7,
}

impl MsgType {
    /// The type of a body's type byte, if it names one.
    pub const fn from_u8(b: u8) -> Option<MsgType> {
        Some(match b {
            1 => MsgType::Hello,
            2 => MsgType::Config,
            3 => MsgType::Measure,
            4 => MsgType::Control,
            5 => MsgType::Reset,
            6 => MsgType::Error,
            7 => MsgType::Heartbeat,
            _ => return None,
        })
    }
}

/// Why bytes did not make a frame. The decoder reports it and goes on with the next
/// frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// The output slice cannot hold the frame or payload.
    BufferTooSmall,
    /// More bytes arrived before a delimiter than the decoder holds (the frame was
    /// dropped).
    Overflow,
    /// The bytes are not valid COBS (a code byte points past the frame's end).
    Cobs,
    /// The body is shorter than version, type, seq and CRC.
    TooShort,
    /// The CRC does not match: the frame was corrupted.
    Crc {
        /// The CRC the body carries.
        received: u16,
        /// The CRC of the body's bytes.
        computed: u16,
    },
    /// Another protocol version.
    Version(u8),
    /// A type byte that names no message.
    UnknownType(u8),
    /// A payload of the wrong length for its message (with this number format).
    Payload,
}

/// The CRC-16/CCITT-FALSE lookup table, built at compile time from the polynomial.
const CRC_TABLE: [u16; 256] = {
    let mut t = [0u16; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = (i as u16) << 8;
        let mut bit = 0;
        while bit < 8 {
            c = if c & 0x8000 != 0 {
                (c << 1) ^ 0x1021
            } else {
                c << 1
            };
            bit += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
};

/// CRC-16/CCITT-FALSE of `data` continued from `crc` (start from 0xFFFF).
#[inline]
pub fn crc16_update(mut crc: u16, data: &[u8]) -> u16 {
    for &b in data {
        crc = (crc << 8) ^ CRC_TABLE[usize::from((crc >> 8) as u8 ^ b)];
    }
    crc
}

/// CRC-16/CCITT-FALSE of `data`.
///
/// ```
/// assert_eq!(tiller_core::frame::crc16(b"123456789"), 0x29B1);
/// ```
pub fn crc16(data: &[u8]) -> u16 {
    crc16_update(0xFFFF, data)
}

/// A COBS encoder writing into a slice one byte at a time, so a body can be encoded as
/// it is produced, without a copy.
struct CobsWriter<'a> {
    out: &'a mut [u8],
    /// Where the current block's code byte goes.
    code_at: usize,
    /// Next free position.
    at: usize,
    /// The current code (1 + bytes in the block).
    code: u8,
    /// The last block closed full (254 bytes, code 0xFF, no zero implied) and nothing
    /// has come since: the data may end here without another code byte.
    after_full: bool,
    ok: bool,
}

impl<'a> CobsWriter<'a> {
    fn new(out: &'a mut [u8]) -> Self {
        let ok = !out.is_empty();
        CobsWriter {
            out,
            code_at: 0,
            at: 1,
            code: 1,
            after_full: false,
            ok,
        }
    }

    fn put(&mut self, i: usize, b: u8) {
        match self.out.get_mut(i) {
            Some(slot) => *slot = b,
            None => self.ok = false,
        }
    }

    fn push(&mut self, b: u8) {
        self.after_full = false;
        if b == 0 {
            self.close_block();
            return;
        }
        let at = self.at;
        self.put(at, b);
        self.at += 1;
        self.code += 1;
        if self.code == 0xFF {
            self.close_block();
            self.after_full = true;
        }
    }

    fn close_block(&mut self) {
        let (at, code) = (self.code_at, self.code);
        self.put(at, code);
        self.code_at = self.at;
        self.at += 1;
        self.code = 1;
    }

    /// Closes the last block; the encoded length, or `None` when `out` was too small.
    /// Data ending with a full block gets no empty block after it (the canonical form).
    fn finish(mut self) -> Option<usize> {
        if self.after_full {
            return self.ok.then_some(self.code_at);
        }
        let (at, code) = (self.code_at, self.code);
        self.put(at, code);
        self.ok.then_some(self.at)
    }
}

/// COBS-encodes `src` into `dst` (no delimiter); the encoded length, or `None` when `dst`
/// is shorter than `src.len() + src.len() / 254 + 1`.
pub fn cobs_encode(src: &[u8], dst: &mut [u8]) -> Option<usize> {
    let mut w = CobsWriter::new(dst);
    for &b in src {
        w.push(b);
    }
    w.finish()
}

/// Decodes COBS bytes (without the delimiter) into `dst`, which must hold `src.len()`
/// bytes (the decoded data is always shorter); the decoded length, or why it is not COBS.
pub fn cobs_decode(src: &[u8], dst: &mut [u8]) -> Result<usize, FrameError> {
    let dst = dst.get_mut(..src.len()).ok_or(FrameError::BufferTooSmall)?;
    dst.copy_from_slice(src);
    cobs_decode_in_place(dst)
}

/// Decodes COBS bytes in place (the output never overtakes the input); the decoded
/// length, or why the bytes are not COBS.
pub fn cobs_decode_in_place(buf: &mut [u8]) -> Result<usize, FrameError> {
    let mut out = 0;
    let mut i = 0;
    let n = buf.len();
    while i < n {
        let code = usize::from(buf[i]);
        if code == 0 || i + code > n {
            return Err(FrameError::Cobs);
        }
        for j in i + 1..i + code {
            let b = buf[j];
            if b == 0 {
                return Err(FrameError::Cobs);
            }
            buf[out] = b;
            out += 1;
        }
        i += code;
        if code < 0xFF && i < n {
            buf[out] = 0;
            out += 1;
        }
    }
    Ok(out)
}

/// Encodes one frame (body COBS-encoded, then the 0x00 delimiter) into `out`; its length.
pub fn encode_frame(
    ty: MsgType,
    seq: u16,
    payload: &[u8],
    out: &mut [u8],
) -> Result<usize, FrameError> {
    let mut w = CobsWriter::new(out);
    let [s0, s1] = seq.to_le_bytes();
    let head = [VERSION, ty as u8, s0, s1];
    let crc = crc16_update(crc16_update(0xFFFF, &head), payload);
    for &b in head.iter().chain(payload).chain(&crc.to_le_bytes()) {
        w.push(b);
    }
    let len = w.finish().ok_or(FrameError::BufferTooSmall)?;
    let slot = out.get_mut(len).ok_or(FrameError::BufferTooSmall)?;
    *slot = 0;
    Ok(len + 1)
}

/// A decoded frame, borrowing the decoder's buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frame<'a> {
    /// The message type.
    pub ty: MsgType,
    /// The sender's sequence number.
    pub seq: u16,
    /// The payload bytes.
    pub payload: &'a [u8],
}

/// Checks a decoded body: length, CRC, version, type.
pub fn parse_body(body: &[u8]) -> Result<Frame<'_>, FrameError> {
    if body.len() < BODY_OVERHEAD {
        return Err(FrameError::TooShort);
    }
    let (data, tail) = body.split_at(body.len() - 2);
    let received = u16::from_le_bytes([tail[0], tail[1]]);
    let computed = crc16(data);
    if received != computed {
        return Err(FrameError::Crc { received, computed });
    }
    if data[0] != VERSION {
        return Err(FrameError::Version(data[0]));
    }
    let ty = MsgType::from_u8(data[1]).ok_or(FrameError::UnknownType(data[1]))?;
    Ok(Frame {
        ty,
        seq: u16::from_le_bytes([data[2], data[3]]),
        payload: &data[4..],
    })
}

/// Counts of what a [`Decoder`] has seen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DecoderStats {
    /// Frames accepted.
    pub frames: u32,
    /// Frames rejected (any [`FrameError`]).
    pub rejected: u32,
}

/// A streaming frame decoder holding up to `N` bytes of one frame (choose
/// `N` ≥ [`max_frame_len`] of the longest payload expected). Feed it bytes as they arrive;
/// at each delimiter it yields the frame, or the reason the bytes before it were not one.
/// Empty frames (two delimiters in a row: a sender may lead with one to resynchronise)
/// are skipped.
#[derive(Clone, Debug)]
pub struct Decoder<const N: usize> {
    buf: [u8; N],
    len: usize,
    overflow: bool,
    stats: DecoderStats,
}

impl<const N: usize> Default for Decoder<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Decoder<N> {
    /// An empty decoder.
    pub const fn new() -> Self {
        Decoder {
            buf: [0; N],
            len: 0,
            overflow: false,
            stats: DecoderStats {
                frames: 0,
                rejected: 0,
            },
        }
    }

    /// What it has accepted and rejected so far.
    pub fn stats(&self) -> DecoderStats {
        self.stats
    }

    /// Drops any partial frame (after a timeout, say).
    pub fn clear(&mut self) {
        self.len = 0;
        self.overflow = false;
    }

    /// Takes one byte; at a delimiter, the frame that ended (or why it is not one).
    pub fn push(&mut self, byte: u8) -> Option<Result<Frame<'_>, FrameError>> {
        if byte != 0 {
            match self.buf.get_mut(self.len) {
                Some(slot) => {
                    *slot = byte;
                    self.len += 1;
                }
                None => self.overflow = true,
            }
            return None;
        }
        let (len, overflow) = (self.len, self.overflow);
        self.clear();
        if overflow {
            self.stats.rejected += 1;
            return Some(Err(FrameError::Overflow));
        }
        if len == 0 {
            return None;
        }
        let result =
            cobs_decode_in_place(&mut self.buf[..len]).and_then(|n| parse_body(&self.buf[..n]));
        match result {
            Ok(_) => self.stats.frames += 1,
            Err(_) => self.stats.rejected += 1,
        }
        Some(result)
    }
}

/// The number format of the reals in a payload, negotiated at HELLO (the byte is the
/// size of one real).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Format {
    /// IEEE-754 binary32.
    F32 = 4,
    /// IEEE-754 binary64.
    F64 = 8,
}

impl Format {
    /// The format a HELLO byte names.
    pub const fn from_u8(b: u8) -> Option<Format> {
        match b {
            4 => Some(Format::F32),
            8 => Some(Format::F64),
            _ => None,
        }
    }

    /// Bytes per real.
    pub const fn size(self) -> usize {
        self as usize
    }
}

/// Writes `values` as reals of `format` at `out[at..]` (f64 rounded to f32 when the
/// format is f32); the position after them.
fn put_reals<R: Real>(
    format: Format,
    values: &[R],
    out: &mut [u8],
    mut at: usize,
) -> Result<usize, FrameError> {
    for &v in values {
        let x = v.to_f64();
        let end = at + format.size();
        let dst = out.get_mut(at..end).ok_or(FrameError::BufferTooSmall)?;
        match format {
            Format::F32 => dst.copy_from_slice(&(x as f32).to_le_bytes()),
            Format::F64 => dst.copy_from_slice(&x.to_le_bytes()),
        }
        at = end;
    }
    Ok(at)
}

/// A MEASURE payload: k u32, then `y` and `r` as reals of `format`; its length.
pub fn measure_payload<R: Real>(
    format: Format,
    k: u32,
    y: &[R],
    r: &[R],
    out: &mut [u8],
) -> Result<usize, FrameError> {
    let head = out.get_mut(..4).ok_or(FrameError::BufferTooSmall)?;
    head.copy_from_slice(&k.to_le_bytes());
    let at = put_reals(format, y, out, 4)?;
    put_reals(format, r, out, at)
}

/// A CONTROL payload: k u32, then `u` as reals of `format`; its length.
pub fn control_payload<R: Real>(
    format: Format,
    k: u32,
    u: &[R],
    out: &mut [u8],
) -> Result<usize, FrameError> {
    measure_payload::<R>(format, k, u, &[], out)
}

/// Reads a MEASURE or CONTROL payload: k, and exactly `values.len()` reals of `format`
/// (a payload of any other length is [`FrameError::Payload`]).
pub fn read_reals<R: Real>(
    format: Format,
    payload: &[u8],
    values: &mut [R],
) -> Result<u32, FrameError> {
    if payload.len() != 4 + values.len() * format.size() {
        return Err(FrameError::Payload);
    }
    let k = u32::from_le_bytes([payload[0], payload[1], payload[2], payload[3]]);
    for (v, c) in values
        .iter_mut()
        .zip(payload[4..].chunks_exact(format.size()))
    {
        let x = match format {
            Format::F32 => f64::from(f32::from_le_bytes([c[0], c[1], c[2], c[3]])),
            Format::F64 => f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]),
        };
        *v = R::from_f64(x);
    }
    Ok(k)
}

/// The device's HELLO answer: its number format and sizes, and its sample time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hello {
    /// The format of every real that follows.
    pub format: Format,
    /// Measurements the device reads (a DAQ board: the values it sends).
    pub ny: u16,
    /// References it reads (0 for a DAQ board).
    pub nr: u16,
    /// Controls it writes (a DAQ board: the values it applies).
    pub nu: u16,
    /// Sample time, s.
    pub ts: f64,
}

/// Bytes of a [`Hello`] payload.
pub const HELLO_LEN: usize = 15;

impl Hello {
    /// The payload: format u8, ny u16, nr u16, nu u16, ts f64.
    pub fn write(&self, out: &mut [u8]) -> Result<usize, FrameError> {
        let dst = out.get_mut(..HELLO_LEN).ok_or(FrameError::BufferTooSmall)?;
        dst[0] = self.format as u8;
        dst[1..3].copy_from_slice(&self.ny.to_le_bytes());
        dst[3..5].copy_from_slice(&self.nr.to_le_bytes());
        dst[5..7].copy_from_slice(&self.nu.to_le_bytes());
        dst[7..15].copy_from_slice(&self.ts.to_le_bytes());
        Ok(HELLO_LEN)
    }

    /// Reads a HELLO answer's payload.
    pub fn read(p: &[u8]) -> Result<Hello, FrameError> {
        if p.len() != HELLO_LEN {
            return Err(FrameError::Payload);
        }
        let u16_at = |i: usize| u16::from_le_bytes([p[i], p[i + 1]]);
        let mut ts = [0u8; 8];
        ts.copy_from_slice(&p[7..15]);
        Ok(Hello {
            format: Format::from_u8(p[0]).ok_or(FrameError::Payload)?,
            ny: u16_at(1),
            nr: u16_at(3),
            nu: u16_at(5),
            ts: f64::from_le_bytes(ts),
        })
    }
}

/// An ERROR payload: `code`, then as much of `message` as fits (cut at a character
/// boundary); its length.
pub fn error_payload(code: u8, message: &str, out: &mut [u8]) -> Result<usize, FrameError> {
    let (first, rest) = out.split_first_mut().ok_or(FrameError::BufferTooSmall)?;
    *first = code;
    let mut n = message.len().min(rest.len());
    while !message.is_char_boundary(n) {
        n -= 1;
    }
    rest[..n].copy_from_slice(&message.as_bytes()[..n]);
    Ok(1 + n)
}

/// Reads an ERROR payload: the code and the message (invalid UTF-8 is
/// [`FrameError::Payload`]).
pub fn read_error(p: &[u8]) -> Result<(u8, &str), FrameError> {
    let (&code, msg) = p.split_first().ok_or(FrameError::Payload)?;
    let text = core::str::from_utf8(msg).map_err(|_| FrameError::Payload)?;
    Ok((code, text))
}
