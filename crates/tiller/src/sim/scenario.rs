//! What a run is: the [`Scenario`] (feedback, initial state, references, length, noise,
//! actuator [`Limits`], disturbances).

use super::Noise;
use crate::error::SimError;
use crate::signal::Profile;

/// What the controller measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feedback {
    /// The plant output y = C x (an observer-based controller such as the LQG).
    Output,
    /// The full state x (DLQR, DLQT-I, LQI).
    State,
    /// The first k states x[..k]: the design model's states, when the simulated plant's
    /// state extends them (a marine craft's kinematics η after its velocities ν).
    LeadingStates(usize),
}

/// Actuator limits between the controller and the plant: each control is clamped to
/// [min, max] and its change per sample to rate·Ts (rate in units per second), in that
/// order, from u(−1) = 0. The controller is not told (as with a real actuator: no
/// anti-windup is implied); the trace records the control the plant receives.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Limits {
    /// Lower bounds (m entries), or none.
    pub min: Option<Vec<f64>>,
    /// Upper bounds, or none.
    pub max: Option<Vec<f64>>,
    /// Largest |du/dt| per control, or none.
    pub rate: Option<Vec<f64>>,
}

impl Limits {
    /// No limits.
    pub fn none() -> Limits {
        Limits::default()
    }

    /// Checks the sizes against m controls and that min ≤ max and rate ≥ 0.
    pub fn validate(&self, m: usize) -> Result<(), SimError> {
        for (name, v) in [("min", &self.min), ("max", &self.max), ("rate", &self.rate)] {
            if let Some(v) = v {
                if v.len() != m {
                    return Err(SimError::LimitWidth {
                        name,
                        got: v.len(),
                        want: m,
                    });
                }
                if let Some(i) = v.iter().position(|x| x.is_nan()) {
                    return Err(SimError::LimitNan { name, index: i });
                }
            }
        }
        if let (Some(lo), Some(hi)) = (&self.min, &self.max)
            && let Some(i) = (0..m).find(|&i| lo[i] > hi[i])
        {
            return Err(SimError::LimitOrder {
                index: i,
                min: lo[i],
                max: hi[i],
            });
        }
        if let Some(r) = &self.rate
            && let Some(i) = r.iter().position(|x| *x < 0.0)
        {
            return Err(SimError::NegativeRate {
                index: i,
                value: r[i],
            });
        }
        Ok(())
    }

    /// u ← the limited control, given the previous applied one and the sample time (the
    /// simulator's order: [min, max], then the rate; a controller on hardware applies the
    /// same limits with this).
    pub fn apply(&self, u: &mut [f64], prev: &[f64], ts: f64) {
        for i in 0..u.len() {
            let mut v = u[i];
            if let Some(lo) = &self.min {
                v = v.max(lo[i]);
            }
            if let Some(hi) = &self.max {
                v = v.min(hi[i]);
            }
            if let Some(r) = &self.rate {
                let step = r[i] * ts;
                v = v.clamp(prev[i] - step, prev[i] + step);
            }
            u[i] = v;
        }
    }

    /// No limit at all.
    pub fn is_none(&self) -> bool {
        self.min.is_none() && self.max.is_none() && self.rate.is_none()
    }
}

/// A closed-loop scenario: what is measured, where it starts, the references, the length,
/// the noise, the actuator limits and additive input disturbances.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// What the controller reads.
    pub feedback: Feedback,
    /// x(0); empty for the zero state.
    pub x0: Vec<f64>,
    /// The references.
    pub refs: Profile,
    /// N: samples k = 0 … N − 1.
    pub n_steps: usize,
    /// Noise, or none (a nominal run).
    pub noise: Option<Noise>,
    /// Actuator limits (none by default).
    pub limits: Limits,
    /// A piecewise-constant disturbance d(k) added to the plant input after the limits:
    /// the plant receives u(k) + d(k) (m entries per step; [`Profile::none`] for none).
    pub disturbances: Profile,
}

impl Default for Scenario {
    /// A nominal run of no samples from the zero state, fed back through the outputs:
    /// set `n_steps` (and the rest) with struct-update syntax or the builder methods.
    fn default() -> Scenario {
        Scenario::new(0)
    }
}

impl Scenario {
    /// `n_steps` samples from the zero state, the controller reading the outputs, no
    /// references, noise, limits or disturbances; the methods below set the rest.
    ///
    /// ```
    /// use tiller::sim::{Feedback, Profile, Scenario};
    /// let sc = Scenario::new(100)
    ///     .feedback(Feedback::State)
    ///     .x0(vec![1.0, 0.0])
    ///     .refs(Profile::steps(vec![(0.0, vec![1.0])], 1)?);
    /// assert_eq!(sc.n_steps, 100);
    /// # Ok::<(), tiller::SimError>(())
    /// ```
    pub fn new(n_steps: usize) -> Scenario {
        Scenario {
            feedback: Feedback::Output,
            x0: Vec::new(),
            refs: Profile::none(),
            n_steps,
            noise: None,
            limits: Limits::none(),
            disturbances: Profile::none(),
        }
    }
    /// What the controller reads.
    pub fn feedback(self, feedback: Feedback) -> Scenario {
        Scenario { feedback, ..self }
    }
    /// The initial state.
    pub fn x0(self, x0: Vec<f64>) -> Scenario {
        Scenario { x0, ..self }
    }
    /// The references.
    pub fn refs(self, refs: Profile) -> Scenario {
        Scenario { refs, ..self }
    }
    /// Noise (process and measurement).
    pub fn noise(self, noise: Noise) -> Scenario {
        Scenario {
            noise: Some(noise),
            ..self
        }
    }
    /// Actuator limits.
    pub fn limits(self, limits: Limits) -> Scenario {
        Scenario { limits, ..self }
    }
    /// Input disturbances (m values per entry).
    pub fn disturbances(self, disturbances: Profile) -> Scenario {
        Scenario {
            disturbances,
            ..self
        }
    }
}
