//! `tiller prbs` (an excitation signal) and `tiller identify` (a model from a CSV log).
//! Parse → `tiller::ident` → report; the conventions are in docs/ident.md.

use super::Output;
use crate::error::CliError;
use crate::file::limits::MAX_DATA_BYTES;
use crate::file::read_bytes;
use crate::output as out;
use crate::output::plot::{Labels, SeriesNames, plot};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use tiller::discretize::{Method, d2c};
use tiller::ident::signal::{prbs, prbs_period};
use tiller::ident::{
    Arx, ArxOrders, Column, Detrend, IdData, OeOptions, RlsOptions, arx, oe_refine, rls,
    rls_best_validation, validate,
};
use tiller::lti::{TfMatrix, ss2tf};
use tiller::signal::{CsvTable, Trace};

/// `tiller prbs` options.
pub struct PrbsArgs {
    /// Register order n (2…31).
    pub order: u32,
    /// ±amplitude levels unless `levels`.
    pub amplitude: f64,
    /// Samples per bit.
    pub hold: usize,
    /// Length; one period when absent.
    pub samples: Option<usize>,
    /// `LO,HI`.
    pub levels: Option<String>,
    /// Where to write `k,u`.
    pub csv: Option<PathBuf>,
}

/// Most PRBS samples written (8 bytes each in memory, ~20 on disk).
const MAX_PRBS_SAMPLES: usize = 100_000_000;

fn usage(opt: &str, e: impl std::fmt::Display) -> CliError {
    CliError::usage(format!("{opt}: {e}"))
}

fn pair(opt: &str, s: &str) -> Result<(f64, f64), CliError> {
    let v: Vec<&str> = s.split(',').map(str::trim).collect();
    let num = |x: &str| {
        x.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| usage(opt, format!("`{x}` is not a finite number")))
    };
    match v.as_slice() {
        [a, b] => Ok((num(a)?, num(b)?)),
        _ => Err(usage(opt, format!("expected two numbers LO,HI, got `{s}`"))),
    }
}

/// Runs `tiller prbs`.
pub fn run_prbs(a: &PrbsArgs) -> Result<Output, CliError> {
    let levels = match &a.levels {
        Some(s) => pair("--levels", s)?,
        None => {
            if !(a.amplitude > 0.0 && a.amplitude.is_finite()) {
                return Err(usage(
                    "--amplitude",
                    format!("must be a positive number, got {}", a.amplitude),
                ));
            }
            (-a.amplitude, a.amplitude)
        }
    };
    if !(2..=31).contains(&a.order) {
        return Err(usage(
            "--order",
            format!("must be 2..=31 (register length), got {}", a.order),
        ));
    }
    if a.hold == 0 {
        return Err(usage("--hold", "must be at least 1 sample"));
    }
    let period = prbs_period(a.order, a.hold);
    let samples = a.samples.unwrap_or(period);
    if samples == 0 || samples > MAX_PRBS_SAMPLES {
        return Err(usage(
            "--samples",
            format!("must be 1..={MAX_PRBS_SAMPLES}, got {samples}"),
        ));
    }
    let u = prbs(a.order, a.hold, levels, samples).map_err(|e| usage("--levels", e))?;
    let mut json = json!({
        "order": a.order, "hold": a.hold, "samples": samples, "period": period,
        "levels": [out::num(levels.0), out::num(levels.1)],
    });
    let summary = format!(
        "PRBS of order {} (period {period} samples = {} bits × hold {}), levels {} / {}, {samples} samples\n",
        a.order,
        (1usize << a.order) - 1,
        a.hold,
        out::fmt_num(levels.0),
        out::fmt_num(levels.1),
    );
    let csv = |w: &mut dyn std::io::Write| -> std::io::Result<()> {
        writeln!(w, "k,u")?;
        for (k, v) in u.iter().enumerate() {
            writeln!(w, "{k},{v}")?;
        }
        w.flush()
    };
    let text = match &a.csv {
        Some(p) => {
            let f = std::fs::File::create(p)
                .map_err(|e| usage("--csv", format!("{}: {e}", p.display())))?;
            csv(&mut std::io::BufWriter::new(f))
                .map_err(|e| usage("--csv", format!("{}: {e}", p.display())))?;
            json["csv"] = json!(p.display().to_string());
            format!("{summary}written to {}\n", p.display())
        }
        None => {
            json["series"] = out::vec(&u);
            // Without --csv the text output is the CSV itself, for a pipe or a redirect.
            let mut b = Vec::with_capacity(u.len() * 4);
            let _ = csv(&mut b);
            String::from_utf8(b).unwrap_or_default()
        }
    };
    Ok(Output { json, text })
}

