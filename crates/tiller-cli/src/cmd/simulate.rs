//! `tiller simulate FILE [--csv PATH] [--plot PATH]`: the file's design closed on its
//! model with the `[simulation]` scenario, or, without a `[design]`, the model's open-loop
//! response to `inputs`; the indices and step metrics of the run.
//!
//! Closed loops run on the discrete model, or integrate the nonlinear plant
//! (`nonlinear = true` in `[model]`) between the controller's samples. Open loops sample a
//! continuous model exactly (ZOH at `[simulation] ts`).

use super::Output;
use super::design::design_doc;
use crate::error::CliError;
use crate::file::scenario::{
    KEYS, OPEN_KEYS, count, initial_state, integrator, model_noise, plant_states, profile,
    sample_count, saturation, step_options,
};
use crate::file::{Doc, Table};
use crate::output as out;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::Path;
use tiller::metrics::{Indices, regulation_settling, step_info};
use tiller::sim::{Limits, PassThrough, Plant, Profile, Scenario, Sink, Trace, simulate};
use tiller_core::Controller as _;

/// Runs from this many samples on get a progress bar (when one is wanted at all).
const LONG_RUN: usize = 200_000;

/// A progress bar on stderr.
fn progress_bar(len: u64, what: &str) -> indicatif::ProgressBar {
    let b = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(&format!(
        "{{bar:40}} {{pos}}/{{len}} {what} ({{elapsed}}, {{eta}} left)"
    )) {
        b.set_style(style);
    }
    b
}

/// Forwards samples to a sink and moves a progress bar every 4096 samples.
struct Ticking<'a, S: Sink> {
    inner: &'a mut S,
    bar: Option<&'a indicatif::ProgressBar>,
    k: u64,
}

impl<S: Sink> Sink for Ticking<'_, S> {
    fn sample(&mut self, t: f64, r: &[f64], y: &[f64], u: &[f64], x: &[f64]) {
        self.inner.sample(t, r, y, u, x);
        self.k += 1;
        if let Some(b) = self.bar
            && self.k.is_multiple_of(4096)
        {
            b.inc(4096);
        }
    }
    fn estimate(&mut self, yhat: &[f64], xhat: &[f64]) {
        self.inner.estimate(yhat, xhat);
    }
    fn wants_estimates(&self) -> bool {
        self.inner.wants_estimates()
    }
}

/// A kept trace written as `--csv` (the columns of [`tiller::signal::CsvWriter`]).
fn csv(path: &Path, tr: &Trace) -> std::io::Result<()> {
    let (n, m, p, nr) = tr.dims;
    let est = !tr.yhat.is_empty();
    let mut w = tiller::signal::CsvWriter::new(std::fs::File::create(path)?, tr.dims, est)?;
    let rows = |v: &'_ [f64], width: usize, k: usize| -> Vec<f64> {
        v[k * width..(k + 1) * width].to_vec()
    };
    for k in 0..tr.len() {
        if est {
            w.estimate(&rows(&tr.yhat, p, k), &rows(&tr.xhat, tr.nxhat, k));
        }
        w.sample(
            tr.t[k],
            &rows(&tr.r, nr, k),
            &rows(&tr.y, p, k),
            &rows(&tr.u, m, k),
            &rows(&tr.x, n, k),
        );
    }
    w.finish().map(|_| ())
}

/// The most a run keeps in memory as a whole trace (for its plot, step metrics and
/// regulation settling times); longer runs stream (CSV, indices). 2 GB.
pub const TRACE_BUDGET: u128 = 2_000_000_000;

/// Runs whose trace takes at most this are kept whole whatever they report. 256 MB.
pub const SMALL_TRACE: u128 = 256_000_000;

/// Where a run's samples go: a trace kept whole (when the results need it), the CSV
/// streamed as the samples come, and otherwise running indices.
struct RunSinks {
    trace: Option<Trace>,
    csv: Option<(tiller::signal::CsvWriter<std::fs::File>, std::path::PathBuf)>,
    running: Option<tiller::metrics::RunningIndices>,
}

