//! `[simulation]` as a whole run: a design's closed loop ([`closed_loop`]) or a model's
//! open loop ([`open_loop`]), checked key by key and turned into a [`Scenario`] plus what
//! the report needs (step-metric convention, regulation band, Monte-Carlo seeds).

use super::scenario::{
    KEYS, OPEN_KEYS, count, initial_state, integrator, model_noise, plant_states, profile,
    sample_count, saturation, step_options,
};
use super::{Doc, ModelSpec, Table};
use crate::error::CliError;
use tiller::lti::StateSpace;
use tiller::metrics::StepInfoOptions;
use tiller::sim::ode::Integrator;
use tiller::sim::{Feedback, Limits, Profile, Scenario};

/// A closed loop's `[simulation]`.
pub struct ClosedLoopRun {
    /// The scenario the engine runs.
    pub scenario: Scenario,
    /// The design's sample time.
    pub ts: f64,
    /// How a nonlinear plant is integrated between samples.
    pub integrator: Integrator,
    /// `noise = true`.
    pub noisy: bool,
    /// The first seed.
    pub seed: u64,
    /// Monte-Carlo runs (1: a single run).
    pub runs: u64,
    /// `regulation_band`: |x_i| below which a state counts as settled.
    pub band: f64,
    /// The step-metric convention.
    pub step: StepInfoOptions,
    /// The states the plant integrates (the model's, or with kinematics [ν; η]).
    pub np: usize,
    /// The controller's references.
    pub nr: usize,
}

impl ClosedLoopRun {
    /// One step from rest of every output at once (all references set at t = 0): the run
    /// gets step metrics.
    pub fn is_step(&self, p: usize) -> bool {
        let times: Vec<f64> = self.scenario.refs.times().collect();
        times.len() == 1 && self.nr == p && times[0] <= 0.0 && self.scenario.refs.is_steps()
    }

    /// No references at all: the run regulates to zero and gets settling times.
    pub fn is_regulation(&self) -> bool {
        self.scenario.refs.times().next().is_none()
    }
}

/// The `[simulation]` table, or an error naming what the run needs.
fn simulation_table<'a>(doc: &'a Doc, missing: &str) -> Result<Table<'a>, CliError> {
    let st = doc
        .table("simulation")?
        .ok_or_else(|| doc.err("simulation", missing))?;
    Ok(Table::new(doc, "simulation", st))
}

/// `noise = true` and the model's noise for it, seeded by `seed` (default 1).
fn noise(
    doc: &Doc,
    t: &Table,
    spec: &ModelSpec,
    sys: &StateSpace,
) -> Result<(bool, u64, Option<tiller::sim::Noise>), CliError> {
    let noisy = t.boolean("noise")?.unwrap_or(false);
    if t.has("seed") && !noisy {
        return Err(t.err("seed", "has no effect without noise = true"));
    }
    let seed = count(t, "seed")?.unwrap_or(1);
    let noise = match noisy {
        true => Some(model_noise(doc, spec, sys.n(), sys.p(), seed)?),
        false => None,
    };
    Ok((noisy, seed, noise))
}

