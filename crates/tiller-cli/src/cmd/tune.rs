//! `tiller tune FILE [--method M]`: a PID tuning of a `kind = "pid"` file. Parse
//! ([`crate::file::pid`]) → the rule table or the grid search of `tiller::design` → each
//! controller's discrete q's and closed-loop step metrics → the report.

use super::Output;
use crate::error::CliError;
use crate::file::Doc;
use crate::file::pid::{GridAxes, Search};
use crate::file::pid::{Method, parse_pid};
use crate::output as out;
use serde_json::{Value, json};
use std::fmt::Write;
use std::path::Path;
use tiller::design::{
    GridPoint, GridResult, LoopMetrics, LoopPlant, PidGains, PidPoint, RobustOptions, Structure,
    damping_pi, fopdt_from_model, grid_k_a, grid_pid, loopshape, model_step_metrics, optimize_pid,
    pid_step_metrics, robust_pid, tune_fopdt,
};
use tiller::ident::StepFit;

/// The plant of loop shaping and robust tuning: the FOPDT with its exact delay when the
/// file gives one, else the [model].
fn the_plant(
    doc: &Doc,
    fopdt: Option<tiller::plants::Fopdt>,
    model: Option<Result<tiller::lti::StateSpace, tiller::ModelError>>,
) -> Result<tiller::lti::StateSpace, CliError> {
    match (fopdt, model) {
        (Some(f), _) => fopdt_plant(&f).map_err(|e| CliError::at(&doc.file, "design.fopdt", e)),
        (None, Some(m)) => m.map_err(|e| CliError::at(&doc.file, "model", e)),
        (None, None) => Err(doc.err(
            "design.fopdt",
            "missing: this tuning needs a plant, the [model] or fopdt = { k, t, l }",
        )),
    }
}

/// K e^(−Ls)/(T s + 1) as a model with its exact input delay.
fn fopdt_plant(f: &tiller::plants::Fopdt) -> Result<tiller::lti::StateSpace, tiller::ModelError> {
    use tiller::lti::{Domain, Tf, tf2ss};
    tf2ss(&Tf::new(&[f.k], &[f.tau, 1.0], Domain::Continuous)?)?.with_delays(Some(vec![f.l]), None)
}

