//! Where a run's samples go and how its results print: the sinks of `tiller simulate`
//! (a kept trace, the CSV streamed as the samples come, running indices, a progress bar)
//! and the report's tables (indices, step metrics, regulation, Monte Carlo).

use super::{fmt_num, num, vec};
use crate::error::CliError;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use tiller::metrics::{Indices, RunningIndices, StepConvention, StepInfoOptions, step_info};
use tiller::signal::{CsvWriter, Envelope, Sink, Trace};
use tiller::sim::MonteCarlo;

/// The most a run keeps in memory as a whole trace (for its plot, step metrics and
/// regulation settling times); longer runs stream (CSV, indices). 2 GB.
pub const TRACE_BUDGET: u128 = 2_000_000_000;

/// Runs whose trace takes at most this are kept whole whatever they report. 256 MB.
pub const SMALL_TRACE: u128 = 256_000_000;

/// Runs from this many samples on get a progress bar (when one is wanted at all).
pub const LONG_RUN: usize = 200_000;

/// A progress bar on stderr.
pub fn progress_bar(len: u64, what: &str) -> indicatif::ProgressBar {
    let b = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(&format!(
        "{{bar:40}} {{pos}}/{{len}} {what} ({{elapsed}}, {{eta}} left)"
    )) {
        b.set_style(style);
    }
    b
}

/// Forwards samples to a sink and moves a progress bar every 4096 samples.
pub struct Ticking<'a, S: Sink> {
    inner: &'a mut S,
    bar: Option<&'a indicatif::ProgressBar>,
    k: u64,
}

impl<'a, S: Sink> Ticking<'a, S> {
    /// `inner`, ticking `bar` when there is one.
    pub fn new(inner: &'a mut S, bar: Option<&'a indicatif::ProgressBar>) -> Self {
        Ticking { inner, bar, k: 0 }
    }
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

/// A `--csv` or `--plot` path's I/O error.
fn io_error(option: &str, path: &Path, e: impl std::fmt::Display) -> CliError {
    CliError::usage(format!("{option} {}: {e}", path.display()))
}

/// A kept trace written as `--csv` (the columns of [`CsvWriter`]).
pub fn write_csv(path: &Path, tr: &Trace) -> Result<(), CliError> {
    let write = || -> std::io::Result<()> {
        let (n, m, p, nr) = tr.dims;
        let est = !tr.yhat.is_empty();
        let mut w = CsvWriter::new(std::fs::File::create(path)?, tr.dims, est)?;
        let row = |v: &[f64], width: usize, k: usize| v[k * width..(k + 1) * width].to_vec();
        for k in 0..tr.len() {
            if est {
                w.estimate(&row(&tr.yhat, p, k), &row(&tr.xhat, tr.nxhat, k));
            }
            w.sample(
                tr.t[k],
                &row(&tr.r, nr, k),
                &row(&tr.y, p, k),
                &row(&tr.u, m, k),
                &row(&tr.x, n, k),
            );
        }
        w.finish().map(|_| ())
    };
    write().map_err(|e| io_error("--csv", path, e))
}

/// The per-input step runs (`runs[j]`: the unit step on input j) as one trace of p·m
/// outputs, output i of the step on input j in column i·m + j (MATLAB's step grid, row by
/// row), no inputs or states.
pub fn step_grid(runs: &[Trace]) -> Trace {
    let m = runs.len();
    let p = runs.first().map_or(0, |r| r.dims.2);
    let len = runs.iter().map(Trace::len).min().unwrap_or(0);
    let mut grid = Trace::with_capacity((0, 0, p * m, 0), len);
    let mut y = vec![0.0; p * m];
    for k in 0..len {
        for (j, tr) in runs.iter().enumerate() {
            for i in 0..p {
                y[i * m + j] = tr.y[k * p + i];
            }
        }
        grid.sample(runs[0].t[k], &[], &y, &[], &[]);
    }
    grid
}

/// The step grid's column names for a figure: "y ← u" from the model's names.
pub fn step_grid_names(sys: &tiller::lti::StateSpace) -> Vec<String> {
    let mut names = Vec::with_capacity(sys.p() * sys.m());
    for y in sys.output_names() {
        for u in sys.input_names() {
            names.push(format!("{y} ← {u}"));
        }
    }
    names
}

/// The step grid written as `--csv`: `t`, then `y_i_u_j` (output i, step on input j).
pub fn write_step_csv(path: &Path, grid: &Trace, m: usize) -> Result<(), CliError> {
    let write = || -> std::io::Result<()> {
        use std::io::Write as _;
        let pm = grid.dims.2;
        let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
        let mut head = vec!["t".to_string()];
        head.extend((0..pm).map(|c| format!("y_{}_u_{}", c / m.max(1), c % m.max(1))));
        writeln!(w, "{}", head.join(","))?;
        for k in 0..grid.len() {
            write!(w, "{}", grid.t[k])?;
            for v in &grid.y[k * pm..(k + 1) * pm] {
                write!(w, ",{v}")?;
            }
            writeln!(w)?;
        }
        w.flush()
    };
    write().map_err(|e| io_error("--csv", path, e))
}

/// A kept trace drawn as `--plot`.
pub fn write_plot(path: &Path, tr: &Trace, labels: &super::plot::Labels) -> Result<(), CliError> {
    super::plot::plot(path, tr, labels).map_err(|e| io_error("--plot", path, e))
}

/// Buckets of a long run's figure (two rows each: the plot draws at most 4000 points per
/// series anyway).
pub const FIGURE_BUCKETS: usize = 2000;

/// What a closed loop keeps of its samples besides the streamed CSV.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Keep {
    /// The whole trace (a plot, step metrics or settling times need it, or it is small).
    Whole,
    /// Running indices, and the envelope of the run for `--plot` (a run too long to keep).
    Envelope,
    /// Running indices only.
    Indices,
}

