//! Monte-Carlo runs of one noisy scenario on all cores, each keeping only its indices.

use super::{Plant, Scenario, simulate};
use crate::error::SimError;
use crate::metrics::{Indices, RunningIndices};
use tiller_core::Controller;

/// Monte-Carlo runs of one noisy scenario: the indices of every run, their mean and sample
/// standard deviation.
#[derive(Clone, Debug)]
pub struct MonteCarlo {
    /// Run i used the seed `seeds[i]`.
    pub seeds: Vec<u64>,
    /// The indices of each run.
    pub runs: Vec<Indices>,
    /// Entry-wise mean over the runs.
    pub mean: Indices,
    /// Entry-wise sample standard deviation (divisor N − 1).
    pub std: Indices,
}

/// The seeds `first`, `first + 1`, … of `runs` runs (wrapping), as `tiller simulate`
/// numbers them.
pub fn seeds(first: u64, runs: usize) -> Vec<u64> {
    (0..runs as u64).map(|i| first.wrapping_add(i)).collect()
}

/// One run per seed of a noisy scenario, in parallel (rayon): the scenario's noise with
/// that seed, a copy of `ctrl` reset to its first step, and nothing stored but the
/// run's indices ([`RunningIndices`]). The plant is any [`Plant`], as for
/// [`simulate`]. The runs are independent, so the result does not depend on the number
/// of threads: the same seeds give the same statistics, bit for bit. `on_run`, when
/// given, is called after each run finishes (from the worker thread that ran it: a
/// progress bar's tick). A diverging run is an error naming its seed and the sample.
///
/// ```
/// use tiller::design::dlqr;
/// use tiller::linalg::diag;
/// use tiller::lti::{Domain, StateSpace};
/// use tiller::sim::{monte_carlo, seeds, Feedback, Noise, Scenario};
/// let plant = StateSpace::new(diag(&[0.9]), diag(&[1.0]), diag(&[1.0]), diag(&[0.0]), Domain::Discrete(0.1))?;
/// let one = diag(&[1.0]);
/// let k = dlqr(plant.a(), plant.b(), one.as_ref(), one.as_ref()).unwrap().runtime();
/// let noise = Noise::new(diag(&[1.0]), &diag(&[0.01]), &diag(&[0.0]), 1)?;
/// let sc = Scenario::new(1000).feedback(Feedback::State).noise(noise);
/// let mc = monte_carlo(&plant, &k, &sc, &seeds(1, 8), None)?;
/// assert_eq!(mc.runs.len(), 8);
/// assert!(mc.mean.var_u[0] > 0.0);
/// # Ok::<(), tiller::SimError>(())
/// ```
pub fn monte_carlo<'p, C: Controller<f64> + Clone + Send + Sync>(
    plant: impl Into<Plant<'p>>,
    ctrl: &C,
    sc: &Scenario,
    seeds: &[u64],
    on_run: Option<&(dyn Fn() + Sync)>,
) -> Result<MonteCarlo, SimError> {
    use rayon::prelude::*;
    let plant: Plant = plant.into();
    let noise = sc.noise.as_ref().ok_or(SimError::NoNoise)?;
    if seeds.is_empty() {
        return Err(SimError::NoRuns);
    }
    let (_, m, p) = plant.dims();
    let results: Vec<Result<Indices, SimError>> = seeds
        .par_iter()
        .map(|&seed| {
            let mut c = ctrl.clone();
            c.reset();
            let run = Scenario {
                noise: Some(noise.with_seed(seed)),
                ..sc.clone()
            };
            let tracking = c.n_references() == p;
            let mut acc = RunningIndices::new(p, m, tracking);
            let out = simulate(&plant, &mut c, &run, &mut acc)?;
            if let Some(f) = on_run {
                f();
            }
            if let Some(k) = out.diverged_at {
                return Err(SimError::RunDiverged { seed, sample: k });
            }
            Ok(acc.finish())
        })
        .collect();
    let runs = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    let (mean, std) = Indices::mean_std(&runs).expect("at least one run");
    Ok(MonteCarlo {
        seeds: seeds.to_vec(),
        runs,
        mean,
        std,
    })
}
