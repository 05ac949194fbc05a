//! Loop shaping as MATLAB's `pidtune`: the PI or PID whose open loop C·G crosses 0 dB at a
//! chosen ωc with a chosen phase margin, solved exactly from C(jωc) G(jωc) = 1∠(−180° + PM).

use super::PidGains;
use crate::analysis::{bode, default_frequencies, margin_tf, sensitivity_peaks_tf};
use crate::c64;
use crate::design::Result;
use crate::error::DesignError;
use crate::lti::{StateSpace, ss2tf};

/// The controller's phase at ωc when no ωc is given, degrees: the PI's −30° puts its zero
/// at ωc/√3 (Ti = √3/ωc), a little below the crossover; the PID's 0° (with Ti = 4 Td: Ti =
/// 2/ωc, Td = 0.5/ωc) spends no phase at ωc, its lead above ωc offsetting the integral's
/// lag below. See [`loopshape`].
pub const DEFAULT_PI_PHASE_DEG: f64 = -30.0;
/// See [`DEFAULT_PI_PHASE_DEG`].
pub const DEFAULT_PID_PHASE_DEG: f64 = 0.0;

/// Above this peak sensitivity a shaped loop is warned as fragile.
const MS_WARN: f64 = 2.0;

/// The targets of [`loopshape`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopShapeOptions {
    /// Gain-crossover frequency ωc, rad/s; `None` for the default choice.
    pub wc: Option<f64>,
    /// Phase margin, degrees (MATLAB's default 60).
    pub pm_deg: f64,
}

impl Default for LoopShapeOptions {
    fn default() -> Self {
        LoopShapeOptions {
            wc: None,
            pm_deg: 60.0,
        }
    }
}

/// One loop-shaped controller and what its loop achieves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapedPid {
    /// The ideal PID Kc (1 + 1/(Ti s) + Td s) (PI: `td` is `None`).
    pub gains: PidGains,
    /// The ωc it was designed at, rad/s.
    pub design_wc: f64,
    /// The achieved loop's margins (as [`crate::analysis::margin`]): its gain crossover
    /// (`None` if |L| never crosses 1), phase margin, gain margin (`None` when infinite).
    pub wc: Option<f64>,
    /// Achieved phase margin, degrees.
    pub pm_deg: Option<f64>,
    /// Achieved gain margin, dB.
    pub gm_db: Option<f64>,
    /// Peak sensitivity Ms of the loop.
    pub ms: f64,
}

/// The PI and PID rows of [`loopshape`]; a structure that cannot reach the target is
/// `None` with the reason in `warnings`.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopShape {
    /// The PI.
    pub pi: Option<ShapedPid>,
    /// The PID with Ti = 4 Td.
    pub pid: Option<ShapedPid>,
    /// Why a row is missing; where the achieved loop differs from the target.
    pub warnings: Vec<String>,
}

