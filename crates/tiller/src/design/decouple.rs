//! Decouplers for two-input two-output (TITO) plants, and the relative gain array.
//!
//! A decoupler D sits between two SISO controllers and the plant G (u = D v), so that the
//! apparent plant Q = G D is diagonal and each loop can be tuned alone. The three classical
//! forms (Åström, Johansson and Wang 2002; Garrido, Vázquez and Morilla 2011):
//! - **simplified**: D = [[1, −g12/g11], [−g21/g22, 1]], giving
//!   Q = diag(g11 − g12 g21/g22, g22 − g12 g21/g11);
//! - **ideal**: D = G⁻¹ diag(g11, g22), giving Q = diag(g11, g22);
//! - **inverted**: the same Q = diag(g11, g22) from the feedback structure
//!   u1 = v1 + d12 u2, u2 = v2 + d21 u1 with d12 = −g12/g11, d21 = −g21/g22 (simple
//!   blocks, realisable when the ideal D's are not); its v → u transfer matrix
//!   (I − [[0, d12], [d21, 0]])⁻¹ equals the ideal D.
//!
//! Every entry is reduced by pole–zero cancellation ([`Tf::minreal`], tolerance
//! [`CANCEL_TOL`]) after each product, so exact cancellations (the plant's common
//! denominator) leave the minimal forms; numerator coefficients below 1e-12 of the largest
//! are then zero (roundoff of exact zeros, as `ss2tf` cleans them).

use super::Result;
use crate::error::DesignError;
use crate::lti::{Poly, Tf, TfMatrix};
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};

/// Relative tolerance of the pole–zero cancellations (looser than √eps: products of the
/// plant's entries repeat its denominator's roots, which the companion matrix splits by
/// about eps^(1/2)).
pub const CANCEL_TOL: f64 = 1e-6;

/// The decoupler structure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecouplerKind {
    /// D = G⁻¹ diag(g11, g22).
    Ideal,
    /// D = [[1, −g12/g11], [−g21/g22, 1]].
    Simplified,
    /// The feedback form of the ideal decoupler with d12 = −g12/g11, d21 = −g21/g22.
    Inverted,
}

impl DecouplerKind {
    /// `ideal`, `simplified` or `inverted`.
    pub fn name(self) -> &'static str {
        match self {
            DecouplerKind::Ideal => "ideal",
            DecouplerKind::Simplified => "simplified",
            DecouplerKind::Inverted => "inverted",
        }
    }

    /// The kind named `s`.
    pub fn parse(s: &str) -> Option<Self> {
        [
            DecouplerKind::Ideal,
            DecouplerKind::Simplified,
            DecouplerKind::Inverted,
        ]
        .into_iter()
        .find(|k| k.name() == s)
    }
}

/// A decoupler and the decoupled plant.
#[derive(Clone, Debug, PartialEq)]
pub struct Decoupling {
    /// The structure.
    pub kind: DecouplerKind,
    /// D, from the controllers' outputs v to the plant inputs u (2×2).
    pub d: TfMatrix,
    /// Q = G D, the apparent plant (diagonal).
    pub q: TfMatrix,
    /// The inverted decoupler's feedback blocks (d12, d21); `None` for the other kinds.
    pub feedback: Option<(Tf, Tf)>,
}

/// Cancelled, then coefficients below 1e-12 of the largest set to zero (the roundoff of
/// exact zeros, as [`crate::lti::ss2tf`] cleans them).
fn red(t: Tf) -> Result<Tf> {
    let m = t.minreal(Some(CANCEL_TOL))?;
    Ok(Tf::new(
        m.num().cleaned(1e-12).coeffs(),
        m.den().coeffs(),
        m.domain(),
    )?)
}

/// True when two polynomials are equal to 1e-9 relative, coefficient by coefficient.
fn same_poly(a: &Poly, b: &Poly) -> bool {
    let (x, y) = (a.coeffs(), b.coeffs());
    let scale = x.iter().chain(y).fold(0.0f64, |m, c| m.max(c.abs()));
    x.len() == y.len() && x.iter().zip(y).all(|(p, q)| (p - q).abs() <= 1e-9 * scale)
}

