//! `[simulation]`: the run's length, initial state, profiles (references, disturbances,
//! inputs), actuator limits, noise, integrator and step-metric convention, as library
//! values ([`tiller::sim`]).

use super::{Doc, Node, Table};
use crate::error::CliError;
use std::path::Path;
use tiller::lti::Short;
use tiller::metrics::StepInfoOptions;
use tiller::sim::{Limits, Noise, Profile};

/// `[simulation]` keys of a closed loop.
pub const KEYS: &[&str] = &[
    "t_final",
    "references",
    "references_csv",
    "initial_state",
    "regulation_band",
    "noise",
    "seed",
    "runs",
    "saturation",
    "disturbances",
    "step_info",
    "integrator",
    "substeps",
    "rtol",
    "atol",
];
/// `[simulation]` keys of an open-loop run (no `[design]`).
pub const OPEN_KEYS: &[&str] = &[
    "t_final",
    "inputs",
    "inputs_csv",
    "step",
    "initial_state",
    "ts",
    "step_info",
    "noise",
    "seed",
];

/// A non-negative integer key.
pub fn count(t: &Table, k: &str) -> Result<Option<u64>, CliError> {
    match t.number(k)? {
        None => Ok(None),
        Some(v) if v >= 0.0 && v.fract() == 0.0 && v < 9.0e15 => Ok(Some(v as u64)),
        Some(v) => Err(t.err(
            k,
            format!("must be a non-negative integer, got {}", Short(v)),
        )),
    }
}

/// The states the simulation integrates: the model's, or with `kinematics = true` the
/// nonlinear plant's [ν; η] (the model's states ν first).
pub fn plant_states(spec: &crate::file::ModelSpec, n: usize) -> usize {
    spec.nonlinear.as_ref().map_or(n, |pl| pl.ode().n())
}

/// The noise of `[model]` (`g`, `[model.noise]`) when `noise = true`. With kinematics,
/// G acts on the model's states ν only (zero rows for η: the noise is in the forces).
pub fn model_noise(
    doc: &Doc,
    spec: &crate::file::ModelSpec,
    n: usize,
    p: usize,
    seed: u64,
) -> Result<Noise, CliError> {
    let missing = || {
        doc.err(
            "model.noise",
            "missing: noise = true needs [model.noise] with w (or w_var) and v (or v_var)",
        )
    };
    let nz = spec.noise.as_ref().ok_or_else(missing)?;
    let (w, v) = match (&nz.w, &nz.v) {
        (Some(w), Some(v)) => (w, v),
        _ => return Err(missing()),
    };
    let g = match &spec.g {
        Some(g) => g.clone(),
        None if w.nrows() == n => faer::Mat::identity(n, n),
        None => {
            return Err(doc.err(
                "model.g",
                format!(
                    "missing: the process noise has {} channels but the model has {n} states (give g, n x {})",
                    w.nrows(),
                    w.nrows()
                ),
            ))
        }
    };
    if w.nrows() != g.ncols() {
        return Err(doc.err(
            "model.noise.w",
            format!(
                "is {}x{}, g has {} columns",
                w.nrows(),
                w.ncols(),
                g.ncols()
            ),
        ));
    }
    if v.nrows() != p {
        return Err(doc.err(
            "model.noise.v",
            format!("is {}x{}, the model has {p} outputs", v.nrows(), v.ncols()),
        ));
    }
    let np = plant_states(spec, n);
    let g = faer::Mat::from_fn(np, g.ncols(), |i, j| if i < n { g[(i, j)] } else { 0.0 });
    Noise::new(g, w, v, seed).map_err(|e| CliError::at(&doc.file, "model.noise", e))
}

/// A profile `key = [{ t = .., <field> = [..], slope = [..] }, ...]` (steps, or ramps with
/// `slope` in units per second; times strictly increasing) or `<key>_csv = "file.csv"`
/// (samples held until the next; the path relative to the experiment file), with `width`
/// values per entry (`what` says why, for the error).
pub fn profile(
    t: &Table,
    key: &str,
    field: &str,
    width: usize,
    what: &str,
) -> Result<Profile, CliError> {
    let csv_key = format!("{key}_csv");
    if let Some(path) = t.string(&csv_key)? {
        if t.has(key) {
            return Err(t.err(
                &csv_key,
                format!("give either {key} or {csv_key}, not both"),
            ));
        }
        let base = Path::new(&t.doc().file).parent().unwrap_or(Path::new(""));
        let full = base.join(path);
        let text = std::fs::read_to_string(&full)
            .map_err(|e| t.err(&csv_key, format!("cannot read {}: {e}", full.display())))?;
        return Profile::from_csv(&text, width)
            .map_err(|e| t.err(&csv_key, format!("{}: {e} ({what})", full.display())));
    }
    let Some(node) = t.get(key) else {
        return Ok(Profile::none());
    };
    let form = format!("{{ t = .., {field} = [..] }}");
    let Node::Arr(items) = node else {
        return Err(t.err(key, format!("must be an array of {form} tables")));
    };
    let mut out: Vec<(f64, Vec<f64>, Vec<f64>)> = Vec::with_capacity(items.len());
    for (i, it) in items.iter().enumerate() {
        let ik = format!("{key}[{i}]");
        let Node::Table(tb) = it else {
            return Err(t.err(&ik, format!("must be a table {form}")));
        };
        let sub = Table::new(t.doc(), &t.key(&ik), tb);
        sub.only(&["t", field, "slope"])?;
        let tt = sub.number("t")?.ok_or_else(|| sub.err("t", "missing"))?;
        if let Some((prev, _, _)) = out.last()
            && tt <= *prev
        {
            return Err(sub.err("t", format!("times must increase: {tt} follows {prev}")));
        }
        let v = sub
            .vector(field)?
            .ok_or_else(|| sub.err(field, "missing"))?;
        if v.len() != width {
            return Err(sub.err(field, format!("has {} values, {what}", v.len())));
        }
        let slope = sub.vector("slope")?.unwrap_or_else(|| vec![0.0; width]);
        if slope.len() != width {
            return Err(sub.err("slope", format!("has {} values, {what}", slope.len())));
        }
        out.push((tt, v, slope));
    }
    Profile::ramps(out, width).map_err(|e| CliError::at(&t.doc().file, &t.key(key), e))
}

