//! The experiment/model file format: TOML, or JSON with the same keys.
//!
//! The file is read into a [`Node`] tree, then walked by hand so that every error names
//! the file, the dotted key and the row/column (`model.a[2][1]: not a finite number`).
//! The format is documented in docs/file-format.md.

use crate::error::CliError;
use std::collections::BTreeMap;
use std::path::Path;
use tiller::Mat;
use tiller::discretize::{METHOD_NAMES, Method, c2d};
use tiller::lti::{Domain, StateSpace, Tf, TfMatrix, tfm2ss};
use tiller::plants::Fossen3Dof;

/// A parsed value of either syntax. TOML integers become numbers; `nan`/`inf` survive so
/// that they can be reported.
#[derive(Clone, Debug, PartialEq)]
pub enum Node {
    /// JSON `null`.
    Null,
    /// A boolean.
    Bool(bool),
    /// A number.
    Num(f64),
    /// A string (TOML datetimes are kept as their text).
    Str(String),
    /// An array.
    Arr(Vec<Node>),
    /// A table/object.
    Table(BTreeMap<String, Node>),
}

impl Node {
    fn from_toml(v: toml::Value) -> Node {
        match v {
            toml::Value::String(s) => Node::Str(s),
            toml::Value::Integer(i) => Node::Num(i as f64),
            toml::Value::Float(x) => Node::Num(x),
            toml::Value::Boolean(b) => Node::Bool(b),
            toml::Value::Datetime(d) => Node::Str(d.to_string()),
            toml::Value::Array(a) => Node::Arr(a.into_iter().map(Node::from_toml).collect()),
            toml::Value::Table(t) => Node::Table(
                t.into_iter()
                    .map(|(k, v)| (k, Node::from_toml(v)))
                    .collect(),
            ),
        }
    }

    fn from_json(v: serde_json::Value) -> Node {
        match v {
            serde_json::Value::Null => Node::Null,
            serde_json::Value::Bool(b) => Node::Bool(b),
            serde_json::Value::Number(n) => Node::Num(n.as_f64().unwrap_or(f64::NAN)),
            serde_json::Value::String(s) => Node::Str(s),
            serde_json::Value::Array(a) => Node::Arr(a.into_iter().map(Node::from_json).collect()),
            serde_json::Value::Object(o) => Node::Table(
                o.into_iter()
                    .map(|(k, v)| (k, Node::from_json(v)))
                    .collect(),
            ),
        }
    }

    /// A short name of the value's type, for messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            Node::Null => "null",
            Node::Bool(_) => "a boolean",
            Node::Num(_) => "a number",
            Node::Str(_) => "a string",
            Node::Arr(_) => "an array",
            Node::Table(_) => "a table",
        }
    }
}

/// A loaded file: its name (for messages) and its root table.
#[derive(Clone, Debug)]
pub struct Doc {
    /// The path as given.
    pub file: String,
    /// The root table.
    pub root: BTreeMap<String, Node>,
}

impl Doc {
    /// Reads a TOML file, or a JSON file when the name ends in `.json`.
    pub fn load(path: &Path) -> Result<Doc, CliError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| CliError::input(&file, "", format!("cannot read: {e}")))?;
        Doc::parse(
            &file,
            &text,
            path.extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("json")),
        )
    }

    /// Parses text as TOML or JSON.
    pub fn parse(file: &str, text: &str, json: bool) -> Result<Doc, CliError> {
        let root = if json {
            let v: serde_json::Value = serde_json::from_str(text)
                .map_err(|e| CliError::input(file, "", format!("invalid JSON: {e}")))?;
            Node::from_json(v)
        } else {
            let t: toml::Table = toml::from_str(text).map_err(|e| {
                CliError::input(
                    file,
                    "",
                    format!("invalid TOML: {}", one_line(&e.to_string())),
                )
            })?;
            Node::from_toml(toml::Value::Table(t))
        };
        match root {
            Node::Table(root) => Ok(Doc {
                file: file.to_string(),
                root,
            }),
            other => Err(CliError::input(
                file,
                "",
                format!("the file must hold a table, not {}", other.type_name()),
            )),
        }
    }

    /// An error at `key`.
    pub fn err(&self, key: &str, msg: impl std::fmt::Display) -> CliError {
        CliError::input(&self.file, key, msg)
    }

    /// The table at a top-level key, if present.
    pub fn table(&self, key: &str) -> Result<Option<&BTreeMap<String, Node>>, CliError> {
        match self.root.get(key) {
            None => Ok(None),
            Some(Node::Table(t)) => Ok(Some(t)),
            Some(other) => {
                Err(self.err(key, format!("must be a table, not {}", other.type_name())))
            }
        }
    }
}

