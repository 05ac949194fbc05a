//! `tiller check FILE`: runs the file's analysis, design and simulation and holds every
//! `[expected]` key tiller computes against the published value.
//!
//! A key holds when every entry satisfies |got − want| ≤ abs + rel·|want| (defaults
//! rel = 1e-3, abs = 1e-9; `[expected.tolerance] key = { rel = .., abs = .. }` per key).
//! Two more tables state a paper's conventions instead of bending tiller to them:
//! `[expected.offset] key = x` compares want with got + x (the USV thesis reports y(k) at
//! t = (k+1)·Ts, so its times are tiller's plus 0.1 s), and `[expected.map] key = { key =
//! "tiller_key", scale = s }` compares want with s·got of another key (a matrix printed
//! ×10³). Keys tiller does not compute are listed as unchecked, never passed.

use super::Output;
use super::design::design_doc;
use crate::error::CliError;
use crate::file::{Doc, Model, Node, Table, parse_model};
use crate::output as out;
use serde_json::{Map, Value, json};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Everything tiller computes for a file, by the key names `[expected]` uses.
fn computed(path: &Path, doc: &Doc) -> Result<Map<String, Value>, CliError> {
    let mut got = Map::new();
    let a = super::analyze::run(path)?.json;
    for k in ["poles", "dcgain", "ctrb_rank", "obsv_rank", "stable"] {
        if let Some(v) = a.get(k) {
            got.insert(k.into(), v.clone());
        }
    }
    let spec = parse_model(doc)?;
    let ss_of = |m: &Model| m.to_ss().ok();
    if let Some(s) = ss_of(&spec.model)
        && s.ts().is_some()
    {
        got.insert("ad".into(), out::mat(s.a()));
        got.insert("bd".into(), out::mat(s.b()));
    }
    let continuous = spec.continuous.as_ref().or(match spec.model.domain().ts() {
        None => Some(&spec.model),
        Some(_) => None,
    });
    if let Some(c) = continuous
        && let Some(s) = ss_of(c)
    {
        got.insert("a_c".into(), out::mat(s.a()));
        got.insert("b_c".into(), out::mat(s.b()));
        if let Ok(g) = tiller::lti::ss2tf(&s) {
            got.insert("tf_num".into(), out::grid(&g.nums()));
            got.insert("tf_den".into(), out::grid(&g.dens()));
        }
    }
    if super::design::is_pid(doc)? {
        pid_keys(path, doc, &mut got)?;
    } else if doc.root.contains_key("design") {
        let d = design_doc(doc)?;
        if let Value::Object(m) = d.json() {
            for (k, v) in m {
                if k != "reports" {
                    got.insert(k, v);
                }
            }
        }
        let states = d.model.state_names().to_vec();
        if doc.root.contains_key("simulation") {
            let sim = super::simulate::run_designed(
                doc,
                d,
                None,
                None,
                false,
                super::simulate::Precision::F64,
            )?
            .json;
            let idx = &sim["indices"];
            for (want, have) in [
                ("j_ise", "ise"),
                ("j_isu", "isu"),
                ("var_e", "var_e"),
                ("var_u", "var_u"),
                ("iae", "iae"),
                ("itae", "itae"),
            ] {
                got.insert(want.into(), idx[have].clone());
            }
            if let Value::Array(si) = &sim["step_info"] {
                for k in [
                    "rise_time",
                    "settling_time",
                    "overshoot",
                    "undershoot",
                    "peak",
                    "peak_time",
                    "steady_state_error",
                ] {
                    got.insert(
                        k.into(),
                        Value::Array(si.iter().map(|o| o[k].clone()).collect()),
                    );
                }
            }
            if let Value::Array(reg) = &sim["regulation"] {
                got.insert("regulation".into(), Value::Array(reg.clone()));
                for (name, v) in states.iter().zip(reg) {
                    got.insert(format!("settling_{name}"), v.clone());
                }
            }
        }
    }
    Ok(got)
}

/// What a PID file computes: the file's own tuning (`tuning`, as `tiller tune` reports it)
/// and every rule table on its FOPDT, by rule name (`zn`, `zn_closed`, `cc`, `cc_thesis`,
/// `simc`, `amigo`, `imc`), each `{p, pi, pid}` of `{kc, ti, td}`.
fn pid_keys(path: &Path, doc: &Doc, got: &mut Map<String, Value>) -> Result<(), CliError> {
    let tuned = super::tune::run_tune(path, None, crate::file::pid::Overrides::default())?.json;
    got.insert("tuning".into(), tuned.clone());
    if let Some(f) = tuned.get("fopdt").filter(|f| f.is_object()) {
        let num = |k: &str| f[k].as_f64().unwrap_or(f64::NAN);
        let plant = tiller::plants::Fopdt::new(num("k"), num("t"), num("l"))
            .map_err(|e| CliError::at(&doc.file, "design.fopdt", e))?;
        for rule in tiller::design::Rule::ALL {
            let t = tiller::design::tune_fopdt(rule, &plant)
                .map_err(|e| CliError::at(&doc.file, "design.fopdt", e))?;
            let row = |g: Option<tiller::design::PidGains>| {
                g.map_or(Value::Null, |g| {
                    json!({"kc": out::num(g.kc), "ti": g.ti.map_or(Value::Null, out::num), "td": g.td.map_or(Value::Null, out::num)})
                })
            };
            got.insert(
                rule.name().replace('-', "_"),
                json!({"p": row(t.p), "pi": row(t.pi), "pid": row(t.pid)}),
            );
        }
    }
    Ok(())
}

