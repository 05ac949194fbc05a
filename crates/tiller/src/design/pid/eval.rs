//! Closed-loop evaluation of a tuned PID: the unit set-point step of the bench thesis's
//! Tables 12, 15 and 17, and the grid search over the optimisation structure K (s + a)²/s.

use super::PidGains;
use crate::design::Result;
use crate::discretize::{Method, c2d};
use crate::error::DesignError;
use crate::lti::{Domain, StateSpace, Tf, tf2ss};
use crate::metrics::{StepInfoOptions, step_info};
use crate::plants::Fopdt;
/// The plant of a grid search or optimisation: the FOPDT of [`pid_step_metrics`], or any
/// continuous SISO model as [`model_step_metrics`] closes the loop around it.
#[derive(Clone, Copy, Debug)]
pub enum LoopPlant<'a> {
    /// K e^(−Ls)/(T s + 1), the delay by Padé.
    Fopdt(&'a Fopdt),
    /// A continuous SISO model, its delay by Padé.
    Model(&'a StateSpace),
}

impl<'a> From<&'a Fopdt> for LoopPlant<'a> {
    fn from(f: &'a Fopdt) -> Self {
        LoopPlant::Fopdt(f)
    }
}

impl<'a> From<&'a StateSpace> for LoopPlant<'a> {
    fn from(s: &'a StateSpace) -> Self {
        LoopPlant::Model(s)
    }
}

impl LoopPlant<'_> {
    /// The unit set-point step metrics of the PID `c` around this plant.
    pub fn step_metrics(&self, c: &PidGains, o: &LoopOptions) -> Result<LoopMetrics> {
        match self {
            LoopPlant::Fopdt(f) => pid_step_metrics(f, c, o),
            LoopPlant::Model(m) => model_step_metrics(m, c, o),
        }
    }
}

/// The longest step response [`pid_step_metrics`] samples (t_final/ts).
pub const MAX_LOOP_SAMPLES: usize = 10_000_000;

/// How [`pid_step_metrics`] closes the loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopOptions {
    /// The plant's delay as the [n/n] Padé approximant of this order (default 1).
    pub pade_order: usize,
    /// The delay exact instead (`[design] delay = "exact"`): the loop simulated with the
    /// true dead time, its stability from the characteristic quasi-polynomial; needs
    /// ts ≤ the delay.
    pub exact_delay: bool,
    /// Sample interval of the step response (default 0.001 s).
    pub ts: f64,
    /// Its length (default 30 s; the samples are 0, ts, …, t_final).
    pub t_final: f64,
}

impl Default for LoopOptions {
    fn default() -> Self {
        LoopOptions {
            pade_order: 1,
            exact_delay: false,
            ts: 0.001,
            t_final: 30.0,
        }
    }
}

/// The unit-step metrics of a tuned loop ([`pid_step_metrics`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopMetrics {
    /// Overshoot in percent of the final value yf (100 max(0, max y − yf)/|yf|).
    pub overshoot: f64,
    /// Last exit of the band |y − yf| ≤ 0.02 |yf| (interpolated between samples); `None`
    /// when the response is still outside it at t_final.
    pub settling_time: Option<f64>,
    /// ∫|e| dt, e = 1 − y (trapezoid on the samples).
    pub iae: f64,
    /// ∫e² dt.
    pub ise: f64,
    /// ∫t|e| dt.
    pub itae: f64,
    /// The exact final value yf, the closed loop's DC gain.
    pub final_value: f64,
    /// y(0⁺): the loop's feedthrough (nonzero for a biproper loop, as the ideal PID on a
    /// Padé-delayed first-order plant gives).
    pub y0_plus: f64,
    /// Whether every closed-loop pole has a negative real part (the metrics of an unstable
    /// loop only describe its first t_final seconds).
    pub stable: bool,
}

