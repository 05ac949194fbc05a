//! `tiller simulate FILE [--csv PATH] [--plot PATH]`: the file's design closed on its
//! model with the `[simulation]` scenario, or, without a `[design]`, the model's open-loop
//! response to `inputs`; the indices and step metrics of the run.
//!
//! Closed loops run on the discrete model, or integrate the nonlinear plant
//! (`nonlinear = true` in `[model]`) between the controller's samples. Open loops sample a
//! continuous model exactly (ZOH at `[simulation] ts`).
//!
//! Each run is parse ([`crate::file::simulation`]) → run ([`tiller::sim`]) → report
//! ([`crate::output::run`]).

use super::Output;
use super::design::{Designed, design_doc};
use crate::error::CliError;
use crate::file::simulation::{self, ClosedLoopRun, OpenLoopRun};
use crate::file::{Doc, ModelSpec};
use crate::output::plot::{Labels, SeriesNames};
use crate::output::run::{
    self as report, Keep, Kept, LONG_RUN, RunSinks, SMALL_TRACE, TRACE_BUDGET, Ticking,
    progress_bar,
};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::Path;
use tiller::lti::{Short, StateSpace};
use tiller::sim::ode::Integrator;
use tiller::sim::{InF32, MonteCarlo, Outcome, PassThrough, Plant, Trace, simulate};
use tiller_core::Controller;

/// The output files asked for on the command line.
#[derive(Clone, Copy)]
pub(crate) struct Paths<'a> {
    /// The CSV of the run (`--csv`, or `--log` for `hil`).
    pub(crate) csv: Option<&'a Path>,
    /// The figure.
    pub(crate) plot: Option<&'a Path>,
    /// The option that named the CSV.
    pub(crate) csv_option: &'static str,
    /// The CSV is flushed after each row (a log of a run on hardware).
    pub(crate) flush_rows: bool,
}

impl<'a> Paths<'a> {
    /// `simulate`'s `--csv` and `--plot`.
    pub(crate) fn new(csv: Option<&'a Path>, plot: Option<&'a Path>) -> Self {
        Paths {
            csv,
            plot,
            csv_option: "--csv",
            flush_rows: false,
        }
    }

    /// Refuses, before any work, an output file that is the input file or that cannot be
    /// written (a missing directory, a plot not ending in .png or .svg): a long run must
    /// not end in an error it could have had at the start.
    pub(crate) fn check(&self, input: &Path) -> Result<(), CliError> {
        let same = |p: &Path| match (std::fs::canonicalize(p), std::fs::canonicalize(input)) {
            (Ok(a), Ok(b)) => a == b,
            _ => false,
        };
        for (option, p) in [(self.csv_option, self.csv), ("--plot", self.plot)] {
            let Some(p) = p else { continue };
            if same(p) {
                return Err(CliError::usage(format!(
                    "{option} {}: is the input file (it would be overwritten)",
                    p.display()
                )));
            }
            if option == "--plot" {
                crate::output::plot::check_extension(p)
                    .map_err(|e| CliError::usage(format!("--plot {}: {e}", p.display())))?;
            }
            // A path that cannot be created is refused now; a probe leaves nothing behind.
            let existed = p.exists();
            std::fs::OpenOptions::new()
                .append(true)
                .create(true)
                .open(p)
                .map_err(|e| CliError::usage(format!("{option} {}: {e}", p.display())))?;
            if !existed {
                let _ = std::fs::remove_file(p);
            }
        }
        Ok(())
    }

    /// "wrote PATH" for each file written.
    pub(crate) fn wrote(&self, text: &mut String, gap: &str) {
        for p in [self.csv, self.plot].into_iter().flatten() {
            let _ = writeln!(text, "{gap}wrote {}", p.display());
        }
    }
}

