//! Algebraic Riccati equations.
//!
//! DARE: Aᵀ X A − Eᵀ X E − (Aᵀ X B + S)(R + Bᵀ X B)⁻¹(Bᵀ X A + Sᵀ) + Q = 0,
//! gain K = (R + Bᵀ X B)⁻¹(Bᵀ X A + Sᵀ).
//! CARE: Aᵀ X E + Eᵀ X A − (Eᵀ X B + S) R⁻¹ (Bᵀ X E + Sᵀ) + Q = 0, gain K = R⁻¹(Bᵀ X E + Sᵀ).
//! The stabilising solution is returned: the closed loop A − BK (with E) has its
//! eigenvalues inside the unit circle (DARE) or in the open left half-plane (CARE).
//!
//! Two methods (see docs/riccati.md):
//! - [`Method::Schur`]: Laub's method, an ordered Schur form of the symplectic matrix
//!   (DARE, needs A invertible) or the Hamiltonian matrix (CARE), X = U₂₁U₁₁⁻¹. It takes
//!   S = 0 and E = I only and refuses anything else, naming the robust method.
//! - [`Method::Robust`] (default): S is eliminated (A ← A − BR⁻¹Sᵀ, Q ← Q − SR⁻¹Sᵀ) and an
//!   invertible E is moved into A and B (X̃ = EᵀXE); the DARE is then solved by the
//!   structure-preserving doubling algorithm (no inverse of A: singular A is fine) and the
//!   CARE by the Hamiltonian Schur method; one Newton step (a Stein or Lyapunov equation)
//!   follows, kept when it lowers the residual.
//!
//! Every X is verified (residual, symmetry, closed-loop stability) before it is returned;
//! a failure is diagnosed (not stabilisable, not detectable, eigenvalues on the boundary)
//! and returned as an error, never as a silent wrong X.

mod boundary;
mod bounds;
mod dd;
mod laub;
mod refine;
mod residual;
mod sda;
mod small;

pub use laub::{LaubSteps, laub_care_steps, laub_dare_steps};

use crate::analysis::uncontrollable_unstable_mode;
use crate::c64;
use crate::error::RiccatiError;
use crate::linalg::{self, Lu};
use crate::lti::fmt_complex;
use boundary::{
    boundary_gap, boundary_names, boundary_threshold, near_boundary_eigenvalue,
    threshold_from_norms,
};
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};
use residual::{care_residual, dare_residual};

/// Result alias for the Riccati solvers.
pub type Result<T, E = RiccatiError> = core::result::Result<T, E>;

/// Which algorithm solves the equation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Method {
    /// Laub's ordered-Schur method (S = 0, E = I; DARE also needs A invertible).
    Schur,
    /// Doubling (DARE) or Hamiltonian Schur (CARE) with S and E handled and a Newton step.
    #[default]
    Robust,
}

impl Method {
    /// `"schur"` or `"robust"`.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Schur => "schur",
            Method::Robust => "robust",
        }
    }
}

/// The data of a Riccati equation. `s` (cross term, n×m) and `e` (descriptor, n×n) are
/// optional (zero and identity).
#[derive(Clone, Debug)]
pub struct Problem {
    /// n×n.
    pub a: Mat<f64>,
    /// n×m.
    pub b: Mat<f64>,
    /// n×n state weight.
    pub q: Mat<f64>,
    /// m×m input weight, positive definite.
    pub r: Mat<f64>,
    /// Optional n×m cross weight.
    pub s: Option<Mat<f64>>,
    /// Optional n×n descriptor matrix.
    pub e: Option<Mat<f64>>,
}

impl Problem {
    /// A problem without cross term and with E = I.
    pub fn new(a: MatRef<f64>, b: MatRef<f64>, q: MatRef<f64>, r: MatRef<f64>) -> Self {
        Problem {
            a: a.to_owned(),
            b: b.to_owned(),
            q: q.to_owned(),
            r: r.to_owned(),
            s: None,
            e: None,
        }
    }
    /// With a cross term S.
    pub fn with_s(mut self, s: MatRef<f64>) -> Self {
        self.s = Some(s.to_owned());
        self
    }
    /// With a descriptor matrix E.
    pub fn with_e(mut self, e: MatRef<f64>) -> Self {
        self.e = Some(e.to_owned());
        self
    }
}

