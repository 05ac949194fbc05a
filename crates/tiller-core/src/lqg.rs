//! LQG in velocity form with DC-gain precompensation (the helicopter case study):
//!
//! Δu(k) = −K x̂(k) + K_y r(k),  u(k) = u(k−1) + P_c Δu(k),
//! x̂(k+1) = A_a x̂(k) + B_a Δu(k) + L (y(k) − C_a x̂(k)),
//!
//! with the augmented state x_a = [y; Δx] (n_a = p + n), zero initial conditions.

//! The runtime evaluates these equations as one linear system, so a sample is a single
//! matrix-vector product (the latency of a sample is what bounds a fast loop):
//!
//! [x̂(k+1); u(k) − u(k−1)] = M [x̂(k); y(k); r(k)],
//!
//! M = [[A_a − B_a K − L C_a, L, B_a K_y], [−P_c K, 0, P_c K_y]],
//!
//! with M formed in f64 by [`Lqg::load`] (then rounded once to `R`).

use crate::layout::{Layout, gemv, gemv_inline};
use crate::{Controller, Real};

/// Block order in the buffer: M, (n_a + m) × (n_a + 2p), column-major.
const M_: usize = 0;
/// s = [x̂(k); y(k); r(k)].
const S_: usize = 1;
/// C_a, p × n_a column-major, only for the output estimate ŷ = C_a x̂. Between S_ and
/// CA_: u(k−1) (m) and scratch for the product (n_a + m).
const CA_: usize = 3;
const NBLOCKS: usize = 4;

const fn layout(na: usize, m: usize, p: usize) -> Layout<NBLOCKS> {
    Layout::new([(na + m) * (na + 2 * p), na + 2 * p, m + na + m, p * na])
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

/// A design as [`Lqg::load`] takes it (row-major blocks), its lengths checked.
pub(crate) struct Design<'a> {
    na: usize,
    m: usize,
    p: usize,
    /// K, K_y, P_c, A_a, B_a, C_a, L.
    b: [&'a [f64]; 7],
}

impl<'a> Design<'a> {
    /// The blocks K, K_y, P_c, A_a, B_a, C_a, L for (n_a, m, p).
    pub(crate) fn new(
        (na, m, p): (usize, usize, usize),
        b: [&'a [f64]; 7],
    ) -> Result<Self, BadBlock> {
        let names = ["K", "Ky", "Pc", "Aa", "Ba", "Ca", "L"];
        let lens = [m * na, m * p, m * m, na * na, na * m, p * na, na * p];
        for ((name, src), len) in names.iter().zip(&b).zip(lens) {
            if src.len() != len {
                return Err(BadBlock(name));
            }
        }
        Ok(Design { na, m, p, b })
    }

    /// Entry (i, j) of the combined matrix M, its products formed in f64.
    pub(crate) fn entry(&self, i: usize, j: usize) -> f64 {
        let (na, m, p) = (self.na, self.m, self.p);
        let [k, ky, pc, aa, ba, ca, l] = self.b;
        let sum = |len: usize, f: &dyn Fn(usize) -> f64| (0..len).map(f).sum::<f64>();
        let kx = |i: usize, j: usize| k[i * na + j];
        match (i.checked_sub(na), j.checked_sub(na)) {
            // x̂ rows: x̂, y and r columns.
            (None, None) => {
                aa[i * na + j]
                    - sum(m, &|q| ba[i * m + q] * kx(q, j))
                    - sum(p, &|q| l[i * p + q] * ca[q * na + j])
            }
            (None, Some(jy)) if jy < p => l[i * p + jy],
            (None, Some(jy)) => sum(m, &|q| ba[i * m + q] * ky[q * p + (jy - p)]),
            // Δ(P_c u) rows.
            (Some(iu), None) => -sum(m, &|q| pc[iu * m + q] * kx(q, j)),
            (Some(_), Some(jy)) if jy < p => 0.0,
            (Some(iu), Some(jy)) => sum(m, &|q| pc[iu * m + q] * ky[q * p + (jy - p)]),
        }
    }
}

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
        let (na, m, p) = (self.na, self.m, self.p);
        let d = Design::new((na, m, p), [k, ky, pc, aa, ba, ca, l])?;
        let (rows, cols) = (na + m, na + 2 * p);
        let lay = layout(na, m, p);
        let mm = &mut self.buf.as_mut()[lay.start[M_]..lay.start[S_]];
        for i in 0..rows {
            for j in 0..cols {
                mm[j * rows + i] = R::from_f64(d.entry(i, j));
            }
        }
        let cam = &mut self.buf.as_mut()[lay.start[CA_]..];
        for i in 0..p {
            for j in 0..na {
                cam[j * p + i] = R::from_f64(ca[i * na + j]);
            }
        }
        self.reset();
        Ok(())
    }

    /// M of the module docs, (n_a + m) × (n_a + 2p) column-major, as loaded.
    pub fn matrix(&self) -> &[R] {
        let lay = layout(self.na, self.m, self.p);
        &self.buf.as_ref()[lay.start[M_]..lay.start[S_]]
    }

    /// C_a, p × n_a column-major, as loaded.
    pub fn output_matrix(&self) -> &[R] {
        let lay = layout(self.na, self.m, self.p);
        &self.buf.as_ref()[lay.start[CA_]..]
    }

    /// The current estimate x̂(k).
    pub fn estimate(&self) -> &[R] {
        let lay = layout(self.na, self.m, self.p);
        &self.buf.as_ref()[lay.start[S_]..lay.start[S_] + self.na]
    }
}

