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
    /// `self / other`; an error when `other` is identically zero.
    ///
    /// ```
    /// use tiller::lti::{Domain, Tf};
    /// let a = Tf::new(&[1.0], &[1.0, 1.0], Domain::Continuous)?;
    /// let q = a.div(&a)?.minreal(None)?;
    /// assert!((q.dcgain()? - 1.0).abs() < 1e-15 && q.den().degree() == 0);
    /// # Ok::<(), tiller::ModelError>(())
    /// ```
    pub fn div(&self, other: &Tf) -> Result<Tf> {
        self.domain.check_same(&other.domain)?;
        if other.num.is_zero() {
            return Err(ModelError::Singular(
                "division by a transfer function that is identically zero".into(),
            ));
        }
        Tf::from_polys(
            self.num.mul(&other.den),
            self.den.mul(&other.num),
            self.domain,
        )
    }

    /// `k · self`.
    pub fn scale(&self, k: f64) -> Tf {
        Tf {
            num: self.num.scale(k),
            den: self.den.clone(),
            domain: self.domain,
        }
    }

    /// The transfer function with every pole that is also a zero cancelled (MATLAB's
    /// `minreal` on a transfer function). A pole p cancels when the numerator vanishes
    /// there to roundoff, |N(p)| ≤ tol·Σ|n_k||p|^k (tol defaulting to √eps, MATLAB's),
    /// and N is then deflated by (x − p), or by the real quadratic of a complex pair.
    /// Testing the residual rather than the distance between roots keeps the test sound
    /// where roots are ill-conditioned (a difference of products whose exact result is low
    /// order). The result has a monic denominator; a zero numerator becomes 0/1.
    ///
    /// ```
    /// use tiller::lti::{Domain, Tf};
    /// // (s + 1)(s + 2)/((s + 1)(s + 3)) = (s + 2)/(s + 3).
    /// let g = Tf::new(&[1.0, 3.0, 2.0], &[1.0, 4.0, 3.0], Domain::Continuous)?.minreal(None)?;
    /// assert_eq!((g.num().coeffs().len(), g.den().coeffs().len()), (2, 2));
    /// assert!((g.num().coeffs()[1] - 2.0).abs() < 1e-12 && (g.den().coeffs()[1] - 3.0).abs() < 1e-12);
    /// # Ok::<(), tiller::ModelError>(())
    /// ```
    pub fn minreal(&self, tol: Option<f64>) -> Result<Tf> {
        let tol = tol.unwrap_or(f64::EPSILON.sqrt());
        let lead_d = self.den.coeffs()[0];
        if self.num.is_zero() {
            return Tf::from_polys(Poly::constant(0.0), Poly::constant(1.0), self.domain);
        }
        let mut num: Vec<f64> = self.num.coeffs().iter().map(|c| c / lead_d).collect();
        let mut poles = self.den.roots()?;
        let mut kept = Vec::with_capacity(poles.len());
        // Complex poles are visited once per conjugate pair (the upper one). A pair whose
        // imaginary part is within 1e-6 of its modulus is a double real pole split by
        // roundoff (the companion matrix splits a double root by about √eps): it is
        // visited as two real poles, so a numerator with that root once cancels one.
        let mut list = Vec::with_capacity(poles.len());
        for p in poles.drain(..) {
            if p.im.abs() <= 1e-6 * p.norm() {
                if p.im >= 0.0 {
                    let r = c64::new(p.re, 0.0);
                    list.push(r);
                    if p.im != 0.0 {
                        list.push(r);
                    }
                }
            } else if p.im > 0.0 {
                list.push(p);
            }
        }
        for p in list {
            let n = Poly::from_vec(num.clone());
            let scale: f64 = n
                .coeffs()
                .iter()
                .rev()
                .enumerate()
                .map(|(k, c)| c.abs() * p.norm().powi(k as i32))
                .sum();
            let complex = p.im != 0.0;
            if n.degree() >= if complex { 2 } else { 1 } && n.eval(p).norm() <= tol * scale {
                num = if complex {
                    deflate2(&num, -2.0 * p.re, p.norm_sqr())
                } else {
                    deflate1(&num, p.re)
                };
            } else {
                kept.push(p);
                if complex {
                    kept.push(p.conj());
                }
            }
        }
        Tf::from_polys(Poly::from_vec(num), Poly::from_roots(&kept), self.domain)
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

/// The quotient of c (descending) by (x − r), remainder dropped.
fn deflate1(c: &[f64], r: f64) -> Vec<f64> {
    let mut q = Vec::with_capacity(c.len() - 1);
    let mut acc = 0.0;
    for &x in &c[..c.len() - 1] {
        acc = acc * r + x;
        q.push(acc);
    }
    q
}

/// The quotient of c (descending) by x² + b x + k, remainder dropped.
fn deflate2(c: &[f64], b: f64, k: f64) -> Vec<f64> {
    let n = c.len() - 2;
    let mut q = vec![0.0; n];
    for i in 0..n {
        let mut v = c[i];
        if i >= 1 {
            v -= b * q[i - 1];
        }
        if i >= 2 {
            v -= k * q[i - 2];
        }
        q[i] = v;
    }
    q
}