/// Solver options.
#[derive(Clone, Copy, Debug, Default)]
pub struct Options {
    /// The algorithm.
    pub method: Method,
    /// Refuse a non-symmetric Q or R instead of symmetrising it with a warning.
    pub strict: bool,
}

/// What the solver did and how good the result is.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// The method used.
    pub method: Method,
    /// ‖residual‖_F divided by the sum of the Frobenius norms of the equation's terms
    /// (see docs/riccati.md).
    pub rel_residual: f64,
    /// max |X − Xᵀ| before the returned X was symmetrised, relative to max |X|.
    pub symmetry: f64,
    /// Estimated reciprocal 1-norm condition number of the matrix inverted in the gain
    /// (R + BᵀXB for the DARE, R for the CARE).
    pub rcond: f64,
    /// Estimated relative condition of the equation: how much a relative perturbation of
    /// the data (Q, A, G = BR⁻¹Bᵀ, after S and E are eliminated) can move X, in the spectral
    /// norm (see docs/riccati.md).
    pub condition: f64,
    /// Bound on ‖X − X̂‖₂/‖X̂‖₂, the relative error of the returned X against the exact
    /// solution of the equation as stored: the first-order bound from the residual, its
    /// rounding error and the closed-loop Stein or Lyapunov operator, or, where the
    /// residual is evaluated in double-double (robust method, E = I, n ≤ 128), twice the
    /// next Newton correction when that is smaller (see docs/riccati.md).
    pub forward_error_bound: f64,
    /// Doubling iterations (0 for the Schur method).
    pub iterations: usize,
    /// Whether a Newton step was kept (in working precision, or for the CARE on the
    /// double-double residual).
    pub refined: bool,
    /// Warnings (a symmetrised weight, ...).
    pub warnings: Vec<String>,
}

/// The stabilising solution with its gain and closed-loop eigenvalues.
#[derive(Clone, Debug)]
pub struct Solution {
    /// The symmetric stabilising solution X.
    pub x: Mat<f64>,
    /// The gain K (u = −K x).
    pub k: Mat<f64>,
    /// Closed-loop eigenvalues (of E⁻¹(A − BK)), sorted.
    pub poles: Vec<c64>,
    /// Accuracy report.
    pub report: Report,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Dare,
    Care,
}

impl Kind {
    /// Discrete-time stability for the DARE, continuous-time for the CARE.
    fn discrete(self) -> bool {
        self == Kind::Dare
    }
}

fn shape(name: &'static str, m: MatRef<f64>, rows: usize, cols: usize) -> Result<()> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(RiccatiError::Shape {
            name,
            expected: format!("{rows}x{cols}"),
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    for j in 0..cols {
        for i in 0..rows {
            if !m[(i, j)].is_finite() {
                return Err(RiccatiError::NotFinite {
                    name,
                    row: i,
                    col: j,
                    value: m[(i, j)],
                });
            }
        }
    }
    Ok(())
}

fn symmetric(
    name: &'static str,
    m: &Mat<f64>,
    strict: bool,
    warnings: &mut Vec<String>,
) -> Result<Mat<f64>> {
    check_symmetric(name, m.as_ref(), strict, warnings)?;
    Ok(sym(m.as_ref()))
}

/// Errors (strict) or warns when `m` is not symmetric; the caller uses (m + mᵀ)/2.
fn check_symmetric(
    name: &'static str,
    m: MatRef<f64>,
    strict: bool,
    warnings: &mut Vec<String>,
) -> Result<()> {
    let n = m.nrows();
    let mut defect: f64 = 0.0;
    for i in 0..n {
        for j in 0..i {
            defect = defect.max((m[(i, j)] - m[(j, i)]).abs());
        }
    }
    if defect > 0.0 {
        let scale = m.norm_max().max(f64::MIN_POSITIVE);
        if strict {
            return Err(RiccatiError::NotSymmetric { name, defect });
        }
        if defect > 1e-14 * scale {
            warnings.push(format!("{name} was not symmetric (largest asymmetry {defect:.3e}); used ({name} + {name}')/2"));
        }
    }
    Ok(())
}

