//! Dense linear-algebra helpers on top of faer, and what faer lacks
//! (matrix exponential and logarithm).

mod balance;
mod expm;
mod logm;
mod lyapunov;
mod schur;
pub(crate) mod small;

pub use balance::balanced_norm;
pub use expm::{expm, expm_zoh};
pub use logm::{logm, sqrtm};
pub use lyapunov::{dlyap, lyap, lyap_many, sylvester};
pub use schur::{Schur, reorder, schur, schur_c};

use crate::error::{ModelError, Result};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::{factor as lu_factor, solve as lu_solve};
use faer::linalg::solvers::Solve;
use faer::reborrow::ReborrowMut;
use faer::{Accum, Mat, MatMut, MatRef, Par, c64};

/// Below this size plain loops beat the general product kernel's dispatch overhead.
const SMALL_GEMM: usize = 12;

/// dst = a b (`Accum::Replace`) or dst += a b (`Accum::Add`), sequential; allocation-free.
pub(crate) fn gemm(mut dst: MatMut<f64>, acc: Accum, a: MatRef<f64>, b: MatRef<f64>) {
    if a.nrows().max(a.ncols()).max(b.ncols()) > SMALL_GEMM {
        faer::linalg::matmul::matmul(dst, acc, a, b, 1.0, Par::Seq);
        return;
    }
    for j in 0..b.ncols() {
        for i in 0..a.nrows() {
            let mut s = 0.0;
            for k in 0..a.ncols() {
                s += a[(i, k)] * b[(k, j)];
            }
            match acc {
                Accum::Replace => dst[(i, j)] = s,
                Accum::Add => dst[(i, j)] += s,
            }
        }
    }
}

/// An LU factorisation with partial pivoting computed in place in caller-owned storage,
/// for loops that factor many matrices of one size without allocating.
pub(crate) struct LuInPlace {
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    mem: MemBuffer,
}

impl LuInPlace {
    /// Storage for factoring n×n matrices and solving with up to `rhs` columns.
    pub(crate) fn new(n: usize, rhs: usize) -> Self {
        LuInPlace {
            perm: (0..n).collect(),
            perm_inv: (0..n).collect(),
            mem: MemBuffer::new(StackReq::any_of(&[
                lu_factor::lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default()),
                lu_solve::solve_in_place_scratch::<usize, f64>(n, rhs.max(1), Par::Seq),
            ])),
        }
    }

    /// Factors `a` in place and returns its smallest |pivot| relative to ‖a‖₁ (0 or NaN
    /// when a is singular or not finite): a cheap singularity test where a condition
    /// estimate is not needed.
    pub(crate) fn factor(&mut self, mut a: MatMut<f64>) -> f64 {
        let n = a.nrows();
        let anorm = norm1(a.as_ref());
        let stack = MemStack::new(&mut self.mem);
        lu_factor::lu_in_place(
            a.rb_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            stack,
            Default::default(),
        );
        let pmin = (0..n)
            .map(|i| a[(i, i)].abs())
            .fold(f64::INFINITY, f64::min);
        if n == 0 { 1.0 } else { pmin / anorm }
    }

    /// Overwrites `rhs` with lu⁻¹ rhs, `lu` being the matrix last passed to `factor`.
    pub(crate) fn solve(&mut self, lu: MatRef<f64>, rhs: MatMut<f64>) {
        let p = faer::perm::PermRef::new_checked(&self.perm, &self.perm_inv, self.perm.len());
        let stack = MemStack::new(&mut self.mem);
        lu_solve::solve_in_place(lu, lu, p, rhs, Par::Seq, stack);
    }
}

/// Builds a matrix from rows; every row must have the same length.
///
/// ```
/// let a = tiller::linalg::from_rows(&[vec![1.0, 2.0], vec![3.0, 4.0]]).unwrap();
/// assert_eq!(a[(1, 0)], 3.0);
/// ```
pub fn from_rows(rows: &[Vec<f64>]) -> Result<Mat<f64>> {
    let r = rows.len();
    let c = rows.first().map_or(0, Vec::len);
    for (i, row) in rows.iter().enumerate() {
        if row.len() != c {
            return Err(ModelError::BadParameter(format!(
                "row {i} has {} columns, row 0 has {c}",
                row.len()
            )));
        }
    }
    Ok(Mat::from_fn(r, c, |i, j| rows[i][j]))
}

