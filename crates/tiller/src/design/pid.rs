//! PID tuning rules for a first-order-plus-dead-time plant K e^(−Ls)/(T s + 1): the
//! tables of Ziegler–Nichols (reaction curve and ultimate cycle), Cohen–Coon (the classic
//! 1953 table and the angular-bench thesis's Table 3 variant), SIMC (Skogestad) and AMIGO
//! (Åström–Hägglund), and the discrete velocity-form coefficients q0, q1, q2 of the bench
//! thesis's eq. (2.47).
//!
//! Every controller is the ideal (ISA) PID Kc (1 + 1/(Ti s) + Td s); `ti` is `None` for a
//! P controller and `td` is `None` for P and PI, as the tables print them. The plant's
//! (K, T, L) come from a model or from step data through [`crate::ident::fopdt_from_step`].

use super::Result;
use crate::discretize::{Method, c2d};
use crate::error::DesignError;
use crate::lti::{Domain, StateSpace, Tf, tf2ss};
use crate::metrics::{StepInfoOptions, step_info};
use crate::plants::Fopdt;

/// One controller of a rule table: the ideal PID Kc (1 + 1/(Ti s) + Td s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidGains {
    /// Proportional gain Kc.
    pub kc: f64,
    /// Integral time Ti (s); `None` without integral action.
    pub ti: Option<f64>,
    /// Derivative time Td (s); `None` without derivative action.
    pub td: Option<f64>,
}

impl PidGains {
    /// The parallel gains (Kp, Ki, Kd) = (Kc, Kc/Ti, Kc Td) of MATLAB's `pid(Kp, Ki, Kd)`.
    pub fn parallel(&self) -> (f64, f64, f64) {
        (
            self.kc,
            self.ti.map_or(0.0, |ti| self.kc / ti),
            self.td.map_or(0.0, |td| self.kc * td),
        )
    }

    /// The coefficients of the velocity form u(k) = u(k−1) + q0 e(k) + q1 e(k−1) + q2 e(k−2)
    /// at sample time `ts` (the bench thesis's eq. 2.47: trapezoidal integral,
    /// backward-difference derivative):
    /// q0 = Kc (1 + Ts/(2 Ti) + Td/Ts), q1 = −Kc (1 − Ts/(2 Ti) + 2 Td/Ts), q2 = Kc Td/Ts,
    /// with Ts/(2 Ti) = 0 without integral action; always three entries.
    ///
    /// ```
    /// use tiller::design::PidGains;
    /// let c = PidGains { kc: 2.0, ti: Some(0.5), td: Some(0.1) };
    /// let q = c.q(0.01)?;
    /// assert!((q[0] - 2.0 * (1.0 + 0.01 + 10.0)).abs() < 1e-12);
    /// assert!((q.iter().sum::<f64>() - 2.0 * 0.01 / 0.5).abs() < 1e-12); // Σq = Kc Ts/Ti
    /// # Ok::<(), tiller::DesignError>(())
    /// ```
    pub fn q(&self, ts: f64) -> Result<[f64; 3]> {
        if !crate::lti::valid_ts(ts) {
            return Err(DesignError::Model(crate::ModelError::BadSampleTime(ts)));
        }
        let i = self.ti.map_or(0.0, |ti| ts / (2.0 * ti));
        let d = self.td.map_or(0.0, |td| td / ts);
        Ok([
            self.kc * (1.0 + i + d),
            -self.kc * (1.0 - i + 2.0 * d),
            self.kc * d,
        ])
    }
}

impl PidGains {
    /// The tiller-core runtime of this controller at sample time `ts`: the incremental PID
    /// with the q's of [`PidGains::q`], what the firmware runs.
    ///
    /// ```
    /// use tiller::design::PidGains;
    /// let mut c = PidGains { kc: 2.0, ti: Some(1.0), td: None }.incremental(0.1)?;
    /// assert_eq!(c.update(1.0, 0.0), 2.0 * (1.0 + 0.05)); // q0 e(0)
    /// # Ok::<(), tiller::DesignError>(())
    /// ```
    pub fn incremental(&self, ts: f64) -> Result<tiller_core::IncrementalPid<f64>> {
        Ok(tiller_core::IncrementalPid::new(self.q(ts)?))
    }
}