impl RunSinks {
    fn new(
        dims: (usize, usize, usize, usize),
        nxhat: usize,
        n_steps: usize,
        keep: bool,
        csv_path: Option<&Path>,
    ) -> Result<RunSinks, CliError> {
        let (_, m, p, nr) = dims;
        let csv = match csv_path {
            None => None,
            Some(path) => {
                let usage =
                    |e: std::io::Error| CliError::usage(format!("--csv {}: {e}", path.display()));
                let f = std::fs::File::create(path).map_err(usage)?;
                let w = tiller::signal::CsvWriter::new(f, dims, nxhat > 0).map_err(usage)?;
                Some((w, path.to_path_buf()))
            }
        };
        Ok(RunSinks {
            trace: keep.then(|| Trace::with_capacity(dims, n_steps)),
            csv,
            running: (!keep).then(|| tiller::metrics::RunningIndices::new(p, m, nr == p)),
        })
    }

    /// Flushes the CSV; the kept trace and the running indices.
    #[allow(clippy::type_complexity)]
    fn finish(self) -> Result<(Option<Trace>, Option<tiller::metrics::RunningIndices>), CliError> {
        if let Some((w, path)) = self.csv {
            w.finish()
                .map_err(|e| CliError::usage(format!("--csv {}: {e}", path.display())))?;
        }
        Ok((self.trace, self.running))
    }
}

impl Sink for RunSinks {
    #[inline]
    fn sample(&mut self, t: f64, r: &[f64], y: &[f64], u: &[f64], x: &[f64]) {
        if let Some(tr) = &mut self.trace {
            tr.sample(t, r, y, u, x);
        }
        if let Some((w, _)) = &mut self.csv {
            w.sample(t, r, y, u, x);
        }
        if let Some(acc) = &mut self.running {
            acc.sample(t, r, y, u, x);
        }
    }
    fn estimate(&mut self, yhat: &[f64], xhat: &[f64]) {
        if let Some(tr) = &mut self.trace {
            tr.estimate(yhat, xhat);
        }
        if let Some((w, _)) = &mut self.csv {
            w.estimate(yhat, xhat);
        }
    }
    fn wants_estimates(&self) -> bool {
        self.trace.is_some() || self.csv.as_ref().is_some_and(|(w, _)| w.wants_estimates())
    }
}

/// Runs the command.
pub fn run(
    path: &Path,
    csv_path: Option<&Path>,
    plot_path: Option<&Path>,
    progress: bool,
) -> Result<Output, CliError> {
    let doc = Doc::load(path)?;
    if doc.table("design")?.is_none() {
        return run_open_loop(&doc, csv_path, plot_path);
    }
    let designed = design_doc(&doc)?;
    run_designed(&doc, designed, csv_path, plot_path, progress)
}