/// `tiller tune FILE [--method M]`.
pub fn run_tune(
    path: &Path,
    method: Option<&str>,
    over: crate::file::pid::Overrides,
) -> Result<Output, CliError> {
    let doc = Doc::load(path)?;
    // The q's default to the model's sample time when it is discrete; the rules
    // themselves read only [design] fopdt; loop shaping reads the [model] without one.
    let model = match crate::file::parse_model(&doc) {
        Ok(spec) => Some(spec.model.to_ss()),
        Err(_) if doc.table("model")?.is_none() => None,
        Err(e) => return Err(e),
    };
    let model_ts = model
        .as_ref()
        .and_then(|m| m.as_ref().ok())
        .and_then(|s| s.ts());
    let spec = parse_pid(&doc, method, model_ts, over)?;
    let lib = |key: &str, e: tiller::DesignError| CliError::at(&doc.file, key, e);
    let mut json = json!({
        "method": spec.name,
        "fopdt": spec.fopdt.map_or(Value::Null, |f| json!({"k": f.k, "t": f.tau, "l": f.l})),
        "ts": spec.ts.map_or(Value::Null, out::num),
        "evaluation": {"pade_order": spec.eval.pade_order, "delay": if spec.eval.exact_delay { "exact" } else { "pade" }, "ts": spec.eval.ts, "t_final": spec.eval.t_final},
    });
    let mut text = match spec.fopdt {
        Some(f) => format!(
            "{}: FOPDT K = {}, T = {} s, L = {} s (L/T = {})\n",
            spec.name,
            out::fmt_num(f.k),
            out::fmt_num(f.tau),
            out::fmt_num(f.l),
            out::fmt_num(f.l / f.tau)
        ),
        None => format!("{}: the [model] of {}\n", spec.name, doc.file),
    };
    // The FOPDT the rules read: [design] fopdt, else fitted to the [model]'s step response
    // (the tangent at its inflection point, the bench thesis's Figure 10).
    let fitted = match (&spec.fopdt, &model) {
        // Loop shaping and the grid search use the [model] itself; the optimiser fits it
        // only for its Ziegler-Nichols start.
        (None, Some(m))
            if !matches!(spec.method, Method::LoopShape(_) | Method::Grid(_))
                && !matches!(&spec.method, Method::Optimize(o) if o.axes.is_some()) =>
        {
            let m = m
                .as_ref()
                .map_err(|e| CliError::at(&doc.file, "model", e.clone()))?;
            let f = fopdt_from_model(m, StepFit::Tangent).map_err(|e| lib("model", e))?;
            json["fopdt"] = json!({"k": f.k, "t": f.tau, "l": f.l});
            json["fopdt_from"] = json!("model");
            text = format!(
                "{}: FOPDT K = {}, T = {} s, L = {} s (L/T = {}), fitted to the [model]'s step (tangent)\n",
                spec.name,
                out::fmt_num(f.k),
                out::fmt_num(f.tau),
                out::fmt_num(f.l),
                out::fmt_num(f.l / f.tau)
            );
            Some(f)
        }
        _ => {
            if spec.fopdt.is_some() {
                json["fopdt_from"] = json!("design");
            }
            spec.fopdt
        }
    };
    let fopdt =
        || fitted.ok_or_else(|| doc.err("design.fopdt", "missing: the plant's { k, t, l }"));
    let warnings = match &spec.method {
        Method::Rule(rule) => {
            let f = fopdt()?;
            let t = tune_fopdt(*rule, &f).map_err(|e| lib("design.fopdt", e))?;
            if let Some((ku, pu)) = t.ultimate {
                json["ultimate"] = json!({"ku": out::num(ku), "pu": out::num(pu)});
                let _ = writeln!(
                    text,
                    "ultimate gain Ku = {}, period Pu = {} s (the exact delay's phase crossover)",
                    out::fmt_num(ku),
                    out::fmt_num(pu)
                );
            }
            let _ = writeln!(
                text,
                "\n{:<5} {:>10} {:>10} {:>10} {:>12} {:>12} {:>10}",
                "", "Kc", "Ti (s)", "Td (s)", "overshoot", "settling 2%", "IAE"
            );
            let mut q = serde_json::Map::new();
            let mut warnings = t.warnings.clone();
            for (name, row) in [("p", t.p), ("pi", t.pi), ("pid", t.pid)] {
                let Some(c) = row else {
                    json[name] = Value::Null;
                    continue;
                };
                let m = pid_step_metrics(&f, &c, &spec.eval).map_err(|e| lib("design", e))?;
                if !m.stable {
                    warnings.push(format!(
                        "the {} loop is unstable: its step metrics describe only the first {} s",
                        name.to_uppercase(),
                        spec.eval.t_final
                    ));
                }
                json[name] = controller_json(&c, &m);
                insert_q(&mut q, name, &c, spec.ts).map_err(|e| lib("design.ts", e))?;
                let opt = |x: Option<f64>| x.map_or("-".into(), out::fmt_num);
                let _ = writeln!(
                    text,
                    "{:<5} {:>10} {:>10} {:>10} {:>12} {:>12} {:>10}",
                    name.to_uppercase(),
                    out::fmt_num(c.kc),
                    opt(c.ti),
                    opt(c.td),
                    format!("{} %", out::fmt_num(m.overshoot)),
                    m.settling_time
                        .map_or("-".into(), |s| format!("{} s", out::fmt_num(s))),
                    out::fmt_num(m.iae)
                );
            }
            json["q"] = if spec.ts.is_some() {
                Value::Object(q)
            } else {
                Value::Null
            };
            if let (Some(ts), Some(Value::Object(q))) = (spec.ts, json.get("q")) {
                let _ = writeln!(
                    text,
                    "\nvelocity form at Ts = {ts} s (eq. 2.47): q0, q1, q2"
                );
                for (name, v) in q {
                    let vals: Vec<String> = v
                        .as_array()
                        .into_iter()
                        .flatten()
                        .map(|x| out::fmt_num(x.as_f64().unwrap_or(f64::NAN)))
                        .collect();
                    let _ = writeln!(text, "  {:<4} {}", name.to_uppercase(), vals.join(", "));
                }
            }
            let delay = if spec.eval.exact_delay {
                "the delay exact".to_string()
            } else {
                format!("Padé {} of the delay", spec.eval.pade_order)
            };
            let _ = writeln!(
                text,
                "\nclosed loop: unity feedback, ideal PID, {delay}, unit step over {} s",
                spec.eval.t_final
            );
            warnings
        }
        Method::Damping { overshoot, ti } => {
            let f = fopdt()?;
            let d = damping_pi(f.k, f.tau, *overshoot, *ti).map_err(|e| {
                let key = match &e {
                    tiller::DesignError::Parameter { name, .. } => format!("design.{name}"),
                    _ => "design".into(),
                };
                lib(&key, e)
            })?;
            let mut warnings = Vec::new();
            if f.l > 0.0 {
                warnings.push(format!(
                    "the damping design places the poles of K/(T s + 1) and ignores the dead time L = {} s",
                    out::fmt_num(f.l)
                ));
            }
            json["zeta"] = out::num(d.zeta);
            json["pi"] = json!({"kc": out::num(d.pi.kc), "ti": out::num(*ti), "td": Value::Null});
            json["ki"] = out::num(d.ki);
            json["poles"] = out::complexes(&d.poles);
            if let Some(ts) = spec.ts {
                let q = d.pi.q(ts).map_err(|e| lib("design.ts", e))?;
                json["q"] = json!({"pi": out::vec(&q)});
            }
            let _ = writeln!(
                text,
                "overshoot {} % -> zeta = {}\nPI: Kc = {}, Ti = {} s (Ki = {}); closed-loop poles {}",
                out::fmt_num(*overshoot),
                out::fmt_num(d.zeta),
                out::fmt_num(d.pi.kc),
                out::fmt_num(*ti),
                out::fmt_num(d.ki),
                d.poles
                    .iter()
                    .map(|p| out::fmt_complex(*p))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            warnings
        }
        Method::Robust { ms_max } => {
            let plant = the_plant(&doc, spec.fopdt, model.clone())?;
            let key = if spec.fopdt.is_some() {
                "design.fopdt"
            } else {
                "model"
            };
            let f = fopdt()?;
            let o = RobustOptions {
                ms_max: *ms_max,
                ts: spec.ts,
                eval: spec.eval,
            };
            let r = robust_pid(&plant, &f, &o).map_err(|e| lib(key, e))?;
            let _ = writeln!(
                text,
                "robust: least IAE of a unit load step at the plant input with Ms <= {}{}\n\n{:<5} {:>10} {:>10} {:>10} {:>10} {:>8} {:>7} {:>11}",
                out::fmt_num(*ms_max),
                spec.ts.map_or(String::new(), |ts| format!(
                    ", the loop sampled at {ts} s (ZOH, one sample of computation delay)"
                )),
                "",
                "Kc",
                "Ti (s)",
                "Td (s)",
                "IAE load",
                "Ms",
                "seed",
                "overshoot"
            );
            let mut q = serde_json::Map::new();
            let mut warnings = r.warnings.clone();
            json["p"] = Value::Null;
            json["ms_max"] = out::num(*ms_max);
            for (name, row) in [("pi", r.pi), ("pid", r.pid)] {
                let Some(row) = row else {
                    json[name] = Value::Null;
                    continue;
                };
                let c = row.gains;
                let m = model_step_metrics(&plant, &c, &spec.eval).map_err(|e| lib("design", e))?;
                if !m.stable {
                    warnings.push(format!(
                        "the {} set-point loop is unstable",
                        name.to_uppercase()
                    ));
                }
                json[name] = row_json(
                    &c,
                    &m,
                    [
                        ("iae_load", out::num(row.iae_load)),
                        ("ms", out::num(row.ms)),
                        ("seed", json!(row.seed)),
                        ("seed_iae_load", out::num(row.seed_iae)),
                    ],
                );
                insert_q(&mut q, name, &c, spec.ts).map_err(|e| lib("design.ts", e))?;
                let f = |x: Option<f64>| x.map_or("-".into(), out::fmt_num);
                let _ = writeln!(
                    text,
                    "{:<5} {:>10} {:>10} {:>10} {:>10} {:>8} {:>7} {:>11}",
                    name.to_uppercase(),
                    out::fmt_num(c.kc),
                    f(c.ti),
                    f(c.td),
                    format!("{:.4}", row.iae_load),
                    format!("{:.4}", row.ms),
                    row.seed,
                    format!("{} %", out::fmt_num(m.overshoot)),
                );
            }
            json["q"] = if spec.ts.is_some() {
                Value::Object(q)
            } else {
                Value::Null
            };
            warnings
        }
        Method::LoopShape(o) => {
            let plant = the_plant(&doc, spec.fopdt, model)?;
            let key = if spec.fopdt.is_some() {
                "design.fopdt"
            } else {
                "model"
            };
            let r = loopshape(&plant, o).map_err(|e| {
                let k = match &e {
                    tiller::DesignError::Parameter { name, .. } => format!("design.{name}"),
                    _ => key.into(),
                };
                lib(&k, e)
            })?;
            let _ = writeln!(
                text,
                "loop shaping: phase margin {} deg at {}\n\n{:<5} {:>10} {:>10} {:>10} {:>11} {:>9} {:>9} {:>7} {:>11}",
                out::fmt_num(o.pm_deg),
                o.wc.map_or("the default crossover".into(), |w| format!(
                    "{} rad/s",
                    out::fmt_num(w)
                )),
                "",
                "Kc",
                "Ti (s)",
                "Td (s)",
                "wc (rad/s)",
                "PM (deg)",
                "GM (dB)",
                "Ms",
                "overshoot"
            );
            let mut q = serde_json::Map::new();
            let mut warnings = r.warnings.clone();
            json["p"] = Value::Null;
            for (name, row) in [("pi", r.pi), ("pid", r.pid)] {
                let Some(row) = row else {
                    json[name] = Value::Null;
                    continue;
                };
                let c = row.gains;
                let m = model_step_metrics(&plant, &c, &spec.eval).map_err(|e| lib("design", e))?;
                if !m.stable {
                    warnings.push(format!("the {} loop is unstable", name.to_uppercase()));
                }
                let opt = |x: Option<f64>| x.map_or(Value::Null, out::num);
                json[name] = row_json(
                    &c,
                    &m,
                    [
                        ("design_wc", out::num(row.design_wc)),
                        ("wc", opt(row.wc)),
                        ("pm", opt(row.pm_deg)),
                        ("gm_db", opt(row.gm_db)),
                        ("ms", out::num(row.ms)),
                    ],
                );
                insert_q(&mut q, name, &c, spec.ts).map_err(|e| lib("design.ts", e))?;
                let f = |x: Option<f64>| x.map_or("-".into(), out::fmt_num);
                let _ = writeln!(
                    text,
                    "{:<5} {:>10} {:>10} {:>10} {:>11} {:>9} {:>9} {:>7} {:>11}",
                    name.to_uppercase(),
                    out::fmt_num(c.kc),
                    f(c.ti),
                    f(c.td),
                    f(row.wc),
                    row.pm_deg.map_or("-".into(), |x| format!("{x:.2}")),
                    row.gm_db.map_or("inf".into(), |x| format!("{x:.2}")),
                    format!("{:.3}", row.ms),
                    format!("{} %", out::fmt_num(m.overshoot)),
                );
            }
            json["q"] = if spec.ts.is_some() {
                Value::Object(q)
            } else {
                Value::Null
            };
            let _ = writeln!(
                text,
                "\nPID with Ti = 4 Td; the step's closed loop uses a Padé {} of any delay",
                spec.eval.pade_order
            );
            warnings
        }
        Method::Grid(search) => {
            let plant_ss = match spec.fopdt {
                Some(_) => None,
                None => Some(the_plant(&doc, None, model)?),
            };
            let plant: LoopPlant = match (&spec.fopdt, &plant_ss) {
                (Some(f), _) => f.into(),
                (None, Some(m)) => m.into(),
                (None, None) => unreachable_plant(&doc)?,
            };
            let r = run_grid(plant, search, &spec.eval).map_err(|e| lib("design.grid", e))?;
            json["structure"] = json!(structure_name(search.structure));
            json["points"] = json!(r.points);
            json["solutions"] = Value::Array(r.solutions.iter().map(pid_point_json).collect());
            json["best"] = r.best.as_ref().map_or(Value::Null, pid_point_json);
            json["nearest"] = r.nearest.as_ref().map_or(Value::Null, pid_point_json);
            let _ = writeln!(
                text,
                "grid {}: {} points, {} meet the specifications",
                structure_name(search.structure),
                r.points,
                r.solutions.len()
            );
            if let Some(b) = &r.best {
                show_point("best", b, &mut text);
            }
            if let Some(n) = &r.nearest {
                show_point("no point meets them; nearest", n, &mut text);
            }
            Vec::new()
        }
        Method::Optimize(search) => {
            let plant_ss = match spec.fopdt {
                Some(_) => None,
                None => Some(the_plant(&doc, None, model)?),
            };
            let plant: LoopPlant = match (&spec.fopdt, &plant_ss) {
                (Some(f), _) => f.into(),
                (None, Some(m)) => m.into(),
                (None, None) => unreachable_plant(&doc)?,
            };
            // The start: the grid's best (or nearest), else the Ziegler-Nichols PID of
            // the FOPDT (given or fitted), whose Ti = 4 Td is also a K (s + a)^2/s.
            let (start, from) = match search.axes {
                Some(_) => {
                    let r =
                        run_grid(plant, search, &spec.eval).map_err(|e| lib("design.grid", e))?;
                    json["points"] = json!(r.points);
                    let p = r
                        .best
                        .or(r.nearest)
                        .ok_or_else(|| doc.err("design.grid", "has no point to start from"))?;
                    (p.p.gains, "grid")
                }
                None => {
                    let f = fopdt()?;
                    let t = tune_fopdt(tiller::design::Rule::ZieglerNichols, &f)
                        .map_err(|e| lib("design.fopdt", e))?;
                    let g = t
                        .pid
                        .ok_or_else(|| doc.err("design", "no Ziegler-Nichols PID to start from"))?;
                    (g, "zn")
                }
            };
            let r = optimize_pid(
                plant,
                search.structure,
                &start,
                &search.specs,
                search.criterion,
                &spec.eval,
                600,
            )
            .map_err(|e| lib("design", e))?;
            let pt = Pt {
                p: r.point,
                ka: match search.structure {
                    Structure::KA => ka_of(&r.point.gains),
                    Structure::Pid => None,
                },
            };
            let p = pid_point_json(&pt);
            json["structure"] = json!(structure_name(search.structure));
            json["start"] = json!({"from": from, "kc": out::num(start.kc), "ti": start.ti.map_or(Value::Null, out::num), "td": start.td.map_or(Value::Null, out::num)});
            json["evaluations"] = json!(r.evaluations);
            json["best"] = if r.feasible { p.clone() } else { Value::Null };
            json["solutions"] = if r.feasible { json!([p]) } else { json!([]) };
            json["nearest"] = if r.feasible { Value::Null } else { p };
            let _ = writeln!(
                text,
                "optimize {} (Nelder-Mead from the {} start, {} evaluations):",
                structure_name(search.structure),
                from,
                r.evaluations
            );
            show_point(
                if r.feasible {
                    "best"
                } else {
                    "no point met the specifications; nearest"
                },
                &pt,
                &mut text,
            );
            Vec::new()
        }
    };
    json["warnings"] = json!(warnings);
    Ok(Output { json, text })
}

fn metrics_json(m: &LoopMetrics) -> Value {
    json!({
        "overshoot": out::num(m.overshoot),
        "settling_time": m.settling_time.map_or(Value::Null, out::num),
        "iae": out::num(m.iae), "ise": out::num(m.ise), "itae": out::num(m.itae),
        "stable": m.stable,
    })
}

fn controller_json(c: &PidGains, m: &LoopMetrics) -> Value {
    json!({
        "kc": out::num(c.kc),
        "ti": c.ti.map_or(Value::Null, out::num),
        "td": c.td.map_or(Value::Null, out::num),
        "closed_loop": metrics_json(m),
    })
}

/// A loop-shaping or robust row: the controller with its closed loop, its parallel gains
/// and the method's own figures.
fn row_json<const N: usize>(c: &PidGains, m: &LoopMetrics, extras: [(&str, Value); N]) -> Value {
    let mut v = controller_json(c, m);
    let (kp, ki, kd) = c.parallel();
    v["kp"] = out::num(kp);
    v["ki"] = out::num(ki);
    v["kd"] = out::num(kd);
    for (k, x) in extras {
        v[k] = x;
    }
    v
}

/// The velocity-form q's of a row at the sample time, when there is one.
fn insert_q(
    q: &mut serde_json::Map<String, Value>,
    name: &str,
    c: &PidGains,
    ts: Option<f64>,
) -> Result<(), tiller::DesignError> {
    if let Some(ts) = ts {
        q.insert(name.into(), out::vec(&c.q(ts)?));
    }
    Ok(())
}

fn structure_name(s: Structure) -> &'static str {
    match s {
        Structure::KA => "k(s+a)^2/s",
        Structure::Pid => "pid",
    }
}

