//! The plant of a run: [`Plant`], one type for a discrete LTI model, a continuous LTI
//! model sampled exactly (ZOH between samples) and a nonlinear ODE ([`ode::Plant`])
//! integrated between samples; and the kernels the sample loop runs it with (run-time
//! sizes, or compile-time sizes for the common small plants).

use super::ode;
use crate::discretize::{Method, c2d};
use crate::error::SimError;
use crate::lti::StateSpace;
use std::borrow::Cow;

/// What a run simulates.
///
/// ```
/// use tiller::linalg::diag;
/// use tiller::lti::{Domain, StateSpace};
/// use tiller::sim::Plant;
/// let g = StateSpace::new(diag(&[-1.0]), diag(&[1.0]), diag(&[1.0]), diag(&[0.0]), Domain::Continuous)?;
/// let p = Plant::sampled(&g, 0.1)?;                  // exact for inputs held between samples
/// assert_eq!((p.ts(), p.dims()), (0.1, (1, 1, 1)));
/// # Ok::<(), tiller::SimError>(())
/// ```
// One Plant is built per run: the size of the LTI variant costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone)]
pub enum Plant<'a> {
    /// A discrete LTI model: x(k+1) = A x(k) + B u(k), y(k) = C x(k) + D u(k), at its Ts.
    /// (A continuous model here is refused by the run: sample it with [`Plant::sampled`].)
    Lti(Cow<'a, StateSpace>),
    /// A continuous plant ẋ = f(x, u), y = h(x), integrated by `integrator` while the
    /// control is held over each period `ts`.
    Nonlinear {
        /// The dynamics.
        ode: &'a dyn ode::Plant,
        /// The controller's sample time.
        ts: f64,
        /// How to integrate between samples.
        integrator: ode::Integrator,
    },
}

impl<'a> From<&'a StateSpace> for Plant<'a> {
    fn from(sys: &'a StateSpace) -> Plant<'a> {
        Plant::Lti(Cow::Borrowed(sys))
    }
}

impl<'a> From<&'a Plant<'_>> for Plant<'a> {
    fn from(p: &'a Plant<'_>) -> Plant<'a> {
        match p {
            Plant::Lti(sys) => Plant::Lti(Cow::Borrowed(sys.as_ref())),
            Plant::Nonlinear {
                ode,
                ts,
                integrator,
            } => Plant::Nonlinear {
                ode: *ode,
                ts: *ts,
                integrator: *integrator,
            },
        }
    }
}

impl std::fmt::Debug for Plant<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (n, m, p) = self.dims();
        match self {
            Plant::Lti(sys) => write!(f, "Plant::Lti({n}x{m}x{p}, {:?})", sys.domain()),
            Plant::Nonlinear { ts, integrator, .. } => write!(
                f,
                "Plant::Nonlinear({n}x{m}x{p}, ts = {ts}, {integrator:?})"
            ),
        }
    }
}

impl<'a> Plant<'a> {
    /// A discrete model, checked to be discrete.
    pub fn discrete(sys: &'a StateSpace) -> Result<Plant<'a>, SimError> {
        if sys.ts().is_none() {
            return Err(SimError::NotDiscrete {
                what: "Plant::discrete",
                hint: "sample a continuous model with Plant::sampled (exact for held inputs)",
            });
        }
        Ok(Plant::Lti(Cow::Borrowed(sys)))
    }

    /// A continuous LTI model sampled at `ts` by ZOH: exact for the piecewise-constant
    /// inputs of a sampled loop (MATLAB's `c2d(sys, ts, 'zoh')`).
    pub fn sampled(sys: &StateSpace, ts: f64) -> Result<Plant<'static>, SimError> {
        if sys.ts().is_some() {
            return Err(SimError::NotContinuous {
                what: "Plant::sampled",
            });
        }
        Ok(Plant::Lti(Cow::Owned(c2d(sys, ts, Method::Zoh)?)))
    }

