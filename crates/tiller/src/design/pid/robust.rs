//! Robust optimal PI/PID tuning: the least IAE of a unit load disturbance at the plant
//! input subject to a bound on the peak sensitivity Ms (Åström, Panagopoulos and
//! Hägglund's MIGO criterion, solved numerically), seeded by SIMC, AMIGO and IMC and
//! refined by Nelder–Mead.

use super::eval::step_samples;
use super::optim::nelder_mead;
use super::{PidGains, Rule, tune_fopdt};
use crate::analysis::sensitivity_peaks_tf;
use crate::design::{LoopOptions, Result};
use crate::discretize::{Method, c2d, pade};
use crate::error::DesignError;
use crate::lti::{Domain, StateSpace, Tf, ss2tf, tf2ss};
use crate::plants::Fopdt;

/// The options of [`robust_pid`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustOptions {
    /// The bound on Ms (default 1.4).
    pub ms_max: f64,
    /// With a sample time, the loop is the device's: the plant sampled by ZOH, the
    /// controller in velocity form (eq. 2.47) and one sample of computation delay; Ms and
    /// the load IAE are those of that discrete loop. `None`: the continuous loop.
    pub ts: Option<f64>,
    /// The continuous evaluation: the delay's Padé order for the load response (Ms uses
    /// the exact delay), its sample interval and length.
    pub eval: LoopOptions,
}

impl Default for RobustOptions {
    fn default() -> Self {
        RobustOptions {
            ms_max: 1.4,
            ts: None,
            eval: LoopOptions::default(),
        }
    }
}

/// One robust controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustRow {
    /// The ideal PID Kc (1 + 1/(Ti s) + Td s) (PI: `td` `None`).
    pub gains: PidGains,
    /// ∫|y| dt after a unit step load disturbance at the plant input.
    pub iae_load: f64,
    /// Its peak sensitivity.
    pub ms: f64,
    /// The seed the search started from (`simc`, `amigo`, `imc`, or one of them detuned).
    pub seed: &'static str,
    /// The seeds' own (IAE, Ms), for comparison: the result is never worse than a
    /// feasible seed.
    pub seed_iae: f64,
    /// Evaluations of the loop.
    pub evaluations: usize,
}

/// The PI and PID rows of [`robust_pid`].
#[derive(Clone, Debug, PartialEq)]
pub struct RobustTuning {
    /// The PI.
    pub pi: Option<RobustRow>,
    /// The PID.
    pub pid: Option<RobustRow>,
    /// Notes: a row that found no controller within the bound, ...
    pub warnings: Vec<String>,
}

/// The plant as the loop sees it.
#[allow(clippy::large_enum_variant)] // one per tuning run
enum Plant {
    /// The continuous loop: the rational part, its Padé-delayed version for the time
    /// response, the exact delay for Ms.
    Continuous { g: Tf, g_pade: Tf, delay: f64 },
    /// The device's loop: the ZOH-sampled rational part (as a transfer function for Ms and
    /// in state space for the time response), and the samples of delay between the
    /// controller's computation and the plant's output (the sampled delay plus one).
    Sampled {
        g: Tf,
        sys: StateSpace,
        delay: usize,
        ts: f64,
    },
}

impl Plant {
    fn new(sys: &StateSpace, o: &RobustOptions) -> Result<Self> {
        let delay = sys.io_delay()[(0, 0)];
        match o.ts {
            None => {
                let g = ss2tf(&sys.without_delays())?.get(0, 0).clone();
                let g_pade = if delay > 0.0 {
                    g.series(&pade(delay, o.eval.pade_order)?)?
                } else {
                    g.clone()
                };
                Ok(Plant::Continuous { g, g_pade, delay })
            }
            Some(ts) => {
                let gd = c2d(sys, ts, Method::Zoh)?;
                let d = gd.io_delay()[(0, 0)] as usize;
                let rational = gd.without_delays();
                Ok(Plant::Sampled {
                    g: ss2tf(&rational)?.get(0, 0).clone(),
                    sys: rational,
                    delay: d + 1,
                    ts,
                })
            }
        }
    }

