//! Conversions between state space and transfer functions, and minimal realisation.

use super::statespace::default_names;
use super::{Poly, StateSpace, Tf, TfMatrix};
use crate::error::{ModelError, Result};
use crate::linalg::{self, norm_fro};
use faer::{Mat, MatRef};

/// Default relative tolerance of [`minreal`], MATLAB's `sqrt(eps)`.
pub const MINREAL_TOL: f64 = 1.4901161193847656e-8;

/// Orthonormal basis of the controllable subspace of (A, B) by the staircase (block
/// Krylov) iteration: each new block A·W is orthogonalised against the basis so far and
/// its rank decided by an SVD with threshold `tol`.
fn controllable_basis(a: MatRef<f64>, b: MatRef<f64>, rtol: f64) -> Result<Mat<f64>> {
    let n = a.nrows();
    let scale = norm_fro(a).max(norm_fro(b)).max(f64::MIN_POSITIVE);
    let tol = rtol * scale;
    let mut v = Mat::<f64>::zeros(n, 0);
    let mut w = linalg::range_basis(b, tol)?;
    while w.ncols() > 0 && v.ncols() < n {
        v = linalg::hcat(v.as_ref(), w.as_ref());
        let mut next = a * &w;
        // Two passes of classical Gram–Schmidt against the basis: "twice is enough".
        for _ in 0..2 {
            let proj = &v * (v.transpose() * &next);
            next -= &proj;
        }
        w = linalg::range_basis(next.as_ref(), tol)?;
        let room = n - v.ncols();
        if w.ncols() > room {
            w = w.submatrix(0, 0, n, room).to_owned();
        }
    }
    Ok(v)
}

/// Restricts (A, B, C) to the subspace spanned by the orthonormal columns of `v`.
fn project(
    a: MatRef<f64>,
    b: MatRef<f64>,
    c: MatRef<f64>,
    v: MatRef<f64>,
) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    (v.transpose() * a * v, v.transpose() * b, c * v)
}

/// A minimal realisation: uncontrollable and then unobservable modes are removed by
/// orthogonal staircase reductions. `rtol` (default [`MINREAL_TOL`]) is relative to the
/// Frobenius norms of the matrices involved. State names are kept only when no state is
/// removed.
///
/// ```
/// use tiller::lti::{minreal, Domain, StateSpace};
/// use tiller::linalg::{diag, from_rows};
/// // The second state is neither driven nor seen.
/// let s = StateSpace::new(diag(&[-1.0, -2.0]), from_rows(&[vec![1.0], vec![0.0]]).unwrap(),
///     from_rows(&[vec![1.0, 0.0]]).unwrap(), from_rows(&[vec![0.0]]).unwrap(), Domain::Continuous).unwrap();
/// assert_eq!(minreal(&s, None).unwrap().n(), 1);
/// ```
pub fn minreal(sys: &StateSpace, rtol: Option<f64>) -> Result<StateSpace> {
    let rtol = rtol.unwrap_or(MINREAL_TOL);
    let n = sys.n();
    let vc = controllable_basis(sys.a(), sys.b(), rtol)?;
    let (a1, b1, c1) = project(sys.a(), sys.b(), sys.c(), vc.as_ref());
    // Observability is controllability of the dual (Aᵀ, Cᵀ).
    let vo = controllable_basis(a1.transpose(), c1.transpose(), rtol)?;
    let (a2, b2, c2) = project(a1.as_ref(), b1.as_ref(), c1.as_ref(), vo.as_ref());
    let mut out = StateSpace::new(a2, b2, c2, sys.d().to_owned(), sys.domain())?;
    let states = if out.n() == n {
        sys.state_names().to_vec()
    } else {
        default_names("x", out.n())
    };
    out.set_names_unchecked(
        states,
        sys.input_names().to_vec(),
        sys.output_names().to_vec(),
    );
    // Removing states that are not driven or not seen leaves the channels' delays.
    Ok(out.keep_delays_of(sys))
}

/// Coefficients below this fraction of the largest are roundoff of an exact zero.
const COEFF_RTOL: f64 = 1e-12;

/// The transfer function of one SISO channel (A, b, c, d), already minimal:
/// num = det(xI − A + b c) − det(xI − A) + d det(xI − A).
fn channel_tf(sys: &StateSpace, i: usize, j: usize, rtol: f64) -> Result<Tf> {
    let b = sys.b().submatrix(0, j, sys.n(), 1).to_owned();
    let c = sys.c().submatrix(i, 0, 1, sys.n()).to_owned();
    let d = sys.d()[(i, j)];
    let ch = StateSpace::new(
        sys.a().to_owned(),
        b,
        c,
        Mat::from_fn(1, 1, |_, _| d),
        sys.domain(),
    )?;
    let ch = minreal(&ch, Some(rtol))?;
    if ch.n() == 0 {
        return Tf::new(&[d], &[1.0], sys.domain());
    }
    let den = Poly::from_roots(&linalg::eigenvalues(ch.a())?);
    let abc = ch.a() - ch.b() * ch.c();
    let p_abc = Poly::from_roots(&linalg::eigenvalues(abc.as_ref())?);
    let num = p_abc.sub(&den).add(&den.scale(d));
    let scale = p_abc
        .coeffs()
        .iter()
        .chain(den.coeffs())
        .fold(0.0f64, |m, c| m.max(c.abs()))
        * d.abs().max(1.0);
    let num = Poly::from_vec(
        num.coeffs()
            .iter()
            .map(|&x| {
                if x.abs() <= COEFF_RTOL * scale {
                    0.0
                } else {
                    x
                }
            })
            .collect(),
    );
    Tf::from_polys(num, den.cleaned(COEFF_RTOL), sys.domain())
}

