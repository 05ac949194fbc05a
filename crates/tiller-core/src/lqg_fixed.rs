//! The LQG velocity-form runtime with compile-time sizes: [`crate::Lqg`]'s equations with
//! every matrix a fixed array, so a sample unrolls into straight-line arithmetic — the
//! natural form in firmware, and the fast path of a simulation whose sizes are known when
//! it is compiled.

use crate::layout::{Columns, gemv_fixed};
use crate::lqg::{BadBlock, Design};
use crate::{Controller, Real};

/// [`crate::Lqg`] for NA augmented states (n_a = p + n), M inputs and P outputs fixed at
/// compile time, with its matrices in arrays instead of a buffer.
///
/// It evaluates the same combined form, [x̂(k+1); Δu(k)] = M [x̂(k); y(k); r(k)], by
/// block (Δu(k) does not read y(k)) but in the same order of additions, so for
/// n_a + m ≤ 16 its numbers are [`crate::Lqg`]'s bit for bit (up to the sign of an exact
/// zero), and equal to rounding above.
///
/// ```
/// use tiller_core::{Controller, LqgFixed};
/// // The scalar example of `Lqg`: n_a = 2 (y and Δx), one input, one output.
/// let mut c = LqgFixed::<f64, 2, 1, 1>::new();
/// c.load(&[0.5, 0.1], &[0.5], &[2.0], &[1.0, 0.9, 0.0, 0.9], &[0.2, 0.2], &[1.0, 0.0], &[0.6, 0.0]).unwrap();
/// let mut u = [0.0];
/// c.step(&[0.0], &[1.0], &mut u);
/// assert_eq!(u, [1.0]); // Δu = Ky r = 0.5, u = Pc Δu
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct LqgFixed<R: Real, const NA: usize, const M: usize, const P: usize> {
    /// x̂ rows of M by column block (x̂, y, r), column-major: `mx_x[j]` is column j.
    mx_x: [[R; NA]; NA],
    mx_y: [[R; NA]; P],
    mx_r: [[R; NA]; P],
    /// Δu rows (its y block is zero).
    mu_x: [[R; M]; NA],
    mu_r: [[R; M]; P],
    /// C_a, for ŷ = C_a x̂.
    ca: [[R; P]; NA],
    xhat: [R; NA],
    uprev: [R; M],
}

impl<R: Real, const NA: usize, const M: usize, const P: usize> Default for LqgFixed<R, NA, M, P> {
    fn default() -> Self {
        Self::new()
    }
}

impl<R: Real, const NA: usize, const M: usize, const P: usize> LqgFixed<R, NA, M, P> {
    /// A runtime with zero gains and zero state.
    pub fn new() -> Self {
        LqgFixed {
            mx_x: [[R::ZERO; NA]; NA],
            mx_y: [[R::ZERO; NA]; P],
            mx_r: [[R::ZERO; NA]; P],
            mu_x: [[R::ZERO; M]; NA],
            mu_r: [[R::ZERO; M]; P],
            ca: [[R::ZERO; P]; NA],
            xhat: [R::ZERO; NA],
            uprev: [R::ZERO; M],
        }
    }