    /// (IAE of the load response, Ms), or `None` for an unstable or failed loop.
    fn evaluate(&self, c: &PidGains, o: &RobustOptions) -> Option<(f64, f64)> {
        match self {
            Plant::Continuous { g, g_pade, delay } => {
                let ctl = c.tf().ok()?;
                let ms = sensitivity_peaks_tf(&ctl.series(g).ok()?, *delay).ok()?.ms;
                // Y/D = G/(1 + C G) for a load d at the plant input.
                let yd = g_pade.feedback(&ctl).ok()?;
                if !yd.is_proper() || !yd.poles().ok()?.iter().all(|p| p.re < 0.0) {
                    return None;
                }
                let sys = c2d(&tf2ss(&yd).ok()?, o.eval.ts, Method::Zoh).ok()?;
                let n = (o.eval.t_final / o.eval.ts).round() as usize + 1;
                let iae = trapezoid_abs(&step_samples(&sys, n), o.eval.ts);
                (iae.is_finite() && ms.is_finite()).then_some((iae, ms))
            }
            Plant::Sampled { g, sys, delay, ts } => {
                let q = c.q(*ts).ok()?;
                // C(z) = (q0 z² + q1 z + q2)/(z² − z), and the loop's delay z⁻ᵈ.
                let ctl = Tf::new(&q, &[1.0, -1.0, 0.0], Domain::Discrete(*ts)).ok()?;
                let ms = sensitivity_peaks_tf(&ctl.series(g).ok()?, *delay as f64)
                    .ok()?
                    .ms;
                let n = (o.eval.t_final / ts).round() as usize + 1;
                let y = sampled_load_response(sys, *delay, q, n);
                if y.len() < n {
                    return None; // diverged to infinity
                }
                // The loop must settle: an unstable (or unsettled) loop grows or rings on.
                let peak = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let tail = y[n - n / 10..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
                if !(peak.is_finite() && tail <= 1e-2 * peak) {
                    return None;
                }
                let iae = trapezoid_abs(&y, *ts);
                (iae.is_finite() && ms.is_finite()).then_some((iae, ms))
            }
        }
    }
}

/// The IAE of a unit load step at the plant input and the Ms of the loop of `c` around
/// `sys`, evaluated exactly as [`robust_pid`] evaluates its candidates; an error when the
/// loop is unstable (or, sampled, does not settle within `t_final`).
///
/// ```
/// use tiller::design::{PidGains, RobustOptions, load_disturbance_metrics};
/// use tiller::lti::{Domain, Tf, tf2ss};
/// let g = tf2ss(&Tf::new(&[1.0], &[1.0, 1.0], Domain::Continuous)?)?;
/// // A PI cancelling the pole: L = 1/s, Ms = 1; the load response is t e^(−t), ∫ = 1.
/// let c = PidGains { kc: 1.0, ti: Some(1.0), td: None };
/// let (iae, ms) = load_disturbance_metrics(&g, &c, &RobustOptions::default())?;
/// assert!((iae - 1.0).abs() < 1e-3 && (ms - 1.0).abs() < 1e-6);
/// # Ok::<(), tiller::DesignError>(())
/// ```
pub fn load_disturbance_metrics(
    sys: &StateSpace,
    c: &PidGains,
    o: &RobustOptions,
) -> Result<(f64, f64)> {
    Plant::new(sys, o)?.evaluate(c, o).ok_or_else(|| {
        DesignError::Unreachable(
            "the loop is unstable, or its load response does not settle within t_final".into(),
        )
    })
}

fn trapezoid_abs(y: &[f64], dt: f64) -> f64 {
    y.windows(2)
        .map(|w| 0.5 * (w[0].abs() + w[1].abs()) * dt)
        .sum()
}

/// y(0…n−1) of the sampled loop after a unit load step at the plant input: the plant
/// x(k+1) = A x + B w, y = C x + D w, w(k) = u(k − delay) + 1, and the velocity-form
/// controller u(k) = u(k−1) + q0 e(k) + q1 e(k−1) + q2 e(k−2), e = −y (reference 0). The
/// delay is a ring of past controls, so a long dead time costs nothing per sample.
fn sampled_load_response(sys: &StateSpace, delay: usize, q: [f64; 3], n: usize) -> Vec<f64> {
    let mut sim = super::eval::SisoSim::new(sys);
    let mut ring = vec![0.0; delay.max(1)];
    let (mut u1, mut e1, mut e2) = (0.0, 0.0, 0.0);
    let mut y = Vec::with_capacity(n);
    for k in 0..n {
        let slot = k % ring.len();
        // ring[slot] holds u(k − delay) (zero before the loop starts).
        let yk = sim.step(ring[slot] + 1.0);
        y.push(yk);
        let e = -yk;
        let u = u1 + q[0] * e + q[1] * e1 + q[2] * e2;
        (u1, e2, e1) = (u, e1, e);
        ring[slot] = u;
        if !yk.is_finite() {
            break;
        }
    }
    y
}

/// Robust optimal tuning (`--method robust`): for the continuous SISO plant `sys` (its
/// delay included), the PI and the PID minimising the IAE of a unit step load disturbance
/// at the plant input subject to Ms ≤ `ms_max`.
///
/// Seeds: SIMC and AMIGO (PI), AMIGO and IMC (PID) on `seed_fopdt` (the plant's FOPDT);
/// a seed over the bound is detuned (Kc halved until it fits). Nelder–Mead then minimises
/// IAE + P·max(0, Ms − ms_max) over ln Kc, ln Ti (and ln Td), P large enough that the
/// bound binds (at most 600 loop evaluations per row); the best feasible point evaluated is
/// returned, so the result is never worse than a feasible seed. The IAE is that of the
/// load response sampled exactly at `eval.ts` over `eval.t_final` with the delay as a Padé
/// of `eval.pade_order`; Ms is exact (the delay exact). With `ts`, both are those of the
/// device's loop: the plant sampled by ZOH, the controller in velocity form at ts, one
/// sample of computation delay.
///
/// ```
/// use tiller::design::{RobustOptions, robust_pid};
/// use tiller::lti::{Domain, Tf, tf2ss};
/// use tiller::plants::Fopdt;
/// let f = Fopdt::new(1.0, 1.0, 0.5)?;
/// let g = tf2ss(&Tf::new(&[1.0], &[1.0, 1.0], Domain::Continuous)?)?.with_delays(Some(vec![0.5]), None)?;
/// // The load response over 15 s at 0.01 s is enough for this plant (the defaults are
/// // the tune command's: 30 s at 1 ms).
/// let eval = tiller::design::LoopOptions { pade_order: 1, exact_delay: false, ts: 0.01, t_final: 15.0 };
/// let r = robust_pid(&g, &f, &RobustOptions { eval, ..RobustOptions::default() })?;
/// let pi = r.pi.unwrap();
/// assert!(pi.ms <= 1.4 + 1e-9 && pi.iae_load <= pi.seed_iae);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn robust_pid(sys: &StateSpace, seed_fopdt: &Fopdt, o: &RobustOptions) -> Result<RobustTuning> {
    super::continuous_siso(
        sys,
        "robust tuning",
        ": convert the plant with d2c; give ts to tune for the sampled loop",
    )?;
    if !(o.ms_max > 1.0 && o.ms_max.is_finite()) {
        return Err(DesignError::Parameter {
            name: "ms_max",
            value: o.ms_max,
            need: "a bound on Ms above 1",
        });
    }
    let plant = Plant::new(sys, o)?;
    let mut warnings = Vec::new();
    let seeds_pi = [
        ("simc", tune_fopdt(Rule::Simc, seed_fopdt)?.pi),
        ("amigo", tune_fopdt(Rule::Amigo, seed_fopdt)?.pi),
    ];
    let seeds_pid = [
        ("amigo", tune_fopdt(Rule::Amigo, seed_fopdt)?.pid),
        ("imc", tune_fopdt(Rule::Imc, seed_fopdt)?.pid),
    ];
    let mut rows = [None, None];
    for (r, seeds) in [&seeds_pi[..], &seeds_pid[..]].into_iter().enumerate() {
        let name = if r == 0 { "PI" } else { "PID" };
        match search(&plant, seeds, r == 1, o) {
            Some(row) => rows[r] = Some(row),
            None => warnings.push(format!(
                "{name}: no seed, even detuned, gives a stable loop within Ms <= {}",
                o.ms_max
            )),
        }
    }
    Ok(RobustTuning {
        pi: rows[0],
        pid: rows[1],
        warnings,
    })
}

