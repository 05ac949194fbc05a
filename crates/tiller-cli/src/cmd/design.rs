//! `tiller design FILE`: the `[design]` of a file on its `[model]` (after any
//! `discretize`). Kinds: `dlqr`, `lqr`, `kalman`, `lqg`, `dlqt-i`, `lqi`.

use super::Output;
use super::riccati::{poles_text, report_json, report_text};
use crate::error::CliError;
use crate::file::{Doc, ModelSpec, Node, Table, parse_model};
use crate::output as out;
use serde_json::{Map, Value, json};
use std::fmt::Write;
use std::path::Path;
use tiller::design;
use tiller::lti::StateSpace;
use tiller::riccati::{Options, Problem, Report};
use tiller::sim::Feedback;
use tiller::{Mat, c64};

/// Design kinds `kind = ...` accepts.
pub const KINDS: &[&str] = &["dlqr", "lqr", "kalman", "lqg", "dlqt-i", "lqi"];

/// One designed quantity, kept in output order for both the JSON object and the tables.
enum Item {
    Mat(&'static str, &'static str, Mat<f64>),
    Poles(&'static str, &'static str, Vec<c64>),
}

/// A finished design: what it prints, and the controller it runs.
pub struct Designed {
    /// The kind.
    pub kind: &'static str,
    items: Vec<Item>,
    reports: Vec<(&'static str, Report)>,
    /// The tiller-core runtime and what it measures (none for a Kalman filter alone).
    pub runtime: Option<(design::Runtime, Feedback)>,
    /// The model the design is for (after any `discretize`).
    pub model: StateSpace,
    /// The parsed `[model]`.
    pub spec: ModelSpec,
}

impl Designed {
    /// The design as the JSON object `tiller design` prints.
    pub fn json(&self) -> Value {
        let mut o = Map::new();
        o.insert("kind".into(), json!(self.kind));
        for it in &self.items {
            match it {
                Item::Mat(k, _, m) => o.insert((*k).into(), out::mat(m.as_ref())),
                Item::Poles(k, _, p) => o.insert((*k).into(), out::complexes(p)),
            };
        }
        // The first report is the design's own (the regulator's for an LQG).
        if let Some((_, r)) = self.reports.first() {
            o.insert("residual".into(), out::num(r.rel_residual));
            o.insert("method".into(), json!(r.method.name()));
        }
        let reps: Map<String, Value> = self
            .reports
            .iter()
            .map(|(k, r)| ((*k).to_string(), report_json(r)))
            .collect();
        o.insert("reports".into(), Value::Object(reps));
        Value::Object(o)
    }

