//! `tiller c2d`, `tiller d2c` and `tiller tf`.

use super::Output;
use crate::error::CliError;
use crate::file::{Doc, Model, parse_model, with_prewarp};
use crate::output as out;
use serde_json::{Value, json};
use std::fmt::Write;
use std::path::Path;
use tiller::discretize::{METHOD_NAMES, Method, c2d, d2c, d2c_tf};
use tiller::lti::{Domain, TfMatrix, ss2tf};

/// Parses `--method` and `--prewarp`.
pub fn method(name: &str, prewarp: Option<f64>) -> Result<Method, CliError> {
    let m = Method::parse(name).ok_or_else(|| {
        CliError::usage(format!(
            "--method: unknown method \"{name}\" (expected one of: {METHOD_NAMES})"
        ))
    })?;
    with_prewarp(m, prewarp).map_err(|e| CliError::usage(format!("--prewarp: {e}")))
}

fn ts_json(d: Domain) -> Value {
    d.ts().map_or(Value::Null, out::num)
}

fn render(model: &Model, method: Option<Method>) -> Output {
    match model {
        Model::Ss(s) => {
            let mut json = json!({ "a": out::mat(s.a()), "b": out::mat(s.b()), "c": out::mat(s.c()), "d": out::mat(s.d()), "ts": ts_json(s.domain()) });
            if let Some(m) = method {
                json["method"] = json!(m.name());
            }
            let mut t = format!("{} model\n", s.domain());
            for (k, m) in [("A", s.a()), ("B", s.b()), ("C", s.c()), ("D", s.d())] {
                t.push_str(&out::section(k, m));
            }
            if s.has_delay() {
                json["input_delay"] = out::vec(s.input_delay());
                json["output_delay"] = out::vec(s.output_delay());
                let _ = writeln!(t, "{}", delay_text(s));
            }
            Output { json, text: t }
        }
        Model::Tf(g, _) => {
            let mut json = tf_json(g);
            if let Some(m) = method {
                json["method"] = json!(m.name());
            }
            Output {
                json,
                text: tf_text(g),
            }
        }
    }
}

pub(crate) fn tf_json(g: &TfMatrix) -> Value {
    json!({ "num": out::grid(&g.nums()), "den": out::grid(&g.dens()), "ts": ts_json(g.domain()) })
}

/// The delays of a model in words, with their units.
pub fn delay_text(s: &tiller::lti::StateSpace) -> String {
    let unit = if s.domain().is_discrete() {
        "samples"
    } else {
        "s"
    };
    let list = |v: &[f64]| {
        v.iter()
            .map(|&d| out::fmt_num(d))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "input delay [{}], output delay [{}] ({unit})",
        list(s.input_delay()),
        list(s.output_delay())
    )
}

/// The transfer matrix as text; `delay` (p × m, the model's io delays) prefixes each
/// delayed entry with z^-d or exp(-τ s), as MATLAB prints it.
fn tf_text_delayed(g: &TfMatrix, delay: Option<&faer::Mat<f64>>) -> String {
    let mut t = tf_text(g);
    let Some(dm) = delay else { return t };
    let discrete = g.domain().is_discrete();
    let mut lines: Vec<String> = t.lines().map(String::from).collect();
    for i in 0..g.p() {
        for j in 0..g.m() {
            let d = dm[(i, j)];
            if d == 0.0 {
                continue;
            }
            let prefix = if discrete {
                format!("z^-{} · ", out::fmt_num(d))
            } else {
                format!("exp(-{} s) · ", out::fmt_num(d))
            };
            let line = &mut lines[1 + i * g.m() + j];
            let body = line.trim_start().to_string();
            let (label, rest) = match body.find("): (") {
                Some(k) if g.p() * g.m() > 1 => {
                    (body[..k + 3].to_string(), body[k + 3..].to_string())
                }
                _ => (String::new(), body.clone()),
            };
            *line = format!("  {label}{prefix}{rest}");
        }
    }
    t = lines.join("\n");
    t.push('\n');
    t
}