/// Folds a multi-line parser message onto one line.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Reads values out of one table, naming `prefix.key` in every error, and rejecting keys
/// it was not asked about (typos must not pass silently).
pub struct Table<'a> {
    doc: &'a Doc,
    prefix: String,
    t: &'a BTreeMap<String, Node>,
}

impl<'a> Table<'a> {
    /// A reader for table `t` found at `prefix`.
    pub fn new(doc: &'a Doc, prefix: &str, t: &'a BTreeMap<String, Node>) -> Self {
        Table {
            doc,
            prefix: prefix.to_string(),
            t,
        }
    }

    /// The document the table belongs to.
    pub fn doc(&self) -> &'a Doc {
        self.doc
    }

    /// The dotted key of a child.
    pub fn key(&self, k: &str) -> String {
        if self.prefix.is_empty() {
            k.to_string()
        } else {
            format!("{}.{k}", self.prefix)
        }
    }

    /// An error at child `k`.
    pub fn err(&self, k: &str, msg: impl std::fmt::Display) -> CliError {
        self.doc.err(&self.key(k), msg)
    }

    /// The whole table.
    pub fn raw(&self) -> &'a BTreeMap<String, Node> {
        self.t
    }

    /// Raw child value.
    pub fn get(&self, k: &str) -> Option<&'a Node> {
        self.t.get(k)
    }

    /// True when the key is present.
    pub fn has(&self, k: &str) -> bool {
        self.t.contains_key(k)
    }

    /// Errors on any key outside `known`.
    pub fn only(&self, known: &[&str]) -> Result<(), CliError> {
        for k in self.t.keys() {
            if !known.contains(&k.as_str()) {
                return Err(self.err(
                    k,
                    format!("unknown key (expected one of: {})", known.join(", ")),
                ));
            }
        }
        Ok(())
    }

    /// A finite number.
    pub fn number(&self, k: &str) -> Result<Option<f64>, CliError> {
        match self.get(k) {
            None => Ok(None),
            Some(n) => number(n).map(Some).map_err(|m| self.err(k, m)),
        }
    }

    /// A string.
    pub fn string(&self, k: &str) -> Result<Option<&'a str>, CliError> {
        match self.get(k) {
            None => Ok(None),
            Some(Node::Str(s)) => Ok(Some(s)),
            Some(other) => Err(self.err(k, format!("must be a string, not {}", other.type_name()))),
        }
    }

    /// A boolean.
    pub fn boolean(&self, k: &str) -> Result<Option<bool>, CliError> {
        match self.get(k) {
            None => Ok(None),
            Some(Node::Bool(b)) => Ok(Some(*b)),
            Some(other) => Err(self.err(
                k,
                format!("must be true or false, not {}", other.type_name()),
            )),
        }
    }

    /// A list of strings.
    pub fn strings(&self, k: &str) -> Result<Option<Vec<String>>, CliError> {
        match self.get(k) {
            None => Ok(None),
            Some(Node::Arr(a)) => a
                .iter()
                .enumerate()
                .map(|(i, n)| match n {
                    Node::Str(s) => Ok(s.clone()),
                    other => Err(self.doc.err(
                        &format!("{}[{i}]", self.key(k)),
                        format!("must be a string, not {}", other.type_name()),
                    )),
                })
                .collect::<Result<Vec<_>, _>>()
                .map(Some),
            Some(other) => Err(self.err(
                k,
                format!("must be an array of strings, not {}", other.type_name()),
            )),
        }
    }

    /// A vector of finite numbers (a scalar counts as a vector of one).
    pub fn vector(&self, k: &str) -> Result<Option<Vec<f64>>, CliError> {
        match self.get(k) {
            None => Ok(None),
            Some(n) => vector(n, &self.key(k))
                .map(Some)
                .map_err(|(key, m)| self.doc.err(&key, m)),
        }
    }

    /// A matrix given as an array of rows (a scalar counts as 1×1).
    pub fn matrix(&self, k: &str) -> Result<Option<Mat<f64>>, CliError> {
        match self.get(k) {
            None => Ok(None),
            Some(n) => matrix(n, &self.key(k))
                .map(Some)
                .map_err(|(key, m)| self.doc.err(&key, m)),
        }
    }

    /// A weight matrix of size `size`×`size`: a flat array is its diagonal, an array of
    /// rows the full matrix, a number a 1×1 matrix. The size is checked here so that the
    /// error names the key.
    pub fn weight(&self, k: &str, size: usize) -> Result<Option<Mat<f64>>, CliError> {
        let Some(n) = self.get(k) else {
            return Ok(None);
        };
        let flat = matches!(n, Node::Arr(a) if a.iter().all(|v| matches!(v, Node::Num(_))) && !a.is_empty());
        let w = if flat {
            let d = self.vector(k)?.unwrap_or_default();
            if d.len() != size {
                return Err(self.err(
                    k,
                    format!("a diagonal weight needs {size} entries, got {}", d.len()),
                ));
            }
            tiller::linalg::diag(&d)
        } else {
            let w = self.matrix(k)?.unwrap_or_else(|| Mat::zeros(0, 0));
            if w.nrows() != size || w.ncols() != size {
                return Err(self.err(
                    k,
                    format!(
                        "must be {size}x{size} (or a diagonal of {size} entries), got {}x{}",
                        w.nrows(),
                        w.ncols()
                    ),
                ));
            }
            w
        };
        Ok(Some(w))
    }

    /// A sub-table.
    pub fn table(&self, k: &str) -> Result<Option<Table<'a>>, CliError> {
        match self.get(k) {
            None => Ok(None),
            Some(Node::Table(t)) => Ok(Some(Table::new(self.doc, &self.key(k), t))),
            Some(other) => Err(self.err(k, format!("must be a table, not {}", other.type_name()))),
        }
    }
}