/// The unit set-point step of unity negative feedback around `plant` with the ideal PID
/// `c` (the bench thesis's Tables 12 and 15): the plant K e^(−Ls)/(T s + 1) with its delay
/// as a Padé approximant, the step sampled exactly (the closed loop's ZOH equivalent is
/// exact for a step) at `o.ts` over [0, t_final]. Step metrics use y0 = 0, the value
/// before the step, and yf = the exact DC gain; the settling band is 2 % of |yf|.
///
/// ```
/// use tiller::design::{LoopOptions, PidGains, pid_step_metrics};
/// use tiller::plants::Fopdt;
/// let g = Fopdt::new(0.6365, 3.7412, 0.85)?;
/// let m = pid_step_metrics(&g, &PidGains::from_k_a(2.6, 1.2)?, &LoopOptions::default())?;
/// assert!((m.overshoot - 20.95).abs() < 0.01); // the bench thesis's Table 17
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn pid_step_metrics(plant: &Fopdt, c: &PidGains, o: &LoopOptions) -> Result<LoopMetrics> {
    let g = Tf::new(&[plant.k], &[plant.tau, 1.0], Domain::Continuous)?;
    loop_with_delay(&g, plant.l, c, o)
}

/// The loop around the rational plant `g` with its delay: Padé, or exact.
fn loop_with_delay(g: &Tf, delay: f64, c: &PidGains, o: &LoopOptions) -> Result<LoopMetrics> {
    if o.exact_delay && delay > 0.0 {
        return exact_step_metrics(g, delay, c, o);
    }
    let p = if delay > 0.0 {
        g.series(&crate::discretize::pade(delay, o.pade_order)?)?
    } else {
        g.clone()
    };
    loop_step_metrics(&p, c, o)
}

/// [`pid_step_metrics`] around any continuous SISO plant: its rational part with its
/// delay as the [n/n] Padé approximant of order `o.pade_order`.
///
/// ```
/// use tiller::design::{LoopOptions, PidGains, model_step_metrics};
/// use tiller::lti::{Domain, Tf, tf2ss};
/// let g = tf2ss(&Tf::new(&[1.0], &[1.0, 1.0], Domain::Continuous)?)?;
/// let c = PidGains { kc: 1.0, ti: Some(1.0), td: None }; // cancels the pole: 1/(s + 1)
/// let m = model_step_metrics(&g, &c, &LoopOptions::default())?;
/// assert!(m.overshoot < 1e-9 && (m.settling_time.unwrap() - 50f64.ln()).abs() < 2e-3);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn model_step_metrics(
    plant: &StateSpace,
    c: &PidGains,
    o: &LoopOptions,
) -> Result<LoopMetrics> {
    super::continuous_siso(
        plant,
        "the PID loop's evaluation",
        ": convert the plant with d2c",
    )?;
    let p = crate::lti::ss2tf(&plant.without_delays())?
        .get(0, 0)
        .clone();
    loop_with_delay(&p, plant.io_delay()[(0, 0)], c, o)
}

fn samples(o: &LoopOptions) -> Result<usize> {
    if !(o.t_final > 0.0 && o.t_final.is_finite()) {
        return Err(DesignError::Parameter {
            name: "t_final",
            value: o.t_final,
            need: "a finite duration > 0",
        });
    }
    let steps = o.t_final / o.ts;
    if !steps.is_finite() || steps > MAX_LOOP_SAMPLES as f64 {
        return Err(DesignError::Parameter {
            name: "t_final",
            value: o.t_final,
            need: "at most 10⁷ samples of ts",
        });
    }
    Ok(steps.round() as usize)
}

/// The step metrics of samples y at spacing ts, with the exact final value yf.
fn metrics_of(y: &[f64], yf: f64, stable: bool, o: &LoopOptions) -> Result<LoopMetrics> {
    let time: Vec<f64> = (0..y.len()).map(|k| k as f64 * o.ts).collect();
    let info = step_info(&time, y, Some(0.0), Some(yf), &StepInfoOptions::default()).ok_or(
        DesignError::Parameter {
            name: "t_final",
            value: o.t_final,
            need: "at least two samples",
        },
    )?;
    let e: Vec<f64> = y.iter().map(|v| 1.0 - v).collect();
    Ok(LoopMetrics {
        overshoot: info.overshoot,
        settling_time: info.settling_time,
        iae: crate::metrics::iae(&time, &e),
        ise: crate::metrics::ise(&time, &e),
        itae: crate::metrics::itae(&time, &e),
        final_value: yf,
        y0_plus: y[0],
        stable,
    })
}

fn exact_step_metrics(g: &Tf, delay: f64, c: &PidGains, o: &LoopOptions) -> Result<LoopMetrics> {
    let steps = samples(o)?;
    let one = Tf::new(&[1.0], &[1.0], Domain::Continuous)?;
    // The final value does not see the delay (e^0 = 1).
    let yf = c.tf()?.series(g)?.feedback(&one)?.dcgain()?;
    let (y, stable) = super::exact::exact_step(g, delay, c, o.ts, steps + 1)?;
    metrics_of(&y, yf, stable, o)
}

