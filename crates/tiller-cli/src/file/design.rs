//! `[design]`: the kind and its weights, checked against the model (sizes, domain) and
//! turned into a [`DesignSpec`], the library's inputs for that design.

use super::{Doc, ModelSpec, Node, Table};
use crate::error::CliError;
use tiller::Mat;
use tiller::lti::StateSpace;

/// Design kinds `kind = ...` accepts.
pub const KINDS: &[&str] = &["dlqr", "lqr", "kalman", "lqg", "dlqt-i", "lqi"];

/// A `[design]` table as the library's inputs.
pub enum DesignSpec {
    /// `dlqr` or `lqr` (the model's domain decides): Q, R and the cross weight S.
    Lq {
        /// State weight, n×n.
        q: Mat<f64>,
        /// Input weight, m×m.
        r: Mat<f64>,
        /// Cross weight, n×m.
        s: Option<Mat<f64>>,
    },
    /// `kalman`: the noise input matrix and covariances.
    Kalman {
        /// Γ (`[model] g`, identity by default), n×q.
        g: Mat<f64>,
        /// Process-noise covariance, q×q.
        qn: Mat<f64>,
        /// Measurement-noise covariance, p×p.
        rn: Mat<f64>,
    },
    /// `lqg` in velocity form with DC-gain precompensation.
    Lqg {
        /// Regulator weights on xa = [y; dx] and on du.
        q_lq: Mat<f64>,
        /// Regulator input weight.
        r_lq: Mat<f64>,
        /// Estimator process weight; `None` for Ca'Ca.
        q_kf: Option<Mat<f64>>,
        /// Estimator measurement weight.
        r_kf: Mat<f64>,
    },
    /// `dlqt-i`: output weight Q (p×p) and input weight R.
    Dlqti {
        /// Output weight.
        q: Mat<f64>,
        /// Input weight.
        r: Mat<f64>,
    },
    /// `lqi`: weight on [x; xi] ((n + p)×(n + p)) and input weight R.
    Lqi {
        /// Augmented state weight.
        q: Mat<f64>,
        /// Input weight.
        r: Mat<f64>,
    },
}

