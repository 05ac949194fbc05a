//! A firmware-shaped library over tiller-core: an LQG step and the frame codec behind a C
//! ABI, with no std, no allocator and a panic handler of its own. If tiller-core used std
//! or `alloc` anywhere, this would not link.
#![no_std]

use core::panic::PanicInfo;
use tiller_core::frame::{Decoder, Format, MsgType, encode_frame, max_frame_len, read_reals};
use tiller_core::{ComplementaryFilter, Controller, Dlqti, LqgFixed, StateFeedback};

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}

/// Two measurements and references, two controls, six augmented states (the helicopter).
static mut LQG: Option<LqgFixed<f32, 6, 2, 2>> = None;
static mut DECODER: Decoder<{ max_frame_len(4 + 4 * 4) }> = Decoder::new();

/// Feeds one received byte; when a MEASURE completes, steps the LQG and writes the
/// CONTROL frame into `out` (capacity `cap`), returning its length (0 otherwise).
///
/// # Safety
/// `out` must be valid for `cap` bytes; one caller at a time (firmware's main loop).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tiller_check_byte(byte: u8, out: *mut u8, cap: usize) -> usize {
    // SAFETY: single-threaded use is the documented contract.
    let (dec, lqg) = unsafe {
        (
            &mut *core::ptr::addr_of_mut!(DECODER),
            &mut *core::ptr::addr_of_mut!(LQG),
        )
    };
    let lqg = lqg.get_or_insert_with(LqgFixed::new);
    let Some(Ok(frame)) = dec.push(byte) else {
        return 0;
    };
    if frame.ty != MsgType::Measure {
        return 0;
    }
    let mut yr = [0.0f32; 4];
    let Ok(k) = read_reals(Format::F32, frame.payload, &mut yr) else {
        return 0;
    };
    let mut u = [0.0f32; 2];
    lqg.step(&yr[..2], &yr[2..], &mut u);
    let mut payload = [0u8; 12];
    let Ok(n) = tiller_core::frame::control_payload(Format::F32, k, &u, &mut payload) else {
        return 0;
    };
    // SAFETY: the caller guarantees `cap` writable bytes at `out`.
    let dst = unsafe { core::slice::from_raw_parts_mut(out, cap) };
    encode_frame(MsgType::Control, k as u16, &payload[..n], dst).unwrap_or(0)
}

/// The other runtimes, so that they are compiled and linked too.
#[unsafe(no_mangle)]
pub extern "C" fn tiller_check_others(x: f32) -> f32 {
    let mut sf = StateFeedback::<f32, 2, 1>::new([[1.0, 2.0]]);
    let mut u = [0.0f32];
    sf.step(&[x, x], &[], &mut u);
    let mut d = Dlqti::new(1, 1, 1, [0.0f32; 5]).expect("sized");
    let _ = d.load(&[2.0], &[0.5], &[1.0]);
    let mut v = [0.0f32];
    d.step(&[x], &[1.0], &mut v);
    let mut f = ComplementaryFilter::new(0.98f32, 0.01).expect("valid");
    u[0] + v[0] + f.update(x, x)
}
