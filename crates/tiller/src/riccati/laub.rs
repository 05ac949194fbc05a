//! Laub's Schur method (A. J. Laub, "A Schur method for solving algebraic Riccati
//! equations", IEEE TAC 24(6), 1979), in the form of the USV case study:
//!
//! DARE: Z = [[A + G A⁻ᵀ Q, −G A⁻ᵀ], [−A⁻ᵀ Q, A⁻ᵀ]], G = B R⁻¹ Bᵀ; CARE: the Hamiltonian
//! H = [[A, −G], [−Q, −Aᵀ]]. An ordered Schur form puts the n stable eigenvalues first
//! (|λ| < 1, Re λ < 0); its first n Schur vectors [U₁₁; U₂₁] span the stable invariant
//! subspace and X = U₂₁ U₁₁⁻¹. tiller uses the complex Schur form with Givens swaps and
//! takes X = Re(U₂₁ U₁₁⁻¹) (the imaginary part is roundoff: the subspace is real).

use super::Result;
use crate::c64;
use crate::error::RiccatiError;
use crate::linalg::{self, Lu, reorder, schur};
use crate::lti::fmt_complex;
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};

/// Margin: eigenvalues within this distance of the boundary, relative to the largest
/// eigenvalue modulus (the scale of their roundoff), count as on it. Tight on purpose:
/// ill-conditioned boundary eigenvalues that escape it are caught by the stable count and
/// by the verification of X.
const BOUNDARY_TOL: f64 = 1e3 * f64::EPSILON;

/// The symplectic matrix Z of Laub's DARE method; an error when A is singular.
pub(super) fn symplectic(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>) -> Result<Mat<f64>> {
    let n = a.nrows();
    let lu = Lu::new(a.transpose(), "A").map_err(|e| {
        RiccatiError::Unsupported(format!(
            "{e}: Laub's Schur method needs A invertible; use the robust method (--method robust), which does not"
        ))
    })?;
    let ait = lu.solve(Mat::<f64>::identity(n, n).as_ref()); // A⁻ᵀ
    let aitq = &ait * q;
    let z11 = a + g * &aitq;
    let z12 = -(g * &ait);
    let z21 = -&aitq;
    Ok(linalg::block2(
        z11.as_ref(),
        z12.as_ref(),
        z21.as_ref(),
        ait.as_ref(),
    ))
}

/// Ordered Schur form of `z` with `stable` eigenvalues first; X = Re(U₂₁U₁₁⁻¹). Also
/// returns the Schur form for reports.
fn stable_subspace_x(
    z: MatRef<f64>,
    n: usize,
    stable: impl Fn(c64) -> bool,
    dist: impl Fn(c64) -> f64,
    what: &'static str,
    boundary: &'static str,
) -> Result<(Mat<f64>, linalg::Schur, linalg::Schur)> {
    let mut sch = schur(z).map_err(RiccatiError::Model)?;
    let unordered = sch.clone();
    let original = unordered.eigenvalues();
    let scale = original.iter().fold(1.0f64, |m, v| m.max(v.norm()));
    if let Some(z0) = original
        .iter()
        .copied()
        .find(|&v| dist(v) <= BOUNDARY_TOL * scale)
    {
        return Err(RiccatiError::Boundary {
            what,
            boundary,
            eigenvalue: format!("eigenvalue {}", fmt_complex(z0)),
        });
    }
    let k = reorder(&mut sch, stable);
    if k != n {
        return Err(RiccatiError::Boundary {
            what,
            boundary,
            eigenvalue: format!("it has {k} stable eigenvalues instead of {n}"),
        });
    }
    let u11 = sch.u.submatrix(0, 0, n, n).to_owned();
    let u21 = sch.u.submatrix(n, 0, n, n).to_owned();
    // X = U₂₁ U₁₁⁻¹ ⇔ U₁₁ᵀ Xᵀ = U₂₁ᵀ.
    let lu = u11.transpose().partial_piv_lu();
    let xt = lu.solve(u21.transpose());
    let x = Mat::from_fn(n, n, |i, j| xt[(j, i)].re);
    if !linalg::all_finite(x.as_ref()) {
        return Err(RiccatiError::Singular(
            "U11 is singular: the stable subspace is not a graph (no stabilising solution)".into(),
        ));
    }
    Ok((x, sch, unordered))
}

