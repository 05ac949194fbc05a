//! Physical plants of `[model]` (`plant = ...` with `[model.params]`): their linear model
//! and, with `nonlinear = true`, the nonlinear plant the simulation integrates.

use super::Table;
use super::model::{NonlinearPlant, PLANTS};
use crate::error::CliError;
use tiller::lti::StateSpace;
use tiller::plants::Fossen3Dof;

/// The linear model of a physical plant and, with `nonlinear = true`, its nonlinear model.
pub(super) fn parse_plant(t: &Table) -> Result<(StateSpace, Option<NonlinearPlant>), CliError> {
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
                let nl = f
                    .nonlinear(kinematics)
                    .and_then(|n| n.with_quadratic_damping(quad))
                    .map_err(merr)?;
                Some(NonlinearPlant(std::sync::Arc::new(nl)))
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
                    let ts = dt
                        .sample_time("ts")?
                        .ok_or_else(|| dt.err("ts", "missing"))?;
                    if let Some(m) = dt.string("method")?
                        && m != "zoh"
                    {
                        return Err(dt.err(
                            "method",
                            format!("an exact sampled delay is ZOH, got \"{m}\""),
                        ));
                    }
                    // The sampled dead time is a delay line (one number per sample).
                    let cap = super::limits::MAX_DELAY_SAMPLES;
                    if f.l / ts > cap as f64 {
                        return Err(p.err(
                            "l",
                            format!(
                                "a dead time of {} s is {:.0} samples of Ts = {} s, more than the {cap} a delay line may hold (use a longer ts)",
                                tiller::lti::Short(f.l),
                                (f.l / ts).floor(),
                                tiller::lti::Short(ts)
                            ),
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