/// Runs the command.
pub fn run(
    path: &Path,
    csv_path: Option<&Path>,
    plot_path: Option<&Path>,
    progress: bool,
    precision: Precision,
) -> Result<Output, CliError> {
    let doc = Doc::load(path)?;
    let paths = Paths::new(csv_path, plot_path);
    paths.check(path)?;
    if doc.table("design")?.is_none() {
        return run_open_loop(&doc, paths);
    }
    let designed = design_doc(&doc)?;
    run_designed(&doc, designed, csv_path, plot_path, progress, precision)
}

/// The plant a run integrates: the design's discrete model, or the file's nonlinear plant
/// between the samples.
pub(crate) fn plant_of<'a>(
    spec: &'a ModelSpec,
    sys: &'a StateSpace,
    ts: f64,
    integrator: Integrator,
) -> Plant<'a> {
    match &spec.nonlinear {
        None => Plant::from(sys),
        Some(nl) => Plant::Nonlinear {
            ode: nl.ode(),
            ts,
            integrator,
        },
    }
}

/// The number format the controller runs in (`simulate --type`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Precision {
    /// The tiller-core runtime in f64 (the default).
    #[default]
    F64,
    /// The runtime in f32, as a single-precision device runs it: y and r rounded to f32
    /// on the way in, u widened to f64 on the way out; plant, noise and log stay f64.
    F32,
}

impl Precision {
    /// `--type`'s value.
    pub fn parse(s: &str) -> Result<Precision, CliError> {
        match s {
            "f64" => Ok(Precision::F64),
            "f32" => Ok(Precision::F32),
            other => Err(CliError::usage(format!(
                "--type: \"{other}\" is not a number format; use f64 or f32"
            ))),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Precision::F64 => "f64",
            Precision::F32 => "f32",
        }
    }
}

/// The simulation of an already loaded and designed file (`tiller check` reuses both).
pub fn run_designed(
    doc: &Doc,
    mut designed: Designed,
    csv_path: Option<&Path>,
    plot_path: Option<&Path>,
    progress: bool,
    precision: Precision,
) -> Result<Output, CliError> {
    let not_a_controller = |kind: &str| {
        doc.err(
            "design.kind",
            format!("a \"{kind}\" design is not a controller to simulate"),
        )
    };
    let (ctrl, feedback) = designed
        .runtime
        .take()
        .ok_or_else(|| not_a_controller(designed.kind))?;
    let paths = Paths::new(csv_path, plot_path);
    match precision {
        Precision::F64 => run_with(doc, designed, ctrl, feedback, paths, progress, precision),
        Precision::F32 => {
            let rt = designed
                .runtime32
                .take()
                .ok_or_else(|| not_a_controller(designed.kind))?;
            let ctrl = InF32::new(rt);
            run_with(doc, designed, ctrl, feedback, paths, progress, precision)
        }
    }
}

fn run_with<C: Controller<f64> + Clone + Send + Sync>(
    doc: &Doc,
    designed: Designed,
    ctrl: C,
    feedback: tiller::sim::Feedback,
    paths: Paths,
    progress: bool,
    precision: Precision,
) -> Result<Output, CliError> {
    let sys = &designed.model;
    let run = simulation::closed_loop(doc, &designed.spec, sys, ctrl.n_references(), feedback)?;
    let plant = plant_of(&designed.spec, sys, run.ts, run.integrator);
    let (kept, bytes, outcome) = run_closed_loop(
        doc,
        &designed,
        &run,
        &plant,
        &mut ctrl.clone(),
        paths,
        progress,
    )?;
    if let Some(k) = outcome.diverged_at {
        let what = "the state, output or control";
        return Err(report::diverged(&doc.file, k, run.ts, what, paths.csv));
    }
    let mc = match run.runs {
        1 => None,
        runs => Some(run_monte_carlo(doc, &run, &plant, &ctrl, runs, progress)?),
    };
    let mut out = report_closed_loop(doc, &designed, &run, (&kept, bytes), mc.as_ref(), paths);
    out.json["type"] = json!(precision.name());
    if precision == Precision::F32 {
        out.text
            .push_str("(the controller ran in f32, as a single-precision device runs it)\n");
    }
    Ok(out)
}

