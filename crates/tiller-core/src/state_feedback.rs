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