fn number(n: &Node) -> Result<f64, String> {
    match n {
        Node::Num(x) if x.is_finite() => Ok(*x),
        Node::Num(x) => Err(format!("not a finite number ({x})")),
        other => Err(format!("must be a number, not {}", other.type_name())),
    }
}

type KeyedErr = (String, String);

fn vector(n: &Node, key: &str) -> Result<Vec<f64>, KeyedErr> {
    match n {
        Node::Num(_) => number(n).map(|x| vec![x]).map_err(|m| (key.to_string(), m)),
        Node::Arr(a) => a
            .iter()
            .enumerate()
            .map(|(i, v)| number(v).map_err(|m| (format!("{key}[{i}]"), m)))
            .collect(),
        other => Err((
            key.to_string(),
            format!("must be an array of numbers, not {}", other.type_name()),
        )),
    }
}

fn matrix(n: &Node, key: &str) -> Result<Mat<f64>, KeyedErr> {
    match n {
        Node::Num(_) => number(n)
            .map(|x| Mat::from_fn(1, 1, |_, _| x))
            .map_err(|m| (key.to_string(), m)),
        Node::Arr(rows) => {
            if rows.is_empty() {
                return Ok(Mat::zeros(0, 0));
            }
            let mut out: Vec<Vec<f64>> = Vec::with_capacity(rows.len());
            for (i, r) in rows.iter().enumerate() {
                let rk = format!("{key}[{i}]");
                let row = match r {
                    Node::Arr(_) => vector(r, &rk)?,
                    Node::Num(_) => {
                        return Err((key.to_string(), "must be an array of rows, e.g. [[1, 0], [0, 1]] (a flat array is ambiguous: write [[...]] for a row)".into()))
                    }
                    other => return Err((rk, format!("must be a row (an array of numbers), not {}", other.type_name()))),
                };
                if let Some(first) = out.first()
                    && row.len() != first.len()
                {
                    return Err((
                        rk,
                        format!(
                            "ragged rows: this row has {} entries, row 0 has {}",
                            row.len(),
                            first.len()
                        ),
                    ));
                }
                out.push(row);
            }
            let c = out[0].len();
            Ok(Mat::from_fn(out.len(), c, |i, j| out[i][j]))
        }
        other => Err((
            key.to_string(),
            format!(
                "must be a matrix (an array of rows), not {}",
                other.type_name()
            ),
        )),
    }
}