/// X of the DARE with S = 0, E = I by Laub's method.
pub(super) fn dare_schur(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>) -> Result<Mat<f64>> {
    let n = a.nrows();
    let z = symplectic(a, g, q)?;
    stable_subspace_x(
        z.as_ref(),
        n,
        |v| v.norm() < 1.0,
        |v| (v.norm() - 1.0).abs(),
        "symplectic matrix",
        "unit circle",
    )
    .map(|r| r.0)
}

/// H = [[A, −G], [−Q, −Aᵀ]].
pub(super) fn hamiltonian(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>) -> Mat<f64> {
    linalg::block2(
        a.as_ref(),
        (-g).as_ref(),
        (-q).as_ref(),
        (-a.transpose().to_owned()).as_ref(),
    )
}

/// How far ‖Q‖₁ and ‖G‖₁ may differ before [`care_schur_scaled`] scales them: inside
/// this ratio (squared) the problem is solved as given, bit for bit as before.
const SCALE_RATIO: f64 = 64.0;

/// [`care_schur`] on the equation scaled as SLICOT's SB02MD does (its `SCAL = 'G'`): with
/// s = √(‖Q‖₁ / ‖G‖₁), X̂ = X/s solves Q/s + AᵀX̂ + X̂A − X̂ (sG) X̂ = 0, whose Q and G
/// have the same norm, so the Hamiltonian's blocks are balanced and its stable subspace
/// is found without losing the small block to the large one's roundoff (CAREX 2.6 at
/// ε = 10⁷, ‖X‖ ≈ 6·10¹⁴, fails its residual check unscaled and solves to 3·10⁻¹⁵
/// scaled). X = s X̂; the caller verifies and refines on the unscaled equation. When the
/// norms are within a factor 64 of each other, or one is zero, the problem is solved as
/// given.
pub(super) fn care_schur_scaled(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>) -> Result<Mat<f64>> {
    let (nq, ng) = (linalg::norm1(q.as_ref()), linalg::norm1(g.as_ref()));
    let ratio = nq / ng;
    if !(nq > 0.0 && ng > 0.0 && ratio.is_finite())
        || (1.0 / SCALE_RATIO..=SCALE_RATIO).contains(&ratio)
    {
        return care_schur(a, g, q);
    }
    let s = ratio.sqrt();
    let x = care_schur(
        a,
        &linalg::scale(s, g.as_ref()),
        &linalg::scale(1.0 / s, q.as_ref()),
    )?;
    Ok(linalg::scale(s, x.as_ref()))
}

/// X of the CARE with S = 0, E = I by the Hamiltonian Schur method.
pub(super) fn care_schur(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>) -> Result<Mat<f64>> {
    let n = a.nrows();
    let h = hamiltonian(a, g, q);
    stable_subspace_x(
        h.as_ref(),
        n,
        |v| v.re < 0.0,
        |v| v.re.abs(),
        "Hamiltonian matrix",
        "imaginary axis",
    )
    .map(|r| r.0)
}

/// The intermediate matrices of Laub's method, for teaching and reports (the USV
/// thesis's appendix A). Schur vectors are unique only up to a unitary change of basis
/// inside the invariant subspace, so `u11`, `u21` are given in the canonical real
/// orthonormal basis [I; X] R⁻¹ of the stable subspace (R upper triangular with a positive
/// diagonal, RᵀR = I + XᵀX): unique, and X = U₂₁U₁₁⁻¹ as always.
#[derive(Clone, Debug)]
pub struct LaubSteps {
    /// G = B R⁻¹ Bᵀ.
    pub g: Mat<f64>,
    /// The symplectic matrix Z (DARE) or the Hamiltonian matrix H (CARE).
    pub z: Mat<f64>,
    /// Eigenvalues of Z in the order of the unordered Schur form.
    pub eigenvalues: Vec<c64>,
    /// Eigenvalues after ordering (the n stable ones first).
    pub ordered: Vec<c64>,
    /// Schur vectors of Z before ordering: Z = U S Uᴴ (tiller's Schur form is the complex
    /// one, U unitary, S upper triangular; MATLAB's `schur` gives the real one).
    pub u: Mat<c64>,
    /// The Schur form S before ordering.
    pub s: Mat<c64>,
    /// Schur vectors after ordering: Z = U_ord S_ord U_ordᴴ, the stable eigenvalues first.
    pub u_ord: Mat<c64>,
    /// The ordered Schur form.
    pub s_ord: Mat<c64>,
    /// Upper block of a real orthonormal basis of the stable subspace.
    pub u11: Mat<f64>,
    /// Lower block of that basis.
    pub u21: Mat<f64>,
    /// Z restricted to the stable subspace in that basis: Uᵀ Z U (its eigenvalues are the
    /// stable ones).
    pub s11: Mat<f64>,
    /// X = U₂₁ U₁₁⁻¹.
    pub x: Mat<f64>,
}