/// `got` reduced to the keys of `want` where `want` is a table (recursively), so a
/// published table of some fields compares with tiller's fuller one; `None` when a key
/// `want` has is missing from `got`.
fn project(want: &Value, got: &Value) -> Option<Value> {
    match (want, got) {
        (Value::Object(w), Value::Object(g)) => {
            let mut m = Map::new();
            for (k, wv) in w {
                m.insert(k.clone(), project(wv, g.get(k)?)?);
            }
            Some(Value::Object(m))
        }
        (Value::Array(w), Value::Array(g)) if w.len() == g.len() => Some(Value::Array(
            w.iter()
                .zip(g)
                .map(|(a, b)| project(a, b))
                .collect::<Option<_>>()?,
        )),
        (Value::Object(_), _) => None,
        _ => Some(got.clone()),
    }
}

/// The numbers of a value, flattened, with its shape; `None` when it holds a non-number.
fn flatten(v: &Value, shape: &mut Vec<usize>, out: &mut Vec<f64>, depth: usize) -> Option<()> {
    match v {
        Value::Number(n) => {
            out.push(n.as_f64()?);
            Some(())
        }
        Value::Array(items) => {
            if shape.len() <= depth {
                shape.push(items.len());
            }
            for it in items {
                flatten(it, shape, out, depth + 1)?;
            }
            Some(())
        }
        // A table's numbers in key order (both sides are projected to the same keys).
        Value::Object(m) => {
            for v in m.values() {
                flatten(v, shape, out, depth + 1)?;
            }
            Some(())
        }
        _ => None,
    }
}

fn node_json(n: &Node) -> Value {
    match n {
        Node::Null => Value::Null,
        Node::Bool(b) => json!(b),
        Node::Num(x) => out::num(*x),
        Node::Str(s) => json!(s),
        Node::Arr(a) => Value::Array(a.iter().map(node_json).collect()),
        Node::Table(t) => Value::Object(t.iter().map(|(k, v)| (k.clone(), node_json(v))).collect()),
    }
}

/// One comparison.
struct Row {
    key: String,
    status: &'static str,
    worst: Option<f64>,
    note: String,
}

/// One `[expected]` entry: the published value and how to compare tiller's with it.
struct Expectation {
    /// The key in `[expected]`.
    key: String,
    /// tiller's key (`[expected.map]`, else the same) and the scale applied to its value.
    src: String,
    scale: f64,
    /// Tolerances (`[expected.tolerance]`): |err| ≤ abs + rel |want|.
    rel: f64,
    abs: f64,
    /// Added to tiller's value first (`[expected.offset]`).
    offset: f64,
    /// The published value.
    want: Value,
}

/// The `[expected]` table with its `map`, `tolerance` and `offset` sub-tables.
fn expectations(doc: &Doc) -> Result<Vec<Expectation>, CliError> {
    let exp = doc.table("expected")?.ok_or_else(|| {
        doc.err(
            "expected",
            "missing: the file has no [expected] table to check",
        )
    })?;
    let expt = Table::new(doc, "expected", exp);
    let sub = |name: &str| -> Result<BTreeMap<String, Node>, CliError> {
        Ok(expt
            .table(name)?
            .map(|t| t.raw().clone())
            .unwrap_or_default())
    };
    let (tol, offset, map) = (sub("tolerance")?, sub("offset")?, sub("map")?);
    let mut out = Vec::new();
    for (key, want) in exp {
        if matches!(key.as_str(), "tolerance" | "offset" | "map") {
            continue;
        }
        // Which tiller key, scaled how.
        let (src, scale) = match map.get(key) {
            Some(Node::Table(t)) => {
                let tt = Table::new(doc, &format!("expected.map.{key}"), t);
                tt.only(&["key", "scale"])?;
                let Some(Node::Str(s)) = t.get("key") else {
                    return Err(tt.err("key", "missing: the tiller key to compare with"));
                };
                (s.clone(), tt.number("scale")?.unwrap_or(1.0))
            }
            Some(_) => {
                return Err(doc.err(
                    &format!("expected.map.{key}"),
                    "must be a table { key = .., scale = .. }",
                ));
            }
            None => (key.clone(), 1.0),
        };
        let (rel, abs) = match tol.get(key) {
            None => (1e-3, 1e-9),
            Some(Node::Table(t)) => {
                let tt = Table::new(doc, &format!("expected.tolerance.{key}"), t);
                tt.only(&["rel", "abs"])?;
                (
                    tt.number("rel")?.unwrap_or(1e-3),
                    tt.number("abs")?.unwrap_or(1e-9),
                )
            }
            Some(_) => {
                return Err(doc.err(
                    &format!("expected.tolerance.{key}"),
                    "must be a table { rel = .., abs = .. }",
                ));
            }
        };
        let offset = match offset.get(key) {
            None => 0.0,
            Some(Node::Num(x)) => *x,
            Some(_) => return Err(doc.err(&format!("expected.offset.{key}"), "must be a number")),
        };
        out.push(Expectation {
            key: key.clone(),
            src,
            scale,
            rel,
            abs,
            offset,
            want: node_json(want),
        });
    }
    Ok(out)
}

