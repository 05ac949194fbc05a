//! `[model.noise]`: process and measurement noise covariances.

use super::Table;
use super::model::Model;
use crate::error::CliError;
use tiller::Mat;

/// Process and measurement noise variances (`[model.noise]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Noise {
    /// Covariance of the process-noise inputs (the columns of `g`), q×q: `w` (full or its
    /// diagonal) or `w_var` (the diagonal); none when not given.
    pub w: Option<Mat<f64>>,
    /// Covariance of the measurement noise, p×p: `v` or `v_var`.
    pub v: Option<Mat<f64>>,
}

pub(super) fn parse_noise(
    t: &Table,
    model: &Model,
    g: Option<&Mat<f64>>,
) -> Result<Option<Noise>, CliError> {
    let Some(nt) = t.table("noise")? else {
        return Ok(None);
    };
    nt.only(&["w_var", "v_var", "w", "v"])?;
    let sys = match model {
        Model::Ss(s) => s,
        Model::Tf(..) => return Err(t.err("noise", "noise variances need a state-space model")),
    };
    let q = g.map_or(sys.n(), |g| g.ncols());
    let cov =
        |full: &str, var: &str, size: usize, what: &str| -> Result<Option<Mat<f64>>, CliError> {
            if nt.has(full) && nt.has(var) {
                return Err(nt.err(
                    full,
                    format!("give either {full} (a covariance) or {var} (variances), not both"),
                ));
            }
            let m = if nt.has(var) {
                let v = nt.vector(var)?.unwrap_or_default();
                if v.len() != size {
                    return Err(nt.err(
                        var,
                        format!("has {} entries, must have {size} ({what})", v.len()),
                    ));
                }
                if let Some(i) = v.iter().position(|&x| x < 0.0) {
                    return Err(t.doc.err(
                        &format!("{}[{i}]", nt.key(var)),
                        format!("a variance must be >= 0, got {}", v[i]),
                    ));
                }
                Some(tiller::linalg::diag(&v))
            } else {
                nt.weight(full, size)?
            };
            if let Some(m) = &m {
                // The same test the simulator applies: symmetric positive semidefinite.
                tiller::sim::check_covariance("the covariance", m).map_err(|e| {
                    CliError::at(
                        &t.doc.file,
                        &nt.key(if nt.has(var) { var } else { full }),
                        e,
                    )
                })?;
            }
            Ok(m)
        };
    let w = cov(
        "w",
        "w_var",
        q,
        "one per column of g, or per state without g",
    )?;
    let v = cov("v", "v_var", sys.p(), "one per output")?;
    Ok(Some(Noise { w, v }))
}