/// The model a file describes, before any design.
#[derive(Clone, Debug)]
pub enum Model {
    /// A state-space model (boxed: it is much larger than a transfer matrix handle).
    Ss(Box<StateSpace>),
    /// A (SISO or MIMO) transfer function.
    Tf(TfMatrix),
}

impl Model {
    /// A state-space view: the model itself, or a minimal realisation of a transfer matrix.
    pub fn to_ss(&self) -> tiller::error::Result<StateSpace> {
        match self {
            Model::Ss(s) => Ok((**s).clone()),
            Model::Tf(g) => tfm2ss(g),
        }
    }

    /// The time domain.
    pub fn domain(&self) -> Domain {
        match self {
            Model::Ss(s) => s.domain(),
            Model::Tf(g) => g.domain(),
        }
    }
}

/// Process and measurement noise variances (`[model.noise]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Noise {
    /// Covariance of the process-noise inputs (the columns of `g`), q×q: `w` (full or its
    /// diagonal) or `w_var` (the diagonal); none when not given.
    pub w: Option<Mat<f64>>,
    /// Covariance of the measurement noise, p×p: `v` or `v_var`.
    pub v: Option<Mat<f64>>,
}

/// Everything `[model]` holds.
#[derive(Clone, Debug)]
pub struct ModelSpec {
    /// The model after any `discretize`.
    pub model: Model,
    /// The continuous model before `discretize`, when there was one.
    pub continuous: Option<Model>,
    /// Process-noise input matrix Γ (`g`), n×q.
    pub g: Option<Mat<f64>>,
    /// Noise variances.
    pub noise: Option<Noise>,
    /// The nonlinear plant the simulation integrates (`nonlinear = true` on a physical
    /// plant); the design keeps using `model`, its (discretised) linearisation.
    pub nonlinear: Option<tiller::plants::Fossen3DofNonlinear>,
}

const SS_KEYS: &[&str] = &[
    "domain",
    "ts",
    "a",
    "b",
    "c",
    "d",
    "g",
    "state_names",
    "input_names",
    "output_names",
    "discretize",
    "noise",
];
const TF_KEYS: &[&str] = &[
    "domain",
    "ts",
    "num",
    "den",
    "input_names",
    "output_names",
    "discretize",
];
const PLANT_KEYS: &[&str] = &[
    "plant",
    "params",
    "discretize",
    "noise",
    "nonlinear",
    "kinematics",
];
/// Physical plants `plant = ...` accepts.
pub const PLANTS: &[&str] = &["fossen3dof", "fopdt"];

/// Parses `[model]` of a document.
pub fn parse_model(doc: &Doc) -> Result<ModelSpec, CliError> {
    let t = doc
        .table("model")?
        .ok_or_else(|| doc.err("model", "missing: the file needs a [model] table"))?;
    let t = Table::new(doc, "model", t);
    let mut nonlinear = None;
    let (model, g) = if t.has("plant") {
        t.only(PLANT_KEYS)?;
        let (lin, nl) = parse_plant(&t)?;
        nonlinear = nl;
        (Model::Ss(Box::new(lin)), None)
    } else if t.has("num") || t.has("den") {
        t.only(TF_KEYS)?;
        (Model::Tf(parse_tf(&t)?), None)
    } else if t.has("a") {
        t.only(SS_KEYS)?;
        parse_ss(&t)?
    } else {
        return Err(doc.err("model", "needs a state-space model (a, b, ...), a transfer function (num, den) or a physical plant (plant = ...)"));
    };
    let noise = parse_noise(&t, &model, g.as_ref())?;
    // A plant sampled exactly by its own rule (fopdt with delay = "exact") is discrete
    // already: its `discretize` was the sample time.
    let presampled = model.domain().is_discrete() && t.has("plant");
    let (model, continuous) = match t.table("discretize")? {
        _ if presampled => (model, None),
        None => (model, None),
        Some(dt) => {
            dt.only(&["ts", "method", "prewarp"])?;
            if model.domain().is_discrete() {
                return Err(t.err("discretize", "the model is already discrete"));
            }
            let ts = dt
                .number("ts")?
                .ok_or_else(|| dt.err("ts", "missing: discretize needs a sample time"))?;
            if ts <= 0.0 {
                return Err(dt.err("ts", format!("must be positive, got {ts}")));
            }
            let method = parse_method(&dt, "method", dt.string("method")?.unwrap_or("zoh"))?;
            let method =
                with_prewarp(method, dt.number("prewarp")?).map_err(|m| dt.err("prewarp", m))?;
            let sd = match &model {
                Model::Ss(s) => Model::Ss(Box::new(
                    c2d(s, ts, method)
                        .map_err(|e| CliError::at(&doc.file, &t.key("discretize"), e))?,
                )),
                Model::Tf(g) => Model::Tf(
                    tiller::discretize::c2d_tfm(g, ts, method)
                        .map_err(|e| CliError::at(&doc.file, &t.key("discretize"), e))?,
                ),
            };
            (sd, Some(model))
        }
    };
    Ok(ModelSpec {
        model,
        continuous,
        g,
        noise,
        nonlinear,
    })
}

