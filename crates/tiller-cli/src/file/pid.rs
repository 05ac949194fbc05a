//! `[design] kind = "pid"`: the tuning method, the FOPDT plant the rules read, and for a
//! grid search its ranges, specifications and criterion ([`PidSpec`]).

use super::{Doc, Table};
use crate::error::CliError;
use tiller::design::{Criterion, GridRange, LoopOptions, LoopShapeOptions, Rule, Specs, Structure};
use tiller::plants::Fopdt;

/// The tuning methods `tuning =` and `tiller tune --method` accept in this version.
pub const METHODS: &[&str] = &[
    "zn",
    "zn-closed",
    "cc",
    "cc-thesis",
    "simc",
    "amigo",
    "imc",
    "damping",
    "loopshape",
    "robust",
    "grid",
    "optimize",
];

/// The keys a PID `[design]` may carry.
const KEYS: &[&str] = &[
    "kind",
    "tuning",
    "fopdt",
    "ts",
    "pade_order",
    "delay",
    "structure",
    "grid",
    "specs",
    "criterion",
    "overshoot",
    "ti",
    "wc",
    "pm",
    "ms_max",
];

/// A tuning method.
pub enum Method {
    /// A rule table.
    Rule(Rule),
    /// The root-locus PI of a first-order plant at the damping ratio of an overshoot.
    Damping {
        /// Target overshoot, percent.
        overshoot: f64,
        /// The PI zero −1/Ti, s.
        ti: f64,
    },
    /// Loop shaping at a crossover frequency and phase margin (MATLAB's pidtune).
    LoopShape(LoopShapeOptions),
    /// The least load-disturbance IAE with Ms ≤ `ms_max`.
    Robust {
        /// The bound on the peak sensitivity.
        ms_max: f64,
    },
    /// The grid over K (s + a)²/s or over general PID gains.
    Grid(Search),
    /// Nelder–Mead from the grid's best point (or the Ziegler–Nichols PID).
    Optimize(Search),
}

/// The axes of a grid search.
#[derive(Clone, Copy, Debug)]
pub enum GridAxes {
    /// K and a of K (s + a)²/s.
    KA {
        /// K axis.
        k: GridRange,
        /// a axis.
        a: GridRange,
    },
    /// Kc, Ti, Td of the ideal PID.
    Pid {
        /// Kc axis.
        kc: GridRange,
        /// Ti axis.
        ti: GridRange,
        /// Td axis.
        td: GridRange,
    },
}

/// A grid search's or an optimisation's structure, axes, specifications and criterion.
#[derive(Clone, Copy, Debug)]
pub struct Search {
    /// K (s + a)²/s or the ideal PID.
    pub structure: Structure,
    /// The grid (`None`: the optimiser starts from the Ziegler–Nichols PID).
    pub axes: Option<GridAxes>,
    /// Specifications.
    pub specs: Specs,
    /// Ranking of the feasible points.
    pub criterion: Criterion,
}

/// A PID `[design]`.
pub struct PidSpec {
    /// The method's name as given (`ziegler-nichols` is reported as `zn`).
    pub name: &'static str,
    /// The method.
    pub method: Method,
    /// The plant K e^(−Ls)/(T s + 1) of `[design] fopdt`; `None` without one (the
    /// `[model]` is then the plant: fitted for the rules, itself for loop shaping).
    pub fopdt: Option<Fopdt>,
    /// Sample time of the discrete q's (`[design] ts`, else the model's when discrete).
    pub ts: Option<f64>,
    /// How tuned controllers are evaluated (`pade_order`, `[simulation] ts`, `t_final`).
    pub eval: LoopOptions,
}

/// `--overshoot` and `--ti` of `tiller tune`, which override `[design] overshoot`, `ti`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Overrides {
    /// `--overshoot`.
    pub overshoot: Option<f64>,
    /// `--ti`.
    pub ti: Option<f64>,
}

