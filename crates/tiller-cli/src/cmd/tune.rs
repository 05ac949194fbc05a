//! `tiller tune FILE [--method M]`: a PID tuning of a `kind = "pid"` file. Parse
//! ([`crate::file::pid`]) → the rule table or the grid search of `tiller::design` → each
//! controller's discrete q's and closed-loop step metrics → the report.

use super::Output;
use crate::error::CliError;
use crate::file::Doc;
use crate::file::pid::{Method, parse_pid};
use crate::output as out;
use serde_json::{Value, json};
use std::fmt::Write;
use std::path::Path;
use tiller::design::{
    GridPoint, LoopMetrics, PidGains, damping_pi, grid_k_a, pid_step_metrics, tune_fopdt,
};

/// `tiller tune FILE [--method M]`.
pub fn run_tune(
    path: &Path,
    method: Option<&str>,
    over: crate::file::pid::Overrides,
) -> Result<Output, CliError> {
    let doc = Doc::load(path)?;
    // The q's default to the model's sample time when it is discrete; the rules
    // themselves read only [design] fopdt.
    let model_ts = match crate::file::parse_model(&doc) {
        Ok(spec) => spec.model.to_ss().ok().and_then(|s| s.ts()),
        Err(_) if doc.table("model")?.is_none() => None,
        Err(e) => return Err(e),
    };
    let spec = parse_pid(&doc, method, model_ts, over)?;
    let lib = |key: &str, e: tiller::DesignError| CliError::at(&doc.file, key, e);
    let f = spec.fopdt;
    let mut json = json!({
        "method": spec.name,
        "fopdt": {"k": f.k, "t": f.tau, "l": f.l},
        "ts": spec.ts.map_or(Value::Null, out::num),
        "evaluation": {"pade_order": spec.eval.pade_order, "ts": spec.eval.ts, "t_final": spec.eval.t_final},
    });
    let mut text = format!(
        "{}: FOPDT K = {}, T = {} s, L = {} s (L/T = {})\n",
        spec.name,
        out::fmt_num(f.k),
        out::fmt_num(f.tau),
        out::fmt_num(f.l),
        out::fmt_num(f.l / f.tau)
    );
    let warnings = match &spec.method {
        Method::Rule(rule) => {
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
                if let Some(ts) = spec.ts {
                    let qs = c.q(ts).map_err(|e| lib("design.ts", e))?;
                    q.insert(name.into(), out::vec(&qs));
                }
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
            let _ = writeln!(
                text,
                "\nclosed loop: unity feedback, ideal PID, Padé {} of the delay, unit step over {} s",
                spec.eval.pade_order, spec.eval.t_final
            );
            warnings
        }
        Method::Damping { overshoot, ti } => {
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
        Method::Grid {
            k,
            a,
            specs,
            criterion,
        } => {
            let r = grid_k_a(&f, *k, *a, specs, *criterion, &spec.eval)
                .map_err(|e| lib("design.grid", e))?;
            json["points"] = json!(r.points);
            json["solutions"] = Value::Array(r.solutions.iter().map(point_json).collect());
            json["best"] = r.best.as_ref().map_or(Value::Null, point_json);
            json["nearest"] = r.nearest.as_ref().map_or(Value::Null, point_json);
            let _ = writeln!(
                text,
                "grid K (s + a)^2/s: {} points, {} meet the specifications",
                r.points,
                r.solutions.len()
            );
            let show = |label: &str, p: &GridPoint, text: &mut String| {
                let _ = writeln!(
                    text,
                    "{label}: K = {}, a = {}: overshoot {} %, settling {} s, IAE {}",
                    out::fmt_num(p.k),
                    out::fmt_num(p.a),
                    out::fmt_num(p.metrics.overshoot),
                    p.metrics.settling_time.map_or("-".into(), out::fmt_num),
                    out::fmt_num(p.metrics.iae)
                );
            };
            if let Some(b) = &r.best {
                show("best", b, &mut text);
            }
            if let Some(n) = &r.nearest {
                show("no point meets them; nearest", n, &mut text);
            }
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

fn point_json(p: &GridPoint) -> Value {
    let mut v = metrics_json(&p.metrics);
    v["k"] = out::num(p.k);
    v["a"] = out::num(p.a);
    v
}
