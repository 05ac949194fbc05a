//! A fault-injecting wrapper around any [`Link`], for tests of the host's and the
//! device's fault handling: lost frames, corrupted bytes, late frames, and a device that
//! disappears.

use crate::{Link, LinkError};
use std::time::Duration;

/// Which faults to inject. Counts are of `send` calls (one frame each for the host and
/// the emulator).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Faults {
    /// Drop every `n`-th send (the frame is lost on the line).
    pub drop_every: Option<usize>,
    /// Flip one bit in every `n`-th send (the CRC must catch it).
    pub corrupt_every: Option<usize>,
    /// Leave the first `n` sends alone.
    pub skip: usize,
    /// After this many sends the link is closed, both ways (the board unplugged).
    pub close_after: Option<usize>,
    /// Hold every `n`-th send back for the duration before it goes out (a slow device,
    /// a congested USB bridge): `(n, delay)`.
    pub delay_every: Option<(usize, Duration)>,
}

/// What a [`FaultyLink`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FaultCounts {
    /// Sends seen.
    pub sent: usize,
    /// Sends dropped.
    pub dropped: usize,
    /// Sends corrupted.
    pub corrupted: usize,
    /// Sends delayed.
    pub delayed: usize,
}

/// `inner` with [`Faults`] injected on what this end sends.
#[derive(Debug)]
pub struct FaultyLink<L: Link> {
    inner: L,
    faults: Faults,
    counts: FaultCounts,
}

impl<L: Link> FaultyLink<L> {
    /// Wraps `inner`.
    pub fn new(inner: L, faults: Faults) -> Self {
        FaultyLink {
            inner,
            faults,
            counts: FaultCounts::default(),
        }
    }

    /// What was injected so far.
    pub fn counts(&self) -> FaultCounts {
        self.counts
    }

    fn closed(&self) -> bool {
        self.faults
            .close_after
            .is_some_and(|n| self.counts.sent >= n)
    }

    fn hits(&self, every: Option<usize>) -> bool {
        let k = self.counts.sent;
        every.is_some_and(|n| n > 0 && k > self.faults.skip && k.is_multiple_of(n))
    }
}

impl<L: Link> Link for FaultyLink<L> {
    fn send(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        if self.closed() {
            return Err(LinkError::Closed(
                "the faulty link closed (injected)".into(),
            ));
        }
        self.counts.sent += 1;
        if let Some((n, d)) = self.faults.delay_every
            && self.hits(Some(n))
        {
            self.counts.delayed += 1;
            std::thread::sleep(d);
        }
        if self.hits(self.faults.drop_every) {
            self.counts.dropped += 1;
            return Ok(());
        }
        if self.hits(self.faults.corrupt_every) && !bytes.is_empty() {
            self.counts.corrupted += 1;
            let mut b = bytes.to_vec();
            let at = self.counts.sent % b.len().max(1);
            // Not the delimiter: the frame must arrive, damaged.
            let at = if b[at] == 0 { at.saturating_sub(1) } else { at };
            b[at] ^= 0x10;
            return self.inner.send(&b);
        }
        self.inner.send(bytes)
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, LinkError> {
        if self.closed() {
            return Err(LinkError::Closed(
                "the faulty link closed (injected)".into(),
            ));
        }
        self.inner.recv(buf, timeout)
    }
}