/// The closed loop of a design on `sys` (the design's discrete model) with a controller
/// of `nr` references that measures `feedback`.
pub fn closed_loop(
    doc: &Doc,
    spec: &ModelSpec,
    sys: &StateSpace,
    nr: usize,
    feedback: Feedback,
) -> Result<ClosedLoopRun, CliError> {
    if crate::cmd::design::is_pid(doc)? {
        return pid_step(doc, sys);
    }
    let t = simulation_table(doc, "missing: the file needs a [simulation] table")?;
    if t.has("inputs") || t.has("inputs_csv") {
        return Err(t.err(
            "inputs",
            "inputs are for open-loop runs (a file without [design]); a closed loop's controller writes u",
        ));
    }
    if t.has("ts") {
        return Err(t.err(
            "ts",
            "a closed loop runs at the design's sample time (discretize the model in [model])",
        ));
    }
    t.only(KEYS)?;
    let noisy = t.boolean("noise")?.unwrap_or(false);
    let runs = count(&t, "runs")?.unwrap_or(1);
    if runs == 0 {
        return Err(t.err("runs", "must be at least 1"));
    }
    if runs > 1 && !noisy {
        return Err(t.err(
            "runs",
            "Monte-Carlo runs need noise = true (without noise every run is the same)",
        ));
    }
    let (noisy, seed, noise) = noise(doc, &t, spec, sys)?;
    if spec.nonlinear.is_none()
        && let Some(k) = ["integrator", "substeps", "rtol", "atol"]
            .into_iter()
            .find(|k| t.has(k))
    {
        return Err(t.err(k, "is for a nonlinear plant (nonlinear = true in [model])"));
    }
    let integrator = integrator(&t)?;
    let ts = sys.ts().ok_or_else(|| {
        doc.err(
            "model",
            "the simulator runs discrete models: add discretize = { ts = .., method = \"zoh\" } to [model]",
        )
    })?;
    let n_steps = sample_count(&t, ts)?;
    let substeps = match integrator {
        Integrator::Rk4 { substeps } if spec.nonlinear.is_some() => Some(substeps as u64),
        _ => None,
    };
    super::limits::check_work(&t, n_steps, runs, substeps)?;
    let refs = profile(
        &t,
        "references",
        "r",
        nr,
        &format!("the controller takes {nr} references"),
    )?;
    let np = plant_states(spec, sys.n());
    let x0 = initial_state(&t, sys.n(), np)?;
    // With kinematics a state-feedback controller reads the design model's states ν, the
    // first of the plant's [ν; η]; the kinematic states η are simulated, not fed back.
    let feedback = match feedback {
        Feedback::State if np > sys.n() => Feedback::LeadingStates(sys.n()),
        f => f,
    };
    let band = t.number("regulation_band")?.unwrap_or(0.02);
    if !(band > 0.0 && band.is_finite()) {
        return Err(t.err(
            "regulation_band",
            format!(
                "must be positive (the |x_i| a settled state stays within), got {}",
                tiller::lti::Short(band)
            ),
        ));
    }
    let step = step_options(&t)?;
    let m = sys.m();
    let scenario = Scenario {
        feedback,
        x0,
        refs,
        n_steps,
        noise,
        limits: saturation(&t, m)?,
        disturbances: profile(
            &t,
            "disturbances",
            "d",
            m,
            &format!("the plant has {m} inputs"),
        )?,
    };
    Ok(ClosedLoopRun {
        scenario,
        ts,
        integrator,
        noisy,
        seed,
        runs,
        band,
        step,
        np,
        nr,
    })
}

/// The closed loop of a PID file: a unit step of the reference from rest over
/// `[simulation] t_final` (the tuning's evaluation length, default 30 s), at the PID's
/// sample time. A PID file's `[simulation]` holds only its evaluation keys (`ts`,
/// `t_final`), which `tiller tune` reads.
fn pid_step(doc: &Doc, sys: &StateSpace) -> Result<ClosedLoopRun, CliError> {
    let t_final = match doc.table("simulation")? {
        Some(st) => Table::new(doc, "simulation", st).number("t_final")?,
        None => None,
    }
    .unwrap_or(30.0);
    let ts = sys
        .ts()
        .ok_or_else(|| doc.err("model", "the PID loop runs a discrete model"))?;
    let n_steps = (t_final / ts).round();
    let cap = super::limits::MAX_SAMPLES;
    if !(1.0..=cap).contains(&n_steps) {
        return Err(doc.err(
            "simulation.t_final",
            format!("{t_final} s at Ts = {ts} s is not a run of 1 to {cap:e} samples"),
        ));
    }
    let scenario = Scenario {
        feedback: Feedback::Output,
        x0: vec![],
        refs: tiller::signal::Profile::steps(vec![(0.0, vec![1.0])], 1)
            .map_err(|e| CliError::at(&doc.file, "simulation", e))?,
        n_steps: n_steps as usize,
        noise: None,
        limits: tiller::sim::Limits::none(),
        disturbances: tiller::signal::Profile::steps(vec![], sys.m())
            .map_err(|e| CliError::at(&doc.file, "simulation", e))?,
    };
    Ok(ClosedLoopRun {
        scenario,
        ts,
        integrator: Integrator::Rk4 { substeps: 10 },
        noisy: false,
        seed: 1,
        runs: 1,
        band: 0.02,
        step: StepInfoOptions::default(),
        np: sys.n(),
        nr: 1,
    })
}

