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
            Output { json, text: t }
        }
        Model::Tf(g) => {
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

fn tf_json(g: &TfMatrix) -> Value {
    json!({ "num": out::grid(&g.nums()), "den": out::grid(&g.dens()), "ts": ts_json(g.domain()) })
}

fn tf_text(g: &TfMatrix) -> String {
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
        Model::Tf(g) => Model::Tf(tiller::discretize::c2d_tfm(g, ts, method).map_err(num)?),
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
        Model::Tf(g) => {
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
            Model::Tf(TfMatrix::new(rows).map_err(num)?)
        }
    };
    Ok(render(&c, Some(method)))
}

/// `tiller tf FILE`: the transfer matrix, exact per channel.
pub fn run_tf(path: &Path) -> Result<Output, CliError> {
    let doc = Doc::load(path)?;
    let spec = parse_model(&doc)?;
    let g = match &spec.model {
        Model::Ss(s) => ss2tf(s).map_err(|e| CliError::at(&doc.file, "model", e))?,
        Model::Tf(g) => g.clone(),
    };
    Ok(Output {
        json: tf_json(&g),
        text: tf_text(&g),
    })
}