pub(crate) fn sym(m: MatRef<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| 0.5 * (m[(i, j)] + m[(j, i)]))
}

/// Validated, normalised data shared by both equations: S eliminated and E moved into
/// A and B, so the core solvers see A x + B u, weights Q and R only.
struct Reduced {
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    /// R⁻¹ from the Cholesky factor.
    g: Mat<f64>,
    /// E⁻¹ when E was given.
    e_inv: Option<Mat<f64>>,
    warnings: Vec<String>,
}

fn check_shapes(p: &Problem) -> Result<()> {
    let n = p.a.nrows();
    shape("A", p.a.as_ref(), n, n)?;
    let m = p.b.ncols();
    shape("B", p.b.as_ref(), n, m)?;
    shape("Q", p.q.as_ref(), n, n)?;
    shape("R", p.r.as_ref(), m, m)?;
    if let Some(s) = &p.s {
        shape("S", s.as_ref(), n, m)?;
    }
    if let Some(e) = &p.e {
        shape("E", e.as_ref(), n, n)?;
    }
    Ok(())
}

fn validate(p: &Problem, o: &Options) -> Result<(Problem, Vec<String>)> {
    check_shapes(p)?;
    let mut warnings = Vec::new();
    let q = symmetric("Q", &p.q, o.strict, &mut warnings)?;
    let r = symmetric("R", &p.r, o.strict, &mut warnings)?;
    if r.nrows() > 0 && r.llt(faer::Side::Lower).is_err() {
        return Err(RiccatiError::RNotPositiveDefinite);
    }
    Ok((
        Problem {
            a: p.a.clone(),
            b: p.b.clone(),
            q,
            r,
            s: p.s.clone(),
            e: p.e.clone(),
        },
        warnings,
    ))
}

/// The stack-matrix path for small DAREs without S and E; `None` sends the problem to the
/// general path (too large, or a failure that the general path diagnoses).
fn dare_small(p: &Problem, o: &Options) -> Result<Option<small::Outcome>> {
    let (n, m) = (p.a.nrows(), p.b.ncols());
    if o.method != Method::Robust || p.s.is_some() || p.e.is_some() || !small::fits(n, m) {
        return Ok(None);
    }
    check_shapes(p)?;
    let mut warnings = Vec::new();
    check_symmetric("Q", p.q.as_ref(), o.strict, &mut warnings)?;
    check_symmetric("R", p.r.as_ref(), o.strict, &mut warnings)?;
    let r = crate::linalg::small::Small::<{ crate::linalg::small::CAP }>::from_mat(p.r.as_ref())
        .expect("m fits")
        .sym();
    if m > 0 && !r.is_positive_definite() {
        return Err(RiccatiError::RNotPositiveDefinite);
    }
    Ok(small::dare(
        p.a.as_ref(),
        p.b.as_ref(),
        p.q.as_ref(),
        p.r.as_ref(),
        warnings,
    ))
}

fn reduce(p: &Problem, warnings: Vec<String>) -> Result<Reduced> {
    let m = p.b.ncols();
    // R is symmetric positive definite (checked in validate): invert it by Cholesky.
    let rinv =
        p.r.llt(faer::Side::Lower)
            .map_err(|_| RiccatiError::RNotPositiveDefinite)?
            .solve(Mat::<f64>::identity(m, m).as_ref());
    let rinv = sym(rinv.as_ref());
    let (mut a, mut q) = (p.a.clone(), p.q.clone());
    if let Some(s) = &p.s {
        // A − B R⁻¹ Sᵀ and Q − S R⁻¹ Sᵀ: the cross term disappears.
        let rs = &rinv * s.transpose();
        a -= &p.b * &rs;
        q = sym((&q - s * &rs).as_ref());
    }
    let mut b = p.b.clone();
    let e_inv = match &p.e {
        None => None,
        Some(e) => {
            let lu = Lu::new(e.as_ref(), "E").map_err(|_| {
                RiccatiError::Unsupported(
                    "E is singular: descriptor equations with a singular E are not supported"
                        .into(),
                )
            })?;
            a = lu.solve(a.as_ref());
            b = lu.solve(b.as_ref());
            Some(linalg::inv(e.as_ref(), "E").map_err(RiccatiError::Model)?)
        }
    };
    let _ = m;
    let g = &b * &rinv * b.transpose();
    Ok(Reduced {
        a,
        b,
        q,
        r: p.r.clone(),
        g: sym(g.as_ref()),
        e_inv,
        warnings,
    })
}

