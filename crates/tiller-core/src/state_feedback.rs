//! Static state feedback u = −K x (MATLAB's sign convention for `lqr`/`dlqr` gains).

use crate::{Controller, Real};

/// u = −K x with a fixed-size gain matrix K (M controls × N states). The measurement is
/// the full state.
#[derive(Clone, Debug, PartialEq)]
pub struct StateFeedback<R: Real, const N: usize, const M: usize> {
    k: [[R; N]; M],
}

impl<R: Real, const N: usize, const M: usize> StateFeedback<R, N, M> {
    /// A regulator with gain `k` (rows: controls).
    pub fn new(k: [[R; N]; M]) -> Self {
        StateFeedback { k }
    }

    /// Loads a gain given row-major as f64 (as the host design code produces it);
    /// `None` when the slice does not hold M·N numbers.
    pub fn from_f64(k: &[f64]) -> Option<Self> {
        if k.len() != N * M {
            return None;
        }
        let mut g = [[R::ZERO; N]; M];
        for (i, row) in g.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = R::from_f64(k[i * N + j]);
            }
        }
        Some(StateFeedback { k: g })
    }

    /// The gain.
    pub fn gain(&self) -> &[[R; N]; M] {
        &self.k
    }
}

impl<R: Real, const N: usize, const M: usize> Controller<R> for StateFeedback<R, N, M> {
    fn n_measurements(&self) -> usize {
        N
    }
    fn n_references(&self) -> usize {
        0
    }
    fn n_controls(&self) -> usize {
        M
    }
    fn step(&mut self, x: &[R], _r: &[R], u: &mut [R]) {
        debug_assert!(x.len() == N && u.len() == M);
        for (ui, row) in u.iter_mut().zip(&self.k) {
            let mut acc = R::ZERO;
            for (kij, xj) in row.iter().zip(x) {
                acc += *kij * *xj;
            }
            *ui = -acc;
        }
    }
    fn reset(&mut self) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gain_loading_and_step() {
        let mut c = StateFeedback::<f64, 3, 2>::from_f64(&[1.0, 0.0, 2.0, 0.0, -1.0, 0.5]).unwrap();
        let mut u = [0.0; 2];
        c.step(&[1.0, 2.0, 3.0], &[], &mut u);
        assert_eq!(u, [-7.0, 0.5]);
        assert!(StateFeedback::<f64, 3, 2>::from_f64(&[1.0]).is_none());
        assert_eq!(
            (c.n_measurements(), c.n_controls(), c.n_references()),
            (3, 2, 0)
        );
    }
}

/// u = −K x with the gain in a flat row-major buffer of m·n numbers, for sizes known only
/// at run time (the host simulator; a device uses [`StateFeedback`]).
///
/// ```
/// use tiller_core::{Controller, StateFeedbackBuf};
/// let mut c = StateFeedbackBuf::new(2, 1, vec![1.0, 2.0]).unwrap();
/// let mut u = [0.0];
/// c.step(&[0.5, 0.25], &[], &mut u);
/// assert_eq!(u, [-1.0]);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct StateFeedbackBuf<R: Real, S: AsRef<[R]>> {
    n: usize,
    m: usize,
    k: S,
    _r: core::marker::PhantomData<R>,
}

impl<R: Real, S: AsRef<[R]>> StateFeedbackBuf<R, S> {
    /// n states, m controls, K row-major (m×n); `None` when `k` has the wrong length.
    pub fn new(n: usize, m: usize, k: S) -> Option<Self> {
        if k.as_ref().len() != n * m {
            return None;
        }
        Some(StateFeedbackBuf {
            n,
            m,
            k,
            _r: core::marker::PhantomData,
        })
    }

    /// (n, m).
    pub fn dims(&self) -> (usize, usize) {
        (self.n, self.m)
    }

    /// K, row-major m×n.
    pub fn gain(&self) -> &[R] {
        self.k.as_ref()
    }
}

impl<R: Real, S: AsRef<[R]>> Controller<R> for StateFeedbackBuf<R, S> {
    fn n_measurements(&self) -> usize {
        self.n
    }
    fn n_references(&self) -> usize {
        0
    }
    fn n_controls(&self) -> usize {
        self.m
    }
    fn step(&mut self, x: &[R], _r: &[R], u: &mut [R]) {
        debug_assert!(x.len() == self.n && u.len() == self.m);
        let k = self.k.as_ref();
        for (i, ui) in u.iter_mut().enumerate() {
            *ui = -crate::layout::dot(&k[i * self.n..(i + 1) * self.n], x);
        }
    }
    fn reset(&mut self) {}
}