fn loop_step_metrics(p: &Tf, c: &PidGains, o: &LoopOptions) -> Result<LoopMetrics> {
    let steps = samples(o)?;
    let l = c.tf()?.series(p)?;
    let one = Tf::new(&[1.0], &[1.0], Domain::Continuous)?;
    let t = l.feedback(&one)?;
    if !t.is_proper() {
        return Err(DesignError::Model(crate::ModelError::Improper {
            entry: None,
            num: t.num().degree(),
            den: t.den().degree(),
        }));
    }
    let stable = t.poles()?.iter().all(|p| p.re < 0.0);
    let yf = t.dcgain()?;
    let sys = c2d(&tf2ss(&t)?, o.ts, Method::Zoh)?;
    let y = step_samples(&sys, steps + 1);
    metrics_of(&y, yf, stable, o)
}

/// A SISO discrete model stepped sample by sample from zero state on row-major copies
/// (the loops are of order 3 or so): y = C x + D w, then x ← A x + B w.
pub(crate) struct SisoSim {
    nx: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: f64,
    x: Vec<f64>,
    nxt: Vec<f64>,
}

impl SisoSim {
    pub(crate) fn new(sys: &StateSpace) -> Self {
        let nx = sys.n();
        SisoSim {
            nx,
            a: crate::design::row_major(sys.a()),
            b: (0..nx).map(|i| sys.b()[(i, 0)]).collect(),
            c: (0..nx).map(|j| sys.c()[(0, j)]).collect(),
            d: sys.d()[(0, 0)],
            x: vec![0.0; nx],
            nxt: vec![0.0; nx],
        }
    }

    /// The output for input w at this sample, then one step of the state.
    #[inline(always)]
    pub(crate) fn step(&mut self, w: f64) -> f64 {
        let nx = self.nx;
        let y = self.c.iter().zip(&self.x).map(|(p, q)| p * q).sum::<f64>() + self.d * w;
        for (i, v) in self.nxt.iter_mut().enumerate() {
            *v = self.b[i] * w
                + self.a[i * nx..(i + 1) * nx]
                    .iter()
                    .zip(&self.x)
                    .map(|(p, q)| p * q)
                    .sum::<f64>();
        }
        std::mem::swap(&mut self.x, &mut self.nxt);
        y
    }
}

/// y(0…n−1) of a SISO discrete model for a unit step from zero state.
pub(crate) fn step_samples(sys: &StateSpace, n: usize) -> Vec<f64> {
    let mut sim = SisoSim::new(sys);
    (0..n).map(|_| sim.step(1.0)).collect()
}

/// A grid axis: from, from + step, …, to (both ends included: i = 0 … round((to − from)/step)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridRange {
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Spacing (> 0).
    pub step: f64,
}

impl GridRange {
    /// The values, or the error naming `name` (step ≤ 0, to < from, not finite, or more
    /// than 10⁶ points).
    pub fn values(&self, name: &'static str) -> Result<Vec<f64>> {
        let GridRange { from, to, step } = *self;
        if !(from.is_finite() && to.is_finite() && step.is_finite()) || step <= 0.0 || to < from {
            return Err(DesignError::Parameter {
                name,
                value: step,
                need: "finite from <= to and step > 0",
            });
        }
        let n = ((to - from) / step).round();
        if n > 1e6 {
            return Err(DesignError::Parameter {
                name,
                value: n,
                need: "at most 10⁶ points per axis",
            });
        }
        Ok((0..=n as usize).map(|i| from + i as f64 * step).collect())
    }
}

/// Step-response specifications of a grid search (any subset).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Specs {
    /// Largest overshoot, percent.
    pub max_overshoot: Option<f64>,
    /// Smallest overshoot, percent.
    pub min_overshoot: Option<f64>,
    /// Longest 2 % settling time, s.
    pub max_settling_time: Option<f64>,
}

impl Specs {
    /// Whether `m` meets every specification (an unsettled response misses a settling
    /// specification).
    pub fn met(&self, m: &LoopMetrics) -> bool {
        self.miss(m) == 0.0
    }

