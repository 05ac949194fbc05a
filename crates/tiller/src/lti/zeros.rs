//! Transmission zeros of a minimal realisation: the zero dynamics of a SISO model, the
//! Rosenbrock pencil of a MIMO one. `None` means the transfer matrix is singular for
//! every s (no isolated zeros).

use super::StateSpace;
use crate::c64;
use crate::error::{ModelError, Result};
use crate::linalg;
use faer::Mat;

/// SISO zeros from the relative degree r: the first k with c A^(k) b ≠ 0 (relative to
/// ‖c A^k‖ ‖b‖, 1e-10: the Markov parameters of a delay chain are exact zeros that a
/// change of coordinates leaves at roundoff). The zeros are the eigenvalues of the zero
/// dynamics, P A restricted to ker [c; c A; …; c A^(r−1)] with
/// P = I − b (c A^(r−1) b)⁻¹ c A^(r−1) (P A maps that subspace into itself); with D ≠ 0
/// (r = 0) they are the eigenvalues of A − b c / d. A QZ of the pencil would instead see
/// the r − 1 infinite zeros as a Jordan block and scatter them over a circle of radius
/// about eps^(1/r).
pub(super) fn siso_zeros(sys: &StateSpace) -> Result<Option<Vec<c64>>> {
    let n = sys.n();
    let (a, b, c) = (sys.a(), sys.b(), sys.c());
    let d = sys.d()[(0, 0)];
    if d != 0.0 {
        let z = a - b * c * (1.0 / d);
        return linalg::eigenvalues(z.as_ref()).map(Some);
    }
    let bn = linalg::norm2(b);
    let mut rows: Vec<Mat<f64>> = Vec::new();
    let mut row = c.to_owned();
    let mut lead = None;
    for _ in 0..n {
        let t = (&row * b)[(0, 0)];
        rows.push(row.clone());
        if t.abs() > 1e-10 * linalg::norm2(row.as_ref()) * bn {
            lead = Some(t);
            break;
        }
        row = &row * a;
    }
    let Some(lead) = lead else {
        // Every Markov parameter is zero: G = 0.
        return Ok(None);
    };
    let r = rows.len();
    if r == n {
        return Ok(Some(vec![]));
    }
    let obs = Mat::from_fn(r, n, |i, j| rows[i][(0, j)]);
    let last = &rows[r - 1];
    let p = Mat::<f64>::identity(n, n) - b * last * (1.0 / lead);
    let (basis, _) = linalg::range_complement(obs.transpose(), 0.0)?;
    let kernel = basis.submatrix(0, r, n, n - r);
    let zd = kernel.transpose() * (&p * a) * kernel;
    linalg::eigenvalues(zd.as_ref()).map(Some)
}

/// The finite generalised eigenvalues of the Rosenbrock pencil.
pub(super) fn pencil_zeros(sys: &StateSpace) -> Result<Option<Vec<c64>>> {
    let (n, m) = (sys.n(), sys.m());
    let top = linalg::hcat(sys.a(), sys.b());
    let bot = linalg::hcat(sys.c(), sys.d());
    let pa = linalg::vcat(top.as_ref(), bot.as_ref());
    let pb = Mat::<f64>::from_fn(n + m, n + m, |i, j| if i == j && i < n { 1.0 } else { 0.0 });
    let ge = pa
        .generalized_eigen(&pb)
        .map_err(|e| ModelError::Numerical(format!("QZ on the Rosenbrock pencil failed: {e:?}")))?;
    let (sa, sb) = (ge.S_a().column_vector(), ge.S_b().column_vector());
    let scale = linalg::norm1(pa.as_ref()).max(1.0);
    let mut z = Vec::new();
    for k in 0..n + m {
        let (al, be) = (sa[k], sb[k]);
        if al.norm() <= 1e-13 * scale && be.norm() <= 1e-13 {
            return Ok(None);
        } else if be.norm() > 1e-10 * al.norm() / scale && be.norm() > 1e-13 {
            z.push(al / be);
        }
    }
    Ok(Some(z))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::{Domain, absorb_delay};

    fn sorted(mut v: Vec<c64>) -> Vec<c64> {
        linalg::sort_complex(&mut v);
        v
    }

    #[test]
    fn zero_dynamics_agree_with_the_pencil_on_random_siso_models() {
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for n in 1..=8 {
            for with_d in [false, true] {
                let a = Mat::from_fn(n, n, |_, _| rnd());
                let b = Mat::from_fn(n, 1, |_, _| rnd());
                let c = Mat::from_fn(1, n, |_, _| rnd());
                let d = Mat::from_fn(1, 1, |_, _| if with_d { rnd() } else { 0.0 });
                let s = StateSpace::new(a, b, c, d, Domain::Continuous).unwrap();
                let zd = sorted(siso_zeros(&s).unwrap().unwrap());
                let zp = sorted(pencil_zeros(&s).unwrap().unwrap());
                assert_eq!(zd.len(), zp.len(), "n = {n}, d: {with_d}");
                let scale = zp.iter().map(|z| z.norm()).fold(1.0, f64::max);
                for (x, y) in zd.iter().zip(&zp) {
                    assert!((x - y).norm() < 1e-8 * scale, "n = {n}: {x} vs {y}");
                }
            }
        }
    }

    #[test]
    fn a_delay_chain_gets_no_spurious_zeros() {
        // The bench FOPDT with its 112 samples as states: G = (b1 z + b2)/(z^113 (z − a)).
        // In that realisation the first delay state reaches y only through a coupling of
        // (b2/b1)^112 ≈ 1e-56, so minreal keeps 113 states and the zero −b2/b1 = −0.3154
        // is not numerically there; the QZ of the pencil used to report 112 zeros between
        // |z| = 1.5 and 94 instead. With the delay as an attribute the zero is exact.
        let g = crate::plants::Fopdt::new(0.6365, 3.7412, 1.1224)
            .unwrap()
            .sampled(0.01)
            .unwrap();
        let chain = absorb_delay(&g).unwrap();
        assert_eq!(chain.n(), 114);
        assert_eq!(chain.zeros().unwrap(), vec![]);
        let z = g.zeros().unwrap();
        assert!(z.len() == 1 && (z[0].re + 0.3154).abs() < 1e-4, "{z:?}");
    }
}