/// A method name as accepted by `discretize.method` and `--method`.
pub fn parse_method(t: &Table, key: &str, name: &str) -> Result<Method, CliError> {
    Method::parse(name).ok_or_else(|| {
        t.err(
            key,
            format!("unknown method \"{name}\" (expected one of: {METHOD_NAMES})"),
        )
    })
}

/// Adds a prewarp frequency to Tustin; refuses it for the other methods.
pub fn with_prewarp(method: Method, prewarp: Option<f64>) -> Result<Method, String> {
    match (method, prewarp) {
        (m, None) => Ok(m),
        (Method::Tustin { .. }, Some(w)) => Ok(Method::Tustin { prewarp: Some(w) }),
        (m, Some(_)) => Err(format!(
            "a prewarp frequency applies to tustin only, not {}",
            m.name()
        )),
    }
}

fn parse_domain(t: &Table) -> Result<Domain, CliError> {
    let ts = t.number("ts")?;
    match t.string("domain")? {
        Some("continuous") => match ts {
            Some(_) => Err(t.err(
                "ts",
                "given for a continuous model (remove it, or set domain = \"discrete\")",
            )),
            None => Ok(Domain::Continuous),
        },
        Some("discrete") => match ts {
            None => Err(t.err("ts", "missing: a discrete model needs its sample time")),
            Some(x) if x <= 0.0 => Err(t.err("ts", format!("must be positive, got {x}"))),
            Some(x) => Ok(Domain::Discrete(x)),
        },
        Some(other) => Err(t.err(
            "domain",
            format!("must be \"continuous\" or \"discrete\", not \"{other}\""),
        )),
        // Like MATLAB's ss(A, B, C, D[, Ts]): a sample time makes the model discrete.
        None => match ts {
            None => Ok(Domain::Continuous),
            Some(x) if x <= 0.0 => Err(t.err("ts", format!("must be positive, got {x}"))),
            Some(x) => Ok(Domain::Discrete(x)),
        },
    }
}

fn shape_err(
    t: &Table,
    k: &str,
    m: &Mat<f64>,
    rows: usize,
    cols: usize,
    rule: &str,
) -> Result<(), CliError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(t.err(
            k,
            format!(
                "is {}x{}, must be {rows}x{cols} ({rule})",
                m.nrows(),
                m.ncols()
            ),
        ));
    }
    Ok(())
}

fn parse_ss(t: &Table) -> Result<(Model, Option<Mat<f64>>), CliError> {
    let domain = parse_domain(t)?;
    let a = t.matrix("a")?.ok_or_else(|| t.err("a", "missing"))?;
    let n = a.nrows();
    if a.ncols() != n {
        return Err(t.err(
            "a",
            format!("must be square, is {}x{}", a.nrows(), a.ncols()),
        ));
    }
    let b = t.matrix("b")?.ok_or_else(|| t.err("b", "missing"))?;
    if b.nrows() != n {
        return Err(t.err(
            "b",
            format!("has {} rows, must have n = {n} (the size of a)", b.nrows()),
        ));
    }
    let m = b.ncols();
    let c = t.matrix("c")?.unwrap_or_else(|| Mat::identity(n, n));
    if c.ncols() != n {
        return Err(t.err(
            "c",
            format!(
                "has {} columns, must have n = {n} (the size of a)",
                c.ncols()
            ),
        ));
    }
    let p = c.nrows();
    let d = t.matrix("d")?.unwrap_or_else(|| Mat::zeros(p, m));
    shape_err(t, "d", &d, p, m, "outputs x inputs, from c and b")?;
    let g = t.matrix("g")?;
    if let Some(g) = &g
        && g.nrows() != n
    {
        return Err(t.err(
            "g",
            format!("has {} rows, must have n = {n} (the size of a)", g.nrows()),
        ));
    }
    let sys =
        StateSpace::new(a, b, c, d, domain).map_err(|e| CliError::at(&t.doc.file, &t.prefix, e))?;
    let sys = names(t, sys)?;
    Ok((Model::Ss(Box::new(sys)), g))
}

