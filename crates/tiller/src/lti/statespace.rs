//! The state-space model.

use super::Domain;
use crate::c64;
use crate::error::{ModelError, Result};
use crate::linalg;
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};
use std::sync::Arc;

/// A state-space model  x' = A x + B u,  y = C x + D u  (x' is dx/dt or x(k+1)).
///
/// Shapes and finiteness are validated once at construction; every method may then trust
/// the model. State, input and output names are carried through operations
/// (`x1…`, `u1…`, `y1…` when none are given).
///
/// ```
/// use tiller::lti::{Domain, StateSpace};
/// use tiller::linalg::from_rows;
/// let sys = StateSpace::new(
///     from_rows(&[vec![0.9]]).unwrap(), from_rows(&[vec![0.1]]).unwrap(),
///     from_rows(&[vec![1.0]]).unwrap(), from_rows(&[vec![0.0]]).unwrap(),
///     Domain::discrete(0.1).unwrap(),
/// ).unwrap();
/// let k = sys.dcgain().unwrap();
/// assert!((k[(0, 0)] - 1.0).abs() < 1e-14);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace {
    a: Mat<f64>,
    b: Mat<f64>,
    c: Mat<f64>,
    d: Mat<f64>,
    domain: Domain,
    // Shared: discretisation and conversions copy names unchanged, and a 64-state model
    // would otherwise clone 64 strings per c2d.
    state_names: Arc<[String]>,
    input_names: Arc<[String]>,
    output_names: Arc<[String]>,
    // MATLAB's InputDelay/OutputDelay: seconds (continuous) or whole samples (discrete).
    input_delay: Arc<[f64]>,
    output_delay: Arc<[f64]>,
}

fn check_finite(name: &'static str, m: MatRef<f64>) -> Result<()> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let v = m[(i, j)];
            if !v.is_finite() {
                return Err(ModelError::NotFinite {
                    name,
                    row: i,
                    col: j,
                    value: v,
                });
            }
        }
    }
    Ok(())
}