/// Where a closed loop's samples go: a trace kept whole (when the results need it and it
/// fits), the CSV streamed as the samples come, and otherwise running indices and, for a
/// plot, the run's envelope.
pub struct RunSinks {
    trace: Option<Trace>,
    csv: Option<(CsvWriter<std::fs::File>, PathBuf)>,
    running: Option<RunningIndices>,
    envelope: Option<Envelope>,
}

/// What a run leaves once its sinks are flushed.
pub struct Kept {
    whole: Option<Trace>,
    running: Option<RunningIndices>,
    envelope: Option<Trace>,
}

impl Kept {
    /// The run's indices: from the kept trace (as before streaming existed, bit for bit)
    /// or from the running sums (the same to ~1e-11 relative).
    pub fn indices(&self) -> Indices {
        match (&self.whole, &self.running) {
            (Some(tr), _) => Indices::of_trace(tr),
            (None, Some(acc)) => acc.clone().finish(),
            // RunSinks keeps one or the other.
            (None, None) => Indices::of_trace(&Trace::with_capacity((0, 0, 0, 0), 0)),
        }
    }

    /// The whole trace, when it was kept.
    pub fn trace(&self) -> Option<&Trace> {
        self.whole.as_ref()
    }

    /// What a figure draws: the whole trace, or the envelope of a run too long to keep.
    pub fn figure(&self) -> Option<&Trace> {
        self.whole.as_ref().or(self.envelope.as_ref())
    }
}

impl RunSinks {
    /// Sinks for a run of `n_steps` samples of `dims` (n, m, p, references) with `nxhat`
    /// estimated states.
    pub fn new(
        dims: (usize, usize, usize, usize),
        nxhat: usize,
        n_steps: usize,
        keep: Keep,
        csv_path: Option<&Path>,
    ) -> Result<RunSinks, CliError> {
        let (_, m, p, nr) = dims;
        let csv = match csv_path {
            None => None,
            Some(path) => {
                let f = std::fs::File::create(path).map_err(|e| io_error("--csv", path, e))?;
                let w =
                    CsvWriter::new(f, dims, nxhat > 0).map_err(|e| io_error("--csv", path, e))?;
                Some((w, path.to_path_buf()))
            }
        };
        Ok(RunSinks {
            trace: (keep == Keep::Whole).then(|| Trace::with_capacity(dims, n_steps)),
            csv,
            running: (keep != Keep::Whole).then(|| RunningIndices::new(p, m, nr == p)),
            envelope: (keep == Keep::Envelope)
                .then(|| Envelope::new(dims, n_steps, FIGURE_BUCKETS)),
        })
    }

    /// Flushes the CSV after each row (a HIL or real-time log).
    pub fn flush_each_row(&mut self) {
        if let Some((w, _)) = &mut self.csv {
            w.flush_each_row();
        }
    }

    /// Flushes the CSV; what the run kept.
    pub fn finish(self) -> Result<Kept, CliError> {
        if let Some((w, path)) = self.csv {
            w.finish().map_err(|e| io_error("--csv", &path, e))?;
        }
        Ok(Kept {
            whole: self.trace,
            running: self.running,
            envelope: self.envelope.map(Envelope::finish),
        })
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
        if let Some(env) = &mut self.envelope {
            env.sample(t, r, y, u, x);
        }
    }
    fn estimate(&mut self, yhat: &[f64], xhat: &[f64]) {
        if let Some(tr) = &mut self.trace {
            tr.estimate(yhat, xhat);
        }
        if let Some((w, _)) = &mut self.csv {
            w.estimate(yhat, xhat);
        }
        if let Some(env) = &mut self.envelope {
            env.estimate(yhat, xhat);
        }
    }
    fn wants_estimates(&self) -> bool {
        self.trace.is_some()
            || self.envelope.is_some()
            || self.csv.as_ref().is_some_and(|(w, _)| w.wants_estimates())
    }
}

