//! Transfer functions: SISO [`Tf`] and MIMO [`TfMatrix`].

use super::{Domain, Poly};
use crate::c64;
use crate::error::{ModelError, Result};
use faer::Mat;

/// A SISO transfer function num(x)/den(x), x = s or z, coefficients in descending powers.
///
/// ```
/// use tiller::lti::{Domain, Tf};
/// let g = Tf::new(&[0.1701], &[1.0, 0.2673], Domain::Continuous).unwrap();
/// assert!((g.dcgain().unwrap() - 0.1701 / 0.2673).abs() < 1e-12);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Tf {
    num: Poly,
    den: Poly,
    domain: Domain,
}

impl Tf {
    /// A transfer function; errors when a coefficient is not finite, when the denominator
    /// is zero or its leading coefficient is zero (write it without the leading zero).
    pub fn new(num: &[f64], den: &[f64], domain: Domain) -> Result<Self> {
        domain.validate()?;
        if den.is_empty() || num.is_empty() {
            return Err(ModelError::BadPolynomial(
                "numerator and denominator must have at least one coefficient".into(),
            ));
        }
        if den[0] == 0.0 {
            return Err(ModelError::BadPolynomial(
                "the leading denominator coefficient is zero".into(),
            ));
        }
        let num = Poly::new(num)?;
        let den = Poly::new(den)?;
        Ok(Tf { num, den, domain })
    }

    pub(crate) fn from_polys(num: Poly, den: Poly, domain: Domain) -> Result<Self> {
        if den.is_zero() {
            return Err(ModelError::BadPolynomial("the denominator is zero".into()));
        }
        Ok(Tf { num, den, domain })
    }

    /// Numerator.
    pub fn num(&self) -> &Poly {
        &self.num
    }
    /// Denominator.
    pub fn den(&self) -> &Poly {
        &self.den
    }
    /// Time domain.
    pub fn domain(&self) -> Domain {
        self.domain
    }
    /// True when deg num ≤ deg den (the model is realisable in state space).
    pub fn is_proper(&self) -> bool {
        self.num.is_zero() || self.num.degree() <= self.den.degree()
    }
    /// Value at a complex point; an error at a pole.
    pub fn eval(&self, x: c64) -> Result<c64> {
        let d = self.den.eval(x);
        let n = self.num.eval(x);
        // Scale of the terms Horner adds, so that "zero" means "zero to roundoff".
        let xn = x.norm().max(1.0);
        let scale: f64 = self.den.coeffs().iter().map(|c| c.abs()).sum::<f64>()
            * xn.powi(self.den.degree() as i32);
        if d.norm() <= 1e-14 * scale {
            return Err(ModelError::Singular(format!(
                "{} = {} is a pole of the transfer function",
                self.domain.var(),
                super::statespace::fmt_complex(x)
            )));
        }
        Ok(n / d)
    }
    /// DC gain (x = 0 or x = 1).
    pub fn dcgain(&self) -> Result<f64> {
        self.eval(self.domain.dc_point())
            .map(|g| g.re)
            .map_err(|_| {
                ModelError::Singular(format!(
                    "the DC gain is infinite: a pole at {} = {}",
                    self.domain.var(),
                    self.domain.dc_point().re
                ))
            })
    }
    /// Poles (roots of the denominator).
    pub fn poles(&self) -> Result<Vec<c64>> {
        self.den.roots()
    }
    /// Zeros (roots of the numerator; none for a zero numerator).
    pub fn zeros(&self) -> Result<Vec<c64>> {
        if self.num.is_zero() {
            return Ok(vec![]);
        }
        self.num.roots()
    }
    /// Series connection `self * other`.
    pub fn series(&self, other: &Tf) -> Result<Tf> {
        self.domain.check_same(&other.domain)?;
        Tf::from_polys(
            self.num.mul(&other.num),
            self.den.mul(&other.den),
            self.domain,
        )
    }
    /// Parallel connection `self + other`.
    pub fn parallel(&self, other: &Tf) -> Result<Tf> {
        self.domain.check_same(&other.domain)?;
        let num = self.num.mul(&other.den).add(&other.num.mul(&self.den));
        Tf::from_polys(num, self.den.mul(&other.den), self.domain)
    }
    /// Negative feedback of `self` (forward path) around `other` (feedback path):
    /// G / (1 + G H).
    pub fn feedback(&self, other: &Tf) -> Result<Tf> {
        self.domain.check_same(&other.domain)?;
        let num = self.num.mul(&other.den);
        let den = self.den.mul(&other.den).add(&self.num.mul(&other.num));
        if den.is_zero() {
            return Err(ModelError::Singular(
                "the closed loop 1 + G H is identically zero".into(),
            ));
        }
        Tf::from_polys(num, den, self.domain)
    }
    /// Normalises the denominator to be monic.
    pub fn normalized(&self) -> Tf {
        let k = self.den.coeffs()[0];
        Tf {
            num: self.num.scale(1.0 / k),
            den: self.den.scale(1.0 / k),
            domain: self.domain,
        }
    }
}