/// Relative residual above which the robust method tries a Newton step.
const NEWTON_FROM: f64 = 64.0 * f64::EPSILON;

/// Most Newton refinement steps after the robust solver.
const MAX_NEWTON: usize = 3;

/// Largest acceptable relative residual of a returned solution.
pub const MAX_REL_RESIDUAL: f64 = 1e-8;

fn closed_loop(p: &Problem, k: &Mat<f64>) -> Result<Vec<c64>> {
    let ac = &p.a - &p.b * k;
    let ac = match &p.e {
        None => ac,
        Some(e) => linalg::solve(e.as_ref(), ac.as_ref(), "E").map_err(RiccatiError::Model)?,
    };
    let mut ev = linalg::eigenvalues(ac.as_ref()).map_err(RiccatiError::Model)?;
    linalg::sort_complex(&mut ev);
    Ok(ev)
}

/// Explains why no stabilising solution came out: PBH tests on the reduced problem,
/// else the boundary eigenvalue.
fn diagnose(red: &Reduced, kind: Kind, fallback: RiccatiError) -> RiccatiError {
    let discrete = kind.discrete();
    if let Ok(Some(l)) = uncontrollable_unstable_mode(red.a.as_ref(), red.b.as_ref(), discrete) {
        return RiccatiError::NotStabilizable {
            eigenvalue: fmt_complex(l),
        };
    }
    if let Ok(Some(l)) = uncontrollable_unstable_mode(red.a.transpose(), red.q.as_ref(), discrete) {
        let on_boundary = match kind {
            Kind::Dare => (l.norm() - 1.0).abs() <= 1e-8,
            Kind::Care => l.re.abs() <= 1e-8 * l.norm().max(1.0),
        };
        if on_boundary {
            return RiccatiError::NotDetectable {
                eigenvalue: fmt_complex(l),
            };
        }
    }
    // A solver that failed near a double eigenvalue on the boundary (no convergence, a
    // residual that Newton cannot lower) says so, from the spectrum itself.
    if !matches!(fallback, RiccatiError::Boundary { .. })
        && let Some((z, d, tau)) = near_boundary_eigenvalue(red, kind)
    {
        let (what, boundary) = boundary_names(kind);
        return RiccatiError::Boundary {
            what,
            boundary,
            eigenvalue: format!(
                "eigenvalue {} is {d:.2e} from it, inside the roundoff threshold {tau:.2e} (√ε times the norm of the {what}); the solver failed there: {fallback}",
                fmt_complex(z)
            ),
        };
    }
    fallback
}