/// What a closed loop keeps: the whole trace when the plot, step metrics or settling
/// times need it, or when it is small, and only when it fits in [`TRACE_BUDGET`]; for a
/// plot of a run too long to keep, its envelope.
fn keep_trace(run: &ClosedLoopRun, bytes: u128, p: usize, paths: Paths) -> Keep {
    let fits = bytes <= TRACE_BUDGET;
    // A short run is kept anyway: its indices are then summed from the trace, as before
    // streaming existed (the streamed sums agree to ~1e-11 relative, not bit for bit).
    let wanted = paths.plot.is_some() || run.is_step(p) || run.is_regulation();
    match (fits, wanted || bytes <= SMALL_TRACE) {
        (true, true) => Keep::Whole,
        _ if paths.plot.is_some() => Keep::Envelope,
        _ => Keep::Indices,
    }
}

/// The closed loop once: streamed to the CSV, kept or summed, plotted. The CSV is
/// flushed before the outcome is returned, so a run that stopped early is kept up to
/// its last sample. What the run kept, the bytes its whole trace takes, and the outcome
/// (the caller reports a stop).
pub(crate) fn run_closed_loop<C: Controller<f64> + ?Sized>(
    doc: &Doc,
    designed: &Designed,
    run: &ClosedLoopRun,
    plant: &Plant,
    ctrl: &mut C,
    paths: Paths,
    progress: bool,
) -> Result<(Kept, u128, Outcome), CliError> {
    let sys = &designed.model;
    let n_steps = run.scenario.n_steps;
    let dims = (run.np, sys.m(), sys.p(), run.nr);
    let nxhat = ctrl.state_estimate().len();
    let bytes = tiller::signal::trace_bytes(dims, nxhat, n_steps);
    let keep = keep_trace(run, bytes, sys.p(), paths);
    let mut sinks = RunSinks::new(dims, nxhat, n_steps, keep, paths.csv)?;
    if paths.flush_rows {
        sinks.flush_each_row();
    }
    let bar = (progress && n_steps >= LONG_RUN).then(|| progress_bar(n_steps as u64, "samples"));
    let outcome = simulate(
        plant,
        ctrl,
        &run.scenario,
        &mut Ticking::new(&mut sinks, bar.as_ref()),
    )
    .map_err(|e| CliError::at(&doc.file, "simulation", e))?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let kept = sinks.finish()?;
    if let (Some(pp), Some(tr)) = (paths.plot, kept.figure()) {
        let title = format!("{} ({} loop)", doc.file, designed.kind);
        report::write_plot(pp, tr, &labels(&title, sys, &designed.spec, tr.nxhat))?;
    }
    Ok((kept, bytes, outcome))
}

/// The plot's title, channel names and units, and the names of the `nxhat` estimated
/// states: the model's states, or the velocity-form LQG's x_a = [y; Δx].
fn labels<'a>(
    title: &'a str,
    sys: &'a StateSpace,
    spec: &'a ModelSpec,
    nxhat: usize,
) -> Labels<'a> {
    let (n, p) = (sys.n(), sys.p());
    let with_unit = |name: &str, units: &[String], i: usize| match units.get(i) {
        Some(u) if !u.is_empty() => format!("{name} ({u})"),
        _ => name.to_string(),
    };
    let states = |prefix: &str| -> Vec<String> {
        (0..n)
            .map(|j| {
                with_unit(
                    &format!("{prefix}{}", sys.state_names()[j]),
                    &spec.state_units,
                    j,
                )
            })
            .collect()
    };
    let estimates = if nxhat == n {
        states("")
    } else if nxhat == n + p {
        let mut v: Vec<String> = (0..p)
            .map(|i| with_unit(&sys.output_names()[i], &spec.output_units, i))
            .collect();
        v.extend(states("Δ"));
        v
    } else {
        vec![]
    };
    Labels {
        title,
        outputs: sys.output_names(),
        inputs: sys.input_names(),
        output_units: &spec.output_units,
        estimates,
        series: SeriesNames::LOOP,
    }
}