/// The simulation of an already loaded and designed file (`tiller check` reuses both).
pub fn run_designed(
    doc: &Doc,
    designed: super::design::Designed,
    csv_path: Option<&Path>,
    plot_path: Option<&Path>,
    progress: bool,
) -> Result<Output, CliError> {
    let (design_json, design_text) = (designed.json(), designed.text(&doc.file));
    let st = doc
        .table("simulation")?
        .ok_or_else(|| doc.err("simulation", "missing: the file needs a [simulation] table"))?;
    let t = Table::new(doc, "simulation", st);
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
    let seed = count(&t, "seed")?.unwrap_or(1);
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
    if t.has("seed") && !noisy {
        return Err(t.err("seed", "has no effect without noise = true"));
    }
    let nonlinear = designed.spec.nonlinear.clone();
    if nonlinear.is_none()
        && let Some(k) = ["integrator", "substeps", "rtol", "atol"]
            .into_iter()
            .find(|k| t.has(k))
    {
        return Err(t.err(k, "is for a nonlinear plant (nonlinear = true in [model])"));
    }
    let how = integrator(&t)?;
    let (mut ctrl, feedback) = designed.runtime.ok_or_else(|| {
        doc.err(
            "design.kind",
            format!(
                "a \"{}\" design is not a controller to simulate",
                designed.kind
            ),
        )
    })?;
    let sys = designed.model;
    let ts = sys.ts().ok_or_else(|| {
        doc.err(
            "model",
            "the simulator runs discrete models: add discretize = { ts = .., method = \"zoh\" } to [model]",
        )
    })?;
    let n_steps = sample_count(&t, ts)?;
    let nr = ctrl.n_references();
    let steps = profile(
        &t,
        "references",
        "r",
        nr,
        &format!("the controller takes {nr} references"),
    )?;
    let np = plant_states(&designed.spec, sys.n());
    let x0 = initial_state(&t, sys.n(), np)?;
    // With kinematics a state-feedback controller reads the design model's states ν, the
    // first of the plant's [ν; η]; the kinematic states η are simulated, not fed back.
    let feedback = match feedback {
        tiller::sim::Feedback::State if np > sys.n() => {
            tiller::sim::Feedback::LeadingStates(sys.n())
        }
        f => f,
    };
    let band = t.number("regulation_band")?.unwrap_or(0.02);
    let sopt = step_options(&t)?;
    let noise = if noisy {
        Some(model_noise(doc, &designed.spec, sys.n(), sys.p(), seed)?)
    } else {
        None
    };
    let sc = Scenario {
        feedback,
        x0,
        refs: steps.clone(),
        n_steps,
        noise,
        limits: saturation(&t, sys.m())?,
        disturbances: profile(
            &t,
            "disturbances",
            "d",
            sys.m(),
            &format!("the plant has {} inputs", sys.m()),
        )?,
    };
    // Step metrics (one step from rest), regulation settling (no references) and the plot
    // read the whole run; the indices and the CSV are streamed, so a run too long to keep
    // runs in bounded memory without them.
    let ref_times: Vec<f64> = steps.times().collect();
    let step_case =
        ref_times.len() == 1 && nr == sys.p() && ref_times[0] <= 0.0 && steps.is_steps();
    let regulation_case = ref_times.is_empty();
    let dims = (np, sys.m(), sys.p(), nr);
    let nxhat = ctrl.state_estimate().len();
    let bytes = tiller::signal::trace_bytes(dims, nxhat, n_steps);
    let fits = bytes <= TRACE_BUDGET;
    if plot_path.is_some() && !fits {
        return Err(t.err(
            "t_final",
            format!(
                "{n_steps} samples: --plot keeps every sample, {} MB, more than the {} MB allowed (drop --plot: the run streams to --csv)",
                bytes / 1_000_000,
                TRACE_BUDGET / 1_000_000
            ),
        ));
    }
    // A short run is kept anyway: its indices are then summed from the trace, as before
    // streaming existed (the streamed sums agree to ~1e-11 relative, not bit for bit).
    let keep =
        fits && (plot_path.is_some() || step_case || regulation_case || bytes <= SMALL_TRACE);
    let mut sinks = RunSinks::new(dims, nxhat, n_steps, keep, csv_path)?;
    let bar = (progress && n_steps >= LONG_RUN).then(|| progress_bar(n_steps as u64, "samples"));
    let mut sink = Ticking {
        inner: &mut sinks,
        bar: bar.as_ref(),
        k: 0,
    };
    let plant = match &nonlinear {
        None => Plant::from(&sys),
        Some(nl) => Plant::Nonlinear {
            ode: nl,
            ts,
            integrator: how,
        },
    };
    // Monte-Carlo runs start from copies of the designed runtime (each reset).
    let template = ctrl.clone();
    let outcome = simulate(&plant, &mut ctrl, &sc, &mut sink)
        .map_err(|e| CliError::at(&doc.file, "simulation", e))?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    // The CSV is flushed before a divergence is reported, so the partial run is kept.
    let (tr, running) = sinks.finish()?;
    if let (Some(pp), Some(tr)) = (plot_path, &tr) {
        let labels = crate::plot::Labels {
            title: &format!("{} ({} loop)", doc.file, designed.kind),
            outputs: sys.output_names(),
            inputs: sys.input_names(),
        };
        crate::plot::plot(pp, tr, &labels)
            .map_err(|e| CliError::usage(format!("--plot {}: {e}", pp.display())))?;
    }
    if let Some(k) = outcome.diverged_at {
        return Err(CliError::numerical(format!(
            "{}: the simulation diverged at sample {k} (t = {}): NaN/Inf in the state, output or control{}",
            doc.file,
            k as f64 * ts,
            csv_path.map_or(String::new(), |p| format!(
                "; the {k} samples before it are in {}",
                p.display()
            ))
        )));
    }
    let (n, m, p, _) = dims;
    // From the kept trace as before (bit for bit); streamed, the same sums to ~1e-11.
    let idx = match (&tr, running) {
        (Some(tr), _) => Indices::of_trace(tr),
        (None, Some(acc)) => acc.finish(),
        (None, None) => unreachable!("a run keeps its trace or its running indices"),
    };
    let (ise, isu, var_e, var_u, iae_v, itae_v) = (
        &idx.ise, &idx.isu, &idx.var_e, &idx.var_u, &idx.iae, &idx.itae,
    );
    let mc = if runs > 1 {
        let bar = progress.then(|| progress_bar(runs, "runs"));
        let tick = || {
            if let Some(b) = &bar {
                b.inc(1);
            }
        };
        let mc = tiller::sim::monte_carlo(
            &plant,
            &template,
            &sc,
            &tiller::sim::seeds(seed, runs as usize),
            Some(&tick),
        )
        .map_err(|e| CliError::at(&doc.file, "simulation", e));
        if let Some(b) = &bar {
            b.finish_and_clear();
        }
        Some(mc?)
    } else {
        None
    };
    let mut json = json!({
        "n_steps": n_steps,
        "ts": ts,
        "indices": {
            "ise": out::vec(ise), "isu": out::vec(isu),
            "var_e": out::vec(var_e), "var_u": out::vec(var_u),
            "iae": out::vec(iae_v), "itae": out::vec(itae_v),
        },
        "noise": noisy,
        "seed": if noisy { json!(seed) } else { Value::Null },
        "monte_carlo": Value::Null,
        "step_info": Value::Null,
        "regulation": Value::Null,
        "design": design_json,
    });
    let opt = |x: Option<f64>| x.map_or(Value::Null, out::num);
    let mut text = design_text;
    let _ = writeln!(
        text,
        "\n{}: {} loop, {n_steps} samples of Ts = {ts} s (t = k Ts), n = {n}, m = {m}, p = {p}",
        doc.file, designed.kind
    );
    let _ = writeln!(
        text,
        "\n{:>10} {}",
        "index",
        (0..p.max(m))
            .map(|i| format!("{:>12}", format!("ch {i}")))
            .collect::<String>()
    );
    for (name, v) in [
        ("J_ISE", ise),
        ("J_ISU", isu),
        ("var_e", var_e),
        ("var_u", var_u),
        ("IAE", iae_v),
        ("ITAE", itae_v),
    ] {
        let _ = writeln!(
            text,
            "{name:>10} {}",
            v.iter()
                .map(|x| format!("{:>12}", out::fmt_num(*x)))
                .collect::<String>()
        );
    }
    if (step_case || regulation_case) && tr.is_none() {
        let _ = writeln!(
            text,
            "\n{} need every sample: {n_steps} samples take {} MB, more than the {} MB kept; not computed",
            if step_case {
                "step metrics"
            } else {
                "regulation settling times"
            },
            bytes / 1_000_000,
            TRACE_BUDGET / 1_000_000
        );
    }
    // Step metrics when the run is one step from rest (all references at once at t = 0).
    if let (true, Some(tr)) = (step_case, &tr) {
        let r0 = steps.at(0.0);
        let mut arr = Vec::new();
        let _ = writeln!(
            text,
            "\nstep response ({}, t = k Ts)\n{:>4} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
            if sopt.convention == tiller::metrics::StepConvention::Matlab {
                "MATLAB stepinfo"
            } else {
                "python-control step_info"
            },
            "out",
            "rise",
            "settling",
            "overshoot",
            "peak",
            "peak time",
            "ss error"
        );
        for (i, &rf) in r0.iter().enumerate() {
            let y = tr.y_of(i);
            let s = step_info(&tr.t, &y, Some(y[0]), None, &sopt);
            let sse = rf - y[y.len() - 1];
            match s {
                Some(s) => {
                    arr.push(json!({"rise_time": opt(s.rise_time), "settling_time": opt(s.settling_time), "overshoot": out::num(s.overshoot), "undershoot": out::num(s.undershoot), "peak": out::num(s.peak), "peak_time": out::num(s.peak_time), "steady_state_error": out::num(sse)}));
                    let f = |x: Option<f64>| x.map_or("-".to_string(), out::fmt_num);
                    let _ = writeln!(
                        text,
                        "{i:>4} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
                        f(s.rise_time),
                        f(s.settling_time),
                        out::fmt_num(s.overshoot),
                        out::fmt_num(s.peak),
                        out::fmt_num(s.peak_time),
                        out::fmt_num(sse)
                    );
                }
                None => arr.push(Value::Null),
            }
        }
        json["step_info"] = Value::Array(arr);
    }
    if let (true, Some(tr)) = (regulation_case, &tr) {
        // The regulated states: the model's (η, with kinematics, is not regulated to 0).
        let set: Vec<Value> = (0..sys.n())
            .map(|i| opt(regulation_settling(&tr.t, &tr.x_of(i), band)))
            .collect();
        let _ = writeln!(
            text,
            "\nregulation settling (|x_i| <= {band} from then on): {}",
            set.iter()
                .map(|v| v.as_f64().map_or("-".into(), out::fmt_num))
                .collect::<Vec<_>>()
                .join(", ")
        );
        json["regulation"] = Value::Array(set);
    }
    if let Some(mc) = &mc {
        let stats = |i: &Indices| json!({"ise": out::vec(&i.ise), "isu": out::vec(&i.isu), "var_e": out::vec(&i.var_e), "var_u": out::vec(&i.var_u), "iae": out::vec(&i.iae), "itae": out::vec(&i.itae)});
        json["monte_carlo"] = json!({
            "runs": mc.runs.len(),
            "seeds": [mc.seeds[0], mc.seeds[mc.seeds.len() - 1]],
            "mean": stats(&mc.mean),
            "std": stats(&mc.std),
        });
        let _ = writeln!(
            text,
            "\nMonte Carlo: {} runs, seeds {}..={} (mean ± sample std)",
            mc.runs.len(),
            mc.seeds[0],
            mc.seeds[mc.seeds.len() - 1]
        );
        for (name, mu, sd) in [
            ("J_ISE", &mc.mean.ise, &mc.std.ise),
            ("J_ISU", &mc.mean.isu, &mc.std.isu),
            ("var_e", &mc.mean.var_e, &mc.std.var_e),
            ("var_u", &mc.mean.var_u, &mc.std.var_u),
        ] {
            let _ = writeln!(
                text,
                "{name:>10} {}",
                mu.iter()
                    .zip(sd.iter())
                    .map(|(a, b)| format!(
                        "{:>24}",
                        format!("{} ± {}", out::fmt_num(*a), out::fmt_num(*b))
                    ))
                    .collect::<String>()
            );
        }
    }
    for p in [csv_path, plot_path].into_iter().flatten() {
        let _ = writeln!(text, "\nwrote {}", p.display());
    }
    Ok(Output { json, text })
}