/// A point of a grid or an optimisation: the PID, and its K and a when it is a K (s + a)^2/s.
#[derive(Clone, Copy)]
struct Pt {
    p: PidPoint,
    ka: Option<(f64, f64)>,
}

/// A point: its metrics, the controller as kc, ti, td and, for K (s + a)^2/s, K and a.
fn pid_point_json(pt: &Pt) -> Value {
    let mut v = metrics_json(&pt.p.metrics);
    let g = pt.p.gains;
    if let Some((k, a)) = pt.ka {
        v["k"] = out::num(k);
        v["a"] = out::num(a);
    }
    v["kc"] = out::num(g.kc);
    v["ti"] = g.ti.map_or(Value::Null, out::num);
    v["td"] = g.td.map_or(Value::Null, out::num);
    v
}

/// K and a of a PID with Ti = 4 Td (Kc = 2aK, Ti = 2/a, Td = 1/(2a)).
fn ka_of(g: &PidGains) -> Option<(f64, f64)> {
    match (g.ti, g.td) {
        (Some(ti), Some(td)) if (ti - 4.0 * td).abs() <= 1e-9 * ti => Some((g.kc * td, 2.0 / ti)),
        _ => None,
    }
}

fn show_point(label: &str, pt: &Pt, text: &mut String) {
    let (p, g) = (&pt.p, pt.p.gains);
    if let Some((k, a)) = pt.ka {
        let _ = write!(
            text,
            "{label}: K = {}, a = {} (",
            out::fmt_num(k),
            out::fmt_num(a)
        );
    } else {
        let _ = write!(text, "{label}: (");
    }
    let _ = writeln!(
        text,
        "Kc = {}, Ti = {} s, Td = {} s): overshoot {} %, settling {} s, IAE {}",
        out::fmt_num(g.kc),
        g.ti.map_or("-".into(), out::fmt_num),
        g.td.map_or("-".into(), out::fmt_num),
        out::fmt_num(p.metrics.overshoot),
        p.metrics.settling_time.map_or("-".into(), out::fmt_num),
        out::fmt_num(p.metrics.iae)
    );
}