/// A tuning rule of [`tune_fopdt`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    /// Ziegler–Nichols open loop (reaction curve, 1942).
    ZieglerNichols,
    /// Ziegler–Nichols closed loop (ultimate cycle), Ku and Pu from [`ultimate_fopdt`].
    ZieglerNicholsClosed,
    /// Cohen–Coon, the classic 1953 table.
    CohenCoon,
    /// Cohen–Coon as the angular-bench thesis's Table 3 prints it (its PI Ti differs from
    /// the classic one).
    CohenCoonThesis,
    /// Skogestad's SIMC with the closed-loop time constant τc = L (PI only).
    Simc,
    /// Åström–Hägglund's AMIGO (PI and PID).
    Amigo,
}

impl Rule {
    /// Every rule, in the order above.
    pub const ALL: [Rule; 6] = [
        Rule::ZieglerNichols,
        Rule::ZieglerNicholsClosed,
        Rule::CohenCoon,
        Rule::CohenCoonThesis,
        Rule::Simc,
        Rule::Amigo,
    ];

    /// The rule's name as the CLI spells it (`zn`, `zn-closed`, `cc`, `cc-thesis`, `simc`,
    /// `amigo`).
    pub fn name(self) -> &'static str {
        match self {
            Rule::ZieglerNichols => "zn",
            Rule::ZieglerNicholsClosed => "zn-closed",
            Rule::CohenCoon => "cc",
            Rule::CohenCoonThesis => "cc-thesis",
            Rule::Simc => "simc",
            Rule::Amigo => "amigo",
        }
    }

    /// The rule named `s` (also `ziegler-nichols` for `zn` and `cohen-coon` for `cc`).
    pub fn parse(s: &str) -> Option<Rule> {
        match s {
            "ziegler-nichols" => Some(Rule::ZieglerNichols),
            "cohen-coon" => Some(Rule::CohenCoon),
            _ => Rule::ALL.into_iter().find(|r| r.name() == s),
        }
    }
}

/// The P, PI and PID rows of a rule (a row is `None` where the rule has none) and the
/// warnings of using it outside its range.
#[derive(Clone, Debug, PartialEq)]
pub struct RuleTuning {
    /// P controller.
    pub p: Option<PidGains>,
    /// PI controller.
    pub pi: Option<PidGains>,
    /// PID controller.
    pub pid: Option<PidGains>,
    /// E.g. Cohen–Coon used at L/T outside 0.1–1, with the range.
    pub warnings: Vec<String>,
    /// (Ku, Pu) for the closed-loop rule.
    pub ultimate: Option<(f64, f64)>,
}

fn row(kc: f64, ti: Option<f64>, td: Option<f64>) -> Option<PidGains> {
    Some(PidGains { kc, ti, td })
}

