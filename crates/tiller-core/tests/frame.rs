//! The frame codec: CRC check value, the COBS examples of Cheshire and Baker's encoding,
//! round trips, and a corrupted, truncated and padded stream that the decoder survives
//! and resynchronises on.

use tiller_core::frame::*;

/// A small deterministic generator (xorshift64*), so the tests need no dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn byte(&mut self) -> u8 {
        self.next() as u8
    }
}

fn enc(src: &[u8]) -> Vec<u8> {
    let mut out = vec![0u8; src.len() + src.len() / 254 + 1];
    let n = cobs_encode(src, &mut out).expect("fits");
    out.truncate(n);
    out
}

#[test]
fn crc_check_values() {
    assert_eq!(crc16(b"123456789"), 0x29B1);
    assert_eq!(crc16(b""), 0xFFFF);
    // Continuing a CRC over a split equals one pass.
    assert_eq!(crc16_update(crc16(b"1234"), b"56789"), 0x29B1);
    assert_eq!(crc16(&[0x00]), 0xE1F0);
}

#[test]
fn cobs_examples() {
    let seq = |a: u8, b: u8| (a..=b).collect::<Vec<u8>>();
    let cat = |parts: &[&[u8]]| parts.concat();
    let cases: Vec<(Vec<u8>, Vec<u8>)> = vec![
        (vec![], vec![0x01]),
        (vec![0x00], vec![0x01, 0x01]),
        (vec![0x00, 0x00], vec![0x01, 0x01, 0x01]),
        (vec![0x00, 0x11, 0x00], vec![0x01, 0x02, 0x11, 0x01]),
        (
            vec![0x11, 0x22, 0x00, 0x33],
            vec![0x03, 0x11, 0x22, 0x02, 0x33],
        ),
        (
            vec![0x11, 0x22, 0x33, 0x44],
            vec![0x05, 0x11, 0x22, 0x33, 0x44],
        ),
        (
            vec![0x11, 0x00, 0x00, 0x00],
            vec![0x02, 0x11, 0x01, 0x01, 0x01],
        ),
        (seq(1, 254), cat(&[&[0xFF], &seq(1, 254)])),
        (
            cat(&[&[0x00], &seq(1, 254)]),
            cat(&[&[0x01, 0xFF], &seq(1, 254)]),
        ),
        (seq(1, 255), cat(&[&[0xFF], &seq(1, 254), &[0x02, 0xFF]])),
        (
            cat(&[&seq(2, 255), &[0x00]]),
            cat(&[&[0xFF], &seq(2, 255), &[0x01, 0x01]]),
        ),
        (
            cat(&[&seq(3, 255), &[0x00, 0x01]]),
            cat(&[&[0xFE], &seq(3, 255), &[0x02, 0x01]]),
        ),
    ];
    for (raw, coded) in &cases {
        assert_eq!(&enc(raw), coded, "encode {raw:02x?}");
        let mut out = vec![0u8; coded.len()];
        assert_eq!(cobs_decode(coded, &mut out), Ok(raw.len()));
        assert_eq!(&out[..raw.len()], &raw[..]);
        let mut buf = coded.clone();
        let n = cobs_decode_in_place(&mut buf).unwrap();
        assert_eq!(&buf[..n], &raw[..]);
    }
    // Not COBS: a zero inside, a code past the end, a zero code.
    let mut out = [0u8; 8];
    assert_eq!(
        cobs_decode(&[0x03, 0x11, 0x00], &mut out),
        Err(FrameError::Cobs)
    );
    assert_eq!(cobs_decode(&[0x05, 0x11], &mut out), Err(FrameError::Cobs));
    assert_eq!(cobs_decode(&[0x00], &mut out), Err(FrameError::Cobs));
    assert_eq!(
        cobs_decode(&[0x05, 1, 2, 3, 4], &mut out[..2]),
        Err(FrameError::BufferTooSmall)
    );
    // Too small an output for the encoding.
    assert_eq!(cobs_encode(&[1, 2, 3], &mut [0u8; 3]), None);
    assert_eq!(cobs_encode(&[], &mut []), None);
}

#[test]
fn cobs_round_trips_at_every_zero_density() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for case in 0..600 {
        let len = if case < 520 { case } else { rng.below(3000) };
        let zeros = [0usize, 2, 50, 254, 1000][case % 5];
        let raw: Vec<u8> = (0..len)
            .map(|_| {
                if zeros > 0 && rng.below(zeros) == 0 {
                    0
                } else {
                    1 + rng.below(255) as u8
                }
            })
            .collect();
        let coded = enc(&raw);
        assert!(
            coded.iter().all(|&b| b != 0),
            "len {len}: a zero in the code"
        );
        assert!(coded.len() <= raw.len() + raw.len().div_ceil(254).max(1));
        let mut out = vec![0u8; coded.len()];
        assert_eq!(cobs_decode(&coded, &mut out), Ok(len));
        assert_eq!(&out[..len], &raw[..]);
    }
}