/// `tiller identify` options.
pub struct IdentifyArgs {
    /// The CSV log.
    pub data: PathBuf,
    /// Input columns.
    pub u: String,
    /// Output columns.
    pub y: String,
    /// Sample time (else from a `t`/`time` column).
    pub ts: Option<f64>,
    /// `NA,NB,NK`.
    pub arx: String,
    /// RLS forgetting factor.
    pub rls: Option<f64>,
    /// `final` or `best-validation`.
    pub select: String,
    /// Stride of the candidates of `best-validation`.
    pub select_stride: Option<usize>,
    /// Every RLS iterate to this CSV.
    pub trajectory: Option<PathBuf>,
    /// Fraction held out for validation.
    pub validate: Option<f64>,
    /// `none`, `mean` or `linear`.
    pub detrend: String,
    /// Decimation factor.
    pub decimate: Option<usize>,
    /// Output-error refinement.
    pub oe: bool,
    /// Lags of the residual tests.
    pub resid_lags: usize,
    /// Figure of measured against simulated outputs.
    pub plot: Option<PathBuf>,
    /// TOML file with the `[model]` table.
    pub model_out: Option<PathBuf>,
}

fn orders(s: &str) -> Result<ArxOrders, CliError> {
    let v: Vec<Option<usize>> = s.split(',').map(|x| x.trim().parse().ok()).collect();
    match v.as_slice() {
        [Some(na), Some(nb), Some(nk)] => Ok(ArxOrders::new(*na, *nb, *nk)),
        _ => Err(usage(
            "--arx",
            format!("expected three non-negative integers NA,NB,NK, got `{s}`"),
        )),
    }
}

fn columns(s: &str) -> Vec<Column> {
    s.split(',').map(|c| Column::parse(c.trim())).collect()
}

/// A per-output list: flat for one output, nested otherwise.
fn per_output(v: Vec<Value>) -> Value {
    if v.len() == 1 {
        v.into_iter().next().unwrap_or(Value::Null)
    } else {
        Value::Array(v)
    }
}

fn siso_or_grid(g: &[Vec<Vec<f64>>]) -> Value {
    if g.len() == 1 && g[0].len() == 1 {
        out::vec(&g[0][0])
    } else {
        out::grid(g)
    }
}