    /// How far `m` is from the specifications: the sum of the relative violations.
    fn miss(&self, m: &LoopMetrics) -> f64 {
        let mut d = 0.0;
        if let Some(hi) = self.max_overshoot {
            d += (m.overshoot - hi).max(0.0) / hi.abs().max(1.0);
        }
        if let Some(lo) = self.min_overshoot {
            d += (lo - m.overshoot).max(0.0) / lo.abs().max(1.0);
        }
        if let Some(ts) = self.max_settling_time {
            d += match m.settling_time {
                Some(s) => (s - ts).max(0.0) / ts.abs().max(1e-9),
                None => f64::INFINITY,
            };
        }
        d
    }
}

/// The index a grid search ranks its feasible points by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Criterion {
    /// ∫|e| dt.
    Iae,
    /// ∫e² dt.
    Ise,
    /// ∫t|e| dt.
    Itae,
    /// 2 % settling time.
    Settling,
}

impl Criterion {
    fn of(self, m: &LoopMetrics) -> f64 {
        match self {
            Criterion::Iae => m.iae,
            Criterion::Ise => m.ise,
            Criterion::Itae => m.itae,
            Criterion::Settling => m.settling_time.unwrap_or(f64::INFINITY),
        }
    }
}

/// One point of [`grid_k_a`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridPoint {
    /// K of K (s + a)²/s.
    pub k: f64,
    /// a.
    pub a: f64,
    /// Its closed-loop step metrics.
    pub metrics: LoopMetrics,
}

/// One point of [`grid_pid`] or [`optimize_pid`]: an ideal PID and its metrics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidPoint {
    /// The controller.
    pub gains: PidGains,
    /// Its closed-loop step metrics.
    pub metrics: LoopMetrics,
}

/// The answer of [`grid_k_a`] (points [`GridPoint`]) and [`grid_pid`] ([`PidPoint`]).
#[derive(Clone, Debug, PartialEq)]
pub struct GridResult<P = GridPoint> {
    /// Every point meeting the specifications, in grid order (first axis outermost).
    pub solutions: Vec<P>,
    /// The feasible point with the lowest criterion (ties to the first in grid order).
    pub best: Option<P>,
    /// With no feasible point, the closest miss (smallest summed relative violation).
    pub nearest: Option<P>,
    /// Points evaluated.
    pub points: usize,
}

/// Ranks evaluated points: the feasible ones, the best, the nearest miss.
fn rank<P: Copy>(
    evaluated: Vec<P>,
    metrics: impl Fn(&P) -> LoopMetrics,
    specs: &Specs,
    criterion: Criterion,
) -> GridResult<P> {
    let solutions: Vec<P> = evaluated
        .iter()
        .filter(|p| specs.met(&metrics(p)))
        .copied()
        .collect();
    let pick = |v: &[P], f: &dyn Fn(&P) -> f64| {
        v.iter()
            .copied()
            .enumerate()
            .min_by(|x, y| f(&x.1).total_cmp(&f(&y.1)).then(x.0.cmp(&y.0)))
            .map(|(_, p)| p)
    };
    let best = pick(&solutions, &|p| criterion.of(&metrics(p)));
    let nearest = if solutions.is_empty() {
        pick(&evaluated, &|p| specs.miss(&metrics(p)))
    } else {
        None
    };
    GridResult {
        solutions,
        best,
        nearest,
        points: evaluated.len(),
    }
}

