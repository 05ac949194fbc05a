//! `[model]`: which kind of model the file holds, its `discretize`, and the parsed
//! [`ModelSpec`] every command starts from.

use super::lti::{parse_ss, parse_tf};
use super::noise::{Noise, parse_noise};
use super::plants::parse_plant;
use super::{Doc, Table};
use crate::error::CliError;
use tiller::Mat;
use tiller::discretize::{METHOD_NAMES, Method, c2d};
use tiller::lti::{Domain, StateSpace, TfMatrix, tfm2ss};

/// The model a file describes, before any design.
#[derive(Clone, Debug)]
pub enum Model {
    /// A state-space model (boxed: it is much larger than a transfer matrix handle).
    Ss(Box<StateSpace>),
    /// A (SISO or MIMO) transfer function, with its signals' names when the file gives
    /// them (`input_names`, `output_names`).
    Tf(TfMatrix, IoNames),
}

/// The input and output names of a transfer-function model; the state-space view gets
/// them (a realisation's states have no names).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IoNames {
    /// `input_names`.
    pub inputs: Option<Vec<String>>,
    /// `output_names`.
    pub outputs: Option<Vec<String>>,
}

impl Model {
    /// A state-space view: the model itself, or a minimal realisation of a transfer matrix.
    pub fn to_ss(&self) -> tiller::error::Result<StateSpace> {
        match self {
            Model::Ss(s) => Ok((**s).clone()),
            Model::Tf(g, names) => {
                tfm2ss(g)?.with_names(None, names.inputs.clone(), names.outputs.clone())
            }
        }
    }

    /// The time domain.
    pub fn domain(&self) -> Domain {
        match self {
            Model::Ss(s) => s.domain(),
            Model::Tf(g, _) => g.domain(),
        }
    }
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
    pub nonlinear: Option<NonlinearPlant>,
    /// `state_units` (one per state, or empty): the figures' labels.
    pub state_units: Vec<String>,
    /// `output_units` (one per output, or empty).
    pub output_units: Vec<String>,
}

/// A nonlinear plant of `[model]`: any [`tiller::sim::ode::Plant`], shared (a file's
/// plant is read once and integrated by every run, Monte-Carlo runs included).
#[derive(Clone)]
pub struct NonlinearPlant(pub std::sync::Arc<dyn tiller::sim::ode::Plant + Send>);

impl NonlinearPlant {
    /// The plant as the simulator takes it.
    pub fn ode(&self) -> &dyn tiller::sim::ode::Plant {
        &*self.0
    }
}

impl std::fmt::Debug for NonlinearPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = self.ode();
        write!(f, "NonlinearPlant({}x{}x{})", p.n(), p.m(), p.p())
    }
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
    "state_units",
    "output_units",
    "input_delay",
    "output_delay",
    "io_delay",
    "absorb_delay",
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
    "output_units",
    "input_delay",
    "output_delay",
    "io_delay",
    "absorb_delay",
    "discretize",
];
const PLANT_KEYS: &[&str] = &[
    "plant",
    "params",
    "discretize",
    "noise",
    "nonlinear",
    "kinematics",
    "state_units",
    "output_units",
    "absorb_delay",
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
        let g = parse_tf(&t)?;
        let names = IoNames {
            inputs: t.strings("input_names")?,
            outputs: t.strings("output_names")?,
        };
        (Model::Tf(g, names), None)
    } else if t.has("a") {
        t.only(SS_KEYS)?;
        parse_ss(&t)?
    } else {
        return Err(doc.err("model", "needs a state-space model (a, b, ...), a transfer function (num, den) or a physical plant (plant = ...)"));
    };
    let (model, io_absorbed) = with_delays(&t, model)?;
    let noise = parse_noise(&t, &model, g.as_ref())?;
    // A plant sampled exactly by its own rule (fopdt with delay = "exact") is discrete
    // already: its `discretize` was the sample time.
    let presampled = model.domain().is_discrete() && t.has("plant");
    let (model, continuous) = match discretize_spec(&t)? {
        // (Channel delays absorbed column by column were sampled with their columns.)
        _ if presampled || io_absorbed => (model, None),
        None => (model, None),
        Some((ts, method)) => {
            if model.domain().is_discrete() {
                return Err(t.err("discretize", "the model is already discrete"));
            }
            let sd = match &model {
                Model::Ss(s) => Model::Ss(Box::new(
                    c2d(s, ts, method)
                        .map_err(|e| CliError::at(&doc.file, &t.key("discretize"), e))?,
                )),
                Model::Tf(g, names) => Model::Tf(
                    tiller::discretize::c2d_tfm(g, ts, method)
                        .map_err(|e| CliError::at(&doc.file, &t.key("discretize"), e))?,
                    names.clone(),
                ),
            };
            (sd, Some(model))
        }
    };
    check_delay_lines(&t, &model)?;
    let (model, g) = if io_absorbed {
        (model, g)
    } else {
        absorb(&t, model, g)?
    };
    // Sizes only when units are given (a transfer matrix is realised for them).
    let sys_dims = (t.has("state_units") || t.has("output_units"))
        .then(|| model.to_ss().map(|s| (s.n(), s.p())).ok())
        .flatten();
    let units = |k: &str, want: Option<usize>| -> Result<Vec<String>, CliError> {
        let Some(v) = t.strings(k)? else {
            return Ok(vec![]);
        };
        match want {
            Some(w) if v.len() != w => {
                Err(t.err(k, format!("has {} entries, the model has {w}", v.len())))
            }
            _ => Ok(v),
        }
    };
    let state_units = units("state_units", sys_dims.map(|d| d.0))?;
    let output_units = units("output_units", sys_dims.map(|d| d.1))?;
    Ok(ModelSpec {
        model,
        continuous,
        g,
        noise,
        nonlinear,
        state_units,
        output_units,
    })
}

