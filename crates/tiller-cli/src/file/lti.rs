//! State-space and transfer-function models of `[model]` (`a`, `b`, `c`, `d`, names;
//! `num`, `den`), with the domain and sample time.

use super::doc::vector;
use super::model::Model;
use super::{Node, Table};
use crate::error::CliError;
use tiller::Mat;
use tiller::lti::{Domain, StateSpace, Tf, TfMatrix};

pub(super) fn parse_domain(t: &Table) -> Result<Domain, CliError> {
    let ts = t.sample_time("ts")?;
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
            Some(x) => Ok(Domain::Discrete(x)),
        },
        Some(other) => Err(t.err(
            "domain",
            format!("must be \"continuous\" or \"discrete\", not \"{other}\""),
        )),
        // Like MATLAB's ss(A, B, C, D[, Ts]): a sample time makes the model discrete.
        None => match ts {
            None => Ok(Domain::Continuous),
            Some(x) => Ok(Domain::Discrete(x)),
        },
    }
}

pub(super) fn shape_err(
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

pub(super) fn parse_ss(t: &Table) -> Result<(Model, Option<Mat<f64>>), CliError> {
    let domain = parse_domain(t)?;
    let a = t.matrix("a")?.ok_or_else(|| t.err("a", "missing"))?;
    // `[]` and `[[]]` alike: no states. A static gain is a transfer function.
    if a.nrows() == 0 || a.ncols() == 0 {
        return Err(t.err(
            "a",
            "is empty: a state-space model needs at least one state (a static gain k is num = [k], den = [1])",
        ));
    }
    let n = a.nrows();
    super::limits::check_order(t, "a", n)?;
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
    if m == 0 {
        return Err(t.err("b", "has no columns: the model needs at least one input"));
    }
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
    if p == 0 {
        return Err(t.err("c", "has no rows: the model needs at least one output"));
    }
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

pub(super) fn names(t: &Table, sys: StateSpace) -> Result<StateSpace, CliError> {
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
pub(super) fn parse_tf(t: &Table) -> Result<TfMatrix, CliError> {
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
    // The realisation has up to the sum of the denominators' degrees as states.
    let order: usize = tfm
        .dens()
        .iter()
        .flatten()
        .map(|d| d.len().saturating_sub(1))
        .sum();
    super::limits::check_order(t, "den", order)?;
    for (k, want) in [("input_names", tfm.m()), ("output_names", tfm.p())] {
        if let Some(v) = t.strings(k)?
            && v.len() != want
        {
            return Err(t.err(k, format!("has {} names, the model has {want}", v.len())));
        }
    }
    Ok(tfm)
}