/// The bench thesis's computational optimisation: every Gc = K (s + a)²/s on the grid,
/// evaluated as [`pid_step_metrics`] (a FOPDT) or [`model_step_metrics`] (any model)
/// evaluate a tuned controller, in parallel; the
/// feasible points, the best by `criterion` and, when none is feasible, the nearest miss.
///
/// ```
/// use tiller::design::{Criterion, GridRange, LoopOptions, Specs, grid_k_a};
/// use tiller::plants::Fopdt;
/// let g = Fopdt::new(0.6365, 3.7412, 0.85)?;
/// let specs = Specs { max_overshoot: Some(30.0), max_settling_time: Some(11.0), ..Specs::default() };
/// let k = GridRange { from: 1.6, to: 2.6, step: 1.0 };
/// let a = GridRange { from: 1.2, to: 1.3, step: 0.1 };
/// let r = grid_k_a(&g, k, a, &specs, Criterion::Iae, &LoopOptions::default())?;
/// assert_eq!(r.points, 4);
/// assert!(r.solutions.iter().any(|p| p.k == 2.6 && (p.a - 1.2).abs() < 1e-12));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn grid_k_a<'a>(
    plant: impl Into<LoopPlant<'a>>,
    k: GridRange,
    a: GridRange,
    specs: &Specs,
    criterion: Criterion,
    o: &LoopOptions,
) -> Result<GridResult> {
    use rayon::prelude::*;
    let plant = plant.into();
    let (ks, as_) = (k.values("grid.k")?, a.values("grid.a")?);
    let pts: Vec<(f64, f64)> = ks
        .iter()
        .flat_map(|&k| as_.iter().map(move |&a| (k, a)))
        .collect();
    let evaluated: Vec<GridPoint> = pts
        .par_iter()
        .map(|&(k, a)| {
            let metrics = plant.step_metrics(&PidGains::from_k_a(k, a)?, o)?;
            Ok(GridPoint { k, a, metrics })
        })
        .collect::<Result<_>>()?;
    Ok(rank(evaluated, |p| p.metrics, specs, criterion))
}

/// The grid search over general PID gains (`structure = "pid"`): every Kc (1 + 1/(Ti s) +
/// Td s) with Kc, Ti, Td on their grids (Kc outermost, Td innermost), evaluated and ranked
/// as [`grid_k_a`]. Ti must stay positive; Td = 0 is a PI.
///
/// ```
/// use tiller::design::{Criterion, GridRange, LoopOptions, Specs, grid_pid};
/// use tiller::plants::Fopdt;
/// let g = Fopdt::new(1.0, 1.0, 0.5)?;
/// let r = grid_pid(
///     &g,
///     GridRange { from: 0.5, to: 1.5, step: 0.5 },
///     GridRange { from: 0.8, to: 1.2, step: 0.4 },
///     GridRange { from: 0.0, to: 0.2, step: 0.2 },
///     &Specs { max_overshoot: Some(20.0), ..Specs::default() },
///     Criterion::Iae,
///     &LoopOptions { ts: 0.01, ..LoopOptions::default() },
/// )?;
/// assert_eq!(r.points, 12);
/// assert!(r.best.unwrap().metrics.overshoot <= 20.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn grid_pid<'a>(
    plant: impl Into<LoopPlant<'a>>,
    kc: GridRange,
    ti: GridRange,
    td: GridRange,
    specs: &Specs,
    criterion: Criterion,
    o: &LoopOptions,
) -> Result<GridResult<PidPoint>> {
    use rayon::prelude::*;
    let plant = plant.into();
    let (kcs, tis, tds) = (
        kc.values("grid.kc")?,
        ti.values("grid.ti")?,
        td.values("grid.td")?,
    );
    if tis[0] <= 0.0 {
        return Err(DesignError::Parameter {
            name: "grid.ti.from",
            value: tis[0],
            need: "an integral time > 0",
        });
    }
    if tds[0] < 0.0 {
        return Err(DesignError::Parameter {
            name: "grid.td.from",
            value: tds[0],
            need: "a derivative time >= 0",
        });
    }
    let total = kcs.len() * tis.len() * tds.len();
    if total > 10_000_000 {
        return Err(DesignError::Parameter {
            name: "grid",
            value: total as f64,
            need: "at most 10⁷ points",
        });
    }
    let mut pts: Vec<PidGains> = Vec::with_capacity(total);
    for &kc in &kcs {
        for &ti in &tis {
            for &td in &tds {
                pts.push(PidGains {
                    kc,
                    ti: Some(ti),
                    td: Some(td),
                });
            }
        }
    }
    let evaluated: Vec<PidPoint> = pts
        .par_iter()
        .map(|g| {
            Ok(PidPoint {
                gains: *g,
                metrics: plant.step_metrics(g, o)?,
            })
        })
        .collect::<Result<_>>()?;
    Ok(rank(evaluated, |p| p.metrics, specs, criterion))
}

/// The controller structure of [`optimize_pid`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Structure {
    /// The bench thesis's K (s + a)²/s (two parameters).
    KA,
    /// The ideal PID Kc (1 + 1/(Ti s) + Td s) (three parameters).
    Pid,
}