/// The error of a run that diverged at sample `k`, naming where the samples before it
/// were kept.
pub fn diverged(file: &str, k: usize, ts: f64, what: &str, csv: Option<&Path>) -> CliError {
    CliError::numerical(format!(
        "{file}: the simulation diverged at sample {k} (t = {}): NaN/Inf in {what}{}",
        k as f64 * ts,
        csv.map_or(String::new(), |p| format!(
            "; the {k} samples before it are in {}",
            p.display()
        ))
    ))
}

/// The indices as JSON.
pub fn indices_json(i: &Indices) -> Value {
    json!({
        "ise": vec(&i.ise), "isu": vec(&i.isu),
        "var_e": vec(&i.var_e), "var_u": vec(&i.var_u),
        "iae": vec(&i.iae), "itae": vec(&i.itae),
    })
}

/// The indices as a table, one column per channel.
pub fn indices_table(text: &mut String, i: &Indices, channels: usize) {
    let _ = writeln!(
        text,
        "\n{:>10} {}",
        "index",
        (0..channels)
            .map(|c| format!("{:>12}", format!("ch {c}")))
            .collect::<String>()
    );
    for (name, v) in [
        ("J_ISE", &i.ise),
        ("J_ISU", &i.isu),
        ("var_e", &i.var_e),
        ("var_u", &i.var_u),
        ("IAE", &i.iae),
        ("ITAE", &i.itae),
    ] {
        let _ = writeln!(
            text,
            "{name:>10} {}",
            v.iter()
                .map(|x| format!("{:>12}", fmt_num(*x)))
                .collect::<String>()
        );
    }
}

/// A number or null.
fn opt(x: Option<f64>) -> Value {
    x.map_or(Value::Null, num)
}

/// Step metrics of every output of a kept trace (a step from the first sample's value),
/// as a table and a JSON array (null where an output never moves). With the step's
/// final `references`, each output's steady-state error is added.
pub fn step_table(
    text: &mut String,
    tr: &Trace,
    options: &StepInfoOptions,
    references: Option<&[f64]>,
) -> Value {
    let _ = writeln!(
        text,
        "\nstep response ({}, t = k Ts)\n{:>4} {:>10} {:>10} {:>10} {:>10} {:>10}{}",
        if options.convention == StepConvention::Matlab {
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
        references.map_or(String::new(), |_| format!(" {:>10}", "ss error"))
    );
    let f = |x: Option<f64>| x.map_or("-".to_string(), fmt_num);
    let mut arr = Vec::new();
    for i in 0..tr.dims.2 {
        let y = tr.y_of(i);
        let Some(s) = step_info(&tr.t, &y, Some(y[0]), None, options) else {
            arr.push(Value::Null);
            continue;
        };
        let mut o = json!({"rise_time": opt(s.rise_time), "settling_time": opt(s.settling_time), "overshoot": num(s.overshoot), "undershoot": num(s.undershoot), "peak": num(s.peak), "peak_time": num(s.peak_time)});
        let _ = write!(
            text,
            "{i:>4} {:>10} {:>10} {:>10} {:>10} {:>10}",
            f(s.rise_time),
            f(s.settling_time),
            fmt_num(s.overshoot),
            fmt_num(s.peak),
            fmt_num(s.peak_time),
        );
        if let Some(r) = references {
            let sse = r[i] - y[y.len() - 1];
            o["steady_state_error"] = num(sse);
            let _ = write!(text, " {:>10}", fmt_num(sse));
        }
        text.push('\n');
        arr.push(o);
    }
    Value::Array(arr)
}

/// Regulation settling times of the first `n` states of a kept trace (the time from
/// which |x_i| stays within `band`), as a line of text and a JSON array.
pub fn regulation(text: &mut String, tr: &Trace, n: usize, band: f64) -> Value {
    let set: Vec<Value> = (0..n)
        .map(|i| {
            opt(tiller::metrics::regulation_settling(
                &tr.t,
                &tr.x_of(i),
                band,
            ))
        })
        .collect();
    let _ = writeln!(
        text,
        "\nregulation settling (|x_i| <= {band} from then on): {}",
        set.iter()
            .map(|v| v.as_f64().map_or("-".into(), fmt_num))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Value::Array(set)
}

/// Monte-Carlo statistics as a table (mean ± sample std) and JSON.
pub fn monte_carlo(text: &mut String, mc: &MonteCarlo) -> Value {
    let (first, last) = (mc.seeds[0], mc.seeds[mc.seeds.len() - 1]);
    let _ = writeln!(
        text,
        "\nMonte Carlo: {} runs, seeds {first}..={last} (mean ± sample std)",
        mc.runs.len(),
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
                .map(|(a, b)| format!("{:>24}", format!("{} ± {}", fmt_num(*a), fmt_num(*b))))
                .collect::<String>()
        );
    }
    json!({
        "runs": mc.runs.len(),
        "seeds": [first, last],
        "mean": indices_json(&mc.mean),
        "std": indices_json(&mc.std),
    })
}
