//! Real polynomials with coefficients in descending powers.

use crate::c64;
use crate::error::{ModelError, Result};
use faer::Mat;

/// A real polynomial, coefficients in descending powers: `[1, 2, 3]` is s² + 2s + 3.
/// Leading zeros are removed on construction; the zero polynomial is `[0]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Poly(Vec<f64>);

impl Poly {
    /// A polynomial from descending coefficients; errors on NaN/Inf.
    pub fn new(coeffs: &[f64]) -> Result<Self> {
        if let Some((i, v)) = coeffs.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ModelError::NotFinite {
                name: "polynomial",
                row: 0,
                col: i,
                value: *v,
            });
        }
        Ok(Self::from_vec(coeffs.to_vec()))
    }

    pub(crate) fn from_vec(mut c: Vec<f64>) -> Self {
        let first = c
            .iter()
            .position(|&x| x != 0.0)
            .unwrap_or(c.len().saturating_sub(1));
        c.drain(..first);
        if c.is_empty() {
            c.push(0.0);
        }
        Poly(c)
    }

    /// The constant polynomial `k`.
    pub fn constant(k: f64) -> Self {
        Poly(vec![k])
    }

    /// Coefficients, descending powers.
    pub fn coeffs(&self) -> &[f64] {
        &self.0
    }

    /// Degree (0 for constants, including the zero polynomial).
    pub fn degree(&self) -> usize {
        self.0.len() - 1
    }

    /// True for the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.0.iter().all(|&x| x == 0.0)
    }

    /// Value at a complex point (Horner).
    pub fn eval(&self, x: c64) -> c64 {
        self.0
            .iter()
            .fold(c64::new(0.0, 0.0), |acc, &c| acc * x + c)
    }

    /// Product.
    pub fn mul(&self, other: &Poly) -> Poly {
        let mut out = vec![0.0; self.0.len() + other.0.len() - 1];
        for (i, a) in self.0.iter().enumerate() {
            for (j, b) in other.0.iter().enumerate() {
                out[i + j] += a * b;
            }
        }
        Poly::from_vec(out)
    }

    /// Sum.
    pub fn add(&self, other: &Poly) -> Poly {
        let n = self.0.len().max(other.0.len());
        let mut out = vec![0.0; n];
        for (k, a) in self.0.iter().rev().enumerate() {
            out[n - 1 - k] += a;
        }
        for (k, b) in other.0.iter().rev().enumerate() {
            out[n - 1 - k] += b;
        }
        Poly::from_vec(out)
    }

    /// `k * self`.
    pub fn scale(&self, k: f64) -> Poly {
        Poly::from_vec(self.0.iter().map(|c| c * k).collect())
    }

    /// Difference `self - other`.
    pub fn sub(&self, other: &Poly) -> Poly {
        self.add(&other.scale(-1.0))
    }

    /// Sets coefficients below `rtol * max|c|` to zero and drops the leading ones: for
    /// results of floating-point computation whose exact value is zero.
    pub fn cleaned(&self, rtol: f64) -> Poly {
        let m = self.0.iter().fold(0.0f64, |a, c| a.max(c.abs()));
        Poly::from_vec(
            self.0
                .iter()
                .map(|&c| if c.abs() <= rtol * m { 0.0 } else { c })
                .collect(),
        )
    }

    /// The monic polynomial with the given roots; complex roots must come in conjugate
    /// pairs (imaginary parts of the product are dropped).
    pub fn from_roots(roots: &[c64]) -> Poly {
        let mut c = vec![c64::new(1.0, 0.0)];
        for &r in roots {
            let mut next = vec![c64::new(0.0, 0.0); c.len() + 1];
            for (i, &ci) in c.iter().enumerate() {
                next[i] += ci;
                next[i + 1] -= ci * r;
            }
            c = next;
        }
        Poly(c.iter().map(|z| z.re).collect())
    }

    /// Roots, as the eigenvalues of the companion matrix.
    pub fn roots(&self) -> Result<Vec<c64>> {
        let c = &self.0;
        // Zero trailing coefficients are roots at the origin, taken out exactly.
        let nz = c
            .iter()
            .rev()
            .take_while(|&&x| x == 0.0)
            .count()
            .min(self.degree());
        let core = &c[..c.len() - nz];
        let n = core.len() - 1;
        let mut roots = vec![c64::new(0.0, 0.0); nz];
        if n > 0 {
            let comp = Mat::from_fn(n, n, |i, j| {
                if i == 0 {
                    -core[j + 1] / core[0]
                } else if i == j + 1 {
                    1.0
                } else {
                    0.0
                }
            });
            roots.extend(crate::linalg::eigenvalues(comp.as_ref())?);
        }
        crate::linalg::sort_complex(&mut roots);
        Ok(roots)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic() {
        let p = Poly::new(&[1.0, 2.0]).unwrap();
        let q = Poly::new(&[1.0, -2.0]).unwrap();
        assert_eq!(p.mul(&q).coeffs(), &[1.0, 0.0, -4.0]);
        assert_eq!(p.add(&q).coeffs(), &[2.0, 0.0]);
        assert_eq!(p.sub(&p).coeffs(), &[0.0]);
        assert!(Poly::new(&[0.0, 0.0, 3.0]).unwrap().degree() == 0);
        assert!(Poly::new(&[f64::NAN]).is_err());
    }

    #[test]
    fn roots_round_trip() {
        let p = Poly::new(&[1.0, 0.6803, 0.0867, 0.0]).unwrap();
        let r = p.roots().unwrap();
        let back = Poly::from_roots(&r);
        for (a, b) in back.coeffs().iter().zip(p.coeffs()) {
            assert!((a - b).abs() < 1e-14);
        }
    }
}