crate::layout::storage_accessors!(Lqg, na);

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

    // Always inlined: a caller that knows the controller's type (the simulator's AVX2
    // loop) gets the product in its own registers and instruction set.
    #[inline(always)]
    fn step(&mut self, y: &[R], r: &[R], u: &mut [R]) {
        let (na, m, p) = (self.na, self.m, self.p);
        debug_assert!(y.len() == p && r.len() == p && u.len() == m);
        let lay = layout(na, m, p);
        let (mm, rest) = self.buf.as_mut().split_at_mut(lay.start[S_]);
        let (s, rest) = rest.split_at_mut(na + 2 * p);
        let (uprev, rest) = rest.split_at_mut(m);
        let out = &mut rest[..na + m];
        // Flushing while copying keeps these tiny copies from becoming library calls
        // (a subnormal measurement carries nothing either).
        let (sy, sr) = s[na..].split_at_mut(p);
        for (si, v) in sy.iter_mut().zip(y) {
            *si = v.flush_subnormal();
        }
        for (si, v) in sr.iter_mut().zip(r) {
            *si = v.flush_subnormal();
        }
        gemv_inline(mm, s, out, false);
        // x̂(k+1) is the next sample's x̂; u(k) = u(k−1) + the product is its u(k−1).
        let (xo, duo) = out.split_at(na);
        for (si, o) in s[..na].iter_mut().zip(xo) {
            *si = o.flush_subnormal();
        }
        for ((up, ui), d) in uprev.iter_mut().zip(u.iter_mut()).zip(duo) {
            let v = (*up + *d).flush_subnormal();
            *up = v;
            *ui = v;
        }
    }

    fn reset(&mut self) {
        let lay = layout(self.na, self.m, self.p);
        for v in &mut self.buf.as_mut()[lay.start[S_]..lay.start[CA_]] {
            *v = R::ZERO;
        }
    }

    fn state_estimate(&self) -> &[R] {
        self.estimate()
    }

    /// u(k) = u(k−1) − P_c K x̂(k) + P_c K_y r(k): the LQG's control does not read y(k).
    /// The same products as [`Controller::step`], summed in another order: equal to
    /// rounding (a few ulps).
    fn control_ahead(&self, r: &[R], u: &mut [R]) -> bool {
        let (na, m, p) = (self.na, self.m, self.p);
        let lay = layout(na, m, p);
        let buf = self.buf.as_ref();
        let mm = &buf[..lay.start[S_]];
        let xhat = &buf[lay.start[S_]..lay.start[S_] + na];
        let uprev = &buf[lay.start[S_] + na + 2 * p..lay.start[S_] + na + 2 * p + m];
        let rows = na + m;
        for i in 0..m {
            let row = |j: usize| mm[j * rows + na + i];
            let mut acc = R::ZERO;
            for (j, x) in xhat.iter().enumerate() {
                acc += row(j) * *x;
            }
            for (q, rq) in r.iter().enumerate() {
                acc += row(na + p + q) * *rq;
            }
            u[i] = (uprev[i] + acc).flush_subnormal();
        }
        true
    }

    fn output_estimate(&self, yhat: &mut [R]) -> bool {
        let lay = layout(self.na, self.m, self.p);
        gemv(
            &self.buf.as_ref()[lay.start[CA_]..],
            self.estimate(),
            yhat,
            false,
        );
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::tests::lcg;
    use std::{vec, vec::Vec};

    /// The combined form against the velocity-form equations evaluated literally, over
    /// random designs of several sizes and 50 samples of random measurements.
    #[test]
    #[allow(clippy::needless_range_loop)]
    fn combined_form_equals_the_velocity_form_equations() {
        let mut st = 11;
        for (na, m, p) in [
            (1, 1, 1),
            (2, 1, 1),
            (4, 2, 2),
            (8, 2, 2),
            (9, 3, 2),
            (12, 1, 4),
        ] {
            let mut rnd = |len: usize| (0..len).map(|_| 0.3 * lcg(&mut st)).collect::<Vec<f64>>();
            let (k, ky, pc) = (rnd(m * na), rnd(m * p), rnd(m * m));
            let (aa, ba, ca, l) = (rnd(na * na), rnd(na * m), rnd(p * na), rnd(na * p));
            let mut c = Lqg::new(
                na,
                m,
                p,
                vec![0.0f64; Lqg::<f64, Vec<f64>>::storage_len(na, m, p)],
            )
            .unwrap();
            c.load(&k, &ky, &pc, &aa, &ba, &ca, &l).unwrap();
            let (mut xh, mut up) = (vec![0.0; na], vec![0.0; m]);
            let mut u = vec![0.0; m];
            for _ in 0..50 {
                let (y, r) = (rnd(p), rnd(p));
                let mut yhat = vec![0.0; p];
                assert!(c.output_estimate(&mut yhat));
                for i in 0..p {
                    let want: f64 = (0..na).map(|j| ca[i * na + j] * xh[j]).sum();
                    assert!((yhat[i] - want).abs() < 1e-12, "({na},{m},{p}) ŷ{i}");
                }
                assert_eq!(c.state_estimate().len(), na);
                let mut ahead = vec![0.0; m];
                assert!(c.control_ahead(&r, &mut ahead));
                c.step(&y, &r, &mut u);
                for i in 0..m {
                    assert!(
                        (ahead[i] - u[i]).abs() <= 1e-14 * (1.0 + u[i].abs()),
                        "ahead u{i}"
                    );
                }
                let du: Vec<f64> = (0..m)
                    .map(|i| {
                        (0..p).map(|j| ky[i * p + j] * r[j]).sum::<f64>()
                            - (0..na).map(|j| k[i * na + j] * xh[j]).sum::<f64>()
                    })
                    .collect();
                let uw: Vec<f64> = (0..m)
                    .map(|i| up[i] + (0..m).map(|j| pc[i * m + j] * du[j]).sum::<f64>())
                    .collect();
                let e: Vec<f64> = (0..p)
                    .map(|i| y[i] - (0..na).map(|j| ca[i * na + j] * xh[j]).sum::<f64>())
                    .collect();
                xh = (0..na)
                    .map(|i| {
                        (0..na).map(|j| aa[i * na + j] * xh[j]).sum::<f64>()
                            + (0..m).map(|j| ba[i * m + j] * du[j]).sum::<f64>()
                            + (0..p).map(|j| l[i * p + j] * e[j]).sum::<f64>()
                    })
                    .collect();
                up = uw.clone();
                for i in 0..m {
                    assert!((u[i] - uw[i]).abs() < 1e-12, "({na},{m},{p}) u{i}");
                }
                for i in 0..na {
                    assert!(
                        (c.estimate()[i] - xh[i]).abs() < 1e-12,
                        "({na},{m},{p}) x̂{i}"
                    );
                }
            }
            assert!(c.load(&k[1..], &ky, &pc, &aa, &ba, &ca, &l) == Err(BadBlock("K")));
        }
    }
}
