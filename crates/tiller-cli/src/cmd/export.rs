//! `tiller export FILE --lang c|rust [--type f32|f64] --out DIR [--prefix NAME]`: the
//! file's designed controller as source for firmware. Parse → `tiller::export` → files.

use super::Output;
use super::design::design_doc;
use super::simulate::Precision;
use crate::error::CliError;
use crate::file::Doc;
use serde_json::json;
use std::path::{Path, PathBuf};
use tiller::design::Runtime;
use tiller::export::{ExportReal, c_source, rust_source};

/// The kinds that have a control law to export.
const EXPORTABLE: &str = "dlqr/lqr (state feedback), lqg, dlqt-i, lqi, pid";

/// What `tiller export` was asked.
pub struct ExportArgs<'a> {
    /// The experiment file.
    pub file: &'a Path,
    /// `c` or `rust`.
    pub lang: &'a str,
    /// The number format.
    pub precision: Precision,
    /// The directory written to (created if missing).
    pub out: &'a Path,
    /// `--prefix`.
    pub prefix: Option<&'a str>,
}

/// Runs the command.
pub fn run(a: &ExportArgs) -> Result<Output, CliError> {
    if !matches!(a.lang, "c" | "rust") {
        return Err(CliError::usage(format!(
            "--lang: \"{}\" is not a language tiller exports; use c or rust",
            a.lang
        )));
    }
    let doc = Doc::load(a.file)?;
    let mut designed = design_doc(&doc)?;
    let kind = designed.kind;
    let refuse = |why: &str| {
        doc.err(
            "design.kind",
            format!("a \"{kind}\" design {why}; the kinds that export are {EXPORTABLE}"),
        )
    };
    let ts = designed.model.ts().ok_or_else(|| {
        doc.err(
            "model",
            "the exported controller is discrete: give the model a ts, or discretize it",
        )
    })?;
    let files = match a.precision {
        Precision::F64 => {
            let (rt, _) = designed
                .runtime
                .take()
                .ok_or_else(|| refuse("is an estimator without a control law"))?;
            generate(&doc, &rt, ts, a)?
        }
        Precision::F32 => {
            let rt = designed
                .runtime32
                .take()
                .ok_or_else(|| refuse("is an estimator without a control law"))?;
            generate(&doc, &rt, ts, a)?
        }
    };
    std::fs::create_dir_all(a.out)
        .map_err(|e| CliError::usage(format!("--out {}: {e}", a.out.display())))?;
    let mut written = Vec::new();
    for (path, text) in &files {
        std::fs::write(path, text)
            .map_err(|e| CliError::usage(format!("--out {}: {e}", path.display())))?;
        written.push(path.display().to_string());
    }
    let ty = match a.precision {
        Precision::F64 => "f64",
        Precision::F32 => "f32",
    };
    let text = format!(
        "{}: the {kind} controller in {} ({ty}), Ts = {ts} s\n{}",
        doc.file,
        if a.lang == "c" { "C99" } else { "Rust" },
        written
            .iter()
            .map(|p| format!("wrote {p}\n"))
            .collect::<String>()
    );
    Ok(Output {
        json: json!({"kind": kind, "lang": a.lang, "type": ty, "ts": ts, "files": written}),
        text,
    })
}

fn generate<R: ExportReal>(
    doc: &Doc,
    rt: &Runtime<R>,
    ts: f64,
    a: &ExportArgs,
) -> Result<Vec<(PathBuf, String)>, CliError> {
    let err = |e| CliError::at(&doc.file, "design", e);
    if a.lang == "c" {
        let c = c_source(rt, ts, a.prefix).map_err(|e| match e {
            tiller::export::ExportError::Prefix(_) => CliError::usage(format!("--prefix: {e}")),
            e => err(e),
        })?;
        Ok(vec![
            (a.out.join(format!("{}.h", c.stem)), c.header),
            (a.out.join(format!("{}.c", c.stem)), c.source),
        ])
    } else {
        let stem = a.prefix.unwrap_or("tiller_controller");
        let rs = rust_source(rt, ts).map_err(err)?;
        Ok(vec![(a.out.join(format!("{stem}.rs")), rs)])
    }
}