/// A p×m matrix of SISO transfer functions sharing one domain (outputs × inputs).
#[derive(Clone, Debug, PartialEq)]
pub struct TfMatrix {
    entries: Vec<Vec<Tf>>,
    domain: Domain,
}

impl TfMatrix {
    /// A transfer matrix from rows of entries; every row needs the same length and every
    /// entry the same domain.
    pub fn new(entries: Vec<Vec<Tf>>) -> Result<Self> {
        let p = entries.len();
        let m = entries.first().map_or(0, Vec::len);
        if p == 0 || m == 0 {
            return Err(ModelError::BadPolynomial(
                "a transfer matrix needs at least one entry".into(),
            ));
        }
        let domain = entries[0][0].domain;
        for (i, row) in entries.iter().enumerate() {
            if row.len() != m {
                return Err(ModelError::Shape {
                    name: "transfer matrix",
                    expected: format!("{m} entries in every row"),
                    rows: i,
                    cols: row.len(),
                });
            }
            for tf in row {
                domain.check_same(&tf.domain)?;
            }
        }
        Ok(TfMatrix { entries, domain })
    }

    /// A 1×1 matrix.
    pub fn siso(tf: Tf) -> Self {
        let domain = tf.domain;
        TfMatrix {
            entries: vec![vec![tf]],
            domain,
        }
    }

    /// Entry (output i, input j).
    pub fn get(&self, i: usize, j: usize) -> &Tf {
        &self.entries[i][j]
    }
    /// All entries, by rows.
    pub fn entries(&self) -> &[Vec<Tf>] {
        &self.entries
    }
    /// Number of outputs.
    pub fn p(&self) -> usize {
        self.entries.len()
    }
    /// Number of inputs.
    pub fn m(&self) -> usize {
        self.entries[0].len()
    }
    /// Time domain.
    pub fn domain(&self) -> Domain {
        self.domain
    }
    /// Value at a complex point.
    pub fn eval(&self, x: c64) -> Result<Mat<c64>> {
        let mut out = Mat::<c64>::zeros(self.p(), self.m());
        for i in 0..self.p() {
            for j in 0..self.m() {
                out[(i, j)] = self.entries[i][j].eval(x)?;
            }
        }
        Ok(out)
    }
    /// DC gain matrix.
    pub fn dcgain(&self) -> Result<Mat<f64>> {
        let mut out = Mat::<f64>::zeros(self.p(), self.m());
        for i in 0..self.p() {
            for j in 0..self.m() {
                out[(i, j)] = self.entries[i][j].dcgain()?;
            }
        }
        Ok(out)
    }
    /// Numerators as outputs × inputs × coefficients.
    pub fn nums(&self) -> Vec<Vec<Vec<f64>>> {
        self.entries
            .iter()
            .map(|r| r.iter().map(|t| t.num.coeffs().to_vec()).collect())
            .collect()
    }
    /// Denominators as outputs × inputs × coefficients.
    pub fn dens(&self) -> Vec<Vec<Vec<f64>>> {
        self.entries
            .iter()
            .map(|r| r.iter().map(|t| t.den.coeffs().to_vec()).collect())
            .collect()
    }
}
