//! Dense linear-algebra helpers on top of faer, and what faer lacks
//! (matrix exponential and logarithm).

mod expm;
mod logm;

pub use expm::expm;
pub use logm::{logm, sqrtm};

use crate::error::{ModelError, Result};
use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{c64, Mat, MatRef};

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
    debug_assert!(b.nrows() == r1 && c.ncols() == c1 && d.nrows() == c.nrows() && d.ncols() == b.ncols());
    let mut m = Mat::zeros(r1 + c.nrows(), c1 + b.ncols());
    m.as_mut().submatrix_mut(0, 0, r1, c1).copy_from(a);
    m.as_mut().submatrix_mut(0, c1, r1, b.ncols()).copy_from(b);
    m.as_mut().submatrix_mut(r1, 0, c.nrows(), c1).copy_from(c);
    m.as_mut().submatrix_mut(r1, c1, d.nrows(), d.ncols()).copy_from(d);
    m
}

/// Horizontal concatenation `[a, b]`.
pub fn hcat(a: MatRef<f64>, b: MatRef<f64>) -> Mat<f64> {
    debug_assert_eq!(a.nrows(), b.nrows());
    let mut m = Mat::zeros(a.nrows(), a.ncols() + b.ncols());
    m.as_mut().submatrix_mut(0, 0, a.nrows(), a.ncols()).copy_from(a);
    m.as_mut().submatrix_mut(0, a.ncols(), b.nrows(), b.ncols()).copy_from(b);
    m
}

/// Vertical concatenation `[a; b]`.
pub fn vcat(a: MatRef<f64>, b: MatRef<f64>) -> Mat<f64> {
    debug_assert_eq!(a.ncols(), b.ncols());
    let mut m = Mat::zeros(a.nrows() + b.nrows(), a.ncols());
    m.as_mut().submatrix_mut(0, 0, a.nrows(), a.ncols()).copy_from(a);
    m.as_mut().submatrix_mut(a.nrows(), 0, b.nrows(), b.ncols()).copy_from(b);
    m
}

/// Block-diagonal `diag(a, b)`.
pub fn blkdiag(a: MatRef<f64>, b: MatRef<f64>) -> Mat<f64> {
    let mut m = Mat::zeros(a.nrows() + b.nrows(), a.ncols() + b.ncols());
    m.as_mut().submatrix_mut(0, 0, a.nrows(), a.ncols()).copy_from(a);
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
    a.singular_values().ok().and_then(|s| s.first().copied()).unwrap_or(f64::NAN)
}

/// True when every entry is finite.
pub fn all_finite(a: MatRef<f64>) -> bool {
    (0..a.ncols()).all(|j| (0..a.nrows()).all(|i| a[(i, j)].is_finite()))
}

/// Reciprocal condition number in the 1-norm, estimated from an explicit inverse.
/// Adequate for the small matrices of control design; `0` for a singular matrix.
pub fn rcond(a: MatRef<f64>) -> f64 {
    let n = a.nrows();
    if n == 0 {
        return 1.0;
    }
    let inv = a.partial_piv_lu().inverse();
    let ni = norm1(inv.as_ref());
    let na = norm1(a);
    if !ni.is_finite() || ni == 0.0 || na == 0.0 {
        0.0
    } else {
        1.0 / (na * ni)
    }
}

/// Solves `a x = b`; errors with `what` when `a` is singular to working precision.
pub fn solve(a: MatRef<f64>, b: MatRef<f64>, what: &str) -> Result<Mat<f64>> {
    let rc = rcond(a);
    if rc < f64::EPSILON {
        return Err(ModelError::Singular(format!(
            "{what} is singular to working precision (rcond = {rc:.3e})"
        )));
    }
    let x = a.partial_piv_lu().solve(b);
    if !all_finite(x.as_ref()) {
        return Err(ModelError::Singular(format!("{what} is singular")));
    }
    Ok(x)
}

/// Solves `x a = b` (right division `b / a`).
pub fn solve_right(b: MatRef<f64>, a: MatRef<f64>, what: &str) -> Result<Mat<f64>> {
    Ok(solve(a.transpose(), b.transpose(), what)?.transpose().to_owned())
}

/// Inverse; errors with `what` when `a` is singular.
pub fn inv(a: MatRef<f64>, what: &str) -> Result<Mat<f64>> {
    solve(a, Mat::<f64>::identity(a.nrows(), a.nrows()).as_ref(), what)
}

/// Eigenvalues of a square matrix.
pub fn eigenvalues(a: MatRef<f64>) -> Result<Vec<c64>> {
    if a.nrows() == 0 {
        return Ok(vec![]);
    }
    a.eigenvalues()
        .map_err(|e| ModelError::Numerical(format!("eigenvalue iteration failed: {e:?}")))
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
            .then(a.im.partial_cmp(&b.im).unwrap_or(core::cmp::Ordering::Equal))
    });
}
