//! Transmission zeros of a minimal realisation: the zero dynamics of a SISO model, the
//! Rosenbrock system matrix of a MIMO one reduced as Emami-Naeini and Van Dooren do.
//! `None` means the transfer matrix is singular for every s (no isolated zeros).

use super::StateSpace;
use crate::c64;
use crate::error::Result;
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

/// A system (A, B, C, D) being reduced, as plain matrices.
struct Abcd {
    a: Mat<f64>,
    b: Mat<f64>,
    c: Mat<f64>,
    d: Mat<f64>,
}

impl Abcd {
    /// The dual system (Aᵀ, Cᵀ, Bᵀ, Dᵀ): the same zeros, inputs and outputs swapped.
    fn dual(&self) -> Abcd {
        Abcd {
            a: self.a.transpose().to_owned(),
            b: self.c.transpose().to_owned(),
            c: self.b.transpose().to_owned(),
            d: self.d.transpose().to_owned(),
        }
    }
}

/// Emami-Naeini and Van Dooren's reduction (Automatica 18, 1982, §3): orthogonal
/// transformations of the system matrix [[A − λI, B], [C, D]] that remove the infinite
/// zeros and the left null space without changing the finite zeros, until D has full row
/// rank. Each pass compresses the rows of D to [0; D_σ] (σ = rank D), then the columns of
/// the rows C̄ of C beside D's zero rows to [0, Ĉ] (ρ = rank C̄); those ρ states are
/// determined by outputs, so they and ρ rows go, and the rows A₂₁ of the removed states
/// join the outputs: n ← n − ρ, p ← σ + ρ. Rank decisions use `tol`.
fn reduce(mut s: Abcd, tol: f64) -> Result<Abcd> {
    loop {
        let (n, p) = (s.a.nrows(), s.c.nrows());
        let (u, sigma) = linalg::range_complement(s.d.as_ref(), tol)?;
        if sigma == p {
            return Ok(s);
        }
        // Uᵀ[C D]: the first σ rows carry D_σ, the last p − σ have D = 0.
        let uc = u.transpose() * &s.c;
        let ud = u.transpose() * &s.d;
        let c_sigma = uc.subrows(0, sigma).to_owned();
        let d_sigma = ud.subrows(0, sigma).to_owned();
        let c_bar = uc.subrows(sigma, p - sigma);
        let (v, rho) = linalg::range_complement(c_bar.transpose(), tol)?;
        if rho == 0 || n == 0 {
            // Rows [0 0] of the system matrix: they carry nothing.
            return Ok(Abcd {
                c: c_sigma,
                d: d_sigma,
                ..s
            });
        }
        // W = [null space of C̄, its row space]: C̄W = [0, Ĉ].
        let k = n - rho;
        let w = Mat::from_fn(n, n, |i, j| {
            if j < k {
                v[(i, rho + j)]
            } else {
                v[(i, j - k)]
            }
        });
        let aw = w.transpose() * &s.a * &w;
        let bw = w.transpose() * &s.b;
        let cw = &c_sigma * &w;
        s = Abcd {
            a: aw.submatrix(0, 0, k, k).to_owned(),
            b: bw.subrows(0, k).to_owned(),
            c: linalg::vcat(aw.submatrix(k, 0, rho, k), cw.subcols(0, k)),
            d: linalg::vcat(bw.subrows(k, rho), d_sigma.as_ref()),
        };
    }
}