fn names(t: &Table, sys: StateSpace) -> Result<StateSpace, CliError> {
    let (n, m, p) = (sys.n(), sys.m(), sys.p());
    let s = t.strings("state_names")?;
    let i = t.strings("input_names")?;
    let o = t.strings("output_names")?;
    for (k, v, want) in [
        ("state_names", &s, n),
        ("input_names", &i, m),
        ("output_names", &o, p),
    ] {
        if let Some(v) = v
            && v.len() != want
        {
            return Err(t.err(k, format!("has {} names, the model has {want}", v.len())));
        }
    }
    sys.with_names(s, i, o)
        .map_err(|e| CliError::at(&t.doc.file, &t.prefix, e))
}

/// `num`/`den`: flat arrays (SISO), or outputs × inputs × coefficients (MIMO).
fn parse_tf(t: &Table) -> Result<TfMatrix, CliError> {
    let domain = parse_domain(t)?;
    let num = t.get("num").ok_or_else(|| t.err("num", "missing"))?;
    let den = t.get("den").ok_or_else(|| t.err("den", "missing"))?;
    let nested = |n: &Node| matches!(n, Node::Arr(a) if a.first().is_some_and(|x| matches!(x, Node::Arr(_))));
    let mk = |nv: Vec<f64>, dv: Vec<f64>, nk: &str, dk: &str| -> Result<Tf, CliError> {
        if nv.is_empty() {
            return Err(t.doc.err(nk, "needs at least one coefficient"));
        }
        if dv.is_empty() {
            return Err(t.doc.err(dk, "needs at least one coefficient"));
        }
        if dv[0] == 0.0 {
            return Err(t.doc.err(
                &format!("{dk}[0]"),
                "the leading denominator coefficient is zero (drop leading zeros)",
            ));
        }
        if dv.iter().all(|&x| x == 0.0) {
            return Err(t.doc.err(dk, "the denominator is zero"));
        }
        Tf::new(&nv, &dv, domain).map_err(|e| CliError::at(&t.doc.file, dk, e))
    };
    let tfm = if !nested(num) && !nested(den) {
        let (nk, dk) = (t.key("num"), t.key("den"));
        let nv = vector(num, &nk).map_err(|(k, m)| t.doc.err(&k, m))?;
        let dv = vector(den, &dk).map_err(|(k, m)| t.doc.err(&k, m))?;
        TfMatrix::siso(mk(nv, dv, &nk, &dk)?)
    } else {
        let grid = |node: &Node, key: &str| -> Result<Vec<Vec<Vec<f64>>>, CliError> {
            let rows = match node {
                Node::Arr(r) => r,
                other => {
                    return Err(t.doc.err(
                        key,
                        format!(
                            "must be outputs x inputs x coefficients, not {}",
                            other.type_name()
                        ),
                    ));
                }
            };
            rows.iter()
                .enumerate()
                .map(|(i, r)| match r {
                    Node::Arr(cols) => cols
                        .iter()
                        .enumerate()
                        .map(|(j, c)| match c {
                            Node::Arr(_) => vector(c, &format!("{key}[{i}][{j}]"))
                                .map_err(|(k, m)| t.doc.err(&k, m)),
                            other => Err(t.doc.err(
                                &format!("{key}[{i}][{j}]"),
                                format!(
                                    "must be an array of coefficients, not {}",
                                    other.type_name()
                                ),
                            )),
                        })
                        .collect(),
                    other => Err(t.doc.err(
                        &format!("{key}[{i}]"),
                        format!(
                            "must be an array (one entry per input), not {}",
                            other.type_name()
                        ),
                    )),
                })
                .collect()
        };
        let (nk, dk) = (t.key("num"), t.key("den"));
        let ng = grid(num, &nk)?;
        let dg = grid(den, &dk)?;
        if ng.is_empty() {
            return Err(t.doc.err(&nk, "is empty"));
        }
        let m = ng[0].len();
        if dg.len() != ng.len() {
            return Err(t.doc.err(
                &dk,
                format!("has {} rows (outputs), num has {}", dg.len(), ng.len()),
            ));
        }
        let mut rows = Vec::new();
        for i in 0..ng.len() {
            if ng[i].len() != m {
                return Err(t.doc.err(
                    &format!("{nk}[{i}]"),
                    format!("ragged: {} entries, row 0 has {m}", ng[i].len()),
                ));
            }
            if dg[i].len() != m {
                return Err(t.doc.err(
                    &format!("{dk}[{i}]"),
                    format!("has {} entries, num has {m}", dg[i].len()),
                ));
            }
            let mut row = Vec::new();
            for j in 0..m {
                row.push(mk(
                    ng[i][j].clone(),
                    dg[i][j].clone(),
                    &format!("{nk}[{i}][{j}]"),
                    &format!("{dk}[{i}][{j}]"),
                )?);
            }
            rows.push(row);
        }
        TfMatrix::new(rows).map_err(|e| CliError::at(&t.doc.file, &t.prefix, e))?
    };
    for (k, want) in [("input_names", tfm.m()), ("output_names", tfm.p())] {
        if let Some(v) = t.strings(k)?
            && v.len() != want
        {
            return Err(t.err(k, format!("has {} names, the model has {want}", v.len())));
        }
    }
    Ok(tfm)
}