/// `discretize = { ts, method, prewarp }`: the sample time and method, when given.
fn discretize_spec(t: &Table) -> Result<Option<(f64, Method)>, CliError> {
    let Some(dt) = t.table("discretize")? else {
        return Ok(None);
    };
    dt.only(&["ts", "method", "prewarp"])?;
    let ts = dt
        .sample_time("ts")?
        .ok_or_else(|| dt.err("ts", "missing: discretize needs a sample time"))?;
    let method = parse_method(&dt, "method", dt.string("method")?.unwrap_or("zoh"))?;
    let method = with_prewarp(method, dt.number("prewarp")?).map_err(|m| dt.err("prewarp", m))?;
    Ok(Some((ts, method)))
}

/// `input_delay`/`output_delay` (MATLAB's InputDelay/OutputDelay: seconds for a
/// continuous model, whole samples for a discrete one) on the model; a transfer matrix
/// given delays is realised as a state-space model to carry them. An `io_delay` that
/// does not split into input and output delays is taken only with `absorb_delay = true`:
/// then it becomes states column by column (`lti::absorb_io_delay`, each column sampled
/// first when the model is continuous), and the flag returned says so.
fn with_delays(t: &Table, model: Model) -> Result<(Model, bool), CliError> {
    let (input, output) = (t.vector("input_delay")?, t.vector("output_delay")?);
    let io = t.matrix("io_delay")?;
    if io.is_some() && (input.is_some() || output.is_some()) {
        return Err(t.err(
            "io_delay",
            "give io_delay or input_delay/output_delay, not both",
        ));
    }
    if input.is_none() && output.is_none() && io.is_none() {
        return Ok((model, false));
    }
    let at_model = |e| CliError::at(&t.doc().file, "model", e);
    let s = model.to_ss().map_err(at_model)?;
    let split = match &io {
        Some(io) => s.clone().with_io_delay(io.as_ref()),
        None => s.clone().with_delays(input, output),
    };
    match (split, io) {
        (Ok(s), _) => Ok((Model::Ss(Box::new(s)), false)),
        (Err(tiller::ModelError::DelayNotRepresentable { why, .. }), Some(io))
            if t.boolean("absorb_delay")?.unwrap_or(false) =>
        {
            absorb_channels(t, &s, io.as_ref(), &why).map(|m| (m, true))
        }
        (Err(tiller::ModelError::DelayNotRepresentable { why, .. }), Some(_)) => Err(t.err(
            "io_delay",
            format!("{why}; with absorb_delay = true the delays become states"),
        )),
        (Err(e), _) => Err(at_model(e)),
    }
}