/// Finite transmission zeros of a square MIMO model: the reduction above on the model and
/// on its dual leaves an n_f-state system with D_f square and invertible and the same
/// finite zeros, the eigenvalues of A_f − B_f D_f⁻¹ C_f. No QZ of the full pencil, whose
/// infinite eigenvalues faer's QZ does not always survive. `None` when the model's normal
/// rank is below m (D_f smaller than m × m).
pub(super) fn pencil_zeros(sys: &StateSpace) -> Result<Option<Vec<c64>>> {
    let m = sys.m();
    let s = Abcd {
        a: sys.a().to_owned(),
        b: sys.b().to_owned(),
        c: sys.c().to_owned(),
        d: sys.d().to_owned(),
    };
    let top = linalg::hcat(sys.a(), sys.b());
    let bot = linalg::hcat(sys.c(), sys.d());
    let norm = linalg::norm_fro(linalg::vcat(top.as_ref(), bot.as_ref()).as_ref());
    let tol = (sys.n() + m + sys.p()) as f64 * f64::EPSILON * norm;
    let f = reduce(reduce(s, tol)?.dual(), tol)?.dual();
    let (nf, pf, mf) = (f.a.nrows(), f.c.nrows(), f.b.ncols());
    if pf != m || mf != m {
        return Ok(None);
    }
    if nf == 0 {
        return Ok(Some(vec![]));
    }
    let z = &f.a - &f.b * linalg::solve(f.d.as_ref(), f.c.as_ref(), "D_f")?;
    linalg::eigenvalues(z.as_ref()).map(Some)
}