fn finish(
    p: &Problem,
    red: Reduced,
    kind: Kind,
    method: Method,
    x0: Mat<f64>,
    iterations: usize,
) -> Result<Solution> {
    let n = p.a.nrows();
    let unsym = {
        let mut d: f64 = 0.0;
        for i in 0..n {
            for j in 0..i {
                d = d.max((x0[(i, j)] - x0[(j, i)]).abs());
            }
        }
        d / x0.norm_max().max(f64::MIN_POSITIVE)
    };
    let mut x = sym(x0.as_ref());
    if !linalg::all_finite(x.as_ref()) {
        return Err(diagnose(
            &red,
            kind,
            RiccatiError::NoConvergence("the solver produced NaN/Inf".into()),
        ));
    }
    let resid = |x: &Mat<f64>| match kind {
        Kind::Dare => dare_residual(p, x),
        Kind::Care => care_residual(p, x),
    };
    let (mut res, mut rel, mut k, mut kden) = resid(&x)?;
    let mut refined = false;
    // Newton steps while they lower the residual (one usually suffices; a poorly
    // conditioned X may take a second or third). A residual already at roundoff level
    // cannot be improved: skip the step.
    let mut steps = 0;
    while method == Method::Robust && rel > NEWTON_FROM && steps < MAX_NEWTON {
        steps += 1;
        let Some(dx) = newton_step(p, &k, &res, kind) else {
            break;
        };
        let x1 = sym((&x + &dx).as_ref());
        match resid(&x1) {
            Ok((res1, rel1, k1, rc1)) if rel1 < rel => {
                (x, res, rel, k, kden, refined) = (x1, res1, rel1, k1, rc1, true);
            }
            _ => break,
        }
    }
    if !linalg::all_finite(k.as_ref()) {
        return Err(diagnose(
            &red,
            kind,
            RiccatiError::Singular("the gain is not finite (R + B'XB is singular)".into()),
        ));
    }
    let rcond = linalg::rcond(kden.as_ref());
    // The double-double residual (refine.rs) needs only X: from n = 32 on it runs beside
    // the closed-loop eigenvalues, which cost more, on the second core.
    let dd = refine::applies(p, method == Method::Robust);
    let (poles, f_dd) = if dd && n >= refine::PARALLEL_FROM {
        rayon::join(|| closed_loop(p, &k), || refine::residual_dd(p, kind, &x))
    } else {
        (
            closed_loop(p, &k),
            dd.then(|| refine::residual_dd(p, kind, &x)).flatten(),
        )
    };
    let poles = poles?;
    let bad = poles
        .iter()
        .copied()
        .find(|&z| !crate::analysis::is_strictly_stable(z, kind.discrete()));
    let (what, boundary) = boundary_names(kind);
    if let Some(z) = bad {
        let fallback = RiccatiError::Boundary {
            what,
            boundary,
            eigenvalue: format!(
                "the closed-loop pole {} is not strictly stable",
                fmt_complex(z)
            ),
        };
        return Err(diagnose(&red, kind, fallback));
    }
    // Strictly stable is not enough: a defective eigenvalue on the boundary moves off it
    // by O(√ε·‖H‖) under roundoff alone, so a closed-loop pole nearer than that cannot be
    // told from one on the boundary.
    let tau = boundary_threshold(kind, red.a.as_ref(), red.g.as_ref(), red.q.as_ref());
    let near: Vec<c64> = poles
        .iter()
        .copied()
        .filter(|&z| boundary_gap(kind, z) < tau)
        .collect();
    if let Some(&z) = near.first() {
        let list: Vec<String> = near.iter().map(|&v| fmt_complex(v)).collect();
        let fallback = RiccatiError::Boundary {
            what,
            boundary,
            eigenvalue: format!(
                "the closed-loop poles {} are {:.2e} from it, inside the roundoff threshold {:.2e} (√ε times the norm of the {what}), where a double eigenvalue on the {boundary} lands",
                list.join(", "),
                boundary_gap(kind, z),
                tau
            ),
        };
        return Err(diagnose(&red, kind, fallback));
    }
    if rel.is_nan() || rel > MAX_REL_RESIDUAL {
        return Err(diagnose(
            &red,
            kind,
            RiccatiError::Verification(format!(
                "relative residual {rel:.3e} exceeds {MAX_REL_RESIDUAL:.0e}"
            )),
        ));
    }
    // Where the terms may cancel far below their size, the residual evaluated in
    // double-double sharpens the bound (refine.rs). The CARE also takes a Newton step on
    // it; the DARE does not: the step's Stein solve, second residual and second set of
    // closed-loop eigenvalues would add about 70 % to the solve at n = 64.
    let mut cur = refine::Current {
        x,
        res,
        rel,
        k,
        poles,
        refined,
    };
    let f_dd = match (f_dd, kind) {
        (Some(f0), Kind::Care) => {
            let resid1 = |x1: &Mat<f64>| resid(x1).ok().map(|(r, rel, k, _)| (r, rel, k));
            Some(refine::step(p, kind, &mut cur, tau, resid1, f0))
        }
        (f_dd, _) => f_dd,
    };
    let b = bounds::estimate(
        kind,
        &bounds::Parts::of(p, &red),
        &cur.x,
        &cur.k,
        &cur.res,
        rcond,
        f_dd.as_ref(),
    );
    let refine::Current {
        x,
        k,
        poles,
        rel,
        refined,
        ..
    } = cur;
    let report = Report {
        method,
        rel_residual: rel,
        symmetry: unsym,
        rcond,
        condition: b.condition,
        forward_error_bound: b.forward_error_bound,
        iterations,
        refined,
        warnings: red.warnings,
    };
    Ok(Solution {
        x,
        k,
        poles,
        report,
    })
}

