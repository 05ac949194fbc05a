//! `tiller simulate FILE [--csv PATH]`: the file's design closed on its (discrete) model,
//! with the `[simulation]` scenario, and the indices and step metrics of the run.
//!
//! This slice covers discrete linear plants without noise; `noise`, `seed`, `runs`,
//! `saturation` and `disturbances` are refused with a message until the simulator grows
//! them.

use super::design::design_doc;
use super::Output;
use crate::error::CliError;
use crate::file::{Doc, Node, Table};
use crate::output as out;
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use tiller::metrics::{
    iae, itae, mean_square, regulation_settling, step_info, variance, StepInfoOptions,
};
use tiller::sim::{closed_loop, Steps, Trace};

const KEYS: &[&str] = &[
    "t_final",
    "references",
    "initial_state",
    "regulation_band",
    "noise",
];
const LATER: &[&str] = &["seed", "runs", "saturation", "disturbances", "inputs", "ts"];

fn references(t: &Table, p: usize) -> Result<Vec<(f64, Vec<f64>)>, CliError> {
    let Some(node) = t.get("references") else {
        return Ok(Vec::new());
    };
    let Node::Arr(items) = node else {
        return Err(t.err(
            "references",
            "must be an array of { t = .., r = [..] } tables",
        ));
    };
    let mut out = Vec::with_capacity(items.len());
    for (i, it) in items.iter().enumerate() {
        let key = format!("references[{i}]");
        let Node::Table(tb) = it else {
            return Err(t.err(&key, "must be a table { t = .., r = [..] }"));
        };
        let sub = Table::new(t.doc(), &t.key(&key), tb);
        sub.only(&["t", "r"])?;
        let tt = sub.number("t")?.ok_or_else(|| sub.err("t", "missing"))?;
        let r = sub.vector("r")?.ok_or_else(|| sub.err("r", "missing"))?;
        if r.len() != p {
            return Err(sub.err(
                "r",
                format!(
                    "has {} values, the controller takes {p} references",
                    r.len()
                ),
            ));
        }
        out.push((tt, r));
    }
    Ok(out)
}

fn csv(path: &Path, tr: &Trace) -> std::io::Result<()> {
    let (n, m, p, nr) = tr.dims;
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut head = vec!["t".to_string()];
    head.extend((0..nr).map(|i| format!("r_{i}")));
    head.extend((0..p).map(|i| format!("y_{i}")));
    head.extend((0..m).map(|i| format!("u_{i}")));
    head.extend((0..n).map(|i| format!("x_{i}")));
    writeln!(w, "{}", head.join(","))?;
    for k in 0..tr.len() {
        let mut row = vec![format!("{}", tr.t[k])];
        let cols = |v: &[f64], width: usize| {
            v[k * width..(k + 1) * width]
                .iter()
                .map(|x| format!("{x}"))
                .collect::<Vec<_>>()
        };
        row.extend(cols(&tr.r, nr));
        row.extend(cols(&tr.y, p));
        row.extend(cols(&tr.u, m));
        row.extend(cols(&tr.x, n));
        writeln!(w, "{}", row.join(","))?;
    }
    w.flush()
}