/// `step_info = "matlab" | "python-control"`.
pub fn step_options(t: &Table) -> Result<StepInfoOptions, CliError> {
    match t.string("step_info")? {
        None | Some("matlab") => Ok(StepInfoOptions::default()),
        Some("python-control") => Ok(StepInfoOptions::python_control()),
        Some(o) => Err(t.err(
            "step_info",
            format!("unknown convention \"{o}\" (matlab or python-control)"),
        )),
    }
}

/// N = t_final / Ts samples at t = k Ts, k = 0 … N − 1. A t_final that is not a multiple
/// of Ts (to 1e-9 relative) is an error naming the nearest multiples, so a run never
/// silently ends early or late.
pub fn sample_count(t: &Table, ts: f64) -> Result<usize, CliError> {
    let t_final = t
        .number("t_final")?
        .ok_or_else(|| t.err("t_final", "missing"))?;
    if t_final.is_nan() || t_final <= 0.0 {
        return Err(t.err(
            "t_final",
            format!("must be positive, got {}", Short(t_final)),
        ));
    }
    let n = (t_final / ts).round();
    if (t_final / ts - n).abs() > 1e-9 * n.max(1.0) || n < 1.0 {
        let lo = (t_final / ts).floor().max(1.0);
        return Err(t.err(
            "t_final",
            format!(
                "{} is not a multiple of Ts = {} (the run has N = t_final/Ts samples): use {} or {}",
                Short(t_final),
                Short(ts),
                Short(lo * ts),
                Short((lo + 1.0) * ts)
            ),
        ));
    }
    if n > super::limits::MAX_SAMPLES {
        return Err(t.err(
            "t_final",
            format!(
                "{n} samples is too long a run (at most {:e})",
                super::limits::MAX_SAMPLES
            ),
        ));
    }
    Ok(n as usize)
}

/// `initial_state` (zeros by default): x(0) of the model's n states, or with kinematics
/// (the plant has `np` > n states) either n values (η(0) = 0) or all np.
pub fn initial_state(t: &Table, n: usize, np: usize) -> Result<Vec<f64>, CliError> {
    match t.vector("initial_state")? {
        None => Ok(vec![0.0; np]),
        Some(v) if v.len() == np => Ok(v),
        Some(mut v) if v.len() == n => {
            v.resize(np, 0.0);
            Ok(v)
        }
        Some(v) if np > n => Err(t.err(
            "initial_state",
            format!(
                "has {} values, the plant has {n} states and {} kinematic ones (give {n} or {np})",
                v.len(),
                np - n
            ),
        )),
        Some(v) => Err(t.err(
            "initial_state",
            format!("has {} values, the model has {n} states", v.len()),
        )),
    }
}

/// The integrator of a nonlinear plant: `integrator = "rk4"` (default, `substeps` per
/// sample, default 10) or `"dopri5"` (`rtol`, `atol`: 1e-8, 1e-10).
pub fn integrator(t: &Table) -> Result<tiller::sim::ode::Integrator, CliError> {
    use tiller::sim::ode::Integrator;
    let name = t.string("integrator")?.unwrap_or("rk4");
    let pos = |k: &str, def: f64| -> Result<f64, CliError> {
        match t.number(k)? {
            None => Ok(def),
            Some(v) if v > 0.0 && v.is_finite() => Ok(v),
            Some(v) => Err(t.err(k, format!("must be positive, got {}", Short(v)))),
        }
    };
    match name {
        "rk4" => {
            if t.has("rtol") || t.has("atol") {
                return Err(t.err("rtol", "rtol/atol are for integrator = \"dopri5\""));
            }
            let sub = count(t, "substeps")?.unwrap_or(10);
            if sub == 0 {
                return Err(t.err("substeps", "must be at least 1"));
            }
            if sub > super::limits::MAX_SUBSTEPS {
                return Err(t.err(
                    "substeps",
                    format!(
                        "{sub} RK4 steps per sample is more than the {} allowed",
                        super::limits::MAX_SUBSTEPS
                    ),
                ));
            }
            Ok(Integrator::Rk4 {
                substeps: sub as usize,
            })
        }
        "dopri5" => {
            if t.has("substeps") {
                return Err(t.err("substeps", "substeps are for integrator = \"rk4\""));
            }
            Ok(Integrator::DormandPrince {
                rtol: pos("rtol", 1e-8)?,
                atol: pos("atol", 1e-10)?,
            })
        }
        o => Err(t.err(
            "integrator",
            format!("unknown integrator \"{o}\" (rk4 or dopri5)"),
        )),
    }
}

/// `saturation = { min = [..], max = [..], rate = [..] }` for m controls.
pub fn saturation(t: &Table, m: usize) -> Result<Limits, CliError> {
    let Some(st) = t.table("saturation")? else {
        return Ok(Limits::none());
    };
    st.only(&["min", "max", "rate"])?;
    let lim = Limits {
        min: st.vector("min")?,
        max: st.vector("max")?,
        rate: st.vector("rate")?,
    };
    lim.validate(m)
        .map_err(|e| CliError::input(&t.doc().file, &t.key("saturation"), e))?;
    Ok(lim)
}