/// `runs` Monte-Carlo runs from copies of the designed runtime (each reset), seeds
/// `seed`, `seed + 1`, ….
fn run_monte_carlo<C: Controller<f64> + Clone + Send + Sync>(
    doc: &Doc,
    run: &ClosedLoopRun,
    plant: &Plant,
    ctrl: &C,
    runs: u64,
    progress: bool,
) -> Result<MonteCarlo, CliError> {
    let bar = progress.then(|| progress_bar(runs, "runs"));
    let tick = || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    let seeds = tiller::sim::seeds(run.seed, runs as usize);
    let mc = tiller::sim::monte_carlo(plant, ctrl, &run.scenario, &seeds, Some(&tick));
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    mc.map_err(|e| CliError::at(&doc.file, "simulation", e))
}

/// The closed loop's report: the design, the indices, step metrics or settling times when
/// the run is a step or a regulation, the Monte-Carlo statistics.
pub(crate) fn report_closed_loop(
    doc: &Doc,
    designed: &Designed,
    run: &ClosedLoopRun,
    (kept, bytes): (&Kept, u128),
    mc: Option<&MonteCarlo>,
    paths: Paths,
) -> Output {
    let sys = &designed.model;
    let (n, m, p) = (run.np, sys.m(), sys.p());
    let (n_steps, ts) = (run.scenario.n_steps, run.ts);
    let idx = kept.indices();
    let mut json = json!({
        "n_steps": n_steps,
        "ts": ts,
        "indices": report::indices_json(&idx),
        "noise": run.noisy,
        "seed": if run.noisy { json!(run.seed) } else { Value::Null },
        "monte_carlo": Value::Null,
        "step_info": Value::Null,
        "regulation": Value::Null,
        "design": designed.json(),
    });
    let mut text = designed.text(&doc.file);
    let _ = writeln!(
        text,
        "\n{}: {} loop, {n_steps} samples of Ts = {} s (t = k Ts), n = {n}, m = {m}, p = {p}",
        doc.file,
        designed.kind,
        Short(ts)
    );
    report::indices_table(&mut text, &idx, p.max(m));
    let (step, regulation) = (run.is_step(p), run.is_regulation());
    match kept.trace() {
        Some(tr) if step => {
            let r0 = run.scenario.refs.at(0.0);
            json["step_info"] = report::step_table(&mut text, tr, &run.step, Some(&r0));
        }
        // The regulated states: the model's (η, with kinematics, is not regulated to 0).
        Some(tr) if regulation => {
            json["regulation"] = report::regulation(&mut text, tr, sys.n(), run.band);
        }
        None if step || regulation => {
            let _ = writeln!(
                text,
                "\n{} need every sample: {n_steps} samples take {} MB, more than the {} MB kept; not computed",
                if step {
                    "step metrics"
                } else {
                    "regulation settling times"
                },
                bytes / 1_000_000,
                TRACE_BUDGET / 1_000_000
            );
        }
        _ => {}
    }
    if let Some(mc) = mc {
        json["monte_carlo"] = report::monte_carlo(&mut text, mc);
    }
    if let Some(pp) = paths.plot {
        // Only with --plot, so the JSON of a run without one is unchanged.
        let envelope = kept.trace().is_none();
        json["figure"] = json!({"path": pp.display().to_string(), "envelope": envelope});
    }
    if let (Some(_), None) = (paths.plot, kept.trace()) {
        let _ = writeln!(
            text,
            "\nthe plot draws the envelope of the {n_steps} samples (their minimum and maximum in each of {} intervals): the whole run takes {} MB, more than the {} MB kept",
            report::FIGURE_BUCKETS,
            bytes / 1_000_000,
            TRACE_BUDGET / 1_000_000
        );
    }
    paths.wrote(&mut text, "\n");
    Output { json, text }
}