/// The rule's table for the plant `g`, with r = L/T and T/(K L) as the tables write them:
///
/// | rule | P Kc | PI Kc, Ti | PID Kc, Ti, Td |
/// |---|---|---|---|
/// | `zn` | T/(KL) | 0.9 T/(KL), L/0.3 | 1.2 T/(KL), 2L, 0.5L |
/// | `zn-closed` | 0.5 Ku | 0.45 Ku, Pu/1.2 | 0.6 Ku, Pu/2, Pu/8 (Ku, Pu of [`ultimate_fopdt`]) |
/// | `cc` | (T/(KL))(1 + r/3) | (T/(KL))(0.9 + r/12), L(30 + 3r)/(9 + 20r) | (T/(KL))(4/3 + r/4), L(32 + 6r)/(13 + 8r), 4L/(11 + 2r) |
/// | `cc-thesis` | (1.03 + 0.35r) T/(KL) | (0.9 + 0.083r) T/(KL), L(0.9 + 0.083r)/(1.27 + 0.6r) | (1.35 + 0.25r) T/(KL), L(1.35 + 0.25r)/(0.52 + 0.33r), 0.5L/(1.35 + 0.25r) |
/// | `simc` | — | T/(K(τc + L)), min(T, 4(τc + L)), τc = L | — |
/// | `amigo` | — | 0.15/K + (0.35 − LT/(L + T)²) T/(KL), 0.35L + 13LT²/(T² + 12LT + 7L²) | (0.2 + 0.45 T/L)/K, L(0.4L + 0.8T)/(L + 0.1T), 0.5LT/(0.3L + T) |
///
/// The rules need a dead time: L ≤ 0 is an error naming L. Cohen–Coon (both tables) warns
/// outside 0.1 ≤ L/T ≤ 1, the range its tables were fitted on.
///
/// ```
/// use tiller::design::{Rule, tune_fopdt};
/// use tiller::plants::Fopdt;
/// // The angular bench (Table 8, L = 0.3 T) and its Ziegler–Nichols PID of Table 9.
/// let t = tune_fopdt(Rule::ZieglerNichols, &Fopdt::new(0.6365, 3.7412, 1.1224)?)?;
/// let pid = t.pid.unwrap();
/// assert!((pid.kc - 6.2843).abs() < 5e-4 && (pid.ti.unwrap() - 2.2448).abs() < 5e-4);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn tune_fopdt(rule: Rule, g: &Fopdt) -> Result<RuleTuning> {
    let (k, t, l) = (g.k, g.tau, g.l);
    if l <= 0.0 {
        return Err(DesignError::Parameter {
            name: "fopdt.l",
            value: l,
            need: "a dead time L > 0 (the tuning rules divide by it)",
        });
    }
    if k == 0.0 {
        return Err(DesignError::Parameter {
            name: "fopdt.k",
            value: k,
            need: "a nonzero static gain K",
        });
    }
    let r = l / t;
    let a = t / (k * l);
    let mut warnings = Vec::new();
    let (p, pi, pid) = match rule {
        Rule::ZieglerNicholsClosed => {
            let (ku, pu) = ultimate_fopdt(g)?;
            let mut t = ziegler_nichols_closed(ku, pu)?;
            t.ultimate = Some((ku, pu));
            return Ok(t);
        }
        Rule::ZieglerNichols => (
            row(a, None, None),
            row(0.9 * a, Some(l / 0.3), None),
            row(1.2 * a, Some(2.0 * l), Some(0.5 * l)),
        ),
        Rule::CohenCoon | Rule::CohenCoonThesis => {
            if !(0.1..=1.0).contains(&r) {
                warnings.push(format!(
                    "Cohen-Coon is fitted for 0.1 <= L/T <= 1; this plant has L/T = {r:.4}"
                ));
            }
            if rule == Rule::CohenCoon {
                (
                    row(a * (1.0 + r / 3.0), None, None),
                    row(
                        a * (0.9 + r / 12.0),
                        Some(l * (30.0 + 3.0 * r) / (9.0 + 20.0 * r)),
                        None,
                    ),
                    row(
                        a * (4.0 / 3.0 + r / 4.0),
                        Some(l * (32.0 + 6.0 * r) / (13.0 + 8.0 * r)),
                        Some(4.0 * l / (11.0 + 2.0 * r)),
                    ),
                )
            } else {
                let (pi_c, pid_c) = (0.9 + 0.083 * r, 1.35 + 0.25 * r);
                (
                    row((1.03 + 0.35 * r) * a, None, None),
                    row(pi_c * a, Some(l * pi_c / (1.27 + 0.6 * r)), None),
                    row(
                        pid_c * a,
                        Some(l * pid_c / (0.52 + 0.33 * r)),
                        Some(0.5 * l / pid_c),
                    ),
                )
            }
        }
        Rule::Simc => {
            let tc = l;
            (
                None,
                row(t / (k * (tc + l)), Some(t.min(4.0 * (tc + l))), None),
                None,
            )
        }
        Rule::Amigo => (
            None,
            row(
                0.15 / k + (0.35 - l * t / (l + t).powi(2)) * a,
                Some(0.35 * l + 13.0 * l * t * t / (t * t + 12.0 * l * t + 7.0 * l * l)),
                None,
            ),
            row(
                (0.2 + 0.45 * t / l) / k,
                Some(l * (0.4 * l + 0.8 * t) / (l + 0.1 * t)),
                Some(0.5 * l * t / (0.3 * l + t)),
            ),
        ),
    };
    Ok(RuleTuning {
        p,
        pi,
        pid,
        warnings,
        ultimate: None,
    })
}

/// Ziegler–Nichols closed loop (ultimate cycle) from the ultimate gain `ku` and period
/// `pu` (s): P 0.5 Ku; PI 0.45 Ku, Ti = Pu/1.2; PID 0.6 Ku, Ti = Pu/2, Td = Pu/8.
///
/// ```
/// let t = tiller::design::ziegler_nichols_closed(4.0, 2.0)?;
/// assert_eq!(t.pid.unwrap().td, Some(0.25));
/// # Ok::<(), tiller::DesignError>(())
/// ```
pub fn ziegler_nichols_closed(ku: f64, pu: f64) -> Result<RuleTuning> {
    for (name, value) in [("ku", ku), ("pu", pu)] {
        if !(value > 0.0 && value.is_finite()) {
            return Err(DesignError::Parameter {
                name,
                value,
                need: "a finite value > 0",
            });
        }
    }
    Ok(RuleTuning {
        p: row(0.5 * ku, None, None),
        pi: row(0.45 * ku, Some(pu / 1.2), None),
        pid: row(0.6 * ku, Some(pu / 2.0), Some(pu / 8.0)),
        warnings: Vec::new(),
        ultimate: None,
    })
}

