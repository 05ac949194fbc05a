//! First-order-plus-dead-time plants G(s) = K e^(−L s) / (τ s + 1), the model of process
//! reaction-curve tuning (Ziegler–Nichols, Cohen–Coon) and of the bench PID case study.

use crate::error::{ModelError, Result};
use crate::lti::{Domain, StateSpace, Tf, tf2ss};
use faer::Mat;

/// K e^(−L s) / (τ s + 1): gain `k`, time constant `tau` > 0, dead time `l` ≥ 0 (seconds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fopdt {
    /// Static gain K.
    pub k: f64,
    /// Time constant τ (s).
    pub tau: f64,
    /// Dead time L (s).
    pub l: f64,
}

impl Fopdt {
    /// Checks the parameters: finite, τ > 0, L ≥ 0.
    pub fn new(k: f64, tau: f64, l: f64) -> Result<Fopdt> {
        if !(k.is_finite() && tau.is_finite() && l.is_finite()) {
            return Err(ModelError::BadParameter(format!(
                "fopdt: K, tau and L must be finite, got {k}, {tau}, {l}"
            )));
        }
        if tau <= 0.0 {
            return Err(ModelError::BadParameter(format!(
                "fopdt: the time constant must be positive, got tau = {tau}"
            )));
        }
        if l < 0.0 {
            return Err(ModelError::BadParameter(format!(
                "fopdt: the dead time must be >= 0, got L = {l}"
            )));
        }
        Ok(Fopdt { k, tau, l })
    }

    /// The continuous model with the delay replaced by its (N, N) Padé approximant
    /// (MATLAB's `pade(.., N)`, [`crate::discretize::pade`]), N = 1 … 10; a zero dead time
    /// needs none.
    ///
    /// ```
    /// use tiller::plants::Fopdt;
    /// let g = Fopdt::new(2.0, 3.0, 0.5)?.pade(1)?;
    /// assert_eq!(g.n(), 2);
    /// assert!((g.dcgain()?[(0, 0)] - 2.0).abs() < 1e-12);
    /// # Ok::<(), tiller::ModelError>(())
    /// ```
    pub fn pade(&self, order: usize) -> Result<StateSpace> {
        if !(1..=10).contains(&order) {
            return Err(ModelError::BadParameter(format!(
                "fopdt: the Padé order must be 1 ... 10, got {order}"
            )));
        }
        let lag = Tf::new(&[self.k], &[self.tau, 1.0], Domain::Continuous)?;
        if self.l == 0.0 {
            return tf2ss(&lag);
        }
        let delay = crate::discretize::pade(self.l, order)?;
        tf2ss(&lag.series(&delay)?)
    }