    /// Loads the design, as [`crate::Lqg::load`]: every matrix row-major, K (M×NA),
    /// K_y (M×P), P_c (M×M), A_a (NA×NA), B_a (NA×M), C_a (P×NA), L (NA×P). Resets the
    /// state.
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
        let d = Design::new((NA, M, P), [k, ky, pc, aa, ba, ca, l])?;
        // Column j0 + j of M, rows r0 .. into `dst`.
        fn fill<R: Real, const H: usize, const W: usize>(
            dst: &mut [[R; H]; W],
            d: &Design,
            (r0, j0): (usize, usize),
        ) {
            for (j, col) in dst.iter_mut().enumerate() {
                for (i, v) in col.iter_mut().enumerate() {
                    *v = R::from_f64(d.entry(r0 + i, j0 + j));
                }
            }
        }
        fill(&mut self.mx_x, &d, (0, 0));
        fill(&mut self.mx_y, &d, (0, NA));
        fill(&mut self.mx_r, &d, (0, NA + P));
        fill(&mut self.mu_x, &d, (NA, 0));
        fill(&mut self.mu_r, &d, (NA, NA + P));
        for (j, col) in self.ca.iter_mut().enumerate() {
            for (i, v) in col.iter_mut().enumerate() {
                *v = R::from_f64(ca[i * NA + j]);
            }
        }
        self.reset();
        Ok(())
    }

    /// The current estimate x̂(k).
    pub fn estimate(&self) -> &[R; NA] {
        &self.xhat
    }

    /// x̂(k+1) and Δu(k) = −P_c K x̂(k) + P_c K_y r(k) for a flushed measurement and
    /// reference, summed in the order of [`crate::Lqg`]'s product (its accumulator sets,
    /// chosen by its row count n_a + m, and its zero block counted but not multiplied).
    #[inline(always)]
    fn next(&self, yy: &[R; P], rr: &[R; P]) -> ([R; NA], [R; M]) {
        if NA + M <= 4 {
            (self.xrows::<4>(yy, rr), self.delta_u::<4>(rr))
        } else {
            (self.xrows::<2>(yy, rr), self.delta_u::<2>(rr))
        }
    }

    #[inline(always)]
    fn xrows<const G: usize>(&self, yy: &[R; P], rr: &[R; P]) -> [R; NA] {
        let mut c = Columns::<R, NA, G>::new();
        c.add(&self.mx_x, &self.xhat);
        c.add(&self.mx_y, yy);
        c.add(&self.mx_r, rr);
        c.finish()
    }

    #[inline(always)]
    fn delta_u<const G: usize>(&self, rr: &[R; P]) -> [R; M] {
        let mut c = Columns::<R, M, G>::new();
        c.add(&self.mu_x, &self.xhat);
        c.skip(P);
        c.add(&self.mu_r, rr);
        c.finish()
    }
}

/// The first N entries of `v` (zero beyond its end), subnormals flushed.
#[inline(always)]
fn flushed<R: Real, const N: usize>(v: &[R]) -> [R; N] {
    let mut out = [R::ZERO; N];
    for (o, x) in out.iter_mut().zip(v) {
        *o = x.flush_subnormal();
    }
    out
}

