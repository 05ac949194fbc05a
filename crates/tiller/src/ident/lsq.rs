//! Least squares by QR, streamed: the triangular factor of the augmented matrix [Φ | Y]
//! is accumulated block by block (each block's R from a Householder QR, then the blocks'
//! R stacked and factored again: "TSQR"), so a million-row regression needs one block of
//! memory, runs its blocks in parallel and never forms the normal equations ΦᵀΦ, whose
//! condition is the square of Φ's.
//!
//! With R = [[R11, R12], [0, R22]] (R11 p×p), the solution is Θ = R11⁻¹ R12 and the
//! residual sum of squares of right-hand side j is the squared norm of column j of R22.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::qr::no_pivoting::factor;
use faer::{Mat, MatMut, MatRef, Par};
use rayon::prelude::*;

/// Rows per block: big enough for faer's QR to run at full speed, small enough to stay in
/// the L2 cache for narrow regressions.
pub(crate) const BLOCK_ROWS: usize = 16_384;

/// The R factor (`cols × cols`, upper triangular) of a tall matrix, zero-padded when the
/// matrix has fewer rows than columns.
pub(crate) fn r_factor(m: MatRef<'_, f64>) -> Mat<f64> {
    let q = m.ncols();
    let mut out = Mat::zeros(q, q);
    if m.nrows() == 0 {
        return out;
    }
    let qr = m.qr();
    let r = qr.thin_R();
    for j in 0..q {
        for i in 0..r.nrows().min(j + 1) {
            out[(i, j)] = r[(i, j)];
        }
    }
    out
}