#[test]
fn frames_round_trip_and_fit_their_bound() {
    let mut rng = Rng(7);
    let types = [
        MsgType::Hello,
        MsgType::Config,
        MsgType::Measure,
        MsgType::Control,
        MsgType::Reset,
        MsgType::Error,
        MsgType::Heartbeat,
    ];
    for len in 0..700 {
        let payload: Vec<u8> = (0..len).map(|_| rng.byte()).collect();
        let ty = types[len % 7];
        let seq = (len as u16).wrapping_mul(977);
        let mut wire = vec![0u8; max_frame_len(len)];
        let n = encode_frame(ty, seq, &payload, &mut wire).unwrap();
        assert!(n <= max_frame_len(len));
        assert_eq!(wire[n - 1], 0);
        assert!(wire[..n - 1].iter().all(|&b| b != 0));
        // One byte short of the frame is refused, not overrun.
        assert_eq!(
            encode_frame(ty, seq, &payload, &mut wire[..n - 1]),
            Err(FrameError::BufferTooSmall)
        );
        let mut dec = Decoder::<1024>::new();
        let mut got = None;
        for &b in &wire[..n] {
            if let Some(r) = dec.push(b) {
                let f = r.unwrap();
                got = Some((f.ty, f.seq, f.payload.to_vec()));
            }
        }
        assert_eq!(got, Some((ty, seq, payload)));
        assert_eq!(
            dec.stats(),
            DecoderStats {
                frames: 1,
                rejected: 0
            }
        );
    }
}

#[test]
fn the_frame_bound_is_attained() {
    assert_eq!(max_frame_len(0), 8);
    assert_eq!(max_frame_len(248), 257);
    assert_eq!(max_frame_len(600), 610);
    // A body without zeros takes one code byte per started block of 254: the bound (with
    // the delimiter) is exact unless the body fills its last block.
    for body in 6..1200 {
        let raw = vec![0x5Au8; body];
        let n = enc(&raw).len() + 1;
        let slack = usize::from(body % 254 == 0);
        assert_eq!(
            n + slack,
            max_frame_len(body - BODY_OVERHEAD),
            "body {body}"
        );
    }
}

/// What a frame of the stream should decode to.
fn frame(k: usize) -> (MsgType, u16, Vec<u8>) {
    let len = (k * 37) % 90;
    let payload = (0..len).map(|i| ((k * 31 + i * 7) % 256) as u8).collect();
    let ty = if k.is_multiple_of(2) {
        MsgType::Measure
    } else {
        MsgType::Control
    };
    (ty, k as u16, payload)
}

#[test]
fn a_damaged_stream_never_panics_and_resynchronises() {
    let mut rng = Rng(20261217);
    let frames = 3000;
    // The stream, with each byte's frame index.
    let mut stream: Vec<(u8, usize)> = Vec::new();
    for k in 0..frames {
        let (ty, seq, p) = frame(k);
        let mut wire = vec![0u8; max_frame_len(p.len())];
        let n = encode_frame(ty, seq, &p, &mut wire).unwrap();
        stream.extend(wire[..n].iter().map(|&b| (b, k)));
    }
    // Damage: flip a bit, drop a byte, insert a byte (a zero a third of the time); a frame
    // is intact when neither its bytes nor the delimiter before it were touched.
    let mut touched = vec![false; frames];
    let mut out: Vec<u8> = Vec::with_capacity(stream.len());
    for &(b, k) in &stream {
        let mark = |t: &mut Vec<bool>| {
            t[k] = true;
            // Its delimiter damaged: the next frame starts mid-garbage.
            if b == 0 && k + 1 < frames {
                t[k + 1] = true;
            }
        };
        match rng.below(400) {
            0 => {
                out.push(b ^ (1 << rng.below(8)));
                mark(&mut touched);
            }
            1 => mark(&mut touched),
            2 => {
                let extra = if rng.below(3) == 0 { 0 } else { rng.byte() };
                out.push(extra);
                out.push(b);
                touched[k] = true;
            }
            _ => out.push(b),
        }
    }
    // Truncate the stream mid-frame too.
    let cut = out.len() - 5;
    let last = stream.last().unwrap().1;
    touched[last] = true;
    let mut dec = Decoder::<256>::new();
    let mut seen = vec![false; frames];
    let mut rejected = 0;
    for &b in &out[..cut] {
        match dec.push(b) {
            Some(Ok(f)) => {
                let k = usize::from(f.seq);
                assert!(k < frames, "a frame from nowhere: seq {k}");
                assert_eq!(
                    (f.ty, f.seq, f.payload.to_vec()),
                    frame(k),
                    "frame {k} altered"
                );
                seen[k] = true;
            }
            Some(Err(_)) => rejected += 1,
            None => {}
        }
    }
    let intact = touched.iter().filter(|&&t| !t).count();
    let missed = (0..frames).filter(|&k| !touched[k] && !seen[k]).count();
    assert_eq!(missed, 0, "{missed} intact frames were not decoded");
    assert!(
        intact > 2000 && rejected > 0,
        "intact {intact}, rejected {rejected}"
    );
    assert_eq!(dec.stats().rejected, rejected);
}

