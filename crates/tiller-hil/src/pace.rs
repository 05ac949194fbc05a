//! Real-time pacing on the monotonic clock, and a controller wrapper that paces each
//! step and ends the run when the user interrupts it.

use crate::StopReason;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use tiller_core::Controller;

/// How long before a deadline the sleep ends and the wait spins: `thread::sleep` wakes
/// 50–100 µs late on Linux, so the last stretch is yielded away instead, which keeps a
/// 1 ms loop's jitter in the tens of µs.
const SPIN: Duration = Duration::from_micros(200);

/// Sample k's start at t₀ + k·Ts on the monotonic clock ([`Instant`]), t₀ being the first
/// [`Clock::wait`]. Deadlines are absolute, so lateness does not accumulate.
#[derive(Clone, Debug)]
pub struct Clock {
    period: Duration,
    start: Option<Instant>,
    lateness_us: Vec<f64>,
}

impl Clock {
    /// A clock ticking every `period`.
    pub fn new(period: Duration) -> Self {
        Clock {
            period,
            start: None,
            lateness_us: Vec::new(),
        }
    }

    /// The period.
    pub fn period(&self) -> Duration {
        self.period
    }

    /// Sleeps until sample k's start and returns how late the wake-up was; the first call
    /// sets t₀ (and is not late).
    pub fn wait(&mut self, k: u64) -> Duration {
        let start = *self.start.get_or_insert_with(Instant::now);
        let due = start + self.period.saturating_mul(k.min(u32::MAX as u64) as u32);
        loop {
            let now = Instant::now();
            if now >= due {
                let late = now - due;
                self.lateness_us.push(late.as_secs_f64() * 1e6);
                return late;
            }
            let left = due - now;
            if left > SPIN {
                std::thread::sleep(left - SPIN);
            } else {
                std::thread::yield_now();
            }
        }
    }

    /// The time since sample k's start (zero before it), for a deadline check.
    pub fn since(&self, k: u64) -> Duration {
        match self.start {
            None => Duration::ZERO,
            Some(s) => {
                let due = s + self.period.saturating_mul(k.min(u32::MAX as u64) as u32);
                Instant::now().saturating_duration_since(due)
            }
        }
    }

    /// Each wake-up's lateness after its sample's start, µs (the loop's jitter).
    pub fn lateness_us(&self) -> &[f64] {
        &self.lateness_us
    }
}

/// A controller paced at its sample time (when given a [`Clock`]) and stopped by a flag:
/// once the flag is set, every control comes back NaN, which ends a simulator's run at
/// that sample with [`Paced::stop_reason`] `Interrupted`. The wrapped controller is not
/// stepped after that.
#[derive(Debug)]
pub struct Paced<C> {
    inner: C,
    clock: Option<Clock>,
    stop: Option<&'static AtomicBool>,
    interrupted: bool,
    k: u64,
}

impl<C> Paced<C> {
    /// `inner`, paced by `clock` (`None`: free-running).
    pub fn new(inner: C, clock: Option<Clock>) -> Self {
        Paced {
            inner,
            clock,
            stop: None,
            interrupted: false,
            k: 0,
        }
    }

    /// Stops at the first sample after `flag` is set (see [`crate::sigint_flag`]).
    pub fn stop_on(mut self, flag: &'static AtomicBool) -> Self {
        self.stop = Some(flag);
        self
    }

    /// `Interrupted` once the flag stopped the run.
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.interrupted.then_some(StopReason::Interrupted)
    }

    /// The pacing clock, with its lateness record.
    pub fn clock(&self) -> Option<&Clock> {
        self.clock.as_ref()
    }

    /// The wrapped controller.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// The wrapped controller, mutably.
    pub fn inner_mut(&mut self) -> &mut C {
        &mut self.inner
    }

    fn stopped(&mut self) -> bool {
        if self.stop.is_some_and(|f| f.load(Ordering::SeqCst)) {
            self.interrupted = true;
        }
        self.interrupted
    }
}

impl<C: Controller<f64>> Controller<f64> for Paced<C> {
    fn n_measurements(&self) -> usize {
        self.inner.n_measurements()
    }
    fn n_references(&self) -> usize {
        self.inner.n_references()
    }
    fn n_controls(&self) -> usize {
        self.inner.n_controls()
    }
    fn step(&mut self, y: &[f64], r: &[f64], u: &mut [f64]) {
        if !self.stopped() {
            if let Some(c) = self.clock.as_mut() {
                c.wait(self.k);
            }
            self.inner.step(y, r, u);
            self.k += 1;
            // A signal during the exchange ends the run here, whatever the link did.
            if !self.stopped() {
                return;
            }
        }
        u.iter_mut().for_each(|v| *v = f64::NAN);
    }
    fn reset(&mut self) {
        self.inner.reset();
        self.k = 0;
    }
    fn state_estimate(&self) -> &[f64] {
        self.inner.state_estimate()
    }
    fn output_estimate(&self, yhat: &mut [f64]) -> bool {
        self.inner.output_estimate(yhat)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clock_keeps_absolute_deadlines() {
        let mut c = Clock::new(Duration::from_millis(2));
        let t0 = Instant::now();
        for k in 0..10 {
            c.wait(k);
        }
        let took = t0.elapsed();
        assert!(took >= Duration::from_millis(18), "{took:?}");
        assert_eq!(c.lateness_us().len(), 10);
        assert!(c.lateness_us().iter().all(|v| *v >= 0.0));
    }

    struct Echo;
    impl Controller<f64> for Echo {
        fn n_measurements(&self) -> usize {
            1
        }
        fn n_references(&self) -> usize {
            0
        }
        fn n_controls(&self) -> usize {
            1
        }
        fn step(&mut self, y: &[f64], _r: &[f64], u: &mut [f64]) {
            u[0] = y[0];
        }
        fn reset(&mut self) {}
    }

    #[test]
    fn a_set_flag_stops_the_steps() {
        static FLAG: AtomicBool = AtomicBool::new(false);
        let mut p = Paced::new(Echo, None).stop_on(&FLAG);
        let mut u = [0.0];
        p.step(&[2.0], &[], &mut u);
        assert_eq!(u, [2.0]);
        assert_eq!(p.stop_reason(), None);
        FLAG.store(true, Ordering::SeqCst);
        p.step(&[3.0], &[], &mut u);
        assert!(u[0].is_nan());
        assert_eq!(p.stop_reason(), Some(StopReason::Interrupted));
    }
}
