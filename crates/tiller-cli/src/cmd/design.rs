//! `tiller design FILE`: the `[design]` of a file on its `[model]` (after any
//! `discretize`). Kinds: `dlqr`, `lqr`, `kalman`, `lqg`, `dlqt-i`, `lqi`. Parse
//! ([`crate::file::design`]) → one library design per kind → the report ([`Designed`]).

use super::Output;
use super::riccati::{poles_text, report_json, report_text};
use crate::error::CliError;
use crate::file::design::{DesignSpec, parse_design};
use crate::file::{Doc, ModelSpec, parse_model};
use crate::output as out;
use serde_json::{Map, Value, json};
use std::fmt::Write;
use std::path::Path;
use tiller::design;
use tiller::lti::StateSpace;
use tiller::riccati::{Options, Problem, Report};
use tiller::sim::Feedback;
use tiller::{Mat, c64};

pub use crate::file::design::KINDS;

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
    /// The control law as a model (inputs [measurement; reference], output u) and
    /// whether it measures the state; none for a Kalman filter alone.
    pub controller: Option<(StateSpace, bool)>,
    /// The same runtime in f32, as a single-precision device runs it (`--type f32`).
    pub runtime32: Option<design::Runtime<f32>>,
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
    // A PID [design] is a tuning: the same report as `tiller tune FILE`.
    if is_pid(&doc)? {
        return super::tune::run_tune(path, None, crate::file::pid::Overrides::default());
    }
    let d = design_doc(&doc)?;
    Ok(Output {
        json: d.json(),
        text: d.text(&doc.file),
    })
}

/// Whether the file's `[design]` has `kind = "pid"`.
pub fn is_pid(doc: &Doc) -> Result<bool, CliError> {
    Ok(match doc.table("design")? {
        Some(dt) => crate::file::Table::new(doc, "design", dt).string("kind")? == Some("pid"),
        None => false,
    })
}

/// Parses `[model]` and `[design]` and runs the design.
pub fn design_doc(doc: &Doc) -> Result<Designed, CliError> {
    let spec = parse_model(doc)?;
    let sys = spec
        .model
        .to_ss()
        .map_err(|e| CliError::at(&doc.file, "model", e))?;
    if is_pid(doc)? {
        return pid_design(doc, spec, sys);
    }
    let (kind, design) = parse_design(doc, &spec, &sys)?;
    let rerr = |e| CliError::at(&doc.file, "design", e);
    let (items, reports, runtime, controller, runtime32) = match design {
        DesignSpec::Lq { q, r, s } => lq(&sys, q, r, s).map_err(rerr)?,
        DesignSpec::Kalman { g, qn, rn } => kalman(&sys, g, qn, rn).map_err(rerr)?,
        DesignSpec::Lqg {
            q_lq,
            r_lq,
            q_kf,
            r_kf,
        } => lqg(&sys, q_lq, r_lq, q_kf, r_kf).map_err(rerr)?,
        DesignSpec::Dlqti { q, r } => dlqt_i(&sys, q, r).map_err(rerr)?,
        DesignSpec::Lqi { q, r } => lqi(&sys, q, r).map_err(rerr)?,
    };
    Ok(Designed {
        kind,
        items,
        reports,
        runtime,
        model: sys,
        spec,
        controller,
        runtime32,
    })
}