impl<R: Real, const NA: usize, const M: usize, const P: usize> Controller<R>
    for LqgFixed<R, NA, M, P>
{
    fn n_measurements(&self) -> usize {
        P
    }
    fn n_references(&self) -> usize {
        P
    }
    fn n_controls(&self) -> usize {
        M
    }

    // Always inlined: with the sizes fixed a step is ~100 multiply-adds of straight-line
    // code, and inside the caller's loop (a simulator's, a firmware's) it keeps the state
    // in registers and takes the loop's instruction set (AVX2 in tiller's simulator).
    #[inline(always)]
    fn step(&mut self, y: &[R], r: &[R], u: &mut [R]) {
        debug_assert!(y.len() == P && r.len() == P && u.len() == M);
        let (yy, rr) = (flushed::<R, P>(y), flushed::<R, P>(r));
        let (xn, du) = self.next(&yy, &rr);
        for (s, v) in self.xhat.iter_mut().zip(&xn) {
            *s = v.flush_subnormal();
        }
        for ((up, ui), d) in self.uprev.iter_mut().zip(u.iter_mut()).zip(&du) {
            let v = (*up + *d).flush_subnormal();
            *up = v;
            *ui = v;
        }
    }

    fn reset(&mut self) {
        self.xhat = [R::ZERO; NA];
        self.uprev = [R::ZERO; M];
    }

    fn state_estimate(&self) -> &[R] {
        &self.xhat
    }

    /// The u(k) of the next step, from the same products (equal bit for bit).
    #[inline]
    fn control_ahead(&self, r: &[R], u: &mut [R]) -> bool {
        let rr = flushed::<R, P>(r);
        let du = if NA + M <= 4 {
            self.delta_u::<4>(&rr)
        } else {
            self.delta_u::<2>(&rr)
        };
        for ((ui, up), d) in u.iter_mut().zip(&self.uprev).zip(&du) {
            *ui = (*up + *d).flush_subnormal();
        }
        true
    }

    #[inline]
    fn output_estimate(&self, yhat: &mut [R]) -> bool {
        let mut out = [R::ZERO; P];
        gemv_fixed(&self.ca, &self.xhat, &mut out, false);
        for (o, v) in yhat.iter_mut().zip(&out) {
            *o = *v;
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Lqg;
    use crate::layout::tests::lcg;
    use std::{vec, vec::Vec};

    /// The fixed runtime against the buffer runtime over a random design and 200 samples:
    /// controls, estimates, output estimates and the announced control.
    fn against_lqg<const NA: usize, const M: usize, const P: usize>(st: &mut u64) {
        let mut rnd = |len: usize| (0..len).map(|_| 0.3 * lcg(st)).collect::<Vec<f64>>();
        let (k, ky, pc) = (rnd(M * NA), rnd(M * P), rnd(M * M));
        let (aa, ba, ca, l) = (rnd(NA * NA), rnd(NA * M), rnd(P * NA), rnd(NA * P));
        let len = Lqg::<f64, Vec<f64>>::storage_len(NA, M, P);
        let mut dynamic = Lqg::new(NA, M, P, vec![0.0f64; len]).unwrap();
        dynamic.load(&k, &ky, &pc, &aa, &ba, &ca, &l).unwrap();
        let mut fixed = LqgFixed::<f64, NA, M, P>::new();
        fixed.load(&k, &ky, &pc, &aa, &ba, &ca, &l).unwrap();
        let close = |a: &[f64], b: &[f64], what: &str| {
            for (x, y) in a.iter().zip(b) {
                assert!(
                    (x - y).abs() <= 1e-13 * (1.0 + y.abs()),
                    "({NA},{M},{P}) {what}: {x} vs {y}"
                );
            }
        };
        let (mut ud, mut uf, mut ua) = ([0.0; M], [0.0; M], [0.0; M]);
        for _ in 0..200 {
            let (y, r) = (rnd(P), rnd(P));
            let (mut yd, mut yf) = ([0.0; P], [0.0; P]);
            assert!(dynamic.output_estimate(&mut yd) && fixed.output_estimate(&mut yf));
            close(&yf, &yd, "ŷ");
            assert!(fixed.control_ahead(&r, &mut ua));
            dynamic.step(&y, &r, &mut ud);
            fixed.step(&y, &r, &mut uf);
            assert_eq!(ua, uf, "control_ahead is the step's control");
            if NA + M <= 16 {
                // The same order of additions: the same numbers.
                assert_eq!(uf, ud, "({NA},{M},{P}) u");
                assert_eq!(
                    fixed.estimate().as_slice(),
                    dynamic.estimate(),
                    "({NA},{M},{P}) x̂"
                );
            }
            close(&uf, &ud, "u");
            close(fixed.estimate(), dynamic.estimate(), "x̂");
        }
        fixed.reset();
        assert!(fixed.estimate().iter().all(|v| *v == 0.0));
        assert_eq!(
            fixed.load(&k, &ky[1..], &pc, &aa, &ba, &ca, &l),
            Err(BadBlock("Ky"))
        );
    }

    #[test]
    fn the_fixed_runtime_equals_the_buffer_runtime() {
        let mut st = 21;
        against_lqg::<1, 1, 1>(&mut st);
        against_lqg::<2, 1, 1>(&mut st);
        against_lqg::<6, 2, 2>(&mut st);
        against_lqg::<8, 2, 2>(&mut st);
        against_lqg::<9, 3, 2>(&mut st);
        against_lqg::<12, 1, 4>(&mut st);
        against_lqg::<20, 2, 3>(&mut st);
    }

    #[test]
    fn runs_in_f32() {
        let mut c = LqgFixed::<f32, 2, 1, 1>::new();
        c.load(
            &[0.5, 0.1],
            &[0.5],
            &[2.0],
            &[1.0, 0.9, 0.0, 0.9],
            &[0.2, 0.2],
            &[1.0, 0.0],
            &[0.6, 0.0],
        )
        .unwrap();
        let mut u = [0.0f32];
        c.step(&[0.0], &[1.0], &mut u);
        assert_eq!(u, [1.0]);
        assert_eq!(
            (c.n_measurements(), c.n_references(), c.n_controls()),
            (1, 1, 1)
        );
    }
}