fn check_shape(
    name: &'static str,
    m: MatRef<f64>,
    rows: usize,
    cols: usize,
    what: &str,
) -> Result<()> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(ModelError::Shape {
            name,
            expected: format!("{rows}x{cols} ({what})"),
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    Ok(())
}

pub(crate) fn default_names(prefix: &str, k: usize) -> Vec<String> {
    (1..=k).map(|i| format!("{prefix}{i}")).collect()
}

/// Checks A, B, C, D for consistent shapes and finite entries.
fn validate(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, d: &Mat<f64>, domain: Domain) -> Result<()> {
    domain.validate()?;
    let n = a.nrows();
    check_shape("A", a.as_ref(), n, n, "square")?;
    let m = b.ncols();
    check_shape("B", b.as_ref(), n, m, "n x m")?;
    let p = c.nrows();
    check_shape("C", c.as_ref(), p, n, "p x n")?;
    check_shape("D", d.as_ref(), p, m, "p x m")?;
    for (name, mat) in [("A", a), ("B", b), ("C", c), ("D", d)] {
        check_finite(name, mat.as_ref())?;
    }
    Ok(())
}

impl StateSpace {
    /// A validated model: A is n×n, B n×m, C p×n, D p×m, all finite; a discrete domain
    /// needs a positive finite sample time.
    pub fn new(a: Mat<f64>, b: Mat<f64>, c: Mat<f64>, d: Mat<f64>, domain: Domain) -> Result<Self> {
        validate(&a, &b, &c, &d, domain)?;
        let (n, m, p) = (a.nrows(), b.ncols(), c.nrows());
        Ok(StateSpace {
            a,
            b,
            c,
            d,
            domain,
            state_names: default_names("x", n).into(),
            input_names: default_names("u", m).into(),
            output_names: default_names("y", p).into(),
            input_delay: vec![0.0; m].into(),
            output_delay: vec![0.0; p].into(),
        })
    }

    /// A static gain y = D u (no states).
    pub fn gain(d: Mat<f64>, domain: Domain) -> Result<Self> {
        let (p, m) = (d.nrows(), d.ncols());
        Self::new(
            Mat::zeros(0, 0),
            Mat::zeros(0, m),
            Mat::zeros(p, 0),
            d,
            domain,
        )
    }

    /// The same model with the given names; each list must match its dimension.
    pub fn with_names(
        mut self,
        states: Option<Vec<String>>,
        inputs: Option<Vec<String>>,
        outputs: Option<Vec<String>>,
    ) -> Result<Self> {
        let (n, m, p) = (self.n(), self.m(), self.p());
        for (what, names, k, slot) in [
            ("state_names", states, n, &mut self.state_names),
            ("input_names", inputs, m, &mut self.input_names),
            ("output_names", outputs, p, &mut self.output_names),
        ] {
            if let Some(names) = names {
                if names.len() != k {
                    return Err(ModelError::Names {
                        what,
                        got: names.len(),
                        expected: k,
                    });
                }
                *slot = names.into();
            }
        }
        Ok(self)
    }

    pub(crate) fn set_names_unchecked(
        &mut self,
        states: Vec<String>,
        inputs: Vec<String>,
        outputs: Vec<String>,
    ) {
        debug_assert!(
            states.len() == self.n() && inputs.len() == self.m() && outputs.len() == self.p()
        );
        self.state_names = states.into();
        self.input_names = inputs.into();
        self.output_names = outputs.into();
    }

    /// State matrix A.
    pub fn a(&self) -> MatRef<'_, f64> {
        self.a.as_ref()
    }
    /// Input matrix B.
    pub fn b(&self) -> MatRef<'_, f64> {
        self.b.as_ref()
    }
    /// Output matrix C.
    pub fn c(&self) -> MatRef<'_, f64> {
        self.c.as_ref()
    }
    /// Feedthrough matrix D.
    pub fn d(&self) -> MatRef<'_, f64> {
        self.d.as_ref()
    }
    /// Time domain.
    pub fn domain(&self) -> Domain {
        self.domain
    }
    /// Sample time (`None` when continuous).
    pub fn ts(&self) -> Option<f64> {
        self.domain.ts()
    }
    /// Number of states.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }
    /// Number of inputs.
    pub fn m(&self) -> usize {
        self.b.ncols()
    }
    /// Number of outputs.
    pub fn p(&self) -> usize {
        self.c.nrows()
    }
    /// State names.
    pub fn state_names(&self) -> &[String] {
        &self.state_names
    }
    /// Input names.
    pub fn input_names(&self) -> &[String] {
        &self.input_names
    }
    /// Output names.
    pub fn output_names(&self) -> &[String] {
        &self.output_names
    }

    /// Input delays (MATLAB's `InputDelay`), one per input: seconds for a continuous
    /// model, whole samples for a discrete one; input j acts as u_j(t − τ_j).
    pub fn input_delay(&self) -> &[f64] {
        &self.input_delay
    }

    /// Output delays (MATLAB's `OutputDelay`), one per output, in the same units.
    pub fn output_delay(&self) -> &[f64] {
        &self.output_delay
    }

    /// True when any input or output delay is not zero. A, B, C, D are then the model's
    /// rational part: poles, zeros, DC gain and ranks are those of the rational part,
    /// which the delays do not change (a delay is an all-pass of unit gain).
    pub fn has_delay(&self) -> bool {
        self.input_delay
            .iter()
            .chain(self.output_delay.iter())
            .any(|&d| d != 0.0)
    }

    /// The delay of each channel, output i from input j: `output_delay[i] + input_delay[j]`
    /// (MATLAB's total `ioDelay` of a state-space model).
    pub fn io_delay(&self) -> Mat<f64> {
        Mat::from_fn(self.p(), self.m(), |i, j| {
            self.output_delay[i] + self.input_delay[j]
        })
    }

    /// The same model with input delays `input` (m entries) and output delays `output`
    /// (p entries); `None` keeps the current ones. Each must be finite and ≥ 0, and a
    /// whole number of samples for a discrete model (the fractional part of a sampled
    /// continuous delay belongs to the rational part: see [`crate::discretize::c2d`]).
    ///
    /// ```
    /// use tiller::lti::{Domain, StateSpace};
    /// use tiller::linalg::diag;
    /// let g = StateSpace::new(diag(&[0.9]), diag(&[0.1]), diag(&[1.0]), diag(&[0.0]), Domain::Discrete(0.1))?
    ///     .with_delays(Some(vec![3.0]), None)?;
    /// assert_eq!(g.input_delay(), &[3.0]);
    /// assert!((g.dcgain()?[(0, 0)] - 1.0).abs() < 1e-14); // the rational part's
    /// assert!(g.clone().with_delays(Some(vec![2.5]), None).is_err()); // not whole samples
    /// # Ok::<(), tiller::ModelError>(())
    /// ```
    pub fn with_delays(
        mut self,
        input: Option<Vec<f64>>,
        output: Option<Vec<f64>>,
    ) -> Result<Self> {
        let discrete = self.domain.is_discrete();
        for (what, given, want, channels, slot) in [
            (
                "input_delay",
                input,
                self.b.ncols(),
                "inputs",
                &mut self.input_delay,
            ),
            (
                "output_delay",
                output,
                self.c.nrows(),
                "outputs",
                &mut self.output_delay,
            ),
        ] {
            let Some(v) = given else { continue };
            if v.len() != want {
                return Err(ModelError::DelayCount {
                    what,
                    got: v.len(),
                    want,
                    channels,
                });
            }
            for (index, &value) in v.iter().enumerate() {
                let why = if !value.is_finite() || value < 0.0 {
                    Some("a delay must be finite and >= 0")
                } else if discrete && value.fract() != 0.0 {
                    Some("a discrete model's delay is a whole number of samples")
                } else {
                    None
                };
                if let Some(why) = why {
                    return Err(ModelError::BadDelay {
                        what,
                        index,
                        value,
                        why,
                    });
                }
            }
            *slot = v.into();
        }
        Ok(self)
    }

    /// The same model with the channel delays `io` (p × m, MATLAB's `ioDelay`), which must
    /// split as `io[i][j] = output[i] + input[j]` to be input and output delays: each
    /// input takes the smallest delay of its column, each output the rest. A matrix that
    /// does not split would need internal delays and is refused, naming the entry.
    ///
    /// ```
    /// use tiller::lti::{Domain, StateSpace};
    /// use tiller::linalg::diag;
    /// let g = StateSpace::new(diag(&[-1.0, -2.0]), diag(&[1.0, 1.0]), tiller::Mat::from_fn(2, 2, |_, _| 1.0), diag(&[0.0, 0.0]), Domain::Continuous)?;
    /// let io = tiller::Mat::from_fn(2, 2, |i, j| [[0.5, 0.7], [1.5, 1.7]][i][j]);
    /// let d = g.clone().with_io_delay(io.as_ref())?;
    /// assert_eq!((d.input_delay(), d.output_delay()), (&[0.5, 0.7][..], &[0.0, 1.0][..]));
    /// assert!(g.with_io_delay(diag(&[1.0, 1.0]).as_ref()).is_err()); // needs internal delays
    /// # Ok::<(), tiller::ModelError>(())
    /// ```
    pub fn with_io_delay(self, io: MatRef<f64>) -> Result<Self> {
        let (p, m) = (self.p(), self.m());
        self.check_io_shape(io)?;
        let input: Vec<f64> = (0..m)
            .map(|j| (0..p).map(|i| io[(i, j)]).fold(f64::INFINITY, f64::min))
            .collect();
        let output: Vec<f64> = (0..p).map(|i| io[(i, 0)] - input[0]).collect();
        for i in 0..p {
            for j in 0..m {
                let want = output[i] + input[j];
                if (io[(i, j)] - want).abs() > 1e-12 * io[(i, j)].abs().max(1.0) {
                    return Err(ModelError::DelayNotRepresentable {
                        what: "ioDelay",
                        why: format!(
                            "entry ({i}, {j}) = {} does not split into output delay {} + input delay {}: the matrix would need internal delays (give input_delay/output_delay, turn the delays into states with absorb_io_delay, or approximate them with pade)",
                            io[(i, j)],
                            output[i],
                            input[j]
                        ),
                    });
                }
            }
        }
        self.with_delays(Some(input), Some(output))
    }

    /// An ioDelay matrix must be p × m (outputs × inputs).
    pub(crate) fn check_io_shape(&self, io: MatRef<f64>) -> Result<()> {
        let (p, m) = (self.p(), self.m());
        if io.nrows() != p || io.ncols() != m {
            return Err(ModelError::Shape {
                name: "ioDelay",
                expected: format!("{p}x{m} (outputs x inputs)"),
                rows: io.nrows(),
                cols: io.ncols(),
            });
        }
        Ok(())
    }

    /// The rational part alone: the same A, B, C, D and names, no delays.
    pub fn without_delays(&self) -> StateSpace {
        let mut s = self.clone();
        s.input_delay = vec![0.0; self.m()].into();
        s.output_delay = vec![0.0; self.p()].into();
        s
    }

    /// Copies `other`'s delays (same channels): for operations that keep the inputs and
    /// outputs (a minimal realisation, a change of state coordinates).
    pub(crate) fn keep_delays_of(mut self, other: &StateSpace) -> StateSpace {
        debug_assert!(self.m() == other.m() && self.p() == other.p());
        self.input_delay = other.input_delay.clone();
        self.output_delay = other.output_delay.clone();
        self
    }

    /// The same dynamics in another domain (used by discretisation), names kept.
    pub(crate) fn rebuild(
        &self,
        a: Mat<f64>,
        b: Mat<f64>,
        c: Mat<f64>,
        d: Mat<f64>,
        domain: Domain,
    ) -> Result<Self> {
        validate(&a, &b, &c, &d, domain)?;
        // Names are kept where the dimension is unchanged.
        let keep = |old: &Arc<[String]>, prefix: &str, k: usize| -> Arc<[String]> {
            if old.len() == k {
                old.clone()
            } else {
                default_names(prefix, k).into()
            }
        };
        // Delays are not kept: their units change with the domain, so each operation
        // states what becomes of them.
        Ok(StateSpace {
            state_names: keep(&self.state_names, "x", a.nrows()),
            input_names: keep(&self.input_names, "u", b.ncols()),
            output_names: keep(&self.output_names, "y", c.nrows()),
            input_delay: vec![0.0; b.ncols()].into(),
            output_delay: vec![0.0; c.nrows()].into(),
            a,
            b,
            c,
            d,
            domain,
        })
    }

    /// Poles: the eigenvalues of A, sorted by real then imaginary part.
    pub fn poles(&self) -> Result<Vec<c64>> {
        let mut p = linalg::eigenvalues(self.a.as_ref())?;
        linalg::sort_complex(&mut p);
        Ok(p)
    }

    /// True when every pole is strictly inside the stability region
    /// (open left half-plane, or open unit disc).
    pub fn is_stable(&self) -> Result<bool> {
        Ok(self.poles()?.iter().all(|&z| self.domain.is_stable_pole(z)))
    }

    /// The frequency response C (xI − A)⁻¹ B + D at a complex point x (s or z);
    /// an error when x is a pole.
    pub fn eval(&self, x: c64) -> Result<Mat<c64>> {
        let n = self.n();
        let mut xa = Mat::<c64>::from_fn(n, n, |i, j| c64::new(-self.a[(i, j)], 0.0));
        for i in 0..n {
            xa[(i, i)] += x;
        }
        let d = linalg::to_complex(self.d.as_ref());
        if n == 0 {
            return Ok(d);
        }
        let lu = xa.partial_piv_lu();
        let sol = lu.solve(linalg::to_complex(self.b.as_ref()));
        let ok = (0..sol.ncols())
            .all(|j| (0..n).all(|i| sol[(i, j)].re.is_finite() && sol[(i, j)].im.is_finite()));
        // A pole at x makes xI − A singular; check the conditioning, not just finiteness.
        let rc = {
            let inv = lu.solve(Mat::<c64>::identity(n, n));
            let n1 = |m: &Mat<c64>| {
                (0..m.ncols())
                    .map(|j| (0..m.nrows()).map(|i| m[(i, j)].norm()).sum::<f64>())
                    .fold(0.0, f64::max)
            };
            1.0 / (n1(&xa) * n1(&inv))
        };
        if !ok || !rc.is_finite() || rc < 1e3 * f64::EPSILON {
            return Err(ModelError::Singular(format!(
                "{} = {} is a pole of the model",
                self.domain.var(),
                fmt_complex(x)
            )));
        }
        Ok(&linalg::to_complex(self.c.as_ref()) * &sol + &d)
    }

    /// DC gain: G(0) for continuous models, G(1) for discrete ones. An error names the
    /// pole that sits at that point.
    pub fn dcgain(&self) -> Result<Mat<f64>> {
        let x = self.domain.dc_point();
        let g = self.eval(x).map_err(|_| {
            ModelError::Singular(format!(
                "the DC gain is infinite: the model has a pole at {} = {}",
                self.domain.var(),
                x.re
            ))
        })?;
        Ok(Mat::from_fn(g.nrows(), g.ncols(), |i, j| g[(i, j)].re))
    }

    /// The normal rank of the transfer matrix: its rank at generic points (the largest
    /// over three fixed points off the real axis, scaled to the poles), with a relative
    /// tolerance of 1e-9 on the singular values. A square model with normal rank below
    /// m has no isolated zeros.
    ///
    /// ```
    /// use tiller::lti::{Domain, StateSpace};
    /// use tiller::linalg::diag;
    /// // B has a zero column: the second input does nothing.
    /// let b = tiller::Mat::from_fn(2, 2, |i, j| if i == 0 && j == 0 { 1.0 } else { 0.0 });
    /// let g = StateSpace::new(diag(&[-1.0, -2.0]), b, diag(&[1.0, 1.0]), diag(&[0.0, 0.0]), Domain::Continuous)?;
    /// assert_eq!(g.normal_rank()?, 1);
    /// # Ok::<(), tiller::ModelError>(())
    /// ```
    pub fn normal_rank(&self) -> Result<usize> {
        let radius = self
            .poles()?
            .iter()
            .map(|z| z.norm())
            .fold(1.0f64, f64::max);
        let mut rank = 0;
        for (re, im) in [(0.3127, 1.4431), (-0.5813, 0.6938), (1.2467, -2.7291)] {
            // Points off the real axis, far from any pole only by accident of the
            // model: one that hits a pole is skipped.
            let Ok(g) = self.eval(c64::new(re * radius, im * radius)) else {
                continue;
            };
            let sv = g.singular_values().map_err(|e| {
                ModelError::Numerical(format!("SVD of G at a generic point failed: {e:?}"))
            })?;
            let top = sv.iter().copied().fold(0.0f64, f64::max);
            rank = rank.max(sv.iter().filter(|&&s| s > 1e-9 * top && s > 0.0).count());
        }
        Ok(rank)
    }

    /// Transmission zeros of a minimal realisation, for square systems (m = p). A SISO
    /// model's are the eigenvalues of its zero dynamics (exact rank decisions on the Markov
    /// parameters, so a long delay chain's infinite zeros stay infinite); a MIMO model's
    /// by Emami-Naeini and Van Dooren's reduction of the system matrix
    /// [[A − λI, B], [C, D]] to one with D square and invertible, the eigenvalues of
    /// A − BD⁻¹C of the reduced system. See `lti/zeros.rs`.
    pub fn zeros(&self) -> Result<Vec<c64>> {
        if self.m() != self.p() {
            return Err(ModelError::NotSquare {
                what: "transmission zeros",
                inputs: self.m(),
                outputs: self.p(),
            });
        }
        let sys = super::minreal(self, None)?;
        if sys.n() == 0 {
            return Ok(vec![]);
        }
        let found = if sys.m() == 1 {
            super::zeros::siso_zeros(&sys)?
        } else {
            super::zeros::pencil_zeros(&sys)?
        };
        let Some(mut z) = found else {
            return Err(ModelError::RankDeficient {
                rank: self.normal_rank()?,
                size: self.m(),
                var: self.domain.var(),
            });
        };
        linalg::sort_complex(&mut z);
        Ok(z)
    }
}

/// Formats a complex number compactly (parts as [`Short`]).
pub fn fmt_complex(z: c64) -> String {
    if z.im == 0.0 {
        Short(z.re).to_string()
    } else {
        let sign = if z.im.is_sign_negative() { '-' } else { '+' };
        format!("{}{sign}{}i", Short(z.re), Short(z.im.abs()))
    }
}

/// A real number in messages: the shortest digits that round-trip, in exponent form
/// when it is tiny or huge (1e-300, not 300 zeros; 1e20, not 21 digits).
///
/// ```
/// use tiller::lti::Short;
/// assert_eq!(Short(1e-300).to_string(), "1e-300");
/// assert_eq!(Short(0.25).to_string(), "0.25");
/// assert_eq!(Short(-3.0e20).to_string(), "-3e20");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Short(pub f64);

impl std::fmt::Display for Short {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (x, ax) = (self.0, self.0.abs());
        if x != 0.0 && x.is_finite() && !(1e-5..1e16).contains(&ax) {
            write!(f, "{x:e}")
        } else {
            write!(f, "{x}")
        }
    }
}
