//! PID tuning rules for a first-order-plus-dead-time plant K e^(−Ls)/(T s + 1): the
//! tables of Ziegler–Nichols (reaction curve and ultimate cycle), Cohen–Coon (the classic
//! 1953 table and the angular-bench thesis's Table 3 variant), SIMC (Skogestad) and AMIGO
//! (Åström–Hägglund), and the discrete velocity-form coefficients q0, q1, q2 of the bench
//! thesis's eq. (2.47).
//!
//! Every controller is the ideal (ISA) PID Kc (1 + 1/(Ti s) + Td s); `ti` is `None` for a
//! P controller and `td` is `None` for P and PI, as the tables print them. The plant's
//! (K, T, L) come from a model or from step data through [`crate::ident::fopdt_from_step`].

mod damping;
mod eval;
mod exact;
mod fit;
mod loopshape;
mod optim;
mod robust;

pub use damping::{DampingPi, damping_pi, zeta_from_overshoot};
pub use eval::{
    Criterion, GridPoint, GridRange, GridResult, LoopMetrics, LoopOptions, LoopPlant,
    MAX_LOOP_SAMPLES, Optimum, PidPoint, Specs, Structure, grid_k_a, grid_pid, model_step_metrics,
    optimize_pid, pid_step_metrics,
};
pub use fit::fopdt_from_model;
pub use loopshape::{
    DEFAULT_PI_PHASE_DEG, DEFAULT_PID_PHASE_DEG, LoopShape, LoopShapeOptions, ShapedPid, loopshape,
};
pub use optim::{Minimum, nelder_mead};
pub use robust::{RobustOptions, RobustRow, RobustTuning, load_disturbance_metrics, robust_pid};

use super::Result;
use crate::error::DesignError;
use crate::lti::{Domain, Tf};
use crate::plants::Fopdt;

/// Errors unless `sys` is a continuous SISO model: the plant of `what`; `hint` (starting
/// with its separator) says what to do with a discrete one.
pub(crate) fn continuous_siso(
    sys: &crate::lti::StateSpace,
    what: &'static str,
    hint: &'static str,
) -> Result<()> {
    if sys.p() != 1 || sys.m() != 1 {
        return Err(crate::ModelError::NotSiso {
            what,
            outputs: sys.p(),
            inputs: sys.m(),
        }
        .into());
    }
    if sys.domain().is_discrete() {
        return Err(DesignError::Domain {
            design: what,
            needs: "continuous",
            hint,
        });
    }
    Ok(())
}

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
        self.incremental_in(ts)
    }

    /// [`PidGains::incremental`] in `R` (f32 for a single-precision device): the q's
    /// formed in f64, then rounded once.
    pub fn incremental_in<R: tiller_core::Real>(
        &self,
        ts: f64,
    ) -> Result<tiller_core::IncrementalPid<R>> {
        Ok(tiller_core::IncrementalPid::new(
            self.q(ts)?.map(R::from_f64),
        ))
    }

    /// The positional runtime [`tiller_core::Pid`] of this tuning at sample time `ts`,
    /// with derivative filter `n` (`None`: unfiltered) and set-point weights `b`, `c`
    /// (1, 1: the ideal PID on the error; c = 0: derivative on the measurement).
    ///
    /// ```
    /// use tiller::design::PidGains;
    /// let g = PidGains { kc: 2.0, ti: Some(4.0), td: None };
    /// let mut c = g.positional(0.1, None, 1.0, 1.0)?;
    /// // u(0) = Kc e(0); then the integral adds Kc h/Ti e per sample.
    /// assert_eq!(c.update(1.0, 0.0), 2.0);
    /// assert!((c.update(1.0, 0.0) - 2.05).abs() < 1e-15);
    /// # Ok::<(), tiller::DesignError>(())
    /// ```
    pub fn positional(
        &self,
        ts: f64,
        n: Option<f64>,
        b: f64,
        c: f64,
    ) -> Result<tiller_core::Pid<f64>> {
        let p = tiller_core::PidParams {
            kc: self.kc,
            ti: self.ti,
            td: self.td.unwrap_or(0.0),
            n,
            b,
            c,
            h: ts,
        };
        tiller_core::Pid::new(p).ok_or(DesignError::Parameter {
            name: "ts",
            value: ts,
            need: "ts > 0, Ti > 0, Td >= 0 and a filter N > 0 (when given)",
        })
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
    /// Internal model control (Rivera, Morari and Skogestad 1986) with the filter time
    /// constant λ = L: the PI of the delay-free inversion and the PID of the first-order
    /// Padé inversion.
    Imc,
}

impl Rule {
    /// Every rule, in the order above.
    pub const ALL: [Rule; 7] = [
        Rule::ZieglerNichols,
        Rule::ZieglerNicholsClosed,
        Rule::CohenCoon,
        Rule::CohenCoonThesis,
        Rule::Simc,
        Rule::Amigo,
        Rule::Imc,
    ];

    /// The rule's name as the CLI spells it (`zn`, `zn-closed`, `cc`, `cc-thesis`, `simc`,
    /// `amigo`, `imc`).
    pub fn name(self) -> &'static str {
        match self {
            Rule::ZieglerNichols => "zn",
            Rule::ZieglerNicholsClosed => "zn-closed",
            Rule::CohenCoon => "cc",
            Rule::CohenCoonThesis => "cc-thesis",
            Rule::Simc => "simc",
            Rule::Amigo => "amigo",
            Rule::Imc => "imc",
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
/// | `imc` | — | T/(K(λ + L)), T | (2T + L)/(K(2λ + L)), T + L/2, TL/(2T + L), λ = L |
///
/// IMC: λ = L is the moderate choice of Rivera et al.'s Table 1 range (λ > 0.8 L for the
/// PID, λ > 1.7 L for a robust PI; the PI at λ = L is faster and less robust than that).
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
        Rule::Imc => {
            let lam = l;
            (
                None,
                row(t / (k * (lam + l)), Some(t), None),
                row(
                    (2.0 * t + l) / (k * (2.0 * lam + l)),
                    Some(t + 0.5 * l),
                    Some(t * l / (2.0 * t + l)),
                ),
            )
        }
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
    ///
    /// ```
    /// let c = tiller::design::PidGains { kc: 2.0, ti: Some(4.0), td: None }.tf()?;
    /// assert_eq!((c.num().coeffs(), c.den().coeffs()), (&[8.0, 2.0][..], &[4.0, 0.0][..]));
    /// # Ok::<(), tiller::DesignError>(())
    /// ```
    pub fn tf(&self) -> Result<Tf> {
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