/// The `[design]` of `doc` for the model `sys` (`spec` its `[model]`).
pub fn parse_design(
    doc: &Doc,
    spec: &ModelSpec,
    sys: &StateSpace,
) -> Result<(&'static str, DesignSpec), CliError> {
    let dt = doc
        .table("design")?
        .ok_or_else(|| doc.err("design", "missing: the file needs a [design] table"))?;
    let t = Table::new(doc, "design", dt);
    let kind = t
        .string("kind")?
        .ok_or_else(|| t.err("kind", format!("missing (one of: {})", KINDS.join(", "))))?;
    if kind == "pid" {
        return Err(t.err(
            "kind",
            "\"pid\" is tuned by `tiller tune FILE` (tiller design runs the optimal designs)",
        ));
    }
    if sys.has_delay() {
        // Every kind is a state-space design: on the rational part alone it would not see
        // the delay.
        return Err(t.err(
            "kind",
            format!(
                "\"{kind}\" needs the whole state, and the model has delays, {}: add absorb_delay = true to [model] to make them states",
                crate::cmd::convert::delay_text(sys)
            ),
        ));
    }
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
    // An input weight or noise covariance the solvers invert: refused here, naming its key.
    let need_r = |k: &str, size: usize| -> Result<Mat<f64>, CliError> {
        let w = need(k, size)?;
        positive_definite(&t, k, &w)?;
        Ok(w)
    };
    let domain =
        |want_discrete: bool, other: &str| domain_check(&t, kind, discrete, want_discrete, other);
    match kind {
        "dlqr" | "lqr" => {
            t.only(&["kind", "q", "r", "s"])?;
            match kind {
                "dlqr" => domain(true, "lqr")?,
                _ => domain(false, "dlqr")?,
            }
            let (q, r) = (need("q", n)?, need_r("r", m)?);
            let s = t.matrix("s")?;
            if let Some(s) = &s
                && (s.nrows() != n || s.ncols() != m)
            {
                return Err(t.err(
                    "s",
                    format!(
                        "must be {n}x{m} (states x inputs), got {}x{}",
                        s.nrows(),
                        s.ncols()
                    ),
                ));
            }
            let kind = if discrete { "dlqr" } else { "lqr" };
            Ok((kind, DesignSpec::Lq { q, r, s }))
        }
        "kalman" => {
            t.only(&["kind", "qn", "rn"])?;
            let g = spec.g.clone().unwrap_or_else(|| Mat::identity(n, n));
            let (qn, rn) = noise_weights(&t, spec, g.ncols(), p)?;
            Ok(("kalman", DesignSpec::Kalman { g, qn, rn }))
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
            domain(true, "lqr")?;
            for (k, want) in [("precompensate", "dcgain"), ("augment", "velocity")] {
                if let Some(v) = t.string(k)?
                    && v != want
                {
                    return Err(t.err(k, format!("only \"{want}\" is supported, not \"{v}\"")));
                }
            }
            let na = n + p;
            let (q_lq, r_lq) = (need("q_lq", na)?, need_r("r_lq", m)?);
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
            let r_kf = need_r("r_kf", p)?;
            Ok((
                "lqg",
                DesignSpec::Lqg {
                    q_lq,
                    r_lq,
                    q_kf,
                    r_kf,
                },
            ))
        }
        "dlqt-i" => {
            t.only(&["kind", "q", "r"])?;
            domain(true, "lqi")?;
            let (q, r) = (need("q", p)?, need_r("r", m)?);
            Ok(("dlqt-i", DesignSpec::Dlqti { q, r }))
        }
        "lqi" => {
            t.only(&["kind", "q", "r"])?;
            let (q, r) = (need("q", n + p)?, need_r("r", m)?);
            Ok(("lqi", DesignSpec::Lqi { q, r }))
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

/// `kind` needs a discrete (or continuous) model: an error naming the kind to use
/// instead, `other`.
fn domain_check(
    t: &Table,
    kind: &str,
    discrete: bool,
    want_discrete: bool,
    other: &str,
) -> Result<(), CliError> {
    if want_discrete == discrete {
        return Ok(());
    }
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
    Err(t.err(
        "kind",
        format!("\"{kind}\" does not apply to a {is} model: {hint}"),
    ))
}

/// A weight the Riccati solvers need positive definite (R, the measurement-noise
/// covariance): its symmetric part's smallest eigenvalue must be positive, else an error
/// at `key` giving it.
fn positive_definite(t: &Table, key: &str, w: &Mat<f64>) -> Result<(), CliError> {
    let sym = Mat::from_fn(w.nrows(), w.ncols(), |i, j| 0.5 * (w[(i, j)] + w[(j, i)]));
    let low = sym
        .self_adjoint_eigenvalues(faer::Side::Lower)
        .ok()
        .and_then(|e| e.into_iter().reduce(f64::min));
    match low {
        Some(l) if l > 0.0 => Ok(()),
        Some(l) => Err(t.err(
            key,
            format!(
                "is not positive definite (smallest eigenvalue {}): the solvers need R = R' > 0",
                tiller::lti::Short(l)
            ),
        )),
        None => Err(t.err(key, "is not positive definite (its eigenvalues failed)")),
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
            Some(super::Noise { w: Some(w), .. }) if w.nrows() == nw => w.clone(),
            _ => return Err(t.err(
                "qn",
                format!(
                    "missing: the process-noise covariance ({nw}x{nw}, or [model.noise] w or w_var)"
                ),
            )),
        },
    };
    let rn = match t.weight("rn", p)? {
        Some(r) => {
            positive_definite(t, "rn", &r)?;
            r
        }
        None => match &spec.noise {
            Some(super::Noise { v: Some(v), .. }) if v.nrows() == p => v.clone(),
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