/// A file without `[design]`: the model's response to `inputs` (MATLAB's `lsim`). A
/// continuous model is sampled at `[simulation] ts` by ZOH, exact for inputs held between
/// samples; a nonlinear plant (`nonlinear = true`) is integrated with the inputs held.
/// With `noise = true` the model's process and measurement noise are added at the samples,
/// as in a closed loop (seeded by `seed`).
fn run_open_loop(
    doc: &Doc,
    csv_path: Option<&Path>,
    plot_path: Option<&Path>,
) -> Result<Output, CliError> {
    let spec = crate::file::parse_model(doc)?;
    let st = doc.table("simulation")?.ok_or_else(|| {
        doc.err(
            "simulation",
            "missing: the file needs a [design] (closed loop) or a [simulation] with inputs (open loop)",
        )
    })?;
    let t = Table::new(doc, "simulation", st);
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
    let given_ts = t.number("ts")?;
    if let Some(v) = given_ts
        && (v.is_nan() || v <= 0.0)
    {
        return Err(t.err("ts", format!("must be positive, got {v}")));
    }
    // The nonlinear plant is continuous whatever `discretize` says; its outputs are sampled
    // at `ts`, or at the discretised model's Ts.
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
    let (n, m, p) = (sys.n(), sys.m(), sys.p());
    let n_steps = sample_count(&t, ts)?;
    let inputs = profile(&t, "inputs", "u", m, &format!("the model has {m} inputs"))?;
    let np = plant_states(&spec, n);
    let x0 = initial_state(&t, n, np)?;
    let sopt = step_options(&t)?;
    let noisy = t.boolean("noise")?.unwrap_or(false);
    if t.has("seed") && !noisy {
        return Err(t.err("seed", "has no effect without noise = true"));
    }
    let noise = match noisy {
        true => Some(model_noise(
            doc,
            &spec,
            n,
            p,
            count(&t, "seed")?.unwrap_or(1),
        )?),
        false => None,
    };
    // An open loop keeps its trace (its step metrics and final outputs read it): refuse,
    // before the run, one that would not fit.
    let bytes = tiller::signal::trace_bytes((np, m, p, m), 0, n_steps);
    if bytes > TRACE_BUDGET {
        return Err(t.err(
            "t_final",
            format!(
                "{n_steps} samples: an open-loop run keeps every sample, {} MB, more than the {} MB allowed",
                bytes / 1_000_000,
                TRACE_BUDGET / 1_000_000
            ),
        ));
    }
    let mut tr = Trace::with_capacity((np, m, p, 0), n_steps);
    let outcome = match (&spec.nonlinear, noise) {
        (None, None) => tiller::sim::lsim_with(&sys, &inputs, &x0, n_steps, &mut tr),
        (nonlinear, noise) => {
            let sc = Scenario {
                feedback: tiller::sim::Feedback::Output,
                x0,
                refs: inputs.clone(),
                n_steps,
                noise,
                limits: Limits::none(),
                disturbances: Profile::none(),
            };
            tr.dims.3 = m;
            let mut pass = PassThrough { p, m };
            let plant = match nonlinear {
                None => Plant::from(&sys),
                Some(nl) => Plant::Nonlinear {
                    ode: nl,
                    ts,
                    integrator: tiller::sim::ode::Integrator::Rk4 { substeps: 10 },
                },
            };
            let r = simulate(&plant, &mut pass, &sc, &mut tr);
            // The "references" were the inputs, which the trace also holds as u.
            tr.r.clear();
            tr.dims.3 = 0;
            r
        }
    }
    .map_err(|e| CliError::at(&doc.file, "simulation", e))?;
    if let Some(pp) = csv_path {
        csv(pp, &tr).map_err(|e| CliError::usage(format!("--csv {}: {e}", pp.display())))?;
    }
    if let Some(pp) = plot_path {
        let labels = crate::plot::Labels {
            title: &format!("{} (open loop)", doc.file),
            outputs: sys.output_names(),
            inputs: sys.input_names(),
        };
        crate::plot::plot(pp, &tr, &labels)
            .map_err(|e| CliError::usage(format!("--plot {}: {e}", pp.display())))?;
    }
    if let Some(k) = outcome.diverged_at {
        return Err(CliError::numerical(format!(
            "{}: the simulation diverged at sample {k} (t = {}): NaN/Inf in the state or output{}",
            doc.file,
            k as f64 * ts,
            csv_path.map_or(String::new(), |pp| format!(
                "; the {k} samples before it are in {}",
                pp.display()
            ))
        )));
    }
    let y_final: Vec<f64> = (0..p).map(|i| tr.y[(n_steps - 1) * p + i]).collect();
    let mut text = format!(
        "{}: open loop, {n_steps} samples of Ts = {ts} s (t = k Ts), n = {n}, m = {m}, p = {p}{}{}\n",
        doc.file,
        if spec.nonlinear.is_some() {
            ", nonlinear plant (RK4, 10 steps per sample)"
        } else {
            ""
        },
        if noisy { ", with noise" } else { "" }
    );
    let _ = writeln!(
        text,
        "final outputs: {}",
        y_final
            .iter()
            .map(|v| out::fmt_num(*v))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let mut json = json!({
        "n_steps": n_steps,
        "ts": ts,
        "open_loop": true,
        "nonlinear": spec.nonlinear.is_some(),
        "noise": noisy,
        "y_final": out::vec(&y_final),
        "step_info": Value::Null,
    });
    // Step metrics of each output when the inputs are one step at t = 0 (MATLAB `step`).
    let times: Vec<f64> = inputs.times().collect();
    if times.len() == 1 && times[0] <= 0.0 && inputs.is_steps() {
        let opt = |x: Option<f64>| x.map_or(Value::Null, out::num);
        let f = |x: Option<f64>| x.map_or("-".to_string(), out::fmt_num);
        let mut arr = Vec::new();
        let _ = writeln!(
            text,
            "\nstep response ({})\n{:>4} {:>10} {:>10} {:>10} {:>10} {:>10}",
            if sopt.convention == tiller::metrics::StepConvention::Matlab {
                "MATLAB stepinfo"
            } else {
                "python-control step_info"
            },
            "out",
            "rise",
            "settling",
            "overshoot",
            "peak",
            "peak time"
        );
        for i in 0..p {
            let y = tr.y_of(i);
            arr.push(match step_info(&tr.t, &y, Some(y[0]), None, &sopt) {
                Some(s) => {
                    let _ = writeln!(
                        text,
                        "{i:>4} {:>10} {:>10} {:>10} {:>10} {:>10}",
                        f(s.rise_time),
                        f(s.settling_time),
                        out::fmt_num(s.overshoot),
                        out::fmt_num(s.peak),
                        out::fmt_num(s.peak_time)
                    );
                    json!({"rise_time": opt(s.rise_time), "settling_time": opt(s.settling_time), "overshoot": out::num(s.overshoot), "undershoot": out::num(s.undershoot), "peak": out::num(s.peak), "peak_time": out::num(s.peak_time)})
                }
                None => Value::Null,
            });
        }
        json["step_info"] = Value::Array(arr);
    }
    for pp in [csv_path, plot_path].into_iter().flatten() {
        let _ = writeln!(text, "wrote {}", pp.display());
    }
    Ok(Output { json, text })
}