/// A file without `[design]`: the model's response to `inputs` (MATLAB's `lsim`). A
/// continuous model is sampled at `[simulation] ts` by ZOH, exact for inputs held between
/// samples; a nonlinear plant (`nonlinear = true`) is integrated with the inputs held.
/// With `noise = true` the model's process and measurement noise are added at the samples,
/// as in a closed loop (seeded by `seed`).
fn run_open_loop(doc: &Doc, paths: Paths) -> Result<Output, CliError> {
    let spec = crate::file::parse_model(doc)?;
    let run = simulation::open_loop(doc, &spec)?;
    if run.per_input {
        return run_step_per_input(doc, &spec, &run, paths);
    }
    let (tr, outcome) = open_loop_trace(doc, &spec, &run, &run.scenario)?;
    if let Some(pp) = paths.csv {
        report::write_csv(pp, &tr)?;
    }
    if let Some(pp) = paths.plot {
        let title = format!("{} (open loop)", doc.file);
        report::write_plot(pp, &tr, &labels(&title, &run.sys, &spec, 0))?;
    }
    if let Some(k) = outcome.diverged_at {
        let what = "the state or output";
        return Err(report::diverged(&doc.file, k, run.ts, what, paths.csv));
    }
    Ok(report_open_loop(doc, &spec, &run, &tr, paths))
}

/// The open loop's samples. It keeps its trace (its step metrics and final outputs read
/// it): one that would not fit is refused before the run.
fn open_loop_trace(
    doc: &Doc,
    spec: &ModelSpec,
    run: &OpenLoopRun,
    sc: &tiller::sim::Scenario,
) -> Result<(Trace, Outcome), CliError> {
    let sys = &run.sys;
    let (m, p) = (sys.m(), sys.p());
    let n_steps = sc.n_steps;
    let bytes = tiller::signal::trace_bytes((run.np, m, p, m), 0, n_steps);
    if bytes > TRACE_BUDGET {
        return Err(doc.err(
            "simulation.t_final",
            format!(
                "{n_steps} samples: an open-loop run keeps every sample, {} MB, more than the {} MB allowed",
                bytes / 1_000_000,
                TRACE_BUDGET / 1_000_000
            ),
        ));
    }
    let mut tr = Trace::with_capacity((run.np, m, p, 0), n_steps);
    let sim_err = |e| CliError::at(&doc.file, "simulation", e);
    if spec.nonlinear.is_none() && sc.noise.is_none() {
        let outcome =
            tiller::sim::lsim_with(sys, &sc.refs, &sc.x0, n_steps, &mut tr).map_err(sim_err)?;
        return Ok((tr, outcome));
    }
    // The inputs pass through a controller that writes its references as u.
    tr.dims.3 = m;
    let plant = plant_of(spec, sys, run.ts, Integrator::Rk4 { substeps: 10 });
    let outcome = simulate(&plant, &mut PassThrough { p, m }, sc, &mut tr).map_err(sim_err)?;
    // The "references" were the inputs, which the trace also holds as u.
    tr.r.clear();
    tr.dims.3 = 0;
    Ok((tr, outcome))
}