/// The finite generalised eigenvalues of the Rosenbrock pencil by faer's QZ, the
/// reference the reduction is tested against.
#[cfg(test)]
fn qz_zeros(sys: &StateSpace) -> Option<Vec<c64>> {
    let (n, m) = (sys.n(), sys.m());
    let top = linalg::hcat(sys.a(), sys.b());
    let bot = linalg::hcat(sys.c(), sys.d());
    let pa = linalg::vcat(top.as_ref(), bot.as_ref());
    let pb = Mat::<f64>::from_fn(n + m, n + m, |i, j| if i == j && i < n { 1.0 } else { 0.0 });
    let ge = pa.generalized_eigen(&pb).ok()?;
    let (sa, sb) = (ge.S_a().column_vector(), ge.S_b().column_vector());
    let scale = linalg::norm1(pa.as_ref()).max(1.0);
    let mut z = Vec::new();
    for k in 0..n + m {
        let (al, be) = (sa[k], sb[k]);
        if al.norm() <= 1e-13 * scale && be.norm() <= 1e-13 {
            return None;
        } else if be.norm() > 1e-10 * al.norm() / scale && be.norm() > 1e-13 {
            z.push(al / be);
        }
    }
    Some(z)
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
        let mut g = Lcg(7);
        for n in 1..=8 {
            for with_d in [false, true] {
                let (a, b, c) = (g.mat(n, n), g.mat(n, 1), g.mat(1, n));
                let d = Mat::from_fn(1, 1, |_, _| if with_d { g.next() } else { 0.0 });
                let s = StateSpace::new(a, b, c, d, Domain::Continuous).unwrap();
                let zd = sorted(siso_zeros(&s).unwrap().unwrap());
                let zp = sorted(qz_zeros(&s).unwrap());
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

    /// Each of `got` matched to a distinct nearest entry of `want` within `tol`.
    fn assert_same_set(got: &[c64], want: &[c64], tol: f64, what: &str) {
        assert_eq!(got.len(), want.len(), "{what}: {got:?} against {want:?}");
        let mut used = vec![false; want.len()];
        for z in got {
            let (k, d) = want
                .iter()
                .enumerate()
                .filter(|(k, _)| !used[*k])
                .map(|(k, w)| (k, (z - w).norm()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert!(
                d <= tol * z.norm().max(1.0),
                "{what}: {z} is {d:e} from the nearest"
            );
            used[k] = true;
        }
    }

    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        }
        fn mat(&mut self, r: usize, c: usize) -> Mat<f64> {
            Mat::from_fn(r, c, |_, _| self.next())
        }
    }

    #[test]
    fn the_reduction_agrees_with_the_qz_on_random_mimo_models() {
        let mut g = Lcg(3);
        for m in [2usize, 3] {
            for n in 1..=9 {
                for with_d in [false, true] {
                    let d = if with_d {
                        g.mat(m, m)
                    } else {
                        Mat::zeros(m, m)
                    };
                    let s = StateSpace::new(
                        g.mat(n, n),
                        g.mat(n, m),
                        g.mat(m, n),
                        d,
                        Domain::Continuous,
                    )
                    .unwrap();
                    if !with_d && n < m {
                        // G = C(sI − A)⁻¹B has rank at most n < m.
                        assert!(pencil_zeros(&s).unwrap().is_none());
                        continue;
                    }
                    let got = pencil_zeros(&s).unwrap().unwrap();
                    let want = qz_zeros(&s).unwrap();
                    assert_same_set(&got, &want, 1e-8, &format!("n = {n}, m = {m}, D: {with_d}"));
                }
            }
        }
    }

    #[test]
    fn known_zeros_survive_mixing_of_states_inputs_and_outputs() {
        // diag((s + 1)/((s + 2)(s + 3)), (s − 1)/(s + 4)): zeros −1 and 1, and a
        // relative degree of 1 in each channel; states mixed by an orthogonal T, inputs
        // and outputs by invertible matrices, none of which moves a zero.
        let a = crate::linalg::from_rows(&[
            vec![0.0, 1.0, 0.0],
            vec![-6.0, -5.0, 0.0],
            vec![0.0, 0.0, -4.0],
        ])
        .unwrap();
        let b =
            crate::linalg::from_rows(&[vec![0.0, 0.0], vec![1.0, 0.0], vec![0.0, 1.0]]).unwrap();
        let c = crate::linalg::from_rows(&[vec![1.0, 1.0, 0.0], vec![0.0, 0.0, -5.0]]).unwrap();
        let d = crate::linalg::from_rows(&[vec![0.0, 0.0], vec![0.0, 1.0]]).unwrap();
        let mut g = Lcg(5);
        let t = g.mat(3, 3).qr().compute_Q();
        let (mi, mo) = (g.mat(2, 2), g.mat(2, 2));
        let s = StateSpace::new(
            t.transpose() * &a * &t,
            t.transpose() * &b * &mi,
            &mo * &c * &t,
            &mo * &d * &mi,
            Domain::Continuous,
        )
        .unwrap();
        let z = s.zeros().unwrap();
        assert_same_set(
            &z,
            &[c64::new(-1.0, 0.0), c64::new(1.0, 0.0)],
            1e-12,
            "mixed",
        );
    }

    #[test]
    fn a_rank_deficient_model_has_no_isolated_zeros() {
        // The second input drives nothing: G has a zero column, normal rank 1.
        let mut g = Lcg(9);
        let mut b = g.mat(5, 2);
        for i in 0..5 {
            b[(i, 1)] = 0.0;
        }
        let s = StateSpace::new(
            g.mat(5, 5),
            b,
            g.mat(2, 5),
            Mat::zeros(2, 2),
            Domain::Continuous,
        )
        .unwrap();
        assert!(pencil_zeros(&s).unwrap().is_none());
    }

    #[test]
    fn six_hundred_states_where_the_qz_of_the_pencil_failed() {
        // n = 600, m = p = 2, D = 0 with CB invertible: n − 2 finite zeros, the
        // eigenvalues of the zero dynamics (I − B(CB)⁻¹C)A on ker C, computed here
        // independently. faer's QZ on the 602 × 602 pencil ran on NaNs at this size.
        let (n, m) = (600, 2);
        let mut g = Lcg(21);
        let a = crate::linalg::scale(1.0 / (n as f64).sqrt(), g.mat(n, n).as_ref());
        let (b, c) = (g.mat(n, m), g.mat(m, n));
        let s = StateSpace::new(
            a.clone(),
            b.clone(),
            c.clone(),
            Mat::zeros(m, m),
            Domain::Continuous,
        )
        .unwrap();
        let got = pencil_zeros(&s).unwrap().unwrap();
        let cb = &c * &b;
        let p =
            Mat::<f64>::identity(n, n) - &b * linalg::solve(cb.as_ref(), c.as_ref(), "CB").unwrap();
        let (basis, r) = linalg::range_complement(c.transpose(), 0.0).unwrap();
        assert_eq!(r, m);
        let k = basis.subcols(m, n - m);
        let want = linalg::eigenvalues((k.transpose() * (&p * &a) * k).as_ref()).unwrap();
        assert_same_set(&got, &want, 1e-7, "n = 600");
    }
}