    /// A nonlinear plant sampled every `ts` (positive and finite).
    pub fn nonlinear(
        ode: &'a dyn ode::Plant,
        ts: f64,
        integrator: ode::Integrator,
    ) -> Result<Plant<'a>, SimError> {
        if !crate::lti::valid_ts(ts) {
            return Err(SimError::BadSampleTime(ts));
        }
        Ok(Plant::Nonlinear {
            ode,
            ts,
            integrator,
        })
    }

    /// (states, inputs, outputs).
    pub fn dims(&self) -> (usize, usize, usize) {
        match self {
            Plant::Lti(s) => (s.n(), s.m(), s.p()),
            Plant::Nonlinear { ode, .. } => (ode.n(), ode.m(), ode.p()),
        }
    }

    /// The sample time of the run (NaN for a continuous LTI model, which a run refuses).
    pub fn ts(&self) -> f64 {
        match self {
            Plant::Lti(s) => s.ts().unwrap_or(f64::NAN),
            Plant::Nonlinear { ts, .. } => *ts,
        }
    }
}

/// A vector of a loop: a `Vec` for run-time sizes, an array for compile-time ones.
pub(super) trait Buf: AsRef<[f64]> + AsMut<[f64]> + Clone {}
impl<T: AsRef<[f64]> + AsMut<[f64]> + Clone> Buf for T {}

/// The plant's side of a discrete loop: its state, input and output vectors and the
/// products y = C x and x(k+1) = A x + B v. Two forms, run-time sizes ([`DynPlant`]) and
/// compile-time sizes ([`FixedPlant`]), so one sample loop serves both and the second
/// unrolls completely.
pub(super) trait PlantKernel {
    type X: Buf;
    type U: Buf;
    type Y: Buf;
    fn zeros(&self) -> (Self::X, Self::U, Self::Y);
    /// y ← C x (once per sample: a delayed plant's output line moves on).
    fn output(&mut self, x: &Self::X, y: &mut Self::Y);
    /// xn ← A x + B v, summed as one product [A | B] [x; v].
    fn advance(&mut self, x: &Self::X, v: &Self::U, xn: &mut Self::X);
}

/// [A | B] and C column-major with run-time sizes.
pub(super) struct DynPlant {
    ab: Vec<f64>,
    c: Vec<f64>,
    /// [x; v] for the product.
    z: Vec<f64>,
    dims: (usize, usize, usize),
}

impl DynPlant {
    pub(super) fn new(plant: &StateSpace) -> DynPlant {
        let mut ab = col_major(plant.a());
        ab.extend(col_major(plant.b()));
        DynPlant {
            ab,
            c: col_major(plant.c()),
            z: vec![0.0; plant.n() + plant.m()],
            dims: (plant.n(), plant.m(), plant.p()),
        }
    }
}

impl PlantKernel for DynPlant {
    type X = Vec<f64>;
    type U = Vec<f64>;
    type Y = Vec<f64>;
    fn zeros(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (n, m, p) = self.dims;
        (vec![0.0; n], vec![0.0; m], vec![0.0; p])
    }
    #[inline(always)]
    fn output(&mut self, x: &Vec<f64>, y: &mut Vec<f64>) {
        tiller_core::gemv_inline(&self.c, x, y, false);
    }
    #[inline(always)]
    fn advance(&mut self, x: &Vec<f64>, v: &Vec<f64>, xn: &mut Vec<f64>) {
        let (zx, zv) = self.z.split_at_mut(x.len());
        zx.copy_from_slice(x);
        zv.copy_from_slice(v);
        tiller_core::gemv_inline(&self.ab, &self.z, xn, false);
    }
}

/// A, B, C as arrays of columns, N states, M inputs, P outputs.
pub(super) struct FixedPlant<const N: usize, const M: usize, const P: usize> {
    a: [[f64; N]; N],
    b: [[f64; N]; M],
    c: [[f64; P]; N],
}

impl<const N: usize, const M: usize, const P: usize> FixedPlant<N, M, P> {
    /// None when the plant is not N × M × P.
    pub(super) fn new(plant: &StateSpace) -> Option<Self> {
        if (plant.n(), plant.m(), plant.p()) != (N, M, P) {
            return None;
        }
        fn cols<const H: usize, const W: usize>(m: faer::MatRef<f64>) -> [[f64; H]; W] {
            core::array::from_fn(|j| core::array::from_fn(|i| m[(i, j)]))
        }
        Some(FixedPlant {
            a: cols(plant.a()),
            b: cols(plant.b()),
            c: cols(plant.c()),
        })
    }

