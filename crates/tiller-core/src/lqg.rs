//! LQG in velocity form with DC-gain precompensation (the helicopter case study):
//!
//! Δu(k) = −K x̂(k) + K_y r(k),  u(k) = u(k−1) + P_c Δu(k),
//! x̂(k+1) = A_a x̂(k) + B_a Δu(k) + L (y(k) − C_a x̂(k)),
//!
//! with the augmented state x_a = [y; Δx] (n_a = p + n), zero initial conditions.

use crate::layout::{dot, load, mat_vec_add, Layout};
use crate::{Controller, Real};

/// Block order in the buffer.
const K: usize = 0;
const KY: usize = 1;
const PC: usize = 2;
const AA: usize = 3;
const BA: usize = 4;
const CA: usize = 5;
const L: usize = 6;
const XHAT: usize = 7;
// then u(k−1) (m), Δu scratch (m), innovation scratch (p), old-x̂ scratch (n_a).
const NBLOCKS: usize = 12;

const fn layout(na: usize, m: usize, p: usize) -> Layout<NBLOCKS> {
    // The last block is scratch for the previous estimate.
    Layout::new([
        m * na,
        m * p,
        m * m,
        na * na,
        na * m,
        p * na,
        na * p,
        na,
        m,
        m,
        p,
        na,
    ])
}

/// The LQG velocity-form runtime over a flat buffer `S` of [`Lqg::storage_len`] numbers.
///
/// ```
/// use tiller_core::{Controller, Lqg};
/// // A scalar example: n_a = 2 (y and Δx), one input, one output.
/// let mut c = Lqg::new(2, 1, 1, vec![0.0f64; Lqg::<f64, Vec<f64>>::storage_len(2, 1, 1)]).unwrap();
/// c.load(&[0.5, 0.1], &[0.5], &[2.0], &[1.0, 0.9, 0.0, 0.9], &[0.2, 0.2], &[1.0, 0.0], &[0.6, 0.0]).unwrap();
/// let mut u = [0.0];
/// c.step(&[0.0], &[1.0], &mut u);
/// assert_eq!(u, [1.0]); // Δu = Ky r = 0.5, u = Pc Δu
/// ```
#[derive(Clone, Debug)]
pub struct Lqg<R: Real, S: AsRef<[R]> + AsMut<[R]>> {
    na: usize,
    m: usize,
    p: usize,
    buf: S,
    _r: core::marker::PhantomData<R>,
}

/// Which block of [`Lqg::load`] had the wrong length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BadBlock(pub &'static str);

impl<R: Real, S: AsRef<[R]> + AsMut<[R]>> Lqg<R, S> {
    /// Numbers the buffer must hold for n_a augmented states, m inputs, p outputs.
    pub const fn storage_len(na: usize, m: usize, p: usize) -> usize {
        layout(na, m, p).len
    }

    /// A runtime with zero gains and zero state; `None` when `buf` has the wrong length.
    pub fn new(na: usize, m: usize, p: usize, mut buf: S) -> Option<Self> {
        if buf.as_ref().len() != Self::storage_len(na, m, p) {
            return None;
        }
        for v in buf.as_mut() {
            *v = R::ZERO;
        }
        Some(Lqg {
            na,
            m,
            p,
            buf,
            _r: core::marker::PhantomData,
        })
    }

    fn block(&self, i: usize) -> &[R] {
        let l = layout(self.na, self.m, self.p);
        let end = if i + 1 < NBLOCKS {
            l.start[i + 1]
        } else {
            l.len
        };
        &self.buf.as_ref()[l.start[i]..end]
    }

    /// Loads the design, every matrix row-major: K (m×n_a), K_y (m×p), P_c (m×m),
    /// A_a (n_a×n_a), B_a (n_a×m), C_a (p×n_a), L (n_a×p). Resets the state.
    #[allow(clippy::too_many_arguments)]
    pub fn load(
        &mut self,
        k: &[f64],
        ky: &[f64],
        pc: &[f64],
        aa: &[f64],
        ba: &[f64],
        ca: &[f64],
        l: &[f64],
    ) -> Result<(), BadBlock> {
        let lay = layout(self.na, self.m, self.p);
        let names = ["K", "Ky", "Pc", "Aa", "Ba", "Ca", "L"];
        let srcs = [k, ky, pc, aa, ba, ca, l];
        let buf = self.buf.as_mut();
        for (i, src) in srcs.iter().enumerate() {
            let (s, e) = (lay.start[i], lay.start[i + 1]);
            if !load(&mut buf[s..e], src) {
                return Err(BadBlock(names[i]));
            }
        }
        self.reset();
        Ok(())
    }

    /// The current estimate x̂(k).
    pub fn estimate(&self) -> &[R] {
        self.block(XHAT)
    }
}

impl<R: Real, S: AsRef<[R]> + AsMut<[R]>> Controller<R> for Lqg<R, S> {
    fn n_measurements(&self) -> usize {
        self.p
    }
    fn n_references(&self) -> usize {
        self.p
    }
    fn n_controls(&self) -> usize {
        self.m
    }

    fn step(&mut self, y: &[R], r: &[R], u: &mut [R]) {
        let (na, m, p) = (self.na, self.m, self.p);
        debug_assert!(y.len() == p && r.len() == p && u.len() == m);
        let lay = layout(na, m, p);
        let buf = self.buf.as_mut();
        // Split the buffer: parameters (read) before XHAT, state and scratch after.
        let (params, state) = buf.split_at_mut(lay.start[XHAT]);
        let blk = |i: usize| &params[lay.start[i]..lay.start[i + 1]];
        let (xhat, rest) = state.split_at_mut(na);
        let (uprev, rest) = rest.split_at_mut(m);
        let (du, rest) = rest.split_at_mut(m);
        let (innov, old) = rest.split_at_mut(p);
        // Δu = −K x̂ + K_y r.
        for v in du.iter_mut() {
            *v = R::ZERO;
        }
        mat_vec_add(blk(KY), m, p, r, du);
        for (i, d) in du.iter_mut().enumerate() {
            *d -= dot(&blk(K)[i * na..(i + 1) * na], xhat);
        }
        // u = u(k−1) + P_c Δu.
        u.copy_from_slice(uprev);
        mat_vec_add(blk(PC), m, m, du, u);
        for (up, ui) in uprev.iter_mut().zip(u.iter()) {
            *up = ui.flush_subnormal();
        }
        // e = y − C_a x̂; x̂ ← A_a x̂ + B_a Δu + L e (from a copy of the old x̂).
        for (i, e) in innov.iter_mut().enumerate() {
            *e = y[i] - dot(&blk(CA)[i * na..(i + 1) * na], xhat);
        }
        old.copy_from_slice(xhat);
        for (i, x) in xhat.iter_mut().enumerate() {
            *x = (dot(&blk(AA)[i * na..(i + 1) * na], old)
                + dot(&blk(BA)[i * m..(i + 1) * m], du)
                + dot(&blk(L)[i * p..(i + 1) * p], innov))
            .flush_subnormal();
        }
    }

    fn reset(&mut self) {
        let lay = layout(self.na, self.m, self.p);
        for v in &mut self.buf.as_mut()[lay.start[XHAT]..] {
            *v = R::ZERO;
        }
    }
}
