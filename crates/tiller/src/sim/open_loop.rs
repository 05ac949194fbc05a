//! Open loops of a discrete LTI plant: [`lsim`] (MATLAB's and python-control's), the
//! step, impulse and initial-condition responses.

use super::Outcome;
use super::plant::product_cols;
use crate::error::SimError;
use crate::lti::StateSpace;
use crate::signal::{Cursor, Profile, Sink, Trace};

/// Open-loop run of a discrete plant (MATLAB's and python-control's `lsim`): the input
/// profile `u` (m channels; steps, ramps or CSV samples, see [`Profile`]) from `x0`,
/// y(k) = C x(k) + D u(k), x(k+1) = A x(k) + B u(k), for k = 0 … N − 1 into `sink` (the
/// sink's reference is empty). Direct feedthrough D is included. Input and output delays
/// run as delay lines: the rational part sees u(k − d_j) and y_i(k) is its output
/// d_i samples before (zero before the start). A NaN/Inf stops the run at that sample. A continuous plant must be sampled first: `c2d(.., ts, Method::Zoh)`
/// is exact for inputs held between samples.
pub fn lsim_with<S: Sink + ?Sized>(
    plant: &StateSpace,
    u: &Profile,
    x0: &[f64],
    n_steps: usize,
    sink: &mut S,
) -> Result<Outcome, SimError> {
    let ts = plant.ts().ok_or(SimError::NotDiscrete {
        what: "lsim",
        hint: "sample it first (c2d with ZOH is exact for held inputs)",
    })?;
    let (n, m, p) = (plant.n(), plant.m(), plant.p());
    if x0.len() != n {
        return Err(SimError::InitialState {
            got: x0.len(),
            want: n,
        });
    }
    if let Some(i) = u.points.iter().position(|(_, v, _)| v.len() != m) {
        return Err(SimError::InputWidth {
            entry: i,
            got: u.points[i].1.len(),
            want: m,
        });
    }
    let delayed = plant.has_delay();
    // z = [x(k)[..h]; u(k); x(k)[h..]]: x(k+1) = [A | B] z and y(k) = [C | D] z with their
    // columns in that order (a delayed plant's input memories after the inputs, see
    // `input_memories`; h = n otherwise).
    let h = n - if delayed {
        super::plant::input_memories(plant)
    } else {
        0
    };
    let ab = product_cols(plant.a(), plant.b(), h);
    let cd = product_cols(plant.c(), plant.d(), h);
    let mut x = x0.to_vec();
    let mut z = vec![0.0; n + m];
    let (mut xn, mut y) = (vec![0.0; n], vec![0.0; p]);
    let mut cur = Cursor::new();
    let finite = |v: &[f64]| v.iter().all(|e| e.is_finite());
    let mut lines = (
        super::plant::DelayLines::new(plant.input_delay(), n_steps),
        super::plant::DelayLines::new(plant.output_delay(), n_steps),
    );
    let mut applied = vec![0.0; m];
    for k in 0..n_steps {
        let t = k as f64 * ts;
        z[..h].copy_from_slice(&x[..h]);
        z[h + m..].copy_from_slice(&x[h..]);
        if delayed {
            // The input applied now (kept: the profile writes only where it changes) is
            // what the sink records; the rational part gets it late.
            u.fill(&mut cur, t, &mut applied);
            z[h..h + m].copy_from_slice(&applied);
            lines.0.shift(&mut z[h..h + m]);
        } else {
            u.fill(&mut cur, t, &mut z[h..h + m]);
        }
        tiller_core::gemv(&cd, &z, &mut y, false);
        if delayed {
            lines.1.shift(&mut y);
        }
        if !(finite(&z) && finite(&y)) {
            return Ok(Outcome {
                steps: k,
                diverged_at: Some(k),
            });
        }
        let input = if delayed { &applied[..] } else { &z[h..h + m] };
        sink.sample(t, &[], &y, input, &x);
        tiller_core::gemv(&ab, &z, &mut xn, false);
        for (xi, v) in x.iter_mut().zip(&xn) {
            *xi = tiller_core::Real::flush_subnormal(*v);
        }
    }
    Ok(Outcome {
        steps: n_steps,
        diverged_at: None,
    })
}

/// [`lsim_with`] into a [`Trace`]; a diverging run is an error naming the sample.
///
/// ```
/// use tiller::lti::{Domain, StateSpace};
/// use tiller::linalg::diag;
/// use tiller::sim::{lsim, Profile};
/// // y = 0.5 x + u: a biproper first-order system.
/// let g = StateSpace::new(diag(&[0.5]), diag(&[1.0]), diag(&[0.5]), diag(&[1.0]), Domain::Discrete(1.0))?;
/// let tr = lsim(&g, &Profile::steps(vec![(0.0, vec![1.0])], 1)?, &[0.0], 3)?;
/// assert_eq!(tr.y, vec![1.0, 1.5, 1.75]);
/// # Ok::<(), tiller::SimError>(())
/// ```
pub fn lsim(
    plant: &StateSpace,
    u: &Profile,
    x0: &[f64],
    n_steps: usize,
) -> Result<Trace, SimError> {
    let mut tr = Trace::with_capacity((plant.n(), plant.m(), plant.p(), 0), n_steps);
    let out = lsim_with(plant, u, x0, n_steps, &mut tr)?;
    if let Some(k) = out.diverged_at {
        return Err(SimError::Diverged {
            sample: k,
            t: k as f64 * plant.ts().unwrap_or(f64::NAN),
        });
    }
    Ok(tr)
}

/// The unit-step response from input `input` (others zero) and zero state, N samples
/// (MATLAB's `step(sys, t)` for one input channel).
pub fn step_response(plant: &StateSpace, input: usize, n_steps: usize) -> Result<Trace, SimError> {
    let u = unit_input(plant, input, "step_response")?;
    lsim(
        plant,
        &Profile::steps(vec![(0.0, u)], plant.m())?,
        &vec![0.0; plant.n()],
        n_steps,
    )
}

/// The unit-pulse response from input `input`: u(0) = 1, then zero, from zero state —
/// the Markov parameters D, CB, CAB, … (python-control's discrete `impulse_response`;
/// MATLAB's `impulse` of a discrete model is the same pulse).
pub fn impulse_response(
    plant: &StateSpace,
    input: usize,
    n_steps: usize,
) -> Result<Trace, SimError> {
    let u = unit_input(plant, input, "impulse_response")?;
    let ts = plant.ts().ok_or(SimError::NotDiscrete {
        what: "impulse_response",
        hint: "sample it first (c2d)",
    })?;
    let z = vec![0.0; plant.m()];
    let prof = Profile::steps(vec![(0.0, u), (ts, z)], plant.m())?;
    lsim(plant, &prof, &vec![0.0; plant.n()], n_steps)
}

/// The free response from x0 with zero input (MATLAB's `initial`).
pub fn initial_response(plant: &StateSpace, x0: &[f64], n_steps: usize) -> Result<Trace, SimError> {
    lsim(plant, &Profile::none(), x0, n_steps)
}

fn unit_input(plant: &StateSpace, input: usize, what: &'static str) -> Result<Vec<f64>, SimError> {
    if input >= plant.m() {
        return Err(SimError::NoSuchInput {
            what,
            input,
            m: plant.m(),
        });
    }
    let mut u = vec![0.0; plant.m()];
    u[input] = 1.0;
    Ok(u)
}
