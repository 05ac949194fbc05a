//! The document reader: a TOML or JSON file as a [`Node`] tree, and [`Table`], which reads
//! values out of one table naming the file, the dotted key and the row/column in every
//! error, and refuses keys it was not asked about.

use crate::error::CliError;
use std::collections::BTreeMap;
use std::path::Path;
use tiller::Mat;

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

/// JSON is read straight into nodes so that a key given twice in one object is an error,
/// as it is in TOML (serde_json's own maps keep the last silently).
impl<'de> serde::Deserialize<'de> for Node {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Node, D::Error> {
        d.deserialize_any(NodeVisitor)
    }
}

struct NodeVisitor;

impl<'de> serde::de::Visitor<'de> for NodeVisitor {
    type Value = Node;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_unit<E>(self) -> Result<Node, E> {
        Ok(Node::Null)
    }
    fn visit_bool<E>(self, b: bool) -> Result<Node, E> {
        Ok(Node::Bool(b))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Node, E> {
        Ok(Node::Num(v as f64))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Node, E> {
        Ok(Node::Num(v as f64))
    }
    fn visit_f64<E>(self, v: f64) -> Result<Node, E> {
        Ok(Node::Num(v))
    }
    fn visit_str<E>(self, s: &str) -> Result<Node, E> {
        Ok(Node::Str(s.to_string()))
    }
    fn visit_string<E>(self, s: String) -> Result<Node, E> {
        Ok(Node::Str(s))
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Node, A::Error> {
        let mut out = Vec::new();
        while let Some(v) = seq.next_element::<Node>()? {
            out.push(v);
        }
        Ok(Node::Arr(out))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Node, A::Error> {
        let mut out = BTreeMap::new();
        while let Some(k) = map.next_key::<String>()? {
            if out.contains_key(&k) {
                return Err(serde::de::Error::custom(format!(
                    "the key \"{k}\" is given twice in one object"
                )));
            }
            let v = map.next_value::<Node>()?;
            out.insert(k, v);
        }
        Ok(Node::Table(out))
    }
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
        let text = read_text(path, super::limits::MAX_FILE_BYTES)?;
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
            serde_json::from_str::<Node>(text)
                .map_err(|e| CliError::input(file, "", format!("invalid JSON: {e}")))?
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
    pub(super) doc: &'a Doc,
    pub(super) prefix: String,
    pub(super) t: &'a BTreeMap<String, Node>,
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

    /// A sample time in seconds: positive and not subnormal ([`tiller::lti::valid_ts`]).
    pub fn sample_time(&self, k: &str) -> Result<Option<f64>, CliError> {
        match self.number(k)? {
            Some(x) if !tiller::lti::valid_ts(x) => Err(self.err(k, ts_message(x))),
            v => Ok(v),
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

/// Why `x` is not a sample time.
pub fn ts_message(x: f64) -> String {
    if x > 0.0 && x.is_finite() {
        format!(
            "must be a positive sample time, got {x:e}, a subnormal number (its precision is lost and 1/Ts overflows)"
        )
    } else {
        format!("must be positive, got {}", tiller::lti::Short(x))
    }
}

pub(super) fn number(n: &Node) -> Result<f64, String> {
    match n {
        Node::Num(x) if x.is_finite() => Ok(*x),
        Node::Num(x) => Err(format!("not a finite number ({x})")),
        other => Err(format!("must be a number, not {}", other.type_name())),
    }
}

pub(super) type KeyedErr = (String, String);

pub(super) fn vector(n: &Node, key: &str) -> Result<Vec<f64>, KeyedErr> {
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

pub(super) fn matrix(n: &Node, key: &str) -> Result<Mat<f64>, KeyedErr> {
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

/// The UTF-8 text of `path`, at most `cap` bytes: errors name the file (unreadable,
/// larger than the cap, not UTF-8). Reads at most one byte past the cap, so a device
/// such as /dev/zero, which never ends, is refused too.
pub fn read_text(path: &Path, cap: u64) -> Result<String, CliError> {
    let bytes = read_bytes(path, cap)?;
    String::from_utf8(bytes).map_err(|e| {
        CliError::input(
            &path.display().to_string(),
            "",
            format!("is not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        )
    })
}

/// The bytes of `path`, at most `cap` (errors as [`read_text`]'s). A large regular file
/// is read as two halves on two threads: copying a 20 MB log out of the page cache costs
/// as much as parsing it.
pub fn read_bytes(path: &Path, cap: u64) -> Result<Vec<u8>, CliError> {
    use std::io::Read as _;
    let file = path.display().to_string();
    let fail = |e: std::io::Error| CliError::input(&file, "", format!("cannot read: {e}"));
    let f = std::fs::File::open(path).map_err(fail)?;
    let meta = f.metadata().map_err(fail)?;
    let too_big = || {
        CliError::input(
            &file,
            "",
            format!("is larger than the {} MB an input file may hold", cap >> 20),
        )
    };
    if meta.is_file() && meta.len() > cap {
        return Err(too_big());
    }
    #[cfg(unix)]
    if meta.is_file() && meta.len() >= 8 << 20 {
        return read_halves(&f, meta.len()).map_err(fail);
    }
    let mut bytes = Vec::new();
    // Sized from the file's length, so a large file is read without regrowing.
    let len = meta.len().min(cap + 1);
    bytes.reserve_exact(usize::try_from(len).unwrap_or(0).saturating_add(1));
    f.take(cap + 1).read_to_end(&mut bytes).map_err(fail)?;
    if bytes.len() as u64 > cap {
        return Err(too_big());
    }
    Ok(bytes)
}

/// A regular file of `len` bytes read as two halves in parallel; a file that changed
/// length while being read is an error, not a torn read.
#[cfg(unix)]
fn read_halves(f: &std::fs::File, len: u64) -> std::io::Result<Vec<u8>> {
    use std::os::unix::fs::FileExt as _;
    let n = usize::try_from(len).map_err(std::io::Error::other)?;
    let mut bytes = vec![0u8; n];
    let (a, b) = bytes.split_at_mut(n / 2);
    let off = a.len() as u64;
    let (ra, rb) = std::thread::scope(|s| {
        let h = s.spawn(|| f.read_exact_at(b, off));
        (f.read_exact_at(a, 0), h.join())
    });
    ra?;
    rb.map_err(|_| std::io::Error::other("a reader thread failed"))??;
    if f.metadata()?.len() != len {
        return Err(std::io::Error::other("the file changed while it was read"));
    }
    Ok(bytes)
}