/// The linear model of a physical plant and, with `nonlinear = true`, its nonlinear model.
fn parse_plant(
    t: &Table,
) -> Result<(StateSpace, Option<tiller::plants::Fossen3DofNonlinear>), CliError> {
    let name = t.string("plant")?.unwrap_or_default();
    let nonlinear = t.boolean("nonlinear")?.unwrap_or(false);
    let kinematics = t.boolean("kinematics")?.unwrap_or(false);
    if kinematics && !nonlinear {
        return Err(t.err(
            "kinematics",
            "needs nonlinear = true (the kinematics are integrated with the nonlinear model)",
        ));
    }
    match name {
        "fossen3dof" => {
            let p = t
                .table("params")?
                .ok_or_else(|| t.err("params", "missing: fossen3dof needs [model.params]"))?;
            let keys = [
                "m", "iz", "xg", "x_udot", "y_vdot", "n_rdot", "y_rdot", "n_vdot", "x_u", "y_v",
                "n_r", "y_r", "n_v", "x_uu", "y_vv", "n_rr",
            ];
            p.only(&keys)?;
            let req = |k: &str| p.number(k)?.ok_or_else(|| p.err(k, "missing"));
            let opt = |k: &str| Ok::<f64, CliError>(p.number(k)?.unwrap_or(0.0));
            let f = Fossen3Dof {
                m: req("m")?,
                iz: req("iz")?,
                xg: opt("xg")?,
                x_udot: req("x_udot")?,
                y_vdot: req("y_vdot")?,
                n_rdot: req("n_rdot")?,
                y_rdot: opt("y_rdot")?,
                n_vdot: opt("n_vdot")?,
                x_u: req("x_u")?,
                y_v: req("y_v")?,
                n_r: req("n_r")?,
                y_r: opt("y_r")?,
                n_v: opt("n_v")?,
            };
            if f.m <= 0.0 {
                return Err(p.err("m", format!("the mass must be positive, got {}", f.m)));
            }
            if f.iz <= 0.0 {
                return Err(p.err(
                    "iz",
                    format!("the moment of inertia must be positive, got {}", f.iz),
                ));
            }
            let merr = |e| CliError::at(&t.doc.file, &p.prefix, e);
            let quad = [opt("x_uu")?, opt("y_vv")?, opt("n_rr")?];
            if !nonlinear && let Some(k) = ["x_uu", "y_vv", "n_rr"].into_iter().find(|k| p.has(k)) {
                return Err(p.err(k, "quadratic damping needs nonlinear = true in [model] (the linear model has none)"));
            }
            let nl = if nonlinear {
                Some(
                    f.nonlinear(kinematics)
                        .and_then(|n| n.with_quadratic_damping(quad))
                        .map_err(merr)?,
                )
            } else {
                None
            };
            Ok((f.linear_model().map_err(merr)?, nl))
        }
        "fopdt" => {
            if nonlinear {
                return Err(t.err("nonlinear", "fopdt has no nonlinear model"));
            }
            let p = t
                .table("params")?
                .ok_or_else(|| t.err("params", "missing: fopdt needs [model.params] k, tau, l"))?;
            p.only(&["k", "tau", "l", "delay", "pade_order"])?;
            let req = |k: &str| p.number(k)?.ok_or_else(|| p.err(k, "missing"));
            let f = tiller::plants::Fopdt::new(req("k")?, req("tau")?, req("l")?)
                .map_err(|e| CliError::at(&t.doc.file, &p.prefix, e))?;
            let merr = |e| CliError::at(&t.doc.file, &p.prefix, e);
            match p.string("delay")?.unwrap_or("pade") {
                "pade" => {
                    let order = p.number("pade_order")?.unwrap_or(1.0);
                    if order.fract() != 0.0 || order < 1.0 {
                        return Err(p.err(
                            "pade_order",
                            format!("must be a whole number 1 ... 10, got {order}"),
                        ));
                    }
                    Ok((f.pade(order as usize).map_err(merr)?, None))
                }
                "exact" => {
                    if p.has("pade_order") {
                        return Err(p.err("pade_order", "is for delay = \"pade\""));
                    }
                    // The exact sampled model replaces `discretize` (which must be ZOH).
                    let dt = t.table("discretize")?.ok_or_else(|| {
                        p.err("delay", "\"exact\" samples the delay: give [model] discretize = { ts = .., method = \"zoh\" }")
                    })?;
                    let ts = dt.number("ts")?.ok_or_else(|| dt.err("ts", "missing"))?;
                    if let Some(m) = dt.string("method")?
                        && m != "zoh"
                    {
                        return Err(dt.err(
                            "method",
                            format!("an exact sampled delay is ZOH, got \"{m}\""),
                        ));
                    }
                    Ok((f.sampled(ts).map_err(merr)?, None))
                }
                o => Err(p.err(
                    "delay",
                    format!("unknown delay model \"{o}\" (pade or exact)"),
                )),
            }
        }
        other => Err(t.err(
            "plant",
            format!("unknown plant \"{other}\" (known: {})", PLANTS.join(", ")),
        )),
    }
}