/// One Newton correction: DARE, A_cᵀ Δ A_c − Eᵀ Δ E + F(X) = 0; CARE,
/// A_cᵀ Δ E + Eᵀ Δ A_c + F(X) = 0, with A_c = A − BK. With Δ̃ = Eᵀ Δ E both become the
/// standard equations in Ã_c = E⁻¹ A_c. None when the step cannot be formed.
fn newton_step(p: &Problem, k: &Mat<f64>, res: &Mat<f64>, kind: Kind) -> Option<Mat<f64>> {
    let ac = &p.a - &p.b * k;
    let (ac, ei) = match &p.e {
        None => (ac, None),
        Some(e) => {
            let ei = linalg::inv(e.as_ref(), "E").ok()?;
            (&ei * &ac, Some(ei))
        }
    };
    let d = match kind {
        Kind::Dare => smith_stein(ac.as_ref(), res.as_ref())?,
        Kind::Care => linalg::lyap(ac.transpose(), res.as_ref()).ok()?,
    };
    Some(match ei {
        None => d,
        Some(ei) => ei.transpose() * d * &ei,
    })
}

/// Δ = Σ_k (Aᵀ)^k F A^k, the solution of Aᵀ Δ A − Δ + F = 0 for ρ(A) < 1, by Smith's
/// doubling (squared Smith) iteration; None when it does not converge.
fn smith_stein(a: MatRef<f64>, f: MatRef<f64>) -> Option<Mat<f64>> {
    let mut y = f.to_owned();
    let mut p = a.to_owned();
    for _ in 0..64 {
        let inc = p.transpose() * &y * &p;
        let ni = inc.norm_max();
        y += &inc;
        if !(ni.is_finite()) {
            return None;
        }
        if ni <= f64::EPSILON * y.norm_max() {
            return Some(sym(y.as_ref()));
        }
        p = &p * &p;
    }
    None
}

/// Solves the DARE with the default options (robust method).
///
/// ```
/// use tiller::linalg::from_rows;
/// use tiller::riccati::dare;
/// // Scalar: X = a²X − a²X²/(1 + X) + 1 with a = 2: X = 2 + √5.
/// let one = from_rows(&[vec![1.0]]).unwrap();
/// let a = from_rows(&[vec![2.0]]).unwrap();
/// let s = dare(a.as_ref(), one.as_ref(), one.as_ref(), one.as_ref()).unwrap();
/// assert!((s.x[(0, 0)] - (2.0 + 5f64.sqrt())).abs() < 1e-12);
/// assert!(s.report.rel_residual < 1e-14);
/// ```
pub fn dare(a: MatRef<f64>, b: MatRef<f64>, q: MatRef<f64>, r: MatRef<f64>) -> Result<Solution> {
    dare_with(&Problem::new(a, b, q, r), &Options::default())
}

/// Solves the DARE of a [`Problem`].
pub fn dare_with(p: &Problem, o: &Options) -> Result<Solution> {
    match dare_small(p, o)? {
        Some(small::Outcome::Solved(sol)) => Ok(sol),
        Some(small::Outcome::Sharpen { x, iterations }) => {
            let (p, warnings) = validate(p, o)?;
            let red = reduce(&p, warnings)?;
            finish(&p, red, Kind::Dare, Method::Robust, x, iterations)
        }
        None => dare_general(p, o),
    }
}