/// Loop shaping (MATLAB's `pidtune` with a crossover frequency and `PhaseMargin`): for the
/// continuous SISO plant G (its delay included exactly), the PI Kc (1 + 1/(Ti s)) and the
/// PID Kc (1 + 1/(Ti s) + Td s) with Ti = 4 Td (the PID's extra degree of freedom fixed as
/// the classical double zero's neighbourhood: its zeros are real and near 1/(2 Td)) whose
/// loop gain C(jωc) G(jωc) is exactly 1∠(−180° + PM).
///
/// With G(jωc) = |G| e^{jφ} the controller's phase must be θ = −180° + PM − φ (wrapped):
/// - PI: C(jω) = Kc (1 − j/(ωTi)), phase in (−90°, 0): Kc = cos θ/|G|, Ki = −ωc sin θ/|G|.
/// - PID: phase atan(x/4 − 1/x) with x = ωc Ti, so x = 2 tan θ + 2√(tan²θ + 1) for any θ in
///   (−90°, 90°), and Kc = cos θ/|G|.
///
/// Without `wc`, ωc is where the plant's phase is −180° + PM − θ₀ with the controller phase
/// θ₀ = [`DEFAULT_PI_PHASE_DEG`] (PI) or [`DEFAULT_PID_PHASE_DEG`] (PID), the lowest such
/// frequency: the fastest crossover at which the controller spends only that much phase —
/// a larger lag (a PI zero nearer ωc) would speed the integral action but push ωc down, a
/// smaller one would leave integral action too slow to reject load disturbances. Each row
/// reports the margins and Ms its loop achieves (a second gain crossover can make them
/// differ from the targets: that is warned, as is Ms > 2). An ideal PID's gain grows
/// without bound: on a plant with a delay its gain margin is set by the high-frequency
/// gain Kc Td lim sG(s), and can be small even at a 60° phase margin.
///
/// ```
/// use tiller::design::{LoopShapeOptions, loopshape};
/// use tiller::lti::{Domain, Tf, tf2ss};
/// // MATLAB's pidtune documentation: PI on 1/(s + 1)³ at ωc = 0.5205, PM 60°.
/// let g = tf2ss(&Tf::new(&[1.0], &[1.0, 3.0, 3.0, 1.0], Domain::Continuous)?)?;
/// let r = loopshape(&g, &LoopShapeOptions { wc: Some(0.5205), pm_deg: 60.0 })?;
/// let (kp, ki, _) = r.pi.unwrap().gains.parallel();
/// assert!((kp - 1.14).abs() < 0.005 && (ki - 0.454).abs() < 0.0005);
/// # Ok::<(), tiller::DesignError>(())
/// ```
pub fn loopshape(plant: &StateSpace, o: &LoopShapeOptions) -> Result<LoopShape> {
    super::continuous_siso(
        plant,
        "loopshape",
        ": convert the plant with d2c (the q's are then formed at the given ts)",
    )?;
    if !(o.pm_deg > 0.0 && o.pm_deg < 180.0) {
        return Err(DesignError::Parameter {
            name: "pm",
            value: o.pm_deg,
            need: "a phase margin in (0, 180) degrees",
        });
    }
    if let Some(wc) = o.wc
        && !(wc > 0.0 && wc.is_finite())
    {
        return Err(DesignError::Parameter {
            name: "wc",
            value: wc,
            need: "a crossover frequency > 0 rad/s",
        });
    }
    let tf = ss2tf(&plant.without_delays())?;
    let g_tf = tf.get(0, 0).clone();
    let delay = plant.io_delay()[(0, 0)];
    let mut warnings = Vec::new();
    let mut rows = [None, None];
    for (r, (name, theta0)) in [("PI", DEFAULT_PI_PHASE_DEG), ("PID", DEFAULT_PID_PHASE_DEG)]
        .into_iter()
        .enumerate()
    {
        let wc = match o.wc {
            Some(w) => w,
            None => match phase_crossing(plant, -180.0 + o.pm_deg - theta0)? {
                Some(w) => w,
                None => {
                    warnings.push(format!(
                        "{name}: the plant's phase never reaches {}°, where the default crossover is; give wc",
                        -180.0 + o.pm_deg - theta0
                    ));
                    continue;
                }
            },
        };
        let g = crate::analysis::freqresp(plant, &[wc])?.at(0, 0, 0);
        let theta = wrap_deg(-180.0 + o.pm_deg - g.arg().to_degrees());
        let gains = match solve(r == 1, wc, theta, g) {
            Ok(gains) => gains,
            Err(why) => {
                warnings.push(format!("{name} at wc = {wc} rad/s: {why}"));
                continue;
            }
        };
        let l = gains.tf()?.series(&g_tf)?;
        let m = margin_tf(&l, delay)?;
        let ms = sensitivity_peaks_tf(&l, delay)?.ms;
        if m.pm_deg.is_none_or(|pm| (pm - o.pm_deg).abs() > 1e-6) {
            warnings.push(format!(
                "{name}: the loop has another gain crossover; its smallest phase margin is {:?}°, not the {}° designed at {wc} rad/s",
                m.pm_deg, o.pm_deg
            ));
        }
        if ms > MS_WARN {
            warnings.push(format!(
                "{name}: Ms = {ms:.3} > {MS_WARN}: a fragile loop (a lower wc or a larger margin is more robust)"
            ));
        }
        rows[r] = Some(ShapedPid {
            gains,
            design_wc: wc,
            wc: m.wcp,
            pm_deg: m.pm_deg,
            gm_db: m.gm_db,
            ms,
        });
    }
    if rows.iter().all(Option::is_none) {
        return Err(DesignError::Unreachable(format!(
            "no PI or PID reaches the loop-shaping target: {}",
            warnings.join("; ")
        )));
    }
    Ok(LoopShape {
        pi: rows[0],
        pid: rows[1],
        warnings,
    })
}

/// The controller of phase `theta` (degrees) and gain 1/|g| at ωc.
fn solve(pid: bool, wc: f64, theta: f64, g: c64) -> core::result::Result<PidGains, String> {
    let gm = g.norm();
    if !(gm > 0.0 && gm.is_finite()) {
        return Err(format!("the plant's gain there is {gm}"));
    }
    let th = theta.to_radians();
    if pid {
        if theta.abs() >= 90.0 {
            return Err(format!(
                "needs {theta:.2}° of controller phase; a PID gives between -90° and 90°"
            ));
        }
        let t = th.tan();
        let x = 2.0 * t + 2.0 * (t * t + 1.0).sqrt();
        let ti = x / wc;
        Ok(PidGains {
            kc: th.cos() / gm,
            ti: Some(ti),
            td: Some(ti / 4.0),
        })
    } else {
        if !(theta < 0.0 && theta > -90.0) {
            return Err(format!(
                "needs {theta:.2}° of controller phase; a PI gives between -90° and 0° (lower the phase margin or move wc)"
            ));
        }
        let kc = th.cos() / gm;
        let ki = -wc * th.sin() / gm;
        Ok(PidGains {
            kc,
            ti: Some(kc / ki),
            td: None,
        })
    }
}

/// An angle in degrees wrapped into (−180, 180].
fn wrap_deg(x: f64) -> f64 {
    let mut y = x % 360.0;
    if y > 180.0 {
        y -= 360.0;
    }
    if y <= -180.0 {
        y += 360.0;
    }
    y
}

/// The lowest frequency where the plant's unwrapped phase falls to `target` degrees:
/// bracketed on a 2000-point sweep two decades beyond the automatic range, then bisected.
fn phase_crossing(plant: &StateSpace, target: f64) -> Result<Option<f64>> {
    let auto = default_frequencies(plant, 2);
    let (lo, hi) = (auto[0] / 100.0, auto[1] * 100.0);
    let w = crate::analysis::logspace(lo, hi, 2000);
    let ph = &bode(plant, &w)?.phase_deg[0][0];
    let Some(k) = (1..w.len()).find(|&k| ph[k - 1] > target && ph[k] <= target) else {
        return Ok(None);
    };
    let (mut a, mut b) = (w[k - 1], w[k]);
    for _ in 0..100 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        // The phase at m on the same branch: bode anchors it at the same asymptote.
        let p = bode(plant, &[m])?.phase_deg[0][0][0];
        if p > target {
            a = m;
        } else {
            b = m;
        }
    }
    Ok(Some(0.5 * (a + b)))
}