fn gains_of(x: &[f64], pid: bool) -> PidGains {
    PidGains {
        kc: x[0].exp(),
        ti: Some(x[1].exp()),
        td: pid.then(|| x[2].exp()),
    }
}

fn search(
    plant: &Plant,
    seeds: &[(&'static str, Option<PidGains>)],
    pid: bool,
    o: &RobustOptions,
) -> Option<RobustRow> {
    // The best feasible seed, detuning each (Kc halved) until it is within the bound.
    let mut start: Option<(&'static str, PidGains, f64)> = None;
    let mut evaluations = 0;
    for &(name, seed) in seeds {
        let Some(mut g) = seed else { continue };
        for _ in 0..12 {
            evaluations += 1;
            match plant.evaluate(&g, o) {
                Some((iae, ms)) if ms <= o.ms_max => {
                    if start.is_none_or(|s| iae < s.2) {
                        start = Some((name, g, iae));
                    }
                    break;
                }
                _ => g.kc *= 0.5,
            }
        }
    }
    let (seed, g0, seed_iae) = start?;
    let mut x0 = vec![g0.kc.ln(), g0.ti.unwrap_or(1.0).ln()];
    if pid {
        x0.push(g0.td.unwrap_or(0.1 * g0.ti.unwrap_or(1.0)).max(1e-6).ln());
    }
    let penalty = 1e3 * seed_iae.max(1e-12);
    let mut best = (
        g0,
        seed_iae,
        plant.evaluate(&g0, o).map_or(o.ms_max, |v| v.1),
    );
    let mut f = |x: &[f64]| {
        let g = gains_of(x, pid);
        match plant.evaluate(&g, o) {
            Some((iae, ms)) => {
                if ms <= o.ms_max && iae < best.1 {
                    best = (g, iae, ms);
                }
                iae + penalty * (ms - o.ms_max).max(0.0)
            }
            None => f64::INFINITY,
        }
    };
    let m = nelder_mead(&mut f, &x0, 0.2, 1e-7, 1e-5, 600);
    evaluations += m.evaluations;
    Some(RobustRow {
        gains: best.0,
        iae_load: best.1,
        ms: best.2,
        seed,
        seed_iae,
        evaluations,
    })
}