/// `step = true`: MATLAB's `step`, a unit step on each input in turn from rest, its
/// metrics and final values outputs × inputs (`[i][j]`: output i, step on input j).
fn run_step_per_input(
    doc: &Doc,
    spec: &ModelSpec,
    run: &OpenLoopRun,
    paths: Paths,
) -> Result<Output, CliError> {
    let m = run.sys.m();
    let mut runs = Vec::with_capacity(m);
    for j in 0..m {
        let (tr, outcome) = open_loop_trace(doc, spec, run, &run.step_on(j))?;
        if let Some(k) = outcome.diverged_at {
            let what = format!("the step on input {j}: the state or output");
            return Err(report::diverged(&doc.file, k, run.ts, &what, None));
        }
        runs.push(tr);
    }
    let names = report::step_grid_names(&run.sys);
    let grid = report::step_grid(&runs);
    if let Some(pp) = paths.csv {
        report::write_step_csv(pp, &grid, m)?;
    }
    if let Some(pp) = paths.plot {
        let title = format!("{} (step, one input at a time)", doc.file);
        let labels = Labels {
            title: &title,
            outputs: &names,
            inputs: &[],
            output_units: &[],
            estimates: vec![],
            series: SeriesNames::LOOP,
        };
        report::write_plot(pp, &grid, &labels)?;
    }
    let (n, p) = (run.sys.n(), run.sys.p());
    let (n_steps, ts) = (run.scenario.n_steps, run.ts);
    let mut text = format!(
        "{}: step (MATLAB's step: a unit step on each input in turn, from rest), {n_steps} samples of Ts = {} s (t = k Ts), n = {n}, m = {m}, p = {p}{}\n",
        doc.file,
        Short(ts),
        if run.noisy { ", with noise" } else { "" }
    );
    let mut info = vec![vec![Value::Null; m]; p];
    let mut y_final = vec![vec![0.0; m]; p];
    for (j, tr) in runs.iter().enumerate() {
        let _ = write!(text, "\nstep on input {}", run.sys.input_names()[j]);
        let col = report::step_table(&mut text, tr, &run.step, None);
        for i in 0..p {
            info[i][j] = col[i].clone();
            y_final[i][j] = tr.y[(n_steps - 1) * p + i];
        }
    }
    let json = json!({
        "n_steps": n_steps,
        "ts": ts,
        "open_loop": true,
        "step": "per-input",
        "nonlinear": spec.nonlinear.is_some(),
        "noise": run.noisy,
        "y_final": y_final.iter().map(|r| crate::output::vec(r)).collect::<Vec<_>>(),
        "step_info": info,
    });
    paths.wrote(&mut text, "");
    Ok(Output { json, text })
}

/// The open loop's report: the final outputs and, for a step input, step metrics.
fn report_open_loop(
    doc: &Doc,
    spec: &ModelSpec,
    run: &OpenLoopRun,
    tr: &Trace,
    paths: Paths,
) -> Output {
    let (n, m, p) = (run.sys.n(), run.sys.m(), run.sys.p());
    let (n_steps, ts) = (run.scenario.n_steps, run.ts);
    let y_final: Vec<f64> = (0..p).map(|i| tr.y[(n_steps - 1) * p + i]).collect();
    let mut text = format!(
        "{}: open loop, {n_steps} samples of Ts = {} s (t = k Ts), n = {n}, m = {m}, p = {p}{}{}\n",
        doc.file,
        Short(ts),
        if spec.nonlinear.is_some() {
            ", nonlinear plant (RK4, 10 steps per sample)"
        } else {
            ""
        },
        if run.noisy { ", with noise" } else { "" }
    );
    let _ = writeln!(
        text,
        "final outputs: {}",
        y_final
            .iter()
            .map(|v| crate::output::fmt_num(*v))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let mut json = json!({
        "n_steps": n_steps,
        "ts": ts,
        "open_loop": true,
        "step": if run.is_step() { "inputs" } else { "none" },
        "nonlinear": spec.nonlinear.is_some(),
        "noise": run.noisy,
        "y_final": crate::output::vec(&y_final),
        "step_info": Value::Null,
    });
    if run.is_step() {
        json["step_info"] = report::step_table(&mut text, tr, &run.step, None);
    }
    paths.wrote(&mut text, "");
    Output { json, text }
}