/// Laub's method step by step for the DARE (S = 0, E = I, A invertible, R > 0).
///
/// ```
/// use tiller::linalg::diag;
/// use tiller::riccati::laub_dare_steps;
/// let one = diag(&[1.0]);
/// let s = laub_dare_steps(diag(&[2.0]).as_ref(), one.as_ref(), one.as_ref(), one.as_ref()).unwrap();
/// assert!((s.x[(0, 0)] - (2.0 + 5f64.sqrt())).abs() < 1e-12);
/// assert!(s.ordered[0].norm() < 1.0); // the stable eigenvalue comes first
/// ```
pub fn laub_dare_steps(
    a: MatRef<f64>,
    b: MatRef<f64>,
    q: MatRef<f64>,
    r: MatRef<f64>,
) -> Result<LaubSteps> {
    steps(a, b, q, r, true)
}

/// The Hamiltonian Schur method step by step for the CARE (S = 0, E = I, R > 0).
pub fn laub_care_steps(
    a: MatRef<f64>,
    b: MatRef<f64>,
    q: MatRef<f64>,
    r: MatRef<f64>,
) -> Result<LaubSteps> {
    steps(a, b, q, r, false)
}

fn steps(
    a: MatRef<f64>,
    b: MatRef<f64>,
    q: MatRef<f64>,
    r: MatRef<f64>,
    discrete: bool,
) -> Result<LaubSteps> {
    let p = super::Problem::new(a, b, q, r);
    let (p, warnings) = super::validate(&p, &super::Options::default())?;
    let red = super::reduce(&p, warnings)?;
    let n = a.nrows();
    let (z, (x, sch, unordered)) = if discrete {
        let z = symplectic(&red.a, &red.g, &red.q)?;
        let r = stable_subspace_x(
            z.as_ref(),
            n,
            |v| v.norm() < 1.0,
            |v| (v.norm() - 1.0).abs(),
            "symplectic matrix",
            "unit circle",
        )?;
        (z, r)
    } else {
        let h = hamiltonian(&red.a, &red.g, &red.q);
        let r = stable_subspace_x(
            h.as_ref(),
            n,
            |v| v.re < 0.0,
            |v| v.re.abs(),
            "Hamiltonian matrix",
            "imaginary axis",
        )?;
        (h, r)
    };
    // The stable subspace is range([I; X]). Its orthonormal basis [I; X] R⁻¹ with R upper
    // triangular with a positive diagonal (the Q of a QR factorisation of [I; X]; RᵀR =
    // I + XᵀX) is unique, so U11, U21 and S11 do not depend on how the Schur form was
    // computed.
    let xs = super::sym(x.as_ref());
    let gram = Mat::<f64>::identity(n, n) + xs.transpose() * &xs;
    let llt = gram
        .llt(faer::Side::Lower)
        .map_err(|_| RiccatiError::Singular("I + X'X is not positive definite".into()))?;
    // R⁻¹ = L⁻ᵀ.
    let rinv = llt
        .L()
        .transpose()
        .to_owned()
        .partial_piv_lu()
        .solve(Mat::<f64>::identity(n, n).as_ref());
    let u11 = rinv.clone();
    let u21 = &xs * &rinv;
    let basis = linalg::vcat(u11.as_ref(), u21.as_ref());
    let s11 = basis.transpose() * &z * &basis;
    Ok(LaubSteps {
        g: red.g,
        z,
        eigenvalues: unordered.eigenvalues(),
        ordered: sch.eigenvalues(),
        u: unordered.u,
        s: unordered.t,
        u_ord: sch.u.clone(),
        s_ord: sch.t.clone(),
        u11,
        u21,
        s11,
        x: super::sym(x.as_ref()),
    })
}