/// Parses the PID `[design]` of `doc`; `method` (`--method`) overrides `tuning`;
/// `model_ts` is the `[model]`'s sample time when it is discrete.
pub fn parse_pid(
    doc: &Doc,
    method: Option<&str>,
    model_ts: Option<f64>,
    over: Overrides,
) -> Result<PidSpec, CliError> {
    let dt = doc
        .table("design")?
        .ok_or_else(|| doc.err("design", "missing: the file needs a [design] table"))?;
    let t = Table::new(doc, "design", dt);
    match t.string("kind")? {
        Some("pid") => {}
        Some(k) => {
            return Err(t.err(
                "kind",
                format!("tiller tune needs kind = \"pid\", got \"{k}\" (tiller design designs it)"),
            ));
        }
        None => return Err(t.err("kind", "missing: tiller tune needs kind = \"pid\"")),
    }
    t.only(KEYS)?;
    let given = match method {
        Some(m) => m,
        None => t.string("tuning")?.ok_or_else(|| {
            t.err(
                "tuning",
                format!("missing (one of: {}), or give --method", METHODS.join(", ")),
            )
        })?,
    };
    let unknown = || {
        let what = format!(
            "unknown tuning method \"{given}\" (one of: {}; ziegler-nichols and cohen-coon are accepted for zn and cc)",
            METHODS.join(", ")
        );
        match method {
            Some(_) => CliError::usage(format!("--method: {what}")),
            None => t.err("tuning", what),
        }
    };
    // Without fopdt, loop shaping reads the [model] itself and the other methods a FOPDT
    // fitted to the [model]'s step response; with neither, fopdt is missing.
    let has_model = doc.table("model")?.is_some();
    let fopdt = if !t.has("fopdt") && (given == "loopshape" || has_model) {
        None
    } else {
        Some(parse_fopdt(&t, given == "damping")?)
    };
    if given != "robust" && t.has("ms_max") {
        return Err(t.err(
            "ms_max",
            format!("is a robust-tuning key; tuning \"{given}\" does not read it"),
        ));
    }
    if given != "loopshape" {
        for k in ["wc", "pm"] {
            if t.has(k) {
                return Err(t.err(
                    k,
                    format!("is a loop-shaping key; tuning \"{given}\" does not read it"),
                ));
            }
        }
    }
    let ts = match t.sample_time("ts")? {
        Some(ts) => Some(ts),
        None => model_ts,
    };
    let pade_order = match t.number("pade_order")? {
        None => 1,
        Some(x) if x.fract() == 0.0 && (1.0..=10.0).contains(&x) => x as usize,
        Some(x) => return Err(t.err("pade_order", format!("must be an integer 1..=10, got {x}"))),
    };
    let mut eval = parse_eval(doc, pade_order)?;
    eval.exact_delay = match t.string("delay")? {
        None | Some("pade") => false,
        Some("exact") => true,
        Some(x) => {
            return Err(t.err("delay", format!("unknown \"{x}\" (one of: pade, exact)")));
        }
    };
    let (name, method) = if given == "grid" {
        ("grid", Method::Grid(parse_search(&t, true)?))
    } else if given == "optimize" {
        ("optimize", Method::Optimize(parse_search(&t, false)?))
    } else if given == "robust" {
        let ms_max = t.number("ms_max")?.unwrap_or(1.4);
        if !(ms_max > 1.0 && ms_max.is_finite()) {
            return Err(t.err(
                "ms_max",
                format!("must be a bound on Ms above 1, got {ms_max}"),
            ));
        }
        ("robust", Method::Robust { ms_max })
    } else if given == "loopshape" {
        let wc = t.number("wc")?;
        if let Some(w) = wc
            && (w.is_nan() || w <= 0.0)
        {
            return Err(t.err(
                "wc",
                format!("must be a crossover frequency > 0 rad/s, got {w}"),
            ));
        }
        let pm_deg = t.number("pm")?.unwrap_or(60.0);
        if !(pm_deg > 0.0 && pm_deg < 180.0) {
            return Err(t.err(
                "pm",
                format!("must be a phase margin in (0, 180) degrees, got {pm_deg}"),
            ));
        }
        (
            "loopshape",
            Method::LoopShape(LoopShapeOptions { wc, pm_deg }),
        )
    } else if given == "damping" {
        let get = |k: &str, flag: Option<f64>, what: &str| -> Result<f64, CliError> {
            match flag {
                Some(v) => Ok(v),
                None => t.number(k)?.ok_or_else(|| {
                    t.err(
                        k,
                        format!("missing: damping tuning needs {what} (or --{k})"),
                    )
                }),
            }
        };
        let overshoot = get(
            "overshoot",
            over.overshoot,
            "the target overshoot in percent",
        )?;
        let ti = get("ti", over.ti, "the PI zero's Ti in s")?;
        ("damping", Method::Damping { overshoot, ti })
    } else {
        let rule = Rule::parse(given).ok_or_else(unknown)?;
        for k in ["structure", "grid", "specs", "criterion"] {
            if t.has(k) {
                return Err(t.err(
                    k,
                    format!("is a grid-search key; tuning \"{given}\" is a rule table"),
                ));
            }
        }
        (rule.name(), Method::Rule(rule))
    };
    Ok(PidSpec {
        name,
        method,
        fopdt,
        ts,
        eval,
    })
}

/// `fopdt = { k, t, l }` (`l` may be left out, meaning 0, for the damping design of a
/// first-order plant; the rules need l > 0).
fn parse_fopdt(t: &Table, first_order: bool) -> Result<Fopdt, CliError> {
    let f = t.table("fopdt")?.ok_or_else(|| {
        t.err(
            "fopdt",
            "missing: the plant's { k, t, l } (static gain, time constant in s, dead time in s) that the rules read, or a [model] to fit it to",
        )
    })?;
    f.only(&["k", "t", "l"])?;
    let get =
        |k: &str| -> Result<f64, CliError> { f.number(k)?.ok_or_else(|| f.err(k, "missing")) };
    let l = if first_order {
        f.number("l")?.unwrap_or(0.0)
    } else {
        get("l")?
    };
    let (k, tau) = (get("k")?, get("t")?);
    if first_order && l < 0.0 {
        return Err(f.err("l", format!("must be >= 0, got {l}")));
    }
    if !first_order && l <= 0.0 {
        return Err(f.err(
            "l",
            format!("must be > 0 (the tuning rules divide by the dead time), got {l}"),
        ));
    }
    if tau <= 0.0 {
        return Err(f.err("t", format!("must be > 0, got {tau}")));
    }
    if k == 0.0 {
        return Err(f.err("k", "must be nonzero"));
    }
    Fopdt::new(k, tau, l).map_err(|e| CliError::at(&t.doc().file, &t.key("fopdt"), e))
}