/// The four entries over one common denominator C: (N11, N12, N21, N22, C). Entries whose
/// denominators agree (every channel of a state-space model has det(sI − A), or a
/// factor of it) share theirs; the others multiply in. Working on numerators keeps the
/// products free of repeated roots that the cancellations would have to find again.
fn common(g: [&Tf; 4]) -> (Vec<Poly>, Poly) {
    let mut dens: Vec<Poly> = Vec::new();
    for t in g {
        let d = t.normalized().den().clone();
        if !t.num().is_zero() && d.degree() > 0 && !dens.iter().any(|e| same_poly(e, &d)) {
            dens.push(d);
        }
    }
    let c = dens.iter().fold(Poly::constant(1.0), |acc, d| acc.mul(d));
    let nums = g
        .iter()
        .map(|t| {
            let t = t.normalized();
            // N_ij = n_ij · C / d_ij: the other denominators, this one's omitted.
            let mut n = t.num().clone();
            let mine = dens.iter().position(|e| same_poly(e, t.den()));
            for (k, d) in dens.iter().enumerate() {
                if Some(k) != mine {
                    n = n.mul(d);
                }
            }
            if t.den().degree() == 0 {
                n = n.scale(1.0 / t.den().coeffs()[0]);
            }
            n
        })
        .collect();
    (nums, c)
}

fn frac(n: Poly, d: Poly, domain: crate::lti::Domain) -> Result<Tf> {
    red(Tf::new(n.coeffs(), d.coeffs(), domain)?)
}

/// The decoupler of the 2×2 transfer matrix `g`.
///
/// ```
/// use tiller::design::{DecouplerKind, decouple};
/// use tiller::lti::{Domain, Tf, TfMatrix};
/// let t = |n: &[f64], d: &[f64]| Tf::new(n, d, Domain::Continuous).unwrap();
/// // G = [[1/(s+1), 0.5/(s+2)], [0.2/(s+1), 1/(s+3)]].
/// let g = TfMatrix::new(vec![
///     vec![t(&[1.0], &[1.0, 1.0]), t(&[0.5], &[1.0, 2.0])],
///     vec![t(&[0.2], &[1.0, 1.0]), t(&[1.0], &[1.0, 3.0])],
/// ])?;
/// let r = decouple(&g, DecouplerKind::Simplified)?;
/// // Q is diagonal: its off-diagonal entries are exactly zero.
/// assert!(r.q.get(0, 1).num().is_zero() && r.q.get(1, 0).num().is_zero());
/// // d12 = −g12/g11 = −0.5 (s + 1)/(s + 2).
/// assert!((r.d.get(0, 1).dcgain()? + 0.25).abs() < 1e-12);
/// # Ok::<(), tiller::DesignError>(())
/// ```
pub fn decouple(g: &TfMatrix, kind: DecouplerKind) -> Result<Decoupling> {
    if g.p() != 2 || g.m() != 2 {
        return Err(DesignError::Shape {
            what: "a decoupler",
            need: "2x2 (two-input two-output)",
            p: g.p(),
            m: g.m(),
        });
    }
    let (g11, g12, g21, g22) = (g.get(0, 0), g.get(0, 1), g.get(1, 0), g.get(1, 1));
    for (name, e) in [("g11", g11), ("g22", g22)] {
        if e.num().is_zero() {
            return Err(DesignError::Unreachable(format!(
                "{name} is zero: the pairing has no diagonal path to decouple around (swap the inputs)"
            )));
        }
    }
    let domain = g.domain();
    let (n, c) = common([g11, g12, g21, g22]);
    let (n11, n12, n21, n22) = (&n[0], &n[1], &n[2], &n[3]);
    let one = Tf::new(&[1.0], &[1.0], domain)?;
    let zero = Tf::new(&[0.0], &[1.0], domain)?;
    // d12 = −g12/g11 = −N12/N11, d21 = −N21/N22.
    let d12 = frac(n12.scale(-1.0), n11.clone(), domain)?;
    let d21 = frac(n21.scale(-1.0), n22.clone(), domain)?;
    // P = N11 N22 − N12 N21: det G = P/C².
    let p = n11.mul(n22).sub(&n12.mul(n21));
    let (d, q, feedback) = match kind {
        DecouplerKind::Simplified => {
            // q11 = g11 − g12 g21/g22 = P/(C N22), q22 = P/(C N11).
            let q11 = frac(p.clone(), c.mul(n22), domain)?;
            let q22 = frac(p, c.mul(n11), domain)?;
            (
                vec![vec![one.clone(), d12], vec![d21, one]],
                vec![vec![q11, zero.clone()], vec![zero, q22]],
                None,
            )
        }
        DecouplerKind::Ideal | DecouplerKind::Inverted => {
            if p.is_zero() {
                return Err(DesignError::Unreachable(
                    "det G is identically zero: G has no inverse to decouple with".into(),
                ));
            }
            // D = G⁻¹ diag(g11, g22) = [[N11 N22, −N12 N22], [−N21 N11, N11 N22]]/P.
            let diag = frac(n11.mul(n22), p.clone(), domain)?;
            let e12 = frac(n12.mul(n22).scale(-1.0), p.clone(), domain)?;
            let e21 = frac(n21.mul(n11).scale(-1.0), p, domain)?;
            let fb = (kind == DecouplerKind::Inverted).then_some((d12, d21));
            (
                vec![vec![diag.clone(), e12], vec![e21, diag]],
                vec![
                    vec![red(g11.clone())?, zero.clone()],
                    vec![zero, red(g22.clone())?],
                ],
                fb,
            )
        }
    };
    Ok(Decoupling {
        kind,
        d: TfMatrix::new(d)?,
        q: TfMatrix::new(q)?,
        feedback,
    })
}