/// A non-splitting `io_delay` as states (see [`with_delays`]), its size checked first.
fn absorb_channels(
    t: &Table,
    s: &tiller::lti::StateSpace,
    io: tiller::MatRef<f64>,
    why: &str,
) -> Result<Model, CliError> {
    if t.has("g") || t.has("noise") {
        return Err(t.err(
            "io_delay",
            format!("{why}; absorbed column by column it has no states that g or [model.noise] could name"),
        ));
    }
    let spec = discretize_spec(t)?;
    let ts = match (s.domain(), spec) {
        (tiller::lti::Domain::Discrete(_), None) => 1.0,
        (tiller::lti::Domain::Discrete(_), Some(_)) => {
            return Err(t.err("discretize", "the model is already discrete"));
        }
        (_, Some((ts, _))) => ts,
        (_, None) => {
            return Err(t.err(
                "absorb_delay",
                "a continuous delay has no finite realisation: add discretize = { ts = .., method = \"zoh\" } (or use pade)",
            ));
        }
    };
    // At most m copies of the states and one chain state per sample of every channel.
    let samples: f64 = (0..io.nrows())
        .flat_map(|i| (0..io.ncols()).map(move |j| io[(i, j)] / ts))
        .sum();
    if !samples.is_finite() || samples > super::limits::MAX_ORDER as f64 {
        return Err(t.err(
            "io_delay",
            format!(
                "{samples} samples of delay as states are more than the {} allowed",
                super::limits::MAX_ORDER
            ),
        ));
    }
    super::limits::check_order(t, "io_delay", s.m() * s.n() + samples as usize)?;
    let at = |key: &str| {
        let key = t.key(key);
        move |e| CliError::at(&t.doc().file, &key, e)
    };
    let cols = tiller::lti::columns_with_io_delay(s, io).map_err(at("io_delay"))?;
    let cols = match spec {
        None => cols,
        Some((ts, method)) => cols
            .iter()
            .map(|c| c2d(c, ts, method))
            .collect::<Result<Vec<_>, _>>()
            .map_err(at("discretize"))?,
    };
    let cols = cols
        .iter()
        .map(tiller::lti::absorb_delay)
        .collect::<Result<Vec<_>, _>>()
        .map_err(at("io_delay"))?;
    let sum = tiller::lti::sum_columns(&cols).map_err(at("io_delay"))?;
    Ok(Model::Ss(Box::new(sum)))
}

/// The discrete model's delays against the delay-line cap (after any `discretize`).
fn check_delay_lines(t: &Table, model: &Model) -> Result<(), CliError> {
    let Model::Ss(s) = model else { return Ok(()) };
    if !s.domain().is_discrete() {
        return Ok(());
    }
    let cap = super::limits::MAX_DELAY_SAMPLES as f64;
    for (key, v) in [
        ("input_delay", s.input_delay()),
        ("output_delay", s.output_delay()),
    ] {
        if let Some(d) = v.iter().copied().find(|&d| d > cap) {
            return Err(t.err(
                key,
                format!("{d} samples is more than the {cap} a delay line may hold"),
            ));
        }
    }
    Ok(())
}

/// `absorb_delay = true` (MATLAB's `absorbDelay`): the discrete model's delays become
/// states, for a design that needs the whole state; `g` gets zero rows for them (the
/// process noise drives the rational part).
fn absorb(
    t: &Table,
    model: Model,
    g: Option<Mat<f64>>,
) -> Result<(Model, Option<Mat<f64>>), CliError> {
    if !t.boolean("absorb_delay")?.unwrap_or(false) {
        return Ok((model, g));
    }
    let Model::Ss(s) = &model else {
        return Err(t.err("absorb_delay", "the model has no delays to absorb"));
    };
    if !s.domain().is_discrete() {
        return Err(t.err(
            "absorb_delay",
            "a continuous delay has no finite realisation: add discretize = { ts = .., method = \"zoh\" } (or use pade)",
        ));
    }
    let total: f64 = s.input_delay().iter().chain(s.output_delay()).sum();
    super::limits::check_order(t, "absorb_delay", s.n() + total as usize)?;
    let out = tiller::lti::absorb_delay(s).map_err(|e| CliError::at(&t.doc().file, "model", e))?;
    // G defaults to I on the rational part's states, as before the delays were absorbed.
    let g = g.unwrap_or_else(|| Mat::identity(s.n(), s.n()));
    let g = Mat::from_fn(out.n(), g.ncols(), |i, j| {
        if i < g.nrows() { g[(i, j)] } else { 0.0 }
    });
    Ok((Model::Ss(Box::new(out)), Some(g)))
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