/// `[simulation] ts` and `t_final` of the closed-loop evaluation (defaults 0.001 s, 30 s).
fn parse_eval(doc: &Doc, pade_order: usize) -> Result<LoopOptions, CliError> {
    let mut o = LoopOptions {
        pade_order,
        ..LoopOptions::default()
    };
    if let Some(st) = doc.table("simulation")? {
        let s = Table::new(doc, "simulation", st);
        s.only(&["ts", "t_final"])?;
        if let Some(ts) = s.sample_time("ts")? {
            o.ts = ts;
        }
        if let Some(tf) = s.number("t_final")? {
            if tf <= 0.0 {
                return Err(s.err("t_final", format!("must be > 0, got {tf}")));
            }
            o.t_final = tf;
        }
        if o.t_final / o.ts > tiller::design::MAX_LOOP_SAMPLES as f64 {
            return Err(s.err("t_final", "t_final/ts is over 10^7 samples"));
        }
    }
    Ok(o)
}

/// `structure`, `[design.grid]`, `[design.specs]`, `criterion` of a grid search.
/// `structure`, `[design.grid]` (required for a grid, optional for the optimiser),
/// `[design.specs]`, `criterion` of a grid search or an optimisation.
fn parse_search(t: &Table, grid_required: bool) -> Result<Search, CliError> {
    let structure = match t.string("structure")? {
        None | Some("k(s+a)^2/s") => Structure::KA,
        Some("pid") => Structure::Pid,
        Some(s) => {
            return Err(t.err(
                "structure",
                format!("unknown \"{s}\" (one of: k(s+a)^2/s, pid)"),
            ));
        }
    };
    let names: &[&str] = match structure {
        Structure::KA => &["k", "a"],
        Structure::Pid => &["kc", "ti", "td"],
    };
    let axes = match t.table("grid")? {
        None if grid_required => {
            return Err(t.err(
                "grid",
                format!(
                    "missing: [design.grid] with {} as {{ from, to, step }}",
                    names.join(", ")
                ),
            ));
        }
        None => None,
        Some(g) => {
            g.only(names)?;
            let range = |k: &str| -> Result<GridRange, CliError> {
                let r = g
                    .table(k)?
                    .ok_or_else(|| g.err(k, "missing: { from, to, step }"))?;
                r.only(&["from", "to", "step"])?;
                let get = |x: &str| r.number(x)?.ok_or_else(|| r.err(x, "missing"));
                let gr = GridRange {
                    from: get("from")?,
                    to: get("to")?,
                    step: get("step")?,
                };
                if gr.step <= 0.0 {
                    return Err(r.err("step", format!("must be > 0, got {}", gr.step)));
                }
                if gr.to < gr.from {
                    return Err(r.err("to", format!("is below from ({} < {})", gr.to, gr.from)));
                }
                if (gr.to - gr.from) / gr.step > 1e6 {
                    return Err(r.err("step", "gives over 10^6 points"));
                }
                Ok(gr)
            };
            Some(match structure {
                Structure::KA => GridAxes::KA {
                    k: range("k")?,
                    a: range("a")?,
                },
                Structure::Pid => {
                    let (kc, ti, td) = (range("kc")?, range("ti")?, range("td")?);
                    if ti.from <= 0.0 {
                        return Err(g.err(
                            "ti.from",
                            format!("must be > 0 (an integral time), got {}", ti.from),
                        ));
                    }
                    if td.from < 0.0 {
                        return Err(g.err("td.from", format!("must be >= 0, got {}", td.from)));
                    }
                    GridAxes::Pid { kc, ti, td }
                }
            })
        }
    };
    let mut specs = Specs::default();
    if let Some(s) = t.table("specs")? {
        s.only(&["max_overshoot", "min_overshoot", "max_settling_time"])?;
        specs.max_overshoot = s.number("max_overshoot")?;
        specs.min_overshoot = s.number("min_overshoot")?;
        specs.max_settling_time = s.number("max_settling_time")?;
    }
    let criterion = match t.string("criterion")? {
        None | Some("iae") => Criterion::Iae,
        Some("ise") => Criterion::Ise,
        Some("itae") => Criterion::Itae,
        Some("settling") => Criterion::Settling,
        Some(c) => {
            return Err(t.err(
                "criterion",
                format!("unknown \"{c}\" (one of: iae, ise, itae, settling)"),
            ));
        }
    };
    Ok(Search {
        structure,
        axes,
        specs,
        criterion,
    })
}