fn unreachable_plant<T>(doc: &Doc) -> Result<T, CliError> {
    Err(doc.err(
        "design.fopdt",
        "missing: this tuning needs a plant, the [model] or fopdt = { k, t, l }",
    ))
}

/// The grid of `search` (its axes must be given), every point as a PID.
fn run_grid(
    plant: LoopPlant,
    search: &Search,
    o: &tiller::design::LoopOptions,
) -> Result<GridResult<Pt>, tiller::DesignError> {
    match search.axes {
        Some(GridAxes::KA { k, a }) => {
            let r = grid_k_a(plant, k, a, &search.specs, search.criterion, o)?;
            let conv = |p: &GridPoint| -> Pt {
                Pt {
                    p: PidPoint {
                        gains: PidGains::from_k_a(p.k, p.a).unwrap_or(PidGains {
                            kc: f64::NAN,
                            ti: None,
                            td: None,
                        }),
                        metrics: p.metrics,
                    },
                    ka: Some((p.k, p.a)),
                }
            };
            Ok(GridResult {
                solutions: r.solutions.iter().map(conv).collect(),
                best: r.best.as_ref().map(conv),
                nearest: r.nearest.as_ref().map(conv),
                points: r.points,
            })
        }
        Some(GridAxes::Pid { kc, ti, td }) => {
            let r = grid_pid(plant, kc, ti, td, &search.specs, search.criterion, o)?;
            let conv = |p: &PidPoint| Pt { p: *p, ka: None };
            Ok(GridResult {
                solutions: r.solutions.iter().map(conv).collect(),
                best: r.best.as_ref().map(conv),
                nearest: r.nearest.as_ref().map(conv),
                points: r.points,
            })
        }
        None => Err(tiller::DesignError::Parameter {
            name: "grid",
            value: f64::NAN,
            need: "[design.grid] axes",
        }),
    }
}
