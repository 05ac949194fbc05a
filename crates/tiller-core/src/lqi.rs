//! LQI (MATLAB's `lqi`): state feedback with an integrator on the tracking error,
//!
//! u(k) = −K_x x(k) − K_i x_i(k),  y(k) = C x(k) + D u(k),  x_i(k+1) = x_i(k) + h (r(k) − y(k)),
//!
//! with h the sample time (MATLAB's discrete form; for a continuous design it is the
//! forward-Euler step of ẋ_i = r − y at the rate the controller runs). Zero x_i(0). The
//! measurement is the full state x.

use crate::layout::{Layout, dot, load};
use crate::{Controller, Real};

const KX: usize = 0;
const KI: usize = 1;
const C: usize = 2;
const D: usize = 3;
const H: usize = 4;
const XI: usize = 5;

const fn layout(n: usize, m: usize, p: usize) -> Layout<6> {
    Layout::new([m * n, m * p, p * n, p * m, 1, p])
}

/// The LQI runtime over a flat buffer of [`Lqi::storage_len`] numbers.
///
/// ```
/// use tiller_core::{Controller, Lqi};
/// let mut c = Lqi::new(1, 1, 1, [0.0f64; 6]).unwrap();
/// c.load(&[2.0], &[-1.0], &[1.0], &[0.0], 0.1).unwrap();
/// let mut u = [0.0];
/// c.step(&[0.0], &[1.0], &mut u); // x_i(0) = 0: u = 0; then x_i = 0.1 (1 − 0)
/// assert_eq!(u, [0.0]);
/// c.step(&[0.0], &[1.0], &mut u); // u = −(−1)(0.1)
/// assert!((u[0] - 0.1).abs() < 1e-15);
/// ```
#[derive(Clone, Debug)]
pub struct Lqi<R: Real, S: AsRef<[R]> + AsMut<[R]>> {
    n: usize,
    m: usize,
    p: usize,
    buf: S,
    _r: core::marker::PhantomData<R>,
}

impl<R: Real, S: AsRef<[R]> + AsMut<[R]>> Lqi<R, S> {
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
        Some(Lqi {
            n,
            m,
            p,
            buf,
            _r: core::marker::PhantomData,
        })
    }

    /// Loads K_x (m×n), K_i (m×p), C (p×n), D (p×m), row-major, and the sample time h;
    /// resets the integrator. `Err` names the block with the wrong length.
    pub fn load(
        &mut self,
        kx: &[f64],
        ki: &[f64],
        c: &[f64],
        d: &[f64],
        h: f64,
    ) -> Result<(), crate::lqg::BadBlock> {
        let lay = layout(self.n, self.m, self.p);
        let buf = self.buf.as_mut();
        let h = [h];
        for (i, (src, name)) in [(kx, "Kx"), (ki, "Ki"), (c, "C"), (d, "D"), (&h[..], "h")]
            .iter()
            .enumerate()
        {
            if !load(&mut buf[lay.start[i]..lay.start[i + 1]], src) {
                return Err(crate::lqg::BadBlock(name));
            }
        }
        self.reset();
        Ok(())
    }

    /// K_x (m×n), K_i (m×p), C (p×n), D (p×m) row-major, and h, as loaded.
    pub fn blocks(&self) -> ([&[R]; 4], R) {
        let lay = layout(self.n, self.m, self.p);
        let b = self.buf.as_ref();
        (
            [KX, KI, C, D].map(|i| &b[lay.start[i]..lay.start[i + 1]]),
            b[lay.start[H]],
        )
    }

    /// The integrator state x_i.
    pub fn integrator(&self) -> &[R] {
        let lay = layout(self.n, self.m, self.p);
        &self.buf.as_ref()[lay.start[XI]..]
    }
}

crate::layout::storage_accessors!(Lqi, n);

impl<R: Real, S: AsRef<[R]> + AsMut<[R]>> Controller<R> for Lqi<R, S> {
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
        let (params, xi) = self.buf.as_mut().split_at_mut(lay.start[XI]);
        let blk = |i: usize| &params[lay.start[i]..lay.start[i + 1]];
        for (i, ui) in u.iter_mut().enumerate() {
            let kx = &blk(KX)[i * n..(i + 1) * n];
            let ki = &blk(KI)[i * p..(i + 1) * p];
            *ui = -(dot(kx, x) + dot(ki, xi));
        }
        let h = blk(H)[0];
        for (j, (xij, rj)) in xi.iter_mut().zip(r).enumerate() {
            let y = dot(&blk(C)[j * n..(j + 1) * n], x) + dot(&blk(D)[j * m..(j + 1) * m], u);
            *xij = (*xij + h * (*rj - y)).flush_subnormal();
        }
    }

    fn reset(&mut self) {
        let lay = layout(self.n, self.m, self.p);
        for v in &mut self.buf.as_mut()[lay.start[XI]..] {
            *v = R::ZERO;
        }
    }
}