impl PidGains {
    /// The bench thesis's optimisation structure Gc = K (s + a)²/s as an ideal PID:
    /// Kc = 2aK, Ti = 2/a, Td = 1/(2a) (so Kc Td = K and Kc/Ti = K a²).
    pub fn from_k_a(k: f64, a: f64) -> Result<PidGains> {
        if !(a > 0.0 && a.is_finite() && k.is_finite()) {
            return Err(DesignError::Parameter {
                name: "a",
                value: a,
                need: "a finite zero location a > 0 (and a finite K)",
            });
        }
        Ok(PidGains {
            kc: 2.0 * a * k,
            ti: Some(2.0 / a),
            td: Some(0.5 / a),
        })
    }

    /// C(s) = Kc (Ti Td s² + Ti s + 1)/(Ti s) (an improper transfer function with
    /// derivative action, as the ideal PID is).
    fn tf(&self) -> Result<Tf> {
        let (num, den) = match (self.ti, self.td) {
            (None, None) => (vec![self.kc], vec![1.0]),
            (None, Some(td)) => (vec![self.kc * td, self.kc], vec![1.0]),
            (Some(ti), td) => (
                vec![self.kc * ti * td.unwrap_or(0.0), self.kc * ti, self.kc],
                vec![ti, 0.0],
            ),
        };
        Ok(Tf::new(&num, &den, Domain::Continuous)?)
    }
}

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
    if !(o.t_final > 0.0 && o.t_final.is_finite()) {
        return Err(DesignError::Parameter {
            name: "t_final",
            value: o.t_final,
            need: "a finite duration > 0",
        });
    }
    let p = Tf::new(&[plant.k], &[plant.tau, 1.0], Domain::Continuous)?
        .series(&crate::discretize::pade(plant.l, o.pade_order)?)?;
    let l = c.tf()?.series(&p)?;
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
fn step_samples(sys: &StateSpace, n: usize) -> Vec<f64> {
    let nx = sys.n();
    let a: Vec<f64> = super::row_major(sys.a());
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

/// The damping ratio ζ of a second-order step with overshoot `percent`:
/// Mp = exp(−ζπ/√(1 − ζ²)), so ζ = −ln Mp/√(π² + ln² Mp) (Mp as a fraction). Needs
/// 0 < percent < 100.
///
/// ```
/// // The USV thesis's DLQT-I surge overshoot 3.77 % gives its PI's zeta = 0.72.
/// let z = tiller::design::zeta_from_overshoot(3.77)?;
/// assert!((z - 0.72).abs() < 0.005);
/// # Ok::<(), tiller::DesignError>(())
/// ```
pub fn zeta_from_overshoot(percent: f64) -> Result<f64> {
    if !(percent > 0.0 && percent < 100.0) {
        return Err(DesignError::Parameter {
            name: "overshoot",
            value: percent,
            need: "0 < overshoot < 100 (percent)",
        });
    }
    let l = (percent / 100.0).ln();
    Ok(-l / (std::f64::consts::PI.powi(2) + l * l).sqrt())
}

/// A PI placed by damping ratio ([`damping_pi`]).
#[derive(Clone, Debug, PartialEq)]
pub struct DampingPi {
    /// ζ from the overshoot.
    pub zeta: f64,
    /// The PI Kc (1 + 1/(Ti s)) (`td` is `None`).
    pub pi: PidGains,
    /// Ki = Kc/Ti.
    pub ki: f64,
    /// The two closed-loop poles.
    pub poles: [crate::c64; 2],
}

/// The USV thesis's root-locus PI (its appendix B): for the first-order plant
/// K/(T s + 1) and a PI whose zero is fixed at −1/Ti, the gain Kc at which the closed-loop
/// poles have the damping ratio of a `overshoot` percent step. With b = K/T, a = 1/T the
/// characteristic polynomial is s² + (a + b Kc) s + b Kc/Ti, so ζ holds where
/// (a + b Kc)² = 4ζ² b Kc/Ti: a quadratic in Kc; of its positive roots the smaller is
/// taken. Its discriminant is 16ζ²b²(ζ²/Ti − a)/Ti, so the locus reaches ζ only when
/// Ti ≤ ζ² T (the zero at least 1/ζ² times as far left as the plant's pole); a larger Ti
/// is an error naming Ti, and K must be positive.
///
/// ```
/// use tiller::design::damping_pi;
/// let d = damping_pi(1.0, 1.0, 4.3, 0.5)?;
/// let p = d.poles[0];
/// assert!((-p.re / p.norm() - d.zeta).abs() < 1e-9); // the poles have that zeta
/// # Ok::<(), tiller::DesignError>(())
/// ```
pub fn damping_pi(k: f64, t: f64, overshoot: f64, ti: f64) -> Result<DampingPi> {
    let zeta = zeta_from_overshoot(overshoot)?;
    for (name, value) in [("t", t), ("ti", ti)] {
        if !(value > 0.0 && value.is_finite()) {
            return Err(DesignError::Parameter {
                name,
                value,
                need: "a finite time > 0",
            });
        }
    }
    if !(k.is_finite() && k > 0.0) {
        return Err(DesignError::Parameter {
            name: "k",
            value: k,
            need: "a finite positive plant gain (the PI gain sought is positive)",
        });
    }
    let (a, b) = (1.0 / t, k / t);
    // b² Kc² + (2ab − 4ζ²b/Ti) Kc + a² = 0.
    let (qa, qb, qc) = (b * b, 2.0 * a * b - 4.0 * zeta * zeta * b / ti, a * a);
    let disc = qb * qb - 4.0 * qa * qc;
    let roots = if disc >= 0.0 {
        let s = disc.sqrt();
        // The root without cancellation, then the other from the product qc/qa.
        let r1 = (-qb - qb.signum() * s) / (2.0 * qa);
        vec![r1, qc / (qa * r1)]
    } else {
        Vec::new()
    };
    let kc = roots
        .into_iter()
        .filter(|&r| r > 0.0 && r.is_finite())
        .min_by(f64::total_cmp)
        .ok_or(DesignError::Parameter {
            name: "ti",
            value: ti,
            need: "Ti <= zeta^2 T, the PI zeros from which the root locus reaches the damping ratio",
        })?;
    let (c1, c0) = (a + b * kc, b * kc / ti);
    let d = c1 * c1 - 4.0 * c0;
    let poles = if d < 0.0 {
        let im = (-d).sqrt() / 2.0;
        [
            crate::c64::new(-c1 / 2.0, im),
            crate::c64::new(-c1 / 2.0, -im),
        ]
    } else {
        let s = d.sqrt();
        [
            crate::c64::new((-c1 + s) / 2.0, 0.0),
            crate::c64::new((-c1 - s) / 2.0, 0.0),
        ]
    };
    Ok(DampingPi {
        zeta,
        pi: PidGains {
            kc,
            ti: Some(ti),
            td: None,
        },
        ki: kc / ti,
        poles,
    })
}

/// The ultimate gain Ku and period Pu of the plant K e^(−Ls)/(T s + 1) with its exact
/// delay: the phase crossover ωu solves ωL + atan(ωT) = π (the phase falls monotonically,
/// so the root is unique, in (0, π/L]; found by bisection to the last bit), then
/// Ku = 1/|G(jωu)| = √(1 + (ωu T)²)/|K| and Pu = 2π/ωu. The inputs of
/// [`ziegler_nichols_closed`] without a relay experiment.
///
/// ```
/// use tiller::design::ultimate_fopdt;
/// use tiller::plants::Fopdt;
/// let (ku, pu) = ultimate_fopdt(&Fopdt::new(1.0, 1.0, 1.0)?)?;
/// assert!((ku - 2.2618).abs() < 1e-4 && (pu - 3.0971).abs() < 1e-4);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn ultimate_fopdt(g: &Fopdt) -> Result<(f64, f64)> {
    if g.l <= 0.0 {
        return Err(DesignError::Parameter {
            name: "fopdt.l",
            value: g.l,
            need: "a dead time L > 0 (without one the phase never reaches -180 degrees)",
        });
    }
    if g.k == 0.0 {
        return Err(DesignError::Parameter {
            name: "fopdt.k",
            value: g.k,
            need: "a nonzero static gain K",
        });
    }
    let f = |w: f64| w * g.l + (w * g.tau).atan() - std::f64::consts::PI;
    let (mut lo, mut hi) = (0.0, std::f64::consts::PI / g.l);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let wu = 0.5 * (lo + hi);
    Ok((
        (1.0 + (wu * g.tau).powi(2)).sqrt() / g.k.abs(),
        2.0 * std::f64::consts::PI / wu,
    ))
}