    /// The exact discrete model at sample time `ts` with the input held between samples
    /// (ZOH): with L = d·Ts + ε (0 ≤ ε < Ts), a = e^(−Ts/τ) and e = e^(−(Ts−ε)/τ),
    /// y(k+1) = a y(k) + K (1 − e) u(k−d) + K (e − a) u(k−d−1). The d whole samples are
    /// the model's input delay (a delay line, as MATLAB's `c2d` gives `InputDelay`); the
    /// fraction ε stays in the rational part, whose state is [y(k), u(k−d−1)] (just y(k)
    /// when ε = 0): (K(1 − e) z + K(e − a)) / (z (z − a)) · z^(−d).
    /// [`crate::lti::absorb_delay`] turns the delay into states when a design needs them.
    ///
    /// ```
    /// use tiller::plants::Fopdt;
    /// // L = 2 Ts exactly: a unit step shows at the output from k = 3 (one for the lag).
    /// let g = Fopdt::new(1.0, 1.0, 0.2)?.sampled(0.1)?;
    /// assert_eq!((g.n(), g.input_delay()), (1, &[2.0][..]));
    /// let tr = tiller::sim::step_response(&g, 0, 5)?;
    /// assert_eq!(&tr.y[..3], &[0.0, 0.0, 0.0]);
    /// assert!((tr.y[3] - (1.0 - (-0.1f64).exp())).abs() < 1e-15);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn sampled(&self, ts: f64) -> Result<StateSpace> {
        if !crate::lti::valid_ts(ts) {
            return Err(ModelError::BadParameter(format!(
                "fopdt: the sample time must be positive, got {}",
                crate::lti::Short(ts)
            )));
        }
        let (d, eps) = crate::discretize::split_delay(self.l, ts);
        let a = (-ts / self.tau).exp();
        let e = (-(ts - eps) / self.tau).exp();
        let (b1, b2) = (self.k * (1.0 - e), self.k * (e - a));
        let frac = eps > 0.0;
        let n = 1 + usize::from(frac);
        let mut am = Mat::<f64>::zeros(n, n);
        let mut bm = Mat::<f64>::zeros(n, 1);
        am[(0, 0)] = a;
        bm[(0, 0)] = b1;
        if frac {
            am[(0, 1)] = b2;
            bm[(1, 0)] = 1.0;
        }
        let mut cm = Mat::<f64>::zeros(1, n);
        cm[(0, 0)] = 1.0;
        StateSpace::new(am, bm, cm, Mat::zeros(1, 1), Domain::Discrete(ts))?
            .with_delays(Some(vec![d]), None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The continuous FOPDT step response K (1 − e^(−(t−L)/τ)) for t ≥ L.
    fn exact(f: &Fopdt, t: f64) -> f64 {
        if t <= f.l {
            0.0
        } else {
            f.k * (1.0 - (-(t - f.l) / f.tau).exp())
        }
    }

    #[test]
    fn sampled_model_is_exact_at_the_samples_for_whole_and_fractional_delays() {
        for (l, ts) in [
            (0.0, 0.1),
            (0.3, 0.1),
            (0.25, 0.1),
            (1.1224, 0.01),
            (0.05, 0.1),
        ] {
            let f = Fopdt::new(0.6365, 3.7412, l).unwrap();
            let g = f.sampled(ts).unwrap();
            let tr = crate::sim::step_response(&g, 0, 2000).unwrap();
            for k in 0..2000 {
                let want = exact(&f, k as f64 * ts);
                assert!(
                    (tr.y[k] - want).abs() < 1e-12,
                    "L = {l}, Ts = {ts}, k = {k}: {} vs {want}",
                    tr.y[k]
                );
            }
        }
    }

    #[test]
    fn pade_keeps_the_gain_and_approaches_the_delay() {
        let f = Fopdt::new(2.0, 1.0, 0.5).unwrap();
        for n in 1..=6 {
            let g = f.pade(n).unwrap();
            assert_eq!(g.n(), n + 1);
            assert!((g.dcgain().unwrap()[(0, 0)] - 2.0).abs() < 1e-10);
            // The all-pass part has |G(jω)| = K/|jωτ + 1| at every frequency.
            let w = 3.0;
            let h = g.eval(crate::c64::new(0.0, w)).unwrap()[(0, 0)];
            assert!(
                (h.norm() - 2.0 / (1.0f64 + w * w).sqrt()).abs() < 1e-9,
                "order {n}"
            );
        }
        // Higher orders follow the true phase −ωL − atan(ωτ) further.
        let phase_err = |n: usize| {
            let w = 4.0;
            let h = f.pade(n).unwrap().eval(crate::c64::new(0.0, w)).unwrap()[(0, 0)];
            let want = -w * 0.5 - w.atan();
            let d = h.arg() - want;
            (d - (d / std::f64::consts::TAU).round() * std::f64::consts::TAU).abs()
        };
        assert!(
            phase_err(4) < phase_err(1) && phase_err(4) < 1e-4,
            "{} {}",
            phase_err(1),
            phase_err(4)
        );
    }

    #[test]
    fn bad_parameters_are_refused() {
        assert!(
            Fopdt::new(1.0, 0.0, 0.1)
                .unwrap_err()
                .to_string()
                .contains("time constant")
        );
        assert!(
            Fopdt::new(1.0, 1.0, -0.1)
                .unwrap_err()
                .to_string()
                .contains("dead time")
        );
        assert!(Fopdt::new(f64::NAN, 1.0, 0.1).is_err());
        let f = Fopdt::new(1.0, 1.0, 0.1).unwrap();
        assert!(f.pade(0).is_err() && f.pade(11).is_err());
        assert!(f.sampled(0.0).is_err());
        // A long dead time is a long delay line, not 10⁹ states.
        let g = Fopdt::new(1.0, 1.0, 1e6).unwrap().sampled(1e-3).unwrap();
        assert_eq!((g.n(), g.input_delay()), (1, &[1e9][..]));
    }
}