/// A PID file as one deployable controller (`simulate`, `device`, `hil`, `export`): the
/// incremental PID (eq. 2.47) of its tuning at the q's sample time — for a rule tuning
/// the PID row (the PI row for rules without one), for the damping tuning its PI — on the
/// `[model]` sampled at that time (ZOH when it is continuous). The other tunings search or
/// optimise (`tiller tune` reports them); they are refused here with the reason.
fn pid_design(doc: &Doc, spec: ModelSpec, sys: StateSpace) -> Result<Designed, CliError> {
    use crate::file::pid::{Method, Overrides, parse_pid};
    let pid = parse_pid(doc, None, sys.ts(), Overrides::default())?;
    let lib = |key: &str, e: tiller::DesignError| CliError::at(&doc.file, key, e);
    let fopdt = || match pid.fopdt {
        Some(f) => Ok(f),
        None => design::fopdt_from_model(&sys, tiller::ident::StepFit::Tangent)
            .map_err(|e| lib("model", e)),
    };
    let (gains, row) = match &pid.method {
        Method::Rule(rule) => {
            let t = design::tune_fopdt(*rule, &fopdt()?).map_err(|e| lib("design.fopdt", e))?;
            match (t.pid, t.pi) {
                (Some(g), _) => (g, "pid"),
                (None, Some(g)) => (g, "pi"),
                (None, None) => {
                    return Err(doc.err(
                        "design.tuning",
                        format!("the {} rule gives no PI or PID controller", pid.name),
                    ));
                }
            }
        }
        Method::Damping { overshoot, ti } => {
            let f = fopdt()?;
            let d =
                design::damping_pi(f.k, f.tau, *overshoot, *ti).map_err(|e| lib("design", e))?;
            (d.pi, "pi")
        }
        _ => {
            return Err(doc.err(
                "design.tuning",
                format!(
                    "a \"{}\" tuning searches for its controller (`tiller tune`); the PID a device runs comes from a rule tuning or the damping PI",
                    pid.name
                ),
            ));
        }
    };
    let ts = pid.ts.ok_or_else(|| {
        doc.err(
            "design.ts",
            "missing: the PID runs at a sample time (a discrete [model], or [design] ts)",
        )
    })?;
    let sys = match sys.ts() {
        Some(_) => sys,
        None => tiller::discretize::c2d(&sys, ts, tiller::discretize::Method::Zoh)
            .map_err(|e| CliError::at(&doc.file, "model", e))?,
    };
    let q = gains.q(ts).map_err(|e| lib("design.ts", e))?;
    let rt = gains
        .incremental_in::<f64>(ts)
        .map_err(|e| lib("design.ts", e))?;
    let rt32 = gains
        .incremental_in::<f32>(ts)
        .map_err(|e| lib("design.ts", e))?;
    let g = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let items = vec![
        Item::Mat(
            "gains",
            if row == "pid" {
                "Kc, Ti (s), Td (s) of the rule's PID"
            } else {
                "Kc, Ti (s), Td (s) of the PI (no Td: NaN)"
            },
            tiller::linalg::from_rows(&[vec![gains.kc, g(gains.ti), g(gains.td)]])
                .expect("one row"),
        ),
        Item::Mat(
            "q",
            "q0, q1, q2 (u(k) = u(k-1) + q0 e(k) + q1 e(k-1) + q2 e(k-2))",
            tiller::linalg::from_rows(&[q.to_vec()]).expect("one row"),
        ),
    ];
    Ok(Designed {
        kind: "pid",
        items,
        reports: vec![],
        runtime: Some((rt.into(), Feedback::Output)),
        model: sys,
        spec,
        controller: None,
        runtime32: Some(rt32.into()),
    })
}