/// A model's open-loop `[simulation]` (a file without `[design]`).
pub struct OpenLoopRun {
    /// The discrete model run (a continuous one sampled by ZOH at `ts`).
    pub sys: StateSpace,
    /// The output sample time.
    pub ts: f64,
    /// The scenario: the inputs are its references, passed through as u.
    pub scenario: Scenario,
    /// `noise = true`.
    pub noisy: bool,
    /// The step-metric convention.
    pub step: StepInfoOptions,
    /// The states the plant integrates.
    pub np: usize,
    /// `step = true`: MATLAB's `step`, one run per input (a unit step on it, the others
    /// zero, from rest), reported outputs × inputs.
    pub per_input: bool,
}

impl OpenLoopRun {
    /// The inputs are one step at t = 0, all together: the run gets step metrics per
    /// output (an explicit joint step).
    pub fn is_step(&self) -> bool {
        let times: Vec<f64> = self.scenario.refs.times().collect();
        times.len() == 1 && times[0] <= 0.0 && self.scenario.refs.is_steps()
    }

    /// The scenario of the per-input step on input `j` (`step = true`).
    pub fn step_on(&self, j: usize) -> Scenario {
        let mut u = vec![0.0; self.sys.m()];
        u[j] = 1.0;
        Scenario {
            refs: Profile::steps(vec![(0.0, u)], self.sys.m())
                .expect("one step of width m is a valid profile"),
            ..self.scenario.clone()
        }
    }
}

/// The open loop of `[model]` driven by `inputs`. A continuous model is sampled at `ts`
/// by ZOH; a nonlinear plant is continuous whatever `discretize` says, its outputs sampled
/// at `ts` or at the discretised model's Ts.
pub fn open_loop(doc: &Doc, spec: &ModelSpec) -> Result<OpenLoopRun, CliError> {
    let t = simulation_table(
        doc,
        "missing: the file needs a [design] (closed loop) or a [simulation] with inputs (open loop)",
    )?;
    if let Some(k) = KEYS.iter().find(|k| !OPEN_KEYS.contains(k) && t.has(k)) {
        return Err(t.err(
            k,
            "is for a closed loop (a file with [design]); an open loop takes inputs",
        ));
    }
    t.only(OPEN_KEYS)?;
    let sys = spec
        .model
        .to_ss()
        .map_err(|e| CliError::at(&doc.file, "model", e))?;
    let given_ts = t.sample_time("ts")?;
    let (sys, ts) = match (sys.ts(), given_ts) {
        (Some(tm), Some(v)) if !tiller::lti::same_ts(v, tm) && spec.nonlinear.is_none() => {
            return Err(t.err(
                "ts",
                format!("the model is discrete with Ts = {tm}; ts = {v} would resample it (drop ts)"),
            ))
        }
        (Some(tm), v) => (sys, v.unwrap_or(tm)),
        (None, Some(v)) => (
            tiller::discretize::c2d(&sys, v, tiller::discretize::Method::Zoh)
                .map_err(|e| CliError::at(&doc.file, "model", e))?,
            v,
        ),
        (None, None) => {
            return Err(t.err(
                "ts",
                "missing: a continuous model needs the output sample time ts (inputs are held between samples)",
            ))
        }
    };
    let (n, m) = (sys.n(), sys.m());
    // MATLAB's `lsim`/`step` time vector 0:Ts:t_final includes t_final (a closed loop keeps
    // the theses' N = t_final/Ts samples).
    let n_steps = sample_count(&t, ts)? + 1;
    let substeps = spec.nonlinear.as_ref().map(|_| 10);
    super::limits::check_work(&t, n_steps, 1, substeps)?;
    let inputs = profile(&t, "inputs", "u", m, &format!("the model has {m} inputs"))?;
    let per_input = t.boolean("step")?.unwrap_or(false);
    if per_input
        && let Some(k) = ["inputs", "inputs_csv", "initial_state"]
            .into_iter()
            .find(|k| t.has(k))
    {
        return Err(t.err(
            k,
            "is not taken with step = true (MATLAB's step: a unit step on each input in turn, from rest); for an explicit input or initial state drop step",
        ));
    }
    let np = plant_states(spec, n);
    let x0 = initial_state(&t, n, np)?;
    let step = step_options(&t)?;
    let (noisy, _, noise) = noise(doc, &t, spec, &sys)?;
    let scenario = Scenario {
        feedback: Feedback::Output,
        x0,
        refs: inputs,
        n_steps,
        noise,
        limits: Limits::none(),
        disturbances: Profile::none(),
    };
    Ok(OpenLoopRun {
        sys,
        ts,
        scenario,
        noisy,
        step,
        np,
        per_input,
    })
}