/// The general (heap-matrix) DARE path, for any size, S and E.
fn dare_general(p: &Problem, o: &Options) -> Result<Solution> {
    let (p, warnings) = validate(p, o)?;
    match o.method {
        Method::Schur => {
            if p.s.is_some() || p.e.is_some() {
                return Err(RiccatiError::Unsupported(
                    "the Schur (Laub) method takes S = 0 and E = I only; use the robust method (--method robust)".into(),
                ));
            }
            let red = reduce(&p, warnings)?;
            let x = match laub::dare_schur(&red.a, &red.g, &red.q) {
                Ok(x) => x,
                Err(e @ RiccatiError::Unsupported(_)) => return Err(e),
                Err(e) => return Err(diagnose(&red, Kind::Dare, e)),
            };
            finish(&p, red, Kind::Dare, Method::Schur, x, 0)
        }
        Method::Robust => {
            let mut red = reduce(&p, warnings)?;
            let (xt, it) = match sda::sda_dare(&red.a, &red.g, &red.q) {
                Ok(v) => v,
                // Doubling can break down (I + G H singular) where the pencil's ordered
                // Schur form does not, an indefinite Q for one: then Laub's X, refined
                // by Newton below like the doubling's.
                Err(e) => match laub::dare_schur(&red.a, &red.g, &red.q) {
                    Ok(x) => {
                        red.warnings.push(format!(
                            "{e}; solved by the ordered Schur form of the symplectic pencil instead"
                        ));
                        (x, 0)
                    }
                    Err(b @ RiccatiError::Boundary { .. }) => {
                        return Err(diagnose(&red, Kind::Dare, b));
                    }
                    Err(_) => return Err(diagnose(&red, Kind::Dare, e)),
                },
            };
            // X̃ = Eᵀ X E.
            let x = match &red.e_inv {
                None => xt,
                Some(ei) => ei.transpose() * &xt * ei,
            };
            finish(&p, red, Kind::Dare, Method::Robust, x, it)
        }
    }
}

/// Solves the CARE with the default options (robust method).
///
/// ```
/// use tiller::linalg::from_rows;
/// use tiller::riccati::care;
/// // Double integrator, Q = I, R = 1: X = [[√3, 1], [1, √3]].
/// let a = from_rows(&[vec![0.0, 1.0], vec![0.0, 0.0]]).unwrap();
/// let b = from_rows(&[vec![0.0], vec![1.0]]).unwrap();
/// let q = tiller::linalg::diag(&[1.0, 1.0]);
/// let r = from_rows(&[vec![1.0]]).unwrap();
/// let s = care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref()).unwrap();
/// assert!((s.x[(0, 0)] - 3f64.sqrt()).abs() < 1e-12 && (s.x[(0, 1)] - 1.0).abs() < 1e-12);
/// ```
pub fn care(a: MatRef<f64>, b: MatRef<f64>, q: MatRef<f64>, r: MatRef<f64>) -> Result<Solution> {
    care_with(&Problem::new(a, b, q, r), &Options::default())
}