/// tiller's value `got` (absent: not computed) against one expectation.
fn compare(e: &Expectation, got: Option<&Value>) -> Row {
    let row = |status, worst, note: String| Row {
        key: e.key.clone(),
        status,
        worst,
        note,
    };
    let Some(g) = got else {
        return row("unchecked", None, "not computed by tiller".into());
    };
    let Some(projected) = project(&e.want, g) else {
        return row(
            "unchecked",
            None,
            "tiller's value lacks a field of the published table".into(),
        );
    };
    let g = &projected;
    let (mut ws, mut wv, mut gs, mut gv) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    if flatten(&e.want, &mut ws, &mut wv, 0).is_none() {
        return row("unchecked", None, "not a number or array of numbers".into());
    }
    if flatten(g, &mut gs, &mut gv, 0).is_none() {
        return row("miss", None, format!("tiller's value is not numeric: {g}"));
    }
    // A scalar is the same as a one-element array.
    let same_shape = ws == gs || (wv.len() == 1 && gv.len() == 1);
    if !same_shape || wv.len() != gv.len() {
        return row("miss", None, format!("shape {ws:?}, tiller's is {gs:?}"));
    }
    let mut worst: f64 = 0.0;
    let mut ok = true;
    for (w, g) in wv.iter().zip(&gv) {
        let g = e.scale * g + e.offset;
        let err = (g - w).abs();
        if err.is_nan() || err > e.abs + e.rel * w.abs() {
            ok = false;
        }
        worst = worst.max(if err.is_nan() { f64::INFINITY } else { err });
    }
    let mut note = format!("rel {:e}, abs {:e}", e.rel, e.abs);
    if e.scale != 1.0 {
        let _ = write!(note, "; {} x tiller's {}", e.scale, e.src);
    } else if e.src != e.key {
        let _ = write!(note, "; tiller's {}", e.src);
    }
    if e.offset != 0.0 {
        let _ = write!(note, "; offset {}", e.offset);
    }
    row(if ok { "match" } else { "miss" }, Some(worst), note)
}

/// Runs the command: the file's expectations, what tiller computes, the comparison.
pub fn run(path: &Path) -> Result<Output, CliError> {
    let doc = Doc::load(path)?;
    let exps = expectations(&doc)?;
    let got = computed(path, &doc)?;
    let rows: Vec<Row> = exps.iter().map(|e| compare(e, got.get(&e.src))).collect();
    Ok(report(&doc.file, &rows))
}

/// The comparison as a table and JSON.
fn report(file: &str, rows: &[Row]) -> Output {
    let count = |s: &str| rows.iter().filter(|r| r.status == s).count();
    let (matched, missed, unchecked) = (count("match"), count("miss"), count("unchecked"));
    let mut text = format!("{file}: {matched} match, {missed} miss, {unchecked} unchecked\n\n");
    let _ = writeln!(
        text,
        "{:<22} {:<10} {:>12}  tolerance / note",
        "key", "status", "max |err|"
    );
    for r in rows {
        let _ = writeln!(
            text,
            "{:<22} {:<10} {:>12}  {}",
            r.key,
            r.status,
            r.worst.map_or("-".into(), |w| format!("{w:.3e}")),
            r.note
        );
    }
    let keys = |s: &str| -> Vec<String> {
        rows.iter()
            .filter(|r| r.status == s)
            .map(|r| r.key.clone())
            .collect()
    };
    let json = json!({
        "file": file,
        "matched": matched,
        "missed": keys("miss"),
        "unchecked": keys("unchecked"),
        "results": rows.iter().map(|r| json!({"key": r.key, "status": r.status, "max_abs_err": r.worst.map_or(Value::Null, out::num), "note": r.note})).collect::<Vec<_>>(),
    });
    // A miss is reported in the output; the binary exits 1 when `missed` is not empty.
    Output { json, text }
}