/// Runs `tiller identify`.
pub fn run_identify(a: &IdentifyArgs) -> Result<Output, CliError> {
    let file = a.data.display().to_string();
    let o = orders(&a.arx)?;
    let detrend = Detrend::parse(&a.detrend).ok_or_else(|| {
        usage(
            "--detrend",
            format!("unknown \"{}\" (expected none, mean or linear)", a.detrend),
        )
    })?;
    let best = match a.select.as_str() {
        "final" => false,
        "best-validation" => true,
        s => {
            return Err(usage(
                "--select",
                format!("unknown \"{s}\" (expected final or best-validation)"),
            ));
        }
    };
    if let Some(l) = a.rls
        && !(l > 0.0 && l <= 1.0)
    {
        return Err(usage("--rls", format!("lambda = {l} is outside (0, 1]")));
    }
    if a.rls.is_none() && (best || a.trajectory.is_some() || a.select_stride.is_some()) {
        return Err(usage(
            if best {
                "--select"
            } else if a.trajectory.is_some() {
                "--trajectory"
            } else {
                "--select-stride"
            },
            "needs --rls LAMBDA",
        ));
    }
    if best && a.validate.is_none() {
        return Err(usage(
            "--select",
            "best-validation needs --validate FRACTION",
        ));
    }
    if let Some(ts) = a.ts
        && !tiller::lti::valid_ts(ts)
    {
        return Err(usage("--ts", crate::file::ts_message(ts)));
    }
    if let Some(f) = a.validate
        && !(f > 0.0 && f < 1.0)
    {
        return Err(usage(
            "--validate",
            format!("the fraction must lie in (0, 1), got {f}"),
        ));
    }
    if a.plot.is_some() {
        crate::output::plot::check_extension(a.plot.as_deref().unwrap_or(Path::new("")))
            .map_err(|e| usage("--plot", e))?;
    }
    let lib = |e: tiller::IdentError| CliError::at(&file, "", e);
    let text = read_bytes(&a.data, MAX_DATA_BYTES)?;
    let table = CsvTable::parse_bytes(&text).map_err(|e| lib(e.into()))?;
    drop(text);
    let mut data =
        IdData::from_table_owned(table, &columns(&a.u), &columns(&a.y), a.ts).map_err(lib)?;
    if let Some(q) = a.decimate {
        data = data.decimate(q).map_err(|e| usage("--decimate", e))?;
    }
    let total = data.len();
    let (mut est, mut val) = data.into_split(a.validate.unwrap_or(0.0)).map_err(lib)?;
    if a.validate.is_some() && val.is_none() {
        return Err(usage(
            "--validate",
            format!("holds out no sample of the {total}"),
        ));
    }
    let trend = est.trend(detrend);
    est.detrend(&trend, 0);
    if let Some(v) = val.as_mut() {
        v.detrend(&trend, est.len());
    }
    let mut json = json!({});
    let mut warnings: Vec<String> = Vec::new();
    let mut text = String::new();
    // Estimation.
    let mut method = "arx";
    let mut model = match a.rls {
        None => arx(&est, o).map_err(lib)?,
        Some(lambda) => {
            method = "rls";
            let opts = RlsOptions {
                lambda,
                ..RlsOptions::default()
            };
            let mut traj = match &a.trajectory {
                Some(p) => Some(Trajectory::create(p, &est, o)?),
                None => None,
            };
            let with_traj = traj.is_some();
            let mut write_err = None;
            let mut on_iter = |k: usize, th: &[Vec<f64>]| {
                if let Some(t) = traj.as_mut()
                    && write_err.is_none()
                {
                    write_err = t.row(k, est.ts(), th).err();
                }
            };
            let model = if best {
                let v = val
                    .as_ref()
                    .ok_or_else(|| usage("--select", "needs validation data"))?;
                // The trajectory is written once, by a plain run; the selection reruns.
                if with_traj {
                    rls(&est, o, opts, &mut on_iter).map_err(lib)?;
                }
                let sel = rls_best_validation(&est, v, o, opts, a.select_stride).map_err(lib)?;
                json["rls"] = json!({
                    "lambda": lambda, "p0": opts.p0, "select": "best-validation",
                    "sample": sel.sample, "candidates": sel.candidates, "stride": sel.stride,
                    "validation_mse": out::num(sel.mse),
                });
                let _ = writeln!(
                    text,
                    "RLS, lambda = {lambda}: iterate at sample {} has the lowest validation MSE of {} candidates (every {}th)",
                    sel.sample, sel.candidates, sel.stride
                );
                sel.model
            } else {
                let m = rls(&est, o, opts, &mut on_iter).map_err(lib)?;
                json["rls"] = json!({"lambda": lambda, "p0": opts.p0, "select": "final"});
                let _ = writeln!(text, "RLS, lambda = {lambda}: final iterate");
                m
            };
            if let Some(e) = write_err {
                return Err(e);
            }
            if let Some(t) = traj {
                t.finish()?;
            }
            model
        }
    };
    if a.oe {
        let fit = oe_refine(&model, &est, OeOptions::default()).map_err(lib)?;
        json["oe"] = json!({
            "iterations": fit.iterations, "cost_start": out::num(fit.cost_start), "cost": out::num(fit.cost),
        });
        let _ = writeln!(
            text,
            "output-error refinement: simulation cost {} -> {} in {} iterations",
            out::fmt_num(fit.cost_start),
            out::fmt_num(fit.cost),
            fit.iterations
        );
        method = if method == "rls" { "rls+oe" } else { "arx+oe" };
        model = fit.model;
    }
    // Validation.
    let (on, vdata) = match &val {
        Some(v) => ("validation", v),
        None => ("estimation", &est),
    };
    let (cmp, resid) = validate(&model, vdata, a.resid_lags).map_err(lib)?;
    let g = model.to_tf().map_err(lib)?;
    let delay = model.input_delay();
    let ss = model.to_ss().map_err(lib)?;
    let continuous = match d2c(&ss, Method::Zoh).and_then(|c| Ok((ss2tf(&c)?, c))) {
        Ok((gc, c)) => Some((gc, c)),
        Err(e) => {
            warnings.push(format!("no continuous (ZOH) equivalent: {e}"));
            None
        }
    };
    let ny = model.ny();
    let theta: Vec<Value> = (0..ny).map(|j| out::vec(model.theta(j))).collect();
    let theta_std: Vec<Value> = (0..ny).map(|j| out::vec(&model.theta_std(j))).collect();
    let model_json = model_table(&g, delay, &est);
    let names = theta_names(&model, est.y_names(), est.u_names());
    for (j, f) in cmp.fit_percent.iter().enumerate() {
        if *f < 0.0 {
            warnings.push(format!(
                "output `{}`: the fit is {} %, worse than the output's mean",
                est.y_names()[j],
                out::fmt_num((f * 100.0).round() / 100.0)
            ));
        }
    }
    let obj = json
        .as_object_mut()
        .ok_or_else(|| CliError::numerical("internal: JSON"))?;
    let extra = std::mem::take(obj);
    json = json!({
        "method": method,
        "orders": {"na": o.na, "nb": o.nb, "nk": o.nk},
        "ts": out::num(est.ts()),
        "inputs": est.u_names(), "outputs": est.y_names(),
        "samples": {"total": total, "estimation": est.len(), "validation": val.as_ref().map_or(0, |v| v.len())},
        "theta": per_output(theta),
        "theta_std": per_output(theta_std),
        "theta_names": names,
        "a": siso_or_grid(&model.a()),
        "b": siso_or_grid(&model.b()),
        "noise_variance": out::vec(model.noise_variance()),
        "num": siso_or_grid(&g.nums()),
        "den": siso_or_grid(&g.dens()),
        "input_delay": delay,
        "validated_on": on,
        "fit_percent": out::vec(&cmp.fit_percent),
        "mse": out::vec(&cmp.mse),
        "residuals": {
            "max_lag": resid.max_lag, "bound": out::num(resid.bound),
            "white": resid.white, "independent": resid.independent,
            "q_white": out::vec(&resid.q_white), "q_white_limit": out::num(resid.q_white_limit),
            "q_independent": resid.q_independent.iter().map(|q| out::vec(q)).collect::<Vec<_>>(),
            "q_independent_limit": out::num(resid.q_independent_limit),
        },
        "model": model_json,
        "continuous": continuous.as_ref().map_or(Value::Null, |(gc, c)| json!({
            "domain": "continuous", "num": siso_or_grid(&gc.nums()), "den": siso_or_grid(&gc.dens()),
            "input_delay": out::vec(c.input_delay()),
        })),
        "warnings": warnings,
    });
    if detrend != Detrend::None {
        json["trend"] = json!({
            "method": a.detrend,
            "u": trend.u.iter().map(|&(a, b)| json!([out::num(a), out::num(b)])).collect::<Vec<_>>(),
            "y": trend.y.iter().map(|&(a, b)| json!([out::num(a), out::num(b)])).collect::<Vec<_>>(),
        });
    }
    for (k, v) in extra {
        json[k] = v;
    }
    if let Some(p) = &a.model_out {
        write_model(p, &g, delay, &est, &file, &o, method)?;
        json["model_out"] = json!(p.display().to_string());
    }
    if let Some(p) = &a.plot {
        let tr = figure_trace(vdata, &cmp.simulated, val.is_some().then_some(est.len()));
        let title = format!("{file}: ARX({}, {}, {}) on the {on} data", o.na, o.nb, o.nk);
        let labels = Labels {
            title: &title,
            outputs: est.y_names(),
            inputs: est.u_names(),
            output_units: &[],
            estimates: vec![],
            series: SeriesNames::IDENT,
        };
        plot(p, &tr, &labels).map_err(|e| usage("--plot", format!("{}: {e}", p.display())))?;
    }
    text.push_str(&report(
        &model,
        &names,
        &g,
        delay,
        &cmp,
        &resid,
        on,
        continuous.as_ref().map(|c| &c.0),
    ));
    Ok(Output { json, text })
}

