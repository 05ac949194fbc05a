//! The embedded-Rust device on the host: tiller's lockstep HIL host runs the USV DLQT-I
//! against it over a synchronous in-memory link, and the run equals the f32 simulation
//! of the same design bit for bit; a retried sample does not step it twice.

use std::collections::VecDeque;
use std::time::Duration;
use tiller::design::dlqt_i;
use tiller::linalg::diag;
use tiller::plants::Fossen3Dof;
use tiller::sim::{Feedback, InF32, Profile, Scenario, Trace, simulate};
use tiller_device_example::Firmware;
use tiller_hil::{HilHost, HilOptions, Link, LinkError};

/// The firmware as the far end of a link: each byte sent is fed to it at once and its
/// answers queue up for `recv`.
struct InProcess {
    fw: Firmware,
    inbox: VecDeque<u8>,
}

impl Link for InProcess {
    fn send(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        let inbox = &mut self.inbox;
        for &b in bytes {
            self.fw.byte(b, &mut |out: &[u8]| inbox.extend(out));
        }
        Ok(())
    }
    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, LinkError> {
        if self.inbox.is_empty() {
            return Err(LinkError::Timeout(timeout));
        }
        let n = buf.len().min(self.inbox.len());
        for (b, x) in buf.iter_mut().zip(self.inbox.drain(..n)) {
            *b = x;
        }
        Ok(n)
    }
}

#[test]
fn the_embedded_device_is_the_f32_simulation_bit_for_bit() {
    // examples/usv_xg0_dlqt.toml, whose export src/controller.rs is.
    let sys = Fossen3Dof::cybership1(0.0).linear_model().unwrap();
    let sys = tiller::discretize::c2d(&sys, 0.1, tiller::discretize::Method::Zoh).unwrap();
    let q = diag(&[1.0, 1.0, 1.0]);
    let d = dlqt_i(&sys, q.as_ref(), q.as_ref()).unwrap();
    let sc = Scenario::new(400)
        .feedback(Feedback::State)
        .refs(Profile::steps(vec![(0.0, vec![1.0, 1.0, 1.0])], 3).unwrap());
    let mut want = Trace::with_capacity((3, 3, 3, 3), sc.n_steps);
    simulate(&sys, &mut InF32::new(d.runtime_in::<f32>()), &sc, &mut want).unwrap();

    let link = InProcess {
        fw: Firmware::new(),
        inbox: VecDeque::new(),
    };
    let mut host = HilHost::connect(link, (3, 3, 3), 0.1, HilOptions::default()).unwrap();
    assert_eq!(host.format(), tiller_core::frame::Format::F32);
    let mut got = Trace::with_capacity((3, 3, 3, 3), sc.n_steps);
    simulate(&sys, &mut host, &sc, &mut got).unwrap();
    assert_eq!(host.stop_reason(), None);
    assert_eq!(
        got.u, want.u,
        "the device's controls are the f32 simulation's"
    );
    assert_eq!(got.x, want.x);
    let link = host.into_link();
    assert_eq!(link.fw.steps(), 400);
}