/// The relative gain array Λ = G ∘ (G⁻¹)ᵀ of a square gain matrix (Bristol 1966): the
/// steady-state RGA of a plant from its DC gain. Rows and columns each sum to 1; pair
/// outputs and inputs whose Λ_ij is near 1, never negative. A singular G is an error.
///
/// ```
/// use tiller::design::rga;
/// use tiller::linalg::from_rows;
/// let g = from_rows(&[vec![1.0, 0.5], vec![0.2, 1.0]]).unwrap();
/// let l = rga(g.as_ref())?;
/// // λ11 = 1/(1 − g12 g21/(g11 g22)) = 1/0.9.
/// assert!((l[(0, 0)] - 1.0 / 0.9).abs() < 1e-14 && (l[(0, 0)] + l[(0, 1)] - 1.0).abs() < 1e-14);
/// # Ok::<(), tiller::DesignError>(())
/// ```
pub fn rga(g: MatRef<f64>) -> Result<Mat<f64>> {
    let n = g.nrows();
    if g.ncols() != n || n == 0 {
        return Err(DesignError::NotSquare {
            why: "the relative gain array",
            m: g.ncols(),
            p: n,
        });
    }
    let inv = crate::linalg::inv(g, "the gain matrix of the relative gain array")?;
    Ok(Mat::from_fn(n, n, |i, j| g[(i, j)] * inv[(j, i)]))
}

/// The relative gain array at frequencies `w` (rad/s), Λ(jω) = G(jω) ∘ (G(jω)⁻¹)ᵀ, of a
/// square model (complex entries; at ω = 0 it is [`rga`] of the DC gain). Its magnitudes
/// near the crossover say whether a pairing chosen at steady state holds where the loops
/// act. A frequency where G(jω) is singular is an error naming it.
///
/// ```
/// use tiller::design::{rga, rga_freq};
/// use tiller::lti::{Domain, StateSpace};
/// use tiller::linalg::from_rows;
/// let g = StateSpace::new(
///     from_rows(&[vec![-1.0, 0.0], vec![0.0, -2.0]]).unwrap(),
///     from_rows(&[vec![1.0, 0.5], vec![0.2, 1.0]]).unwrap(),
///     from_rows(&[vec![1.0, 0.0], vec![0.0, 1.0]]).unwrap(),
///     from_rows(&[vec![0.0, 0.0], vec![0.0, 0.0]]).unwrap(),
///     Domain::Continuous,
/// )?;
/// let l = rga_freq(&g, &[0.0, 1.0])?;
/// let l0 = rga(g.dcgain()?.as_ref())?;
/// assert!((l[0][(0, 0)].re - l0[(0, 0)]).abs() < 1e-12);
/// // Rows sum to 1 at every frequency.
/// assert!((l[1][(0, 0)] + l[1][(0, 1)] - tiller::c64::new(1.0, 0.0)).norm() < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn rga_freq(sys: &crate::lti::StateSpace, w: &[f64]) -> Result<Vec<Mat<crate::c64>>> {
    let n = sys.p();
    if sys.m() != n || n == 0 {
        return Err(DesignError::NotSquare {
            why: "the relative gain array",
            m: sys.m(),
            p: n,
        });
    }
    let r = crate::analysis::freqresp(sys, w)?;
    (0..w.len())
        .map(|k| {
            let g = r.matrix(k);
            let lu = g.partial_piv_lu();
            let inv = lu.solve(Mat::<crate::c64>::identity(n, n));
            let ok = (0..n)
                .all(|i| (0..n).all(|j| inv[(i, j)].re.is_finite() && inv[(i, j)].im.is_finite()));
            if !ok {
                return Err(DesignError::Model(crate::ModelError::Singular(format!(
                    "G(jw) is singular at w = {} rad/s: no relative gain array there",
                    w[k]
                ))));
            }
            Ok(Mat::from_fn(n, n, |i, j| g[(i, j)] * inv[(j, i)]))
        })
        .collect()
}