/// Solves the CARE of a [`Problem`].
pub fn care_with(p: &Problem, o: &Options) -> Result<Solution> {
    let (p, warnings) = validate(p, o)?;
    if o.method == Method::Schur && (p.s.is_some() || p.e.is_some()) {
        return Err(RiccatiError::Unsupported(
            "the Schur (Laub) method takes S = 0 and E = I only; use the robust method (--method robust)".into(),
        ));
    }
    let red = reduce(&p, warnings)?;
    let xt = match laub::care_schur_scaled(&red.a, &red.g, &red.q) {
        Ok(x) => x,
        Err(e) => return Err(diagnose(&red, Kind::Care, e)),
    };
    let x = match &red.e_inv {
        None => xt,
        Some(ei) => ei.transpose() * &xt * ei,
    };
    let _ = &red.r;
    finish(&p, red, Kind::Care, o.method, x, 0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// The stack path and the general path solve the same equation: same X, K and poles
    /// on random stabilisable problems of every size the stack path takes.
    #[test]
    fn small_path_agrees_with_general_path() {
        let mut r = Rng::new(11);
        let o = Options::default();
        let mut taken = 0;
        for n in 1..=crate::linalg::small::CAP {
            for m in 1..=n.min(4) {
                for _ in 0..10 {
                    // Spectral radius near 1: well-conditioned equations, so the two
                    // paths must agree to near roundoff.
                    let a = crate::linalg::scale(1.0 / (n as f64).sqrt(), r.randn(n, n).as_ref());
                    let b = r.randn(n, m);
                    let q = Mat::<f64>::identity(n, n);
                    let rr = Mat::<f64>::identity(m, m);
                    let p = Problem::new(a.as_ref(), b.as_ref(), q.as_ref(), rr.as_ref());
                    let fast = dare_small(&p, &o).unwrap();
                    let slow = dare_general(&p, &o);
                    match (fast, slow) {
                        // Handed on for the double-double step: the X handed on is the
                        // general path's before that step.
                        (Some(small::Outcome::Sharpen { x, .. }), Ok(s)) => {
                            taken += 1;
                            let scale = s.x.norm_max().max(1.0);
                            assert!((&x - &s.x).norm_max() <= 1e-9 * scale);
                        }
                        (Some(small::Outcome::Solved(f)), Ok(s)) => {
                            taken += 1;
                            let scale = s.x.norm_max().max(1.0);
                            assert!(
                                (&f.x - &s.x).norm_max() <= 1e-9 * scale,
                                "n={n} m={m}: diff {:e} scale {scale:e} res {:e} {:e} rcond {:e}",
                                (&f.x - &s.x).norm_max(),
                                f.report.rel_residual,
                                s.report.rel_residual,
                                s.report.rcond
                            );
                            assert!((&f.k - &s.k).norm_max() <= 1e-9 * s.k.norm_max().max(1.0));
                            assert_eq!(f.poles.len(), s.poles.len());
                            for (x, y) in f.poles.iter().zip(&s.poles) {
                                assert!((x - y).norm() <= 1e-8, "{x} vs {y}");
                            }
                            assert!(f.report.rel_residual <= 1e-12);
                            assert_eq!(f.report.iterations, s.report.iterations);
                        }
                        // Rare random pairs that are nearly unstabilisable may fail the
                        // stack path's checks; the caller then uses the general path.
                        (None, _) => {}
                        (Some(_), Err(e)) => {
                            panic!("fast path accepted what the general path rejects: {e}")
                        }
                    }
                }
            }
        }
        assert!(taken > 150, "the stack path solved only {taken} problems");
    }

    #[test]
    fn small_path_reports_bad_input_like_the_general_path() {
        let a = Mat::<f64>::identity(2, 2);
        let b = Mat::<f64>::from_fn(2, 1, |i, _| i as f64);
        let q = Mat::<f64>::identity(2, 2);
        // R indefinite.
        let r = Mat::<f64>::from_fn(1, 1, |_, _| -1.0);
        let p = Problem::new(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref());
        assert!(matches!(
            dare_with(&p, &Options::default()),
            Err(RiccatiError::RNotPositiveDefinite)
        ));
        // An unstabilisable pair: the first state is uncontrollable at λ = 1.5.
        let a = Mat::<f64>::from_fn(2, 2, |i, j| if i == j { 1.5 } else { 0.0 });
        let r = Mat::<f64>::identity(1, 1);
        let p = Problem::new(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref());
        assert!(matches!(
            dare_with(&p, &Options::default()),
            Err(RiccatiError::NotStabilizable { .. })
        ));
        // Asymmetric Q under strict.
        let qa = Mat::<f64>::from_fn(2, 2, |i, j| {
            if i == 0 && j == 1 {
                0.5
            } else if i == j {
                1.0
            } else {
                0.0
            }
        });
        let p = Problem::new(
            Mat::<f64>::identity(2, 2).as_ref(),
            b.as_ref(),
            qa.as_ref(),
            r.as_ref(),
        );
        let strict = Options {
            strict: true,
            ..Default::default()
        };
        assert!(matches!(
            dare_with(&p, &strict),
            Err(RiccatiError::NotSymmetric { .. })
        ));
    }
}
