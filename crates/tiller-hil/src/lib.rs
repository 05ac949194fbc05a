//! # tiller-hil
//!
//! Hardware in the loop, on tiller-core's frame codec (docs/protocol.md, docs/hil.md):
//! byte links ([`Link`]: serial ports by path, in-process pairs from [`duplex`], fault
//! injection), the lockstep host ([`HilHost`], a `Controller` that tiller's simulator
//! runs, so a lossless HIL run is the simulation bit for bit), the device emulator
//! ([`Device`]), the real-time DAQ loop ([`run_daq`] over a [`DaqHost`], paced by a
//! [`Clock`]) and the DAQ board emulator ([`DaqBoard`], a simulated plant behind a
//! link).

mod board;
mod channel;
mod daq;
mod device;
mod faults;
mod host;
mod pace;
mod serial;
mod signal;

pub use board::{DaqBoard, SessionEnd};
pub use channel::{ChannelLink, duplex};
pub use daq::{DaqConfig, DaqHost, DaqLog, DaqOutcome, DaqRow, run_daq};
pub use device::{Device, DeviceExit};
pub use faults::{FaultCounts, Faults, FaultyLink};
pub use host::{HilError, HilHost, HilOptions, HilStats, MAX_FRAME, StopReason, quantiles};
pub use pace::{Clock, Paced};
pub use serial::SerialLink;
pub use signal::{sigint_flag, sigterm_flag};

use std::collections::VecDeque;
use std::time::Duration;
use thiserror::Error;

/// Failures of a link.
#[derive(Debug, Error)]
pub enum LinkError {
    /// Nothing arrived within the timeout.
    #[error("timed out after {0:?} waiting for the device")]
    Timeout(Duration),
    /// The device or port vanished.
    #[error("the link is closed: {0}")]
    Closed(String),
    /// No port at that path.
    #[error("{0}: no such port")]
    NoPort(String),
    /// Another program holds the port.
    #[error("{0}: port busy")]
    Busy(String),
    /// An I/O error from the operating system.
    #[error("I/O error on the link: {0}")]
    Io(#[from] std::io::Error),
}

/// A bidirectional byte link to a device.
pub trait Link {
    /// Writes all of `bytes`.
    fn send(&mut self, bytes: &[u8]) -> Result<(), LinkError>;
    /// Reads at least one byte into `buf` (returning how many) or fails after `timeout`.
    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, LinkError>;
}

/// Two in-memory queues: what one end sends the other receives. Deterministic, for tests.
#[derive(Debug, Default)]
pub struct MemoryLink {
    inbox: VecDeque<u8>,
    outbox: VecDeque<u8>,
    closed: bool,
}

impl MemoryLink {
    /// An open, empty link.
    pub fn new() -> Self {
        Self::default()
    }
    /// Bytes the local end has sent and the peer has not taken yet.
    pub fn take_sent(&mut self) -> Vec<u8> {
        self.outbox.drain(..).collect()
    }
    /// Delivers bytes from the peer.
    pub fn deliver(&mut self, bytes: &[u8]) {
        self.inbox.extend(bytes);
    }
    /// Simulates the device vanishing.
    pub fn close(&mut self) {
        self.closed = true;
    }
}

impl Link for MemoryLink {
    fn send(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        if self.closed {
            return Err(LinkError::Closed("memory link closed".into()));
        }
        self.outbox.extend(bytes);
        Ok(())
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, LinkError> {
        if self.inbox.is_empty() {
            return Err(if self.closed {
                LinkError::Closed("memory link closed".into())
            } else {
                LinkError::Timeout(timeout)
            });
        }
        let n = buf.len().min(self.inbox.len());
        for (b, x) in buf.iter_mut().zip(self.inbox.drain(..n)) {
            *b = x;
        }
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loopback_and_failures() {
        let mut l = MemoryLink::new();
        l.send(&[1, 2, 3]).unwrap();
        assert_eq!(l.take_sent(), vec![1, 2, 3]);
        let mut buf = [0u8; 2];
        assert!(matches!(
            l.recv(&mut buf, Duration::from_millis(1)),
            Err(LinkError::Timeout(_))
        ));
        l.deliver(&[9, 8, 7]);
        assert_eq!(l.recv(&mut buf, Duration::ZERO).unwrap(), 2);
        assert_eq!(buf, [9, 8]);
        l.close();
        assert!(l.send(&[0]).is_err());
        assert_eq!(l.recv(&mut buf, Duration::ZERO).unwrap(), 1);
        assert!(matches!(
            l.recv(&mut buf, Duration::ZERO),
            Err(LinkError::Closed(_))
        ));
    }
}