/// Runs the command.
pub fn run(path: &Path, csv_path: Option<&Path>) -> Result<Output, CliError> {
    let doc = Doc::load(path)?;
    let designed = design_doc(&doc)?;
    let (design_json, design_text) = (designed.json(), designed.text(&doc.file));
    let st = doc
        .table("simulation")?
        .ok_or_else(|| doc.err("simulation", "missing: the file needs a [simulation] table"))?;
    let t = Table::new(&doc, "simulation", st);
    for k in LATER {
        if t.has(k) {
            return Err(t.err(
                k,
                "not supported yet by this simulator (discrete linear plants without noise)",
            ));
        }
    }
    t.only(KEYS)?;
    if t.boolean("noise")? == Some(true) {
        return Err(t.err(
            "noise",
            "noisy simulation is not supported yet; set noise = false",
        ));
    }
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
    let t_final = t
        .number("t_final")?
        .ok_or_else(|| t.err("t_final", "missing"))?;
    if t_final <= 0.0 {
        return Err(t.err("t_final", format!("must be positive, got {t_final}")));
    }
    // N = t_final / Ts samples at t = k Ts, k = 0 … N − 1.
    let n_steps = (t_final / ts).round() as usize;
    let nr = ctrl.n_references();
    let refs = references(&t, nr)?;
    let x0 = match t.vector("initial_state")? {
        None => vec![0.0; sys.n()],
        Some(v) if v.len() == sys.n() => v,
        Some(v) => {
            return Err(t.err(
                "initial_state",
                format!("has {} values, the model has {} states", v.len(), sys.n()),
            ))
        }
    };
    let band = t.number("regulation_band")?.unwrap_or(0.02);
    let n_refs = refs.len();
    let steps = Steps::new(refs.clone(), nr)
        .map_err(|e| CliError::model(&doc.file, "simulation.references", e))?;
    let tr = closed_loop(&sys, ctrl.as_mut(), feedback, &x0, &steps, n_steps)
        .map_err(|e| CliError::model(&doc.file, "simulation", e))?;
    if let Some(p) = csv_path {
        csv(p, &tr).map_err(|e| CliError::usage(format!("--csv {}: {e}", p.display())))?;
    }
    let (n, m, p, _) = tr.dims;
    // The error of output i: r_i − y_i when the loop tracks references, −y_i otherwise.
    let err_of = |i: usize| -> Vec<f64> {
        let y = tr.y_of(i);
        if nr == p {
            tr.r_of(i).iter().zip(&y).map(|(r, y)| r - y).collect()
        } else {
            y.iter().map(|y| -y).collect()
        }
    };
    let errs: Vec<Vec<f64>> = (0..p).map(err_of).collect();
    let us: Vec<Vec<f64>> = (0..m).map(|i| tr.u_of(i)).collect();
    let per =
        |v: &[Vec<f64>], f: &dyn Fn(&[f64]) -> f64| v.iter().map(|x| f(x)).collect::<Vec<f64>>();
    let ise = per(&errs, &mean_square);
    let isu = per(&us, &mean_square);
    let var_e = per(&errs, &variance);
    let var_u = per(&us, &variance);
    let iae_v = per(&errs, &|e| iae(&tr.t, e));
    let itae_v = per(&errs, &|e| itae(&tr.t, e));
    let mut json = json!({
        "n_steps": n_steps,
        "ts": ts,
        "indices": {
            "ise": out::vec(&ise), "isu": out::vec(&isu),
            "var_e": out::vec(&var_e), "var_u": out::vec(&var_u),
            "iae": out::vec(&iae_v), "itae": out::vec(&itae_v),
        },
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
        ("J_ISE", &ise),
        ("J_ISU", &isu),
        ("var_e", &var_e),
        ("var_u", &var_u),
        ("IAE", &iae_v),
        ("ITAE", &itae_v),
    ] {
        let _ = writeln!(
            text,
            "{name:>10} {}",
            v.iter()
                .map(|x| format!("{:>12}", out::fmt_num(*x)))
                .collect::<String>()
        );
    }
    // Step metrics when the run is one step from rest (all references at once).
    if n_refs == 1 && nr == p && refs[0].0 <= 0.0 {
        let mut arr = Vec::new();
        let _ = writeln!(text, "\nstep response (MATLAB stepinfo, t = k Ts)\n{:>4} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}", "out", "rise", "settling", "overshoot", "peak", "peak time", "ss error");
        for i in 0..p {
            let y = tr.y_of(i);
            let rf = refs[0].1[i];
            let s = step_info(&tr.t, &y, Some(y[0]), None, &StepInfoOptions::default());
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
    if n_refs == 0 {
        let set: Vec<Value> = (0..n)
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
    if let Some(p) = csv_path {
        let _ = writeln!(text, "\nwrote {}", p.display());
    }
    Ok(Output { json, text })
}