#[test]
fn an_overlong_frame_is_dropped_and_the_next_one_decodes() {
    let mut dec = Decoder::<16>::new();
    for _ in 0..40 {
        assert_eq!(dec.push(0x55), None);
    }
    assert_eq!(dec.push(0), Some(Err(FrameError::Overflow)));
    let mut wire = [0u8; 32];
    let n = encode_frame(MsgType::Heartbeat, 9, &[], &mut wire).unwrap();
    let mut last = None;
    for &b in &wire[..n] {
        if let Some(r) = dec.push(b) {
            last = Some(r.map(|f| (f.ty, f.seq)));
        }
    }
    assert_eq!(last, Some(Ok((MsgType::Heartbeat, 9))));
    // Empty frames (delimiters in a row) are skipped; clear drops a partial frame.
    assert_eq!(dec.push(0), None);
    dec.push(0x33);
    dec.clear();
    assert_eq!(dec.push(0), None);
    assert_eq!(
        dec.stats(),
        DecoderStats {
            frames: 1,
            rejected: 1
        }
    );
}

#[test]
fn bodies_are_checked() {
    let body = |v: u8, t: u8| {
        let mut b = vec![v, t, 1, 0];
        let c = crc16(&b);
        b.extend(c.to_le_bytes());
        b
    };
    assert_eq!(parse_body(&body(1, 5)).map(|f| f.ty), Ok(MsgType::Reset));
    assert_eq!(parse_body(&body(2, 5)), Err(FrameError::Version(2)));
    assert_eq!(parse_body(&body(1, 99)), Err(FrameError::UnknownType(99)));
    assert_eq!(parse_body(&[1, 2, 3, 4, 5]), Err(FrameError::TooShort));
    let mut bad = body(1, 5);
    bad[2] ^= 1;
    assert!(matches!(parse_body(&bad), Err(FrameError::Crc { .. })));
    for b in 0..=255u8 {
        assert_eq!(
            MsgType::from_u8(b).map(|t| t as u8),
            (1..=7).contains(&b).then_some(b)
        );
    }
}

#[test]
fn payloads_round_trip() {
    let mut buf = [0u8; 64];
    // f64 keeps every bit; f32 rounds once.
    let y = [0.1f64, -2.5e300, 3.0];
    let n = measure_payload(Format::F64, 123_456, &y[..2], &y[2..], &mut buf).unwrap();
    assert_eq!(n, 4 + 3 * 8);
    let mut back = [0.0f64; 3];
    assert_eq!(read_reals(Format::F64, &buf[..n], &mut back), Ok(123_456));
    assert_eq!(back, y);
    let n = control_payload(Format::F32, 5, &[0.1f64], &mut buf).unwrap();
    assert_eq!(n, 8);
    let mut u = [0.0f32];
    assert_eq!(read_reals(Format::F32, &buf[..n], &mut u), Ok(5));
    assert_eq!(u, [0.1f32]);
    let mut two = [0.0f32; 2];
    assert_eq!(
        read_reals(Format::F32, &buf[..n], &mut two),
        Err(FrameError::Payload)
    );
    assert_eq!(
        measure_payload(Format::F64, 1, &y, &[], &mut buf[..20]),
        Err(FrameError::BufferTooSmall)
    );
    let h = Hello {
        format: Format::F32,
        ny: 3,
        nr: 3,
        nu: 3,
        ts: 0.1,
    };
    let n = h.write(&mut buf).unwrap();
    assert_eq!(n, HELLO_LEN);
    assert_eq!(Hello::read(&buf[..n]), Ok(h));
    assert_eq!(Hello::read(&buf[..n - 1]), Err(FrameError::Payload));
    buf[0] = 5;
    assert_eq!(Hello::read(&buf[..n]), Err(FrameError::Payload));
    assert_eq!(Format::from_u8(8), Some(Format::F64));
    // An ERROR message is cut at a character boundary.
    let n = error_payload(3, "né", &mut buf[..3]).unwrap();
    assert_eq!(read_error(&buf[..n]), Ok((3, "n")));
    let n = error_payload(4, "bad dimensions", &mut buf).unwrap();
    assert_eq!(read_error(&buf[..n]), Ok((4, "bad dimensions")));
    assert_eq!(read_error(&[]), Err(FrameError::Payload));
    assert_eq!(read_error(&[1, 0xFF]), Err(FrameError::Payload));
}