    /// The design as the tables `tiller design` prints.
    pub fn text(&self, file: &str) -> String {
        let mut t = String::new();
        let _ = writeln!(t, "{file}: {} design", self.kind);
        for (k, r) in &self.reports {
            let _ = write!(t, "{k}: ");
            report_text(&mut t, r);
        }
        for it in &self.items {
            match it {
                Item::Mat(_, title, m) => t.push_str(&out::section(title, m.as_ref())),
                Item::Poles(_, title, p) => {
                    let _ = writeln!(t, "{title}: {}", poles_text(p));
                }
            }
        }
        t
    }
}

/// Runs the command.
pub fn run(path: &Path) -> Result<Output, CliError> {
    let doc = Doc::load(path)?;
    let d = design_doc(&doc)?;
    Ok(Output {
        json: d.json(),
        text: d.text(&doc.file),
    })
}

/// Parses `[model]` and `[design]` and runs the design.
pub fn design_doc(doc: &Doc) -> Result<Designed, CliError> {
    let spec = parse_model(doc)?;
    let dt = doc
        .table("design")?
        .ok_or_else(|| doc.err("design", "missing: the file needs a [design] table"))?;
    let t = Table::new(doc, "design", dt);
    let kind = t
        .string("kind")?
        .ok_or_else(|| t.err("kind", format!("missing (one of: {})", KINDS.join(", "))))?;
    let sys = spec
        .model
        .to_ss()
        .map_err(|e| CliError::at(&doc.file, "model", e))?;
    let rerr = |e| CliError::at(&doc.file, "design", e);
    let discrete = sys.domain().is_discrete();
    let (n, m, p) = (sys.n(), sys.m(), sys.p());
    let need = |k: &str, size: usize| -> Result<Mat<f64>, CliError> {
        t.weight(k, size)?.ok_or_else(|| {
            t.err(
                k,
                format!("missing: a {size}x{size} weight (or its diagonal)"),
            )
        })
    };
    let domain_check = |want_discrete: bool, other: &str| -> Result<(), CliError> {
        if want_discrete != discrete {
            let (is, hint) = if discrete {
                (
                    "discrete",
                    format!("use kind = \"{other}\" for a discrete model"),
                )
            } else {
                (
                    "continuous",
                    format!(
                        "use kind = \"{other}\", or add discretize = {{ ts = .., method = \"zoh\" }} to [model]"
                    ),
                )
            };
            return Err(t.err(
                "kind",
                format!("\"{kind}\" does not apply to a {is} model: {hint}"),
            ));
        }
        Ok(())
    };
    match kind {
        "dlqr" | "lqr" => {
            t.only(&["kind", "q", "r", "s"])?;
            if kind == "dlqr" {
                domain_check(true, "lqr")?;
            } else {
                domain_check(false, "dlqr")?;
            }
            let q = need("q", n)?;
            let r = need("r", m)?;
            let mut prob = Problem::new(sys.a(), sys.b(), q.as_ref(), r.as_ref());
            if let Some(s) = t.matrix("s")? {
                if s.nrows() != n || s.ncols() != m {
                    return Err(t.err(
                        "s",
                        format!(
                            "must be {n}x{m} (states x inputs), got {}x{}",
                            s.nrows(),
                            s.ncols()
                        ),
                    ));
                }
                prob = prob.with_s(s.as_ref());
            }
            let o = Options::default();
            let lq = if discrete {
                design::dlqr_with(&prob, &o)
            } else {
                design::lqr_with(&prob, &o)
            }
            .map_err(rerr)?;
            let rt = lq.runtime();
            Ok(Designed {
                kind: if discrete { "dlqr" } else { "lqr" },
                items: vec![
                    Item::Mat("k", "K (u = -K x)", lq.k),
                    Item::Mat("p", "P (Riccati solution)", lq.p),
                    Item::Poles("poles", "closed-loop poles eig(A - BK)", lq.poles),
                ],
                reports: vec![("riccati", lq.report)],
                runtime: Some((rt.into(), Feedback::State)),
                model: sys,
                spec,
            })
        }
        "kalman" => {
            t.only(&["kind", "qn", "rn"])?;
            let g = spec.g.clone().unwrap_or_else(|| Mat::identity(n, n));
            let nw = g.ncols();
            let (qn, rn) = noise_weights(&t, &spec, nw, p)?;
            let k = if discrete {
                design::dlqe(sys.a(), g.as_ref(), sys.c(), qn.as_ref(), rn.as_ref())
            } else {
                design::lqe(sys.a(), g.as_ref(), sys.c(), qn.as_ref(), rn.as_ref())
            }
            .map_err(rerr)?;
            Ok(Designed {
                kind: "kalman",
                items: vec![
                    Item::Mat(
                        "l",
                        "L (predictor gain: xhat(k+1|k) = A xhat + B u + L (y - C xhat))",
                        k.l,
                    ),
                    Item::Mat(
                        "m",
                        "M (filter gain: xhat(k|k) = xhat(k|k-1) + M (y - C xhat(k|k-1)))",
                        k.m,
                    ),
                    Item::Mat(
                        "s",
                        "S (a-priori error covariance, the Riccati solution)",
                        k.p,
                    ),
                    Item::Mat("z", "Z (a-posteriori error covariance)", k.z),
                    Item::Poles("poles", "estimator poles eig(A - LC)", k.poles),
                ],
                reports: vec![("riccati", k.report)],
                runtime: None,
                model: sys,
                spec,
            })
        }
        "lqg" => {
            t.only(&[
                "kind",
                "precompensate",
                "augment",
                "q_lq",
                "r_lq",
                "q_kf",
                "r_kf",
            ])?;
            domain_check(true, "lqr")?;
            for (k, want) in [("precompensate", "dcgain"), ("augment", "velocity")] {
                if let Some(v) = t.string(k)?
                    && v != want
                {
                    return Err(t.err(k, format!("only \"{want}\" is supported, not \"{v}\"")));
                }
            }
            let na = n + p;
            let q_lq = need("q_lq", na)?;
            let r_lq = need("r_lq", m)?;
            let q_kf = match t.get("q_kf") {
                None => None,
                Some(Node::Str(s)) if s.replace(' ', "") == "ca'ca" => None,
                Some(Node::Str(s)) => {
                    return Err(t.err(
                        "q_kf",
                        format!("unknown value \"{s}\" (a matrix, a diagonal or \"ca'ca\")"),
                    ));
                }
                Some(_) => Some(need("q_kf", na)?),
            };
            let r_kf = need("r_kf", p)?;
            let d = design::lqg_velocity(
                &sys,
                q_lq.as_ref(),
                r_lq.as_ref(),
                q_kf.as_ref().map(|q| q.as_ref()),
                r_kf.as_ref(),
            )
            .map_err(rerr)?;
            let rt = d.runtime();
            let kal = d.kalman;
            Ok(Designed {
                kind: "lqg",
                items: vec![
                    Item::Mat("ks", "Ks (DC gain)", d.ks),
                    Item::Mat("pc", "Pc = Ks^-1 (precompensator)", d.pc),
                    Item::Mat("aa", "Aa (velocity-form model, xa = [y; dx])", d.aa),
                    Item::Mat("ba", "Ba", d.ba),
                    Item::Mat("ca", "Ca", d.ca),
                    Item::Mat("k", "K (regulator, du = -K xa)", d.k),
                    Item::Mat("ky", "Ky (first p columns of K)", d.ky),
                    Item::Mat("p", "P (regulator Riccati solution)", d.p),
                    Item::Mat("l", "L (Kalman predictor gain)", kal.l),
                    Item::Mat("m", "M (Kalman filter gain)", kal.m),
                    Item::Poles("poles", "regulator poles eig(Aa - Ba K)", d.poles_regulator),
                    Item::Poles(
                        "poles_estimator",
                        "estimator poles eig(Aa - L Ca)",
                        d.poles_estimator,
                    ),
                ],
                reports: vec![("regulator", d.report), ("estimator", kal.report)],
                runtime: Some((rt.into(), Feedback::Output)),
                model: sys,
                spec,
            })
        }
        "dlqt-i" => {
            t.only(&["kind", "q", "r"])?;
            domain_check(true, "lqi")?;
            let q = need("q", p)?;
            let r = need("r", m)?;
            let d = design::dlqt_i(&sys, q.as_ref(), r.as_ref()).map_err(rerr)?;
            let rt = d.runtime();
            Ok(Designed {
                kind: "dlqt-i",
                items: vec![
                    Item::Mat("a_aug", "A~ = [[A, 0], [C, I]]", d.a_aug),
                    Item::Mat("b_aug", "B~ = [B; 0]", d.b_aug),
                    Item::Mat("c_aug", "C~ = [C I]", d.c_aug),
                    Item::Mat("q_aug", "Q~ = C~' Q C~", d.q_aug),
                    Item::Mat("p", "P~ (Riccati solution)", d.p),
                    Item::Mat(
                        "k",
                        "K = [K1 K2] (negative convention, du = K [dx; y(k-1) - r])",
                        d.k,
                    ),
                    Item::Mat("k1", "K1", d.k1),
                    Item::Mat("k2", "K2", d.k2),
                    Item::Poles("poles", "closed-loop poles eig(A~ + B~K)", d.poles),
                ],
                reports: vec![("riccati", d.report)],
                runtime: Some((rt.into(), Feedback::State)),
                model: sys,
                spec,
            })
        }
        "lqi" => {
            t.only(&["kind", "q", "r"])?;
            let q = need("q", n + p)?;
            let r = need("r", m)?;
            let d = design::lqi(&sys, q.as_ref(), r.as_ref()).map_err(rerr)?;
            // A continuous LQI runs in the simulator only at a sample time; discrete runs.
            let rt = d.runtime(None).ok().map(|rt| (rt.into(), Feedback::State));
            Ok(Designed {
                kind: "lqi",
                items: vec![
                    Item::Mat(
                        "k",
                        "K = [Kx Ki] (u = -K [x; xi], xi the integral of r - y)",
                        d.k,
                    ),
                    Item::Mat("p", "P (Riccati solution of the augmented problem)", d.p),
                    Item::Poles("poles", "closed-loop poles of the augmented loop", d.poles),
                ],
                reports: vec![("riccati", d.report)],
                runtime: rt,
                model: sys,
                spec,
            })
        }
        other => Err(t.err(
            "kind",
            format!(
                "unknown design kind \"{other}\" (expected one of: {})",
                KINDS.join(", ")
            ),
        )),
    }
}

/// Kalman noise weights: `qn`/`rn` in `[design]`, else the `[model.noise]` variances.
fn noise_weights(
    t: &Table,
    spec: &ModelSpec,
    nw: usize,
    p: usize,
) -> Result<(Mat<f64>, Mat<f64>), CliError> {
    let qn = match t.weight("qn", nw)? {
        Some(q) => q,
        None => match &spec.noise {
            Some(crate::file::Noise { w: Some(w), .. }) if w.nrows() == nw => w.clone(),
            _ => return Err(t.err(
                "qn",
                format!(
                    "missing: the process-noise covariance ({nw}x{nw}, or [model.noise] w or w_var)"
                ),
            )),
        },
    };
    let rn = match t.weight("rn", p)? {
        Some(r) => r,
        None => match &spec.noise {
            Some(crate::file::Noise { v: Some(v), .. }) if v.nrows() == p => v.clone(),
            _ => {
                return Err(t.err(
                    "rn",
                    format!(
                    "missing: the measurement-noise covariance ({p}x{p}, or [model.noise] v or v_var)"
                ),
                ))
            }
        },
    };
    Ok((qn, rn))
}
