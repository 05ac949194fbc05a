//! Where the stability boundary is: how far a closed-loop pole is inside it, and the
//! roundoff threshold below which an eigenvalue counts as on it (docs/riccati.md, under
//! "Verification and the report").

use super::{Kind, Reduced, laub};
use crate::c64;
use crate::linalg;
use faer::MatRef;

/// What the boundary test names: the matrix and its boundary.
pub(super) fn boundary_names(kind: Kind) -> (&'static str, &'static str) {
    match kind {
        Kind::Dare => ("symplectic pencil", "unit circle"),
        Kind::Care => ("Hamiltonian matrix", "imaginary axis"),
    }
}

/// The eigenvalue of the Hamiltonian (CARE) or of the symplectic matrix (DARE, A
/// invertible) nearest the boundary, its distance and the threshold, when it is within
/// [`boundary_threshold`].
pub(super) fn near_boundary_eigenvalue(red: &Reduced, kind: Kind) -> Option<(c64, f64, f64)> {
    let m = match kind {
        Kind::Care => laub::hamiltonian(&red.a, &red.g, &red.q),
        Kind::Dare => laub::symplectic(&red.a, &red.g, &red.q).ok()?,
    };
    let ev = linalg::eigenvalues(m.as_ref()).ok()?;
    let tau = boundary_threshold(kind, red.a.as_ref(), red.g.as_ref(), red.q.as_ref());
    ev.iter()
        .map(|&z| (z, boundary_gap(kind, z).abs()))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .filter(|&(_, d)| d < tau)
        .map(|(z, d)| (z, d, tau))
}

/// How far a closed-loop pole is inside the stability region: −Re λ (CARE) or 1 − |z|
/// (DARE).
pub(super) fn boundary_gap(kind: Kind, z: c64) -> f64 {
    match kind {
        Kind::Care => -z.re,
        Kind::Dare => 1.0 - z.norm(),
    }
}

/// The distance to the boundary below which a closed-loop pole counts as on it: √ε times
/// the scale of the Hamiltonian H = [[A, −G], [−Q, −Aᵀ]] (CARE: its norm once balanced by
/// a diagonal similarity, which moves no eigenvalue) or of the symplectic pencil
/// L = [[A, 0], [−Q, I]], M = [[I, G], [0, Aᵀ]] (DARE: max(‖A‖₁, ‖A‖∞) + √(‖G‖₁‖Q‖₁), at
/// least 1, its norm once X is scaled so that G and Q weigh alike). A defective eigenvalue
/// on the boundary (a Jordan block, the case of a double eigenvalue there) splits under a
/// perturbation of size ε‖H‖ into eigenvalues about √(ε‖H‖·‖H‖) apart, which is this
/// scale; a simple eigenvalue moves by ε‖H‖ times its condition only.
pub(super) fn boundary_threshold(
    kind: Kind,
    a: MatRef<f64>,
    g: MatRef<f64>,
    q: MatRef<f64>,
) -> f64 {
    if kind == Kind::Care {
        let h = laub::hamiltonian(&a.to_owned(), &g.to_owned(), &q.to_owned());
        return f64::EPSILON.sqrt() * linalg::balanced_norm(h.as_ref());
    }
    threshold_from_norms(
        kind,
        linalg::norm1(a).max(linalg::norm1(a.transpose())),
        linalg::norm1(g),
        linalg::norm1(q),
    )
}

/// [`boundary_threshold`] from max(‖A‖₁, ‖A‖∞), ‖G‖₁ and ‖Q‖₁.
pub(super) fn threshold_from_norms(kind: Kind, na: f64, ng: f64, nq: f64) -> f64 {
    // G and Q enter as √(‖G‖‖Q‖): scaling X by ρ (Q → Q/ρ, G → ρG, a similarity of H)
    // moves no eigenvalue, so neither may the threshold.
    let scale = match kind {
        Kind::Care => na + (ng * nq).sqrt(),
        Kind::Dare => (na + (ng * nq).sqrt()).max(1.0),
    };
    f64::EPSILON.sqrt() * scale
}
