//! A pair of connected in-process links, one for each end of a run on two threads (the
//! HIL host and the device emulator in tests), with real timeouts.

use crate::{Link, LinkError};
use std::collections::VecDeque;
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::time::Duration;

/// One end of a [`duplex`] pair.
#[derive(Debug)]
pub struct ChannelLink {
    tx: Sender<Vec<u8>>,
    rx: Receiver<Vec<u8>>,
    pending: VecDeque<u8>,
}

/// Two connected ends: what one sends, the other receives. Dropping an end closes the
/// link for the other (its next receive, once drained, is [`LinkError::Closed`]).
pub fn duplex() -> (ChannelLink, ChannelLink) {
    let (a_tx, b_rx) = channel();
    let (b_tx, a_rx) = channel();
    let end = |tx, rx| ChannelLink {
        tx,
        rx,
        pending: VecDeque::new(),
    };
    (end(a_tx, a_rx), end(b_tx, b_rx))
}

impl Link for ChannelLink {
    fn send(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        self.tx
            .send(bytes.to_vec())
            .map_err(|_| LinkError::Closed("the other end of the channel link is gone".into()))
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, LinkError> {
        if self.pending.is_empty() {
            match self.rx.recv_timeout(timeout) {
                Ok(v) => self.pending.extend(v),
                Err(RecvTimeoutError::Timeout) => return Err(LinkError::Timeout(timeout)),
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(LinkError::Closed(
                        "the other end of the channel link is gone".into(),
                    ));
                }
            }
        }
        let n = buf.len().min(self.pending.len());
        for (b, x) in buf.iter_mut().zip(self.pending.drain(..n)) {
            *b = x;
        }
        Ok(n)
    }
}
