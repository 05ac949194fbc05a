//! A FOPDT K e^(−Ls)/(T s + 1) for the tuning rules from a model: its exact step
//! response, fitted as the bench thesis fits a measured one (its Figure 10).

use crate::design::Result;
use crate::discretize::{Method, c2d};
use crate::error::DesignError;
use crate::ident::{StepFit, fopdt_from_step};
use crate::lti::{Domain, StateSpace};
use crate::plants::Fopdt;

/// Samples of the fitted step response.
const SAMPLES: usize = 20_000;

/// The FOPDT of a stable SISO model whose dominant pole is real, fitted to its exact step
/// response by [`fopdt_from_step`] (`fit`: the tangent at the inflection point, as the
/// bench thesis's Figure 10, or the 28 %/63 % two-point method); K is the model's exact
/// DC gain. The response is sampled at 20 000 points over ten times the slowest time
/// constant plus the delay (exactly: ZOH of the continuous model, or the discrete model at
/// its own Ts). A dominant complex pair (an oscillating step that no FOPDT describes), an
/// unstable model or a zero DC gain is an error naming the reason.
///
/// ```
/// use tiller::design::fopdt_from_model;
/// use tiller::ident::StepFit;
/// use tiller::lti::{Domain, Tf, tf2ss};
/// // 2/((10 s + 1)(s + 1)): t28 = 4.3606 s and t63 = 11.0503 s of its exact step give
/// // T = 10.0345, L = 1.0158 (scipy's brentq on the closed form agrees).
/// let g = tf2ss(&Tf::new(&[2.0], &[10.0, 11.0, 1.0], Domain::Continuous)?)?;
/// let f = fopdt_from_model(&g, StepFit::TwoPoint)?;
/// assert!((f.k - 2.0).abs() < 1e-12);
/// assert!((f.tau - 10.0345).abs() < 2e-3 && (f.l - 1.0158).abs() < 2e-3);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn fopdt_from_model(sys: &StateSpace, fit: StepFit) -> Result<Fopdt> {
    if sys.p() != 1 || sys.m() != 1 {
        return Err(crate::ModelError::NotSiso {
            what: "a FOPDT fit",
            outputs: sys.p(),
            inputs: sys.m(),
        }
        .into());
    }
    let poles = sys.poles()?;
    let domain = sys.domain();
    // The rate of each pole: −Re s, with s = ln(z)/Ts for a discrete one.
    let rate = |p: crate::c64| match domain {
        Domain::Continuous => -p.re,
        Domain::Discrete(ts) => -p.norm().ln() / ts,
    };
    if let Some(p) = poles.iter().find(|&&p| !domain.is_stable_pole(p)) {
        return Err(DesignError::Unreachable(format!(
            "the model is unstable (pole {}): its step response has no FOPDT",
            crate::lti::fmt_complex(*p)
        )));
    }
    let dominant = poles
        .iter()
        .copied()
        .min_by(|a, b| rate(*a).total_cmp(&rate(*b)));
    let slowest = match dominant {
        Some(p) if p.im.abs() > 1e-9 * p.norm().max(1e-300) => {
            return Err(DesignError::Unreachable(format!(
                "no dominant real pole: the slowest poles are the complex pair {:.6} ± {:.6}i (an oscillating step); give [design] fopdt",
                p.re,
                p.im.abs()
            )));
        }
        Some(p) => 1.0 / rate(p),
        None => {
            return Err(DesignError::Unreachable(
                "the model is a static gain: no time constant to fit".into(),
            ));
        }
    };
    let k = sys.dcgain()?[(0, 0)];
    if !(k.is_finite() && k != 0.0) {
        return Err(DesignError::Parameter {
            name: "model DC gain",
            value: k,
            need: "a finite, nonzero DC gain",
        });
    }
    let delay = sys.io_delay()[(0, 0)];
    let (discrete, horizon) = match domain {
        Domain::Continuous => {
            let horizon = 10.0 * slowest + delay;
            let ts = horizon / SAMPLES as f64;
            (c2d(sys, ts, Method::Zoh)?, horizon)
        }
        Domain::Discrete(ts) => (sys.clone(), 10.0 * slowest + delay * ts),
    };
    let ts = discrete.ts().unwrap_or(1.0);
    let n = ((horizon / ts).ceil() as usize).max(8);
    let tr = crate::sim::step_response(&discrete, 0, n)
        .map_err(|e| DesignError::Unreachable(format!("the model's step response: {e}")))?;
    let f = fopdt_from_step(&tr.t, &tr.y, 1.0, fit)
        .map_err(|e| DesignError::Unreachable(format!("the FOPDT fit of the model's step: {e}")))?;
    Ok(Fopdt::new(k, f.tau, f.l)?)
}