/// The transfer matrix as text, one entry per line.
pub(crate) fn tf_text(g: &TfMatrix) -> String {
    let var = g.domain().var();
    let mut t = format!(
        "{} transfer {}\n",
        g.domain(),
        if g.p() * g.m() == 1 {
            "function"
        } else {
            "matrix"
        }
    );
    for i in 0..g.p() {
        for j in 0..g.m() {
            let e = g.get(i, j);
            let label = if g.p() * g.m() == 1 {
                String::new()
            } else {
                format!("({}, {}): ", i + 1, j + 1)
            };
            let _ = writeln!(
                t,
                "  {label}({}) / ({})",
                out::fmt_poly(e.num().coeffs(), var),
                out::fmt_poly(e.den().coeffs(), var)
            );
        }
    }
    t
}

/// `tiller c2d FILE --ts T --method M`. A file with `discretize` is discretised again from
/// its continuous model with the options given here.
pub fn run_c2d(path: &Path, ts: f64, method: Method) -> Result<Output, CliError> {
    if !tiller::lti::valid_ts(ts) {
        return Err(CliError::usage(format!(
            "--ts: {}",
            crate::file::ts_message(ts)
        )));
    }
    let doc = Doc::load(path)?;
    let spec = parse_model(&doc)?;
    let model = spec.continuous.as_ref().unwrap_or(&spec.model);
    if model.domain().is_discrete() {
        return Err(doc.err(
            "model",
            "c2d needs a continuous model; this one is already discrete (use d2c)",
        ));
    }
    let num = |e| CliError::at(&doc.file, "model", e);
    let d = match model {
        Model::Ss(s) => Model::Ss(Box::new(c2d(s, ts, method).map_err(num)?)),
        Model::Tf(g, names) => Model::Tf(
            tiller::discretize::c2d_tfm(g, ts, method).map_err(num)?,
            names.clone(),
        ),
    };
    Ok(render(&d, Some(method)))
}

/// `tiller d2c FILE --method M`.
pub fn run_d2c(path: &Path, method: Method) -> Result<Output, CliError> {
    if !matches!(method, Method::Zoh | Method::Tustin { .. }) {
        return Err(CliError::usage(format!(
            "--method: d2c supports zoh and tustin, not {}",
            method.name()
        )));
    }
    let doc = Doc::load(path)?;
    let spec = parse_model(&doc)?;
    if !spec.model.domain().is_discrete() {
        return Err(doc.err(
            "model",
            "d2c needs a discrete model; this one is continuous",
        ));
    }
    let num = |e| CliError::at(&doc.file, "model", e);
    let c = match &spec.model {
        Model::Ss(s) => Model::Ss(Box::new(d2c(s, method).map_err(num)?)),
        Model::Tf(g, names) => {
            let rows = g
                .entries()
                .iter()
                .map(|r| {
                    r.iter()
                        .map(|e| d2c_tf(e, method))
                        .collect::<Result<Vec<_>, _>>()
                })
                .collect::<Result<Vec<_>, _>>()
                .map_err(num)?;
            Model::Tf(TfMatrix::new(rows).map_err(num)?, names.clone())
        }
    };
    Ok(render(&c, Some(method)))
}

/// `tiller tf FILE`: the transfer matrix, exact per channel.
pub fn run_tf(path: &Path) -> Result<Output, CliError> {
    let doc = Doc::load(path)?;
    let spec = parse_model(&doc)?;
    // A delayed model: the transfer matrix of its rational part, the delays beside it
    // (MATLAB's ioDelay), so that no polynomial carries a 112-sample shift.
    let (g, delay) = match &spec.model {
        Model::Ss(s) => (
            ss2tf(s).map_err(|e| CliError::at(&doc.file, "model", e))?,
            s.has_delay().then(|| s.io_delay()),
        ),
        Model::Tf(g, _) => (g.clone(), None),
    };
    let mut json = tf_json(&g);
    json["delay"] = delay.as_ref().map_or(Value::Null, |d| out::mat(d.as_ref()));
    Ok(Output {
        json,
        text: tf_text_delayed(&g, delay.as_ref()),
    })
}
