//! Resource caps, checked before any work starts, so that an input which would exhaust
//! the machine (a billion Monte-Carlo runs, a 2500-state matrix file, `/dev/zero` as the
//! file) gets an exit-2 answer naming the key and the cap instead of an abort or an
//! hour's wait. docs/cli.md lists them with their reasons.

use super::Table;
use crate::error::CliError;

/// Largest input file read (bytes). The largest model tiller accepts ([`MAX_ORDER`]
/// states, every entry of A written with 17 digits) takes about 5 MB.
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// Largest data log read (`tiller identify`): about 1.5·10⁸ rows of three columns,
/// whose numbers take 3.6 GB once parsed.
pub const MAX_DATA_BYTES: u64 = 2 << 30;

/// Most samples in one run (each costs memory when kept and time always).
pub const MAX_SAMPLES: f64 = 1e9;

/// Most Monte-Carlo runs (each keeps its indices).
pub const MAX_RUNS: u64 = 100_000;

/// Most samples over all Monte-Carlo runs together (runs × N): about as long as the
/// longest single run.
pub const MAX_TOTAL_SAMPLES: f64 = 1e9;

/// Most RK4 steps per sample of a nonlinear plant.
pub const MAX_SUBSTEPS: u64 = 10_000;

/// Most integration steps of a nonlinear run (N × substeps × runs): at about 0.1 µs per
/// step of a 3-DoF vessel, 100 s of work.
pub const MAX_INTEGRATION_STEPS: f64 = 1e9;

/// Most states of a model read from a file. The O(n³) analyses (poles, zeros, minimal
/// realisation, ranks) take 1.8 s at this size for a SISO model on a 2-core machine
/// (`tiller analyze`, release build) and 1.3 s for a random 2 × 2 MIMO one; they grow as
/// n³, so 1000 states would take 10–15 s.
pub const MAX_ORDER: usize = 500;

/// Most whole samples of a delay (an exact sampled dead time, `input_delay`,
/// `output_delay`): the simulator's delay line keeps one number per sample, 80 MB here.
/// Turned into states (`absorb_delay`), a delay counts against [`MAX_ORDER`].
pub const MAX_DELAY_SAMPLES: usize = 10_000_000;

/// `runs` and the total work of a run of `n_steps` samples (`substeps` RK4 steps each for
/// a nonlinear plant), against the caps; the error names the key that sets the size.
pub fn check_work(
    t: &Table,
    n_steps: usize,
    runs: u64,
    substeps: Option<u64>,
) -> Result<(), CliError> {
    if runs > MAX_RUNS {
        return Err(t.err(
            "runs",
            format!("{runs} runs is more than the {MAX_RUNS} allowed (each run keeps its indices)"),
        ));
    }
    // One run's length is `t_final`'s cap (`scenario::sample_count`).
    let total = n_steps as f64 * runs as f64;
    if runs > 1 && total > MAX_TOTAL_SAMPLES {
        return Err(t.err(
            "runs",
            format!(
                "{runs} runs of {n_steps} samples is {total:e} samples, more than the {MAX_TOTAL_SAMPLES:e} allowed"
            ),
        ));
    }
    if let Some(s) = substeps {
        let steps = total * s as f64;
        if steps > MAX_INTEGRATION_STEPS {
            return Err(t.err(
                "substeps",
                format!(
                    "{s} RK4 steps per sample over {total:e} samples is {steps:e} integration steps, more than the {MAX_INTEGRATION_STEPS:e} allowed"
                ),
            ));
        }
    }
    Ok(())
}

/// A model's state count against [`MAX_ORDER`]; `key` is where the size comes from.
pub fn check_order(t: &Table, key: &str, n: usize) -> Result<(), CliError> {
    if n > MAX_ORDER {
        return Err(t.err(
            key,
            format!(
                "{n} states is more than the {MAX_ORDER} allowed (the O(n^3) analyses would take minutes)"
            ),
        ));
    }
    Ok(())
}