fn parse_noise(t: &Table, model: &Model, g: Option<&Mat<f64>>) -> Result<Option<Noise>, CliError> {
    let Some(nt) = t.table("noise")? else {
        return Ok(None);
    };
    nt.only(&["w_var", "v_var", "w", "v"])?;
    let sys = match model {
        Model::Ss(s) => s,
        Model::Tf(_) => return Err(t.err("noise", "noise variances need a state-space model")),
    };
    let q = g.map_or(sys.n(), |g| g.ncols());
    let cov =
        |full: &str, var: &str, size: usize, what: &str| -> Result<Option<Mat<f64>>, CliError> {
            if nt.has(full) && nt.has(var) {
                return Err(nt.err(
                    full,
                    format!("give either {full} (a covariance) or {var} (variances), not both"),
                ));
            }
            let m = if nt.has(var) {
                let v = nt.vector(var)?.unwrap_or_default();
                if v.len() != size {
                    return Err(nt.err(
                        var,
                        format!("has {} entries, must have {size} ({what})", v.len()),
                    ));
                }
                if let Some(i) = v.iter().position(|&x| x < 0.0) {
                    return Err(t.doc.err(
                        &format!("{}[{i}]", nt.key(var)),
                        format!("a variance must be >= 0, got {}", v[i]),
                    ));
                }
                Some(tiller::linalg::diag(&v))
            } else {
                nt.weight(full, size)?
            };
            if let Some(m) = &m {
                // The same test the simulator applies: symmetric positive semidefinite.
                tiller::sim::check_covariance("the covariance", m).map_err(|e| {
                    CliError::at(
                        &t.doc.file,
                        &nt.key(if nt.has(var) { var } else { full }),
                        e,
                    )
                })?;
            }
            Ok(m)
        };
    let w = cov(
        "w",
        "w_var",
        q,
        "one per column of g, or per state without g",
    )?;
    let v = cov("v", "v_var", sys.p(), "one per output")?;
    Ok(Some(Noise { w, v }))
}