/// The R factor of the matrix whose rows `rows` a block builder fills: `fill(k0, k1, dst)`
/// writes rows `k0..k1` into the `(k1 − k0) × cols` block. Blocks run in parallel; their
/// factors are combined in block order, so the result does not depend on the threads.
pub(crate) fn streamed_r<F>(rows: std::ops::Range<usize>, cols: usize, fill: F) -> Mat<f64>
where
    F: Fn(usize, usize, MatMut<'_, f64>) + Sync,
{
    let starts: Vec<usize> = rows.clone().step_by(BLOCK_ROWS).collect();
    // One block buffer and QR workspace per worker, reused: a fresh 16 384-row block per
    // step cost more in page faults than its factorisation.
    let parts: Vec<Mat<f64>> = starts
        .par_iter()
        .map_init(
            || BlockQr::new(BLOCK_ROWS.min(rows.len()), cols),
            |w, &k0| {
                let k1 = (k0 + BLOCK_ROWS).min(rows.end);
                fill(k0, k1, w.a.as_mut().subrows_mut(0, k1 - k0));
                w.r_factor(k1 - k0)
            },
        )
        .collect();
    stack_r(&parts, cols)
}

/// Householder reflections applied one at a time (faer's block size 1). A regression is
/// narrow (p + ny columns, about ten): the blocked form's trailing updates are then tiny
/// matrix products whose packing costs more than they save; unblocked, the ARX(4, 4, 1)
/// bench's 62 blocks of 16 384 × 9 factor in 12 ms instead of 25 ms.
const HOUSEHOLDER_BLOCK: usize = 1;

/// A block buffer with the workspace of faer's in-place Householder QR.
struct BlockQr {
    a: Mat<f64>,
    h: Mat<f64>,
    mem: MemBuffer,
}

impl BlockQr {
    fn new(rows: usize, cols: usize) -> BlockQr {
        let bs = HOUSEHOLDER_BLOCK;
        let req = factor::qr_in_place_scratch::<f64>(rows, cols, bs, Par::Seq, Default::default());
        BlockQr {
            a: Mat::zeros(rows, cols),
            h: Mat::zeros(bs, rows.min(cols)),
            mem: MemBuffer::new(req),
        }
    }

    /// The R factor of the first `rows` rows of the buffer (which it overwrites).
    fn r_factor(&mut self, rows: usize) -> Mat<f64> {
        let q = self.a.ncols();
        let mut out = Mat::zeros(q, q);
        if rows == 0 {
            return out;
        }
        let k = rows.min(q);
        let bs = HOUSEHOLDER_BLOCK.min(self.h.nrows());
        let a = self.a.as_mut().subrows_mut(0, rows);
        let h = self.h.as_mut().submatrix_mut(0, 0, bs.max(1), k);
        factor::qr_in_place(
            a,
            h,
            Par::Seq,
            MemStack::new(&mut self.mem),
            Default::default(),
        );
        for j in 0..q {
            for i in 0..k.min(j + 1) {
                out[(i, j)] = self.a[(i, j)];
            }
        }
        out
    }
}

pub(crate) fn stack_r(parts: &[Mat<f64>], cols: usize) -> Mat<f64> {
    match parts.len() {
        0 => Mat::zeros(cols, cols),
        1 => parts[0].clone(),
        _ => {
            let mut s = Mat::zeros(parts.len() * cols, cols);
            for (b, p) in parts.iter().enumerate() {
                s.as_mut().subrows_mut(b * cols, cols).copy_from(p.as_ref());
            }
            r_factor(s.as_ref())
        }
    }
}

/// Numerical rank of an upper-triangular factor from its singular values (relative
/// tolerance max(rows, p)·ε·σ₁, LAPACK's default for rank decisions).
pub(crate) fn rank(r: MatRef<'_, f64>, rows: usize) -> usize {
    let p = r.ncols();
    if p == 0 {
        return 0;
    }
    let sv = match r.singular_values() {
        Ok(s) => s,
        Err(_) => return 0,
    };
    let top = sv.iter().cloned().fold(0.0, f64::max);
    if top == 0.0 {
        return 0;
    }
    let tol = rows.max(p) as f64 * f64::EPSILON * top;
    sv.iter().filter(|&&s| s > tol).count()
}

/// Solves R11 Θ = R12 by back substitution (R11 `p×p` upper triangular, full rank).
pub(crate) fn back_substitute(r11: MatRef<'_, f64>, r12: MatRef<'_, f64>) -> Mat<f64> {
    let p = r11.nrows();
    let mut x = r12.to_owned();
    for j in 0..x.ncols() {
        for i in (0..p).rev() {
            let mut s = x[(i, j)];
            for k in i + 1..p {
                s -= r11[(i, k)] * x[(k, j)];
            }
            x[(i, j)] = s / r11[(i, i)];
        }
    }
    x
}

/// (R11ᵀ R11)⁻¹ = R11⁻¹ R11⁻ᵀ: the unscaled covariance of the estimate.
pub(crate) fn inverse_gram(r11: MatRef<'_, f64>) -> Mat<f64> {
    let p = r11.nrows();
    let rinv = back_substitute(r11, Mat::<f64>::identity(p, p).as_ref());
    let mut out = Mat::zeros(p, p);
    for i in 0..p {
        for j in 0..=i {
            let mut s = 0.0;
            for k in i.max(j)..p {
                s += rinv[(i, k)] * rinv[(j, k)];
            }
            out[(i, j)] = s;
            out[(j, i)] = s;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streamed_r_equals_one_qr_up_to_row_signs() {
        let n = 3 * BLOCK_ROWS + 17;
        let f = |k: usize, j: usize| ((k * 7 + j * 13) % 29) as f64 - 14.0 + (k as f64).sin();
        let mut full = Mat::zeros(n, 3);
        for k in 0..n {
            for j in 0..3 {
                full[(k, j)] = f(k, j);
            }
        }
        let a = r_factor(full.as_ref());
        let b = streamed_r(0..n, 3, |k0, k1, mut blk| {
            for k in k0..k1 {
                for j in 0..3 {
                    blk[(k - k0, j)] = f(k, j);
                }
            }
        });
        for i in 0..3 {
            let s = a[(i, i)].signum() * b[(i, i)].signum();
            for j in i..3 {
                assert!((a[(i, j)] - s * b[(i, j)]).abs() < 1e-9 * a[(0, 0)].abs());
            }
        }
    }
}