/// The `[model]` keys of the identified transfer function, as the model files write it.
fn model_table(g: &TfMatrix, delay: usize, est: &IdData) -> Value {
    let mut m = json!({
        "domain": "discrete", "ts": out::num(est.ts()),
        "num": siso_or_grid(&g.nums()), "den": siso_or_grid(&g.dens()),
        "input_names": est.u_names(), "output_names": est.y_names(),
    });
    if delay > 0 {
        m["input_delay"] = json!(vec![delay; est.nu()]);
    }
    m
}

fn toml_list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

fn toml_grid(g: &[Vec<Vec<f64>>]) -> String {
    if g.len() == 1 && g[0].len() == 1 {
        return toml_list(&g[0][0]);
    }
    let rows: Vec<String> = g
        .iter()
        .map(|r| {
            format!(
                "[{}]",
                r.iter()
                    .map(|c| toml_list(c))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect();
    format!("[{}]", rows.join(", "))
}

fn toml_names(v: &[String]) -> String {
    let items: Vec<String> = v.iter().map(|s| format!("{:?}", s)).collect();
    format!("[{}]", items.join(", "))
}

/// Writes the model file: a `[model]` table every command reads.
fn write_model(
    p: &Path,
    g: &TfMatrix,
    delay: usize,
    est: &IdData,
    file: &str,
    o: &ArxOrders,
    method: &str,
) -> Result<(), CliError> {
    let mut s = format!(
        "# tiller identify: ARX({}, {}, {}) by {method} from {file}\n[model]\ndomain = \"discrete\"\nts = {:?}\nnum = {}\nden = {}\ninput_names = {}\noutput_names = {}\n",
        o.na,
        o.nb,
        o.nk,
        est.ts(),
        toml_grid(&g.nums()),
        toml_grid(&g.dens()),
        toml_names(est.u_names()),
        toml_names(est.y_names()),
    );
    if delay > 0 {
        let _ = writeln!(
            s,
            "input_delay = {}",
            toml_list(&vec![delay as f64; est.nu()])
        );
    }
    std::fs::write(p, s).map_err(|e| usage("--model-out", format!("{}: {e}", p.display())))
}

/// The figure's trace: measured outputs as y, simulated as ŷ, inputs as u; t from the
/// part's first sample (`offset` samples into the log for a validation part).
fn figure_trace(d: &IdData, sim: &[Vec<f64>], offset: Option<usize>) -> Trace {
    let (n, ny, nu) = (d.len(), d.ny(), d.nu());
    let k0 = offset.unwrap_or(0);
    let mut tr = Trace::with_capacity((0, nu, ny, 0), n);
    for k in 0..n {
        tr.t.push((k0 + k) as f64 * d.ts());
        for (yj, sj) in d.outputs().iter().zip(sim) {
            tr.y.push(yj[k]);
            tr.yhat.push(sj[k]);
        }
        for i in 0..nu {
            tr.u.push(d.u(i)[k]);
        }
    }
    tr
}

/// Names of θ_j's entries: `a1…`, `b0…` (SISO), with the signal in brackets for MIMO.
fn theta_names(m: &Arx, y: &[String], u: &[String]) -> Vec<String> {
    let o = m.orders();
    let mut v = Vec::new();
    for yl in y {
        for i in 1..=o.na {
            v.push(if y.len() == 1 {
                format!("a{i}")
            } else {
                format!("a{i}[{yl}]")
            });
        }
    }
    for um in u {
        for i in 0..o.nb {
            v.push(if u.len() == 1 {
                format!("b{i}")
            } else {
                format!("b{i}[{um}]")
            });
        }
    }
    v
}

#[allow(clippy::too_many_arguments)] // the report's parts, each computed once by the caller
fn report(
    m: &Arx,
    names: &[String],
    g: &TfMatrix,
    delay: usize,
    cmp: &tiller::ident::Comparison,
    r: &tiller::ident::ResidualTest,
    on: &str,
    gc: Option<&TfMatrix>,
) -> String {
    let o = m.orders();
    let mut t = format!(
        "ARX({}, {}, {}), Ts = {} s, {} regression rows\n",
        o.na,
        o.nb,
        o.nk,
        out::fmt_num(m.ts()),
        m.rows()
    );
    for j in 0..m.ny() {
        let (th, sd) = (m.theta(j), m.theta_std(j));
        let _ = writeln!(t, "  theta (output {}):", j + 1);
        for ((v, s), name) in th.iter().zip(&sd).zip(names) {
            let _ = writeln!(
                t,
                "    {name:>12}  {:>14} ± {}",
                out::fmt_num(*v),
                out::fmt_num(*s)
            );
        }
    }
    t.push_str(&super::convert::tf_text(g));
    if delay > 0 {
        let _ = writeln!(t, "  input delay: {delay} samples beside the rational part");
    }
    if let Some(gc) = gc {
        t.push_str(&super::convert::tf_text(gc));
    }
    for j in 0..m.ny() {
        let _ = writeln!(
            t,
            "fit on the {on} data, output {}: {} %, MSE {}",
            j + 1,
            out::fmt_num((cmp.fit_percent[j] * 100.0).round() / 100.0),
            out::fmt_num(cmp.mse[j])
        );
    }
    let _ = writeln!(
        t,
        "residuals (lags 1..{}, 1 % level): {}, {}",
        r.max_lag,
        if r.white { "white" } else { "NOT white" },
        if r.independent {
            "independent of the inputs"
        } else {
            "correlated with the inputs"
        }
    );
    t
}

/// The RLS trajectory CSV, streamed through a buffer: `k, t, theta_<output>_<i>…`.
struct Trajectory {
    w: std::io::BufWriter<std::fs::File>,
    path: PathBuf,
}

impl Trajectory {
    fn create(p: &Path, est: &IdData, o: ArxOrders) -> Result<Trajectory, CliError> {
        let err = |e: std::io::Error| usage("--trajectory", format!("{}: {e}", p.display()));
        let f = std::fs::File::create(p).map_err(err)?;
        let mut w = std::io::BufWriter::new(f);
        let np = o.params(est.ny(), est.nu());
        let mut head = vec!["k".to_string(), "t".to_string()];
        for j in 0..est.ny() {
            for i in 1..=np {
                head.push(format!("theta_{}_{i}", est.y_names()[j]));
            }
        }
        writeln!(w, "{}", head.join(",")).map_err(err)?;
        Ok(Trajectory {
            w,
            path: p.to_path_buf(),
        })
    }

    fn row(&mut self, k: usize, ts: f64, th: &[Vec<f64>]) -> Result<(), CliError> {
        let mut line = format!("{k},{}", k as f64 * ts);
        for v in th.iter().flatten() {
            let _ = write!(line, ",{v}");
        }
        writeln!(self.w, "{line}")
            .map_err(|e| usage("--trajectory", format!("{}: {e}", self.path.display())))
    }

    fn finish(mut self) -> Result<(), CliError> {
        self.w
            .flush()
            .map_err(|e| usage("--trajectory", format!("{}: {e}", self.path.display())))
    }
}