/// The rows of a matrix as nested vectors (for printing and JSON).
pub fn to_rows(a: MatRef<'_, f64>) -> Vec<Vec<f64>> {
    (0..a.nrows())
        .map(|i| (0..a.ncols()).map(|j| a[(i, j)]).collect())
        .collect()
}

/// A diagonal matrix.
pub fn diag(d: &[f64]) -> Mat<f64> {
    Mat::from_fn(d.len(), d.len(), |i, j| if i == j { d[i] } else { 0.0 })
}

/// `[[a, b], [c, d]]` from four blocks with matching sizes.
pub fn block2(a: MatRef<f64>, b: MatRef<f64>, c: MatRef<f64>, d: MatRef<f64>) -> Mat<f64> {
    let (r1, c1) = (a.nrows(), a.ncols());
    debug_assert!(
        b.nrows() == r1 && c.ncols() == c1 && d.nrows() == c.nrows() && d.ncols() == b.ncols()
    );
    let mut m = Mat::zeros(r1 + c.nrows(), c1 + b.ncols());
    m.as_mut().submatrix_mut(0, 0, r1, c1).copy_from(a);
    m.as_mut().submatrix_mut(0, c1, r1, b.ncols()).copy_from(b);
    m.as_mut().submatrix_mut(r1, 0, c.nrows(), c1).copy_from(c);
    m.as_mut()
        .submatrix_mut(r1, c1, d.nrows(), d.ncols())
        .copy_from(d);
    m
}

/// Horizontal concatenation `[a, b]`.
pub fn hcat(a: MatRef<f64>, b: MatRef<f64>) -> Mat<f64> {
    debug_assert_eq!(a.nrows(), b.nrows());
    let mut m = Mat::zeros(a.nrows(), a.ncols() + b.ncols());
    m.as_mut()
        .submatrix_mut(0, 0, a.nrows(), a.ncols())
        .copy_from(a);
    m.as_mut()
        .submatrix_mut(0, a.ncols(), b.nrows(), b.ncols())
        .copy_from(b);
    m
}

/// Vertical concatenation `[a; b]`.
pub fn vcat(a: MatRef<f64>, b: MatRef<f64>) -> Mat<f64> {
    debug_assert_eq!(a.ncols(), b.ncols());
    let mut m = Mat::zeros(a.nrows() + b.nrows(), a.ncols());
    m.as_mut()
        .submatrix_mut(0, 0, a.nrows(), a.ncols())
        .copy_from(a);
    m.as_mut()
        .submatrix_mut(a.nrows(), 0, b.nrows(), b.ncols())
        .copy_from(b);
    m
}

/// Block-diagonal `diag(a, b)`.
pub fn blkdiag(a: MatRef<f64>, b: MatRef<f64>) -> Mat<f64> {
    let mut m = Mat::zeros(a.nrows() + b.nrows(), a.ncols() + b.ncols());
    m.as_mut()
        .submatrix_mut(0, 0, a.nrows(), a.ncols())
        .copy_from(a);
    m.as_mut()
        .submatrix_mut(a.nrows(), a.ncols(), b.nrows(), b.ncols())
        .copy_from(b);
    m
}

/// `s * a`.
pub fn scale(s: f64, a: MatRef<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| s * a[(i, j)])
}

