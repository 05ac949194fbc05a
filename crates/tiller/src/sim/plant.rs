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
    /// [x[..head]; v; x[head..]] for the product.
    z: Vec<f64>,
    /// The states summed before the inputs (all but a delayed plant's input memories).
    head: usize,
    dims: (usize, usize, usize),
}

impl DynPlant {
    pub(super) fn new(plant: &StateSpace) -> DynPlant {
        DynPlant::with_head(plant, plant.n())
    }

    /// The product [A | B] [x; v] with the columns of the states from `head` on summed
    /// after B's (see [`input_memories`]).
    fn with_head(plant: &StateSpace, head: usize) -> DynPlant {
        DynPlant {
            ab: product_cols(plant.a(), plant.b(), head),
            c: col_major(plant.c()),
            z: vec![0.0; plant.n() + plant.m()],
            head,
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
        let (h, n) = (self.head, x.len());
        let (zx, zv) = self.z.split_at_mut(h);
        zx.copy_from_slice(&x[..h]);
        if h == n {
            zv.copy_from_slice(v);
        } else {
            let (zv, zt) = zv.split_at_mut(v.len());
            zv.copy_from_slice(v);
            zt.copy_from_slice(&x[h..]);
        }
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
            inner: DynPlant::with_head(plant, plant.n() - input_memories(plant)),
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

/// How many of the last states only remember an input (a zero row of A, a row of B that
/// is a unit vector): the fraction states of a delay sampled exactly by `c2d`, x_f(k + 1)
/// = u'(k). A delayed plant's product sums their columns after B's, so a row reads
/// Φ x + Γ₀ u'(k) + Γ₁ u'(k − 1) in that order, as the sampled delay is written
/// (Åström and Wittenmark, *Computer-Controlled Systems*, §2.3). The order is a choice
/// (either is exact to the last bit in exact arithmetic); this one gives the bench's
/// FOPDT example the trajectory, bit for bit, that its 114-state realisation gave before
/// delays were attributes.
pub(super) fn input_memories(plant: &StateSpace) -> usize {
    let (a, b) = (plant.a(), plant.b());
    let memory = |i: usize| {
        (0..a.ncols()).all(|k| a[(i, k)] == 0.0)
            && (0..b.ncols()).filter(|&j| b[(i, j)] != 0.0).count() == 1
            && (0..b.ncols()).any(|j| b[(i, j)] == 1.0)
    };
    (0..plant.n()).rev().take_while(|&i| memory(i)).count()
}

/// [M₁[:, ..head] | M₂ | M₁[:, head..]] column-major: the product of [M₁ | M₂] with
/// [x[..head]; v; x[head..]].
pub(super) fn product_cols(m1: faer::MatRef<f64>, m2: faer::MatRef<f64>, head: usize) -> Vec<f64> {
    let mut out = col_major(m1.subcols(0, head));
    out.extend(col_major(m2));
    out.extend(col_major(m1.subcols(head, m1.ncols() - head)));
    out
}

/// The entries of M column by column.
pub(super) fn col_major(m: faer::MatRef<f64>) -> Vec<f64> {
    (0..m.ncols())
        .flat_map(|j| (0..m.nrows()).map(move |i| m[(i, j)]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::Domain;
    use faer::Mat;

    fn ss(a: &[&[f64]], b: &[&[f64]]) -> StateSpace {
        let m = |r: &[&[f64]]| Mat::from_fn(r.len(), r[0].len(), |i, j| r[i][j]);
        let n = a.len();
        StateSpace::new(
            m(a),
            m(b),
            Mat::from_fn(1, n, |_, j| (j + 1) as f64),
            Mat::zeros(1, b[0].len()),
            Domain::Discrete(0.1),
        )
        .unwrap()
    }

    #[test]
    fn input_memories_are_the_trailing_states_that_only_hold_an_input() {
        // c2d's fraction states: a zero row of A and a unit row of B, at the end.
        let g = ss(
            &[&[0.9, 0.2, 0.1], &[0.0, 0.0, 0.0], &[0.0, 0.0, 0.0]],
            &[&[0.5, 0.3], &[1.0, 0.0], &[0.0, 1.0]],
        );
        assert_eq!(input_memories(&g), 2);
        // A row of B that is not a unit vector (or a state before an ordinary one) is not.
        let g = ss(&[&[0.9, 0.2], &[0.0, 0.0]], &[&[0.5], &[2.0]]);
        assert_eq!(input_memories(&g), 0);
        let g = ss(&[&[0.0, 0.0], &[0.1, 0.9]], &[&[1.0], &[0.5]]);
        assert_eq!(input_memories(&g), 0);
        let g = ss(&[&[0.9, 0.2], &[0.0, 0.0]], &[&[0.5, 0.0], &[1.0, 1.0]]);
        assert_eq!(input_memories(&g), 0);
    }

    #[test]
    fn the_product_sums_the_memories_after_the_inputs() {
        let m = Mat::from_fn(2, 3, |i, j| (10 * i + j) as f64);
        let b = Mat::from_fn(2, 1, |i, _| 100.0 + i as f64);
        assert_eq!(
            product_cols(m.as_ref(), b.as_ref(), 1),
            vec![0.0, 10.0, 100.0, 101.0, 1.0, 11.0, 2.0, 12.0]
        );
        assert_eq!(
            product_cols(m.as_ref(), b.as_ref(), 3),
            vec![0.0, 10.0, 1.0, 11.0, 2.0, 12.0, 100.0, 101.0]
        );
        // The kernel fills z to match: [x[..h]; v; x[h..]].
        let g = ss(&[&[0.5, 0.25], &[0.0, 0.0]], &[&[2.0], &[1.0]]);
        let mut k = DynPlant::with_head(&g, 1);
        let mut xn = vec![0.0; 2];
        k.advance(&vec![4.0, 8.0], &vec![3.0], &mut xn);
        assert_eq!(xn, vec![0.5 * 4.0 + 0.25 * 8.0 + 2.0 * 3.0, 3.0]);
    }
}