/// The answer of [`optimize_pid`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Optimum {
    /// The best point found: feasible when `feasible`, else the least violating.
    pub point: PidPoint,
    /// Whether it meets the specifications.
    pub feasible: bool,
    /// Loop evaluations.
    pub evaluations: usize,
}

/// The continuous optimiser: Nelder–Mead ([`super::nelder_mead`]) from `start` over the
/// logarithms of the structure's parameters (K and a, or Kc, Ti and Td), minimising the
/// criterion plus a penalty 10³·(the start's criterion)·(summed relative violation of the
/// specs); an unstable loop is refused. Each point is evaluated as [`pid_step_metrics`]
/// evaluates a tuned controller. The best feasible point evaluated is returned (so the
/// answer is never worse than a feasible start); without one, the least violating. At
/// most `max_evals` evaluations.
///
/// ```
/// use tiller::design::{Criterion, LoopOptions, PidGains, Specs, Structure, optimize_pid};
/// use tiller::plants::Fopdt;
/// let g = Fopdt::new(0.6365, 3.7412, 0.85)?;
/// let specs = Specs { max_overshoot: Some(15.0), ..Specs::default() };
/// let o = LoopOptions { ts: 0.01, ..LoopOptions::default() };
/// let start = PidGains::from_k_a(2.0, 1.0)?;
/// let r = optimize_pid(&g, Structure::KA, &start, &specs, Criterion::Iae, &o, 300)?;
/// assert!(r.feasible && r.point.metrics.overshoot <= 15.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn optimize_pid<'a>(
    plant: impl Into<LoopPlant<'a>>,
    structure: Structure,
    start: &PidGains,
    specs: &Specs,
    criterion: Criterion,
    o: &LoopOptions,
    max_evals: usize,
) -> Result<Optimum> {
    let (ti, td) = match (start.ti, start.td) {
        (Some(ti), Some(td)) if ti > 0.0 && td > 0.0 && start.kc > 0.0 => (ti, td),
        _ => {
            return Err(DesignError::Parameter {
                name: "start",
                value: start.kc,
                need: "a PID start with Kc > 0, Ti > 0 and Td > 0",
            });
        }
    };
    let x0 = match structure {
        // Kc Td = K and Kc/Ti = K a² (PidGains::from_k_a): a = √(1/(Ti Td)).
        Structure::KA => vec![(start.kc * td).ln(), (1.0 / (ti * td)).sqrt().ln()],
        Structure::Pid => vec![start.kc.ln(), ti.ln(), td.ln()],
    };
    let gains = |x: &[f64]| -> Result<PidGains> {
        match structure {
            Structure::KA => PidGains::from_k_a(x[0].exp(), x[1].exp()),
            Structure::Pid => Ok(PidGains {
                kc: x[0].exp(),
                ti: Some(x[1].exp()),
                td: Some(x[2].exp()),
            }),
        }
    };
    let plant = plant.into();
    let eval = |g: &PidGains| plant.step_metrics(g, o).ok().filter(|m| m.stable);
    let m0 = eval(&gains(&x0)?);
    let scale = m0.map_or(1.0, |m| criterion.of(&m)).abs().max(1e-12);
    let penalty = 1e3 * scale;
    let mut best: Option<(PidPoint, bool, f64)> = None;
    let mut f = |x: &[f64]| {
        let Ok(g) = gains(x) else {
            return f64::INFINITY;
        };
        let Some(m) = eval(&g) else {
            return f64::INFINITY;
        };
        let miss = specs.miss(&m);
        let c = criterion.of(&m);
        let feasible = miss == 0.0;
        // Feasible points rank by the criterion, infeasible ones by their violation.
        let better = match &best {
            None => true,
            Some((_, bf, bv)) => match (feasible, *bf) {
                (true, false) => true,
                (true, true) => c < *bv,
                (false, false) => miss < *bv,
                (false, true) => false,
            },
        };
        if better {
            let v = if feasible { c } else { miss };
            best = Some((
                PidPoint {
                    gains: g,
                    metrics: m,
                },
                feasible,
                v,
            ));
        }
        c + penalty * miss
    };
    let m = super::nelder_mead(&mut f, &x0, 0.1, 1e-8, 1e-6, max_evals);
    let (point, feasible, _) = best.ok_or(DesignError::Unreachable(
        "no stable loop was found from the start point".into(),
    ))?;
    Ok(Optimum {
        point,
        feasible,
        evaluations: m.evaluations,
    })
}