    /// A x + B v with G accumulator sets.
    #[inline(always)]
    fn sum<const G: usize>(&self, x: &[f64; N], v: &[f64; M]) -> [f64; N] {
        let mut c = tiller_core::Columns::<f64, N, G>::new();
        c.add(&self.a, x);
        c.add(&self.b, v);
        c.finish()
    }
}

impl<const N: usize, const M: usize, const P: usize> PlantKernel for FixedPlant<N, M, P> {
    type X = [f64; N];
    type U = [f64; M];
    type Y = [f64; P];
    fn zeros(&self) -> ([f64; N], [f64; M], [f64; P]) {
        ([0.0; N], [0.0; M], [0.0; P])
    }
    #[inline(always)]
    fn output(&mut self, x: &[f64; N], y: &mut [f64; P]) {
        tiller_core::gemv_fixed(&self.c, x, y, false);
    }
    #[inline(always)]
    fn advance(&mut self, x: &[f64; N], v: &[f64; M], xn: &mut [f64; N]) {
        // gemv's accumulator sets for N rows (4 up to 4 rows, else 2): the order of
        // DynPlant's product, so both kernels give the same numbers for N <= 16.
        *xn = if N <= 4 {
            self.sum::<4>(x, v)
        } else {
            self.sum::<2>(x, v)
        };
        // Columns starts a sum from its first product, gemv from +0, so an exact zero may
        // come out as −0 here; the loop's flush of subnormals maps it to +0, as gemv's.
    }
}

/// One delay line per channel (the plant's input or output delays): [`DelayLines::shift`]
/// replaces each value by the one given d samples before (zero before the run), O(1)
/// per sample. A line is never longer than the run: a delay past its end only ever
/// returns the initial zeros.
pub(crate) struct DelayLines {
    lines: Vec<(Vec<f64>, usize)>,
}

impl DelayLines {
    /// Lines for `delays` (whole samples) over a run of `horizon` samples.
    pub(crate) fn new(delays: &[f64], horizon: usize) -> DelayLines {
        DelayLines {
            lines: delays
                .iter()
                .map(|&d| (vec![0.0; (d as usize).min(horizon)], 0))
                .collect(),
        }
    }

    /// v[j] ← the value v[j] had d_j calls ago; the new value is kept.
    #[inline(always)]
    pub(crate) fn shift(&mut self, v: &mut [f64]) {
        for ((buf, pos), x) in self.lines.iter_mut().zip(v.iter_mut()) {
            if buf.is_empty() {
                continue;
            }
            core::mem::swap(&mut buf[*pos], x);
            *pos = if *pos + 1 == buf.len() { 0 } else { *pos + 1 };
        }
    }
}

/// [`DynPlant`] behind the plant's input and output delay lines: A, B, C act on the
/// rational part, the inputs reach it d samples late and its outputs leave d samples
/// late.
pub(super) struct Delayed {
    inner: DynPlant,
    input: DelayLines,
    output: DelayLines,
    v: Vec<f64>,
}

impl Delayed {
    pub(super) fn new(plant: &StateSpace, horizon: usize) -> Delayed {
        Delayed {
            inner: DynPlant::new(plant),
            input: DelayLines::new(plant.input_delay(), horizon),
            output: DelayLines::new(plant.output_delay(), horizon),
            v: vec![0.0; plant.m()],
        }
    }
}

impl PlantKernel for Delayed {
    type X = Vec<f64>;
    type U = Vec<f64>;
    type Y = Vec<f64>;
    fn zeros(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        self.inner.zeros()
    }
    #[inline(always)]
    fn output(&mut self, x: &Vec<f64>, y: &mut Vec<f64>) {
        self.inner.output(x, y);
        self.output.shift(y);
    }
    #[inline(always)]
    fn advance(&mut self, x: &Vec<f64>, v: &Vec<f64>, xn: &mut Vec<f64>) {
        self.v.copy_from_slice(v);
        self.input.shift(&mut self.v);
        self.inner.advance(x, &self.v, xn);
    }
}

/// The entries of M column by column.
pub(super) fn col_major(m: faer::MatRef<f64>) -> Vec<f64> {
    (0..m.ncols())
        .flat_map(|j| (0..m.nrows()).map(move |i| m[(i, j)]))
        .collect()
}
