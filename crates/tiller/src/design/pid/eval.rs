//! Closed-loop evaluation of a tuned PID: the unit set-point step of the bench thesis's
//! Tables 12, 15 and 17, and the grid search over the optimisation structure K (s + a)²/s.

use super::PidGains;
use crate::design::Result;
use crate::discretize::{Method, c2d};
use crate::error::DesignError;
use crate::lti::{Domain, StateSpace, Tf, tf2ss};
use crate::metrics::{StepInfoOptions, step_info};
use crate::plants::Fopdt;
/// The longest step response [`pid_step_metrics`] samples (t_final/ts).
pub const MAX_LOOP_SAMPLES: usize = 10_000_000;

/// How [`pid_step_metrics`] closes the loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopOptions {
    /// The plant's delay as the [n/n] Padé approximant of this order (default 1).
    pub pade_order: usize,
    /// Sample interval of the step response (default 0.001 s).
    pub ts: f64,
    /// Its length (default 30 s; the samples are 0, ts, …, t_final).
    pub t_final: f64,
}

impl Default for LoopOptions {
    fn default() -> Self {
        LoopOptions {
            pade_order: 1,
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
    let p = Tf::new(&[plant.k], &[plant.tau, 1.0], Domain::Continuous)?
        .series(&crate::discretize::pade(plant.l, o.pade_order)?)?;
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
    if plant.p() != 1 || plant.m() != 1 {
        return Err(crate::ModelError::NotSiso {
            what: "the PID loop's plant",
            outputs: plant.p(),
            inputs: plant.m(),
        }
        .into());
    }
    if plant.domain().is_discrete() {
        return Err(DesignError::Domain {
            design: "the PID loop's evaluation",
            needs: "continuous",
            hint: ": convert the plant with d2c",
        });
    }
    let mut p = crate::lti::ss2tf(&plant.without_delays())?
        .get(0, 0)
        .clone();
    let delay = plant.io_delay()[(0, 0)];
    if delay > 0.0 {
        p = p.series(&crate::discretize::pade(delay, o.pade_order)?)?;
    }
    loop_step_metrics(&p, c, o)
}

fn loop_step_metrics(p: &Tf, c: &PidGains, o: &LoopOptions) -> Result<LoopMetrics> {
    if !(o.t_final > 0.0 && o.t_final.is_finite()) {
        return Err(DesignError::Parameter {
            name: "t_final",
            value: o.t_final,
            need: "a finite duration > 0",
        });
    }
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
    let steps = o.t_final / o.ts;
    if !steps.is_finite() || steps > MAX_LOOP_SAMPLES as f64 {
        return Err(DesignError::Parameter {
            name: "t_final",
            value: o.t_final,
            need: "at most 10⁷ samples of ts",
        });
    }
    let steps = steps.round() as usize;
    let y = step_samples(&sys, steps + 1);
    let time: Vec<f64> = (0..=steps).map(|k| k as f64 * o.ts).collect();
    let info = step_info(&time, &y, Some(0.0), Some(yf), &StepInfoOptions::default()).ok_or(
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

/// y(0…n−1) of a SISO discrete model for a unit step from zero state: x(k+1) = A x + B,
/// y = C x + D, on row-major copies (the loops are of order 3 or so).
pub(crate) fn step_samples(sys: &StateSpace, n: usize) -> Vec<f64> {
    let nx = sys.n();
    let a: Vec<f64> = crate::design::row_major(sys.a());
    let b: Vec<f64> = (0..nx).map(|i| sys.b()[(i, 0)]).collect();
    let c: Vec<f64> = (0..nx).map(|j| sys.c()[(0, j)]).collect();
    let d = sys.d()[(0, 0)];
    let (mut x, mut nxt) = (vec![0.0; nx], vec![0.0; nx]);
    let mut y = Vec::with_capacity(n);
    for _ in 0..n {
        y.push(c.iter().zip(&x).map(|(ci, xi)| ci * xi).sum::<f64>() + d);
        for (i, v) in nxt.iter_mut().enumerate() {
            *v = b[i]
                + a[i * nx..(i + 1) * nx]
                    .iter()
                    .zip(&x)
                    .map(|(p, q)| p * q)
                    .sum::<f64>();
        }
        std::mem::swap(&mut x, &mut nxt);
    }
    y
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

/// The answer of [`grid_k_a`].
#[derive(Clone, Debug, PartialEq)]
pub struct GridResult {
    /// Every point meeting the specifications, in grid order (K outer, a inner).
    pub solutions: Vec<GridPoint>,
    /// The feasible point with the lowest criterion (ties to the first in grid order).
    pub best: Option<GridPoint>,
    /// With no feasible point, the closest miss (smallest summed relative violation).
    pub nearest: Option<GridPoint>,
    /// Points evaluated.
    pub points: usize,
}

/// The bench thesis's computational optimisation: every Gc = K (s + a)²/s on the grid,
/// evaluated as [`pid_step_metrics`] evaluates a tuned controller, in parallel; the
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
pub fn grid_k_a(
    plant: &Fopdt,
    k: GridRange,
    a: GridRange,
    specs: &Specs,
    criterion: Criterion,
    o: &LoopOptions,
) -> Result<GridResult> {
    use rayon::prelude::*;
    let (ks, as_) = (k.values("grid.k")?, a.values("grid.a")?);
    let pts: Vec<(f64, f64)> = ks
        .iter()
        .flat_map(|&k| as_.iter().map(move |&a| (k, a)))
        .collect();
    let evaluated: Vec<GridPoint> = pts
        .par_iter()
        .map(|&(k, a)| {
            let metrics = pid_step_metrics(plant, &PidGains::from_k_a(k, a)?, o)?;
            Ok(GridPoint { k, a, metrics })
        })
        .collect::<Result<_>>()?;
    let solutions: Vec<GridPoint> = evaluated
        .iter()
        .filter(|p| specs.met(&p.metrics))
        .copied()
        .collect();
    let pick = |v: &[GridPoint], f: &dyn Fn(&GridPoint) -> f64| {
        v.iter()
            .copied()
            .enumerate()
            .min_by(|x, y| f(&x.1).total_cmp(&f(&y.1)).then(x.0.cmp(&y.0)))
            .map(|(_, p)| p)
    };
    let best = pick(&solutions, &|p| criterion.of(&p.metrics));
    let nearest = if solutions.is_empty() {
        pick(&evaluated, &|p| specs.miss(&p.metrics))
    } else {
        None
    };
    Ok(GridResult {
        solutions,
        best,
        nearest,
        points: evaluated.len(),
    })
}
