//! DLQT-I: LQ tracking with integral action in incremental form (Ruscio's augmented
//! model, the USV case study), with MATLAB's sign (Δu = −K x̃, K = [K₁ K₂]):
//!
//! u(k) = u(k−1) − K₁ (x(k) − x(k−1)) − K₂ (y(k−1) − r(k)),  y = C x,
//!
//! zero x(−1), y(−1), u(−1). The measurement is the full state x. The USV thesis prints
//! the negated gains (its Δu = K x̃); the control is the same.

use crate::layout::{Layout, dot, load};
use crate::{Controller, Real};

const K1: usize = 0;
const K2: usize = 1;
const C: usize = 2;
const XPREV: usize = 3;
// then u(k−1) (m).

const fn layout(n: usize, m: usize, p: usize) -> Layout<5> {
    Layout::new([m * n, m * p, p * n, n, m])
}

/// The DLQT-I runtime over a flat buffer of [`Dlqti::storage_len`] numbers.
///
/// ```
/// use tiller_core::{Controller, Dlqti};
/// let mut c = Dlqti::new(1, 1, 1, [0.0f32; 5]).unwrap();
/// c.load(&[2.0], &[0.5], &[1.0]).unwrap();
/// let mut u = [0.0f32];
/// c.step(&[0.0], &[1.0], &mut u); // u = 0 − K1 (0 − 0) − K2 (0 − 1)
/// assert_eq!(u, [0.5]);
/// ```
#[derive(Clone, Debug)]
pub struct Dlqti<R: Real, S: AsRef<[R]> + AsMut<[R]>> {
    n: usize,
    m: usize,
    p: usize,
    buf: S,
    _r: core::marker::PhantomData<R>,
}

impl<R: Real, S: AsRef<[R]> + AsMut<[R]>> Dlqti<R, S> {
    /// Numbers the buffer must hold for n states, m inputs, p outputs.
    pub const fn storage_len(n: usize, m: usize, p: usize) -> usize {
        layout(n, m, p).len
    }

    /// A runtime with zero gains; `None` when `buf` has the wrong length.
    pub fn new(n: usize, m: usize, p: usize, mut buf: S) -> Option<Self> {
        if buf.as_ref().len() != Self::storage_len(n, m, p) {
            return None;
        }
        for v in buf.as_mut() {
            *v = R::ZERO;
        }
        Some(Dlqti {
            n,
            m,
            p,
            buf,
            _r: core::marker::PhantomData,
        })
    }

    /// Loads K₁ (m×n), K₂ (m×p) and C (p×n), row-major; resets the memory. `Err` names
    /// the block with the wrong length.
    pub fn load(&mut self, k1: &[f64], k2: &[f64], c: &[f64]) -> Result<(), crate::lqg::BadBlock> {
        let lay = layout(self.n, self.m, self.p);
        let buf = self.buf.as_mut();
        for (i, (src, name)) in [(k1, "K1"), (k2, "K2"), (c, "C")].iter().enumerate() {
            if !load(&mut buf[lay.start[i]..lay.start[i + 1]], src) {
                return Err(crate::lqg::BadBlock(name));
            }
        }
        self.reset();
        Ok(())
    }

    /// K₁ (m×n), K₂ (m×p) and C (p×n), row-major, as loaded.
    pub fn blocks(&self) -> [&[R]; 3] {
        let lay = layout(self.n, self.m, self.p);
        let b = self.buf.as_ref();
        [K1, K2, C].map(|i| &b[lay.start[i]..lay.start[i + 1]])
    }
}

crate::layout::storage_accessors!(Dlqti, n);

impl<R: Real, S: AsRef<[R]> + AsMut<[R]>> Controller<R> for Dlqti<R, S> {
    fn n_measurements(&self) -> usize {
        self.n
    }
    fn n_references(&self) -> usize {
        self.p
    }
    fn n_controls(&self) -> usize {
        self.m
    }

    fn step(&mut self, x: &[R], r: &[R], u: &mut [R]) {
        let (n, m, p) = (self.n, self.m, self.p);
        debug_assert!(x.len() == n && r.len() == p && u.len() == m);
        let lay = layout(n, m, p);
        let (params, state) = self.buf.as_mut().split_at_mut(lay.start[XPREV]);
        let blk = |i: usize| &params[lay.start[i]..lay.start[i + 1]];
        let (xprev, uprev) = state.split_at_mut(n);
        for i in 0..m {
            let mut acc = uprev[i];
            let k1 = &blk(K1)[i * n..(i + 1) * n];
            for j in 0..n {
                acc -= k1[j] * (x[j] - xprev[j]);
            }
            let k2 = &blk(K2)[i * p..(i + 1) * p];
            for (j, rj) in r.iter().enumerate() {
                // y(k−1) = C x(k−1)
                let yprev = dot(&blk(C)[j * n..(j + 1) * n], xprev);
                acc -= k2[j] * (yprev - *rj);
            }
            u[i] = acc;
        }
        for (up, ui) in uprev.iter_mut().zip(u.iter()) {
            *up = ui.flush_subnormal();
        }
        for (xp, xi) in xprev.iter_mut().zip(x) {
            *xp = xi.flush_subnormal();
        }
    }

    fn reset(&mut self) {
        let lay = layout(self.n, self.m, self.p);
        for v in &mut self.buf.as_mut()[lay.start[XPREV]..] {
            *v = R::ZERO;
        }
    }
}