/// Maximum column sum of absolute values (the matrix 1-norm).
pub fn norm1(a: MatRef<f64>) -> f64 {
    (0..a.ncols())
        .map(|j| (0..a.nrows()).map(|i| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Frobenius norm.
pub fn norm_fro(a: MatRef<f64>) -> f64 {
    a.norm_l2()
}

/// Largest absolute entry.
pub fn norm_max(a: MatRef<f64>) -> f64 {
    a.norm_max()
}

/// Largest singular value (the 2-norm), 0 for an empty matrix.
pub fn norm2(a: MatRef<f64>) -> f64 {
    if a.nrows() == 0 || a.ncols() == 0 {
        return 0.0;
    }
    a.singular_values()
        .ok()
        .and_then(|s| s.first().copied())
        .unwrap_or(f64::NAN)
}

/// True when every entry is finite.
pub fn all_finite(a: MatRef<f64>) -> bool {
    (0..a.ncols()).all(|j| (0..a.nrows()).all(|i| a[(i, j)].is_finite()))
}

/// An LU factorisation with partial pivoting and its estimated reciprocal condition
/// number in the 1-norm (Hager's estimator, as LAPACK's `dgecon`, from a few extra
/// triangular solves).
pub struct Lu {
    lu: faer::linalg::solvers::PartialPivLu<f64>,
    rcond: f64,
}

impl Lu {
    /// Factors `a`; errors naming `what` when `a` is singular to working precision
    /// (rcond below the unit roundoff).
    pub fn new(a: MatRef<f64>, what: &str) -> Result<Lu> {
        let n = a.nrows();
        let lu = a.partial_piv_lu();
        let anorm = norm1(a);
        let rcond = if n == 0 {
            1.0
        } else if anorm == 0.0 || !anorm.is_finite() {
            0.0
        } else {
            let inv_norm = hager_inverse_norm1(&lu, n);
            if inv_norm.is_finite() && inv_norm > 0.0 {
                1.0 / (anorm * inv_norm)
            } else {
                0.0
            }
        };
        if rcond < f64::EPSILON {
            return Err(ModelError::Singular(format!(
                "{what} is singular to working precision (rcond = {rcond:.3e})"
            )));
        }
        Ok(Lu { lu, rcond })
    }

    /// Estimated reciprocal condition number.
    pub fn rcond(&self) -> f64 {
        self.rcond
    }

    /// Solves `a x = b`.
    pub fn solve(&self, b: MatRef<f64>) -> Mat<f64> {
        self.lu.solve(b)
    }

    /// Solves `aᵀ x = b`.
    pub fn solve_transpose(&self, b: MatRef<f64>) -> Mat<f64> {
        self.lu.solve_transpose(b)
    }
}

/// Hager's (1984) estimate of ‖A⁻¹‖₁ from an LU factorisation of A.
fn hager_inverse_norm1(lu: &faer::linalg::solvers::PartialPivLu<f64>, n: usize) -> f64 {
    let mut x = Mat::<f64>::from_fn(n, 1, |_, _| 1.0 / n as f64);
    let mut est = 0.0;
    for _ in 0..5 {
        let y = lu.solve(&x);
        est = (0..n).map(|i| y[(i, 0)].abs()).sum::<f64>();
        if !est.is_finite() {
            return f64::INFINITY;
        }
        let xi = Mat::<f64>::from_fn(n, 1, |i, _| if y[(i, 0)] >= 0.0 { 1.0 } else { -1.0 });
        let z = lu.solve_transpose(&xi);
        let (mut jmax, mut zmax) = (0, 0.0);
        let mut ztx = 0.0;
        for i in 0..n {
            ztx += z[(i, 0)] * x[(i, 0)];
            if z[(i, 0)].abs() > zmax {
                zmax = z[(i, 0)].abs();
                jmax = i;
            }
        }
        if zmax <= ztx {
            break;
        }
        x = Mat::<f64>::zeros(n, 1);
        x[(jmax, 0)] = 1.0;
    }
    est
}

/// Reciprocal condition number in the 1-norm (estimated); `0` for a singular matrix.
pub fn rcond(a: MatRef<f64>) -> f64 {
    Lu::new(a, "").map_or(0.0, |lu| lu.rcond())
}

/// Solves `a x = b`; errors with `what` when `a` is singular to working precision.
pub fn solve(a: MatRef<f64>, b: MatRef<f64>, what: &str) -> Result<Mat<f64>> {
    let x = Lu::new(a, what)?.solve(b);
    if !all_finite(x.as_ref()) {
        return Err(ModelError::Singular(format!("{what} is singular")));
    }
    Ok(x)
}

/// Solves `x a = b` (right division `b / a`).
pub fn solve_right(b: MatRef<f64>, a: MatRef<f64>, what: &str) -> Result<Mat<f64>> {
    Ok(solve(a.transpose(), b.transpose(), what)?
        .transpose()
        .to_owned())
}

/// Inverse; errors with `what` when `a` is singular.
pub fn inv(a: MatRef<f64>, what: &str) -> Result<Mat<f64>> {
    solve(a, Mat::<f64>::identity(a.nrows(), a.nrows()).as_ref(), what)
}

/// Eigenvalues of a square matrix (unordered).
///
/// First the permutation step of LAPACK's balancing (`xGEBAL`, job 'P', which MATLAB's
/// `eig` applies by default): a state whose row, or column, has no nonzero off the
/// diagonal within the states left gives its diagonal entry as an eigenvalue exactly, and
/// is set aside (a symmetric permutation to block-triangular form). The QR iteration then
/// sees only the rest. A chain of delay states is such a sequence: its poles at 0 come out
/// as exact zeros instead of a cluster of radius ε^(1/d) around 0, the fate of a
/// perturbed d × d Jordan block.
///
/// ```
/// use tiller::linalg::{eigenvalues, from_rows};
/// // A lag fed by a 3-sample shift chain: eigenvalues 0.5 and 0 (three times), exactly.
/// let a = from_rows(&[
///     vec![0.5, 0.0, 0.0, 0.3],
///     vec![0.0, 0.0, 0.0, 0.0],
///     vec![0.0, 1.0, 0.0, 0.0],
///     vec![0.0, 0.0, 1.0, 0.0],
/// ])?;
/// let mut ev: Vec<f64> = eigenvalues(a.as_ref())?.iter().map(|z| z.re).collect();
/// ev.sort_by(f64::total_cmp);
/// assert_eq!(ev, vec![0.0, 0.0, 0.0, 0.5]);
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn eigenvalues(a: MatRef<f64>) -> Result<Vec<c64>> {
    if a.nrows() == 0 {
        return Ok(vec![]);
    }
    let (isolated, rest) = isolate(a);
    let mut ev: Vec<c64> = isolated.iter().map(|&i| c64::new(a[(i, i)], 0.0)).collect();
    if !rest.is_empty() {
        let sub = if rest.len() == a.nrows() {
            a.to_owned()
        } else {
            Mat::from_fn(rest.len(), rest.len(), |i, j| a[(rest[i], rest[j])])
        };
        ev.extend(
            sub.eigenvalues().map_err(|e| {
                ModelError::Numerical(format!("eigenvalue iteration failed: {e:?}"))
            })?,
        );
    }
    Ok(ev)
}

/// The permutation step of [`eigenvalues`]: the indices set aside (each isolated within
/// the indices left when it was found) and the rest, in their original order.
fn isolate(a: MatRef<f64>) -> (Vec<usize>, Vec<usize>) {
    let mut rest: Vec<usize> = (0..a.nrows()).collect();
    let mut isolated = Vec::new();
    loop {
        let found = rest.iter().position(|&i| {
            rest.iter().all(|&j| j == i || a[(i, j)] == 0.0)
                || rest.iter().all(|&j| j == i || a[(j, i)] == 0.0)
        });
        match found {
            Some(pos) => isolated.push(rest.remove(pos)),
            None => return (isolated, rest),
        }
    }
}

/// Singular values, descending.
pub fn singular_values(a: MatRef<f64>) -> Result<Vec<f64>> {
    if a.nrows() == 0 || a.ncols() == 0 {
        return Ok(vec![]);
    }
    a.singular_values()
        .map_err(|e| ModelError::Numerical(format!("SVD failed: {e:?}")))
}

/// The default rank tolerance of MATLAB's `rank`: `max(rows, cols) * eps * sigma_max`.
pub fn default_rank_tol(rows: usize, cols: usize, sigma_max: f64) -> f64 {
    rows.max(cols) as f64 * f64::EPSILON * sigma_max
}

/// Numerical rank: the number of singular values above `tol`
/// (`None`: [`default_rank_tol`]).
pub fn rank(a: MatRef<f64>, tol: Option<f64>) -> Result<usize> {
    let s = singular_values(a)?;
    let smax = s.first().copied().unwrap_or(0.0);
    let tol = tol.unwrap_or_else(|| default_rank_tol(a.nrows(), a.ncols(), smax));
    Ok(s.iter().filter(|&&x| x > tol).count())
}

/// Rank of a complex matrix, with the same default tolerance as [`rank`].
pub fn rank_c(a: MatRef<c64>, tol: Option<f64>) -> Result<usize> {
    if a.nrows() == 0 || a.ncols() == 0 {
        return Ok(0);
    }
    let s = a
        .singular_values()
        .map_err(|e| ModelError::Numerical(format!("SVD failed: {e:?}")))?;
    let smax = s.first().copied().unwrap_or(0.0);
    let tol = tol.unwrap_or_else(|| default_rank_tol(a.nrows(), a.ncols(), smax));
    Ok(s.iter().filter(|&&x| x > tol).count())
}

/// An orthonormal basis (as columns) of the range of `a`, from its SVD, keeping the
/// singular values above `tol`.
pub fn range_basis(a: MatRef<f64>, tol: f64) -> Result<Mat<f64>> {
    if a.nrows() == 0 || a.ncols() == 0 {
        return Ok(Mat::zeros(a.nrows(), 0));
    }
    let svd = a
        .svd()
        .map_err(|e| ModelError::Numerical(format!("SVD failed: {e:?}")))?;
    let s = svd.S().column_vector();
    let r = (0..s.nrows()).filter(|&i| s[i] > tol).count();
    Ok(svd.U().submatrix(0, 0, a.nrows(), r).to_owned())
}

/// A full orthogonal basis whose first `r` columns span the range of `a` (with `tol`),
/// returned with `r`.
pub fn range_complement(a: MatRef<f64>, tol: f64) -> Result<(Mat<f64>, usize)> {
    let n = a.nrows();
    if n == 0 || a.ncols() == 0 {
        return Ok((Mat::identity(n, n), 0));
    }
    let svd = a
        .svd()
        .map_err(|e| ModelError::Numerical(format!("SVD failed: {e:?}")))?;
    let s = svd.S().column_vector();
    let r = (0..s.nrows()).filter(|&i| s[i] > tol).count();
    Ok((svd.U().to_owned(), r))
}

/// Converts a real matrix to complex.
pub fn to_complex(a: MatRef<f64>) -> Mat<c64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| c64::new(a[(i, j)], 0.0))
}

/// Sorts complex numbers by real part, then imaginary part (a stable, readable order).
pub fn sort_complex(v: &mut [c64]) {
    v.sort_by(|a, b| {
        a.re.partial_cmp(&b.re)
            .unwrap_or(core::cmp::Ordering::Equal)
            .then(
                a.im.partial_cmp(&b.im)
                    .unwrap_or(core::cmp::Ordering::Equal),
            )
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isolating_states_keeps_every_eigenvalue() {
        // A random 8 × 8 matrix with row 2 and column 5 emptied off the diagonal (so both
        // are isolated, and then possibly more): the same spectrum as the QR iteration on
        // the whole matrix gives, and a dense matrix isolates nothing.
        let mut seed = 17u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let dense = Mat::<f64>::from_fn(8, 8, |_, _| rnd());
        assert_eq!(isolate(dense.as_ref()).0, Vec::<usize>::new());
        let a = Mat::<f64>::from_fn(8, 8, |i, j| {
            if (i == 2 || j == 5) && i != j {
                0.0
            } else {
                dense[(i, j)]
            }
        });
        let (iso, rest) = isolate(a.as_ref());
        assert!(iso.contains(&2) && iso.contains(&5) && iso.len() + rest.len() == 8);
        let mut got = eigenvalues(a.as_ref()).unwrap();
        let mut want = a.eigenvalues().unwrap();
        sort_complex(&mut got);
        sort_complex(&mut want);
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).norm() < 1e-12, "{g} against {w}");
        }
        assert_eq!(got.len(), 8);
    }
}