/// The transfer matrix of a state-space model, exact per channel: each SISO channel is
/// reduced to a minimal realisation first, so cancelling poles and zeros do not appear
/// (MATLAB's `tf(minreal(ss))` per entry). Denominators are monic; numerator and
/// denominator coefficients below 1e-12 of the largest are set to zero (roundoff of
/// exact zeros).
pub fn ss2tf(sys: &StateSpace) -> Result<TfMatrix> {
    if sys.m() == 0 || sys.p() == 0 {
        return Err(ModelError::NoChannels);
    }
    let mut rows = Vec::with_capacity(sys.p());
    for i in 0..sys.p() {
        let mut row = Vec::with_capacity(sys.m());
        for j in 0..sys.m() {
            row.push(channel_tf(sys, i, j, MINREAL_TOL)?);
        }
        rows.push(row);
    }
    TfMatrix::new(rows)
}

/// Controllable canonical form of a proper SISO transfer function (MATLAB's `tf2ss`
/// convention): A has −a₁…−aₙ in its first row and ones on the subdiagonal, B = e₁,
/// C the numerator remainder after D = b₀/a₀ is taken out.
pub fn tf2ss(tf: &Tf) -> Result<StateSpace> {
    if !tf.is_proper() {
        return Err(ModelError::Improper {
            entry: None,
            num: tf.num().degree(),
            den: tf.den().degree(),
        });
    }
    let tf = tf.normalized();
    let den = tf.den().coeffs();
    let n = den.len() - 1;
    let mut num = vec![0.0; n + 1];
    let nc = tf.num().coeffs();
    num[n + 1 - nc.len()..].copy_from_slice(nc);
    let d = num[0];
    let a = Mat::from_fn(n, n, |i, j| {
        if i == 0 {
            -den[j + 1]
        } else if i == j + 1 {
            1.0
        } else {
            0.0
        }
    });
    let b = Mat::from_fn(n, 1, |i, _| if i == 0 { 1.0 } else { 0.0 });
    let c = Mat::from_fn(1, n, |_, j| num[j + 1] - d * den[j + 1]);
    StateSpace::new(a, b, c, Mat::from_fn(1, 1, |_, _| d), tf.domain())
}

/// A minimal state-space realisation of a transfer matrix: each input column is realised
/// in controllable canonical form over the product of its distinct denominators, the
/// columns are stacked block-diagonally and [`minreal`] removes what is left over.
pub fn tfm2ss(g: &TfMatrix) -> Result<StateSpace> {
    let (p, m) = (g.p(), g.m());
    if p == 1 && m == 1 {
        return tf2ss(g.get(0, 0));
    }
    let domain = g.domain();
    let mut sys: Option<StateSpace> = None;
    for j in 0..m {
        // Common denominator: the product of the distinct (monic) denominators of column j.
        let col: Vec<Tf> = (0..p).map(|i| g.get(i, j).normalized()).collect();
        for (i, tf) in col.iter().enumerate() {
            if !tf.is_proper() {
                return Err(ModelError::Improper {
                    entry: Some((i, j)),
                    num: tf.num().degree(),
                    den: tf.den().degree(),
                });
            }
        }
        let mut distinct: Vec<Poly> = Vec::new();
        for tf in &col {
            if !distinct.iter().any(|q| same_poly(q, tf.den())) {
                distinct.push(tf.den().clone());
            }
        }
        let common = distinct
            .iter()
            .fold(Poly::constant(1.0), |acc, q| acc.mul(q));
        let nums: Vec<Poly> = col
            .iter()
            .map(|tf| {
                let rest = distinct
                    .iter()
                    .filter(|q| !same_poly(q, tf.den()))
                    .fold(Poly::constant(1.0), |acc, q| acc.mul(q));
                tf.num().mul(&rest)
            })
            .collect();
        let n = common.degree();
        let den = common.coeffs();
        let a = Mat::from_fn(n, n, |r, c| {
            if r == 0 {
                -den[c + 1]
            } else if r == c + 1 {
                1.0
            } else {
                0.0
            }
        });
        let b = Mat::from_fn(n, 1, |r, _| if r == 0 { 1.0 } else { 0.0 });
        let mut c = Mat::<f64>::zeros(p, n);
        let mut d = Mat::<f64>::zeros(p, 1);
        for (i, num) in nums.iter().enumerate() {
            let mut full = vec![0.0; n + 1];
            let nc = num.coeffs();
            full[n + 1 - nc.len()..].copy_from_slice(nc);
            d[(i, 0)] = full[0];
            for k in 0..n {
                c[(i, k)] = full[k + 1] - full[0] * den[k + 1];
            }
        }
        let colsys = StateSpace::new(a, b, c, d, domain)?;
        sys = Some(match sys {
            None => colsys,
            Some(prev) => {
                // [prev, colsys] side by side: shared outputs, separate inputs.
                let a = linalg::blkdiag(prev.a(), colsys.a());
                let b = linalg::blkdiag(prev.b(), colsys.b());
                let c = linalg::hcat(prev.c(), colsys.c());
                let d = linalg::hcat(prev.d(), colsys.d());
                StateSpace::new(a, b, c, d, domain)?
            }
        });
    }
    let sys = sys.ok_or(ModelError::EmptyTfMatrix)?;
    minreal(&sys, None)
}

fn same_poly(a: &Poly, b: &Poly) -> bool {
    a.degree() == b.degree()
        && a.coeffs()
            .iter()
            .zip(b.coeffs())
            .all(|(x, y)| (x - y).abs() <= 1e-12 * (1.0 + x.abs().max(y.abs())))
}