/// What a design gives the report: its quantities, its solver reports, its runtime.
type Parts = (
    Vec<Item>,
    Vec<(&'static str, Report)>,
    Option<(design::Runtime, Feedback)>,
    Option<(StateSpace, bool)>,
    Option<design::Runtime<f32>>,
);

/// DLQR or LQR (the model's domain decides), with the cross weight S when given.
fn lq(
    sys: &StateSpace,
    q: Mat<f64>,
    r: Mat<f64>,
    s: Option<Mat<f64>>,
) -> Result<Parts, tiller::DesignError> {
    let mut prob = Problem::new(sys.a(), sys.b(), q.as_ref(), r.as_ref());
    if let Some(s) = &s {
        prob = prob.with_s(s.as_ref());
    }
    let o = Options::default();
    let lq = match sys.domain().is_discrete() {
        true => design::dlqr_with(&prob, &o),
        false => design::lqr_with(&prob, &o),
    }?;
    let rt = lq.runtime();
    let rt32 = lq.runtime_in::<f32>();
    let ctl = lq.controller(sys.domain())?;
    let items = vec![
        Item::Mat("k", "K (u = -K x)", lq.k),
        Item::Mat("p", "P (Riccati solution)", lq.p),
        Item::Poles("poles", "closed-loop poles eig(A - BK)", lq.poles),
    ];
    Ok((
        items,
        vec![("riccati", lq.report)],
        Some((rt.into(), Feedback::State)),
        Some((ctl, true)),
        Some(rt32.into()),
    ))
}

/// The Kalman filter (DLQE or LQE) of the model's noise.
fn kalman(
    sys: &StateSpace,
    g: Mat<f64>,
    qn: Mat<f64>,
    rn: Mat<f64>,
) -> Result<Parts, tiller::DesignError> {
    let k = match sys.domain().is_discrete() {
        true => design::dlqe(sys.a(), g.as_ref(), sys.c(), qn.as_ref(), rn.as_ref()),
        false => design::lqe(sys.a(), g.as_ref(), sys.c(), qn.as_ref(), rn.as_ref()),
    }?;
    let items = vec![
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
    ];
    Ok((items, vec![("riccati", k.report)], None, None, None))
}

/// The LQG in velocity form with DC-gain precompensation.
fn lqg(
    sys: &StateSpace,
    q_lq: Mat<f64>,
    r_lq: Mat<f64>,
    q_kf: Option<Mat<f64>>,
    r_kf: Mat<f64>,
) -> Result<Parts, tiller::DesignError> {
    let q_kf = q_kf.as_ref().map(|q| q.as_ref());
    let d = design::lqg_velocity(sys, q_lq.as_ref(), r_lq.as_ref(), q_kf, r_kf.as_ref())?;
    let rt = d.runtime();
    let rt32 = d.runtime_in::<f32>();
    let ctl = d.controller()?;
    let kal = d.kalman;
    let items = vec![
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
    ];
    let reports = vec![("regulator", d.report), ("estimator", kal.report)];
    Ok((
        items,
        reports,
        Some((rt.into(), Feedback::Output)),
        Some((ctl, false)),
        Some(rt32.into()),
    ))
}

/// DLQT-I: LQ tracking with integral action.
fn dlqt_i(sys: &StateSpace, q: Mat<f64>, r: Mat<f64>) -> Result<Parts, tiller::DesignError> {
    let d = design::dlqt_i(sys, q.as_ref(), r.as_ref())?;
    let rt = d.runtime();
    let rt32 = d.runtime_in::<f32>();
    let ctl = d.controller()?;
    let items = vec![
        Item::Mat("a_aug", "A~ = [[A, 0], [C, I]]", d.a_aug),
        Item::Mat("b_aug", "B~ = [B; 0]", d.b_aug),
        Item::Mat("c_aug", "C~ = [C I]", d.c_aug),
        Item::Mat("q_aug", "Q~ = C~' Q C~", d.q_aug),
        Item::Mat("p", "P~ (Riccati solution)", d.p),
        Item::Mat(
            "k",
            "K = [K1 K2] (du = -K [dx; y(k-1) - r]; the thesis prints -K)",
            d.k,
        ),
        Item::Mat("k1", "K1", d.k1),
        Item::Mat("k2", "K2", d.k2),
        Item::Poles("poles", "closed-loop poles eig(A~ - B~K)", d.poles),
    ];
    Ok((
        items,
        vec![("riccati", d.report)],
        Some((rt.into(), Feedback::State)),
        Some((ctl, true)),
        Some(rt32.into()),
    ))
}

/// LQI (MATLAB's `lqi`).
fn lqi(sys: &StateSpace, q: Mat<f64>, r: Mat<f64>) -> Result<Parts, tiller::DesignError> {
    let d = design::lqi(sys, q.as_ref(), r.as_ref())?;
    // A continuous LQI runs in the simulator only at a sample time; discrete runs.
    let rt = d.runtime(None).ok().map(|rt| (rt.into(), Feedback::State));
    let rt32 = d.runtime_in::<f32>(None).ok().map(Into::into);
    let ctl = d.controller()?;
    let items = vec![
        Item::Mat(
            "k",
            "K = [Kx Ki] (u = -K [x; xi], xi the integral of r - y)",
            d.k,
        ),
        Item::Mat("p", "P (Riccati solution of the augmented problem)", d.p),
        Item::Poles("poles", "closed-loop poles of the augmented loop", d.poles),
    ];
    Ok((
        items,
        vec![("riccati", d.report)],
        rt,
        Some((ctl, true)),
        rt32,
    ))
}
