//! A single-precision controller in tiller's f64 loop, exactly as a device with f32
//! arithmetic runs it: the plant, the noise and the log stay f64; the measurements and
//! references are rounded to f32 on their way to the controller and its controls widened
//! to f64 on the way back (what the serial protocol's f32 format does on the wire).

use tiller_core::Controller;

/// `C` (a `Controller<f32>`) seen as a `Controller<f64>` (module docs).
///
/// ```
/// use tiller::sim::InF32;
/// use tiller_core::{Controller, StateFeedback};
/// let mut c = InF32::new(StateFeedback::<f32, 1, 1>::new([[0.1]]));
/// let mut u = [0.0f64];
/// c.step(&[1.0 / 3.0], &[], &mut u);
/// assert_eq!(u[0], f64::from(-(0.1f32 * (1.0f32 / 3.0))));
/// ```
#[derive(Clone, Debug)]
pub struct InF32<C: Controller<f32>> {
    inner: C,
    y: Vec<f32>,
    r: Vec<f32>,
    u: Vec<f32>,
    /// The inner state and output estimates widened, refreshed after each step (so the
    /// loop allocates nothing per sample).
    xhat: Vec<f64>,
    yhat: Option<Vec<f64>>,
    yhat32: Vec<f32>,
}

impl<C: Controller<f32>> InF32<C> {
    /// Wraps `inner`.
    pub fn new(inner: C) -> Self {
        let (ny, nr, nu) = (
            inner.n_measurements(),
            inner.n_references(),
            inner.n_controls(),
        );
        let mut c = InF32 {
            xhat: vec![0.0; inner.state_estimate().len()],
            yhat: None,
            yhat32: vec![0.0; ny],
            inner,
            y: vec![0.0; ny],
            r: vec![0.0; nr],
            u: vec![0.0; nu],
        };
        c.widen_estimate();
        c
    }

    /// The f32 controller.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    fn widen_estimate(&mut self) {
        for (d, &s) in self.xhat.iter_mut().zip(self.inner.state_estimate()) {
            *d = f64::from(s);
        }
        self.yhat = if self.inner.output_estimate(&mut self.yhat32) {
            let mut v = self.yhat.take().unwrap_or_default();
            v.clear();
            v.extend(self.yhat32.iter().map(|&s| f64::from(s)));
            Some(v)
        } else {
            None
        };
    }
}

impl<C: Controller<f32>> Controller<f64> for InF32<C> {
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
        for (d, &s) in self.y.iter_mut().zip(y) {
            *d = s as f32;
        }
        for (d, &s) in self.r.iter_mut().zip(r) {
            *d = s as f32;
        }
        self.inner.step(&self.y, &self.r, &mut self.u);
        for (d, &s) in u.iter_mut().zip(&self.u) {
            *d = f64::from(s);
        }
        self.widen_estimate();
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.widen_estimate();
    }

    fn state_estimate(&self) -> &[f64] {
        &self.xhat
    }

    /// (Allocates: only plants with a direct feedthrough ask for it.)
    fn control_ahead(&self, r: &[f64], u: &mut [f64]) -> bool {
        let r32: Vec<f32> = r.iter().map(|&v| v as f32).collect();
        let mut u32 = vec![0.0f32; u.len()];
        if !self.inner.control_ahead(&r32, &mut u32) {
            return false;
        }
        for (d, &s) in u.iter_mut().zip(&u32) {
            *d = f64::from(s);
        }
        true
    }

    fn output_estimate(&self, yhat: &mut [f64]) -> bool {
        match &self.yhat {
            Some(v) => {
                yhat.copy_from_slice(&v[..yhat.len()]);
                true
            }
            None => false,
        }
    }
}
