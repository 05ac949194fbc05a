//! `tiller decouple FILE --method simplified|ideal|inverted [--outputs i,j --inputs i,j]`:
//! a TITO decoupler of the `[model]`'s transfer matrix. Parse → `tiller::design::decouple`
//! → report.

use super::Output;
use super::convert::{tf_json, tf_text};
use crate::error::CliError;
use crate::output as out;
use serde_json::{Value, json};
use std::fmt::Write;
use std::path::Path;
use tiller::design::{DecouplerKind, decouple, rga};
use tiller::lti::{TfMatrix, ss2tf};

/// Parses `--outputs`/`--inputs` "i,j" (1-based, distinct, within `n`).
fn pair(flag: &str, s: &str, n: usize) -> Result<[usize; 2], CliError> {
    let bad = |why: String| CliError::usage(format!("{flag}: {why}"));
    let v: Vec<usize> = s
        .split(',')
        .map(|x| x.trim().parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad(format!("expected two 1-based indices i,j, got \"{s}\"")))?;
    match v[..] {
        [a, b] if a != b && (1..=n).contains(&a) && (1..=n).contains(&b) => Ok([a - 1, b - 1]),
        [a, b] if a == b => Err(bad(format!("the two indices must differ, got {a},{b}"))),
        [_, _] => Err(bad(format!("indices must be within 1..={n}, got \"{s}\""))),
        _ => Err(bad(format!("expected two indices i,j, got \"{s}\""))),
    }
}

/// Runs the command.
pub fn run(
    path: &Path,
    method: &str,
    outputs: Option<&str>,
    inputs: Option<&str>,
) -> Result<Output, CliError> {
    let kind = DecouplerKind::parse(method).ok_or_else(|| {
        CliError::usage(format!(
            "--method: unknown decoupler \"{method}\" (one of: simplified, ideal, inverted)"
        ))
    })?;
    let (doc, sys) = super::load_model(path)?;
    let at = |e| CliError::at(&doc.file, "model", e);
    if sys.has_delay() {
        return Err(doc.err(
            "model",
            "has delays: the decouplers here are for rational models (the ratio of two delayed channels is a delay or a prediction); remove them or absorb them first",
        ));
    }
    let (p, m) = (sys.p(), sys.m());
    let (rows, cols) = match (outputs, inputs) {
        (Some(o), Some(i)) => (pair("--outputs", o, p)?, pair("--inputs", i, m)?),
        (None, None) if p == 2 && m == 2 => ([0, 1], [0, 1]),
        (None, None) => {
            return Err(doc.err(
                "model",
                format!("is {p}x{m}: a decoupler is for a 2x2 pair; pick one with --outputs i,j --inputs i,j"),
            ));
        }
        _ => {
            return Err(CliError::usage(
                "--outputs and --inputs go together (both pairs, 1-based)",
            ));
        }
    };
    let g = ss2tf(&sys).map_err(at)?;
    let pick = TfMatrix::new(
        rows.iter()
            .map(|&i| cols.iter().map(|&j| g.get(i, j).clone()).collect())
            .collect(),
    )
    .map_err(at)?;
    let r = decouple(&pick, kind).map_err(|e| CliError::at(&doc.file, "model", e))?;
    let lambda = pick.dcgain().ok().and_then(|g0| rga(g0.as_ref()).ok());
    let names = |v: &[String], ix: [usize; 2]| -> Vec<String> {
        ix.iter().map(|&k| v[k].clone()).collect()
    };
    let (on, inn) = (
        names(sys.output_names(), rows),
        names(sys.input_names(), cols),
    );
    let json = json!({
        "method": kind.name(),
        "outputs": on,
        "inputs": inn,
        "g": tf_json(&pick),
        "d": tf_json(&r.d),
        "q": tf_json(&r.q),
        "feedback": r.feedback.as_ref().map_or(Value::Null, |(a, b)| json!({
            "d12": tf_json(&TfMatrix::siso(a.clone())),
            "d21": tf_json(&TfMatrix::siso(b.clone())),
        })),
        "rga": lambda.as_ref().map_or(Value::Null, |l| out::mat(l.as_ref())),
    });
    let mut text = format!(
        "{}: {} decoupler of outputs ({}) from inputs ({})\n\nD (u = D v):\n",
        doc.file,
        kind.name(),
        on.join(", "),
        inn.join(", ")
    );
    text.push_str(&tf_text(&r.d));
    text.push_str("\nQ = G D (the decoupled loops):\n");
    text.push_str(&tf_text(&r.q));
    if let Some((a, b)) = &r.feedback {
        text.push_str("\nfeedback blocks u1 = v1 + d12 u2, u2 = v2 + d21 u1:\n");
        text.push_str(&tf_text(&TfMatrix::siso(a.clone())).replacen("function", "function d12", 1));
        text.push_str(&tf_text(&TfMatrix::siso(b.clone())).replacen("function", "function d21", 1));
    }
    match &lambda {
        Some(l) => {
            let _ = writeln!(
                text,
                "\nsteady-state relative gain array:\n{}",
                out::fmt_mat(l.as_ref(), "  ")
            );
        }
        None => {
            let _ = writeln!(
                text,
                "\nsteady-state relative gain array: undefined (G(0) is infinite or singular)"
            );
        }
    }
    Ok(Output { json, text })
}
